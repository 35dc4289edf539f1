//! [`Task`]: one task file, `config/tasks/<task>.toml` — the geometry and friction the planner
//! and the pose estimator model, and the stages to run.

use std::path::Path;

use serde::{Deserialize, Serialize};
use sg_config::{
    EnvironmentSegment, Friction, FtSensor, Hand, HandShape, Object, Pose2, SimWorld, check,
};
use sg_geometry::bounds::MAX_FORCE_MAGNITUDE_N;
use sg_geometry::{
    MAX_CHARACTERISTIC_LENGTH_M, MIN_CHARACTERISTIC_LENGTH_M, compact,
    is_sane_characteristic_length,
};

use crate::end_condition::EndCondition;
use crate::error::{IN_MEMORY_PATH, Invalid, TaskError};
use crate::goal::Goal;

/// A task: object, environment, hand shape, friction, scaling and a list of stages.
///
/// The geometry sections have the same schema as the simulator world's (`sg_config::SimWorld`:
/// `[object]`, `[[environment]]`, `[friction]`, `[hand.shape]`), so a task describes the world
/// a planner believes in with the same words; frames: `world` is the task plane, x right, y up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// File kind tag, `"task"` (required).
    pub kind: TaskKind,
    /// Free text for humans and logs (default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Characteristic length L that scales torques and angular rates in the planner
    /// (`ALGORITHMS.md` §1.4; m, default: 0.15, 0.001 to 10: `sg_geometry`'s range). It
    /// travels in every action.
    #[serde(default = "defaults::characteristic_length_m")]
    pub characteristic_length_m: f64,
    /// Nominal force magnitude K of the force-controlled action (N, default: 15, > 0, at most
    /// 10⁴).
    #[serde(default = "defaults::force_magnitude_n")]
    pub force_magnitude_n: f64,
    /// A feature pair is an active contact while its gap is at most this (m, default: 0.001,
    /// > 0).
    #[serde(default = "defaults::contact_tolerance_m")]
    pub contact_tolerance_m: f64,
    /// ... and while it penetrates by at most this: an estimate of a pressed contact puts the
    /// hand a spring deflection into the object (1.5 mm at 15 N and 10⁴ N/m), so penetration
    /// is contact, but a gap far below zero is the far side of the polygon (m, default: 0.005,
    /// ≥ 0).
    #[serde(default = "defaults::max_penetration_m")]
    pub max_penetration_m: f64,
    /// Pose `world_from_object` a successful run should end at, for reports (m, m, rad,
    /// default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected_final_world_from_object: Option<Pose2>,
    /// How far from `expected_final_world_from_object` the object may end for the run to
    /// count as a success (m, default: 0.005, > 0): `sg launch` judges it on the simulator's
    /// ground truth (on a robot, on the estimate).
    #[serde(default = "default_final_position_tolerance_m")]
    pub final_position_tolerance_m: f64,
    /// The same for the object's angle (rad, default: 0.05 ≈ 2.9°, > 0).
    #[serde(default = "default_final_angle_tolerance_rad")]
    pub final_angle_tolerance_rad: f64,
    /// The object: convex counter-clockwise polygon, mass, centre of mass and the initial pose
    /// `initial_world_from_object` (required; the schema of `sg_config::Object`).
    pub object: Object,
    /// Fixed environment segments, free side to the left of `start → end` (at least one,
    /// required; the schema of `sg_config::EnvironmentSegment`).
    pub environment: Vec<EnvironmentSegment>,
    /// Friction coefficients per contact pair (required; `sg_config::Friction`): a segment's
    /// own `mu` overrides `mu_object_environment`.
    pub friction: Friction,
    /// The hand's geometry (required).
    pub hand: TaskHand,
    /// The stages, run in order (at least one, required).
    pub stages: Vec<Stage>,
}

/// The `kind` tag of a task file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// `kind = "task"`.
    Task,
}

/// The hand of a task: only its shape (its pose comes from the estimates).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskHand {
    /// `[hand.shape]`: `type = "point_finger"` (optional `radius_m`) or `type = "palm"` with
    /// `start_in_hand_m`, `end_in_hand_m` (required; `sg_config::HandShape`).
    pub shape: HandShape,
}

/// One stage: a velocity goal held until an end condition, replanned periodically.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    /// Short unique name, printed in logs and used as the scene's name (required, non-empty).
    pub name: String,
    /// Free text (default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The velocity goal in readable form, an inline table such as
    /// `{ object_angular_velocity_rad_s = 0.1 }` (required; see [`Goal`]).
    pub goal: Goal,
    /// Time between two plans, measured on the estimates' stamps (s, default: 0.05, > 0). Keep
    /// it below the setup's `timeouts.action_valid_for_s`, or the executor holds in between.
    #[serde(default = "defaults::replan_period_s")]
    pub replan_period_s: f64,
    /// When the stage is over, an inline table such as `{ object_rotated_rad = 0.35 }`
    /// (required; see [`EndCondition`]).
    pub end: EndCondition,
    /// The task fails when the stage has not ended this long after it started, on the
    /// estimates' stamps (s, required, > 0).
    pub timeout_s: f64,
}

