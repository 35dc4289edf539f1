//! The real-robot driver's sections of a setup (`process.driver = "ur5e"`): `[ur_rtde]`, the UR
//! e-Series link, and `[ft_sensor]`, the ATI Net F/T box (RUNTIME.md §B.5–§B.7).
//!
//! Both are required when the driver is `"ur5e"` and rejected for the simulator, so a setup
//! always says exactly which hardware it talks to. `config/ur5e-mini40.toml` documents every
//! field for a UR5e with a wrist-mounted Mini-40.

use serde::{Deserialize, Serialize};

use crate::{ConfigError, check};

/// Tolerance on unit quaternions in the driver sections (dimensionless), as the messages'.
pub const QUATERNION_TOLERANCE: f64 = 1e-6;

/// The UR link over RTDE (TCP port 30004) with the driver's URScript servo program.
///
/// The driver streams pose set-points through RTDE input registers read by a small URScript
/// program it uploads (`sg-arm-driver`'s `ur::script` module): one binary TCP connection for
/// state and commands, paced by the controller's own 500 Hz output packages, with a stop in the
/// controller itself when the set-points stop changing. The program servos with
/// `servoj(get_inverse_kin(target), t = 1/rates.servo_hz, lookahead_time, gain)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrRtde {
    /// IPv4 address or host name of the UR controller (required: PolyScope, Settings → System
    /// → Network).
    pub address: String,
    /// RTDE TCP port (default: 30004, fixed by the controller).
    #[serde(default = "defaults::rtde_port")]
    pub rtde_port: u16,
    /// Port the URScript program is sent to (default: 30002, the secondary client interface,
    /// which runs a program sent as text).
    #[serde(default = "defaults::script_port")]
    pub script_port: u16,
    /// First of the RTDE registers the driver uses: `input_int_register_{o}`, `{o+1}`,
    /// `input_double_register_{o}`..`{o+5}`, `output_int_register_{o}`, `{o+1}` (default: 24,
    /// the first register of the range 24–47 left to external RTDE clients; 24..=42). Choose
    /// another if a fieldbus or another client holds them.
    #[serde(default = "defaults::register_offset")]
    pub register_offset: u8,
    /// `servoj` lookahead time: longer smooths noisy targets at the cost of lag (s, default:
    /// 0.1 as the authors' 2025 setup and ur_rtde; 0.03 to 0.2, the controller's range).
    #[serde(default = "defaults::servo_lookahead_time_s")]
    pub servo_lookahead_time_s: f64,
    /// `servoj` proportional gain: higher follows the target more tightly but can oscillate on
    /// noisy targets (dimensionless, default: 600 as the authors' 2025 setup; 100 to 2000).
    #[serde(default = "defaults::servo_gain")]
    pub servo_gain: f64,
    /// Tool deceleration of every stop the program makes (`stopl`) (m/s², default: 10, as
    /// ur_rtde's `servoStop`; > 0).
    #[serde(default = "defaults::stop_deceleration_m_s2")]
    pub stop_deceleration_m_s2: f64,
    /// The controller's own RTDE watchdog on the command counter register: if the driver's
    /// input packages arrive slower than this, the controller stops the program (Hz, default:
    /// 10, ur_rtde's; > 0). A backstop for a dead driver; the program's own stale-counter stop
    /// after `timeouts.driver_command_timeout_s` is the faster one.
    #[serde(default = "defaults::rtde_watchdog_min_hz")]
    pub rtde_watchdog_min_hz: f64,
    /// Time allowed to open a connection (s, default: 2; > 0).
    #[serde(default = "defaults::connect_timeout_s")]
    pub connect_timeout_s: f64,
    /// No state package for this long means the link is lost: the driver publishes `Fault`,
    /// stops and exits (s, default: 0.1 = 50 periods; at least one servo period).
    #[serde(default = "defaults::state_timeout_s")]
    pub state_timeout_s: f64,
    /// Time the uploaded program may take to report itself running (s, default: 2; > 0).
    #[serde(default = "defaults::script_ready_timeout_s")]
    pub script_ready_timeout_s: f64,
    /// After publishing a state, how long the driver waits for the executor's answer to it
    /// before it writes the newest command anyway (s, default: 0.001; ≥ 0 and less than one
    /// servo period).
    #[serde(default = "defaults::command_wait_s")]
    pub command_wait_s: f64,
    /// On Ctrl-C / SIGTERM, how long the driver waits for the program to report the arm stopped
    /// before it exits anyway (s, default: 0.5; > 0).
    #[serde(default = "defaults::stop_timeout_s")]
    pub stop_timeout_s: f64,
}

