//! [`RobotSetup`]: one robot (or simulator) setup file, `config/<setup>.toml`.
//!
//! Sections: `[task_plane]`, `[rates]`, `[executor]`, `[limits]`, `[timeouts]`, `[process]`.
//! Frames: `base` is the robot base frame (the UR base, or the simulator's 3-D world), `tool` the
//! FT sensor / tool frame, `plane` the planar task frame whose x-y plane holds the task.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::check;
use crate::{ConfigError, ConfigKind, NetFtConfig, UrRtde};

/// A robot setup: everything the process set of `sg launch` needs besides the task itself.
///
/// Parse with [`crate::load_robot_setup`] (reads, parses, validates and resolves paths) or
/// [`RobotSetup::from_toml_str`] (parses and validates; paths stay as written).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSetup {
    /// File kind tag, `"robot_setup"` (optional; default: absent, then the file's directory
    /// decides, see the crate docs). Any other value is rejected.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<ConfigKind>,
    /// Free text for humans and logs (default: absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Where the planar task lives in the robot base frame (required).
    pub task_plane: TaskPlane,
    /// Loop rates (default: see [`Rates`]).
    #[serde(default)]
    pub rates: Rates,
    /// Gains of the planar HFVC executor (default: see [`Executor`]).
    #[serde(default)]
    pub executor: Executor,
    /// Safety limits checked every servo tick (required: the workspace box has no default).
    pub limits: Limits,
    /// Staleness and watchdog timeouts (default: see [`Timeouts`]).
    #[serde(default)]
    pub timeouts: Timeouts,
    /// Which processes to run and on what (required).
    pub process: Process,
    /// The UR link (required when `process.driver = "ur5e"`, rejected otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ur_rtde: Option<UrRtde>,
    /// The ATI Net F/T sensor (required when `process.driver = "ur5e"`, rejected otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ft_sensor: Option<NetFtConfig>,
}

/// The task plane as a rigid transform `base_from_plane`: the plane's origin and its x and y
/// axes, all expressed in the robot base frame. The plane's z axis is `x × y`.
///
/// Planar poses `(x, y, θ)` of the task are coordinates in this plane; θ turns about its z axis.
/// The paper's tasks stand in a vertical plane: plane y points up (against gravity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskPlane {
    /// Origin of the plane in the base frame (m, required).
    pub origin_in_base_m: [f64; 3],
    /// The plane's x axis in the base frame (unit vector within 1e-6, dimensionless, required).
    pub x_axis_in_base: [f64; 3],
    /// The plane's y axis in the base frame (unit vector within 1e-6 and orthogonal to
    /// `x_axis_in_base` within 1e-6, dimensionless, required).
    pub y_axis_in_base: [f64; 3],
}

impl TaskPlane {
    /// The plane's z axis (normal) in the base frame, `x_axis_in_base × y_axis_in_base`.
    #[must_use]
    pub fn z_axis_in_base(&self) -> [f64; 3] {
        check::cross3(self.x_axis_in_base, self.y_axis_in_base)
    }

    fn validate(&self) -> Result<(), ConfigError> {
        check::finite_all("task_plane.origin_in_base_m", &self.origin_in_base_m)?;
        check::unit3("task_plane.x_axis_in_base", self.x_axis_in_base)?;
        check::unit3("task_plane.y_axis_in_base", self.y_axis_in_base)?;
        let d = check::dot3(self.x_axis_in_base, self.y_axis_in_base);
        if d.abs() > check::AXIS_TOLERANCE {
            return Err(ConfigError::invalid(
                "task_plane.y_axis_in_base",
                self.y_axis_in_base,
                format!(
                    "must be orthogonal to task_plane.x_axis_in_base within {} \
                     (their dot product is {})",
                    check::AXIS_TOLERANCE,
                    sg_geometry::compact(d)
                ),
            ));
        }
        Ok(())
    }
}

/// Loop rates of the process set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rates {
    /// Servo rate: driver state stream and executor tick (Hz, default: 500). Its period is the
    /// simulator's time step and the unit of the default state-age limit.
    #[serde(default = "defaults::servo_hz")]
    pub servo_hz: f64,
    /// Target planner rate; the planner may fall behind it without stalling the servo (Hz,
    /// default: 50, at most `servo_hz`).
    #[serde(default = "defaults::planner_hz")]
    pub planner_hz: f64,
    /// `ExecutorStatus` publication rate (Hz, default: 20, at most `servo_hz`).
    #[serde(default = "defaults::status_hz")]
    pub status_hz: f64,
}

