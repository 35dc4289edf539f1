//! Parameter sweeps (`ALGORITHMS.md` §11.3, §12 item 20): the Fig. 9 reference values through
//! `evaluate_sample`, the ≈ 5 cm safety range as a 1-D grid sweep of a shift of both corners,
//! the ≈ 38 % stable fraction of the 1,000-sample Fig. 9 distribution, determinism over seeds
//! and threads, grids, the HFVC version, and the spec's errors.

mod common;

use std::sync::Mutex;

use common::{assert_close, contact};
use sg_mechanics::scene::{GoalFile, PoseFile};
use sg_mechanics::sweep::{
    Evaluate, Range, Sampling, SweepError, SweepSpec, Tie, UpperBound, evaluate_sample, run_sweep,
    sample_values,
};
use sg_mechanics::{Parameter, PlannerSettings, Scene, SceneFile, stamp_mode};

/// The §11.3 tolerance.
const TOL: f64 = 1e-6;

/// The Fig. 9 scene (§11.3): the finger block sliding left (`llf`), finger at x = 0.03 (hand
/// frame), μ_e = 0.3, μ_h = 1, hand at (0, 0.1); env0 is the right corner x₁, env1 the left x₂.
fn fig9() -> Scene {
    SceneFile {
        name: "fig9_step_crawling".into(),
        description: None,
        env_contacts: vec![
            contact([0.05, 0.0], [0.0, 1.0], 0.3),
            contact([-0.05, 0.0], [0.0, 1.0], 0.3),
        ],
        hand_contacts: vec![contact([0.03, 0.0], [0.0, -1.0], 1.0)],
        hand_pose: PoseFile {
            p: [0.0, 0.1],
            theta: 0.0,
        },
        goal: Some(GoalFile {
            g: vec![vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]],
            b: vec![-0.1],
        }),
        goal_mode: Some("llf".into()),
        force_magnitude: 15.0,
        characteristic_length: 0.15,
    }
    .validate()
    .expect("the Fig. 9 scene is valid")
}

fn param(name: &str) -> Parameter {
    name.parse().expect("a valid parameter name")
}

/// x₁ ~ U(−0.2, 0.2), x₂ ~ U(−0.2, x₁): the Fig. 9 distribution.
fn fig9_ranges() -> Vec<Range> {
    vec![
        Range::new(param("env0.x"), -0.2, 0.2),
        Range::up_to(param("env1.x"), -0.2, param("env0.x")),
    ]
}

fn fig9_spec(sampling: Sampling, evaluate: Evaluate) -> SweepSpec {
    SweepSpec::new(
        "llf".parse().expect("mode letters"),
        fig9_ranges(),
        sampling,
        evaluate,
    )
}

fn uniform(samples: usize, seed: u64) -> Sampling {
    Sampling::Uniform { samples, seed }
}

fn no_progress(_: usize, _: usize) {}

#[test]
fn shipped_scene_is_the_fig9_scene() {
    let text = include_str!("../../../config/scenes/fig9_step_crawling.json");
    let shipped = Scene::from_json(text).expect("the shipped scene loads");
    let mine = fig9();
    assert_eq!(shipped.env_contacts_in_world, mine.env_contacts_in_world);
    assert_eq!(shipped.hand_contacts_in_hand, mine.hand_contacts_in_hand);
    assert_eq!(shipped.world_from_hand, mine.world_from_hand);
    assert_eq!(shipped.goal, mine.goal);
    assert_eq!(shipped.goal_mode, mine.goal_mode);
    assert_eq!(shipped.force_magnitude, mine.force_magnitude);
    assert_eq!(shipped.characteristic_length, mine.characteristic_length);
}

