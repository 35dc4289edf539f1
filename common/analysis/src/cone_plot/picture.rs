//! The picture layer of `sg plot`: what is drawn for one scene, as plain data and without
//! `plotters`: the cones of all edges `C_e` and `C_h`, every candidate mode's cone with its role
//! (candidate, the highlighted mode, its V-feasible competitors), the force-controlled subspace
//! and the action `η_af` of the highlighted mode's HFVC, the chart they are drawn on, the region
//! each chart shows, and the colours, strokes, labels and legend entries.
//!
//! [`ConePicture::new`] runs the planner (Algorithm 1, or WrenchStamping for `--mode`) and keeps
//! what the picture needs; [`ConePicture::shapes_in`] clips it all to a view box with the chart
//! layer ([`super::gnomonic`]). The SVG layer ([`super::svg`]) only lays this out in pixels.

use nalgebra::{Vector2, Vector3};
use sg_mechanics::Stamped;
use sg_mechanics::{
    Cone3, ConeError, ContactJacobians, Mode, PlanError, PlanStatus, PlannerSettings, Scene, plan,
    stamp_mode,
};
use thiserror::Error;

use super::gnomonic::{Chart, Shape, ViewBox, cone_section, mean_ray, plane_trace, unit};

// ---------------------------------------------------------------------------------------------
// Colours, strokes and labels
// ---------------------------------------------------------------------------------------------

/// An opaque colour, `(red, green, blue)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// A translucent fill.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fill {
    /// The colour.
    pub colour: Rgb,
    /// Its opacity, 0 (transparent) to 1.
    pub opacity: f64,
}

/// Outline of `C_e`.
const ENV_LINE: Rgb = Rgb(33, 113, 181);
const ENV_FILL: Rgb = Rgb(158, 202, 225);
/// Outline of `C_h`.
const HAND_LINE: Rgb = Rgb(217, 72, 1);
const HAND_FILL: Rgb = Rgb(253, 174, 107);
/// Outline of an ordinary candidate's cone.
const MODE_LINE: Rgb = Rgb(60, 60, 60);
/// Used only for the highlighted mode (tests look for it).
pub const HIGHLIGHT_COLOUR: Rgb = Rgb(200, 16, 46);
/// Stroke width of the highlighted mode's cone.
pub const HIGHLIGHT_WIDTH: u32 = 6;
/// The competitors' colour.
const COMPETITOR: Rgb = Rgb(118, 42, 131);
/// The force-controlled subspace's colour.
pub const FORCE: Rgb = Rgb(35, 139, 69);
/// The action's colour.
pub const ACTION: Rgb = Rgb(0, 0, 0);
/// The frame of the zoomed region, drawn in the overview.
pub const ZOOM_FRAME: Rgb = Rgb(120, 120, 120);

/// How a shape is stroked (widths and radii in pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// Stroke colour, also of a point's dot or ring.
    pub colour: Rgb,
    /// The fill of a polygon, if any.
    pub fill: Option<Fill>,
    /// Stroke width.
    pub width: u32,
    /// Whether the stroke is dashed.
    pub dashed: bool,
    /// Radius of a point's dot or ring.
    pub dot: u32,
    /// Whether a point is a ring rather than a filled dot.
    pub ring: bool,
}

impl Look {
    /// A solid stroke of `width` (a point: a filled dot a little wider).
    pub const fn line(colour: Rgb, width: u32) -> Self {
        Self {
            colour,
            fill: None,
            width,
            dashed: false,
            dot: width + 2,
            ring: false,
        }
    }

