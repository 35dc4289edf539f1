//! [`Simulator`]: the quasi-static planar world, one convex QP per tick, no IPC.
//!
//! # The model
//!
//! The arm is a stiff position-controlled robot: its *flange* follows the commanded pose
//! exactly, but moves at most `hand.max_speed_m_per_s · h` and
//! `hand.max_angular_speed_rad_per_s · h` per tick toward it (a real arm's tool-speed limit;
//! one jump never shoves the object). Between flange and hand geometry (the *tip*) sits a
//! spring `K = diag(K_t, K_t, K_r)`: the compliance of fingertip and FT sensor.
//!
//! Each tick of length `h` minimizes, over `x = [δq_object; δq_tip]` (world-frame `δx, δy, δθ`
//! of each body frame),
//!
//! ```text
//! ½ (q_t + δq_t − q_f)ᵀ K (q_t + δq_t − q_f)         spring energy (angle difference wrapped)
//! + ½ δq_oᵀ R δq_o + m g [0, 1, (R(θ)·com)_x] · δq_o   regularizer + gravity potential
//! s.t. φ + gᵀ J x ≥ 0   for every contact and every edge g = n ± μ t of its friction cone
//! ```
//!
//! (Anitescu's convex relaxation with polyhedral cones; one row `g = n` when `μ = 0`). `J x`
//! is the displacement of the object's contact point relative to the other body's (fixed for
//! the environment, the tip's material point for the hand); the duals `λ ≥ 0` are the edge
//! forces on the object, `Σ λ g`, and the opposite acts on the tip.
//!
//! `R = diag(k, k, k ρ²)` with `k =` [`OBJECT_DAMPING_N_PER_M`] and `ρ` the object's radius
//! about its frame origin is quasi-dynamic damping: without it a free object would make the
//! QP unbounded (gravity is linear); with it a free object falls `m g / k` per tick (1.2 mm at
//! 0.3 kg, a bounded 0.6 m/s) and a moving one feels a drag `k · δq`, about 0.05 N at
//! 10 mm/s, small against the contact forces of the tasks. At rest (`δq_o = 0`) it exerts
//! nothing, so static forces balance exactly.
//!
//! Known artifacts (ARCHITECTURE.md §5): a sliding contact lifts off by `μ·slip` per step
//! (bounded, the next step closes it); letters are therefore classified over a window
//! ([`crate::mode_window`]); slip is measured at the contact point, including a round finger's
//! rotation. When the solver fails, or its solution fails the physics check of
//! [`crate::step_check`] (KKT, no new penetration, bounded motion and forces), the object and
//! the tip stay where they are, the tick is reported as [`SolverStatus::Failed`] (with the
//! check's reason in [`TickReport::rejection`]) and the simulator keeps running (the flange
//! still follows its command).

use sg_config::SimWorld;
use sg_geometry::{Pose2, Vector2, contact_screw};
use sg_msgs::{ModeLetter, SolverStatus};

use crate::bodies::Bodies;
use crate::contact::{self, ContactFeature, ContactGeometry};
use crate::ft_sensor::{FtReading, FtSensorModel};
use crate::mode_window::{ModeWindow, TickSample};
use crate::qp::{self, ConstraintRow, QpQuality, StepProblem, StepSolution, VARIABLES};
use crate::step_check::{self, Implausible, StepBounds, StepLoad};

/// Translational quasi-dynamic damping of the object (N/m), see the module docs.
pub const OBJECT_DAMPING_N_PER_M: f64 = 2500.0;

/// Why a world cannot be simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The world breaks a rule of `SimWorld::validate`.
    #[error("invalid world: {0}")]
    InvalidWorld(String),
}

/// A flange target that is not a finite pose was refused; the flange holds instead.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("flange target is not finite; holding")]
pub struct NonFiniteTarget;

