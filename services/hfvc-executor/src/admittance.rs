//! The hybrid force-velocity law of one servo tick, pure and allocation-free (ARCHITECTURE §4,
//! RUNTIME §B.2 steps 3-6).
//!
//! In the frame of `R_a` (rows `0..n_af` force axes `R_f`, rows `n_af..3` velocity axes), in the
//! action's scaled coordinates (see [`crate::gains`]), with `dt = 1 / servo_hz`:
//!
//! ```text
//! e    = η_af − R_f·w̃_m                                   force error (force on the environment)
//! I   += k_i ⊙ (R_fᵀ e)·dt,  clamped per component         hand-frame integral
//! M_f  = R_f M_s R_fᵀ,  D_f, K_f likewise
//! v_f  ← (M_f + dt·D_f)⁻¹ (M_f v_f + dt·(e + R_f I − K_f x_f))   semi-implicit damping
//! x_f += v_f·dt
//! v_v  = w_av                                              deadbeat velocity axes
//! ṽ    = R_aᵀ [v_f; v_v],   body twist v = [ṽ_x, ṽ_y, ṽ_θ / L]
//! ```
//!
//! The damping is implicit so that a stiff `D/M` can never make the discrete mass-damper
//! oscillate or diverge at 500 Hz (the authors' explicit update `v += dt·v̇` can). `n_af` is 1
//! or 2 (`n_av ∈ 1..=2`), so the solve is a closed-form 1×1 or 2×2; a singular or non-finite
//! system is reported as [`LawError`], never a panic.

#![deny(
    clippy::indexing_slicing,
    clippy::panic,
    clippy::unwrap_used,
    clippy::expect_used
)]

use nalgebra::{Vector2, Vector3};
use sg_msgs::HfvcAction;

use crate::gains::ScaledGains;

/// Smallest accepted pivot of the 1×1 system and smallest accepted scale of the 2×2 one
/// (kg, in scaled units). Real gains are ~1e-3 to 1e2.
const MIN_ABS_PIVOT_KG: f64 = 1e-12;
/// Smallest accepted `|det| / (|a00·a11| + |a01·a10|)` of the 2×2 system (dimensionless).
const MIN_RELATIVE_DET: f64 = 1e-12;

/// How the three axes of `R_a` split into force and velocity axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisSplit {
    /// `n_af = 1`: row 0 is force-controlled, rows 1 and 2 velocity-controlled.
    OneForce,
    /// `n_af = 2`: rows 0 and 1 are force-controlled, row 2 velocity-controlled.
    TwoForce,
}

/// Why a tick of the law produced no twist.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum LawError {
    /// `M_f + dt·D_f` is singular (or its entries are not finite).
    #[error("the force-axis system M_f + dt·D_f is singular")]
    Singular,
    /// The computed twist or state is not finite.
    #[error("the admittance produced a non-finite value")]
    NotFinite,
}

/// The geometry of an action: `R_a` (rows), the force/velocity split and the lever arm `L`.
///
/// Two actions with equal `AxisFrame` (and equal mode) share the admittance state; a change
/// resets it to continuity ([`AxisState::switch_frame`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisFrame {
    rows: [Vector3<f64>; 3],
    split: AxisSplit,
    lever_arm_m: f64,
}

impl AxisFrame {
    /// The frame of a validated action; `None` if `n_af` is not 1 or 2 or `L` is not a positive
    /// finite number (a validated action never is).
    #[must_use]
    pub fn from_action(action: &HfvcAction) -> Option<Self> {
        let split = match action.n_af {
            1 => AxisSplit::OneForce,
            2 => AxisSplit::TwoForce,
            _ => return None,
        };
        let l = action.characteristic_length_m;
        if !(l.is_finite() && l > 0.0) {
            return None;
        }
        let [a, b, c] = action.r_a;
        Some(Self {
            rows: [Vector3::from(a), Vector3::from(b), Vector3::from(c)],
            split,
            lever_arm_m: l,
        })
    }

    /// The force/velocity split.
    #[must_use]
    pub fn split(&self) -> AxisSplit {
        self.split
    }

    /// The lever arm `L` of the scaled coordinates (m).
    #[must_use]
    pub fn lever_arm_m(&self) -> f64 {
        self.lever_arm_m
    }

    /// The force rows `R_f` as two rows; the second is zero when `n_af = 1`.
    fn force_rows(&self) -> (Vector3<f64>, Vector3<f64>) {
        let [r0, r1, _] = self.rows;
        match self.split {
            AxisSplit::OneForce => (r0, Vector3::zeros()),
            AxisSplit::TwoForce => (r0, r1),
        }
    }

