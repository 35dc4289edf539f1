//! Every config error names the file it is about, validation errors included, and echoes
//! numbers compactly: the messages of a world, of a setup, and of the world a setup refers to,
//! and a sweep that writes every number of every shipped file as a hostile value.

mod common;

use std::path::{Path, PathBuf};

use common::{SETUP_TOML, WORLD_TOML, edit, scratch_dir};
use sg_config::{ConfigError, RobotSetup, SimWorld, detect_kind, load_robot_setup, load_sim_world};

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().expect("a parent")).expect("mkdir");
    std::fs::write(path, text).expect("write a fixture file");
}

/// A world whose third vertex makes the polygon turn clockwise.
fn non_convex_world() -> String {
    edit(
        WORLD_TOML,
        "[[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]]",
        "[[-0.05, -0.05], [0.05, -0.05], [0.0, 0.0], [0.05, 0.05], [-0.05, 0.05]]",
    )
}

/// `SETUP_TOML` as a simulator setup whose task and world are `task_file`, `world_file`.
fn sim_setup(task_file: &str, world_file: &str) -> String {
    let (without_real_robot, _) = SETUP_TOML
        .split_once(common::REAL_ROBOT_SECTIONS)
        .expect("the fixture has the real-robot sections");
    edit(
        &edit(
            without_real_robot,
            "task_file = \"scenes/finger_block_sff.json\"",
            &format!("task_file = {task_file:?}"),
        ),
        "driver = \"ur5e\"",
        &format!("driver = \"sim\"\nworld_file = {world_file:?}"),
    )
}

#[test]
fn a_world_error_names_the_world_file() {
    let dir = scratch_dir("world_error_names_the_file");
    let path = dir.join("worlds/cube-palm.toml");
    write(&path, &non_convex_world());
    let err = load_sim_world(&path).expect_err("not convex");
    assert_eq!(
        err.to_string(),
        format!(
            "{}: invalid `object.vertices_m[2]` = [0, 0]: polygon is not convex: it turns \
             clockwise at this vertex",
            path.display()
        )
    );
    assert_eq!(err.path(), Some(path.as_path()));
    assert_eq!(err.field(), Some("object.vertices_m[2]"));
    // Text from memory is labelled as such, a struct validated in memory has no file.
    let err = SimWorld::from_toml_str(&non_convex_world()).expect_err("not convex");
    assert!(
        err.to_string()
            .starts_with("<string>: invalid `object.vertices_m[2]`"),
        "{err}"
    );
    let mut w = common::world();
    w.friction.mu_object_hand = -1.0;
    let err = w.validate().expect_err("negative");
    assert_eq!(err.path(), None);
    assert!(
        err.to_string()
            .starts_with("invalid `friction.mu_object_hand`"),
        "{err}"
    );
}

#[test]
fn a_setup_error_names_the_setup_file() {
    let dir = scratch_dir("setup_error_names_the_file");
    let path = dir.join("s.toml");
    write(
        &path,
        &edit(
            SETUP_TOML,
            "stiffness_n_per_m = 100.0",
            "stiffness_n_per_m = -1e308",
        ),
    );
    let err = load_robot_setup(&path).expect_err("negative stiffness");
    assert_eq!(
        err.to_string(),
        format!(
            "{}: invalid `executor.force.translation.stiffness_n_per_m` = -1e308: must not be \
             negative",
            path.display()
        )
    );
    let err = RobotSetup::from_toml_str(&edit(SETUP_TOML, "[0.5, 0.0, 0.02]", "[0.5, 0.0, nan]"))
        .expect_err("not finite");
    assert_eq!(
        err.to_string(),
        "<string>: invalid `task_plane.origin_in_base_m[2]` = NaN: must be a finite number"
    );
}

#[test]
fn a_missing_world_names_the_setup_and_the_field() {
    let dir = scratch_dir("missing_world_names_the_setup");
    write(&dir.join("tasks/t.toml"), "");
    let path = dir.join("s.toml");
    write(&path, &sim_setup("tasks/t.toml", "worlds/nope.toml"));
    let err = load_robot_setup(&path).expect_err("no world");
    let shown = err.to_string();
    assert!(
        shown.starts_with(&format!(
            "{}: invalid `process.world_file` = ",
            path.display()
        )),
        "{shown}"
    );
    assert!(shown.contains("worlds/nope.toml"), "{shown}");
    assert!(shown.contains("file does not exist"), "{shown}");
}

