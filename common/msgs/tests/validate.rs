//! `validate()`: one test per rule, each asserting the exact error variant and field, plus the
//! code enums and mode helpers.

mod common;

use common::{arm_command, arm_state, executor_status, ft_sample, hfvc_action, object_estimate};
use sg_msgs::{
    CommandKind, ContactBody, DriverStatus, ExecutorRequest, ExecutorState, FaultCode,
    FaultReaction, FtStatus, HoldReason, MAX_TRUTH_CONTACTS, ModeLetter, MsgError, ObjectFeature,
    RequestKind, SimTruth, SolverStatus, TruthContact, UnknownCode, mode,
};

#[test]
fn fixtures_are_valid() {
    arm_state().validate().expect("arm state");
    ft_sample().validate().expect("ft sample");
    arm_command().validate().expect("arm command");
    object_estimate().validate().expect("object estimate");
    hfvc_action().validate().expect("action");
    executor_status().validate().expect("executor status");
}

// ---- ArmState -------------------------------------------------------------------------------

#[test]
fn arm_state_position_must_be_finite() {
    let mut m = arm_state();
    m.position_m_in_base[2] = f64::NAN;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "position_m_in_base",
            index: 2
        })
    );
}

#[test]
fn arm_state_quaternion_must_be_finite() {
    let mut m = arm_state();
    m.orientation_wxyz_in_base[0] = f64::INFINITY;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "orientation_wxyz_in_base",
            index: 0
        })
    );
}

#[test]
fn arm_state_quaternion_must_be_unit() {
    let mut m = arm_state();
    m.orientation_wxyz_in_base = [0.0, 1.0 + 2e-6, 0.0, 0.0];
    assert!(matches!(
        m.validate(),
        Err(MsgError::QuaternionNotUnit {
            field: "orientation_wxyz_in_base",
            ..
        })
    ));
    // Within the tolerance is accepted.
    m.orientation_wxyz_in_base = [0.0, 1.0 + 5e-7, 0.0, 0.0];
    m.validate().expect("within 1e-6");
}

#[test]
fn arm_state_twist_must_be_finite() {
    let mut m = arm_state();
    m.linear_velocity_m_s_in_base[1] = f64::NAN;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "linear_velocity_m_s_in_base",
            index: 1
        })
    );
    let mut m = arm_state();
    m.angular_velocity_rad_s_in_base[0] = f64::NEG_INFINITY;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "angular_velocity_rad_s_in_base",
            index: 0
        })
    );
}

#[test]
fn arm_state_status_must_be_a_code() {
    let mut m = arm_state();
    m.status = 0;
    assert_eq!(
        m.validate(),
        Err(MsgError::InvalidCode {
            field: "status",
            value: 0
        })
    );
    m.status = 200;
    assert_eq!(
        m.status(),
        Err(MsgError::InvalidCode {
            field: "status",
            value: 200
        })
    );
}

// ---- FtSample -------------------------------------------------------------------------------

#[test]
fn ft_wrench_must_be_finite() {
    let mut m = ft_sample();
    m.force_n_in_tool[0] = f64::NAN;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "force_n_in_tool",
            index: 0
        })
    );
    let mut m = ft_sample();
    m.torque_n_m_in_tool[2] = f64::INFINITY;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "torque_n_m_in_tool",
            index: 2
        })
    );
}

#[test]
fn ft_status_must_be_a_code() {
    let mut m = ft_sample();
    m.status = 5;
    assert_eq!(
        m.validate(),
        Err(MsgError::InvalidCode {
            field: "status",
            value: 5
        })
    );
}

// ---- ArmCommand -----------------------------------------------------------------------------

#[test]
fn command_target_must_be_finite() {
    let mut m = arm_command();
    m.target_position_m_in_base[1] = f64::NAN;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "target_position_m_in_base",
            index: 1
        })
    );
}

