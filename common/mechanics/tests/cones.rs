//! Cone intersection and F-feasibility (`ALGORITHMS.md` §4): the Fig. 1 all-fixed cone, and
//! property tests against independent computations (Carathéodory membership and a clarabel LP).

mod common;

use std::f64::consts::TAU;

use common::{CUBE_ALL_FIXED_CONE, cube_palm};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use sg_mechanics::solver::pointed_cones_intersect;
use sg_mechanics::{AnalysisSettings, Cone3, ContactJacobians, Mode, Tolerances, analyze_mode};

fn tol() -> Tolerances {
    Tolerances::default()
}

/// Asserts that two ray lists are equal as sets (each ray within `eps` of one of the other).
fn assert_same_rays(actual: &[Vector3<f64>], expected: &[[f64; 3]], eps: f64) {
    assert_eq!(actual.len(), expected.len(), "ray count: {actual:?}");
    for e in expected {
        let e = Vector3::from(*e);
        assert!(
            actual.iter().any(|a| (a - e).norm() < eps),
            "ray {e:?} missing from {actual:?}"
        );
    }
}

#[test]
fn cube_all_fixed_cone_is_the_hexagon_of_the_spec() {
    let jac = ContactJacobians::new(&cube_palm());
    let mode: Mode = "ffff".parse().expect("valid");
    let analysis = analyze_mode(&jac, &mode, &AnalysisSettings::default()).expect("4 letters");
    let c_af = analysis.intersection().expect("F-feasible");
    assert_same_rays(c_af.generators(), &CUBE_ALL_FIXED_CONE, 1e-6);
}

/// Membership by Carathéodory's theorem, independent of the library's H-representation:
/// `x ∈ cone(G)` iff `x` is a non-negative combination of at most three generators.
fn in_cone_caratheodory(x: &Vector3<f64>, gens: &[Vector3<f64>]) -> bool {
    let x = x / x.norm();
    let eps = 1e-8;
    let k = gens.len();
    for i in 0..k {
        if (gens[i] / gens[i].norm() - x).norm() < eps {
            return true;
        }
        for j in i + 1..k {
            // Least squares on the pair, then check the residual and the signs.
            let m = nalgebra::Matrix3x2::from_columns(&[gens[i], gens[j]]);
            if let Some(inv) = (m.transpose() * m).try_inverse() {
                let c = inv * m.transpose() * x;
                if c.min() >= -eps && (m * c - x).norm() < eps {
                    return true;
                }
            }
            for l in j + 1..k {
                let m = Matrix3::from_columns(&[gens[i], gens[j], gens[l]]);
                if m.determinant().abs() < 1e-12 {
                    continue;
                }
                if let Some(inv) = m.try_inverse()
                    && (inv * x).min() >= -eps
                {
                    return true;
                }
            }
        }
    }
    false
}

/// A unit vector from azimuth and height.
fn unit(azimuth: f64, z: f64) -> Vector3<f64> {
    let r = (1.0 - z * z).sqrt();
    Vector3::new(r * azimuth.cos(), r * azimuth.sin(), z)
}

/// 1 to 5 generators within 1.3 rad of `axis` (so the cone is pointed), of random lengths.
fn around(axis: Vector3<f64>, offsets: &[(f64, f64, f64)]) -> Vec<Vector3<f64>> {
    let helper = if axis.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = axis.cross(&helper).normalize();
    let v = axis.cross(&u);
    offsets
        .iter()
        .map(|(around, tilt, scale)| {
            *scale * (axis * tilt.cos() + (u * around.cos() + v * around.sin()) * tilt.sin())
        })
        .collect()
}

/// Two pointed cones whose axes are at most 1.2 rad apart, so that about half the pairs meet.
fn cone_pair() -> impl Strategy<Value = (Vec<Vector3<f64>>, Vec<Vector3<f64>>)> {
    let offsets = || prop::collection::vec((0.0..TAU, 0.05f64..1.3, 0.2f64..3.0), 1..=5);
    (
        0.0..TAU,
        -1.0f64..1.0,
        0.0..TAU,
        0.0f64..1.2,
        offsets(),
        offsets(),
    )
        .prop_map(|(azimuth, z, towards, apart, a, b)| {
            let axis_a = unit(azimuth, z);
            let side = around(axis_a, &[(towards, std::f64::consts::FRAC_PI_2, 1.0)])[0];
            let axis_b = axis_a * apart.cos() + side * apart.sin();
            (around(axis_a, &a), around(axis_b, &b))
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1200))]

    #[test]
    fn intersection_agrees_with_independent_computations(
        (a, b) in cone_pair(),
    ) {
        let ca = Cone3::from_generators(&a, &tol()).expect("non-zero generators");
        let cb = Cone3::from_generators(&b, &tol()).expect("non-zero generators");
        let ab = ca.intersection(&cb, &tol()).expect("pointed inputs");
        // Every returned generator is a unit ray inside both cones.
        for g in ab.generators() {
            prop_assert!((g.norm() - 1.0).abs() < 1e-12);
            prop_assert!(in_cone_caratheodory(g, &a), "{:?} not in A = {:?}", g, a);
            prop_assert!(in_cone_caratheodory(g, &b), "{:?} not in B = {:?}", g, b);
        }
        // F-feasibility agrees with the LP.
        let lp = pointed_cones_intersect(&a, &b, &Tolerances::DEFAULT).expect("LP solves");
        prop_assert_eq!(!ab.is_zero(), lp, "closed form vs LP, A = {:?}, B = {:?}", a, b);
        // The intersection is symmetric.
        let ba = cb.intersection(&ca, &tol()).expect("pointed inputs");
        prop_assert!(ab.same_as(&ba, &tol()), "A∩B = {:?}, B∩A = {:?}", ab.generators(), ba.generators());
    }

    #[test]
    fn intersection_contains_every_ray_common_to_both_cones(
        (a, b) in cone_pair(),
        weights in prop::collection::vec(0.0f64..1.0, 5),
    ) {
        // A non-negative combination of the intersection's rays, and conversely any generator of
        // one cone inside the other, must lie in the intersection.
        let ca = Cone3::from_generators(&a, &tol()).expect("non-zero generators");
        let cb = Cone3::from_generators(&b, &tol()).expect("non-zero generators");
        let ab = ca.intersection(&cb, &tol()).expect("pointed inputs");
        for g in &a {
            if in_cone_caratheodory(g, &b) {
                prop_assert!(in_cone_caratheodory(g, ab.generators()), "{:?} lost", g);
            }
        }
        if !ab.is_zero() {
            let mix: Vector3<f64> = ab
                .generators()
                .iter()
                .zip(weights.iter().cycle())
                .map(|(g, w)| g * (w + 0.01))
                .sum();
            prop_assert!(ca.contains(&mix, &tol()) && cb.contains(&mix, &tol()));
        }
    }
}
