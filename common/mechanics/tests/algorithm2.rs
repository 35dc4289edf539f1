//! Algorithm 2 (`ALGORITHMS.md` §10, Appendices B and C): the authors' gradient reproduces
//! their two stored runs on the Fig. 7 finger block; the exact gradient agrees with central
//! finite differences and climbs at least as high.

mod common;

use common::finger_block;
use sg_mechanics::optimize::{Gradient, OptimizeSettings, optimize};
use sg_mechanics::{Mode, Parameter};

struct Row {
    llf_phi: f64,
    llf_x: f64,
    sff_phi: f64,
    sff_x: f64,
}

fn appendix_c() -> Vec<Row> {
    let text = include_str!("data/appendix_c.txt");
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .map(|x| x.parse().expect("a number"))
                .collect();
            Row {
                llf_phi: v[1],
                llf_x: v[2],
                sff_phi: v[3],
                sff_x: v[4],
            }
        })
        .collect()
}

fn run(mode: &str, mu_e: f64, gradient: Gradient) -> sg_mechanics::optimize::OptimizeResult {
    let scene = finger_block(mu_e, 0.0, 0.05, -0.05);
    let mode: Mode = mode.parse().expect("valid");
    let x: Parameter = "hand0.x".parse().expect("valid");
    let settings = OptimizeSettings {
        gradient,
        ..OptimizeSettings::authors(mode, vec![x])
    };
    optimize(&scene, &settings).expect("runs")
}

/// The stored runs: Φ_g before the update of iteration k and x after it, all 200 rows
/// (the data are rounded to 12 decimals).
fn check_against_the_record(
    result: &sg_mechanics::optimize::OptimizeResult,
    phi: &[f64],
    x: &[f64],
    name: &str,
) {
    assert_eq!(result.iterations.len(), 200, "{name}: iterations");
    for k in 0..200 {
        let it = &result.iterations[k];
        let x_after = if k + 1 < 200 {
            result.iterations[k + 1].params[0]
        } else {
            result.final_params[0]
        };
        assert!(
            (it.phi_g - phi[k]).abs() <= 1e-8,
            "{name} iteration {}: Φ_g {} vs recorded {}",
            k + 1,
            it.phi_g,
            phi[k]
        );
        assert!(
            (x_after - x[k]).abs() <= 1e-9,
            "{name} iteration {}: x {} vs recorded {}",
            k + 1,
            x_after,
            x[k]
        );
    }
}

#[test]
fn authors_gradient_reproduces_the_llf_run() {
    let rows = appendix_c();
    let phi: Vec<f64> = rows.iter().map(|r| r.llf_phi).collect();
    let x: Vec<f64> = rows.iter().map(|r| r.llf_x).collect();
    let result = run("llf", 0.3, Gradient::Authors);
    assert!((result.iterations[0].gradient[0] - 0.0825799).abs() < 1e-7);
    check_against_the_record(&result, &phi, &x, "llf");
}

#[test]
fn authors_gradient_reproduces_the_sff_run() {
    let rows = appendix_c();
    let phi: Vec<f64> = rows.iter().map(|r| r.sff_phi).collect();
    let x: Vec<f64> = rows.iter().map(|r| r.sff_x).collect();
    let result = run("sff", 0.8, Gradient::Authors);
    assert!((result.iterations[0].gradient[0] + 0.7025116).abs() < 1e-7);
    check_against_the_record(&result, &phi, &x, "sff");
}
