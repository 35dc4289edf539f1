//! Scene validation, one test per rule of `SceneFile::validate` and `Scene::from_json`: each
//! asserts the exact `SceneError` variant and that its message names the offending field path
//! and value; plus the positive cases (normalized normals, defaults, `to_file` round trip).

use serde_json::{Value, json};
use sg_mechanics::scene::{
    DEFAULT_CHARACTERISTIC_LENGTH, DEFAULT_FORCE_MAGNITUDE, GoalFile, MAX_CONTACTS,
};
use sg_mechanics::{Scene, SceneError, SceneFile};

/// The cube of paper Fig. 1 as JSON: two table contacts, two palm contacts, no goal.
fn base() -> Value {
    json!({
        "name": "cube_palm",
        "env_contacts": [
            {"p": [0.02175, 0.0], "n": [0.0, 1.0], "mu": 0.25},
            {"p": [-0.02175, 0.0], "n": [0.0, 1.0], "mu": 0.25}
        ],
        "hand_contacts": [
            {"p": [0.02175, 0.0], "n": [0.0, -1.0], "mu": 1.2},
            {"p": [-0.02175, 0.0], "n": [0.0, -1.0], "mu": 1.2}
        ],
        "hand_pose": {"p": [0.0, 0.0435], "theta": 0.0},
        "force_magnitude": 15.0,
        "characteristic_length": 0.15
    })
}

/// The base scene with a one-row goal (slide the object right) and a goal mode.
fn base_with_goal() -> Value {
    let mut v = base();
    v["goal"] = json!({"G": [[1, 0, 0, 0, 0, 0]], "b": [0.1]});
    v["goal_mode"] = json!("rrff");
    v
}

/// The base scene as a `SceneFile`, for values JSON cannot write (NaN, ±inf).
fn base_file() -> SceneFile {
    serde_json::from_value(base_with_goal()).expect("the base scene matches the schema")
}

fn parse(v: &Value) -> Result<Scene, SceneError> {
    Scene::from_json(&v.to_string())
}

fn parse_err(v: &Value) -> SceneError {
    match parse(v) {
        Ok(scene) => panic!("expected an error, got {scene:?}"),
        Err(err) => err,
    }
}

fn validate_err(file: &SceneFile) -> SceneError {
    match file.validate() {
        Ok(scene) => panic!("expected an error, got {scene:?}"),
        Err(err) => err,
    }
}

/// Asserts `err` is `Parse` at `path` (`.`: the top level, no path) with a message containing
/// every piece of `needles`, and that the Display text gives the position, then the path.
fn assert_parse(err: &SceneError, expected_path: &str, needles: &[&str]) {
    let SceneError::Parse {
        path,
        line,
        column,
        message,
    } = err
    else {
        panic!("expected SceneError::Parse, got {err:?}");
    };
    let expected = (expected_path != ".").then_some(expected_path);
    assert_eq!(path.as_deref(), expected, "path of {err:?}");
    for needle in needles {
        assert!(message.contains(needle), "{message:?} lacks {needle:?}");
    }
    assert!(
        !message.contains(" at line "),
        "{message:?} repeats the position"
    );
    let text = err.to_string();
    let position = format!("line {line}, column {column}: ");
    let prefix = match expected {
        Some(p) => format!("{position}{p}: "),
        None => position,
    };
    assert!(
        text.starts_with(&prefix),
        "display {text:?} does not start with {prefix:?}"
    );
}

fn assert_display_has(err: &SceneError, needles: &[&str]) {
    let text = err.to_string();
    for needle in needles {
        assert!(text.contains(needle), "{text:?} lacks {needle:?}");
    }
}

/// Asserts `err` is `NonFinite` for `expected_field` with a value that is NaN (`None`) or the
/// given infinity, and that the message names both.
fn assert_non_finite(err: &SceneError, expected_field: &str, expected: Option<f64>) {
    let SceneError::NonFinite { field, value } = err else {
        panic!("expected SceneError::NonFinite, got {err:?}");
    };
    assert_eq!(field, expected_field);
    match expected {
        None => assert!(value.is_nan(), "value {value} is not NaN"),
        Some(inf) => assert_eq!(*value, inf),
    }
    let shown = match expected {
        None => "NaN".to_owned(),
        Some(inf) => inf.to_string(),
    };
    assert_eq!(
        err.to_string(),
        format!("{expected_field}: {shown} is not a finite number")
    );
}

