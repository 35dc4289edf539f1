//! [`NetFtConfig`]: everything the Net F/T client needs. It will become the `[ft_sensor]`
//! section of `config/ur5e-mini40.toml`; until then it parses from TOML on its own.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::compensation::ToolCompensation;
use crate::rdt::RDT_PORT;

/// An invalid config value, named by its field.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("ft_sensor.{field} = {value}: {reason}")]
pub struct ConfigError {
    /// The field, e.g. `tool_from_sensor.orientation_wxyz[2]`.
    pub field: String,
    /// The offending value, as written.
    pub value: String,
    /// What is wrong with it.
    pub reason: &'static str,
}

/// A frame pose `a_from_b`: where frame b sits in frame a.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FramePose {
    /// Origin of b in a's coordinates (m, default: `[0, 0, 0]`).
    #[serde(default)]
    pub position_m: [f64; 3],
    /// Unit quaternion `[w, x, y, z]` rotating b coordinates into a coordinates
    /// (dimensionless, default: `[1, 0, 0, 0]`; |q| must be 1 within 1e-6).
    #[serde(default = "defaults::identity_wxyz")]
    pub orientation_wxyz: [f64; 4],
}

impl Default for FramePose {
    fn default() -> Self {
        Self {
            position_m: [0.0; 3],
            orientation_wxyz: defaults::identity_wxyz(),
        }
    }
}

impl FramePose {
    /// As an isometry (call after [`NetFtConfig::validate`]; the quaternion is renormalised).
    #[must_use]
    pub fn isometry(&self) -> Isometry3<f64> {
        let [w, x, y, z] = self.orientation_wxyz;
        let [px, py, pz] = self.position_m;
        Isometry3::from_parts(
            Translation3::new(px, py, pz),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        )
    }
}

/// The ATI Net F/T sensor: network, scaling, mounting, compensation and health limits
/// (RUNTIME.md §B.5, §B.6). It will become the `[ft_sensor]` section of
/// `config/ur5e-mini40.toml`. Every field has a default; a user of a real box must at least set
/// `address`, the two `counts_per_*` and `tool_from_sensor`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetFtConfig {
    /// IPv4 address or host name of the Net F/T box (default: `"192.168.1.1"`, the factory
    /// address).
    #[serde(default = "defaults::address")]
    pub address: String,
    /// RDT UDP port (default: 49152, fixed by the protocol).
    #[serde(default = "defaults::port")]
    pub port: u16,
    /// Counts per newton, from the box's web "configuration" tab (counts/N, default: 1 000 000,
    /// the authors' value; read yours from the box).
    #[serde(default = "defaults::counts_per_unit")]
    pub counts_per_force: f64,
    /// Counts per newton-metre, from the same tab (counts/(N·m), default: 1 000 000).
    #[serde(default = "defaults::counts_per_unit")]
    pub counts_per_torque: f64,
    /// The RDT output rate set in the box's web UI (Hz, default: 1000). Used as the sample period
    /// of the low-pass filter.
    #[serde(default = "defaults::sample_rate_hz")]
    pub sample_rate_hz: f64,
    /// Pose of the sensor frame in the tool frame (default: identity). The inverse of the
    /// authors' `transform_sensor_to_tool` `T_sensor_tool`: with aligned axes and the tool
    /// origin 0.0654 m along the sensor's +z, `position_m = [0, 0, -0.0654]`.
    #[serde(default)]
    pub tool_from_sensor: FramePose,
    /// `G`, the tool's weight (everything beyond the sensor) in the robot base frame (N, default:
    /// `[0, 0, 0]` = no gravity compensation; e.g. `[0.014, 0.099, -1.74]`).
    #[serde(default)]
    pub tool_gravity_in_base_n: [f64; 3],
    /// `P_com`, the tool's centre of mass in the tool frame (m, default: `[0, 0, 0]`).
    #[serde(default)]
    pub tool_com_in_tool_m: [f64; 3],
    /// `F_offset`, added to the tool-frame force (N, default: `[0, 0, 0]`).
    #[serde(default)]
    pub force_offset_in_tool_n: [f64; 3],
    /// `T_offset`, added to the tool-frame torque (N·m, default: `[0, 0, 0]`).
    #[serde(default)]
    pub torque_offset_in_tool_n_m: [f64; 3],
    /// Cutoff of the first-order low-pass on the net wrench (Hz, default: none = unfiltered,
    /// relying on the box's own filter; must be > 0 and below `sample_rate_hz / 2`).
    #[serde(default)]
    pub low_pass_cutoff_hz: Option<f64>,
    /// A sample with no new record for longer than this is `Stale` (s, default: 0.01 = ten
    /// periods at 1 kHz; > 0).
    #[serde(default = "defaults::stale_after_s")]
    pub stale_after_s: f64,
    /// `|F|` on any sensor axis at or above this reads `Saturated` (N, default: none; take it from
    /// your calibration sheet).
    #[serde(default)]
    pub saturation_force_n: Option<f64>,
    /// `|τ|` on any sensor axis at or above this reads `Saturated` (N·m, default: none).
    #[serde(default)]
    pub saturation_torque_n_m: Option<f64>,
    /// How long a blocking receive waits for a record (s, default: 0.1, the authors'
    /// `waitForNewData`; > 0).
    #[serde(default = "defaults::receive_timeout_s")]
    pub receive_timeout_s: f64,
    /// Start-streaming requests sent before giving up (count, default: 10, as the authors' driver;
    /// ≥ 1).
    #[serde(default = "defaults::start_attempts")]
    pub start_attempts: u32,
    /// Wait for the first record after each start request (s, default: 0.05; > 0).
    #[serde(default = "defaults::start_wait_s")]
    pub start_wait_s: f64,
}

