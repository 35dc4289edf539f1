//! [`ServoGate`]: the driver's last line of defence between the executor's `ArmCommand`s and the
//! robot, whatever any other process got wrong. Pure: it sees the measured pose, the newest command and the time, and
//! says what to write to the robot. The executor checks the same limits first; anything that
//! reaches the gate out of limits means a misbehaving process, so the gate stops the arm.
//!
//! Rules, each tick:
//! 1. The measured tool position outside the workspace box: stop, fault (latched).
//! 2. A new command (a `seq` not seen before) is refused when it fails `validate()` (NaN,
//!    not a unit quaternion, unknown kind), when its target lies outside the workspace box, or
//!    when it is farther from the measured pose than one step (`limits.max_translation_step_m`,
//!    `limits.max_rotation_step_rad`): stop, fault (latched until the driver restarts; the
//!    executor sees `DriverStatus::Fault` and latches its own fault).
//! 3. `Servo` and `Hold` commands are forwarded as set-points; `Stop` stops the arm until the
//!    next `Servo`/`Hold`.
//! 4. While servoing, no new valid command for longer than the command timeout (default 20 ms,
//!    judged by the command's `stamp_ns`, as the simulator does) stops the arm; a fresh valid
//!    command resumes.
//! 5. A robot that is not operational (protective or emergency stop, not running) stops the
//!    gate; after it recovers, only a fresh command moves the arm again.
//! 6. After [`ServoGate::shutdown`] the gate stops for good.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use sg_config::{Limits, RobotSetup, seconds_to_ns};
use sg_msgs::{ArmCommand, CommandKind, MsgError};

/// Why the gate refused a command or the measured pose (each latches a fault).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// The command failed `validate()`.
    #[error("invalid command: {0}")]
    InvalidCommand(MsgError),
    /// The command's target lies outside the workspace box.
    #[error("command target {value_m} m on axis {axis} is outside the workspace box")]
    TargetOutsideWorkspace {
        /// 0, 1, 2 for x, y, z of the base frame.
        axis: usize,
        /// The target's coordinate (m).
        value_m: f64,
    },
    /// The command's target is more than one step from the measured pose.
    #[error(
        "command step {translation_m} m / {rotation_rad} rad from the measured pose exceeds \
         the per-tick limit"
    )]
    StepTooLarge {
        /// Distance of the target from the measured position (m).
        translation_m: f64,
        /// Angle between the target and the measured orientation (rad).
        rotation_rad: f64,
    },
    /// The measured tool position lies outside the workspace box.
    #[error("measured tool position {value_m} m on axis {axis} is outside the workspace box")]
    MeasuredOutsideWorkspace {
        /// 0, 1, 2 for x, y, z of the base frame.
        axis: usize,
        /// The measured coordinate (m).
        value_m: f64,
    },
}

/// Why the gate is stopped (not latched: a fresh command resumes, except after shutdown).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCause {
    /// No new valid command within the command timeout while servoing.
    CommandTimeout,
    /// The executor sent a `Stop` command.
    StopCommand,
    /// The robot is not operational (safety stop, not running, program not running).
    RobotNotReady,
    /// The driver is shutting down.
    Shutdown,
}

/// The gate's state.
#[derive(Debug, Clone, PartialEq)]
pub enum GateState {
    /// No command yet: the program waits without moving.
    Idle,
    /// Forwarding set-points.
    Servoing,
    /// Stopped for a reason that a fresh command clears (except `Shutdown`).
    Stopped(StopCause),
    /// Stopped for good by a refusal.
    Faulted(Refusal),
}

/// What the program is told to do this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputMode {
    /// Wait without moving (nothing commanded yet).
    Idle,
    /// Servo toward the target.
    Servo,
    /// Stop the arm (decelerate) and stay stopped.
    Stop,
}

/// The gate's answer for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateOutput {
    /// What the program does.
    pub mode: OutputMode,
    /// The set-point `[x, y, z, rx, ry, rz]` in the base frame (m, rotation vector in rad): the
    /// newest accepted target (the first measured pose before any).
    pub target_pose: [f64; 6],
    /// Whether `target_pose` is a new set-point this tick (the program's command counter
    /// advances exactly then).
    pub new_set_point: bool,
}