impl Default for Rates {
    fn default() -> Self {
        Self {
            servo_hz: defaults::servo_hz(),
            planner_hz: defaults::planner_hz(),
            status_hz: defaults::status_hz(),
        }
    }
}

impl Rates {
    /// The servo period `1 / servo_hz` (s).
    #[must_use]
    pub fn servo_period_s(&self) -> f64 {
        1.0 / self.servo_hz
    }

    fn validate(&self) -> Result<(), ConfigError> {
        check::positive("rates.servo_hz", self.servo_hz)?;
        check::positive("rates.planner_hz", self.planner_hz)?;
        check::positive("rates.status_hz", self.status_hz)?;
        check::at_most(
            "rates.planner_hz",
            self.planner_hz,
            self.servo_hz,
            "rates.servo_hz",
        )?;
        check::at_most(
            "rates.status_hz",
            self.status_hz,
            self.servo_hz,
            "rates.servo_hz",
        )
    }
}

/// Gains of the planar hybrid force-velocity controller (ARCHITECTURE §4).
///
/// Velocity-controlled axes track the commanded velocity exactly and have no gains. Each
/// force-controlled axis behaves as a virtual mass-spring-damper driven by the force error
/// `e = η_af − f_measured` plus a clamped integral term:
///
/// ```text
/// M·ẍ + D·ẋ + K·x = e + clamp(k_i·∫e dt, −limit, +limit)
/// ```
///
/// Translation gains apply to the plane's x and y axes, rotation gains to θ. The executor mixes
/// axes through `R_a` in the action's scaled coordinates `[x, y, L·θ]` and `[f_x, f_y, τ/L]`,
/// with `L` the characteristic length the action carries (`HfvcAction::characteristic_length_m`,
/// so planner and executor never disagree on it); there rotation gains become translation-like
/// gains `I/L², D/L², K/L²` and the integral limit `limit/L`
/// ([`RotationGains::scaled_by_lever_arm`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Executor {
    /// How long the executor holds the shared grasp once no valid action is left (the newest
    /// one's horizon passed: planner slow, stalled or restarting): zero velocity on the
    /// velocity-controlled axes, the last action's force set-points kept on the force axes (s,
    /// default: 5, ≥ 0). Only after it the forces ramp down ([`Self::hold_force_ramp_s`]) and
    /// the executor latches `HoldTimeout`.
    ///
    /// Why 5 s: a planner that dies is restarted by `sg launch` after 0.2 s, doubling to 3.2 s
    /// for the fifth failure in a minute, and needs ~0.3 s to load its task and plan; a cube
    /// balanced on its corner under the palm falls as soon as the palm's force goes, so the
    /// grace must outlast that (and a stall of a few seconds), while the held forces are the
    /// planned ones and every tick still checks the wrench limits.
    #[serde(default = "defaults::hold_grace_s")]
    pub hold_grace_s: f64,
    /// After [`Self::hold_grace_s`], the held force set-points ramp linearly to zero over this
    /// time (s, default: 0.5, ≥ 0; 0 drops them at once); then `HoldTimeout` latches.
    #[serde(default = "defaults::hold_force_ramp_s")]
    pub hold_force_ramp_s: f64,
    /// How a wrench-limit fault relieves the force (default: see [`Relief`]).
    #[serde(default)]
    pub relief: Relief,
    /// Gains of force-controlled axes (default: see [`ForceGains`]).
    #[serde(default)]
    pub force: ForceGains,
}

impl Default for Executor {
    fn default() -> Self {
        Self {
            hold_grace_s: defaults::hold_grace_s(),
            hold_force_ramp_s: defaults::hold_force_ramp_s(),
            relief: Relief::default(),
            force: ForceGains::default(),
        }
    }
}