/// One contact of a tick, after the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactReport {
    /// The feature pair.
    pub feature: ContactFeature,
    /// The object's contact point in the world after the step (m).
    pub p_world_contact: Vector2<f64>,
    /// Unit normal into the object after the step.
    pub normal_into_object: Vector2<f64>,
    /// Normal force on the object (N, ≥ 0).
    pub normal_force_n: f64,
    /// Tangential force on the object along `ẑ × n` (N).
    pub tangential_force_n: f64,
    /// Gap after the step (m).
    pub gap_m: f64,
    /// This tick's velocity of the object point relative to the other body along `ẑ × n` (m/s).
    pub slip_velocity_m_s: f64,
    /// The same, averaged over the classification window (m/s).
    pub window_slip_velocity_m_s: f64,
    /// The windowed mode letter.
    pub letter: ModeLetter,
}

/// Everything about one tick: poses after the step, contacts, the FT reading.
#[derive(Debug, Clone, PartialEq)]
pub struct TickReport {
    /// Steps taken so far (0: the initial state).
    pub tick: u64,
    /// `world_from_object` after the step.
    pub world_from_object: Pose2,
    /// `world_from_tip` (the hand geometry) after the step.
    pub world_from_tip: Pose2,
    /// `world_from_flange` after the step.
    pub world_from_flange: Pose2,
    /// The target the flange moved toward in the step (the command's, or the flange itself
    /// when holding).
    pub world_from_flange_target: Pose2,
    /// The flange's planar twist over the step `[v_x, v_y, ω]` in the world (m/s, rad/s).
    pub flange_twist_in_world: [f64; 3],
    /// The contacts of the step's QP, environment first, then hand.
    pub contacts: Vec<ContactReport>,
    /// How the QP went.
    pub solver_status: SolverStatus,
    /// The spring wrench `[f_x, f_y, τ]` in the flange frame, without bias and noise.
    pub spring_wrench_in_flange: [f64; 3],
    /// The FT sensor's reading (spring wrench plus bias and noise).
    pub ft: FtReading,
    /// Why the QP's solution was not applied, when it failed the physics check (the tick is
    /// then `SolverStatus::Failed`).
    pub rejection: Option<Implausible>,
}

impl TickReport {
    /// The windowed mode: one letter per contact, in order.
    pub fn mode(&self) -> String {
        self.contacts
            .iter()
            .map(|c| char::from(c.letter.as_u8()))
            .collect()
    }
}

/// Parameters of the step that do not change.
#[derive(Debug, Clone, Copy, PartialEq)]
struct StepParams {
    time_step_s: f64,
    stiffness_n_per_m: f64,
    stiffness_n_m_per_rad: f64,
    max_step_m: f64,
    max_step_rad: f64,
}

/// The quasi-static simulator.
#[derive(Debug, Clone)]
pub struct Simulator {
    bodies: Bodies,
    params: StepParams,
    world_from_object: Pose2,
    world_from_tip: Pose2,
    world_from_flange: Pose2,
    flange_target: Pose2,
    window: ModeWindow,
    ft: FtSensorModel,
    report: TickReport,
    /// Steps whose solution failed the physics check since the start.
    rejected_steps: u64,
}

/// `a` wrapped into `[−π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    (a + PI).rem_euclid(TAU) - PI
}

/// Displacement of the material point at `r` (from the body origin) under `δq = [δx, δy, δθ]`.
fn point_displacement(dq: &[f64], r: &Vector2<f64>) -> Vector2<f64> {
    match dq {
        [dx, dy, dtheta] => Vector2::new(dx - dtheta * r.y, dy + dtheta * r.x),
        _ => Vector2::zeros(),
    }
}

/// `p` displaced by the world-frame `δq = [δx, δy, δθ]` of a step.
fn advanced(p: &Pose2, dq: &[f64]) -> Pose2 {
    match dq {
        [dx, dy, dtheta] => Pose2::new(p.theta + dtheta, p.translation + Vector2::new(*dx, *dy)),
        _ => *p,
    }
}

