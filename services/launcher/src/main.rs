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

#[derive(Debug, Clone, Copy, ValueEnum)]
enum FormatArg {
    /// Pretty JSON.
    Json,
    /// A human-readable table.
    Table,
}

fn run(cli: Cli) -> Result<String, String> {
    match cli.command {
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