#[test]
fn fig9_reference_values_of_section_11_3() {
    let scene = fig9();
    let spec = fig9_spec(uniform(1, 0), Evaluate::PhiG);
    for (x1, x2, expected) in [
        (0.05, -0.05, Some(0.283010)),
        (0.10, -0.05, Some(0.316295)),
        (0.15, -0.05, Some(0.316295)),
        (0.05, -0.10, Some(0.283010)),
        (0.03, -0.03, Some(0.176607)),
        (0.20, -0.20, Some(0.489490)),
        (0.0, -0.05, None),
        (0.05, 0.0, None),
    ] {
        let r = evaluate_sample(&scene, &spec, &[x1, x2]).expect("evaluates");
        assert_eq!(r.params, vec![(param("env0.x"), x1), (param("env1.x"), x2)]);
        assert_eq!(r.psi, None);
        match expected {
            Some(phi) => {
                let got = r.phi_g.expect("F-feasible");
                assert_close(got, phi, TOL, &format!("({x1}, {x2})"));
                assert!(r.stable, "({x1}, {x2})");
            }
            None => {
                assert!(r.phi_g.unwrap_or(0.0) <= 1e-7, "({x1}, {x2}): {r:?}");
                assert!(!r.stable, "({x1}, {x2})");
            }
        }
    }
}

/// The shift of both corners: `env0.x` varied, `env1.x = env0.x − 0.1` tied to it.
fn shift_spec(sampling: Sampling) -> SweepSpec {
    let mut spec = SweepSpec::new(
        "llf".parse().expect("mode letters"),
        vec![Range::new(param("env0.x"), 0.05 - 0.07, 0.05 + 0.07)],
        sampling,
        Evaluate::PhiG,
    );
    spec.ties.push(Tie {
        parameter: param("env1.x"),
        leader: param("env0.x"),
        offset: -0.1,
    });
    spec
}

#[test]
fn shifting_both_corners_reference_values() {
    let scene = fig9();
    let spec = shift_spec(Sampling::Grid { per_axis: 2 });
    for (d, expected) in [
        (-0.04, Some(0.060801)),
        (-0.02, Some(0.176607)),
        (0.02, Some(0.189272)),
        (0.04, Some(0.062250)),
        (-0.06, None),
        (0.06, None),
    ] {
        let r = evaluate_sample(&scene, &spec, &[0.05 + d]).expect("evaluates");
        assert_eq!(r.params.len(), 2);
        assert_close(r.params[1].1, -0.05 + d, 1e-15, "tied left corner");
        match expected {
            Some(phi) => {
                assert_close(r.phi_g.expect("F-feasible"), phi, TOL, &format!("d = {d}"));
                assert!(r.stable);
            }
            None => assert!(!r.stable, "d = {d}: {r:?}"),
        }
    }
}

#[test]
fn safety_range_is_one_interval_of_about_10_cm() {
    let scene = fig9();
    // 141 points: d from −0.07 to 0.07 in steps of 1 mm.
    let spec = shift_spec(Sampling::Grid { per_axis: 141 });
    let result = run_sweep(&scene, &spec, 2, &no_progress).expect("sweeps");
    assert_eq!(result.samples.len(), 141);
    let d = |i: usize| result.samples[i].params[0].1 - 0.05;
    assert_close(d(0), -0.07, 1e-12, "first point");
    assert_close(d(140), 0.07, 1e-12, "last point");
    let stable: Vec<usize> = (0..141).filter(|&i| result.samples[i].stable).collect();
    let (first, last) = (stable[0], stable[stable.len() - 1]);
    assert_eq!(stable.len(), last - first + 1, "one interval: {stable:?}");
    let width = d(last) - d(first);
    println!(
        "safety range: d in [{:.3}, {:.3}], width {width:.3} m",
        d(first),
        d(last)
    );
    assert!((0.09..=0.11).contains(&width), "width {width}");
    assert!(d(first) < -0.04 && d(last) > 0.04);
}

