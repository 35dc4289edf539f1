//! Everything of the ATI Net F/T sensor: the RDT wire format, record acceptance, the
//! compensation from raw counts to the net wrench in the tool frame, and the client that runs
//! a record through all of them.
//!
//! - [`rdt`]: the Raw Data Transfer wire format (8-byte request, 36-byte record, UDP 49152).
//! - [`sequence`]: newer-only acceptance of `rdt_sequence` numbers, the device-error latch,
//!   staleness.
//! - [`compensation`]: counts → SI, sensor → tool transform, tool gravity and offset, the
//!   software bias, the optional low-pass.
//! - [`config`]: the setup's `[ft_sensor]` section turned into the client's working types.
//! - [`client`]: [`NetFtClient`], streaming start with retries, receive, the whole pipeline.
//!
//! Tested against a loopback emulator of the box written from the RDT description
//! (`tests/emulator/netft.rs`, used by `tests/netft_client.rs`), not against a real box.

pub mod client;
pub mod compensation;
pub mod config;
pub mod rdt;
pub mod sequence;

pub use client::{NetFtClient, NetFtCounters, NetFtError};
pub use compensation::Wrench;
