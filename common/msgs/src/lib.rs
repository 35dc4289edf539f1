//! Wire types of the shared-grasp runtime (ARCHITECTURE.md §3).
//!
//! Every payload is a fixed-size `#[repr(C)]` struct that derives iceoryx2's `ZeroCopySend`, has a
//! stable versioned type name (`sg.<Name>.v<N>`, bumped with every layout change), and carries its own `seq` and `stamp_ns`
//! (`CLOCK_MONOTONIC`, nanoseconds): the iceoryx2 header has no timestamp, so staleness and drops
//! are always judged from these two fields.
//!
//! - [`services`]: the service names, one `pub const` per topic.
//! - [`qos`]: one function per topic that sets its QoS (latest-value), used by both ends, plus
//!   `open_<topic>` helpers.
//! - [`ports`]: publishers and subscribers of a topic, receiving the newest sample, sending, with
//!   one [`PortError`](ports::PortError) that names the topic.
//! - Payloads, named by the producing process: [`driver`] ([`ArmState`], [`FtSample`]),
//!   [`pose`] ([`ObjectEstimate`]), [`planner`] ([`HfvcAction`]), [`executor`] ([`ArmCommand`],
//!   [`ExecutorStatus`], and the operator's [`ExecutorRequest`]), [`sim`] ([`SimTruth`], the
//!   simulator's ground truth).
//! - `validate()` on every payload returns a typed [`MsgError`] that names the field. A receiver
//!   validates before use: a bad byte from a misbehaving process is a validation error, never UB,
//!   because every enum travels as a plain integer code.
//!
//! Conventions: SI units in field names (`_m`, `_rad`, `_n`, `_n_m`, `_ns`); poses are a position
//! plus a unit quaternion stored scalar first (`[w, x, y, z]`); frames are named in the field name
//! (`_in_base`, `_in_tool`, `_in_plane`). Integer codes start at 1: an all-zero (default) payload
//! never validates.
//!
//! # Example
//!
//! ```no_run
//! use iceoryx2::prelude::*;
//! use sg_msgs::{HfvcAction, qos};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let node = NodeBuilder::new()
//!     .signal_handling_mode(SignalHandlingMode::Disabled)
//!     .create::<ipc::Service>()?;
//! // Same function on both ends, so publisher and subscriber agree on the QoS.
//! let service = qos::open::<HfvcAction, _>(&node)?;
//! let subscriber = service.subscriber_builder().create()?;
//! // Servo path: poll until empty, keep the newest, validate before use.
//! let mut newest: Option<HfvcAction> = None;
//! while let Some(sample) = subscriber.receive()? {
//!     newest = Some(*sample.payload());
//! }
//! if let Some(action) = newest {
//!     action.validate()?;
//! }
//! # Ok(())
//! # }
//! ```

pub mod driver;
mod error;
pub mod executor;
pub mod mode;
pub mod planner;
pub mod ports;
pub mod pose;
pub mod qos;
pub mod services;
pub mod sim;
mod validate;

pub use driver::{ArmState, DriverStatus, FtSample, FtStatus};
pub use error::{MsgError, UnknownCode};
pub use executor::{
    ArmCommand, CommandKind, ExecutorRequest, ExecutorState, ExecutorStatus, FAULT_COUNT_SLOTS,
    FaultCode, FaultReaction, HoldReason, RequestKind,
};
pub use mode::{MAX_MODE_LEN, ModeLetter};
pub use planner::{ActionStamp, HfvcAction, PlanStatus, PlannedControl, PlannerStatus};
pub use pose::ObjectEstimate;
pub use sim::{
    ContactBody, MAX_TRUTH_CONTACTS, ObjectFeature, SimTruth, SolverStatus, TruthContact,
};

/// Tolerance on `|q| - 1` for the unit quaternions of a pose.
pub const QUATERNION_NORM_TOL: f64 = 1e-6;
/// Smallest accepted `|det R_a|`: below this `R_a` counts as singular.
pub const R_A_MIN_ABS_DET: f64 = 1e-9;
/// Tolerance on every entry of `R_a R_aᵀ - I` (our planner emits orthonormal `R_a`).
pub const R_A_ORTHONORMAL_TOL: f64 = 1e-6;

/// Declares a `#[repr(u8)]` code enum with `TryFrom<u8>` and `as_u8`.
macro_rules! code_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident { $( $(#[$vmeta:meta])* $variant:ident = $value:literal, )+ }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(u8)]
        pub enum $name { $( $(#[$vmeta])* $variant = $value, )+ }

        impl $name {
            /// Every variant, in code order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The wire code of this variant.
            pub const fn as_u8(self) -> u8 {
                self as u8
            }
        }

        impl From<$name> for u8 {
            fn from(value: $name) -> u8 {
                value as u8
            }
        }

        impl TryFrom<u8> for $name {
            type Error = $crate::UnknownCode;

            fn try_from(value: u8) -> Result<Self, Self::Error> {
                match value {
                    $( $value => Ok($name::$variant), )+
                    _ => Err($crate::UnknownCode { enum_name: stringify!($name), value }),
                }
            }
        }
    };
}
pub(crate) use code_enum;
