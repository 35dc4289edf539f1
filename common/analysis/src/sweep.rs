//! `sg sweep SCENE.json`: how the stability of one contact mode varies with the scene's
//! geometry (`ALGORITHMS.md` §11.3, §12 item 20; the paper's Fig. 9), with an optional
//! Fig. 9-like scatter plot as SVG.
//!
//! `--vary PARAM=LOW:HIGH` varies a parameter (`env0.x`, `hand0.mu`, …); `HIGH` may name a
//! parameter varied earlier (`--vary env1.x=-0.2:env0.x`: the left corner left of the right
//! one). `--tie PARAM=LEADER+OFFSET` moves a parameter with a varied one. By default each
//! sample reports Φ_g (what the authors computed); `--hfvc` applies the HFVC planned on the
//! nominal scene to every sample and reports Ψ (what the paper's text describes).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::chart::{draw_legend, padded_range};
use serde::Serialize;
use serde::ser::SerializeMap;
use sg_mechanics::mode::ModeParseError;
use sg_mechanics::params::Quantity;
use sg_mechanics::sweep::{
    Evaluate, Range, SampleResult, Sampling, SweepError, SweepResult, SweepSpec, Tie, UpperBound,
    run_sweep,
};
use sg_mechanics::{Mode, Parameter, ParameterError, PhiGVariant, PlannerSettings, Scene};
use thiserror::Error;

use crate::plan::{Num, num};
use crate::scene_file::{SceneFileError, load_scene};

/// The flags of `sg sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scene file (JSON); its own values are the nominal point.
    pub scene: PathBuf,
    /// The mode evaluated, e.g. `llf`.
    #[arg(long)]
    pub mode: String,
    /// A parameter and its range, `PARAM=LOW:HIGH`; HIGH may name a parameter varied
    /// earlier (`env1.x=-0.2:env0.x`). Repeat for several.
    #[arg(long, value_name = "PARAM=LOW:HIGH", required = true)]
    pub vary: Vec<String>,
    /// A parameter that moves with a varied one, `PARAM=LEADER+OFFSET` (or `-OFFSET`).
    #[arg(long, value_name = "PARAM=LEADER+OFFSET")]
    pub tie: Vec<String>,
    /// Number of uniform random samples.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(1..))]
    pub samples: u64,
    /// Seed of the SplitMix64 generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A grid of N points per parameter, both ends included, instead of random samples.
    #[arg(long, value_name = "N", conflicts_with_all = ["samples", "seed"],
          value_parser = clap::value_parser!(u64).range(2..))]
    pub grid: Option<u64>,
    /// Apply the HFVC planned on the nominal scene to every sample and report Ψ (the
    /// paper's text) instead of Φ_g alone (the authors' Fig. 9).
    #[arg(long)]
    pub hfvc: bool,
    /// Worker threads (default: the available parallelism).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub threads: Option<u64>,
    /// Also write a scatter plot of the first two varied parameters (SVG).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// The authors' pipeline for `--hfvc` (as for `sg plan`).
    #[arg(long)]
    pub authors_compat: bool,
    /// Definition of Φ_g.
    #[arg(long, value_enum, default_value_t = PhiGVariant::Authors)]
    pub phi_g: PhiGVariant,
}

impl Args {
    /// The request these flags make.
    pub fn request(&self) -> SweepRequest {
        let size = |n: u64| usize::try_from(n).unwrap_or(usize::MAX);
        SweepRequest {
            mode: self.mode.clone(),
            vary: self.vary.clone(),
            ties: self.tie.clone(),
            sampling: match self.grid {
                Some(n) => Sampling::Grid { per_axis: size(n) },
                None => Sampling::Uniform {
                    samples: size(self.samples),
                    seed: self.seed,
                },
            },
            evaluate: if self.hfvc {
                Evaluate::PsiWithNominalHfvc
            } else {
                Evaluate::PhiG
            },
            settings: crate::plan::planner_settings(self.authors_compat, self.phi_g),
            threads: self.threads.map_or_else(
                || std::thread::available_parallelism().map_or(1, usize::from),
                size,
            ),
            svg: self.svg.clone(),
        }
    }

