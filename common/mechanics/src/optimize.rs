//! Algorithm 2: contact-geometry optimization by gradient ascent of Φ_g (`ALGORITHMS.md` §10,
//! Appendix B; the paper's §V-B and Figs. 7–8).
//!
//! Every iteration finds the bottleneck of Φ_g — the facet of the environment or hand cone and
//! the inside ray of the mode's cone `C_m` that realize it — and differentiates Φ_g with respect
//! to the chosen parameters while that structure stays fixed. Two gradients:
//!
//! * [`Gradient::Authors`]: the authors' approximate gradient (§10.2): un-normalized cross
//!   products inside arcsin/arccos, the scaling by L and the normalization of the screws
//!   ignored. It reproduces their recorded runs (Appendix C).
//! * [`Gradient::Exact`]: the true derivative of the computed Φ_g, by forward-mode dual numbers
//!   through the same formula (normalized screws, normalized cross products, the L scaling).

#![allow(non_snake_case)]

use nalgebra::{Vector2, Vector3};
use sg_geometry::{contact_screw, cross2};
use thiserror::Error;

use crate::analysis::{AnalysisSettings, wrenches};
use crate::cone::{Cone3, ConeError};
use crate::dual::{self, D3, Dual};
use crate::jacobian::{ContactJacobians, Generator, ModeLengthError, edge_directions};
use crate::margin::{MarginError, PhiGVariant, SigmaKind, phi_g};
use crate::mode::Mode;
use crate::params::{Body, Parameter, ParameterError, Quantity};
use crate::scene::{Contact, Scene};
use crate::tolerances::Tolerances;

/// Which gradient to ascend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Gradient {
    /// The authors' approximate gradient (§10.2); positions only.
    #[default]
    Authors,
    /// The exact derivative of Φ_g (Appendix B's formulas, completed by the chain rule).
    Exact,
}

/// How the step δ evolves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StepPolicy {
    /// δ stays fixed (the authors' runs). On the non-smooth plateau of a max–min margin this
    /// zig-zags across the kink.
    #[default]
    Fixed,
    /// A step that lowers Φ_g is taken back and retried from the previous point with half the
    /// step: the ascent then settles on the kink instead of bouncing around it.
    Backtracking,
}

/// Stop early when the best Φ_g has not improved by more than `tolerance` over `window`
/// iterations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plateau {
    /// Iterations without improvement.
    pub window: usize,
    /// Smallest improvement that counts.
    pub tolerance: f64,
}

/// Settings of Algorithm 2.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeSettings {
    /// The goal mode whose Φ_g is maximized.
    pub mode: Mode,
    /// The parameters to update (the authors' run: `hand0.x` only).
    pub parameters: Vec<Parameter>,
    /// Which gradient.
    pub gradient: Gradient,
    /// Step δ of `X ← X + δ·∇Φ_g` (default 0.002).
    pub step: f64,
    /// How δ evolves (default fixed).
    pub step_policy: StepPolicy,
    /// Iteration limit (default 200).
    pub iterations: usize,
    /// Optional early stop.
    pub plateau: Option<Plateau>,
    /// Cones, Φ_g variant and tolerances.
    pub analysis: AnalysisSettings,
}

impl OptimizeSettings {
    /// The authors' settings for `mode` and `parameters`: their gradient, δ = 0.002, 200
    /// iterations, no early stop.
    pub fn authors(mode: Mode, parameters: Vec<Parameter>) -> Self {
        Self {
            mode,
            parameters,
            gradient: Gradient::Authors,
            step: 0.002,
            step_policy: StepPolicy::Fixed,
            iterations: 200,
            plateau: None,
            analysis: AnalysisSettings::default(),
        }
    }
}

