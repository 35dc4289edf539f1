//! The pose estimator's drift against the simulator's truth, over the real processes in
//! lockstep: `sg-sim` (the Fig. 7 block, `config/sim-finger-block.toml`), `sg action
//! publish` with the action `sg plan` selects for a shipped scene, `sg-hfvc-executor`, and
//! `sg-pose-estimator`, each under the test's own iceoryx2 prefix. Estimates and `sg/sim/truth`
//! are matched by stamp (same tick, same stamp); the drift is printed and held to a generous
//! bound. Run with `--nocapture` to see the numbers.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use sg_ipc::testing::IsolatedPrefix;
use sg_msgs::{ObjectEstimate, SimTruth, qos};
use sg_system_tests::{
    Proc, TempDir, binary, fixed_action, lockstep_executor, lockstep_sim, plan_file,
};

const SETUP: &str = sg_test_kit::FIG7_SETUP;

/// One lockstep run.
struct Run {
    /// Scene planned by `sg plan` (its selected action is published).
    scene: &'static str,
    /// Simulator world.
    world: &'static str,
    /// The estimator's task (its table friction is the world's).
    task: &'static str,
    /// Simulated ticks.
    ticks: u64,
    /// `--priority` of the estimator.
    priority: &'static str,
}

/// What a run measured.
struct Drift {
    matched: usize,
    last: SimTruth,
    last_estimate: ObjectEstimate,
    first: SimTruth,
    final_position_m: f64,
    final_angle_rad: f64,
    max_position_m: f64,
    max_angle_rad: f64,
    report: String,
}

/// Position (m) and wrapped angle (rad) errors of an estimate against the truth.
fn errors(estimate: &ObjectEstimate, truth: &SimTruth) -> (f64, f64) {
    let [ex, ey, et] = estimate.object_pose_in_plane;
    let [tx, ty, tt] = truth.object_pose_in_plane;
    (
        (ex - tx).hypot(ey - ty),
        (et - tt).sin().atan2((et - tt).cos()).abs(),
    )
}

fn run(tag: &str, run: &Run) -> Drift {
    let dir = TempDir::new(tag);
    let plan = plan_file(run.scene, &dir);
    let iso = IsolatedPrefix::new(tag);
    let prefix = iso.prefix();
    let ticks = run.ticks.to_string();
    let mut sim = lockstep_sim(
        SETUP,
        &["--world", run.world, "--max-ticks", &ticks],
        prefix,
    );
    let mut action = fixed_action(&plan, prefix);
    let mut estimator = Proc::spawn(
        "estimator",
        &binary("sg-pose-estimator"),
        &[
            "--setup",
            SETUP,
            "--task",
            run.task,
            "--priority",
            run.priority,
            "--iceoryx2-prefix",
            prefix,
        ],
    );
    estimator.wait_for_line("ready", Duration::from_secs(60));
    // The action reaches the estimator through the history within milliseconds; the block
    // only moves once the executor answers.
    estimator.wait_for_line("mode ", Duration::from_secs(10));

    let node = iso.context().create_node("drift_test").expect("node");
    let truth_sub = qos::open::<sg_msgs::SimTruth, _>(&node)
        .expect("topic")
        .subscriber_builder()
        .create()
        .expect("subscriber");
    let estimate_sub = qos::open::<sg_msgs::ObjectEstimate, _>(&node)
        .expect("topic")
        .subscriber_builder()
        .create()
        .expect("subscriber");
    let mut executor = lockstep_executor(SETUP, prefix);

    let mut truths: HashMap<u64, SimTruth> = HashMap::new();
    let mut estimates: HashMap<u64, ObjectEstimate> = HashMap::new();
    let mut last_truth_stamp = None;
    let start = Instant::now();
    let mut sim_done: Option<Instant> = None;
    loop {
        while let Some(s) = truth_sub.receive().expect("receive truth") {
            let t = *s.payload();
            last_truth_stamp = Some(t.stamp_ns);
            truths.insert(t.stamp_ns, t);
        }
        while let Some(s) = estimate_sub.receive().expect("receive estimate") {
            let e = *s.payload();
            estimates.insert(e.stamp_ns, e);
        }
        if sim_done.is_none() && !sim.is_running() {
            sim_done = Some(Instant::now());
        }
        // After the simulator's last tick, give the estimator a moment for its last state.
        let last_estimated = last_truth_stamp.is_some_and(|s| estimates.contains_key(&s));
        if sim_done.is_some_and(|at| last_estimated || at.elapsed() > Duration::from_secs(2)) {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the lockstep run did not finish"
        );
        std::thread::sleep(Duration::from_micros(50));
    }
    let sim_status = sim.wait_exit(Duration::from_secs(10));
    assert!(sim_status.success(), "sim failed:\n{}", sim.stderr());
    for p in [&mut estimator, &mut executor, &mut action] {
        p.signal("INT");
    }
    let estimator_status = estimator.wait_exit(Duration::from_secs(30));
    assert!(
        estimator_status.success(),
        "estimator:\n{}",
        estimator.stderr()
    );
    let _ = executor.wait_exit(Duration::from_secs(30));
    let _ = action.wait_exit(Duration::from_secs(30));
    let summary = estimator
        .stderr()
        .lines()
        .find(|l| l.contains("estimates published"))
        .unwrap_or_else(|| panic!("no summary line:\n{}", estimator.stderr()))
        .to_owned();

    // Match by stamp, in tick order.
    let mut matched: Vec<(&SimTruth, &ObjectEstimate)> = truths
        .values()
        .filter_map(|t| estimates.get(&t.stamp_ns).map(|e| (t, e)))
        .collect();
    matched.sort_by_key(|(t, _)| t.tick);
    assert!(
        matched.len() >= 100,
        "only {} of {} ticks matched ({} truths, {} estimates)",
        matched.len(),
        run.ticks + 1,
        truths.len(),
        estimates.len()
    );
    let (first, _) = matched[0];
    let (last, last_estimate) = matched[matched.len() - 1];
    let (final_position_m, final_angle_rad) = errors(last_estimate, last);
    let (max_position_m, max_angle_rad) = matched.iter().fold((0.0f64, 0.0f64), |acc, (t, e)| {
        let (p, a) = errors(e, t);
        (acc.0.max(p), acc.1.max(a))
    });
    let course: Vec<String> = matched
        .iter()
        .filter(|(t, _)| [5, 20, 100, 300, 600, 900].contains(&t.tick))
        .map(|(t, e)| {
            let (p, a) = errors(e, t);
            format!("{}: {:.3} mm / {:.3}°", t.tick, p * 1e3, a.to_degrees())
        })
        .collect();
    let report = format!(
        "{tag} (--priority {}): {} ticks matched of {}; truth moved {:.2} mm, turned {:.2}°; \
         final error {:.3} mm / {:.3}°, max {:.3} mm / {:.3}°\n  by tick: {}\n  {summary}",
        run.priority,
        matched.len(),
        run.ticks + 1,
        (last.object_pose_in_plane[0] - first.object_pose_in_plane[0])
            .hypot(last.object_pose_in_plane[1] - first.object_pose_in_plane[1])
            * 1e3,
        (last.object_pose_in_plane[2] - first.object_pose_in_plane[2]).to_degrees(),
        final_position_m * 1e3,
        final_angle_rad.to_degrees(),
        max_position_m * 1e3,
        max_angle_rad.to_degrees(),
        course.join("; "),
    );
    assert_eq!(last.tick, run.ticks, "the last tick was not estimated");
    Drift {
        matched: matched.len(),
        last: *last,
        last_estimate: *last_estimate,
        first: *first,
        final_position_m,
        final_angle_rad,
        max_position_m,
        max_angle_rad,
        report,
    }
}

