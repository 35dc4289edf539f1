//! [`HfvcExecutor`]: the pure law plus state machine of one servo tick, no IPC (ARCHITECTURE
//! §3-§4, RUNTIME §B.1-§B.2). `tick(inputs, now_ns)` takes the newest `ArmState`, `FtSample`
//! and action and returns the one `ArmCommand` that answers the state, plus the status.
//!
//! States (`sg_msgs::ExecutorState`):
//!
//! ```text
//! Idle     not armed: Hold at the measured pose
//! Running  armed, valid action: the admittance target (Servo)
//! Holding  armed, no valid action:
//!            ActionExpired   the grasp is kept: zero velocity on the velocity axes, the last
//!                            action's force set-points on the force axes, admittance running
//!                            (Servo), for executor.hold_grace_s; then the set-points ramp to
//!                            zero over executor.hold_force_ramp_s and HoldTimeout latches
//!            InputGap        an input is stale but younger than timeouts.input_gap_hold_s:
//!                            Hold at the measured pose, admittance kept; resumes by itself
//!            NoAction, ActionRejected, DriverIdle, ShuttingDown
//!                            frozen: Hold at the measured pose, admittance state reset
//! Fault    a check failed: latched, cleared only by arm() / disarm(); the reaction
//!          (FaultReaction) makes the arm safer:
//!            Relieve         a wrench over its limit: compliant toward zero wrench (Servo, at
//!                            executor.relief speeds) until every component is below
//!                            relief.release_fraction of its limit
//!            HoldPosition    Hold at the measured pose (or the last valid one)
//! ```
//!
//! The reaction of every fault code (a wrench over the limit while another fault is latched is
//! relieved too, whenever the inputs can be trusted):
//!
//! | fault code | reaction |
//! |---|---|
//! | `WrenchLimit` | Relieve, then HoldPosition |
//! | `InvalidArmState`, `SequenceRegression` | HoldPosition at the last valid pose |
//! | `InvalidFtSample`, `StaleFtSample`, `FtSensorStatus` | HoldPosition (no force is known, so none is relieved; the arm's position keeps the grasp) |
//! | `StaleArmState` | HoldPosition at the last valid pose |
//! | `DriverFault` | HoldPosition (the controller has stopped the arm) |
//! | `IncrementLimit`, `Workspace` | HoldPosition (the unsafe target is never sent) |
//! | `HoldTimeout` | HoldPosition (the forces have already ramped to zero) |
//!
//! Every check runs before anything is sent, and the only poses ever sent are a validated
//! measurement or a target that passed the workspace and increment checks.

#![deny(
    clippy::indexing_slicing,
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used
)]

use nalgebra::Isometry3;
use sg_config::{Executor, RobotSetup, seconds_to_ns};
use sg_geometry::{PlaneError, Pose2, TaskPlane, ToolPose};
use sg_msgs::{
    ArmCommand, ArmState, CommandKind, DriverStatus, ExecutorState, FAULT_COUNT_SLOTS, FaultCode,
    FaultReaction, FtSample, HfvcAction, HoldReason,
};

use crate::action::{ActionContent, ActionIntake, ActionStatus, Offered, SetPointLimits};
use crate::admittance::{self, AxisState, SetPoints};
use crate::gains::ScaledGains;
use crate::planar::{self, PlanarMeasurement};
use crate::relief::{Relief, WrenchLevel};
use crate::safety::{self, SafetyLimits, SeqWatch};

/// The inputs of one tick: the newest sample of each topic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickInputs {
    /// The newest arm state: the one this tick answers.
    pub arm: ArmState,
    /// The newest FT sample (`None` before the first: a stale-FT fault when armed).
    pub ft: Option<FtSample>,
    /// The newest action sample received (`None` before the first). The executor tells a new
    /// sample from the last one by `seq` and `stamp_ns`.
    pub action: Option<HfvcAction>,
}

/// The executor's state as `ExecutorStatus` reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StatusReport {
    /// Idle, Running, Holding or Fault.
    pub state: ExecutorState,
    /// The latched fault; `Some` exactly in `Fault`.
    pub fault: Option<FaultCode>,
    /// What the executor does about the fault; `Some` exactly in `Fault`.
    pub fault_reaction: Option<FaultReaction>,
    /// Why it holds; `Some` exactly in `Holding`.
    pub hold_reason: Option<HoldReason>,
    /// `seq` of the action in use (0 when none).
    pub action_seq: u64,
    /// Actions rejected since start.
    pub rejected_action_count: u64,
    /// Faults latched since start, per code (`fault_counts[code]`).
    pub fault_counts: [u32; FAULT_COUNT_SLOTS],
}

