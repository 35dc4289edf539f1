//! The SVG layer of `sg plot`: lays a [`ConePicture`] out in pixels and draws it with
//! `plotters` ([`ConePicture::to_svg`]): the title, the overview chart (with the zoomed region's
//! frame) above the legend on the left, the zoomed chart of the candidate cones on the right,
//! and the labels, placed greedily so that they avoid each other and the markers.
//!
//! What is drawn, and in which colours, comes from the picture layer ([`super::picture`]); this
//! module owns only the layout (sizes, fonts, label placement) and the `plotters` calls. Text
//! stays SVG `<text>`: no font files are read. The series-legend helpers of [`crate::chart`] are
//! not used here: this picture's legend is a panel of its own, not a chart's series labels.

use nalgebra::Vector2;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::gnomonic::{Shape, ViewBox};
use super::picture::{
    ACTION, ACTION_LABEL, ConePicture, ENV_LABEL, ENV_LOOK, FORCE, FORCE_LABEL, FORCE_LOOK,
    HAND_LABEL, HAND_LOOK, LegendKey, Look, ModeCone, PanelShapes, Rgb, Role, ZOOM_FRAME, fmt_v3,
};

const WIDTH: u32 = 1500;
const HEIGHT: u32 = 900;
/// Width of the left column (overview chart above, legend below).
const LEFT_WIDTH: u32 = 620;
/// Height of the overview chart (with its caption).
const OVERVIEW_HEIGHT: u32 = 420;
const MARGIN: u32 = 16;
const X_LABEL_AREA: u32 = 46;
const Y_LABEL_AREA: u32 = 62;
const FONT: &str = "sans-serif";

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart2d<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_error(e: impl std::fmt::Display) -> String {
    format!("drawing the SVG: {e}")
}

/// The `plotters` colour of `c`.
fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// A chart point as `plotters` coordinates.
fn xy(p: Vector2<f64>) -> (f64, f64) {
    (p.x, p.y)
}

/// A tick label: 2 decimals, without a negative zero.
fn fmt_tick(x: f64) -> String {
    format!("{:.2}", (x * 100.0).round() / 100.0 + 0.0)
}

/// Bold text of `size` px in `colour`.
fn bold(size: u32, colour: &RGBColor) -> TextStyle<'_> {
    TextStyle::from((FONT, size, FontStyle::Bold).into_font()).color(colour)
}

/// Plain text of `size` px in `colour`.
fn plain(size: u32, colour: &RGBColor) -> TextStyle<'_> {
    TextStyle::from((FONT, size).into_font()).color(colour)
}

