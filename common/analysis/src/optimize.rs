//! `sg optimize SCENE.json --mode MODE --param hand0.x`: Algorithm 2 on a scene, with its trace
//! as JSON and, optionally, a Fig. 8-like picture.

use std::path::{Path, PathBuf};

use serde::Serialize;
use sg_mechanics::optimize::{
    Gradient, OptimizeError, OptimizeResult, OptimizeSettings, Plateau, StepPolicy, StopReason,
    optimize,
};
use sg_mechanics::{Mode, Parameter, ParameterError};
use thiserror::Error;

use crate::chart::{draw_legend, padded_range};
use crate::mode_arg::{ModeArgError, parse_mode};
use crate::named::Named;
use crate::scene_file::{SceneFileError, load_scene};

/// The flags of `sg optimize`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scene file (JSON).
    pub scene: PathBuf,
    /// The goal mode whose Φ_g is maximized, e.g. `sff`.
    #[arg(long)]
    pub mode: String,
    /// A parameter to optimize (`hand0.x`, `env1.y`, `hand0.mu`, ...); repeat for several.
    #[arg(long = "param", required = true)]
    pub params: Vec<String>,
    /// Which gradient: the authors' approximation (reproduces their runs) or the exact one.
    #[arg(long, value_enum, default_value_t = Gradient::Authors)]
    pub gradient: Gradient,
    /// Iteration limit.
    #[arg(long, default_value_t = 200)]
    pub iters: usize,
    /// Step δ of X ← X + δ·∇Φ_g.
    #[arg(long, default_value_t = 0.002)]
    pub step: f64,
    /// Take back and halve a step that lowers Φ_g (instead of a fixed step).
    #[arg(long)]
    pub backtracking: bool,
    /// Stop after N iterations without improvement.
    #[arg(long, value_name = "N")]
    pub plateau: Option<usize>,
    /// Also draw Φ_g and the parameters against iteration (like the paper's Fig. 8).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
}

impl Args {
    /// The request these flags make.
    pub fn request(&self) -> OptimizeRequest {
        OptimizeRequest {
            mode: self.mode.clone(),
            params: self.params.clone(),
            gradient: self.gradient,
            iterations: self.iters,
            step: self.step,
            step_policy: if self.backtracking {
                StepPolicy::Backtracking
            } else {
                StepPolicy::Fixed
            },
            plateau: self.plateau,
            svg: self.svg.clone(),
        }
    }
}

/// What `sg optimize` was asked.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeRequest {
    /// Goal mode letters.
    pub mode: String,
    /// Parameter names (`hand0.x`, …).
    pub params: Vec<String>,
    /// Which gradient.
    pub gradient: Gradient,
    /// Iteration limit.
    pub iterations: usize,
    /// Step δ.
    pub step: f64,
    /// Step policy.
    pub step_policy: StepPolicy,
    /// Stop after this many iterations without improvement (tolerance 1e-9), if given.
    pub plateau: Option<usize>,
    /// Where to write the Fig. 8-like picture, if anywhere.
    pub svg: Option<PathBuf>,
}

