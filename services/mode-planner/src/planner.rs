//! [`Planner`]: the mode planner's pure core — estimates in, planning cycles out, no IPC and no
//! clocks (every time is an estimate's stamp, so the lockstep simulator's simulated clock works
//! as well as `CLOCK_MONOTONIC`).
//!
//! Per estimate: the [`StageTracker`] judges the running stage's end condition and timeout. A
//! **cycle** is due when the stage changed, when the task just finished or failed, or when the
//! running stage's `replan_period_s` has passed since the last cycle, on the estimates' stamps.
//! A cycle of a running stage builds the scene from the estimate ([`build_scene`]), runs
//! Algorithm 1 and turns the selected HFVC into an [`HfvcAction`] stamped with the estimate's
//! stamp. Once the task is done or failed, cycles carry no action; the cycle that finishes it
//! carries a **retraction** instead: the last action again, stamped with the estimate and a
//! 1 ns horizon, so the executor (newest sample wins) holds at once rather than running out the
//! last horizon past the goal.
//!
//! Resuming: a planner that starts on an estimate whose `stage` is past 0 (the estimator copies
//! the stage of the last action it saw) resumes that stage instead of starting over, so a
//! restarted planner continues the task; absolute end conditions then end the stage exactly
//! where they would have.

use sg_config::seconds_to_ns;
use sg_geometry::{Pose2, Vector2};
use sg_mechanics::{PlannerSettings, Solution, plan};
use sg_msgs::{ActionStamp, HfvcAction, ObjectEstimate, PlanStatus, PlannedControl, PlannerStatus};
use sg_task::{BuiltScene, Observation, StageEvent, StageTracker, Task, TaskProgress, build_scene};

/// Settings of the planner core.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerOptions {
    /// Validity horizon stamped on every action (ns, > 0): the setup's
    /// `timeouts.action_valid_for_s`.
    pub valid_for_ns: u64,
    /// Algorithm 1's settings (default: the paper's, with the goal-consistency check).
    pub settings: PlannerSettings,
}

impl PlannerOptions {
    /// The options for a validity horizon in seconds and the default planner settings.
    pub fn with_valid_for_s(valid_for_s: f64) -> Self {
        Self {
            valid_for_ns: seconds_to_ns(valid_for_s).max(1),
            settings: PlannerSettings::default(),
        }
    }
}

/// What one planning cycle decided.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// Planned, NoFeasibleMode, BadScene, Done or Failed.
    pub status: PlanStatus,
    /// `seq` of the estimate the cycle ran on.
    pub based_on_estimate_seq: u64,
    /// `stamp_ns` of that estimate.
    pub estimate_stamp_ns: u64,
    /// The stage the cycle planned for (the task's stage count once done).
    pub stage: u32,
    /// Stages of the task.
    pub stage_count: u32,
    /// Stages whose end condition was met.
    pub stages_completed: u32,
    /// The action to publish (with `seq = 0`; the service numbers it), when planned.
    pub action: Option<HfvcAction>,
    /// The last action, re-stamped with a 1 ns horizon, on the cycle that finishes or fails the
    /// task (publish it with a new `seq`: the executor then holds at once).
    pub retraction: Option<HfvcAction>,
    /// What the estimate changed in the stage tracking (start, advance, done, timeout).
    pub event: StageEvent,
    /// Why there is no action, for logs (`None` when planned).
    pub detail: Option<String>,
    /// The scene the cycle planned on, when one could be built.
    pub scene: Option<BuiltScene>,
}

impl Cycle {
    /// Ψ of the action (0 without one).
    pub fn psi(&self) -> f64 {
        self.action.map_or(0.0, |a| a.psi)
    }

    /// The action's mode letters (empty without one).
    pub fn mode(&self) -> String {
        self.action
            .map(|a| a.mode_str().to_owned())
            .unwrap_or_default()
    }

    /// The `sg/plan/status` sample of this cycle.
    pub fn status_message(
        &self,
        seq: u64,
        stamp_ns: u64,
        action_seq: u64,
        plan_time_ns: u64,
    ) -> PlannerStatus {
        let (mode, mode_len) = self
            .action
            .map_or(([0; sg_msgs::MAX_MODE_LEN], 0), |a| (a.mode, a.mode_len));
        PlannerStatus {
            seq,
            stamp_ns,
            based_on_estimate_seq: self.based_on_estimate_seq,
            consumed_estimate_stamp_ns: self.estimate_stamp_ns,
            action_seq: if self.action.is_some() { action_seq } else { 0 },
            plan_time_ns,
            psi: self.psi(),
            stage: self.stage,
            stage_count: self.stage_count,
            stages_completed: self.stages_completed,
            mode,
            mode_len,
            status: self.status.as_u8(),
        }
    }
}

