//! `ExecutorService` in-process over real iceoryx2 (each test with its own prefix), driven by
//! test-owned publishers of the driver's and planner's topics on a manual clock: every state is
//! answered exactly once with the right `answers_state_seq`, `ExecutorStatus` is published at
//! `rates.status_hz` and validates, operator requests are gated by their stamps, and the
//! shutdown sequence ends in one Stop.

mod common;

use common::*;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::service::ipc;
use sg_hfvc_executor::{ClockSource, ExecutorService, ServiceOptions};
use sg_ipc::testing::IsolatedPrefix;
use sg_ipc::{Clock, ManualClock};
use sg_msgs::{
    ArmCommand, ArmState, CommandKind, ExecutorRequest, ExecutorState, ExecutorStatus, FtSample,
    HfvcAction, HoldReason, RequestKind, qos,
};

/// The other end of every topic.
struct Peers {
    arm: Publisher<ipc::Service, ArmState, ()>,
    ft: Publisher<ipc::Service, FtSample, ()>,
    action: Publisher<ipc::Service, HfvcAction, ()>,
    request: Publisher<ipc::Service, ExecutorRequest, ()>,
    command: Subscriber<ipc::Service, ArmCommand, ()>,
    status: Subscriber<ipc::Service, ExecutorStatus, ()>,
    _node: iceoryx2::node::Node<ipc::Service>,
}

impl Peers {
    fn new(iso: &IsolatedPrefix) -> Self {
        let node = iso.context().create_node("test_peers").expect("node");
        Self {
            arm: qos::open::<sg_msgs::ArmState, _>(&node)
                .expect("open")
                .publisher_builder()
                .create()
                .expect("pub"),
            ft: qos::open::<sg_msgs::FtSample, _>(&node)
                .expect("open")
                .publisher_builder()
                .create()
                .expect("pub"),
            action: qos::open::<sg_msgs::HfvcAction, _>(&node)
                .expect("open")
                .publisher_builder()
                .create()
                .expect("pub"),
            request: qos::open::<sg_msgs::ExecutorRequest, _>(&node)
                .expect("open")
                .publisher_builder()
                .create()
                .expect("pub"),
            command: qos::open::<sg_msgs::ArmCommand, _>(&node)
                .expect("open")
                .subscriber_builder()
                .create()
                .expect("sub"),
            status: qos::open::<sg_msgs::ExecutorStatus, _>(&node)
                .expect("open")
                .subscriber_builder()
                .create()
                .expect("sub"),
            _node: node,
        }
    }

    /// Publishes FT then state `seq`, both stamped `now`.
    fn publish_tick(&self, seq: u64, now: u64) {
        self.ft.send_copy(ft_sample(seq, now)).expect("send ft");
        self.arm.send_copy(arm_state(seq, now)).expect("send state");
    }

    fn commands(&self) -> Vec<ArmCommand> {
        let mut out = Vec::new();
        while let Some(s) = self.command.receive().expect("receive") {
            out.push(*s.payload());
        }
        out
    }

    /// Delivers the request history to the executor's (late) subscriber.
    fn update_history(&self) {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.request.update_connections().expect("update");
    }

    fn statuses(&self) -> Vec<ExecutorStatus> {
        let mut out = Vec::new();
        while let Some(s) = self.status.receive().expect("receive") {
            out.push(*s.payload());
        }
        out
    }
}

fn options(arm: bool) -> ServiceOptions {
    ServiceOptions {
        arm_at_start: arm,
        ..ServiceOptions::default()
    }
}

#[test]
fn every_state_is_answered_once_and_status_is_published_at_its_rate() {
    let iso = IsolatedPrefix::new("hfvcsv");
    let clock = ManualClock::new(START_NS);
    let setup = setup(); // status_hz 20: every 50 ms of the service clock
    {
        let peers = Peers::new(&iso);
        let mut service =
            ExecutorService::create_with_clock(iso.context(), &setup, options(true), &clock)
                .expect("service");
        let mut action = velocity_action();
        action.stamp_ns = START_NS;
        action.valid_for_ns = 1_000_000_000;
        peers.action.send_copy(action).expect("send action");

        let mut statuses = Vec::new();
        for seq in 1..=60u64 {
            clock.advance_ns(PERIOD_NS);
            peers.publish_tick(seq, clock.now_ns());
            let report = service.step().expect("step");
            assert_eq!(report.answered_state_seq, Some(seq));
            // Polling again without a new state answers nothing.
            assert_eq!(service.step().expect("step").answered_state_seq, None);
            let commands = peers.commands();
            assert_eq!(commands.len(), 1, "state {seq}");
            let c = commands[0];
            assert_eq!(c.answers_state_seq, seq);
            assert_eq!(c.kind().expect("kind"), CommandKind::Servo);
            assert_eq!(c.stamp_ns, clock.now_ns());
            c.validate().expect("valid command");
            statuses.extend(peers.statuses());
        }
        // 120 ms at 20 Hz, due at 0, 50 and 100 ms after start: published after ticks 1, 25, 50.
        assert_eq!(statuses.len(), 3, "{statuses:?}");
        for (i, s) in statuses.iter().enumerate() {
            s.validate().expect("valid status");
            assert_eq!(s.seq, i as u64 + 1);
            assert_eq!(s.state().expect("state"), ExecutorState::Running);
            assert_eq!(s.action_seq, 1);
        }
        assert_eq!((statuses[0].tick_count, statuses[1].tick_count), (1, 25));
        let last = statuses[2];
        assert_eq!(last.tick_count, 50);
        assert_eq!(
            last.period_max_ns, PERIOD_NS,
            "the manual clock steps one period"
        );
        assert_eq!(
            last.latency_max_ns, 0,
            "nothing elapses on the manual clock"
        );
        assert_eq!(last.overrun_count, 0);
    }
}