impl UrRtde {
    /// Checks every field; `servo_period_s` is `1 / rates.servo_hz`.
    pub(crate) fn validate(&self, servo_period_s: f64) -> Result<(), ConfigError> {
        const RTDE_MAX_HZ: f64 = 500.0;
        if self.address.trim().is_empty() {
            return Err(ConfigError::invalid(
                "ur_rtde.address",
                "\"\"",
                "must not be empty",
            ));
        }
        check::at_most(
            "rates.servo_hz",
            1.0 / servo_period_s,
            RTDE_MAX_HZ,
            "the e-Series RTDE output rate",
        )?;
        if !(24..=42).contains(&self.register_offset) {
            return Err(ConfigError::invalid(
                "ur_rtde.register_offset",
                self.register_offset,
                "must be 24 to 42: registers o..o+5 must lie in 24..47, the range for external \
                 RTDE clients",
            ));
        }
        check::at_least(
            "ur_rtde.servo_lookahead_time_s",
            self.servo_lookahead_time_s,
            0.03,
            "the controller's minimum",
        )?;
        check::at_most(
            "ur_rtde.servo_lookahead_time_s",
            self.servo_lookahead_time_s,
            0.2,
            "the controller's maximum",
        )?;
        check::at_least(
            "ur_rtde.servo_gain",
            self.servo_gain,
            100.0,
            "the controller's minimum",
        )?;
        check::at_most(
            "ur_rtde.servo_gain",
            self.servo_gain,
            2000.0,
            "the controller's maximum",
        )?;
        check::positive(
            "ur_rtde.stop_deceleration_m_s2",
            self.stop_deceleration_m_s2,
        )?;
        check::positive("ur_rtde.rtde_watchdog_min_hz", self.rtde_watchdog_min_hz)?;
        check::positive("ur_rtde.connect_timeout_s", self.connect_timeout_s)?;
        check::at_least(
            "ur_rtde.state_timeout_s",
            self.state_timeout_s,
            servo_period_s,
            "one servo period 1/rates.servo_hz",
        )?;
        check::positive(
            "ur_rtde.script_ready_timeout_s",
            self.script_ready_timeout_s,
        )?;
        check::non_negative("ur_rtde.command_wait_s", self.command_wait_s)?;
        if self.command_wait_s >= servo_period_s {
            return Err(ConfigError::invalid(
                "ur_rtde.command_wait_s",
                self.command_wait_s,
                format!(
                    "must be less than one servo period ({} s)",
                    sg_geometry::compact(servo_period_s)
                ),
            ));
        }
        check::positive("ur_rtde.stop_timeout_s", self.stop_timeout_s)
    }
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

/// The ATI Net F/T sensor, section `[ft_sensor]`: network, scaling, mounting, compensation and
/// health limits (RUNTIME.md §B.5, §B.6). Every field has a default; a user of a real box must
/// at least set `address`, the two `counts_per_*` and `tool_from_sensor`.
///
/// The tool frame is the UR TCP: set the TCP in PolyScope to the same frame, so that
/// `ArmState`'s pose and `FtSample`'s wrench speak of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetFtConfig {
    /// IPv4 address or host name of the Net F/T box (default: `"192.168.1.1"`, the factory
    /// address).
    #[serde(default = "defaults::address")]
    pub address: String,
    /// RDT UDP port (default: 49152, fixed by the protocol).
    #[serde(default = "defaults::rdt_port")]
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
    /// The driver process averages this many records at start, after gravity compensation, as
    /// the software bias (count, default: 0 = no bias at start). The tool must be in free
    /// space when the driver starts.
    #[serde(default)]
    pub bias_samples_at_start: u32,
}

impl Default for NetFtConfig {
    fn default() -> Self {
        Self {
            address: defaults::address(),
            port: defaults::rdt_port(),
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
            bias_samples_at_start: 0,
        }
    }
}

