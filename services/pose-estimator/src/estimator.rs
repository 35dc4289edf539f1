//! [`Estimator`]: the pure core. Arm states, actions and (optionally) pose measurements in;
//! one [`ObjectEstimate`] per accepted arm state out. No IPC, no clock, no I/O.
//!
//! Per accepted `ArmState` (paper §III: the object moves as the active mode's contact
//! kinematics `N_m V = 0` allow for the measured hand motion; there is no vision):
//!
//! 1. Project the tool pose into the task plane (`TaskPlane::project`): the hand pose `T_H`.
//! 2. The hand's body displacement since the previous accepted state,
//!    `ξ_H = log(T_H,prev⁻¹ T_H)`, split into sub-steps of at most
//!    [`EstimatorSettings::max_substep_m`] / [`EstimatorSettings::max_substep_rad`] along the
//!    geodesic (the contact geometry changes with the pose; the constraints are linearized per
//!    sub-step).
//! 3. Per sub-step: rebuild the scene at the current object and hand poses, pick the rule and
//!    letters (`crate::active`), and move the object: `Kinematic` solves
//!    `N_O ξ_O = −N_H ξ_H` by least squares (`crate::kinematics`; by default the environment's
//!    rows hold first, [`EstimatorSettings::priority`]) and applies `T_O ← exp(Ad_WH ξ_O) T_O`;
//!    `CarriedByHand` applies the hand's own displacement; the others leave it.
//!
//! The measured hand *poses* are integrated, not the `ArmState` twist: a pose difference is
//! exact whatever the sampling, and a dropped state just makes a longer step. Stamps only order
//! the states (a stamp not newer than the last accepted one is skipped) and stamp the output.
//!
//! Bad input never panics: a state that fails `validate()` (a NaN), a driver in `Fault` (its
//! pose may be stale) or an out-of-order stamp is skipped and counted in [`Counters`].

use sg_geometry::{Pose2, TaskPlane, ToolPose, Vector3};
use sg_msgs::{ArmState, DriverStatus, HfvcAction, MAX_MODE_LEN, MsgError, ObjectEstimate};
use thiserror::Error;

use crate::active::{ActiveMode, ContactHistory, MotionRule};
use crate::fusion::Blend;
use crate::kinematics::{Priority, object_motion};
use crate::model::{ContactScene, SceneModel, SceneModelError};
use crate::se2;

/// Tuning of the integration. Every field has a documented default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorSettings {
    /// Longest hand translation of one sub-step (m, default 0.5 mm).
    pub max_substep_m: f64,
    /// Largest hand rotation of one sub-step (rad, default 0.005).
    pub max_substep_rad: f64,
    /// Most sub-steps per arm state (default 64); a longer jump takes longer sub-steps.
    pub max_substeps: usize,
    /// Singular values of `N_O` (scaled, dimensionless) below this count as zero (default 1e-6).
    pub rank_tolerance: f64,
    /// Which constraints give way when the measured hand motion is not one the mode allows
    /// (default: the environment's hold, `crate::kinematics::Priority`).
    pub priority: Priority,
    /// Estimates whose contact keys are kept to bind an action to the estimate it was planned
    /// from (default 1024: 2 s at 500 Hz).
    pub history: usize,
    /// Blend of external pose measurements (default gain 0.1; used only when measurements are
    /// offered).
    pub blend: Blend,
    /// Resuming after a restart ([`Estimator::resume`]): the newest action may be at most this
    /// old, by the first arm state's stamp (ns, default 2 s: a restart with back-off, well
    /// inside the executor's hold grace).
    pub resume_max_age_ns: u64,
    /// Resuming: the measured hand may be at most this far from the hand pose of the action's
    /// estimate (m, default 10 mm; the hand holds still while the estimator is away, so a
    /// larger offset means the world moved on without it).
    pub resume_max_hand_offset_m: f64,
    /// Resuming: the same for the hand's angle (rad, default 0.1).
    pub resume_max_hand_offset_rad: f64,
}

