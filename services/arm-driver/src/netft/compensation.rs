//! From counts to the net wrench in the tool frame (RUNTIME.md §B.5): counts → SI, the
//! sensor → tool transform, tool gravity and offset compensation, the software bias and an
//! optional first-order low-pass filter.

use nalgebra::{Isometry3, Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

/// A wrench: force (N) and torque (N·m), in the frame its variable name states.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// Force, newtons.
    pub force_n: Vector3<f64>,
    /// Torque about the frame origin, newton-metres.
    pub torque_n_m: Vector3<f64>,
}

impl Wrench {
    /// The zero wrench.
    #[must_use]
    pub fn zero() -> Self {
        Self::default()
    }

    /// A wrench from its six components `[Fx, Fy, Fz, Tx, Ty, Tz]`.
    #[must_use]
    pub fn from_array(w: [f64; 6]) -> Self {
        Self {
            force_n: Vector3::new(w[0], w[1], w[2]),
            torque_n_m: Vector3::new(w[3], w[4], w[5]),
        }
    }

    /// `[Fx, Fy, Fz, Tx, Ty, Tz]`.
    #[must_use]
    pub fn to_array(&self) -> [f64; 6] {
        let (f, t) = (self.force_n, self.torque_n_m);
        [f.x, f.y, f.z, t.x, t.y, t.z]
    }

    /// Component-wise `self - other`.
    #[must_use]
    pub fn minus(&self, other: &Wrench) -> Wrench {
        Wrench {
            force_n: self.force_n - other.force_n,
            torque_n_m: self.torque_n_m - other.torque_n_m,
        }
    }

    /// Whether all six components are finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

/// Counts → SI: `F = counts / counts_per_force`, `T = counts / counts_per_torque` (§B.6; the
/// divisors are on the box's web "configuration" tab, 1 000 000 on the authors' box).
#[must_use]
pub fn wrench_from_counts(
    counts: &[i32; 6],
    counts_per_force: f64,
    counts_per_torque: f64,
) -> Wrench {
    let c = counts.map(f64::from);
    Wrench {
        force_n: Vector3::new(c[0], c[1], c[2]) / counts_per_force,
        torque_n_m: Vector3::new(c[3], c[4], c[5]) / counts_per_torque,
    }
}

/// `[p]×`, the cross-product matrix.
fn hat(p: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -p.z, p.y, p.z, 0.0, -p.x, -p.y, p.x, 0.0)
}

/// The 6×6 twist adjoint `Ad(T) = [[R, [p]× R], [0, R]]` of `T = (R, p)`, twist order `[v; ω]`.
#[must_use]
pub fn twist_adjoint(t: &Isometry3<f64>) -> Matrix6<f64> {
    let r = t.rotation.to_rotation_matrix().into_inner();
    let p = t.translation.vector;
    let mut ad = Matrix6::zeros();
    ad.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    ad.fixed_view_mut::<3, 3>(0, 3).copy_from(&(hat(&p) * r));
    ad.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    ad
}

/// Sensor → tool: `w_T = Ad(T_sensor_tool)ᵀ · w_S` (§B.5), with `T_sensor_tool =
/// tool_from_sensor⁻¹` (the tool's pose in the sensor frame) and wrench order `[F; τ]`. The
/// torque is moved to the tool origin.
#[must_use]
pub fn wrench_in_tool(tool_from_sensor: &Isometry3<f64>, wrench_in_sensor: &Wrench) -> Wrench {
    let sensor_from_tool = tool_from_sensor.inverse();
    let w_s = Vector6::from_row_slice(&wrench_in_sensor.to_array());
    let w_t = twist_adjoint(&sensor_from_tool).transpose() * w_s;
    Wrench::from_array([w_t[0], w_t[1], w_t[2], w_t[3], w_t[4], w_t[5]])
}

/// Tool gravity and constant offsets, all from a calibration (§B.5, `ft_calibration`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolCompensation {
    /// `G`: the tool's weight in the robot base (world) frame, N (e.g. `(0.014, 0.099, −1.74)`).
    pub tool_gravity_in_base_n: Vector3<f64>,
    /// `P_com`: the tool's centre of mass in the tool frame, m.
    pub tool_com_in_tool_m: Vector3<f64>,
    /// `F_offset`, tool frame, N.
    pub force_offset_in_tool_n: Vector3<f64>,
    /// `T_offset`, tool frame, N·m.
    pub torque_offset_in_tool_n_m: Vector3<f64>,
}

impl Default for ToolCompensation {
    fn default() -> Self {
        Self {
            tool_gravity_in_base_n: Vector3::zeros(),
            tool_com_in_tool_m: Vector3::zeros(),
            force_offset_in_tool_n: Vector3::zeros(),
            torque_offset_in_tool_n_m: Vector3::zeros(),
        }
    }
}

