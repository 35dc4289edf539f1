//! The geometric stability margin Φ_g (`ALGORITHMS.md` §5) on the paper's scenes: the 13-row
//! table of §11.1 (Fig. 1 cube), the finger block of §11.2 (Fig. 7) and the Fig. 9 reference
//! values of §11.3, plus invariances.

mod common;

use common::{CUBE_ALL_FIXED_CONE, assert_close, cube_palm, cube_palm_with_length, finger_block};
use nalgebra::{Rotation2, Vector3};
use proptest::prelude::*;
use sg_mechanics::{
    AnalysisSettings, Cone3, ContactJacobians, Mode, PhiGVariant, Scene, SceneFile, Tolerances,
    analyze_mode, analyze_modes, phi_g, sigma,
};

/// One row of the §11.1 table.
struct Row {
    mode: &'static str,
    n_env: usize,
    n_hand: usize,
    n_inter: usize,
    env_same: bool,
    sigma_env: f64,
    sigma_hand: f64,
    phi_authors: f64,
    phi_paper: f64,
    rays: &'static [[f64; 3]],
}

#[rustfmt::skip]
const TABLE: [Row; 13] = [
    Row { mode: "sfsf", n_env: 2, n_hand: 2, n_inter: 1, env_same: false, sigma_env: 0.249470, sigma_hand: 0.870937, phi_authors: 0.249470, phi_paper: 0.249470, rays: &[[0.0, 0.989650, -0.143499]] },
    Row { mode: "sfff", n_env: 2, n_hand: 4, n_inter: 2, env_same: false, sigma_env: 0.254441, sigma_hand: 0.069436, phi_authors: 0.069436, phi_paper: 0.069492, rays: &[[0.241938, 0.967752, -0.070162], [0.0, 0.989650, -0.143499]] },
    Row { mode: "slff", n_env: 1, n_hand: 4, n_inter: 1, env_same: true, sigma_env: 0.0, sigma_hand: 0.069436, phi_authors: 0.069436, phi_paper: 0.0, rays: &[[0.241938, 0.967752, -0.070162]] },
    Row { mode: "fsfs", n_env: 2, n_hand: 2, n_inter: 1, env_same: false, sigma_env: 0.249470, sigma_hand: 0.870937, phi_authors: 0.249470, phi_paper: 0.249470, rays: &[[0.0, 0.989650, 0.143499]] },
    Row { mode: "fsff", n_env: 2, n_hand: 4, n_inter: 2, env_same: false, sigma_env: 0.254441, sigma_hand: 0.069436, phi_authors: 0.069436, phi_paper: 0.069492, rays: &[[-0.241938, 0.967752, 0.070162], [0.0, 0.989650, 0.143499]] },
    Row { mode: "rsff", n_env: 1, n_hand: 4, n_inter: 1, env_same: true, sigma_env: 0.0, sigma_hand: 0.069436, phi_authors: 0.069436, phi_paper: 0.0, rays: &[[-0.241938, 0.967752, 0.070162]] },
    Row { mode: "rrsf", n_env: 2, n_hand: 2, n_inter: 1, env_same: false, sigma_env: 0.068202, sigma_hand: 0.628395, phi_authors: 0.068202, phi_paper: 0.068202, rays: &[[-0.240171, 0.960684, -0.139299]] },
    Row { mode: "rrff", n_env: 2, n_hand: 4, n_inter: 2, env_same: false, sigma_env: 0.209973, sigma_hand: 0.208308, phi_authors: 0.208308, phi_paper: 0.209844, rays: &[[-0.241938, 0.967752, 0.070162], [-0.240171, 0.960684, -0.139299]] },
    Row { mode: "llfs", n_env: 2, n_hand: 2, n_inter: 1, env_same: false, sigma_env: 0.068202, sigma_hand: 0.628395, phi_authors: 0.068202, phi_paper: 0.068202, rays: &[[0.240171, 0.960684, 0.139299]] },
    Row { mode: "llff", n_env: 2, n_hand: 4, n_inter: 2, env_same: false, sigma_env: 0.209973, sigma_hand: 0.208308, phi_authors: 0.208308, phi_paper: 0.209844, rays: &[[0.241938, 0.967752, -0.070162], [0.240171, 0.960684, 0.139299]] },
    Row { mode: "ffsf", n_env: 4, n_hand: 2, n_inter: 2, env_same: false, sigma_env: 0.066254, sigma_hand: 0.870937, phi_authors: 0.066254, phi_paper: 0.066303, rays: &[[-0.240171, 0.960684, -0.139299], [0.0, 0.989650, -0.143499]] },
    Row { mode: "fffs", n_env: 4, n_hand: 2, n_inter: 2, env_same: false, sigma_env: 0.066254, sigma_hand: 0.870937, phi_authors: 0.066254, phi_paper: 0.066303, rays: &[[0.0, 0.989650, 0.143499], [0.240171, 0.960684, 0.139299]] },
    Row { mode: "ffff", n_env: 4, n_hand: 4, n_inter: 6, env_same: false, sigma_env: 0.273007, sigma_hand: 0.284028, phi_authors: 0.273007, phi_paper: 0.276518, rays: &CUBE_ALL_FIXED_CONE },
];