    /// The scaled hand-frame wrench `R_fᵀ η` the force set-points `η = [η0, η1]` ask for
    /// (`η1` ignored when `n_af = 1`): `[f_x, f_y, τ/L]`.
    #[must_use]
    pub fn wrench_of_force_set_points(&self, eta0: f64, eta1: f64) -> Vector3<f64> {
        let (f0, f1) = self.force_rows();
        f0 * eta0 + f1 * eta1
    }

    /// `R_f·w`, entries past `n_af` zero.
    fn project_on_force_axes(&self, w: &Vector3<f64>) -> Vector2<f64> {
        let (f0, f1) = self.force_rows();
        Vector2::new(f0.dot(w), f1.dot(w))
    }

    /// `R_aᵀ [v_f; v_v]`: the scaled hand twist of force-axis velocities `v_f` and
    /// velocity-axis set-points `v_v` (entries past `n_af` / `n_av` ignored).
    fn twist_from_axes(&self, v_f: &Vector2<f64>, v_v: &Vector2<f64>) -> Vector3<f64> {
        let [r0, r1, r2] = self.rows;
        match self.split {
            AxisSplit::OneForce => r0 * v_f.x + r1 * v_v.x + r2 * v_v.y,
            AxisSplit::TwoForce => r0 * v_f.x + r1 * v_f.y + r2 * v_v.x,
        }
    }

    /// The measured wrench `[fx, fy, τ]` (hand frame) in scaled coordinates `[fx, fy, τ/L]`.
    #[must_use]
    pub fn scale_wrench(&self, wrench_in_hand: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            wrench_in_hand.x,
            wrench_in_hand.y,
            wrench_in_hand.z / self.lever_arm_m,
        )
    }
}

/// The admittance state: force-axis velocity and displacement, the hand-frame integral and the
/// last commanded scaled twist (for continuity across frame changes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AxisState {
    /// Force-axis velocities `v_f` (scaled, m/s), entries past `n_af` zero.
    pub velocity_on_force_axes: Vector2<f64>,
    /// Force-axis displacement `x_f` since the axes became force-controlled (scaled, m).
    pub displacement_on_force_axes: Vector2<f64>,
    /// Integral term `I` in the hand frame (scaled wrench, N), clamped per component.
    pub integral_in_hand: Vector3<f64>,
    /// The last commanded scaled hand twist `ṽ = [vx, vy, L·ω]`.
    pub twist_scaled_in_hand: Vector3<f64>,
}

impl AxisState {
    /// At rest: everything zero.
    #[must_use]
    pub fn at_rest() -> Self {
        Self::default()
    }

    /// Continuity when the action's frame changes (RUNTIME §B.2 `updateAxis`): the force-axis
    /// velocity becomes the current twist projected on the new force axes, the displacement
    /// restarts at zero (the spring anchors where the axes became force-controlled), the
    /// hand-frame integral is kept (`R_f I` projects it into the new force space).
    pub fn switch_frame(&mut self, new_frame: &AxisFrame) {
        self.velocity_on_force_axes = new_frame.project_on_force_axes(&self.twist_scaled_in_hand);
        self.displacement_on_force_axes = Vector2::zeros();
    }
}

/// The set-points of one tick, in `R_a` coordinates (scaled).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetPoints {
    /// `η_af` (N), entries past `n_af` ignored.
    pub force: Vector2<f64>,
    /// `w_av` (m/s, scaled), entries past `n_av` ignored.
    pub velocity: Vector2<f64>,
}

impl SetPoints {
    /// The action's own set-points.
    #[must_use]
    pub fn of_action(action: &HfvcAction) -> Self {
        let [e0, e1, _] = action.eta_af;
        let [w0, w1, _] = action.w_av;
        Self {
            force: Vector2::new(e0, e1),
            velocity: Vector2::new(w0, w1),
        }
    }

    /// Holding (ARCHITECTURE §3): zero velocity on the velocity axes and the force set-points
    /// scaled by `force_scale` (the hold ramp, 1 → 0).
    #[must_use]
    pub fn holding(action: &HfvcAction, force_scale: f64) -> Self {
        let own = Self::of_action(action);
        Self {
            force: own.force * force_scale,
            velocity: Vector2::zeros(),
        }
    }
}

