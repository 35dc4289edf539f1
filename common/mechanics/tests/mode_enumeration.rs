//! Contact-mode enumeration (`ALGORITHMS.md` §3): the paper's lists and counts, and the
//! hyperplane-arrangement enumeration against a brute-force LP over all 4ⁿ letter strings.

mod common;

use common::{cube_palm, finger_block};
use nalgebra::{DMatrix, Vector2, Vector3};
use proptest::prelude::*;
use sg_mechanics::solver::max_strict_slack;
use sg_mechanics::{
    ContactMode, Mode, Tolerances, body_mode_lists, enumerate_body_modes, shared_grasp_modes,
};

fn letters(modes: &[Mode]) -> Vec<String> {
    modes.iter().map(Mode::to_string).collect()
}

#[test]
fn cube_lists_are_the_authors() {
    let (env, hand) = body_mode_lists(&cube_palm(), &Tolerances::default());
    let expected = ["sf", "sr", "sl", "fs", "rs", "rr", "ls", "ll", "ff"];
    assert_eq!(letters(&env), expected);
    assert_eq!(letters(&hand), expected);
}

#[test]
fn cube_has_81_modes_environment_outer() {
    let modes = letters(&shared_grasp_modes(&cube_palm(), &Tolerances::default()));
    assert_eq!(modes.len(), 81);
    assert_eq!(modes[..3], ["sfsf", "sfsr", "sfsl"]);
    assert_eq!(modes[8], "sfff");
    assert_eq!(modes[9], "srsf");
    assert_eq!(modes[80], "ffff");
}

#[test]
fn finger_block_has_27_modes() {
    let scene = finger_block(0.8, 0.0, 0.05, -0.05);
    let (env, hand) = body_mode_lists(&scene, &Tolerances::default());
    assert_eq!(letters(&hand), ["f", "r", "l"]);
    assert_eq!(env.len(), 9);
    assert_eq!(shared_grasp_modes(&scene, &Tolerances::default()).len(), 27);
}

/// The scaled rows `a_k` (normal) and `d_k` (right tangent) of §3.1, computed independently.
fn rows(
    contacts: &[(Vector2<f64>, Vector2<f64>)],
    length: f64,
) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    contacts
        .iter()
        .map(|(p, n)| {
            let a = Vector3::new(n.x, n.y, (p.x * n.y - p.y * n.x) / length);
            let right = Vector2::new(n.y, -n.x);
            let d = Vector3::new(right.x, right.y, (p.x * right.y - p.y * right.x) / length);
            (a, d)
        })
        .collect()
}

/// §3.1's robust definition: one LP per pattern.
fn realizable_by_lp(rows: &[(Vector3<f64>, Vector3<f64>)], pattern: &[ContactMode]) -> bool {
    let mut equality = Vec::new();
    let mut strict = Vec::new();
    for ((a, d), m) in rows.iter().zip(pattern) {
        match m {
            ContactMode::Separating => strict.push(*a),
            ContactMode::Fixed => equality.extend([*a, *d]),
            ContactMode::SlidingRight => {
                equality.push(*a);
                strict.push(*d);
            }
            ContactMode::SlidingLeft => {
                equality.push(*a);
                strict.push(-d);
            }
        }
    }
    if strict.is_empty() {
        let m = DMatrix::from_fn(equality.len(), 3, |i, j| equality[i][j]);
        return m.rank(1e-9) < 3;
    }
    max_strict_slack(&equality, &strict, &sg_mechanics::Tolerances::DEFAULT).expect("the LP solves")
        > 1e-7
}

fn all_patterns(n: usize) -> Vec<Vec<ContactMode>> {
    (0..4usize.pow(n as u32))
        .map(|code| {
            (0..n)
                .rev()
                .map(|k| ContactMode::ALL[(code / 4usize.pow(k as u32)) % 4])
                .collect()
        })
        .collect()
}