#[test]
fn requests_stamped_before_start_are_ignored_and_an_arm_after_it_arms() {
    let iso = IsolatedPrefix::new("hfvcrq");
    let clock = ManualClock::new(START_NS);
    {
        let peers = Peers::new(&iso);
        // In the topic's history before the executor starts: must not arm it.
        let old = ExecutorRequest {
            seq: 1,
            stamp_ns: START_NS - 1,
            kind: RequestKind::Arm.as_u8(),
        };
        peers.request.send_copy(old).expect("send");
        let mut service =
            ExecutorService::create_with_clock(iso.context(), &setup(), options(false), &clock)
                .expect("service");
        peers.update_history();
        clock.advance_ns(PERIOD_NS);
        peers.publish_tick(1, clock.now_ns());
        service.step().expect("step");
        assert_eq!(service.executor().status().state, ExecutorState::Idle);
        assert_eq!(peers.commands()[0].kind().expect("kind"), CommandKind::Hold);

        let arm = ExecutorRequest {
            seq: 2,
            stamp_ns: clock.now_ns(),
            kind: RequestKind::Arm.as_u8(),
        };
        peers.request.send_copy(arm).expect("send");
        clock.advance_ns(PERIOD_NS);
        peers.publish_tick(2, clock.now_ns());
        service.step().expect("step");
        let status = service.executor().status();
        assert_eq!(status.state, ExecutorState::Holding);
        assert_eq!(status.hold_reason, Some(HoldReason::NoAction));

        let disarm = ExecutorRequest {
            seq: 3,
            stamp_ns: clock.now_ns(),
            kind: RequestKind::Disarm.as_u8(),
        };
        peers.request.send_copy(disarm).expect("send");
        clock.advance_ns(PERIOD_NS);
        peers.publish_tick(3, clock.now_ns());
        service.step().expect("step");
        assert_eq!(service.executor().status().state, ExecutorState::Idle);
    }
}

#[test]
fn wait_for_action_answers_nothing_until_an_action_arrives() {
    let iso = IsolatedPrefix::new("hfvcwa");
    let clock = ManualClock::new(START_NS);
    {
        let peers = Peers::new(&iso);
        let opts = ServiceOptions {
            arm_at_start: true,
            wait_for_action: true,
            clock: ClockSource::Driver,
            ..ServiceOptions::default()
        };
        let mut service = ExecutorService::create_with_clock(iso.context(), &setup(), opts, &clock)
            .expect("service");
        // The driver's clock: stamps far from the service clock.
        let sim_now = 2 * PERIOD_NS;
        peers.publish_tick(1, sim_now);
        for _ in 0..3 {
            assert_eq!(service.step().expect("step").answered_state_seq, None);
        }
        // A rejected action ends the wait too (the world must not hang on a bad planner): the
        // state is answered with a Hold at the measured pose, and the rejection counted.
        let mut bad = velocity_action();
        bad.w_av[0] = f64::NAN;
        peers.action.send_copy(bad).expect("send");
        assert_eq!(service.step().expect("step").answered_state_seq, Some(1));
        assert_eq!(
            service.executor().status().hold_reason,
            Some(sg_msgs::HoldReason::ActionRejected)
        );
        let held = peers.commands();
        assert_eq!(held.last().map(|c| c.kind()), Some(Ok(CommandKind::Hold)));
        let mut good = velocity_action();
        good.seq = 2;
        good.stamp_ns = sim_now;
        peers.action.send_copy(good).expect("send");
        peers.publish_tick(2, sim_now + PERIOD_NS);
        assert_eq!(service.step().expect("step").answered_state_seq, Some(2));
        let c = peers.commands();
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].kind().expect("kind"), CommandKind::Servo);
        assert_eq!(c[0].stamp_ns, sim_now + PERIOD_NS, "driver clock");
        assert_eq!(service.executor().status().rejected_action_count, 1);
    }
}

#[test]
fn shutting_down_ends_with_one_stop() {
    let iso = IsolatedPrefix::new("hfvcsd");
    let clock = ManualClock::new(START_NS);
    {
        let peers = Peers::new(&iso);
        let mut service =
            ExecutorService::create_with_clock(iso.context(), &setup(), options(true), &clock)
                .expect("service");
        clock.advance_ns(PERIOD_NS);
        peers.publish_tick(1, clock.now_ns());
        service.step().expect("step");
        peers.commands();
        // No further states: the hold phase times out (50 ms), then one unprompted Stop.
        service.shut_down().expect("shut down");
        let commands = peers.commands();
        assert_eq!(commands.len(), 1, "{commands:?}");
        assert_eq!(commands[0].kind().expect("kind"), CommandKind::Stop);
        assert_eq!(commands[0].answers_state_seq, 1);
        commands[0].validate().expect("valid");
        let status = peers.statuses().pop().expect("a final status");
        status.validate().expect("valid");
        assert_eq!(status.hold().expect("code"), Some(HoldReason::ShuttingDown));
    }
}