/// Moves `from` toward `to` by at most `max_step_m` and `max_step_rad`.
fn move_toward(from: &Pose2, to: &Pose2, max_step_m: f64, max_step_rad: f64) -> Pose2 {
    let mut d = to.translation - from.translation;
    let distance = d.norm();
    if distance > max_step_m {
        d *= max_step_m / distance;
    }
    let dtheta = wrap_angle(to.theta - from.theta).clamp(-max_step_rad, max_step_rad);
    Pose2::new(from.theta + dtheta, from.translation + d)
}

impl Simulator {
    /// A simulator of `world` in its initial state: object and hand at their initial poses,
    /// the flange on the tip (the spring relaxed), the flange target the flange itself.
    ///
    /// # Errors
    ///
    /// [`SimError::InvalidWorld`] if the world does not validate.
    pub fn new(world: &SimWorld) -> Result<Self, SimError> {
        world
            .validate()
            .map_err(|e| SimError::InvalidWorld(e.to_string()))?;
        let h = world.time_step_s;
        let hand = &world.hand;
        let pose = |p: &sg_config::Pose2| Pose2::new(p.theta_rad, Vector2::new(p.x_m, p.y_m));
        let world_from_object = pose(&world.object.initial_world_from_object);
        let world_from_tip = pose(&hand.initial_world_from_hand);
        let mut sim = Self {
            bodies: Bodies::from_world(world),
            params: StepParams {
                time_step_s: h,
                stiffness_n_per_m: hand.stiffness_n_per_m,
                stiffness_n_m_per_rad: hand.stiffness_n_m_per_rad,
                max_step_m: hand.max_speed_m_per_s * h,
                max_step_rad: hand.max_angular_speed_rad_per_s * h,
            },
            world_from_object,
            world_from_tip,
            world_from_flange: world_from_tip,
            flange_target: world_from_tip,
            window: ModeWindow::new(),
            ft: FtSensorModel::new(&world.ft_sensor),
            report: TickReport {
                tick: 0,
                world_from_object,
                world_from_tip,
                world_from_flange: world_from_tip,
                world_from_flange_target: world_from_tip,
                flange_twist_in_world: [0.0; 3],
                contacts: Vec::new(),
                solver_status: SolverStatus::Solved,
                spring_wrench_in_flange: [0.0; 3],
                ft: FtReading {
                    force_n_in_tool: [0.0; 3],
                    torque_n_m_in_tool: [0.0; 3],
                },
                rejection: None,
            },
            rejected_steps: 0,
        };
        sim.report = sim.initial_report();
        Ok(sim)
    }

    /// The report of the current tick (after the latest step, or the initial state).
    pub fn report(&self) -> &TickReport {
        &self.report
    }

    /// Steps taken so far.
    pub fn tick(&self) -> u64 {
        self.report.tick
    }

    /// Steps whose QP solution failed the physics check (not applied) since the start.
    pub fn rejected_steps(&self) -> u64 {
        self.rejected_steps
    }

    /// The simulation time step (s).
    pub fn time_step_s(&self) -> f64 {
        self.params.time_step_s
    }

    /// `world_from_flange` now.
    pub fn world_from_flange(&self) -> Pose2 {
        self.world_from_flange
    }

    /// The pose the flange moves toward.
    pub fn flange_target(&self) -> Pose2 {
        self.flange_target
    }

    /// Sets the pose the flange moves toward (from the next step on).
    ///
    /// # Errors
    ///
    /// [`NonFiniteTarget`] for a NaN or infinite pose: it is refused and the flange holds.
    pub fn set_flange_target(&mut self, world_from_target: Pose2) -> Result<(), NonFiniteTarget> {
        if world_from_target.is_finite() {
            self.flange_target = world_from_target;
            Ok(())
        } else {
            self.hold_flange();
            Err(NonFiniteTarget)
        }
    }

