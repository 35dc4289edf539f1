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
