//! `sg plot SCENE.json [--mode MODE] --svg OUT.svg`: the wrench-space cones of a scene drawn like
//! the paper's Figs. 2–3 (`ALGORITHMS.md` §4, §5, §8).
//!
//! The cones live in the scaled wrench space `(f_x, f_y, τ/L)`. A cone is a set of rays, so the
//! picture is a **gnomonic chart**: the ray `r` is drawn at `(r·e₁, r·e₂) / (r·a)` on the plane
//! tangent to the unit sphere at the axis `a` (the mean ray of the all-fixed cone). Great circles
//! map to lines, so every pointed cone of the front hemisphere becomes a convex polygon, a
//! two-ray cone a segment and a one-ray cone a dot; a plane through the origin (the
//! force-controlled subspace for `n_af = 2`) becomes a line.
//!
//! The module has three layers: the pure chart geometry ([`Chart`], [`ViewBox`], [`section`],
//! [`cone_section`], [`plane_trace`]), the picture of one scene ([`ConePicture`]: which cones,
//! which mode is highlighted, the control) and its SVG rendering ([`ConePicture::to_svg`], with
//! `plotters`; text stays SVG `<text>`, no font files are read).

use std::path::{Path, PathBuf};

use crate::mode_arg::{ModeArgError, parse_mode};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use sg_mechanics::{
    Cone3, ConeError, ContactJacobians, Mode, PlanError, PlanStatus, PlannerSettings, Scene, plan,
    stamp_mode,
};
use thiserror::Error;

use crate::scene_file::{SceneFileError, load_scene};

// ---------------------------------------------------------------------------------------------
// Chart geometry (pure)
// ---------------------------------------------------------------------------------------------

/// A direction in the scaled wrench space `(f_x, f_y, τ/L)`.
pub type V3 = [f64; 3];

/// A point of the chart.
pub type P2 = (f64, f64);

/// A ray is charted only if `r·a > HORIZON·|r|` (it is in the open front hemisphere).
pub const HORIZON: f64 = 1e-6;

/// Slack of the chart's half-plane tests (chart units; chart coordinates are O(1)).
const CLIP_SLACK: f64 = 1e-12;

/// A normal closer than this to every generator of a rank-2 cone is its plane's normal.
const PLANE_TOLERANCE: f64 = 1e-7;

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

fn scaled(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn sum(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a / |a|`, or `None` for a (nearly) zero or non-finite vector.
fn unit(a: V3) -> Option<V3> {
    let n = norm(a);
    (n.is_finite() && n > 1e-12).then(|| scaled(a, 1.0 / n))
}

/// The entries of a 3-vector (an `nalgebra` vector of the mechanics crate).
fn v3<T: std::ops::Index<usize, Output = f64>>(v: &T) -> V3 {
    [v[0], v[1], v[2]]
}

/// The normalized mean of `rays` (each normalized first), if it is not zero.
pub fn mean_ray<'a>(rays: impl IntoIterator<Item = &'a V3>) -> Option<V3> {
    let total = rays
        .into_iter()
        .filter_map(|r| unit(*r))
        .fold([0.0; 3], sum);
    unit(total)
}

/// A gnomonic chart: the plane tangent to the unit sphere at `axis`, with the orthonormal frame
/// `(e1, e2, axis)`. The ray `r` is drawn at `(r·e1, r·e2) / (r·axis)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chart {
    /// The unit axis `a`: the chart's origin.
    pub axis: V3,
    /// The chart's first (horizontal) direction: the `f_x` axis made orthogonal to `a` (the
    /// `τ/L` axis if `a` is nearly along `f_x`).
    pub e1: V3,
    /// The chart's second (vertical) direction, `±a × e1`, with a non-negative `τ/L` component.
    pub e2: V3,
}

impl Chart {
    /// The chart about `axis` (any non-zero length); `None` for a zero or non-finite axis.
    pub fn about(axis: V3) -> Option<Self> {
        let a = unit(axis)?;
        let e1 = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
            .into_iter()
            .map(|v| sum(v, scaled(a, -dot(v, a))))
            .find(|t| norm(*t) > 0.1)
            .and_then(unit)?;
        let mut e2 = cross(a, e1);
        if e2[2] < 0.0 {
            e2 = scaled(e2, -1.0);
        }
        Some(Self { axis: a, e1, e2 })
    }

    /// The chart point of the ray `r`; `None` when `r` is not in the front hemisphere.
    pub fn point(&self, r: V3) -> Option<P2> {
        let depth = dot(r, self.axis);
        // A NaN compares as `None`, so it is not charted either.
        if depth.partial_cmp(&(HORIZON * norm(r))) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        Some((dot(r, self.e1) / depth, dot(r, self.e2) / depth))
    }

    /// The ray drawn at `p` (not normalized): `p.0·e1 + p.1·e2 + a`.
    pub fn lift(&self, p: P2) -> V3 {
        sum(sum(scaled(self.e1, p.0), scaled(self.e2, p.1)), self.axis)
    }

    /// The chart half-plane `h₀x + h₁y + h₂ ≥ 0` of the rays with `n·r ≥ 0`.
    fn half_plane(&self, n: V3) -> [f64; 3] {
        [dot(n, self.e1), dot(n, self.e2), dot(n, self.axis)]
    }
}

/// A rectangle of the chart, `x.0 ≤ x ≤ x.1`, `y.0 ≤ y ≤ y.1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewBox {
    /// Horizontal range.
    pub x: (f64, f64),
    /// Vertical range.
    pub y: (f64, f64),
}

impl ViewBox {
    /// The square `[-half, half]²`.
    pub fn square(half: f64) -> Self {
        Self {
            x: (-half, half),
            y: (-half, half),
        }
    }

    /// The bounding box of `points`; `None` when there are none.
    pub fn around(points: impl IntoIterator<Item = P2>) -> Option<Self> {
        points.into_iter().fold(None, |acc: Option<Self>, p| {
            Some(match acc {
                None => Self {
                    x: (p.0, p.0),
                    y: (p.1, p.1),
                },
                Some(b) => Self {
                    x: (b.x.0.min(p.0), b.x.1.max(p.0)),
                    y: (b.y.0.min(p.1), b.y.1.max(p.1)),
                },
            })
        })
    }

    /// The box grown on every side by `fraction` of its larger side, and at least to a half-side
    /// of `min_half` around its centre.
    pub fn padded(self, fraction: f64, min_half: f64) -> Self {
        let pad = fraction * (self.x.1 - self.x.0).max(self.y.1 - self.y.0);
        let grow = |(lo, hi): (f64, f64)| {
            let (mid, half) = ((lo + hi) / 2.0, (hi - lo) / 2.0 + pad);
            let half = half.max(min_half);
            (mid - half, mid + half)
        };
        Self {
            x: grow(self.x),
            y: grow(self.y),
        }
    }

    /// The smallest box containing this one, with the same centre, whose sides are in the ratio
    /// `width : height` (equal scales on both axes when drawn on a `width × height` area).
    pub fn with_aspect(self, width: f64, height: f64) -> Self {
        let (w, h) = (self.x.1 - self.x.0, self.y.1 - self.y.0);
        let ratio = width / height;
        let (w2, h2) = if w / h > ratio {
            (w, w / ratio)
        } else {
            (h * ratio, h)
        };
        let centred = |(lo, hi): (f64, f64), size: f64| {
            let mid = (lo + hi) / 2.0;
            (mid - size / 2.0, mid + size / 2.0)
        };
        Self {
            x: centred(self.x, w2),
            y: centred(self.y, h2),
        }
    }

    /// Whether `p` is inside (with a small slack).
    pub fn contains(&self, p: P2) -> bool {
        self.half_planes()
            .iter()
            .all(|h| h[0] * p.0 + h[1] * p.1 + h[2] >= -CLIP_SLACK)
    }

    fn corners(&self) -> Vec<P2> {
        vec![
            (self.x.0, self.y.0),
            (self.x.1, self.y.0),
            (self.x.1, self.y.1),
            (self.x.0, self.y.1),
        ]
    }

    fn half_planes(&self) -> [[f64; 3]; 4] {
        [
            [1.0, 0.0, -self.x.0],
            [-1.0, 0.0, self.x.1],
            [0.0, 1.0, -self.y.0],
            [0.0, -1.0, self.y.1],
        ]
    }
}

/// The part of a cone (or plane) drawn in a view box.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Nothing of it is visible.
    Empty,
    /// A one-ray cone.
    Point(P2),
    /// A two-ray cone, or a plane's trace.
    Segment(P2, P2),
    /// A full-dimensional cone: a convex polygon, counter-clockwise.
    Polygon(Vec<P2>),
}

