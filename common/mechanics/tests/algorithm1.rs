//! Algorithm 1 and Procedure WrenchStamping on the paper's scenes (`ALGORITHMS.md` §6–§9,
//! §11.1 goals P1–P6, §11.2 finger block), with the default pipeline and with the
//! authors-compatibility switch.

mod common;

use common::{CUBE, assert_close, cube_palm, finger_block};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use sg_mechanics::feasibility::{is_crashing, is_crashing_into};
use sg_mechanics::hfvc::{Hfvc, solve_hfvc};
use sg_mechanics::scene::VelocityGoal;
use sg_mechanics::{
    ContactJacobians, Mode, Plan, PlanStatus, PlannerSettings, Scene, Tolerances, plan,
};

fn with_goal(mut scene: Scene, rows: Vec<[f64; 6]>, b: Vec<f64>) -> Scene {
    scene.goal = Some(VelocityGoal { rows, b });
    scene
}

/// The §11.1 goals.
fn cube_goal(id: &str) -> Scene {
    let h = CUBE;
    let (rows, b) = match id {
        "P1" => (vec![[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]], vec![0.1]),
        "P2" => (vec![[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]], vec![-0.1]),
        "P3" => (
            vec![[1.0, 0.0, h, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]],
            vec![-0.1, 0.5],
        ),
        "P4" => (vec![[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]], vec![0.1]),
        "P5" => (vec![[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]], vec![-0.1]),
        "P6" => (
            vec![[1.0, 0.0, h, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]],
            vec![0.1, -0.5],
        ),
        other => panic!("no goal {other}"),
    };
    with_goal(cube_palm(), rows, b)
}

struct Expected {
    winner: &'static str,
    psi: f64,
    phi_c: f64,
    twist: [f64; 3],
    wrench: [f64; 3],
}

fn check_winner(p: &Plan, e: &Expected, what: &str) {
    assert_eq!(p.status, PlanStatus::Ok, "{what}");
    let (outcome, s) = p.selected_solution().expect("a winner");
    assert_eq!(outcome.mode.to_string(), e.winner, "{what}: winner");
    assert_close(s.psi, e.psi, 1e-5, &format!("{what}: Ψ"));
    if e.phi_c.is_infinite() {
        assert!(
            s.phi_c.is_infinite(),
            "{what}: Φ_c = {} should be ∞",
            s.phi_c
        );
    } else {
        assert_close(s.phi_c, e.phi_c, 1e-5, &format!("{what}: Φ_c"));
    }
    for k in 0..3 {
        assert_close(
            s.hand_twist[k],
            e.twist[k],
            1e-5,
            &format!("{what}: V_T[{k}]"),
        );
        assert_close(
            s.hand_wrench[k],
            e.wrench[k],
            1e-5,
            &format!("{what}: F_T[{k}]"),
        );
    }
}

fn competitors(p: &Plan, mode: &str) -> Vec<String> {
    let outcome = p
        .outcomes
        .iter()
        .find(|o| o.mode.to_string() == mode)
        .expect("mode among the outcomes");
    let solution = outcome.result.solution().expect("solved");
    solution
        .competitors
        .iter()
        .map(|&i| p.modes.modes[i].mode.to_string())
        .collect()
}

fn solved(p: &Plan) -> Vec<(String, f64)> {
    p.outcomes
        .iter()
        .filter_map(|o| o.result.solution().map(|s| (o.mode.to_string(), s.psi)))
        .collect()
}

const INF: f64 = f64::INFINITY;

