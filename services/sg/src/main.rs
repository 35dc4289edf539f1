//! `sg`: the shared-grasp command line, a thin clap layer. Each subcommand's flags and work live
//! in the library it drives: the offline tools in `sg-analysis`, the process supervisor and the
//! operator's commands in `sg-launch`.

use std::io::Write as _;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use sg_analysis::{cone_plot, modes, optimize, plan, sweep};
use sg_launch::operator::{self, ActionCommand, ExecutorCommand, OperatorError};
use sg_launch::{LaunchArgs, LaunchError};
use thiserror::Error;

#[derive(Debug, Parser)]
#[command(
    name = "sg",
    version,
    about = "Manipulation with shared grasping: tools and launcher"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Runtime: HFVC actions on `sg/plan/action`.
    Action {
        #[command(subcommand)]
        command: ActionCommand,
    },
    /// Runtime: operator requests to the running HFVC executor.
    Executor {
        #[command(subcommand)]
        command: ExecutorCommand,
    },
    /// Runtime: start and supervise the process set of a robot setup (driver or simulator,
    /// pose estimator, executor, planner); Ctrl-C stops it in order.
    Launch(LaunchArgs),
    /// Enumerate the contact modes of a scene with their cones and Φ_g (JSON on stdout).
    Modes(modes::Args),
    /// Algorithm 1: the most robust contact mode for the scene's goal and its hybrid
    /// force-velocity control (JSON on stdout).
    Plan(plan::Args),
    /// Algorithm 2: gradient ascent of Φ_g over contact positions and friction (JSON trace on
    /// stdout).
    Optimize(optimize::Args),
    /// Sweep the contact geometry: the stability of one mode over sampled parameter values,
    /// the paper's Fig. 9 (JSON on stdout, optional SVG scatter plot).
    Sweep(sweep::Args),
    /// Draw the wrench-space cones of a scene (C_e, C_h, every candidate's C_m, and for a goal
    /// the selected mode, its competitors, force subspace and action) in a gnomonic chart, as
    /// in the paper's Figs. 2-3 (SVG file).
    Plot(cone_plot::Args),
}

/// Why a subcommand printed no result: its own error, named by the library that ran it.
#[derive(Debug, Error)]
enum Error {
    #[error(transparent)]
    Modes(#[from] modes::ModesCommandError),
    #[error(transparent)]
    Plan(#[from] plan::PlanCommandError),
    #[error(transparent)]
    Optimize(#[from] optimize::OptimizeCliError),
    #[error(transparent)]
    Sweep(#[from] sweep::SweepCommandError),
    #[error(transparent)]
    Plot(#[from] cone_plot::PlotError),
    #[error(transparent)]
    Launch(#[from] LaunchError),
    #[error(transparent)]
    Operator(#[from] OperatorError),
    #[error("stdout: {0}")]
    Stdout(std::io::Error),
}

/// Runs the subcommand; its text goes to stdout.
fn run(cli: Cli) -> Result<ExitCode, Error> {
    let text = match cli.command {
        Command::Action { command } => operator::run_action(&command)?,
        Command::Executor { command } => operator::run_executor(&command)?,
        Command::Launch(args) => sg_launch::run(&args)?,
        Command::Modes(args) => modes::run(&args)?,
        Command::Plan(args) => plan::run(&args.scene, &args.request())?,
        Command::Optimize(args) => optimize::run(&args.scene, &args.request())?,
        Command::Sweep(args) => args.run()?,
        Command::Plot(args) => cone_plot::run(&args.scene, &args.request())?,
    };
    // A closed pipe (`sg plan … | head`) ends the output quietly instead of panicking.
    match writeln!(std::io::stdout().lock(), "{text}") {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(Error::Stdout(e)),
        _ => Ok(ExitCode::SUCCESS),
    }
}

fn main() -> ExitCode {
    run(Cli::parse()).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        ExitCode::FAILURE
    })
}