    /// How a candidate mode's cone of `role` is drawn.
    pub const fn role(role: Role) -> Self {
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

/// `C_e`, filled.
pub const ENV_LOOK: Look = Look {
    fill: Some(Fill {
        colour: ENV_FILL,
        opacity: 0.55,
    }),
    ..Look::line(ENV_LINE, 1)
};

/// `C_h`, filled.
pub const HAND_LOOK: Look = Look {
    fill: Some(Fill {
        colour: HAND_FILL,
        opacity: 0.45,
    }),
    ..Look::line(HAND_LINE, 1)
};

/// The force-controlled subspace: a line, or for `n_af = 1` a wide ring, visible around the
/// markers it may share its point with.
pub const FORCE_LOOK: Look = Look {
    dot: 15,
    ring: true,
    ..Look::line(FORCE, 2)
};

/// The label of `C_e`.
pub const ENV_LABEL: &str = "C_e";
/// The label of `C_h`.
pub const HAND_LABEL: &str = "C_h";
/// The label of the action's marker.
pub const ACTION_LABEL: &str = "η_af";
/// The label of the force-controlled plane's line.
pub const FORCE_LABEL: &str = "span F";

/// `x` with 4 decimals, `∞` when infinite.
pub(super) fn fmt4(x: f64) -> String {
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

/// A direction as `(x, y, z)` with 3 decimals.
pub(super) fn fmt_v3(v: &Vector3<f64>) -> String {
    format!(
        "({:.3}, {:.3}, {:.3})",
        round3(v.x),
        round3(v.y),
        round3(v.z)
    )
}

// ---------------------------------------------------------------------------------------------
// The cones of a scene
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

impl ModeCone {
    /// The second line of the cone's label (the first is the mode letters).
    pub fn phi_label(&self) -> String {
        format!("Φ_g {}", fmt4(self.phi_g))
    }
}

/// The force-controlled subspace `span(F)` of an HFVC, as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceSubspace {
    /// `n_af = 1`: the line `±F₀`, a point of the chart.
    Line(Vector3<f64>),
    /// `n_af = 2`: the plane with this unit normal (`F₀ × F₁`), a line of the chart.
    Plane(Vector3<f64>),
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
    pub action: Option<Vector3<f64>>,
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
        let solution = outcome.and_then(|o| o.result.solution());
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
            let rows = |s: &sg_mechanics::Solution| -> Vec<Vector3<f64>> {
                (0..s.hfvc.n_af)
                    .map(|k| {
                        Vector3::new(s.hfvc.r_a[(k, 0)], s.hfvc.r_a[(k, 1)], s.hfvc.r_a[(k, 2)])
                    })
                    .collect()
            };
            let force_subspace = solution.and_then(|s| match rows(s)[..] {
                [f0] => Some(ForceSubspace::Line(f0)),
                [f0, f1] => unit(f0.cross(&f1)).map(ForceSubspace::Plane),
                [_, _, _] => Some(ForceSubspace::Whole),
                _ => None,
            });
            let action = solution.and_then(|s| {
                let w = rows(s)
                    .iter()
                    .zip(&s.eta_af)
                    .fold(Vector3::zeros(), |w, (f, eta)| {
                        w + f * (-eta / scene.force_magnitude)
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
                Stamped::Solved(s) => format!(
                    "WrenchStamping of {m}: Φ_g {}, Φ_c {}, Ψ {}",
                    fmt4(s.phi_g),
                    fmt4(s.phi_c),
                    fmt4(s.psi)
                ),
                Stamped::Rejected(why) => {
                    format!("WrenchStamping of {m}: rejected ({})", why.reason())
                }
            },
            (None, Some(o), _) => match &o.result {
                Stamped::Solved(s) => format!(
                    "Algorithm 1 selects {}: Φ_g {}, Φ_c {}, Ψ {}",
                    o.mode,
                    fmt4(s.phi_g),
                    fmt4(s.phi_c),
                    fmt4(s.psi)
                ),
                Stamped::Rejected(why) => format!("Algorithm 1: {} ({})", o.mode, why.reason()),
            },
            (_, None, _) => "Algorithm 1: no feasible mode for the goal".to_owned(),
        };

        let all_fixed = env_all
            .intersection(&hand_all, tol)
            .ok()
            .filter(|c| !c.is_zero());
        let fixed_axis = all_fixed.and_then(|c| mean_ray(c.extreme_rays()));
        let every_ray = modes
            .iter()
            .flat_map(|m| m.cone.generators())
            .chain(env_all.generators())
            .chain(hand_all.generators());
        let (axis, axis_source) = match (fixed_axis, mean_ray(every_ray)) {
            (Some(a), _) => (a, "the mean ray of the all-fixed cone C_e ∩ C_h"),
            (None, Some(a)) => (a, "the mean ray of all drawn cones"),
            (None, None) => (Vector3::y(), "the f_y axis"),
        };
        // The f_y chart is the fallback for an axis that is not finite.
        let chart = Chart::about(axis).unwrap_or(Chart {
            axis: Vector3::y(),
            e1: Vector3::x(),
            e2: Vector3::z(),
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
// What a chart shows
// ---------------------------------------------------------------------------------------------

/// Charted region searched for the overview: rays up to atan(4) ≈ 76° from the axis.
pub const OVERVIEW_LIMIT: f64 = 4.0;

/// The chart images, inside one view box, of everything a chart of the picture draws.
#[derive(Debug, Clone, PartialEq)]
pub struct PanelShapes<'p> {
    /// `C_h`.
    pub hand: Shape,
    /// `C_e`.
    pub env: Shape,
    /// The force-controlled subspace (a plane's line or a line's point).
    pub force: Shape,
    /// Every candidate mode's cone, in the picture's order.
    pub modes: Vec<(Shape, &'p ModeCone)>,
    /// The action's chart point, if it is in the box.
    pub action: Option<Vector2<f64>>,
}

impl ConePicture {
    /// Everything drawn in `view`.
    pub fn shapes_in(&self, view: &ViewBox) -> PanelShapes<'_> {
        PanelShapes {
            hand: cone_section(&self.chart, &self.hand_all, view),
            env: cone_section(&self.chart, &self.env_all, view),
            force: self.force_shape(view),
            modes: self
                .modes
                .iter()
                .map(|m| (cone_section(&self.chart, &m.cone, view), m))
                .collect(),
            action: self.action_point().filter(|p| view.contains(*p)),
        }
    }

    fn force_shape(&self, view: &ViewBox) -> Shape {
        match self.highlight.as_ref().and_then(|h| h.force_subspace) {
            Some(ForceSubspace::Plane(n)) => plane_trace(&self.chart, n, view),
            Some(ForceSubspace::Line(f)) => self
                .chart
                .point(f)
                .or_else(|| self.chart.point(f * -1.0))
                .filter(|p| view.contains(*p))
                .map_or(Shape::Empty, Shape::Point),
            _ => Shape::Empty,
        }
    }

    fn action_point(&self) -> Option<Vector2<f64>> {
        self.highlight
            .as_ref()
            .and_then(|h| h.action)
            .and_then(|w| self.chart.point(w))
    }

    /// The charted points of the candidate cones (and the action).
    fn mode_points(&self, view: &ViewBox) -> Vec<Vector2<f64>> {
        self.modes
            .iter()
            .flat_map(|m| cone_section(&self.chart, &m.cone, view).points())
            .chain(self.action_point())
            .collect()
    }

    /// The overview's box: everything charted within [`OVERVIEW_LIMIT`].
    pub fn overview_box(&self) -> ViewBox {
        let search = ViewBox::square(OVERVIEW_LIMIT);
        let points = [&self.env_all, &self.hand_all]
            .into_iter()
            .flat_map(|c| cone_section(&self.chart, c, &search).points())
            .chain(self.mode_points(&search));
        ViewBox::around(points).map_or(ViewBox::square(1.0), |b| b.padded(0.06, 0.05))
    }

    /// The zoomed box: the candidate cones with room for their labels.
    pub fn zoom_box(&self) -> ViewBox {
        let search = ViewBox::square(OVERVIEW_LIMIT);
        ViewBox::around(self.mode_points(&search))
            .map_or_else(|| self.overview_box(), |b| b.padded(0.28, 0.05))
    }
}

// ---------------------------------------------------------------------------------------------
// The legend
// ---------------------------------------------------------------------------------------------

/// Which drawn element a legend entry explains (its key sample is drawn in its look).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendKey {
    /// A swatch of [`ENV_LOOK`].
    EnvCone,
    /// A swatch of [`HAND_LOOK`].
    HandCone,
    /// A candidate's stroke and dot.
    Candidate,
    /// The highlighted mode's stroke.
    Highlighted,
    /// A competitor's stroke and ring.
    Competitor,
    /// The force-controlled plane's line.
    ForcePlane,
    /// The force-controlled line's ring.
    ForceLine,
    /// The action's cross.
    Action,
    /// The zoomed region's dashed frame.
    ZoomFrame,
}

/// One entry of the legend.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LegendEntry {
    /// The sample drawn beside the text (none for an element that is not drawn).
    pub key: Option<LegendKey>,
    /// The text.
    pub text: String,
    /// A second, smaller line.
    pub note: Option<String>,
}

impl LegendEntry {
    fn new(key: Option<LegendKey>, text: impl Into<String>, note: Option<String>) -> Self {
        Self {
            key,
            text: text.into(),
            note,
        }
    }
}

impl ConePicture {
    /// The legend: one entry per kind of drawn element, the zoomed region's frame last.
    pub fn legend(&self) -> Vec<LegendEntry> {
        let mut entries = vec![
            LegendEntry::new(
                Some(LegendKey::EnvCone),
                "C_e: cone of all environment friction-cone edges, cone(J_eᵀ)",
                None,
            ),
            LegendEntry::new(
                Some(LegendKey::HandCone),
                "C_h: cone of all hand edges, cone(J_hᵀ) = MINUS the hand wrench cone",
                Some(
                    "(rows of J_h are negated hand screws, ALGORITHMS.md §2.3; overlap = C_AF)"
                        .to_owned(),
                ),
            ),
            LegendEntry::new(
                Some(LegendKey::Candidate),
                "C_m of a candidate mode (Φ_g > 0): polygon, segment or dot",
                Some("(3+, 2 or 1 extreme rays); label: mode letters and Φ_g".to_owned()),
            ),
        ];
        if let Some(h) = &self.highlight {
            let what = if h.stamped {
                "stamped mode (--mode)"
            } else {
                "selected mode (Algorithm 1)"
            };
            entries.push(LegendEntry::new(
                Some(LegendKey::Highlighted),
                format!("{}: {what}", h.mode),
                None,
            ));
            if !h.competitors.is_empty() {
                entries.push(LegendEntry::new(
                    Some(LegendKey::Competitor),
                    format!(
                        "V-feasible competitors of {} (dashed; rings for one-ray cones):",
                        h.mode
                    ),
                    Some(h.competitors.join(", ")),
                ));
            }
            match (h.force_subspace, h.n_af) {
                (Some(ForceSubspace::Plane(_)), Some(n)) => entries.push(LegendEntry::new(
                    Some(LegendKey::ForcePlane),
                    format!("force-controlled subspace span F (n_af = {n}): a plane, so a line"),
                    None,
                )),
                (Some(ForceSubspace::Line(_)), Some(n)) => entries.push(LegendEntry::new(
                    Some(LegendKey::ForceLine),
                    format!(
                        "force-controlled subspace span F (n_af = {n}): a line, so a point (ring)"
                    ),
                    None,
                )),
                (Some(ForceSubspace::Whole), _) => entries.push(LegendEntry::new(
                    None,
                    "force-controlled subspace: the whole space (n_af = 3), not drawn",
                    None,
                )),
                _ => {}
            }
            if h.action.is_some() {
                entries.push(LegendEntry::new(
                    Some(LegendKey::Action),
                    format!(
                        "η_af: the action w = −Σ_k η_af,k F_k / K (K = {} N)",
                        self.force_magnitude
                    ),
                    None,
                ));
            }
        }
        entries.push(LegendEntry::new(
            Some(LegendKey::ZoomFrame),
            "region shown on the right",
            None,
        ));
        entries
    }

    /// The chart's definition, in three lines, under the legend.
    pub fn chart_note(&self) -> [String; 3] {
        [
            "Gnomonic chart: the ray r is drawn at (r·e₁, r·e₂) / (r·a); lines = planes".to_owned(),
            format!(
                "through 0, cones = convex polygons. Axis a = {} =",
                fmt_v3(&self.chart.axis)
            ),
            format!("{}; coordinates (f_x, f_y, τ/L).", self.axis_source),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::scene_file::shipped_scene as scene;

    fn close(a: Vector2<f64>, b: Vector2<f64>, tol: f64) -> bool {
        (a.x - b.x).abs() <= tol && (a.y - b.y).abs() <= tol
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
            let rays = cone.generators();
            let mean = mean_ray(rays).expect("pointed cones have a mean ray");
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
            for g in rays {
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
        assert!((picture.chart.axis - Vector3::new(0.0, 1.0, 0.0)).norm() <= 1e-9);
        for (fx, fy, tz) in [
            (-0.241938, 0.967752, 0.070162),
            (0.0, 0.989650, 0.143499),
            (-0.240171, 0.960684, -0.139299),
        ] {
            let p = Vector2::new(fx / fy, tz / fy);
            assert!(v.iter().any(|q| close(*q, p, 1e-5)), "{p:?} in {v:?}");
        }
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
        assert!(n.dot(&w).abs() <= 1e-9);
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
}