/// What the law computed on a tick where it ran.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawReport {
    /// Commanded body twist of the hand `[vx, vy, ω]` (hand frame; m/s, rad/s).
    pub body_twist_in_hand: [f64; 3],
    /// Force set-points used this tick (`η_af`, after the hold ramp; scaled, N).
    pub force_setpoint: [f64; 2],
    /// Target hand pose in the plane.
    pub target_in_plane: Pose2,
    /// Measured hand pose in the plane.
    pub measured_in_plane: Pose2,
}

/// The result of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput {
    /// The command answering `inputs.arm` (`answers_state_seq = arm.seq`); always valid.
    /// `None` only when no valid arm state has ever been seen: then no pose is known that
    /// could be sent.
    pub command: Option<ArmCommand>,
    /// State, fault, hold reason and counters after this tick.
    pub status: StatusReport,
    /// The fault latched by this very tick, if any.
    pub new_fault: Option<FaultCode>,
    /// What the law (or the relief) computed, on ticks where it ran.
    pub law: Option<LawReport>,
}

/// Why an executor cannot be built from a setup.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ExecutorError {
    /// The setup's task plane is malformed.
    #[error("invalid task plane: {0}")]
    TaskPlane(#[from] PlaneError),
}

/// The admittance state and the action content it belongs to.
#[derive(Debug, Clone, Copy)]
struct LawMemory {
    content: Option<ActionContent>,
    gains: Option<ScaledGains>,
    state: AxisState,
}

impl LawMemory {
    fn at_rest() -> Self {
        Self {
            content: None,
            gains: None,
            state: AxisState::at_rest(),
        }
    }
}

/// How a tick ends when the arm holds position.
#[derive(Debug, Clone, Copy)]
enum Frozen {
    Idle,
    Hold(HoldReason),
}

/// A latched fault and what is being done about it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Latched {
    code: FaultCode,
    reaction: FaultReaction,
}

/// The hold timing: grace, then the force ramp (ns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct HoldTiming {
    grace_ns: u64,
    ramp_ns: u64,
}

impl HoldTiming {
    /// The force scale `elapsed_ns` into a hold: 1 during the grace, falling linearly to 0 over
    /// the ramp; `None` once the ramp is over (the hold has timed out).
    fn force_scale(&self, elapsed_ns: u64) -> Option<f64> {
        if elapsed_ns < self.grace_ns {
            return Some(1.0);
        }
        let into_ramp = elapsed_ns - self.grace_ns;
        (into_ramp < self.ramp_ns).then(|| ramp_down(into_ramp, self.ramp_ns))
    }
}

/// The HFVC executor: law, limits and state machine. See the module docs.
#[derive(Debug, Clone)]
pub struct HfvcExecutor {
    plane: TaskPlane,
    limits: SafetyLimits,
    gains: Executor,
    relief: Relief,
    dt_s: f64,
    hold: HoldTiming,
    /// `timeouts.input_gap_hold_s` (ns): `None` is strict.
    input_gap_ns: Option<u64>,
    armed: bool,
    fault: Option<Latched>,
    fault_counts: [u32; FAULT_COUNT_SLOTS],
    shutting_down: bool,
    intake: ActionIntake,
    seqs: SeqWatch,
    law: LawMemory,
    held_hand_from_tool: Option<Isometry3<f64>>,
    last_valid_pose: Option<ToolPose>,
    hold_since_ns: Option<u64>,
    command_seq: u64,
    last_status: StatusReport,
}