impl Executor {
    fn validate(&self) -> Result<(), ConfigError> {
        check::non_negative("executor.hold_grace_s", self.hold_grace_s)?;
        check::at_most(
            "executor.hold_grace_s",
            self.hold_grace_s,
            MAX_HOLD_S,
            "one hour",
        )?;
        check::non_negative("executor.hold_force_ramp_s", self.hold_force_ramp_s)?;
        check::at_most(
            "executor.hold_force_ramp_s",
            self.hold_force_ramp_s,
            MAX_HOLD_S,
            "one hour",
        )?;
        self.relief.validate()?;
        self.force
            .translation
            .validate("executor.force.translation")?;
        self.force.rotation.validate("executor.force.rotation")
    }
}

/// Longest accepted hold grace or ramp (s): a hold is a pause, not a way of running.
const MAX_HOLD_S: f64 = 3600.0;

/// The reaction to a wrench-limit fault (ARCHITECTURE §4: "a wrench over the limit is relieved
/// before the position is held — never frozen while pressing").
///
/// While any measured wrench component exceeds `release_fraction` of its limit, the hand
/// moves away from the force it applies — every planar axis compliant toward zero wrench,
/// `v = −f / D` with the translation and rotation damping of [`ForceGains`], capped at the
/// speeds below — integrated from the measured pose; once every component is below that
/// fraction it holds position (the fault stays latched). Without a fresh, valid FT sample it
/// holds position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relief {
    /// Fastest relief translation (m/s, default: 0.05, > 0): a few ticks give the fingertip's
    /// millimetres of compliance back without a jolt.
    #[serde(default = "defaults::relief_speed_m_per_s")]
    pub max_speed_m_per_s: f64,
    /// Fastest relief rotation (rad/s, default: 0.5, > 0).
    #[serde(default = "defaults::relief_angular_speed_rad_per_s")]
    pub max_angular_speed_rad_per_s: f64,
    /// Relief ends when every measured wrench component is below this fraction of its limit
    /// (dimensionless, default: 0.5, in (0, 1)): "well below", so sensor noise does not toggle
    /// it.
    #[serde(default = "defaults::relief_release_fraction")]
    pub release_fraction: f64,
}

impl Default for Relief {
    fn default() -> Self {
        Self {
            max_speed_m_per_s: defaults::relief_speed_m_per_s(),
            max_angular_speed_rad_per_s: defaults::relief_angular_speed_rad_per_s(),
            release_fraction: defaults::relief_release_fraction(),
        }
    }
}

impl Relief {
    fn validate(&self) -> Result<(), ConfigError> {
        check::positive("executor.relief.max_speed_m_per_s", self.max_speed_m_per_s)?;
        check::positive(
            "executor.relief.max_angular_speed_rad_per_s",
            self.max_angular_speed_rad_per_s,
        )?;
        check::positive("executor.relief.release_fraction", self.release_fraction)?;
        if self.release_fraction >= 1.0 {
            return Err(ConfigError::invalid(
                "executor.relief.release_fraction",
                self.release_fraction,
                "must be less than 1 (relief ends below this fraction of the limit)",
            ));
        }
        Ok(())
    }
}

/// Virtual mass-spring-damper gains of force-controlled axes, translation and rotation apart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ForceGains {
    /// Gains of the translational axes x and y (default: see [`TranslationGains`]).
    #[serde(default)]
    pub translation: TranslationGains,
    /// Gains of the rotational axis θ (default: see [`RotationGains`]).
    #[serde(default)]
    pub rotation: RotationGains,
}

/// Admittance gains of a translational force-controlled axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TranslationGains {
    /// Virtual mass `M` (kg, default: 1.0, > 0).
    #[serde(default = "defaults::inertia_kg")]
    pub inertia_kg: f64,
    /// Virtual damping `D` (N·s/m, default: 200, > 0): a steady force error `e` moves the axis
    /// at `e / D`.
    #[serde(default = "defaults::damping_n_s_per_m")]
    pub damping_n_s_per_m: f64,
    /// Virtual stiffness `K` toward the axis' position when it became force-controlled (N/m,
    /// default: 0, ≥ 0).
    #[serde(default = "defaults::stiffness_n_per_m")]
    pub stiffness_n_per_m: f64,
    /// Integral gain `k_i` on the force error (1/s, default: 0 = no integral term, ≥ 0).
    #[serde(default = "defaults::integral_gain_per_s")]
    pub integral_gain_per_s: f64,
    /// Clamp on the integral term `k_i·∫e dt` (N, default: 5, ≥ 0).
    #[serde(default = "defaults::integral_limit_n")]
    pub integral_limit_n: f64,
}