#[test]
fn cube_goals_p1_to_p6_default_pipeline() {
    let cases = [
        (
            "P1",
            Expected {
                winner: "sfff",
                psi: 0.069436,
                phi_c: 0.127221,
                twist: [-0.004350, 0.002175, 0.1],
                wrench: [-1.814534, -14.680516, 0.240369],
            },
        ),
        (
            "P2",
            Expected {
                winner: "fsff",
                psi: 0.069436,
                phi_c: 0.127221,
                twist: [0.004350, 0.002175, -0.1],
                wrench: [1.814534, -14.680516, -0.240369],
            },
        ),
        (
            "P3",
            Expected {
                winner: "slff",
                psi: 0.069436,
                phi_c: INF,
                twist: [-0.121750, 0.010875, 0.5],
                wrench: [0.0, -14.844756, 0.322873],
            },
        ),
        (
            "P4",
            Expected {
                winner: "rrff",
                psi: 0.108185,
                phi_c: 0.108185,
                twist: [0.1, 0.0, 0.0],
                wrench: [0.0, -14.902745, 0.080088],
            },
        ),
        (
            "P5",
            Expected {
                winner: "llff",
                psi: 0.108185,
                phi_c: 0.108185,
                twist: [-0.1, 0.0, 0.0],
                wrench: [0.0, -14.902745, -0.080088],
            },
        ),
        (
            "P6",
            Expected {
                winner: "rsff",
                psi: 0.069436,
                phi_c: INF,
                twist: [0.121750, 0.010875, -0.5],
                wrench: [0.0, -14.844756, -0.322873],
            },
        ),
    ];
    for (id, expected) in &cases {
        let p = plan(&cube_goal(id), &PlannerSettings::default()).expect("plans");
        check_winner(&p, expected, id);
    }
}

#[test]
fn cube_successful_candidates_match_the_table() {
    let settings = PlannerSettings::default();
    let p4 = plan(&cube_goal("P4"), &settings).expect("plans");
    let s4 = solved(&p4);
    assert_eq!(s4.len(), 2, "{s4:?}");
    assert_eq!(s4[0].0, "fsff");
    assert_close(s4[0].1, 0.069436, 1e-5, "P4 fsff Ψ");
    assert_eq!(s4[1].0, "rrff");
    let p5 = plan(&cube_goal("P5"), &settings).expect("plans");
    let names: Vec<String> = solved(&p5).into_iter().map(|s| s.0).collect();
    assert_eq!(names, ["sfff", "llff"]);
    for id in ["P1", "P2", "P3", "P6"] {
        assert_eq!(
            solved(&plan(&cube_goal(id), &settings).expect("plans")).len(),
            1,
            "{id}"
        );
    }
    // §11.1 notes: rsff and rrsf are F-indistinguishable for P4.
    for mode in ["rsff", "rrsf"] {
        let o = p4
            .outcomes
            .iter()
            .find(|o| o.mode.to_string() == mode)
            .expect("candidate");
        assert_eq!(
            o.result.rejection().map(|r| r.reason()),
            Some("f_indistinguishable")
        );
    }
}

#[test]
fn competitor_lists_of_both_v_tests() {
    let lp = PlannerSettings::default();
    let code = PlannerSettings {
        v_test: sg_mechanics::VTest::Authors,
        ..PlannerSettings::default()
    };
    let cases: [(&str, &str, &[&str], &[&str]); 4] = [
        (
            "P1",
            "sfff",
            &["sfsf", "slff", "rrsf", "llfs", "llff", "ffsf"],
            &["sfsf", "rrsf", "llff", "ffsf"],
        ),
        (
            "P2",
            "fsff",
            &["fsfs", "rsff", "rrsf", "rrff", "llfs", "fffs"],
            &["fsfs", "rrff", "llfs", "fffs"],
        ),
        (
            "P4",
            "rrff",
            &["fsfs", "fsff", "rsff", "rrsf"],
            &["fsff", "rsff", "rrsf"],
        ),
        (
            "P5",
            "llff",
            &["sfsf", "sfff", "slff", "llfs"],
            &["sfff", "slff", "llfs"],
        ),
    ];
    for (id, mode, with_lp, with_code) in cases {
        let scene = cube_goal(id);
        assert_eq!(
            competitors(&plan(&scene, &lp).expect("plans"), mode),
            with_lp,
            "{id} LP"
        );
        assert_eq!(
            competitors(&plan(&scene, &code).expect("plans"), mode),
            with_code,
            "{id} code"
        );
    }
}

