//! Parameter sweeps: how the stability of one contact mode varies with the scene's geometry
//! (`ALGORITHMS.md` §11.3, §12 item 20; the paper's §VI-D and Fig. 9).
//!
//! A [`SweepSpec`] names a mode, the [`Parameter`]s to vary with their [`Range`]s, how to
//! sample them ([`Sampling`]) and what to compute per sample ([`Evaluate`]):
//!
//! * [`Evaluate::PhiG`]: Φ_g of the mode alone, which is what the authors' Fig. 9 script
//!   computes (`example_step_crawling.m`: no HFVC at all);
//! * [`Evaluate::PsiWithNominalHfvc`]: what the paper's text describes, the HFVC planned for
//!   the mode on the nominal scene applied to each perturbed scene (Procedure WrenchStamping
//!   under a given control, [`stamp_mode_with_hfvc`]), reporting Ψ.
//!
//! A sample is *stable* iff its margin (Φ_g, or Ψ of a solved mode) exceeds
//! [`Tolerances::positive_margin`](crate::Tolerances::positive_margin) (1e-7).
//!
//! The §11.3 experiment draws the left corner left of the right one, `x₂ ~ U(−0.2, x₁)`: a
//! range's upper bound may be another parameter ([`UpperBound::Parameter`]). A [`Tie`] moves a
//! parameter with another at a fixed offset (shifting both corners together, the paper's
//! "safety range").
//!
//! Uniform samples come from [`SplitMix64`] (seeded, no global state), drawn in sample order
//! before any evaluation, so the result does not depend on the number of threads.
//!
//! ```
//! use sg_mechanics::sweep::{Evaluate, Range, Sampling, SweepSpec, run_sweep};
//! use sg_mechanics::Scene;
//! let scene = Scene::from_json(r#"{
//!     "name": "fig9",
//!     "env_contacts":  [{"p": [0.05, 0], "n": [0, 1], "mu": 0.3},
//!                       {"p": [-0.05, 0], "n": [0, 1], "mu": 0.3}],
//!     "hand_contacts": [{"p": [0.03, 0], "n": [0, -1], "mu": 1}],
//!     "hand_pose": {"p": [0, 0.1], "theta": 0}
//! }"#)?;
//! let right = "env0.x".parse()?;
//! let left = "env1.x".parse()?;
//! let spec = SweepSpec::new(
//!     "llf".parse()?,
//!     vec![Range::new(right, -0.2, 0.2), Range::up_to(left, -0.2, right)],
//!     Sampling::Uniform { samples: 50, seed: 7 },
//!     Evaluate::PhiG,
//! );
//! let result = run_sweep(&scene, &spec, 2, &|_, _| {})?;
//! assert_eq!(result.samples.len(), 50);
//! assert!(result.samples.iter().all(|s| s.params[1].1 <= s.params[0].1));
//! assert!((result.nominal.phi_g.expect("F-feasible") - 0.283010).abs() < 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use sg_geometry::compact;
use thiserror::Error;

use crate::analysis::analyze_mode;
use crate::hfvc::Hfvc;
use crate::jacobian::{ContactJacobians, ModeLengthError};
use crate::mode::Mode;
use crate::params::{Parameter, ParameterError};
use crate::planner::{PlanError, PlannerSettings, Stamped, stamp_mode, stamp_mode_with_hfvc};
use crate::scene::Scene;

/// The most samples one sweep may have (uniform samples or grid points).
pub const MAX_SAMPLES: usize = 10_000_000;

/// Samples evaluated by a worker between two looks at the shared work counter.
const CHUNK: usize = 16;

/// The seeded generator of the uniform samples (the project's one generator, `sg-rng`).
pub use sg_rng::SplitMix64;

/// The upper end of a [`Range`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpperBound {
    /// A fixed value.
    Value(f64),
    /// The value of another parameter in the same sample: a range varied **earlier** in
    /// [`SweepSpec::ranges`], or, for a parameter that is not varied, its value in the scene.
    Parameter(Parameter),
}