impl Default for TranslationGains {
    fn default() -> Self {
        Self {
            inertia_kg: defaults::inertia_kg(),
            damping_n_s_per_m: defaults::damping_n_s_per_m(),
            stiffness_n_per_m: defaults::stiffness_n_per_m(),
            integral_gain_per_s: defaults::integral_gain_per_s(),
            integral_limit_n: defaults::integral_limit_n(),
        }
    }
}

impl TranslationGains {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        check::positive(&format!("{prefix}.inertia_kg"), self.inertia_kg)?;
        check::positive(
            &format!("{prefix}.damping_n_s_per_m"),
            self.damping_n_s_per_m,
        )?;
        check::non_negative(
            &format!("{prefix}.stiffness_n_per_m"),
            self.stiffness_n_per_m,
        )?;
        check::non_negative(
            &format!("{prefix}.integral_gain_per_s"),
            self.integral_gain_per_s,
        )?;
        check::non_negative(&format!("{prefix}.integral_limit_n"), self.integral_limit_n)
    }
}

/// Admittance gains of the rotational force-controlled axis θ.
///
/// The defaults equal the translation defaults times `L²` (integral limit times `L`) for a
/// lever arm `L = 0.05 m`, so that the scaled axis is homogeneous for that `L`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationGains {
    /// Virtual moment of inertia (kg·m², default: 0.0025, > 0).
    #[serde(default = "defaults::inertia_kg_m2")]
    pub inertia_kg_m2: f64,
    /// Virtual rotational damping (N·m·s/rad, default: 0.5, > 0).
    #[serde(default = "defaults::damping_n_m_s_per_rad")]
    pub damping_n_m_s_per_rad: f64,
    /// Virtual rotational stiffness (N·m/rad, default: 0, ≥ 0).
    #[serde(default = "defaults::stiffness_n_m_per_rad")]
    pub stiffness_n_m_per_rad: f64,
    /// Integral gain on the torque error (1/s, default: 0 = no integral term, ≥ 0).
    #[serde(default = "defaults::integral_gain_per_s")]
    pub integral_gain_per_s: f64,
    /// Clamp on the integral term (N·m, default: 0.25, ≥ 0).
    #[serde(default = "defaults::integral_limit_n_m")]
    pub integral_limit_n_m: f64,
}

impl Default for RotationGains {
    fn default() -> Self {
        Self {
            inertia_kg_m2: defaults::inertia_kg_m2(),
            damping_n_m_s_per_rad: defaults::damping_n_m_s_per_rad(),
            stiffness_n_m_per_rad: defaults::stiffness_n_m_per_rad(),
            integral_gain_per_s: defaults::integral_gain_per_s(),
            integral_limit_n_m: defaults::integral_limit_n_m(),
        }
    }
}

impl RotationGains {
    /// These gains in lever-arm-scaled coordinates `s = L·θ`, `f = τ/L`:
    ///
    /// ```text
    /// M_s = I/L²   D_s = D_θ/L²   K_s = K_θ/L²   k_i unchanged   limit_s = limit_θ/L
    /// ```
    #[must_use]
    pub fn scaled_by_lever_arm(&self, lever_arm_m: f64) -> TranslationGains {
        let l2 = lever_arm_m * lever_arm_m;
        TranslationGains {
            inertia_kg: self.inertia_kg_m2 / l2,
            damping_n_s_per_m: self.damping_n_m_s_per_rad / l2,
            stiffness_n_per_m: self.stiffness_n_m_per_rad / l2,
            integral_gain_per_s: self.integral_gain_per_s,
            integral_limit_n: self.integral_limit_n_m / lever_arm_m,
        }
    }

    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        check::positive(&format!("{prefix}.inertia_kg_m2"), self.inertia_kg_m2)?;
        check::positive(
            &format!("{prefix}.damping_n_m_s_per_rad"),
            self.damping_n_m_s_per_rad,
        )?;
        check::non_negative(
            &format!("{prefix}.stiffness_n_m_per_rad"),
            self.stiffness_n_m_per_rad,
        )?;
        check::non_negative(
            &format!("{prefix}.integral_gain_per_s"),
            self.integral_gain_per_s,
        )?;
        check::non_negative(
            &format!("{prefix}.integral_limit_n_m"),
            self.integral_limit_n_m,
        )
    }
}

