//! The geometric stability margin Φ_g (paper eqs. (15)–(17); `ALGORITHMS.md` §5).
//!
//! σ(C_a, C_b) measures how deep the inside cone C_b (a mode's cone intersection) sits in the
//! outside cone C_a (its environment or hand cone): for every facet of C_a the largest distance
//! of an inside ray from it, minimized over the facets. Φ_g of a mode combines σ of both cones.

use nalgebra::Vector3;
use thiserror::Error;

use crate::cone::Cone3;
use crate::tolerances::Tolerances;

/// Which definition of Φ_g to use (§5.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum PhiGVariant {
    /// As the authors implemented it (default; reproduces the paper's numbers): σ of a
    /// full-dimensional cone is a **sine**, and the σ of a cone equal to the intersection is
    /// skipped.
    #[default]
    Authors,
    /// The paper's literal eqs. (15)–(17): arcsin for two-dimensional facets, and always the
    /// minimum over both cones.
    Paper,
}

/// How a σ value was obtained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SigmaKind {
    /// A full-dimensional outside cone; its facet spanned by these generators (indices into the
    /// outside cone's [`Cone3::generators`]) gave the minimum.
    Facet {
        /// The spanning generator pair.
        facet: (usize, usize),
    },
    /// A planar fan (two boundary rays, "one-dimensional facets"); this boundary generator gave
    /// the minimum angle.
    Boundary {
        /// Index into the outside cone's generators.
        generator: usize,
    },
    /// An outside cone with a single generator: σ = 0 by definition.
    SingleGenerator,
}

/// One σ(C_a, C_b) with the facet and inside ray that realize it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sigma {
    /// The margin: a sine (full-dimensional, authors' variant), an angle in radians (fans, and
    /// every case of the paper variant), or 0.
    pub value: f64,
    /// Which facet gave it.
    pub kind: SigmaKind,
    /// Index into the inside cone's generators of the ray that gave it (none for one generator).
    pub inside_ray: Option<usize>,
}

/// Φ_g of a mode, with the σ values that entered it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhiG {
    /// The margin.
    pub value: f64,
    /// σ(C_e, C_m), unless skipped because C_e equals C_m (authors' variant).
    pub env: Option<Sigma>,
    /// σ(C_h, C_m), unless skipped because C_h equals C_m (authors' variant).
    pub hand: Option<Sigma>,
}

/// Why σ or Φ_g is undefined.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum MarginError {
    /// The inside cone is {0}: the mode is not F-feasible, it has no margin.
    #[error("the mode's cone intersection is empty")]
    EmptyInside,
    /// The outside cone is a line or a half-plane: it has no boundary rays to measure from.
    #[error("the {which} cone is a line or a half-plane, so it has no stability margin")]
    FanNotPointed {
        /// "environment" or "hand".
        which: &'static str,
    },
    /// The outside cone is all of R³: it has no facets.
    #[error("the {which} cone is the whole wrench space, so it has no facets")]
    NoFacets {
        /// "environment" or "hand".
        which: &'static str,
    },
}

/// Index and value of the first maximum (the authors' tie rule: the first maximizer wins).
fn first_max(values: impl Iterator<Item = f64>) -> Option<(usize, f64)> {
    values.enumerate().fold(None, |best, (i, v)| match best {
        Some((_, b)) if v <= b => best,
        _ => Some((i, v)),
    })
}