#[test]
fn a_broken_world_of_a_setup_names_the_world_file() {
    let dir = scratch_dir("broken_world_of_a_setup");
    write(&dir.join("tasks/t.toml"), "");
    let world = dir.join("worlds/w.toml");
    write(&world, &non_convex_world());
    let setup = dir.join("s.toml");
    write(&setup, &sim_setup("tasks/t.toml", "worlds/w.toml"));
    let loaded = load_robot_setup(&setup).expect("the setup itself is fine");
    let err = loaded.load_world().expect_err("the world is not convex");
    assert_eq!(err.path(), Some(world.as_path()));
    assert!(
        err.to_string().starts_with(&format!(
            "{}: invalid `object.vertices_m[2]`",
            world.display()
        )),
        "{err}"
    );
}

#[test]
fn an_unknown_kind_names_the_file() {
    let path = Path::new("config/odd.toml");
    let err = detect_kind(path, "kind = \"scene\"").expect_err("unknown kind");
    assert_eq!(
        err.to_string(),
        "config/odd.toml: invalid `kind` = \"scene\": must be \"robot_setup\" or \"sim_world\""
    );
}

/// Every number (float or integer) in `value`, as a path of keys and indices.
fn number_paths(value: &toml::Value, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    match value {
        toml::Value::Float(_) | toml::Value::Integer(_) => out.push(path.clone()),
        toml::Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                path.push(i.to_string());
                number_paths(item, path, out);
                path.pop();
            }
        }
        toml::Value::Table(table) => {
            for (key, item) in table {
                path.push(key.clone());
                number_paths(item, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

/// `value` with the number at `path` replaced by `x`.
fn with_number(value: &toml::Value, path: &[String], x: f64) -> toml::Value {
    let mut copy = value.clone();
    let mut at = &mut copy;
    for key in path {
        at = match at {
            toml::Value::Array(items) => &mut items[key.parse::<usize>().expect("an index")],
            toml::Value::Table(table) => table.get_mut(key).expect("a key"),
            _ => unreachable!("paths lead through arrays and tables"),
        };
    }
    *at = toml::Value::Float(x);
    copy
}

fn shipped(dir: &str) -> Vec<PathBuf> {
    let root = sg_test_kit::config_path(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&root)
        .expect("config dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml") && !p.ends_with("iceoryx2.toml"))
        .collect();
    files.sort();
    files
}

/// Asserts that `err` names one of `files` first and echoes no number as a long run of digits.
#[track_caller]
fn assert_names_file(err: &ConfigError, files: &[&Path], what: &str) {
    let shown = err.to_string();
    assert!(
        files
            .iter()
            .any(|f| shown.starts_with(&format!("{}:", f.display()))),
        "{what}: the message does not start with one of {files:?}: {shown}"
    );
    let longest_digits = shown
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(
        longest_digits < 20,
        "{what}: a number is echoed in full: {shown}"
    );
}

const HOSTILE: [f64; 5] = [1e308, -1e308, 5e-324, f64::NAN, -1.0];

#[test]
fn hostile_numbers_in_every_shipped_file_give_errors_that_name_the_file() {
    let dir = scratch_dir("hostile_numbers");
    let config = sg_test_kit::config_dir();
    // The setups refer to tasks/ and worlds/ next to them.
    for sub in ["tasks", "worlds"] {
        for file in shipped(sub) {
            let text = std::fs::read_to_string(&file).expect("read");
            write(
                &dir.join(sub).join(file.file_name().expect("a name")),
                &text,
            );
        }
    }
    let mut errors = 0;
    for (sub, files) in [("worlds", shipped("worlds")), ("", shipped(""))] {
        for file in files {
            let text = std::fs::read_to_string(&file).expect("read");
            let value: toml::Value = toml::from_str(&text).expect("shipped TOML");
            let mut paths = Vec::new();
            number_paths(&value, &mut Vec::new(), &mut paths);
            assert!(!paths.is_empty(), "{}", file.display());
            let name = file
                .strip_prefix(&config)
                .expect("under config/")
                .to_owned();
            let target = dir.join(sub).join(format!(
                "mutated-{}",
                name.file_name().and_then(|n| n.to_str()).expect("utf-8")
            ));
            for path in &paths {
                for x in HOSTILE {
                    let what = format!("{} {} = {x:e}", name.display(), path.join("."));
                    let mutated = toml::to_string(&with_number(&value, path, x)).expect("TOML");
                    write(&target, &mutated);
                    let result = if sub == "worlds" {
                        load_sim_world(&target).map(|_| ())
                    } else {
                        load_robot_setup(&target).and_then(|s| s.load_world().map(|_| ()))
                    };
                    if let Err(err) = result {
                        errors += 1;
                        // A servo rate that no longer fits the (unmutated) world's time step
                        // is reported on the world's `time_step_s`, naming the world file.
                        let world = err.path().filter(|p| p.starts_with(dir.join("worlds")));
                        let mut files = vec![target.as_path()];
                        files.extend(world);
                        assert_names_file(&err, &files, &what);
                    }
                }
            }
        }
    }
    assert!(errors > 100, "only {errors} mutations were refused");
}