impl HfvcExecutor {
    /// An idle (not armed) executor for `setup`.
    ///
    /// # Errors
    ///
    /// [`ExecutorError::TaskPlane`] when the setup's plane axes are not unit and orthogonal.
    pub fn new(setup: &RobotSetup) -> Result<Self, ExecutorError> {
        let p = &setup.task_plane;
        let plane = TaskPlane::from_axes(p.origin_in_base_m, p.x_axis_in_base, p.y_axis_in_base)?;
        let limits = SafetyLimits::of_setup(setup);
        let [fx, fy, _] = limits.max_force_in_tool_n;
        let [_, _, tz] = limits.max_torque_in_tool_n_m;
        Ok(Self {
            plane,
            limits,
            gains: setup.executor.clone(),
            relief: Relief::of_setup(setup),
            dt_s: setup.rates.servo_period_s(),
            hold: HoldTiming {
                grace_ns: seconds_to_ns(setup.executor.hold_grace_s),
                ramp_ns: seconds_to_ns(setup.executor.hold_force_ramp_s),
            },
            input_gap_ns: setup.timeouts.input_gap_hold_s.map(seconds_to_ns),
            armed: false,
            fault: None,
            fault_counts: [0; FAULT_COUNT_SLOTS],
            shutting_down: false,
            intake: ActionIntake::new(SetPointLimits {
                max_force_n: [fx, fy],
                max_torque_n_m: tz,
            }),
            seqs: SeqWatch::default(),
            law: LawMemory::at_rest(),
            held_hand_from_tool: None,
            last_valid_pose: None,
            hold_since_ns: None,
            command_seq: 0,
            last_status: StatusReport {
                state: ExecutorState::Idle,
                fault: None,
                fault_reaction: None,
                hold_reason: None,
                action_seq: 0,
                rejected_action_count: 0,
                fault_counts: [0; FAULT_COUNT_SLOTS],
            },
        })
    }

    /// Arms (or re-arms after a fault): clears the latched fault and starts from rest; the
    /// out-of-plane residual is captured on the next tick. A no-op when already armed without
    /// a fault (re-arming a running executor must not jolt it). Returns whether anything
    /// changed.
    pub fn arm(&mut self) -> bool {
        if self.armed && self.fault.is_none() {
            return false;
        }
        self.armed = true;
        self.reset_motion();
        self.last_status = self.provisional_status();
        true
    }

    /// Disarms: not armed, fault cleared, Idle.
    pub fn disarm(&mut self) {
        self.armed = false;
        self.reset_motion();
        self.last_status = self.provisional_status();
    }

    /// From now on answer every state with Hold at the measured pose (`ShuttingDown`), before
    /// the service sends its final Stop. A latched fault keeps its reaction (a relief goes on).
    pub fn begin_shutdown(&mut self) {
        self.shutting_down = true;
        if self.fault.is_none() {
            self.last_status = StatusReport {
                state: ExecutorState::Holding,
                hold_reason: Some(HoldReason::ShuttingDown),
                action_seq: 0,
                ..self.report_base()
            };
        }
    }

    /// Whether the executor is armed.
    #[must_use]
    pub fn is_armed(&self) -> bool {
        self.armed
    }

    /// The latched fault.
    #[must_use]
    pub fn fault(&self) -> Option<FaultCode> {
        self.fault.map(|f| f.code)
    }

    /// The status after the last tick (or after the last `arm` / `disarm`).
    #[must_use]
    pub fn status(&self) -> StatusReport {
        self.last_status
    }

    /// Whether a valid action has ever arrived.
    #[must_use]
    pub fn has_valid_action(&self) -> bool {
        self.intake.has_valid()
    }

    /// Offers an action sample that arrived at `now_ns` without ticking (the service does this
    /// for every received sample, so the rejection count is exact even between states, and it
    /// logs the reason of a rejection).
    pub fn offer_action(&mut self, action: &HfvcAction, now_ns: u64) -> Offered {
        self.intake.offer(action, now_ns)
    }

    /// A Stop command at the last valid measured pose (`None` if none was ever seen).
    pub fn stop_command(&mut self, answers_state_seq: u64, now_ns: u64) -> Option<ArmCommand> {
        let pose = self.last_valid_pose?;
        Some(self.command(CommandKind::Stop, &pose, answers_state_seq, now_ns))
    }