    /// Runs the sweep, with a progress bar only for a person watching (never into a pipe or
    /// a file).
    ///
    /// # Errors
    /// [`SweepCommandError`] naming the file and the problem.
    pub fn run(&self) -> Result<String, SweepCommandError> {
        let progress: &(dyn Fn(usize, usize) + Sync) =
            if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
                &terminal_progress
            } else {
                &|_, _| {}
            };
        run(&self.scene, &self.request(), progress)
    }
}

/// What `sg sweep` was asked to do, apart from the scene file.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRequest {
    /// The mode's letters.
    pub mode: String,
    /// The `--vary` arguments, in order.
    pub vary: Vec<String>,
    /// The `--tie` arguments, in order.
    pub ties: Vec<String>,
    /// Uniform samples or a grid.
    pub sampling: Sampling,
    /// Φ_g only, or Ψ under the nominal HFVC (`--hfvc`).
    pub evaluate: Evaluate,
    /// Planner settings (cones, tolerances, V-test).
    pub settings: PlannerSettings,
    /// Worker threads (≥ 1).
    pub threads: usize,
    /// Where to write the scatter plot.
    pub svg: Option<PathBuf>,
}

/// A `--vary` or `--tie` argument that does not parse.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ArgumentError {
    /// Not of the form `PARAM=LOW:HIGH`.
    #[error(
        "--vary {0:?}: expected PARAM=LOW:HIGH with numbers LOW and HIGH (or HIGH a parameter)"
    )]
    VarySyntax(String),
    /// Not of the form `PARAM=LEADER[+-OFFSET]`.
    #[error("--tie {0:?}: expected PARAM=LEADER, PARAM=LEADER+OFFSET or PARAM=LEADER-OFFSET")]
    TieSyntax(String),
    /// A parameter name that does not parse.
    #[error("--{flag} {text:?}: {source}")]
    Parameter {
        /// `vary` or `tie`.
        flag: &'static str,
        /// The argument.
        text: String,
        /// What is wrong.
        source: ParameterError,
    },
}

fn parameter(flag: &'static str, text: &str, name: &str) -> Result<Parameter, ArgumentError> {
    name.trim()
        .parse()
        .map_err(|source| ArgumentError::Parameter {
            flag,
            text: text.to_owned(),
            source,
        })
}

fn number(text: &str) -> Option<f64> {
    text.trim().parse().ok()
}

/// Parses `PARAM=LOW:HIGH` (`HIGH` a number or a parameter name).
///
/// # Errors
/// [`ArgumentError`] naming the argument.
pub fn parse_vary(text: &str) -> Result<Range, ArgumentError> {
    let syntax = || ArgumentError::VarySyntax(text.to_owned());
    let (name, range) = text.split_once('=').ok_or_else(syntax)?;
    let (low, high) = range.split_once(':').ok_or_else(syntax)?;
    let p = parameter("vary", text, name)?;
    let low = number(low).ok_or_else(syntax)?;
    if let Some(high) = number(high) {
        return Ok(Range::new(p, low, high));
    }
    if high.trim().is_empty()
        || high
            .trim()
            .starts_with(|c: char| c.is_ascii_digit() || c == '-')
    {
        return Err(syntax());
    }
    Ok(Range::up_to(p, low, parameter("vary", text, high)?))
}