/// One varied parameter and its interval `[low, high]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// The parameter.
    pub parameter: Parameter,
    /// The lower end.
    pub low: f64,
    /// The upper end.
    pub high: UpperBound,
}

impl Range {
    /// `parameter` in `[low, high]`.
    pub fn new(parameter: Parameter, low: f64, high: f64) -> Self {
        Self {
            parameter,
            low,
            high: UpperBound::Value(high),
        }
    }

    /// `parameter` in `[low, bound]`, `bound` being another parameter's value in the sample.
    pub fn up_to(parameter: Parameter, low: f64, bound: Parameter) -> Self {
        Self {
            parameter,
            low,
            high: UpperBound::Parameter(bound),
        }
    }
}

/// A parameter that follows a varied one: `parameter = leader + offset` in every sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tie {
    /// The parameter set.
    pub parameter: Parameter,
    /// A parameter of [`SweepSpec::ranges`].
    pub leader: Parameter,
    /// The offset added to the leader's value.
    pub offset: f64,
}

/// How the samples are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sampling {
    /// `samples` independent samples; per sample, each range in order draws one
    /// [`SplitMix64::next_f64`] `u` from the generator seeded with `seed` and takes
    /// `low + u·(high − low)`, `high` being that sample's upper bound.
    Uniform {
        /// Number of samples (≥ 1).
        samples: usize,
        /// Seed of the generator.
        seed: u64,
    },
    /// The Cartesian grid of `per_axis` evenly spaced points per range, both ends included,
    /// the first range varying slowest. A range bounded by another parameter spreads its
    /// points over `[low, bound]` of each grid point (a grid on the triangle, still
    /// `per_axis^k` points; where the bound equals `low` they coincide).
    Grid {
        /// Points per range (≥ 2).
        per_axis: usize,
    },
}

/// What is computed for each sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Evaluate {
    /// Φ_g of the mode only (the authors' Fig. 9 computation, §11.3).
    #[default]
    PhiG,
    /// Ψ of the mode under the HFVC planned for it on the nominal scene (the paper's text).
    PsiWithNominalHfvc,
}

/// A sweep: the mode, what to vary, how to sample, what to compute.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpec {
    /// The contact mode evaluated (one letter per contact, environment first).
    pub mode: Mode,
    /// The varied parameters, in order (at least one).
    pub ranges: Vec<Range>,
    /// Parameters that follow varied ones.
    pub ties: Vec<Tie>,
    /// How the samples are chosen.
    pub sampling: Sampling,
    /// What is computed.
    pub evaluate: Evaluate,
    /// Cones, tolerances and, for [`Evaluate::PsiWithNominalHfvc`], the planner's choices.
    pub settings: PlannerSettings,
}

impl SweepSpec {
    /// A sweep without ties and with the default planner settings.
    pub fn new(mode: Mode, ranges: Vec<Range>, sampling: Sampling, evaluate: Evaluate) -> Self {
        Self {
            mode,
            ranges,
            ties: Vec::new(),
            sampling,
            evaluate,
            settings: PlannerSettings::default(),
        }
    }

    /// The number of samples this spec asks for (`per_axis^k` for a grid), if it fits in a
    /// `usize`.
    pub fn sample_count(&self) -> Option<usize> {
        match self.sampling {
            Sampling::Uniform { samples, .. } => Some(samples),
            Sampling::Grid { per_axis } => {
                per_axis.checked_pow(u32::try_from(self.ranges.len()).ok()?)
            }
        }
    }
}

/// One evaluated sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleResult {
    /// The varied parameters' values in the order of [`SweepSpec::ranges`], then the tied ones
    /// in the order of [`SweepSpec::ties`].
    pub params: Vec<(Parameter, f64)>,
    /// Φ_g of the mode; `None` when it is not F-feasible (or its margin is undefined).
    pub phi_g: Option<f64>,
    /// Ψ under the nominal HFVC; `None` for [`Evaluate::PhiG`] and when the mode is rejected.
    pub psi: Option<f64>,
    /// Φ_g (or, for [`Evaluate::PsiWithNominalHfvc`], Ψ) above the positive-margin tolerance.
    pub stable: bool,
}

