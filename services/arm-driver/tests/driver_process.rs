//! The `sg-arm-driver` process against both loopback emulators (the UR controller over RTDE and
//! the Net F/T box over UDP) and real iceoryx2: the state and FT topics, commands reaching the
//! controller at its 500 Hz, the stop after command loss, refusals, the protective stop in
//! `ArmState`, and Ctrl-C stopping the arm before the process exits.
//!
//! Scope: emulators written from the public protocol descriptions, not a real UR5e or Net F/T.
//! Timing bounds allow for this shared 2-core VM; the exact 20 ms boundary is unit-tested with a
//! manual clock (`servo_gate.rs`).

mod emulator;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use emulator::netft::{Freeze, NetFtEmulator, Script};
use emulator::rtde::{ReceivedCommand, RtdeEmulator, RtdeEmulatorOptions};
use iceoryx2::node::Node;
use iceoryx2::service::ipc;
use sg_arm_driver::servo_gate::MeasuredPose;
use sg_arm_driver::ur::{ScriptMode, ScriptState};
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::ports::{self, TopicPublisher, TopicSubscriber};
use sg_msgs::{ArmCommand, ArmState, CommandKind, DriverStatus, FtSample, FtStatus};
use sg_system_tests::{Proc, TempDir};

/// Where the emulated TCP starts: inside the shipped setup's workspace box.
const START_POSE: [f64; 6] = [0.5, 0.0, 0.2, std::f64::consts::PI, 0.0, 0.0];

/// Constant sensor counts: 3 N along the sensor's z (1e6 counts per newton).
const FZ_COUNTS: i32 = 3_000_000;

struct Rig {
    rtde: RtdeEmulator,
    netft: NetFtEmulator,
    prefix: IsolatedPrefix,
    _dir: TempDir,
    setup: PathBuf,
    driver: Proc,
    node: Node<ipc::Service>,
    states: TopicSubscriber<ArmState, ipc::Service>,
    ft: TopicSubscriber<FtSample, ipc::Service>,
    commands: TopicPublisher<ArmCommand, ipc::Service>,
    next_seq: u64,
}

/// The shipped `config/ur5e-mini40.toml` pointed at the emulators: loopback addresses and
/// ports, no gravity compensation or bias (the emulated sensor reads a constant), an absolute
/// task path.
fn setup_text(rtde: &RtdeEmulator, netft: &NetFtEmulator, edits: &[(&str, &str)]) -> String {
    let shipped = std::fs::read_to_string(sg_test_kit::config_path("ur5e-mini40.toml"))
        .expect("the shipped setup");
    let task = sg_test_kit::fig7_task_path();
    let replace = |text: String, from: &str, to: &str| {
        assert!(text.contains(from), "the shipped setup has {from:?}");
        text.replace(from, to)
    };
    let mut t = shipped;
    t = replace(t, "address = \"192.168.1.102\"", "address = \"127.0.0.1\"");
    t = replace(
        t,
        "rtde_port = 30004",
        &format!("rtde_port = {}", rtde.rtde_port()),
    );
    t = replace(
        t,
        "script_port = 30002",
        &format!("script_port = {}", rtde.script_port()),
    );
    t = replace(t, "address = \"192.168.1.1\"", "address = \"127.0.0.1\"");
    t = replace(
        t,
        "port = 49152",
        &format!("port = {}", netft.addr().port()),
    );
    t = replace(t, "sample_rate_hz = 1000.0", "sample_rate_hz = 500.0");
    t = replace(
        t,
        "tool_gravity_in_base_n = [0.014, 0.099, -1.74]",
        "tool_gravity_in_base_n = [0.0, 0.0, 0.0]",
    );
    t = replace(
        t,
        "tool_from_sensor = { position_m = [0.0, 0.0, -0.0654], orientation_wxyz = [1.0, 0.0, 0.0, 0.0] }",
        "tool_from_sensor = { position_m = [0.0, 0.0, 0.0], orientation_wxyz = [1.0, 0.0, 0.0, 0.0] }",
    );
    t = replace(
        t,
        "bias_samples_at_start = 200",
        "bias_samples_at_start = 0",
    );
    t = replace(
        t,
        "task_file = \"tasks/finger-block-pivot.toml\"",
        &format!("task_file = {:?}", task.display().to_string()),
    );
    // Generous start-up on a loaded CI machine.
    t = replace(
        t,
        "script_ready_timeout_s = 2.0",
        "script_ready_timeout_s = 10.0",
    );
    for (from, to) in edits {
        t = replace(t, from, to);
    }
    t
}

