//! `sg-hfvc-executor --setup SETUP.toml [--iceoryx2-prefix P] [--clock monotonic|driver] [--arm]
//! [--wait-for-action] [--poll-interval-us N] [--max-ticks N]`: the 500 Hz HFVC servo process.
//! Everything but argument handling lives in the library (`ExecutorService`).

use std::process::ExitCode;

use clap::Parser;
use sg_hfvc_executor::cli::Cli;
use sg_hfvc_executor::service::{ExecutorService, summary_line};

fn main() -> ExitCode {
    sg_ipc::process::exit_code("sg-hfvc-executor", run(&Cli::parse()))
}

fn run(cli: &Cli) -> Result<(), Box<dyn std::error::Error>> {
    sg_ipc::logging::init("sg-hfvc-executor");
    let setup = sg_config::load_robot_setup(&cli.service.setup)?;
    let started = cli
        .service
        .ipc
        .start(setup.process.iceoryx2_prefix.as_deref())?;
    let mut service = ExecutorService::create(&started.context, &setup, cli.service_options())?;
    sg_ipc::say!("sg-hfvc-executor: ready");
    let summary = service.run(&started.shutdown)?;
    sg_ipc::say!("{}", summary_line(&summary, service.faults()));
    Ok(())
}