impl Shape {
    /// The vertices (none for [`Shape::Empty`]).
    pub fn points(&self) -> Vec<P2> {
        match self {
            Shape::Empty => Vec::new(),
            Shape::Point(p) => vec![*p],
            Shape::Segment(a, b) => vec![*a, *b],
            Shape::Polygon(v) => v.clone(),
        }
    }

    /// The mean of the vertices.
    pub fn centroid(&self) -> Option<P2> {
        let points = self.points();
        let n = points.len() as f64;
        (!points.is_empty()).then(|| {
            let (x, y) = points
                .iter()
                .fold((0.0, 0.0), |(x, y), p| (x + p.0, y + p.1));
            (x / n, y / n)
        })
    }

    /// Whether `p` lies in the shape, up to `slack` (chart units).
    pub fn contains(&self, p: P2, slack: f64) -> bool {
        match self {
            Shape::Empty => false,
            Shape::Point(q) => (p.0 - q.0).hypot(p.1 - q.1) <= slack,
            Shape::Segment(a, b) => distance_to_segment(p, *a, *b) <= slack,
            Shape::Polygon(v) => (0..v.len()).all(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                let (ex, ey) = (b.0 - a.0, b.1 - a.1);
                let len = ex.hypot(ey);
                len <= f64::MIN_POSITIVE || (ex * (p.1 - a.1) - ey * (p.0 - a.0)) / len >= -slack
            }),
        }
    }
}

fn distance_to_segment(p: P2, a: P2, b: P2) -> f64 {
    let (ex, ey) = (b.0 - a.0, b.1 - a.1);
    let len2 = ex * ex + ey * ey;
    let t = if len2 <= f64::MIN_POSITIVE {
        0.0
    } else {
        (((p.0 - a.0) * ex + (p.1 - a.1) * ey) / len2).clamp(0.0, 1.0)
    };
    (p.0 - a.0 - t * ex).hypot(p.1 - a.1 - t * ey)
}

/// One Sutherland–Hodgman step: the part of the convex polygon where `h₀x + h₁y + h₂ ≥ 0`.
fn clip(polygon: &[P2], h: [f64; 3]) -> Vec<P2> {
    let f = |p: P2| h[0] * p.0 + h[1] * p.1 + h[2];
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for (i, &p) in polygon.iter().enumerate() {
        let q = polygon[(i + 1) % polygon.len()];
        let (fp, fq) = (f(p), f(q));
        let (inside_p, inside_q) = (fp >= -CLIP_SLACK, fq >= -CLIP_SLACK);
        if inside_p {
            out.push(p);
        }
        if inside_p != inside_q {
            let t = fp / (fp - fq);
            out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    out
}

/// A clipped polygon as a [`Shape`]: duplicates removed, collapsed when degenerate.
fn polygon_shape(mut vertices: Vec<P2>) -> Shape {
    let close = |a: P2, b: P2| (a.0 - b.0).hypot(a.1 - b.1) <= 1e-10;
    vertices.dedup_by(|a, b| close(*a, *b));
    while vertices.len() > 1 && close(vertices[0], vertices[vertices.len() - 1]) {
        vertices.pop();
    }
    let area2: f64 = (0..vertices.len())
        .map(|i| {
            let (a, b) = (vertices[i], vertices[(i + 1) % vertices.len()]);
            a.0 * b.1 - a.1 * b.0
        })
        .sum();
    match vertices.len() {
        0 => Shape::Empty,
        1 => Shape::Point(vertices[0]),
        _ if area2.abs() <= 1e-14 => {
            // A sliver: the two vertices farthest apart.
            let mut best = (0.0, vertices[0], vertices[1]);
            for (i, &a) in vertices.iter().enumerate() {
                for &b in &vertices[i + 1..] {
                    let d = (a.0 - b.0).hypot(a.1 - b.1);
                    if d > best.0 {
                        best = (d, a, b);
                    }
                }
            }
            Shape::Segment(best.1, best.2)
        }
        _ => Shape::Polygon(vertices),
    }
}

/// The line `h₀x + h₁y + h₂ = 0` inside `view` and the half-planes `bounds`.
fn clip_line(line: [f64; 3], bounds: &[[f64; 3]], view: &ViewBox) -> Shape {
    let m = line[0] * line[0] + line[1] * line[1];
    if m.is_nan() || m <= 1e-24 {
        // The plane is (nearly) the horizon plane: nothing of it is in the chart.
        return Shape::Empty;
    }
    let p0 = (-line[2] * line[0] / m, -line[2] * line[1] / m);
    let d = (-line[1] / m.sqrt(), line[0] / m.sqrt());
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for h in view.half_planes().iter().chain(bounds) {
        let k = h[0] * d.0 + h[1] * d.1;
        let v = h[0] * p0.0 + h[1] * p0.1 + h[2];
        if k.abs() <= 1e-15 {
            if v < -CLIP_SLACK {
                return Shape::Empty;
            }
        } else if k > 0.0 {
            lo = lo.max(-v / k);
        } else {
            hi = hi.min(-v / k);
        }
    }
    if lo.is_nan() || hi.is_nan() || lo > hi + CLIP_SLACK {
        return Shape::Empty;
    }
    let at = |s: f64| (p0.0 + s * d.0, p0.1 + s * d.1);
    if hi - lo <= 1e-10 {
        Shape::Point(at(lo))
    } else {
        Shape::Segment(at(lo), at(hi))
    }
}

/// The chart image, inside `view`, of the cone of rank `rank` with unit `generators` and inward
/// supporting `normals` (`n·x ≥ 0` on the cone; for rank 2 including `±ν`, the plane's normal).
///
/// Exact for any cone given by its half-spaces: a chart point `p` is in the image exactly when
/// its ray [`Chart::lift`]`(p)` satisfies every half-space, so the image is the view box clipped
/// by one half-plane per normal. A rank-1 cone is a point (or nothing, behind the horizon or
/// outside the box).
pub fn section(
    chart: &Chart,
    rank: usize,
    generators: &[V3],
    normals: &[V3],
    view: &ViewBox,
) -> Shape {
    match rank {
        0 => Shape::Empty,
        1 => generators
            .iter()
            .filter_map(|g| chart.point(*g))
            .find(|p| view.contains(*p))
            .map_or(Shape::Empty, Shape::Point),
        2 => {
            let in_plane = |n: &V3| {
                generators
                    .iter()
                    .all(|g| dot(*n, *g).abs() <= PLANE_TOLERANCE)
            };
            let Some(nu) = normals.iter().find(|n| in_plane(n)) else {
                return Shape::Empty;
            };
            let bounds: Vec<[f64; 3]> = normals
                .iter()
                .filter(|n| !in_plane(n))
                .map(|n| chart.half_plane(*n))
                .collect();
            clip_line(chart.half_plane(*nu), &bounds, view)
        }
        _ => {
            let mut polygon = view.corners();
            for n in normals {
                polygon = clip(&polygon, chart.half_plane(*n));
                if polygon.is_empty() {
                    return Shape::Empty;
                }
            }
            polygon_shape(polygon)
        }
    }
}

/// [`section`] of a [`Cone3`].
pub fn cone_section(chart: &Chart, cone: &Cone3, view: &ViewBox) -> Shape {
    let generators: Vec<V3> = cone.generators().iter().map(v3).collect();
    let normals: Vec<V3> = cone.half_spaces().iter().map(|h| v3(&h.normal)).collect();
    section(chart, cone.rank(), &generators, &normals, view)
}

/// The trace in `view` of the plane through the origin with normal `normal`: a line of the chart.
pub fn plane_trace(chart: &Chart, normal: V3, view: &ViewBox) -> Shape {
    clip_line(chart.half_plane(normal), &[], view)
}

// ---------------------------------------------------------------------------------------------
// The picture of a scene
// ---------------------------------------------------------------------------------------------

/// How a candidate mode's cone is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// An ordinary candidate (F-feasible, Φ_g > 0).
    Candidate,
    /// The selected (Algorithm 1) or stamped (`--mode`) mode.
    Highlighted,
    /// A V-feasible competitor of the highlighted mode under its HFVC.
    Competitor,
}

/// A candidate mode and its cone `C_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeCone {
    /// Mode letters, environment contacts first.
    pub mode: String,
    /// Φ_g of the mode.
    pub phi_g: f64,
    /// `C_m = C_e^(m) ∩ C_h^(m)`.
    pub cone: Cone3,
    /// How it is drawn.
    pub role: Role,
}

