//! The real-robot driver (issue 7). This increment: the ATI Net F/T client.
//!
//! - [`rdt`]: the RDT wire format (RUNTIME.md §B.6), request encoding, record decoding.
//! - [`compensation`]: counts → SI, sensor → tool transform, gravity and offset compensation,
//!   software bias, low-pass filter (§B.5).
//! - [`sequence`]: newer-only record acceptance, lost and reordered counters, the device-error
//!   latch, staleness (§B.6 handling, §E).
//! - [`config`]: [`NetFtConfig`], the future `[ft_sensor]` section of `config/ur5e-mini40.toml`.
//! - [`client`]: [`NetFtClient`], which yields `sg_msgs::FtSample` in the tool frame.
//!
//! Tested against a loopback emulator written from the protocol description
//! (`tests/emulator/mod.rs`, used by `tests/netft_client.rs`), not against a real box.

pub mod client;
pub mod compensation;
pub mod config;
pub mod rdt;
pub mod sequence;

pub use client::{NetFtClient, NetFtCounters, NetFtError};
pub use compensation::Wrench;
pub use config::{ConfigError, FramePose, NetFtConfig, NetFtConfigLoadError};
