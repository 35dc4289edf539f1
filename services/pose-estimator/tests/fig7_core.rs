//! The pure core on the paper's Fig. 7 block (a 10 cm square on a table, a point finger on its
//! top face), scenes rebuilt by `sg_task::build_scene` at every step: the "sff" pivot about the
//! left corner against the exact rotation, the "llf" slide, no mode, the fallbacks, bad input.

mod common;

use common::{HALF, action, action_at, action_stamp, arm, at, block, block_task, object, plane};
use sg_geometry::{Pose2, Vector2};
use sg_msgs::{ActionStamp, ObjectEstimate};
use sg_pose_estimator::kinematics::Priority;
use sg_pose_estimator::task_model::TaskModel;
use sg_pose_estimator::{
    ActionOutcome, Counters, Estimator, EstimatorSettings, MotionRule, Refused, Skip,
};

fn coarse() -> EstimatorSettings {
    // One sub-step per state, so the state spacing is the integration step.
    EstimatorSettings {
        max_substep_m: 1.0,
        max_substep_rad: 1.0,
        ..EstimatorSettings::default()
    }
}

fn estimator(model: TaskModel, settings: EstimatorSettings) -> Estimator<TaskModel> {
    Estimator::new(model, plane(), settings, true).expect("settings")
}

/// Pivots about the left corner by `angle` in `n` states, the hand translating (not turning)
/// on the circle through the finger; returns the position and angle errors against the exact
/// rotation, and the counters.
fn pivot(n: u64, angle: f64, settings: EstimatorSettings) -> (f64, f64, Counters) {
    let corner = Vector2::new(-HALF, 0.0);
    let finger0 = Vector2::new(0.0, 2.0 * HALF);
    let hand_at = |phi: f64| {
        let r = nalgebra::Rotation2::new(phi) * (finger0 - corner);
        Pose2::new(0.0, corner + r)
    };
    let mut e = estimator(block(), settings);
    e.update(&arm(1, &hand_at(0.0))).expect("first");
    assert_eq!(
        e.offer_action(&action(1, "sff", 1, 0)),
        Ok(ActionOutcome::Accepted)
    );
    let mut last = None;
    for k in 1..=n {
        let phi = angle * k as f64 / n as f64;
        last = Some(e.update(&arm(k + 1, &hand_at(phi))).expect("update"));
    }
    let update = last.expect("states");
    assert_eq!(update.rule, MotionRule::Kinematic);
    let got = object(&update.estimate);
    let exact_center =
        corner + nalgebra::Rotation2::new(angle) * (Vector2::new(0.0, HALF) - corner);
    (
        (got.translation - exact_center).norm(),
        (got.theta - angle).abs(),
        *e.counters(),
    )
}

#[test]
fn sff_rotates_the_block_about_its_left_corner() {
    // The hand translates along the circle, so each state step is a chord: not exactly a
    // motion the mode allows, and the error shrinks with the step.
    let angle = 0.3;
    for priority in [Priority::Equal, Priority::EnvironmentFirst] {
        let settings = EstimatorSettings {
            priority,
            ..coarse()
        };
        let (p20, a20, _) = pivot(20, angle, settings);
        let (p200, a200, _) = pivot(200, angle, settings);
        let (p2k, a2k, counters) = pivot(2000, angle, settings);
        eprintln!(
            "sff pivot by {angle} rad ({priority:?}), position / angle error: {p20:.2e} m / \
             {a20:.2e} rad (20 steps), {p200:.2e} / {a200:.2e} (200), {p2k:.2e} / {a2k:.2e} \
             (2000)"
        );
        // At least first order: ten times the steps, at most a fifth of the error. (Plain
        // least squares is first order; with the corner held exactly, second order.)
        assert!(p20 < 5e-4 && a20 < 1e-3, "{p20} {a20}");
        assert!(p200 < p20 / 5.0 && a200 < a20 / 5.0);
        assert!(p2k < p200 / 5.0 && a2k < a200 / 5.0);
        assert!(p2k < 5e-6 && a2k < 1e-5);
        assert_eq!(counters.substeps(MotionRule::Kinematic), 2000);
        assert_eq!(counters.scene_failures, 0);
        // Default sub-steps (0.5 mm) split each 1.7 mm state step in four: several times
        // better than the coarse sampling alone.
        let fine = EstimatorSettings {
            priority,
            ..EstimatorSettings::default()
        };
        let (p, a, _) = pivot(20, angle, fine);
        assert!(p < p20 / 3.0 && a < a20 / 3.0, "{p} {a}");
    }
}