/// Parses `PARAM=LEADER`, `PARAM=LEADER+OFFSET` or `PARAM=LEADER-OFFSET`.
///
/// # Errors
/// [`ArgumentError`] naming the argument.
pub fn parse_tie(text: &str) -> Result<Tie, ArgumentError> {
    let syntax = || ArgumentError::TieSyntax(text.to_owned());
    let (name, rest) = text.split_once('=').ok_or_else(syntax)?;
    let parameter_of = |s: &str| parameter("tie", text, s);
    let (leader, offset) = match rest.find(['+', '-']) {
        Some(k) => (&rest[..k], number(&rest[k..]).ok_or_else(syntax)?),
        None => (rest, 0.0),
    };
    Ok(Tie {
        parameter: parameter_of(name)?,
        leader: parameter_of(leader)?,
        offset,
    })
}

/// Why `sg sweep` printed no report.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SweepCommandError {
    /// The scene file could not be used.
    #[error(transparent)]
    Scene(#[from] SceneFileError),
    /// `--mode` has a letter that is not a mode letter.
    #[error("{}: --mode: {source}", path.display())]
    ModeLetters {
        /// The scene file.
        path: PathBuf,
        /// What is wrong.
        source: ModeParseError,
    },
    /// A `--vary` or `--tie` that does not parse.
    #[error("{}: {source}", path.display())]
    Argument {
        /// The scene file.
        path: PathBuf,
        /// What is wrong.
        source: ArgumentError,
    },
    /// The sweep does not fit the scene, or the planner failed.
    #[error("{}: {source}", path.display())]
    Sweep {
        /// The scene file.
        path: PathBuf,
        /// What is wrong.
        source: SweepError,
    },
    /// The plot could not be drawn.
    #[error("{}: drawing the plot: {message}", path.display())]
    Plot {
        /// The SVG file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// The plot could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The SVG file.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// The report could not be serialized.
    #[error("{}: {source}", path.display())]
    Json {
        /// The scene file.
        path: PathBuf,
        /// What failed.
        source: serde_json::Error,
    },
}

/// Parameter values as a JSON object whose keys keep their order (the `--vary` order, then
/// the `--tie` order).
#[derive(Debug, Clone, PartialEq)]
pub struct Params(pub Vec<(String, Num)>);

impl Serialize for Params {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// One sample as printed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleEntry {
    /// The parameters' values.
    pub params: Params,
    /// Φ_g of the mode; `null` when it is not F-feasible.
    pub phi_g: Num,
    /// Ψ under the nominal HFVC (`null`: rejected); printed only with `--hfvc`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psi: Option<Num>,
    /// The margin (Φ_g, or Ψ with `--hfvc`) exceeds 1e-7.
    pub stable: bool,
}

impl SampleEntry {
    fn new(sample: &SampleResult, evaluate: Evaluate) -> Self {
        Self {
            params: Params(
                sample
                    .params
                    .iter()
                    .map(|(p, v)| (p.to_string(), num(*v)))
                    .collect(),
            ),
            phi_g: sample.phi_g.and_then(num),
            psi: match evaluate {
                Evaluate::PhiG => None,
                Evaluate::PsiWithNominalHfvc => Some(sample.psi.and_then(num)),
            },
            stable: sample.stable,
        }
    }

    /// The margin that decides stability (Ψ with `--hfvc`, else Φ_g).
    pub fn margin(&self) -> Num {
        self.psi.unwrap_or(self.phi_g)
    }
}

/// How the samples were chosen, as printed.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SamplingEntry {
    /// `--samples N --seed S`.
    Uniform {
        /// Number of samples.
        samples: usize,
        /// The SplitMix64 seed.
        seed: u64,
    },
    /// `--grid N`.
    Grid {
        /// Points per varied parameter.
        per_axis: usize,
    },
}

/// The upper end of a varied parameter, as printed: a number or a parameter's name.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum HighEntry {
    /// A fixed value.
    Value(f64),
    /// Another parameter's value in the same sample.
    Parameter(String),
}

/// One `--vary` as printed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangeEntry {
    /// The parameter.
    pub name: String,
    /// The lower end.
    pub low: f64,
    /// The upper end.
    pub high: HighEntry,
}

/// One `--tie` as printed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TieEntry {
    /// The tied parameter.
    pub name: String,
    /// Its leader.
    pub leader: String,
    /// `name = leader + offset`.
    pub offset: f64,
}

