//! Typed, validated TOML configuration for shared-grasp: robot setups and simulator worlds.
//!
//! Two file kinds:
//!
//! * [`RobotSetup`], `config/<setup>.toml`: the task plane in the robot base frame, loop rates,
//!   executor gains, safety limits, timeouts, and which processes to run (driver `sim` or
//!   `ur5e`, the task file, the simulator world file, an iceoryx2 prefix).
//! * [`SimWorld`], `config/worlds/<world>.toml`: the simulator's object polygon, environment
//!   segments, hand (point finger or palm) and its impedance, friction, FT noise, time step and
//!   pacing.
//!
//! Every struct rejects unknown fields (`deny_unknown_fields`), every field's doc states its unit
//! and default, and `validate()` returns a [`ConfigError::Invalid`] naming the offending field by
//! its dotted path (`executor.force.translation.stiffness_n_per_m`, `object.vertices_m[2]`) and
//! its value; loading a file adds the file to every error, so a message reads
//! ``config/worlds/cube-palm.toml: invalid `object.vertices_m[2]` = [0, 0]: …``. Physical
//! quantities are also held to sane ranges ([`sg_geometry::bounds`]): positions within a 10 m
//! workspace, friction at most 10, mass at most 1000 kg; and a world file needs an environment
//! ([`SimWorld::validate_shared_grasp`]). Units are SI and radians; field names carry them (`servo_hz`, `timeout_s`,
//! `stiffness_n_per_m`) and frames (`origin_in_base_m`, `initial_world_from_object`).
//!
//! # Loading
//!
//! [`load_robot_setup`] and [`load_sim_world`] read, parse and validate a file. A setup's relative
//! `process.task_file` and `process.world_file` are resolved against the **setup file's
//! directory**, and both must exist. [`RobotSetup::load_world`] then loads the world and checks
//! that its time step equals the servo period.
//!
//! # Which kind a file is
//!
//! [`detect_kind`] (used by [`load_any`] and by the test that checks every file under `config/`)
//! decides, in this order:
//!
//! 1. a top-level `kind = "robot_setup"` or `kind = "sim_world"` (any other value is an error);
//! 2. otherwise, a file whose parent directory is named `worlds` is a [`SimWorld`];
//! 3. otherwise it is a [`RobotSetup`].
//!
//! The shipped files state `kind` explicitly. `config/iceoryx2.toml`, if one is ever committed on
//! purpose, belongs to iceoryx2 and is skipped by the `config/` test; `config/scenes/*.json` are
//! `sg-mechanics` scenes, not TOML.
//!
//! # Example
//!
//! ```
//! use sg_config::{ConfigError, RobotSetup};
//!
//! let setup = RobotSetup::from_toml_str(
//!     r#"
//!     kind = "robot_setup"
//!
//!     [task_plane]
//!     origin_in_base_m = [0.4, 0.0, 0.1]
//!     x_axis_in_base = [1.0, 0.0, 0.0]
//!     y_axis_in_base = [0.0, 0.0, 1.0]   # the plane stands upright
//!
//!     [limits]
//!     workspace_min_in_base_m = [0.2, -0.3, 0.05]
//!     workspace_max_in_base_m = [0.7, 0.3, 0.5]
//!
//!     [process]
//!     driver = "ur5e"
//!     task_file = "scenes/finger_block_sff.json"
//!
//!     [ur_rtde]
//!     address = "192.168.1.102"   # the UR controller
//!
//!     [ft_sensor]
//!     address = "192.168.1.1"     # the Net F/T box
//!     "#,
//! )?;
//! assert_eq!(setup.rates.servo_hz, 500.0);
//! assert_eq!(setup.task_plane.z_axis_in_base(), [0.0, -1.0, 0.0]);
//! assert!((setup.max_state_age_s() - 0.006).abs() < 1e-12);
//!
//! let bad = RobotSetup::from_toml_str("[rates]\nservo_hz = 0.0\n");
//! assert!(matches!(bad, Err(ConfigError::Parse { .. }))); // required sections are missing
//! # Ok::<(), ConfigError>(())
//! ```

pub mod check;
mod driver;
mod error;
mod robot;
mod units;
mod world;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use check::{AXIS_TOLERANCE, MIN_SEGMENT_LENGTH_M, POLYGON_CROSS_TOLERANCE_M2};
pub use driver::{FramePose, NetFtConfig, QUATERNION_TOLERANCE, UrRtde};
pub use error::{ConfigError, IN_MEMORY_PATH, display_position, line_column};
pub use robot::{
    Driver, Executor, ForceGains, Limits, OnExecutorFault, Process, Rates, Relief, RobotSetup,
    RotationGains, TaskPlane, Timeouts, TranslationGains,
};
pub use units::seconds_to_ns;
pub use world::{
    EnvironmentSegment, Friction, FtSensor, Hand, HandShape, Object, Pose2, SimMode, SimWorld,
};