#[test]
fn sff_with_the_hand_turning_along_is_exact() {
    // The hand frame turning with the block: the hand motion is a rotation the mode allows
    // exactly, so the estimate is the exact rotation whatever the step.
    let corner = Pose2::new(0.0, Vector2::new(-HALF, 0.0));
    let hand0 = at(0.0, 2.0 * HALF);
    let turned = |phi: f64| {
        let about = Pose2::new(phi, Vector2::zeros());
        corner.compose(&about).compose(&corner.inverse())
    };
    let mut e = estimator(block(), coarse());
    e.update(&arm(1, &hand0)).expect("first");
    e.offer_action(&action(1, "sff", 1, 0)).expect("valid");
    let angle = 0.3;
    let mut last = None;
    for k in 1..=10u64 {
        let motion = turned(angle * k as f64 / 10.0);
        last = Some(
            e.update(&arm(k + 1, &motion.compose(&hand0)))
                .expect("update"),
        );
    }
    let update = last.expect("states");
    let expected = turned(angle).compose(&block_task(HALF).initial_world_from_object());
    let got = object(&update.estimate);
    assert!(update.max_residual < 1e-12, "{update:?}");
    assert!(
        (got.translation - expected.translation).norm() < 1e-12,
        "{got:?}"
    );
    assert!((got.theta - angle).abs() < 1e-12);
}

#[test]
fn llf_carries_the_block_left_with_the_hand() {
    let mut e = estimator(block(), EstimatorSettings::default());
    e.update(&arm(1, &at(0.0, 2.0 * HALF))).expect("first");
    e.offer_action(&action(1, "llf", 1, 0)).expect("valid");
    let mut last = None;
    for k in 1..=100u64 {
        last = Some(
            e.update(&arm(k + 1, &at(-0.0002 * k as f64, 2.0 * HALF)))
                .expect("update"),
        );
    }
    let update = last.expect("states");
    let got = object(&update.estimate);
    assert_eq!(update.rule, MotionRule::Kinematic);
    assert!(update.max_residual < 1e-12);
    assert!(
        (got.translation - Vector2::new(-0.02, HALF)).norm() < 1e-12,
        "{got:?}"
    );
    assert!(got.theta.abs() < 1e-12);
    assert_eq!(update.estimate.mode_str(), "llf");
}

#[test]
fn without_a_mode_the_object_stays_put() {
    let initial = block_task(HALF).initial_world_from_object();
    let mut e = estimator(block(), EstimatorSettings::default());
    let first = e.update(&arm(1, &at(0.0, 0.1))).expect("first");
    assert_eq!(
        (first.rule, first.estimate.mode_len),
        (MotionRule::NoMode, 0)
    );
    let moved = e
        .update(&arm(2, &Pose2::new(0.2, Vector2::new(-0.01, 0.1))))
        .expect("second");
    assert_eq!(moved.rule, MotionRule::NoMode);
    assert_eq!(object(&moved.estimate), initial);
    assert_eq!(moved.estimate.stamp_ns, common::stamp(2));
    assert_eq!(moved.estimate.seq, 2);
    // A mode that fits no scene (two letters, three contacts, planned from an estimate the
    // estimator never made): the table holds the block.
    e.offer_action(&action(1, "ff", 99, 0)).expect("valid");
    let held = e.update(&arm(3, &at(-0.02, 0.1))).expect("third");
    assert_eq!(held.rule, MotionRule::HeldByEnvironment);
    assert_eq!(object(&held.estimate), initial);
}