/// Default values, one function per defaulted field (serde needs functions).
mod defaults {
    pub(super) fn characteristic_length_m() -> f64 {
        sg_mechanics::scene::DEFAULT_CHARACTERISTIC_LENGTH
    }
    pub(super) fn force_magnitude_n() -> f64 {
        sg_mechanics::scene::DEFAULT_FORCE_MAGNITUDE
    }
    pub(super) fn contact_tolerance_m() -> f64 {
        1e-3
    }
    pub(super) fn max_penetration_m() -> f64 {
        5e-3
    }
    pub(super) fn replan_period_s() -> f64 {
        0.05
    }
}

/// Checks the characteristic length against the one range every input carrying an `L` is held
/// to ([`sg_geometry::is_sane_characteristic_length`]).
fn characteristic_length(field: &str, length_m: f64) -> Result<(), Invalid> {
    check::finite(field, length_m)?;
    if is_sane_characteristic_length(length_m) {
        Ok(())
    } else {
        Err(Invalid::new(
            field,
            compact(length_m),
            format!(
                "must be between {} and {} m (the size of the object: torques are divided and \
                 angular rates multiplied by it, and far outside this range the planner's cones \
                 and margins lose every digit)",
                compact(MIN_CHARACTERISTIC_LENGTH_M),
                compact(MAX_CHARACTERISTIC_LENGTH_M)
            ),
        ))
    }
}

impl Task {
    /// Parses and validates a task from TOML text.
    ///
    /// # Errors
    ///
    /// [`TaskError::Parse`] (path `<string>`) for bad TOML or schema mismatches,
    /// [`TaskError::Invalid`] for values that break a rule of [`Task::validate`].
    pub fn from_toml_str(text: &str) -> Result<Self, TaskError> {
        parse(Path::new(IN_MEMORY_PATH), text)
    }

    /// Checks every rule: all numbers finite; L within `sg_geometry`'s range (1 mm to 10 m);
    /// K, the contact tolerance, replanning periods and timeouts positive, K at most 10⁴ N, the
    /// penetration allowance ≥ 0; the geometry as a simulator world file checks it (convex
    /// counter-clockwise polygon with its centre of mass inside, at least one environment
    /// segment, segments and palm not degenerate, and the sane ranges of
    /// `sg_geometry::bounds`: coordinates within ±10 m, μ from 0 to 10, radius and palm at most
    /// 1 m, mass at most 1000 kg); at least one stage; stage names non-empty and unique; every
    /// goal with at least one row, no contradiction and sane speeds (at most 10 m/s and
    /// 100 rad/s); end conditions with a usable target.
    ///
    /// # Errors
    ///
    /// [`TaskError::Invalid`] (path `<string>`) naming the first offending field (dotted path)
    /// and its value.
    pub fn validate(&self) -> Result<(), TaskError> {
        self.check()
            .map_err(|e| e.in_file(Path::new(IN_MEMORY_PATH)))
    }

    fn check(&self) -> Result<(), Invalid> {
        characteristic_length("characteristic_length_m", self.characteristic_length_m)?;
        check::positive("force_magnitude_n", self.force_magnitude_n)?;
        check::at_most(
            "force_magnitude_n",
            self.force_magnitude_n,
            MAX_FORCE_MAGNITUDE_N,
            "the largest sane force magnitude",
        )?;
        check::positive("contact_tolerance_m", self.contact_tolerance_m)?;
        check::non_negative("max_penetration_m", self.max_penetration_m)?;
        check::positive(
            "final_position_tolerance_m",
            self.final_position_tolerance_m,
        )?;
        check::positive("final_angle_tolerance_rad", self.final_angle_tolerance_rad)?;
        if let Some(p) = &self.expected_final_world_from_object {
            let field = "expected_final_world_from_object";
            check::coordinate(&format!("{field}.x_m"), p.x_m)?;
            check::coordinate(&format!("{field}.y_m"), p.y_m)?;
            check::finite(&format!("{field}.theta_rad"), p.theta_rad)?;
        }
        self.check_geometry()?;
        if self.stages.is_empty() {
            return Err(Invalid::new(
                "stages",
                "[]",
                "a task needs at least one stage",
            ));
        }
        for (i, stage) in self.stages.iter().enumerate() {
            let prefix = format!("stages[{i}]");
            if stage.name.trim().is_empty() {
                return Err(Invalid::new(
                    format!("{prefix}.name"),
                    format!("{:?}", stage.name),
                    "must not be empty",
                ));
            }
            if self.stages[..i].iter().any(|s| s.name == stage.name) {
                return Err(Invalid::new(
                    format!("{prefix}.name"),
                    format!("{:?}", stage.name),
                    "stage names must be unique",
                ));
            }
            stage.goal.validate(&format!("{prefix}.goal"))?;
            check::positive(&format!("{prefix}.replan_period_s"), stage.replan_period_s)?;
            stage.end.validate(&format!("{prefix}.end"))?;
            check::positive(&format!("{prefix}.timeout_s"), stage.timeout_s)?;
        }
        Ok(())
    }