impl SampleResult {
    /// The margin that decides stability: Ψ for [`Evaluate::PsiWithNominalHfvc`], else Φ_g.
    pub fn margin(&self, evaluate: Evaluate) -> Option<f64> {
        match evaluate {
            Evaluate::PhiG => self.phi_g,
            Evaluate::PsiWithNominalHfvc => self.psi,
        }
    }
}

/// The result of [`run_sweep`].
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    /// Every sample in sample order.
    pub samples: Vec<SampleResult>,
    /// The fraction of stable samples.
    pub stable_fraction: f64,
    /// The scene as given, with its own values of the parameters.
    pub nominal: SampleResult,
    /// The HFVC applied to every sample ([`Evaluate::PsiWithNominalHfvc`] only).
    pub nominal_hfvc: Option<Hfvc>,
}

/// Why a sweep could not run.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A parameter does not exist in the scene or gets an invalid value.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// The mode does not have one letter per contact.
    #[error(transparent)]
    ModeLength(#[from] ModeLengthError),
    /// Nothing to vary.
    #[error("no parameter to vary")]
    NoRanges,
    /// A parameter is varied or tied twice.
    #[error("parameter {0} is varied or tied more than once")]
    Duplicate(String),
    /// A range whose ends are not finite or not in increasing order.
    #[error(
        "parameter {parameter}: the range {}:{} is empty (need finite low < high)",
        compact(*low),
        compact(*high)
    )]
    EmptyRange {
        /// The parameter.
        parameter: String,
        /// The lower end.
        low: f64,
        /// The (smallest) upper end.
        high: f64,
    },
    /// A range bounded by itself or by a parameter varied after it.
    #[error("parameter {parameter}: its upper bound {bound} must be varied before it")]
    BoundOrder {
        /// The parameter.
        parameter: String,
        /// Its bound.
        bound: String,
    },
    /// A parameter bound can fall below the range's lower end.
    #[error(
        "parameter {parameter}: its upper bound {bound} can be as low as {}, below the lower end {}",
        compact(*bound_low),
        compact(*low)
    )]
    BoundBelowLow {
        /// The parameter.
        parameter: String,
        /// Its bound.
        bound: String,
        /// The smallest value of the bound.
        bound_low: f64,
        /// The range's lower end.
        low: f64,
    },
    /// A tie whose leader is not varied, or whose offset is not finite.
    #[error(
        "tie {parameter}: the leader {leader} is not a varied parameter (or the offset is not finite)"
    )]
    TieLeader {
        /// The tied parameter.
        parameter: String,
        /// Its leader.
        leader: String,
    },
    /// Zero uniform samples, or a grid with fewer than two points per axis.
    #[error("{0}")]
    TooFewSamples(&'static str),
    /// More than [`MAX_SAMPLES`] samples.
    #[error("the sweep asks for more than {MAX_SAMPLES} samples")]
    TooManySamples,
    /// [`evaluate_sample`] got the wrong number of values.
    #[error("expected {expected} values (one per varied parameter), got {got}")]
    ValueCount {
        /// Number of ranges.
        expected: usize,
        /// Number of values given.
        got: usize,
    },
    /// [`Evaluate::PsiWithNominalHfvc`] on a nominal scene where the mode has no solution.
    #[error("mode {mode} has no HFVC on the nominal scene: {reason}")]
    NoNominalHfvc {
        /// The mode.
        mode: String,
        /// The rejection ([`crate::Rejection::reason`]), or `no_goal`.
        reason: &'static str,
    },
    /// The planner's numerics failed on one sample (`None`: the nominal scene).
    #[error("{}: {source}", sample.map_or_else(|| "nominal scene".to_owned(), |i| format!("sample {i}")))]
    Plan {
        /// The sample's index, `None` for the nominal scene.
        sample: Option<usize>,
        /// What failed.
        source: PlanError,
    },
}