/// How a rig starts.
struct RigOptions<'a> {
    tcp_pose: [f64; 6],
    setup_edits: &'a [(&'a str, &'a str)],
}

impl Default for RigOptions<'_> {
    fn default() -> Self {
        Self {
            tcp_pose: START_POSE,
            setup_edits: &[],
        }
    }
}

/// `sg-arm-driver --setup SETUP --iceoryx2-prefix P`, once it is ready.
fn spawn_driver(setup: &std::path::Path, prefix: &IsolatedPrefix) -> Proc {
    let mut driver = Proc::spawn(
        "sg-arm-driver",
        std::path::Path::new(env!("CARGO_BIN_EXE_sg-arm-driver")),
        &[
            "--setup",
            setup.to_str().expect("utf-8 path"),
            "--iceoryx2-prefix",
            prefix.prefix(),
        ],
    );
    driver.wait_for_line("sg-arm-driver: ready", Duration::from_secs(30));
    driver
}

impl Rig {
    fn start(tag: &str) -> Self {
        Self::start_with(tag, &RigOptions::default())
    }

    /// The emulators, the setup pointing at them, and the driver (ready).
    fn emulators(
        tag: &str,
        options: &RigOptions,
    ) -> (RtdeEmulator, NetFtEmulator, TempDir, PathBuf) {
        let rtde = RtdeEmulator::start(RtdeEmulatorOptions {
            initial_tcp_pose: options.tcp_pose,
            ..RtdeEmulatorOptions::default()
        });
        let netft = NetFtEmulator::start(500.0, Arc::new(|_| [0, 0, FZ_COUNTS, 0, 0, 0]) as Script);
        let dir = TempDir::new(tag);
        let setup = dir.file("ur5e-emulated.toml");
        std::fs::write(&setup, setup_text(&rtde, &netft, options.setup_edits))
            .expect("write the setup");
        (rtde, netft, dir, setup)
    }

    fn start_with(tag: &str, options: &RigOptions) -> Self {
        let (rtde, netft, dir, setup) = Self::emulators(tag, options);
        let prefix = IsolatedPrefix::new(tag);
        let driver = spawn_driver(&setup, &prefix);
        let node = prefix.context().create_node("driver_test").expect("node");
        let states = ports::open_subscriber(&node).expect("state subscriber");
        let ft = ports::open_subscriber(&node).expect("ft subscriber");
        let commands = ports::open_publisher(&node).expect("command publisher");
        Self {
            rtde,
            netft,
            prefix,
            _dir: dir,
            setup,
            driver,
            node,
            states,
            ft,
            commands,
            next_seq: 1,
        }
    }

    /// The next state the driver publishes (within 2 s).
    fn next_state(&self) -> ArmState {
        let end = Instant::now() + Duration::from_secs(2);
        while Instant::now() < end {
            if let Some(s) = ports::receive(&self.states).expect("receive state") {
                return s;
            }
            std::thread::sleep(Duration::from_micros(20));
        }
        panic!("no ArmState within 2 s:\n{}", self.driver.stderr());
    }

    /// Answers the next state with a command `dx` metres from the measured pose; returns the
    /// state and when the command was sent.
    fn answer(&mut self, kind: CommandKind, dx: f64) -> (ArmState, Instant) {
        let state = self.next_state();
        let mut target = state.position_m_in_base;
        target[0] += dx;
        let command = ArmCommand {
            seq: self.next_seq,
            stamp_ns: sg_ipc::monotonic_now_ns(),
            answers_state_seq: state.seq,
            target_position_m_in_base: target,
            target_orientation_wxyz_in_base: state.orientation_wxyz_in_base,
            kind: kind.as_u8(),
        };
        self.next_seq += 1;
        ports::send(&self.commands, command).expect("send command");
        (state, Instant::now())
    }

    /// Waits until a state satisfies `done` (within `timeout`).
    fn state_until(&self, timeout: Duration, done: impl Fn(&ArmState) -> bool) -> ArmState {
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            let s = self.next_state();
            if done(&s) {
                return s;
            }
        }
        panic!(
            "no state as expected within {timeout:?}:\n{}",
            self.driver.stderr()
        );
    }
}