impl Default for NetFtConfig {
    fn default() -> Self {
        Self {
            address: defaults::address(),
            port: defaults::port(),
            counts_per_force: defaults::counts_per_unit(),
            counts_per_torque: defaults::counts_per_unit(),
            sample_rate_hz: defaults::sample_rate_hz(),
            tool_from_sensor: FramePose::default(),
            tool_gravity_in_base_n: [0.0; 3],
            tool_com_in_tool_m: [0.0; 3],
            force_offset_in_tool_n: [0.0; 3],
            torque_offset_in_tool_n_m: [0.0; 3],
            low_pass_cutoff_hz: None,
            stale_after_s: defaults::stale_after_s(),
            saturation_force_n: None,
            saturation_torque_n_m: None,
            receive_timeout_s: defaults::receive_timeout_s(),
            start_attempts: defaults::start_attempts(),
            start_wait_s: defaults::start_wait_s(),
        }
    }
}

fn invalid(
    field: impl Into<String>,
    value: impl std::fmt::Display,
    reason: &'static str,
) -> ConfigError {
    ConfigError {
        field: field.into(),
        value: value.to_string(),
        reason,
    }
}

fn positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, v, "must be a finite number > 0"))
    }
}

fn finite_all(field: &str, values: &[f64]) -> Result<(), ConfigError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(invalid(
                format!("{field}[{i}]"),
                v,
                "must be a finite number",
            ));
        }
    }
    Ok(())
}

impl NetFtConfig {
    /// Parses a TOML table with these fields (unknown fields are errors) and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self, NetFtConfigLoadError> {
        let config: Self = toml_parse(text)?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every number: finite, positive where a rate, scale or time, unit quaternion,
    /// cutoff below Nyquist.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.address.trim().is_empty() {
            return Err(invalid("address", "\"\"", "must not be empty"));
        }
        positive("counts_per_force", self.counts_per_force)?;
        positive("counts_per_torque", self.counts_per_torque)?;
        positive("sample_rate_hz", self.sample_rate_hz)?;
        finite_all(
            "tool_from_sensor.position_m",
            &self.tool_from_sensor.position_m,
        )?;
        let q = &self.tool_from_sensor.orientation_wxyz;
        finite_all("tool_from_sensor.orientation_wxyz", q)?;
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > sg_msgs::QUATERNION_NORM_TOL {
            return Err(invalid(
                "tool_from_sensor.orientation_wxyz",
                format!("{q:?}"),
                "must be a unit quaternion",
            ));
        }
        finite_all("tool_gravity_in_base_n", &self.tool_gravity_in_base_n)?;
        finite_all("tool_com_in_tool_m", &self.tool_com_in_tool_m)?;
        finite_all("force_offset_in_tool_n", &self.force_offset_in_tool_n)?;
        finite_all("torque_offset_in_tool_n_m", &self.torque_offset_in_tool_n_m)?;
        if let Some(fc) = self.low_pass_cutoff_hz {
            positive("low_pass_cutoff_hz", fc)?;
            if fc >= self.sample_rate_hz / 2.0 {
                return Err(invalid(
                    "low_pass_cutoff_hz",
                    fc,
                    "must be below half of sample_rate_hz",
                ));
            }
        }
        positive("stale_after_s", self.stale_after_s)?;
        if let Some(v) = self.saturation_force_n {
            positive("saturation_force_n", v)?;
        }
        if let Some(v) = self.saturation_torque_n_m {
            positive("saturation_torque_n_m", v)?;
        }
        positive("receive_timeout_s", self.receive_timeout_s)?;
        if self.start_attempts == 0 {
            return Err(invalid("start_attempts", 0, "must be at least 1"));
        }
        positive("start_wait_s", self.start_wait_s)
    }

    /// The gravity and offset part of the config.
    #[must_use]
    pub fn tool_compensation(&self) -> ToolCompensation {
        ToolCompensation {
            tool_gravity_in_base_n: Vector3::from(self.tool_gravity_in_base_n),
            tool_com_in_tool_m: Vector3::from(self.tool_com_in_tool_m),
            force_offset_in_tool_n: Vector3::from(self.force_offset_in_tool_n),
            torque_offset_in_tool_n_m: Vector3::from(self.torque_offset_in_tool_n_m),
        }
    }
}