/// Limits of the gate, from the setup's `[limits]` and `timeouts.driver_command_timeout_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct GateLimits {
    /// Largest translation of a target from the measured pose (m).
    pub max_translation_step_m: f64,
    /// Largest rotation of a target from the measured orientation (rad).
    pub max_rotation_step_rad: f64,
    /// Workspace box, lower corner, base frame (m).
    pub workspace_min_in_base_m: [f64; 3],
    /// Workspace box, upper corner, base frame (m).
    pub workspace_max_in_base_m: [f64; 3],
    /// Command timeout while servoing (ns).
    pub command_timeout_ns: u64,
}

impl GateLimits {
    /// The limits of a validated setup.
    #[must_use]
    pub fn of_setup(setup: &RobotSetup) -> Self {
        let Limits {
            max_translation_step_m,
            max_rotation_step_rad,
            workspace_min_in_base_m,
            workspace_max_in_base_m,
            ..
        } = setup.limits.clone();
        Self {
            max_translation_step_m,
            max_rotation_step_rad,
            workspace_min_in_base_m,
            workspace_max_in_base_m,
            command_timeout_ns: seconds_to_ns(setup.timeouts.driver_command_timeout_s),
        }
    }

    /// The first axis on which `p` leaves the box (or is NaN), with its coordinate.
    #[must_use]
    pub fn outside(&self, p: &[f64; 3]) -> Option<(usize, f64)> {
        let bounds = self
            .workspace_min_in_base_m
            .iter()
            .zip(&self.workspace_max_in_base_m);
        p.iter()
            .zip(bounds)
            .enumerate()
            .find_map(|(axis, (&v, (&lo, &hi)))| {
                // `!(lo..=hi).contains` also catches NaN.
                (!(lo..=hi).contains(&v)).then_some((axis, v))
            })
    }
}

/// The measured tool pose in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredPose {
    /// Tool position (m).
    pub position_m: [f64; 3],
    /// `base_from_tool`.
    pub orientation: UnitQuaternion<f64>,
}

impl MeasuredPose {
    /// From an RTDE pose `[x, y, z, rx, ry, rz]` (rotation vector).
    #[must_use]
    pub fn from_pose_vector(pose: &[f64; 6]) -> Self {
        let [x, y, z, rx, ry, rz] = *pose;
        Self {
            position_m: [x, y, z],
            orientation: UnitQuaternion::from_scaled_axis(Vector3::new(rx, ry, rz)),
        }
    }

    /// As an RTDE pose vector.
    #[must_use]
    pub fn pose_vector(&self) -> [f64; 6] {
        let r = self.orientation.scaled_axis();
        let [x, y, z] = self.position_m;
        [x, y, z, r.x, r.y, r.z]
    }
}

/// The gate. See the module docs for its rules.
#[derive(Debug, Clone)]
pub struct ServoGate {
    limits: GateLimits,
    state: GateState,
    target_pose: Option<[f64; 6]>,
    last_seen_seq: Option<u64>,
    last_accepted_stamp_ns: u64,
    refused_commands: u64,
}

impl ServoGate {
    /// A gate in [`GateState::Idle`].
    #[must_use]
    pub fn new(limits: GateLimits) -> Self {
        Self {
            limits,
            state: GateState::Idle,
            target_pose: None,
            last_seen_seq: None,
            last_accepted_stamp_ns: 0,
            refused_commands: 0,
        }
    }

    /// The state after the last tick.
    #[must_use]
    pub fn state(&self) -> &GateState {
        &self.state
    }

    /// Commands refused since start.
    #[must_use]
    pub fn refused_commands(&self) -> u64 {
        self.refused_commands
    }

    /// Stops the gate for good (Ctrl-C, SIGTERM, a lost link).
    pub fn shutdown(&mut self) {
        if !matches!(self.state, GateState::Faulted(_)) {
            self.state = GateState::Stopped(StopCause::Shutdown);
        }
    }