    /// Holds the flange where it is.
    pub fn hold_flange(&mut self) {
        self.flange_target = self.world_from_flange;
    }

    /// The bodies being simulated.
    pub fn bodies(&self) -> &Bodies {
        &self.bodies
    }

    /// Advances one tick and returns its report.
    pub fn step(&mut self) -> &TickReport {
        let h = self.params.time_step_s;
        let flange_before = self.world_from_flange;
        self.world_from_flange = move_toward(
            &flange_before,
            &self.flange_target,
            self.params.max_step_m,
            self.params.max_step_rad,
        );
        let flange = self.world_from_flange;
        let flange_twist_in_world = [
            (flange.translation.x - flange_before.translation.x) / h,
            (flange.translation.y - flange_before.translation.y) / h,
            wrap_angle(flange.theta - flange_before.theta) / h,
        ];
        let tick = self.report.tick + 1;
        let contacts =
            contact::candidates(&self.bodies, &self.world_from_object, &self.world_from_tip);
        let problem = self.problem(&contacts);
        let mut rejection = None;
        let (reports, status) = match qp::solve(&problem) {
            Ok(solution) => match self.check(&contacts, &problem, &solution, &flange_before) {
                Ok(()) => {
                    let reports = self.apply(&contacts, &solution.x, &solution.duals, tick);
                    let status = match solution.quality {
                        QpQuality::Solved => SolverStatus::Solved,
                        QpQuality::AlmostSolved => SolverStatus::AlmostSolved,
                    };
                    (reports, status)
                }
                Err(why) => {
                    self.rejected_steps += 1;
                    rejection = Some(why);
                    (self.unloaded(&contacts), SolverStatus::Failed)
                }
            },
            Err(_) => (self.unloaded(&contacts), SolverStatus::Failed),
        };
        let spring = self.spring_wrench_in_flange();
        self.report = TickReport {
            tick,
            world_from_object: self.world_from_object,
            world_from_tip: self.world_from_tip,
            world_from_flange: flange,
            world_from_flange_target: self.flange_target,
            flange_twist_in_world,
            contacts: reports,
            solver_status: status,
            spring_wrench_in_flange: spring,
            ft: self.ft.measure(spring),
            rejection,
        };
        &self.report
    }

    /// The physics check of a step's solution ([`crate::step_check`]), before it is applied.
    fn check(
        &self,
        contacts: &[ContactGeometry],
        problem: &StepProblem,
        solution: &StepSolution,
        flange_before: &Pose2,
    ) -> Result<(), Implausible> {
        step_check::kkt(problem, solution)?;
        let (dq_object, dq_tip) = solution.x.split_at(3);
        let object = &self.bodies.object;
        let weight_n = object.mass_kg.unwrap_or(0.0) * self.bodies.gravity_m_per_s2;
        let flange = self.world_from_flange;
        let tip = self.world_from_tip;
        let new_object = advanced(&self.world_from_object, dq_object);
        let new_tip = advanced(&tip, dq_tip);
        let deflection_m = (flange.translation - tip.translation).norm();
        let deflection_after_m = (flange.translation - new_tip.translation).norm();
        let bounds = StepBounds::new(&StepLoad {
            flange_step_m: (flange.translation - flange_before.translation).norm(),
            flange_step_rad: wrap_angle(flange.theta - flange_before.theta).abs(),
            deflection_m,
            deflection_rad: wrap_angle(flange.theta - tip.theta).abs(),
            spring_force_n: self.params.stiffness_n_per_m * deflection_m.max(deflection_after_m),
            weight_n,
            free_fall_m: weight_n / OBJECT_DAMPING_N_PER_M,
            object_radius_m: object.radius_m,
        });
        bounds.check_motion("object", dq_object)?;
        bounds.check_motion("tip", dq_tip)?;
        let mut duals = solution.duals.iter();
        let forces: Vec<(Vector2<f64>, Vector2<f64>)> = contacts
            .iter()
            .map(|c| {
                let mut force = Vector2::zeros();
                for g in Self::cone_edges(c) {
                    force += g * duals.next().copied().unwrap_or(0.0);
                }
                (c.normal_into_object, force)
            })
            .collect();
        bounds.check_forces(forces.into_iter())?;
        let after = contact::candidates(&self.bodies, &new_object, &new_tip);
        step_check::check_penetration(after.iter().enumerate().map(|(i, c)| {
            // The pair's gap before the step, a candidate or not (a pair already deeper than
            // the candidate window was not the step's doing).
            let before = contacts
                .iter()
                .find(|b| b.feature == c.feature)
                .copied()
                .or_else(|| {
                    contact::evaluate(
                        &self.bodies,
                        c.feature,
                        &self.world_from_object,
                        &self.world_from_tip,
                    )
                })
                .map(|b| b.gap_m);
            (i, c.gap_m, before)
        }))
    }

