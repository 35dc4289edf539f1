//! The run's summary: what the planner, the executor and (in simulation) the ground truth
//! reported while the process set ran, folded as samples arrive and read out at the end.
//! Pure: samples in, a serializable [`Summary`] out.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;
use sg_msgs::{
    ExecutorState, ExecutorStatus, FAULT_COUNT_SLOTS, FaultCode, ObjectEstimate, PlanStatus,
    PlannerStatus, SimTruth,
};

use super::mode_match::{self, MatchMethod, SceneContacts};

/// How the run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// The planner reported every stage done.
    Done,
    /// The planner reported the task failed.
    Failed,
    /// `--timeout-s` passed first.
    Timeout,
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// A process exited and was not (or no longer) restarted, or did not start.
    ProcessExit,
    /// The executor latched a fault (and the setup does not wait for a re-arm).
    ExecutorFault,
}

impl EndReason {
    fn describe(self) -> &'static str {
        match self {
            EndReason::Done => "task done",
            EndReason::Failed => "task failed",
            EndReason::Timeout => "timed out",
            EndReason::Interrupted => "interrupted",
            EndReason::ProcessExit => "a process exited",
            EndReason::ExecutorFault => "executor fault",
        }
    }
}

/// Stages of the task.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stages {
    /// Stages whose end condition was met.
    pub completed: u32,
    /// Stages of the task (0 when the planner never reported).
    pub total: u32,
    /// How truth and plan were compared in `per_stage`.
    pub mode_match: MatchMethod,
    /// Per stage: how often the truth showed the planner's mode.
    pub per_stage: Vec<StageTicks>,
}

/// Truth ticks of one stage while the executor ran the planner's action.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StageTicks {
    /// The stage index.
    pub stage: u32,
    /// Truth ticks seen (sampled: the launcher reads the newest truth every millisecond).
    pub ticks: u64,
    /// Of those, ticks whose truth mode agreed with the planner's mode.
    pub mode_matched_ticks: u64,
    /// `mode_matched_ticks / ticks` (`null` without ticks).
    pub mode_match_fraction: Option<f64>,
}

/// One mode the planner chose in one stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeUse {
    /// The stage.
    pub stage: u32,
    /// The mode letters.
    pub mode: String,
    /// Smallest Ψ of its actions.
    pub min_psi: f64,
    /// Actions published with it.
    pub plans: u64,
    /// Truth ticks seen while it was the planner's mode and the executor ran (as in
    /// [`StageTicks`]).
    pub truth_ticks: u64,
    /// Of those, ticks whose truth mode agreed with it.
    pub truth_matched_ticks: u64,
}

/// The executor's loop statistics over the run: worst-window percentiles, last counters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Servo {
    /// `ExecutorStatus` samples read.
    pub status_samples: u64,
    /// Ticks the executor ran (its last report).
    pub ticks: u64,
    /// Ticks that overran the period (its last report).
    pub overruns: u64,
    /// Actions it rejected (its last report).
    pub rejected_actions: u64,
    /// Median over the windows of the window median period (µs).
    pub period_p50_us: f64,
    /// Worst window 99th percentile period (µs).
    pub period_p99_us: f64,
    /// Longest period (µs).
    pub period_max_us: f64,
    /// Median over the windows of the window median state-to-command latency (µs).
    pub latency_p50_us: f64,
    /// Worst window 99th percentile latency (µs).
    pub latency_p99_us: f64,
    /// Longest latency (µs).
    pub latency_max_us: f64,
}

/// The pose a run must end at, and how close is close enough: the task's
/// `expected_final_world_from_object` and its tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FinalPoseGoal {
    /// `[x_m, y_m, theta_rad]` in the task plane.
    pub pose: [f64; 3],
    /// Largest accepted position error (m).
    pub position_tolerance_m: f64,
    /// Largest accepted angle error (rad).
    pub angle_tolerance_rad: f64,
}

/// Whose final object pose the success was judged on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JudgedBy {
    /// The simulator's ground truth: what the world did.
    Truth,
    /// The pose estimate (no ground truth on a robot: unverified).
    Estimate,
}

/// How often the executor latched one fault code.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FaultCount {
    /// The code's name.
    pub code: String,
    /// Occurrences (every latch counts, also after a re-arm).
    pub count: u64,
}

/// A restart of a non-motion process.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Restart {
    /// The process label.
    pub process: String,
    /// Seconds since the launch.
    pub at_s: f64,
    /// How it had exited.
    pub exit: String,
}