impl ToolCompensation {
    /// `F_net = F_T + F_offset − R_WTᵀ·G`, `τ_net = τ_T + T_offset − P_com × (R_WTᵀ·G)` (§B.5),
    /// with `R_WT = base_from_tool` the measured tool orientation.
    #[must_use]
    pub fn net_wrench_in_tool(
        &self,
        wrench_in_tool: &Wrench,
        base_from_tool: &UnitQuaternion<f64>,
    ) -> Wrench {
        let gravity_in_tool_n = base_from_tool.inverse() * self.tool_gravity_in_base_n;
        Wrench {
            force_n: wrench_in_tool.force_n + self.force_offset_in_tool_n - gravity_in_tool_n,
            torque_n_m: wrench_in_tool.torque_n_m + self.torque_offset_in_tool_n_m
                - self.tool_com_in_tool_m.cross(&gravity_in_tool_n),
        }
    }
}

/// Software bias: the average of the next `n` wrenches, subtracted from every later one.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftwareBias {
    bias: Wrench,
    sum: [f64; 6],
    collected: usize,
    wanted: usize,
}

impl Default for SoftwareBias {
    fn default() -> Self {
        Self::new()
    }
}

impl SoftwareBias {
    /// No bias, not collecting.
    #[must_use]
    pub fn new() -> Self {
        Self {
            bias: Wrench::zero(),
            sum: [0.0; 6],
            collected: 0,
            wanted: 0,
        }
    }

    /// Starts averaging the next `samples` wrenches (0 clears the bias). The current bias stays
    /// in force until the average is complete.
    pub fn start(&mut self, samples: usize) {
        self.sum = [0.0; 6];
        self.collected = 0;
        self.wanted = samples;
        if samples == 0 {
            self.bias = Wrench::zero();
        }
    }

    /// Whether a bias average is in progress.
    #[must_use]
    pub fn is_collecting(&self) -> bool {
        self.wanted > 0
    }

    /// The bias now subtracted.
    #[must_use]
    pub fn bias(&self) -> Wrench {
        self.bias
    }

    /// Feeds one unbiased wrench (non-finite ones are skipped) and returns it with the bias
    /// removed.
    pub fn apply(&mut self, wrench: &Wrench) -> Wrench {
        if self.wanted > 0 && wrench.is_finite() {
            for (s, v) in self.sum.iter_mut().zip(wrench.to_array()) {
                *s += v;
            }
            self.collected += 1;
            if self.collected == self.wanted {
                // `collected` is at most a few thousand: exact in f64.
                #[allow(clippy::cast_precision_loss)]
                let n = self.collected as f64;
                self.bias = Wrench::from_array(self.sum.map(|s| s / n));
                self.wanted = 0;
            }
        }
        wrench.minus(&self.bias)
    }
}

/// First-order low-pass `y += α (x − y)`, `α = dt / (RC + dt)`, `RC = 1 / (2π f_c)`.
#[derive(Debug, Clone, PartialEq)]
pub struct LowPass {
    cutoff_hz: f64,
    state: Option<[f64; 6]>,
}

impl LowPass {
    /// A filter with cutoff `cutoff_hz` (> 0, finite; validated by the config).
    #[must_use]
    pub fn new(cutoff_hz: f64) -> Self {
        Self {
            cutoff_hz,
            state: None,
        }
    }