/// Why Algorithm 2 could not go on.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum OptimizeError {
    /// A parameter does not exist, or an update made its value invalid.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// The mode does not fit the scene.
    #[error(transparent)]
    ModeLength(#[from] ModeLengthError),
    /// A cone could not be built.
    #[error(transparent)]
    Cone(#[from] ConeError),
    /// Φ_g is undefined for the mode.
    #[error(transparent)]
    Margin(#[from] MarginError),
    /// The bottleneck ray could not be traced back to generators (§10.2 step 4).
    #[error("the bottleneck ray lies on no generator pair of the {0} cone")]
    BackTrack(&'static str),
    /// The authors' gradient covers contact positions only.
    #[error("the authors' gradient has no derivative for {0}; use the exact gradient")]
    Unsupported(String),
    /// Settings out of range.
    #[error("invalid settings: {0}")]
    Settings(String),
}

/// Why the iteration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// All iterations ran.
    IterationLimit,
    /// The plateau rule fired.
    Plateau,
    /// `C_m = {0}`: the mode lost force balance (§10.2 step 2).
    ForceBalanceLost,
}

/// One iteration: the parameters before its update, Φ_g there and the gradient used.
#[derive(Debug, Clone, PartialEq)]
pub struct Iteration {
    /// 0-based iteration number.
    pub i: usize,
    /// Parameter values (in settings order) at which Φ_g was evaluated.
    pub params: Vec<f64>,
    /// Φ_g there.
    pub phi_g: f64,
    /// ∂Φ_g/∂parameter (in settings order).
    pub gradient: Vec<f64>,
}

/// The trace of Algorithm 2.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeResult {
    /// Every evaluated iteration.
    pub iterations: Vec<Iteration>,
    /// Parameter values after the last update.
    pub final_params: Vec<f64>,
    /// Index into `iterations` of the largest Φ_g (first on ties).
    pub best: usize,
    /// Why it stopped.
    pub stop: StopReason,
}

/// Which generator of which outside cone (index into that cone's generators).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct ConeGenerator {
    body: Body,
    index: usize,
}

/// The bottleneck facet: one generator (a 1-D facet of a planar fan) or two (a 2-D facet).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Facet {
    OneD(ConeGenerator),
    TwoD(ConeGenerator, ConeGenerator),
}

/// Where the bottleneck inside ray E* comes from (§10.2 step 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum InsideRay {
    /// E* is a generator.
    Vertex(ConeGenerator),
    /// E* lies on the plane of two environment generators and of two hand generators.
    Planes([ConeGenerator; 4]),
}

/// The structure of Φ_g at one geometry.
struct Bottleneck {
    phi_g: f64,
    /// `None` when the outside cone has one generator (Φ_g = 0 by definition: no gradient).
    facet: Option<Facet>,
    inside: Option<InsideRay>,
    /// E* as computed.
    e_star: Vector3<f64>,
    env: Cone3,
    hand: Cone3,
    env_generators: Vec<Generator>,
    hand_generators: Vec<Generator>,
}

impl Bottleneck {
    fn cone(&self, body: Body) -> &Cone3 {
        match body {
            Body::Env => &self.env,
            Body::Hand => &self.hand,
        }
    }

    fn unit(&self, g: ConeGenerator) -> Vector3<f64> {
        self.cone(g.body).generators()[g.index]
    }

    /// The friction edge a cone generator came from: its contact's index and data, whether it
    /// is the left edge, and the edge's unit direction (world frame for the environment, hand
    /// frame for the hand).
    fn edge<'s>(&self, scene: &'s Scene, g: ConeGenerator) -> Edge<'s> {
        let list = match g.body {
            Body::Env => &self.env_generators,
            Body::Hand => &self.hand_generators,
        };
        let row = list[self.cone(g.body).sources()[g.index]].row;
        let index = row / 2;
        let contact = match g.body {
            Body::Env => &scene.env_contacts_in_world[index],
            Body::Hand => &scene.hand_contacts_in_hand[index],
        };
        let left = row.is_multiple_of(2);
        let (e_left, e_right) = edge_directions(contact);
        Edge {
            index,
            contact,
            left,
            direction: if left { e_left } else { e_right },
        }
    }
}

/// See [`Bottleneck::edge`].
struct Edge<'s> {
    index: usize,
    contact: &'s Contact,
    left: bool,
    direction: Vector2<f64>,
}