/// The force-controlled subspace `span(F)` of an HFVC, as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceSubspace {
    /// `n_af = 1`: the line `±F₀`, a point of the chart.
    Line(V3),
    /// `n_af = 2`: the plane with this unit normal (`F₀ × F₁`), a line of the chart.
    Plane(V3),
    /// `n_af = 3`: the whole space (nothing to draw).
    Whole,
}

/// The highlighted mode and, when it was planned, its control.
#[derive(Debug, Clone, PartialEq)]
pub struct Highlight {
    /// Mode letters.
    pub mode: String,
    /// Whether the mode came from `--mode` (WrenchStamping) rather than Algorithm 1.
    pub stamped: bool,
    /// The force-controlled subspace (solved modes only).
    pub force_subspace: Option<ForceSubspace>,
    /// Number of force-controlled directions (solved modes only).
    pub n_af: Option<usize>,
    /// The action direction `w = −Σ_k (η_af,k / K) F_k` (solved modes with `n_af ≥ 1` only).
    pub action: Option<V3>,
    /// The V-feasible competitors (solved modes only).
    pub competitors: Vec<String>,
}

/// Everything drawn for one scene.
#[derive(Debug, Clone, PartialEq)]
pub struct ConePicture {
    /// The scene's name.
    pub scene: String,
    /// What the planner said, for the title.
    pub status: String,
    /// The chart.
    pub chart: Chart,
    /// Where the chart's axis comes from, in words.
    pub axis_source: &'static str,
    /// `C_e`: the cone of all environment edges.
    pub env_all: Cone3,
    /// `C_h`: the cone of all hand edges (minus the hand wrench cone, §2.3).
    pub hand_all: Cone3,
    /// Every candidate mode's cone, in enumeration order.
    pub modes: Vec<ModeCone>,
    /// The selected or stamped mode.
    pub highlight: Option<Highlight>,
    /// K, the force magnitude (N).
    pub force_magnitude: f64,
}

/// Why a picture could not be made.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PictureError {
    /// `--mode` is not among the candidates.
    #[error("mode {mode} is {why}")]
    NotACandidate {
        /// The mode.
        mode: String,
        /// Why, in words.
        why: &'static str,
    },
    /// Planning failed numerically.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A cone of all edges could not be built.
    #[error("cone of all edges: {0}")]
    Cone(#[from] ConeError),
}

/// `x` with 4 decimals, `∞` when infinite.
fn fmt4(x: f64) -> String {
    if x.is_infinite() {
        "∞".to_owned()
    } else {
        format!("{x:.4}")
    }
}

/// `x` rounded to 3 decimals, without a negative zero.
fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0 + 0.0
}

fn fmt_v3(v: V3) -> String {
    format!(
        "({:.3}, {:.3}, {:.3})",
        round3(v[0]),
        round3(v[1]),
        round3(v[2])
    )
}

/// A tick label: 2 decimals, without a negative zero.
fn fmt_tick(x: f64) -> String {
    format!("{:.2}", (x * 100.0).round() / 100.0 + 0.0)
}

impl ConePicture {
    /// The picture of `scene`: Algorithm 1 when it has a goal, WrenchStamping of `mode` when
    /// given, only the cones otherwise.
    ///
    /// # Errors
    /// [`PictureError::NotACandidate`] when `mode` has no cone to highlight (not enumerated, not
    /// F-feasible, or Φ_g not positive); planner failures.
    pub fn new(scene: &Scene, mode: Option<&Mode>) -> Result<Self, PictureError> {
        let settings = PlannerSettings::default();
        let tol = &settings.analysis.tolerances;
        let planned = match mode {
            Some(m) => stamp_mode(scene, m, &settings)?,
            None => plan(scene, &settings)?,
        };
        let (env_all, hand_all) = ContactJacobians::new(scene).all_edge_cones(tol)?;

        if let Some(m) = mode {
            let index = planned.modes.modes.iter().position(|a| &a.mode == m);
            let why = match index {
                None => Some("not a shared-grasp mode of this scene (kinematically infeasible)"),
                Some(i) if !planned.modes.modes[i].f_feasible() => Some("not F-feasible"),
                Some(i) if !planned.modes.candidates.contains(&i) => {
                    Some("F-feasible but not a candidate (no positive Φ_g)")
                }
                Some(_) => None,
            };
            if let Some(why) = why {
                return Err(PictureError::NotACandidate {
                    mode: m.to_string(),
                    why,
                });
            }
        }

        let outcome = match mode {
            Some(_) => planned.outcomes.first(),
            None => planned.selected.and_then(|i| planned.outcomes.get(i)),
        };
        let solution = outcome.and_then(|o| o.result.as_ref().ok());
        // Without a goal `--mode` has no outcome, but its cone is still highlighted.
        let highlighted = match mode {
            Some(m) => planned.modes.modes.iter().position(|a| &a.mode == m),
            None => outcome.and_then(|o| o.mode_index),
        };
        let competitors = solution.map_or(&[][..], |s| &s.competitors[..]);

        let modes: Vec<ModeCone> = planned
            .modes
            .candidates
            .iter()
            .filter_map(|&i| {
                let m = &planned.modes.modes[i];
                Some(ModeCone {
                    mode: m.mode.to_string(),
                    phi_g: m.phi_g()?,
                    cone: m.intersection()?.clone(),
                    role: if Some(i) == highlighted {
                        Role::Highlighted
                    } else if competitors.contains(&i) {
                        Role::Competitor
                    } else {
                        Role::Candidate
                    },
                })
            })
            .collect();

        let highlighted_mode = mode.or(outcome.map(|o| &o.mode));
        let highlight = highlighted_mode.map(|highlighted_mode| {
            let rows = |s: &sg_mechanics::Solution| -> Vec<V3> {
                (0..s.hfvc.n_af)
                    .map(|k| [s.hfvc.r_a[(k, 0)], s.hfvc.r_a[(k, 1)], s.hfvc.r_a[(k, 2)]])
                    .collect()
            };
            let force_subspace = solution.and_then(|s| match rows(s)[..] {
                [f0] => Some(ForceSubspace::Line(f0)),
                [f0, f1] => unit(cross(f0, f1)).map(ForceSubspace::Plane),
                [_, _, _] => Some(ForceSubspace::Whole),
                _ => None,
            });
            let action = solution.and_then(|s| {
                let w = rows(s).iter().zip(&s.eta_af).fold([0.0; 3], |w, (f, eta)| {
                    sum(w, scaled(*f, -eta / scene.force_magnitude))
                });
                unit(w)
            });
            Highlight {
                mode: highlighted_mode.to_string(),
                stamped: mode.is_some(),
                force_subspace,
                n_af: solution.map(|s| s.hfvc.n_af),
                action,
                competitors: competitors
                    .iter()
                    .map(|&i| planned.modes.modes[i].mode.to_string())
                    .collect(),
            }
        });

        let status = match (mode, outcome, planned.status) {
            (_, _, PlanStatus::NoGoal) => match mode {
                Some(m) => format!("mode {m} highlighted (no goal, so no control)"),
                None => format!("no goal: the cones and {} candidate modes", modes.len()),
            },
            (Some(m), Some(o), _) => match &o.result {
                Ok(s) => format!(
                    "WrenchStamping of {m}: Φ_g {}, Φ_c {}, Ψ {}",
                    fmt4(s.phi_g),
                    fmt4(s.phi_c),
                    fmt4(s.psi)
                ),
                Err(why) => format!("WrenchStamping of {m}: rejected ({})", why.reason()),
            },
            (None, Some(o), _) => match &o.result {
                Ok(s) => format!(
                    "Algorithm 1 selects {}: Φ_g {}, Φ_c {}, Ψ {}",
                    o.mode,
                    fmt4(s.phi_g),
                    fmt4(s.phi_c),
                    fmt4(s.psi)
                ),
                Err(why) => format!("Algorithm 1: {} ({})", o.mode, why.reason()),
            },
            (_, None, _) => "Algorithm 1: no feasible mode for the goal".to_owned(),
        };

        let all_fixed = env_all
            .intersection(&hand_all, tol)
            .ok()
            .filter(|c| !c.is_zero());
        let fixed_axis = all_fixed.and_then(|c| {
            let rays: Vec<V3> = c.extreme_rays().map(v3).collect();
            mean_ray(&rays)
        });
        let every_ray: Vec<V3> = modes
            .iter()
            .flat_map(|m| m.cone.generators())
            .chain(env_all.generators())
            .chain(hand_all.generators())
            .map(v3)
            .collect();
        let (axis, axis_source) = match (fixed_axis, mean_ray(&every_ray)) {
            (Some(a), _) => (a, "the mean ray of the all-fixed cone C_e ∩ C_h"),
            (None, Some(a)) => (a, "the mean ray of all drawn cones"),
            (None, None) => ([0.0, 1.0, 0.0], "the f_y axis"),
        };
        // The f_y chart is the fallback for an axis that is not finite.
        let chart = Chart::about(axis).unwrap_or(Chart {
            axis: [0.0, 1.0, 0.0],
            e1: [1.0, 0.0, 0.0],
            e2: [0.0, 0.0, 1.0],
        });

        Ok(Self {
            scene: scene.name.clone(),
            status,
            chart,
            axis_source,
            env_all,
            hand_all,
            modes,
            highlight,
            force_magnitude: scene.force_magnitude,
        })
    }