// ---------------------------------------------------------------- parse-level rules

#[test]
fn unknown_top_level_field_is_a_parse_error_naming_it() {
    let mut v = base();
    v["extra"] = json!(1);
    let err = parse_err(&v);
    assert_parse(&err, "extra", &["unknown field `extra`"]);
}

#[test]
fn unknown_contact_field_is_a_parse_error_naming_the_contact_and_field() {
    let mut v = base();
    v["env_contacts"][0]["q"] = json!(1.0);
    let err = parse_err(&v);
    assert_parse(&err, "env_contacts[0].q", &["unknown field `q`"]);
    assert_display_has(&err, &["env_contacts[0]", "`q`"]);
}

#[test]
fn unknown_fields_in_pose_and_goal_are_parse_errors() {
    let mut v = base();
    v["hand_pose"]["x"] = json!(0.0);
    assert_parse(&parse_err(&v), "hand_pose.x", &["unknown field `x`"]);

    let mut v = base_with_goal();
    v["goal"]["c"] = json!([0.0]);
    assert_parse(&parse_err(&v), "goal.c", &["unknown field `c`"]);
}

#[test]
fn missing_required_top_level_field_is_a_parse_error_naming_it() {
    for field in ["name", "env_contacts", "hand_contacts", "hand_pose"] {
        let mut v = base();
        v.as_object_mut()
            .expect("the base scene is an object")
            .remove(field);
        let err = parse_err(&v);
        assert_parse(&err, ".", &[&format!("missing field `{field}`")]);
    }
}

#[test]
fn missing_contact_field_is_a_parse_error_naming_the_contact() {
    let mut v = base();
    v["hand_contacts"][1]
        .as_object_mut()
        .expect("a contact is an object")
        .remove("mu");
    let err = parse_err(&v);
    assert_parse(&err, "hand_contacts[1]", &["missing field `mu`"]);
}

#[test]
fn missing_goal_b_is_a_parse_error() {
    let mut v = base_with_goal();
    v["goal"]
        .as_object_mut()
        .expect("the goal is an object")
        .remove("b");
    assert_parse(&parse_err(&v), "goal", &["missing field `b`"]);
}

#[test]
fn wrong_type_and_wrong_array_length_are_parse_errors() {
    let mut v = base();
    v["hand_contacts"][1]["mu"] = json!("high");
    assert_parse(
        &parse_err(&v),
        "hand_contacts[1].mu",
        &["invalid type", "\"high\""],
    );

    let mut v = base();
    v["hand_pose"]["p"] = json!([0.0]);
    assert_parse(&parse_err(&v), "hand_pose.p", &["invalid length 1"]);

    let mut v = base();
    v["hand_pose"]["p"] = json!([0.0, 1.0, 2.0]);
    // serde_json reports a 3-entry array for a [f64; 2] as "trailing characters".
    assert!(matches!(
        parse_err(&v),
        SceneError::Parse { ref path, .. } if path.as_deref() == Some("hand_pose.p")
    ));
}

#[test]
fn malformed_json_is_a_parse_error() {
    for text in ["", "{", "[]", "{\"name\": }", "null"] {
        match Scene::from_json(text) {
            Err(SceneError::Parse { message, .. }) => {
                assert!(!message.is_empty(), "empty message for {text:?}");
            }
            other => panic!("{text:?}: expected SceneError::Parse, got {other:?}"),
        }
    }
}

#[test]
fn out_of_range_json_numbers_are_parse_errors_not_infinities() {
    // serde_json refuses to round 1e999 to infinity: "number out of range".
    let text = base().to_string().replacen("\"mu\":1.2", "\"mu\":1e999", 1);
    assert!(text.contains("1e999"), "the replacement happened: {text}");
    let err = Scene::from_json(&text).expect_err("1e999 is rejected");
    assert_parse(&err, "hand_contacts[0].mu", &["number out of range"]);

    let text = base()
        .to_string()
        .replacen("\"theta\":0.0", "\"theta\":-1e999", 1);
    assert!(text.contains("-1e999"), "the replacement happened: {text}");
    let err = Scene::from_json(&text).expect_err("-1e999 is rejected");
    assert_parse(&err, "hand_pose.theta", &["number out of range"]);
}