/// Φ_g of `mode` in `scene` and the bottleneck that realizes it (§10.2 steps 1–4). `Ok(None)`
/// when `C_m = {0}`.
fn bottleneck(
    scene: &Scene,
    mode: &Mode,
    settings: &AnalysisSettings,
) -> Result<Option<Bottleneck>, OptimizeError> {
    let tol = &settings.tolerances;
    let jac = ContactJacobians::new(scene);
    let rows = jac.mode_rows(mode)?;
    let env = Cone3::from_generators(&wrenches(&rows.env_generators), tol)?;
    let hand = Cone3::from_generators(&wrenches(&rows.hand_generators), tol)?;
    let inter = env.intersection(&hand, tol)?;
    if inter.is_zero() {
        return Ok(None);
    }
    let margin = phi_g(&env, &hand, &inter, settings.phi_g, tol)?;
    // The bottleneck cone: the one whose σ is Φ_g (ties to the environment, §5.2).
    let (body, sigma) = match (margin.env, margin.hand) {
        (Some(e), Some(h)) if h.value < e.value => (Body::Hand, h),
        (Some(e), _) => (Body::Env, e),
        (None, Some(h)) => (Body::Hand, h),
        (None, None) => return Err(MarginError::EmptyInside.into()),
    };
    let facet = match sigma.kind {
        SigmaKind::Facet { facet: (a, b) } => Some(Facet::TwoD(
            ConeGenerator { body, index: a },
            ConeGenerator { body, index: b },
        )),
        SigmaKind::Boundary { generator } => Some(Facet::OneD(ConeGenerator {
            body,
            index: generator,
        })),
        SigmaKind::SingleGenerator => None,
    };
    let e_star = sigma
        .inside_ray
        .map(|i| inter.generators()[i])
        .unwrap_or_else(|| inter.generators()[0]);
    let mut b = Bottleneck {
        phi_g: margin.value,
        facet,
        inside: None,
        e_star,
        env,
        hand,
        env_generators: rows.env_generators,
        hand_generators: rows.hand_generators,
    };
    if facet.is_some() {
        b.inside = Some(back_track(&b, settings.phi_g, &settings.tolerances)?);
    }
    Ok(Some(b))
}

/// §10.2 step 4: E* is a generator (environment first, then hand), or the intersection of a
/// plane of two environment generators with a plane of two hand generators (first pairs).
///
/// The spec's tests (`1 − dot`, the triple product, both below [`Tolerances::backtrack`],
/// 1e-8) admit rays up to ~1e-4 rad
/// from E*; in a near-degenerate geometry more than one ray passes, and the first is not always
/// E* (a generator 1.2e-4 rad from the true plane intersection, or the facet's own ray when
/// Φ_g is ~1e-4: then the derivative is that of the wrong angle, or of a ray's angle with itself,
/// NaN). So every ray passing the tests is a candidate, in the spec's order, and the first whose
/// traced Φ_g reproduces the computed one (within [`Tolerances::bottleneck_trace`]) is E*; when none does,
/// the closest. Where the spec's first choice reproduces Φ_g — every geometry away from such
/// coincidences — this is the spec's choice.
fn back_track(
    b: &Bottleneck,
    variant: PhiGVariant,
    tolerances: &Tolerances,
) -> Result<InsideRay, OptimizeError> {
    let mut candidates = Vec::new();
    for body in [Body::Env, Body::Hand] {
        for (index, g) in b.cone(body).generators().iter().enumerate() {
            if 1.0 - b.e_star.dot(g) < tolerances.backtrack {
                candidates.push(InsideRay::Vertex(ConeGenerator { body, index }));
            }
        }
    }
    let pairs = |body: Body| -> Vec<[ConeGenerator; 2]> {
        let gens = b.cone(body).generators();
        let mut out = Vec::new();
        for a in 0..gens.len() {
            for c in a + 1..gens.len() {
                if gens[a].cross(&b.e_star).dot(&gens[c]).abs() < tolerances.backtrack {
                    out.push([
                        ConeGenerator { body, index: a },
                        ConeGenerator { body, index: c },
                    ]);
                }
            }
        }
        out
    };
    let (env_pairs, hand_pairs) = (pairs(Body::Env), pairs(Body::Hand));
    if candidates.is_empty() {
        if env_pairs.is_empty() {
            return Err(OptimizeError::BackTrack("environment"));
        }
        if hand_pairs.is_empty() {
            return Err(OptimizeError::BackTrack("hand"));
        }
    }
    for [c1, c2] in &env_pairs {
        for [c3, c4] in &hand_pairs {
            candidates.push(InsideRay::Planes([*c1, *c2, *c3, *c4]));
        }
    }
    let mismatch = |inside: &InsideRay| (traced_phi(b, *inside, variant) - b.phi_g).abs();
    if let Some(first) = candidates
        .iter()
        .find(|c| mismatch(c) <= tolerances.bottleneck_trace)
    {
        return Ok(*first);
    }
    candidates
        .into_iter()
        .filter(|c| mismatch(c).is_finite())
        .min_by(|x, y| mismatch(x).total_cmp(&mismatch(y)))
        .ok_or(OptimizeError::BackTrack("environment"))
}

