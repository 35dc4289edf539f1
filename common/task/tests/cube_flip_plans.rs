//! The shipped cube flip (`config/tasks/cube-flip.toml`) is plannable: along each stage's
//! nominal path the scene built from the geometry has the expected contacts and Algorithm 1
//! finds a mode, with the hand exactly on the object and with the hand pressed 1.5 mm into it
//! (what an estimate from the flange pose sees when the compliant tip carries 15 N).

use std::f64::consts::FRAC_PI_4;

use sg_geometry::{Pose2, Vector2, rotate};
use sg_mechanics::{PlanStatus, PlannerSettings, plan};
use sg_task::{SceneContact, Task, build_scene, load_task};

/// Half the cube's side (m).
const H: f64 = 0.02175;
/// How early the "tilt" stage stops before the palm lies on the face (rad), as in the task.
const TILT_MARGIN_RAD: f64 = 0.06;

fn task() -> Task {
    load_task(sg_test_kit::config_path("tasks/cube-flip.toml")).expect("the shipped task loads")
}

/// The left bottom corner e2, the pivot.
fn e2() -> Vector2<f64> {
    Vector2::new(-H, 0.0)
}

/// The cube rotated by `phi` about e2.
fn cube(phi: f64) -> Pose2 {
    Pose2::new(phi, e2() + rotate(&Vector2::new(H, H), phi))
}

/// The palm lying on the cube's top face (face A), centred, as at the start.
fn palm_on_top_face(phi: f64) -> Pose2 {
    Pose2::new(phi, e2() + rotate(&Vector2::new(H, 2.0 * H), phi))
}

/// The palm at angle `theta` touching the top-right vertex of the cube at 45° (the apex) at
/// its hand-frame x = +H, as pivoting about that vertex leaves it.
fn palm_on_apex(theta: f64) -> Pose2 {
    let apex = e2() + rotate(&Vector2::new(2.0 * H, 2.0 * H), FRAC_PI_4);
    Pose2::new(theta, apex + rotate(&Vector2::new(-H, 0.0), theta))
}

/// The nominal configuration of `stage` at fraction `f` of its way.
fn nominal(stage: usize, f: f64) -> (Pose2, Pose2) {
    match stage {
        0 => (cube(f * FRAC_PI_4), palm_on_top_face(f * FRAC_PI_4)),
        1 => (cube(FRAC_PI_4), palm_on_apex(FRAC_PI_4 * (1.0 - f))),
        2 => (
            cube(FRAC_PI_4),
            palm_on_apex(f * (FRAC_PI_4 - TILT_MARGIN_RAD)),
        ),
        _ => {
            // The cube turns back until its face meets the waiting palm, then both together.
            let phi = FRAC_PI_4 - f * (FRAC_PI_4 - 0.03);
            let palm_theta = FRAC_PI_4 - TILT_MARGIN_RAD;
            if phi > palm_theta {
                (cube(phi), palm_on_apex(palm_theta))
            } else {
                (cube(phi), palm_on_top_face(phi))
            }
        }
    }
}

/// `hand` moved `depth` into the object along its own −y.
fn pressed(hand: Pose2, depth: f64) -> Pose2 {
    Pose2::new(
        hand.theta,
        hand.translation + rotate(&Vector2::new(0.0, -depth), hand.theta),
    )
}

#[test]
fn every_stage_plans_along_its_nominal_path() {
    let task = task();
    assert_eq!(task.stages.len(), 4);
    for stage in 0..4 {
        for f in [0.0, 0.02, 0.25, 0.5, 0.75, 0.98, 1.0] {
            for depth in [0.0, 0.0015] {
                let (object, hand) = nominal(stage, f);
                let hand = pressed(hand, depth);
                let built = build_scene(&task, &object, &hand, stage)
                    .unwrap_or_else(|e| panic!("stage {stage} f {f} depth {depth}: {e}"));
                let p = plan(&built.scene, &PlannerSettings::default()).expect("plans");
                assert_eq!(
                    p.status,
                    PlanStatus::Ok,
                    "stage {stage} ({}) f {f} depth {depth}: contacts {:?}",
                    task.stages[stage].name,
                    built.contacts
                );
            }
        }
    }
}

#[test]
fn the_tip_starts_as_goal_p1_and_levels_on_the_apex_alone() {
    let task = task();
    let (object, hand) = nominal(0, 0.0);
    let built = build_scene(&task, &object, &hand, 0).expect("scene");
    let p = plan(&built.scene, &PlannerSettings::default()).expect("plans");
    let selected = p.selected.map(|i| p.outcomes[i].mode.to_string());
    assert_eq!(
        selected.as_deref(),
        Some("sfff"),
        "goal P1 (ALGORITHMS.md 11.1)"
    );
    // Level: the cube on e2 alone, the palm on the apex (vertex 2) alone.
    let (object, hand) = nominal(1, 1.0);
    let built = build_scene(&task, &object, &hand, 1).expect("scene");
    assert_eq!(
        built.contacts,
        vec![
            SceneContact::VertexOnSegment {
                vertex: 0,
                segment: 0
            },
            SceneContact::VertexOnPalm { vertex: 2 },
        ]
    );
    // The level goal keeps the object still: its world twist rows are zero on the hand.
    let goal = built.scene.goal.as_ref().expect("goal");
    assert_eq!(goal.rows.len(), 4);
    assert_eq!(goal.b, vec![0.0, 0.0, 0.0, -0.1]);
}

#[test]
fn a_full_flip_past_the_corner_is_not_plannable_with_this_palm() {
    // What the task file's comment claims: laying the cube onto its next face (90° in all)
    // with the palm pivoted onto the upper-right face fails half-way.
    let mut task = task();
    task.stages[3].goal.object_angular_velocity_rad_s = Some(0.1);
    let phi = FRAC_PI_4 + 0.5 * FRAC_PI_4;
    let apex = e2() + rotate(&Vector2::new(2.0 * H, 2.0 * H), phi);
    let theta = phi - std::f64::consts::FRAC_PI_2;
    let hand = Pose2::new(theta, apex + rotate(&Vector2::new(-H, 0.0), theta));
    let built = build_scene(&task, &cube(phi), &hand, 3).expect("scene");
    let p = plan(&built.scene, &PlannerSettings::default()).expect("plans");
    assert_eq!(p.status, PlanStatus::NoFeasibleMode);
}
