//! iceoryx2 glue shared by every service process (ARCHITECTURE.md §3, §6; RUNTIME.md §A).
//!
//! - [`context`]: an [`IpcContext`] holds the iceoryx2 [`Config`](iceoryx2::config::Config) a
//!   process uses, built in code (never an accidental `config/iceoryx2.toml`), with the run's
//!   `global.prefix` from a flag, the `SG_IOX2_PREFIX` environment variable or the setup file;
//!   it creates nodes with `SignalHandlingMode::Disabled` and removes dead nodes' resources.
//! - [`shutdown`]: one process-wide flag set by Ctrl-C or SIGTERM (the `ctrlc` crate).
//! - [`clock`]: the [`Clock`] trait, `CLOCK_MONOTONIC` (the clock of every `stamp_ns`), a
//!   manual clock for tests, absolute-time sleeping.
//! - [`stats`]: loop-timing statistics (period, latency percentiles, overruns) recorded in O(1)
//!   without allocation, summarized at 10-50 Hz.
//! - [`process`]: what every service binary shares: the `--iceoryx2-prefix` flag
//!   ([`IpcFlags`]), the start sequence (context, dead-node cleanup, shutdown flag) and the
//!   error line of `main`.
//! - [`logging`]: the stderr subscriber of `tracing` events every binary installs.
//! - [`testing`]: an isolated prefix per test, with removal of its files in `/dev/shm`.
//!
//! The crate knows nothing of the payloads (that is `sg-msgs`) or of the mechanics.

pub mod clock;
pub mod context;
pub mod logging;
pub mod process;
pub mod shutdown;
pub mod stats;
pub mod testing;

pub use clock::{Clock, ManualClock, MonotonicClock, monotonic_now_ns};
pub use context::{CleanupReport, IpcContext, IpcError, PREFIX_ENV};
pub use process::{IpcFlags, PollFlags, ServiceFlags, TaskFlag};
pub use shutdown::Shutdown;
pub use stats::{Histogram, LoopStats, Percentiles, WindowSummary};
