//! `sg-mode-planner --setup SETUP.toml [--task TASK.toml] [--iceoryx2-prefix P]
//! [--plan-delay-ms N] [--poll-interval-us N] [--verbose]`: the mode planner process.
//! Everything but argument handling lives in the library (`PlannerService`).

use std::process::ExitCode;

use clap::Parser;
use sg_mode_planner::cli::Cli;
use sg_mode_planner::service::PlannerService;

fn main() -> ExitCode {
    sg_ipc::process::exit_code("sg-mode-planner", run(&Cli::parse()))
}

fn run(cli: &Cli) -> Result<(), Box<dyn std::error::Error>> {
    let setup = sg_config::load_robot_setup(&cli.service.setup)?;
    let task_path = cli.task.or(&setup.process.task_file);
    let task = sg_task::load_task(task_path)?;
    let horizon_s = setup.timeouts.action_valid_for_s;
    for stage in task
        .stages
        .iter()
        .filter(|s| s.replan_period_s >= horizon_s)
    {
        sg_ipc::say!(
            "sg-mode-planner: warning: stage {} replans every {} s, not within the action \
             horizon of {horizon_s} s: the executor will hold between plans",
            stage.name,
            stage.replan_period_s
        );
    }
    let started = cli
        .service
        .ipc
        .start(setup.process.iceoryx2_prefix.as_deref())?;
    let mut service =
        PlannerService::create(&started.context, &setup, task, cli.service_options())?;
    sg_ipc::say!(
        "sg-mode-planner: ready ({}, {} stages)",
        task_path.display(),
        service.planner().task().stages.len()
    );
    let c = service.run(&started.shutdown)?;
    sg_ipc::say!(
        "sg-mode-planner: {} estimates ({} invalid), {} cycles, {} actions, {} without a mode, \
         longest cycle {:.1} ms",
        c.estimates,
        c.invalid_estimates,
        c.cycles,
        c.actions,
        c.failed_plans,
        c.max_plan_time_ns as f64 / 1e6
    );
    Ok(())
}