/// The smallest and largest value each range takes, checked against the scene.
fn validate(scene: &Scene, spec: &SweepSpec) -> Result<Vec<(f64, f64)>, SweepError> {
    let contacts = scene.contact_count();
    if spec.mode.len() != contacts {
        return Err(ModeLengthError {
            mode: spec.mode.to_string(),
            len: spec.mode.len(),
            contacts,
        }
        .into());
    }
    if spec.ranges.is_empty() {
        return Err(SweepError::NoRanges);
    }
    let mut seen: Vec<Parameter> = Vec::new();
    let mut extents: Vec<(f64, f64)> = Vec::with_capacity(spec.ranges.len());
    // Every value a parameter takes lies between these two; validity (finite, μ ≥ 0) is convex.
    let check_values = |p: Parameter, low: f64, high: f64| -> Result<(), SweepError> {
        let mut probe = scene.clone();
        p.set(&mut probe, low)?;
        p.set(&mut probe, high)?;
        Ok(())
    };
    for (i, r) in spec.ranges.iter().enumerate() {
        let name = r.parameter.to_string();
        r.parameter.check(scene)?;
        if seen.contains(&r.parameter) {
            return Err(SweepError::Duplicate(name));
        }
        seen.push(r.parameter);
        // The smallest and largest upper end, and whether it varies from sample to sample.
        let (bound_low, bound_high, varies) = match r.high {
            UpperBound::Value(h) => (h, h, false),
            UpperBound::Parameter(b) => {
                b.check(scene)?;
                match spec.ranges.iter().position(|o| o.parameter == b) {
                    Some(j) if j < i => (extents[j].0, extents[j].1, true),
                    Some(_) => {
                        return Err(SweepError::BoundOrder {
                            parameter: name,
                            bound: b.to_string(),
                        });
                    }
                    None => {
                        let v = b.get(scene)?;
                        (v, v, false)
                    }
                }
            }
        };
        // (Non-finite ends fail the first two tests, so `<=` need not catch NaN.)
        if !r.low.is_finite() || !bound_high.is_finite() || (!varies && bound_low <= r.low) {
            return Err(SweepError::EmptyRange {
                parameter: name,
                low: r.low,
                high: bound_low,
            });
        }
        if let (true, UpperBound::Parameter(b)) = (bound_low < r.low, r.high) {
            return Err(SweepError::BoundBelowLow {
                parameter: name,
                bound: b.to_string(),
                bound_low,
                low: r.low,
            });
        }
        check_values(r.parameter, r.low, bound_high)?;
        extents.push((r.low, bound_high));
    }
    for t in &spec.ties {
        t.parameter.check(scene)?;
        t.leader.check(scene)?;
        if seen.contains(&t.parameter) {
            return Err(SweepError::Duplicate(t.parameter.to_string()));
        }
        seen.push(t.parameter);
        let leader = spec.ranges.iter().position(|r| r.parameter == t.leader);
        let Some(j) = leader.filter(|_| t.offset.is_finite()) else {
            return Err(SweepError::TieLeader {
                parameter: t.parameter.to_string(),
                leader: t.leader.to_string(),
            });
        };
        check_values(
            t.parameter,
            extents[j].0 + t.offset,
            extents[j].1 + t.offset,
        )?;
    }
    match spec.sampling {
        Sampling::Uniform { samples: 0, .. } => {
            return Err(SweepError::TooFewSamples(
                "a sweep needs at least one sample",
            ));
        }
        Sampling::Grid { per_axis } if per_axis < 2 => {
            return Err(SweepError::TooFewSamples(
                "a grid needs at least 2 points per axis",
            ));
        }
        _ => {}
    }
    match spec.sample_count() {
        Some(n) if n <= MAX_SAMPLES => Ok(extents),
        _ => Err(SweepError::TooManySamples),
    }
}

/// The upper end of range `i` in a sample whose earlier values are `values[..i]`.
fn upper(scene: &Scene, spec: &SweepSpec, i: usize, values: &[f64]) -> f64 {
    match spec.ranges[i].high {
        UpperBound::Value(h) => h,
        UpperBound::Parameter(b) => match spec.ranges[..i].iter().position(|o| o.parameter == b) {
            Some(j) => values[j],
            // Validated: the parameter exists.
            None => b.get(scene).unwrap_or(f64::NAN),
        },
    }
}

