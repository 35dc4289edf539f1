//! Each phase of the [`Supervisor`] on its own, with stand-in binaries ([`crate::testing`]):
//! the phase under test is called directly, the set brought to the state it needs by the start
//! phase. Short graces and timeouts; every test has its own iceoryx2 prefix.

use std::time::{Duration, Instant};

use sg_ipc::Shutdown;
use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{PlanStatus, PlannerStatus, qos};

use super::*;
use crate::restart::RestartPolicy;
use crate::testing::{StandIn, StandIns, alive, spec, wait_until};

/// Grace of each escalation step, and the ready deadline of most tests.
const SHORT: Duration = Duration::from_millis(200);
/// Longest any wait of a test may take (a loaded machine).
const PATIENCE: Duration = Duration::from_secs(10);

/// A plan of stand-ins, in start order: ready deadline 2 s, 0.2 s graces, no end condition
/// but Ctrl-C (each test sets what it needs).
fn plan(bins: &StandIns, set: &[(&'static str, StandIn, RestartPolicy)]) -> Plan {
    Plan {
        set: set
            .iter()
            .map(|&(label, _, restart)| spec(label, restart))
            .collect(),
        binaries: set
            .iter()
            .map(|&(label, kind, _)| bins.add(label, kind))
            .collect(),
        ready_timeout: Duration::from_secs(2),
        escalation: Escalation::uniform(SHORT),
        until_done: false,
        timeout: None,
        with_truth: false,
        end_on_fault: true,
    }
}

/// The planner's and the estimator's policy.
fn restartable() -> RestartPolicy {
    RestartPolicy::restartable()
}

/// Runs the start phase (ready lines, deadlines, next start) until every process is ready.
fn start_all(sup: &mut Supervisor<'_>) {
    wait_until("ready set", PATIENCE, || {
        sup.take_ready_lines();
        sup.check_ready_deadlines().expect("no missed deadline");
        sup.start_next().expect("spawn");
        sup.next == sup.slots.len() && sup.slots.iter().all(|s| s.ready)
    });
}

/// Runs the reap phase until it has reaped slot `index` (or ended the run).
fn reap_slot(sup: &mut Supervisor<'_>, index: usize) -> Result<(), End> {
    let mut result = Ok(());
    wait_until("reap", PATIENCE, || {
        result = sup.reap(Instant::now());
        result.is_err() || sup.slots[index].child.is_none()
    });
    result
}

fn kill(sup: &mut Supervisor<'_>, index: usize) {
    sup.slots[index]
        .child
        .as_mut()
        .expect("a running child")
        .signal(Signal::Kill);
}

fn pid(sup: &Supervisor<'_>, index: usize) -> u32 {
    sup.slots[index]
        .child
        .as_ref()
        .expect("a running child")
        .pid()
}

#[test]
fn start_waits_for_each_ready_line_in_order() {
    let iso = IsolatedPrefix::new("ssord");
    let bins = StandIns::new("order");
    let plan = plan(
        &bins,
        &[
            ("driver", StandIn::SlowReady(300), RestartPolicy::Never),
            ("planner", StandIn::Good, restartable()),
        ],
    );
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);

    sup.start_next().expect("spawn driver");
    assert_eq!(sup.next, 1);
    assert!(sup.slots[0].child.is_some());
    // The planner waits for the driver's ready line.
    wait_until("driver ready", PATIENCE, || {
        sup.start_next().expect("nothing to spawn");
        assert!(sup.slots[1].child.is_none(), "planner started too early");
        sup.take_ready_lines();
        sup.slots[0].ready
    });
    assert_eq!(sup.next, 1);
    assert!(sup.slots[0].started.elapsed() >= Duration::from_millis(300));
    sup.start_next().expect("spawn planner");
    assert_eq!(sup.next, 2);
    assert!(sup.slots[1].child.is_some());
    start_all(&mut sup);
    assert!(sup.slots[1].started - sup.slots[0].started >= Duration::from_millis(300));
    assert_eq!(bins.who("start"), ["driver", "planner"]);
    assert!(bins.position("driver ready") < bins.position("planner start"));
    sup.stop_all("test over");
}

#[test]
fn a_missing_ready_line_times_out_with_the_process_named() {
    let iso = IsolatedPrefix::new("ssmute");
    let bins = StandIns::new("mute");
    let mut plan = plan(
        &bins,
        &[
            ("driver", StandIn::Good, RestartPolicy::Never),
            ("estimator", StandIn::Silent, restartable()),
        ],
    );
    plan.ready_timeout = SHORT;
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    wait_until("estimator start", PATIENCE, || {
        sup.take_ready_lines();
        sup.check_ready_deadlines().expect("driver in time");
        sup.start_next().expect("spawn");
        sup.next == 2
    });
    let started = sup.slots[1].started;
    let mut result = Ok(());
    wait_until("missed deadline", PATIENCE, || {
        sup.take_ready_lines();
        result = sup.check_ready_deadlines();
        result.is_err()
    });
    assert!(started.elapsed() >= SHORT);
    let (end, detail) = result.expect_err("deadline missed");
    assert_eq!(end, EndReason::ProcessExit);
    assert_eq!(
        detail,
        r#"estimator did not print "estimator: ready" within 0 s"#
    );
    // The silent process is stopped with the rest.
    sup.stop_all(&detail);
    assert_eq!(bins.who("INT"), ["estimator", "driver"]);
    assert_eq!(bins.who("ready"), ["driver"]);
}

#[test]
fn the_whole_loop_ends_on_a_missing_ready_line_and_stops_what_started() {
    let iso = IsolatedPrefix::new("ssloop");
    let bins = StandIns::new("loopmute");
    let mut plan = plan(
        &bins,
        &[
            ("driver", StandIn::Good, RestartPolicy::Never),
            ("executor", StandIn::Silent, RestartPolicy::Never),
            ("planner", StandIn::Good, restartable()),
        ],
    );
    plan.ready_timeout = SHORT;
    let shutdown = Shutdown::manual();
    let outcome = supervise(&plan, iso.context(), &shutdown, None);
    assert_eq!(outcome.end, EndReason::ProcessExit);
    assert!(
        outcome
            .detail
            .starts_with(r#"executor did not print "executor: ready" within"#),
        "{}",
        outcome.detail
    );
    assert!(outcome.duration >= SHORT);
    // The planner was never started; the others were stopped in reverse order.
    assert_eq!(bins.who("start"), ["driver", "executor"]);
    assert_eq!(bins.who("INT"), ["executor", "driver"]);
}

#[test]
fn a_restarted_process_missing_its_ready_line_is_killed_and_restarted_again() {
    let iso = IsolatedPrefix::new("ssonce");
    let bins = StandIns::new("once");
    let mut plan = plan(
        &bins,
        &[
            ("driver", StandIn::Good, RestartPolicy::Never),
            ("planner", StandIn::ReadyOnce, restartable()),
        ],
    );
    plan.ready_timeout = Duration::from_millis(500);
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    start_all(&mut sup);
    kill(&mut sup, 1);
    reap_slot(&mut sup, 1).expect("restartable");
    wait_until("restart", PATIENCE, || {
        sup.restart_due(Instant::now()).expect("spawn");
        sup.slots[1].child.is_some()
    });
    // Silent this time: past its deadline it is killed, not the end of the run.
    wait_until("kill on the deadline", PATIENCE, || {
        sup.take_ready_lines();
        sup.check_ready_deadlines()
            .expect("not fatal once it was ready");
        sup.slots[1].killing
    });
    let reaped = Instant::now();
    reap_slot(&mut sup, 1).expect("restartable");
    // No ready line since the last failure: the backoff doubled.
    let due = sup.slots[1].restart_at.expect("restart scheduled");
    assert!(due.saturating_duration_since(reaped) > Duration::from_millis(300));
    assert_eq!(sup.slots[1].tracker.restarts(), 2);
    sup.stop_all("test over");
    assert_eq!(bins.who("start"), ["driver", "planner", "planner"]);
}

#[test]
fn a_dead_planner_is_reaped_and_restarted_after_its_backoff() {
    let iso = IsolatedPrefix::new("ssrest");
    let bins = StandIns::new("restart");
    let plan = plan(
        &bins,
        &[
            ("executor", StandIn::Good, RestartPolicy::Never),
            ("planner", StandIn::Good, restartable()),
        ],
    );
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    start_all(&mut sup);
    let first = pid(&sup, 1);
    assert_eq!(bins.pid("planner"), Some(first));
    kill(&mut sup, 1);

    let mut reaped_at = Instant::now();
    wait_until("reap", PATIENCE, || {
        reaped_at = Instant::now();
        sup.reap(reaped_at).expect("restartable");
        sup.slots[1].child.is_none()
    });
    assert!(!alive(first));
    assert!(!sup.slots[1].ready);
    assert_eq!(
        sup.slots[1].restart_at,
        Some(reaped_at + Duration::from_millis(200)),
        "the first backoff"
    );
    let restarts = sup
        .acc
        .summary(EndReason::Interrupted, "", 0.0, None)
        .restarts;
    assert_eq!(restarts.len(), 1);
    assert_eq!(restarts[0].process, "planner");
    assert_eq!(restarts[0].exit, "killed by SIGKILL");

    // Not before its backoff.
    sup.restart_due(Instant::now()).expect("nothing due");
    assert!(sup.slots[1].child.is_none());
    wait_until("restart", PATIENCE, || {
        sup.restart_due(Instant::now()).expect("spawn");
        sup.slots[1].child.is_some()
    });
    assert!(reaped_at.elapsed() >= Duration::from_millis(200));
    assert_eq!(sup.slots[1].restart_at, None);
    assert_eq!(sup.slots[1].generation, 2);
    wait_until("ready again", PATIENCE, || {
        sup.take_ready_lines();
        sup.slots[1].ready
    });
    assert_ne!(pid(&sup, 1), first);
    assert_eq!(bins.pid("planner"), Some(pid(&sup, 1)));
    // The executor was left alone.
    assert!(sup.slots[0].child.is_some());
    sup.stop_all("test over");
    assert_eq!(bins.who("start"), ["executor", "planner", "planner"]);
}

#[test]
fn a_dead_executor_ends_the_run() {
    let iso = IsolatedPrefix::new("ssexec");
    let bins = StandIns::new("executor");
    let plan = plan(
        &bins,
        &[
            ("executor", StandIn::Good, RestartPolicy::Never),
            ("planner", StandIn::Good, restartable()),
        ],
    );
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    start_all(&mut sup);
    kill(&mut sup, 0);
    let (end, detail) = reap_slot(&mut sup, 0).expect_err("a motion process");
    assert_eq!(end, EndReason::ProcessExit);
    assert!(
        detail.starts_with(
            "executor killed by SIGKILL: it moves the arm, so it is never restarted and the \
             run ends"
        ),
        "{detail}"
    );
    assert_eq!(sup.slots[0].restart_at, None);
    sup.stop_all(&detail);
    assert_eq!(bins.who("start"), ["executor", "planner"]);
    assert_eq!(bins.who("INT"), ["planner"]);
}

#[test]
fn a_clean_exit_of_a_restartable_process_leaves_it_stopped() {
    let iso = IsolatedPrefix::new("ssclean");
    let bins = StandIns::new("clean");
    let plan = plan(
        &bins,
        &[
            ("executor", StandIn::Good, RestartPolicy::Never),
            ("estimator", StandIn::Good, restartable()),
        ],
    );
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    start_all(&mut sup);
    bins.exit("estimator", 0);
    reap_slot(&mut sup, 1).expect("the run goes on");
    assert_eq!(sup.slots[1].restart_at, None);
    assert_eq!(sup.slots[1].tracker.restarts(), 0);
    sup.stop_all("test over");
    assert_eq!(bins.who("exit"), ["estimator"]);
    assert_eq!(bins.who("INT"), ["executor"]);
}

#[test]
fn an_exit_before_the_ready_line_ends_the_run_with_its_last_output() {
    let iso = IsolatedPrefix::new("ssfail");
    let bins = StandIns::new("failstart");
    let plan = plan(
        &bins,
        &[
            ("driver", StandIn::Good, RestartPolicy::Never),
            ("planner", StandIn::FailsAtStart, restartable()),
        ],
    );
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    wait_until("planner start", PATIENCE, || {
        sup.take_ready_lines();
        sup.start_next().expect("spawn");
        sup.next == 2
    });
    let (end, detail) = reap_slot(&mut sup, 1).expect_err("a failed start");
    assert_eq!(end, EndReason::ProcessExit);
    assert_eq!(
        detail,
        "planner exit status 1 before it was ready; its last output: \
         planner: error: cannot load the task file"
    );
    sup.stop_all(&detail);
    assert_eq!(bins.who("INT"), ["driver"]);
}

#[test]
fn stop_signals_in_reverse_start_order() {
    let iso = IsolatedPrefix::new("ssstop");
    let bins = StandIns::new("stop");
    let plan = plan(
        &bins,
        &[
            ("driver", StandIn::Good, RestartPolicy::Never),
            ("estimator", StandIn::Good, restartable()),
            ("executor", StandIn::Good, RestartPolicy::Never),
            ("planner", StandIn::Good, restartable()),
        ],
    );
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    start_all(&mut sup);
    let pids: Vec<u32> = (0..4).map(|i| pid(&sup, i)).collect();
    let begin = Instant::now();
    sup.stop_all("test over");
    // Every one stopped on SIGINT, well inside the first grace.
    assert!(begin.elapsed() < PATIENCE);
    assert_eq!(
        bins.who("INT"),
        ["planner", "executor", "estimator", "driver"]
    );
    assert!(bins.who("TERM").is_empty());
    assert!(sup.slots.iter().all(|s| s.child.is_none()));
    for pid in pids {
        assert!(!alive(pid), "pid {pid} still runs");
    }
}

#[test]
fn stopping_cancels_a_pending_restart() {
    let iso = IsolatedPrefix::new("sscanc");
    let bins = StandIns::new("cancel");
    let plan = plan(
        &bins,
        &[
            ("driver", StandIn::Good, RestartPolicy::Never),
            ("planner", StandIn::Good, restartable()),
        ],
    );
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    start_all(&mut sup);
    kill(&mut sup, 1);
    reap_slot(&mut sup, 1).expect("restartable");
    assert!(sup.slots[1].restart_at.is_some());
    sup.stop_all("test over");
    assert_eq!(sup.slots[1].restart_at, None);
    // Even once its backoff is over, nothing is started again.
    sup.restart_due(Instant::now() + Duration::from_secs(60))
        .expect("nothing due");
    assert!(sup.slots[1].child.is_none());
    assert_eq!(bins.who("start"), ["driver", "planner"]);
    assert_eq!(bins.who("INT"), ["driver"]);
}

#[test]
fn stop_escalates_int_term_kill_for_a_stand_in_that_ignores_signals() {
    let iso = IsolatedPrefix::new("ssesc");
    let bins = StandIns::new("escalate");
    let plan = plan(
        &bins,
        &[
            ("driver", StandIn::Good, RestartPolicy::Never),
            ("estimator", StandIn::Stubborn, restartable()),
            ("planner", StandIn::Good, restartable()),
        ],
    );
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    start_all(&mut sup);
    let stubborn = pid(&sup, 1);
    let begin = Instant::now();
    sup.stop_all("test over");
    // Two graces: SIGTERM after 0.2 s, SIGKILL 0.2 s later.
    assert!(begin.elapsed() >= 2 * SHORT, "{:?}", begin.elapsed());
    assert!(!alive(stubborn));
    let planner_int = bins.position("planner INT");
    let int = bins.position("estimator INT ignored");
    let term = bins.position("estimator TERM ignored");
    let driver_int = bins.position("driver INT");
    assert!(planner_int < int && int < term && term < driver_int);
    // Only the stubborn one got SIGTERM; the driver is stopped after it is gone.
    assert_eq!(bins.who("TERM"), ["estimator"]);
    assert_eq!(bins.who("INT"), ["planner", "estimator", "driver"]);
}

#[test]
fn a_timeout_ends_the_run_with_the_timeout_reason() {
    let iso = IsolatedPrefix::new("sstime");
    let bins = StandIns::new("timeout");
    let mut plan = plan(&bins, &[("driver", StandIn::Good, RestartPolicy::Never)]);
    plan.timeout = Some(SHORT);
    let shutdown = Shutdown::manual();
    let sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    let early = sup.check_end();
    if sup.start.elapsed() < SHORT {
        assert_eq!(early, Ok(()), "not yet");
    }
    wait_until("timeout", PATIENCE, || sup.check_end().is_err());
    assert!(sup.start.elapsed() >= SHORT);
    assert_eq!(
        sup.check_end(),
        Err((EndReason::Timeout, "--timeout-s 0.2 passed".to_owned()))
    );
    // Ctrl-C comes first when both hold.
    shutdown.request();
    assert_eq!(
        sup.check_end(),
        Err((EndReason::Interrupted, "Ctrl-C or SIGTERM".to_owned()))
    );
}

#[test]
fn the_whole_loop_ends_on_the_timeout_and_stops_the_set() {
    let iso = IsolatedPrefix::new("sstloop");
    let bins = StandIns::new("tloop");
    let mut plan = plan(
        &bins,
        &[
            ("driver", StandIn::Good, RestartPolicy::Never),
            ("planner", StandIn::Good, restartable()),
        ],
    );
    plan.timeout = Some(Duration::from_millis(500));
    let shutdown = Shutdown::manual();
    let outcome = supervise(&plan, iso.context(), &shutdown, None);
    assert_eq!(outcome.end, EndReason::Timeout);
    assert_eq!(outcome.detail, "--timeout-s 0.5 passed");
    assert!(outcome.duration >= Duration::from_millis(500));
    assert_eq!(bins.who("ready"), ["driver", "planner"]);
    assert_eq!(bins.who("INT"), ["planner", "driver"]);
}

fn planner_status(status: PlanStatus, seq: u64) -> PlannerStatus {
    PlannerStatus {
        seq,
        stamp_ns: sg_ipc::monotonic_now_ns(),
        based_on_estimate_seq: seq,
        consumed_estimate_stamp_ns: seq,
        action_seq: 0,
        plan_time_ns: 30_000,
        psi: 0.0,
        stage: 1,
        stage_count: 1,
        stages_completed: u32::from(status == PlanStatus::Done),
        mode: [0; 16],
        mode_len: 0,
        status: status.as_u8(),
    }
}

/// The topic phase needs iceoryx2: the test plays the planner's status topic in-process, under
/// its own prefix.
#[test]
fn the_topics_are_read_once_the_set_is_ready_and_the_task_end_ends_the_run() {
    let iso = IsolatedPrefix::new("sstopic");
    let bins = StandIns::new("topics");
    let mut plan = plan(
        &bins,
        &[
            ("driver", StandIn::Good, RestartPolicy::Never),
            ("planner", StandIn::SlowReady(100), restartable()),
        ],
    );
    plan.until_done = true;
    let shutdown = Shutdown::manual();
    let mut sup = Supervisor::new(&plan, iso.context(), &shutdown, None);
    sup.start_next().expect("spawn driver");
    sup.poll_topics().expect("not ready: nothing to open");
    assert!(sup.monitor.is_none());
    start_all(&mut sup);
    sup.poll_topics().expect("monitor opens");
    assert!(sup.monitor.is_some());
    sup.check_end().expect("no status yet");

    let node = iso.context().create_node("test_planner").expect("node");
    let publisher = qos::open::<sg_msgs::PlannerStatus, _>(&node)
        .expect("plan status")
        .publisher_builder()
        .create()
        .expect("publisher");
    publisher
        .send_copy(planner_status(PlanStatus::Waiting, 1))
        .expect("send");
    wait_until("first status", PATIENCE, || {
        sup.poll_topics().expect("open");
        sup.acc.plan().is_some()
    });
    sup.check_end().expect("still running");
    publisher
        .send_copy(planner_status(PlanStatus::Done, 2))
        .expect("send");
    let mut end = Ok(());
    wait_until("task end", PATIENCE, || {
        sup.poll_topics().expect("open");
        end = sup.check_end();
        end.is_err()
    });
    assert_eq!(
        end,
        Err((
            EndReason::Done,
            "planner reported Done with 1/1 stages completed".to_owned()
        ))
    );
    sup.stop_all("test over");
    assert!(sup.monitor.is_none());
    assert_eq!(bins.who("INT"), ["planner", "driver"]);
}