    /// The tick-0 report: the contacts of the initial state, unloaded.
    fn initial_report(&mut self) -> TickReport {
        let contacts =
            contact::candidates(&self.bodies, &self.world_from_object, &self.world_from_tip);
        let spring = self.spring_wrench_in_flange();
        TickReport {
            tick: 0,
            world_from_object: self.world_from_object,
            world_from_tip: self.world_from_tip,
            world_from_flange: self.world_from_flange,
            world_from_flange_target: self.flange_target,
            flange_twist_in_world: [0.0; 3],
            contacts: self.unloaded(&contacts),
            solver_status: SolverStatus::Solved,
            spring_wrench_in_flange: spring,
            ft: self.ft.measure(spring),
            rejection: None,
        }
    }

    /// The spring wrench `K (q_f − q_t)` (the force the robot applies), in the flange frame.
    fn spring_wrench_in_flange(&self) -> [f64; 3] {
        let f = self.world_from_flange;
        let t = self.world_from_tip;
        let force_in_world = (f.translation - t.translation) * self.params.stiffness_n_per_m;
        let force_in_flange = f.rotation().inverse() * force_in_world;
        let torque = self.params.stiffness_n_m_per_rad * wrap_angle(f.theta - t.theta);
        [force_in_flange.x, force_in_flange.y, torque]
    }

    /// The friction-cone edges of a contact: `n ± μ t`, or `n` alone without friction.
    fn cone_edges(c: &ContactGeometry) -> Vec<Vector2<f64>> {
        let (n, t) = (c.normal_into_object, c.tangent());
        if c.mu > 0.0 {
            vec![n + t * c.mu, n - t * c.mu]
        } else {
            vec![n]
        }
    }

    /// The QP of this tick for the given contacts (see the module docs).
    fn problem(&self, contacts: &[ContactGeometry]) -> StepProblem {
        let o = &self.bodies.object;
        let k = OBJECT_DAMPING_N_PER_M;
        let rho = o.radius_m.max(1e-3);
        let (kt, kr) = (
            self.params.stiffness_n_per_m,
            self.params.stiffness_n_m_per_rad,
        );
        let mut c = [0.0; VARIABLES];
        if let Some(m) = o.mass_kg {
            let mg = m * self.bodies.gravity_m_per_s2;
            let com = self.world_from_object.rotation() * o.com_in_object_m;
            c[1] = mg;
            c[2] = mg * com.x;
        }
        let (tip, flange) = (&self.world_from_tip, &self.world_from_flange);
        c[3] = kt * (tip.translation.x - flange.translation.x);
        c[4] = kt * (tip.translation.y - flange.translation.y);
        c[5] = kr * wrap_angle(tip.theta - flange.theta);
        let mut rows = Vec::with_capacity(2 * contacts.len());
        for contact in contacts {
            let r_object = contact.p_world_object - self.world_from_object.translation;
            let r_tip = contact.p_world_other - tip.translation;
            let on_hand = !contact.feature.is_environment();
            for g in Self::cone_edges(contact) {
                let object_row = contact_screw(&r_object, &g);
                let mut coefficients = [0.0; VARIABLES];
                coefficients[..3].copy_from_slice(object_row.as_slice());
                if on_hand {
                    let tip_row = contact_screw(&r_tip, &g);
                    for (a, b) in coefficients[3..].iter_mut().zip(tip_row.iter()) {
                        *a = -b;
                    }
                }
                rows.push(ConstraintRow {
                    coefficients,
                    offset: contact.gap_m,
                });
            }
        }
        StepProblem {
            p_diagonal: [k, k, k * rho * rho, kt, kt, kr],
            c,
            rows,
        }
    }