#[test]
fn command_quaternion_must_be_unit() {
    let mut m = arm_command();
    m.target_orientation_wxyz_in_base = [0.0; 4];
    assert_eq!(
        m.validate(),
        Err(MsgError::QuaternionNotUnit {
            field: "target_orientation_wxyz_in_base",
            norm: 0.0
        })
    );
}

#[test]
fn command_kind_must_be_a_code() {
    let mut m = arm_command();
    m.kind = 4;
    assert_eq!(
        m.validate(),
        Err(MsgError::InvalidCode {
            field: "kind",
            value: 4
        })
    );
    assert_eq!(
        m.kind(),
        Err(MsgError::InvalidCode {
            field: "kind",
            value: 4
        })
    );
}

// ---- ObjectEstimate -------------------------------------------------------------------------

#[test]
fn estimate_poses_must_be_finite() {
    let mut m = object_estimate();
    m.object_pose_in_plane[2] = f64::NAN;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "object_pose_in_plane",
            index: 2
        })
    );
    let mut m = object_estimate();
    m.hand_pose_in_plane[0] = f64::INFINITY;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "hand_pose_in_plane",
            index: 0
        })
    );
}

#[test]
fn estimate_may_have_no_mode_yet() {
    let mut m = object_estimate();
    m.mode = [0; 16];
    m.mode_len = 0;
    m.validate().expect("no mode yet is valid in an estimate");
    assert_eq!(m.mode_str(), "");
}

#[test]
fn estimate_mode_length_at_most_16() {
    let mut m = object_estimate();
    m.mode = [b'f'; 16];
    m.mode_len = 17;
    assert_eq!(
        m.validate(),
        Err(MsgError::ModeLength {
            field: "mode",
            len: 17
        })
    );
}

#[test]
fn estimate_mode_letters_valid() {
    let mut m = object_estimate();
    m.mode[1] = b'F';
    assert_eq!(
        m.validate(),
        Err(MsgError::ModeLetter {
            field: "mode",
            index: 1,
            byte: b'F'
        })
    );
}

// ---- HfvcAction -----------------------------------------------------------------------------

#[test]
fn action_numbers_must_be_finite() {
    let mut m = hfvc_action();
    m.psi = f64::NAN;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "psi",
            index: 0
        })
    );
    let mut m = hfvc_action();
    m.r_a[1][2] = f64::INFINITY;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "r_a",
            index: 5
        })
    );
    let mut m = hfvc_action();
    m.w_av[2] = f64::NAN;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "w_av",
            index: 2
        })
    );
    let mut m = hfvc_action();
    m.eta_af[1] = f64::NAN;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotFinite {
            field: "eta_af",
            index: 1
        })
    );
}

#[test]
fn action_axis_counts_sum_to_3() {
    let mut m = hfvc_action();
    m.n_af = 2;
    m.n_av = 2;
    assert_eq!(m.validate(), Err(MsgError::AxisCount { n_af: 2, n_av: 2 }));
    m.n_af = 255;
    m.n_av = 4; // u8 wrap-around must not make this pass
    assert_eq!(
        m.validate(),
        Err(MsgError::AxisCount { n_af: 255, n_av: 4 })
    );
}

#[test]
fn action_n_av_is_1_or_2() {
    let mut m = hfvc_action();
    m.n_af = 3;
    m.n_av = 0;
    assert_eq!(m.validate(), Err(MsgError::VelocityAxisCount { n_av: 0 }));
    m.n_af = 0;
    m.n_av = 3;
    m.w_av = [0.1, 0.1, 0.1];
    m.eta_af = [0.0; 3];
    assert_eq!(m.validate(), Err(MsgError::VelocityAxisCount { n_av: 3 }));
}

#[test]
fn action_mode_required() {
    let mut m = hfvc_action();
    m.mode = [0; 16];
    m.mode_len = 0;
    assert_eq!(
        m.validate(),
        Err(MsgError::ModeLength {
            field: "mode",
            len: 0
        })
    );
}