    /// One servo tick at `now_ns` (the clock of every `stamp_ns`). Never panics, never
    /// allocates.
    pub fn tick(&mut self, inputs: &TickInputs, now_ns: u64) -> TickOutput {
        if let Some(action) = &inputs.action {
            self.intake.offer(action, now_ns);
        }
        let arm = &inputs.arm;
        if arm.validate().is_ok() {
            self.last_valid_pose = Some(planar::tool_pose_of(arm));
        }
        let checked = safety::check_inputs(
            &self.limits,
            &mut self.seqs,
            arm,
            inputs.ft.as_ref(),
            now_ns,
        );
        let tick = Tick {
            inputs,
            checked,
            now_ns,
        };

        if !self.armed {
            let frozen = if self.shutting_down {
                Frozen::Hold(HoldReason::ShuttingDown)
            } else {
                Frozen::Idle
            };
            return self.freeze(frozen, &tick, true);
        }
        if self.fault.is_some() {
            return self.fault_tick(&tick, None);
        }
        let driver = match checked {
            Ok(driver) => driver,
            Err(code) if self.within_input_gap(code, inputs, now_ns) => {
                return self.freeze(Frozen::Hold(HoldReason::InputGap), &tick, false);
            }
            Err(code) => return self.latch(code, &tick),
        };
        if self.shutting_down {
            return self.freeze(Frozen::Hold(HoldReason::ShuttingDown), &tick, true);
        }
        if driver == DriverStatus::Idle {
            return self.freeze(Frozen::Hold(HoldReason::DriverIdle), &tick, true);
        }
        // Checked above: the FT sample is present and valid.
        let Some(ft) = inputs.ft.as_ref() else {
            return self.latch(FaultCode::StaleFtSample, &tick);
        };
        let measured = PlanarMeasurement::new(&self.plane, arm, ft);
        let hand_from_tool = *self
            .held_hand_from_tool
            .get_or_insert(measured.hand_from_tool);

        let (action, set_points, hold) = match self.intake.status(now_ns) {
            ActionStatus::NoAction => {
                return self.freeze(Frozen::Hold(HoldReason::NoAction), &tick, true);
            }
            ActionStatus::Rejected => {
                return self.freeze(Frozen::Hold(HoldReason::ActionRejected), &tick, true);
            }
            ActionStatus::Valid(a) => (*a, SetPoints::of_action(a), None),
            ActionStatus::Expired(a) => {
                let since = *self.hold_since_ns.get_or_insert(now_ns);
                let Some(scale) = self.hold.force_scale(now_ns.saturating_sub(since)) else {
                    return self.latch(FaultCode::HoldTimeout, &tick);
                };
                (
                    *a,
                    SetPoints::holding(a, scale),
                    Some(HoldReason::ActionExpired),
                )
            }
        };
        if hold.is_none() {
            self.hold_since_ns = None;
        }
        self.run_law(
            &action,
            &set_points,
            hold,
            &measured,
            &hand_from_tool,
            &tick,
        )
    }

    /// Whether a failed input check is a stale input the setup tolerates for now
    /// (`timeouts.input_gap_hold_s`): the newest arm state and FT sample are both valid, and
    /// neither is older than the gap bound.
    fn within_input_gap(&self, code: FaultCode, inputs: &TickInputs, now_ns: u64) -> bool {
        let Some(gap_ns) = self.input_gap_ns else {
            return false;
        };
        if !matches!(code, FaultCode::StaleArmState | FaultCode::StaleFtSample) {
            return false;
        }
        let young = |stamp_ns: u64| now_ns.saturating_sub(stamp_ns) <= gap_ns;
        young(inputs.arm.stamp_ns) && inputs.ft.is_some_and(|ft| young(ft.stamp_ns))
    }

    /// Runs the admittance for `action` and sends its target, after the target checks.
    fn run_law(
        &mut self,
        action: &HfvcAction,
        set_points: &SetPoints,
        hold: Option<HoldReason>,
        measured: &PlanarMeasurement,
        hand_from_tool: &Isometry3<f64>,
        tick: &Tick<'_>,
    ) -> TickOutput {
        let Some(content) = ActionContent::of(action) else {
            return self.freeze(Frozen::Hold(HoldReason::ActionRejected), tick, true);
        };
        let gains = match (self.law.content, self.law.gains) {
            (Some(current), Some(gains)) if current == content => gains,
            _ => {
                let gains = ScaledGains::new(&self.gains, content.frame.lever_arm_m());
                self.law.state.switch_frame(&content.frame);
                self.law.content = Some(content);
                self.law.gains = Some(gains);
                gains
            }
        };
        let frame = content.frame;
        let wrench = frame.scale_wrench(&measured.wrench_in_hand);
        let twist = match admittance::step(
            &frame,
            &gains,
            &mut self.law.state,
            set_points,
            &wrench,
            self.dt_s,
        ) {
            Ok(t) => t,
            // A degenerate system is not a safety fault: nothing unsafe was measured or sent.
            Err(_) => {
                return self.freeze(Frozen::Hold(HoldReason::ActionRejected), tick, true);
            }
        };
        let target_in_plane = planar::advance(&measured.plane_from_hand, &twist, self.dt_s);
        let target = self.plane.lift(&target_in_plane, hand_from_tool);
        if let Err(code) = self.limits.check_target(&measured.base_from_tool, &target) {
            return self.latch(code, tick);
        }
        let command = self.command(
            CommandKind::Servo,
            &ToolPose::from_isometry(&target),
            tick.inputs.arm.seq,
            tick.now_ns,
        );
        if command.validate().is_err() {
            return self.latch(FaultCode::IncrementLimit, tick);
        }
        let status = StatusReport {
            state: if hold.is_some() {
                ExecutorState::Holding
            } else {
                ExecutorState::Running
            },
            hold_reason: hold,
            action_seq: action.seq,
            ..self.report_base()
        };
        self.last_status = status;
        TickOutput {
            command: Some(command),
            status,
            new_fault: None,
            law: Some(LawReport {
                body_twist_in_hand: [twist.x, twist.y, twist.z],
                force_setpoint: [set_points.force.x, set_points.force.y],
                target_in_plane,
                measured_in_plane: measured.plane_from_hand,
            }),
        }
    }

