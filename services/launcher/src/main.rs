//! `sg`: the shared-grasp command line.

use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use sg_launcher::modes::ModesReport;
use sg_launcher::plan::{OutputFormat, PlanRequest};
use sg_launcher::scene_file::load_scene;
use sg_mechanics::{AnalysisSettings, PhiGVariant, PlannerSettings, analyze_modes};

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
    Launch(sg_launcher::launch::LaunchArgs),
    /// Enumerate the contact modes of a scene with their cones and Φ_g (JSON on stdout).
    Modes {
        /// Scene file (JSON).
        scene: PathBuf,
        /// Definition of Φ_g.
        #[arg(long, value_enum, default_value_t = PhiGArg::Authors)]
        phi_g: PhiGArg,
    },
    /// Algorithm 1: the most robust contact mode for the scene's goal and its hybrid
    /// force-velocity control (JSON on stdout).
    Plan {
        /// Scene file (JSON) with a goal.
        scene: PathBuf,
        /// Plan only this goal mode (Procedure WrenchStamping), e.g. `sfff`.
        #[arg(long)]
        mode: Option<String>,
        /// The authors' pipeline: no goal-consistency check, their least-squares V-test,
        /// zero-margin modes kept.
        #[arg(long)]
        authors_compat: bool,
        /// Definition of Φ_g.
        #[arg(long, value_enum, default_value_t = PhiGArg::Authors)]
        phi_g: PhiGArg,
        /// Output format.
        #[arg(long, value_enum, default_value_t = FormatArg::Json)]
        format: FormatArg,
        /// Run the planning call N times and report its median and p90 time.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
        repeat: Option<u32>,
    },
    /// Algorithm 2: gradient ascent of Φ_g over contact positions and friction (JSON trace on
    /// stdout).
    Optimize {
        /// Scene file (JSON).
        scene: PathBuf,
        /// The goal mode whose Φ_g is maximized, e.g. `sff`.
        #[arg(long)]
        mode: String,
        /// A parameter to optimize (`hand0.x`, `env1.y`, `hand0.mu`, ...); repeat for several.
        #[arg(long = "param", required = true)]
        params: Vec<String>,
        /// Which gradient: the authors' approximation (reproduces their runs) or the exact one.
        #[arg(long, value_enum, default_value_t = GradientArg::Authors)]
        gradient: GradientArg,
        /// Iteration limit.
        #[arg(long, default_value_t = 200)]
        iters: usize,
        /// Step δ of X ← X + δ·∇Φ_g.
        #[arg(long, default_value_t = 0.002)]
        step: f64,
        /// Take back and halve a step that lowers Φ_g (instead of a fixed step).
        #[arg(long)]
        backtracking: bool,
        /// Stop after N iterations without improvement.
        #[arg(long, value_name = "N")]
        plateau: Option<usize>,
        /// Also draw Φ_g and the parameters against iteration (like the paper's Fig. 8).
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
    },
    /// Sweep the contact geometry: the stability of one mode over sampled parameter values,
    /// the paper's Fig. 9 (JSON on stdout, optional SVG scatter plot).
    Sweep {
        /// Scene file (JSON); its own values are the nominal point.
        scene: PathBuf,
        /// The mode evaluated, e.g. `llf`.
        #[arg(long)]
        mode: String,
        /// A parameter and its range, `PARAM=LOW:HIGH`; HIGH may name a parameter varied
        /// earlier (`env1.x=-0.2:env0.x`). Repeat for several.
        #[arg(long, value_name = "PARAM=LOW:HIGH", required = true)]
        vary: Vec<String>,
        /// A parameter that moves with a varied one, `PARAM=LEADER+OFFSET` (or `-OFFSET`).
        #[arg(long, value_name = "PARAM=LEADER+OFFSET")]
        tie: Vec<String>,
        /// Number of uniform random samples.
        #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..))]
        samples: u64,
        /// Seed of the SplitMix64 generator.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// A grid of N points per parameter, both ends included, instead of random samples.
        #[arg(long, value_name = "N", conflicts_with_all = ["samples", "seed"],
              value_parser = clap::value_parser!(u64).range(2..))]
        grid: Option<u64>,
        /// Apply the HFVC planned on the nominal scene to every sample and report Ψ (the
        /// paper's text) instead of Φ_g alone (the authors' Fig. 9).
        #[arg(long)]
        hfvc: bool,
        /// Worker threads (default: the available parallelism).
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
        threads: Option<u64>,
        /// Also write a scatter plot of the first two varied parameters (SVG).
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// The authors' pipeline for `--hfvc` (as for `sg plan`).
        #[arg(long)]
        authors_compat: bool,
        /// Definition of Φ_g.
        #[arg(long, value_enum, default_value_t = PhiGArg::Authors)]
        phi_g: PhiGArg,
    },
    /// Draw the wrench-space cones of a scene (C_e, C_h, every candidate's C_m, and for a goal
    /// the selected mode, its competitors, force subspace and action) in a gnomonic chart, as
    /// in the paper's Figs. 2-3 (SVG file).
    Plot {
        /// Scene file (JSON).
        scene: PathBuf,
        /// Highlight and stamp this mode (Procedure WrenchStamping) instead of Algorithm 1.
        #[arg(long)]
        mode: Option<String>,
        /// The SVG file to write.
        #[arg(long, value_name = "FILE")]
        svg: PathBuf,
    },
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum GradientArg {
    /// The authors' approximate gradient (ALGORITHMS.md §10.2).
    Authors,
    /// The exact derivative of Φ_g.
    Exact,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum PhiGArg {
    /// As the authors implemented it (reproduces the paper's numbers).
    Authors,
    /// The paper's literal eqs. (15)-(17).
    Paper,
}

impl From<PhiGArg> for PhiGVariant {
    fn from(arg: PhiGArg) -> Self {
        match arg {
            PhiGArg::Authors => PhiGVariant::Authors,
            PhiGArg::Paper => PhiGVariant::Paper,
        }
    }
}

/// Where the runtime subcommands find the process set: the iceoryx2 prefix.
#[derive(Debug, clap::Args)]
struct IpcArgs {
    #[command(flatten)]
    ipc: sg_ipc::IpcFlags,
    /// Robot setup whose `process.iceoryx2_prefix` to use.
    #[arg(long)]
    setup: Option<PathBuf>,
}

impl IpcArgs {
    fn context(&self) -> Result<sg_ipc::IpcContext, String> {
        let setup_prefix = match &self.setup {
            Some(path) => {
                sg_config::load_robot_setup(path)
                    .map_err(|e| e.to_string())?
                    .process
                    .iceoryx2_prefix
            }
            None => None,
        };
        self.ipc
            .context(setup_prefix.as_deref())
            .map_err(|e| e.to_string())
    }
}

#[derive(Debug, Subcommand)]
enum ActionCommand {
    /// Publish one fixed action (the `selected` block of `sg plan` output, or such a block
    /// with its own `characteristic_length`) until Ctrl-C, so the servo half runs without
    /// the planner.
    Publish {
        /// Action file: `sg plan` JSON output, or its `selected` block.
        action: PathBuf,
        /// Validity horizon stamped on the action (s); past it the executor holds.
        #[arg(long, default_value_t = 10.0)]
        valid_for_s: f64,
        /// Task stage to stamp on the action.
        #[arg(long, default_value_t = 0)]
        stage: u32,
        /// Override the file's characteristic length L (m).
        #[arg(long)]
        characteristic_length: Option<f64>,
        /// Re-send a freshly stamped copy at this rate (Hz); default: send once and keep it
        /// available to late subscribers.
        #[arg(long)]
        repeat_hz: Option<f64>,
        /// Stop after this many seconds (default: until Ctrl-C).
        #[arg(long)]
        duration_s: Option<f64>,
        #[command(flatten)]
        ipc: IpcArgs,
    },
}

#[derive(Debug, Subcommand)]
enum ExecutorCommand {
    /// Arm the executor, or re-arm it after a latched fault.
    Arm {
        #[command(flatten)]
        ipc: IpcArgs,
    },
    /// Disarm the executor: it holds and goes idle.
    Disarm {
        #[command(flatten)]
        ipc: IpcArgs,
    },
}

/// A duration in seconds from the command line: finite and positive.
fn seconds(name: &str, value: f64) -> Result<std::time::Duration, String> {
    if value.is_finite() && value > 0.0 && value < 1e9 {
        Ok(std::time::Duration::from_secs_f64(value))
    } else {
        Err(format!(
            "--{name} must be a positive number of seconds, got {}",
            sg_geometry::compact(value)
        ))
    }
}

fn run_action(command: ActionCommand) -> Result<String, String> {
    let ActionCommand::Publish {
        action,
        valid_for_s,
        stage,
        characteristic_length,
        repeat_hz,
        duration_s,
        ipc,
    } = command;
    let valid_for = seconds("valid-for-s", valid_for_s)?;
    let duration = duration_s.map(|d| seconds("duration-s", d)).transpose()?;
    if let Some(hz) = repeat_hz
        && !(hz.is_finite() && hz > 0.0)
    {
        return Err(format!(
            "--repeat-hz must be positive, got {}",
            sg_geometry::compact(hz)
        ));
    }
    let spec = sg_launcher::action::load_action(
        &action,
        valid_for.as_nanos() as u64,
        stage,
        characteristic_length,
    )
    .map_err(|e| e.to_string())?;
    let ctx = ipc.context()?;
    let shutdown = sg_ipc::Shutdown::install().map_err(|e| e.to_string())?;
    eprintln!(
        "sg action publish: mode {} (n_af {}, n_av {}), valid {} s, prefix {}",
        spec.action.mode_str(),
        spec.action.n_af,
        spec.action.n_av,
        valid_for.as_secs_f64(),
        ctx.prefix().unwrap_or("(iceoryx2 default)")
    );
    let options = sg_launcher::publish::PublishOptions {
        repeat_hz,
        duration,
    };
    let summary = sg_launcher::publish::publish_action(&ctx, &spec.action, &options, &shutdown)
        .map_err(|e| e.to_string())?;
    Ok(format!("sent {} action sample(s)", summary.sent))
}

fn run_executor(command: ExecutorCommand) -> Result<String, String> {
    let (kind, ipc) = match command {
        ExecutorCommand::Arm { ipc } => (sg_msgs::RequestKind::Arm, ipc),
        ExecutorCommand::Disarm { ipc } => (sg_msgs::RequestKind::Disarm, ipc),
    };
    let ctx = ipc.context()?;
    sg_launcher::publish::send_executor_request(&ctx, kind, std::time::Duration::from_millis(500))
        .map_err(|e| e.to_string())?;
    Ok(format!("sent {kind:?} request"))
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum FormatArg {
    /// Pretty JSON.
    Json,
    /// A human-readable table.
    Table,
}

fn run(cli: Cli) -> Result<String, String> {
    match cli.command {
        Command::Action { command } => run_action(command),
        Command::Executor { command } => run_executor(command),
        Command::Launch(args) => sg_launcher::launch::run(&args),
        Command::Plot { scene, mode, svg } => {
            let request = sg_launcher::cone_plot::PlotRequest { mode, svg };
            sg_launcher::cone_plot::run(&scene, &request).map_err(|e| e.to_string())
        }
        Command::Modes { scene, phi_g } => {
            let scene = load_scene(&scene).map_err(|e| e.to_string())?;
            let settings = AnalysisSettings {
                phi_g: phi_g.into(),
                ..AnalysisSettings::default()
            };
            let report = ModesReport::new(&scene, &analyze_modes(&scene, &settings));
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())
        }
        Command::Plan {
            scene,
            mode,
            authors_compat,
            phi_g,
            format,
            repeat,
        } => {
            let mut settings = if authors_compat {
                PlannerSettings::authors_compat()
            } else {
                PlannerSettings::default()
            };
            settings.analysis.phi_g = phi_g.into();
            let request = PlanRequest {
                mode,
                settings,
                repeat: repeat.map(|n| n as usize),
                format: match format {
                    FormatArg::Json => OutputFormat::Json,
                    FormatArg::Table => OutputFormat::Table,
                },
            };
            sg_launcher::plan::run(&scene, &request).map_err(|e| e.to_string())
        }
        Command::Optimize {
            scene,
            mode,
            params,
            gradient,
            iters,
            step,
            backtracking,
            plateau,
            svg,
        } => {
            let request = sg_launcher::optimize::OptimizeRequest {
                mode,
                params,
                gradient: match gradient {
                    GradientArg::Authors => sg_mechanics::optimize::Gradient::Authors,
                    GradientArg::Exact => sg_mechanics::optimize::Gradient::Exact,
                },
                iterations: iters,
                step,
                step_policy: if backtracking {
                    sg_mechanics::optimize::StepPolicy::Backtracking
                } else {
                    sg_mechanics::optimize::StepPolicy::Fixed
                },
                plateau,
                svg,
            };
            sg_launcher::optimize::run(&scene, &request).map_err(|e| e.to_string())
        }
        Command::Sweep {
            scene,
            mode,
            vary,
            tie,
            samples,
            seed,
            grid,
            hfvc,
            threads,
            svg,
            authors_compat,
            phi_g,
        } => {
            use sg_mechanics::sweep::{Evaluate, Sampling};
            let mut settings = if authors_compat {
                PlannerSettings::authors_compat()
            } else {
                PlannerSettings::default()
            };
            settings.analysis.phi_g = phi_g.into();
            let size = |n: u64| usize::try_from(n).unwrap_or(usize::MAX);
            let request = sg_launcher::sweep::SweepRequest {
                mode,
                vary,
                ties: tie,
                sampling: match grid {
                    Some(n) => Sampling::Grid { per_axis: size(n) },
                    None => Sampling::Uniform {
                        samples: size(samples),
                        seed,
                    },
                },
                evaluate: if hfvc {
                    Evaluate::PsiWithNominalHfvc
                } else {
                    Evaluate::PhiG
                },
                settings,
                threads: threads.map_or_else(
                    || std::thread::available_parallelism().map_or(1, usize::from),
                    size,
                ),
                svg,
            };
            // A progress bar only for a person watching; never into a pipe or a file.
            let progress: &(dyn Fn(usize, usize) + Sync) =
                if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
                    &sg_launcher::sweep::terminal_progress
                } else {
                    &|_, _| {}
                };
            sg_launcher::sweep::run(&scene, &request, progress).map_err(|e| e.to_string())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(text) => {
            // A closed pipe (`sg plan … | head`) ends the output quietly instead of panicking.
            match writeln!(std::io::stdout().lock(), "{text}") {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                    eprintln!("error: stdout: {e}");
                    ExitCode::FAILURE
                }
                _ => ExitCode::SUCCESS,
            }
        }
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