#[test]
fn nan_literal_in_json_is_a_parse_error() {
    let text = base()
        .to_string()
        .replacen("\"theta\":0.0", "\"theta\":NaN", 1);
    assert!(text.contains("NaN"), "the replacement happened: {text}");
    let err = Scene::from_json(&text).expect_err("NaN is not JSON");
    assert_parse(&err, "hand_pose.theta", &["expected value"]);
}

// ---------------------------------------------------------------- non-finite numbers

#[test]
fn non_finite_contact_point_is_rejected() {
    let mut file = base_file();
    file.env_contacts[1].p[0] = f64::NAN;
    assert_non_finite(&validate_err(&file), "env_contacts[1].p[0]", None);

    let mut file = base_file();
    file.hand_contacts[0].p[1] = f64::INFINITY;
    assert_non_finite(
        &validate_err(&file),
        "hand_contacts[0].p[1]",
        Some(f64::INFINITY),
    );
}

#[test]
fn non_finite_contact_normal_is_rejected() {
    let mut file = base_file();
    file.hand_contacts[1].n[0] = f64::NEG_INFINITY;
    assert_non_finite(
        &validate_err(&file),
        "hand_contacts[1].n[0]",
        Some(f64::NEG_INFINITY),
    );
}

#[test]
fn non_finite_friction_is_rejected() {
    let mut file = base_file();
    file.env_contacts[0].mu = f64::NAN;
    assert_non_finite(&validate_err(&file), "env_contacts[0].mu", None);

    // +inf is not "negative", but is still not finite.
    let mut file = base_file();
    file.hand_contacts[1].mu = f64::INFINITY;
    assert_non_finite(
        &validate_err(&file),
        "hand_contacts[1].mu",
        Some(f64::INFINITY),
    );
}

#[test]
fn non_finite_hand_pose_is_rejected() {
    let mut file = base_file();
    file.hand_pose.theta = f64::NAN;
    assert_non_finite(&validate_err(&file), "hand_pose.theta", None);

    let mut file = base_file();
    file.hand_pose.p[1] = f64::INFINITY;
    assert_non_finite(&validate_err(&file), "hand_pose.p[1]", Some(f64::INFINITY));
}

#[test]
fn non_finite_goal_matrix_is_rejected() {
    let mut file = base_file();
    file.goal = Some(GoalFile {
        g: vec![
            vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            vec![0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0],
        ],
        b: vec![0.1, 0.0],
    });
    assert_non_finite(&validate_err(&file), "goal.G[1][2]", None);
}

#[test]
fn non_finite_goal_rhs_is_rejected() {
    let mut file = base_file();
    file.goal = Some(GoalFile {
        g: vec![vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]],
        b: vec![f64::NEG_INFINITY],
    });
    assert_non_finite(&validate_err(&file), "goal.b[0]", Some(f64::NEG_INFINITY));
}

#[test]
fn non_finite_force_magnitude_and_length_are_rejected() {
    let mut file = base_file();
    file.force_magnitude = f64::NAN;
    assert_non_finite(&validate_err(&file), "force_magnitude", None);

    let mut file = base_file();
    file.characteristic_length = f64::INFINITY;
    assert_non_finite(
        &validate_err(&file),
        "characteristic_length",
        Some(f64::INFINITY),
    );
}

// ---------------------------------------------------------------- contacts

#[test]
fn zero_length_normal_is_rejected() {
    let mut v = base();
    v["hand_contacts"][1]["n"] = json!([0.0, 0.0]);
    let err = parse_err(&v);
    assert_eq!(
        err,
        SceneError::ZeroNormal {
            field: "hand_contacts[1].n".to_owned(),
            value: [0.0, 0.0],
        }
    );
    assert_eq!(
        err.to_string(),
        "hand_contacts[1].n: normal [0, 0] has zero length"
    );
}