    /// The title of the picture.
    pub fn title(&self) -> String {
        format!(
            "{}: wrench-space cones (cf. paper Figs. 2–3) — {}",
            self.scene, self.status
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

const WIDTH: u32 = 1500;
const HEIGHT: u32 = 900;
/// Width of the left column (overview chart above, legend below).
const LEFT_WIDTH: u32 = 620;
/// Height of the overview chart (with its caption).
const OVERVIEW_HEIGHT: u32 = 420;
const MARGIN: u32 = 16;
const X_LABEL_AREA: u32 = 46;
const Y_LABEL_AREA: u32 = 62;
/// Charted region searched for the overview: rays up to atan(4) ≈ 76° from the axis.
const OVERVIEW_LIMIT: f64 = 4.0;
const FONT: &str = "sans-serif";

const ENV_LINE: RGBColor = RGBColor(33, 113, 181);
const ENV_FILL: RGBColor = RGBColor(158, 202, 225);
const HAND_LINE: RGBColor = RGBColor(217, 72, 1);
const HAND_FILL: RGBColor = RGBColor(253, 174, 107);
const MODE_LINE: RGBColor = RGBColor(60, 60, 60);
/// Used only for the highlighted mode (tests look for it).
pub const HIGHLIGHT_COLOUR: RGBColor = RGBColor(200, 16, 46);
/// Stroke width of the highlighted mode's cone.
pub const HIGHLIGHT_WIDTH: u32 = 6;
const COMPETITOR: RGBColor = RGBColor(118, 42, 131);
const FORCE: RGBColor = RGBColor(35, 139, 69);
const ACTION: RGBColor = RGBColor(0, 0, 0);
const ZOOM_FRAME: RGBColor = RGBColor(120, 120, 120);

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart2d<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_error(e: impl std::fmt::Display) -> String {
    format!("drawing the SVG: {e}")
}

/// How a shape is stroked.
#[derive(Clone, Copy)]
struct Look {
    colour: RGBColor,
    fill: Option<RGBAColor>,
    width: u32,
    dashed: bool,
    dot: u32,
    ring: bool,
}

impl Look {
    fn line(colour: RGBColor, width: u32) -> Self {
        Self {
            colour,
            fill: None,
            width,
            dashed: false,
            dot: width + 2,
            ring: false,
        }
    }

    fn role(role: Role) -> Self {
        match role {
            Role::Candidate => Self::line(MODE_LINE, 2),
            Role::Highlighted => Self::line(HIGHLIGHT_COLOUR, HIGHLIGHT_WIDTH),
            Role::Competitor => Self {
                dashed: true,
                dot: 10,
                ring: true,
                ..Self::line(COMPETITOR, 3)
            },
        }
    }
}

fn draw_path(chart: &mut Chart2d<'_, '_>, points: Vec<P2>, look: &Look) -> Result<(), String> {
    let style = look.colour.stroke_width(look.width);
    if look.dashed {
        chart
            .draw_series(std::iter::once(DashedPathElement::new(points, 9, 6, style)))
            .map_err(draw_error)?;
    } else {
        chart
            .draw_series(std::iter::once(PathElement::new(points, style)))
            .map_err(draw_error)?;
    }
    Ok(())
}

fn draw_shape(chart: &mut Chart2d<'_, '_>, shape: &Shape, look: &Look) -> Result<(), String> {
    match shape {
        Shape::Empty => {}
        Shape::Point(p) => {
            let style = if look.ring {
                look.colour.stroke_width(3)
            } else {
                look.colour.filled()
            };
            chart
                .draw_series(std::iter::once(Circle::new(*p, look.dot, style)))
                .map_err(draw_error)?;
        }
        Shape::Segment(a, b) => draw_path(chart, vec![*a, *b], look)?,
        Shape::Polygon(vertices) => {
            if let Some(fill) = look.fill {
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        vertices.clone(),
                        fill.filled(),
                    )))
                    .map_err(draw_error)?;
            }
            let mut closed = vertices.clone();
            closed.push(vertices[0]);
            draw_path(chart, closed, look)?;
        }
    }
    Ok(())
}

/// One line of a label: its text, style and height in pixels.
type Line<'s> = (&'s str, TextStyle<'s>, i32);

/// A pixel rectangle `(x0, y0, x1, y1)`.
type Rect = (f64, f64, f64, f64);

/// The anchor of a label block on the side `dir` (pixel direction, x right, y down).
fn anchor_for(dir: (f64, f64)) -> (HPos, VPos) {
    let (ux, uy) = dir;
    let h = if ux > 0.38 {
        HPos::Left
    } else if ux < -0.38 {
        HPos::Right
    } else {
        HPos::Center
    };
    let v = if uy > 0.38 {
        VPos::Top
    } else if uy < -0.38 {
        VPos::Bottom
    } else {
        VPos::Center
    };
    (h, v)
}

/// `d` turned by `degrees` (pixel space).
fn turned(d: (f64, f64), degrees: f64) -> (f64, f64) {
    let (s, c) = degrees.to_radians().sin_cos();
    (c * d.0 - s * d.1, s * d.0 + c * d.1)
}

/// Labels and markers already drawn, in pixels, so that later labels avoid them (a greedy
/// placement: each label takes the first free side of its point, in order of preference).
#[derive(Default)]
struct Placer {
    taken: Vec<Rect>,
}

impl Placer {
    /// Marks the square of half-side `half` around the pixel `centre` as taken.
    fn mark(&mut self, centre: (i32, i32), half: f64) {
        let (x, y) = (f64::from(centre.0), f64::from(centre.1));
        self.taken.push((x - half, y - half, x + half, y + half));
    }

    fn is_free(&self, r: &Rect) -> bool {
        self.taken
            .iter()
            .all(|t| r.2 <= t.0 || t.2 <= r.0 || r.3 <= t.1 || t.3 <= r.1)
    }

