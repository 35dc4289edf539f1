//! Process lifecycle of the servo half: Ctrl-C shuts each process down cleanly (the
//! executor holds first), and a SIGKILLed process is restarted at once without stale shared
//! memory getting in the way (its single-writer slot is freed by the dead-node cleanup at
//! start). Lockstep, so the outcome does not depend on how loaded the machine is.

use std::time::{Duration, Instant};

use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{ArmCommand, CommandKind, SimTruth, qos};
use sg_system_tests::{Proc, TempDir, fixed_action, lockstep_executor, lockstep_sim, plan_file};

const SETUP: &str = sg_test_kit::FIG7_SETUP;
const SCENE_SFF: &str = "config/scenes/finger_block_sff.json";

fn spawn_sim(prefix: &str) -> Proc {
    lockstep_sim(SETUP, &[], prefix)
}

fn spawn_executor(prefix: &str) -> Proc {
    let mut executor = lockstep_executor(SETUP, prefix);
    executor.wait_for_line("ready", Duration::from_secs(60));
    executor
}

/// Polls `receive` until `done` says so or `timeout` passes; returns everything received.
fn collect<T: Copy>(
    timeout: Duration,
    mut receive: impl FnMut() -> Option<T>,
    mut done: impl FnMut(&[T]) -> bool,
) -> Vec<T> {
    let start = Instant::now();
    let mut seen = Vec::new();
    while start.elapsed() < timeout && !done(&seen) {
        match receive() {
            Some(v) => seen.push(v),
            None => std::thread::sleep(Duration::from_micros(200)),
        }
    }
    seen
}

#[test]
fn ctrl_c_makes_the_executor_hold_then_exit_and_the_sim_exit() {
    let dir = TempDir::new("ctrlc");
    let iso = IsolatedPrefix::new("ctrlc");
    let plan = plan_file(SCENE_SFF, &dir);
    let mut sim = spawn_sim(iso.prefix());
    let mut action = fixed_action(&plan, iso.prefix());
    let mut executor = spawn_executor(iso.prefix());

    let node = iso.context().create_node("test_observer").expect("node");
    let commands = qos::open::<sg_msgs::ArmCommand, _>(&node).expect("open command topic");
    let subscriber = commands.subscriber_builder().create().expect("subscriber");
    let receive =
        || -> Option<ArmCommand> { subscriber.receive().ok().flatten().map(|s| *s.payload()) };
    let running = collect(Duration::from_secs(30), receive, |seen| seen.len() >= 20);
    assert!(
        running.iter().all(|c| c.kind() == Ok(CommandKind::Servo)),
        "servoing before Ctrl-C: kinds {:?}\n{}",
        running.iter().map(|c| c.kind).collect::<Vec<_>>(),
        executor.stderr()
    );

    executor.signal("INT");
    let after = collect(Duration::from_secs(10), receive, |seen| {
        seen.iter().any(|c| c.kind() == Ok(CommandKind::Hold))
    });
    assert!(
        after.iter().any(|c| c.kind() == Ok(CommandKind::Hold)),
        "the executor holds after Ctrl-C: {:?}",
        after.iter().map(|c| c.kind).collect::<Vec<_>>()
    );
    let status = executor.wait_exit(Duration::from_secs(10));
    assert!(
        status.success(),
        "executor exit {status}:\n{}",
        executor.stderr()
    );

    sim.signal("INT");
    let status = sim.wait_exit(Duration::from_secs(10));
    assert!(status.success(), "sim exit {status}:\n{}", sim.stderr());
    action.signal("TERM");
    let status = action.wait_exit(Duration::from_secs(10));
    assert!(status.success(), "action publisher exit {status}");
}

#[test]
fn a_sigkilled_process_restarts_at_once() {
    let dir = TempDir::new("kill");
    let iso = IsolatedPrefix::new("kill");
    let plan = plan_file(SCENE_SFF, &dir);
    let mut sim = spawn_sim(iso.prefix());
    let _action = fixed_action(&plan, iso.prefix());
    let mut executor = spawn_executor(iso.prefix());

    let node = iso.context().create_node("test_observer").expect("node");
    let truth = qos::open::<sg_msgs::SimTruth, _>(&node).expect("open truth topic");
    let subscriber = truth.subscriber_builder().create().expect("subscriber");
    let newest_tick = || -> Option<u64> {
        let mut newest = None;
        while let Ok(Some(s)) = subscriber.receive() {
            let t: SimTruth = *s.payload();
            newest = Some(t.tick);
        }
        newest
    };
    let wait_tick = |at_least: u64| {
        let start = Instant::now();
        loop {
            if let Some(t) = newest_tick()
                && t >= at_least
            {
                return t;
            }
            assert!(
                start.elapsed() < Duration::from_secs(60),
                "the simulation did not reach tick {at_least}"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
    };

    let before = wait_tick(50);
    executor.signal("KILL");
    let _ = executor.wait_exit(Duration::from_secs(10));
    // Lockstep: without an executor the simulation waits.
    let stalled = newest_tick().unwrap_or(before);
    let mut executor = spawn_executor(iso.prefix());
    let resumed = wait_tick(stalled + 50);
    assert!(resumed > stalled);

    sim.signal("KILL");
    let _ = sim.wait_exit(Duration::from_secs(10));
    let mut sim = spawn_sim(iso.prefix());
    // The new simulation gets its single-writer slots back and publishes from tick 0 again.
    let start = Instant::now();
    loop {
        if newest_tick().is_some_and(|t| t < resumed) {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the restarted simulation does not advance:\n{}\n{}",
            sim.stderr(),
            executor.stderr()
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    sim.signal("INT");
    let status = sim.wait_exit(Duration::from_secs(10));
    assert!(
        status.success(),
        "restarted sim exit {status}:\n{}",
        sim.stderr()
    );
    executor.signal("INT");
    let status = executor.wait_exit(Duration::from_secs(10));
    assert!(status.success(), "restarted executor exit {status}");
}