/// What `sg launch --until-done` prints and `--summary-json` writes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The task finished (planner Done: every stage's end condition met), no executor fault,
    /// and the final object pose within the task's tolerances — by the ground truth in
    /// simulation, else by the estimate. True of the world, not only of the estimate.
    pub success: bool,
    /// Whose final pose the success was judged on (`null` when the task gives no expected
    /// pose, or nothing was received).
    pub final_pose_judged_by: Option<JudgedBy>,
    /// Whether that final pose is within the tolerances (`null` when not judged).
    pub final_pose_within_tolerance: Option<bool>,
    /// Why the run ended.
    pub end: EndReason,
    /// Details of the end (which process, which status), empty when none.
    pub end_detail: String,
    /// Wall time of the run (s).
    pub duration_s: f64,
    /// Stage counts and per-stage mode agreement.
    pub stages: Stages,
    /// Distance between the final object position and the task's expected one (m; `null`
    /// without truth or without an expected pose).
    pub final_position_error_m: Option<f64>,
    /// |final − expected| object angle, wrapped to [0, π] (rad).
    pub final_angle_error_rad: Option<f64>,
    /// The final object pose by truth, `[x_m, y_m, theta_rad]` in the task plane.
    pub final_object_pose: Option<[f64; 3]>,
    /// The task's expected final object pose.
    pub expected_final_object_pose: Option<[f64; 3]>,
    /// The task's tolerances on it, `[position_m, angle_rad]`.
    pub final_pose_tolerance: Option<[f64; 2]>,
    /// The final object pose by the estimate, `[x_m, y_m, theta_rad]`.
    pub final_estimated_object_pose: Option<[f64; 3]>,
    /// Distance between the final estimate and the final truth (m; `null` without both): how
    /// far the estimate drifted from the world.
    pub estimate_position_error_m: Option<f64>,
    /// |final estimate − final truth| object angle (rad).
    pub estimate_angle_error_rad: Option<f64>,
    /// Modes the planner chose, per stage, in order of first use.
    pub modes: Vec<ModeUse>,
    /// Smallest Ψ of any published action.
    pub min_psi: Option<f64>,
    /// Executor loop statistics (`null` when no status arrived).
    pub servo: Option<Servo>,
    /// Executor faults per code, with every occurrence counted, in code order.
    pub faults: Vec<FaultCount>,
    /// Restarts of the planner and the estimator.
    pub restarts: Vec<Restart>,
}

/// Folds the samples of a run into a [`Summary`].
#[derive(Debug, Clone, Default)]
pub struct Accumulator {
    plan: Option<PlannerStatus>,
    stages_completed: u32,
    stage_count: u32,
    modes: Vec<ModeUse>,
    /// The entry of `modes` the newest action belongs to.
    current_mode: Option<usize>,
    last_action_seq: Option<u64>,
    min_psi: Option<f64>,
    executor_state: Option<ExecutorState>,
    status_samples: u64,
    last_counters: (u64, u64, u64),
    period_p50: Vec<u64>,
    latency_p50: Vec<u64>,
    worst: [u64; 4],
    fault_counts: [u32; FAULT_COUNT_SLOTS],
    latched: Option<FaultCode>,
    truth: Option<SimTruth>,
    estimate: Option<ObjectEstimate>,
    stage_ticks: BTreeMap<u32, (u64, u64)>,
    method: Option<MatchMethod>,
    restarts: Vec<Restart>,
}

impl Accumulator {
    /// An empty accumulator.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The newest planner status (valid ones only are kept).
    #[must_use]
    pub fn plan(&self) -> Option<&PlannerStatus> {
        self.plan.as_ref()
    }

    /// The newest truth.
    #[must_use]
    pub fn truth(&self) -> Option<&SimTruth> {
        self.truth.as_ref()
    }

    /// Whether the planner's newest status ends the task: `Done` or `Failed`.
    #[must_use]
    pub fn task_end(&self) -> Option<EndReason> {
        match self.plan.as_ref()?.status().ok()? {
            PlanStatus::Done => Some(EndReason::Done),
            PlanStatus::Failed => Some(EndReason::Failed),
            _ => None,
        }
    }