/// Runs the law for one tick: updates `state` and returns the body twist `[vx, vy, ω]` of the
/// hand in the hand frame (m/s, rad/s). On error `state` is left unchanged.
///
/// `wrench_scaled_in_hand` is the measured wrench `w̃_m` (force applied by the robot on the
/// environment, scaled: [`AxisFrame::scale_wrench`]).
///
/// # Errors
///
/// [`LawError::Singular`] when `M_f + dt·D_f` cannot be inverted, [`LawError::NotFinite`]
/// when a result is not finite.
pub fn step(
    frame: &AxisFrame,
    gains: &ScaledGains,
    state: &mut AxisState,
    set_points: &SetPoints,
    wrench_scaled_in_hand: &Vector3<f64>,
    dt_s: f64,
) -> Result<Vector3<f64>, LawError> {
    let (f0, f1) = frame.force_rows();
    let mask = match frame.split {
        AxisSplit::OneForce => Vector2::new(1.0, 0.0),
        AxisSplit::TwoForce => Vector2::new(1.0, 1.0),
    };
    // e = η − R_f w̃ (entries past n_af zero).
    let error = (set_points.force - frame.project_on_force_axes(wrench_scaled_in_hand))
        .component_mul(&mask);

    // I += k_i ⊙ (R_fᵀ e) dt, clamped per component.
    let error_in_hand = f0 * error.x + f1 * error.y;
    let integral = (state.integral_in_hand
        + gains.integral_gain_per_s.component_mul(&error_in_hand) * dt_s)
        .zip_map(&gains.integral_limit, clamp_symmetric);

    // R_f X R_fᵀ for a diagonal X.
    let congruence = |diag: &Vector3<f64>| {
        let (a, b) = (f0.component_mul(diag), f1.component_mul(diag));
        (a.dot(&f0), a.dot(&f1), b.dot(&f1))
    };
    let (m00, m01, m11) = congruence(&gains.inertia);
    let (d00, d01, d11) = congruence(&gains.damping);
    let (k00, k01, k11) = congruence(&gains.stiffness);

    let v = state.velocity_on_force_axes;
    let x = state.displacement_on_force_axes;
    let integral_on_axes = frame.project_on_force_axes(&integral);
    let rhs = Vector2::new(
        m00 * v.x + m01 * v.y + dt_s * (error.x + integral_on_axes.x - (k00 * x.x + k01 * x.y)),
        m01 * v.x + m11 * v.y + dt_s * (error.y + integral_on_axes.y - (k01 * x.x + k11 * x.y)),
    );
    let (a00, a01, a11) = (m00 + dt_s * d00, m01 + dt_s * d01, m11 + dt_s * d11);
    let velocity = match frame.split {
        AxisSplit::OneForce => Vector2::new(solve_1x1(a00, rhs.x)?, 0.0),
        AxisSplit::TwoForce => solve_2x2(a00, a01, a11, &rhs)?,
    };
    let displacement = x + velocity * dt_s;

    let twist_scaled = frame.twist_from_axes(&velocity, &set_points.velocity);
    let body_twist = Vector3::new(
        twist_scaled.x,
        twist_scaled.y,
        twist_scaled.z / frame.lever_arm_m,
    );
    let all_finite = body_twist.iter().all(|c| c.is_finite())
        && displacement.iter().all(|c| c.is_finite())
        && integral.iter().all(|c| c.is_finite());
    if !all_finite {
        return Err(LawError::NotFinite);
    }
    *state = AxisState {
        velocity_on_force_axes: velocity,
        displacement_on_force_axes: displacement,
        integral_in_hand: integral,
        twist_scaled_in_hand: twist_scaled,
    };
    Ok(body_twist)
}

/// `value` clamped to `[-limit, limit]`, without `f64::clamp`'s panic on a NaN limit.
fn clamp_symmetric(value: f64, limit: f64) -> f64 {
    value.max(-limit).min(limit)
}

fn solve_1x1(a: f64, b: f64) -> Result<f64, LawError> {
    if a.is_finite() && a.abs() > MIN_ABS_PIVOT_KG {
        Ok(b / a)
    } else {
        Err(LawError::Singular)
    }
}