    /// The geometry checks, done by the simulator world's own validation (same sections, same
    /// dotted paths, one set of rules for what the simulator and the planner believe, the sane
    /// physical ranges and the environment a shared grasp needs included).
    fn check_geometry(&self) -> Result<(), Invalid> {
        Ok(self.as_sim_world().validate_shared_grasp()?)
    }

    /// A simulator world with this task's object, environment, friction and hand shape and
    /// default everything else (hand at the world origin, no noise): what the geometry
    /// validation runs on, and handy for tests that compare a task with a world.
    pub fn as_sim_world(&self) -> SimWorld {
        SimWorld {
            kind: None,
            description: self.description.clone(),
            time_step_s: 0.002,
            mode: sg_config::SimMode::Lockstep,
            gravity_m_per_s2: 9.81,
            object: self.object.clone(),
            environment: self.environment.clone(),
            friction: self.friction.clone(),
            hand: Hand {
                initial_world_from_hand: Pose2 {
                    x_m: 0.0,
                    y_m: 0.0,
                    theta_rad: 0.0,
                },
                stiffness_n_per_m: 10_000.0,
                stiffness_n_m_per_rad: 25.0,
                max_speed_m_per_s: 0.25,
                max_angular_speed_rad_per_s: 2.0,
                shape: self.hand.shape.clone(),
            },
            ft_sensor: FtSensor::default(),
        }
    }

    /// The object–environment friction coefficient of segment `index`: its own `mu`, else
    /// `friction.mu_object_environment`. `None` when there is no such segment.
    pub fn mu_environment(&self, index: usize) -> Option<f64> {
        self.environment
            .get(index)
            .map(|s| s.mu.unwrap_or(self.friction.mu_object_environment))
    }

    /// The object's initial pose as a geometry pose.
    pub fn initial_world_from_object(&self) -> sg_geometry::Pose2 {
        to_pose(&self.object.initial_world_from_object)
    }

    /// The expected final pose as a geometry pose, if the task gives one.
    pub fn expected_final_world_from_object(&self) -> Option<sg_geometry::Pose2> {
        self.expected_final_world_from_object.as_ref().map(to_pose)
    }
}

fn default_final_position_tolerance_m() -> f64 {
    0.005
}

fn default_final_angle_tolerance_rad() -> f64 {
    0.05
}

/// A config pose as a geometry pose.
pub fn to_pose(p: &Pose2) -> sg_geometry::Pose2 {
    sg_geometry::Pose2::new(p.theta_rad, sg_geometry::Vector2::new(p.x_m, p.y_m))
}

/// Parses TOML text into a [`Task`] and validates it; `path` only labels errors.
fn parse(path: &Path, text: &str) -> Result<Task, TaskError> {
    let deserializer = toml::Deserializer::parse(text)
        .map_err(|e| TaskError::from_toml(path, text, ".".to_owned(), &e))?;
    let task: Task = serde_path_to_error::deserialize(deserializer).map_err(|e| {
        let field = e.path().to_string();
        TaskError::from_toml(path, text, field, e.inner())
    })?;
    task.check().map_err(|e| e.in_file(path))?;
    Ok(task)
}

/// Reads, parses and validates a task file.
///
/// # Errors
///
/// [`TaskError::Io`] if the file cannot be read, [`TaskError::Parse`] with line and column for
/// bad TOML, unknown or missing fields, [`TaskError::Invalid`] for a broken rule; the file's
/// path is in each.
pub fn load_task(path: impl AsRef<Path>) -> Result<Task, TaskError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| TaskError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(path, &text)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A minimal valid task: the Fig. 7 block with one pivot stage.
    pub(crate) const BLOCK: &str = r#"