/// Contacts on a coarse grid with one of eight normal directions, so that degenerate
/// arrangements (collinear contacts, shared normals, coincident points) are common.
fn grid_contacts(max: usize) -> impl Strategy<Value = Vec<(Vector2<f64>, Vector2<f64>)>> {
    prop::collection::vec((-5i32..=5, -5i32..=5, 0usize..8), 1..=max).prop_map(|raw| {
        raw.into_iter()
            .map(|(x, y, dir)| {
                let angle = dir as f64 * std::f64::consts::FRAC_PI_4;
                (
                    Vector2::new(x as f64 * 0.02, y as f64 * 0.02),
                    Vector2::new(angle.cos(), angle.sin()),
                )
            })
            .collect()
    })
}

/// Contacts anywhere with any normal.
fn generic_contacts(max: usize) -> impl Strategy<Value = Vec<(Vector2<f64>, Vector2<f64>)>> {
    prop::collection::vec(
        (-0.1f64..0.1, -0.1f64..0.1, 0.0f64..std::f64::consts::TAU),
        1..=max,
    )
    .prop_map(|raw| {
        raw.into_iter()
            .map(|(x, y, a)| (Vector2::new(x, y), Vector2::new(a.cos(), a.sin())))
            .collect()
    })
}

fn check_against_brute_force(
    contacts: &[(Vector2<f64>, Vector2<f64>)],
) -> Result<(), TestCaseError> {
    let length = 0.15;
    let enumerated = enumerate_body_modes(contacts, length, &Tolerances::default());
    let rows = rows(contacts, length);
    let brute: Vec<Mode> = all_patterns(contacts.len())
        .into_iter()
        .filter(|p| realizable_by_lp(&rows, p))
        .map(Mode)
        .collect();
    // all_patterns is in lexicographic code order, so both lists must be equal as sequences.
    prop_assert_eq!(
        letters(&enumerated),
        letters(&brute),
        "contacts {:?}",
        contacts
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arrangement_equals_brute_force_on_grid_scenes(contacts in grid_contacts(3)) {
        check_against_brute_force(&contacts)?;
    }

    #[test]
    fn arrangement_equals_brute_force_on_generic_scenes(contacts in generic_contacts(3)) {
        check_against_brute_force(&contacts)?;
    }
}

/// Regression: three contacts with parallel and antiparallel normals make their normal planes
/// meet in one line; rounding left two copies of that line in one plane, and the sliver between
/// them was reported as the impossible all-separating face.
#[test]
#[allow(clippy::approx_constant)] // the exact bits of the failing case, not 1/√2
fn parallel_normals_give_no_sliver_faces() {
    let contacts = [
        (
            Vector2::new(0.0, 0.0),
            Vector2::new(-0.7071067811865475, 0.7071067811865476),
        ),
        (
            Vector2::new(-0.08, 0.02),
            Vector2::new(-0.7071067811865475, 0.7071067811865476),
        ),
        (
            Vector2::new(0.04, -0.06),
            Vector2::new(0.7071067811865474, -0.7071067811865477),
        ),
    ];
    let modes = enumerate_body_modes(&contacts, 0.15, &Tolerances::default());
    assert_eq!(letters(&modes), ["rrl", "llr"]);
    check_against_brute_force(&contacts).expect("equal lists");
}

#[test]
fn four_collinear_table_contacts_match_brute_force() {
    let contacts: Vec<_> = [-0.06, -0.02, 0.01, 0.05]
        .iter()
        .map(|&x| (Vector2::new(x, 0.0), Vector2::new(0.0, 1.0)))
        .collect();
    check_against_brute_force(&contacts).expect("equal lists");
}

#[test]
fn a_single_contact_can_pivot_so_all_fixed_is_enumerated() {
    let modes = enumerate_body_modes(
        &[(Vector2::new(0.0, 0.0), Vector2::new(0.0, -1.0))],
        0.15,
        &Tolerances::default(),
    );
    assert_eq!(letters(&modes), ["s", "f", "r", "l"]);
}