#[test]
fn fig9_distribution_is_about_38_percent_stable() {
    let scene = fig9();
    let spec = fig9_spec(uniform(1000, 7), Evaluate::PhiG);
    let result = run_sweep(&scene, &spec, 2, &no_progress).expect("sweeps");
    assert_eq!(result.samples.len(), 1000);
    for s in &result.samples {
        let (x1, x2) = (s.params[0].1, s.params[1].1);
        assert!((-0.2..0.2).contains(&x1), "{x1}");
        assert!((-0.2..=x1).contains(&x2), "{x2} > {x1}");
        assert_eq!(s.stable, s.phi_g.is_some_and(|p| p > 1e-7));
    }
    let stable = result.samples.iter().filter(|s| s.stable).count();
    assert_eq!(result.stable_fraction, stable as f64 / 1000.0);
    // The line of action of the finger's sliding force, through (0.03, 0.1) with slope μ_e,
    // meets the table at x = 0: llf holds exactly while the corners straddle it. Under this
    // distribution that has probability ½·ln 2 ≈ 34.7 % (the spec's "about 38 %" is 2.2 σ
    // above it for 1,000 samples).
    for s in &result.samples {
        let (x1, x2) = (s.params[0].1, s.params[1].1);
        assert_eq!(s.stable, x2 < 0.0 && 0.0 < x1, "({x1}, {x2}): {s:?}");
    }
    let exact = 0.5 * std::f64::consts::LN_2;
    let sigma = (exact * (1.0 - exact) / 1000.0).sqrt();
    assert!((result.stable_fraction - exact).abs() < 4.0 * sigma);
    println!(
        "Fig. 9 sweep, seed 7: stable fraction {}",
        result.stable_fraction
    );
    assert!(
        (0.30..=0.46).contains(&result.stable_fraction),
        "{}",
        result.stable_fraction
    );
    for seed in [1, 2, 3] {
        let other = run_sweep(
            &scene,
            &fig9_spec(uniform(1000, seed), Evaluate::PhiG),
            2,
            &no_progress,
        )
        .expect("sweeps");
        println!("seed {seed}: stable fraction {}", other.stable_fraction);
        assert!((0.30..=0.46).contains(&other.stable_fraction));
    }
    // The nominal scene is the one given, at (0.05, −0.05).
    assert_eq!(
        result.nominal.params,
        vec![(param("env0.x"), 0.05), (param("env1.x"), -0.05)]
    );
    assert_close(
        result.nominal.phi_g.expect("F-feasible"),
        0.283010,
        TOL,
        "nominal",
    );
}

#[test]
fn same_seed_is_bit_identical_for_any_thread_count() {
    let scene = fig9();
    let spec = fig9_spec(uniform(300, 11), Evaluate::PhiG);
    let one = run_sweep(&scene, &spec, 1, &no_progress).expect("sweeps");
    let two = run_sweep(&scene, &spec, 2, &no_progress).expect("sweeps");
    let five = run_sweep(&scene, &spec, 5, &no_progress).expect("sweeps");
    for other in [&two, &five] {
        assert_eq!(one.samples.len(), other.samples.len());
        for (a, b) in one.samples.iter().zip(&other.samples) {
            let bits = |r: &sg_mechanics::sweep::SampleResult| {
                (
                    r.params
                        .iter()
                        .map(|(_, v)| v.to_bits())
                        .collect::<Vec<_>>(),
                    r.phi_g.map(f64::to_bits),
                    r.stable,
                )
            };
            assert_eq!(bits(a), bits(b));
        }
        assert_eq!(one, *other);
    }
    // Zero threads count as one.
    assert_eq!(
        run_sweep(&scene, &spec, 0, &no_progress).expect("sweeps"),
        one
    );
    // The samples are those of `sample_values`.
    let values = sample_values(&scene, &spec).expect("valid spec");
    for (v, s) in values.iter().zip(&one.samples) {
        assert_eq!(v[0], s.params[0].1);
        assert_eq!(v[1], s.params[1].1);
    }
}

#[test]
fn a_different_seed_gives_different_samples() {
    let scene = fig9();
    let a = sample_values(&scene, &fig9_spec(uniform(100, 7), Evaluate::PhiG)).expect("valid");
    let b = sample_values(&scene, &fig9_spec(uniform(100, 8), Evaluate::PhiG)).expect("valid");
    assert_eq!(a.len(), 100);
    assert!(a.iter().zip(&b).all(|(x, y)| x != y));
    let again = sample_values(&scene, &fig9_spec(uniform(100, 7), Evaluate::PhiG)).expect("valid");
    assert_eq!(a, again);
}