#[test]
fn a_block_held_by_the_finger_alone_moves_rigidly_with_it() {
    // The block 10 cm above the table: build_scene finds no environment contact.
    let lifted = TaskModel::new(block_task(0.15));
    let initial = lifted.task().initial_world_from_object();
    let mut e = estimator(lifted, EstimatorSettings::default());
    let hand0 = at(0.0, 0.2);
    e.update(&arm(1, &hand0)).expect("first");
    e.offer_action(&action(1, "sff", 1, 0)).expect("valid");
    let hand1 = Pose2::new(0.02, Vector2::new(0.001, 0.201));
    let u = e.update(&arm(2, &hand1)).expect("second");
    assert_eq!(u.rule, MotionRule::CarriedByHand);
    let expected = hand1.compose(&hand0.inverse()).compose(&initial);
    let got = object(&u.estimate);
    assert!(
        (got.translation - expected.translation).norm() < 1e-12,
        "{got:?}"
    );
    assert!((got.theta - expected.theta).abs() < 1e-12);
    assert!(e.counters().scene_failures > 0);
}

#[test]
fn bad_and_stale_states_are_skipped_and_counted() {
    let mut e = estimator(block(), EstimatorSettings::default());
    let hand = at(0.0, 0.1);
    e.update(&arm(2, &hand)).expect("first");
    let mut nan = arm(3, &hand);
    nan.position_m_in_base[0] = f64::NAN;
    assert!(matches!(e.update(&nan), Err(Skip::Invalid(_))));
    let mut fault = arm(3, &hand);
    fault.status = sg_msgs::DriverStatus::Fault.as_u8();
    assert_eq!(e.update(&fault), Err(Skip::DriverFault));
    assert!(matches!(
        e.update(&arm(2, &hand)),
        Err(Skip::Repeated { seq: 2 })
    ));
    assert!(matches!(
        e.update(&arm(1, &hand)),
        Err(Skip::NotNewer { .. })
    ));
    let c = e.counters();
    assert_eq!(
        (
            c.skipped_invalid,
            c.skipped_fault,
            c.skipped_stale,
            c.skipped()
        ),
        (1, 1, 2, 4)
    );
    // The next good state is used; the estimate seq counts estimates only.
    assert_eq!(e.update(&arm(4, &hand)).expect("good").estimate.seq, 2);
    let mut bad_action = action(5, "sff", 1, 0);
    bad_action.psi = f64::NAN;
    assert!(matches!(
        e.offer_action(&bad_action),
        Err(Refused::Invalid(_))
    ));
    assert!(e.active().is_none());
}

#[test]
fn a_measurement_pulls_the_estimate_when_fusion_is_on() {
    let mut e = estimator(block(), EstimatorSettings::default());
    let first = e.update(&arm(1, &at(0.0, 0.1))).expect("first").estimate;
    let measured = ObjectEstimate {
        seq: 1,
        object_pose_in_plane: [0.01, HALF, 0.1],
        ..first
    };
    assert_eq!(e.offer_measurement(&measured), Ok(true));
    // The same sample again is not blended twice.
    assert_eq!(e.offer_measurement(&measured), Ok(false));
    let got = e.world_from_object();
    assert!((got.translation.x - 0.001).abs() < 1e-15 && (got.theta - 0.01).abs() < 1e-15);
    let mut off =
        Estimator::new(block(), plane(), EstimatorSettings::default(), false).expect("settings");
    assert_eq!(off.offer_measurement(&measured), Err(Refused::FusionOff));
    let zero_step = EstimatorSettings {
        max_substep_m: 0.0,
        ..EstimatorSettings::default()
    };
    assert!(Estimator::new(block(), plane(), zero_step, false).is_err());
}

/// The hand on the circle through the finger when the block has pivoted by `phi` about its
/// left corner.
fn pivot_hand(phi: f64) -> Pose2 {
    let corner = Vector2::new(-HALF, 0.0);
    let finger0 = Vector2::new(0.0, 2.0 * HALF);
    Pose2::new(
        0.0,
        corner + nalgebra::Rotation2::new(phi) * (finger0 - corner),
    )
}

/// The action the planner would publish from estimate `e` of the pivoting block: mode "ff"
/// (the lifted corner is no longer a contact), stamped with it.
fn action_from(e: &ObjectEstimate, seq: u64) -> sg_msgs::HfvcAction {
    let stamp = ActionStamp {
        stamp_ns: e.stamp_ns,
        estimate_object_pose_in_plane: e.object_pose_in_plane,
        estimate_hand_pose_in_plane: e.hand_pose_in_plane,
        ..action_stamp(seq, e.seq, 0)
    };
    action_at(seq, "ff", &stamp)
}

