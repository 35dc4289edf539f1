//! `sg-pose-estimator --setup SETUP.toml [--task TASK.toml] [--iceoryx2-prefix P]
//! [--measurement-topic NAME [--measurement-gain K]] [--priority P] [--poll-interval-us N]`: the pose
//! estimator process. Everything but argument handling lives in the library.

use std::process::ExitCode;

use clap::Parser;
use sg_geometry::TaskPlane;
use sg_pose_estimator::cli::Cli;
use sg_pose_estimator::fusion::Blend;
use sg_pose_estimator::service::summary_line;
use sg_pose_estimator::task_model::TaskModel;
use sg_pose_estimator::{Estimator, EstimatorService, EstimatorSettings};

fn main() -> ExitCode {
    sg_ipc::process::exit_code("sg-pose-estimator", run(&Cli::parse()))
}

fn run(cli: &Cli) -> Result<(), Box<dyn std::error::Error>> {
    sg_ipc::logging::init("sg-pose-estimator");
    let setup = sg_config::load_robot_setup(&cli.service.setup)?;
    let task_path = cli.task.or(&setup.process.task_file).to_path_buf();
    let task = sg_task::load_task(&task_path)?;
    let plane = TaskPlane::from_axes(
        setup.task_plane.origin_in_base_m,
        setup.task_plane.x_axis_in_base,
        setup.task_plane.y_axis_in_base,
    )?;
    let settings = EstimatorSettings {
        blend: Blend::new(cli.measurement_gain)?,
        priority: cli.priority.into(),
        ..EstimatorSettings::default()
    };
    let fusion = cli.measurement_topic.is_some();
    let estimator = Estimator::new(TaskModel::new(task), plane, settings, fusion)?;
    let started = cli
        .service
        .ipc
        .start(setup.process.iceoryx2_prefix.as_deref())?;
    let mut service = EstimatorService::create(&started.context, estimator, cli.service_options())?;
    sg_ipc::say!("sg-pose-estimator: ready");
    let counters = service.run(&started.shutdown)?;
    sg_ipc::say!("{}", summary_line(&counters));
    Ok(())
}