impl Default for EstimatorSettings {
    fn default() -> Self {
        Self {
            max_substep_m: 0.5e-3,
            max_substep_rad: 0.005,
            max_substeps: 64,
            rank_tolerance: 1e-6,
            priority: Priority::EnvironmentFirst,
            history: 1024,
            blend: Blend::default(),
            resume_max_age_ns: 2_000_000_000,
            resume_max_hand_offset_m: 0.01,
            resume_max_hand_offset_rad: 0.1,
        }
    }
}

/// Settings that cannot work.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum SettingsError {
    /// A sub-step bound or the rank tolerance is not a positive finite number.
    #[error("{field} must be positive and finite, got {value}")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// `max_substeps` is zero.
    #[error("max_substeps must be at least 1")]
    NoSubsteps,
}

/// Why an arm state was not used.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum Skip {
    /// The state fails `ArmState::validate` (a NaN, a non-unit quaternion, a bad status).
    #[error("invalid arm state: {0}")]
    Invalid(MsgError),
    /// The driver reports `Fault`: its pose may be stale.
    #[error("the driver reports a fault")]
    DriverFault,
    /// The same state again.
    #[error("arm state {seq} was already used")]
    Repeated {
        /// Its `seq`.
        seq: u64,
    },
    /// A stamp not newer than the last accepted state's.
    #[error("arm state stamp {stamp_ns} is not newer than {last_stamp_ns}")]
    NotNewer {
        /// The state's stamp.
        stamp_ns: u64,
        /// The last accepted stamp.
        last_stamp_ns: u64,
    },
}

/// Why an action or a measurement was refused.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum Refused {
    /// It fails its `validate()`.
    #[error("invalid: {0}")]
    Invalid(MsgError),
    /// A measurement arrived but fusion is off.
    #[error("measurement fusion is off")]
    FusionOff,
}

/// A restart resumed from the newest action's estimate ([`Estimator::resume`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resumed {
    /// The action whose estimate it resumed from.
    pub action_seq: u64,
    /// That estimate's `seq`; the next estimates count on from it.
    pub estimate_seq: u64,
    /// The object pose resumed from (task plane).
    pub world_from_object: Pose2,
    /// How far the measured hand is from that estimate's hand (m, rad): the motion the first
    /// update integrates through the action's mode.
    pub hand_offset_m: f64,
    /// The same for the angle (rad).
    pub hand_offset_rad: f64,
    /// How old the action was at the first arm state (ns).
    pub age_ns: u64,
}

/// Why a restart did not resume ([`Estimator::resume`]); the estimator then starts from the
/// task's initial pose.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum NotResumed {
    /// The estimator has already integrated states: it is not starting.
    #[error("the estimator is already running")]
    AlreadyRunning,
    /// The action fails `validate()`.
    #[error("the newest action is invalid: {0}")]
    InvalidAction(MsgError),
    /// The arm state fails `validate()`.
    #[error("the first arm state is invalid: {0}")]
    InvalidState(MsgError),
    /// The action is older than `resume_max_age_ns`.
    #[error("the newest action is {:.3} s old (at most {:.3} s)", *age_ns as f64 * 1e-9, *max_ns as f64 * 1e-9)]
    TooOld {
        /// Its age at the first state.
        age_ns: u64,
        /// The bound.
        max_ns: u64,
    },
    /// The measured hand is too far from the action's estimate's hand.
    #[error(
        "the measured hand is {:.1} mm / {:.3} rad from the hand of the newest action's estimate \
         (at most {:.1} mm / {:.3} rad)",
        offset_m * 1e3, offset_rad, max_m * 1e3, max_rad
    )]
    HandMoved {
        /// Distance (m).
        offset_m: f64,
        /// Angle (rad).
        offset_rad: f64,
        /// Bound (m).
        max_m: f64,
        /// Bound (rad).
        max_rad: f64,
    },
}

