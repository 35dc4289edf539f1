//! Quasi-static planar simulator standing in for the arm driver (ARCHITECTURE.md §5).
//!
//! Pure library, no IPC:
//! - [`bodies`]: object polygon, environment segments, hand geometry, from a `SimWorld`;
//! - [`contact`]: feature pairs, contact points, normals and gaps;
//! - [`qp`]: the tick's convex QP and the clarabel call;
//! - [`step_check`]: the physics check every step's solution passes before it is applied;
//! - [`simulator`]: [`Simulator`], the stiff flange, the tip spring and the step;
//! - [`mode_window`]: the windowed per-contact mode letters (ground truth);
//! - [`ft_sensor`]: the simulated FT sensor and its seeded noise (`sg_rng::GaussianRng`);
//! - [`command`]: an `ArmCommand` checked and projected into the task plane;
//! - [`truth`]: the wire payloads (`ArmState`, `FtSample`, `SimTruth`) of a tick.
//!
//! The process shell: [`service`] ([`SimService`]: iceoryx2 ports, real-time and lockstep
//! pacing), [`trace`] (one JSON line per tick), [`cli`] (the `sg-sim` binary).
//!
//! # Example
//!
//! The paper's Fig. 7 block: press the finger 1 mm into its top face and read the FT sensor.
//!
//! ```
//! use sg_geometry::{Pose2, Vector2};
//! use sg_sim::Simulator;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/worlds/finger-block.toml");
//! let mut world = sg_config::load_sim_world(path)?;
//! world.ft_sensor = sg_config::FtSensor::default(); // noiseless for the assert below
//! let mut sim = Simulator::new(&world)?;
//! sim.set_flange_target(Pose2::new(0.0, Vector2::new(0.0, 0.099)))?;
//! for _ in 0..10 {
//!     sim.step();
//! }
//! let report = sim.report();
//! // Table corners, then the finger: all sticking; the spring reads K_t · 1 mm = 10 N down.
//! assert_eq!(report.mode(), "fff");
//! assert!((report.ft.force_n_in_tool[1] + 10.0).abs() < 1e-9);
//! # Ok(())
//! # }
//! ```

pub mod bodies;
pub mod cli;
pub mod command;
pub mod contact;
pub mod ft_sensor;
pub mod mode_window;
pub mod qp;
pub mod service;
pub mod simulator;
pub mod step_check;
pub mod trace;
pub mod truth;

#[cfg(test)]
mod test_worlds;

pub use contact::ContactFeature;
pub use service::{Pacing, SimConfig, SimService, StepOutcome};
pub use simulator::{ContactReport, NonFiniteTarget, SimError, Simulator, TickReport};
