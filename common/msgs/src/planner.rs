//! Payload published by the mode planner: `sg/plan/action`, as fast as planning goes.

use iceoryx2::prelude::ZeroCopySend;

use crate::mode::{self, MAX_MODE_LEN};
use crate::{MsgError, validate as check};

/// A hybrid force-velocity control action on `sg/plan/action` (paper Algorithm 1 output).
///
/// In the frame given by `r_a`, the first `n_af` axes are force-controlled with set-points
/// `eta_af[..n_af]` and the remaining `n_av` axes velocity-controlled with `w_av[..n_av]`. `r_a`
/// acts on the planar hand twist `[vx, vy, ω]` in the hand frame (rows `0..n_af` force directions,
/// rows `n_af..3` velocity directions), in the planner's scaled coordinates: twists
/// `[vx, vy, L·ω]` and wrenches `[fx, fy, τ/L]` with `L = characteristic_length_m` (ALGORITHMS.md
/// §1.4: the authors' characteristic length). The action carries its own `L`, so the executor
/// never has to agree with the planner on it through config. Unused entries of `w_av` /
/// `eta_af` are zero.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("sg.HfvcAction.v3")]
pub struct HfvcAction {
    /// Publisher sequence number, +1 per sample.
    pub seq: u64,
    /// Time the action was computed, `CLOCK_MONOTONIC` nanoseconds.
    pub stamp_ns: u64,
    /// `seq` of the [`crate::ObjectEstimate`] the plan started from.
    pub based_on_estimate_seq: u64,
    /// That estimate's object pose in the task plane, `[x_m, y_m, theta_rad]`: what the plan
    /// assumed, and where a restarted pose estimator resumes (the estimate's own topic loses
    /// its last sample with the estimator's process; the planner's action outlives it).
    pub estimate_object_pose_in_plane: [f64; 3],
    /// That estimate's hand pose in the task plane, `[x_m, y_m, theta_rad]`.
    pub estimate_hand_pose_in_plane: [f64; 3],
    /// Horizon: the action is valid until `stamp_ns + valid_for_ns`; afterwards the executor
    /// holds. Nanoseconds, > 0.
    pub valid_for_ns: u64,
    /// Stability margin Ψ = min(Φ_c, Φ_g) of the planned mode (dimensionless, ≥ 0: a sine or an
    /// angle in the scaled wrench space, as `sg plan` reports it).
    pub psi: f64,
    /// The characteristic length `L` of the scaled coordinates (m, within
    /// `sg_geometry::MIN_CHARACTERISTIC_LENGTH_M ..= MAX_CHARACTERISTIC_LENGTH_M`): the
    /// planner's scene `characteristic_length`.
    pub characteristic_length_m: f64,
    /// `R_a`, row-major (`r_a[row][col]`); orthonormal for actions from our planner.
    pub r_a: [[f64; 3]; 3],
    /// Velocity set-points of the velocity-controlled axes (`w_av[..n_av]`, each ≥ 0 after the
    /// planner's sign normalization), in the **scaled** twist coordinates `[vx, vy, L·ω]`
    /// rotated by `r_a`: every entry is in m/s, rotation included (an angular rate ω appears as
    /// `L·ω`; divide by `characteristic_length_m` for rad/s).
    pub w_av: [f64; 3],
    /// Force set-points of the force-controlled axes (`eta_af[..n_af]`), the wrench the robot
    /// applies on the object in the **scaled** wrench coordinates `[fx, fy, τ/L]` rotated by
    /// `r_a`: every entry is in N, torque included (a torque τ appears as `τ/L`; multiply by
    /// `characteristic_length_m` for N·m).
    pub eta_af: [f64; 3],
    /// Task stage the action belongs to.
    pub stage: u32,
    /// Contact mode letters of the chosen mode (see [`crate::mode`]); bytes past `mode_len` are
    /// zero.
    pub mode: [u8; MAX_MODE_LEN],
    /// Number of used letters in `mode`, `1..=16`.
    pub mode_len: u8,
    /// Number of force-controlled axes.
    pub n_af: u8,
    /// Number of velocity-controlled axes, `1..=2`; `n_af + n_av = 3`.
    pub n_av: u8,
}

/// What a planner decides for an action: the mode, the hybrid force-velocity control and its
/// margin (as `sg plan` prints them: scaled coordinates, `w_av` with `n_av` entries, `eta_af`
/// with `n_af` entries).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedControl<'a> {
    /// The chosen mode's letters, environment contacts first (e.g. `"sff"`).
    pub mode: &'a str,
    /// `R_a`, row-major.
    pub r_a: [[f64; 3]; 3],
    /// The velocity set-points, one per velocity-controlled axis (scaled: m/s).
    pub w_av: &'a [f64],
    /// The force set-points, one per force-controlled axis (scaled: N).
    pub eta_af: &'a [f64],
    /// Ψ of the mode.
    pub psi: f64,
    /// The characteristic length `L` of the scaled coordinates (m).
    pub characteristic_length_m: f64,
}