    /// Applies a solution: moves object and tip, measures every contact, records the window.
    fn apply(
        &mut self,
        contacts: &[ContactGeometry],
        x: &[f64; VARIABLES],
        duals: &[f64],
        tick: u64,
    ) -> Vec<ContactReport> {
        let h = self.params.time_step_s;
        let (dq_object, dq_tip) = x.split_at(3);
        let before_object = self.world_from_object;
        let before_tip = self.world_from_tip;
        self.world_from_object = advanced(&before_object, dq_object);
        self.world_from_tip = advanced(&before_tip, dq_tip);

        let mut samples = Vec::with_capacity(contacts.len());
        let mut measured = Vec::with_capacity(contacts.len());
        let mut duals = duals.iter();
        for contact in contacts {
            let (n, t) = (contact.normal_into_object, contact.tangent());
            let mut force = Vector2::zeros();
            for g in Self::cone_edges(contact) {
                force += g * duals.next().copied().unwrap_or(0.0);
            }
            let mut relative = point_displacement(
                dq_object,
                &(contact.p_world_object - before_object.translation),
            );
            if !contact.feature.is_environment() {
                relative -=
                    point_displacement(dq_tip, &(contact.p_world_other - before_tip.translation));
            }
            let sample = TickSample {
                slip_velocity_m_s: t.dot(&relative) / h,
                normal_velocity_m_s: n.dot(&relative) / h,
                normal_force_n: n.dot(&force),
            };
            samples.push((contact.feature, sample));
            let after = contact::evaluate(
                &self.bodies,
                contact.feature,
                &self.world_from_object,
                &self.world_from_tip,
            )
            .unwrap_or(*contact);
            measured.push((after, sample, t.dot(&force)));
        }
        self.window.record(tick, &samples);
        measured
            .into_iter()
            .map(|(after, sample, tangential)| {
                let verdict = self.window.classify(&after.feature, after.gap_m);
                ContactReport {
                    feature: after.feature,
                    p_world_contact: after.p_world_object,
                    normal_into_object: after.normal_into_object,
                    normal_force_n: sample.normal_force_n,
                    tangential_force_n: tangential,
                    gap_m: after.gap_m,
                    slip_velocity_m_s: sample.slip_velocity_m_s,
                    window_slip_velocity_m_s: verdict.mean_slip_velocity_m_s,
                    letter: verdict.letter,
                }
            })
            .collect()
    }

    /// Contacts reported without forces or motion (tick 0, a failed solve).
    fn unloaded(&self, contacts: &[ContactGeometry]) -> Vec<ContactReport> {
        contacts
            .iter()
            .map(|c| {
                let verdict = self.window.classify(&c.feature, c.gap_m);
                ContactReport {
                    feature: c.feature,
                    p_world_contact: c.p_world_object,
                    normal_into_object: c.normal_into_object,
                    normal_force_n: 0.0,
                    tangential_force_n: 0.0,
                    gap_m: c.gap_m,
                    slip_velocity_m_s: 0.0,
                    window_slip_velocity_m_s: verdict.mean_slip_velocity_m_s,
                    letter: verdict.letter,
                }
            })
            .collect()
    }
}
