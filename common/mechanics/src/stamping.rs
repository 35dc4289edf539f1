//! Wrench stamping, second half: the force command that distinguishes the goal mode from every
//! competitor (`ALGORITHMS.md` §8; the paper's Procedure WrenchStamping, lines 16–24).
//!
//! The goal cone and the competitors' cones are projected onto the force-controlled subspace
//! (the first `n_af` rows of `R_a`). The force command must lie in the goal's projection and
//! outside every competitor's; Φ_c says how far it is from the nearest competitor.

use nalgebra::{Vector2, Vector3};
use thiserror::Error;

use crate::cone::Cone3;
use crate::hfvc::Hfvc;
use crate::tolerances::Tolerances;

/// No force command separates the goal from the competitors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("the goal mode is force-indistinguishable from a competitor")]
pub struct Indistinguishable;

/// The force part of the HFVC (§8.4).
#[derive(Debug, Clone, PartialEq)]
pub struct ForceCommand {
    /// Direction `a` of the action `w = −f_H` in the force-controlled coordinates.
    pub action: Vec<f64>,
    /// Φ_c: for `n_af = 2` an angle (rad) to the nearest competitor (halved with two or more
    /// competitors); for `n_af = 1` the authors' `|mean of signs|`; `+∞` without competitors.
    pub phi_c: f64,
    /// `η_af = −K·a` (N in the scaled force coordinates).
    pub eta_af: Vec<f64>,
}

/// `F_bᵀ g` for every generator: the projection onto the force-controlled subspace, with
/// `F_b = R_a⁻¹(:, 0..n_af)`.
fn project(hfvc: &Hfvc, cone: &Cone3) -> Vec<Vec<f64>> {
    cone.generators()
        .iter()
        .map(|g| {
            (0..hfvc.n_af)
                .map(|k| hfvc.r_a_inv.column(k).dot(g))
                .collect()
        })
        .collect()
}

/// The force command of §8.2–§8.4 for the goal cone under `hfvc`, given the competitors' cones
/// in enumeration order.
///
/// # Errors
/// [`Indistinguishable`] when no direction of the goal's projection avoids every competitor
/// (also for the degenerate cases the authors' code aborts on: a zero or non-pointed
/// projection, a single remaining ray).
pub fn force_command(
    hfvc: &Hfvc,
    goal: &Cone3,
    competitors: &[&Cone3],
    force_magnitude: f64,
    tolerances: &Tolerances,
) -> Result<ForceCommand, Indistinguishable> {
    let goal_projection = project(hfvc, goal);
    let competitor_projections: Vec<Vec<Vec<f64>>> =
        competitors.iter().map(|c| project(hfvc, c)).collect();
    let (action, phi_c) = match hfvc.n_af {
        1 => one_dimensional(&goal_projection, &competitor_projections)?,
        2 => two_dimensional(&goal_projection, &competitor_projections, tolerances)?,
        _ => return Err(Indistinguishable),
    };
    let eta_af = action.iter().map(|a| -force_magnitude * a).collect();
    Ok(ForceCommand {
        action,
        phi_c,
        eta_af,
    })
}

/// §8.2: one force direction.
fn one_dimensional(
    goal: &[Vec<f64>],
    competitors: &[Vec<Vec<f64>>],
) -> Result<(Vec<f64>, f64), Indistinguishable> {
    if goal.is_empty() || goal.iter().any(|p| p[0] == 0.0) {
        return Err(Indistinguishable);
    }
    let a = goal.iter().map(|p| p[0].signum()).sum::<f64>() / goal.len() as f64;
    if competitors.is_empty() {
        return Ok((vec![a], f64::INFINITY));
    }
    if competitors.iter().flatten().any(|q| q[0] * a > 0.0) {
        return Err(Indistinguishable);
    }
    Ok((vec![a], a.abs()))
}

fn unit2(p: &[f64]) -> Option<Vector2<f64>> {
    let v = Vector2::new(p[0], p[1]);
    let n = v.norm();
    (n > 0.0).then(|| v / n)
}

