//! `sg-hfvc-executor --setup SETUP.toml [--iceoryx2-prefix P] [--clock monotonic|driver] [--arm]
//! [--wait-for-action] [--poll-interval-us N] [--max-ticks N]`: the 500 Hz HFVC servo process.
//! Everything but argument handling lives in the library (`ExecutorService`).

use std::process::ExitCode;

use clap::Parser;
use sg_hfvc_executor::cli::Cli;
use sg_hfvc_executor::service::{ExecutorService, summary_line};
use sg_ipc::{IpcContext, Shutdown};

fn main() -> ExitCode {
    match run(&Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let mut message = format!("sg-hfvc-executor: error: {e}");
            let mut source = e.source();
            while let Some(s) = source {
                message.push_str(&format!(": {s}"));
                source = s.source();
            }
            eprintln!("{message}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: &Cli) -> Result<(), Box<dyn std::error::Error>> {
    let setup = sg_config::load_robot_setup(&cli.setup)?;
    let ctx = IpcContext::resolve(
        cli.iceoryx2_prefix.as_deref(),
        setup.process.iceoryx2_prefix.as_deref(),
    )?;
    ctx.cleanup_dead_nodes();
    let shutdown = Shutdown::install()?;
    let mut service = ExecutorService::create(&ctx, &setup, cli.service_options())?;
    eprintln!("sg-hfvc-executor: ready");
    let summary = service.run(&shutdown)?;
    eprintln!("{}", summary_line(&summary, service.faults()));
    Ok(())
}