    /// A planner status; invalid ones are ignored (returns whether it was used).
    pub fn on_planner_status(&mut self, status: &PlannerStatus) -> bool {
        if status.validate().is_err() {
            return false;
        }
        self.stages_completed = self.stages_completed.max(status.stages_completed);
        self.stage_count = status.stage_count;
        if status.status().ok() == Some(PlanStatus::Planned)
            && status.mode_len > 0
            && status.action_seq != 0
            && self.last_action_seq != Some(status.action_seq)
        {
            self.last_action_seq = Some(status.action_seq);
            let mode = status.mode_str().to_owned();
            self.min_psi = Some(self.min_psi.map_or(status.psi, |m| m.min(status.psi)));
            match self
                .modes
                .iter()
                .position(|m| m.stage == status.stage && m.mode == mode)
            {
                Some(index) => {
                    let used = &mut self.modes[index];
                    used.min_psi = used.min_psi.min(status.psi);
                    used.plans += 1;
                    self.current_mode = Some(index);
                }
                None => {
                    self.current_mode = Some(self.modes.len());
                    self.modes.push(ModeUse {
                        stage: status.stage,
                        mode,
                        min_psi: status.psi,
                        plans: 1,
                        truth_ticks: 0,
                        truth_matched_ticks: 0,
                    });
                }
            }
        }
        self.plan = Some(*status);
        true
    }

    /// The fault the executor's newest status reports latched.
    #[must_use]
    pub fn latched_fault(&self) -> Option<FaultCode> {
        self.latched
    }

    /// An object estimate (the newest is kept, for the final estimate-vs-truth error).
    pub fn on_estimate(&mut self, estimate: &ObjectEstimate) {
        if estimate.validate().is_ok() {
            self.estimate = Some(*estimate);
        }
    }

    /// An executor status; invalid ones are ignored. Returns the codes whose count went up
    /// since the last status, for the log.
    pub fn on_executor_status(&mut self, status: &ExecutorStatus) -> Vec<FaultCode> {
        if status.validate().is_err() {
            return Vec::new();
        }
        self.status_samples += 1;
        self.executor_state = status.state().ok();
        self.last_counters = (
            status.tick_count,
            status.overrun_count,
            status.rejected_action_count,
        );
        // A window without ticks reports zeros; it says nothing about timing.
        if status.period_max_ns > 0 || status.latency_max_ns > 0 {
            self.period_p50.push(status.period_p50_ns);
            self.latency_p50.push(status.latency_p50_ns);
            let w = &mut self.worst;
            w[0] = w[0].max(status.period_p99_ns);
            w[1] = w[1].max(status.period_max_ns);
            w[2] = w[2].max(status.latency_p99_ns);
            w[3] = w[3].max(status.latency_max_ns);
        }
        self.latched = status.fault().ok().flatten();
        let mut new = Vec::new();
        for &code in FaultCode::ALL {
            let (before, now) = (self.fault_count(code), u64::from(status.fault_count(code)));
            if now > before {
                new.push(code);
                if let Some(slot) = self.fault_counts.get_mut(usize::from(code.as_u8())) {
                    *slot = status.fault_count(code);
                }
            }
        }
        // A fault latched and shown only by its state (a status without counters): count it.
        if let Some(code) = self.latched
            && self.fault_count(code) == 0
        {
            if let Some(slot) = self.fault_counts.get_mut(usize::from(code.as_u8())) {
                *slot = 1;
            }
            new.push(code);
        }
        new
    }

    fn fault_count(&self, code: FaultCode) -> u64 {
        self.fault_counts
            .get(usize::from(code.as_u8()))
            .map_or(0, |&c| u64::from(c))
    }

    /// A truth sample (each tick counted once). While the executor runs an action, the tick
    /// counts for the planner's current stage, and as matched when the truth's mode agrees
    /// with the planner's: by feature id when `scene` is given (the planner's contacts at the
    /// truth's object pose and flange pose, the pose the planner's hand estimate comes from),
    /// else by position.
    pub fn on_truth(&mut self, truth: &SimTruth, scene: Option<&dyn SceneContacts>) {
        if truth.validate().is_err() || self.truth.is_some_and(|t| t.tick == truth.tick) {
            return;
        }
        self.truth = Some(*truth);
        let Some(plan) = self.plan else { return };
        let running = self.executor_state == Some(ExecutorState::Running);
        let planning = plan.status().ok() == Some(PlanStatus::Planned) && plan.mode_len > 0;
        if !(running && planning) {
            return;
        }
        // With a scene source, a configuration where no scene can be built does not agree.
        let (method, agree) = match scene {
            Some(source) => (
                MatchMethod::FeatureIds,
                source
                    .contacts(
                        plan.stage,
                        truth.object_pose_in_plane,
                        truth.flange_pose_in_plane,
                    )
                    .is_some_and(|c| mode_match::agree_by_feature(plan.mode_str(), &c, truth)),
            ),
            None => (
                MatchMethod::Positional,
                mode_match::agree_by_position(plan.mode_str(), truth),
            ),
        };
        self.method = Some(method);
        let entry = self.stage_ticks.entry(plan.stage).or_default();
        entry.0 += 1;
        entry.1 += u64::from(agree);
        if let Some(used) = self.current_mode.and_then(|i| self.modes.get_mut(i)) {
            used.truth_ticks += 1;
            used.truth_matched_ticks += u64::from(agree);
        }
    }

