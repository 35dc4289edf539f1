//! Every `*.toml` under the workspace's `config/` (but the task files of `config/tasks/`, which
//! sg-task checks) parses and validates as the kind the crate's rule gives it (the `kind`
//! field, else `worlds/` = world, else setup), and every simulator setup's world loads with a
//! time step equal to its servo period.

use std::path::{Path, PathBuf};

use sg_config::{ConfigFile, Driver, HandShape, load_any, load_robot_setup};
use sg_test_kit::config_dir;

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).expect("read a config directory");
    for entry in entries {
        let path = entry.expect("read a directory entry").path();
        if path.is_dir() {
            toml_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "toml") {
            out.push(path);
        }
    }
}

#[test]
fn every_toml_file_under_config_parses_and_validates() {
    let mut files = Vec::new();
    toml_files(&config_dir(), &mut files);
    files.sort();
    let mut checked = Vec::new();
    for path in &files {
        // iceoryx2 owns this file name (it auto-loads it); it is not an sg-config file.
        if path.file_name().is_some_and(|n| n == "iceoryx2.toml") {
            continue;
        }
        // Task files are sg-task's (common/task/tests/shipped_files.rs loads every one).
        if path.parent().is_some_and(|d| d.ends_with("tasks")) {
            continue;
        }
        match load_any(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())) {
            ConfigFile::RobotSetup(setup) => {
                let world = setup
                    .load_world()
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                assert_eq!(world.is_some(), setup.process.driver == Driver::Sim);
            }
            ConfigFile::SimWorld(_) => {}
        }
        let name = path
            .strip_prefix(config_dir())
            .expect("under config/")
            .to_string_lossy()
            .replace('\\', "/");
        checked.push(name);
    }
    for expected in [
        "sim-finger-block.toml",
        "sim-cube-flip.toml",
        "worlds/finger-block.toml",
        "worlds/cube-palm.toml",
    ] {
        assert!(
            checked.iter().any(|c| c == expected),
            "{expected} not found in {checked:?}"
        );
    }
}

#[test]
fn finger_block_setup_matches_the_paper_fig7_block() {
    let setup = load_robot_setup(sg_test_kit::fig7_setup_path()).expect("loads");
    assert!(
        setup
            .process
            .task_file
            .ends_with("tasks/finger-block-pivot.toml")
    );
    let world = setup
        .load_world()
        .expect("world loads")
        .expect("a sim setup");
    let v = &world.object.vertices_m;
    assert_eq!(v.len(), 4);
    assert!(((v[1][0] - v[0][0]) - 0.1).abs() < 1e-12, "10 cm wide");
    assert!(((v[2][1] - v[1][1]) - 0.1).abs() < 1e-12, "10 cm tall");
    assert_eq!(world.mu_environment(0), Some(0.8));
    assert!(matches!(world.hand.shape, HandShape::PointFinger { .. }));
}

#[test]
fn cube_flip_setup_uses_a_palm_on_the_4_35_cm_cube() {
    let setup = load_robot_setup(config_dir().join("sim-cube-flip.toml")).expect("loads");
    let world = setup
        .load_world()
        .expect("world loads")
        .expect("a sim setup");
    let v = &world.object.vertices_m;
    assert!(((v[1][0] - v[0][0]) - 0.0435).abs() < 1e-12);
    assert!(matches!(world.hand.shape, HandShape::Palm { .. }));
    // Defaults fill the omitted sections.
    assert_eq!(setup.rates.status_hz, 20.0);
    assert_eq!(setup.limits.max_translation_step_m, 0.005);
    assert!((setup.max_state_age_s() - 0.006).abs() < 1e-12);
}