/// The kind of a config file, as written in its top-level `kind` field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConfigKind {
    /// `kind = "robot_setup"`: a [`RobotSetup`].
    RobotSetup,
    /// `kind = "sim_world"`: a [`SimWorld`].
    SimWorld,
}

impl ConfigKind {
    /// The spelling used in the `kind` field.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::RobotSetup => "robot_setup",
            Self::SimWorld => "sim_world",
        }
    }
}

/// A parsed and validated config file of either kind.
#[derive(Debug, Clone, PartialEq)]
pub enum ConfigFile {
    /// A robot setup.
    RobotSetup(Box<RobotSetup>),
    /// A simulator world.
    SimWorld(Box<SimWorld>),
}

/// Parses TOML text into `T` and validates it; `path` only labels errors.
pub(crate) fn parse_str<T: serde::de::DeserializeOwned + Validate>(
    path: &Path,
    text: &str,
) -> Result<T, ConfigError> {
    let value: T = toml::from_str(text).map_err(|e| ConfigError::from_toml(path, text, &e))?;
    value.validate().map_err(|e| e.in_file(path))?;
    Ok(value)
}

/// The rules a file of each kind is held to, for [`parse_str`].
pub(crate) trait Validate {
    fn validate(&self) -> Result<(), ConfigError>;
}

impl Validate for RobotSetup {
    fn validate(&self) -> Result<(), ConfigError> {
        RobotSetup::validate(self)
    }
}

impl Validate for SimWorld {
    fn validate(&self) -> Result<(), ConfigError> {
        SimWorld::validate_shared_grasp(self)
    }
}

fn read(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn setup_from_text(path: &Path, text: &str) -> Result<RobotSetup, ConfigError> {
    let mut setup: RobotSetup = parse_str(path, text)?;
    let dir = path.parent().unwrap_or_else(|| Path::new(""));
    setup.resolve_paths(dir);
    setup.check_files_exist().map_err(|e| e.in_file(path))?;
    Ok(setup)
}

/// Reads, parses and validates a robot setup file, then resolves its relative task and world
/// paths against the file's directory and checks that they exist.
///
/// # Errors
///
/// [`ConfigError::Io`] if the file cannot be read, [`ConfigError::Parse`] with line and column
/// for bad TOML, unknown or missing fields, [`ConfigError::Invalid`] for a broken rule or a
/// referenced file that does not exist.
pub fn load_robot_setup(path: impl AsRef<Path>) -> Result<RobotSetup, ConfigError> {
    let path = path.as_ref();
    setup_from_text(path, &read(path)?)
}

/// Reads, parses and validates a simulator world file.
///
/// # Errors
///
/// [`ConfigError::Io`] if the file cannot be read, [`ConfigError::Parse`] with line and column
/// for bad TOML, unknown or missing fields, [`ConfigError::Invalid`] for a broken rule.
pub fn load_sim_world(path: impl AsRef<Path>) -> Result<SimWorld, ConfigError> {
    let path = path.as_ref();
    parse_str(path, &read(path)?)
}

/// Decides the kind of the config file at `path` with contents `text`, by the rule in the crate
/// docs: the top-level `kind` field, else a parent directory named `worlds` means a world, else
/// a robot setup.
///
/// # Errors
///
/// [`ConfigError::Parse`] if `text` is not TOML, [`ConfigError::Invalid`] naming `kind` if it is
/// not one of the two known strings.
pub fn detect_kind(path: &Path, text: &str) -> Result<ConfigKind, ConfigError> {
    let table: toml::Table =
        toml::from_str(text).map_err(|e| ConfigError::from_toml(path, text, &e))?;
    if let Some(kind) = table.get("kind") {
        return match kind.as_str() {
            Some("robot_setup") => Ok(ConfigKind::RobotSetup),
            Some("sim_world") => Ok(ConfigKind::SimWorld),
            _ => {
                Err(
                    ConfigError::invalid("kind", kind, "must be \"robot_setup\" or \"sim_world\"")
                        .in_file(path),
                )
            }
        };
    }
    let in_worlds = path
        .parent()
        .and_then(Path::file_name)
        .is_some_and(|d| d == "worlds");
    Ok(if in_worlds {
        ConfigKind::SimWorld
    } else {
        ConfigKind::RobotSetup
    })
}

/// Reads a config file, decides its kind with [`detect_kind`], and loads it like
/// [`load_robot_setup`] or [`load_sim_world`].
///
/// # Errors
///
/// Those of [`detect_kind`], [`load_robot_setup`] and [`load_sim_world`].
pub fn load_any(path: impl AsRef<Path>) -> Result<ConfigFile, ConfigError> {
    let path = path.as_ref();
    let text = read(path)?;
    Ok(match detect_kind(path, &text)? {
        ConfigKind::RobotSetup => ConfigFile::RobotSetup(Box::new(setup_from_text(path, &text)?)),
        ConfigKind::SimWorld => ConfigFile::SimWorld(Box::new(parse_str(path, &text)?)),
    })
}
