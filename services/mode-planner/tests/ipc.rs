//! The planner over iceoryx2, under the test's own prefix: in-process (the test publishes
//! estimates and receives actions and status) and as the real binary (ready line, an action
//! for a published estimate, exit 0 on SIGINT).

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use iceoryx2::port::update_connections::UpdateConnections;
use sg_ipc::testing::IsolatedPrefix;
use sg_mode_planner::{PlannerService, ServiceOptions};
use sg_msgs::{HfvcAction, ObjectEstimate, PlanStatus, PlannerStatus, qos};

const MS: u64 = 1_000_000;

fn estimate(seq: u64, stamp_ms: u64, object: [f64; 3], hand: [f64; 3]) -> ObjectEstimate {
    ObjectEstimate {
        seq,
        stamp_ns: stamp_ms * MS,
        object_pose_in_plane: object,
        hand_pose_in_plane: hand,
        stage: 0,
        mode: [0; sg_msgs::MAX_MODE_LEN],
        mode_len: 0,
    }
}

const BLOCK: [f64; 3] = [0.0, 0.05, 0.0];
const FINGER: [f64; 3] = [0.0, 0.1, 0.0];

/// Newest sample of a subscriber, if any.
fn newest<T: std::fmt::Debug + Copy + iceoryx2::prelude::ZeroCopySend>(
    sub: &iceoryx2::port::subscriber::Subscriber<iceoryx2::service::ipc::Service, T, ()>,
) -> Option<T> {
    let mut out = None;
    while let Ok(Some(sample)) = sub.receive() {
        out = Some(*sample.payload());
    }
    out
}

#[test]
fn estimates_in_actions_and_status_out() {
    let iso = IsolatedPrefix::new("mpipc");
    let setup = sg_test_kit::fig7_setup();
    let task = sg_task::load_task(&setup.process.task_file).expect("task loads");
    let mut service =
        PlannerService::create(iso.context(), &setup, task, ServiceOptions::default())
            .expect("service");
    let node = iso.context().create_node("test").expect("node");
    let estimate_pub = qos::open::<sg_msgs::ObjectEstimate, _>(&node)
        .expect("topic")
        .publisher_builder()
        .create()
        .expect("publisher");
    let action_sub = qos::open::<sg_msgs::HfvcAction, _>(&node)
        .expect("topic")
        .subscriber_builder()
        .create()
        .expect("subscriber");
    let status_sub = qos::open::<sg_msgs::PlannerStatus, _>(&node)
        .expect("topic")
        .subscriber_builder()
        .create()
        .expect("subscriber");

    // No estimate yet: Waiting.
    let report = service.step().expect("step");
    assert!(!report.new_estimate);
    let waiting: PlannerStatus = newest(&status_sub).expect("a waiting status");
    assert_eq!(waiting.status().ok(), Some(PlanStatus::Waiting));
    assert_eq!(waiting.stage_count, 1);

    // The start pose: one action, one status.
    estimate_pub
        .send_copy(estimate(1, 1000, BLOCK, FINGER))
        .expect("send");
    let report = service.step().expect("step");
    assert_eq!(report.cycle, Some(PlanStatus::Planned));
    let action: HfvcAction = newest(&action_sub).expect("an action");
    assert_eq!(action.mode_str(), "sff");
    assert_eq!((action.seq, action.based_on_estimate_seq), (1, 1));
    assert_eq!(action.stamp_ns, 1000 * MS);
    assert_eq!(
        action.valid_for_ns,
        100 * MS,
        "setup timeouts.action_valid_for_s"
    );
    assert!(action.validate().is_ok());
    let status: PlannerStatus = newest(&status_sub).expect("a status");
    assert_eq!(status.status().ok(), Some(PlanStatus::Planned));
    assert_eq!((status.action_seq, status.based_on_estimate_seq), (1, 1));
    assert_eq!(status.mode_str(), "sff");
    assert!(status.plan_time_ns > 0);

    // The same estimate again, then one 10 ms later: no cycle (replan period 50 ms).
    assert!(!service.step().expect("step").new_estimate);
    estimate_pub
        .send_copy(estimate(2, 1010, BLOCK, FINGER))
        .expect("send");
    let report = service.step().expect("step");
    assert!(report.new_estimate && report.cycle.is_none());
    assert!(newest(&action_sub).is_none());

    // Pivoted past 0.3 rad: Done, and no more actions.
    let theta: f64 = 0.31;
    let c = [
        -0.05 + 0.05 * (theta.cos() - theta.sin()),
        0.05 * (theta.sin() + theta.cos()),
        theta,
    ];
    let top = [c[0] - 0.05 * theta.sin(), c[1] + 0.05 * theta.cos(), 0.0];
    estimate_pub
        .send_copy(estimate(3, 1020, c, top))
        .expect("send");
    assert_eq!(service.step().expect("step").cycle, Some(PlanStatus::Done));
    // No new plan, only the retraction of the last one: the executor holds at once.
    let retraction: HfvcAction = newest(&action_sub).expect("the retraction");
    assert_eq!((retraction.seq, retraction.valid_for_ns), (2, 1));
    assert_eq!(retraction.stamp_ns, 1020 * MS);
    let done: PlannerStatus = newest(&status_sub).expect("a status");
    assert_eq!(done.status().ok(), Some(PlanStatus::Done));
    assert_eq!(done.stages_completed, 1);
    let counters = service.counters();
    assert_eq!(
        (counters.estimates, counters.actions, counters.cycles),
        (3, 1, 2)
    );
}

