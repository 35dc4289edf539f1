//! `sg-arm-driver --probe`: connect to the controller and the sensor, report what they say, and
//! leave: no program is uploaded, no register written, nothing moves. The commissioning check
//! before the first `sg launch` on a robot (addresses, ports, remote control, the TCP's pose
//! against the workspace box, the sensor's rate, scaling and compensated wrench).

use std::fmt;
use std::time::{Duration, Instant};

use sg_config::RobotSetup;
use sg_msgs::FtSample;

use crate::netft::NetFtCounters;
use crate::service::{self, ServiceError};
use crate::servo_gate::{GateLimits, MeasuredPose};
use crate::ur::rtde::{ControllerVersion, RobotState, RtdeClient};
use crate::ur::safety::SafetyMode;

/// How long the probe listens to the sensor.
pub const FT_LISTEN: Duration = Duration::from_millis(200);

/// What the probe saw.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeReport {
    /// `ur_rtde.address:rtde_port`.
    pub controller: String,
    /// The controller's software version.
    pub controller_version: ControllerVersion,
    /// The newest state package.
    pub robot: RobotState,
    /// The first axis on which the TCP is outside the workspace box, with its coordinate.
    pub outside_workspace: Option<(usize, f64)>,
    /// `ft_sensor.address:port`.
    pub sensor: String,
    /// The last sample (compensated at the measured orientation, no software bias).
    pub ft: Option<FtSample>,
    /// The client's counters after listening [`FT_LISTEN`].
    pub ft_counters: NetFtCounters,
    /// How long the sensor was listened to.
    pub ft_listened: Duration,
}

/// Connects, reads, disconnects.
///
/// # Errors
///
/// [`ServiceError`] naming what failed (missing section, RTDE handshake, no state, Net F/T).
pub fn probe(setup: &RobotSetup) -> Result<ProbeReport, ServiceError> {
    let (ur, ft_config) = service::driver_sections(setup)?;
    let mut rtde = RtdeClient::connect(&service::rtde_config(setup, &ur))?;
    let first = service::next_state(&mut rtde, &ur)?;
    let robot = rtde.receive_newest_state()?.unwrap_or(first);
    let controller_version = rtde.controller_version();
    let _ = rtde.pause();
    drop(rtde);

    let measured = MeasuredPose::from_pose_vector(&robot.actual_tcp_pose);
    let outside_workspace = GateLimits::of_setup(setup).outside(&measured.position_m);
    let sensor = format!("{}:{}", ft_config.address, ft_config.port);
    let no_bias = sg_config::NetFtConfig {
        bias_samples_at_start: 0,
        ..ft_config
    };
    let mut client = service::start_sensor(no_bias, measured.orientation)?;
    let start = Instant::now();
    let mut ft = None;
    while start.elapsed() < FT_LISTEN {
        if let Some(sample) = client.receive()? {
            ft = Some(sample);
        }
    }
    let _ = client.stop_streaming();
    Ok(ProbeReport {
        controller: format!("{}:{}", ur.address, ur.rtde_port),
        controller_version,
        robot,
        outside_workspace,
        sensor,
        ft,
        ft_counters: client.counters(),
        ft_listened: start.elapsed(),
    })
}

fn robot_mode_name(mode: i32) -> &'static str {
    match mode {
        -1 => "no controller",
        0 => "disconnected",
        1 => "confirm safety",
        2 => "booting",
        3 => "power off",
        4 => "power on",
        5 => "idle (brakes on)",
        6 => "backdrive",
        7 => "running",
        8 => "updating firmware",
        _ => "unknown",
    }
}

fn runtime_state_name(state: u32) -> &'static str {
    match state {
        0 => "stopping",
        1 => "stopped",
        2 => "playing",
        3 => "pausing",
        4 => "paused",
        5 => "resuming",
        _ => "unknown",
    }
}

impl fmt::Display for ProbeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = &self.controller_version;
        let r = &self.robot;
        writeln!(
            f,
            "UR controller {} (software {}.{}.{}.{}): robot mode {} ({}), safety mode {} ({:?}), \
             runtime state {} ({})",
            self.controller,
            v.major,
            v.minor,
            v.bugfix,
            v.build,
            r.robot_mode,
            robot_mode_name(r.robot_mode),
            r.safety_mode,
            SafetyMode::from_code(r.safety_mode),
            r.runtime_state,
            runtime_state_name(r.runtime_state),
        )?;
        let p = r.actual_tcp_pose;
        writeln!(
            f,
            "  TCP in base: position [{:.4}, {:.4}, {:.4}] m, rotation vector [{:.4}, {:.4}, {:.4}] rad",
            p[0], p[1], p[2], p[3], p[4], p[5]
        )?;
        match self.outside_workspace {
            None => writeln!(f, "  TCP inside the workspace box")?,
            Some((axis, value)) => writeln!(
                f,
                "  TCP OUTSIDE the workspace box on axis {} ({value:.4} m): the driver would \
                 fault at start; move the arm or fix [limits]",
                ["x", "y", "z"].get(axis).copied().unwrap_or("?")
            )?,
        }
        let c = &self.ft_counters;
        let secs = self.ft_listened.as_secs_f64();
        let rate = if secs > 0.0 {
            c.sequence.accepted as f64 / secs
        } else {
            0.0
        };
        writeln!(
            f,
            "Net F/T {}: {} records in {:.2} s ({rate:.0} Hz), {} lost, {} out of order, {} \
             malformed",
            self.sensor,
            c.sequence.accepted,
            secs,
            c.sequence.lost,
            c.sequence.out_of_order,
            c.malformed
        )?;
        match &self.ft {
            Some(s) => {
                // `+ 0.0` prints a negated zero as 0.000.
                let [fx, fy, fz] = s.force_n_in_tool.map(|v| v + 0.0);
                let [tx, ty, tz] = s.torque_n_m_in_tool.map(|v| v + 0.0);
                let status = s
                    .status()
                    .map_or_else(|e| e.to_string(), |st| format!("{st:?}"));
                write!(
                    f,
                    "  wrench the tool applies, tool frame (gravity and offsets compensated at \
                     this orientation, no bias): F [{fx:.3}, {fy:.3}, {fz:.3}] N, \
                     T [{tx:.4}, {ty:.4}, {tz:.4}] N·m, status {status}"
                )
            }
            None => write!(f, "  no sample"),
        }
    }
}
