//! The `sg-arm-driver` command line: load the setup, set up iceoryx2, start and run the driver.

use clap::Parser;
use sg_ipc::ServiceFlags;

use crate::service::{DriverService, RunSummary};

/// `sg-arm-driver`: the UR e-Series (RTDE) and ATI Net F/T driver behind `sg/arm/*`.
#[derive(Debug, Clone, Parser)]
#[command(name = "sg-arm-driver", version, about)]
pub struct Cli {
    /// `--setup` (with `process.driver = "ur5e"` and its `[ur_rtde]` and `[ft_sensor]`
    /// sections, e.g. `config/ur5e-mini40.toml`) and the iceoryx2 flags.
    #[command(flatten)]
    pub service: ServiceFlags,
    /// Connect to the controller and the sensor, print what they report (modes, TCP pose
    /// against the workspace box, sensor rate and wrench) and exit: no program is uploaded and
    /// nothing moves. Run it before the first `sg launch` on a robot.
    #[arg(long)]
    pub probe: bool,
}

/// `--probe`: the report, for stdout.
///
/// # Errors
///
/// A bad setup or a connection that fails.
pub fn probe(cli: &Cli) -> Result<String, Box<dyn std::error::Error>> {
    let setup = sg_config::load_robot_setup(&cli.service.setup)?;
    Ok(crate::probe::probe(&setup)?.to_string())
}

/// Runs the driver until Ctrl-C / SIGTERM (then the arm is stopped first) or an error.
///
/// # Errors
///
/// A bad setup, a connection that fails, a lost link; the message names what and where.
pub fn run(cli: &Cli) -> Result<RunSummary, Box<dyn std::error::Error>> {
    let setup = sg_config::load_robot_setup(&cli.service.setup)?;
    let started = cli
        .service
        .ipc
        .start(setup.process.iceoryx2_prefix.as_deref())?;
    let service = DriverService::start(&started.context, &setup)?;
    let ur = setup.ur_rtde.as_ref();
    sg_ipc::say!(
        "sg-arm-driver: ready (UR {} at {}, controller {}, {} Hz; Net F/T at {}; prefix {})",
        ur.map_or("?", |u| u.address.as_str()),
        ur.map_or(0, |u| u.rtde_port),
        service.controller_version(),
        setup.rates.servo_hz,
        setup.ft_sensor.as_ref().map_or("?", |f| f.address.as_str()),
        started.context.prefix().unwrap_or("(iceoryx2 default)"),
    );
    let summary = service.run(&started.shutdown)?;
    sg_ipc::say!("sg-arm-driver: {}", describe(&summary));
    Ok(summary)
}

/// The one-line exit summary.
#[must_use]
pub fn describe(summary: &RunSummary) -> String {
    let c = &summary.counters;
    let mut line = format!(
        "stopped ({}): {} states, {} set-points, {} refused commands, {} command-loss stops, \
         {} unanswered states, {} program re-uploads; RTDE {} states, {} out of order",
        if summary.stop_confirmed {
            "arm stop confirmed by the program"
        } else {
            "arm stop NOT confirmed by the program"
        },
        c.states,
        c.set_points,
        c.refused_commands,
        c.command_timeouts,
        c.unanswered_states,
        c.reuploads,
        summary.rtde.states,
        summary.rtde.out_of_order,
    );
    if let Some(ft) = &summary.ft {
        line.push_str(&format!(
            "; Net F/T {} samples, {} lost, {} out of order",
            ft.samples, ft.sequence.lost, ft.sequence.out_of_order
        ));
    }
    line
}
