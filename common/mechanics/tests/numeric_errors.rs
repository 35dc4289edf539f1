//! Numerical failures name the input that caused them, and no plan reports a solved mode with
//! a non-finite number. Scenes are built in code here, past the file checks that refuse these
//! inputs (`scene_validation.rs`), as a caller of the library may.

use std::path::Path;

use sg_mechanics::{PlanError, PlanStatus, PlannerSettings, Scene, plan, stamp_mode};

fn shipped(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../config/scenes")
        .join(name);
    let text = std::fs::read_to_string(&path).expect("the shipped scene");
    Scene::from_json(&text).expect("valid")
}

#[test]
fn a_tiny_characteristic_length_is_named_when_the_cones_fail() {
    let mut scene = shipped("cube_palm_p1_pivot_e2.json");
    scene.characteristic_length = 5e-324;
    let err = plan(&scene, &PlannerSettings::default()).expect_err("infinite generators");
    assert!(matches!(err, PlanError::Cone { .. }), "{err:?}");
    assert_eq!(
        err.to_string(),
        "the cones of all contact edges: cone generator 0 is not finite (the scene's most \
         extreme input is `characteristic_length` = 5e-324; check it, the contact points and \
         the characteristic_length)"
    );
    assert_eq!(
        scene.most_extreme_input(),
        Some(("characteristic_length".to_owned(), 5e-324))
    );
}

#[test]
fn a_decomposition_that_does_not_converge_names_the_mode_and_the_input() {
    // The "mode …: singular value decomposition did not converge": a goal of 1e308
    // under the authors' V-test.
    let mut scene = shipped("cube_palm_p4_slide_right.json");
    if let Some(goal) = scene.goal.as_mut() {
        goal.b[0] = 1e308;
    }
    let err = plan(&scene, &PlannerSettings::authors_compat()).expect_err("overflow");
    assert!(matches!(err, PlanError::Feasibility { .. }), "{err:?}");
    let shown = err.to_string();
    assert!(
        shown.starts_with("mode sfsf: singular value decomposition did not converge"),
        "{shown}"
    );
    assert!(
        shown.contains("(the scene's most extreme input is `goal.b[0]` = 1e308; check it"),
        "{shown}"
    );
}

#[test]
fn the_structural_check_finds_every_non_finite_quantity() {
    let scene = shipped("cube_palm_p1_pivot_e2.json");
    let p = plan(&scene, &PlannerSettings::default()).expect("P1 plans");
    let (_, solution) = p.selected_solution().expect("a selected mode");
    assert_eq!(solution.first_non_finite(), None);
    let mut poisoned = solution.clone();
    poisoned.hand_twist[1] = f64::INFINITY;
    assert_eq!(poisoned.first_non_finite(), Some("hand twist"));
    let mut poisoned = solution.clone();
    poisoned.hfvc.w_av[0] = f64::NAN;
    assert_eq!(poisoned.first_non_finite(), Some("velocity command w_av"));
    let mut poisoned = solution.clone();
    poisoned.eta_af[0] = f64::NEG_INFINITY;
    assert_eq!(poisoned.first_non_finite(), Some("force command eta_af"));
    let mut no_competitors = solution.clone();
    no_competitors.phi_c = f64::INFINITY;
    assert_eq!(
        no_competitors.first_non_finite(),
        None,
        "Φ_c = +∞ means no competitors"
    );
}

/// Every number of every solved outcome is finite, or planning failed.
fn assert_solved_outcomes_are_finite(scene: &Scene, settings: &PlannerSettings, what: &str) {
    match plan(scene, settings) {
        Ok(p) => {
            for o in &p.outcomes {
                if let Some(s) = o.result.solution() {
                    assert_eq!(s.first_non_finite(), None, "{what}: {} solved", o.mode);
                }
            }
            if p.status == PlanStatus::Ok {
                assert!(p.selected_solution().is_some(), "{what}");
            }
        }
        Err(e) => assert!(!e.to_string().is_empty(), "{what}"),
    }
}

#[test]
fn hostile_numbers_never_give_a_solved_mode_with_a_non_finite_number() {
    let settings = [
        PlannerSettings::default(),
        PlannerSettings::authors_compat(),
    ];
    for name in [
        "cube_palm_p1_pivot_e2.json",
        "finger_block_sff.json",
        "cube_palm_p4_slide_right.json",
    ] {
        let nominal = shipped(name);
        for x in [1e308, -1e308, 1e154, 5e-324] {
            let mut variants = Vec::new();
            let mut s = nominal.clone();
            if let Some(g) = s.goal.as_mut() {
                g.b[0] = x;
            }
            variants.push(("goal.b[0]", s));
            let mut s = nominal.clone();
            s.force_magnitude = x.abs();
            variants.push(("force_magnitude", s));
            let mut s = nominal.clone();
            s.characteristic_length = x.abs();
            variants.push(("characteristic_length", s));
            let mut s = nominal.clone();
            s.hand_contacts_in_hand[0].point.x = x;
            variants.push(("hand_contacts[0].p[0]", s));
            for (field, scene) in &variants {
                for st in &settings {
                    assert_solved_outcomes_are_finite(
                        scene,
                        st,
                        &format!("{name} {field} = {x:e}"),
                    );
                }
            }
        }
    }
    // And one mode at a time (`sg plan --mode`).
    let mut scene = nominal_with_b("finger_block_sff.json", 1e308);
    scene.force_magnitude = f64::MAX;
    let sff = "sff".parse().expect("letters");
    if let Ok(p) = stamp_mode(&scene, &sff, &PlannerSettings::default()) {
        for o in &p.outcomes {
            if let Some(s) = o.result.solution() {
                assert_eq!(s.first_non_finite(), None);
            }
        }
    }
}

fn nominal_with_b(name: &str, b: f64) -> Scene {
    let mut s = shipped(name);
    if let Some(g) = s.goal.as_mut() {
        g.b[0] = b;
    }
    s
}

#[test]
fn a_swept_or_optimized_parameter_is_held_to_the_scene_ranges() {
    let mut scene = shipped("finger_block_sff.json");
    let before = scene.clone();
    let x: sg_mechanics::Parameter = "env0.x".parse().expect("valid");
    let err = x.set(&mut scene, 1e308).expect_err("beyond the workspace");
    assert_eq!(
        err.to_string(),
        "parameter env0.x: env_contacts[0].p[0]: 1e308 is outside ±10 m, the workspace bound"
    );
    let mu: sg_mechanics::Parameter = "hand0.mu".parse().expect("valid");
    let err = mu.set(&mut scene, 12.0).expect_err("above 10");
    assert!(
        err.to_string()
            .contains("hand_contacts[0].mu: 12 is above 10"),
        "{err}"
    );
    let err = mu.set(&mut scene, -1e308).expect_err("negative");
    assert!(
        err.to_string()
            .contains("friction coefficient -1e308 is negative"),
        "{err}"
    );
    assert_eq!(scene, before, "a refused value leaves the scene as it was");
    mu.set(&mut scene, 10.0).expect("the bound itself");
}