#[test]
fn sff_pivot_drift_against_truth() {
    let mut pivot = Run {
        scene: "config/scenes/finger_block_sff.json",
        world: "config/worlds/finger-block.toml",
        task: sg_test_kit::FIG7_TASK,
        ticks: 1_100,
        priority: "environment-first",
    };
    let rigid = run("pesff", &pivot);
    pivot.priority = "equal";
    let equal = run("pesffq", &pivot);
    eprintln!("{}\n{}", rigid.report, equal.report);
    let turned = rigid.last.object_pose_in_plane[2] - rigid.first.object_pose_in_plane[2];
    assert!(
        turned > 8f64.to_radians(),
        "the block turned only {turned} rad"
    );
    assert_eq!(rigid.last_estimate.mode_str(), "sff");
    assert!(rigid.matched > 0 && equal.matched > 0);
    // Generous bounds. The estimator integrates the flange, which the executor drives a
    // spring deflection (about 1.5 mm at 15 N) past the fingertip the truth follows.
    assert!(rigid.final_position_m < 1e-3 && rigid.final_angle_rad < 1f64.to_radians());
    assert!(rigid.max_position_m < 2e-3 && rigid.max_angle_rad < 2f64.to_radians());
    assert!(equal.final_position_m < 5e-3 && equal.final_angle_rad < 3f64.to_radians());
}

#[test]
fn llf_slide_drift_against_truth() {
    let slide = run(
        "pellf",
        &Run {
            scene: "config/scenes/finger_block_llf.json",
            world: "config/worlds/finger-block-slide.toml",
            task: "config/tasks/finger-block-slide.toml",
            ticks: 500,
            priority: "environment-first",
        },
    );
    eprintln!("{}", slide.report);
    let moved = slide.last.object_pose_in_plane[0] - slide.first.object_pose_in_plane[0];
    assert!(moved < -0.01, "the block moved only {moved} m in x");
    assert_eq!(slide.last_estimate.mode_str(), "llf");
    assert!(slide.final_position_m < 2e-3 && slide.final_angle_rad < 1f64.to_radians());
    assert!(slide.max_position_m < 3e-3 && slide.max_angle_rad < 2f64.to_radians());
}