/// When and for how long an action applies, and what it was planned from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActionStamp {
    /// The stamp (the estimate's, or the driver clock's for a fixed action), ns.
    pub stamp_ns: u64,
    /// The horizon after `stamp_ns`, ns.
    pub valid_for_ns: u64,
    /// The task stage.
    pub stage: u32,
    /// `seq` of the estimate the plan started from (0: none).
    pub based_on_estimate_seq: u64,
    /// That estimate's object pose in the task plane, `[x_m, y_m, theta_rad]`.
    pub estimate_object_pose_in_plane: [f64; 3],
    /// That estimate's hand pose in the task plane, `[x_m, y_m, theta_rad]`.
    pub estimate_hand_pose_in_plane: [f64; 3],
}

impl HfvcAction {
    /// The one way to build an action (the mode planner and `sg action publish` both use it):
    /// `n_af` and `n_av` are the numbers of set-points, the set-points are zero-padded to the
    /// three axes, the mode's letters encoded, and the result validated ([`Self::validate`]).
    /// `seq` is 0: the publisher numbers its samples.
    ///
    /// # Errors
    /// [`MsgError`] naming the field: more than three set-points, a bad mode, or whatever
    /// [`Self::validate`] rejects.
    pub fn new(control: &PlannedControl<'_>, stamp: &ActionStamp) -> Result<Self, MsgError> {
        let (mode, mode_len) = mode::encode("mode", control.mode)?;
        let (w_av, n_av) = padded("w_av", control.w_av)?;
        let (eta_af, n_af) = padded("eta_af", control.eta_af)?;
        let action = Self {
            seq: 0,
            stamp_ns: stamp.stamp_ns,
            based_on_estimate_seq: stamp.based_on_estimate_seq,
            estimate_object_pose_in_plane: stamp.estimate_object_pose_in_plane,
            estimate_hand_pose_in_plane: stamp.estimate_hand_pose_in_plane,
            valid_for_ns: stamp.valid_for_ns,
            psi: control.psi,
            characteristic_length_m: control.characteristic_length_m,
            r_a: control.r_a,
            w_av,
            eta_af,
            stage: stamp.stage,
            mode,
            mode_len,
            n_af,
            n_av,
        };
        action.validate()?;
        Ok(action)
    }

    /// The chosen mode as a string.
    pub fn mode_str(&self) -> &str {
        mode::as_str(&self.mode, self.mode_len)
    }

    /// The used velocity set-points, `w_av[..n_av]` (empty if `n_av` is out of range).
    pub fn w_av_used(&self) -> &[f64] {
        self.w_av.get(..usize::from(self.n_av)).unwrap_or(&[])
    }

    /// The used force set-points, `eta_af[..n_af]` (empty if `n_af` is out of range).
    pub fn eta_af_used(&self) -> &[f64] {
        self.eta_af.get(..usize::from(self.n_af)).unwrap_or(&[])
    }

    /// Checks, in order: finite numbers; `characteristic_length_m` within the sane range; `n_af + n_av = 3` with `n_av` in `1..=2`; mode;
    /// `R_a` invertible then orthonormal; `w_av ≥ 0`; unused entries zero; `psi ≥ 0`;
    /// `valid_for_ns > 0`.
    pub fn validate(&self) -> Result<(), MsgError> {
        check::finite("psi", &[self.psi])?;
        check::finite("characteristic_length_m", &[self.characteristic_length_m])?;
        check::finite_matrix("r_a", &self.r_a)?;
        check::finite("w_av", &self.w_av)?;
        check::finite("eta_af", &self.eta_af)?;
        check::finite(
            "estimate_object_pose_in_plane",
            &self.estimate_object_pose_in_plane,
        )?;
        check::finite(
            "estimate_hand_pose_in_plane",
            &self.estimate_hand_pose_in_plane,
        )?;
        if !sg_geometry::is_sane_characteristic_length(self.characteristic_length_m) {
            return Err(MsgError::OutOfRange {
                field: "characteristic_length_m",
                value: self.characteristic_length_m,
                min: sg_geometry::MIN_CHARACTERISTIC_LENGTH_M,
                max: sg_geometry::MAX_CHARACTERISTIC_LENGTH_M,
            });
        }
        if u16::from(self.n_af) + u16::from(self.n_av) != 3 {
            return Err(MsgError::AxisCount {
                n_af: self.n_af,
                n_av: self.n_av,
            });
        }
        if !(1..=2).contains(&self.n_av) {
            return Err(MsgError::VelocityAxisCount { n_av: self.n_av });
        }
        mode::check("mode", &self.mode, self.mode_len, false)?;
        check::orthonormal("r_a", &self.r_a)?;
        let (n_av, n_af) = (usize::from(self.n_av), usize::from(self.n_af));
        check::non_negative("w_av", &self.w_av[..n_av])?;
        check::unused_zero("w_av", &self.w_av, n_av)?;
        check::unused_zero("eta_af", &self.eta_af, n_af)?;
        check::non_negative("psi", &[self.psi])?;
        if self.valid_for_ns == 0 {
            return Err(MsgError::NotPositive {
                field: "valid_for_ns",
            });
        }
        Ok(())
    }
}

