//! The researcher's offline tools over the mechanics library, one module per `sg` subcommand:
//! each builds a serializable report (or a picture) from `sg-mechanics` results, so the
//! reports are unit-tested without spawning the binary. No IPC: this is the planning half.
//!
//! - [`modes`]: `sg modes`, every contact mode with its cone and Φ_g.
//! - [`plan`]: `sg plan`, Algorithm 1 (or Procedure WrenchStamping for one mode) as JSON or a
//!   table.
//! - [`optimize`]: `sg optimize`, Algorithm 2's gradient ascent of Φ_g, with its Fig. 8 chart.
//! - [`sweep`]: `sg sweep`, the stability of one mode over sampled geometry (Fig. 9).
//! - [`cone_plot`]: `sg plot`, the wrench-space cones in a gnomonic chart (Figs. 2–3).
//!
//! Each module has the subcommand's flags (`Args`, clap) beside the report they drive;
//! [`scene_file`], [`mode_arg`], [`named`] and [`chart`] are what they share.

pub mod chart;
pub mod cone_plot;
pub mod mode_arg;
pub mod modes;
pub mod named;
pub mod optimize;
pub mod plan;
pub mod scene_file;
pub mod sweep;
