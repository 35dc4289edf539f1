//! The sane physical ranges of a world (`sg_geometry::bounds`): an environment present,
//! positions within the 10 m workspace bound, hand sizes within 1 m, friction within 0 to 10,
//! mass within 1000 kg, gravity within 100 m/s². Each error names its field and echoes the
//! value compactly; the bounds themselves are accepted.

mod common;

use common::{WORLD_TOML, assert_invalid, edit, world};
use sg_config::{ConfigError, SimWorld};

/// The error of `text` as a world, asserting it is `Invalid` for `field`; returns its message.
#[track_caller]
fn rejected(text: &str, field: &str) -> String {
    let result = SimWorld::from_toml_str(text);
    let shown = match &result {
        Err(e) => e.to_string(),
        Ok(_) => panic!("{field}: accepted"),
    };
    assert_invalid(result, field);
    shown
}

#[test]
fn a_world_file_without_an_environment_is_refused() {
    let text = edit(
        WORLD_TOML,
        "[[environment]]\nstart_in_world_m = [-0.5, 0.0]\nend_in_world_m = [0.5, 0.0]\n",
        "",
    );
    let shown = rejected(&text, "environment");
    assert!(
        shown.starts_with("<string>: invalid `environment` = []"),
        "{shown}"
    );
    assert!(
        shown.contains("at least one [[environment]] segment"),
        "{shown}"
    );
    // A world built in code may leave it out (the simulator's free-fall test does), but not
    // as a shared-grasp world.
    let mut free = world();
    free.environment.clear();
    assert!(free.validate().is_ok());
    assert_invalid(free.validate_shared_grasp(), "environment");
}

#[test]
fn an_object_far_outside_the_workspace_is_refused() {
    let text = edit(
        WORLD_TOML,
        "x_m = 0.0, y_m = 0.05",
        "x_m = 0.0, y_m = 1e308",
    );
    let shown = rejected(&text, "object.initial_world_from_object.y_m");
    assert_eq!(
        shown,
        "<string>: invalid `object.initial_world_from_object.y_m` = 1e308: must lie within ±10 \
         (m, the workspace bound)"
    );
    let text = edit(WORLD_TOML, "x_m = 0.0, y_m = 0.1", "x_m = -10.5, y_m = 0.1");
    rejected(&text, "hand.initial_world_from_hand.x_m");
    let text = edit(
        WORLD_TOML,
        "[0.05, -0.05], [0.05, 0.05]",
        "[11.0, -0.05], [0.05, 0.05]",
    );
    rejected(&text, "object.vertices_m[1][0]");
    let text = edit(
        WORLD_TOML,
        "end_in_world_m = [0.5, 0.0]",
        "end_in_world_m = [1e308, 0.0]",
    );
    let shown = rejected(&text, "environment[0].end_in_world_m[0]");
    assert!(shown.contains("= 1e308:"), "{shown}");
}

#[test]
fn positions_on_the_workspace_bound_are_accepted() {
    let mut w = world();
    w.environment[0].start_in_world_m = [-10.0, 0.0];
    w.environment[0].end_in_world_m = [10.0, 0.0];
    w.hand.initial_world_from_hand.y_m = 10.0;
    assert!(w.validate_shared_grasp().is_ok());
}

#[test]
fn a_finger_or_palm_bigger_than_a_metre_is_refused() {
    let text = edit(
        WORLD_TOML,
        "type = \"point_finger\"",
        "type = \"point_finger\"\nradius_m = 9.2e18",
    );
    let shown = rejected(&text, "hand.shape.radius_m");
    assert_eq!(
        shown,
        "<string>: invalid `hand.shape.radius_m` = 9.2e18: must not exceed the largest sane \
         hand size (1)"
    );
    let palm = edit(
        WORLD_TOML,
        "type = \"point_finger\"",
        "type = \"palm\"\nstart_in_hand_m = [1.5, 0.0]\nend_in_hand_m = [-1.5, 0.0]",
    );
    let shown = rejected(&palm, "hand.shape.end_in_hand_m");
    assert!(shown.contains("the palm is 3 m long"), "{shown}");
    let mut w = world();
    w.hand.shape = sg_config::HandShape::PointFinger { radius_m: 1.0 };
    assert!(w.validate().is_ok(), "1 m is the bound itself");
}

#[test]
fn friction_beyond_ten_is_refused_for_every_coefficient() {
    let text = edit(WORLD_TOML, "mu_object_hand = 1.0", "mu_object_hand = 10.5");
    let shown = rejected(&text, "friction.mu_object_hand");
    assert!(
        shown.contains("= 10.5: must not exceed the largest sane friction"),
        "{shown}"
    );
    let text = edit(
        WORLD_TOML,
        "mu_object_environment = 0.8",
        "mu_object_environment = 1e308",
    );
    rejected(&text, "friction.mu_object_environment");
    let text = edit(
        WORLD_TOML,
        "end_in_world_m = [0.5, 0.0]",
        "end_in_world_m = [0.5, 0.0]\nmu = 11.0",
    );
    rejected(&text, "environment[0].mu");
    let mut w = world();
    w.friction.mu_object_hand = 10.0;
    assert!(w.validate().is_ok(), "10 is the bound itself");
}

#[test]
fn mass_and_gravity_have_upper_bounds() {
    let text = edit(WORLD_TOML, "[object]", "[object]\nmass_kg = 1000.5");
    let shown = rejected(&text, "object.mass_kg");
    assert!(shown.contains("largest sane mass (1000)"), "{shown}");
    let text = edit(WORLD_TOML, "[object]", "gravity_m_per_s2 = 1e3\n\n[object]");
    rejected(&text, "gravity_m_per_s2");
    let text = edit(WORLD_TOML, "[object]", "gravity_m_per_s2 = nan\n\n[object]");
    let shown = rejected(&text, "gravity_m_per_s2");
    assert!(shown.contains("= NaN: must be a finite number"), "{shown}");
    let mut w = world();
    w.object.mass_kg = Some(1000.0);
    w.gravity_m_per_s2 = 100.0;
    assert!(w.validate().is_ok());
}

#[test]
fn degenerate_values_are_echoed_compactly() {
    // A palm 5e-324 m long: both numbers in the message are short.
    let palm = edit(
        WORLD_TOML,
        "type = \"point_finger\"",
        "type = \"palm\"\nstart_in_hand_m = [0.0, 0.0]\nend_in_hand_m = [5e-324, 0.0]",
    );
    let shown = rejected(&palm, "hand.shape.end_in_hand_m");
    assert!(shown.contains("= [5e-324, 0]"), "{shown}");
    assert!(shown.contains("length 5e-324 m"), "{shown}");
    assert!(shown.len() < 200, "{shown}");
    let err = SimWorld::from_toml_str(&edit(
        WORLD_TOML,
        "mu_object_hand = 1.0",
        "mu_object_hand = -1e308",
    ))
    .expect_err("negative");
    assert!(matches!(err, ConfigError::Invalid { .. }));
    assert!(
        err.to_string().contains("= -1e308: must not be negative"),
        "{err}"
    );
}
