//! Fixtures shared by the integration tests: the paper's scenes built in code, so the library
//! tests do not depend on the shipped config files.

#![allow(dead_code)]

use sg_mechanics::{Scene, SceneFile, scene::ContactFile, scene::PoseFile};

/// Cube side of Fig. 1 (m).
pub const CUBE: f64 = 0.0435;

/// The six unit extreme rays of the cube's all-fixed cone C_AF, scaled `(f_x, f_y, τ/L)` with
/// L = 0.15 (`ALGORITHMS.md` §4.4).
pub const CUBE_ALL_FIXED_CONE: [[f64; 3]; 6] = [
    [-0.241938, 0.967752, 0.070162],
    [0.241938, 0.967752, -0.070162],
    [0.000000, 0.989650, 0.143499],
    [-0.240171, 0.960684, -0.139299],
    [0.240171, 0.960684, 0.139299],
    [0.000000, 0.989650, -0.143499],
];

/// A contact as in a scene file.
pub fn contact(p: [f64; 2], n: [f64; 2], mu: f64) -> ContactFile {
    ContactFile { p, n, mu }
}

/// A scene from raw contact lists, hand pose and L.
pub fn scene(
    env: Vec<ContactFile>,
    hand: Vec<ContactFile>,
    hand_p: [f64; 2],
    theta: f64,
    length: f64,
) -> Scene {
    SceneFile {
        name: "fixture".into(),
        description: None,
        env_contacts: env,
        hand_contacts: hand,
        hand_pose: PoseFile { p: hand_p, theta },
        goal: None,
        goal_mode: None,
        force_magnitude: 15.0,
        characteristic_length: length,
    }
    .validate()
    .expect("fixture scenes are valid")
}

/// Fig. 1: the cube on a table held by a palm (`ALGORITHMS.md` §11.1), with characteristic
/// length `length`.
pub fn cube_palm_with_length(length: f64) -> Scene {
    let w = CUBE;
    scene(
        vec![
            contact([w / 2.0, 0.0], [0.0, 1.0], 0.25),
            contact([-w / 2.0, 0.0], [0.0, 1.0], 0.25),
        ],
        vec![
            contact([w / 2.0, 0.0], [0.0, -1.0], 1.2),
            contact([-w / 2.0, 0.0], [0.0, -1.0], 1.2),
        ],
        [0.0, w],
        0.0,
        length,
    )
}

/// Fig. 1 with L = 0.15 m.
pub fn cube_palm() -> Scene {
    cube_palm_with_length(0.15)
}

/// Fig. 7: the 10 cm block with a point finger at `x` (hand frame), table friction `mu_e`,
/// corners at `right` and `left` (world x) (`ALGORITHMS.md` §11.2–§11.3).
pub fn finger_block(mu_e: f64, x: f64, right: f64, left: f64) -> Scene {
    scene(
        vec![
            contact([right, 0.0], [0.0, 1.0], mu_e),
            contact([left, 0.0], [0.0, 1.0], mu_e),
        ],
        vec![contact([x, 0.0], [0.0, -1.0], 1.0)],
        [0.0, 0.1],
        0.0,
        0.15,
    )
}

/// Asserts `|a − b| ≤ tol` with a message.
#[track_caller]
pub fn assert_close(actual: f64, expected: f64, tol: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: got {actual}, expected {expected} (tolerance {tol})"
    );
}
