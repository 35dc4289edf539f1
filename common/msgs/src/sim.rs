//! Ground truth published by the simulator only: `sg/sim/truth`, one sample per simulated tick.
//!
//! For tests and reports (never for control): the object pose, the compliant hand's pose, every
//! active contact with its forces and slip, and the contact mode that actually happened,
//! classified over a short window of ticks (ARCHITECTURE.md §5).

use iceoryx2::prelude::ZeroCopySend;

use crate::mode::{self, MAX_MODE_LEN};
use crate::{MsgError, validate as check};

/// Capacity of [`SimTruth::contacts`].
pub const MAX_TRUTH_CONTACTS: usize = MAX_MODE_LEN;

crate::code_enum! {
    /// Which body touches the object at a [`TruthContact`]. 0 is not a code.
    pub enum ContactBody {
        /// A fixed environment segment (table, wall).
        Environment = 1,
        /// The hand (finger or palm).
        Hand = 2,
    }
}

crate::code_enum! {
    /// Which feature of the object a [`TruthContact`] is on. 0 is not a code.
    pub enum ObjectFeature {
        /// An object vertex (`object_feature_index` is the vertex index) against a segment of
        /// the other body.
        Vertex = 1,
        /// An object edge (`object_feature_index` is the edge from vertex i to i+1) against a
        /// point of the other body (a finger, or a segment's endpoint).
        Edge = 2,
    }
}

crate::code_enum! {
    /// Outcome of the simulator's QP on a tick ([`SimTruth::solver_status`]). 0 is not a code.
    pub enum SolverStatus {
        /// Solved to tolerance.
        Solved = 1,
        /// Solved to reduced accuracy (accepted).
        AlmostSolved = 2,
        /// Failed: the state was not advanced on this tick.
        Failed = 3,
    }
}

/// One active contact in [`SimTruth`], in the task plane (the simulator's world frame).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct TruthContact {
    /// Contact point in the plane (m).
    pub p_plane_contact_m: [f64; 2],
    /// Unit contact normal pointing into the object, in the plane.
    pub normal_into_object_in_plane: [f64; 2],
    /// Normal force on the object (N, ≥ 0).
    pub normal_force_n: f64,
    /// Tangential force on the object along the left tangent `ẑ × n` (N).
    pub tangential_force_n: f64,
    /// Signed gap after the tick (m; ≤ 0 means touching or penetrating).
    pub gap_m: f64,
    /// Velocity of the object point relative to the other body along the left tangent `ẑ × n`,
    /// averaged over the classification window (m/s): positive is sliding left (`l`).
    pub slip_velocity_m_s: f64,
    /// A [`ContactBody`] code.
    pub body: u8,
    /// An [`ObjectFeature`] code.
    pub object_feature: u8,
    /// Index of the object vertex or edge.
    pub object_feature_index: u8,
    /// Index of the other body's feature: the environment segment, or for the hand 0 (the
    /// finger or the palm segment), 1 / 2 (the palm's start / end point against an edge).
    pub other_feature_index: u8,
    /// The windowed mode letter of this contact (`s`, `f`, `l`, `r`, as ASCII).
    pub letter: u8,
}

impl TruthContact {
    /// An unused slot: all zero.
    pub const EMPTY: TruthContact = TruthContact {
        p_plane_contact_m: [0.0; 2],
        normal_into_object_in_plane: [0.0; 2],
        normal_force_n: 0.0,
        tangential_force_n: 0.0,
        gap_m: 0.0,
        slip_velocity_m_s: 0.0,
        body: 0,
        object_feature: 0,
        object_feature_index: 0,
        other_feature_index: 0,
        letter: 0,
    };

    fn validate(&self) -> Result<(), MsgError> {
        check::finite("contacts.p_plane_contact_m", &self.p_plane_contact_m)?;
        check::finite(
            "contacts.normal_into_object_in_plane",
            &self.normal_into_object_in_plane,
        )?;
        check::finite(
            "contacts.forces",
            &[
                self.normal_force_n,
                self.tangential_force_n,
                self.gap_m,
                self.slip_velocity_m_s,
            ],
        )?;
        check::code::<ContactBody>("contacts.body", self.body)?;
        check::code::<ObjectFeature>("contacts.object_feature", self.object_feature)?;
        check::code::<crate::ModeLetter>("contacts.letter", self.letter)?;
        Ok(())
    }
}

/// Simulator ground truth on `sg/sim/truth`.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("sg.SimTruth.v1")]
pub struct SimTruth {
    /// Publisher sequence number, +1 per sample.
    pub seq: u64,
    /// Stamp of the `ArmState` published on the same tick, `CLOCK_MONOTONIC` nanoseconds (in
    /// lockstep: the simulated clock).
    pub stamp_ns: u64,
    /// Simulated tick index, 0 at start.
    pub tick: u64,
    /// Object pose `world_from_object` in the plane: `[x_m, y_m, theta_rad]`.
    pub object_pose_in_plane: [f64; 3],
    /// Pose of the compliant hand (fingertip or palm) in the plane: `[x_m, y_m, theta_rad]`.
    pub hand_pose_in_plane: [f64; 3],
    /// Pose of the arm's tool flange (what `ArmState` reports) in the plane.
    pub flange_pose_in_plane: [f64; 3],
    /// Active contacts: `contacts[..contact_count]`, environment contacts first, then hand
    /// contacts; unused slots are [`TruthContact::EMPTY`].
    pub contacts: [TruthContact; MAX_TRUTH_CONTACTS],
    /// Number of used `contacts`, `0..=16`.
    pub contact_count: u8,
    /// The windowed mode: one letter per used contact, in `contacts` order; bytes past
    /// `mode_len` are zero. `mode_len == contact_count`.
    pub mode: [u8; MAX_MODE_LEN],
    /// Number of used letters in `mode`.
    pub mode_len: u8,
    /// A [`SolverStatus`] code.
    pub solver_status: u8,
}

impl SimTruth {
    /// The used contacts.
    pub fn used_contacts(&self) -> &[TruthContact] {
        self.contacts
            .get(..usize::from(self.contact_count))
            .unwrap_or(&[])
    }

    /// The windowed mode as a string.
    pub fn mode_str(&self) -> &str {
        mode::as_str(&self.mode, self.mode_len)
    }

    /// Checks finite numbers, counts, codes and the mode letters.
    pub fn validate(&self) -> Result<(), MsgError> {
        check::finite("object_pose_in_plane", &self.object_pose_in_plane)?;
        check::finite("hand_pose_in_plane", &self.hand_pose_in_plane)?;
        check::finite("flange_pose_in_plane", &self.flange_pose_in_plane)?;
        if usize::from(self.contact_count) > MAX_TRUTH_CONTACTS
            || self.mode_len != self.contact_count
        {
            return Err(MsgError::ModeLength {
                field: "contact_count",
                len: self.contact_count,
            });
        }
        for c in self.used_contacts() {
            c.validate()?;
        }
        mode::check("mode", &self.mode, self.mode_len, true)?;
        check::code::<SolverStatus>("solver_status", self.solver_status)?;
        Ok(())
    }
}