/// The value of point `k` of `n` on `[low, high]`, both ends exact.
fn grid_point(low: f64, high: f64, k: usize, n: usize) -> f64 {
    if k + 1 == n {
        high
    } else {
        low + (high - low) * (k as f64 / (n - 1) as f64)
    }
}

/// The values of the varied parameters, one vector per sample in sample order (one value per
/// range, ties not included).
///
/// # Errors
/// [`SweepError`] when the spec does not fit the scene.
pub fn sample_values(scene: &Scene, spec: &SweepSpec) -> Result<Vec<Vec<f64>>, SweepError> {
    validate(scene, spec)?;
    Ok(generate(scene, spec))
}

/// [`sample_values`] of a validated spec.
fn generate(scene: &Scene, spec: &SweepSpec) -> Vec<Vec<f64>> {
    let k = spec.ranges.len();
    match spec.sampling {
        Sampling::Uniform { samples, seed } => {
            let mut rng = SplitMix64::new(seed);
            (0..samples)
                .map(|_| {
                    let mut values = Vec::with_capacity(k);
                    for i in 0..k {
                        let low = spec.ranges[i].low;
                        let high = upper(scene, spec, i, &values);
                        values.push(low + rng.next_f64() * (high - low));
                    }
                    values
                })
                .collect()
        }
        Sampling::Grid { per_axis } => {
            let total = spec.sample_count().unwrap_or(0);
            (0..total)
                .map(|index| {
                    // Mixed-radix digits of the index, the first range the most significant.
                    let mut digits = vec![0; k];
                    let mut rest = index;
                    for d in digits.iter_mut().rev() {
                        *d = rest % per_axis;
                        rest /= per_axis;
                    }
                    let mut values = Vec::with_capacity(k);
                    for (i, &d) in digits.iter().enumerate() {
                        let high = upper(scene, spec, i, &values);
                        values.push(grid_point(spec.ranges[i].low, high, d, per_axis));
                    }
                    values
                })
                .collect()
        }
    }
}

/// A validated sweep, ready to evaluate samples (with the nominal HFVC computed once).
#[derive(Debug, Clone)]
pub struct Evaluator<'a> {
    scene: &'a Scene,
    spec: &'a SweepSpec,
    nominal_hfvc: Option<Hfvc>,
}

impl<'a> Evaluator<'a> {
    /// Validates `spec` against `scene` and, for [`Evaluate::PsiWithNominalHfvc`], plans the
    /// mode on the nominal scene ([`stamp_mode`]) for its HFVC.
    ///
    /// # Errors
    /// [`SweepError`] when the spec does not fit the scene, or the nominal mode has no HFVC.
    pub fn new(scene: &'a Scene, spec: &'a SweepSpec) -> Result<Self, SweepError> {
        validate(scene, spec)?;
        let nominal_hfvc = match spec.evaluate {
            Evaluate::PhiG => None,
            Evaluate::PsiWithNominalHfvc => {
                let plan = stamp_mode(scene, &spec.mode, &spec.settings).map_err(|source| {
                    SweepError::Plan {
                        sample: None,
                        source,
                    }
                })?;
                let status = plan.status.name();
                match plan.outcomes.into_iter().next().map(|o| o.result) {
                    Some(Stamped::Solved(solution)) => Some(solution.hfvc),
                    rejected => {
                        return Err(SweepError::NoNominalHfvc {
                            mode: spec.mode.to_string(),
                            reason: match rejected {
                                Some(Stamped::Rejected(rejection)) => rejection.reason(),
                                _ => status,
                            },
                        });
                    }
                }
            }
        };
        Ok(Self {
            scene,
            spec,
            nominal_hfvc,
        })
    }

