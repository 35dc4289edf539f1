//! The shipped task files load, describe the same bodies as the simulator worlds they run in,
//! and rebuild the shipped scenes (`config/scenes/*.json`) from geometry alone.

use std::path::Path;

use sg_geometry::{Pose2, Vector2};
use sg_mechanics::{Scene, SceneFile};
use sg_task::{Goal, Stage, Task, build_scene, check_world_matches_task, load_task};
use sg_test_kit::config_dir;

fn task(name: &str) -> Task {
    load_task(config_dir().join("tasks").join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn shipped_scene(name: &str) -> Scene {
    let path = config_dir().join("scenes").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    Scene::from_json(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// `task` with its single stage's goal replaced by `goal`.
fn with_goal(mut task: Task, goal: Goal) -> Task {
    task.stages.truncate(1);
    task.stages[0] = Stage {
        goal,
        ..task.stages[0].clone()
    };
    task
}

/// Builds the scene at the shipped pose and compares it with the shipped file, field by field
/// (name, description and goal mode are the file's own; numbers within 1e-12).
fn assert_rebuilds(task: &Task, object: Pose2, hand: Pose2, shipped: &str) {
    let expected = shipped_scene(shipped);
    let built = build_scene(task, &object, &hand, 0).unwrap_or_else(|e| panic!("{shipped}: {e}"));
    let mut got: SceneFile = built.scene.to_file();
    let want = expected.to_file();
    got.name.clone_from(&want.name);
    got.description.clone_from(&want.description);
    got.goal_mode.clone_from(&want.goal_mode);
    if want.goal.is_none() {
        got.goal = None;
    }
    let close = |a: &[f64], b: &[f64]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12)
    };
    assert_eq!(got.env_contacts.len(), want.env_contacts.len(), "{shipped}");
    assert_eq!(
        got.hand_contacts.len(),
        want.hand_contacts.len(),
        "{shipped}"
    );
    let pairs = got
        .env_contacts
        .iter()
        .zip(&want.env_contacts)
        .chain(got.hand_contacts.iter().zip(&want.hand_contacts));
    for (g, w) in pairs {
        assert!(
            close(&g.p, &w.p) && close(&g.n, &w.n),
            "{shipped}: {g:?} vs {w:?}"
        );
        assert_eq!(g.mu, w.mu, "{shipped}");
    }
    assert!(close(&got.hand_pose.p, &want.hand_pose.p), "{shipped}");
    assert_eq!(got.hand_pose.theta, want.hand_pose.theta, "{shipped}");
    assert_eq!(got.goal, want.goal, "{shipped}");
    assert_eq!(got.force_magnitude, want.force_magnitude, "{shipped}");
    assert_eq!(
        got.characteristic_length, want.characteristic_length,
        "{shipped}"
    );
    // And in fact exactly equal, as parsed from the file.
    let mut exact = got;
    exact.env_contacts.clone_from(&want.env_contacts);
    exact.hand_contacts.clone_from(&want.hand_contacts);
    exact.hand_pose = want.hand_pose.clone();
    assert_eq!(exact, want, "{shipped}");
    assert_eq!(
        built.scene.env_contacts_in_world, expected.env_contacts_in_world,
        "{shipped}"
    );
    assert_eq!(
        built.scene.hand_contacts_in_hand, expected.hand_contacts_in_hand,
        "{shipped}"
    );
}

fn pose(x: f64, y: f64) -> Pose2 {
    Pose2::new(0.0, Vector2::new(x, y))
}

#[test]
fn every_task_file_loads() {
    let mut names: Vec<String> = std::fs::read_dir(config_dir().join("tasks"))
        .expect("config/tasks exists")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "cube-flip.toml",
            "finger-block-pivot.toml",
            "finger-block-slide.toml"
        ]
    );
    for name in &names {
        let t = task(name);
        assert!(t.expected_final_world_from_object().is_some(), "{name}");
        for s in &t.stages {
            assert!(
                s.replan_period_s < 0.1,
                "{name}: below the setups' action horizon"
            );
        }
    }
}

