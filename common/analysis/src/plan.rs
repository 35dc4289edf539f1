//! `sg plan SCENE.json`: Algorithm 1 (or WrenchStamping for one `--mode`) on a scene, with
//! every candidate's outcome, the selected mode's HFVC and commands, and optional timing.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::mode_arg::{ModeArgError, parse_mode};
use serde::Serialize;
use sg_mechanics::Stamped;
use sg_mechanics::{
    CandidateOutcome, Mode, PhiGVariant, Plan, PlanError, PlannerSettings, Scene, Solution, plan,
    stamp_mode,
};
use thiserror::Error;

use crate::scene_file::{SceneFileError, load_scene};

/// A number as printed: `null` when not finite, so no NaN or infinity reaches the output.
pub type Num = Option<f64>;

/// `Some(x)` for a finite `x`, else `None`.
pub fn num(x: f64) -> Num {
    x.is_finite().then_some(x)
}

fn vec3(v: &[f64]) -> [Num; 3] {
    [num(v[0]), num(v[1]), num(v[2])]
}

/// The JSON printed by `sg plan`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanReport {
    /// The scene's name.
    pub scene: String,
    /// The scene's characteristic length `L` (m) that scales the printed HFVC
    /// (`ALGORITHMS.md` §1.4); `sg action publish` puts it into the action.
    pub characteristic_length: f64,
    /// Number of enumerated shared-grasp modes.
    pub enumerated_modes: usize,
    /// Modes with Φ_g above the positive-margin tolerance, in enumeration order.
    pub candidates: Vec<String>,
    /// One entry per planned candidate goal mode, in enumeration order.
    pub solutions: Vec<SolutionEntry>,
    /// The winner's solved entry; `null` when no mode was selected.
    pub selected: Option<SelectedEntry>,
    /// `ok`, `no_feasible_mode` or `no_goal`.
    pub status: &'static str,
    /// Timing of the planning call; only with `--repeat`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<Timing>,
}

/// One candidate goal mode of [`PlanReport`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolutionEntry {
    /// Mode letters, environment contacts first.
    pub mode: String,
    /// `solved`, or the rejection reason ([`sg_mechanics::Rejection::reason`]).
    pub status: &'static str,
    /// Margins, HFVC and commands.
    #[serde(flatten)]
    pub details: SolutionDetails,
}

/// The selected mode of [`PlanReport`]: its solved entry without the status.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelectedEntry {
    /// Mode letters, environment contacts first.
    pub mode: String,
    /// Margins, HFVC and commands.
    #[serde(flatten)]
    pub details: SolutionDetails,
}

/// What is known of a candidate; everything but `phi_g` is `null` (or empty) when rejected.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolutionDetails {
    /// Φ_g of the mode; `null` when the mode has none (a `--mode` that is not F-feasible).
    pub phi_g: Num,
    /// Φ_c of the force command; `null` without competitors (infinite) or when not solved.
    pub phi_c: Num,
    /// Ψ = min(Φ_c, Φ_g).
    pub psi: Num,
    /// The hybrid force-velocity control in the scaled space.
    pub hfvc: Option<HfvcEntry>,
    /// Commanded hand twist `[v_x, v_y, ω]` (m/s, m/s, rad/s), hand frame.
    pub hand_twist: Option<[Num; 3]>,
    /// Commanded hand wrench `[f_x, f_y, τ]` (N, N, N·m), hand frame.
    pub hand_wrench: Option<[Num; 3]>,
    /// Rows of `R_a · diag(1, 1, L)`, acting on the physical hand twist.
    pub twist_basis: Option<[[Num; 3]; 3]>,
    /// Rows of `R_a · diag(1, 1, 1/L)`, acting on the physical hand wrench.
    pub wrench_basis: Option<[[Num; 3]; 3]>,
    /// The V-feasible competitor modes.
    pub competitors: Vec<String>,
}

/// An HFVC as printed (scaled space).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HfvcEntry {
    /// Number of force-controlled directions.
    pub n_af: usize,
    /// Number of velocity-controlled directions.
    pub n_av: usize,
    /// Rows of `R_a`: force directions first, then velocity directions.
    #[serde(rename = "R_a")]
    pub r_a: [[Num; 3]; 3],
    /// Velocity command in the velocity-controlled coordinates.
    pub w_av: Vec<Num>,
    /// Force command in the force-controlled coordinates.
    pub eta_af: Vec<Num>,
}