fn status(s: &ArmState) -> DriverStatus {
    s.status().expect("a valid status code")
}

#[test]
fn states_and_ft_samples_are_published_and_nothing_moves_before_a_command() {
    let rig = Rig::start("dstate");
    let s = rig.state_until(Duration::from_secs(2), |_| true);
    s.validate().expect("valid ArmState");
    assert_eq!(status(&s), DriverStatus::Idle, "no command yet");
    assert_eq!(s.safety_mode, 1, "the controller's NORMAL safety mode");
    let measured = MeasuredPose::from_pose_vector(&START_POSE);
    for (got, want) in s.position_m_in_base.iter().zip(START_POSE) {
        assert!((got - want).abs() < 1e-12);
    }
    let q = measured.orientation.quaternion();
    let dot = q.w * s.orientation_wxyz_in_base[0]
        + q.i * s.orientation_wxyz_in_base[1]
        + q.j * s.orientation_wxyz_in_base[2]
        + q.k * s.orientation_wxyz_in_base[3];
    assert!(
        (dot.abs() - 1.0).abs() < 1e-12,
        "the rotation vector's orientation"
    );

    // The FT thread: 3 N on the sensor's z, identity mounting -> the robot applies -3 N.
    let end = Instant::now() + Duration::from_secs(2);
    let sample = loop {
        if let Some(f) = ports::newest(&rig.ft).expect("receive ft") {
            break f;
        }
        assert!(
            Instant::now() < end,
            "no FtSample:\n{}",
            rig.driver.stderr()
        );
        std::thread::sleep(Duration::from_millis(2));
    };
    assert_eq!(sample.status().expect("code"), FtStatus::Ok);
    assert!((sample.force_n_in_tool[2] + 3.0).abs() < 1e-9, "{sample:?}");
    // Nothing commanded: the program is idle and the arm has not moved.
    assert!(!rig.rtde.is_moving());
    assert!(
        rig.rtde
            .commands()
            .iter()
            .all(|c| c.mode == ScriptMode::Idle.code())
    );
    assert_eq!(rig.rtde.uploaded_scripts().len(), 1);
    drop(rig.node);
}