/// Φ_g as the traced bottleneck (`b.facet` with `inside` as E*) gives it: the value part of
/// [`dual_margin`], in plain vectors.
fn traced_phi(b: &Bottleneck, inside: InsideRay, variant: PhiGVariant) -> f64 {
    let u = |g: ConeGenerator| b.unit(g);
    let e = match inside {
        InsideRay::Vertex(k) => u(k),
        InsideRay::Planes(c) => {
            let q = u(c[0]).cross(&u(c[1])).cross(&u(c[2]).cross(&u(c[3])));
            let q = q / q.norm();
            if q.dot(&b.e_star) < 0.0 { -q } else { q }
        }
    };
    match b.facet {
        Some(Facet::OneD(i)) => {
            let ci = u(i);
            ci.cross(&e).norm().atan2(ci.dot(&e))
        }
        Some(Facet::TwoD(i, j)) => {
            let n = u(i).cross(&u(j));
            let d = (n / n.norm()).dot(&e).abs();
            match variant {
                PhiGVariant::Authors => d,
                PhiGVariant::Paper => d.asin(),
            }
        }
        None => b.phi_g,
    }
}

/// The screws of a case, each with ∂Φ/∂C (authors' formulas) after the sign factor and the
/// removal of its radial part (§10.2 steps 5–7, Appendix B).
fn authors_screw_gradients(b: &Bottleneck) -> Vec<(ConeGenerator, Vector3<f64>)> {
    let (Some(facet), Some(inside)) = (b.facet, b.inside) else {
        return Vec::new();
    };
    let u = |g: ConeGenerator| b.unit(g);
    let k_c = |s: f64| -1.0 / (1.0 - s * s).sqrt();
    let k_s = |s: f64| 1.0 / (1.0 - s * s).sqrt();
    let mut out: Vec<(ConeGenerator, Vector3<f64>)> = Vec::new();
    let mut sign = 1.0;
    match (facet, inside) {
        (Facet::OneD(i), InsideRay::Vertex(k)) => {
            let (ci, ck) = (u(i), u(k));
            let kc = k_c(ci.dot(&ck));
            out.push((i, ck * kc));
            out.push((k, ci * kc));
        }
        (Facet::TwoD(i, j), InsideRay::Vertex(k)) => {
            let (ci, cj, ck) = (u(i), u(j), u(k));
            let s = ci.cross(&cj).dot(&ck);
            if s < 0.0 {
                sign = -1.0;
            }
            let ks = k_s(s);
            out.push((i, cj.cross(&ck) * ks));
            out.push((j, ck.cross(&ci) * ks));
            out.push((k, ci.cross(&cj) * ks));
        }
        (facet, InsideRay::Planes(c)) => {
            let (c1, c2, c3, c4) = (u(c[0]), u(c[1]), u(c[2]), u(c[3]));
            let uu = c1.cross(&c2);
            let v = c3.cross(&c4);
            // Appendix B differentiates with Q = u × v as it is; the orientation of Q enters only
            // through the sign factor (flipping Q flips every derivative).
            let q = uu.cross(&v);
            // i1234 rule: Q should point like the mean of C₁..C₄.
            let flipped = (q.dot(&c1) + q.dot(&c2) + q.dot(&c3) + q.dot(&c4)) / 4.0 < 0.0;
            if flipped {
                sign = -1.0;
            }
            let q_oriented = if flipped { -q } else { q };
            let (a, bb, kk) = match facet {
                Facet::OneD(i) => {
                    let ci = u(i);
                    let k = k_c(ci.dot(&q));
                    out.push((i, q * k));
                    (v.cross(&ci), ci.cross(&uu), k)
                }
                Facet::TwoD(i, j) => {
                    let (ci, cj) = (u(i), u(j));
                    let cc = ci.cross(&cj);
                    // ij1234: then the orientation of the facet against the oriented Q.
                    if cc.dot(&q_oriented) < 0.0 {
                        sign = -sign;
                    }
                    let k = k_s(cc.dot(&q));
                    out.push((i, cj.cross(&q) * k));
                    out.push((j, q.cross(&ci) * k));
                    (v.cross(&cc), cc.cross(&uu), k)
                }
            };
            out.push((c[0], c2.cross(&a) * kk));
            out.push((c[1], a.cross(&c1) * kk));
            out.push((c[2], c4.cross(&bb) * kk));
            out.push((c[3], bb.cross(&c3) * kk));
        }
    }
    out.into_iter()
        .map(|(g, grad)| {
            let c = u(g);
            let grad = grad * sign;
            (g, grad - c * grad.dot(&c))
        })
        .collect()
}