#[test]
fn nearly_zero_normal_is_rejected() {
    let mut v = base();
    v["env_contacts"][0]["n"] = json!([1e-10, 0.0]);
    let err = parse_err(&v);
    assert_eq!(
        err,
        SceneError::ZeroNormal {
            field: "env_contacts[0].n".to_owned(),
            value: [1e-10, 0.0],
        }
    );
    assert_display_has(&err, &["env_contacts[0].n", "zero length"]);
}

#[test]
fn negative_friction_is_rejected() {
    let mut v = base();
    v["env_contacts"][1]["mu"] = json!(-0.1);
    let err = parse_err(&v);
    assert_eq!(
        err,
        SceneError::NegativeFriction {
            field: "env_contacts[1].mu".to_owned(),
            value: -0.1,
        }
    );
    assert_eq!(
        err.to_string(),
        "env_contacts[1].mu: friction coefficient -0.1 is negative"
    );
}

#[test]
fn zero_friction_is_accepted() {
    let mut v = base();
    v["env_contacts"][0]["mu"] = json!(0.0);
    v["env_contacts"][1]["mu"] = json!(0);
    let scene = parse(&v).expect("frictionless contacts are valid");
    assert_eq!(scene.env_contacts_in_world[0].mu, 0.0);
    assert_eq!(scene.env_contacts_in_world[1].mu, 0.0);
}

#[test]
fn empty_env_contacts_is_rejected() {
    let mut v = base();
    v["env_contacts"] = json!([]);
    let err = parse_err(&v);
    assert_eq!(
        err,
        SceneError::NoContacts {
            field: "env_contacts".to_owned()
        }
    );
    assert_eq!(
        err.to_string(),
        "env_contacts: at least one contact is needed"
    );
}

#[test]
fn empty_hand_contacts_is_rejected() {
    let mut v = base();
    v["hand_contacts"] = json!([]);
    let err = parse_err(&v);
    assert_eq!(
        err,
        SceneError::NoContacts {
            field: "hand_contacts".to_owned()
        }
    );
    assert_eq!(
        err.to_string(),
        "hand_contacts: at least one contact is needed"
    );
}

fn with_contacts(env: usize, hand: usize) -> Value {
    let mut v = base();
    let contact = |x: f64, ny: f64, mu: f64| json!({"p": [x, 0.0], "n": [0.0, ny], "mu": mu});
    v["env_contacts"] = (0..env)
        .map(|i| contact(0.01 * i as f64, 1.0, 0.25))
        .collect::<Vec<_>>()
        .into();
    v["hand_contacts"] = (0..hand)
        .map(|i| contact(0.01 * i as f64, -1.0, 1.2))
        .collect::<Vec<_>>()
        .into();
    v
}

#[test]
fn seventeen_contacts_are_rejected_sixteen_accepted() {
    assert_eq!(MAX_CONTACTS, 16);

    let scene = parse(&with_contacts(8, 8)).expect("16 contacts are within the limit");
    assert_eq!(scene.contact_count(), 16);
    let scene = parse(&with_contacts(15, 1)).expect("16 contacts are within the limit");
    assert_eq!(scene.contact_count(), 16);

    for (env, hand) in [(9, 8), (16, 1), (1, 16)] {
        let err = parse_err(&with_contacts(env, hand));
        assert_eq!(err, SceneError::TooManyContacts { count: 17, max: 16 });
        assert_display_has(&err, &["env_contacts", "hand_contacts", "17", "16"]);
    }
}

// ---------------------------------------------------------------- goal

#[test]
fn goal_row_count_must_match_b() {
    let mut v = base_with_goal();
    v["goal"]["G"] = json!([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]]);
    v["goal"]["b"] = json!([0.1]);
    let err = parse_err(&v);
    assert_eq!(err, SceneError::GoalRowCount { rows: 2, b_len: 1 });
    assert_eq!(err.to_string(), "goal: G has 2 rows but b has 1 entries");
}