#[test]
fn tasks_describe_the_bodies_of_their_worlds() {
    for (task_name, world) in [
        ("finger-block-pivot.toml", "finger-block.toml"),
        ("finger-block-slide.toml", "finger-block-slide.toml"),
        ("cube-flip.toml", "cube-palm.toml"),
    ] {
        let t = task(task_name);
        let world_path = config_dir().join("worlds").join(world);
        let w = sg_config::load_sim_world(&world_path).unwrap_or_else(|e| panic!("{world}: {e}"));
        assert_eq!(t.object, w.object, "{task_name} vs {world}");
        assert_eq!(t.environment, w.environment, "{task_name} vs {world}");
        assert_eq!(t.friction, w.friction, "{task_name} vs {world}");
        assert_eq!(t.hand.shape, w.hand.shape, "{task_name} vs {world}");
        let task_path = config_dir().join("tasks").join(task_name);
        check_world_matches_task(&t, &task_path, &w, &world_path).unwrap_or_else(|e| panic!("{e}"));
    }
}

#[test]
fn every_shipped_setup_names_a_task_and_world_that_match() {
    let mut checked = 0;
    for entry in std::fs::read_dir(config_dir()).expect("config/") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let setup = sg_config::load_robot_setup(&path).unwrap_or_else(|e| panic!("{e}"));
        let Some(world) = setup.load_world().unwrap_or_else(|e| panic!("{e}")) else {
            continue;
        };
        let task = load_task(&setup.process.task_file).unwrap_or_else(|e| panic!("{e}"));
        let world_path = setup.process.world_file.as_deref().expect("a sim setup");
        check_world_matches_task(&task, &setup.process.task_file, &world, world_path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        checked += 1;
    }
    assert!(checked >= 4, "{checked} simulator setups");
}

#[test]
fn setups_point_at_the_task_files() {
    for (setup, task_name) in [
        ("sim-finger-block.toml", "finger-block-pivot.toml"),
        ("sim-finger-block-slide.toml", "finger-block-slide.toml"),
        ("sim-cube-flip.toml", "cube-flip.toml"),
    ] {
        let s = sg_config::load_robot_setup(config_dir().join(setup))
            .unwrap_or_else(|e| panic!("{setup}: {e}"));
        assert!(
            s.process
                .task_file
                .ends_with(Path::new("tasks").join(task_name)),
            "{setup}: {}",
            s.process.task_file.display()
        );
        load_task(&s.process.task_file).unwrap_or_else(|e| panic!("{setup}: {e}"));
    }
}

#[test]
fn the_finger_block_scenes_are_rebuilt_from_geometry() {
    let block = pose(0.0, 0.05);
    let finger = pose(0.0, 0.1);
    let pivot = task("finger-block-pivot.toml");
    let goal = pivot.stages[0].goal.clone();
    assert_rebuilds(
        &with_goal(pivot, goal),
        block,
        finger,
        "finger_block_sff.json",
    );
    let slide = task("finger-block-slide.toml");
    let goal = Goal {
        object_velocity_x_m_s: Some(-0.1),
        ..Goal::default()
    };
    assert_rebuilds(
        &with_goal(slide, goal),
        block,
        finger,
        "finger_block_llf.json",
    );
    // (fig9_step_crawling.json puts the finger 3 cm off the hand frame's origin; the worlds'
    // point finger sits at the origin, so that scene is not one of these.)
}

#[test]
fn the_cube_palm_scenes_are_rebuilt_from_geometry() {
    let cube = task("cube-flip.toml");
    let object = pose(0.0, 0.02175);
    let hand = pose(0.0, 0.0435);
    let omega = |w: f64| Goal {
        object_angular_velocity_rad_s: Some(w),
        ..Goal::default()
    };
    let slide = |v: f64| Goal {
        object_velocity_x_m_s: Some(v),
        ..Goal::default()
    };
    let pivot_slide = |v: f64, w: f64| Goal {
        object_velocity_point_in_world_m: Some([0.0, 0.0]),
        object_velocity_x_m_s: Some(v),
        object_angular_velocity_rad_s: Some(w),
        ..Goal::default()
    };
    for (goal, file) in [
        (omega(0.1), "cube_palm.json"),
        (omega(0.1), "cube_palm_p1_pivot_e2.json"),
        (omega(-0.1), "cube_palm_p2_pivot_e1.json"),
        (pivot_slide(-0.1, 0.5), "cube_palm_p3_pivot_slide_e2.json"),
        (slide(0.1), "cube_palm_p4_slide_right.json"),
        (slide(-0.1), "cube_palm_p5_slide_left.json"),
        (pivot_slide(0.1, -0.5), "cube_palm_p6_pivot_slide_e1.json"),
    ] {
        assert_rebuilds(&with_goal(cube.clone(), goal), object, hand, file);
    }
    // The first stage of the shipped task is P1 itself.
    assert_rebuilds(&cube, object, hand, "cube_palm_p1_pivot_e2.json");
}
