//! The `sg-sim` command line: load the setup and world, set up iceoryx2, run the service.

use std::path::PathBuf;

use clap::Parser;
use sg_config::{ConfigError, RobotSetup, SimWorld};
use sg_ipc::{IpcError, ServiceFlags};

use crate::service::{Pacing, RunSummary, ServiceError, SimConfig, SimService};

/// Tolerance on "the world's time step is the setup's servo period" (s), as sg-config's.
const STEP_TOLERANCE_S: f64 = 1e-9;

/// `sg-sim`: the quasi-static planar simulator in place of the arm driver.
#[derive(Debug, Clone, Parser)]
#[command(name = "sg-sim", version, about)]
pub struct Cli {
    /// `--setup` (its `process.world_file` is the world unless `--world` is given) and the
    /// iceoryx2 flags.
    #[command(flatten)]
    pub service: ServiceFlags,
    /// World file overriding the setup's; its time step must be the setup's servo period.
    #[arg(long, value_name = "WORLD.toml")]
    pub world: Option<PathBuf>,
    /// Advance one tick per command answering the latest state (overrides the world's mode).
    #[arg(long, conflicts_with = "realtime")]
    pub lockstep: bool,
    /// One tick per time step of wall-clock time (overrides the world's mode).
    #[arg(long)]
    pub realtime: bool,
    /// Write one JSON line per tick to this file (no wall-clock stamps).
    #[arg(long, value_name = "PATH")]
    pub trace: Option<PathBuf>,
    /// Exit after publishing this many ticks past the initial state.
    #[arg(long, value_name = "N")]
    pub max_ticks: Option<u64>,
}

/// Why `sg-sim` could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// A config file is missing or invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The setup names no world and `--world` was not given.
    #[error("the setup has no process.world_file (driver is not \"sim\"); pass --world")]
    NoWorld,
    /// `--world`'s time step is not the setup's servo period.
    #[error("world time_step_s {world_s} s is not the setup's servo period {servo_s} s")]
    StepMismatch {
        /// The world's step.
        world_s: f64,
        /// `1 / rates.servo_hz`.
        servo_s: f64,
    },
    /// The iceoryx2 context or the signal handler could not be set up.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The service failed.
    #[error(transparent)]
    Service(#[from] ServiceError),
}

/// The setup, its world and the service config the flags ask for.
///
/// # Errors
///
/// [`CliError::Config`], [`CliError::NoWorld`], [`CliError::StepMismatch`],
/// [`CliError::Service`] for a bad task plane.
pub fn load(cli: &Cli) -> Result<(RobotSetup, SimConfig), CliError> {
    let setup = sg_config::load_robot_setup(&cli.service.setup)?;
    let world: SimWorld = match &cli.world {
        Some(path) => {
            let world = sg_config::load_sim_world(path)?;
            let servo_s = setup.rates.servo_period_s();
            if (world.time_step_s - servo_s).abs() > STEP_TOLERANCE_S {
                return Err(CliError::StepMismatch {
                    world_s: world.time_step_s,
                    servo_s,
                });
            }
            world
        }
        None => setup.load_world()?.ok_or(CliError::NoWorld)?,
    };
    let mut config = SimConfig::from_setup(&setup, world)?;
    if cli.lockstep {
        config.pacing = Pacing::Lockstep;
    } else if cli.realtime {
        config.pacing = Pacing::Realtime;
    }
    config.trace_path.clone_from(&cli.trace);
    Ok((setup, config))
}

/// Runs `sg-sim` as the flags say until Ctrl-C, SIGTERM or `--max-ticks`.
///
/// # Errors
///
/// Any [`CliError`]; the trace is flushed whenever the service got as far as running.
pub fn run(cli: &Cli) -> Result<RunSummary, CliError> {
    let (setup, config) = load(cli)?;
    let started = cli
        .service
        .ipc
        .start(setup.process.iceoryx2_prefix.as_deref())?;
    let cleanup = started.cleanup;
    if cleanup.removed > 0 || cleanup.failed > 0 {
        sg_ipc::say!(
            "sg-sim: removed the resources of {} dead node(s) ({} could not be removed)",
            cleanup.removed,
            cleanup.failed
        );
    }
    let pacing = config.pacing;
    let mut service = SimService::create(&started.context, config)?;
    sg_ipc::say!(
        "sg-sim: ready ({}, prefix {}, {} Hz)",
        match pacing {
            Pacing::Lockstep => "lockstep",
            Pacing::Realtime => "realtime",
        },
        started.context.prefix().unwrap_or("(iceoryx2 default)"),
        setup.rates.servo_hz
    );
    let summary = service.run(&started.shutdown, cli.max_ticks)?;
    sg_ipc::say!("sg-sim: {}", describe(&summary));
    Ok(summary)
}

/// The one-line exit summary.
pub fn describe(summary: &RunSummary) -> String {
    let c = &summary.counters;
    let mut line = format!(
        "stopped at tick {} (rejected commands {}, stale answers {}, failed solves {} of which \
         {} implausible steps, idle ticks {})",
        summary.last_tick,
        c.rejected_commands,
        c.stale_answers,
        c.failed_solves,
        c.implausible_steps,
        c.idle_ticks
    );
    let (a, b) = (summary.object_start, summary.object_end);
    line.push_str(&format!(
        "; object moved ({:+.2}, {:+.2}) mm and turned {:+.2}°",
        (b[0] - a[0]) * 1e3,
        (b[1] - a[1]) * 1e3,
        (b[2] - a[2]).to_degrees()
    ));
    if let Some(stats) = &summary.loop_stats {
        let us = |ns: u64| ns as f64 / 1e3;
        line.push_str(&format!(
            "; period p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs, overruns {} of {} ticks",
            us(stats.period.p50_ns),
            us(stats.period.p99_ns),
            us(stats.period.max_ns),
            stats.overruns,
            stats.ticks
        ));
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config_dir() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config")
    }

    #[test]
    fn the_shipped_setup_loads_and_flags_override_the_pacing() {
        let setup = config_dir().join("sim-finger-block.toml");
        let cli = Cli::try_parse_from([
            "sg-sim".as_ref(),
            "--setup".as_ref(),
            setup.as_os_str(),
            "--lockstep".as_ref(),
        ])
        .expect("parses");
        let (setup, config) = load(&cli).expect("loads");
        assert_eq!(config.pacing, Pacing::Lockstep);
        assert_eq!(
            setup.process.iceoryx2_prefix.as_deref(),
            Some("sg_finger_block_")
        );
        assert!((config.command_timeout_s - 0.02).abs() < 1e-15);
        let both = Cli::try_parse_from(["sg-sim", "--setup", "x", "--lockstep", "--realtime"]);
        assert!(both.is_err(), "--lockstep and --realtime conflict");
    }

    #[test]
    fn a_world_at_another_rate_is_refused() {
        let dir = std::env::temp_dir().join(format!("sg_sim_cli_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let text = std::fs::read_to_string(config_dir().join("worlds/finger-block.toml"))
            .expect("shipped world");
        let world = dir.join("fast.toml");
        std::fs::write(
            &world,
            text.replace("time_step_s = 0.002", "time_step_s = 0.001"),
        )
        .expect("write");
        let setup = config_dir().join("sim-finger-block.toml");
        let cli = Cli::try_parse_from([
            "sg-sim".as_ref(),
            "--setup".as_ref(),
            setup.as_os_str(),
            "--world".as_ref(),
            world.as_os_str(),
        ])
        .expect("parses");
        assert!(matches!(load(&cli), Err(CliError::StepMismatch { .. })));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