#[test]
fn action_mode_letters_valid() {
    let mut m = hfvc_action();
    m.mode[3] = b'x';
    assert_eq!(
        m.validate(),
        Err(MsgError::ModeLetter {
            field: "mode",
            index: 3,
            byte: b'x'
        })
    );
}

#[test]
fn action_mode_padding_zero() {
    let mut m = hfvc_action();
    m.mode[4] = b'f'; // a fifth letter beyond mode_len = 4
    assert_eq!(
        m.validate(),
        Err(MsgError::ModePadding {
            field: "mode",
            index: 4
        })
    );
}

#[test]
fn action_r_a_invertible() {
    let mut m = hfvc_action();
    m.r_a = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
    assert_eq!(
        m.validate(),
        Err(MsgError::Singular {
            field: "r_a",
            det: 0.0
        })
    );
}

#[test]
fn action_r_a_orthonormal() {
    let mut m = hfvc_action();
    m.r_a = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.5, 1.0]];
    assert!(matches!(
        m.validate(),
        Err(MsgError::NotOrthonormal { field: "r_a", max_deviation }) if max_deviation == 0.5
    ));
    // A reflection is orthonormal too.
    m.r_a = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
    m.validate().expect("orthonormal with det -1");
}

#[test]
fn action_w_av_non_negative() {
    let mut m = hfvc_action();
    m.w_av[1] = -0.2;
    assert_eq!(
        m.validate(),
        Err(MsgError::Negative {
            field: "w_av",
            index: 1,
            value: -0.2
        })
    );
}

#[test]
fn action_unused_entries_zero() {
    let mut m = hfvc_action();
    m.w_av[2] = 0.3; // n_av = 2
    assert_eq!(
        m.validate(),
        Err(MsgError::UnusedNotZero {
            field: "w_av",
            index: 2
        })
    );
    let mut m = hfvc_action();
    m.eta_af[1] = -1.0; // n_af = 1
    assert_eq!(
        m.validate(),
        Err(MsgError::UnusedNotZero {
            field: "eta_af",
            index: 1
        })
    );
}

#[test]
fn action_psi_non_negative() {
    let mut m = hfvc_action();
    m.psi = -0.01;
    assert_eq!(
        m.validate(),
        Err(MsgError::Negative {
            field: "psi",
            index: 0,
            value: -0.01
        })
    );
}

#[test]
fn action_valid_for_positive() {
    let mut m = hfvc_action();
    m.valid_for_ns = 0;
    assert_eq!(
        m.validate(),
        Err(MsgError::NotPositive {
            field: "valid_for_ns"
        })
    );
}

#[test]
fn action_used_slices() {
    let m = hfvc_action();
    assert_eq!(m.w_av_used(), &[0.01, 0.2]);
    assert_eq!(m.eta_af_used(), &[-3.5]);
    assert_eq!(m.mode_str(), "ffsl");
}

// ---- ExecutorStatus -------------------------------------------------------------------------

#[test]
fn status_state_must_be_a_code() {
    let mut m = executor_status();
    m.state = 9;
    assert_eq!(
        m.validate(),
        Err(MsgError::InvalidCode {
            field: "state",
            value: 9
        })
    );
}

#[test]
fn status_fault_code_iff_fault() {
    let mut m = executor_status();
    m.state = ExecutorState::Fault.as_u8();
    m.fault_code = 0;
    assert_eq!(
        m.validate(),
        Err(MsgError::CodeStateMismatch {
            field: "fault_code",
            state: 4,
            code: 0
        })
    );
    m.fault_code = FaultCode::WrenchLimit.as_u8();
    assert_eq!(
        m.validate(),
        Err(MsgError::CodeStateMismatch {
            field: "fault_reaction",
            state: 4,
            code: 0
        })
    );
    m.fault_reaction = FaultReaction::Relieve.as_u8();
    m.validate().expect("fault with a code and a reaction");
    assert_eq!(m.fault(), Ok(Some(FaultCode::WrenchLimit)));
    assert_eq!(m.reaction(), Ok(Some(FaultReaction::Relieve)));
    m.fault_code = 200;
    assert_eq!(
        m.validate(),
        Err(MsgError::InvalidCode {
            field: "fault_code",
            value: 200
        })
    );
    m.fault_code = FaultCode::WrenchLimit.as_u8();
    m.state = ExecutorState::Holding.as_u8();
    m.hold_reason = HoldReason::NoAction.as_u8();
    assert_eq!(
        m.validate(),
        Err(MsgError::CodeStateMismatch {
            field: "fault_code",
            state: 3,
            code: FaultCode::WrenchLimit.as_u8()
        })
    );
}