#[test]
fn goal_row_must_have_six_entries() {
    let mut v = base_with_goal();
    v["goal"]["G"] = json!([[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0]]);
    v["goal"]["b"] = json!([0.1, 0.0]);
    let err = parse_err(&v);
    assert_eq!(
        err,
        SceneError::GoalRowLength {
            field: "goal.G[1]".to_owned(),
            len: 5,
        }
    );
    assert_display_has(&err, &["goal.G[1]", "6 entries", "found 5"]);

    let mut v = base_with_goal();
    v["goal"]["G"] = json!([[1, 0, 0, 0, 0, 0, 0]]);
    assert_eq!(
        parse_err(&v),
        SceneError::GoalRowLength {
            field: "goal.G[0]".to_owned(),
            len: 7,
        }
    );
}

#[test]
fn empty_goal_is_rejected() {
    let mut v = base_with_goal();
    v["goal"] = json!({"G": [], "b": []});
    let err = parse_err(&v);
    assert_eq!(err, SceneError::EmptyGoal);
    assert_eq!(err.to_string(), "goal.G: a goal needs at least one row");
}

#[test]
fn goal_mode_of_wrong_length_is_rejected() {
    for (mode, len) in [("sff", 3), ("sffff", 5), ("", 0)] {
        let mut v = base();
        v["goal_mode"] = json!(mode);
        let err = parse_err(&v);
        assert_eq!(
            err,
            SceneError::GoalModeLength {
                mode: mode.to_owned(),
                len,
                contacts: 4,
            }
        );
        assert_eq!(
            err.to_string(),
            format!("goal_mode: {mode:?} has {len} letters but the scene has 4 contacts")
        );
    }
}

#[test]
fn goal_mode_with_a_foreign_letter_is_rejected_naming_letter_and_position() {
    let mut v = base();
    v["goal_mode"] = json!("sfxf");
    let err = parse_err(&v);
    assert_eq!(
        err,
        SceneError::GoalModeLetter {
            mode: "sfxf".to_owned(),
            letter: 'x',
            index: 2,
        }
    );
    assert_eq!(
        err.to_string(),
        "goal_mode: \"sfxf\" has 'x' at position 2, expected one of s, f, r, l"
    );

    // Letters are case-sensitive, and positions count characters, not bytes.
    for (mode, letter, index) in [("Sfff", 'S', 0), ("sféf", 'é', 2), ("ffféf", 'é', 3)] {
        let mut v = base();
        v["goal_mode"] = json!(mode);
        assert_eq!(
            parse_err(&v),
            SceneError::GoalModeLetter {
                mode: mode.to_owned(),
                letter,
                index,
            },
            "{mode}"
        );
    }
}

// ---------------------------------------------------------------- force and length

#[test]
fn non_positive_force_magnitude_is_rejected() {
    for value in [0.0, -15.0] {
        let mut v = base();
        v["force_magnitude"] = json!(value);
        let err = parse_err(&v);
        assert_eq!(
            err,
            SceneError::NotPositive {
                field: "force_magnitude".to_owned(),
                value,
            }
        );
        assert_eq!(
            err.to_string(),
            format!("force_magnitude: {value} must be positive")
        );
    }
}

#[test]
fn non_positive_characteristic_length_is_rejected() {
    for value in [0.0, -0.15] {
        let mut v = base();
        v["characteristic_length"] = json!(value);
        let err = parse_err(&v);
        assert_eq!(
            err,
            SceneError::NotPositive {
                field: "characteristic_length".to_owned(),
                value,
            }
        );
        assert_eq!(
            err.to_string(),
            format!("characteristic_length: {value} must be positive")
        );
    }
}

// ---------------------------------------------------------------- valid scenes

#[test]
fn base_scene_is_valid_and_read_field_for_field() {
    let scene = parse(&base()).expect("the base scene is valid");
    assert_eq!(scene.name, "cube_palm");
    assert_eq!(scene.description, None);
    assert_eq!(scene.contact_count(), 4);
    assert_eq!(scene.env_contacts_in_world[0].point.x, 0.02175);
    assert_eq!(scene.env_contacts_in_world[1].point.x, -0.02175);
    assert_eq!(scene.env_contacts_in_world[0].mu, 0.25);
    assert_eq!(scene.hand_contacts_in_hand[1].normal.y, -1.0);
    assert_eq!(scene.hand_contacts_in_hand[1].mu, 1.2);
    assert_eq!(scene.world_from_hand.translation.y, 0.0435);
    assert_eq!(scene.world_from_hand.theta, 0.0);
    assert_eq!(scene.goal, None);
    assert_eq!(scene.goal_mode, None);
}

