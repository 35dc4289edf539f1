//! Payloads published by the HFVC executor: `sg/arm/command` (500 Hz) and `sg/executor/status`
//! (10-50 Hz).

use iceoryx2::prelude::ZeroCopySend;

use crate::{MsgError, validate as check};

crate::code_enum! {
    /// What an [`ArmCommand`] asks the driver to do. 0 is not a code.
    pub enum CommandKind {
        /// Servo to the target tool pose.
        Servo = 1,
        /// Hold: stay at the target pose (the executor sends the measured pose).
        Hold = 2,
        /// Stop the arm (the driver decelerates and stops servoing).
        Stop = 3,
    }
}

crate::code_enum! {
    /// Executor state in [`ExecutorStatus::state`]. 0 is not a code.
    pub enum ExecutorState {
        /// Not armed, sends no servo commands.
        Idle = 1,
        /// Armed and executing a valid action.
        Running = 2,
        /// Armed but holding: no valid action (planner slow or dead, horizon passed).
        Holding = 3,
        /// A fault is latched (see `fault_code`); holds until re-armed.
        Fault = 4,
    }
}

crate::code_enum! {
    /// Why the executor latched a fault ([`ExecutorStatus::fault_code`]). 0 is not a code.
    pub enum FaultCode {
        /// An `ArmState` failed `validate()` (NaN, bad quaternion, bad status byte).
        InvalidArmState = 1,
        /// An `FtSample` failed `validate()`.
        InvalidFtSample = 2,
        /// The newest `ArmState` is older than the state-age limit.
        StaleArmState = 3,
        /// The newest `FtSample` is older than the state-age limit, or none arrived yet.
        StaleFtSample = 4,
        /// The FT sensor reports a status other than `Ok` (saturated, stale, device error).
        FtSensorStatus = 5,
        /// The driver reports a protective stop, an emergency stop or its own fault.
        DriverFault = 6,
        /// A measured force or torque exceeds its per-axis limit.
        WrenchLimit = 7,
        /// The computed command would move more than the per-tick increment limit.
        IncrementLimit = 8,
        /// The measured or the target tool position is outside the workspace box.
        Workspace = 9,
        /// A sequence number went backwards (a restarted or misbehaving publisher).
        SequenceRegression = 10,
        /// No valid action arrived for longer than the hold grace (`executor.hold_grace_s`,
        /// then the force ramp): the planner is gone.
        HoldTimeout = 11,
    }
}

/// Slots of [`ExecutorStatus::fault_counts`]: index = [`FaultCode`] code (slot 0 unused),
/// room for codes added later without a layout change.
pub const FAULT_COUNT_SLOTS: usize = 16;

crate::code_enum! {
    /// What the executor does while a fault is latched ([`ExecutorStatus::fault_reaction`]).
    /// 0 is not a code.
    pub enum FaultReaction {
        /// Holds position at the measured pose (every fault but a wrench over its limit, and
        /// after the relief).
        HoldPosition = 1,
        /// Relieves a wrench over its limit: moves compliant toward zero wrench at bounded
        /// speed until every component is well below its limit, then holds position.
        Relieve = 2,
    }
}

crate::code_enum! {
    /// Why the executor holds ([`ExecutorStatus::hold_reason`]). 0 is not a code.
    pub enum HoldReason {
        /// No action has arrived yet.
        NoAction = 1,
        /// The newest valid action's horizon `stamp_ns + valid_for_ns` has passed.
        ActionExpired = 2,
        /// The newest action failed `validate()`; it was rejected, the previous one is not used.
        ActionRejected = 3,
        /// The driver reports `Idle` (not accepting servo commands).
        DriverIdle = 4,
        /// Shutdown was requested (Ctrl-C): holding before exit.
        ShuttingDown = 5,
        /// The newest `ArmState` or `FtSample` is stale but the gap is shorter than
        /// `timeouts.input_gap_hold_s`: holding position until inputs are fresh again.
        InputGap = 6,
        /// Lockstep simulation: the simulated world waits (for more than 20 ms of wall time) for
        /// a planner that has not yet consumed the newest state's estimate (slow, stalled or
        /// restarting); no state is answered meanwhile.
        PlannerBehind = 7,
    }
}