    /// Latches `code` (counted) and reacts to it on this very tick.
    fn latch(&mut self, code: FaultCode, tick: &Tick<'_>) -> TickOutput {
        let reaction = if code == FaultCode::WrenchLimit {
            FaultReaction::Relieve
        } else {
            FaultReaction::HoldPosition
        };
        self.fault = Some(Latched { code, reaction });
        if let Some(count) = self.fault_counts.get_mut(usize::from(code.as_u8())) {
            *count = count.saturating_add(1);
        }
        self.law = LawMemory::at_rest();
        self.fault_tick(tick, Some(code))
    }

    /// A tick with a fault latched: relieve a wrench over its limit while the inputs can be
    /// trusted, else hold position (module docs).
    fn fault_tick(&mut self, tick: &Tick<'_>, new_fault: Option<FaultCode>) -> TickOutput {
        let Some(mut latched) = self.fault else {
            return self.freeze(Frozen::Idle, tick, true);
        };
        let trusted = matches!(tick.checked, Ok(_) | Err(FaultCode::WrenchLimit));
        let mut command = None;
        let mut law = None;
        if let (true, Some(ft)) = (trusted, tick.inputs.ft.as_ref()) {
            latched.reaction = match (latched.reaction, self.relief.level(ft, &self.limits)) {
                (_, WrenchLevel::Over) => FaultReaction::Relieve,
                (_, WrenchLevel::Released) => FaultReaction::HoldPosition,
                (reaction, WrenchLevel::Loaded) => reaction,
            };
            if latched.reaction == FaultReaction::Relieve {
                (command, law) = self.relief_command(ft, tick).unzip();
            }
        }
        self.fault = Some(latched);
        let command = command.or_else(|| self.hold_command(tick));
        let status = StatusReport {
            state: ExecutorState::Fault,
            fault: Some(latched.code),
            fault_reaction: Some(latched.reaction),
            action_seq: 0,
            ..self.report_base()
        };
        self.last_status = status;
        TickOutput {
            command,
            status,
            new_fault,
            law,
        }
    }

    /// One relief step from the measured pose (`None` when the target fails its checks: then
    /// the arm holds position).
    fn relief_command(
        &mut self,
        ft: &FtSample,
        tick: &Tick<'_>,
    ) -> Option<(ArmCommand, LawReport)> {
        let measured = PlanarMeasurement::new(&self.plane, &tick.inputs.arm, ft);
        let hand_from_tool = self.held_hand_from_tool.unwrap_or(measured.hand_from_tool);
        let twist = self.relief.twist(&measured.wrench_in_hand);
        let target_in_plane = planar::advance(&measured.plane_from_hand, &twist, self.dt_s);
        let target = self.plane.lift(&target_in_plane, &hand_from_tool);
        self.limits
            .check_target(&measured.base_from_tool, &target)
            .ok()?;
        let command = self.command(
            CommandKind::Servo,
            &ToolPose::from_isometry(&target),
            tick.inputs.arm.seq,
            tick.now_ns,
        );
        command.validate().ok()?;
        Some((
            command,
            LawReport {
                body_twist_in_hand: [twist.x, twist.y, twist.z],
                force_setpoint: [0.0, 0.0],
                target_in_plane,
                measured_in_plane: measured.plane_from_hand,
            },
        ))
    }