#[test]
fn goal_and_goal_mode_are_read() {
    let scene = parse(&base_with_goal()).expect("the scene with a goal is valid");
    let goal = scene.goal.as_ref().expect("the goal is kept");
    assert_eq!(goal.rows, vec![[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]]);
    assert_eq!(goal.b, vec![0.1]);
    let mode = scene.goal_mode.as_ref().expect("the goal mode is kept");
    assert_eq!(mode.to_string(), "rrff");
}

#[test]
fn normals_are_normalized() {
    let mut v = base();
    v["env_contacts"][0]["n"] = json!([0.0, 2.0]);
    v["hand_contacts"][1]["n"] = json!([3.0, -4.0]);
    let scene = parse(&v).expect("non-unit normals are valid");
    let n = scene.env_contacts_in_world[0].normal;
    assert_eq!([n.x, n.y], [0.0, 1.0]);
    let n = scene.hand_contacts_in_hand[1].normal;
    assert!(
        (n.x - 0.6).abs() < 1e-15 && (n.y + 0.8).abs() < 1e-15,
        "{n:?}"
    );
    for c in scene
        .env_contacts_in_world
        .iter()
        .chain(&scene.hand_contacts_in_hand)
    {
        assert!((c.normal.norm() - 1.0).abs() < 1e-15, "{c:?}");
    }
}

#[test]
fn defaults_apply_when_force_and_length_are_omitted() {
    let mut v = base();
    let obj = v.as_object_mut().expect("the base scene is an object");
    obj.remove("force_magnitude");
    obj.remove("characteristic_length");
    let scene = parse(&v).expect("force_magnitude and characteristic_length are optional");
    assert_eq!(DEFAULT_FORCE_MAGNITUDE, 15.0);
    assert_eq!(DEFAULT_CHARACTERISTIC_LENGTH, 0.15);
    assert_eq!(scene.force_magnitude, 15.0);
    assert_eq!(scene.characteristic_length, 0.15);

    let mut v = base();
    v["force_magnitude"] = json!(7.5);
    v["characteristic_length"] = json!(0.05);
    let scene = parse(&v).expect("explicit values are valid");
    assert_eq!(scene.force_magnitude, 7.5);
    assert_eq!(scene.characteristic_length, 0.05);
}

#[test]
fn to_file_round_trips() {
    let mut v = base_with_goal();
    v["description"] = json!("round trip");
    v["env_contacts"][0]["n"] = json!([0.0, 2.0]);
    v["hand_contacts"][0]["n"] = json!([0.0, -0.5]);
    v["hand_pose"] = json!({"p": [0.01, 0.05], "theta": 0.3});
    v["goal"] = json!({"G": [[1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 1, 0]], "b": [0.1, -0.2]});
    v["force_magnitude"] = json!(10.0);
    v["characteristic_length"] = json!(0.2);
    let scene = parse(&v).expect("the round-trip scene is valid");

    let file = scene.to_file();
    assert_eq!(
        file.env_contacts[0].n,
        [0.0, 1.0],
        "normals are written unit"
    );
    assert_eq!(file.goal_mode.as_deref(), Some("rrff"));
    let again = file.validate().expect("to_file gives a valid file");
    assert_eq!(again, scene);

    let text = serde_json::to_string(&file).expect("a scene file serializes");
    let reparsed = Scene::from_json(&text).expect("the serialized file parses");
    assert_eq!(reparsed, scene);

    // A scene without the optional fields round-trips too, and omits them from the JSON.
    let bare = parse(&base()).expect("the base scene is valid");
    assert_eq!(bare.to_file().validate().expect("valid"), bare);
    let text = serde_json::to_string(&bare.to_file()).expect("a scene file serializes");
    for absent in ["description", "goal", "goal_mode"] {
        assert!(!text.contains(absent), "{text} has {absent}");
    }
}