#[test]
fn authors_compat_reproduces_the_translating_pivot_slide() {
    // Without the consistency check P3 is won by llff (an HFVC that translates instead of
    // rotating) and P6 by rrff; sfff also becomes a P3 candidate (§11.1 notes).
    let compat = PlannerSettings::authors_compat();
    let p3 = plan(&cube_goal("P3"), &compat).expect("plans");
    let (o, s) = p3.selected_solution().expect("winner");
    assert_eq!(o.mode.to_string(), "llff");
    assert_close(s.psi, 0.108185, 1e-5, "P3 compat Ψ");
    assert_close(s.hand_twist[2], 0.0, 1e-9, "llff does not rotate");
    assert!(solved(&p3).iter().any(|(m, _)| m == "sfff"));
    let p6 = plan(&cube_goal("P6"), &compat).expect("plans");
    assert_eq!(
        p6.selected_solution().expect("winner").0.mode.to_string(),
        "rrff"
    );
    // P1, P2, P4, P5 are unchanged.
    for (id, winner) in [
        ("P1", "sfff"),
        ("P2", "fsff"),
        ("P4", "rrff"),
        ("P5", "llff"),
    ] {
        let p = plan(&cube_goal(id), &compat).expect("plans");
        assert_eq!(
            p.selected_solution().expect("winner").0.mode.to_string(),
            winner,
            "{id}"
        );
    }
}

#[test]
fn finger_block_results_of_section_11_2() {
    let slide = |x: f64| {
        with_goal(
            finger_block(0.3, x, 0.05, -0.05),
            vec![[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]],
            vec![-0.1],
        )
    };
    let pivot = with_goal(
        finger_block(0.8, 0.0, 0.05, -0.05),
        vec![[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]],
        vec![0.1],
    );
    for settings in [
        PlannerSettings::default(),
        PlannerSettings {
            v_test: sg_mechanics::VTest::Authors,
            ..PlannerSettings::default()
        },
    ] {
        let p = plan(&slide(0.0), &settings).expect("plans");
        check_winner(
            &p,
            &Expected {
                winner: "llf",
                psi: 0.127023,
                phi_c: INF,
                twist: [-0.1, 0.0, 0.0],
                wrench: [0.0, -15.0, 0.0],
            },
            "llf x = 0",
        );
        let s = p.selected_solution().expect("winner").1;
        assert_eq!((s.hfvc.n_af, s.hfvc.n_av), (2, 1));
        let p = plan(&slide(0.0275174), &settings).expect("plans");
        let s = p.selected_solution().expect("winner").1;
        assert_close(s.psi, 0.298345, 1e-5, "llf optimized Ψ");
        assert_close(s.phi_g, 0.298345, 1e-5, "llf optimized Φ_g");
        for (k, e) in [0.0, -14.753795, -0.405986].iter().enumerate() {
            assert_close(s.hand_wrench[k], *e, 1e-5, "llf optimized F_T");
        }
        let p = plan(&pivot, &settings).expect("plans");
        check_winner(
            &p,
            &Expected {
                winner: "sff",
                psi: 0.261157,
                phi_c: INF,
                twist: [-0.01, 0.005, 0.0],
                wrench: [-6.708204, -13.416408, 0.0],
            },
            "sff",
        );
        let s = p.selected_solution().expect("winner").1;
        let row: Vec<f64> = s
            .hfvc
            .velocity_rows()
            .next()
            .expect("one row")
            .iter()
            .copied()
            .collect();
        for (k, e) in [-0.894427, 0.447214, 0.0].iter().enumerate() {
            assert_close(row[k], *e, 1e-6, "sff velocity row");
        }
        assert_close(s.hfvc.w_av[0], 0.011180, 1e-6, "sff w_av");
        // 15 N along the line from the finger to the pivot corner.
        assert_close(s.hand_wrench.norm(), 15.0, 1e-9, "|F_T|");
    }
}

fn mode_rows(scene: &Scene, mode: &str) -> (DMatrix<f64>, DMatrix<f64>) {
    let jac = ContactJacobians::new(scene);
    let m: Mode = mode.parse().expect("valid");
    let rows = jac.mode_rows(&m).expect("right length");
    let to = |r: &[nalgebra::RowVector6<f64>]| DMatrix::from_fn(r.len(), 6, |i, j| r[i][j]);
    (to(&rows.equality), to(&rows.inequality))
}

