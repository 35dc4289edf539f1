//! Task errors that name what is wrong: the file and the field of every broken rule, numbers
//! echoed compactly, the characteristic length held to `sg_geometry`'s range, the sane physical
//! ranges of the geometry and the goals, and a task checked against the world it runs in.

use std::path::{Path, PathBuf};

use sg_config::{HandShape, SimWorld, load_sim_world};
use sg_task::{Task, TaskError, check_world_matches_task, load_task};
use sg_test_kit::config_dir;

fn cube_flip_text() -> String {
    std::fs::read_to_string(config_dir().join("tasks/cube-flip.toml")).expect("the shipped task")
}

/// `text` with `from` (which must occur) replaced by `to`.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} is in the text");
    text.replacen(from, to, 1)
}

/// The message of loading `text` as the task file `name` in a scratch directory, asserting it
/// is an `Invalid` error for `field` that names the file.
#[track_caller]
fn rejected(name: &str, text: &str, field: &str) -> String {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sg-task-errors");
    std::fs::create_dir_all(&dir).expect("scratch dir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    let err = load_task(&path).expect_err("refused");
    assert!(matches!(err, TaskError::Invalid { .. }), "{err:?}");
    assert_eq!(err.field(), Some(field), "{err}");
    let shown = err.to_string();
    assert!(
        shown.starts_with(&format!("{}: invalid `{field}` = ", path.display())),
        "{shown}"
    );
    shown
}

#[test]
fn the_characteristic_length_is_held_to_the_sane_range() {
    let text = cube_flip_text();
    for (length, echoed) in [
        ("5e-324", "5e-324"),
        ("1e308", "1e308"),
        ("0.0009", "0.0009"),
        ("11.0", "11"),
    ] {
        let shown = rejected(
            "tiny-l.toml",
            &edit(
                &text,
                "characteristic_length_m = 0.15",
                &format!("characteristic_length_m = {length}"),
            ),
            "characteristic_length_m",
        );
        assert!(
            shown.contains(&format!("= {echoed}: must be between 0.001 and 10 m")),
            "{shown}"
        );
    }
    let mut task = Task::from_toml_str(&text).expect("shipped");
    task.characteristic_length_m = 10.0;
    assert!(task.validate().is_ok(), "10 m is the bound itself");
}

#[test]
fn geometry_out_of_the_sane_ranges_names_its_field() {
    let text = cube_flip_text();
    let shown = rejected(
        "far.toml",
        &edit(
            &text,
            "initial_world_from_object = { x_m = 0.0, y_m = 0.02175",
            "initial_world_from_object = { x_m = 0.0, y_m = 1e308",
        ),
        "object.initial_world_from_object.y_m",
    );
    assert!(shown.contains("= 1e308: must lie within ±10"), "{shown}");
    let finger = edit(
        &text,
        "type = \"palm\"\nstart_in_hand_m = [0.03, 0.0]\nend_in_hand_m = [-0.03, 0.0]",
        "type = \"point_finger\"\nradius_m = 9.2e18",
    );
    let shown = rejected("finger.toml", &finger, "hand.shape.radius_m");
    assert!(shown.contains("= 9.2e18:"), "{shown}");
    rejected(
        "mu.toml",
        &edit(&text, "mu_object_hand = 1.2", "mu_object_hand = 12.0"),
        "friction.mu_object_hand",
    );
    rejected(
        "mass.toml",
        &edit(&text, "mass_kg = 0.05", "mass_kg = 5000.0"),
        "object.mass_kg",
    );
    let no_table = edit(
        &edit(
            &text,
            "[[environment]]\nname = \"table\"\nstart_in_world_m = [-0.5, 0.0]\nend_in_world_m = [0.5, 0.0]\n",
            "",
        ),
        "kind = \"task\"",
        "kind = \"task\"\nenvironment = []",
    );
    let shown = rejected("no-table.toml", &no_table, "environment");
    assert!(
        shown.contains("at least one [[environment]] segment"),
        "{shown}"
    );
    rejected(
        "expected.toml",
        &edit(
            &text,
            "expected_final_world_from_object = { x_m = 0.0",
            "expected_final_world_from_object = { x_m = -1e308",
        ),
        "expected_final_world_from_object.x_m",
    );
}

#[test]
fn goals_and_forces_out_of_the_sane_ranges_name_their_field() {
    let text = cube_flip_text();
    let shown = rejected(
        "fast.toml",
        &edit(
            &text,
            "goal = { object_angular_velocity_rad_s = 0.1 }",
            "goal = { object_angular_velocity_rad_s = 1e308 }",
        ),
        "stages[0].goal.object_angular_velocity_rad_s",
    );
    assert!(
        shown.contains("= 1e308: must lie within ±100 (the largest sane angular speed)"),
        "{shown}"
    );
    let sliding = edit(
        &text,
        "goal = { object_angular_velocity_rad_s = 0.1 }",
        "goal = { object_velocity_x_m_s = -11.0 }",
    );
    rejected(
        "slide.toml",
        &sliding,
        "stages[0].goal.object_velocity_x_m_s",
    );
    let shown = rejected(
        "force.toml",
        &edit(
            &text,
            "force_magnitude_n = 15.0",
            "force_magnitude_n = 1e308",
        ),
        "force_magnitude_n",
    );
    assert!(
        shown.contains("= 1e308: must not exceed the largest sane force magnitude (10000)"),
        "{shown}"
    );
    let end = edit(
        &text,
        "end = { object_angle_rad = 0.7853982 }",
        "end = { object_angle_rad = nan }",
    );
    let shown = rejected("end.toml", &end, "stages[0].end.object_angle_rad");
    assert!(shown.contains("= NaN: must be a finite number"), "{shown}");
}

#[test]
fn parse_errors_echo_numbers_compactly() {
    let text = edit(&cube_flip_text(), "timeout_s = 20.0", "timeout_s = \"x\"");
    let err = Task::from_toml_str(&text).expect_err("a string");
    assert!(matches!(err, TaskError::Parse { .. }), "{err:?}");
    // A float where an integer-valued enum tag is expected: the parser's echo is compacted.
    let kind = edit(&cube_flip_text(), "kind = \"task\"", "kind = 1e308");
    let shown = Task::from_toml_str(&kind)
        .expect_err("not a kind")
        .to_string();
    assert!(!shown.contains("00000000000000000000"), "{shown}");
}

fn cube_world() -> (SimWorld, PathBuf) {
    let path = config_dir().join("worlds/cube-palm.toml");
    (load_sim_world(&path).expect("the shipped world"), path)
}

fn cube_task() -> (Task, PathBuf) {
    let path = config_dir().join("tasks/cube-flip.toml");
    (load_task(&path).expect("the shipped task"), path)
}

/// The mismatch between the cube task and `world`, asserting it names both files and `field`.
#[track_caller]
fn mismatch(world: &SimWorld, field: &str) -> String {
    let (task, task_path) = cube_task();
    let world_path = Path::new("config/worlds/edited.toml");
    let err = check_world_matches_task(&task, &task_path, world, world_path).expect_err("differs");
    assert!(matches!(err, TaskError::WorldMismatch { .. }), "{err:?}");
    assert_eq!(err.field(), Some(field), "{err}");
    let shown = err.to_string();
    assert!(
        shown.starts_with(&format!(
            "{} and config/worlds/edited.toml disagree on `{field}`: ",
            task_path.display()
        )),
        "{shown}"
    );
    shown
}

#[test]
fn the_shipped_task_matches_its_world() {
    let (task, task_path) = cube_task();
    let (world, world_path) = cube_world();
    assert!(check_world_matches_task(&task, &task_path, &world, &world_path).is_ok());
}

#[test]
fn a_world_that_differs_from_the_task_is_reported_by_field() {
    let (world, _) = cube_world();
    let mut w = world.clone();
    w.object.vertices_m[2] = [0.03, 0.02175];
    let shown = mismatch(&w, "object.vertices_m[2]");
    assert!(
        shown.contains("the task has [0.02175, 0.02175], the world [0.03, 0.02175]"),
        "{shown}"
    );
    let mut w = world.clone();
    w.friction.mu_object_hand = 1.0;
    let shown = mismatch(&w, "friction.mu_object_hand");
    assert!(shown.contains("the task has 1.2, the world 1 "), "{shown}");
    let mut w = world.clone();
    w.hand.shape = HandShape::PointFinger { radius_m: 0.0 };
    let shown = mismatch(&w, "hand.shape.type");
    assert!(
        shown.contains("the task has \"palm\", the world \"point_finger\""),
        "{shown}"
    );
    let mut w = world.clone();
    w.environment[0].end_in_world_m = [0.4, 0.0];
    mismatch(&w, "environment[0].end_in_world_m");
    let mut w = world.clone();
    w.environment.push(w.environment[0].clone());
    let shown = mismatch(&w, "environment");
    assert!(
        shown.contains("the task has 1 segment(s), the world 2 segment(s)"),
        "{shown}"
    );
    let mut w = world.clone();
    w.environment[0].mu = Some(0.25);
    mismatch(&w, "environment[0].mu");
    let mut w = world.clone();
    w.object.mass_kg = None;
    let shown = mismatch(&w, "object.mass_kg");
    assert!(
        shown.contains("the task has 0.05, the world none"),
        "{shown}"
    );
    let mut w = world;
    w.object.initial_world_from_object.theta_rad = 0.1;
    mismatch(&w, "object.initial_world_from_object.theta_rad");
}