/// Solves the symmetric system `[[a00, a01], [a01, a11]] v = b` by Cramer's rule.
fn solve_2x2(a00: f64, a01: f64, a11: f64, b: &Vector2<f64>) -> Result<Vector2<f64>, LawError> {
    let det = a00 * a11 - a01 * a01;
    let scale = (a00 * a11).abs() + (a01 * a01).abs();
    let regular = scale.is_finite()
        && scale > MIN_ABS_PIVOT_KG * MIN_ABS_PIVOT_KG
        && det.abs() > MIN_RELATIVE_DET * scale;
    if !regular {
        return Err(LawError::Singular);
    }
    Ok(Vector2::new(
        (a11 * b.x - a01 * b.y) / det,
        (a00 * b.y - a01 * b.x) / det,
    ))
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::indexing_slicing, clippy::panic)] // tests may fail loudly
mod tests {
    use super::*;

    fn gains() -> ScaledGains {
        ScaledGains {
            inertia: Vector3::new(1.0, 1.0, 0.1),
            damping: Vector3::new(200.0, 200.0, 20.0),
            stiffness: Vector3::zeros(),
            integral_gain_per_s: Vector3::zeros(),
            integral_limit: Vector3::new(5.0, 5.0, 5.0),
        }
    }

    fn frame(rows: [[f64; 3]; 3], n_af: u8, l: f64) -> AxisFrame {
        let mut a = crate::testutil::action_with(rows, n_af, [0.0; 3], [0.0; 3]);
        a.characteristic_length_m = l;
        AxisFrame::from_action(&a).expect("valid frame")
    }

    #[test]
    fn two_force_axes_solve_the_coupled_system() {
        // A 45° rotation of x/y: the congruence is still diagonal for equal x/y gains, so each
        // axis follows the 1-D recursion v = dt e / (M + dt D).
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let f = frame([[s, s, 0.0], [-s, s, 0.0], [0.0, 0.0, 1.0]], 2, 0.1);
        let mut state = AxisState::at_rest();
        let sp = SetPoints {
            force: Vector2::new(2.0, -4.0),
            velocity: Vector2::new(0.0, 0.0),
        };
        let twist = step(&f, &gains(), &mut state, &sp, &Vector3::zeros(), 0.002).expect("ok");
        let dt = 0.002;
        let v0 = dt * 2.0 / (1.0 + dt * 200.0);
        let v1 = dt * -4.0 / (1.0 + dt * 200.0);
        assert!((state.velocity_on_force_axes.x - v0).abs() < 1e-15);
        assert!((state.velocity_on_force_axes.y - v1).abs() < 1e-15);
        // Back in the hand frame: R_aᵀ [v0, v1, 0].
        assert!((twist.x - (s * v0 - s * v1)).abs() < 1e-15);
        assert!((twist.y - (s * v0 + s * v1)).abs() < 1e-15);
        assert_eq!(twist.z, 0.0);
    }

    #[test]
    fn a_singular_system_is_an_error_and_leaves_the_state() {
        let f = frame([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], 1, 0.1);
        let mut g = gains();
        g.inertia = Vector3::zeros();
        g.damping = Vector3::zeros();
        let mut state = AxisState::at_rest();
        state.velocity_on_force_axes.x = 0.25;
        let before = state;
        let sp = SetPoints::holding(&crate::testutil::velocity_action(), 1.0);
        let r = step(&f, &g, &mut state, &sp, &Vector3::zeros(), 0.002);
        assert_eq!(r, Err(LawError::Singular));
        assert_eq!(state, before);
    }

    #[test]
    fn the_integral_is_clamped_per_component() {
        let f = frame([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], 1, 0.1);
        let mut g = gains();
        g.integral_gain_per_s = Vector3::new(100.0, 100.0, 100.0);
        g.integral_limit = Vector3::new(0.5, 0.5, 0.5);
        let mut state = AxisState::at_rest();
        let sp = SetPoints {
            force: Vector2::new(10.0, 0.0),
            velocity: Vector2::zeros(),
        };
        for _ in 0..100 {
            step(&f, &g, &mut state, &sp, &Vector3::zeros(), 0.002).expect("ok");
        }
        assert_eq!(state.integral_in_hand, Vector3::new(0.5, 0.0, 0.0));
    }

    #[test]
    fn switching_frames_keeps_the_twist_continuous() {
        let mut state = AxisState::at_rest();
        state.twist_scaled_in_hand = Vector3::new(0.01, -0.02, 0.003);
        state.displacement_on_force_axes = Vector2::new(0.1, 0.2);
        // New force axis: hand y.
        let f = frame([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]], 1, 0.1);
        state.switch_frame(&f);
        assert_eq!(state.velocity_on_force_axes, Vector2::new(-0.02, 0.0));
        assert_eq!(state.displacement_on_force_axes, Vector2::zeros());
    }
}
