//! [`DriverService`]: the real robot behind the driver's topics (ARCHITECTURE.md §3), in place
//! of the simulator: `sg/arm/state` at the controller's 500 Hz, `sg/arm/ft` at the sensor's
//! rate, `sg/arm/command` forwarded through the [`ServoGate`].
//!
//! Start ([`DriverService::start`]), in this order so that nothing moves before everything is
//! up:
//! 1. RTDE: connect, negotiate protocol 2, set up the recipes, start; read one state.
//! 2. Net F/T: connect, start streaming, average the software bias at the measured orientation
//!    (`ft_sensor.bias_samples_at_start`, tool in free space).
//! 3. Upload the URScript servo program and write "idle" registers every cycle until it reports
//!    itself running (`Idle`).
//! 4. The FT thread with its publisher, then the state publisher and the command subscriber.
//!
//! Then [`DriverService::run`], paced by the controller: per output package it publishes
//! `ArmState`, waits up to `ur_rtde.command_wait_s` for the executor's answer to that state,
//! runs the gate and writes the registers. On Ctrl-C / SIGTERM the gate stops the arm; the
//! driver waits (at most `ur_rtde.stop_timeout_s`) until the program reports it stopped, then
//! ends the program, pauses RTDE and stops the sensor stream. A lost link (no state package for
//! `ur_rtde.state_timeout_s`) publishes a `Fault` state and ends the run with an error (the
//! program's own stale-counter watchdog stops the arm on the controller's side).

mod arm_state;
mod ft_thread;

use std::time::{Duration, Instant};

use iceoryx2::node::Node;
use iceoryx2::service::ipc;
use nalgebra::UnitQuaternion;
use sg_config::{NetFtConfig, RobotSetup, UrRtde};
use sg_ipc::{IpcContext, IpcError, Shutdown, monotonic_now_ns};
use sg_msgs::ports::{self, PortError, TopicPublisher, TopicSubscriber};
use sg_msgs::{ArmCommand, ArmState, DriverStatus};

pub use arm_state::{arm_state, driver_status, program_playing, robot_ready};
pub use ft_thread::FtThread;

use crate::netft::{NetFtClient, NetFtCounters, NetFtError};
use crate::servo_gate::{GateLimits, GateOutput, GateState, MeasuredPose, OutputMode, ServoGate};
use crate::ur::rtde::{
    RobotState, RtdeClient, RtdeClientConfig, RtdeCounters, RtdeError, ServoRegisters,
};
use crate::ur::script::{ScriptParams, servo_script, upload_script};
use crate::ur::{ScriptMode, ScriptState, safety};

/// Name of the arm thread's iceoryx2 node.
pub const NODE_NAME: &str = "sg-arm-driver";

/// How often the command wait polls the subscriber.
const COMMAND_POLL: Duration = Duration::from_micros(50);

/// Cycles the driver writes `Exit` before it pauses RTDE (the program reads it within one).
const EXIT_CYCLES: u32 = 5;

/// At most one program re-upload per this long, while the program is not running.
const REUPLOAD_INTERVAL: Duration = Duration::from_secs(1);