    /// The block of `lines` at `anchor` (pixels) on side `dir`, `offset` pixels away: its
    /// anchor positions, pixel offset and rectangle (widths estimated from the character count).
    fn block(
        anchor: (i32, i32),
        dir: (f64, f64),
        offset: f64,
        lines: &[Line<'_>],
    ) -> (HPos, VPos, (i32, i32), Rect) {
        let (h, v) = anchor_for(dir);
        let (ox, oy) = (
            (dir.0 * offset).round() as i32,
            (dir.1 * offset).round() as i32,
        );
        let total: i32 = lines.iter().map(|l| l.2).sum();
        let width = lines
            .iter()
            .map(|l| l.0.chars().count() as f64 * f64::from(l.2) * 0.58)
            .fold(0.0, f64::max);
        let top = match v {
            VPos::Top => 0,
            VPos::Bottom => -total,
            VPos::Center => -total / 2,
        };
        let x = f64::from(anchor.0 + ox);
        let x0 = match h {
            HPos::Left => x,
            HPos::Right => x - width,
            HPos::Center => x - width / 2.0,
        };
        let y0 = f64::from(anchor.1 + oy + top);
        (
            h,
            v,
            (ox, oy + top),
            (x0, y0, x0 + width, y0 + f64::from(total)),
        )
    }

    /// Draws `lines` next to `at` on the first free side of `sides` (pixel directions), `offset`
    /// pixels away or, if none is free there, farther out (the first side if none is free at
    /// all), and marks the block taken.
    fn label(
        &mut self,
        chart: &mut Chart2d<'_, '_>,
        at: P2,
        sides: &[(f64, f64)],
        offset: f64,
        lines: &[Line<'_>],
    ) -> Result<(), String> {
        let anchor = chart.backend_coord(&at);
        // Every side at the given distance, then farther out.
        let blocks: Vec<_> = [0.0, 8.0, 16.0, 28.0]
            .into_iter()
            .flat_map(|extra| {
                sides
                    .iter()
                    .map(move |d| Self::block(anchor, *d, offset + extra, lines))
            })
            .collect();
        let Some(&(h, _, (ox, mut oy), rect)) = blocks
            .iter()
            .find(|b| self.is_free(&b.3))
            .or_else(|| blocks.first())
        else {
            return Ok(());
        };
        self.taken.push(rect);
        for (text, style, height) in lines {
            let style = style.pos(Pos::new(h, VPos::Top));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(at) + Text::new((*text).to_owned(), (ox, oy), style),
                ))
                .map_err(draw_error)?;
            oy += height;
        }
        Ok(())
    }
}

/// The preferred side `d` and then the others, alternating around it.
fn sides_from(d: (f64, f64)) -> Vec<(f64, f64)> {
    [0.0, 45.0, -45.0, 90.0, -90.0, 135.0, -135.0, 180.0]
        .into_iter()
        .map(|a| turned(d, a))
        .collect()
}

/// Unit pixel direction (x right, y down) of the chart vector `d`, or `fallback` for a zero one.
fn pixel_direction(d: P2, fallback: (f64, f64)) -> (f64, f64) {
    let n = d.0.hypot(d.1);
    if n > 1e-9 {
        (d.0 / n, -d.1 / n)
    } else {
        fallback
    }
}

/// Which of the two charts.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Panel {
    Overview,
    Zoom,
}

impl ConePicture {
    fn force_shape(&self, view: &ViewBox) -> Shape {
        match self.highlight.as_ref().and_then(|h| h.force_subspace) {
            Some(ForceSubspace::Plane(n)) => plane_trace(&self.chart, n, view),
            Some(ForceSubspace::Line(f)) => self
                .chart
                .point(f)
                .or_else(|| self.chart.point(scaled(f, -1.0)))
                .filter(|p| view.contains(*p))
                .map_or(Shape::Empty, Shape::Point),
            _ => Shape::Empty,
        }
    }

    fn action_point(&self) -> Option<P2> {
        self.highlight
            .as_ref()
            .and_then(|h| h.action)
            .and_then(|w| self.chart.point(w))
    }

    /// The charted points of the candidate cones (and the action).
    fn mode_points(&self, view: &ViewBox) -> Vec<P2> {
        self.modes
            .iter()
            .flat_map(|m| cone_section(&self.chart, &m.cone, view).points())
            .chain(self.action_point())
            .collect()
    }

    /// The overview's box: everything charted within [`OVERVIEW_LIMIT`].
    fn overview_box(&self) -> ViewBox {
        let search = ViewBox::square(OVERVIEW_LIMIT);
        let points = [&self.env_all, &self.hand_all]
            .into_iter()
            .flat_map(|c| cone_section(&self.chart, c, &search).points())
            .chain(self.mode_points(&search));
        ViewBox::around(points).map_or(ViewBox::square(1.0), |b| b.padded(0.06, 0.05))
    }

    /// The zoomed box: the candidate cones with room for their labels.
    fn zoom_box(&self) -> ViewBox {
        let search = ViewBox::square(OVERVIEW_LIMIT);
        ViewBox::around(self.mode_points(&search))
            .map_or_else(|| self.overview_box(), |b| b.padded(0.28, 0.05))
    }