    /// Forgets the state: the next input passes unchanged.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Filters one wrench taken `dt_s` after the previous one. The first input initialises
    /// the state; a non-finite input or `dt_s` resets it and passes through.
    pub fn update(&mut self, wrench: &Wrench, dt_s: f64) -> Wrench {
        let x = wrench.to_array();
        if !wrench.is_finite() || !dt_s.is_finite() || dt_s <= 0.0 {
            self.state = None;
            return *wrench;
        }
        let rc = 1.0 / (2.0 * std::f64::consts::PI * self.cutoff_hz);
        let alpha = dt_s / (rc + dt_s);
        let y = match self.state {
            None => x,
            Some(mut y) => {
                for (yi, xi) in y.iter_mut().zip(x) {
                    *yi += alpha * (xi - *yi);
                }
                y
            }
        };
        self.state = Some(y);
        Wrench::from_array(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Translation3;

    fn close(a: [f64; 6], b: [f64; 6]) {
        for k in 0..6 {
            assert!((a[k] - b[k]).abs() < 1e-12, "component {k}: {a:?} vs {b:?}");
        }
    }

    #[test]
    fn counts_to_si() {
        let w = wrench_from_counts(&[1_500_000, -250_000, 0, 1_000, -2_000_000, 3], 1e6, 2e6);
        close(w.to_array(), [1.5, -0.25, 0.0, 0.0005, -1.0, 1.5e-6]);
    }

    #[test]
    fn pure_offset_moves_torque_to_tool_origin() {
        // Sensor axes = tool axes; the sensor origin is 0.1 m below the tool origin (tool tip
        // 0.1 m along the sensor's +z). A force Fx = 2 N at the sensor seen about the tool
        // origin: τ = r × F with r = (0, 0, −0.1): (0, −0.2, 0).
        let tool_from_sensor = Isometry3::translation(0.0, 0.0, -0.1);
        let w_s = Wrench::from_array([2.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        close(
            wrench_in_tool(&tool_from_sensor, &w_s).to_array(),
            [2.0, 0.0, 0.0, 0.0, -0.2, 0.0],
        );
    }

    #[test]
    fn rotation_and_offset_match_hand_computation() {
        // tool_from_sensor rotates sensor coordinates by −90° about z: sensor x reads as tool −y,
        // (x, y, z)_S → (y, −x, z)_T.
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_2);
        let tool_from_sensor = Isometry3::from_parts(Translation3::new(0.01, 0.0, -0.05), rot);
        let w_s = Wrench::from_array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
        // By hand: F_T = R F_S = (2, −1, 3); τ at sensor in tool axes = (0.2, −0.1, 0.3);
        // r = sensor origin in tool = (0.01, 0, −0.05);
        // r × F_T = (0·3 − (−0.05)(−1), (−0.05)·2 − 0.01·3, 0.01·(−1) − 0·2) = (−0.05, −0.13, −0.01).
        close(
            wrench_in_tool(&tool_from_sensor, &w_s).to_array(),
            [2.0, -1.0, 3.0, 0.15, -0.23, 0.29],
        );
    }

    #[test]
    fn gravity_and_offset_compensation_match_hand_computation() {
        let comp = ToolCompensation {
            tool_gravity_in_base_n: Vector3::new(0.0, 0.0, -2.0),
            tool_com_in_tool_m: Vector3::new(0.0, 0.0, 0.05),
            force_offset_in_tool_n: Vector3::new(0.1, 0.0, 0.0),
            torque_offset_in_tool_n_m: Vector3::new(0.0, 0.0, 0.01),
        };
        // Tool x along base z ("pointing up"), i.e. base_from_tool rotates −90° about base y:
        // tool x → base z. Then gravity (0,0,−2) in base reads as (−2, 0, 0) in the tool frame.
        let base_from_tool =
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
        let g_t = base_from_tool.inverse() * Vector3::new(0.0, 0.0, -2.0);
        assert!((g_t - Vector3::new(-2.0, 0.0, 0.0)).norm() < 1e-12);
        // A reading of exactly the tool's weight plus the offset's negative is zero net.
        // F_net = F_T + (0.1,0,0) − (−2,0,0); P × G_T = (0,0,0.05) × (−2,0,0) = (0, −0.1, 0).
        let w_t = Wrench::from_array([-2.1, 0.0, 0.0, 0.0, -0.1, -0.01]);
        close(
            comp.net_wrench_in_tool(&w_t, &base_from_tool).to_array(),
            [0.0; 6],
        );
        let w_t = Wrench::from_array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
        close(
            comp.net_wrench_in_tool(&w_t, &base_from_tool).to_array(),
            [2.1, 1.0, 0.0, 0.0, 0.1, 0.01],
        );
    }

    #[test]
    fn software_bias_averages_n_samples() {
        let mut bias = SoftwareBias::new();
        bias.start(2);
        assert!(bias.is_collecting());
        let a = Wrench::from_array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
        let b = Wrench::from_array([3.0, 2.0, 1.0, 0.3, 0.2, 0.1]);
        close(bias.apply(&a).to_array(), a.to_array()); // still unbiased while collecting
        let _ = bias.apply(&Wrench::from_array([f64::NAN; 6])); // skipped
        let _ = bias.apply(&b);
        assert!(!bias.is_collecting());
        close(bias.bias().to_array(), [2.0, 2.0, 2.0, 0.2, 0.2, 0.2]);
        close(bias.apply(&a).to_array(), [-1.0, 0.0, 1.0, -0.1, 0.0, 0.1]);
        bias.start(0);
        close(bias.bias().to_array(), [0.0; 6]);
    }

    #[test]
    fn low_pass_step_response() {
        let mut lp = LowPass::new(10.0);
        let dt = 0.001;
        let zero = Wrench::zero();
        let one = Wrench::from_array([1.0; 6]);
        assert_eq!(lp.update(&zero, dt), zero);
        let rc = 1.0 / (2.0 * std::f64::consts::PI * 10.0);
        let alpha = dt / (rc + dt);
        let y1 = lp.update(&one, dt);
        close(y1.to_array(), [alpha; 6]);
        // After one time constant (≈ 16 ms) about 1 − 1/e of the step.
        for _ in 0..15 {
            let _ = lp.update(&one, dt);
        }
        let y = lp.update(&one, dt).force_n.x;
        assert!((0.6..0.67).contains(&y), "{y}");
        // NaN resets and passes through, never panics.
        assert!(
            !lp.update(&Wrench::from_array([f64::NAN; 6]), dt)
                .is_finite()
        );
        assert_eq!(lp.update(&one, dt), one);
    }
}
