//! Payload published by the pose estimator: `sg/object/estimate`, 100-500 Hz.

use iceoryx2::prelude::ZeroCopySend;

use crate::mode::{self, MAX_MODE_LEN};
use crate::{MsgError, validate as check};

/// Object and hand pose in the task plane on `sg/object/estimate`.
///
/// Planar poses are `[x_m, y_m, theta_rad]` of the body frame in the task-plane frame (the fixed
/// plane of the robot setup config).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("sg.ObjectEstimate.v1")]
pub struct ObjectEstimate {
    /// Publisher sequence number, +1 per sample.
    pub seq: u64,
    /// Time the estimate refers to, `CLOCK_MONOTONIC` nanoseconds.
    pub stamp_ns: u64,
    /// Object pose in the task plane: `[x_m, y_m, theta_rad]`.
    pub object_pose_in_plane: [f64; 3],
    /// Hand pose in the task plane: `[x_m, y_m, theta_rad]`.
    pub hand_pose_in_plane: [f64; 3],
    /// Task stage the estimate belongs to (index into the task's stage list).
    pub stage: u32,
    /// Active contact mode letters (see [`crate::mode`]); bytes past `mode_len` are zero.
    pub mode: [u8; MAX_MODE_LEN],
    /// Number of used letters in `mode`; 0 means "no mode yet" (no action received).
    pub mode_len: u8,
}

impl ObjectEstimate {
    /// The active mode as a string (empty when none yet).
    pub fn mode_str(&self) -> &str {
        mode::as_str(&self.mode, self.mode_len)
    }

    /// Checks finite numbers and the mode (letters s/f/l/r, zero padding, length `0..=16`).
    pub fn validate(&self) -> Result<(), MsgError> {
        check::finite("object_pose_in_plane", &self.object_pose_in_plane)?;
        check::finite("hand_pose_in_plane", &self.hand_pose_in_plane)?;
        mode::check("mode", &self.mode, self.mode_len, true)?;
        Ok(())
    }
}
