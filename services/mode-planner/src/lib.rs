//! The mode planner (ARCHITECTURE.md §3): on the newest object estimate, build the scene of
//! the current stage from geometry, run Algorithm 1 (Hou, Jia & Mason, RSS 2020, §V) and
//! publish the selected mode's hybrid force-velocity control as an `HfvcAction` with a
//! validity horizon; advance the stages on their end conditions; say on `sg/plan/status` what
//! each cycle did (planned, no feasible mode, bad scene, done, failed).
//!
//! - [`planner`]: the pure core [`Planner`] — estimates in, cycles out, unit-tested without
//!   IPC; all times are the estimates' stamps.
//! - [`service`]: [`PlannerService`], the iceoryx2 ports around it.
//! - [`cli`]: the binary's flags.
//!
//! It may be slow (`--plan-delay-ms` makes it so on purpose): every topic is latest-value, the
//! executor never waits for it and holds when the newest action's horizon has passed.

pub mod cli;
pub mod planner;
pub mod service;

pub use planner::{Cycle, Planner, PlannerOptions};
pub use service::{PlannerService, ServiceCounters, ServiceOptions};
