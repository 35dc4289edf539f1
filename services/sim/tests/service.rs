//! The service over real iceoryx2, in-process, each test on its own prefix: lockstep pacing,
//! published payloads, malformed commands, real-time command timeout.

use std::time::Duration;

use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::service::ipc;
use sg_geometry::{Pose2, TaskPlane, Vector2};
use sg_ipc::monotonic_now_ns;
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{ArmCommand, ArmState, DriverStatus, FtSample, SimTruth, qos};
use sg_sim::command::servo_command;
use sg_sim::{Pacing, SimConfig, SimService, StepOutcome};

fn config(pacing: Pacing) -> SimConfig {
    let setup = sg_test_kit::fig7_setup();
    let world = setup.load_world().expect("loads").expect("a sim setup");
    let mut config = SimConfig::from_setup(&setup, world).expect("valid plane");
    config.pacing = pacing;
    config
}

/// The executor's side of the topics.
struct Executor {
    states: Subscriber<ipc::Service, ArmState, ()>,
    ft: Subscriber<ipc::Service, FtSample, ()>,
    truth: Subscriber<ipc::Service, SimTruth, ()>,
    commands: Publisher<ipc::Service, ArmCommand, ()>,
    plane: TaskPlane,
    seq: u64,
    _node: Node<ipc::Service>,
}

impl Executor {
    fn new(iso: &IsolatedPrefix, plane: TaskPlane) -> Self {
        let node = iso.context().create_node("test-executor").expect("node");
        Self {
            states: qos::open::<sg_msgs::ArmState, _>(&node)
                .expect("open")
                .subscriber_builder()
                .create()
                .expect("subscriber"),
            ft: qos::open::<sg_msgs::FtSample, _>(&node)
                .expect("open")
                .subscriber_builder()
                .create()
                .expect("subscriber"),
            truth: qos::open::<sg_msgs::SimTruth, _>(&node)
                .expect("open")
                .subscriber_builder()
                .create()
                .expect("subscriber"),
            commands: qos::open::<sg_msgs::ArmCommand, _>(&node)
                .expect("open")
                .publisher_builder()
                .create()
                .expect("publisher"),
            plane,
            seq: 0,
            _node: node,
        }
    }

    /// The newest (state, ft, truth) waiting, if a state is waiting.
    fn receive(&self) -> Option<(ArmState, FtSample, SimTruth)> {
        fn newest<T: Copy + std::fmt::Debug + iceoryx2::prelude::ZeroCopySend>(
            s: &Subscriber<ipc::Service, T, ()>,
        ) -> Option<T> {
            let mut out = None;
            while let Some(sample) = s.receive().expect("receive") {
                out = Some(*sample.payload());
            }
            out
        }
        let state = newest(&self.states)?;
        let ft = newest(&self.ft).expect("an FT sample with every state");
        let truth = newest(&self.truth).expect("a truth sample with every state");
        Some((state, ft, truth))
    }

    fn send(&mut self, mut command: ArmCommand) {
        self.seq += 1;
        command.seq = self.seq;
        self.commands.send_copy(command).expect("send");
    }

    fn servo(&mut self, target: &Pose2, answers: u64) {
        let command = servo_command(&self.plane, target, 0, monotonic_now_ns(), answers);
        self.send(command);
    }
}

fn flange_of(state: &ArmState, plane: &TaskPlane) -> Pose2 {
    let tool = sg_geometry::ToolPose {
        position_m_in_base: state.position_m_in_base,
        orientation_wxyz_in_base: state.orientation_wxyz_in_base,
    };
    plane.project(&tool.to_isometry()).0
}

#[test]
fn lockstep_advances_one_tick_per_answer_and_the_flange_follows() {
    let iso = IsolatedPrefix::new("simls");
    let config = config(Pacing::Lockstep);
    let plane = config.plane;
    let mut service = SimService::create(iso.context(), config).expect("service");
    let mut exec = Executor::new(&iso, plane);
    // The subscribers joined after tick 0 was sent: waiting delivers it from the history.
    assert_eq!(service.step().expect("step"), StepOutcome::Waiting);
    let (state, ft, truth) = exec.receive().expect("tick 0 from the history");
    assert_eq!((state.seq, ft.seq, truth.seq, truth.tick), (1, 1, 1, 0));
    let start = flange_of(&state, &plane);
    assert!((start.translation - Vector2::new(0.0, 0.1)).norm() < 1e-12);

    // Send the flange 2 mm left: at 0.25 m/s it takes 4 ticks of 0.5 mm.
    let target = Pose2::new(0.0, Vector2::new(-0.002, 0.1));
    let mut previous = state;
    for k in 1..=6u64 {
        exec.servo(&target, previous.seq);
        assert_eq!(
            service.step().expect("step"),
            StepOutcome::Advanced { tick: k }
        );
        let (state, ft, truth) = exec.receive().expect("the new state");
        assert_eq!(
            (state.seq, ft.seq, truth.seq, truth.tick),
            (k + 1, k + 1, k + 1, k)
        );
        state.validate().expect("ArmState validates");
        ft.validate().expect("FtSample validates");
        truth.validate().expect("SimTruth validates");
        assert_eq!(state.status().expect("code"), DriverStatus::Running);
        // The simulated clock: exactly one 2 ms step per tick.
        assert_eq!(state.stamp_ns - previous.stamp_ns, 2_000_000);
        assert_eq!(truth.stamp_ns, state.stamp_ns);
        let x = flange_of(&state, &plane).translation.x;
        let expected = (-0.0005 * k as f64).max(-0.002);
        assert!((x - expected).abs() < 1e-12, "tick {k}: flange x {x}");
        assert!((truth.flange_pose_in_plane[0] - expected).abs() < 1e-12);
        // Velocity of the flange in the base: 0.25 m/s along base x while it moves.
        let vx = state.linear_velocity_m_s_in_base[0];
        assert!((vx - if k <= 4 { -0.25 } else { 0.0 }).abs() < 1e-9, "{vx}");
        previous = state;
    }
    assert_eq!(service.counters().rejected_commands, 0);
}