    /// A restart of process `label` at `at_s` after it exited with `exit`.
    pub fn on_restart(&mut self, label: &str, at_s: f64, exit: &str) {
        self.restarts.push(Restart {
            process: label.to_owned(),
            at_s,
            exit: exit.to_owned(),
        });
    }

    /// The summary of the run so far. `goal` is the task's expected final object pose with
    /// its tolerances.
    #[must_use]
    pub fn summary(
        &self,
        end: EndReason,
        end_detail: &str,
        duration_s: f64,
        goal: Option<FinalPoseGoal>,
    ) -> Summary {
        let final_pose = self.truth.map(|t| t.object_pose_in_plane);
        let final_estimate = self.estimate.map(|e| e.object_pose_in_plane);
        let expected = goal.map(|g| g.pose);
        let (position_error, angle_error) = pose_error(final_pose, expected);
        let (estimate_position_error, estimate_angle_error) =
            pose_error(final_estimate, final_pose);
        // Judged on the truth when there is one, else on the estimate (a robot).
        let (judged_by, judged_pose) = match (final_pose, final_estimate) {
            (Some(t), _) => (Some(JudgedBy::Truth), Some(t)),
            (None, Some(e)) => (Some(JudgedBy::Estimate), Some(e)),
            (None, None) => (None, None),
        };
        let within = match (goal, judged_pose) {
            (Some(g), Some(p)) => {
                let (dp, da) = pose_error(Some(p), Some(g.pose));
                Some(
                    dp.is_some_and(|d| d <= g.position_tolerance_m)
                        && da.is_some_and(|a| a <= g.angle_tolerance_rad),
                )
            }
            _ => None,
        };
        let judged_by = within.and(judged_by);
        let faults: Vec<FaultCount> = FaultCode::ALL
            .iter()
            .filter_map(|&code| {
                let count = self.fault_count(code);
                (count > 0).then(|| FaultCount {
                    code: format!("{code:?}"),
                    count,
                })
            })
            .collect();
        let us = |ns: u64| ns as f64 / 1e3;
        let servo = (self.status_samples > 0).then(|| Servo {
            status_samples: self.status_samples,
            ticks: self.last_counters.0,
            overruns: self.last_counters.1,
            rejected_actions: self.last_counters.2,
            period_p50_us: us(median(&self.period_p50)),
            period_p99_us: us(self.worst[0]),
            period_max_us: us(self.worst[1]),
            latency_p50_us: us(median(&self.latency_p50)),
            latency_p99_us: us(self.worst[2]),
            latency_max_us: us(self.worst[3]),
        });
        Summary {
            success: end == EndReason::Done && faults.is_empty() && within != Some(false),
            final_pose_judged_by: judged_by,
            final_pose_within_tolerance: within,
            end,
            end_detail: end_detail.to_owned(),
            duration_s,
            stages: Stages {
                completed: self.stages_completed,
                total: self.stage_count,
                mode_match: self.method.unwrap_or(MatchMethod::FeatureIds),
                per_stage: self
                    .stage_ticks
                    .iter()
                    .map(|(&stage, &(ticks, matched))| StageTicks {
                        stage,
                        ticks,
                        mode_matched_ticks: matched,
                        mode_match_fraction: (ticks > 0).then(|| matched as f64 / ticks as f64),
                    })
                    .collect(),
            },
            final_position_error_m: position_error,
            final_angle_error_rad: angle_error,
            final_object_pose: final_pose,
            expected_final_object_pose: expected,
            final_pose_tolerance: goal.map(|g| [g.position_tolerance_m, g.angle_tolerance_rad]),
            final_estimated_object_pose: final_estimate,
            estimate_position_error_m: estimate_position_error,
            estimate_angle_error_rad: estimate_angle_error,
            modes: self.modes.clone(),
            min_psi: self.min_psi,
            servo,
            faults,
            restarts: self.restarts.clone(),
        }
    }
}