#[test]
fn a_restarted_estimator_resumes_from_the_newest_actions_estimate() {
    // The first estimator pivots the block to 0.2 rad; the planner's last action was planned
    // from its estimate at 0.15 rad; the estimator dies; the hand goes on to 0.16 rad.
    let mut first = estimator(block(), coarse());
    first.update(&arm(1, &pivot_hand(0.0))).expect("first");
    first
        .offer_action(&action(1, "sff", 1, 0))
        .expect("accepted");
    let mut basis = None;
    for k in 1..=150u64 {
        let update = first
            .update(&arm(k + 1, &pivot_hand(0.001 * k as f64)))
            .expect("update");
        basis = Some(update.estimate);
    }
    let basis = basis.expect("estimates");
    let planned = action_from(&basis, 7);
    let next = arm(300, &pivot_hand(0.16));
    let continued = first.update(&next).expect("the first estimator goes on");

    let mut restarted = estimator(block(), coarse());
    let resumed = restarted
        .resume(&planned, &next)
        .expect("recent and consistent");
    assert_eq!((resumed.action_seq, resumed.estimate_seq), (7, basis.seq));
    assert!((resumed.world_from_object.theta - 0.15).abs() < 1e-3);
    let hand_gap = (pivot_hand(0.16).translation - pivot_hand(0.15).translation).norm();
    assert!((resumed.hand_offset_m - hand_gap).abs() < 1e-12);
    let update = restarted
        .update(&next)
        .expect("integrates the hand's last motion");
    assert_eq!(update.rule, MotionRule::Kinematic);
    assert_eq!(update.estimate.seq, basis.seq + 1, "seq counts on");
    assert_eq!(update.estimate.mode_str(), "ff");
    let got = object(&update.estimate);
    let want = object(&continued.estimate);
    assert!(
        (got.translation - want.translation).norm() < 1e-4 && (got.theta - want.theta).abs() < 1e-3,
        "resumed {got:?} against the estimator that never stopped {want:?}"
    );
    assert!((got.theta - 0.16).abs() < 2e-3, "{}", got.theta);
    // Once started, there is nothing to resume.
    assert_eq!(
        restarted.resume(&planned, &next),
        Err(sg_pose_estimator::NotResumed::AlreadyRunning)
    );
}

#[test]
fn a_stale_or_inconsistent_action_is_not_resumed_from() {
    let basis = ObjectEstimate {
        seq: 40,
        stamp_ns: common::stamp(40),
        object_pose_in_plane: [-0.002, 0.055, 0.1],
        hand_pose_in_plane: [
            pivot_hand(0.1).translation.x,
            pivot_hand(0.1).translation.y,
            0.0,
        ],
        stage: 0,
        mode: [0; sg_msgs::MAX_MODE_LEN],
        mode_len: 0,
    };
    let planned = action_from(&basis, 3);
    // 2.5 s later: too old.
    let mut late = arm(40, &pivot_hand(0.1));
    late.stamp_ns = basis.stamp_ns + 2_500_000_000;
    let mut e = estimator(block(), coarse());
    let why = e.resume(&planned, &late).expect_err("too old");
    assert_eq!(
        why.to_string(),
        "the newest action is 2.500 s old (at most 2.000 s)"
    );
    // The hand 2 cm away: the world moved on without the estimator.
    let moved = arm(
        41,
        &at(
            pivot_hand(0.1).translation.x + 0.02,
            pivot_hand(0.1).translation.y,
        ),
    );
    let why = e.resume(&planned, &moved).expect_err("hand moved");
    assert!(
        why.to_string().starts_with("the measured hand is 20.0 mm"),
        "{why}"
    );
    // Refused resumes leave the estimator at the task's initial pose.
    let update = e.update(&moved).expect("first state");
    assert_eq!(
        object(&update.estimate),
        Pose2::new(0.0, Vector2::new(0.0, HALF))
    );
}
