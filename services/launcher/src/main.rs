//! `sg`: the shared-grasp command line.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use sg_launcher::modes::ModesReport;
use sg_launcher::scene_file::load_scene;
use sg_mechanics::{AnalysisSettings, PhiGVariant, analyze_modes};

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
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum PhiGArg {
    /// As the authors implemented it (reproduces the paper's numbers).
    Authors,
    /// The paper's literal eqs. (15)-(17).
    Paper,
}

fn run(cli: Cli) -> Result<String, String> {
    match cli.command {
        Command::Modes { scene, phi_g } => {
            let scene = load_scene(&scene).map_err(|e| e.to_string())?;
            let settings = AnalysisSettings {
                phi_g: match phi_g {
                    PhiGArg::Authors => PhiGVariant::Authors,
                    PhiGArg::Paper => PhiGVariant::Paper,
                },
                ..AnalysisSettings::default()
            };
            let report = ModesReport::new(&scene, &analyze_modes(&scene, &settings));
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(text) => {
            println!("{text}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