/// Safety limits, checked by the executor every tick before anything is sent (any violation
/// latches a fault and holds) and repeated by the driver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Largest translation of one command relative to the measured pose (m, default: 0.005, > 0).
    #[serde(default = "defaults::max_translation_step_m")]
    pub max_translation_step_m: f64,
    /// Largest rotation of one command relative to the measured pose (rad, default: 0.05, > 0).
    #[serde(default = "defaults::max_rotation_step_rad")]
    pub max_rotation_step_rad: f64,
    /// Largest |force| per axis of the measured wrench, x y z in the tool frame (N, default:
    /// `[40, 40, 40]`, each > 0).
    #[serde(default = "defaults::max_force_in_tool_n")]
    pub max_force_in_tool_n: [f64; 3],
    /// Largest |torque| per axis of the measured wrench, x y z in the tool frame (N·m, default:
    /// `[2, 2, 2]`, each > 0).
    #[serde(default = "defaults::max_torque_in_tool_n_m")]
    pub max_torque_in_tool_n_m: [f64; 3],
    /// Lower corner of the box the tool position must stay in, base frame (m, required, each
    /// component < the matching `workspace_max_in_base_m` component).
    pub workspace_min_in_base_m: [f64; 3],
    /// Upper corner of the workspace box, base frame (m, required).
    pub workspace_max_in_base_m: [f64; 3],
}