impl NetFtConfig {
    /// Parses a TOML table with these fields (unknown fields are errors) and validates it, for
    /// tools and tests that hold the section alone.
    ///
    /// # Errors
    ///
    /// [`ConfigError::Parse`] (path `<string>`) or [`ConfigError::Invalid`].
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let path = std::path::Path::new(crate::IN_MEMORY_PATH);
        let config: Self =
            toml::from_str(text).map_err(|e| ConfigError::from_toml(path, text, &e))?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every number: finite, positive where a rate, scale or time, unit quaternion,
    /// cutoff below Nyquist, at least one start attempt. Fields are named `ft_sensor.*`.
    ///
    /// # Errors
    ///
    /// [`ConfigError::Invalid`] naming the first offending field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.address.trim().is_empty() {
            return Err(ConfigError::invalid(
                "ft_sensor.address",
                "\"\"",
                "must not be empty",
            ));
        }
        check::positive("ft_sensor.counts_per_force", self.counts_per_force)?;
        check::positive("ft_sensor.counts_per_torque", self.counts_per_torque)?;
        check::positive("ft_sensor.sample_rate_hz", self.sample_rate_hz)?;
        check::finite_all(
            "ft_sensor.tool_from_sensor.position_m",
            &self.tool_from_sensor.position_m,
        )?;
        let q = &self.tool_from_sensor.orientation_wxyz;
        check::finite_all("ft_sensor.tool_from_sensor.orientation_wxyz", q)?;
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
            return Err(ConfigError::invalid(
                "ft_sensor.tool_from_sensor.orientation_wxyz",
                q,
                format!(
                    "must be a unit quaternion within {QUATERNION_TOLERANCE} (|q| = {})",
                    sg_geometry::compact(norm)
                ),
            ));
        }
        check::finite_all(
            "ft_sensor.tool_gravity_in_base_n",
            &self.tool_gravity_in_base_n,
        )?;
        check::finite_all("ft_sensor.tool_com_in_tool_m", &self.tool_com_in_tool_m)?;
        check::finite_all(
            "ft_sensor.force_offset_in_tool_n",
            &self.force_offset_in_tool_n,
        )?;
        check::finite_all(
            "ft_sensor.torque_offset_in_tool_n_m",
            &self.torque_offset_in_tool_n_m,
        )?;
        if let Some(fc) = self.low_pass_cutoff_hz {
            check::positive("ft_sensor.low_pass_cutoff_hz", fc)?;
            if fc >= self.sample_rate_hz / 2.0 {
                return Err(ConfigError::invalid(
                    "ft_sensor.low_pass_cutoff_hz",
                    fc,
                    "must be below half of ft_sensor.sample_rate_hz",
                ));
            }
        }
        check::positive("ft_sensor.stale_after_s", self.stale_after_s)?;
        if let Some(v) = self.saturation_force_n {
            check::positive("ft_sensor.saturation_force_n", v)?;
        }
        if let Some(v) = self.saturation_torque_n_m {
            check::positive("ft_sensor.saturation_torque_n_m", v)?;
        }
        check::positive("ft_sensor.receive_timeout_s", self.receive_timeout_s)?;
        if self.start_attempts == 0 {
            return Err(ConfigError::invalid(
                "ft_sensor.start_attempts",
                0,
                "must be at least 1",
            ));
        }
        check::positive("ft_sensor.start_wait_s", self.start_wait_s)
    }
}

/// Default values, one function per defaulted field (serde needs functions).
mod defaults {
    pub(super) fn rtde_port() -> u16 {
        30004
    }
    pub(super) fn script_port() -> u16 {
        30002
    }
    pub(super) fn register_offset() -> u8 {
        24
    }
    pub(super) fn servo_lookahead_time_s() -> f64 {
        0.1
    }
    pub(super) fn servo_gain() -> f64 {
        600.0
    }
    pub(super) fn stop_deceleration_m_s2() -> f64 {
        10.0
    }
    pub(super) fn rtde_watchdog_min_hz() -> f64 {
        10.0
    }
    pub(super) fn connect_timeout_s() -> f64 {
        2.0
    }
    pub(super) fn state_timeout_s() -> f64 {
        0.1
    }
    pub(super) fn script_ready_timeout_s() -> f64 {
        2.0
    }
    pub(super) fn command_wait_s() -> f64 {
        0.001
    }
    pub(super) fn stop_timeout_s() -> f64 {
        0.5
    }
    pub(super) fn identity_wxyz() -> [f64; 4] {
        [1.0, 0.0, 0.0, 0.0]
    }
    pub(super) fn address() -> String {
        "192.168.1.1".to_owned()
    }
    pub(super) fn rdt_port() -> u16 {
        49152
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

    fn field_of(e: ConfigError) -> String {
        match e {
            ConfigError::Invalid { field, .. } => field,
            other => panic!("expected Invalid, got {other}"),
        }
    }

    #[test]
    fn net_ft_defaults_validate_and_empty_toml_is_default() {
        assert!(NetFtConfig::default().validate().is_ok());
        let parsed = NetFtConfig::from_toml_str("").expect("empty table is all defaults");
        assert_eq!(parsed, NetFtConfig::default());
    }

    #[test]
    fn net_ft_parses_a_full_section() {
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
            bias_samples_at_start = 200
            "#,
        )
        .expect("valid");
        assert_eq!(c.address, "192.168.0.20");
        assert_eq!(c.low_pass_cutoff_hz, Some(5.0));
        assert_eq!(c.tool_from_sensor.position_m, [0.0, 0.0, -0.0654]);
        assert_eq!(c.bias_samples_at_start, 200);
    }

