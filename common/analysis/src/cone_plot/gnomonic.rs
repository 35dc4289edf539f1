//! The chart layer of `sg plot`: the gnomonic projection of the scaled wrench space
//! `(f_x, f_y, τ/L)` and the chart images of cones and planes, as pure geometry on
//! `nalgebra` vectors (rays are [`Vector3`], chart points [`Vector2`]).
//!
//! A cone is a set of rays, so it is drawn on a **gnomonic chart**: the ray `r` is drawn at
//! `(r·e₁, r·e₂) / (r·a)` on the plane tangent to the unit sphere at the axis `a`. Great circles
//! map to lines, so every pointed cone of the front hemisphere becomes a convex polygon, a
//! two-ray cone a segment and a one-ray cone a dot; a plane through the origin becomes a line.
//! [`section`] and [`plane_trace`] compute those images inside a [`ViewBox`] by half-plane
//! clipping, so the picture and SVG layers never do chart arithmetic of their own.
//!
//! The SVG must not change by a bit, so every formula keeps the operations (and their order) of
//! the hand-written arrays it replaced. `nalgebra`'s `dot`, `cross`, `perp`, `+`, `-` and `* s`
//! are those same operations for 2- and 3-vectors (`dot` is `a₀b₀ + a₁b₁ (+ a₂b₂)`, summed left to
//! right), and `norm()` is `sqrt(0 + a·a)`, the same number since `a·a` is never `-0`. Where
//! `nalgebra` would round differently (`normalize`, and `norm` in place of `hypot`), the explicit
//! formula stays, with a comment.

use nalgebra::{Vector2, Vector3};
use sg_mechanics::Cone3;

/// A ray is charted only if `r·a > HORIZON·|r|` (it is in the open front hemisphere).
pub const HORIZON: f64 = 1e-6;

/// Slack of the chart's half-plane tests (chart units; chart coordinates are O(1)).
const CLIP_SLACK: f64 = 1e-12;

/// A normal closer than this to every generator of a rank-2 cone is its plane's normal.
const PLANE_TOLERANCE: f64 = 1e-7;

/// `a / |a|`, or `None` for a (nearly) zero or non-finite vector.
///
/// Multiplies by `1 / |a|` rather than dividing by `|a|` (`nalgebra`'s `normalize`): the two
/// round differently, and the picture's numbers (and the SVG) were made with the former.
pub(crate) fn unit(a: Vector3<f64>) -> Option<Vector3<f64>> {
    let n = a.norm();
    (n.is_finite() && n > 1e-12).then(|| a * (1.0 / n))
}

/// The distance between two chart points, `hypot(Δx, Δy)`.
///
/// Not `(a - b).norm()`: `norm` is `sqrt(Δx² + Δy²)`, which can differ from `hypot` in the last
/// bit (and with it a vertex of the SVG).
fn distance(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let d = a - b;
    d.x.hypot(d.y)
}

/// The normalized mean of `rays` (each normalized first), if it is not zero.
pub fn mean_ray<'a>(rays: impl IntoIterator<Item = &'a Vector3<f64>>) -> Option<Vector3<f64>> {
    let total = rays
        .into_iter()
        .filter_map(|r| unit(*r))
        .fold(Vector3::zeros(), |sum, r| sum + r);
    unit(total)
}

/// The chart half-plane `n·p + c ≥ 0` (`n = normal`, `c = offset`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct HalfPlane {
    normal: Vector2<f64>,
    offset: f64,
}

impl HalfPlane {
    /// `n·p + c`: positive inside, zero on the boundary line.
    fn value(&self, p: Vector2<f64>) -> f64 {
        self.normal.dot(&p) + self.offset
    }
}

/// A gnomonic chart: the plane tangent to the unit sphere at `axis`, with the orthonormal frame
/// `(e1, e2, axis)`. The ray `r` is drawn at `(r·e1, r·e2) / (r·axis)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chart {
    /// The unit axis `a`: the chart's origin.
    pub axis: Vector3<f64>,
    /// The chart's first (horizontal) direction: the `f_x` axis made orthogonal to `a` (the
    /// `τ/L` axis if `a` is nearly along `f_x`).
    pub e1: Vector3<f64>,
    /// The chart's second (vertical) direction, `±a × e1`, with a non-negative `τ/L` component.
    pub e2: Vector3<f64>,
}