    /// One tick: `measured` is the newest measured pose, `robot_ready` whether the controller
    /// can move the arm under program control now, `command` the newest command received (the
    /// same one again when nothing new arrived), `now_ns` the driver's monotonic clock.
    pub fn tick(
        &mut self,
        measured: &MeasuredPose,
        robot_ready: bool,
        command: Option<&ArmCommand>,
        now_ns: u64,
    ) -> GateOutput {
        let measured_vector = measured.pose_vector();
        let mut new_set_point = false;
        let fresh = command.filter(|c| self.last_seen_seq != Some(c.seq));
        if let Some(c) = fresh {
            self.last_seen_seq = Some(c.seq);
        }
        let locked = matches!(
            self.state,
            GateState::Faulted(_) | GateState::Stopped(StopCause::Shutdown)
        );
        if !locked {
            if let Some((axis, value_m)) = self.limits.outside(&measured.position_m) {
                self.state =
                    GateState::Faulted(Refusal::MeasuredOutsideWorkspace { axis, value_m });
            } else if let Some(c) = fresh {
                match self.check(c, measured) {
                    Err(refusal) => {
                        self.refused_commands += 1;
                        self.state = GateState::Faulted(refusal);
                    }
                    Ok((kind, target)) => {
                        self.last_accepted_stamp_ns = c.stamp_ns;
                        match kind {
                            CommandKind::Stop => {
                                self.state = GateState::Stopped(StopCause::StopCommand);
                            }
                            CommandKind::Servo | CommandKind::Hold if robot_ready => {
                                self.target_pose = Some(target);
                                self.state = GateState::Servoing;
                                new_set_point = true;
                            }
                            CommandKind::Servo | CommandKind::Hold => {
                                self.state = GateState::Stopped(StopCause::RobotNotReady);
                            }
                        }
                    }
                }
            }
            if self.state == GateState::Servoing {
                if !robot_ready {
                    self.state = GateState::Stopped(StopCause::RobotNotReady);
                    new_set_point = false;
                } else if now_ns.saturating_sub(self.last_accepted_stamp_ns)
                    > self.limits.command_timeout_ns
                {
                    self.state = GateState::Stopped(StopCause::CommandTimeout);
                    new_set_point = false;
                }
            }
        }
        let mode = match self.state {
            GateState::Idle => OutputMode::Idle,
            GateState::Servoing => OutputMode::Servo,
            GateState::Stopped(_) | GateState::Faulted(_) => OutputMode::Stop,
        };
        GateOutput {
            mode,
            target_pose: *self.target_pose.get_or_insert(measured_vector),
            new_set_point,
        }
    }

    /// Validates a new command against the messages' rules, the box and the step limits.
    fn check(
        &self,
        c: &ArmCommand,
        measured: &MeasuredPose,
    ) -> Result<(CommandKind, [f64; 6]), Refusal> {
        c.validate().map_err(Refusal::InvalidCommand)?;
        let kind = c.kind().map_err(Refusal::InvalidCommand)?;
        if kind == CommandKind::Stop {
            return Ok((kind, measured.pose_vector()));
        }
        let p = c.target_position_m_in_base;
        if let Some((axis, value_m)) = self.limits.outside(&p) {
            return Err(Refusal::TargetOutsideWorkspace { axis, value_m });
        }
        let [w, x, y, z] = c.target_orientation_wxyz_in_base;
        let target = MeasuredPose {
            position_m: p,
            orientation: UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        };
        let translation_m = (Vector3::from(p) - Vector3::from(measured.position_m)).norm();
        let rotation_rad = measured.orientation.angle_to(&target.orientation);
        if translation_m > self.limits.max_translation_step_m
            || rotation_rad > self.limits.max_rotation_step_rad
        {
            return Err(Refusal::StepTooLarge {
                translation_m,
                rotation_rad,
            });
        }
        Ok((kind, target.pose_vector()))
    }
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn limits() -> GateLimits {
        GateLimits {
            max_translation_step_m: 0.005,
            max_rotation_step_rad: 0.05,
            workspace_min_in_base_m: [0.2, -0.3, 0.05],
            workspace_max_in_base_m: [0.8, 0.3, 0.6],
            command_timeout_ns: 20 * MS,
        }
    }

