//! Loading from files: relative paths in a setup resolve against the setup file's directory and
//! must exist, I/O errors name the file, parse errors carry the file path, and the kind rule
//! (`kind` field, else `worlds/` directory, else setup) picks the right type.

mod common;

use std::path::Path;

use common::{REAL_ROBOT_SECTIONS, SETUP_TOML, WORLD_TOML, assert_invalid, edit, scratch_dir};
use sg_config::{ConfigError, ConfigFile, ConfigKind, detect_kind, load_any, load_robot_setup};

/// `SETUP_TOML` turned into a simulator setup that uses `world_file`.
fn sim_setup(world_file: &str) -> String {
    let (without_real_robot, _) = SETUP_TOML
        .split_once(REAL_ROBOT_SECTIONS)
        .expect("the fixture has the real-robot sections");
    edit(
        without_real_robot,
        "driver = \"ur5e\"",
        &format!("driver = \"sim\"\nworld_file = {world_file:?}"),
    )
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().expect("a parent")).expect("mkdir");
    std::fs::write(path, text).expect("write a fixture file");
}

#[test]
fn relative_paths_resolve_against_the_setup_directory() {
    let dir = scratch_dir("relative_paths_resolve");
    write(&dir.join("setups/worlds/w.toml"), WORLD_TOML);
    write(&dir.join("setups/scenes/finger_block_sff.json"), "{}");
    write(&dir.join("setups/s.toml"), &sim_setup("worlds/w.toml"));
    let setup = load_robot_setup(dir.join("setups/s.toml")).expect("loads");
    assert_eq!(
        setup.process.world_file.as_deref(),
        Some(dir.join("setups/worlds/w.toml").as_path())
    );
    assert_eq!(
        setup.process.task_file,
        dir.join("setups/scenes/finger_block_sff.json")
    );
    let world = setup.load_world().expect("world loads").expect("sim");
    assert_eq!(world.friction.mu_object_environment, 0.8);
}

#[test]
fn absolute_paths_are_kept() {
    let dir = scratch_dir("absolute_paths_are_kept");
    let world = dir.join("elsewhere/w.toml");
    write(&world, WORLD_TOML);
    write(&dir.join("a/scenes/finger_block_sff.json"), "{}");
    let world_str = world.to_str().expect("a UTF-8 temp path");
    write(&dir.join("a/s.toml"), &sim_setup(world_str));
    let setup = load_robot_setup(dir.join("a/s.toml")).expect("loads");
    assert_eq!(setup.process.world_file.as_deref(), Some(world.as_path()));
}

#[test]
fn relative_world_path_that_does_not_exist_is_rejected() {
    let dir = scratch_dir("missing_world");
    write(&dir.join("scenes/finger_block_sff.json"), "{}");
    // The world exists next to the working directory's config/, but not next to the setup.
    write(&dir.join("s.toml"), &sim_setup("worlds/finger-block.toml"));
    let err = load_robot_setup(dir.join("s.toml")).expect_err("no such world");
    assert!(
        err.to_string().contains("worlds/finger-block.toml"),
        "{err}"
    );
    let reason = assert_invalid(Err::<(), _>(err), "process.world_file");
    assert!(reason.contains("does not exist"), "{reason}");
}

#[test]
fn missing_task_file_is_rejected() {
    let dir = scratch_dir("missing_task");
    write(&dir.join("s.toml"), SETUP_TOML);
    assert_invalid(load_robot_setup(dir.join("s.toml")), "process.task_file");
}

#[test]
fn world_time_step_must_match_the_servo_period() {
    let dir = scratch_dir("time_step_mismatch");
    write(
        &dir.join("worlds/w.toml"),
        &edit(WORLD_TOML, "[object]", "time_step_s = 0.001\n\n[object]"),
    );
    write(&dir.join("scenes/finger_block_sff.json"), "{}");
    write(&dir.join("s.toml"), &sim_setup("worlds/w.toml"));
    let setup = load_robot_setup(dir.join("s.toml")).expect("the setup itself is fine");
    let err = setup.load_world().expect_err("0.001 s at 500 Hz");
    assert_eq!(err.path(), Some(dir.join("worlds/w.toml").as_path()));
    assert_eq!(
        err.to_string(),
        format!(
            "{}: invalid `time_step_s` = 0.001: must equal the setup's servo period \
             1/rates.servo_hz (0.002 s)",
            dir.join("worlds/w.toml").display()
        )
    );
    let reason = assert_invalid(Err::<(), _>(err), "time_step_s");
    assert!(reason.contains("servo period"), "{reason}");
}

#[test]
fn unreadable_file_is_an_io_error_naming_the_path() {
    let dir = scratch_dir("io_error");
    let err = load_robot_setup(dir.join("nope.toml")).expect_err("no such file");
    assert!(matches!(err, ConfigError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("nope.toml"), "{err}");
}

#[test]
fn parse_errors_name_the_file() {
    let dir = scratch_dir("parse_error_names_file");
    let path = dir.join("bad.toml");
    write(&path, &edit(SETUP_TOML, "[limits]", "[limits]\nbogus = 1"));
    let err = load_robot_setup(&path).expect_err("unknown field");
    let shown = err.to_string();
    assert!(
        shown.starts_with(&format!("{}:", path.display())),
        "{shown}"
    );
    assert!(shown.contains("bogus"), "{shown}");
}

#[test]
fn kind_field_decides_first() {
    let k = detect_kind(Path::new("config/worlds/x.toml"), SETUP_TOML).expect("has a kind");
    assert_eq!(k, ConfigKind::RobotSetup);
    let k = detect_kind(Path::new("config/x.toml"), WORLD_TOML).expect("has a kind");
    assert_eq!(k, ConfigKind::SimWorld);
    let err = detect_kind(Path::new("config/x.toml"), "kind = \"scene\"").expect_err("unknown");
    assert_invalid(Err::<(), _>(err), "kind");
}

#[test]
fn without_kind_the_directory_decides() {
    let no_kind_world = edit(WORLD_TOML, "kind = \"sim_world\"\n", "");
    let no_kind_setup = edit(SETUP_TOML, "kind = \"robot_setup\"\n", "");
    let k = detect_kind(Path::new("config/worlds/x.toml"), &no_kind_world).expect("toml");
    assert_eq!(k, ConfigKind::SimWorld);
    let k = detect_kind(Path::new("config/x.toml"), &no_kind_setup).expect("toml");
    assert_eq!(k, ConfigKind::RobotSetup);

    let dir = scratch_dir("kind_by_directory");
    write(&dir.join("worlds/w.toml"), &no_kind_world);
    let loaded = load_any(dir.join("worlds/w.toml")).expect("a world");
    assert!(matches!(loaded, ConfigFile::SimWorld(_)));
    // A world outside worlds/ and without `kind` is taken for a setup and fails to parse.
    write(&dir.join("w.toml"), &no_kind_world);
    let err = load_any(dir.join("w.toml")).expect_err("not a setup");
    assert!(matches!(err, ConfigError::Parse { .. }), "{err:?}");
}