/// The JSON printed by `sg sweep`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepReport {
    /// The scene's name.
    pub scene: String,
    /// The mode evaluated.
    pub mode: String,
    /// `phi_g` or `psi` (`--hfvc`).
    pub evaluate: &'static str,
    /// How the samples were chosen.
    pub sampling: SamplingEntry,
    /// The varied parameters.
    pub vary: Vec<RangeEntry>,
    /// The tied parameters; printed only when there are any.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tie: Vec<TieEntry>,
    /// Every sample in sample order.
    pub samples: Vec<SampleEntry>,
    /// The fraction of stable samples.
    pub stable_fraction: f64,
    /// The scene as given.
    pub nominal: SampleEntry,
}

impl SweepReport {
    /// The report of a sweep of `scene`.
    pub fn new(scene: &Scene, spec: &SweepSpec, result: &SweepResult) -> Self {
        let evaluate = spec.evaluate;
        Self {
            scene: scene.name.clone(),
            mode: spec.mode.to_string(),
            evaluate: match evaluate {
                Evaluate::PhiG => "phi_g",
                Evaluate::PsiWithNominalHfvc => "psi",
            },
            sampling: match spec.sampling {
                Sampling::Uniform { samples, seed } => SamplingEntry::Uniform { samples, seed },
                Sampling::Grid { per_axis } => SamplingEntry::Grid { per_axis },
            },
            vary: spec
                .ranges
                .iter()
                .map(|r| RangeEntry {
                    name: r.parameter.to_string(),
                    low: r.low,
                    high: match r.high {
                        UpperBound::Value(h) => HighEntry::Value(h),
                        UpperBound::Parameter(p) => HighEntry::Parameter(p.to_string()),
                    },
                })
                .collect(),
            tie: spec
                .ties
                .iter()
                .map(|t| TieEntry {
                    name: t.parameter.to_string(),
                    leader: t.leader.to_string(),
                    offset: t.offset,
                })
                .collect(),
            samples: result
                .samples
                .iter()
                .map(|s| SampleEntry::new(s, evaluate))
                .collect(),
            stable_fraction: result.stable_fraction,
            nominal: SampleEntry::new(&result.nominal, evaluate),
        }
    }

    /// The report as pretty JSON.
    ///
    /// # Errors
    /// Only if serialization fails, which it does not for this type.
    pub fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(self)
    }

    /// The name of what decides stability, for labels.
    fn margin_name(&self) -> &'static str {
        match self.evaluate {
            "psi" => "Ψ (nominal HFVC)",
            _ => "Φ_g",
        }
    }
}

/// An axis label: the parameter's name and unit.
fn axis_label(name: &str) -> String {
    let unit = match name.parse::<Parameter>().map(|p| p.quantity) {
        Ok(Quantity::Mu) => "–",
        _ => "m",
    };
    format!("{name} ({unit})")
}