impl Limits {
    fn validate(&self) -> Result<(), ConfigError> {
        check::positive("limits.max_translation_step_m", self.max_translation_step_m)?;
        check::positive("limits.max_rotation_step_rad", self.max_rotation_step_rad)?;
        check::at_most(
            "limits.max_rotation_step_rad",
            self.max_rotation_step_rad,
            std::f64::consts::PI,
            "π",
        )?;
        check::positive_all("limits.max_force_in_tool_n", &self.max_force_in_tool_n)?;
        check::positive_all(
            "limits.max_torque_in_tool_n_m",
            &self.max_torque_in_tool_n_m,
        )?;
        check::finite_all(
            "limits.workspace_min_in_base_m",
            &self.workspace_min_in_base_m,
        )?;
        check::finite_all(
            "limits.workspace_max_in_base_m",
            &self.workspace_max_in_base_m,
        )?;
        for i in 0..3 {
            let (lo, hi) = (
                self.workspace_min_in_base_m[i],
                self.workspace_max_in_base_m[i],
            );
            if lo >= hi {
                return Err(ConfigError::invalid(
                    format!("limits.workspace_min_in_base_m[{i}]"),
                    lo,
                    format!(
                        "must be less than limits.workspace_max_in_base_m[{i}] ({})",
                        sg_geometry::compact(hi)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Staleness limits and watchdogs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timeouts {
    /// Oldest `ArmState`/`FtSample` the executor acts on, judged by its `stamp_ns` (s, default:
    /// absent = 3 servo periods, 0.006 s at 500 Hz; at least one servo period). Read it with
    /// [`RobotSetup::max_state_age_s`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_state_age_s: Option<f64>,
    /// Validity horizon the planner stamps on an `HfvcAction` (`valid_for_ns`); past it the
    /// executor holds (s, default: 0.1, at least one servo period).
    #[serde(default = "defaults::action_valid_for_s")]
    pub action_valid_for_s: f64,
    /// The driver stops the arm when no command arrived for this long, like the UR controller's
    /// own timeout (s, default: 0.02, at least one servo period).
    #[serde(default = "defaults::driver_command_timeout_s")]
    pub driver_command_timeout_s: f64,
    /// Transient input gaps (default: absent = strict). Absent, an `ArmState` or `FtSample`
    /// older than [`Self::max_state_age_s`] latches a stale-input fault at once (the robot
    /// setup's behaviour). Set, the executor instead holds position while the newest input is
    /// stale and resumes by itself once inputs are fresh again, as long as the gap (since the
    /// last fresh input) is shorter than this; a longer gap latches the fault (s, at least
    /// `max_state_age_s`, at most 10). Meant for the simulator on a loaded development machine,
    /// whose scheduler stalls a process for ~100 ms now and then.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input_gap_hold_s: Option<f64>,
}

impl Default for Timeouts {
    fn default() -> Self {
        Self {
            max_state_age_s: None,
            action_valid_for_s: defaults::action_valid_for_s(),
            driver_command_timeout_s: defaults::driver_command_timeout_s(),
            input_gap_hold_s: None,
        }
    }
}

impl Timeouts {
    fn validate(&self, servo_period_s: f64) -> Result<(), ConfigError> {
        let what = "one servo period 1/rates.servo_hz";
        if let Some(age) = self.max_state_age_s {
            check::at_least("timeouts.max_state_age_s", age, servo_period_s, what)?;
        }
        check::at_least(
            "timeouts.action_valid_for_s",
            self.action_valid_for_s,
            servo_period_s,
            what,
        )?;
        check::at_least(
            "timeouts.driver_command_timeout_s",
            self.driver_command_timeout_s,
            servo_period_s,
            what,
        )?;
        if let Some(gap) = self.input_gap_hold_s {
            let age = self.max_state_age_s.unwrap_or(3.0 * servo_period_s);
            check::at_least(
                "timeouts.input_gap_hold_s",
                gap,
                age,
                "the state-age limit timeouts.max_state_age_s",
            )?;
            check::at_most(
                "timeouts.input_gap_hold_s",
                gap,
                MAX_INPUT_GAP_HOLD_S,
                "10 s",
            )?;
        }
        Ok(())
    }
}

/// Longest accepted `timeouts.input_gap_hold_s` (s): beyond it an input gap is a lost link.
const MAX_INPUT_GAP_HOLD_S: f64 = 10.0;

/// Which driver serves `sg/arm/*`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Driver {
    /// The quasi-static simulator (`services/sim`); needs `process.world_file`.
    Sim,
    /// A UR e-Series arm with an ATI FT sensor (`services/arm-driver`).
    Ur5e,
}

/// What the launcher starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Process {
    /// The driver, `"sim"` or `"ur5e"` (required).
    pub driver: Driver,
    /// The task file the planner and the pose estimator run, a `config/tasks/*.toml` (sg-task's
    /// `Task`: geometry, friction and stages); a relative path is relative to the setup file's
    /// directory (path, required).
    pub task_file: PathBuf,
    /// Simulator world file (`config/worlds/*.toml`); required when `driver = "sim"`, rejected
    /// otherwise; a relative path is relative to the setup file's directory (path, default:
    /// absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world_file: Option<PathBuf>,
    /// iceoryx2 `global.prefix` for every process of this setup, 1 to 32 characters from
    /// `[A-Za-z0-9_.-]` (default: absent = iceoryx2's default prefix).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iceoryx2_prefix: Option<String>,
    /// What `sg launch` does when the executor latches a fault (default: `"end_run"`).
    #[serde(default)]
    pub on_executor_fault: OnExecutorFault,
}

/// What `sg launch` does when the executor latches a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnExecutorFault {
    /// End the run at once, as a failure: the executor has already made the arm safe (relief,
    /// hold), nobody is there to re-arm it, and the task cannot go on.
    #[default]
    EndRun,
    /// Keep the set running and wait for an operator's `sg executor arm` (until the stage's
    /// timeout).
    WaitForRearm,
}

impl Process {
    fn validate(&self) -> Result<(), ConfigError> {
        if self.task_file.as_os_str().is_empty() {
            return Err(ConfigError::invalid(
                "process.task_file",
                "\"\"",
                "must not be empty",
            ));
        }
        match (self.driver, &self.world_file) {
            (Driver::Sim, None) => {
                return Err(ConfigError::invalid(
                    "process.world_file",
                    "(absent)",
                    "is required when process.driver = \"sim\"",
                ));
            }
            (Driver::Sim, Some(w)) if w.as_os_str().is_empty() => {
                return Err(ConfigError::invalid(
                    "process.world_file",
                    "\"\"",
                    "must not be empty",
                ));
            }
            (Driver::Ur5e, Some(w)) => {
                return Err(ConfigError::invalid(
                    "process.world_file",
                    format!("{:?}", w.display().to_string()),
                    "is only allowed when process.driver = \"sim\"",
                ));
            }
            _ => {}
        }
        if let Some(prefix) = &self.iceoryx2_prefix {
            check::file_name_prefix("process.iceoryx2_prefix", prefix)?;
        }
        Ok(())
    }
}

impl RobotSetup {
    /// Parses and validates a setup from TOML text. Relative paths stay as written; use
    /// [`crate::load_robot_setup`] to resolve them against a file's directory.
    ///
    /// # Errors
    ///
    /// [`ConfigError::Parse`] (path `<string>`) for bad TOML or schema mismatches,
    /// [`ConfigError::Invalid`] for values that break a rule of [`RobotSetup::validate`].
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        crate::parse_str(Path::new(crate::IN_MEMORY_PATH), text)
    }

    /// Checks every rule: `[ur_rtde]` and `[ft_sensor]` present exactly for the UR driver and
    /// valid; all numbers finite; rates, gains that must be, step and wrench limits
    /// positive; `planner_hz`, `status_hz` ≤ `servo_hz`; workspace min < max per axis; plane axes
    /// unit and orthogonal within 1e-6; timeouts at least one servo period; a world file exactly
    /// when the driver is the simulator; `kind`, if present, is `"robot_setup"`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::Invalid`] naming the first offending field (dotted path) and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Some(kind) = self.kind
            && kind != ConfigKind::RobotSetup
        {
            return Err(ConfigError::invalid(
                "kind",
                format!("{:?}", kind.as_str()),
                "a robot setup must say kind = \"robot_setup\" (or leave kind out)",
            ));
        }
        self.task_plane.validate()?;
        self.rates.validate()?;
        self.executor.validate()?;
        self.limits.validate()?;
        self.timeouts.validate(self.rates.servo_period_s())?;
        self.process.validate()?;
        self.validate_driver_sections()
    }

    /// `[ur_rtde]` and `[ft_sensor]` exactly when the driver is the real robot, and valid.
    fn validate_driver_sections(&self) -> Result<(), ConfigError> {
        let real = self.process.driver == Driver::Ur5e;
        let sections = [
            ("ur_rtde", self.ur_rtde.is_some()),
            ("ft_sensor", self.ft_sensor.is_some()),
        ];
        for (name, present) in sections {
            match (real, present) {
                (true, false) => {
                    return Err(ConfigError::invalid(
                        name,
                        "(absent)",
                        format!("[{name}] is required when process.driver = \"ur5e\""),
                    ));
                }
                (false, true) => {
                    return Err(ConfigError::invalid(
                        name,
                        "(present)",
                        format!("[{name}] is only allowed when process.driver = \"ur5e\""),
                    ));
                }
                _ => {}
            }
        }
        if let Some(rtde) = &self.ur_rtde {
            rtde.validate(self.rates.servo_period_s())?;
        }
        if let Some(ft) = &self.ft_sensor {
            ft.validate()?;
        }
        Ok(())
    }

    /// The effective state-age limit: `timeouts.max_state_age_s`, or 3 servo periods when
    /// absent (s).
    #[must_use]
    pub fn max_state_age_s(&self) -> f64 {
        self.timeouts
            .max_state_age_s
            .unwrap_or(3.0 * self.rates.servo_period_s())
    }

    /// Makes the relative `process.task_file` and `process.world_file` relative to `base_dir`
    /// (normally the setup file's directory). Absolute paths are kept.
    pub fn resolve_paths(&mut self, base_dir: &Path) {
        let resolve = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = base_dir.join(&*p);
            }
        };
        resolve(&mut self.process.task_file);
        if let Some(w) = &mut self.process.world_file {
            resolve(w);
        }
    }