/// Lines of a child's stderr, forwarded through a channel.
fn stderr_lines(child: &mut std::process::Child) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    if let Some(stderr) = child.stderr.take() {
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
    }
    rx
}

fn wait_for_line(rx: &mpsc::Receiver<String>, needle: &str, seen: &mut Vec<String>) -> bool {
    let deadline = Instant::now() + Duration::from_secs(60);
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        match rx.recv_timeout(left) {
            Ok(line) => {
                let hit = line.contains(needle);
                seen.push(line);
                if hit {
                    return true;
                }
            }
            Err(_) => return false,
        }
    }
    false
}

#[test]
fn the_binary_plans_for_a_published_estimate_and_exits_cleanly_on_sigint() {
    let iso = IsolatedPrefix::new("mpbin");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sg-mode-planner"))
        .args(["--setup"])
        .arg(sg_test_kit::fig7_setup_path())
        .args(["--iceoryx2-prefix", iso.prefix(), "--plan-delay-ms", "20"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn sg-mode-planner");
    let lines = stderr_lines(&mut child);
    let mut seen = Vec::new();
    assert!(
        wait_for_line(&lines, "sg-mode-planner: ready", &mut seen),
        "no ready line: {seen:?}"
    );
    let node = iso.context().create_node("test").expect("node");
    let estimate_pub = qos::open::<sg_msgs::ObjectEstimate, _>(&node)
        .expect("topic")
        .publisher_builder()
        .create()
        .expect("publisher");
    let action_sub = qos::open::<sg_msgs::HfvcAction, _>(&node)
        .expect("topic")
        .subscriber_builder()
        .create()
        .expect("subscriber");
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut action = None;
    let mut seq = 0;
    while action.is_none() && Instant::now() < deadline {
        seq += 1;
        estimate_pub
            .send_copy(estimate(seq, 1000 + 100 * seq, BLOCK, FINGER))
            .expect("send");
        let _ = estimate_pub.update_connections();
        std::thread::sleep(Duration::from_millis(20));
        action = newest(&action_sub);
    }
    let action = action.expect("the planner answered with an action");
    assert_eq!(action.mode_str(), "sff");
    assert!(action.validate().is_ok());
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let deadline = Instant::now() + Duration::from_secs(30);
    let exit = loop {
        if let Some(exit) = child.try_wait().expect("wait") {
            break exit;
        }
        assert!(
            Instant::now() < deadline,
            "the planner did not exit on SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    while let Ok(line) = lines.recv_timeout(Duration::from_millis(200)) {
        seen.push(line);
    }
    assert!(exit.success(), "exit {exit:?}: {seen:#?}");
    assert!(seen.iter().any(|l| l.contains("actions")), "{seen:#?}");
}