/// Timing of `--repeat N`: each planning call timed alone.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// Number of calls.
    pub runs: usize,
    /// Median (nearest rank) of the call times, µs.
    pub median_us: f64,
    /// 90th percentile (nearest rank) of the call times, µs.
    pub p90_us: f64,
}

impl Timing {
    /// Nearest-rank median and 90th percentile of `times_us`; `None` when empty.
    pub fn from_times(times_us: &[f64]) -> Option<Self> {
        if times_us.is_empty() {
            return None;
        }
        let mut sorted = times_us.to_vec();
        sorted.sort_by(f64::total_cmp);
        Some(Self {
            runs: sorted.len(),
            median_us: nearest_rank(&sorted, 50),
            p90_us: nearest_rank(&sorted, 90),
        })
    }
}

/// The `percent`-th percentile of non-empty sorted data by the nearest-rank method.
fn nearest_rank(sorted: &[f64], percent: usize) -> f64 {
    let rank = (percent * sorted.len()).div_ceil(100).max(1);
    sorted[rank.min(sorted.len()) - 1]
}

fn matrix_rows(m: &impl std::ops::Index<(usize, usize), Output = f64>) -> [[Num; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| num(m[(i, j)])))
}

fn solved_details(plan: &Plan, s: &Solution) -> SolutionDetails {
    SolutionDetails {
        phi_g: num(s.phi_g),
        phi_c: num(s.phi_c),
        psi: num(s.psi),
        hfvc: Some(HfvcEntry {
            n_af: s.hfvc.n_af,
            n_av: s.hfvc.n_av,
            r_a: matrix_rows(&s.hfvc.r_a),
            w_av: s.hfvc.w_av.iter().copied().map(num).collect(),
            eta_af: s.eta_af.iter().copied().map(num).collect(),
        }),
        hand_twist: Some(vec3(s.hand_twist.as_slice())),
        hand_wrench: Some(vec3(s.hand_wrench.as_slice())),
        twist_basis: Some(matrix_rows(&s.twist_basis)),
        wrench_basis: Some(matrix_rows(&s.wrench_basis)),
        competitors: s
            .competitors
            .iter()
            .map(|&i| plan.modes.modes[i].mode.to_string())
            .collect(),
    }
}

fn rejected_details(o: &CandidateOutcome) -> SolutionDetails {
    SolutionDetails {
        phi_g: o.phi_g.and_then(num),
        phi_c: None,
        psi: None,
        hfvc: None,
        hand_twist: None,
        hand_wrench: None,
        twist_basis: None,
        wrench_basis: None,
        competitors: Vec::new(),
    }
}

impl PlanReport {
    /// The report of a plan of `scene` (without timing).
    pub fn new(scene: &Scene, plan: &Plan) -> Self {
        let solutions: Vec<SolutionEntry> = plan
            .outcomes
            .iter()
            .map(|o| match &o.result {
                Stamped::Solved(s) => SolutionEntry {
                    mode: o.mode.to_string(),
                    status: "solved",
                    details: solved_details(plan, s),
                },
                Stamped::Rejected(why) => SolutionEntry {
                    mode: o.mode.to_string(),
                    status: why.reason(),
                    details: rejected_details(o),
                },
            })
            .collect();
        let selected = plan
            .selected
            .and_then(|i| solutions.get(i))
            .filter(|e| e.status == "solved")
            .map(|e| SelectedEntry {
                mode: e.mode.clone(),
                details: e.details.clone(),
            });
        Self {
            scene: scene.name.clone(),
            characteristic_length: scene.characteristic_length,
            enumerated_modes: plan.modes.modes.len(),
            candidates: plan
                .modes
                .candidates
                .iter()
                .map(|&i| plan.modes.modes[i].mode.to_string())
                .collect(),
            solutions,
            selected,
            status: plan.status.name(),
            timing: None,
        }
    }

