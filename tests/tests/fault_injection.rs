//! The fault-injection suite: `sg launch` runs of the lockstep cube flip
//! (Fig. 6) and the real-time Fig. 7 pivot, with one process SIGKILLed or SIGSTOPped at a seeded
//! random time. Every run is checked against the invariants of the simulator's truth trace (no
//! command step over the limits, no force over the wrench limit for more than one tick, no
//! object jump beyond physics); where the fault is recoverable (the planner, the estimator, a
//! stall) the task must also complete within the task's tolerance, by the truth.
//!
//! CI runs each case once (`SG_FAULT_RUNS`, default 1) at a fixed seed (`SG_FAULT_SEED`);
//! `scripts/fault-suite.sh` runs 20 (10 for the estimator) and prints the table recorded in
//! docs/BENCHMARKS.md.

use std::time::Duration;

use sg_ipc::testing::IsolatedPrefix;
use sg_system_tests::TempDir;
use sg_system_tests::fault::{self, Fault, Kind, Outcome, Target, TraceLimits};

const CUBE: &str = "config/sim-cube-flip.toml";

/// One fault kind on one task.
struct Case<'a> {
    name: &'a str,
    setup: &'a str,
    extra: &'a [&'a str],
    target: Target,
    kind: Kind,
    /// The fault time window after every process is ready (s).
    window: (f64, f64),
    seed: u64,
}

/// Runs `runs` seeded faults of `case` and returns the outcomes, printing a line each; asserts
/// the trace invariants of every run.
fn campaign(case: &Case<'_>, runs: usize) -> Vec<Outcome> {
    let name = case.name;
    let times = fault::seeded_times(
        case.seed,
        runs,
        Duration::from_secs_f64(case.window.0),
        Duration::from_secs_f64(case.window.1),
    );
    let mut outcomes = Vec::new();
    for (i, after) in times.into_iter().enumerate() {
        let iso = IsolatedPrefix::new(&format!("fi{i}"));
        let f = Fault {
            target: case.target,
            kind: case.kind,
            after,
        };
        let outcome = fault::run(
            case.setup,
            case.extra,
            iso.prefix(),
            f,
            Duration::from_secs(700),
        );
        eprintln!("[{name} seed {} run {i}] {}", case.seed, outcome.line());
        let violations = outcome.trace.violations(&TraceLimits::shipped());
        assert!(
            violations.is_empty(),
            "{name} run {i} ({}): {violations:?}\n{}",
            outcome.fault,
            outcome.stderr
        );
        assert_eq!(
            outcome.trace.implausible_steps, 0,
            "{name} run {i}: the simulator rejected steps\n{}",
            outcome.stderr
        );
        outcomes.push(outcome);
    }
    outcomes
}

/// At least `min_fraction` of the runs completed within tolerance (all of them for one run).
fn assert_completed(name: &str, outcomes: &[Outcome], min_fraction: f64) {
    let done = outcomes.iter().filter(|o| o.completed()).count();
    eprintln!(
        "[{name}] {done}/{} completed within tolerance",
        outcomes.len()
    );
    let needed = (min_fraction * outcomes.len() as f64).ceil() as usize;
    let failed: Vec<String> = outcomes
        .iter()
        .filter(|o| !o.completed())
        .map(|o| format!("{}\n{}", o.line(), o.stderr))
        .collect();
    assert!(
        done >= needed,
        "{name}: {done}/{} completed (need {needed}):\n{}",
        outcomes.len(),
        failed.join("\n---\n")
    );
}

#[test]
fn the_cube_flip_survives_a_killed_planner() {
    let runs = fault::runs(1);
    let out = campaign(
        &Case {
            name: "cube-planner-kill",
            setup: CUBE,
            extra: &["--lockstep"],
            target: Target::Child("planner"),
            kind: Kind::Kill,
            window: (0.3, 3.5),
            seed: fault::seed(11),
        },
        runs,
    );
    assert_completed("cube-planner-kill", &out, 0.95);
    assert!(out.iter().all(|o| o.stderr.contains("planner restarted")));
}

#[test]
fn the_cube_flip_survives_a_stalled_planner() {
    let runs = fault::runs(1);
    for (name, stall) in [("cube-planner-stop-0.5", 0.5), ("cube-planner-stop-3", 3.0)] {
        let out = campaign(
            &Case {
                name,
                setup: CUBE,
                extra: &["--lockstep"],
                target: Target::Child("planner"),
                kind: Kind::Stop(Duration::from_secs_f64(stall)),
                window: (0.3, 3.5),
                seed: fault::seed(12),
            },
            runs,
        );
        assert_completed(name, &out, 0.95);
    }
}

#[test]
fn the_cube_flip_survives_a_killed_estimator_by_resuming_it() {
    let runs = fault::runs(1);
    let out = campaign(
        &Case {
            name: "cube-estimator-kill",
            setup: CUBE,
            extra: &["--lockstep"],
            target: Target::Child("estimator"),
            kind: Kind::Kill,
            window: (0.3, 3.5),
            seed: fault::seed(13),
        },
        runs,
    );
    assert_completed("cube-estimator-kill", &out, 0.9);
    for o in &out {
        assert!(
            o.stderr.contains("resumed from the estimate of action"),
            "{}",
            o.stderr
        );
    }
}