#[test]
fn progress_is_reported_up_to_the_total() {
    let scene = fig9();
    let spec = fig9_spec(uniform(100, 7), Evaluate::PhiG);
    let calls = Mutex::new(Vec::new());
    let progress = |done: usize, total: usize| {
        calls.lock().expect("not poisoned").push((done, total));
    };
    run_sweep(&scene, &spec, 2, &progress).expect("sweeps");
    let calls = calls.into_inner().expect("not poisoned");
    assert_eq!(calls.first(), Some(&(0, 100)));
    assert_eq!(calls.last(), Some(&(100, 100)));
    assert!(calls.windows(2).all(|w| w[0].0 < w[1].0), "{calls:?}");
}

#[test]
fn grid_respects_the_upper_bound() {
    let scene = fig9();
    let spec = fig9_spec(Sampling::Grid { per_axis: 5 }, Evaluate::PhiG);
    let values = sample_values(&scene, &spec).expect("valid");
    assert_eq!(values.len(), 25);
    let x1: Vec<f64> = values.iter().step_by(5).map(|v| v[0]).collect();
    assert_eq!(x1.first(), Some(&-0.2));
    assert_eq!(x1.last(), Some(&0.2));
    for row in values.chunks(5) {
        assert!(
            row.iter().all(|v| v[0] == row[0][0]),
            "first range varies slowest"
        );
        assert_eq!(row[0][1], -0.2);
        assert_eq!(row[4][1], row[0][0], "the last point is the bound");
        assert!(row.windows(2).all(|w| w[0][1] <= w[1][1]));
    }
    // A constant bound gives the plain Cartesian grid.
    let mut plain = spec.clone();
    plain.ranges[1].high = UpperBound::Value(0.2);
    let values = sample_values(&scene, &plain).expect("valid");
    assert_eq!(values[0], vec![-0.2, -0.2]);
    assert_eq!(values[24], vec![0.2, 0.2]);
    assert_eq!(values[1][1], -0.1);
}

#[test]
fn psi_with_the_nominal_hfvc() {
    let scene = fig9();
    let spec = fig9_spec(uniform(200, 7), Evaluate::PsiWithNominalHfvc);
    let nominal = evaluate_sample(&scene, &spec, &[0.05, -0.05]).expect("evaluates");
    let psi = nominal.psi.expect("solved under its own HFVC");
    let phi = nominal.phi_g.expect("F-feasible");
    println!("nominal: Φ_g {phi:.6}, Ψ {psi:.6}");
    assert!(psi <= phi + 1e-12, "Ψ {psi} > Φ_g {phi}");
    assert!(nominal.stable);
    let planned = stamp_mode(&scene, &spec.mode, &PlannerSettings::default()).expect("plans");
    let (_, solution) = planned.selected_solution().expect("llf is solved");
    assert_close(psi, solution.psi, 1e-12, "Ψ of stamp_mode");
    assert_close(phi, solution.phi_g, 1e-12, "Φ_g of stamp_mode");

    let result = run_sweep(&scene, &spec, 2, &no_progress).expect("sweeps");
    assert_eq!(result.nominal.psi, nominal.psi);
    assert_eq!(
        result.nominal_hfvc.as_ref(),
        Some(&solution.hfvc),
        "the HFVC planned on the nominal scene"
    );
    for s in &result.samples {
        assert_eq!(s.stable, s.psi.is_some_and(|p| p > 1e-7));
        if let Some(p) = s.psi {
            assert!(p <= s.phi_g.expect("solved modes have Φ_g") + 1e-12);
        }
        // A given HFVC can only lose stability compared with Φ_g alone.
        if s.stable {
            assert!(s.phi_g.is_some_and(|p| p > 1e-7));
        }
    }
    let phi_only = run_sweep(
        &scene,
        &fig9_spec(uniform(200, 7), Evaluate::PhiG),
        2,
        &no_progress,
    )
    .expect("sweeps");
    println!(
        "200 samples: stable {} with the nominal HFVC, {} by Φ_g alone",
        result.stable_fraction, phi_only.stable_fraction
    );
    assert!(result.stable_fraction <= phi_only.stable_fraction);
}