/// The Fig. 9-like scatter plot of a sweep as SVG: the first two varied parameters (or, with
/// one, the parameter against the margin), stable samples green, unstable red, the nominal
/// scene black.
///
/// # Errors
/// What `plotters` reports (it does not for an in-memory SVG).
pub fn render_svg(report: &SweepReport) -> Result<String, String> {
    let names: Vec<&str> = report.vary.iter().map(|r| r.name.as_str()).collect();
    let two_d = names.len() >= 2;
    let point = |s: &SampleEntry| -> (f64, f64) {
        let value = |i: usize| s.params.0.get(i).and_then(|(_, v)| *v).unwrap_or(0.0);
        if two_d {
            (value(0), value(1))
        } else {
            (value(0), s.margin().unwrap_or(0.0))
        }
    };
    let points: Vec<((f64, f64), bool)> = report
        .samples
        .iter()
        .map(|s| (point(s), s.stable))
        .collect();
    let nominal = point(&report.nominal);
    let all = || {
        points
            .iter()
            .map(|(p, _)| *p)
            .chain(std::iter::once(nominal))
    };
    let (x0, x1) = padded_range(all().map(|p| p.0));
    let (y0, y1) = padded_range(
        all()
            .map(|p| p.1)
            .chain(if two_d { None } else { Some(0.0) }),
    );
    let x_label = axis_label(names.first().copied().unwrap_or("?"));
    let y_label = if two_d {
        axis_label(names[1])
    } else {
        report.margin_name().to_owned()
    };
    let stable = points.iter().filter(|(_, s)| *s).count();
    let title = format!(
        "{}, mode {}: {} of {} samples stable ({:.1} %, by {})",
        report.scene,
        report.mode,
        stable,
        points.len(),
        100.0 * report.stable_fraction,
        report.margin_name()
    );
    let green = RGBColor(0, 150, 60);
    let red = RGBColor(210, 40, 40);

    let mut svg = String::new();
    {
        let e = |e: DrawingAreaErrorKind<std::io::Error>| e.to_string();
        let root = SVGBackend::with_string(&mut svg, (820, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&title, ("sans-serif", 19))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .x_label_formatter(&|v| format!("{v:.2}"))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(TRANSPARENT)
            .bold_line_style(BLACK.mix(0.12))
            .draw()
            .map_err(e)?;
        // The dependent bound of the second parameter, where there is one (x₂ ≤ x₁).
        if two_d && report.vary[1].high == HighEntry::Parameter(names[0].to_owned()) {
            let (lo, hi) = (x0.max(y0), x1.min(y1));
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(lo, lo), (hi, hi)],
                    BLACK.mix(0.35),
                )))
                .map_err(e)?
                .label(format!("bound {} = {}", names[1], names[0]))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.mix(0.35)));
        }
        for (is_stable, color, label) in [(true, green, "stable"), (false, red, "not stable")] {
            let count = points.iter().filter(|(_, s)| *s == is_stable).count();
            chart
                .draw_series(
                    points
                        .iter()
                        .filter(|(_, s)| *s == is_stable)
                        .map(|(p, _)| Circle::new(*p, 3, color.mix(0.8).filled())),
                )
                .map_err(e)?
                .label(format!("{label} ({count})"))
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, color.filled()));
        }
        chart
            .draw_series(std::iter::once(Circle::new(nominal, 7, BLACK.filled())))
            .map_err(e)?
            .label("nominal (the scene file)")
            .legend(|(x, y)| Circle::new((x + 8, y), 6, BLACK.filled()));
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 15)?;
        root.present().map_err(e)?;
    }
    Ok(svg)
}