#[test]
fn to_file_round_trips_oblique_normals_to_within_rounding() {
    let mut v = base();
    v["hand_contacts"][0]["n"] = json!([1.0, -1.0]);
    v["env_contacts"][1]["n"] = json!([-1.0, 3.0]);
    let scene = parse(&v).expect("oblique normals are valid");
    let again = scene
        .to_file()
        .validate()
        .expect("to_file gives a valid file");
    let pairs = scene
        .env_contacts_in_world
        .iter()
        .chain(&scene.hand_contacts_in_hand)
        .zip(
            again
                .env_contacts_in_world
                .iter()
                .chain(&again.hand_contacts_in_hand),
        );
    for (a, b) in pairs {
        assert_eq!(a.point, b.point);
        assert_eq!(a.mu, b.mu);
        assert!((a.normal - b.normal).norm() < 1e-15, "{a:?} vs {b:?}");
    }
    assert_eq!(again.world_from_hand, scene.world_from_hand);
}

// ---------------------------------------------------------------- edge cases found in review

#[test]
fn to_file_round_trips_oblique_normals_exactly() {
    let mut v = base();
    v["hand_contacts"][0]["n"] = json!([1.0, -1.0]);
    let scene = parse(&v).expect("oblique normals are valid");
    assert_eq!(scene.to_file().validate().expect("valid"), scene);
}

#[test]
fn trailing_text_after_the_scene_is_rejected() {
    let text = format!("{} trailing", base());
    assert!(matches!(
        Scene::from_json(&text),
        Err(SceneError::Parse { .. })
    ));
}

#[test]
fn huge_normal_normalizes_to_unit_length() {
    let mut v = base();
    v["hand_contacts"][1]["n"] = json!([1e300, -1e300]);
    let scene = parse(&v).expect("a finite non-zero normal is valid");
    let n = scene.hand_contacts_in_hand[1].normal;
    assert!((n.norm() - 1.0).abs() < 1e-12, "{n:?}");
}

// ---------------------------------------------------------------- sane ranges (bad input)

#[test]
fn positions_beyond_the_workspace_bound_are_out_of_range() {
    for (list, index, value) in [("env_contacts", 0, 1e308), ("hand_contacts", 1, -10.5)] {
        let mut v = base();
        v[list][index]["p"][1] = json!(value);
        let err = parse_err(&v);
        let field = format!("{list}[{index}].p[1]");
        assert_eq!(
            err.to_string(),
            format!(
                "{field}: {} is outside ±10 m, the workspace bound",
                sg_geometry::compact(value)
            )
        );
        assert!(matches!(err, SceneError::OutOfRange { .. }), "{err:?}");
    }
    let mut v = base();
    v["hand_pose"]["p"][0] = json!(-1e308);
    assert_display_has(&parse_err(&v), &["hand_pose.p[0]: -1e308 is outside ±10 m"]);
    let mut v = base();
    v["hand_pose"]["p"] = json!([10.0, -10.0]);
    parse(&v).expect("the bound itself is accepted");
}

#[test]
fn friction_above_ten_is_out_of_range() {
    let mut v = base();
    v["hand_contacts"][0]["mu"] = json!(1e308);
    assert_eq!(
        parse_err(&v).to_string(),
        "hand_contacts[0].mu: 1e308 is above 10, the largest sane friction coefficient"
    );
    let mut v = base();
    v["hand_contacts"][0]["mu"] = json!(10.0);
    parse(&v).expect("10 itself is accepted");
}

#[test]
fn the_characteristic_length_is_held_to_the_sane_range() {
    for length in [5e-324, 9e-4, 10.5, 1e308] {
        let mut v = base();
        v["characteristic_length"] = json!(length);
        let err = parse_err(&v);
        let shown = err.to_string();
        assert!(
            shown.starts_with(&format!(
                "characteristic_length: {} is outside 0.001 to 10 m, the sane range of the \
                 characteristic length",
                sg_geometry::compact(length)
            )),
            "{shown}"
        );
    }
    for length in [1e-3, 10.0] {
        let mut v = base();
        v["characteristic_length"] = json!(length);
        parse(&v).expect("the range is closed");
    }
}