/// Position distance and wrapped angle difference between two planar poses, when both exist.
fn pose_error(a: Option<[f64; 3]>, b: Option<[f64; 3]>) -> (Option<f64>, Option<f64>) {
    match (a, b) {
        (Some(a), Some(b)) => (
            Some((a[0] - b[0]).hypot(a[1] - b[1])),
            Some(wrap_angle(a[2] - b[2]).abs()),
        ),
        _ => (None, None),
    }
}

/// `angle` wrapped to (−π, π].
fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let a = angle.rem_euclid(TAU);
    if a > PI { a - TAU } else { a }
}

/// The median of `values` (the lower one of an even count; 0 when empty).
fn median(values: &[u64]) -> u64 {
    let mut sorted = values.to_vec();
    sorted.sort_unstable();
    sorted
        .get(sorted.len().saturating_sub(1) / 2)
        .copied()
        .unwrap_or(0)
}

impl Summary {
    /// The summary as a few human-readable lines.
    #[must_use]
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        let verdict = if self.success { "SUCCESS" } else { "FAILURE" };
        let detail = if self.end_detail.is_empty() {
            String::new()
        } else {
            format!(": {}", self.end_detail)
        };
        let _ = writeln!(
            out,
            "sg launch: {verdict} ({}{detail}) after {:.1} s",
            self.end.describe(),
            self.duration_s
        );
        let _ = writeln!(
            out,
            "  stages    {}/{} completed",
            self.stages.completed, self.stages.total
        );
        let tolerance = self.final_pose_tolerance.map_or(String::new(), |[p, a]| {
            let verdict = match self.final_pose_within_tolerance {
                Some(true) => "within",
                Some(false) => "OUTSIDE",
                None => "not judged against",
            };
            format!(
                ", {verdict} the tolerance {:.2} mm, {:.2}°",
                p * 1e3,
                a.to_degrees()
            )
        });
        match (self.final_position_error_m, self.final_angle_error_rad) {
            (Some(p), Some(a)) => {
                let _ = writeln!(
                    out,
                    "  object    final error {:.2} mm, {:.2}° (truth against the task's expected \
                     pose){tolerance}",
                    p * 1e3,
                    a.to_degrees()
                );
            }
            _ => match (
                self.final_estimated_object_pose,
                self.expected_final_object_pose,
            ) {
                (Some(e), Some(x)) => {
                    let (p, a) = pose_error(Some(e), Some(x));
                    let _ = writeln!(
                        out,
                        "  object    final error {:.2} mm, {:.2}° by the estimate (no ground \
                         truth: unverified){tolerance}",
                        p.unwrap_or(f64::NAN) * 1e3,
                        a.unwrap_or(f64::NAN).to_degrees()
                    );
                }
                (_, None) => {
                    let _ = writeln!(
                        out,
                        "  object    final error not known: the task gives no expected final pose"
                    );
                }
                (None, Some(_)) => {
                    let _ = writeln!(
                        out,
                        "  object    final error not known: neither ground truth nor an estimate"
                    );
                }
            },
        }
        if let (Some(p), Some(a)) = (
            self.estimate_position_error_m,
            self.estimate_angle_error_rad,
        ) {
            let _ = writeln!(
                out,
                "  estimate  {:.2} mm, {:.2}° from the truth at the end",
                p * 1e3,
                a.to_degrees()
            );
        }
        if self.modes.is_empty() {
            let _ = writeln!(out, "  modes     none planned");
        }
        for m in &self.modes {
            let agreement = if m.truth_ticks > 0 {
                format!(
                    ", truth agreed on {:.1} % of {} ticks",
                    100.0 * m.truth_matched_ticks as f64 / m.truth_ticks as f64,
                    m.truth_ticks
                )
            } else {
                String::new()
            };
            let _ = writeln!(
                out,
                "  mode      stage {} {:<6} min Ψ {:.4}, {} plan(s){agreement}",
                m.stage, m.mode, m.min_psi, m.plans
            );
        }
        for st in &self.stages.per_stage {
            if let Some(f) = st.mode_match_fraction {
                let _ = writeln!(
                    out,
                    "  stage {}   truth showed the planned mode on {:.1} % of {} ticks",
                    st.stage,
                    f * 100.0,
                    st.ticks
                );
            }
        }
        match &self.servo {
            Some(s) => {
                let _ = writeln!(
                    out,
                    "  servo     {} ticks, {} overruns, period p50/p99/max {:.0}/{:.0}/{:.0} µs, \
                     latency p50/p99/max {:.0}/{:.0}/{:.0} µs",
                    s.ticks,
                    s.overruns,
                    s.period_p50_us,
                    s.period_p99_us,
                    s.period_max_us,
                    s.latency_p50_us,
                    s.latency_p99_us,
                    s.latency_max_us
                );
            }
            None => {
                let _ = writeln!(out, "  servo     no executor status received");
            }
        }
        let faults = if self.faults.is_empty() {
            "none".to_owned()
        } else {
            self.faults
                .iter()
                .map(|f| format!("{} ×{}", f.code, f.count))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(out, "  faults    {faults}");
        if !self.restarts.is_empty() {
            let list: Vec<String> = self
                .restarts
                .iter()
                .map(|r| format!("{} at {:.1} s ({})", r.process, r.at_s, r.exit))
                .collect();
            let _ = writeln!(out, "  restarts  {}", list.join(", "));
        }
        out.trim_end().to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::super::mode_match::ContactId;
    use super::super::mode_match::tests::{id, truth};
    use super::*;
    use sg_msgs::ContactBody;

    fn plan(
        status: PlanStatus,
        stage: u32,
        mode: &str,
        psi: f64,
        action_seq: u64,
    ) -> PlannerStatus {
        let mut letters = [0u8; 16];
        letters[..mode.len()].copy_from_slice(mode.as_bytes());
        PlannerStatus {
            seq: action_seq,
            stamp_ns: 1,
            based_on_estimate_seq: 1,
            consumed_estimate_stamp_ns: 1,
            action_seq,
            plan_time_ns: 1,
            psi,
            stage,
            stage_count: 2,
            stages_completed: stage,
            mode: letters,
            mode_len: mode.len() as u8,
            status: status.as_u8(),
        }
    }

    fn executor(state: ExecutorState, p99: u64, max: u64, ticks: u64) -> ExecutorStatus {
        let fault_code = if state == ExecutorState::Fault { 7 } else { 0 };
        let mut fault_counts = [0; FAULT_COUNT_SLOTS];
        fault_counts[7] = u32::from(fault_code > 0);
        let hold_reason = if state == ExecutorState::Holding {
            1
        } else {
            0
        };
        ExecutorStatus {
            seq: 1,
            stamp_ns: 1,
            tick_count: ticks,
            overrun_count: 2,
            period_p50_ns: p99.min(2_000_000),
            period_p99_ns: p99,
            period_max_ns: max,
            latency_p50_ns: 100_000,
            latency_p99_ns: 150_000,
            latency_max_ns: 200_000,
            rejected_action_count: 0,
            action_seq: 1,
            fault_counts,
            state: state.as_u8(),
            fault_code,
            hold_reason,
            fault_reaction: u8::from(fault_code > 0) * 2,
        }
    }

    #[test]
    fn modes_psi_stages_and_the_end_are_folded() {
        let mut acc = Accumulator::new();
        assert!(acc.on_planner_status(&plan(PlanStatus::Planned, 0, "sff", 0.30, 1)));
        assert!(acc.on_planner_status(&plan(PlanStatus::Planned, 0, "sff", 0.26, 2)));
        // The same action reported twice counts once.
        assert!(acc.on_planner_status(&plan(PlanStatus::Planned, 0, "sff", 0.10, 2)));
        assert!(acc.on_planner_status(&plan(PlanStatus::Planned, 1, "llf", 0.40, 3)));
        assert_eq!(acc.task_end(), None);
        let mut done = plan(PlanStatus::Done, 2, "", 0.0, 0);
        done.stages_completed = 2;
        assert!(acc.on_planner_status(&done));
        assert_eq!(acc.task_end(), Some(EndReason::Done));
        let mut bad = done;
        bad.status = 99;
        assert!(!acc.on_planner_status(&bad));

        let s = acc.summary(EndReason::Done, "", 3.0, None);
        assert!(s.success);
        assert_eq!((s.stages.completed, s.stages.total), (2, 2));
        assert_eq!(s.modes.len(), 2);
        assert_eq!(
            (
                s.modes[0].mode.as_str(),
                s.modes[0].plans,
                s.modes[0].min_psi
            ),
            ("sff", 2, 0.26)
        );
        assert_eq!(s.min_psi, Some(0.26));
        assert_eq!(s.final_position_error_m, None);
        assert!(s.servo.is_none());
    }

    #[test]
    fn servo_keeps_the_worst_window_and_the_last_counters() {
        let mut acc = Accumulator::new();
        assert_eq!(
            acc.on_executor_status(&executor(ExecutorState::Running, 2_100_000, 2_500_000, 10)),
            []
        );
        acc.on_executor_status(&executor(ExecutorState::Running, 2_900_000, 2_950_000, 20));
        acc.on_executor_status(&executor(ExecutorState::Running, 2_050_000, 9_000_000, 30));
        assert_eq!(
            acc.on_executor_status(&executor(ExecutorState::Fault, 1, 1, 40)),
            [FaultCode::WrenchLimit]
        );
        assert_eq!(acc.latched_fault(), Some(FaultCode::WrenchLimit));
        assert_eq!(
            acc.on_executor_status(&executor(ExecutorState::Fault, 1, 1, 41)),
            []
        );
        let s = acc.summary(EndReason::Done, "", 1.0, None);
        let servo = s.servo.expect("servo");
        assert_eq!(servo.status_samples, 5);
        assert_eq!((servo.ticks, servo.overruns), (41, 2));
        assert_eq!(servo.period_p99_us, 2900.0);
        assert_eq!(servo.period_max_us, 9000.0);
        assert_eq!(servo.period_p50_us, 2000.0);
        assert_eq!(
            s.faults,
            [FaultCount {
                code: "WrenchLimit".to_owned(),
                count: 1
            }]
        );
        assert!(!s.success, "a fault spoils the run");
    }

    #[test]
    fn every_fault_occurrence_counts_per_code() {
        let mut acc = Accumulator::new();
        let mut status = executor(ExecutorState::Fault, 1, 1, 40);
        status.fault_counts[FaultCode::WrenchLimit.as_u8() as usize] = 2;
        status.fault_counts[FaultCode::StaleFtSample.as_u8() as usize] = 1;
        assert_eq!(
            acc.on_executor_status(&status),
            [FaultCode::StaleFtSample, FaultCode::WrenchLimit]
        );
        status.fault_counts[FaultCode::WrenchLimit.as_u8() as usize] = 3;
        assert_eq!(acc.on_executor_status(&status), [FaultCode::WrenchLimit]);
        let s = acc.summary(EndReason::ExecutorFault, "", 1.0, None);
        let text = s.to_text();
        assert!(
            text.contains("faults    StaleFtSample ×1, WrenchLimit ×3"),
            "{text}"
        );
        assert!(
            text.starts_with("sg launch: FAILURE (executor fault)"),
            "{text}"
        );
    }

    fn goal(pose: [f64; 3]) -> FinalPoseGoal {
        FinalPoseGoal {
            pose,
            position_tolerance_m: 0.005,
            angle_tolerance_rad: 0.05,
        }
    }

    #[test]
    fn final_pose_error_against_the_expected_pose() {
        let mut acc = Accumulator::new();
        let mut t = truth(&[]);
        t.object_pose_in_plane = [0.003, 0.004, 0.1];
        acc.on_truth(&t, None);
        let s = acc.summary(
            EndReason::Done,
            "",
            1.0,
            Some(goal([0.0, 0.0, 0.1 + std::f64::consts::TAU])),
        );
        assert!((s.final_position_error_m.expect("error") - 0.005).abs() < 1e-12);
        assert!(s.final_angle_error_rad.expect("angle") < 1e-9);
        assert_eq!(s.final_pose_judged_by, Some(JudgedBy::Truth));
        assert_eq!(s.final_pose_within_tolerance, Some(true));
        assert!(s.success);
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-12);
    }