    /// The picture as an SVG document.
    ///
    /// # Errors
    /// A drawing failure, in words (the SVG backend writes to memory, so none is expected).
    pub fn to_svg(&self) -> Result<String, String> {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
            root.fill(&WHITE).map_err(draw_error)?;
            let body = root.titled(&self.title(), (FONT, 24)).map_err(draw_error)?;
            let (left, right) = body.split_horizontally(LEFT_WIDTH);
            let (overview, legend) = left.split_vertically(OVERVIEW_HEIGHT);
            let zoom = self.zoom_box();
            let zoom_drawn = self.draw_panel(
                &right,
                Panel::Zoom,
                zoom,
                "candidate modes: C_m = C_e(m) ∩ C_h(m), label = mode letters (environment first) and Φ_g",
                None,
            )?;
            self.draw_panel(
                &overview,
                Panel::Overview,
                self.overview_box(),
                "overview: C_e, C_h and the candidate cones",
                Some(zoom_drawn),
            )?;
            self.draw_legend(&legend)?;
            root.present().map_err(draw_error)?;
        }
        Ok(svg)
    }

    /// Draws one chart; returns the box actually drawn (after fitting the aspect ratio).
    fn draw_panel(
        &self,
        area: &Area<'_>,
        panel: Panel,
        view: ViewBox,
        caption: &str,
        zoom_frame: Option<ViewBox>,
    ) -> Result<ViewBox, String> {
        let area = area.titled(caption, (FONT, 16)).map_err(draw_error)?;
        let (w, h) = area.dim_in_pixel();
        let plot_w = f64::from(w.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(1));
        let plot_h = f64::from(h.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(1));
        let view = view.with_aspect(plot_w, plot_h);
        let mut chart = ChartBuilder::on(&area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(view.x.0..view.x.1, view.y.0..view.y.1)
            .map_err(draw_error)?;
        let (x_desc, y_desc) = if panel == Panel::Zoom {
            (
                format!(
                    "gnomonic chart about a = {}: x = (r·e₁)/(r·a), e₁ = {}",
                    fmt_v3(self.chart.axis),
                    fmt_v3(self.chart.e1)
                ),
                format!("y = (r·e₂)/(r·a), e₂ = {}", fmt_v3(self.chart.e2)),
            )
        } else {
            (
                "gnomonic chart, x = (r·e₁)/(r·a)".to_owned(),
                "y = (r·e₂)/(r·a)".to_owned(),
            )
        };
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .x_labels(7)
            .y_labels(7)
            .x_label_formatter(&|x| fmt_tick(*x))
            .y_label_formatter(&|y| fmt_tick(*y))
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 15))
            .bold_line_style(RGBColor(222, 222, 222))
            .light_line_style(RGBColor(244, 244, 244))
            .draw()
            .map_err(draw_error)?;

        // The cones of all edges, filled.
        let hand = cone_section(&self.chart, &self.hand_all, &view);
        let env = cone_section(&self.chart, &self.env_all, &view);
        let fills = [
            (&hand, HAND_LINE, HAND_FILL.mix(0.45)),
            (&env, ENV_LINE, ENV_FILL.mix(0.55)),
        ];
        for (shape, line, fill) in fills {
            let look = Look {
                fill: Some(fill),
                ..Look::line(line, 1)
            };
            draw_shape(&mut chart, shape, &look)?;
        }

        // The force-controlled subspace under the cones of the modes.
        let force = self.force_shape(&view);
        // For n_af = 1 a wide ring, visible around the markers it may share its point with.
        let force_look = Look {
            dot: 15,
            ring: true,
            ..Look::line(FORCE, 2)
        };
        draw_shape(&mut chart, &force, &force_look)?;

        // The candidates, then the competitors, then the highlighted mode on top.
        let shapes: Vec<(Shape, &ModeCone)> = self
            .modes
            .iter()
            .map(|m| (cone_section(&self.chart, &m.cone, &view), m))
            .collect();
        for role in [Role::Candidate, Role::Competitor, Role::Highlighted] {
            for (shape, _) in shapes.iter().filter(|(_, m)| m.role == role) {
                if role != Role::Candidate {
                    // The ordinary outline underneath keeps the cone's own form visible.
                    draw_shape(&mut chart, shape, &Look::role(Role::Candidate))?;
                }
                let mut look = Look::role(role);
                if panel == Panel::Overview && role != Role::Highlighted {
                    look.dot = look.dot.min(5);
                }
                draw_shape(&mut chart, shape, &look)?;
            }
        }

        let action = self.action_point().filter(|p| view.contains(*p));
        if let Some(p) = action {
            chart
                .draw_series(std::iter::once(Cross::new(p, 9, ACTION.stroke_width(3))))
                .map_err(draw_error)?;
        }

        if let Some(frame) = zoom_frame {
            let corners = vec![
                (frame.x.0, frame.y.0),
                (frame.x.1, frame.y.0),
                (frame.x.1, frame.y.1),
                (frame.x.0, frame.y.1),
                (frame.x.0, frame.y.0),
            ];
            chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    corners,
                    5,
                    4,
                    ZOOM_FRAME.stroke_width(1),
                )))
                .map_err(draw_error)?;
        }

        // Labels, placed greedily around the markers.
        let bold = |size: u32, colour: &'static RGBColor| {
            TextStyle::from((FONT, size, FontStyle::Bold).into_font()).color(colour)
        };
        let plain = |size: u32, colour: &'static RGBColor| {
            TextStyle::from((FONT, size).into_font()).color(colour)
        };
        let mut placer = Placer::default();
        for (shape, m) in &shapes {
            if let Shape::Point(p) = shape {
                placer.mark(
                    chart.backend_coord(p),
                    f64::from(Look::role(m.role).dot) + 2.0,
                );
            }
        }
        if let Some(p) = action {
            placer.mark(chart.backend_coord(&p), 11.0);
        }
        if let Shape::Point(p) = &force {
            placer.mark(chart.backend_coord(p), f64::from(force_look.dot) + 2.0);
        }
        let mut label_all_edges = |chart: &mut Chart2d<'_, '_>,
                                   shape: &Shape,
                                   text: &str,
                                   colour: &'static RGBColor,
                                   pick: fn(P2) -> f64|
         -> Result<(), String> {
            // Just outside the vertex farthest in the `pick` direction.
            let Some(c) = shape.centroid() else {
                return Ok(());
            };
            let Some(v) = shape
                .points()
                .into_iter()
                .max_by(|a, b| pick(*a).total_cmp(&pick(*b)))
            else {
                return Ok(());
            };
            // Outside the vertex, or inside the cone where the view box cuts it.
            let on_frame = [
                v.0 - view.x.0,
                view.x.1 - v.0,
                v.1 - view.y.0,
                view.y.1 - v.1,
            ]
            .iter()
            .any(|d| d.abs() <= 1e-9 * (1.0 + v.0.abs() + v.1.abs()));
            let outward = (v.0 - c.0, v.1 - c.1);
            let dir = if on_frame {
                // Diagonally inwards, so that the label clears both edges at the corner.
                let inward = pixel_direction((-outward.0, -outward.1), (0.0, 1.0));
                let s = std::f64::consts::FRAC_1_SQRT_2;
                (s.copysign(inward.0), s.copysign(inward.1))
            } else {
                pixel_direction(outward, (0.0, -1.0))
            };
            placer.label(chart, v, &[dir], 8.0, &[(text, bold(19, colour), 17)])
        };
        if panel == Panel::Overview {
            label_all_edges(&mut chart, &hand, "C_h", &HAND_LINE, |p| -p.0)?;
            label_all_edges(&mut chart, &env, "C_e", &ENV_LINE, |p| p.1)?;
        } else {
            label_all_edges(&mut chart, &hand, "C_h", &HAND_LINE, |p| -p.0 + 0.01 * p.1)?;
            label_all_edges(&mut chart, &env, "C_e", &ENV_LINE, |p| p.1 + 0.01 * p.0)?;
            let centre = ViewBox::around(shapes.iter().flat_map(|(s, _)| s.points()))
                .map_or((0.0, 0.0), |b| {
                    ((b.x.0 + b.x.1) / 2.0, (b.y.0 + b.y.1) / 2.0)
                });
            // Polygons' labels sit at their centres; place them first.
            let mut order: Vec<&(Shape, &ModeCone)> = shapes.iter().collect();
            order.sort_by_key(|(s, _)| !matches!(s, Shape::Polygon(_)));
            for (shape, m) in order {
                let Some(c) = shape.centroid() else {
                    continue;
                };
                let colour: &'static RGBColor = match m.role {
                    Role::Candidate => &MODE_LINE,
                    Role::Highlighted => &HIGHLIGHT_COLOUR,
                    Role::Competitor => &COMPETITOR,
                };
                let phi = format!("Φ_g {}", fmt4(m.phi_g));
                let lines = [
                    (m.mode.as_str(), bold(18, colour), 16),
                    (phi.as_str(), plain(14, colour), 13),
                ];
                match shape {
                    Shape::Polygon(_) => placer.label(&mut chart, c, &[(0.0, 0.0)], 0.0, &lines)?,
                    _ => {
                        // Clear of the marker: a dot or ring is wider than a segment's stroke.
                        let offset = match shape {
                            Shape::Point(_) => 6.0 + f64::from(Look::role(m.role).dot),
                            _ => 12.0,
                        };
                        let out = pixel_direction((c.0 - centre.0, c.1 - centre.1), (0.0, -1.0));
                        placer.label(&mut chart, c, &sides_from(out), offset, &lines)?;
                    }
                }
            }
            if let Some(p) = action {
                let inward = pixel_direction((centre.0 - p.0, centre.1 - p.1), (0.0, -1.0));
                let lines = [("η_af", bold(18, &ACTION), 16)];
                placer.label(&mut chart, p, &sides_from(inward), 12.0, &lines)?;
            }
            if let Shape::Segment(a, b) = force {
                let (end, other) = if a.0 > b.0 { (a, b) } else { (b, a) };
                let inward = pixel_direction((other.0 - end.0, other.1 - end.1), (-1.0, 0.0));
                let dir = (inward.0, inward.1 - 0.9);
                let n = dir.0.hypot(dir.1);
                let lines = [("span F", bold(16, &FORCE), 14)];
                placer.label(
                    &mut chart,
                    end,
                    &sides_from((dir.0 / n, dir.1 / n)),
                    18.0,
                    &lines,
                )?;
            }
        }
        Ok(view)
    }

    /// The legend: one entry per kind of drawn element, and the chart's definition.
    fn draw_legend(&self, area: &Area<'_>) -> Result<(), String> {
        let text = |size: u32| TextStyle::from((FONT, size).into_font()).color(&BLACK);
        let x0 = 24;
        let tx = 76;
        let mut y = 16;
        let step = 27;
        let write = |s: &str, x: i32, y: i32, size: u32| -> Result<(), String> {
            area.draw(&Text::new(
                s.to_owned(),
                (x, y),
                text(size).pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .map_err(draw_error)
        };
        write("Legend", x0, y, 17)?;
        y += step;
        let swatch = |fill: RGBAColor, line: RGBColor, y: i32| -> Result<(), String> {
            let corners = vec![(x0, y - 8), (x0 + 40, y - 8), (x0 + 40, y + 8), (x0, y + 8)];
            area.draw(&Polygon::new(corners.clone(), fill.filled()))
                .map_err(draw_error)?;
            let mut closed = corners;
            closed.push((x0, y - 8));
            area.draw(&PathElement::new(closed, line.stroke_width(1)))
                .map_err(draw_error)
        };
        let line = |look: Look, y: i32| -> Result<(), String> {
            let points = vec![(x0, y), (x0 + 40, y)];
            let style = look.colour.stroke_width(look.width);
            if look.dashed {
                area.draw(&DashedPathElement::new(points, 9, 6, style))
            } else {
                area.draw(&PathElement::new(points, style))
            }
            .map_err(draw_error)
        };

        swatch(ENV_FILL.mix(0.55), ENV_LINE, y)?;
        write(
            "C_e: cone of all environment friction-cone edges, cone(J_eᵀ)",
            tx,
            y,
            14,
        )?;
        y += step;
        swatch(HAND_FILL.mix(0.45), HAND_LINE, y)?;
        write(
            "C_h: cone of all hand edges, cone(J_hᵀ) = MINUS the hand wrench cone",
            tx,
            y,
            14,
        )?;
        y += 18;
        write(
            "(rows of J_h are negated hand screws, ALGORITHMS.md §2.3; overlap = C_AF)",
            tx,
            y,
            13,
        )?;
        y += step;
        line(Look::role(Role::Candidate), y)?;
        area.draw(&Circle::new((x0 + 20, y), 4, MODE_LINE.filled()))
            .map_err(draw_error)?;
        write(
            "C_m of a candidate mode (Φ_g > 0): polygon, segment or dot",
            tx,
            y,
            14,
        )?;
        y += 18;
        write(
            "(3+, 2 or 1 extreme rays); label: mode letters and Φ_g",
            tx,
            y,
            13,
        )?;
        y += step;
        if let Some(h) = &self.highlight {
            line(Look::role(Role::Highlighted), y)?;
            let what = if h.stamped {
                "stamped mode (--mode)"
            } else {
                "selected mode (Algorithm 1)"
            };
            write(&format!("{}: {what}", h.mode), tx, y, 14)?;
            y += step;
            if !h.competitors.is_empty() {
                line(Look::role(Role::Competitor), y)?;
                area.draw(&Circle::new((x0 + 20, y), 7, COMPETITOR.stroke_width(3)))
                    .map_err(draw_error)?;
                write(
                    &format!(
                        "V-feasible competitors of {} (dashed; rings for one-ray cones):",
                        h.mode
                    ),
                    tx,
                    y,
                    14,
                )?;
                y += 18;
                write(&h.competitors.join(", "), tx, y, 13)?;
                y += step;
            }
            match (h.force_subspace, h.n_af) {
                (Some(ForceSubspace::Plane(_)), Some(n)) => {
                    line(Look::line(FORCE, 2), y)?;
                    write(
                        &format!(
                            "force-controlled subspace span F (n_af = {n}): a plane, so a line"
                        ),
                        tx,
                        y,
                        14,
                    )?;
                    y += step;
                }
                (Some(ForceSubspace::Line(_)), Some(n)) => {
                    area.draw(&Circle::new((x0 + 20, y), 9, FORCE.stroke_width(3)))
                        .map_err(draw_error)?;
                    write(
                        &format!(
                            "force-controlled subspace span F (n_af = {n}): a line, so a point (ring)"
                        ),
                        tx,
                        y,
                        14,
                    )?;
                    y += step;
                }
                (Some(ForceSubspace::Whole), _) => {
                    write(
                        "force-controlled subspace: the whole space (n_af = 3), not drawn",
                        tx,
                        y,
                        14,
                    )?;
                    y += step;
                }
                _ => {}
            }
            if h.action.is_some() {
                area.draw(&Cross::new((x0 + 20, y), 8, ACTION.stroke_width(3)))
                    .map_err(draw_error)?;
                write(
                    &format!(
                        "η_af: the action w = −Σ_k η_af,k F_k / K (K = {} N)",
                        self.force_magnitude
                    ),
                    tx,
                    y,
                    14,
                )?;
                y += step;
            }
        }
        let corners = vec![
            (x0, y - 8),
            (x0 + 40, y - 8),
            (x0 + 40, y + 8),
            (x0, y + 8),
            (x0, y - 8),
        ];
        area.draw(&DashedPathElement::new(
            corners,
            5,
            4,
            ZOOM_FRAME.stroke_width(1),
        ))
        .map_err(draw_error)?;
        write("region shown on the right", tx, y, 14)?;
        y += step + 6;
        write(
            "Gnomonic chart: the ray r is drawn at (r·e₁, r·e₂) / (r·a); lines = planes",
            x0,
            y,
            13,
        )?;
        y += 18;
        write(
            &format!(
                "through 0, cones = convex polygons. Axis a = {} =",
                fmt_v3(self.chart.axis)
            ),
            x0,
            y,
            13,
        )?;
        y += 18;
        write(
            &format!("{}; coordinates (f_x, f_y, τ/L).", self.axis_source),
            x0,
            y,
            13,
        )?;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// The command
// ---------------------------------------------------------------------------------------------

/// The flags of `sg plot`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scene file (JSON).
    pub scene: PathBuf,
    /// Highlight and stamp this mode (Procedure WrenchStamping) instead of Algorithm 1.
    #[arg(long)]
    pub mode: Option<String>,
    /// The SVG file to write.
    #[arg(long, value_name = "FILE")]
    pub svg: PathBuf,
}

impl Args {
    /// The request these flags make.
    pub fn request(&self) -> PlotRequest {
        PlotRequest {
            mode: self.mode.clone(),
            svg: self.svg.clone(),
        }
    }
}

/// What `sg plot` was asked to do, apart from the scene file.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotRequest {
    /// Highlight and stamp this mode instead of running Algorithm 1.
    pub mode: Option<String>,
    /// Where to write the SVG.
    pub svg: PathBuf,
}

/// Why `sg plot` wrote no picture.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The scene file could not be used.
    #[error(transparent)]
    Scene(#[from] SceneFileError),
    /// `--mode` does not fit the scene.
    #[error(transparent)]
    Mode(#[from] ModeArgError),
    /// The picture could not be made.
    #[error("{}: {source}", path.display())]
    Picture {
        /// The scene file.
        path: PathBuf,
        /// What failed.
        source: PictureError,
    },
    /// The SVG could not be drawn.
    #[error("{}: {message}", path.display())]
    Draw {
        /// The scene file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The SVG could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The SVG file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// `sg plot PATH …`: loads the scene, draws its cones and writes the SVG; returns a one-line
/// summary for stdout.
///
/// # Errors
/// [`PlotError`] naming the file and the problem.
pub fn run(path: &Path, request: &PlotRequest) -> Result<String, PlotError> {
    let scene = load_scene(path)?;
    let mode = match &request.mode {
        None => None,
        Some(text) => Some(parse_mode(path, &scene, text)?),
    };
    let picture = ConePicture::new(&scene, mode.as_ref()).map_err(|source| PlotError::Picture {
        path: path.to_owned(),
        source,
    })?;
    let svg = picture.to_svg().map_err(|message| PlotError::Draw {
        path: path.to_owned(),
        message,
    })?;
    std::fs::write(&request.svg, svg).map_err(|source| PlotError::Write {
        path: request.svg.clone(),
        source,
    })?;
    Ok(format!(
        "wrote {}: {} candidate cones; {}",
        request.svg.display(),
        picture.modes.len(),
        picture.status
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TIGHT: f64 = 1e-12;

    fn scene(name: &str) -> Scene {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../config/scenes")
            .join(name);
        load_scene(&path).expect("the shipped scene loads")
    }

    fn close(a: P2, b: P2, tol: f64) -> bool {
        (a.0 - b.0).abs() <= tol && (a.1 - b.1).abs() <= tol
    }

    #[test]
    fn a_ray_maps_to_its_chart_point() {
        let chart = Chart::about([0.0, 2.0, 0.0]).expect("a chart");
        assert_eq!(chart.e1, [1.0, 0.0, 0.0]);
        assert_eq!(chart.e2, [0.0, 0.0, 1.0]);
        let p = chart.point([0.2, 2.0, -0.4]).expect("in front");
        assert!(close(p, (0.1, -0.2), TIGHT), "{p:?}");
        // The chart point lifts back to the same ray.
        let r = chart.lift(p);
        let u = unit(r).expect("non-zero");
        let v = unit([0.2, 2.0, -0.4]).expect("non-zero");
        assert!(norm(sum(u, scaled(v, -1.0))) <= TIGHT);
    }

    #[test]
    fn the_axis_maps_to_the_origin_and_the_frame_is_orthonormal() {
        for axis in [
            [0.0, 1.0, 0.0],
            [0.3, 0.9, -0.2],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, -1.0],
            [-0.5, 0.1, 0.7],
        ] {
            let chart = Chart::about(axis).expect("a chart");
            let p = chart.point(axis).expect("the axis is in front");
            assert!(close(p, (0.0, 0.0), TIGHT), "{axis:?} → {p:?}");
            for (a, b, expected) in [
                (chart.e1, chart.e1, 1.0),
                (chart.e2, chart.e2, 1.0),
                (chart.axis, chart.axis, 1.0),
                (chart.e1, chart.e2, 0.0),
                (chart.e1, chart.axis, 0.0),
                (chart.e2, chart.axis, 0.0),
            ] {
                assert!((dot(a, b) - expected).abs() <= TIGHT, "{axis:?}");
            }
        }
        assert_eq!(Chart::about([0.0; 3]), None);
        assert_eq!(Chart::about([f64::NAN, 1.0, 0.0]), None);
    }

    #[test]
    fn rays_behind_the_horizon_are_not_charted() {
        let chart = Chart::about([0.0, 1.0, 0.0]).expect("a chart");
        assert_eq!(chart.point([0.0, -1.0, 0.0]), None);
        assert_eq!(chart.point([1.0, 0.0, 0.3]), None);
        assert_eq!(chart.point([f64::NAN, 1.0, 0.0]), None);
    }

    #[test]
    fn a_square_pyramid_is_its_square() {
        // Generators (±1, 1, ±1); inward facet normals (±1, 1, 0)/√2 and (0, 1, ±1)/√2.
        let chart = Chart::about([0.0, 1.0, 0.0]).expect("a chart");
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let normals = [[s, s, 0.0], [-s, s, 0.0], [0.0, s, s], [0.0, s, -s]];
        let generators = [
            [1.0, 1.0, 1.0],
            [1.0, 1.0, -1.0],
            [-1.0, 1.0, 1.0],
            [-1.0, 1.0, -1.0],
        ];
        let shape = section(&chart, 3, &generators, &normals, &ViewBox::square(3.0));
        let Shape::Polygon(v) = &shape else {
            panic!("a polygon: {shape:?}");
        };
        assert_eq!(v.len(), 4, "{v:?}");
        for g in generators {
            let p = chart.point(g).expect("in front");
            assert!(v.iter().any(|q| close(*q, p, 1e-9)), "{p:?} in {v:?}");
        }
        // A smaller view box clips it to the box.
        let clipped = section(&chart, 3, &generators, &normals, &ViewBox::square(0.5));
        assert_eq!(clipped.points().len(), 4);
        assert!(clipped.contains((0.5, 0.5), 1e-9));
    }

    #[test]
    fn a_cones_polygon_contains_the_chart_point_of_its_mean_ray() {
        let scene = scene("cube_palm.json");
        let picture = ConePicture::new(&scene, None).expect("a picture");
        let view = ViewBox::square(OVERVIEW_LIMIT);
        let mut cones: Vec<&Cone3> = vec![&picture.env_all, &picture.hand_all];
        cones.extend(picture.modes.iter().map(|m| &m.cone));
        assert_eq!(cones.len(), 15);
        for cone in cones {
            let rays: Vec<V3> = cone.generators().iter().map(v3).collect();
            let mean = mean_ray(&rays).expect("pointed cones have a mean ray");
            let p = picture.chart.point(mean).expect("in front");
            let shape = cone_section(&picture.chart, cone, &view);
            let expected_vertices = cone.extreme_rays().count();
            match (&shape, expected_vertices) {
                (Shape::Point(_), 1) | (Shape::Segment(..), 2) => {}
                (Shape::Polygon(v), n) if v.len() == n => {}
                _ => panic!("{shape:?} for {expected_vertices} rays"),
            }
            assert!(shape.contains(p, 1e-9), "{p:?} not in {shape:?}");
            // Every generator's chart point is in the shape too.
            for g in &rays {
                let q = picture.chart.point(*g).expect("in front");
                assert!(shape.contains(q, 1e-9), "{q:?} not in {shape:?}");
            }
        }
    }

    #[test]
    fn the_cube_all_fixed_cone_is_the_hexagon_of_section_4_4() {
        let scene = scene("cube_palm.json");
        let picture = ConePicture::new(&scene, None).expect("a picture");
        let ffff = picture
            .modes
            .iter()
            .find(|m| m.mode == "ffff")
            .expect("ffff is a candidate");
        let shape = cone_section(&picture.chart, &ffff.cone, &ViewBox::square(1.0));
        let Shape::Polygon(v) = shape else {
            panic!("ffff is a polygon");
        };
        assert_eq!(v.len(), 6);
        // By symmetry the axis is f_y, so the chart is (f_x/f_y, (τ/L)/f_y).
        assert!(norm(sum(picture.chart.axis, [0.0, -1.0, 0.0])) <= 1e-9);
        for (fx, fy, tz) in [
            (-0.241938, 0.967752, 0.070162),
            (0.0, 0.989650, 0.143499),
            (-0.240171, 0.960684, -0.139299),
        ] {
            let p = (fx / fy, tz / fy);
            assert!(v.iter().any(|q| close(*q, p, 1e-5)), "{p:?} in {v:?}");
        }
    }

    #[test]
    fn a_plane_trace_passes_through_the_charts_of_its_rays() {
        let chart = Chart::about([0.1, 1.0, 0.05]).expect("a chart");
        let normal = unit([0.2, -0.3, 1.0]).expect("non-zero");
        let Shape::Segment(a, b) = plane_trace(&chart, normal, &ViewBox::square(2.0)) else {
            panic!("a segment");
        };
        for p in [a, b] {
            assert!(dot(normal, chart.lift(p)).abs() <= 1e-12);
        }
        // A plane orthogonal to the axis has no trace.
        assert_eq!(
            plane_trace(&chart, chart.axis, &ViewBox::square(2.0)),
            Shape::Empty
        );
    }

    #[test]
    fn p1_highlights_sfff_with_its_competitors_plane_and_action() {
        let scene = scene("cube_palm_p1_pivot_e2.json");
        let picture = ConePicture::new(&scene, None).expect("a picture");
        let h = picture.highlight.as_ref().expect("a selected mode");
        assert_eq!(h.mode, "sfff");
        assert_eq!(
            h.competitors,
            ["sfsf", "slff", "rrsf", "llfs", "llff", "ffsf"]
        );
        assert_eq!(h.n_af, Some(2));
        let roles = |role| picture.modes.iter().filter(|m| m.role == role).count();
        assert_eq!(
            (
                roles(Role::Highlighted),
                roles(Role::Competitor),
                roles(Role::Candidate)
            ),
            (1, 6, 6)
        );
        let Some(ForceSubspace::Plane(n)) = h.force_subspace else {
            panic!("n_af = 2 is a plane");
        };
        let w = h.action.expect("an action");
        // The action is in the force-controlled plane, and its chart point on the plane's line.
        assert!(dot(n, w).abs() <= 1e-9);
        let p = picture.chart.point(w).expect("in front");
        let view = ViewBox::square(1.0);
        assert!(plane_trace(&picture.chart, n, &view).contains(p, 1e-9));
        // w = −Σ η_k F_k / K with η = (−14.876682, 0.249591) lies on sfff's segment (§8.4).
        let sfff = picture
            .modes
            .iter()
            .find(|m| m.role == Role::Highlighted)
            .expect("highlighted");
        assert!(cone_section(&picture.chart, &sfff.cone, &view).contains(p, 1e-6));
        assert!(picture.title().contains("Algorithm 1 selects sfff"));
    }

    #[test]
    fn a_mode_that_is_not_a_candidate_is_refused() {
        let scene = scene("cube_palm_p1_pivot_e2.json");
        let mode: Mode = "sfrr".parse().expect("letters");
        let err = ConePicture::new(&scene, Some(&mode)).expect_err("not a candidate");
        assert!(err.to_string().starts_with("mode sfrr is "), "{err}");
        let mode: Mode = "sfff".parse().expect("letters");
        let picture = ConePicture::new(&scene, Some(&mode)).expect("a candidate");
        assert!(picture.title().contains("WrenchStamping of sfff"));
    }

    #[test]
    fn view_boxes_pad_and_keep_the_aspect() {
        let b = ViewBox::around([(0.0, 0.0), (2.0, 1.0)]).expect("a box");
        assert_eq!(b.x, (0.0, 2.0));
        let p = b.padded(0.5, 0.0);
        assert_eq!(p.x, (-1.0, 3.0));
        assert_eq!(p.y, (-1.0, 2.0));
        let a = b.with_aspect(100.0, 100.0);
        assert_eq!(a.y, (-0.5, 1.5));
        assert_eq!(ViewBox::around(std::iter::empty()), None);
    }
}