fn scaled_goal(rows: &[[f64; 6]], b: &[f64], length: f64) -> (DMatrix<f64>, DVector<f64>) {
    let g = DMatrix::from_fn(rows.len(), 6, |i, j| {
        rows[i][j] * if j == 2 || j == 5 { 1.0 / length } else { 1.0 }
    });
    (g, DVector::from_column_slice(b))
}

fn p1_hfvc() -> Hfvc {
    let (n, _) = mode_rows(&cube_palm(), "sfff");
    let (g, b) = scaled_goal(&[[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]], &[0.1], 0.15);
    solve_hfvc(&n, &g, &b, true, &Tolerances::DEFAULT).expect("an HFVC")
}

#[test]
fn hfvc_of_the_worked_example_of_section_6_4() {
    let h = p1_hfvc();
    assert_eq!((h.n_af, h.n_av), (2, 1));
    let c_h: Vec<f64> = h
        .velocity_rows()
        .next()
        .expect("one row")
        .iter()
        .copied()
        .collect();
    for (k, e) in [-0.275862, 0.137931, 0.951249].iter().enumerate() {
        assert_close(c_h[k], *e, 1e-6, "C_h");
    }
    assert_close(h.w_av[0], 0.015769, 1e-6, "w_av");
    // R_a is orthogonal, so its inverse is its transpose.
    assert!((h.r_a * h.r_a.transpose() - Matrix3::identity()).amax() < 1e-12);
    assert!((h.r_a_inv - h.r_a.transpose()).amax() < 1e-12);
}

#[test]
fn a_goal_that_contradicts_the_mode_is_rejected_only_with_the_check() {
    // llff fixes ω = 0 (both corners on the table), P3 demands ω = 0.5 rad/s.
    let (n, _) = mode_rows(&cube_palm(), "llff");
    let (g, b) = scaled_goal(
        &[
            [1.0, 0.0, CUBE, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        ],
        &[-0.1, 0.5],
        0.15,
    );
    assert_eq!(
        solve_hfvc(&n, &g, &b, true, &Tolerances::DEFAULT),
        Err(sg_mechanics::hfvc::HfvcRejection::GoalInconsistent)
    );
    let compromise =
        solve_hfvc(&n, &g, &b, false, &Tolerances::DEFAULT).expect("least-squares HFVC");
    assert_eq!(compromise.n_av, 1);
}

fn finger_all_fixed_cone() -> sg_mechanics::Cone3 {
    let scene = finger_block(0.3, 0.0, 0.05, -0.05);
    let jac = ContactJacobians::new(&scene);
    let m: Mode = "fff".parse().expect("valid");
    let a = sg_mechanics::analyze_mode(&jac, &m, &Default::default()).expect("3 letters");
    a.intersection().expect("F-feasible").clone()
}

#[test]
fn crash_check_of_section_13_5_item_7() {
    let tol = Tolerances::default();
    let c_af = finger_all_fixed_cone();
    // C_AF of the finger block contains the pure push (0, 1, 0).
    assert!(c_af.contains(&Vector3::new(0.0, 1.0, 0.0), &tol));
    // Velocity control along C_h = (0, −1, 0) (pushing down): C_v = cone(−R_a⁻¹ column) =
    // (0, 1, 0) lies in C_AF, so it crashes.
    let pushing_down = Hfvc {
        n_af: 2,
        n_av: 1,
        r_a: Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0),
        r_a_inv: Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0).transpose(),
        w_av: vec![0.01],
    };
    assert!(is_crashing(&pushing_down, &c_af, &tol));
    // Sliding sideways (C_h = (1, 0, 0)) does not.
    let sliding = Hfvc {
        n_af: 2,
        n_av: 1,
        r_a: Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0),
        r_a_inv: Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0).transpose(),
        w_av: vec![0.1],
    };
    assert!(!is_crashing(&sliding, &c_af, &tol));
    // The §7.1 example: the cube P1 HFVC does not crash into the cube's C_AF.
    let cube_af = {
        let jac = ContactJacobians::new(&cube_palm());
        let m: Mode = "ffff".parse().expect("valid");
        let a = sg_mechanics::analyze_mode(&jac, &m, &Default::default()).expect("4 letters");
        a.intersection().expect("F-feasible").clone()
    };
    let h = p1_hfvc();
    let generator = -h.r_a_inv.column(2).into_owned();
    for (k, e) in [0.275862, -0.137931, -0.951249].iter().enumerate() {
        assert_close(generator[k], *e, 1e-6, "C_v generator");
    }
    assert!(!is_crashing(&h, &cube_af, &tol));
}