    fn estimate(pose: [f64; 3]) -> ObjectEstimate {
        ObjectEstimate {
            seq: 1,
            stamp_ns: 1,
            object_pose_in_plane: pose,
            hand_pose_in_plane: [0.0, 0.1, 0.0],
            stage: 0,
            mode: [0; sg_msgs::MAX_MODE_LEN],
            mode_len: 0,
        }
    }

    #[test]
    fn success_is_true_of_the_world_not_only_of_the_estimate() {
        // The planner is done (its end conditions met on the estimate), the estimate is on
        // the expected pose, but the world ended 6.8 mm / 5.5° away: a failure.
        let expected = [-0.017, 0.0625, 0.3];
        let mut acc = Accumulator::new();
        acc.on_estimate(&estimate(expected));
        let mut t = truth(&[]);
        t.object_pose_in_plane = [-0.017 + 0.0068, 0.0625, 0.3 + 5.5_f64.to_radians()];
        acc.on_truth(&t, None);
        let s = acc.summary(EndReason::Done, "", 1.0, Some(goal(expected)));
        assert!(!s.success);
        assert_eq!(s.final_pose_within_tolerance, Some(false));
        assert_eq!(s.final_pose_judged_by, Some(JudgedBy::Truth));
        assert!((s.estimate_position_error_m.expect("both") - 0.0068).abs() < 1e-12);
        assert!((s.estimate_angle_error_rad.expect("both").to_degrees() - 5.5).abs() < 1e-9);
        let text = s.to_text();
        assert!(text.starts_with("sg launch: FAILURE (task done)"), "{text}");
        assert!(
            text.contains("OUTSIDE the tolerance 5.00 mm, 2.86°"),
            "{text}"
        );
        assert!(
            text.contains("estimate  6.80 mm, 5.50° from the truth at the end"),
            "{text}"
        );

        // Without ground truth (a robot) the estimate is judged, and the summary says so.
        let mut robot = Accumulator::new();
        robot.on_estimate(&estimate([-0.018, 0.0625, 0.31]));
        let s = robot.summary(EndReason::Done, "", 1.0, Some(goal(expected)));
        assert!(s.success);
        assert_eq!(s.final_pose_judged_by, Some(JudgedBy::Estimate));
        assert!(
            s.to_text()
                .contains("by the estimate (no ground truth: unverified)")
        );
    }