crate::code_enum! {
    /// What the planner did on its last cycle ([`PlannerStatus::status`]). 0 is not a code.
    pub enum PlanStatus {
        /// Started, waiting for the first object estimate.
        Waiting = 1,
        /// An action for the current stage was published this cycle.
        Planned = 2,
        /// Algorithm 1 found no feasible mode for the current stage (the executor will hold).
        NoFeasibleMode = 3,
        /// The scene built from the estimate is unusable (no contacts, invalid geometry).
        BadScene = 4,
        /// Every stage's end condition was met: the task is done.
        Done = 5,
        /// The task failed (a stage timed out, or planning failed for too long).
        Failed = 6,
    }
}

/// Planner health on `sg/plan/status`: one sample per planning cycle.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("sg.PlannerStatus.v2")]
pub struct PlannerStatus {
    /// Publisher sequence number, +1 per sample.
    pub seq: u64,
    /// Time of the cycle's end, `CLOCK_MONOTONIC` nanoseconds.
    pub stamp_ns: u64,
    /// `seq` of the [`crate::ObjectEstimate`] the cycle planned from (0 when none yet).
    pub based_on_estimate_seq: u64,
    /// `stamp_ns` of the newest estimate the planner has consumed, whether or not it ran a
    /// cycle on it (0 before the first). The planner republishes its last status with this
    /// field for every estimate, so a lockstep executor can wait until the planner has seen
    /// the estimate of the state it is about to answer: the whole pipeline then runs in step.
    pub consumed_estimate_stamp_ns: u64,
    /// `seq` of the action published this cycle (0 when none).
    pub action_seq: u64,
    /// Wall time the cycle's planning took, nanoseconds.
    pub plan_time_ns: u64,
    /// Ψ of the published action (0 when none).
    pub psi: f64,
    /// Current stage index (`stage_count` once done).
    pub stage: u32,
    /// Number of stages of the task.
    pub stage_count: u32,
    /// Stages whose end condition was met.
    pub stages_completed: u32,
    /// Mode letters of the published action (see [`crate::mode`]); bytes past `mode_len` are
    /// zero.
    pub mode: [u8; MAX_MODE_LEN],
    /// Number of used letters in `mode`, `0..=16` (0 when no action).
    pub mode_len: u8,
    /// A [`PlanStatus`] code, read it with [`PlannerStatus::status`].
    pub status: u8,
}

impl PlannerStatus {
    /// The status, or `InvalidCode` if the byte is not a [`PlanStatus`].
    pub fn status(&self) -> Result<PlanStatus, MsgError> {
        check::code("status", self.status)
    }

    /// The mode as a string (empty when none).
    pub fn mode_str(&self) -> &str {
        mode::as_str(&self.mode, self.mode_len)
    }

    /// Checks the status code, the mode, `psi` finite and ≥ 0, and
    /// `stages_completed <= stage_count`.
    pub fn validate(&self) -> Result<(), MsgError> {
        self.status()?;
        mode::check("mode", &self.mode, self.mode_len, true)?;
        check::finite("psi", &[self.psi])?;
        check::non_negative("psi", &[self.psi])?;
        if self.stages_completed > self.stage_count {
            return Err(MsgError::NotPositive {
                field: "stage_count - stages_completed",
            });
        }
        Ok(())
    }
}

/// `values` zero-padded to the three planar axes, and how many there were.
fn padded(field: &'static str, values: &[f64]) -> Result<([f64; 3], u8), MsgError> {
    let mut out = [0.0; 3];
    let len = values.len();
    match out.get_mut(..len) {
        Some(used) => used.copy_from_slice(values),
        None => return Err(MsgError::SetPointCount { field, len }),
    }
    // At most 3 here.
    Ok((out, len as u8))
}