/// ∂(unscaled, unnormalized screw)/∂(contact point) of §10.2 step 8: only the torque entry
/// depends on the point, `(e_y, −e_x)` for (x, y), negated for hand screws.
fn authors_chain(
    b: &Bottleneck,
    scene: &Scene,
    g: ConeGenerator,
    p: &Parameter,
) -> Result<f64, OptimizeError> {
    let edge = b.edge(scene, g);
    if g.body != p.body || edge.index != p.contact {
        return Ok(0.0);
    }
    let e = edge.direction;
    let sign = if g.body == Body::Env { 1.0 } else { -1.0 };
    Ok(match p.quantity {
        Quantity::X => sign * e.y,
        Quantity::Y => -sign * e.x,
        Quantity::Mu => return Err(OptimizeError::Unsupported(p.to_string())),
    })
}

fn authors_gradient(
    b: &Bottleneck,
    scene: &Scene,
    parameters: &[Parameter],
) -> Result<Vec<f64>, OptimizeError> {
    let screws = authors_screw_gradients(b);
    parameters
        .iter()
        .map(|p| {
            screws.iter().try_fold(0.0, |sum, (g, grad)| {
                // Only the torque entry of the screw depends on the point.
                Ok(sum + grad.z * authors_chain(b, scene, *g, p)?)
            })
        })
        .collect()
}

/// The scaled unit screw of a cone generator as a dual number in parameter `p`.
fn dual_screw(b: &Bottleneck, scene: &Scene, g: ConeGenerator, p: &Parameter) -> D3 {
    let edge = b.edge(scene, g);
    let (c, e, left) = (edge.contact, edge.direction, edge.left);
    let here = g.body == p.body && edge.index == p.contact;
    // d(point), d(direction) with respect to p.
    let (dp, de) = match (here, p.quantity) {
        (false, _) => (Vector2::zeros(), Vector2::zeros()),
        (true, Quantity::X) => (Vector2::new(1.0, 0.0), Vector2::zeros()),
        (true, Quantity::Y) => (Vector2::new(0.0, 1.0), Vector2::zeros()),
        (true, Quantity::Mu) => {
            // e = Rot(±atan μ)·n: de/dμ = ±(ẑ × e)/(1 + μ²).
            let s = if left { 1.0 } else { -1.0 };
            (
                Vector2::zeros(),
                Vector2::new(-e.y, e.x) * (s / (1.0 + c.mu * c.mu)),
            )
        }
    };
    let s = contact_screw(&c.point, &e);
    let ds = Vector3::new(de.x, de.y, cross2(&dp, &e) + cross2(&c.point, &de));
    let (s, ds) = match g.body {
        Body::Env => {
            let ad = scene.world_from_hand.twist_adjoint();
            ((s * ad).transpose(), ad.transpose() * ds)
        }
        Body::Hand => (-s.transpose(), -ds),
    };
    let l = scene.characteristic_length;
    dual::unit(&dual::d3([s.x, s.y, s.z / l], [ds.x, ds.y, ds.z / l]))
}

/// Φ_g of the bottleneck structure as a dual number in parameter `p` (its value must equal the
/// computed Φ_g).
fn dual_margin(b: &Bottleneck, scene: &Scene, p: &Parameter, variant: PhiGVariant) -> Option<Dual> {
    let (facet, inside) = (b.facet?, b.inside?);
    let screw = |g| dual_screw(b, scene, g, p);
    let e_star: D3 = match inside {
        InsideRay::Vertex(k) => screw(k),
        InsideRay::Planes(c) => {
            let q = dual::cross(
                &dual::cross(&screw(c[0]), &screw(c[1])),
                &dual::cross(&screw(c[2]), &screw(c[3])),
            );
            let q = dual::unit(&q);
            let agrees = q[0].v * b.e_star.x + q[1].v * b.e_star.y + q[2].v * b.e_star.z;
            if agrees < 0.0 { dual::neg(&q) } else { q }
        }
    };
    Some(match facet {
        Facet::OneD(i) => {
            let ci = screw(i);
            dual::norm(&dual::cross(&ci, &e_star)).atan2(dual::dot(&ci, &e_star))
        }
        Facet::TwoD(i, j) => {
            let n = dual::unit(&dual::cross(&screw(i), &screw(j)));
            let d = dual::dot(&n, &e_star);
            let d = if d.v < 0.0 { d.scale(-1.0) } else { d };
            match variant {
                PhiGVariant::Authors => d,
                PhiGVariant::Paper => d.asin(),
            }
        }
    })
}