/// Why `sg optimize` failed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum OptimizeCliError {
    /// The scene file.
    #[error(transparent)]
    Scene(#[from] SceneFileError),
    /// `--mode` does not fit the scene.
    #[error(transparent)]
    Mode(#[from] ModeArgError),
    /// A parameter name.
    #[error("--param: {0}")]
    Parameter(#[from] ParameterError),
    /// Algorithm 2 itself, on the scene file `path`.
    #[error("{}: {source}", path.display())]
    Optimize {
        /// The scene file.
        path: PathBuf,
        /// What failed.
        source: OptimizeError,
    },
    /// Writing the picture.
    #[error("{}: {message}", path.display())]
    Svg {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// JSON output.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
}

/// One iteration of the trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationEntry {
    /// 0-based iteration.
    pub i: usize,
    /// Parameters at which Φ_g was evaluated (before this iteration's update).
    pub params: Named,
    /// Φ_g there.
    pub phi_g: f64,
    /// The gradient used.
    pub gradient: Named,
}

/// The JSON printed by `sg optimize`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimizeReport {
    /// Scene name.
    pub scene: String,
    /// Goal mode.
    pub mode: String,
    /// `authors` or `exact`.
    pub gradient: &'static str,
    /// Step δ.
    pub step: f64,
    /// Every iteration.
    pub iterations: Vec<IterationEntry>,
    /// The iteration with the largest Φ_g.
    pub best: IterationEntry,
    /// Parameters after the last update.
    pub final_params: Named,
    /// `iteration_limit`, `plateau` or `force_balance_lost`.
    pub stop: &'static str,
}

impl OptimizeReport {
    /// The report of a trace.
    pub fn new(
        scene: &str,
        mode: &Mode,
        request: &OptimizeRequest,
        params: &[Parameter],
        result: &OptimizeResult,
    ) -> Self {
        let named = |values: &[f64]| {
            Named(
                params
                    .iter()
                    .zip(values)
                    .map(|(p, v)| (p.to_string(), *v))
                    .collect(),
            )
        };
        let iterations: Vec<IterationEntry> = result
            .iterations
            .iter()
            .map(|it| IterationEntry {
                i: it.i,
                params: named(&it.params),
                phi_g: it.phi_g,
                gradient: named(&it.gradient),
            })
            .collect();
        let best = iterations
            .get(result.best)
            .cloned()
            .unwrap_or(IterationEntry {
                i: 0,
                params: named(&result.final_params),
                phi_g: 0.0,
                gradient: named(&[]),
            });
        Self {
            scene: scene.to_owned(),
            mode: mode.to_string(),
            gradient: match request.gradient {
                Gradient::Authors => "authors",
                Gradient::Exact => "exact",
            },
            step: request.step,
            best,
            iterations,
            final_params: named(&result.final_params),
            stop: match result.stop {
                StopReason::IterationLimit => "iteration_limit",
                StopReason::Plateau => "plateau",
                StopReason::ForceBalanceLost => "force_balance_lost",
            },
        }
    }
}

/// Runs `sg optimize` and returns the JSON to print.
///
/// # Errors
/// [`OptimizeCliError`] naming the problem.
pub fn run(scene_path: &Path, request: &OptimizeRequest) -> Result<String, OptimizeCliError> {
    let scene = load_scene(scene_path)?;
    let mode = parse_mode(scene_path, &scene, &request.mode)?;
    let params: Vec<Parameter> = request
        .params
        .iter()
        .map(|p| {
            p.parse::<Parameter>()
                .and_then(|q| q.check(&scene).map(|()| q))
        })
        .collect::<Result<_, _>>()?;
    let settings = OptimizeSettings {
        gradient: request.gradient,
        step: request.step,
        step_policy: request.step_policy,
        iterations: request.iterations,
        plateau: request.plateau.map(|window| Plateau {
            window,
            tolerance: 1e-9,
        }),
        ..OptimizeSettings::authors(mode.clone(), params.clone())
    };
    let result = optimize(&scene, &settings).map_err(|source| OptimizeCliError::Optimize {
        path: scene_path.to_owned(),
        source,
    })?;
    let report = OptimizeReport::new(&scene.name, &mode, request, &params, &result);
    if let Some(path) = &request.svg {
        let svg_error = |message: String| OptimizeCliError::Svg {
            path: path.clone(),
            message,
        };
        let svg = render_svg(&report).map_err(svg_error)?;
        std::fs::write(path, svg).map_err(|e| svg_error(e.to_string()))?;
    }
    Ok(serde_json::to_string_pretty(&report)?)
}

/// The Fig. 8-like picture of an optimization: Φ_g against iteration above, the parameters
/// against iteration below, the best iteration marked.
///
/// # Errors
/// What `plotters` reports (it does not for an in-memory SVG).
pub fn render_svg(report: &OptimizeReport) -> Result<String, String> {
    use plotters::prelude::*;

    let n = report.iterations.len().max(1) as f64;
    let phi: Vec<(f64, f64)> = report
        .iterations
        .iter()
        .map(|it| (it.i as f64, it.phi_g))
        .collect();
    let names: Vec<String> = report
        .final_params
        .0
        .iter()
        .map(|(name, _)| name.clone())
        .collect();
    let series: Vec<Vec<(f64, f64)>> = (0..names.len())
        .map(|k| {
            report
                .iterations
                .iter()
                .map(|it| (it.i as f64, it.params.0[k].1))
                .collect()
        })
        .collect();
    let colors = [
        RGBColor(30, 90, 200),
        RGBColor(200, 90, 30),
        RGBColor(40, 150, 70),
        RGBColor(140, 60, 160),
    ];
    let best = (report.best.i as f64, report.best.phi_g);
    let mut svg = String::new();
    {
        let e = |e: DrawingAreaErrorKind<std::io::Error>| e.to_string();
        let root = SVGBackend::with_string(&mut svg, (820, 720)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let title = format!(
            "{}, mode {}: Algorithm 2 ({} gradient, step {}), best Φ_g {:.6} at iteration {}",
            report.scene,
            report.mode,
            report.gradient,
            report.step,
            report.best.phi_g,
            report.best.i
        );
        let root = root.titled(&title, ("sans-serif", 17)).map_err(e)?;
        let (top, bottom) = root.split_vertically(340);
        let (y0, y1) = padded_range(phi.iter().map(|p| p.1));
        let mut chart = ChartBuilder::on(&top)
            .margin(20)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..n, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("iteration")
            .y_desc("Φ_g")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.3}"))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .draw()
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                phi.clone(),
                BLACK.stroke_width(2),
            )))
            .map_err(e)?
            .label("Φ_g (geometric stability margin)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(2)));
        chart
            .draw_series(std::iter::once(Circle::new(best, 5, RED.filled())))
            .map_err(e)?
            .label("best")
            .legend(|(x, y)| Circle::new((x + 9, y), 4, RED.filled()));
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight, 14)?;

        let (p0, p1) = padded_range(series.iter().flatten().map(|p| p.1));
        // The legend goes into the half the curves leave free at the end.
        let ends_low = series
            .iter()
            .filter_map(|s| s.last())
            .all(|p| p.1 < 0.5 * (p0 + p1));
        let legend_corner = if ends_low {
            SeriesLabelPosition::UpperRight
        } else {
            SeriesLabelPosition::LowerRight
        };
        let mut chart = ChartBuilder::on(&bottom)
            .margin(20)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..n, p0..p1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("iteration")
            .y_desc("parameter (m, or μ)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.4}"))
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .draw()
            .map_err(e)?;
        for (k, (name, points)) in names.iter().zip(&series).enumerate() {
            let color = colors[k % colors.len()];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    points.clone(),
                    color.stroke_width(2),
                )))
                .map_err(e)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
        }
        draw_legend(&mut chart, legend_corner, 14)?;
        root.present().map_err(e)?;
    }
    Ok(svg)
}