/// How one trial of the command-loss test went.
struct LossTrial {
    /// Servo packages the controller received.
    servo: Vec<ReceivedCommand>,
    /// The largest gap between two new set-points while servoing, in controller cycles: more
    /// than a few means the machine stalled the test or the driver (the VM's scheduler does
    /// that for ~100 ms now and then), and the trial says nothing about the driver.
    largest_gap_cycles: u64,
    /// Controller cycle of the last new set-point.
    last_command_cycle: u64,
    /// The first stop after it: (cycle, what), the program's own trip or the driver's Stop.
    first_stop: Option<(u64, &'static str)>,
    /// Controller cycle of the driver's first Stop package after the last command.
    driver_stop_cycle: Option<u64>,
    rig: Rig,
}

/// One second of commands (+0.1 mm per tick along x, each answering a state), then silence.
fn command_loss_trial(tag: &str) -> LossTrial {
    let mut rig = Rig::start(tag);
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(1) {
        rig.answer(CommandKind::Servo, 1e-4);
    }
    let running = rig.state_until(Duration::from_millis(100), |_| true);
    assert_eq!(status(&running), DriverStatus::Running);
    let stopped = rig.state_until(Duration::from_secs(2), |s| status(s) == DriverStatus::Idle);
    assert_eq!(status(&stopped), DriverStatus::Idle);
    std::thread::sleep(Duration::from_millis(50));
    let commands = rig.rtde.commands();
    let servo: Vec<ReceivedCommand> = commands
        .iter()
        .copied()
        .filter(|c| c.mode == ScriptMode::Servo.code())
        .collect();
    let advances = counter_advances(&servo);
    let largest_gap_cycles = largest_gap(&advances);
    let last_command_cycle = advances.last().copied().unwrap_or(0);
    let first_stop = rig
        .rtde
        .stop_events()
        .into_iter()
        .find(|(_, cycle, _)| *cycle > last_command_cycle)
        .map(|(_, cycle, what)| (cycle, what));
    let driver_stop_cycle = commands
        .iter()
        .find(|c| c.cycle > last_command_cycle && c.mode == ScriptMode::Stop.code())
        .map(|c| c.cycle);
    LossTrial {
        servo,
        largest_gap_cycles,
        last_command_cycle,
        first_stop,
        driver_stop_cycle,
        rig,
    }
}

#[test]
fn commands_reach_the_controller_once_per_cycle_and_command_loss_stops_the_arm() {
    // Judged in the emulated controller's cycles, not in wall time; a trial the machine
    // stalled is repeated (up to three times), since it tests the scheduler, not the driver.
    let mut trial = command_loss_trial("dloss");
    for attempt in 1..3 {
        if trial.largest_gap_cycles <= 5 {
            break;
        }
        eprintln!(
            "trial {attempt} stalled ({} cycles between set-points): repeating",
            trial.largest_gap_cycles
        );
        trial = command_loss_trial(&format!("dloss{attempt}"));
    }
    let servo = &trial.servo;
    assert!(servo.len() >= 400, "{} servo packages", servo.len());
    // Counters advance by one per new set-point and never skip back.
    assert!(
        servo
            .windows(2)
            .all(|w| w[1].counter == w[0].counter || w[1].counter == w[0].counter + 1)
    );
    // One input package per controller cycle: the driver answers every state the controller
    // sends, paced by the controller whatever the executor does.
    let (first, last) = (servo.first().expect("servo"), servo.last().expect("servo"));
    let cycles = last.cycle - first.cycle;
    let span_s = last.at.duration_since(first.at).as_secs_f64();
    eprintln!(
        "{} command packages for {} controller cycles ({:.1} packages/s of wall time; the rate \
         is a benchmark, see docs/BENCHMARKS.md); largest gap between set-points {} cycles",
        servo.len(),
        cycles + 1,
        (servo.len() - 1) as f64 / span_s,
        trial.largest_gap_cycles
    );
    assert!(
        (servo.len() as u64).abs_diff(cycles + 1) <= 2 + cycles / 50,
        "one command package per controller cycle: {} for {} cycles",
        servo.len(),
        cycles + 1
    );
    assert!(
        trial.largest_gap_cycles <= 5,
        "every trial stalled: {} cycles between set-points",
        trial.largest_gap_cycles
    );
    // The stop after the last set-point: the program's stale-counter trip after exactly 10
    // cycles (driver_command_timeout_s = 20 ms), or the driver's own Stop if it came first.
    let (stop_cycle, what) = trial.first_stop.expect("a stop after the last command");
    let after = stop_cycle - trial.last_command_cycle;
    eprintln!(
        "command loss: {what} {after} cycles after the last set-point; the driver's Stop \
         {:?} cycles after it",
        trial
            .driver_stop_cycle
            .map(|c| c - trial.last_command_cycle)
    );
    assert!(
        (1..=11).contains(&after),
        "stop {after} cycles after the last command"
    );
    assert!(
        trial.driver_stop_cycle.is_some(),
        "the driver wrote Stop once its commands stopped"
    );
    assert!(!trial.rig.rtde.is_moving());

    // A fresh command resumes servoing.
    for _ in 0..5 {
        trial.rig.answer(CommandKind::Hold, 0.0);
    }
    let resumed = trial.rig.state_until(Duration::from_millis(500), |s| {
        status(s) == DriverStatus::Running
    });
    assert_eq!(status(&resumed), DriverStatus::Running);
}

#[test]
fn an_oversized_step_is_refused_the_arm_stops_and_the_fault_latches() {
    let mut rig = Rig::start("dstep");
    for _ in 0..20 {
        rig.answer(CommandKind::Servo, 0.0);
    }
    let before = rig.rtde.tcp_pose();
    let (_, sent) = rig.answer(CommandKind::Servo, 0.006); // 6 mm > the 5 mm limit
    let fault = rig.state_until(Duration::from_secs(1), |s| status(s) == DriverStatus::Fault);
    assert_eq!(status(&fault), DriverStatus::Fault);
    for _ in 0..10 {
        rig.answer(CommandKind::Servo, 0.0); // good commands no longer move the arm
    }
    let after = rig.rtde.tcp_pose();
    assert!(
        (after[0] - before[0]).abs() < 1e-9,
        "the arm did not follow the refused target"
    );
    let stop_mode = rig
        .rtde
        .commands()
        .into_iter()
        .find(|c| c.at > sent && c.mode == ScriptMode::Stop.code());
    assert!(stop_mode.is_some(), "the driver wrote Stop");
    assert!(
        rig.rtde
            .commands()
            .iter()
            .all(|c| c.target_pose[0] < START_POSE[0] + 0.005),
        "the refused target never reached the controller"
    );
}

#[test]
fn a_protective_stop_is_surfaced_in_arm_state() {
    let mut rig = Rig::start("dpstop");
    for _ in 0..10 {
        rig.answer(CommandKind::Servo, 0.0);
    }
    rig.rtde.set_safety_mode(3);
    let s = rig.state_until(Duration::from_secs(1), |s| {
        status(s) == DriverStatus::ProtectiveStop
    });
    assert_eq!(s.safety_mode, 3);
    rig.rtde.set_safety_mode(7);
    let s = rig.state_until(Duration::from_secs(1), |s| {
        status(s) == DriverStatus::EmergencyStop
    });
    assert_eq!(s.safety_mode, 7);
    rig.rtde.set_safety_mode(1);
    let s = rig.state_until(Duration::from_secs(1), |s| {
        status(s) != DriverStatus::EmergencyStop
    });
    assert_eq!(
        status(&s),
        DriverStatus::Idle,
        "recovered, but nothing moves without a fresh command"
    );
}

#[test]
fn ctrl_c_stops_the_arm_before_the_process_exits() {
    let mut rig = Rig::start("dctrlc");
    for _ in 0..50 {
        rig.answer(CommandKind::Servo, 1e-4);
    }
    assert!(rig.rtde.is_moving(), "servoing before the signal");
    // Keep commanding while the signal lands, as the executor would.
    rig.driver.signal("INT");
    let signalled = Instant::now();
    while rig.driver.is_running() && signalled.elapsed() < Duration::from_secs(3) {
        if let Some(s) = ports::receive(&rig.states).expect("receive") {
            let command = ArmCommand {
                seq: rig.next_seq,
                stamp_ns: sg_ipc::monotonic_now_ns(),
                answers_state_seq: s.seq,
                target_position_m_in_base: s.position_m_in_base,
                target_orientation_wxyz_in_base: s.orientation_wxyz_in_base,
                kind: CommandKind::Servo.as_u8(),
            };
            rig.next_seq += 1;
            ports::send(&rig.commands, command).expect("send");
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    let exit = rig.driver.wait_exit(Duration::from_secs(5));
    assert!(exit.success(), "{exit}:\n{}", rig.driver.stderr());
    let events = rig.rtde.stop_events();
    let stopl = events
        .iter()
        .position(|(_, _, what)| *what == "stopl")
        .expect("the program ran stopl");
    let disconnect = events
        .iter()
        .position(|(_, _, what)| *what == "disconnect" || *what == "exit");
    if let Some(d) = disconnect {
        assert!(
            stopl < d,
            "stopped before the program ended or the link closed: {events:?}"
        );
    }
    assert!(!rig.rtde.is_moving());
    let states = rig.rtde.script_states();
    assert!(
        states.iter().any(|(_, _, s)| *s == ScriptState::Stopped),
        "the program reported Stopped: {states:?}"
    );
    assert!(
        rig.driver
            .stderr()
            .contains("arm stop confirmed by the program"),
        "{}",
        rig.driver.stderr()
    );
    let _ = rig.prefix.prefix();
}

/// The controller cycles at which the set-point counter advanced (one new set-point each).
fn counter_advances(servo: &[ReceivedCommand]) -> Vec<u64> {
    servo
        .windows(2)
        .filter(|w| w[1].counter != w[0].counter)
        .map(|w| w[1].cycle)
        .collect()
}

/// The largest gap between two advances, in controller cycles (`u64::MAX` for fewer than two).
fn largest_gap(advances: &[u64]) -> u64 {
    advances
        .windows(2)
        .map(|w| w[1] - w[0])
        .max()
        .unwrap_or(u64::MAX)
}

/// A stop the emulated controller recorded: when, in which cycle, what.
type StopEvent = (Instant, u64, &'static str);

/// 50 commands, then SIGKILL: the servo packages and the stop events the controller saw.
fn killed_driver_trial(tag: &str) -> (Rig, Vec<ReceivedCommand>, Vec<StopEvent>) {
    let mut rig = Rig::start(tag);
    for _ in 0..50 {
        rig.answer(CommandKind::Servo, 1e-4);
    }
    rig.driver.signal("KILL");
    rig.driver.wait_exit(Duration::from_secs(5));
    std::thread::sleep(Duration::from_millis(300));
    let servo: Vec<ReceivedCommand> = rig
        .rtde
        .commands()
        .into_iter()
        .filter(|c| c.mode == ScriptMode::Servo.code())
        .collect();
    let events = rig.rtde.stop_events();
    (rig, servo, events)
}

#[test]
fn a_killed_driver_leaves_the_stop_to_the_program_on_the_controller() {
    // Judged in the controller's cycles; a trial whose commands the machine stalled (the
    // program then trips mid-stream, as it should) is repeated, up to three times.
    let (mut rig, mut servo, mut events) = killed_driver_trial("dkill");
    for attempt in 1..3 {
        let gap = largest_gap(&counter_advances(&servo));
        if gap <= 5 {
            break;
        }
        eprintln!("trial {attempt} stalled ({gap} cycles between set-points): repeating");
        (rig, servo, events) = killed_driver_trial(&format!("dkill{attempt}"));
    }
    let advances = counter_advances(&servo);
    assert!(largest_gap(&advances) <= 5, "every trial stalled");
    let last_advance = *advances.last().expect("set-points");
    // The program stops the arm on its own: its stale-counter watchdog, 10 cycles after the
    // last new set-point; then the controller's RTDE watchdog (10 Hz) ends the program.
    let (stop_cycle, what) = events
        .iter()
        .find(|(_, cycle, _)| *cycle >= last_advance)
        .map(|(_, c, w)| (*c, *w))
        .unwrap_or_else(|| panic!("no stop after the last set-point: {events:?}"));
    eprintln!(
        "driver SIGKILLed: the program stopped the arm ({what}) {} cycles after the last set-point",
        stop_cycle - last_advance
    );
    assert_eq!(what, "watchdog", "{events:?}");
    assert!(
        (10..=11).contains(&(stop_cycle - last_advance)),
        "the program's 10-cycle watchdog: {events:?}"
    );
    assert!(
        events
            .iter()
            .any(|(_, cycle, what)| *what == "disconnect" && *cycle > stop_cycle),
        "then the RTDE watchdog ends the program: {events:?}"
    );
    assert!(!rig.rtde.is_moving() && !rig.rtde.program_running());
}

#[test]
fn a_lost_link_publishes_a_fault_and_the_driver_exits_with_an_error() {
    let mut rig = Rig::start("dlink");
    for _ in 0..10 {
        rig.answer(CommandKind::Servo, 0.0);
    }
    rig.rtde.freeze(true);
    let frozen = Instant::now();
    let exit = rig.driver.wait_exit(Duration::from_secs(5));
    let after_s = frozen.elapsed().as_secs_f64();
    assert!(!exit.success(), "a lost link is an error exit");
    assert!(
        rig.driver.stderr().contains("link lost"),
        "{}",
        rig.driver.stderr()
    );
    assert!(
        after_s >= 0.1,
        "not before ur_rtde.state_timeout_s ({after_s} s)"
    );
    // The last state says Fault (the history sample outlives nothing: read what arrived).
    let mut last = None;
    while let Some(s) = ports::receive(&rig.states).expect("receive") {
        last = Some(s);
    }
    let last = last.expect("states were published");
    assert_eq!(status(&last), DriverStatus::Fault);
}

#[test]
fn a_silent_sensor_turns_ft_samples_stale_within_the_configured_time() {
    let rig = Rig::start("dftst");
    let wait_fresh = |what: &str| {
        let end = Instant::now() + Duration::from_secs(2);
        while ports::newest(&rig.ft)
            .expect("ft")
            .is_none_or(|f| f.status != FtStatus::Ok.as_u8())
        {
            assert!(Instant::now() < end, "{what}");
            std::thread::sleep(Duration::from_millis(1));
        }
    };
    wait_fresh("no fresh FtSample");
    // Never before the configured 10 ms; within 20 ms unless the machine stalled this test or
    // the driver (the VM's scheduler takes ~100 ms now and then): such a trial is repeated,
    // up to three times.
    let mut after_ms = f64::INFINITY;
    for attempt in 0..3 {
        rig.netft.control().freeze = Freeze::Silent;
        let silent = Instant::now();
        let stale = loop {
            if let Some(f) = ports::newest(&rig.ft).expect("ft")
                && f.status == FtStatus::Stale.as_u8()
            {
                break Instant::now();
            }
            assert!(silent.elapsed() < Duration::from_secs(2), "never stale");
            std::thread::sleep(Duration::from_micros(200));
        };
        after_ms = stale.duration_since(silent).as_secs_f64() * 1e3;
        eprintln!(
            "silent sensor (trial {attempt}): Stale {after_ms:.2} ms after the stream went silent \
             (stale_after_s = 0.01; the last record came up to one 2 ms period before)"
        );
        // 10 ms after the last record, which came up to one period before the silence.
        assert!(after_ms >= 7.5, "stale too early: {after_ms} ms");
        rig.netft.control().freeze = Freeze::No;
        wait_fresh("fresh again once records flow");
        if after_ms <= 20.0 {
            break;
        }
    }
    assert!(after_ms <= 20.0, "every trial stalled: {after_ms} ms");
}

#[test]
fn a_new_driver_ends_the_program_an_old_one_left_running_before_uploading_its_own() {
    // A slow controller watchdog, so the killed driver's program is still playing.
    let mut rig = Rig::start_with(
        "dagain",
        &RigOptions {
            setup_edits: &[("rtde_watchdog_min_hz = 10.0", "rtde_watchdog_min_hz = 0.2")],
            ..RigOptions::default()
        },
    );
    for _ in 0..10 {
        rig.answer(CommandKind::Servo, 0.0);
    }
    rig.driver.signal("KILL");
    rig.driver.wait_exit(Duration::from_secs(5));
    std::thread::sleep(Duration::from_millis(100));
    assert!(
        rig.rtde.program_running(),
        "the old program still plays (tripped)"
    );
    let second = spawn_driver(&rig.setup, &rig.prefix);
    let events = rig.rtde.stop_events();
    assert!(
        events.iter().any(|(_, _, what)| *what == "exit"),
        "the old program was told to exit: {events:?}"
    );
    assert_eq!(rig.rtde.uploaded_scripts().len(), 2);
    assert!(rig.rtde.program_running());
    let states = rig.rtde.script_states();
    assert_eq!(
        states.last().map(|(_, _, s)| *s),
        Some(ScriptState::Idle),
        "the new program waits: {states:?}"
    );
    drop(second);
}

#[test]
fn sg_launch_runs_the_process_set_on_the_emulated_robot_and_ctrl_c_stops_the_arm() {
    // The fingertip on top of the block, as in the simulator's Fig. 7 world: plane (0, 0.1),
    // the hand frame the plane frame (a quarter turn about the base x axis).
    let on_the_block = [0.5, 0.0, 0.12, std::f64::consts::FRAC_PI_2, 0.0, 0.0];
    // The emulators and the whole set share a loaded 2-core machine here: a ~100 ms scheduler
    // stall must not end this run (the strict values have tests of their own: the lost link,
    // the stale inputs); this test is about the chain and Ctrl-C.
    let tolerant = [
        ("state_timeout_s = 0.1 ", "state_timeout_s = 1.0 "),
        (
            "driver_command_timeout_s = 0.02  # no new command for 20 ms -> the arm is stopped (UR's own default)",
            "driver_command_timeout_s = 0.02\ninput_gap_hold_s = 0.5",
        ),
    ];
    let options = RigOptions {
        tcp_pose: on_the_block,
        setup_edits: &tolerant,
    };
    let (rtde, _netft, _dir, setup) = Rig::emulators("dlaunch", &options);
    let prefix = IsolatedPrefix::new("dlaunch");
    let mut launch = Proc::spawn(
        "sg launch",
        &sg_system_tests::binary("sg"),
        &[
            "launch",
            setup.to_str().expect("utf-8 path"),
            "--iceoryx2-prefix",
            prefix.prefix(),
        ],
    );
    launch.wait_for_line("planner ready", Duration::from_secs(60));
    // The executor's commands reach the controller: the program servoes.
    let end = Instant::now() + Duration::from_secs(5);
    while !rtde.is_moving() {
        assert!(
            Instant::now() < end,
            "the program never servoed:\n{}",
            launch.stderr()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(500));
    launch.signal("INT");
    let exit = launch.wait_exit(Duration::from_secs(30));
    let log = launch.stderr();
    assert!(exit.success(), "{exit}:\n{log}");
    assert!(!rtde.is_moving() && !rtde.program_running(), "{log}");
    assert!(
        log.contains("[driver] sg-arm-driver: stopped (arm stop confirmed by the program)"),
        "{log}"
    );
    // The whole chain ran: driver → estimator → planner → executor → driver → controller.
    assert!(log.contains("Planned mode sff"), "{log}");
    let servo = rtde
        .commands()
        .iter()
        .filter(|c| c.mode == ScriptMode::Servo.code())
        .count();
    eprintln!("sg launch on the emulated UR5e: {servo} servo packages before Ctrl-C");
    assert!(servo > 100, "{servo}");
}

#[test]
fn probe_reports_what_the_robot_and_sensor_say_and_moves_nothing() {
    let outside = [0.5, 0.0, 0.01, std::f64::consts::PI, 0.0, 0.0]; // below the box's 0.02 m
    let options = RigOptions {
        tcp_pose: outside,
        ..RigOptions::default()
    };
    let (rtde, _netft, _dir, setup) = Rig::emulators("dprobe", &options);
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_sg-arm-driver"))
        .args(["--setup", setup.to_str().expect("utf-8"), "--probe"])
        .output()
        .expect("run --probe");
    let report = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{report}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    eprintln!("{report}");
    assert!(report.contains("software 5."), "{report}");
    assert!(
        report.contains("robot mode 7 (running), safety mode 1 (Normal)"),
        "{report}"
    );
    assert!(
        report.contains("position [0.5000, 0.0000, 0.0100] m"),
        "{report}"
    );
    assert!(
        report.contains("TCP OUTSIDE the workspace box on axis z (0.0100 m)"),
        "{report}"
    );
    // 3 N on the sensor's z with an identity mounting: the tool applies -3 N.
    assert!(report.contains("F [0.000, 0.000, -3.000] N"), "{report}");
    assert!(report.contains("status Ok"), "{report}");
    assert!(
        rtde.uploaded_scripts().is_empty(),
        "the probe uploads nothing"
    );
    assert!(rtde.commands().is_empty(), "the probe writes no register");
    assert!(!rtde.is_moving());
}

#[test]
fn after_a_protective_stop_is_cleared_the_driver_restarts_its_program_and_waits_for_a_command() {
    let mut rig = Rig::start("drecov");
    for _ in 0..20 {
        rig.answer(CommandKind::Servo, 0.0);
    }
    assert!(rig.rtde.is_moving());
    rig.rtde.protective_stop();
    let s = rig.state_until(Duration::from_secs(1), |s| {
        status(s) == DriverStatus::ProtectiveStop
    });
    assert_eq!(s.safety_mode, 3);
    assert!(!rig.rtde.is_moving() && !rig.rtde.program_running());
    // Still stopped: commands keep coming (an executor that has not latched yet) and go
    // nowhere; the driver does not re-upload while the safety stop lasts.
    for _ in 0..200 {
        rig.answer(CommandKind::Hold, 0.0);
    }
    assert_eq!(
        rig.rtde.uploaded_scripts().len(),
        1,
        "no upload during the stop"
    );
    // The operator clears it on the pendant: the driver sends its program again (at most once
    // a second), which waits in Idle; nothing moves until a fresh command.
    rig.rtde.set_safety_mode(1);
    let end = Instant::now() + Duration::from_secs(3);
    while rig.rtde.uploaded_scripts().len() < 2 {
        assert!(
            Instant::now() < end,
            "no re-upload:\n{}",
            rig.driver.stderr()
        );
        rig.next_state();
    }
    let idle = rig.state_until(Duration::from_secs(2), |s| {
        status(s) == DriverStatus::Idle && rig.rtde.program_running()
    });
    assert_eq!(idle.safety_mode, 1);
    assert!(!rig.rtde.is_moving());
    for _ in 0..5 {
        rig.answer(CommandKind::Hold, 0.0);
    }
    rig.state_until(Duration::from_secs(1), |s| {
        status(s) == DriverStatus::Running
    });
    assert!(rig.rtde.is_moving(), "servoing again after a fresh command");
    let log = rig.driver.stderr();
    assert!(
        log.contains("status ProtectiveStop (controller safety mode ProtectiveStop"),
        "{log}"
    );
    assert!(
        log.contains("gate servoing -> stopped (RobotNotReady)"),
        "{log}"
    );
}