#[test]
fn lockstep_without_an_answer_does_not_advance() {
    let iso = IsolatedPrefix::new("simwt");
    let config = config(Pacing::Lockstep);
    let plane = config.plane;
    let mut service = SimService::create(iso.context(), config).expect("service");
    let mut exec = Executor::new(&iso, plane);
    assert_eq!(service.step().expect("step"), StepOutcome::Waiting);
    assert_eq!(exec.receive().expect("tick 0").0.seq, 1);
    for _ in 0..20 {
        assert_eq!(service.step().expect("step"), StepOutcome::Waiting);
        std::thread::sleep(Duration::from_micros(100));
    }
    // An answer to a state that was never published (or an old one) does not release it.
    exec.servo(&Pose2::new(0.0, Vector2::new(0.0, 0.09)), 7);
    assert_eq!(service.step().expect("step"), StepOutcome::Waiting);
    assert_eq!(service.counters().stale_answers, 1);
    assert!(exec.receive().is_none(), "nothing new was published");
    assert_eq!(service.published_seq(), 1);
    assert_eq!(service.simulator().tick(), 0);
    // The right answer does.
    exec.servo(&Pose2::new(0.0, Vector2::new(0.0, 0.1)), 1);
    assert_eq!(
        service.step().expect("step"),
        StepOutcome::Advanced { tick: 1 }
    );
    assert_eq!(exec.receive().expect("tick 1").0.seq, 2);
}

#[test]
fn a_malformed_command_is_rejected_and_the_flange_holds() {
    let iso = IsolatedPrefix::new("simbad");
    let config = config(Pacing::Lockstep);
    let plane = config.plane;
    let mut service = SimService::create(iso.context(), config).expect("service");
    let mut exec = Executor::new(&iso, plane);
    service.step().expect("step");
    let (state, ..) = exec.receive().expect("tick 0");
    let before = state.position_m_in_base;

    let mut nan = servo_command(&plane, &Pose2::new(0.0, Vector2::new(0.01, 0.1)), 0, 0, 1);
    nan.target_position_m_in_base[0] = f64::NAN;
    exec.send(nan);
    assert_eq!(
        service.step().expect("step"),
        StepOutcome::Advanced { tick: 1 }
    );
    let mut tilted = servo_command(&plane, &Pose2::new(0.0, Vector2::new(0.01, 0.1)), 0, 0, 2);
    tilted.target_orientation_wxyz_in_base = [1.0, 0.0, 0.0, 0.5];
    exec.send(tilted);
    service.step().expect("step");
    assert_eq!(service.counters().rejected_commands, 2);
    let (state, _, truth) = exec.receive().expect("tick 2");
    assert_eq!(state.seq, 3);
    assert_eq!(state.position_m_in_base, before, "the flange did not move");
    state.validate().expect("still a valid state");
    truth.validate().expect("still a valid truth");
}

#[test]
fn realtime_holds_and_goes_idle_without_fresh_commands() {
    let iso = IsolatedPrefix::new("simrt");
    let mut config = config(Pacing::Realtime);
    config.command_timeout_s = 0.2;
    let plane = config.plane;
    let mut service = SimService::create(iso.context(), config).expect("service");
    let mut exec = Executor::new(&iso, plane);
    // Within the timeout of the start: running.
    service.step().expect("step");
    let (state, ..) = exec.receive().expect("tick 1");
    assert_eq!(state.status().expect("code"), DriverStatus::Running);
    std::thread::sleep(Duration::from_millis(300));
    service.step().expect("step");
    let (state, ..) = exec.receive().expect("tick 2");
    assert_eq!(state.status().expect("code"), DriverStatus::Idle);
    // A fresh command: running again, and the flange moves toward it.
    exec.servo(&Pose2::new(0.0, Vector2::new(0.01, 0.1)), state.seq);
    service.step().expect("step");
    let (state, ..) = exec.receive().expect("tick 3");
    assert_eq!(state.status().expect("code"), DriverStatus::Running);
    assert!((flange_of(&state, &plane).translation.x - 0.0005).abs() < 1e-12);
    // A stale command (stamped long ago) is no command: the flange holds where it is.
    let old = servo_command(&plane, &Pose2::new(0.0, Vector2::new(0.02, 0.1)), 0, 1, 0);
    exec.send(old);
    service.step().expect("step");
    let (state, ..) = exec.receive().expect("tick 4");
    assert_eq!(state.status().expect("code"), DriverStatus::Idle);
    assert!((flange_of(&state, &plane).translation.x - 0.0005).abs() < 1e-12);
}