/// What the estimator counted since it started.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Estimates produced.
    pub estimates: u64,
    /// Arm states that failed validation.
    pub skipped_invalid: u64,
    /// Arm states from a driver in `Fault`.
    pub skipped_fault: u64,
    /// Arm states not newer than the last accepted one (repeats included).
    pub skipped_stale: u64,
    /// Actions accepted (a new `seq` or stamp).
    pub actions: u64,
    /// Actions refused.
    pub actions_refused: u64,
    /// Measurements blended in.
    pub measurements: u64,
    /// Measurements refused.
    pub measurements_refused: u64,
    /// Sub-steps per rule, indexed by [`MotionRule::index`].
    pub substeps_by_rule: [u64; MotionRule::ALL.len()],
    /// Scene rebuilds that failed.
    pub scene_failures: u64,
}

impl Counters {
    /// Arm states skipped, all reasons together.
    pub fn skipped(&self) -> u64 {
        self.skipped_invalid + self.skipped_fault + self.skipped_stale
    }

    /// Sub-steps taken under `rule`.
    pub fn substeps(&self, rule: MotionRule) -> u64 {
        self.substeps_by_rule[rule.index()]
    }
}

/// One accepted arm state's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Update {
    /// The estimate to publish.
    pub estimate: ObjectEstimate,
    /// The rule of the last sub-step.
    pub rule: MotionRule,
    /// Sub-steps taken (0 for the first state).
    pub substeps: usize,
    /// Largest `‖N_m V_s‖` over the kinematic sub-steps (m, scaled): how far the measured hand
    /// motion was from one the mode allows.
    pub max_residual: f64,
}

/// What [`Estimator::offer_action`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionOutcome {
    /// A new action: its mode is active from the next step.
    Accepted,
    /// The action already active.
    Unchanged,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct LastState {
    seq: u64,
    stamp_ns: u64,
    world_from_hand: Pose2,
}

/// The object pose estimator (module docs).
#[derive(Debug)]
pub struct Estimator<M> {
    model: M,
    plane: TaskPlane,
    settings: EstimatorSettings,
    fusion: bool,
    world_from_object: Pose2,
    last: Option<LastState>,
    active: Option<ActiveMode>,
    last_measurement: Option<(u64, u64)>,
    history: ContactHistory,
    /// The scene at the end of the last update (the start of the next one), with its poses.
    cached: Option<(Pose2, Pose2, u32, ContactScene)>,
    seq: u64,
    counters: Counters,
}

