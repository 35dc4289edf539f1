//! The `sg-hfvc-executor` binary end to end, with this test as a lockstep driver: it starts,
//! prints "ready", answers each state once (`--clock driver`, `--arm`), and after
//! `--max-ticks` (or on SIGTERM) holds, sends one Stop, prints its run summary and exits 0.

mod common;

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::*;
use iceoryx2::node::Node;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::service::ipc;
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{ArmCommand, ArmState, CommandKind, FtSample, HfvcAction, qos};

const MAX_TICKS: u64 = 5;

/// A lockstep driver over real iceoryx2 and the executor process it drives.
struct Lockstep {
    arm_pub: Publisher<ipc::Service, ArmState, ()>,
    ft_pub: Publisher<ipc::Service, FtSample, ()>,
    action_pub: Publisher<ipc::Service, HfvcAction, ()>,
    commands: Subscriber<ipc::Service, ArmCommand, ()>,
    child: Child,
    lines: mpsc::Receiver<String>,
    reader: Option<std::thread::JoinHandle<()>>,
    next_seq: u64,
    _node: Node<ipc::Service>,
}

impl Lockstep {
    /// Starts the executor with `extra` flags and waits for "ready".
    fn start(iso: &IsolatedPrefix, extra: &[&str]) -> Self {
        let setup_file = sg_test_kit::fig7_setup_path();
        let node = iso.context().create_node("lockstep_driver").expect("node");
        let arm_pub = qos::open::<sg_msgs::ArmState, _>(&node)
            .expect("open")
            .publisher_builder()
            .create()
            .expect("pub");
        let ft_pub = qos::open::<sg_msgs::FtSample, _>(&node)
            .expect("open")
            .publisher_builder()
            .create()
            .expect("pub");
        let action_pub = qos::open::<sg_msgs::HfvcAction, _>(&node)
            .expect("open")
            .publisher_builder()
            .create()
            .expect("pub");
        let commands = qos::open::<sg_msgs::ArmCommand, _>(&node)
            .expect("open")
            .subscriber_builder()
            .create()
            .expect("sub");
        let mut child = Command::new(env!("CARGO_BIN_EXE_sg-hfvc-executor"))
            .arg("--setup")
            .arg(&setup_file)
            .args(["--iceoryx2-prefix", iso.prefix()])
            .args(["--clock", "driver", "--arm", "--poll-interval-us", "20"])
            .args(extra)
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn the executor");
        let (lines_tx, lines) = mpsc::channel::<String>();
        let stderr = child.stderr.take().expect("stderr");
        let reader = std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                let _ = lines_tx.send(line);
            }
        });
        let ready = lines
            .recv_timeout(Duration::from_secs(30))
            .expect("a first line");
        assert_eq!(ready, "sg-hfvc-executor: ready");
        let mut action = velocity_action();
        action.stamp_ns = 0;
        action.valid_for_ns = 10_000_000_000;
        action_pub.send_copy(action).expect("send action");
        Self {
            arm_pub,
            ft_pub,
            action_pub,
            commands,
            child,
            lines,
            reader: Some(reader),
            next_seq: 1,
            _node: node,
        }
    }

    /// Publishes the next state (stamped on the simulated clock) and returns the commands
    /// received until one answers it or is a Stop.
    fn tick(&mut self) -> Vec<ArmCommand> {
        let seq = self.next_seq;
        self.next_seq += 1;
        let stamp = seq * PERIOD_NS;
        self.ft_pub
            .send_copy(ft_sample(seq, stamp))
            .expect("send ft");
        self.arm_pub
            .send_copy(arm_state(seq, stamp))
            .expect("send state");
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut got = Vec::new();
        loop {
            while let Some(sample) = self.commands.receive().expect("receive") {
                let c = *sample.payload();
                got.push(c);
                if c.answers_state_seq == seq || c.kind().expect("kind") == CommandKind::Stop {
                    return got;
                }
            }
            assert!(Instant::now() < deadline, "no answer to state {seq}");
            std::thread::sleep(Duration::from_micros(20));
        }
    }

    /// Drives states until a Stop comes (at most `max` states); returns every command.
    fn until_stop(&mut self, max: u64) -> Vec<ArmCommand> {
        let mut all = Vec::new();
        for _ in 0..max {
            all.extend(self.tick());
            if all
                .last()
                .is_some_and(|c| c.kind().expect("kind") == CommandKind::Stop)
            {
                return all;
            }
        }
        panic!("no Stop after {max} states: {all:?}");
    }

    /// Waits for the exit; returns its status and the stderr lines after "ready".
    fn finish(mut self) -> (std::process::ExitStatus, Vec<String>) {
        let deadline = Instant::now() + Duration::from_secs(10);
        let status = loop {
            if let Some(status) = self.child.try_wait().expect("wait") {
                break status;
            }
            if Instant::now() >= deadline {
                let _ = self.child.kill();
                panic!("the executor did not exit in time");
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        if let Some(r) = self.reader.take() {
            r.join().expect("reader");
        }
        let _ = &self.action_pub;
        (status, self.lines.try_iter().collect())
    }
}

/// Checks: Servo for the first `servo` commands (`servo` within `expected_servo`), then Hold
/// (shutting down, at most 20), then one Stop; every command validates and is stamped on the
/// driver's clock.
fn assert_servo_hold_stop(answers: &[ArmCommand], expected_servo: std::ops::RangeInclusive<usize>) {
    let kinds: Vec<CommandKind> = answers.iter().map(|c| c.kind().expect("kind")).collect();
    let servo = kinds
        .iter()
        .take_while(|k| **k == CommandKind::Servo)
        .count();
    assert!(expected_servo.contains(&servo), "{kinds:?}");
    let n = answers.len();
    assert!(n > servo, "{kinds:?}");
    assert!(
        kinds[..servo].iter().all(|k| *k == CommandKind::Servo),
        "{kinds:?}"
    );
    assert!(
        kinds[servo..n - 1].iter().all(|k| *k == CommandKind::Hold),
        "{kinds:?}"
    );
    assert!(n - 1 - servo <= 20, "at most 20 holds: {kinds:?}");
    for (i, c) in answers[..n - 1].iter().enumerate() {
        assert_eq!(c.answers_state_seq, i as u64 + 1);
        assert_eq!(c.stamp_ns, c.answers_state_seq * PERIOD_NS, "driver clock");
        c.validate().expect("valid");
    }
    let stop = answers[n - 1];
    stop.validate().expect("valid");
    assert!(stop.answers_state_seq == n as u64 || stop.answers_state_seq == n as u64 - 1);
    eprintln!(
        "lockstep: {servo} servo, {} hold, stop answering state {}",
        n - 1 - servo,
        stop.answers_state_seq
    );
}

fn assert_summary(status: std::process::ExitStatus, rest: &[String]) {
    assert!(status.success(), "exit status {status:?}");
    assert!(
        rest.iter()
            .any(|l| l.starts_with("sg-hfvc-executor: ") && l.contains(" ticks, ")),
        "summary line in {rest:?}"
    );
    eprintln!("executor said {rest:?}");
}

#[test]
fn the_binary_serves_a_lockstep_driver_and_shuts_down_after_max_ticks() {
    let iso = IsolatedPrefix::new("hfvcbn");
    let mut driver = Lockstep::start(&iso, &["--max-ticks", &MAX_TICKS.to_string()]);
    let answers = driver.until_stop(60);
    let (status, rest) = driver.finish();
    assert_summary(status, &rest);
    let max = MAX_TICKS as usize;
    assert_servo_hold_stop(&answers, max..=max);
}

#[test]
fn sigterm_holds_then_stops_and_exits_zero() {
    let iso = IsolatedPrefix::new("hfvcst");
    let mut driver = Lockstep::start(&iso, &[]);
    let mut answers = Vec::new();
    for _ in 0..8 {
        answers.extend(driver.tick());
    }
    let pid = driver.child.id().to_string();
    let killed = Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .expect("run kill");
    assert!(killed.success());
    answers.extend(driver.until_stop(60));
    let (status, rest) = driver.finish();
    assert_summary(status, &rest);
    // `kill(1)` returns once the signal is sent, not once the executor has seen it: on a
    // loaded machine a few more states are served normally first (seen: 10).
    assert_servo_hold_stop(&answers, 8..=20);
}