/// §8.3–§8.4: two force directions.
fn two_dimensional(
    goal: &[Vec<f64>],
    competitors: &[Vec<Vec<f64>>],
    tolerances: &Tolerances,
) -> Result<(Vec<f64>, f64), Indistinguishable> {
    let goal_units: Vec<Vector2<f64>> = goal
        .iter()
        .map(|p| unit2(p))
        .collect::<Option<_>>()
        .ok_or(Indistinguishable)?;
    if goal_units.is_empty() {
        return Err(Indistinguishable);
    }
    if competitors.is_empty() {
        let mean = goal_units.iter().sum::<Vector2<f64>>() / goal_units.len() as f64;
        return Ok((vec![mean.x, mean.y], f64::INFINITY));
    }
    let mut remaining = goal_units;
    for competitor in competitors {
        // Generators projecting to zero add nothing to the competitor's projected cone.
        let units: Vec<Vector2<f64>> = competitor.iter().filter_map(|p| unit2(p)).collect();
        if units.is_empty() {
            continue;
        }
        remaining = cone_difference_2d(&remaining, &units, tolerances)?;
        if remaining.is_empty() {
            return Err(Indistinguishable);
        }
    }
    let [first, second] = extreme_rays_2d(&remaining, tolerances).ok_or(Indistinguishable)?;
    let mut phi_c = first.dot(&second).clamp(-1.0, 1.0).acos();
    let action = if competitors.len() > 1 {
        phi_c /= 2.0;
        (first + second) / 2.0
    } else {
        // One competitor: the boundary ray farther from it.
        let mean: Vector2<f64> = competitors[0]
            .iter()
            .map(|p| Vector2::new(p[0], p[1]))
            .sum::<Vector2<f64>>()
            / competitors[0].len() as f64;
        let angle = |u: &Vector2<f64>| {
            let n = mean.norm();
            if n == 0.0 {
                0.0
            } else {
                (u.dot(&mean) / n).clamp(-1.0, 1.0).acos()
            }
        };
        if angle(&second) > angle(&first) {
            second
        } else {
            first
        }
    };
    Ok((vec![action.x, action.y], phi_c))
}

/// The two boundary rays of a pointed 2-D cone, ordered by angle; `None` for a single ray or a
/// cone that is not pointed. (The authors use "columns 1 and 2" of whatever order the
/// difference produced; sorting makes the result independent of generator order and is
/// identical whenever two generators remain, §12 item 8.)
fn extreme_rays_2d(rays: &[Vector2<f64>], tolerances: &Tolerances) -> Option<[Vector2<f64>; 2]> {
    let mean = rays.iter().sum::<Vector2<f64>>() / rays.len() as f64;
    let norm = mean.norm();
    if norm <= tolerances.pointed_mean {
        return None;
    }
    let x = mean / norm;
    let y = Vector2::new(-x.y, x.x);
    let angle = |u: &Vector2<f64>| u.dot(&y).atan2(u.dot(&x));
    let low = rays.iter().min_by(|a, b| angle(a).total_cmp(&angle(b)))?;
    let high = rays.iter().max_by(|a, b| angle(a).total_cmp(&angle(b)))?;
    if (low - high).norm() < tolerances.stamping_angle {
        None
    } else {
        Some([*low, *high])
    }
}

/// The authors' in-plane frame of §8.3 step 1: `x̂` = mean of the unit generators, `ŷ` from
/// `(x̂ × X) × x̂` with X = (1, 0, 0), or (0, 1, 0) if `x̂ ∥ X`. Neither is normalized.
fn reference_frame(
    r1: &[Vector2<f64>],
    tolerances: &Tolerances,
) -> Option<(Vector2<f64>, Vector2<f64>)> {
    let x = r1.iter().sum::<Vector2<f64>>() / r1.len() as f64;
    if x.norm() <= tolerances.pointed_mean {
        return None;
    }
    let x3 = Vector3::new(x.x, x.y, 0.0);
    let axis = if x3.cross(&Vector3::x()).norm() < tolerances.stamping_angle {
        Vector3::y()
    } else {
        Vector3::x()
    };
    let y3 = x3.cross(&axis).cross(&x3);
    Some((x, Vector2::new(y3.x, y3.y)))
}