    /// The report as pretty JSON.
    ///
    /// # Errors
    /// Only if serialization fails, which it does not for this type.
    pub fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string_pretty(self)
    }

    /// The report as a human-readable table (no trailing newline).
    pub fn to_table(&self) -> String {
        let mut out = String::new();
        let selected = self.selected.as_ref().map_or("-", |s| s.mode.as_str());
        let _ = write!(
            out,
            "scene {}  status {}  selected {}  ({} modes, {} candidates)",
            self.scene,
            self.status,
            selected,
            self.enumerated_modes,
            self.candidates.len()
        );
        if !self.solutions.is_empty() {
            let _ = write!(
                out,
                "\n{:<6} {:<20} {:>9} {:>9} {:>9}  {:<36}  hand wrench [N, N, N·m]",
                "mode", "status", "Φ_g", "Φ_c", "Ψ", "hand twist [m/s, m/s, rad/s]",
            );
        }
        for e in &self.solutions {
            let d = &e.details;
            let phi_c = match (e.status, d.phi_c) {
                (_, Some(x)) => fmt6(x),
                ("solved", None) => "inf".to_owned(),
                _ => "-".to_owned(),
            };
            let _ = write!(
                out,
                "\n{:<6} {:<20} {:>9} {:>9} {:>9}",
                e.mode,
                e.status,
                fmt_num(d.phi_g),
                phi_c,
                fmt_num(d.psi)
            );
            if let (Some(t), Some(w)) = (&d.hand_twist, &d.hand_wrench) {
                let _ = write!(out, "  {:<36}  {}", fmt_vec(t), fmt_vec(w));
            }
            let trimmed = out.trim_end().len();
            out.truncate(trimmed);
        }
        if let Some(s) = &self.selected
            && let Some(h) = &s.details.hfvc
        {
            let _ = write!(
                out,
                "\nselected {}: n_af {}, n_av {}, competitors [{}]",
                s.mode,
                h.n_af,
                h.n_av,
                s.details.competitors.join(", ")
            );
            for (i, row) in h.r_a.iter().enumerate() {
                let _ = write!(out, "\n  R_a[{i}]  {}", fmt_vec(row));
            }
            let _ = write!(out, "\n  w_av    {}", fmt_vec(&h.w_av));
            let _ = write!(out, "\n  eta_af  {}", fmt_vec(&h.eta_af));
        }
        if let Some(t) = &self.timing {
            let _ = write!(
                out,
                "\ntiming: {} runs, median {:.1} µs, p90 {:.1} µs",
                t.runs, t.median_us, t.p90_us
            );
        }
        out
    }
}

fn fmt6(x: f64) -> String {
    format!("{x:.6}")
}

fn fmt_num(x: Num) -> String {
    x.map_or_else(|| "-".to_owned(), fmt6)
}

fn fmt_vec(v: &[Num]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{:>10}", fmt_num(*x))).collect();
    format!("[{}]", parts.join(","))
}

/// Output format of `sg plan`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum OutputFormat {
    /// Pretty JSON.
    #[default]
    Json,
    /// A human-readable table.
    Table,
}

/// The flags of `sg plan`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Scene file (JSON) with a goal.
    pub scene: PathBuf,
    /// Plan only this goal mode (Procedure WrenchStamping), e.g. `sfff`.
    #[arg(long)]
    pub mode: Option<String>,
    /// The authors' pipeline: no goal-consistency check, their least-squares V-test,
    /// zero-margin modes kept.
    #[arg(long)]
    pub authors_compat: bool,
    /// Definition of Φ_g.
    #[arg(long, value_enum, default_value_t = PhiGVariant::Authors)]
    pub phi_g: PhiGVariant,
    /// Output format.
    #[arg(long, value_enum, default_value_t = OutputFormat::Json)]
    pub format: OutputFormat,
    /// Run the planning call N times and report its median and p90 time.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: Option<u32>,
}

/// The planner settings the flags `--authors-compat` and `--phi-g` choose (shared with
/// `sg sweep --hfvc`).
pub fn planner_settings(authors_compat: bool, phi_g: PhiGVariant) -> PlannerSettings {
    let mut settings = if authors_compat {
        PlannerSettings::authors_compat()
    } else {
        PlannerSettings::default()
    };
    settings.analysis.phi_g = phi_g;
    settings
}

impl Args {
    /// The request these flags make.
    pub fn request(&self) -> PlanRequest {
        PlanRequest {
            mode: self.mode.clone(),
            settings: planner_settings(self.authors_compat, self.phi_g),
            repeat: self.repeat.map(|n| n as usize),
            format: self.format,
        }
    }
}

/// What `sg plan` was asked to do, apart from the scene file.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// Plan only this mode (WrenchStamping) instead of running Algorithm 1.
    pub mode: Option<String>,
    /// Planner settings.
    pub settings: PlannerSettings,
    /// Time this many planning calls (≥ 1); `None` plans once without timing.
    pub repeat: Option<usize>,
    /// How to print the report.
    pub format: OutputFormat,
}