#[test]
fn a_huge_force_magnitude_is_out_of_range() {
    let mut v = base();
    v["force_magnitude"] = json!(1e308);
    assert_eq!(
        parse_err(&v).to_string(),
        "force_magnitude: 1e308 is above 10000, the largest sane force magnitude (N)"
    );
}

#[test]
fn a_goal_no_motion_in_the_velocity_box_can_meet_is_refused() {
    // The case: b = 1e308 used to plan "ok" with a null command.
    let mut v = base_with_goal();
    v["goal"]["b"] = json!([1e308]);
    let err = parse_err(&v);
    assert_eq!(
        err.to_string(),
        "goal.b[0]: 1e308 asks for more than any motion the planner considers can give: with \
         |V| ≤ 1000 (scaled m/s, the V-feasibility box) row 0 of G reaches |b| ≤ 1000"
    );
    // An angular row reaches 1000 / L (L = 0.15 m).
    let mut v = base_with_goal();
    v["goal"] = json!({"G": [[0, 0, 1, 0, 0, 0]], "b": [6000.0]});
    parse(&v).expect("6000 rad/s·L is inside the box for L = 0.15");
    v["goal"]["b"] = json!([7000.0]);
    assert_display_has(&parse_err(&v), &["goal.b[0]: 7000 asks", "|b| ≤ 6666.66"]);
    // A zero row can only ask for zero.
    let mut v = base_with_goal();
    v["goal"] = json!({"G": [[0, 0, 0, 0, 0, 0]], "b": [0.1]});
    assert_display_has(&parse_err(&v), &["goal.b[0]: 0.1 asks", "|b| ≤ 0"]);
}

#[test]
fn huge_goal_coefficients_are_out_of_range() {
    let mut v = base_with_goal();
    v["goal"] = json!({"G": [[1e300, 0, 0, 0, 0, 0]], "b": [1e300]});
    assert_display_has(
        &parse_err(&v),
        &["goal.G[0][0]: 1e300 is outside ±1000000, the largest goal coefficient"],
    );
}

#[test]
fn echoed_numbers_are_compact() {
    let mut v = base();
    v["env_contacts"][1]["mu"] = json!(-1e308);
    assert_eq!(
        parse_err(&v).to_string(),
        "env_contacts[1].mu: friction coefficient -1e308 is negative"
    );
    let mut v = base();
    v["env_contacts"][0]["n"] = json!([1e-300, 5e-324]);
    assert_eq!(
        parse_err(&v).to_string(),
        "env_contacts[0].n: normal [1e-300, 5e-324] has zero length"
    );
    let mut v = base();
    v["force_magnitude"] = json!(-1e308);
    assert_eq!(
        parse_err(&v).to_string(),
        "force_magnitude: -1e308 must be positive"
    );
}

#[test]
fn syntax_errors_give_line_and_column_and_no_unknown_path() {
    // A key that is not a string: the parser cannot name a path, the position says where.
    let text = "{\n  \"name\": \"x\",\n  5: 1\n}";
    let err = Scene::from_json(text).expect_err("not JSON");
    assert_eq!(
        err,
        SceneError::Parse {
            path: None,
            line: 3,
            column: 3,
            message: "key must be a string".to_owned(),
        }
    );
    assert_eq!(err.to_string(), "line 3, column 3: key must be a string");
    assert!(!err.to_string().contains('?'), "{err}");
    // A type error inside a contact: path and position.
    let mut v = base();
    v["env_contacts"][1]["mu"] = json!("slippery");
    let text = serde_json::to_string_pretty(&v).expect("JSON");
    let err = Scene::from_json(&text).expect_err("a string for mu");
    let SceneError::Parse { path, line, .. } = &err else {
        panic!("{err:?}");
    };
    assert_eq!(path.as_deref(), Some("env_contacts[1].mu"));
    let expected_line = text
        .lines()
        .position(|l| l.contains("slippery"))
        .expect("the line")
        + 1;
    assert_eq!(*line, expected_line, "{err}");
}