    /// The HFVC applied to every sample ([`Evaluate::PsiWithNominalHfvc`] only).
    pub fn nominal_hfvc(&self) -> Option<&Hfvc> {
        self.nominal_hfvc.as_ref()
    }

    /// The scene as given, with its own parameter values.
    ///
    /// # Errors
    /// [`SweepError::Plan`] when the planner's numerics fail.
    pub fn nominal(&self) -> Result<SampleResult, SweepError> {
        let mut params = Vec::with_capacity(self.spec.ranges.len() + self.spec.ties.len());
        for p in self.parameters() {
            params.push((p, p.get(self.scene)?));
        }
        self.evaluate_scene(self.scene, params)
            .map_err(|source| SweepError::Plan {
                sample: None,
                source,
            })
    }

    /// Evaluates the scene with the varied parameters set to `values` (one per range, in
    /// order; the ties follow).
    ///
    /// # Errors
    /// [`SweepError::ValueCount`], [`SweepError::Parameter`] for an invalid value, or
    /// [`SweepError::Plan`] (with `sample: None`) when the planner's numerics fail.
    pub fn evaluate(&self, values: &[f64]) -> Result<SampleResult, SweepError> {
        let spec = self.spec;
        if values.len() != spec.ranges.len() {
            return Err(SweepError::ValueCount {
                expected: spec.ranges.len(),
                got: values.len(),
            });
        }
        let mut scene = self.scene.clone();
        let mut params = Vec::with_capacity(spec.ranges.len() + spec.ties.len());
        for (r, &v) in spec.ranges.iter().zip(values) {
            r.parameter.set(&mut scene, v)?;
            params.push((r.parameter, v));
        }
        for t in &spec.ties {
            let j = spec
                .ranges
                .iter()
                .position(|r| r.parameter == t.leader)
                .unwrap_or(0);
            let v = values[j] + t.offset;
            t.parameter.set(&mut scene, v)?;
            params.push((t.parameter, v));
        }
        self.evaluate_scene(&scene, params)
            .map_err(|source| SweepError::Plan {
                sample: None,
                source,
            })
    }

    /// The varied then the tied parameters.
    fn parameters(&self) -> impl Iterator<Item = Parameter> + '_ {
        let ranges = self.spec.ranges.iter().map(|r| r.parameter);
        ranges.chain(self.spec.ties.iter().map(|t| t.parameter))
    }

    fn evaluate_scene(
        &self,
        scene: &Scene,
        params: Vec<(Parameter, f64)>,
    ) -> Result<SampleResult, PlanError> {
        let spec = self.spec;
        let tol = spec.settings.analysis.tolerances.positive_margin;
        match &self.nominal_hfvc {
            None => {
                let jacobians = ContactJacobians::new(scene);
                let phi_g = analyze_mode(&jacobians, &spec.mode, &spec.settings.analysis)
                    .map_err(|e| PlanError::ModeLength {
                        mode: e.mode,
                        len: e.len,
                        contacts: e.contacts,
                    })?
                    .phi_g();
                Ok(SampleResult {
                    params,
                    phi_g,
                    psi: None,
                    stable: phi_g.is_some_and(|p| p > tol),
                })
            }
            Some(hfvc) => {
                let plan = stamp_mode_with_hfvc(scene, &spec.mode, hfvc, &spec.settings)?;
                let outcome = plan.outcomes.first();
                let psi = outcome.and_then(|o| o.result.solution().map(|s| s.psi));
                Ok(SampleResult {
                    params,
                    phi_g: outcome.and_then(|o| o.phi_g),
                    psi,
                    stable: psi.is_some_and(|p| p > tol),
                })
            }
        }
    }
}

/// Evaluates one sample: the scene with the varied parameters set to `values` (one per range of
/// `spec`, in order). For [`Evaluate::PsiWithNominalHfvc`] this plans the nominal HFVC first;
/// to evaluate many samples build an [`Evaluator`] once.
///
/// # Errors
/// As [`Evaluator::new`] and [`Evaluator::evaluate`].
pub fn evaluate_sample(
    scene: &Scene,
    spec: &SweepSpec,
    values: &[f64],
) -> Result<SampleResult, SweepError> {
    Evaluator::new(scene, spec)?.evaluate(values)
}

