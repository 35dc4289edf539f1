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
#[type_name("sg.ExecutorStatus.v1")]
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
    /// Latched fault reason (defined by the executor crate); 0 exactly when `state` is not
    /// `Fault`.
    pub fault_code: u16,
    /// An [`ExecutorState`] code, read it with [`ExecutorStatus::state`].
    pub state: u8,
}

impl ExecutorStatus {
    /// The executor state, or `InvalidCode` if the byte is not an [`ExecutorState`].
    pub fn state(&self) -> Result<ExecutorState, MsgError> {
        check::code("state", self.state)
    }

    /// Checks the state code, that `fault_code` is non-zero exactly in `Fault`, and that the
    /// statistics are ordered `p50 <= p99 <= max`.
    pub fn validate(&self) -> Result<(), MsgError> {
        let state = self.state()?;
        if (state == ExecutorState::Fault) != (self.fault_code != 0) {
            return Err(MsgError::FaultCodeMismatch {
                state: self.state,
                fault_code: self.fault_code,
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