fn draw_path(
    chart: &mut Chart2d<'_, '_>,
    points: Vec<(f64, f64)>,
    look: &Look,
) -> Result<(), String> {
    let style = rgb(look.colour).stroke_width(look.width);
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
                rgb(look.colour).stroke_width(3)
            } else {
                rgb(look.colour).filled()
            };
            chart
                .draw_series(std::iter::once(Circle::new(xy(*p), look.dot, style)))
                .map_err(draw_error)?;
        }
        Shape::Segment(a, b) => draw_path(chart, vec![xy(*a), xy(*b)], look)?,
        Shape::Polygon(vertices) => {
            let vertices: Vec<(f64, f64)> = vertices.iter().copied().map(xy).collect();
            if let Some(fill) = look.fill {
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        vertices.clone(),
                        rgb(fill.colour).mix(fill.opacity).filled(),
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
        at: (f64, f64),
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
fn pixel_direction(d: Vector2<f64>, fallback: (f64, f64)) -> (f64, f64) {
    let n = d.x.hypot(d.y);
    if n > 1e-9 {
        (d.x / n, -d.y / n)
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
                    fmt_v3(&self.chart.axis),
                    fmt_v3(&self.chart.e1)
                ),
                format!("y = (r·e₂)/(r·a), e₂ = {}", fmt_v3(&self.chart.e2)),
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

        let PanelShapes {
            hand,
            env,
            force,
            modes: shapes,
            action,
        } = self.shapes_in(&view);

        // The cones of all edges, filled.
        draw_shape(&mut chart, &hand, &HAND_LOOK)?;
        draw_shape(&mut chart, &env, &ENV_LOOK)?;

        // The force-controlled subspace under the cones of the modes.
        draw_shape(&mut chart, &force, &FORCE_LOOK)?;

        // The candidates, then the competitors, then the highlighted mode on top.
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

        if let Some(p) = action {
            chart
                .draw_series(std::iter::once(Cross::new(
                    xy(p),
                    9,
                    rgb(ACTION).stroke_width(3),
                )))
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
                    rgb(ZOOM_FRAME).stroke_width(1),
                )))
                .map_err(draw_error)?;
        }

        // Labels, placed greedily around the markers.
        let mut placer = Placer::default();
        for (shape, m) in &shapes {
            if let Shape::Point(p) = shape {
                placer.mark(
                    chart.backend_coord(&xy(*p)),
                    f64::from(Look::role(m.role).dot) + 2.0,
                );
            }
        }
        if let Some(p) = action {
            placer.mark(chart.backend_coord(&xy(p)), 11.0);
        }
        if let Shape::Point(p) = &force {
            placer.mark(
                chart.backend_coord(&xy(*p)),
                f64::from(FORCE_LOOK.dot) + 2.0,
            );
        }
        let mut label_all_edges = |chart: &mut Chart2d<'_, '_>,
                                   shape: &Shape,
                                   text: &str,
                                   colour: Rgb,
                                   pick: fn(Vector2<f64>) -> f64|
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
                v.x - view.x.0,
                view.x.1 - v.x,
                v.y - view.y.0,
                view.y.1 - v.y,
            ]
            .iter()
            .any(|d| d.abs() <= 1e-9 * (1.0 + v.x.abs() + v.y.abs()));
            let outward = v - c;
            let dir = if on_frame {
                // Diagonally inwards, so that the label clears both edges at the corner.
                let inward = pixel_direction(-outward, (0.0, 1.0));
                let s = std::f64::consts::FRAC_1_SQRT_2;
                (s.copysign(inward.0), s.copysign(inward.1))
            } else {
                pixel_direction(outward, (0.0, -1.0))
            };
            let colour = rgb(colour);
            placer.label(chart, xy(v), &[dir], 8.0, &[(text, bold(19, &colour), 17)])
        };
        if panel == Panel::Overview {
            label_all_edges(&mut chart, &hand, HAND_LABEL, HAND_LOOK.colour, |p| -p.x)?;
            label_all_edges(&mut chart, &env, ENV_LABEL, ENV_LOOK.colour, |p| p.y)?;
        } else {
            label_all_edges(&mut chart, &hand, HAND_LABEL, HAND_LOOK.colour, |p| {
                -p.x + 0.01 * p.y
            })?;
            label_all_edges(&mut chart, &env, ENV_LABEL, ENV_LOOK.colour, |p| {
                p.y + 0.01 * p.x
            })?;
            let centre = ViewBox::around(shapes.iter().flat_map(|(s, _)| s.points()))
                .map_or(Vector2::zeros(), |b| b.centre());
            // Polygons' labels sit at their centres; place them first.
            let mut order: Vec<&(Shape, &ModeCone)> = shapes.iter().collect();
            order.sort_by_key(|(s, _)| !matches!(s, Shape::Polygon(_)));
            for (shape, m) in order {
                let Some(c) = shape.centroid() else {
                    continue;
                };
                let colour = rgb(Look::role(m.role).colour);
                let phi = m.phi_label();
                let lines = [
                    (m.mode.as_str(), bold(18, &colour), 16),
                    (phi.as_str(), plain(14, &colour), 13),
                ];
                match shape {
                    Shape::Polygon(_) => {
                        placer.label(&mut chart, xy(c), &[(0.0, 0.0)], 0.0, &lines)?;
                    }
                    _ => {
                        // Clear of the marker: a dot or ring is wider than a segment's stroke.
                        let offset = match shape {
                            Shape::Point(_) => 6.0 + f64::from(Look::role(m.role).dot),
                            _ => 12.0,
                        };
                        let out = pixel_direction(c - centre, (0.0, -1.0));
                        placer.label(&mut chart, xy(c), &sides_from(out), offset, &lines)?;
                    }
                }
            }
            if let Some(p) = action {
                let inward = pixel_direction(centre - p, (0.0, -1.0));
                let colour = rgb(ACTION);
                let lines = [(ACTION_LABEL, bold(18, &colour), 16)];
                placer.label(&mut chart, xy(p), &sides_from(inward), 12.0, &lines)?;
            }
            if let Shape::Segment(a, b) = force {
                let (end, other) = if a.x > b.x { (a, b) } else { (b, a) };
                let inward = pixel_direction(other - end, (-1.0, 0.0));
                let dir = (inward.0, inward.1 - 0.9);
                let n = dir.0.hypot(dir.1);
                let colour = rgb(FORCE);
                let lines = [(FORCE_LABEL, bold(16, &colour), 14)];
                placer.label(
                    &mut chart,
                    xy(end),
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
        // The key samples, in a 40 × 16 px box left of the text.
        let swatch = |look: &Look, y: i32| -> Result<(), String> {
            let corners = vec![(x0, y - 8), (x0 + 40, y - 8), (x0 + 40, y + 8), (x0, y + 8)];
            if let Some(fill) = look.fill {
                area.draw(&Polygon::new(
                    corners.clone(),
                    rgb(fill.colour).mix(fill.opacity).filled(),
                ))
                .map_err(draw_error)?;
            }
            let mut closed = corners;
            closed.push((x0, y - 8));
            area.draw(&PathElement::new(
                closed,
                rgb(look.colour).stroke_width(look.width),
            ))
            .map_err(draw_error)
        };
        let line = |look: &Look, y: i32| -> Result<(), String> {
            let points = vec![(x0, y), (x0 + 40, y)];
            let style = rgb(look.colour).stroke_width(look.width);
            if look.dashed {
                area.draw(&DashedPathElement::new(points, 9, 6, style))
            } else {
                area.draw(&PathElement::new(points, style))
            }
            .map_err(draw_error)
        };
        let circle = |radius: u32, style: ShapeStyle, y: i32| -> Result<(), String> {
            area.draw(&Circle::new((x0 + 20, y), radius, style))
                .map_err(draw_error)
        };
        let key = |key: LegendKey, y: i32| -> Result<(), String> {
            match key {
                LegendKey::EnvCone => swatch(&ENV_LOOK, y),
                LegendKey::HandCone => swatch(&HAND_LOOK, y),
                LegendKey::Candidate => {
                    let look = Look::role(Role::Candidate);
                    line(&look, y)?;
                    circle(4, rgb(look.colour).filled(), y)
                }
                LegendKey::Highlighted => line(&Look::role(Role::Highlighted), y),
                LegendKey::Competitor => {
                    let look = Look::role(Role::Competitor);
                    line(&look, y)?;
                    circle(7, rgb(look.colour).stroke_width(3), y)
                }
                LegendKey::ForcePlane => line(&FORCE_LOOK, y),
                LegendKey::ForceLine => circle(9, rgb(FORCE_LOOK.colour).stroke_width(3), y),
                LegendKey::Action => area
                    .draw(&Cross::new((x0 + 20, y), 8, rgb(ACTION).stroke_width(3)))
                    .map_err(draw_error),
                LegendKey::ZoomFrame => {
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
                        rgb(ZOOM_FRAME).stroke_width(1),
                    ))
                    .map_err(draw_error)
                }
            }
        };

        write("Legend", x0, y, 17)?;
        y += step;
        for entry in self.legend() {
            if let Some(k) = entry.key {
                key(k, y)?;
            }
            write(&entry.text, tx, y, 14)?;
            if let Some(note) = &entry.note {
                y += 18;
                write(note, tx, y, 13)?;
            }
            y += step;
        }
        y += 6;
        let [first, second, third] = self.chart_note();
        write(&first, x0, y, 13)?;
        y += 18;
        write(&second, x0, y, 13)?;
        y += 18;
        write(&third, x0, y, 13)?;
        Ok(())
    }
}