impl<M: SceneModel> Estimator<M> {
    /// An estimator for `model` on task plane `plane`, the object at the model's initial pose;
    /// `fusion` enables [`Estimator::offer_measurement`].
    ///
    /// # Errors
    /// [`SettingsError`] for unusable settings.
    pub fn new(
        model: M,
        plane: TaskPlane,
        settings: EstimatorSettings,
        fusion: bool,
    ) -> Result<Self, SettingsError> {
        for (field, value) in [
            ("max_substep_m", settings.max_substep_m),
            ("max_substep_rad", settings.max_substep_rad),
            ("rank_tolerance", settings.rank_tolerance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SettingsError::NotPositive { field, value });
            }
        }
        if settings.max_substeps == 0 {
            return Err(SettingsError::NoSubsteps);
        }
        Ok(Self {
            world_from_object: model.initial_world_from_object(),
            model,
            plane,
            settings,
            fusion,
            last: None,
            active: None,
            last_measurement: None,
            history: ContactHistory::new(settings.history),
            cached: None,
            seq: 0,
            counters: Counters::default(),
        })
    }

    /// The object pose now (`world_from_object` in the task plane).
    pub fn world_from_object(&self) -> Pose2 {
        self.world_from_object
    }

    /// The active mode, if an action arrived.
    pub fn active(&self) -> Option<&ActiveMode> {
        self.active.as_ref()
    }

    /// The counters.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// The scene model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// Resumes a restarted estimator from the estimate the newest action was planned from
    /// (`HfvcAction::estimate_object_pose_in_plane` at `estimate_hand_pose_in_plane`): the
    /// estimator's own topic loses its last sample with the process that published it, but
    /// the planner's action outlives it. Call it before the first [`Estimator::update`], with
    /// that first arm state; the action becomes the active mode, and the update then moves the
    /// object through that mode's kinematics from the estimate's hand pose to the measured
    /// one. Resumes only when the action is recent (`resume_max_age_ns`) and the measured hand
    /// is near the estimate's (`resume_max_hand_offset_*`).
    ///
    /// # Errors
    /// [`NotResumed`] saying why; the estimator is unchanged (it starts from the task's initial
    /// pose).
    pub fn resume(&mut self, action: &HfvcAction, arm: &ArmState) -> Result<Resumed, NotResumed> {
        if self.last.is_some() {
            return Err(NotResumed::AlreadyRunning);
        }
        action.validate().map_err(NotResumed::InvalidAction)?;
        arm.validate().map_err(NotResumed::InvalidState)?;
        let age_ns = arm.stamp_ns.saturating_sub(action.stamp_ns);
        let max_ns = self.settings.resume_max_age_ns;
        if age_ns > max_ns {
            return Err(NotResumed::TooOld { age_ns, max_ns });
        }
        let pose = |p: [f64; 3]| Pose2::new(p[2], sg_geometry::Vector2::new(p[0], p[1]));
        let estimate_hand = pose(action.estimate_hand_pose_in_plane);
        let measured_hand = self.hand_in_plane(arm);
        let offset_m = (measured_hand.translation - estimate_hand.translation).norm();
        let offset_rad = crate::se2::body_displacement(&estimate_hand, &measured_hand)
            .z
            .abs();
        let s = &self.settings;
        if !(offset_m <= s.resume_max_hand_offset_m && offset_rad <= s.resume_max_hand_offset_rad) {
            return Err(NotResumed::HandMoved {
                offset_m,
                offset_rad,
                max_m: s.resume_max_hand_offset_m,
                max_rad: s.resume_max_hand_offset_rad,
            });
        }
        // validate() passed; an action the estimator refuses leaves the mode unknown.
        let _ = self.offer_action(action);
        self.world_from_object = pose(action.estimate_object_pose_in_plane);
        self.seq = action.based_on_estimate_seq;
        // The planner built its scene from that estimate with the same builder: its contacts
        // are the ones the action's letters name.
        let object = self.world_from_object;
        let contacts = self
            .scene_at(&object, &estimate_hand)
            .map(|s| s.contacts)
            .unwrap_or_default();
        self.history.push(action.based_on_estimate_seq, contacts);
        // A stamp just before the state's, so the first update integrates from here.
        self.last = Some(LastState {
            seq: 0,
            stamp_ns: arm.stamp_ns.saturating_sub(1),
            world_from_hand: estimate_hand,
        });
        self.cached = None;
        Ok(Resumed {
            action_seq: action.seq,
            estimate_seq: action.based_on_estimate_seq,
            world_from_object: self.world_from_object,
            hand_offset_m: offset_m,
            hand_offset_rad: offset_rad,
            age_ns,
        })
    }

    /// Whether an arm state has been integrated yet (a resume is only possible before).
    pub fn has_started(&self) -> bool {
        self.last.is_some()
    }

    /// The measured hand pose of `arm` in the task plane.
    fn hand_in_plane(&self, arm: &ArmState) -> Pose2 {
        let base_from_tool = ToolPose {
            position_m_in_base: arm.position_m_in_base,
            orientation_wxyz_in_base: arm.orientation_wxyz_in_base,
        }
        .to_isometry();
        self.plane.project(&base_from_tool).0
    }

    /// Offers the newest `HfvcAction`: a valid action with a new `seq` or stamp becomes the
    /// active mode (its letters bound as `crate::active` says). An action's horizon does not
    /// matter here: after it the executor holds, and the mode stays the best guess.
    ///
    /// # Errors
    /// [`Refused::Invalid`] for an action failing `validate()` (the active mode stays).
    pub fn offer_action(&mut self, action: &HfvcAction) -> Result<ActionOutcome, Refused> {
        if let Err(e) = action.validate() {
            self.counters.actions_refused += 1;
            return Err(Refused::Invalid(e));
        }
        if self
            .active
            .as_ref()
            .is_some_and(|a| a.action_seq == action.seq && a.action_stamp_ns == action.stamp_ns)
        {
            return Ok(ActionOutcome::Unchanged);
        }
        // validate() checked the letters.
        match ActiveMode::from_action(action) {
            Some(active) => {
                self.active = Some(active);
                self.counters.actions += 1;
                Ok(ActionOutcome::Accepted)
            }
            None => {
                self.counters.actions_refused += 1;
                Err(Refused::Invalid(MsgError::ModeLength {
                    field: "mode",
                    len: action.mode_len,
                }))
            }
        }
    }

    /// Offers an external object pose measurement (its `object_pose_in_plane`); a new one
    /// (new `seq` or stamp) is blended into the estimate (`crate::fusion`).
    ///
    /// # Errors
    /// [`Refused::FusionOff`] when the estimator was built without fusion,
    /// [`Refused::Invalid`] for a measurement failing `validate()`.
    pub fn offer_measurement(&mut self, measurement: &ObjectEstimate) -> Result<bool, Refused> {
        if !self.fusion {
            self.counters.measurements_refused += 1;
            return Err(Refused::FusionOff);
        }
        if let Err(e) = measurement.validate() {
            self.counters.measurements_refused += 1;
            return Err(Refused::Invalid(e));
        }
        let id = (measurement.seq, measurement.stamp_ns);
        if self.last_measurement == Some(id) {
            return Ok(false);
        }
        self.last_measurement = Some(id);
        let [x, y, theta] = measurement.object_pose_in_plane;
        let measured = Pose2::new(theta, sg_geometry::Vector2::new(x, y));
        self.world_from_object = self
            .settings
            .blend
            .apply(&self.world_from_object, &measured);
        self.counters.measurements += 1;
        Ok(true)
    }

    /// Integrates one arm state (module docs) and returns the estimate for its stamp.
    ///
    /// # Errors
    /// [`Skip`] when the state is not used (counted; the estimate is unchanged).
    pub fn update(&mut self, arm: &ArmState) -> Result<Update, Skip> {
        if let Err(e) = arm.validate() {
            self.counters.skipped_invalid += 1;
            return Err(Skip::Invalid(e));
        }
        if arm.status() == Ok(DriverStatus::Fault) {
            self.counters.skipped_fault += 1;
            return Err(Skip::DriverFault);
        }
        if let Some(last) = self.last {
            if last.seq == arm.seq && last.stamp_ns == arm.stamp_ns {
                self.counters.skipped_stale += 1;
                return Err(Skip::Repeated { seq: arm.seq });
            }
            if arm.stamp_ns <= last.stamp_ns {
                self.counters.skipped_stale += 1;
                return Err(Skip::NotNewer {
                    stamp_ns: arm.stamp_ns,
                    last_stamp_ns: last.stamp_ns,
                });
            }
        }
        let world_from_hand = self.hand_in_plane(arm);
        let (rule, substeps, max_residual) = match self.last {
            Some(last) => self.integrate(&last.world_from_hand, &world_from_hand),
            None => (self.rule_at_rest(), 0, 0.0),
        };
        self.last = Some(LastState {
            seq: arm.seq,
            stamp_ns: arm.stamp_ns,
            world_from_hand,
        });
        self.seq += 1;
        self.remember_contacts(&world_from_hand);
        self.counters.estimates += 1;
        Ok(Update {
            estimate: self.estimate(arm.stamp_ns, &world_from_hand),
            rule,
            substeps,
            max_residual,
        })
    }

    /// The rule reported for a state without motion (the first one).
    fn rule_at_rest(&self) -> MotionRule {
        if self.active.is_none() {
            MotionRule::NoMode
        } else {
            MotionRule::Kinematic
        }
    }

    fn stage(&self) -> u32 {
        self.active.as_ref().map_or(0, |a| a.stage)
    }

    /// The scene at the given poses: the cached one if it is exactly that, else rebuilt.
    fn scene_at(
        &mut self,
        world_from_object: &Pose2,
        world_from_hand: &Pose2,
    ) -> Result<ContactScene, SceneModelError> {
        let stage = self.stage();
        if let Some((o, h, s, scene)) = &self.cached
            && o == world_from_object
            && h == world_from_hand
            && *s == stage
        {
            return Ok(scene.clone());
        }
        let built = self.model.build(world_from_object, world_from_hand, stage);
        if built.is_err() {
            self.counters.scene_failures += 1;
        }
        built
    }

    /// Records the contacts of the estimate just made and caches its scene.
    fn remember_contacts(&mut self, world_from_hand: &Pose2) {
        let object = self.world_from_object;
        let scene = self.scene_at(&object, world_from_hand).ok();
        let contacts = scene
            .as_ref()
            .map(|s| s.contacts.clone())
            .unwrap_or_default();
        self.history.push(self.seq, contacts);
        self.cached = scene.map(|s| (object, *world_from_hand, self.stage(), s));
    }

    /// Moves the object along with the hand from `from` to `to`; returns the last sub-step's
    /// rule, the number of sub-steps and the largest kinematic residual.
    fn integrate(&mut self, from: &Pose2, to: &Pose2) -> (MotionRule, usize, f64) {
        let total = se2::body_displacement(from, to);
        let s = &self.settings;
        let needed = (total.xy().norm() / s.max_substep_m)
            .max(total.z.abs() / s.max_substep_rad)
            .ceil();
        // `needed` is finite and ≥ 0 for the finite poses a validated state gives.
        let substeps = if needed >= s.max_substeps as f64 {
            s.max_substeps
        } else {
            (needed as usize).max(1)
        };
        let step = total / substeps as f64;
        let mut hand = *from;
        let mut rule = MotionRule::NoMode;
        let mut max_residual: f64 = 0.0;
        for _ in 0..substeps {
            let (r, residual) = self.substep(&hand, &step);
            rule = r;
            self.counters.substeps_by_rule[r.index()] += 1;
            max_residual = max_residual.max(residual);
            hand = hand.compose(&se2::exp(&step));
        }
        (rule, substeps, max_residual)
    }

    /// One sub-step of hand body displacement `step` from hand pose `hand`.
    fn substep(&mut self, hand: &Pose2, step: &Vector3<f64>) -> (MotionRule, f64) {
        if self.active.is_none() {
            return (MotionRule::NoMode, 0.0);
        }
        let object = self.world_from_object;
        let scene = self.scene_at(&object, hand);
        let letters = match (&scene, self.active.as_mut()) {
            (Ok(s), Some(active)) => active.letters_for(s, &self.history),
            _ => None,
        };
        let motion = match (&scene, &letters) {
            (Ok(s), Some(mode)) => object_motion(
                &s.scene,
                mode,
                step,
                self.settings.rank_tolerance,
                self.settings.priority,
            )
            .ok(),
            _ => None,
        };
        let (rule, object_in_hand, residual) = match motion {
            Some(m) => (MotionRule::Kinematic, Some(m.object_in_hand), m.residual),
            None => {
                let (environment, hand) = match &scene {
                    Ok(s) => (s.environment_count(), s.hand_count()),
                    Err(e) => (e.environment_contacts, e.hand_contacts),
                };
                let rule = MotionRule::fallback(environment, hand);
                let carried = (rule == MotionRule::CarriedByHand).then_some(*step);
                (rule, carried, 0.0)
            }
        };
        if let Some(xi) = object_in_hand {
            // ξ_O is expressed in the hand frame at the sub-step's start: Ad_WH maps it to W.
            let xi_world = se2::to_world(hand, &xi);
            self.world_from_object = se2::moved_in_world(&object, &xi_world);
        }
        (rule, residual)
    }

    fn estimate(&self, stamp_ns: u64, world_from_hand: &Pose2) -> ObjectEstimate {
        let (mode, mode_len) = self
            .active
            .as_ref()
            .map_or(([0u8; MAX_MODE_LEN], 0), |a| a.wire);
        let o = &self.world_from_object;
        ObjectEstimate {
            seq: self.seq,
            stamp_ns,
            object_pose_in_plane: [o.translation.x, o.translation.y, o.theta],
            hand_pose_in_plane: [
                world_from_hand.translation.x,
                world_from_hand.translation.y,
                world_from_hand.theta,
            ],
            stage: self.stage(),
            mode,
            mode_len,
        }
    }
}