crate::code_enum! {
    /// What an [`ExecutorRequest`] asks for. 0 is not a code.
    pub enum RequestKind {
        /// Arm (or re-arm after a fault): start executing actions.
        Arm = 1,
        /// Disarm: stop executing actions, hold, go idle.
        Disarm = 2,
    }
}

/// Operator request on `sg/executor/request`: arm or disarm the executor.
///
/// A fault is latched until an explicit `Arm` request whose `stamp_ns` is newer than the fault.
/// The executor ignores requests stamped before it started, so a request kept in the topic's
/// history never re-arms a restarted executor.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("sg.ExecutorRequest.v1")]
pub struct ExecutorRequest {
    /// Publisher sequence number, +1 per sample.
    pub seq: u64,
    /// Time of the request, `CLOCK_MONOTONIC` nanoseconds.
    pub stamp_ns: u64,
    /// A [`RequestKind`] code, read it with [`ExecutorRequest::kind`].
    pub kind: u8,
}

impl ExecutorRequest {
    /// The request kind, or `InvalidCode` if the byte is not a [`RequestKind`].
    pub fn kind(&self) -> Result<RequestKind, MsgError> {
        check::code("kind", self.kind)
    }

    /// Checks the kind code.
    pub fn validate(&self) -> Result<(), MsgError> {
        self.kind()?;
        Ok(())
    }
}

/// Command on `sg/arm/command`: a target tool pose in the robot base frame.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("sg.ArmCommand.v1")]
pub struct ArmCommand {
    /// Publisher sequence number, +1 per sample.
    pub seq: u64,
    /// Time the command was computed, `CLOCK_MONOTONIC` nanoseconds.
    pub stamp_ns: u64,
    /// `seq` of the [`crate::ArmState`] this command answers (lockstep pacing, latency).
    pub answers_state_seq: u64,
    /// Target tool (TCP) position in the robot base frame, metres.
    pub target_position_m_in_base: [f64; 3],
    /// Target tool orientation in the robot base frame: unit quaternion `[w, x, y, z]`
    /// (scalar first, `base_from_tool`).
    pub target_orientation_wxyz_in_base: [f64; 4],
    /// A [`CommandKind`] code, read it with [`ArmCommand::kind`].
    pub kind: u8,
}

impl ArmCommand {
    /// The command kind, or `InvalidCode` if the byte is not a [`CommandKind`].
    pub fn kind(&self) -> Result<CommandKind, MsgError> {
        check::code("kind", self.kind)
    }

    /// Checks finite numbers, unit quaternion and kind code (the target is checked for every
    /// kind).
    pub fn validate(&self) -> Result<(), MsgError> {
        check::finite("target_position_m_in_base", &self.target_position_m_in_base)?;
        check::unit_quaternion(
            "target_orientation_wxyz_in_base",
            &self.target_orientation_wxyz_in_base,
        )?;
        self.kind()?;
        Ok(())
    }
}