fn settings(variant: PhiGVariant) -> AnalysisSettings {
    AnalysisSettings {
        phi_g: variant,
        tolerances: Tolerances::default(),
    }
}

fn candidates(scene: &Scene, variant: PhiGVariant) -> Vec<(String, f64)> {
    let set = analyze_modes(scene, &settings(variant));
    set.candidates
        .iter()
        .map(|&i| {
            let m = &set.modes[i];
            (
                m.mode.to_string(),
                m.phi_g().expect("candidates have a margin"),
            )
        })
        .collect()
}

#[test]
fn cube_table_of_section_11_1() {
    let scene = cube_palm();
    let jac = ContactJacobians::new(&scene);
    let tol = Tolerances::default();
    for row in &TABLE {
        let mode: Mode = row.mode.parse().expect("valid");
        let a = analyze_mode(&jac, &mode, &settings(PhiGVariant::Authors)).expect("4 letters");
        let env = a.env_cone.as_ref().expect("env cone");
        let hand = a.hand_cone.as_ref().expect("hand cone");
        let inter = a.intersection().expect("F-feasible");
        let what = |q: &str| format!("{} {q}", row.mode);
        assert_eq!(env.generators().len(), row.n_env, "{}", what("#C_e"));
        assert_eq!(hand.generators().len(), row.n_hand, "{}", what("#C_h"));
        assert_eq!(inter.generators().len(), row.n_inter, "{}", what("#C_m"));
        assert_eq!(
            env.same_as(inter, &tol),
            row.env_same,
            "{}",
            what("same(C_e, C_m)")
        );
        let s_env = sigma(env, inter, PhiGVariant::Authors, "environment").expect("defined");
        let s_hand = sigma(hand, inter, PhiGVariant::Authors, "hand").expect("defined");
        assert_close(s_env.value, row.sigma_env, 1e-6, &what("σ_e"));
        assert_close(s_hand.value, row.sigma_hand, 1e-6, &what("σ_h"));
        assert_close(
            a.phi_g().expect("margin"),
            row.phi_authors,
            1e-6,
            &what("Φ_g"),
        );
        let paper = phi_g(env, hand, inter, PhiGVariant::Paper, &tol).expect("defined");
        assert_close(paper.value, row.phi_paper, 1e-6, &what("Φ_g paper"));
        for e in row.rays {
            let e = Vector3::from(*e);
            assert!(
                inter.generators().iter().any(|g| (g - e).norm() < 1e-6),
                "{}: ray {e:?} missing",
                row.mode
            );
        }
    }
}

#[test]
fn cube_has_exactly_the_13_modes_of_the_table_as_candidates() {
    let got = candidates(&cube_palm(), PhiGVariant::Authors);
    let expected: Vec<&str> = TABLE.iter().map(|r| r.mode).collect();
    let names: Vec<&str> = got.iter().map(|(m, _)| m.as_str()).collect();
    assert_eq!(names, expected);
    // Every other mode is not F-feasible at all (§11.1: "13 F-feasible").
    let set = analyze_modes(&cube_palm(), &settings(PhiGVariant::Authors));
    assert_eq!(set.modes.iter().filter(|m| m.f_feasible()).count(), 13);
}

#[test]
fn paper_variant_drops_the_two_single_generator_modes() {
    // The literal eq. (17) gives 0 for slff and rsff: 11 positive modes, not the paper's 13.
    let got = candidates(&cube_palm(), PhiGVariant::Paper);
    assert_eq!(got.len(), 11);
    assert!(!got.iter().any(|(m, _)| m == "slff" || m == "rsff"));
}

#[test]
fn cube_margins_with_characteristic_length_0_10() {
    let expected = [
        ("sfsf", 0.253974),
        ("sfff", 0.102524),
        ("slff", 0.102524),
        ("fsfs", 0.253974),
        ("fsff", 0.102524),
        ("rsff", 0.102524),
        ("rrsf", 0.098578),
        ("rrff", 0.307571),
        ("llfs", 0.098578),
        ("llff", 0.307571),
        ("ffsf", 0.092833),
        ("fffs", 0.092833),
        ("ffff", 0.382252),
    ];
    let got = candidates(&cube_palm_with_length(0.10), PhiGVariant::Authors);
    assert_eq!(got.len(), expected.len());
    for ((mode, phi), (m, e)) in got.iter().zip(expected) {
        assert_eq!(mode, m);
        assert_close(*phi, e, 1e-6, mode);
    }
}

#[test]
fn finger_block_margins_of_section_11_2() {
    for (mu_e, expected) in [
        (
            0.3,
            [("rrf", 0.127023), ("llf", 0.127023), ("fff", 0.409584)],
        ),
        (
            0.8,
            [("sff", 0.261157), ("fsf", 0.261157), ("fff", 0.478091)],
        ),
    ] {
        let got = candidates(&finger_block(mu_e, 0.0, 0.05, -0.05), PhiGVariant::Authors);
        assert_eq!(got.len(), 3, "μ_e = {mu_e}: {got:?}");
        for ((mode, phi), (m, e)) in got.iter().zip(expected) {
            assert_eq!(mode, m);
            assert_close(*phi, e, 1e-6, &format!("μ_e = {mu_e}, {m}"));
        }
    }
}