#[test]
fn status_hold_reason_iff_holding() {
    let mut m = executor_status();
    m.state = ExecutorState::Holding.as_u8();
    assert_eq!(
        m.validate(),
        Err(MsgError::CodeStateMismatch {
            field: "hold_reason",
            state: 3,
            code: 0
        })
    );
    m.hold_reason = HoldReason::ActionExpired.as_u8();
    m.validate().expect("holding with a reason");
    m.state = ExecutorState::Running.as_u8();
    assert_eq!(
        m.validate(),
        Err(MsgError::CodeStateMismatch {
            field: "hold_reason",
            state: 2,
            code: HoldReason::ActionExpired.as_u8()
        })
    );
}

#[test]
fn status_counts_faults_per_code() {
    let mut m = executor_status();
    m.fault_counts[usize::from(FaultCode::WrenchLimit.as_u8())] = 2;
    m.fault_counts[usize::from(FaultCode::HoldTimeout.as_u8())] = 1;
    assert_eq!(m.fault_count(FaultCode::WrenchLimit), 2);
    assert_eq!(m.fault_count(FaultCode::StaleArmState), 0);
    assert_eq!(m.total_fault_count(), 3);
    // Every code has its slot.
    assert!(
        FaultCode::ALL
            .iter()
            .all(|c| usize::from(c.as_u8()) < sg_msgs::FAULT_COUNT_SLOTS)
    );
}

#[test]
fn action_needs_a_sane_characteristic_length() {
    let mut a = hfvc_action();
    for bad in [0.0, -0.15, 5e-324, 1e-300, 1e300, 10.5] {
        a.characteristic_length_m = bad;
        assert!(
            matches!(
                a.validate(),
                Err(MsgError::OutOfRange {
                    field: "characteristic_length_m",
                    ..
                })
            ),
            "L = {bad:e}"
        );
    }
    a.characteristic_length_m = 1e300;
    let message = a.validate().expect_err("too long").to_string();
    assert_eq!(
        message,
        "characteristic_length_m = 1e300 is outside [0.001, 10]"
    );
    a.characteristic_length_m = 0.001;
    a.validate().expect("1 mm is the shortest sane L");
    a.characteristic_length_m = f64::NAN;
    assert!(matches!(
        a.validate(),
        Err(MsgError::NotFinite {
            field: "characteristic_length_m",
            ..
        })
    ));
}

#[test]
fn executor_request_kind_is_checked() {
    let mut r = ExecutorRequest {
        seq: 1,
        stamp_ns: 5,
        kind: RequestKind::Arm.as_u8(),
    };
    r.validate().expect("arm request");
    r.kind = 0;
    assert_eq!(
        r.validate(),
        Err(MsgError::InvalidCode {
            field: "kind",
            value: 0
        })
    );
}