/// σ(C_a, C_b) of §5.1 for the outside cone `outside` and inside cone `inside`.
///
/// * full-dimensional `outside`: `min over facets F of max over inside rays e of n_F·e`
///   (a sine; arcsin of it in the paper variant); a facet replaces the best only if strictly
///   smaller;
/// * a planar fan with boundary rays g₁, g₂ (two generators, or more in one plane): the smaller
///   of the largest angles of inside rays from g₁ and from g₂, ties to g₂;
/// * one generator: 0.
///
/// The authors' code aborts on fans of more than two generators and on facets holding three
/// generators; here both are handled by using the fan's boundary rays and distinct facets.
///
/// # Errors
/// [`MarginError`] when the inside cone is empty or `outside` has no boundary to measure from.
pub fn sigma(
    outside: &Cone3,
    inside: &Cone3,
    variant: PhiGVariant,
    which: &'static str,
) -> Result<Sigma, MarginError> {
    let inside_rays = inside.generators();
    if inside_rays.is_empty() {
        return Err(MarginError::EmptyInside);
    }
    let generators = outside.generators();
    match outside.rank() {
        3 => {
            let mut best: Option<Sigma> = None;
            for h in outside.half_spaces() {
                let Some(facet) = h.spanned_by else { continue };
                let Some((ray, depth)) = first_max(inside_rays.iter().map(|e| h.normal.dot(e)))
                else {
                    continue;
                };
                if best.is_none_or(|b| depth < b.value) {
                    best = Some(Sigma {
                        value: depth,
                        kind: SigmaKind::Facet { facet },
                        inside_ray: Some(ray),
                    });
                }
            }
            let mut best = best.ok_or(MarginError::NoFacets { which })?;
            if variant == PhiGVariant::Paper {
                best.value = best.value.clamp(-1.0, 1.0).asin();
            }
            Ok(best)
        }
        2 => {
            if !outside.is_pointed() {
                return Err(MarginError::FanNotPointed { which });
            }
            let boundary: Vec<usize> = outside.extreme_indices().collect();
            let [i1, i2] = boundary[..] else {
                return Err(MarginError::FanNotPointed { which });
            };
            let (g1, g2) = (generators[i1], generators[i2]);
            let cross = g1.cross(&g2);
            let z = cross / cross.norm();
            let angle_from = |g: &Vector3<f64>, axis: Vector3<f64>| {
                first_max(
                    inside_rays
                        .iter()
                        .map(|e| g.cross(e).dot(&axis).atan2(g.dot(e)).abs()),
                )
            };
            let (ray1, alpha1) = angle_from(&g1, z).ok_or(MarginError::EmptyInside)?;
            let (ray2, alpha2) = angle_from(&g2, -z).ok_or(MarginError::EmptyInside)?;
            Ok(if alpha1 < alpha2 {
                Sigma {
                    value: alpha1,
                    kind: SigmaKind::Boundary { generator: i1 },
                    inside_ray: Some(ray1),
                }
            } else {
                Sigma {
                    value: alpha2,
                    kind: SigmaKind::Boundary { generator: i2 },
                    inside_ray: Some(ray2),
                }
            })
        }
        _ => {
            if !outside.is_pointed() {
                return Err(MarginError::FanNotPointed { which });
            }
            Ok(Sigma {
                value: 0.0,
                kind: SigmaKind::SingleGenerator,
                inside_ray: None,
            })
        }
    }
}

/// Φ_g of a mode from its environment cone, hand cone and their intersection (§5.2):
///
/// ```text
/// Authors: same(C_e, C_m) -> σ(C_h, C_m)
///          same(C_h, C_m) -> σ(C_e, C_m)
///          otherwise      -> min(σ(C_e, C_m), σ(C_h, C_m))
/// Paper:   min(σ(C_e, C_m), σ(C_h, C_m))                       (eq. (17))
/// ```
///
/// # Errors
/// [`MarginError`] from [`sigma`] for a σ that is needed.
pub fn phi_g(
    env: &Cone3,
    hand: &Cone3,
    intersection: &Cone3,
    variant: PhiGVariant,
    tolerances: &Tolerances,
) -> Result<PhiG, MarginError> {
    if intersection.is_zero() {
        return Err(MarginError::EmptyInside);
    }
    let env_sigma = || sigma(env, intersection, variant, "environment");
    let hand_sigma = || sigma(hand, intersection, variant, "hand");
    if variant == PhiGVariant::Authors {
        if env.same_as(intersection, tolerances) {
            let h = hand_sigma()?;
            return Ok(PhiG {
                value: h.value,
                env: None,
                hand: Some(h),
            });
        }
        if hand.same_as(intersection, tolerances) {
            let e = env_sigma()?;
            return Ok(PhiG {
                value: e.value,
                env: Some(e),
                hand: None,
            });
        }
    }
    let (e, h) = (env_sigma()?, hand_sigma()?);
    Ok(PhiG {
        value: if h.value < e.value { h.value } else { e.value },
        env: Some(e),
        hand: Some(h),
    })
}