fn exact_gradient(
    b: &Bottleneck,
    scene: &Scene,
    parameters: &[Parameter],
    variant: PhiGVariant,
) -> Vec<f64> {
    parameters
        .iter()
        .map(|p| dual_margin(b, scene, p, variant).map_or(0.0, |d| d.d))
        .collect()
}

/// Φ_g of `mode` and its gradient with respect to `parameters` (`Ok(None)`: not F-feasible).
///
/// # Errors
/// [`OptimizeError`] for a bad parameter or mode, or a bottleneck that cannot be traced.
pub fn margin_gradient(
    scene: &Scene,
    mode: &Mode,
    parameters: &[Parameter],
    gradient: Gradient,
    settings: &AnalysisSettings,
) -> Result<Option<(f64, Vec<f64>)>, OptimizeError> {
    for p in parameters {
        p.check(scene)?;
    }
    let Some(b) = bottleneck(scene, mode, settings)? else {
        return Ok(None);
    };
    let g = match gradient {
        Gradient::Authors => authors_gradient(&b, scene, parameters)?,
        Gradient::Exact => exact_gradient(&b, scene, parameters, settings.phi_g),
    };
    Ok(Some((b.phi_g, g)))
}

/// Algorithm 2: `X ← X + δ·∇Φ_g(X)` from the scene's geometry (paper Algorithm 2; gradient
/// *ascent*, although the paper says descent, §12 item 15).
///
/// # Errors
/// [`OptimizeError`] for bad settings or a geometry the gradient cannot handle.
pub fn optimize(
    scene: &Scene,
    settings: &OptimizeSettings,
) -> Result<OptimizeResult, OptimizeError> {
    if !(settings.step.is_finite() && settings.step > 0.0) {
        return Err(OptimizeError::Settings(format!(
            "step {} must be positive",
            sg_geometry::compact(settings.step)
        )));
    }
    if settings.parameters.is_empty() {
        return Err(OptimizeError::Settings("no parameter to optimize".into()));
    }
    let mut scene = scene.clone();
    let mut iterations: Vec<Iteration> = Vec::with_capacity(settings.iterations);
    let mut stop = StopReason::IterationLimit;
    let mut best: Option<(usize, f64)> = None;
    // Last iteration whose Φ_g beat every earlier one by more than the plateau tolerance.
    let mut improved: Option<(usize, f64)> = None;
    let mut step = settings.step;
    // The previous point, its Φ_g and gradient (for backtracking).
    let mut previous: Option<(Vec<f64>, f64, Vec<f64>)> = None;
    for i in 0..settings.iterations {
        let params: Vec<f64> = settings
            .parameters
            .iter()
            .map(|p| p.get(&scene))
            .collect::<Result<_, _>>()?;
        let Some((phi, gradient)) = margin_gradient(
            &scene,
            &settings.mode,
            &settings.parameters,
            settings.gradient,
            &settings.analysis,
        )?
        else {
            stop = StopReason::ForceBalanceLost;
            break;
        };
        if best.is_none_or(|(_, b)| phi > b) {
            best = Some((i, phi));
        }
        let tolerance = settings.plateau.map_or(0.0, |p| p.tolerance);
        if improved.is_none_or(|(_, b)| phi > b + tolerance) {
            improved = Some((i, phi));
        }
        // Backtracking: a step that lowered Φ_g is retried from the previous point, halved.
        let (from, direction) = match &previous {
            Some((x, phi_before, g))
                if settings.step_policy == StepPolicy::Backtracking && phi < *phi_before =>
            {
                step /= 2.0;
                (x.clone(), g.clone())
            }
            _ => {
                previous = Some((params.clone(), phi, gradient.clone()));
                (params.clone(), gradient.clone())
            }
        };
        for (p, (&x, g)) in settings.parameters.iter().zip(from.iter().zip(&direction)) {
            p.set(&mut scene, x + step * g)?;
        }
        iterations.push(Iteration {
            i,
            params,
            phi_g: phi,
            gradient,
        });
        if let (Some(plateau), Some((last, _))) = (settings.plateau, improved)
            && i >= last + plateau.window
        {
            stop = StopReason::Plateau;
            break;
        }
    }
    let final_params = settings
        .parameters
        .iter()
        .map(|p| p.get(&scene))
        .collect::<Result<_, _>>()?;
    Ok(OptimizeResult {
        best: best.map_or(0, |(i, _)| i),
        iterations,
        final_params,
        stop,
    })
}