    fn measured() -> MeasuredPose {
        MeasuredPose::from_pose_vector(&[0.5, 0.0, 0.3, 3.0, 0.5, 0.0])
    }

    fn command(seq: u64, stamp_ns: u64, kind: CommandKind, dx: f64) -> ArmCommand {
        let m = measured();
        let q = m.orientation.quaternion();
        ArmCommand {
            seq,
            stamp_ns,
            answers_state_seq: seq,
            target_position_m_in_base: [m.position_m[0] + dx, m.position_m[1], m.position_m[2]],
            target_orientation_wxyz_in_base: [q.w, q.i, q.j, q.k],
            kind: kind.as_u8(),
        }
    }

    #[test]
    fn idle_until_the_first_command_then_servoes_to_its_target() {
        let mut gate = ServoGate::new(limits());
        let out = gate.tick(&measured(), true, None, 0);
        assert_eq!(out.mode, OutputMode::Idle);
        assert!(!out.new_set_point);
        let first_target = out.target_pose;
        let expected = measured().pose_vector();
        assert_eq!(
            first_target, expected,
            "before any command: the measured pose"
        );

        let c = command(1, 2 * MS, CommandKind::Servo, 0.001);
        let out = gate.tick(&measured(), true, Some(&c), 2 * MS);
        assert_eq!(out.mode, OutputMode::Servo);
        assert!(out.new_set_point);
        assert!((out.target_pose[0] - 0.501).abs() < 1e-15);
        // The same command again is no new set-point.
        let out = gate.tick(&measured(), true, Some(&c), 4 * MS);
        assert!(!out.new_set_point);
        assert_eq!(out.mode, OutputMode::Servo);
    }

    #[test]
    fn command_loss_stops_exactly_past_the_timeout_and_a_fresh_command_resumes() {
        let mut gate = ServoGate::new(limits());
        let c = command(1, 10 * MS, CommandKind::Servo, 0.0);
        gate.tick(&measured(), true, Some(&c), 10 * MS);
        // 20 ms after the stamp: still servoing; 1 ns later: stopped.
        let out = gate.tick(&measured(), true, Some(&c), 30 * MS);
        assert_eq!(out.mode, OutputMode::Servo);
        let out = gate.tick(&measured(), true, Some(&c), 30 * MS + 1);
        assert_eq!(out.mode, OutputMode::Stop);
        assert_eq!(gate.state(), &GateState::Stopped(StopCause::CommandTimeout));
        let c2 = command(2, 40 * MS, CommandKind::Hold, 0.0);
        let out = gate.tick(&measured(), true, Some(&c2), 40 * MS);
        assert_eq!(out.mode, OutputMode::Servo);
        assert!(out.new_set_point);
    }

    #[test]
    fn nan_and_oversized_steps_and_targets_outside_the_box_are_refused_and_latch() {
        type IsExpected = fn(&Refusal) -> bool;
        let cases: Vec<(ArmCommand, IsExpected)> = vec![
            (
                {
                    let mut c = command(1, 0, CommandKind::Servo, 0.0);
                    c.target_position_m_in_base[1] = f64::NAN;
                    c
                },
                |r| matches!(r, Refusal::InvalidCommand(_)),
            ),
            (
                {
                    let mut c = command(1, 0, CommandKind::Servo, 0.0);
                    c.kind = 9;
                    c
                },
                |r| matches!(r, Refusal::InvalidCommand(_)),
            ),
            (command(1, 0, CommandKind::Servo, 0.005_001), |r| {
                matches!(r, Refusal::StepTooLarge { .. })
            }),
            (command(1, 0, CommandKind::Servo, 0.301), |r| {
                matches!(r, Refusal::TargetOutsideWorkspace { axis: 0, .. })
            }),
        ];
        for (bad, is_expected) in cases {
            let mut gate = ServoGate::new(limits());
            let ok = command(7, 0, CommandKind::Servo, 0.0);
            gate.tick(&measured(), true, Some(&ok), 0);
            let out = gate.tick(&measured(), true, Some(&bad), MS);
            assert_eq!(out.mode, OutputMode::Stop);
            assert!(!out.new_set_point);
            match gate.state() {
                GateState::Faulted(r) => assert!(is_expected(r), "{r:?}"),
                other => panic!("expected a fault, got {other:?}"),
            }
            assert_eq!(gate.refused_commands(), 1);
            // Latched: a good command afterwards does not move the arm.
            let good = command(9, 2 * MS, CommandKind::Servo, 0.0);
            let out = gate.tick(&measured(), true, Some(&good), 2 * MS);
            assert_eq!(out.mode, OutputMode::Stop);
            // The last accepted set-point is what the registers keep.
            assert_eq!(out.target_pose, measured().pose_vector());
        }
        // At the limit is accepted.
        let mut gate = ServoGate::new(limits());
        let out = gate.tick(
            &measured(),
            true,
            Some(&command(1, 0, CommandKind::Servo, 0.004_999)),
            0,
        );
        assert_eq!(out.mode, OutputMode::Servo);
    }