/// Executor health on `sg/executor/status`: state, fault code and loop statistics.
///
/// The statistics cover the window since the previous status sample. `period` is the time
/// between tick starts, `latency` the time from the [`crate::ArmState`] stamp to the
/// [`ArmCommand`] send.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("sg.ExecutorStatus.v3")]
pub struct ExecutorStatus {
    /// Publisher sequence number, +1 per sample.
    pub seq: u64,
    /// Time of the status, `CLOCK_MONOTONIC` nanoseconds.
    pub stamp_ns: u64,
    /// Ticks run since the executor started.
    pub tick_count: u64,
    /// Ticks since start whose work overran the period.
    pub overrun_count: u64,
    /// Median loop period in the window, nanoseconds.
    pub period_p50_ns: u64,
    /// 99th percentile loop period in the window, nanoseconds.
    pub period_p99_ns: u64,
    /// Largest loop period in the window, nanoseconds.
    pub period_max_ns: u64,
    /// Median state-to-command latency in the window, nanoseconds.
    pub latency_p50_ns: u64,
    /// 99th percentile state-to-command latency in the window, nanoseconds.
    pub latency_p99_ns: u64,
    /// Largest state-to-command latency in the window, nanoseconds.
    pub latency_max_ns: u64,
    /// Actions rejected since start (failed `validate()`, stamped in the future, over a limit).
    pub rejected_action_count: u64,
    /// `seq` of the action in use (0 when none).
    pub action_seq: u64,
    /// Faults latched since start, per code: `fault_counts[code]` (slot 0 unused). Every
    /// occurrence counts, also a fault latched again after a re-arm.
    pub fault_counts: [u32; FAULT_COUNT_SLOTS],
    /// An [`ExecutorState`] code, read it with [`ExecutorStatus::state`].
    pub state: u8,
    /// The latched [`FaultCode`]; 0 exactly when `state` is not `Fault`.
    pub fault_code: u8,
    /// The [`HoldReason`]; 0 exactly when `state` is not `Holding`.
    pub hold_reason: u8,
    /// The [`FaultReaction`] under way; 0 exactly when `state` is not `Fault`.
    pub fault_reaction: u8,
}

impl ExecutorStatus {
    /// The executor state, or `InvalidCode` if the byte is not an [`ExecutorState`].
    pub fn state(&self) -> Result<ExecutorState, MsgError> {
        check::code("state", self.state)
    }

    /// The latched fault, `None` when the code is 0.
    pub fn fault(&self) -> Result<Option<FaultCode>, MsgError> {
        optional_code("fault_code", self.fault_code)
    }

    /// The hold reason, `None` when the code is 0.
    pub fn hold(&self) -> Result<Option<HoldReason>, MsgError> {
        optional_code("hold_reason", self.hold_reason)
    }

    /// The fault reaction under way, `None` when the code is 0.
    pub fn reaction(&self) -> Result<Option<FaultReaction>, MsgError> {
        optional_code("fault_reaction", self.fault_reaction)
    }

    /// How often `code` latched since the executor started.
    pub fn fault_count(&self, code: FaultCode) -> u32 {
        self.fault_counts
            .get(usize::from(code.as_u8()))
            .copied()
            .unwrap_or(0)
    }

    /// Faults latched since start, all codes together.
    pub fn total_fault_count(&self) -> u64 {
        self.fault_counts.iter().map(|&c| u64::from(c)).sum()
    }

    /// Checks the state code, that `fault_code` is a valid code exactly in `Fault` and
    /// `hold_reason` exactly in `Holding`, and that the statistics are ordered
    /// `p50 <= p99 <= max`.
    pub fn validate(&self) -> Result<(), MsgError> {
        let state = self.state()?;
        if (state == ExecutorState::Fault) != self.fault()?.is_some() {
            return Err(MsgError::CodeStateMismatch {
                field: "fault_code",
                state: self.state,
                code: self.fault_code,
            });
        }
        if (state == ExecutorState::Holding) != self.hold()?.is_some() {
            return Err(MsgError::CodeStateMismatch {
                field: "hold_reason",
                state: self.state,
                code: self.hold_reason,
            });
        }
        if (state == ExecutorState::Fault) != self.reaction()?.is_some() {
            return Err(MsgError::CodeStateMismatch {
                field: "fault_reaction",
                state: self.state,
                code: self.fault_reaction,
            });
        }
        check::stats_ordered(
            "period",
            self.period_p50_ns,
            self.period_p99_ns,
            self.period_max_ns,
        )?;
        check::stats_ordered(
            "latency",
            self.latency_p50_ns,
            self.latency_p99_ns,
            self.latency_max_ns,
        )?;
        Ok(())
    }
}

/// A code byte where 0 means "none".
fn optional_code<T: TryFrom<u8>>(field: &'static str, value: u8) -> Result<Option<T>, MsgError> {
    if value == 0 {
        Ok(None)
    } else {
        check::code(field, value).map(Some)
    }
}