kind = "task"
[object]
vertices_m = [[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]]
initial_world_from_object = { x_m = 0.0, y_m = 0.05, theta_rad = 0.0 }
[[environment]]
start_in_world_m = [-0.5, 0.0]
end_in_world_m = [0.5, 0.0]
[friction]
mu_object_environment = 0.8
mu_object_hand = 1.0
[hand.shape]
type = "point_finger"
[[stages]]
name = "pivot"
goal = { object_angular_velocity_rad_s = 0.1 }
end = { object_rotated_rad = 0.3 }
timeout_s = 10.0
"#;

    pub(crate) fn block() -> Task {
        match Task::from_toml_str(BLOCK) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        }
    }

    fn invalid_field(text: &str) -> String {
        match Task::from_toml_str(text) {
            Err(TaskError::Invalid { field, .. }) => field,
            other => panic!("expected an invalid field, got {other:?}"),
        }
    }

    #[test]
    fn defaults_fill_the_omitted_fields() {
        let t = block();
        assert_eq!(t.characteristic_length_m, 0.15);
        assert_eq!(t.force_magnitude_n, 15.0);
        assert_eq!(t.contact_tolerance_m, 1e-3);
        assert_eq!(t.max_penetration_m, 5e-3);
        assert_eq!(t.stages[0].replan_period_s, 0.05);
        assert_eq!(t.stages[0].end, EndCondition::ObjectRotatedRad(0.3));
        assert_eq!(t.expected_final_world_from_object(), None);
        assert_eq!(t.mu_environment(0), Some(0.8));
        assert_eq!(t.mu_environment(1), None);
    }

    #[test]
    fn unknown_fields_and_kinds_are_parse_errors_with_a_position() {
        let typo = BLOCK.replace("timeout_s = 10.0", "timeout_s = 10.0\ntimout_s = 1.0");
        match Task::from_toml_str(&typo) {
            Err(TaskError::Parse {
                line,
                message,
                field,
                ..
            }) => {
                assert!(message.contains("timout_s"), "{message}");
                assert!(line.is_some());
                assert!(field.starts_with("stages"), "{field}");
            }
            other => panic!("{other:?}"),
        }
        let wrong_kind = BLOCK.replace("kind = \"task\"", "kind = \"sim_world\"");
        assert!(matches!(
            Task::from_toml_str(&wrong_kind),
            Err(TaskError::Parse { .. })
        ));
        let bad_end = BLOCK.replace("object_rotated_rad", "object_spun_rad");
        let err = Task::from_toml_str(&bad_end).expect_err("unknown end condition");
        assert!(err.to_string().contains("object_spun_rad"), "{err}");
        assert!(Task::from_toml_str("not toml at all [").is_err());
    }

    #[test]
    fn broken_rules_name_their_field() {
        assert_eq!(
            invalid_field(&BLOCK.replace(
                "kind = \"task\"",
                "kind = \"task\"\ncharacteristic_length_m = 0.0"
            )),
            "characteristic_length_m"
        );
        assert_eq!(
            invalid_field(&BLOCK.replace("timeout_s = 10.0", "timeout_s = -1.0")),
            "stages[0].timeout_s"
        );
        assert_eq!(
            invalid_field(&BLOCK.replace(
                "goal = { object_angular_velocity_rad_s = 0.1 }",
                "goal = {}"
            )),
            "stages[0].goal"
        );
        assert_eq!(
            invalid_field(
                &BLOCK.replace("[0.05, 0.05], [-0.05, 0.05]", "[-0.05, 0.05], [0.05, 0.05]")
            ),
            "object.vertices_m[2]"
        );
        assert_eq!(
            invalid_field(&BLOCK.replace("mu_object_hand = 1.0", "mu_object_hand = -1.0")),
            "friction.mu_object_hand"
        );
        assert_eq!(
            invalid_field(&BLOCK.replace(
                "end = { object_rotated_rad = 0.3 }",
                "end = { object_moved_m = 0.0 }"
            )),
            "stages[0].end.object_moved_m"
        );
        let twice = format!(
            "{BLOCK}\n[[stages]]\nname = \"pivot\"\ngoal = {{ object_static = true }}\nend = {{ elapsed_s = 1.0 }}\ntimeout_s = 2.0\n"
        );
        assert_eq!(invalid_field(&twice), "stages[1].name");
        let no_table = BLOCK.replace(
            "[[environment]]\nstart_in_world_m = [-0.5, 0.0]\nend_in_world_m = [0.5, 0.0]\n",
            "",
        );
        assert!(Task::from_toml_str(&no_table).is_err());
    }

    #[test]
    fn load_task_names_the_file() {
        let missing = load_task("/nonexistent/task.toml").expect_err("no such file");
        assert!(matches!(missing, TaskError::Io { .. }));
        assert!(missing.to_string().contains("/nonexistent/task.toml"));
        assert_eq!(missing.field(), None);
    }

    #[test]
    fn a_task_round_trips_through_toml() {
        let t = block();
        let text = match toml::to_string(&t) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let back = Task::from_toml_str(&text).expect("reparses");
        assert_eq!(back, t);
    }
}
