//! The shipped scene files under `config/scenes/`: every one parses and validates, the expected
//! files are all there, and each goal mode is one of the scene's enumerated shared-grasp modes.

use std::path::{Path, PathBuf};

use sg_mechanics::{Scene, Tolerances, shared_grasp_modes};

/// Files the paper's examples and the docs rely on.
const EXPECTED: [&str; 10] = [
    "cube_palm.json",
    "cube_palm_p1_pivot_e2.json",
    "cube_palm_p2_pivot_e1.json",
    "cube_palm_p3_pivot_slide_e2.json",
    "cube_palm_p4_slide_right.json",
    "cube_palm_p5_slide_left.json",
    "cube_palm_p6_pivot_slide_e1.json",
    "finger_block_sff.json",
    "finger_block_llf.json",
    "fig9_step_crawling.json",
];

fn scenes_dir() -> PathBuf {
    sg_test_kit::config_path("scenes")
}

/// Every `*.json` file under `dir`, recursively, sorted.
fn json_files(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut pending = vec![dir.to_owned()];
    while let Some(dir) = pending.pop() {
        let entries = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
        for entry in entries {
            let path = entry.expect("a directory entry is readable").path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|ext| ext == "json") {
                found.push(path);
            }
        }
    }
    found.sort();
    found
}

/// Every shipped scene with its path, parsed and validated.
fn load_all() -> Vec<(PathBuf, Scene)> {
    json_files(&scenes_dir())
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
            let scene = Scene::from_json(&text)
                .unwrap_or_else(|e| panic!("{} is not a valid scene: {e}", path.display()));
            (path, scene)
        })
        .collect()
}

#[test]
fn every_scene_file_validates() {
    let scenes = load_all();
    assert!(
        scenes.len() >= EXPECTED.len(),
        "{} scene files, expected at least {}",
        scenes.len(),
        EXPECTED.len()
    );
    for (path, scene) in &scenes {
        assert!(scene.contact_count() >= 2, "{}", path.display());
        // The file name is the scene's identifier.
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .expect("scene file names are UTF-8");
        assert_eq!(scene.name, stem, "{}: name field", path.display());
    }
}

#[test]
fn expected_scene_files_are_present() {
    let dir = scenes_dir();
    let names: Vec<String> = json_files(&dir)
        .iter()
        .map(|p| {
            p.strip_prefix(&dir)
                .expect("found under the scenes directory")
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    for expected in EXPECTED {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} is missing from {}: {names:?}",
            dir.display()
        );
    }
}

#[test]
fn goal_modes_are_enumerated_modes() {
    let tolerances = Tolerances::default();
    let mut with_goal_mode = 0;
    for (path, scene) in load_all() {
        let Some(goal_mode) = &scene.goal_mode else {
            continue;
        };
        with_goal_mode += 1;
        let modes = shared_grasp_modes(&scene, &tolerances);
        assert!(
            modes.contains(goal_mode),
            "{}: goal mode {goal_mode} is not among the {} enumerated modes",
            path.display(),
            modes.len()
        );
        assert!(
            modes.iter().any(|m| m.to_string() == goal_mode.to_string()),
            "{}: goal mode {goal_mode} by letters",
            path.display()
        );
    }
    // All shipped scenes but the bare cube_palm.json name a goal mode.
    assert!(
        with_goal_mode >= 9,
        "{with_goal_mode} scenes with a goal mode"
    );
}

#[test]
fn goal_modes_of_the_paper_examples() {
    let expected = [
        ("cube_palm_p1_pivot_e2", "sfff"),
        ("cube_palm_p2_pivot_e1", "fsff"),
        ("cube_palm_p3_pivot_slide_e2", "slff"),
        ("cube_palm_p4_slide_right", "rrff"),
        ("cube_palm_p5_slide_left", "llff"),
        ("cube_palm_p6_pivot_slide_e1", "rsff"),
        ("finger_block_sff", "sff"),
        ("finger_block_llf", "llf"),
        ("fig9_step_crawling", "llf"),
    ];
    let scenes = load_all();
    for (name, mode) in expected {
        let (_, scene) = scenes
            .iter()
            .find(|(_, s)| s.name == name)
            .unwrap_or_else(|| panic!("scene {name} is shipped"));
        assert_eq!(
            scene.goal_mode.as_ref().map(ToString::to_string).as_deref(),
            Some(mode),
            "{name}"
        );
        assert!(scene.goal.is_some(), "{name} has a goal for its goal mode");
    }
}
