//! `sg-sim`: the quasi-static planar simulator standing in for the arm driver.
//!
//! `sg-sim --setup SETUP.toml [--world WORLD.toml] [--lockstep | --realtime]
//! [--iceoryx2-prefix P] [--trace PATH] [--max-ticks N]`; see `sg_sim::cli`.

use std::process::ExitCode;

use clap::Parser;
use sg_sim::cli::{self, Cli};

fn main() -> ExitCode {
    sg_ipc::logging::init("sg-sim");
    let args = Cli::parse();
    match cli::run(&args) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            sg_ipc::say!("sg-sim: {e}");
            ExitCode::FAILURE
        }
    }
}