#[test]
fn the_cube_flip_survives_a_stalled_estimator() {
    let runs = fault::runs(1);
    let out = campaign(
        &Case {
            name: "cube-estimator-stop",
            setup: CUBE,
            extra: &["--lockstep"],
            target: Target::Child("estimator"),
            kind: Kind::Stop(Duration::from_millis(500)),
            window: (0.3, 3.5),
            seed: fault::seed(14),
        },
        runs,
    );
    assert_completed("cube-estimator-stop", &out, 0.95);
}

#[test]
fn a_killed_motion_process_ends_the_run_safely() {
    // Not recoverable: the run ends as a failure, the world stays within the invariants, and
    // no process is left behind.
    let runs = fault::runs(1);
    for label in ["executor", "sim"] {
        let name = format!("cube-{label}-kill");
        let out = campaign(
            &Case {
                name: &name,
                setup: CUBE,
                extra: &["--lockstep"],
                target: Target::Child(label),
                kind: Kind::Kill,
                window: (0.3, 3.0),
                seed: fault::seed(15),
            },
            runs,
        );
        for o in &out {
            let summary = o.summary.as_ref().expect("a summary");
            assert_eq!(summary["success"], false, "{}", o.stderr);
            assert_eq!(summary["end"], "process_exit", "{}", o.stderr);
            assert!(o.status.is_some_and(|s| !s.success()));
        }
    }
}

#[test]
fn a_killed_launcher_takes_its_children_along_and_the_prefix_relaunches() {
    let runs = fault::runs(1);
    let times = fault::seeded_times(
        fault::seed(16),
        runs,
        Duration::from_millis(300),
        Duration::from_millis(3000),
    );
    for (i, after) in times.into_iter().enumerate() {
        let iso = IsolatedPrefix::new(&format!("filaunch{i}"));
        let f = Fault {
            target: Target::Launcher,
            kind: Kind::Kill,
            after,
        };
        let outcome = fault::run(
            CUBE,
            &["--lockstep"],
            iso.prefix(),
            f,
            Duration::from_secs(60),
        );
        eprintln!(
            "[launcher-kill run {i}] {}; orphans {:?}",
            outcome.line(),
            outcome.orphans
        );
        assert!(
            outcome.orphans.is_empty(),
            "children alive 1 s after sg launch died: {:?}\n{}",
            outcome.orphans,
            outcome.stderr
        );
        let violations = outcome.trace.violations(&TraceLimits::shipped());
        assert!(violations.is_empty(), "{violations:?}");
        // The same prefix again: no stale port holds a relaunch.
        let relaunch = fault::run(
            CUBE,
            &["--lockstep"],
            iso.prefix(),
            Fault {
                target: Target::Nobody,
                kind: Kind::Kill,
                after: Duration::ZERO,
            },
            Duration::from_secs(700),
        );
        assert!(
            relaunch.completed(),
            "relaunch: {}\n{}",
            relaunch.line(),
            relaunch.stderr
        );
    }
}

/// The real-time pivot's setup with a 60 s stage timeout instead of 10 s, written to `dir`:
/// in real time a loaded machine (a debug build beside a second CPU-heavy job) slows the
/// simulator's 2 ms loop, and with it the pivot; these tests judge the recovery from a fault,
/// not the speed (`scripts/realtime-under-load.sh` runs the shipped setup).
fn patient_pivot(dir: &TempDir) -> String {
    let task = sg_test_kit::FIG7_TASK_TOML.replace("timeout_s = 10.0", "timeout_s = 60.0");
    let task_path = dir.file("pivot-task.toml");
    std::fs::write(&task_path, task).expect("write the task");
    let setup = std::fs::read_to_string(sg_test_kit::fig7_setup_path())
        .expect("the pivot setup")
        .replace(
            "task_file = \"tasks/finger-block-pivot.toml\"",
            &format!("task_file = {:?}", task_path.display().to_string()),
        )
        .replace(
            "world_file = \"worlds/finger-block.toml\"",
            &format!(
                "world_file = {:?}",
                sg_test_kit::config_path("worlds/finger-block.toml")
                    .display()
                    .to_string()
            ),
        );
    let setup_path = dir.file("pivot-setup.toml");
    std::fs::write(&setup_path, setup).expect("write the setup");
    setup_path.display().to_string()
}

#[test]
fn the_real_time_pivot_survives_planner_and_estimator_faults() {
    let runs = fault::runs(1);
    let dir = TempDir::new("patient_pivot");
    let pivot = patient_pivot(&dir);
    let cases = [
        ("pivot-planner-kill", Target::Child("planner"), Kind::Kill),
        (
            "pivot-planner-stop-3",
            Target::Child("planner"),
            Kind::Stop(Duration::from_secs(3)),
        ),
        (
            "pivot-estimator-kill",
            Target::Child("estimator"),
            Kind::Kill,
        ),
    ];
    for (name, target, kind) in cases {
        let out = campaign(
            &Case {
                name,
                setup: &pivot,
                extra: &[],
                target,
                kind,
                window: (0.3, 2.0),
                seed: fault::seed(17),
            },
            runs,
        );
        assert_completed(name, &out, 0.95);
    }
}