#[test]
fn a_scene_without_a_goal_is_no_goal() {
    let p = plan(&cube_palm(), &PlannerSettings::default()).expect("plans");
    assert_eq!(p.status, PlanStatus::NoGoal);
    assert!(p.outcomes.is_empty() && p.selected.is_none());
    assert_eq!(p.modes.candidates.len(), 13);
}

#[test]
fn an_impossible_goal_is_no_feasible_mode() {
    // Pushing the cube down into the table without rotating: every candidate keeps a corner
    // on the table, which then cannot move down, so every goal is inconsistent.
    let scene = with_goal(
        cube_palm(),
        vec![
            [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        ],
        vec![-0.1, 0.0],
    );
    let p = plan(&scene, &PlannerSettings::default()).expect("plans");
    assert_eq!(p.status, PlanStatus::NoFeasibleMode);
    assert!(p.selected.is_none());
    assert_eq!(p.outcomes.len(), 13);
    assert!(
        p.outcomes
            .iter()
            .all(|o| o.result.rejection().map(|r| r.reason()) == Some("goal_inconsistent"))
    );
}

#[test]
fn planning_is_deterministic() {
    let scene = cube_goal("P1");
    let first = plan(&scene, &PlannerSettings::default()).expect("plans");
    for _ in 0..100 {
        assert_eq!(
            plan(&scene, &PlannerSettings::default()).expect("plans"),
            first
        );
    }
}

#[test]
fn crash_check_works_when_the_all_fixed_cone_contains_a_line() {
    // A block between two walls, pinched by two opposing fingers: both all-edge cones contain
    // the horizontal line, so C_AF has no extreme rays. Pushing sideways still crashes.
    let scene = common::scene(
        vec![
            common::contact([-0.05, 0.05], [1.0, 0.0], 0.3),
            common::contact([0.05, 0.05], [-1.0, 0.0], 0.3),
        ],
        vec![
            common::contact([-0.05, 0.0], [1.0, 0.0], 0.8),
            common::contact([0.05, 0.0], [-1.0, 0.0], 0.8),
        ],
        [0.0, 0.05],
        0.0,
        0.15,
    );
    let tol = Tolerances::default();
    let jac = ContactJacobians::new(&scene);
    let cone = |edges: &[sg_mechanics::jacobian::FrictionEdges]| {
        let g: Vec<Vector3<f64>> = edges.iter().flat_map(|e| [e.left, e.right]).collect();
        sg_mechanics::Cone3::from_generators(&g, &tol).expect("finite")
    };
    let (all_env, all_hand) = (cone(&jac.env_edges), cone(&jac.hand_edges));
    assert_eq!(
        all_env.intersection(&all_hand, &tol),
        Err(sg_mechanics::ConeError::IntersectionNotPointed)
    );
    let sideways = Hfvc {
        n_af: 2,
        n_av: 1,
        r_a: Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0),
        r_a_inv: Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0).transpose(),
        w_av: vec![0.1],
    };
    assert!(is_crashing_into(&sideways, &all_env, &all_hand, &tol));
    // Lifting (velocity along +y, C_v = (0, −1, 0)) crashes as well: the squeezing walls can
    // resist it with friction (0, −0.6, 0) per unit squeeze, and the pinching fingers can apply
    // it, so (0, −1, 0) lies in both cones.
    let lifting = Hfvc {
        n_af: 2,
        n_av: 1,
        r_a: Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0),
        r_a_inv: Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0).transpose(),
        w_av: vec![0.1],
    };
    assert!(is_crashing_into(&lifting, &all_env, &all_hand, &tol));
}
