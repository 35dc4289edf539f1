//! iceoryx2 service names, one per topic (ARCHITECTURE.md §3).

/// [`crate::ArmState`], driver -> executor, pose-est, 500 Hz.
pub const ARM_STATE: &str = "sg/arm/state";
/// [`crate::FtSample`], driver -> executor, pose-est, 500 Hz - 1 kHz.
pub const ARM_FT: &str = "sg/arm/ft";
/// [`crate::ArmCommand`], executor -> driver, 500 Hz.
pub const ARM_COMMAND: &str = "sg/arm/command";
/// [`crate::ObjectEstimate`], pose-est -> planner, 100-500 Hz.
pub const OBJECT_ESTIMATE: &str = "sg/object/estimate";
/// [`crate::HfvcAction`], planner -> executor, pose-est.
pub const PLAN_ACTION: &str = "sg/plan/action";
/// [`crate::PlannerStatus`], planner -> launcher, recorder; one per planning cycle.
pub const PLAN_STATUS: &str = "sg/plan/status";
/// [`crate::ExecutorStatus`], executor -> launcher, recorder, 10-50 Hz.
pub const EXECUTOR_STATUS: &str = "sg/executor/status";
/// [`crate::ExecutorRequest`], operator (`sg executor arm`) -> executor, on demand.
pub const EXECUTOR_REQUEST: &str = "sg/executor/request";
/// [`crate::SimTruth`], simulator -> tests, reports; one per simulated tick.
pub const SIM_TRUTH: &str = "sg/sim/truth";

/// Every service name above.
pub const ALL: [&str; 9] = [
    ARM_STATE,
    ARM_FT,
    ARM_COMMAND,
    OBJECT_ESTIMATE,
    PLAN_ACTION,
    PLAN_STATUS,
    EXECUTOR_STATUS,
    EXECUTOR_REQUEST,
    SIM_TRUTH,
];