    /// Hold at the last valid measured pose (this tick's, when it is valid); the admittance
    /// state is reset unless `keep_law` (a transient input gap resumes where it was).
    fn freeze(&mut self, frozen: Frozen, tick: &Tick<'_>, reset_law: bool) -> TickOutput {
        if reset_law {
            self.law = LawMemory::at_rest();
        }
        let (state, hold_reason) = match frozen {
            Frozen::Idle => (ExecutorState::Idle, None),
            Frozen::Hold(reason) => (ExecutorState::Holding, Some(reason)),
        };
        let status = StatusReport {
            state,
            hold_reason,
            action_seq: 0,
            ..self.report_base()
        };
        self.last_status = status;
        TickOutput {
            command: self.hold_command(tick),
            status,
            new_fault: None,
            law: None,
        }
    }

    /// A Hold at the last valid measured pose, answering this tick's state.
    fn hold_command(&mut self, tick: &Tick<'_>) -> Option<ArmCommand> {
        let pose = self.last_valid_pose?;
        Some(self.command(CommandKind::Hold, &pose, tick.inputs.arm.seq, tick.now_ns))
    }

    /// The counters and "nothing latched" of a status; callers set state, reason and action.
    fn report_base(&self) -> StatusReport {
        StatusReport {
            state: ExecutorState::Idle,
            fault: None,
            fault_reaction: None,
            hold_reason: None,
            action_seq: 0,
            rejected_action_count: self.intake.rejected_count(),
            fault_counts: self.fault_counts,
        }
    }

    fn command(
        &mut self,
        kind: CommandKind,
        pose: &ToolPose,
        answers_state_seq: u64,
        now_ns: u64,
    ) -> ArmCommand {
        self.command_seq = self.command_seq.wrapping_add(1);
        ArmCommand {
            seq: self.command_seq,
            stamp_ns: now_ns,
            answers_state_seq,
            target_position_m_in_base: pose.position_m_in_base,
            target_orientation_wxyz_in_base: pose.orientation_wxyz_in_base,
            kind: kind.as_u8(),
        }
    }

    fn reset_motion(&mut self) {
        self.fault = None;
        self.law = LawMemory::at_rest();
        self.held_hand_from_tool = None;
        self.hold_since_ns = None;
    }

    /// The status between an `arm` / `disarm` and the next tick.
    fn provisional_status(&self) -> StatusReport {
        let (state, hold_reason) = match (self.armed, self.intake.has_valid()) {
            (false, _) => (ExecutorState::Idle, None),
            (true, false) => (ExecutorState::Holding, Some(HoldReason::NoAction)),
            (true, true) => (ExecutorState::Running, None),
        };
        StatusReport {
            state,
            hold_reason,
            ..self.report_base()
        }
    }
}

/// One tick's inputs and the result of their checks.
struct Tick<'a> {
    inputs: &'a TickInputs,
    checked: Result<DriverStatus, FaultCode>,
    now_ns: u64,
}

/// The hold ramp: 1 at the start of the ramp, falling linearly to 0 at `ramp_ns` (0 at once
/// for a zero ramp).
fn ramp_down(elapsed_ns: u64, ramp_ns: u64) -> f64 {
    if elapsed_ns >= ramp_ns {
        0.0
    } else {
        1.0 - elapsed_ns as f64 / ramp_ns as f64
    }
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)] // tests may fail loudly
mod tests {
    use super::*;

    #[test]
    fn the_ramp_falls_linearly_to_zero() {
        assert_eq!(ramp_down(0, 200), 1.0);
        assert_eq!(ramp_down(50, 200), 0.75);
        assert_eq!(ramp_down(200, 200), 0.0);
        assert_eq!(ramp_down(10, 0), 0.0);
    }

    #[test]
    fn the_hold_keeps_full_force_for_the_grace_then_ramps_then_times_out() {
        let hold = HoldTiming {
            grace_ns: 5_000,
            ramp_ns: 1_000,
        };
        assert_eq!(hold.force_scale(0), Some(1.0));
        assert_eq!(hold.force_scale(4_999), Some(1.0));
        assert_eq!(hold.force_scale(5_000), Some(1.0));
        assert_eq!(hold.force_scale(5_250), Some(0.75));
        assert_eq!(hold.force_scale(5_999), Some(1.0 - 999.0 / 1000.0));
        assert_eq!(hold.force_scale(6_000), None);
        let no_ramp = HoldTiming {
            grace_ns: 5_000,
            ramp_ns: 0,
        };
        assert_eq!(no_ramp.force_scale(4_999), Some(1.0));
        assert_eq!(no_ramp.force_scale(5_000), None);
    }
}