    /// Checks that the task file and the world file (if any) exist, as the paths now stand.
    ///
    /// # Errors
    ///
    /// [`ConfigError::Invalid`] naming `process.task_file` or `process.world_file`.
    pub fn check_files_exist(&self) -> Result<(), ConfigError> {
        let files = [
            ("process.task_file", Some(&self.process.task_file)),
            ("process.world_file", self.process.world_file.as_ref()),
        ];
        for (field, path) in files {
            if let Some(path) = path
                && !path.is_file()
            {
                return Err(ConfigError::invalid(
                    field,
                    format!("{:?}", path.display().to_string()),
                    "file does not exist (relative paths are resolved against the setup \
                     file's directory)",
                ));
            }
        }
        Ok(())
    }

    /// Loads the simulator world named by `process.world_file` (resolved as the path now stands)
    /// and checks that its time step is the servo period; `None` for a non-simulator driver.
    ///
    /// # Errors
    ///
    /// Any error of [`crate::load_sim_world`], or [`ConfigError::Invalid`] naming
    /// `time_step_s` when it differs from `1 / rates.servo_hz` by more than 1e-9 s.
    pub fn load_world(&self) -> Result<Option<crate::SimWorld>, ConfigError> {
        const STEP_TOLERANCE_S: f64 = 1e-9;
        let Some(path) = &self.process.world_file else {
            return Ok(None);
        };
        let world = crate::load_sim_world(path)?;
        let period = self.rates.servo_period_s();
        if (world.time_step_s - period).abs() > STEP_TOLERANCE_S {
            return Err(ConfigError::invalid(
                "time_step_s",
                world.time_step_s,
                format!(
                    "must equal the setup's servo period 1/rates.servo_hz ({} s)",
                    sg_geometry::compact(period)
                ),
            )
            .in_file(path));
        }
        Ok(Some(world))
    }
}