/// Why a TOML text is not a valid [`NetFtConfig`].
#[derive(Debug, Error)]
pub enum NetFtConfigLoadError {
    /// Not TOML, or not these fields.
    #[error("ft_sensor: {0}")]
    Parse(String),
    /// Parsed but out of range.
    #[error(transparent)]
    Invalid(#[from] ConfigError),
}

fn toml_parse(text: &str) -> Result<NetFtConfig, NetFtConfigLoadError> {
    toml::from_str(text).map_err(|e| NetFtConfigLoadError::Parse(e.to_string()))
}

/// Default values, one function per defaulted field (serde needs functions).
mod defaults {
    pub(super) fn identity_wxyz() -> [f64; 4] {
        [1.0, 0.0, 0.0, 0.0]
    }
    pub(super) fn address() -> String {
        "192.168.1.1".to_owned()
    }
    pub(super) fn port() -> u16 {
        super::RDT_PORT
    }
    pub(super) fn counts_per_unit() -> f64 {
        1_000_000.0
    }
    pub(super) fn sample_rate_hz() -> f64 {
        1000.0
    }
    pub(super) fn stale_after_s() -> f64 {
        0.01
    }
    pub(super) fn receive_timeout_s() -> f64 {
        0.1
    }
    pub(super) fn start_attempts() -> u32 {
        10
    }
    pub(super) fn start_wait_s() -> f64 {
        0.05
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_empty_toml_is_default() {
        assert_eq!(NetFtConfig::default().validate(), Ok(()));
        let parsed = NetFtConfig::from_toml_str("").expect("empty table is all defaults");
        assert_eq!(parsed, NetFtConfig::default());
    }

    #[test]
    fn parses_a_full_section() {
        let c = NetFtConfig::from_toml_str(
            r#"
            address = "192.168.0.20"
            counts_per_force = 1000000.0
            counts_per_torque = 1000000.0
            tool_from_sensor = { position_m = [0.0, 0.0, -0.0654], orientation_wxyz = [1.0, 0.0, 0.0, 0.0] }
            tool_gravity_in_base_n = [0.014, 0.099, -1.74]
            tool_com_in_tool_m = [0.0, 0.0007, -0.075]
            low_pass_cutoff_hz = 5.0
            stale_after_s = 0.02
            "#,
        )
        .expect("valid");
        assert_eq!(c.address, "192.168.0.20");
        assert_eq!(c.low_pass_cutoff_hz, Some(5.0));
        assert!((c.tool_from_sensor.isometry().translation.z + 0.0654).abs() < 1e-15);
    }

    #[test]
    fn rejects_unknown_fields_and_bad_numbers_without_panicking() {
        assert!(matches!(
            NetFtConfig::from_toml_str("adress = \"x\""),
            Err(NetFtConfigLoadError::Parse(_))
        ));
        let bad = |f: fn(&mut NetFtConfig)| {
            let mut c = NetFtConfig::default();
            f(&mut c);
            c.validate().expect_err("must be rejected").field
        };
        assert_eq!(bad(|c| c.counts_per_force = f64::NAN), "counts_per_force");
        assert_eq!(bad(|c| c.counts_per_torque = 0.0), "counts_per_torque");
        assert_eq!(
            bad(|c| c.tool_from_sensor.orientation_wxyz = [1.0, 1.0, 0.0, 0.0]),
            "tool_from_sensor.orientation_wxyz"
        );
        assert_eq!(
            bad(|c| c.tool_com_in_tool_m[1] = f64::INFINITY),
            "tool_com_in_tool_m[1]"
        );
        assert_eq!(
            bad(|c| c.low_pass_cutoff_hz = Some(600.0)),
            "low_pass_cutoff_hz"
        );
        assert_eq!(bad(|c| c.stale_after_s = -1.0), "stale_after_s");
        assert_eq!(bad(|c| c.start_attempts = 0), "start_attempts");
    }
}
