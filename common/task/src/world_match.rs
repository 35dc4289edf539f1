//! [`check_world_matches_task`]: a setup's task and its simulator world describe the same
//! bodies.
//!
//! A task's geometry sections are the world's (`config/tasks/cube-flip.toml`: "the geometry
//! sections are the simulator world's"): the planner and the pose estimator plan for the
//! object, environment, friction and hand of the task, the simulator moves those of the world.
//! Two files that disagree (a vertex moved in one, a table more slippery in the other, a palm
//! for a finger) give a run that plans for a world that is not there, and fails in ways that
//! say nothing of the cause; so a setup naming both is refused up front, naming both files and
//! the first field that differs.

use std::path::Path;

use sg_config::{EnvironmentSegment, HandShape, Object, Pose2, SimWorld};
use sg_geometry::{compact, compact_list};

use crate::{Task, TaskError};

/// The first field where the task's and the world's bodies differ: its dotted path (the same
/// in both files) and the two values.
struct Difference {
    field: String,
    task: String,
    world: String,
}

/// Collects the first difference, field by field, in file order.
#[derive(Default)]
struct Compare {
    first: Option<Difference>,
}

impl Compare {
    /// Records `field` when `task != world` and nothing differed before.
    fn value<T: PartialEq>(
        &mut self,
        field: impl Fn() -> String,
        task: &T,
        world: &T,
        show: impl Fn(&T) -> String,
    ) {
        if self.first.is_none() && task != world {
            self.first = Some(Difference {
                field: field(),
                task: show(task),
                world: show(world),
            });
        }
    }

    fn number(&mut self, field: impl Fn() -> String, task: f64, world: f64) {
        self.value(field, &task, &world, |x| compact(*x));
    }

    fn point(&mut self, field: impl Fn() -> String, task: [f64; 2], world: [f64; 2]) {
        self.value(field, &task, &world, |p| compact_list(p));
    }

    fn optional_number(
        &mut self,
        field: impl Fn() -> String,
        task: Option<f64>,
        world: Option<f64>,
    ) {
        self.value(field, &task, &world, |x| {
            x.map_or_else(|| "none".to_owned(), compact)
        });
    }

    fn pose(&mut self, field: &str, task: &Pose2, world: &Pose2) {
        self.number(|| format!("{field}.x_m"), task.x_m, world.x_m);
        self.number(|| format!("{field}.y_m"), task.y_m, world.y_m);
        self.number(
            || format!("{field}.theta_rad"),
            task.theta_rad,
            world.theta_rad,
        );
    }

    fn object(&mut self, task: &Object, world: &Object) {
        let field = "object.vertices_m";
        self.value(
            || field.to_owned(),
            &task.vertices_m.len(),
            &world.vertices_m.len(),
            |n| format!("{n} vertices"),
        );
        for (i, (t, w)) in task.vertices_m.iter().zip(&world.vertices_m).enumerate() {
            self.point(|| format!("{field}[{i}]"), *t, *w);
        }
        self.optional_number(|| "object.mass_kg".to_owned(), task.mass_kg, world.mass_kg);
        self.value(
            || "object.center_of_mass_m".to_owned(),
            &task.center_of_mass_m,
            &world.center_of_mass_m,
            |c| c.map_or_else(|| "none (the centroid)".to_owned(), |c| compact_list(&c)),
        );
        self.pose(
            "object.initial_world_from_object",
            &task.initial_world_from_object,
            &world.initial_world_from_object,
        );
    }

    fn environment(&mut self, task: &[EnvironmentSegment], world: &[EnvironmentSegment]) {
        self.value(
            || "environment".to_owned(),
            &task.len(),
            &world.len(),
            |n| format!("{n} segment(s)"),
        );
        for (i, (t, w)) in task.iter().zip(world).enumerate() {
            let p = format!("environment[{i}]");
            self.value(
                || format!("{p}.name"),
                &t.name,
                &w.name,
                |n| {
                    n.as_ref()
                        .map_or_else(|| "none".to_owned(), |n| format!("{n:?}"))
                },
            );
            self.point(
                || format!("{p}.start_in_world_m"),
                t.start_in_world_m,
                w.start_in_world_m,
            );
            self.point(
                || format!("{p}.end_in_world_m"),
                t.end_in_world_m,
                w.end_in_world_m,
            );
            self.optional_number(|| format!("{p}.mu"), t.mu, w.mu);
        }
    }

    fn hand(&mut self, task: &HandShape, world: &HandShape) {
        let kind = |s: &HandShape| match s {
            HandShape::PointFinger { .. } => "\"point_finger\"".to_owned(),
            HandShape::Palm { .. } => "\"palm\"".to_owned(),
        };
        self.value(
            || "hand.shape.type".to_owned(),
            &kind(task),
            &kind(world),
            Clone::clone,
        );
        match (task, world) {
            (HandShape::PointFinger { radius_m: t }, HandShape::PointFinger { radius_m: w }) => {
                self.number(|| "hand.shape.radius_m".to_owned(), *t, *w);
            }
            (
                HandShape::Palm {
                    start_in_hand_m: ts,
                    end_in_hand_m: te,
                },
                HandShape::Palm {
                    start_in_hand_m: ws,
                    end_in_hand_m: we,
                },
            ) => {
                self.point(|| "hand.shape.start_in_hand_m".to_owned(), *ts, *ws);
                self.point(|| "hand.shape.end_in_hand_m".to_owned(), *te, *we);
            }
            // Different types: already recorded above.
            _ => {}
        }
    }
}

/// Checks that `task` (read from `task_path`) describes the bodies of `world` (read from
/// `world_path`): the same object (vertices, mass, centre of mass, initial pose), the same
/// environment segments (names, ends, friction), the same friction coefficients and the same
/// hand shape, number for number. The launcher calls it for a setup that names both a
/// `process.task_file` and a `process.world_file`.
///
/// # Errors
///
/// [`TaskError::WorldMismatch`] naming both files, the first field (in file order) that
/// differs, and its two values.
pub fn check_world_matches_task(
    task: &Task,
    task_path: &Path,
    world: &SimWorld,
    world_path: &Path,
) -> Result<(), TaskError> {
    let mut compare = Compare::default();
    compare.object(&task.object, &world.object);
    compare.environment(&task.environment, &world.environment);
    compare.number(
        || "friction.mu_object_environment".to_owned(),
        task.friction.mu_object_environment,
        world.friction.mu_object_environment,
    );
    compare.number(
        || "friction.mu_object_hand".to_owned(),
        task.friction.mu_object_hand,
        world.friction.mu_object_hand,
    );
    compare.hand(&task.hand.shape, &world.hand.shape);
    match compare.first {
        None => Ok(()),
        Some(d) => Err(TaskError::WorldMismatch {
            task_path: task_path.to_path_buf(),
            world_path: world_path.to_path_buf(),
            field: d.field,
            task_value: d.task,
            world_value: d.world,
        }),
    }
}