#[test]
fn truth_checks_counts_and_letters() {
    let mut contact = TruthContact::EMPTY;
    contact.body = ContactBody::Environment.as_u8();
    contact.object_feature = ObjectFeature::Vertex.as_u8();
    contact.letter = b'f';
    contact.normal_into_object_in_plane = [0.0, 1.0];
    let mut t = SimTruth {
        seq: 1,
        stamp_ns: 2,
        tick: 3,
        object_pose_in_plane: [0.0, 0.05, 0.0],
        hand_pose_in_plane: [0.0, 0.1, 0.0],
        flange_pose_in_plane: [0.0, 0.1, 0.0],
        contacts: [TruthContact::EMPTY; MAX_TRUTH_CONTACTS],
        contact_count: 1,
        mode: [0; 16],
        mode_len: 1,
        solver_status: SolverStatus::Solved.as_u8(),
    };
    t.contacts[0] = contact;
    t.mode[0] = b'f';
    t.validate().expect("one sticking contact");
    assert_eq!(t.mode_str(), "f");
    t.mode_len = 2;
    assert!(matches!(t.validate(), Err(MsgError::ModeLength { .. })));
    t.mode_len = 1;
    t.contacts[0].gap_m = f64::INFINITY;
    assert!(matches!(t.validate(), Err(MsgError::NotFinite { .. })));
    t.contacts[0].gap_m = 0.0;
    t.contacts[0].letter = b'x';
    assert!(matches!(
        t.validate(),
        Err(MsgError::InvalidCode {
            field: "contacts.letter",
            ..
        })
    ));
}

#[test]
fn status_stats_ordered() {
    let mut m = executor_status();
    m.period_p99_ns = m.period_max_ns + 1;
    assert_eq!(
        m.validate(),
        Err(MsgError::StatsNotOrdered { field: "period" })
    );
    let mut m = executor_status();
    m.latency_p50_ns = m.latency_p99_ns + 1;
    assert_eq!(
        m.validate(),
        Err(MsgError::StatsNotOrdered { field: "latency" })
    );
}

// ---- Codes and modes ------------------------------------------------------------------------

#[test]
fn code_enums_round_trip_and_reject_unknown_bytes() {
    fn check<T>(all: &[T], name: &'static str)
    where
        T: Copy + PartialEq + core::fmt::Debug + Into<u8> + TryFrom<u8, Error = UnknownCode>,
    {
        for &v in all {
            assert_eq!(T::try_from(v.into()), Ok(v));
        }
        let codes: Vec<u8> = all.iter().map(|&v| v.into()).collect();
        for byte in 0..=u8::MAX {
            if !codes.contains(&byte) {
                assert_eq!(
                    T::try_from(byte),
                    Err(UnknownCode {
                        enum_name: name,
                        value: byte
                    })
                );
            }
        }
    }
    check(DriverStatus::ALL, "DriverStatus");
    check(FtStatus::ALL, "FtStatus");
    check(CommandKind::ALL, "CommandKind");
    check(ExecutorState::ALL, "ExecutorState");
    check(ModeLetter::ALL, "ModeLetter");
    assert_eq!(ModeLetter::ALL.len(), 4);
}

#[test]
fn mode_encode_checks_its_input() {
    let (letters, len) = mode::encode("mode", "sfrl").expect("valid");
    assert_eq!(mode::as_str(&letters, len), "sfrl");
    assert_eq!(
        mode::encode("mode", ""),
        Err(MsgError::ModeLength {
            field: "mode",
            len: 0
        })
    );
    assert_eq!(
        mode::encode("mode", &"f".repeat(17)),
        Err(MsgError::ModeLength {
            field: "mode",
            len: 17
        })
    );
    mode::encode("mode", &"f".repeat(16)).expect("16 letters fit");
    assert_eq!(
        mode::encode("mode", "ffq"),
        Err(MsgError::ModeLetter {
            field: "mode",
            index: 2,
            byte: b'q'
        })
    );
}

/// A zero code (what zeroed or default memory holds) never validates.
#[test]
fn zeroed_payloads_are_rejected() {
    let mut s = arm_state();
    s.status = 0;
    assert!(s.validate().is_err());
    let mut c = arm_command();
    c.kind = 0;
    assert!(c.validate().is_err());
    let mut a = hfvc_action();
    (a.n_af, a.n_av) = (0, 0);
    assert!(a.validate().is_err());
    let mut e = executor_status();
    e.state = 0;
    assert!(e.validate().is_err());
}