    #[test]
    fn rotation_steps_are_measured_as_the_angle_between_orientations() {
        let mut gate = ServoGate::new(limits());
        let m = measured();
        let turn = |angle: f64| {
            let q = m.orientation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle);
            let q = q.quaternion();
            let mut c = command(1, 0, CommandKind::Servo, 0.0);
            c.target_orientation_wxyz_in_base = [q.w, q.i, q.j, q.k];
            c
        };
        assert_eq!(
            gate.tick(&m, true, Some(&turn(0.049)), 0).mode,
            OutputMode::Servo
        );
        let mut c = turn(0.051);
        c.seq = 2;
        assert_eq!(gate.tick(&m, true, Some(&c), MS).mode, OutputMode::Stop);
        match gate.state() {
            GateState::Faulted(Refusal::StepTooLarge { rotation_rad, .. }) => {
                assert!((rotation_rad - 0.051).abs() < 1e-9);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_measured_pose_outside_the_box_faults_even_without_commands() {
        let mut gate = ServoGate::new(limits());
        let outside = MeasuredPose::from_pose_vector(&[0.5, 0.0, 0.04, 0.0, 0.0, 0.0]);
        let out = gate.tick(&outside, true, None, 0);
        assert_eq!(out.mode, OutputMode::Stop);
        assert!(matches!(
            gate.state(),
            GateState::Faulted(Refusal::MeasuredOutsideWorkspace { axis: 2, .. })
        ));
    }

    #[test]
    fn stop_commands_robot_stops_and_shutdown() {
        let mut gate = ServoGate::new(limits());
        gate.tick(
            &measured(),
            true,
            Some(&command(1, 0, CommandKind::Servo, 0.0)),
            0,
        );
        let out = gate.tick(
            &measured(),
            true,
            Some(&command(2, MS, CommandKind::Stop, 0.0)),
            MS,
        );
        assert_eq!(out.mode, OutputMode::Stop);
        assert_eq!(gate.state(), &GateState::Stopped(StopCause::StopCommand));
        let out = gate.tick(
            &measured(),
            true,
            Some(&command(3, 2 * MS, CommandKind::Servo, 0.0)),
            2 * MS,
        );
        assert_eq!(out.mode, OutputMode::Servo);
        // A protective stop: the gate stops; recovery alone does not move the arm.
        let c = command(4, 3 * MS, CommandKind::Servo, 0.0);
        let out = gate.tick(&measured(), false, Some(&c), 3 * MS);
        assert_eq!(out.mode, OutputMode::Stop);
        let out = gate.tick(&measured(), true, Some(&c), 4 * MS);
        assert_eq!(out.mode, OutputMode::Stop);
        let out = gate.tick(
            &measured(),
            true,
            Some(&command(5, 5 * MS, CommandKind::Servo, 0.0)),
            5 * MS,
        );
        assert_eq!(out.mode, OutputMode::Servo);
        gate.shutdown();
        let out = gate.tick(
            &measured(),
            true,
            Some(&command(6, 6 * MS, CommandKind::Servo, 0.0)),
            6 * MS,
        );
        assert_eq!(out.mode, OutputMode::Stop);
        assert_eq!(gate.state(), &GateState::Stopped(StopCause::Shutdown));
    }
}