/// `R1 ∖ R2` of two pointed 2-D cones given by unit generators, as the authors'
/// `coneIntersection2D` computes it (§8.3, "choose the larger piece if R2 splits R1").
///
/// # Errors
/// [`Indistinguishable`] if either cone is not pointed (the authors' code asserts).
pub fn cone_difference_2d(
    r1: &[Vector2<f64>],
    r2: &[Vector2<f64>],
    tolerances: &Tolerances,
) -> Result<Vec<Vector2<f64>>, Indistinguishable> {
    let tau = tolerances.stamping_angle;
    let (x, y) = reference_frame(r1, tolerances).ok_or(Indistinguishable)?;
    let mean2 = r2.iter().sum::<Vector2<f64>>() / r2.len() as f64;
    if mean2.norm() <= tolerances.pointed_mean {
        return Err(Indistinguishable);
    }
    let angle = |u: &Vector2<f64>| u.dot(&y).atan2(u.dot(&x));
    let alphas: Vec<f64> = r1.iter().map(angle).collect();
    let mut betas: Vec<f64> = r2.iter().map(angle).collect();
    let arg_min = |v: &[f64]| {
        (0..v.len())
            .min_by(|&i, &j| v[i].total_cmp(&v[j]))
            .unwrap_or(0)
    };
    let arg_max = |v: &[f64]| {
        (0..v.len())
            .max_by(|&i, &j| v[i].total_cmp(&v[j]))
            .unwrap_or(0)
    };
    let (i1, i2) = (arg_min(&alphas), arg_max(&alphas));
    let (a1, a2) = (alphas[i1], alphas[i2]);
    let (mut j1, mut j2) = (arg_min(&betas), arg_max(&betas));
    if betas[j2] - betas[j1] > std::f64::consts::PI {
        for b in &mut betas {
            if *b < 0.0 {
                *b += 2.0 * std::f64::consts::PI;
            }
        }
        j1 = arg_min(&betas);
        j2 = arg_max(&betas);
    }
    let (b1, b2) = (betas[j1], betas[j2]);
    let is_ray = a2 - a1 <= tau;
    let (r1min, r1max, r2min, r2max) = (r1[i1], r1[i2], r2[j1], r2[j2]);
    let whole = r1.to_vec();
    let whole_unless_ray = if is_ray { Vec::new() } else { whole.clone() };

    let difference = if b1 < a1 - tau {
        if b2 < a1 - tau {
            whole
        } else if b2 <= a1 + tau {
            whole_unless_ray
        } else if b2 < a2 - tau {
            vec![r2max, r1max]
        } else {
            Vec::new()
        }
    } else if b1 <= a1 + tau {
        if b2 < a1 + tau {
            whole_unless_ray
        } else if b2 < a2 - tau {
            vec![r2max, r1max]
        } else {
            Vec::new()
        }
    } else if b1 < a2 - tau {
        if b2 < a2 - tau {
            if b1 - a1 > a2 - b2 {
                vec![r1min, r2min]
            } else {
                vec![r2max, r1max]
            }
        } else {
            vec![r1min, r2min]
        }
    } else {
        // Touching above or disjoint above.
        whole
    };
    Ok(match difference.as_slice() {
        [p, q] if (p - q).norm() < tau => vec![*p],
        _ => difference,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(angle: f64) -> Vector2<f64> {
        Vector2::new(angle.cos(), angle.sin())
    }

    fn angles(rays: &[Vector2<f64>]) -> Vec<f64> {
        let mut a: Vec<f64> = rays.iter().map(|r| r.y.atan2(r.x)).collect();
        a.sort_by(f64::total_cmp);
        a
    }

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn disjoint_cones_leave_the_first_whole() {
        let d = cone_difference_2d(
            &[ray(0.0), ray(0.5)],
            &[ray(1.0), ray(1.5)],
            &Tolerances::DEFAULT,
        )
        .expect("pointed");
        assert!(close(&angles(&d), &[0.0, 0.5]));
    }

    #[test]
    fn an_overlapping_cone_cuts_off_its_side() {
        let d = cone_difference_2d(
            &[ray(0.0), ray(1.0)],
            &[ray(0.6), ray(1.5)],
            &Tolerances::DEFAULT,
        )
        .expect("pointed");
        assert!(close(&angles(&d), &[0.0, 0.6]));
        let d = cone_difference_2d(
            &[ray(0.0), ray(1.0)],
            &[ray(-0.5), ray(0.3)],
            &Tolerances::DEFAULT,
        )
        .expect("pointed");
        assert!(close(&angles(&d), &[0.3, 1.0]));
    }

    #[test]
    fn a_covering_cone_leaves_nothing() {
        let d = cone_difference_2d(
            &[ray(0.2), ray(0.4)],
            &[ray(0.0), ray(1.0)],
            &Tolerances::DEFAULT,
        )
        .expect("pointed");
        assert!(d.is_empty());
    }

    #[test]
    fn a_cone_strictly_inside_leaves_the_larger_piece() {
        let d = cone_difference_2d(
            &[ray(0.0), ray(1.0)],
            &[ray(0.6), ray(0.8)],
            &Tolerances::DEFAULT,
        )
        .expect("pointed");
        assert!(close(&angles(&d), &[0.0, 0.6]));
        let d = cone_difference_2d(
            &[ray(0.0), ray(1.0)],
            &[ray(0.1), ray(0.3)],
            &Tolerances::DEFAULT,
        )
        .expect("pointed");
        assert!(close(&angles(&d), &[0.3, 1.0]));
    }

    #[test]
    fn touching_cones_do_not_cut() {
        let d = cone_difference_2d(
            &[ray(0.0), ray(1.0)],
            &[ray(1.0), ray(1.4)],
            &Tolerances::DEFAULT,
        )
        .expect("pointed");
        assert!(close(&angles(&d), &[0.0, 1.0]));
        let d = cone_difference_2d(
            &[ray(0.0), ray(1.0)],
            &[ray(-0.4), ray(0.0)],
            &Tolerances::DEFAULT,
        )
        .expect("pointed");
        assert!(close(&angles(&d), &[0.0, 1.0]));
    }
}