/// Why `sg plan` printed no report.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlanCommandError {
    /// The scene file could not be used.
    #[error(transparent)]
    Scene(#[from] SceneFileError),
    /// `--mode` does not fit the scene.
    #[error(transparent)]
    Mode(#[from] ModeArgError),
    /// The planner's numerics failed.
    #[error("{}: {source}", path.display())]
    Plan {
        /// The scene file.
        path: PathBuf,
        /// What failed.
        source: PlanError,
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

/// One planning call: Algorithm 1, or WrenchStamping for `mode`.
///
/// # Errors
/// [`PlanError`] from the planner.
pub fn plan_once(
    scene: &Scene,
    mode: Option<&Mode>,
    settings: &PlannerSettings,
) -> Result<Plan, PlanError> {
    match mode {
        Some(m) => stamp_mode(scene, m, settings),
        None => plan(scene, settings),
    }
}

/// Plans `runs` (at least once), timing each call alone; returns the first plan and the timing.
///
/// # Errors
/// The first [`PlanError`].
pub fn plan_timed(
    scene: &Scene,
    mode: Option<&Mode>,
    settings: &PlannerSettings,
    runs: usize,
) -> Result<(Plan, Timing), PlanError> {
    let timed = || {
        let start = Instant::now();
        let result = plan_once(scene, mode, settings);
        (result, start.elapsed().as_secs_f64() * 1e6)
    };
    let (first, first_us) = timed();
    let first = first?;
    let mut times_us = Vec::with_capacity(runs.max(1));
    times_us.push(first_us);
    for _ in 1..runs {
        let (result, us) = timed();
        result?;
        times_us.push(us);
    }
    let timing = Timing::from_times(&times_us).unwrap_or(Timing {
        runs: 1,
        median_us: first_us,
        p90_us: first_us,
    });
    Ok((first, timing))
}

/// `sg plan PATH …`: loads the scene, plans and renders the report.
///
/// # Errors
/// [`PlanCommandError`] naming the file and the problem.
pub fn run(path: &Path, request: &PlanRequest) -> Result<String, PlanCommandError> {
    let scene = load_scene(path)?;
    let mode = request
        .mode
        .as_deref()
        .map(|text| parse_mode(path, &scene, text))
        .transpose()?;
    let plan_error = |source| PlanCommandError::Plan {
        path: path.to_owned(),
        source,
    };
    let report = match request.repeat {
        None => {
            let plan = plan_once(&scene, mode.as_ref(), &request.settings).map_err(plan_error)?;
            PlanReport::new(&scene, &plan)
        }
        Some(runs) => {
            let (plan, timing) =
                plan_timed(&scene, mode.as_ref(), &request.settings, runs).map_err(plan_error)?;
            let mut report = PlanReport::new(&scene, &plan);
            report.timing = Some(timing);
            report
        }
    };
    match request.format {
        OutputFormat::Json => report.to_json().map_err(|source| PlanCommandError::Json {
            path: path.to_owned(),
            source,
        }),
        OutputFormat::Table => Ok(report.to_table()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sg_mechanics::{PlanStatus, Rejection};

    use crate::scene_file::shipped_scene as scene;

    fn p1_json() -> String {
        let scene = scene("cube_palm_p1_pivot_e2.json");
        let plan = plan(&scene, &PlannerSettings::default()).expect("P1 plans");
        PlanReport::new(&scene, &plan).to_json().expect("JSON")
    }

    #[test]
    fn json_is_identical_over_100_plans() {
        let first = p1_json();
        assert!(first.contains("\"sfff\""), "{first}");
        for i in 1..100 {
            assert_eq!(p1_json(), first, "run {i} differs");
        }
    }

    #[test]
    fn field_order_is_the_documented_one() {
        let json = p1_json();
        let at = |key: &str| {
            json.find(&format!("\"{key}\""))
                .unwrap_or_else(|| panic!("{key} is printed"))
        };
        let top = [
            "scene",
            "characteristic_length",
            "enumerated_modes",
            "candidates",
            "solutions",
        ];
        assert!(top.windows(2).all(|w| at(w[0]) < at(w[1])));
        let sel = json.find("\"selected\"").expect("selected");
        let status = json.rfind("\"status\"").expect("status");
        assert!(sel < status);
        assert!(!json.contains("\"timing\""));
        let entry = [
            "mode",
            "status",
            "phi_g",
            "phi_c",
            "psi",
            "hfvc",
            "hand_twist",
            "hand_wrench",
            "twist_basis",
            "wrench_basis",
            "competitors",
        ];
        assert!(entry.windows(2).all(|w| at(w[0]) < at(w[1])), "{json}");
        let hfvc = ["n_af", "n_av", "R_a", "w_av", "eta_af"];
        assert!(hfvc.windows(2).all(|w| at(w[0]) < at(w[1])), "{json}");
    }

    #[test]
    fn non_finite_numbers_become_null() {
        assert_eq!(num(f64::INFINITY), None);
        assert_eq!(num(f64::NAN), None);
        assert_eq!(num(-0.5), Some(-0.5));
        let text = serde_json::to_string(&vec3(&[f64::NAN, 1.0, f64::NEG_INFINITY])).expect("JSON");
        assert_eq!(text, "[null,1.0,null]");
    }

    #[test]
    fn nearest_rank_percentiles() {
        let t = Timing::from_times(&[5.0, 1.0, 4.0, 2.0, 3.0]).expect("non-empty");
        assert_eq!((t.runs, t.median_us, t.p90_us), (5, 3.0, 5.0));
        let times: Vec<f64> = (1..=20).rev().map(f64::from).collect();
        let t = Timing::from_times(&times).expect("non-empty");
        assert_eq!((t.runs, t.median_us, t.p90_us), (20, 10.0, 18.0));
        let t = Timing::from_times(&[7.0]).expect("non-empty");
        assert_eq!((t.median_us, t.p90_us), (7.0, 7.0));
        assert!(Timing::from_times(&[]).is_none());
    }

    #[test]
    fn no_goal_scene_has_no_solutions() {
        let scene = scene("cube_palm.json");
        let plan = plan(&scene, &PlannerSettings::default()).expect("plans");
        let report = PlanReport::new(&scene, &plan);
        assert_eq!(report.status, "no_goal");
        assert!(report.solutions.is_empty() && report.selected.is_none());
        assert_eq!(report.candidates.len(), 13);
        let table = report.to_table();
        assert!(
            table.contains("no_goal") && !table.ends_with('\n'),
            "{table}"
        );
    }

    #[test]
    fn table_lists_every_solution() {
        let scene = scene("cube_palm_p4_slide_right.json");
        let plan = plan(&scene, &PlannerSettings::default()).expect("plans");
        let report = PlanReport::new(&scene, &plan);
        let table = report.to_table();
        assert_eq!(
            table.lines().count(),
            2 + report.solutions.len() + 6,
            "{table}"
        );
        assert!(table.lines().next().expect("header").contains("rrff"));
        assert!(!table.contains("NaN"), "{table}");
    }

    #[test]
    fn mode_is_checked_before_planning() {
        let scene = scene("cube_palm_p1_pivot_e2.json");
        let path = Path::new("p1.json");
        let err = parse_mode(path, &scene, "sfx").expect_err("x is no letter");
        assert!(matches!(err, ModeArgError::Letters { .. }), "{err}");
        let err = parse_mode(path, &scene, "sff").expect_err("three letters");
        assert_eq!(
            err.to_string(),
            "p1.json: mode \"sff\" has 3 letters but the scene has 4 contacts"
        );
        assert!(parse_mode(path, &scene, "sfff").is_ok());
    }

    /// `ffff` fixes both corners to the table and the palm to the cube, so `N_m V = 0` forces
    /// `V = 0` against the goal ω = 0.1: goal-inconsistent. Without the check (authors'
    /// settings) hybrid servoing finds the goal adds no direction to the rank-6 constraints.
    #[test]
    fn all_fixed_mode_cannot_reach_the_goal() {
        let scene = scene("cube_palm_p1_pivot_e2.json");
        let ffff: Mode = "ffff".parse().expect("valid letters");
        let default = stamp_mode(&scene, &ffff, &PlannerSettings::default()).expect("plans");
        assert_eq!(
            default.outcomes[0].result.rejection(),
            Some(&Rejection::GoalInconsistent)
        );
        let authors = stamp_mode(&scene, &ffff, &PlannerSettings::authors_compat()).expect("plans");
        assert_eq!(
            authors.outcomes[0].result.rejection(),
            Some(&Rejection::NoHfvc(
                sg_mechanics::hfvc::HfvcRejection::NothingToCommand
            ))
        );
        for p in [&default, &authors] {
            assert_eq!(p.status, PlanStatus::NoFeasibleMode);
            assert_eq!(PlanReport::new(&scene, p).status, "no_feasible_mode");
        }
    }
}