impl Chart {
    /// The chart about `axis` (any non-zero length); `None` for a zero or non-finite axis.
    pub fn about(axis: Vector3<f64>) -> Option<Self> {
        let a = unit(axis)?;
        let e1 = [Vector3::x(), Vector3::z(), Vector3::y()]
            .into_iter()
            .map(|v| v + a * -v.dot(&a))
            .find(|t| t.norm() > 0.1)
            .and_then(unit)?;
        let mut e2 = a.cross(&e1);
        if e2.z < 0.0 {
            e2 *= -1.0;
        }
        Some(Self { axis: a, e1, e2 })
    }

    /// The chart point of the ray `r`; `None` when `r` is not in the front hemisphere.
    pub fn point(&self, r: Vector3<f64>) -> Option<Vector2<f64>> {
        let depth = r.dot(&self.axis);
        // A NaN compares as `None`, so it is not charted either.
        if depth.partial_cmp(&(HORIZON * r.norm())) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        Some(Vector2::new(
            r.dot(&self.e1) / depth,
            r.dot(&self.e2) / depth,
        ))
    }

    /// The ray drawn at `p` (not normalized): `p.x·e1 + p.y·e2 + a`.
    pub fn lift(&self, p: Vector2<f64>) -> Vector3<f64> {
        self.e1 * p.x + self.e2 * p.y + self.axis
    }