/// Builds the sweep of `request` (parses `--mode`, `--vary`, `--tie`; whether they fit the
/// scene is checked by the sweep).
///
/// # Errors
/// [`SweepCommandError`] naming the file and the argument.
pub fn spec(path: &Path, request: &SweepRequest) -> Result<SweepSpec, SweepCommandError> {
    let mode: Mode = request
        .mode
        .parse()
        .map_err(|source| SweepCommandError::ModeLetters {
            path: path.to_owned(),
            source,
        })?;
    let argument = |source| SweepCommandError::Argument {
        path: path.to_owned(),
        source,
    };
    let ranges = request
        .vary
        .iter()
        .map(|v| parse_vary(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(argument)?;
    let ties = request
        .ties
        .iter()
        .map(|t| parse_tie(t))
        .collect::<Result<Vec<_>, _>>()
        .map_err(argument)?;
    Ok(SweepSpec {
        mode,
        ranges,
        ties,
        sampling: request.sampling,
        evaluate: request.evaluate,
        settings: request.settings,
    })
}

/// A progress bar on stderr: `sweep [#####.....] done/total`, redrawn at each whole percent
/// and erased when done.
pub fn terminal_progress(done: usize, total: usize) {
    use std::sync::atomic::{AtomicUsize, Ordering};
    const WIDTH: usize = 30;
    /// The percentage last drawn, plus one (0: nothing drawn yet).
    static DRAWN: AtomicUsize = AtomicUsize::new(0);
    let percent = 100 * done / total.max(1);
    if done > 0 && done < total && DRAWN.swap(percent + 1, Ordering::Relaxed) == percent + 1 {
        return;
    }
    let mut err = std::io::stderr().lock();
    if done >= total {
        let _ = write!(err, "\r\x1b[2K");
    } else {
        let filled = WIDTH * done / total.max(1);
        let mut line = String::from("\rsweep [");
        line.extend(std::iter::repeat_n('#', filled));
        line.extend(std::iter::repeat_n('.', WIDTH - filled));
        let _ = write!(line, "] {done}/{total}");
        let _ = write!(err, "{line}");
    }
    let _ = err.flush();
}

/// `sg sweep PATH …`: loads the scene, sweeps, writes the plot if asked and returns the JSON.
///
/// # Errors
/// [`SweepCommandError`] naming the file and the problem.
pub fn run(
    path: &Path,
    request: &SweepRequest,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<String, SweepCommandError> {
    let scene = load_scene(path)?;
    let spec = spec(path, request)?;
    let result = run_sweep(&scene, &spec, request.threads, progress).map_err(|source| {
        SweepCommandError::Sweep {
            path: path.to_owned(),
            source,
        }
    })?;
    let report = SweepReport::new(&scene, &spec, &result);
    if let Some(svg_path) = &request.svg {
        let svg = render_svg(&report).map_err(|message| SweepCommandError::Plot {
            path: svg_path.clone(),
            message,
        })?;
        std::fs::write(svg_path, svg).map_err(|source| SweepCommandError::Write {
            path: svg_path.clone(),
            source,
        })?;
    }
    report.to_json().map_err(|source| SweepCommandError::Json {
        path: path.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vary_arguments_parse() {
        let r = parse_vary("env0.x=-0.2:0.2").expect("valid");
        assert_eq!(r, Range::new("env0.x".parse().expect("name"), -0.2, 0.2));
        let r = parse_vary("env1.x=-0.2:env0.x").expect("valid");
        assert_eq!(
            r.high,
            UpperBound::Parameter("env0.x".parse().expect("name"))
        );
        for bad in [
            "env0.x",
            "env0.x=0.1",
            "env0.x=a:0.2",
            "env0.x=0.1:",
            "=0:1",
        ] {
            assert!(parse_vary(bad).is_err(), "{bad}");
        }
        assert!(matches!(
            parse_vary("env0.z=0:1"),
            Err(ArgumentError::Parameter { .. })
        ));
        assert!(matches!(
            parse_vary("env0.x=0:-0.1x"),
            Err(ArgumentError::VarySyntax(_))
        ));
    }

    #[test]
    fn tie_arguments_parse() {
        let t = parse_tie("env1.x=env0.x-0.1").expect("valid");
        assert_eq!(t.leader.to_string(), "env0.x");
        assert_eq!(t.offset, -0.1);
        assert_eq!(parse_tie("env1.x=env0.x+0.25").expect("valid").offset, 0.25);
        assert_eq!(parse_tie("env1.x=env0.x").expect("valid").offset, 0.0);
        for bad in ["env1.x", "env1.x=env0.x-", "env1.x=env0.x-a"] {
            assert!(parse_tie(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn params_keep_their_order() {
        let p = Params(vec![("env1.x".into(), Some(1.0)), ("env0.x".into(), None)]);
        assert_eq!(
            serde_json::to_string(&p).expect("JSON"),
            r#"{"env1.x":1.0,"env0.x":null}"#
        );
    }

    #[test]
    fn labels_carry_units() {
        assert_eq!(axis_label("env0.x"), "env0.x (m)");
        assert_eq!(axis_label("hand0.mu"), "hand0.mu (–)");
    }
}