    struct Fixed(Vec<ContactId>);

    impl SceneContacts for Fixed {
        fn contacts(&self, _: u32, _: [f64; 3], _: [f64; 3]) -> Option<Vec<ContactId>> {
            Some(self.0.clone())
        }
    }

    #[test]
    fn truth_ticks_count_per_stage_while_the_executor_runs() {
        let (e0, e1, h) = (
            id(ContactBody::Environment, 0, 0),
            id(ContactBody::Environment, 1, 0),
            id(ContactBody::Hand, 3, 0),
        );
        let scene = Fixed(vec![e0, e1, h]);
        let mut acc = Accumulator::new();
        acc.on_planner_status(&plan(PlanStatus::Planned, 0, "sff", 0.3, 1));
        let mut tick = 0;
        let mut feed = |acc: &mut Accumulator, letters: [u8; 3]| {
            let mut t = truth(&[(e0, letters[0]), (e1, letters[1]), (h, letters[2])]);
            tick += 1;
            t.tick = tick;
            acc.on_truth(&t, Some(&scene));
            // The same tick again is not counted twice.
            acc.on_truth(&t, Some(&scene));
        };
        // The executor holds: not counted.
        acc.on_executor_status(&executor(ExecutorState::Holding, 1, 1, 1));
        feed(&mut acc, *b"fff");
        acc.on_executor_status(&executor(ExecutorState::Running, 1, 1, 2));
        for _ in 0..3 {
            feed(&mut acc, *b"sff");
        }
        feed(&mut acc, *b"fff");
        acc.on_planner_status(&plan(PlanStatus::Planned, 1, "fsf", 0.3, 2));
        feed(&mut acc, *b"fsf");
        let s = acc.summary(EndReason::Done, "", 1.0, None);
        assert_eq!(s.stages.mode_match, MatchMethod::FeatureIds);
        assert_eq!(s.stages.per_stage.len(), 2);
        assert_eq!(
            (
                s.stages.per_stage[0].ticks,
                s.stages.per_stage[0].mode_matched_ticks
            ),
            (4, 3)
        );
        assert_eq!(s.stages.per_stage[0].mode_match_fraction, Some(0.75));
        assert_eq!(s.stages.per_stage[1].mode_matched_ticks, 1);
        let json = serde_json::to_value(&s).expect("json");
        for key in [
            "success",
            "stages",
            "final_position_error_m",
            "final_angle_error_rad",
            "modes",
            "min_psi",
            "servo",
            "faults",
        ] {
            assert!(json.get(key).is_some(), "{key}");
        }
        let text = s.to_text();
        assert!(text.starts_with("sg launch: SUCCESS (task done)"), "{text}");
        assert!(text.contains("stage 0 sff"), "{text}");
        assert!(text.contains("truth agreed on 75.0 % of 4 ticks"), "{text}");
        assert!(
            text.contains("stage 0   truth showed the planned mode on 75.0 % of 4 ticks"),
            "{text}"
        );
        assert_eq!(
            (s.modes[0].truth_ticks, s.modes[0].truth_matched_ticks),
            (4, 3)
        );
        assert_eq!(
            (s.modes[1].truth_ticks, s.modes[1].truth_matched_ticks),
            (1, 1)
        );
    }
}