    /// The chart half-plane of the rays with `n·r ≥ 0`.
    fn half_plane(&self, n: Vector3<f64>) -> HalfPlane {
        HalfPlane {
            normal: Vector2::new(n.dot(&self.e1), n.dot(&self.e2)),
            offset: n.dot(&self.axis),
        }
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
    pub fn around(points: impl IntoIterator<Item = Vector2<f64>>) -> Option<Self> {
        points.into_iter().fold(None, |acc: Option<Self>, p| {
            Some(match acc {
                None => Self {
                    x: (p.x, p.x),
                    y: (p.y, p.y),
                },
                Some(b) => Self {
                    x: (b.x.0.min(p.x), b.x.1.max(p.x)),
                    y: (b.y.0.min(p.y), b.y.1.max(p.y)),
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

    /// The centre of the box.
    pub fn centre(&self) -> Vector2<f64> {
        Vector2::new((self.x.0 + self.x.1) / 2.0, (self.y.0 + self.y.1) / 2.0)
    }

    /// Whether `p` is inside (with a small slack).
    pub fn contains(&self, p: Vector2<f64>) -> bool {
        self.half_planes().iter().all(|h| h.value(p) >= -CLIP_SLACK)
    }

    fn corners(&self) -> Vec<Vector2<f64>> {
        vec![
            Vector2::new(self.x.0, self.y.0),
            Vector2::new(self.x.1, self.y.0),
            Vector2::new(self.x.1, self.y.1),
            Vector2::new(self.x.0, self.y.1),
        ]
    }

    fn half_planes(&self) -> [HalfPlane; 4] {
        let h = |nx: f64, ny: f64, offset: f64| HalfPlane {
            normal: Vector2::new(nx, ny),
            offset,
        };
        [
            h(1.0, 0.0, -self.x.0),
            h(-1.0, 0.0, self.x.1),
            h(0.0, 1.0, -self.y.0),
            h(0.0, -1.0, self.y.1),
        ]
    }
}

/// The part of a cone (or plane) drawn in a view box.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Nothing of it is visible.
    Empty,
    /// A one-ray cone.
    Point(Vector2<f64>),
    /// A two-ray cone, or a plane's trace.
    Segment(Vector2<f64>, Vector2<f64>),
    /// A full-dimensional cone: a convex polygon, counter-clockwise.
    Polygon(Vec<Vector2<f64>>),
}

impl Shape {
    /// The vertices (none for [`Shape::Empty`]).
    pub fn points(&self) -> Vec<Vector2<f64>> {
        match self {
            Shape::Empty => Vec::new(),
            Shape::Point(p) => vec![*p],
            Shape::Segment(a, b) => vec![*a, *b],
            Shape::Polygon(v) => v.clone(),
        }
    }

    /// The mean of the vertices.
    pub fn centroid(&self) -> Option<Vector2<f64>> {
        let points = self.points();
        let n = points.len() as f64;
        (!points.is_empty()).then(|| points.iter().fold(Vector2::zeros(), |sum, p| sum + p) / n)
    }

    /// Whether `p` lies in the shape, up to `slack` (chart units).
    pub fn contains(&self, p: Vector2<f64>, slack: f64) -> bool {
        match self {
            Shape::Empty => false,
            Shape::Point(q) => distance(p, *q) <= slack,
            Shape::Segment(a, b) => distance_to_segment(p, *a, *b) <= slack,
            Shape::Polygon(v) => (0..v.len()).all(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                let e = b - a;
                // `hypot`, not `e.norm()` (see `distance`).
                let len = e.x.hypot(e.y);
                len <= f64::MIN_POSITIVE || e.perp(&(p - a)) / len >= -slack
            }),
        }
    }
}

fn distance_to_segment(p: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let e = b - a;
    let len2 = e.dot(&e);
    let t = if len2 <= f64::MIN_POSITIVE {
        0.0
    } else {
        ((p - a).dot(&e) / len2).clamp(0.0, 1.0)
    };
    let d = (p - a) - e * t;
    // `hypot`, not `d.norm()` (see `distance`).
    d.x.hypot(d.y)
}

/// One Sutherland–Hodgman step: the part of the convex polygon in the half-plane `h`.
fn clip(polygon: &[Vector2<f64>], h: HalfPlane) -> Vec<Vector2<f64>> {
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for (i, &p) in polygon.iter().enumerate() {
        let q = polygon[(i + 1) % polygon.len()];
        let (fp, fq) = (h.value(p), h.value(q));
        let (inside_p, inside_q) = (fp >= -CLIP_SLACK, fq >= -CLIP_SLACK);
        if inside_p {
            out.push(p);
        }
        if inside_p != inside_q {
            let t = fp / (fp - fq);
            out.push(p + (q - p) * t);
        }
    }
    out
}

/// A clipped polygon as a [`Shape`]: duplicates removed, collapsed when degenerate.
fn polygon_shape(mut vertices: Vec<Vector2<f64>>) -> Shape {
    let close = |a: Vector2<f64>, b: Vector2<f64>| distance(a, b) <= 1e-10;
    vertices.dedup_by(|a, b| close(*a, *b));
    while vertices.len() > 1 && close(vertices[0], vertices[vertices.len() - 1]) {
        vertices.pop();
    }
    let area2: f64 = (0..vertices.len())
        .map(|i| vertices[i].perp(&vertices[(i + 1) % vertices.len()]))
        .sum();
    match vertices.len() {
        0 => Shape::Empty,
        1 => Shape::Point(vertices[0]),
        _ if area2.abs() <= 1e-14 => {
            // A sliver: the two vertices farthest apart.
            let mut best = (0.0, vertices[0], vertices[1]);
            for (i, &a) in vertices.iter().enumerate() {
                for &b in &vertices[i + 1..] {
                    let d = distance(a, b);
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

/// The line `n·p + c = 0` of `line` inside `view` and the half-planes `bounds`.
fn clip_line(line: HalfPlane, bounds: &[HalfPlane], view: &ViewBox) -> Shape {
    let m = line.normal.dot(&line.normal);
    if m.is_nan() || m <= 1e-24 {
        // The plane is (nearly) the horizon plane: nothing of it is in the chart.
        return Shape::Empty;
    }
    // `(n·(−c)) / m`, multiplied before dividing: `n·(−c / m)` would round differently.
    let p0 = line.normal * -line.offset / m;
    let d = Vector2::new(-line.normal.y, line.normal.x) / m.sqrt();
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for h in view.half_planes().iter().chain(bounds) {
        let k = h.normal.dot(&d);
        let v = h.value(p0);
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
    let at = |s: f64| p0 + d * s;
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
    generators: &[Vector3<f64>],
    normals: &[Vector3<f64>],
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
            let in_plane =
                |n: &Vector3<f64>| generators.iter().all(|g| n.dot(g).abs() <= PLANE_TOLERANCE);
            let Some(nu) = normals.iter().find(|n| in_plane(n)) else {
                return Shape::Empty;
            };
            let bounds: Vec<HalfPlane> = normals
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
    let normals: Vec<Vector3<f64>> = cone.half_spaces().iter().map(|h| h.normal).collect();
    section(chart, cone.rank(), cone.generators(), &normals, view)
}

/// The trace in `view` of the plane through the origin with normal `normal`: a line of the chart.
pub fn plane_trace(chart: &Chart, normal: Vector3<f64>, view: &ViewBox) -> Shape {
    clip_line(chart.half_plane(normal), &[], view)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TIGHT: f64 = 1e-12;

    fn close(a: Vector2<f64>, b: Vector2<f64>, tol: f64) -> bool {
        (a.x - b.x).abs() <= tol && (a.y - b.y).abs() <= tol
    }

    #[test]
    fn a_ray_maps_to_its_chart_point() {
        let chart = Chart::about(Vector3::new(0.0, 2.0, 0.0)).expect("a chart");
        assert_eq!(chart.e1, Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(chart.e2, Vector3::new(0.0, 0.0, 1.0));
        let p = chart.point(Vector3::new(0.2, 2.0, -0.4)).expect("in front");
        assert!(close(p, Vector2::new(0.1, -0.2), TIGHT), "{p:?}");
        // The chart point lifts back to the same ray.
        let r = chart.lift(p);
        let u = unit(r).expect("non-zero");
        let v = unit(Vector3::new(0.2, 2.0, -0.4)).expect("non-zero");
        assert!((u - v).norm() <= TIGHT);
    }

    #[test]
    fn the_axis_maps_to_the_origin_and_the_frame_is_orthonormal() {
        for axis in [
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.3, 0.9, -0.2),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(-0.5, 0.1, 0.7),
        ] {
            let chart = Chart::about(axis).expect("a chart");
            let p = chart.point(axis).expect("the axis is in front");
            assert!(close(p, Vector2::zeros(), TIGHT), "{axis:?} → {p:?}");
            for (a, b, expected) in [
                (chart.e1, chart.e1, 1.0),
                (chart.e2, chart.e2, 1.0),
                (chart.axis, chart.axis, 1.0),
                (chart.e1, chart.e2, 0.0),
                (chart.e1, chart.axis, 0.0),
                (chart.e2, chart.axis, 0.0),
            ] {
                assert!((a.dot(&b) - expected).abs() <= TIGHT, "{axis:?}");
            }
        }
        assert_eq!(Chart::about(Vector3::zeros()), None);
        assert_eq!(Chart::about(Vector3::new(f64::NAN, 1.0, 0.0)), None);
    }

    #[test]
    fn rays_behind_the_horizon_are_not_charted() {
        let chart = Chart::about(Vector3::new(0.0, 1.0, 0.0)).expect("a chart");
        assert_eq!(chart.point(Vector3::new(0.0, -1.0, 0.0)), None);
        assert_eq!(chart.point(Vector3::new(1.0, 0.0, 0.3)), None);
        assert_eq!(chart.point(Vector3::new(f64::NAN, 1.0, 0.0)), None);
    }

    #[test]
    fn a_square_pyramid_is_its_square() {
        // Generators (±1, 1, ±1); inward facet normals (±1, 1, 0)/√2 and (0, 1, ±1)/√2.
        let chart = Chart::about(Vector3::new(0.0, 1.0, 0.0)).expect("a chart");
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let normals = [
            Vector3::new(s, s, 0.0),
            Vector3::new(-s, s, 0.0),
            Vector3::new(0.0, s, s),
            Vector3::new(0.0, s, -s),
        ];
        let generators = [
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(1.0, 1.0, -1.0),
            Vector3::new(-1.0, 1.0, 1.0),
            Vector3::new(-1.0, 1.0, -1.0),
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
        assert!(clipped.contains(Vector2::new(0.5, 0.5), 1e-9));
    }

    #[test]
    fn a_plane_trace_passes_through_the_charts_of_its_rays() {
        let chart = Chart::about(Vector3::new(0.1, 1.0, 0.05)).expect("a chart");
        let normal = unit(Vector3::new(0.2, -0.3, 1.0)).expect("non-zero");
        let Shape::Segment(a, b) = plane_trace(&chart, normal, &ViewBox::square(2.0)) else {
            panic!("a segment");
        };
        for p in [a, b] {
            assert!(normal.dot(&chart.lift(p)).abs() <= 1e-12);
        }
        // A plane orthogonal to the axis has no trace.
        assert_eq!(
            plane_trace(&chart, chart.axis, &ViewBox::square(2.0)),
            Shape::Empty
        );
    }

    #[test]
    fn view_boxes_pad_and_keep_the_aspect() {
        let b = ViewBox::around([Vector2::new(0.0, 0.0), Vector2::new(2.0, 1.0)]).expect("a box");
        assert_eq!(b.x, (0.0, 2.0));
        let p = b.padded(0.5, 0.0);
        assert_eq!(p.x, (-1.0, 3.0));
        assert_eq!(p.y, (-1.0, 2.0));
        let a = b.with_aspect(100.0, 100.0);
        assert_eq!(a.y, (-0.5, 1.5));
        assert_eq!(ViewBox::around(std::iter::empty()), None);
    }
}