/// Why the driver could not start or go on.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ServiceError {
    /// The setup is not a real-robot setup.
    #[error("the setup has no [{0}] section: is process.driver = \"ur5e\"?")]
    MissingSection(&'static str),
    /// The RTDE link failed.
    #[error(transparent)]
    Rtde(#[from] RtdeError),
    /// The URScript program could not be sent.
    #[error("uploading the servo program: {0}")]
    ScriptUpload(String),
    /// The program did not report itself running in time.
    #[error(
        "the servo program did not start within {timeout_s} s (last script state {state}, \
         runtime state {runtime_state}, safety mode {safety_mode}): is the robot powered, \
         brakes released, in remote control, and is the secondary interface reachable on port \
         {port}?"
    )]
    ScriptNotRunning {
        /// `ur_rtde.script_ready_timeout_s`.
        timeout_s: f64,
        /// The last `output_int_register_{o}`.
        state: i32,
        /// The last RTDE `runtime_state`.
        runtime_state: u32,
        /// The last RTDE `safety_mode`.
        safety_mode: i32,
        /// `ur_rtde.script_port`.
        port: u16,
    },
    /// No state package within `ur_rtde.state_timeout_s`.
    #[error("no state from the UR controller for {timeout_s} s: link lost")]
    LinkLost {
        /// `ur_rtde.state_timeout_s`.
        timeout_s: f64,
    },
    /// The Net F/T client failed.
    #[error(transparent)]
    NetFt(#[from] NetFtError),
    /// The software bias did not complete (too few records).
    #[error("the Net F/T software bias got no {samples} records within {timeout_s} s")]
    BiasTimeout {
        /// `ft_sensor.bias_samples_at_start`.
        samples: u32,
        /// The time allowed.
        timeout_s: f64,
    },
    /// The FT thread could not be started.
    #[error("cannot start the FT thread: {0}")]
    Thread(std::io::Error),
    /// The FT thread ended (its error was logged).
    #[error("the FT thread ended")]
    FtThreadEnded,
    /// A node could not be created.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// A topic or port could not be opened (another driver or the simulator already
    /// publishes?), or a sample could not be sent or received.
    #[error(transparent)]
    Port(#[from] PortError),
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DriverCounters {
    /// States published.
    pub states: u64,
    /// New set-points written (the program's counter advanced).
    pub set_points: u64,
    /// Commands the gate refused.
    pub refused_commands: u64,
    /// Stops after command loss.
    pub command_timeouts: u64,
    /// Ticks whose command wait ended without the answer to the state.
    pub unanswered_states: u64,
    /// Program re-uploads after it stopped running.
    pub reuploads: u64,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// The driver's counters.
    pub counters: DriverCounters,
    /// The RTDE client's counters.
    pub rtde: RtdeCounters,
    /// The Net F/T client's counters (absent when its thread failed).
    pub ft: Option<NetFtCounters>,
    /// The gate's state at the end.
    pub final_gate: GateState,
    /// Whether the program confirmed the stop before the driver exited.
    pub stop_confirmed: bool,
}

/// The driver process: RTDE link, servo gate, ports, FT thread.
#[derive(Debug)]
pub struct DriverService {
    rtde: RtdeClient,
    ur: UrRtde,
    script: String,
    gate: ServoGate,
    counter: i32,
    seq: u64,
    robot: RobotState,
    last_state_at: Instant,
    newest_command: Option<ArmCommand>,
    orientation: ft_thread::SharedOrientation,
    counters: DriverCounters,
    ft: Option<FtThread>,
    state_publisher: TopicPublisher<ArmState, ipc::Service>,
    command_subscriber: TopicSubscriber<ArmCommand, ipc::Service>,
    last_upload: Instant,
    logged_status: Option<(DriverStatus, i32)>,
    // Dropped last: the ports above belong to it.
    _node: Node<ipc::Service>,
}

pub(crate) fn duration(seconds: f64) -> Duration {
    Duration::try_from_secs_f64(seconds).unwrap_or(Duration::ZERO)
}

/// The setup's `[ur_rtde]` and `[ft_sensor]` sections.
///
/// # Errors
///
/// [`ServiceError::MissingSection`] when the setup is not a real-robot setup.
pub(crate) fn driver_sections(setup: &RobotSetup) -> Result<(UrRtde, NetFtConfig), ServiceError> {
    let ur = setup
        .ur_rtde
        .clone()
        .ok_or(ServiceError::MissingSection("ur_rtde"))?;
    let ft = setup
        .ft_sensor
        .clone()
        .ok_or(ServiceError::MissingSection("ft_sensor"))?;
    Ok((ur, ft))
}

/// The next state package, or [`ServiceError::LinkLost`] after `ur_rtde.state_timeout_s`.
pub(crate) fn next_state(rtde: &mut RtdeClient, ur: &UrRtde) -> Result<RobotState, ServiceError> {
    rtde.receive_state()?.ok_or(ServiceError::LinkLost {
        timeout_s: ur.state_timeout_s,
    })
}

/// The RTDE client config of a setup: the servo rate as the output frequency, the state
/// timeout as the receive timeout.
#[must_use]
pub fn rtde_config(setup: &RobotSetup, ur: &UrRtde) -> RtdeClientConfig {
    RtdeClientConfig {
        address: ur.address.clone(),
        port: ur.rtde_port,
        frequency_hz: setup.rates.servo_hz,
        register_offset: ur.register_offset,
        connect_timeout: duration(ur.connect_timeout_s),
        receive_timeout: duration(ur.state_timeout_s),
    }
}

/// The program parameters of a setup.
#[must_use]
pub fn script_params(setup: &RobotSetup, ur: &UrRtde) -> ScriptParams {
    let period = setup.rates.servo_period_s();
    // Cycles without a new set-point before the program stops: the command timeout in whole
    // periods (20 ms at 500 Hz = 10 cycles), at least one.
    let cycles = (setup.timeouts.driver_command_timeout_s / period)
        .round()
        .max(1.0);
    ScriptParams {
        register_offset: ur.register_offset,
        servo_period_s: period,
        lookahead_time_s: ur.servo_lookahead_time_s,
        gain: ur.servo_gain,
        stop_deceleration_m_s2: ur.stop_deceleration_m_s2,
        watchdog_cycles: cycles as u32,
        rtde_watchdog_min_hz: ur.rtde_watchdog_min_hz,
    }
}

impl DriverService {
    /// Connects to the robot and the sensor, uploads and starts the program, opens the ports.
    /// Nothing moves: the program waits in `Idle` until the first command.
    ///
    /// # Errors
    ///
    /// [`ServiceError`] naming what failed; every connection made so far is closed.
    pub fn start(context: &IpcContext, setup: &RobotSetup) -> Result<Self, ServiceError> {
        let (ur, ft_config) = driver_sections(setup)?;
        let mut rtde = RtdeClient::connect(&rtde_config(setup, &ur))?;
        let robot = next_state(&mut rtde, &ur)?;
        let measured = MeasuredPose::from_pose_vector(&robot.actual_tcp_pose);
        let client = start_sensor(ft_config, measured.orientation)?;
        let robot = rtde.receive_newest_state()?.unwrap_or(robot);

        let script = servo_script(&script_params(setup, &ur));
        let robot = end_previous_program(&mut rtde, &ur, robot)?;
        upload(&ur, &script)?;
        let robot = wait_until_running(&mut rtde, &ur, robot)?;

        let orientation = std::sync::Arc::new(std::sync::Mutex::new(measured.orientation));
        let ft = FtThread::spawn(context.clone(), client, std::sync::Arc::clone(&orientation))?;
        let node = context.create_node(NODE_NAME)?;
        let state_publisher = ports::open_publisher(&node)?;
        let command_subscriber = ports::open_subscriber(&node)?;
        Ok(Self {
            rtde,
            script,
            gate: ServoGate::new(GateLimits::of_setup(setup)),
            counter: 0,
            seq: 0,
            robot,
            last_state_at: Instant::now(),
            newest_command: None,
            orientation,
            counters: DriverCounters::default(),
            ft: Some(ft),
            state_publisher,
            command_subscriber,
            last_upload: Instant::now(),
            logged_status: None,
            ur,
            _node: node,
        })
    }

    /// The controller's version, as RTDE reported it.
    #[must_use]
    pub fn controller_version(&self) -> String {
        let v = self.rtde.controller_version();
        format!("{}.{}.{}.{}", v.major, v.minor, v.bugfix, v.build)
    }

    /// Runs until `shutdown` (then stops the arm and returns) or an error.
    ///
    /// # Errors
    ///
    /// [`ServiceError::LinkLost`] or an RTDE send or receive error: returned at once (no stop
    /// can be written; the program's stale-counter watchdog stops the arm on the controller).
    /// A port error or the FT thread's end (with its own error): returned after the stop
    /// sequence of a shutdown has run, the arm stopped first.
    pub fn run(mut self, shutdown: &Shutdown) -> Result<RunSummary, ServiceError> {
        let mut stopping_since: Option<Instant> = None;
        let mut exit_cycles = 0u32;
        let mut stop_confirmed = false;
        let mut failure: Option<ServiceError> = None;
        loop {
            let robot = match self.rtde.receive_state() {
                Ok(Some(robot)) => robot,
                Ok(None) => {
                    if self.last_state_at.elapsed() >= duration(self.ur.state_timeout_s) {
                        self.publish_link_lost();
                        return Err(ServiceError::LinkLost {
                            timeout_s: self.ur.state_timeout_s,
                        });
                    }
                    continue;
                }
                Err(e) => {
                    self.publish_link_lost();
                    return Err(e.into());
                }
            };
            self.last_state_at = Instant::now();
            let now_ns = monotonic_now_ns();
            self.robot = robot;
            let measured = MeasuredPose::from_pose_vector(&robot.actual_tcp_pose);
            *self
                .orientation
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner) = measured.orientation;
            let status = driver_status(&robot, self.gate.state());
            self.seq += 1;
            // A failing port or sensor thread ends the run through the stop below, not at once.
            match ports::send(
                &self.state_publisher,
                arm_state(&robot, status, self.seq, now_ns),
            ) {
                Ok(()) => self.counters.states += 1,
                Err(e) => {
                    failure.get_or_insert(e.into());
                }
            }
            if self.ft.as_ref().is_none_or(FtThread::has_ended) {
                failure.get_or_insert(ServiceError::FtThreadEnded);
            }
            if stopping_since.is_none() && (shutdown.requested() || failure.is_some()) {
                self.gate.shutdown();
                stopping_since = Some(Instant::now());
            }
            if let Err(e) = self.wait_for_answer() {
                failure.get_or_insert(e);
            }
            let before = self.gate.state().clone();
            let out = self.gate.tick(
                &measured,
                robot_ready(&robot),
                self.newest_command.as_ref(),
                now_ns,
            );
            self.count(&out, before == GateState::Servoing);
            self.log_changes(&before, status, &robot);
            let script_state = ScriptState::from_code(robot.script_state);
            let mode = match stopping_since {
                Some(_) if stop_confirmed || exit_cycles > 0 => {
                    exit_cycles += 1;
                    ScriptMode::Exit
                }
                _ => script_mode(out.mode),
            };
            self.rtde.send(&ServoRegisters {
                mode: mode.code(),
                counter: self.counter,
                target_pose: out.target_pose,
            })?;
            if let Some(since) = stopping_since {
                // Stopped: the program ran `stopl` and reports it (or it is not running at all).
                if !program_playing(&robot)
                    || matches!(script_state, Some(ScriptState::Stopped) | None)
                {
                    stop_confirmed = true;
                }
                if exit_cycles >= EXIT_CYCLES || since.elapsed() >= duration(self.ur.stop_timeout_s)
                {
                    break;
                }
            } else {
                self.reupload_if_needed(&robot)?;
            }
        }
        let _ = self.rtde.pause();
        let rtde = self.rtde.counters();
        let ft = match self.ft.take().map(FtThread::stop) {
            Some(Ok(counters)) => Some(counters),
            // The sensor thread's own error says more than "the FT thread ended".
            Some(Err(e)) => return Err(e),
            None => None,
        };
        if let Some(e) = failure {
            return Err(e);
        }
        Ok(RunSummary {
            counters: DriverCounters {
                refused_commands: self.gate.refused_commands(),
                ..self.counters
            },
            rtde,
            ft,
            final_gate: self.gate.state().clone(),
            stop_confirmed,
        })
    }

    /// Polls the command subscriber until the answer to the state just published arrives or
    /// `ur_rtde.command_wait_s` passes; keeps the newest command. Waits only while the executor
    /// is in step (it answered the previous state): a silent executor must not delay the
    /// command-loss stop by the wait.
    fn wait_for_answer(&mut self) -> Result<(), ServiceError> {
        let deadline = Instant::now() + duration(self.ur.command_wait_s);
        self.poll_commands()?;
        // In step: the newest command (including what arrived since the last state) answers
        // this state or the previous one.
        let in_step = self
            .newest_command
            .is_some_and(|c| c.answers_state_seq.saturating_add(1) >= self.seq);
        loop {
            if self
                .newest_command
                .is_some_and(|c| c.answers_state_seq >= self.seq)
            {
                return Ok(());
            }
            if !in_step || Instant::now() >= deadline {
                self.counters.unanswered_states += 1;
                return Ok(());
            }
            std::thread::sleep(COMMAND_POLL);
            self.poll_commands()?;
        }
    }

    /// Keeps the newest command received.
    fn poll_commands(&mut self) -> Result<(), ServiceError> {
        if let Some(c) = ports::newest(&self.command_subscriber)? {
            self.newest_command = Some(c);
        }
        Ok(())
    }

    /// Logs what an operator must see: gate transitions (with the refusal's reason), driver
    /// status and safety mode changes, the controller's text messages.
    fn log_changes(&mut self, before: &GateState, status: DriverStatus, robot: &RobotState) {
        let after = self.gate.state();
        if after != before {
            sg_ipc::say!(
                "sg-arm-driver: gate {} -> {}",
                describe_gate(before),
                describe_gate(after)
            );
        }
        if self.logged_status != Some((status, robot.safety_mode)) {
            sg_ipc::say!(
                "sg-arm-driver: status {status:?} (controller safety mode {:?}, robot mode {}, \
                 runtime state {})",
                safety::SafetyMode::from_code(robot.safety_mode),
                robot.robot_mode,
                robot.runtime_state
            );
            self.logged_status = Some((status, robot.safety_mode));
        }
        for message in self.rtde.take_text_messages() {
            sg_ipc::say!("sg-arm-driver: controller says: {message}");
        }
    }

    fn count(&mut self, out: &GateOutput, was_servoing: bool) {
        if out.new_set_point {
            self.counter = self.counter.wrapping_add(1);
            self.counters.set_points += 1;
        }
        if was_servoing
            && *self.gate.state()
                == GateState::Stopped(crate::servo_gate::StopCause::CommandTimeout)
        {
            self.counters.command_timeouts += 1;
        }
    }

    /// After a protective stop is cleared the controller has stopped our program: send it
    /// again (it starts in `Idle`; nothing moves until a fresh command).
    fn reupload_if_needed(&mut self, robot: &RobotState) -> Result<(), ServiceError> {
        let not_running = !program_playing(robot);
        let operational = safety::SafetyMode::from_code(robot.safety_mode).is_operational()
            && robot.robot_mode == safety::ROBOT_MODE_RUNNING;
        if not_running && operational && self.last_upload.elapsed() >= REUPLOAD_INTERVAL {
            self.last_upload = Instant::now();
            self.counters.reuploads += 1;
            upload(&self.ur, &self.script)?;
        }
        Ok(())
    }

    /// The last pose with status `Fault`, stamped when it was measured (so it is also stale).
    fn publish_link_lost(&mut self) {
        self.gate.shutdown();
        self.seq += 1;
        let stamp = monotonic_now_ns()
            .saturating_sub(u64::try_from(self.last_state_at.elapsed().as_nanos()).unwrap_or(0));
        let state = arm_state(&self.robot, DriverStatus::Fault, self.seq, stamp);
        let _ = ports::send(&self.state_publisher, state);
    }
}

/// A gate state for the log.
fn describe_gate(state: &GateState) -> String {
    match state {
        GateState::Idle => "idle".to_owned(),
        GateState::Servoing => "servoing".to_owned(),
        GateState::Stopped(cause) => format!("stopped ({cause:?})"),
        GateState::Faulted(refusal) => format!("FAULT, arm stopped: {refusal}"),
    }
}

/// The program mode of a gate output.
fn script_mode(mode: OutputMode) -> ScriptMode {
    match mode {
        OutputMode::Idle => ScriptMode::Idle,
        OutputMode::Servo => ScriptMode::Servo,
        OutputMode::Stop => ScriptMode::Stop,
    }
}

fn upload(ur: &UrRtde, script: &str) -> Result<(), ServiceError> {
    upload_script(
        &ur.address,
        ur.script_port,
        script,
        duration(ur.connect_timeout_s),
    )
    .map_err(|e| ServiceError::ScriptUpload(e.to_string()))
}

/// A program of an earlier driver may still run (its registers then look like a ready
/// program): tell it to exit and wait until the controller plays nothing, so that the `Idle`
/// the driver waits for after its upload can only come from its own program. A program that
/// does not exit in time (not ours) is replaced by the upload anyway.
fn end_previous_program(
    rtde: &mut RtdeClient,
    ur: &UrRtde,
    mut robot: RobotState,
) -> Result<RobotState, ServiceError> {
    let deadline = Instant::now() + duration(ur.script_ready_timeout_s);
    while program_playing(&robot) && Instant::now() < deadline {
        rtde.send(&ServoRegisters {
            mode: ScriptMode::Exit.code(),
            counter: 0,
            target_pose: robot.actual_tcp_pose,
        })?;
        robot = next_state(rtde, ur)?;
    }
    Ok(robot)
}

/// Writes idle registers every cycle until the program reports `Idle` while the controller
/// plays a program.
fn wait_until_running(
    rtde: &mut RtdeClient,
    ur: &UrRtde,
    mut robot: RobotState,
) -> Result<RobotState, ServiceError> {
    let deadline = Instant::now() + duration(ur.script_ready_timeout_s);
    loop {
        let idle = ServoRegisters {
            mode: ScriptMode::Idle.code(),
            counter: 0,
            target_pose: robot.actual_tcp_pose,
        };
        rtde.send(&idle)?;
        if program_playing(&robot)
            && ScriptState::from_code(robot.script_state) == Some(ScriptState::Idle)
        {
            return Ok(robot);
        }
        if Instant::now() >= deadline {
            return Err(ServiceError::ScriptNotRunning {
                timeout_s: ur.script_ready_timeout_s,
                state: robot.script_state,
                runtime_state: robot.runtime_state,
                safety_mode: robot.safety_mode,
                port: ur.script_port,
            });
        }
        robot = next_state(rtde, ur)?;
    }
}

/// Connects the sensor, starts the stream and takes the software bias at `base_from_tool`.
pub(crate) fn start_sensor(
    config: NetFtConfig,
    base_from_tool: UnitQuaternion<f64>,
) -> Result<NetFtClient, ServiceError> {
    let samples = config.bias_samples_at_start;
    let rate = config.sample_rate_hz;
    let mut client = NetFtClient::connect(config)?;
    client.set_base_from_tool(base_from_tool);
    client.start_streaming()?;
    if samples > 0 {
        let timeout_s = 2.0 * f64::from(samples) / rate + 1.0;
        let deadline = Instant::now() + duration(timeout_s);
        client.start_software_bias(samples as usize);
        while client.is_biasing() {
            if Instant::now() >= deadline {
                return Err(ServiceError::BiasTimeout { samples, timeout_s });
            }
            client.receive()?;
        }
    }
    Ok(client)
}