/// Default values, one function per defaulted field (serde needs functions).
mod defaults {
    pub(super) fn servo_hz() -> f64 {
        500.0
    }
    pub(super) fn planner_hz() -> f64 {
        50.0
    }
    pub(super) fn status_hz() -> f64 {
        20.0
    }
    pub(super) fn hold_grace_s() -> f64 {
        5.0
    }
    pub(super) fn hold_force_ramp_s() -> f64 {
        0.5
    }
    pub(super) fn relief_speed_m_per_s() -> f64 {
        0.05
    }
    pub(super) fn relief_angular_speed_rad_per_s() -> f64 {
        0.5
    }
    pub(super) fn relief_release_fraction() -> f64 {
        0.5
    }
    /// The lever arm the rotation defaults are scaled for (m).
    #[cfg(test)]
    pub(super) fn lever_arm_m() -> f64 {
        0.05
    }
    pub(super) fn inertia_kg() -> f64 {
        1.0
    }
    pub(super) fn damping_n_s_per_m() -> f64 {
        200.0
    }
    pub(super) fn stiffness_n_per_m() -> f64 {
        0.0
    }
    pub(super) fn integral_gain_per_s() -> f64 {
        0.0
    }
    pub(super) fn integral_limit_n() -> f64 {
        5.0
    }
    pub(super) fn inertia_kg_m2() -> f64 {
        0.0025
    }
    pub(super) fn damping_n_m_s_per_rad() -> f64 {
        0.5
    }
    pub(super) fn stiffness_n_m_per_rad() -> f64 {
        0.0
    }
    pub(super) fn integral_limit_n_m() -> f64 {
        0.25
    }
    pub(super) fn max_translation_step_m() -> f64 {
        0.005
    }
    pub(super) fn max_rotation_step_rad() -> f64 {
        0.05
    }
    pub(super) fn max_force_in_tool_n() -> [f64; 3] {
        [40.0; 3]
    }
    pub(super) fn max_torque_in_tool_n_m() -> [f64; 3] {
        [2.0; 3]
    }
    pub(super) fn action_valid_for_s() -> f64 {
        0.1
    }
    pub(super) fn driver_command_timeout_s() -> f64 {
        0.02
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_defaults_are_translation_defaults_scaled_by_the_default_lever_arm() {
        let l = defaults::lever_arm_m();
        let scaled = RotationGains::default().scaled_by_lever_arm(l);
        let t = TranslationGains::default();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
        assert!(close(scaled.inertia_kg, t.inertia_kg));
        assert!(close(scaled.damping_n_s_per_m, t.damping_n_s_per_m));
        assert!(close(scaled.stiffness_n_per_m, t.stiffness_n_per_m));
        assert!(close(scaled.integral_limit_n, t.integral_limit_n));
    }
}