    #[test]
    fn net_ft_rejects_unknown_fields_and_bad_numbers_without_panicking() {
        assert!(matches!(
            NetFtConfig::from_toml_str("adress = \"x\""),
            Err(ConfigError::Parse { .. })
        ));
        let bad = |f: fn(&mut NetFtConfig)| {
            let mut c = NetFtConfig::default();
            f(&mut c);
            field_of(c.validate().expect_err("must be rejected"))
        };
        assert_eq!(
            bad(|c| c.counts_per_force = f64::NAN),
            "ft_sensor.counts_per_force"
        );
        assert_eq!(
            bad(|c| c.counts_per_torque = 0.0),
            "ft_sensor.counts_per_torque"
        );
        assert_eq!(
            bad(|c| c.tool_from_sensor.orientation_wxyz = [1.0, 1.0, 0.0, 0.0]),
            "ft_sensor.tool_from_sensor.orientation_wxyz"
        );
        assert_eq!(
            bad(|c| c.tool_com_in_tool_m[1] = f64::INFINITY),
            "ft_sensor.tool_com_in_tool_m[1]"
        );
        assert_eq!(
            bad(|c| c.low_pass_cutoff_hz = Some(600.0)),
            "ft_sensor.low_pass_cutoff_hz"
        );
        assert_eq!(bad(|c| c.stale_after_s = -1.0), "ft_sensor.stale_after_s");
        assert_eq!(bad(|c| c.start_attempts = 0), "ft_sensor.start_attempts");
        assert_eq!(bad(|c| c.address = " ".into()), "ft_sensor.address");
    }

    fn rtde() -> UrRtde {
        toml::from_str("address = \"10.0.0.2\"").expect("only the address is required")
    }

    #[test]
    fn ur_rtde_defaults_are_the_documented_ones_and_validate_at_500_hz() {
        let r = rtde();
        assert_eq!(
            (r.rtde_port, r.script_port, r.register_offset),
            (30004, 30002, 24)
        );
        assert_eq!((r.servo_lookahead_time_s, r.servo_gain), (0.1, 600.0));
        assert!(r.validate(0.002).is_ok());
    }

    #[test]
    fn ur_rtde_rejects_values_outside_the_controllers_ranges() {
        let bad = |f: fn(&mut UrRtde), period: f64| {
            let mut r = rtde();
            f(&mut r);
            field_of(r.validate(period).expect_err("must be rejected"))
        };
        assert_eq!(bad(|r| r.address = String::new(), 0.002), "ur_rtde.address");
        assert_eq!(bad(|_| {}, 0.001), "rates.servo_hz"); // 1 kHz: RTDE gives 500 Hz at most
        assert_eq!(
            bad(|r| r.register_offset = 43, 0.002),
            "ur_rtde.register_offset"
        );
        assert_eq!(
            bad(|r| r.register_offset = 0, 0.002),
            "ur_rtde.register_offset"
        );
        assert_eq!(
            bad(|r| r.servo_lookahead_time_s = 0.02, 0.002),
            "ur_rtde.servo_lookahead_time_s"
        );
        assert_eq!(
            bad(|r| r.servo_lookahead_time_s = f64::NAN, 0.002),
            "ur_rtde.servo_lookahead_time_s"
        );
        assert_eq!(bad(|r| r.servo_gain = 2001.0, 0.002), "ur_rtde.servo_gain");
        assert_eq!(
            bad(|r| r.stop_deceleration_m_s2 = 0.0, 0.002),
            "ur_rtde.stop_deceleration_m_s2"
        );
        assert_eq!(
            bad(|r| r.state_timeout_s = 0.001, 0.002),
            "ur_rtde.state_timeout_s"
        );
        assert_eq!(
            bad(|r| r.command_wait_s = 0.002, 0.002),
            "ur_rtde.command_wait_s"
        );
        assert_eq!(
            bad(|r| r.command_wait_s = -0.001, 0.002),
            "ur_rtde.command_wait_s"
        );
        assert_eq!(
            bad(|r| r.stop_timeout_s = 0.0, 0.002),
            "ur_rtde.stop_timeout_s"
        );
    }
}