#[test]
fn psi_needs_a_goal() {
    let mut scene = fig9();
    scene.goal = None;
    let spec = fig9_spec(uniform(10, 7), Evaluate::PsiWithNominalHfvc);
    let err = run_sweep(&scene, &spec, 1, &no_progress).expect_err("no goal, no HFVC");
    assert!(
        matches!(
            err,
            SweepError::NoNominalHfvc {
                reason: "no_goal",
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn bad_specs_are_typed_errors() {
    let scene = fig9();
    let base = fig9_spec(uniform(10, 7), Evaluate::PhiG);
    let run = |spec: &SweepSpec| run_sweep(&scene, spec, 1, &no_progress).expect_err("rejected");

    let mut spec = base.clone();
    spec.ranges[0].parameter = param("env9.x");
    let err = run(&spec);
    assert!(matches!(err, SweepError::Parameter(_)), "{err}");
    assert!(err.to_string().contains("env9.x"), "{err}");

    let mut spec = base.clone();
    spec.ranges[0] = Range::new(param("env0.x"), 0.2, -0.2);
    assert!(matches!(run(&spec), SweepError::EmptyRange { .. }));
    spec.ranges[0] = Range::new(param("env0.x"), 0.1, 0.1);
    assert!(matches!(run(&spec), SweepError::EmptyRange { .. }));
    spec.ranges[0] = Range::new(param("env0.x"), f64::NAN, 0.1);
    assert!(matches!(run(&spec), SweepError::EmptyRange { .. }));

    let mut spec = base.clone();
    spec.ranges.swap(0, 1);
    assert!(matches!(run(&spec), SweepError::BoundOrder { .. }));

    let mut spec = base.clone();
    spec.ranges[1].low = -0.1;
    let err = run(&spec);
    assert!(matches!(err, SweepError::BoundBelowLow { .. }), "{err}");

    // A bound that is not varied is its scene value (env0.x = 0.05).
    let mut spec = base.clone();
    spec.ranges.remove(0);
    let values = sample_values(&scene, &spec).expect("valid");
    assert!(values.iter().all(|v| (-0.2..=0.05).contains(&v[0])));
    spec.ranges[0].low = 0.06;
    assert!(matches!(run(&spec), SweepError::EmptyRange { .. }));

    let mut spec = base.clone();
    spec.ranges[1] = Range::new(param("env0.x"), -0.2, 0.2);
    assert!(matches!(run(&spec), SweepError::Duplicate(_)));

    let mut spec = base.clone();
    spec.ranges = vec![Range::new(param("hand0.mu"), -0.5, 1.0)];
    assert!(matches!(run(&spec), SweepError::Parameter(_)));

    let mut spec = base.clone();
    spec.ties.push(Tie {
        parameter: param("hand0.x"),
        leader: param("hand0.y"),
        offset: 0.0,
    });
    assert!(matches!(run(&spec), SweepError::TieLeader { .. }));

    let mut spec = base.clone();
    spec.ranges.clear();
    assert!(matches!(run(&spec), SweepError::NoRanges));

    let mut spec = base.clone();
    spec.sampling = uniform(0, 7);
    assert!(matches!(run(&spec), SweepError::TooFewSamples(_)));
    spec.sampling = Sampling::Grid { per_axis: 1 };
    assert!(matches!(run(&spec), SweepError::TooFewSamples(_)));
    spec.sampling = Sampling::Grid { per_axis: 10_000 };
    assert!(matches!(run(&spec), SweepError::TooManySamples));

    let mut spec = base.clone();
    spec.mode = "llff".parse().expect("letters");
    assert!(matches!(run(&spec), SweepError::ModeLength(_)));

    let err = evaluate_sample(&scene, &base, &[0.05]).expect_err("two values expected");
    assert!(matches!(
        err,
        SweepError::ValueCount {
            expected: 2,
            got: 1
        }
    ));
}