/// The planner core (see the module docs).
#[derive(Debug, Clone)]
pub struct Planner {
    task: Task,
    options: PlannerOptions,
    /// Created on the first estimate (which decides whether to resume).
    tracker: Option<StageTracker>,
    /// Stamp and progress of the last cycle.
    last_cycle: Option<(u64, TaskProgress)>,
    /// The last action produced, for the retraction.
    last_action: Option<HfvcAction>,
}

fn u32_of(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

fn pose(p: [f64; 3]) -> Pose2 {
    Pose2::new(p[2], Vector2::new(p[0], p[1]))
}

impl Planner {
    /// A planner for `task` (validated, as [`sg_task::load_task`] returns it).
    pub fn new(task: Task, options: PlannerOptions) -> Self {
        Self {
            task,
            options,
            tracker: None,
            last_cycle: None,
            last_action: None,
        }
    }

    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// Where the task stands (`Running { stage: 0 }` before the first estimate).
    pub fn progress(&self) -> TaskProgress {
        self.tracker
            .as_ref()
            .map_or(TaskProgress::Running { stage: 0 }, StageTracker::progress)
    }

    /// Feeds the newest estimate; returns the cycle when one was due. An estimate that fails
    /// [`ObjectEstimate::validate`] is ignored (`None`).
    pub fn on_estimate(&mut self, estimate: &ObjectEstimate) -> Option<Cycle> {
        estimate.validate().ok()?;
        let count = self.task.stages.len();
        let tracker = self.tracker.get_or_insert_with(|| {
            let stage = usize::try_from(estimate.stage).unwrap_or(usize::MAX);
            if stage > 0 && stage < count {
                StageTracker::resume(&self.task, stage)
            } else {
                StageTracker::new(&self.task)
            }
        });
        let event = tracker.observe(&Observation {
            stamp_ns: estimate.stamp_ns,
            world_from_object: pose(estimate.object_pose_in_plane),
            world_from_hand: pose(estimate.hand_pose_in_plane),
        });
        let progress = tracker.progress();
        let completed = u32_of(tracker.stages_completed());
        if !self.cycle_due(estimate.stamp_ns, progress, event) {
            return None;
        }
        self.last_cycle = Some((estimate.stamp_ns, progress));
        let mut cycle = Cycle {
            status: PlanStatus::Planned,
            based_on_estimate_seq: estimate.seq,
            estimate_stamp_ns: estimate.stamp_ns,
            stage: u32_of(count),
            stage_count: u32_of(count),
            stages_completed: completed,
            action: None,
            retraction: None,
            event,
            detail: None,
            scene: None,
        };
        if matches!(event, StageEvent::Done | StageEvent::TimedOut { .. }) {
            cycle.retraction = self.last_action.take().map(|last| HfvcAction {
                stamp_ns: estimate.stamp_ns,
                based_on_estimate_seq: estimate.seq,
                estimate_object_pose_in_plane: estimate.object_pose_in_plane,
                estimate_hand_pose_in_plane: estimate.hand_pose_in_plane,
                valid_for_ns: 1,
                ..last
            });
        }
        match progress {
            TaskProgress::Done => {
                cycle.status = PlanStatus::Done;
                cycle.detail = Some("every stage's end condition was met".to_owned());
            }
            TaskProgress::Failed { stage } => {
                cycle.status = PlanStatus::Failed;
                cycle.stage = u32_of(stage);
                cycle.detail = Some(format!(
                    "stage {stage} ({}) timed out",
                    self.task.stages.get(stage).map_or("?", |s| s.name.as_str())
                ));
            }
            TaskProgress::Running { stage } => {
                cycle.stage = u32_of(stage);
                self.plan_stage(stage, estimate, &mut cycle);
                if cycle.action.is_some() {
                    self.last_action = cycle.action;
                }
            }
        }
        Some(cycle)
    }

    /// Whether a cycle is due (see the module docs).
    fn cycle_due(&self, stamp_ns: u64, progress: TaskProgress, event: StageEvent) -> bool {
        let Some((last_stamp, last_progress)) = self.last_cycle else {
            return true;
        };
        if event != StageEvent::Continue || progress != last_progress || stamp_ns < last_stamp {
            return true;
        }
        let period_stage = match progress {
            TaskProgress::Running { stage } | TaskProgress::Failed { stage } => stage,
            TaskProgress::Done => self.task.stages.len().saturating_sub(1),
        };
        let period_ns = self
            .task
            .stages
            .get(period_stage)
            .map_or(0, |s| seconds_to_ns(s.replan_period_s));
        stamp_ns - last_stamp >= period_ns
    }

    /// Builds the scene, runs Algorithm 1 and fills `cycle` with the action or the reason why
    /// there is none.
    fn plan_stage(&self, stage: usize, estimate: &ObjectEstimate, cycle: &mut Cycle) {
        let object = pose(estimate.object_pose_in_plane);
        let hand = pose(estimate.hand_pose_in_plane);
        let built = match build_scene(&self.task, &object, &hand, stage) {
            Ok(b) => b,
            Err(e) => {
                cycle.status = PlanStatus::BadScene;
                cycle.detail = Some(e.to_string());
                return;
            }
        };
        let result = plan(&built.scene, &self.options.settings);
        cycle.scene = Some(built);
        let p = match result {
            Ok(p) => p,
            Err(e) => {
                cycle.status = PlanStatus::NoFeasibleMode;
                cycle.detail = Some(format!("the planner's numerics failed: {e}"));
                return;
            }
        };
        let Some((outcome, solution)) = p.selected_solution() else {
            cycle.status = PlanStatus::NoFeasibleMode;
            cycle.detail = Some(format!(
                "no feasible mode among {} candidates",
                p.outcomes.len()
            ));
            return;
        };
        match self.action(stage, estimate, &outcome.mode.to_string(), solution) {
            Ok(action) => cycle.action = Some(action),
            Err(why) => {
                cycle.status = PlanStatus::NoFeasibleMode;
                cycle.detail = Some(why);
            }
        }
    }

    /// The action of a solution (scaled space, as `sg plan` prints it), validated.
    fn action(
        &self,
        stage: usize,
        estimate: &ObjectEstimate,
        mode_letters: &str,
        s: &Solution,
    ) -> Result<HfvcAction, String> {
        let r = &s.hfvc.r_a;
        let control = PlannedControl {
            mode: mode_letters,
            r_a: std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])),
            w_av: &s.hfvc.w_av,
            eta_af: &s.eta_af,
            psi: s.psi,
            characteristic_length_m: self.task.characteristic_length_m,
        };
        let stamp = ActionStamp {
            stamp_ns: estimate.stamp_ns,
            valid_for_ns: self.options.valid_for_ns,
            stage: u32_of(stage),
            based_on_estimate_seq: estimate.seq,
            estimate_object_pose_in_plane: estimate.object_pose_in_plane,
            estimate_hand_pose_in_plane: estimate.hand_pose_in_plane,
        };
        HfvcAction::new(&control, &stamp).map_err(|e| format!("the planned action is invalid: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sg_mechanics::Scene;
    use sg_test_kit::config_path;

    const MS: u64 = 1_000_000;

    fn task(name: &str) -> Task {
        match sg_task::load_task(config_path(format!("tasks/{name}"))) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        }
    }

    fn estimate(seq: u64, stamp_ms: u64, object: [f64; 3], hand: [f64; 3]) -> ObjectEstimate {
        ObjectEstimate {
            seq,
            stamp_ns: stamp_ms * MS,
            object_pose_in_plane: object,
            hand_pose_in_plane: hand,
            stage: 0,
            mode: [0; sg_msgs::MAX_MODE_LEN],
            mode_len: 0,
        }
    }

    const BLOCK: [f64; 3] = [0.0, 0.05, 0.0];
    const FINGER: [f64; 3] = [0.0, 0.1, 0.0];

    fn pivot_planner() -> Planner {
        Planner::new(
            task("finger-block-pivot.toml"),
            PlannerOptions::with_valid_for_s(0.1),
        )
    }

    #[test]
    fn the_start_pose_gives_the_shipped_sg_plan_action() {
        let mut planner = pivot_planner();
        let cycle = planner
            .on_estimate(&estimate(7, 1000, BLOCK, FINGER))
            .expect("the first estimate plans");
        assert_eq!(cycle.status, PlanStatus::Planned, "{:?}", cycle.detail);
        assert_eq!(cycle.event, StageEvent::Started { stage: 0 });
        let action = cycle.action.expect("an action");
        // What `sg plan config/scenes/finger_block_sff.json` selects.
        let text =
            std::fs::read_to_string(config_path("scenes/finger_block_sff.json")).expect("read");
        let scene = Scene::from_json(&text).expect("scene");
        let p = plan(&scene, &PlannerSettings::default()).expect("plans");
        let (outcome, s) = p.selected_solution().expect("selected");
        assert_eq!(action.mode_str(), outcome.mode.to_string());
        assert_eq!(action.mode_str(), "sff");
        assert_eq!(action.psi, s.psi);
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(action.r_a[i][j], s.hfvc.r_a[(i, j)]);
            }
        }
        assert_eq!(action.w_av_used(), s.hfvc.w_av.as_slice());
        assert_eq!(action.eta_af_used(), s.eta_af.as_slice());
        // ALGORITHMS.md 11.2: sff at x = 0, μ_e = 0.8.
        assert!((action.psi - 0.261157).abs() < 1e-6, "{}", action.psi);
        assert_eq!((action.n_af, action.n_av), (2, 1));
        assert!((action.w_av[0] - 0.011180).abs() < 1e-6);
        // Wire fields.
        assert_eq!(action.stamp_ns, 1000 * MS);
        assert_eq!(action.based_on_estimate_seq, 7);
        assert_eq!(action.valid_for_ns, 100 * MS);
        assert_eq!(action.stage, 0);
        assert_eq!(action.characteristic_length_m, 0.15);
        assert!(action.validate().is_ok());
        // The status of the cycle.
        let status = cycle.status_message(3, 5, 9, 11);
        assert_eq!(status.status().ok(), Some(PlanStatus::Planned));
        assert_eq!((status.action_seq, status.plan_time_ns), (9, 11));
        assert_eq!(
            (status.stage, status.stage_count, status.stages_completed),
            (0, 1, 0)
        );
        assert_eq!(status.mode_str(), "sff");
        assert!(status.validate().is_ok());
    }

    #[test]
    fn cycles_follow_the_replan_period_on_estimate_stamps() {
        let mut planner = pivot_planner();
        assert!(
            planner
                .on_estimate(&estimate(1, 0, BLOCK, FINGER))
                .is_some()
        );
        // 50 ms replan period: estimates at 2 ms steps do not plan until 50 ms have passed.
        for k in 1..25 {
            assert!(
                planner
                    .on_estimate(&estimate(1 + k, 2 * k, BLOCK, FINGER))
                    .is_none()
            );
        }
        assert!(
            planner
                .on_estimate(&estimate(26, 50, BLOCK, FINGER))
                .is_some()
        );
        assert!(
            planner
                .on_estimate(&estimate(27, 60, BLOCK, FINGER))
                .is_none()
        );
        // Stamps going backwards (a restarted estimator) plan at once.
        assert!(
            planner
                .on_estimate(&estimate(1, 5, BLOCK, FINGER))
                .is_some()
        );
    }

    #[test]
    fn reaching_the_angle_finishes_the_task_and_stops_the_actions() {
        let mut planner = pivot_planner();
        planner.on_estimate(&estimate(1, 0, BLOCK, FINGER));
        // Pivoted 0.31 rad about the left corner: past the task's 0.3.
        let theta: f64 = 0.31;
        let c = [
            -0.05 + 0.05 * (theta.cos() - theta.sin()),
            0.05 * (theta.sin() + theta.cos()),
        ];
        let top = [c[0] - 0.05 * theta.sin(), c[1] + 0.05 * theta.cos(), 0.0];
        let done = planner
            .on_estimate(&estimate(2, 10, [c[0], c[1], theta], top))
            .expect("a finishing cycle");
        assert_eq!(done.status, PlanStatus::Done);
        assert_eq!(done.event, StageEvent::Done);
        assert!(done.action.is_none());
        let retraction = done.retraction.expect("the last action is retracted");
        assert_eq!((retraction.valid_for_ns, retraction.stamp_ns), (1, 10 * MS));
        assert_eq!(retraction.mode_str(), "sff");
        assert!(retraction.validate().is_ok());
        assert_eq!((done.stage, done.stages_completed), (1, 1));
        assert_eq!(planner.progress(), TaskProgress::Done);
        // Later cycles say Done again, at the replan period.
        assert!(
            planner
                .on_estimate(&estimate(3, 20, BLOCK, FINGER))
                .is_none()
        );
        let again = planner
            .on_estimate(&estimate(4, 70, BLOCK, FINGER))
            .expect("status");
        assert_eq!(
            (again.status, again.event),
            (PlanStatus::Done, StageEvent::Continue)
        );
    }

    #[test]
    fn a_stage_timeout_fails_the_task() {
        let mut planner = pivot_planner();
        planner.on_estimate(&estimate(1, 0, BLOCK, FINGER));
        let failed = planner
            .on_estimate(&estimate(2, 10_001, BLOCK, FINGER))
            .expect("a failing cycle");
        assert_eq!(failed.status, PlanStatus::Failed);
        assert_eq!(failed.event, StageEvent::TimedOut { stage: 0 });
        assert_eq!(failed.stage, 0);
        assert!(failed.action.is_none());
        assert_eq!(failed.retraction.map(|a| a.valid_for_ns), Some(1));
        assert!(failed.status_message(1, 0, 0, 0).validate().is_ok());
    }

    #[test]
    fn a_lost_object_is_a_bad_scene_and_bad_estimates_are_ignored() {
        let mut planner = pivot_planner();
        let lifted = planner
            .on_estimate(&estimate(1, 0, [0.0, 0.08, 0.0], [0.0, 0.13, 0.0]))
            .expect("a cycle");
        assert_eq!(lifted.status, PlanStatus::BadScene);
        assert!(
            lifted
                .detail
                .as_deref()
                .is_some_and(|d| d.contains("environment"))
        );
        assert!(lifted.action.is_none());
        let mut nan = estimate(2, 100, BLOCK, FINGER);
        nan.object_pose_in_plane[2] = f64::NAN;
        assert!(planner.on_estimate(&nan).is_none());
        let mut bad_mode = estimate(3, 200, BLOCK, FINGER);
        bad_mode.mode_len = 40;
        assert!(planner.on_estimate(&bad_mode).is_none());
        // A good one still plans.
        let ok = planner
            .on_estimate(&estimate(4, 300, BLOCK, FINGER))
            .expect("cycle");
        assert_eq!(ok.status, PlanStatus::Planned);
    }

    #[test]
    fn a_restarted_planner_resumes_the_estimates_stage() {
        let mut planner = Planner::new(
            task("cube-flip.toml"),
            PlannerOptions::with_valid_for_s(0.1),
        );
        // The cube on its corner, the palm level on the apex: stage 2 ("tilt") was running.
        let h = 0.02175;
        let e2 = [-h, 0.0];
        let s2 = std::f64::consts::FRAC_1_SQRT_2 * 2.0 * h;
        let object = [e2[0], e2[1] + s2, std::f64::consts::FRAC_PI_4];
        let apex = [e2[0], e2[1] + 2.0 * s2];
        let mut e = estimate(1, 0, object, [apex[0] - h, apex[1], 0.0]);
        e.stage = 2;
        let cycle = planner.on_estimate(&e).expect("cycle");
        assert_eq!(cycle.event, StageEvent::Started { stage: 2 });
        assert_eq!((cycle.stage, cycle.stages_completed), (2, 2));
        assert_eq!(cycle.status, PlanStatus::Planned, "{:?}", cycle.detail);
        assert_eq!(cycle.action.map(|a| a.stage), Some(2));
    }

    #[test]
    fn the_cube_flip_advances_through_its_stages() {
        let mut planner = Planner::new(
            task("cube-flip.toml"),
            PlannerOptions::with_valid_for_s(0.1),
        );
        let start = planner
            .on_estimate(&estimate(1, 0, [0.0, 0.02175, 0.0], [0.0, 0.0435, 0.0]))
            .expect("cycle");
        assert_eq!(start.mode(), "sfff", "goal P1");
        // The cube on its corner with the palm still on its face: stage 0 ends, stage 1 plans.
        let h = 0.02175;
        let phi = std::f64::consts::FRAC_PI_4;
        let e2 = Vector2::new(-h, 0.0);
        let c = e2 + sg_geometry::rotate(&Vector2::new(h, h), phi);
        let p = e2 + sg_geometry::rotate(&Vector2::new(h, 2.0 * h), phi);
        let next = planner
            .on_estimate(&estimate(2, 10, [c.x, c.y, phi + 1e-4], [p.x, p.y, phi]))
            .expect("cycle");
        assert_eq!(
            next.event,
            StageEvent::Advanced {
                completed: 0,
                stage: 1
            }
        );
        assert_eq!(next.status, PlanStatus::Planned, "{:?}", next.detail);
        assert_eq!(next.action.map(|a| a.stage), Some(1));
        assert_eq!(next.stages_completed, 1);
    }
}