/// What one worker produced: its chunks (start index, results) and its first error.
type WorkerOutput = (Vec<(usize, Vec<SampleResult>)>, Option<(usize, SweepError)>);

/// Runs the sweep: draws the samples, evaluates them on `threads` worker threads
/// (`std::thread::scope`; 0 counts as 1), and calls `progress(done, total)` at the start and
/// after each batch of samples (from the worker threads; `done` never decreases and ends at
/// `total`).
///
/// The samples are drawn before any evaluation and the results are put back in sample order,
/// so the result is the same for any number of threads. When samples fail, the error reported
/// is that of the first failing sample.
///
/// # Errors
/// [`SweepError`] when the spec does not fit the scene, the nominal mode has no HFVC
/// ([`Evaluate::PsiWithNominalHfvc`]), or the planner's numerics fail on a sample.
pub fn run_sweep(
    scene: &Scene,
    spec: &SweepSpec,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SweepResult, SweepError> {
    let evaluator = Evaluator::new(scene, spec)?;
    let values = generate(scene, spec);
    let nominal = evaluator.nominal()?;
    let total = values.len();
    progress(0, total);

    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let abort = AtomicBool::new(false);
    let reported = Mutex::new(0usize);
    let report = |now: usize| {
        let mut last = reported
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if now > *last {
            *last = now;
            progress(now, total);
        }
    };
    // Chunks are claimed in increasing order and a claimed chunk is finished unless it fails,
    // so every sample before the first failing one is evaluated: the error is deterministic.
    let worker = || -> WorkerOutput {
        let mut chunks = Vec::new();
        while !abort.load(Ordering::Relaxed) {
            let start = next.fetch_add(CHUNK, Ordering::Relaxed);
            if start >= total {
                break;
            }
            let end = (start + CHUNK).min(total);
            let mut out = Vec::with_capacity(end - start);
            for (i, v) in values.iter().enumerate().take(end).skip(start) {
                match evaluator.evaluate(v) {
                    Ok(r) => out.push(r),
                    Err(e) => {
                        abort.store(true, Ordering::Relaxed);
                        chunks.push((start, out));
                        return (chunks, Some((i, e)));
                    }
                }
            }
            chunks.push((start, out));
            report(done.fetch_add(end - start, Ordering::Relaxed) + (end - start));
        }
        (chunks, None)
    };
    let workers = threads.clamp(1, total.div_ceil(CHUNK).max(1));
    let outputs: Vec<WorkerOutput> = if workers == 1 {
        vec![worker()]
    } else {
        std::thread::scope(|s| {
            let handles: Vec<_> = (0..workers).map(|_| s.spawn(worker)).collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        })
    };

    let mut chunks = Vec::new();
    let mut first_error: Option<(usize, SweepError)> = None;
    for (c, e) in outputs {
        chunks.extend(c);
        if let Some((i, e)) = e
            && first_error.as_ref().is_none_or(|(j, _)| i < *j)
        {
            first_error = Some((i, e));
        }
    }
    if let Some((i, e)) = first_error {
        return Err(match e {
            SweepError::Plan { source, .. } => SweepError::Plan {
                sample: Some(i),
                source,
            },
            other => other,
        });
    }
    chunks.sort_by_key(|(start, _)| *start);
    let samples: Vec<SampleResult> = chunks.into_iter().flat_map(|(_, c)| c).collect();
    let stable = samples.iter().filter(|s| s.stable).count();
    Ok(SweepResult {
        stable_fraction: stable as f64 / samples.len().max(1) as f64,
        samples,
        nominal,
        nominal_hfvc: evaluator.nominal_hfvc,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_points_include_both_ends() {
        let points: Vec<f64> = (0..5).map(|k| grid_point(-0.2, 0.2, k, 5)).collect();
        assert_eq!(points[0], -0.2);
        assert_eq!(points[4], 0.2);
        assert!((points[2]).abs() < 1e-15);
    }
}