fn llf_margin(right: f64, left: f64) -> Option<f64> {
    let scene = finger_block(0.3, 0.03, right, left);
    let jac = ContactJacobians::new(&scene);
    let mode: Mode = "llf".parse().expect("valid");
    analyze_mode(&jac, &mode, &settings(PhiGVariant::Authors))
        .expect("3 letters")
        .phi_g()
}

#[test]
fn fig9_reference_values_of_section_11_3() {
    let cases = [
        (0.05, -0.05, 0.283010),
        (0.10, -0.05, 0.316295),
        (0.15, -0.05, 0.316295),
        (0.05, -0.10, 0.283010),
        (0.03, -0.03, 0.176607),
        (0.20, -0.20, 0.489490),
        (0.0, -0.05, 0.0),
        (0.05, 0.0, 0.0),
    ];
    for (right, left, expected) in cases {
        let phi = llf_margin(right, left).unwrap_or(0.0);
        assert_close(phi, expected, 1e-6, &format!("corners ({right}, {left})"));
    }
}

#[test]
fn fig9_safety_range_is_about_5_cm() {
    // Shift both corners by d from (0.05, −0.05).
    for (d, expected) in [
        (-0.04, 0.060801),
        (-0.02, 0.176607),
        (0.02, 0.189272),
        (0.04, 0.062250),
    ] {
        let phi = llf_margin(0.05 + d, -0.05 + d).expect("F-feasible");
        assert_close(phi, expected, 1e-6, &format!("shift {d}"));
    }
    for d in [-0.06, 0.06] {
        let phi = llf_margin(0.05 + d, -0.05 + d).unwrap_or(0.0);
        assert!(phi <= 1e-7, "shift {d}: Φ_g = {phi} should be 0");
    }
}

/// The scene of `scene` seen from a world frame rotated by `angle` and shifted by `shift`:
/// environment contacts and the hand pose move, hand-frame quantities do not.
fn moved_world(scene: &Scene, angle: f64, shift: [f64; 2]) -> Scene {
    let rot = Rotation2::new(angle);
    let mut file: SceneFile = scene.to_file();
    for c in &mut file.env_contacts {
        let p = rot * nalgebra::Vector2::from(c.p) + nalgebra::Vector2::from(shift);
        let n = rot * nalgebra::Vector2::from(c.n);
        c.p = [p.x, p.y];
        c.n = [n.x, n.y];
    }
    let p = rot * nalgebra::Vector2::from(file.hand_pose.p) + nalgebra::Vector2::from(shift);
    file.hand_pose.p = [p.x, p.y];
    file.hand_pose.theta += angle;
    file.validate().expect("still valid")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn margins_do_not_depend_on_the_world_frame(
        angle in -3.1f64..3.1, sx in -1.0f64..1.0, sy in -1.0f64..1.0
    ) {
        let original = candidates(&cube_palm(), PhiGVariant::Authors);
        let moved = candidates(&moved_world(&cube_palm(), angle, [sx, sy]), PhiGVariant::Authors);
        prop_assert_eq!(original.len(), moved.len());
        for ((m1, p1), (m2, p2)) in original.iter().zip(&moved) {
            prop_assert_eq!(m1, m2);
            prop_assert!((p1 - p2).abs() < 1e-9, "{}: {} vs {}", m1, p1, p2);
        }
    }

    #[test]
    fn margin_does_not_depend_on_generator_order(seed in any::<u64>()) {
        let scene = cube_palm();
        let jac = ContactJacobians::new(&scene);
        let tol = Tolerances::default();
        for row in &TABLE {
            let mode: Mode = row.mode.parse().expect("valid");
            let rows = jac.mode_rows(&mode).expect("4 letters");
            let mut env: Vec<Vector3<f64>> = rows.env_generators.iter().map(|g| g.wrench).collect();
            let mut hand: Vec<Vector3<f64>> = rows.hand_generators.iter().map(|g| g.wrench).collect();
            // A seeded permutation: rotate and possibly reverse each list.
            let (ne, nh) = (env.len(), hand.len());
            env.rotate_left((seed as usize) % ne);
            hand.rotate_left((seed as usize / 7) % nh);
            if seed % 2 == 1 { env.reverse(); }
            if seed % 3 == 1 { hand.reverse(); }
            let ce = Cone3::from_generators(&env, &tol).expect("valid");
            let ch = Cone3::from_generators(&hand, &tol).expect("valid");
            let inter = ce.intersection(&ch, &tol).expect("pointed");
            let phi = phi_g(&ce, &ch, &inter, PhiGVariant::Authors, &tol).expect("defined");
            prop_assert!((phi.value - row.phi_authors).abs() < 1e-6, "{}: {}", row.mode, phi.value);
        }
    }
}
