//! The executor's state machine (ARCHITECTURE §3-§4): holding past an action's horizon with the
//! force ramp, rejecting malformed actions, latching faults on stale or invalid inputs and on
//! limit violations until an explicit re-arm, and the out-of-plane residual held.

mod common;

use common::*;
use sg_geometry::{Isometry3, Pose2, UnitQuaternion, Vector2, Vector3};
use sg_hfvc_executor::{HfvcExecutor, TickInputs, TickOutput};
use sg_ipc::Clock;
use sg_msgs::{
    ArmCommand, ArmState, CommandKind, DriverStatus, ExecutorState, FaultCode, FaultReaction,
    FtStatus, HoldReason,
};

fn kind(out: &TickOutput) -> CommandKind {
    out.command.expect("a command").kind().expect("valid kind")
}

/// The command is a Hold exactly at the arm state's pose.
fn assert_holds_at(out: &TickOutput, arm: &ArmState) {
    let command: ArmCommand = out.command.expect("a command");
    assert_eq!(command.kind().expect("kind"), CommandKind::Hold);
    assert_eq!(command.target_position_m_in_base, arm.position_m_in_base);
    assert_eq!(
        command.target_orientation_wxyz_in_base,
        arm.orientation_wxyz_in_base
    );
    assert_eq!(command.answers_state_seq, arm.seq);
    command.validate().expect("valid command");
}

fn pushing_action() -> sg_msgs::HfvcAction {
    // x force-controlled at η = -10 N; hand y at 0.01 m/s and L·ω at 0.003 m/s.
    let mut a = velocity_action();
    a.eta_af = [-10.0, 0.0, 0.0];
    a.valid_for_ns = 10_000_000;
    a
}

#[test]
fn an_expired_action_keeps_the_grasp_for_the_grace_then_ramps_the_force_and_times_out() {
    let mut setup = setup();
    setup.executor.hold_grace_s = 0.1; // 50 ticks
    setup.executor.hold_force_ramp_s = 0.2; // 100 ticks
    let mut rig = Rig::armed(&setup);
    rig.send_action(pushing_action()); // stamped now, valid for 10 ms = 5 ticks
    for _ in 0..4 {
        let out = rig.tick();
        assert_eq!(out.status.state, ExecutorState::Running);
        assert_eq!(out.status.action_seq, 1);
    }
    // Tick 5 is at stamp + 10 ms: the horizon has passed.
    let mut held = Vec::new();
    for k in 0..150u32 {
        let out = rig.tick();
        assert_eq!(out.status.state, ExecutorState::Holding, "hold tick {k}");
        assert_eq!(out.status.hold_reason, Some(HoldReason::ActionExpired));
        assert_eq!(out.status.fault, None);
        assert_eq!(
            kind(&out),
            CommandKind::Servo,
            "the admittance keeps running"
        );
        let law = out.law.expect("ran");
        // Velocity axes (hand y, θ) at zero exactly.
        assert_eq!(law.body_twist_in_hand[1], 0.0);
        assert_eq!(law.body_twist_in_hand[2], 0.0);
        held.push(law.force_setpoint[0]);
    }
    // The full force for the 50 grace ticks, then linear over 100 ticks.
    assert!(held[..50].iter().all(|f| *f == -10.0), "{:?}", &held[..50]);
    assert_eq!(held[50], -10.0);
    assert!((held[75] + 7.5).abs() < 1e-12);
    assert!((held[100] + 5.0).abs() < 1e-12);
    assert!((held[149] + 0.1).abs() < 1e-12);
    // Then the hold has timed out: a fault, holding position.
    let (arm, ft) = rig.next_inputs();
    let out = rig.tick_with(arm, Some(ft));
    assert_eq!(out.new_fault, Some(FaultCode::HoldTimeout));
    assert_eq!(out.status.fault_reaction, Some(FaultReaction::HoldPosition));
    assert_holds_at(&out, &arm);
    assert_eq!(
        out.status.fault_counts[FaultCode::HoldTimeout.as_u8() as usize],
        1
    );
}

#[test]
fn the_default_grace_outlasts_a_planner_restart() {
    let setup = setup(); // hold_grace_s = 5 s by default
    assert_eq!(setup.executor.hold_grace_s, 5.0);
    let mut rig = Rig::armed(&setup);
    rig.send_action(pushing_action());
    for _ in 0..5 {
        rig.tick();
    }
    // 4.9 s of holding at the full force.
    for k in 0..2_450u32 {
        let out = rig.tick();
        assert_eq!(
            out.status.hold_reason,
            Some(HoldReason::ActionExpired),
            "{k}"
        );
        assert_eq!(out.law.expect("ran").force_setpoint[0], -10.0, "{k}");
    }
}

#[test]
fn a_fresh_action_resumes_from_the_hold_without_a_jump() {
    let mut setup = setup();
    setup.executor.hold_grace_s = 1.0;
    let mut rig = Rig::armed(&setup);
    // The wrench the force axis (hand x) sees: 4 N against a -10 N set-point, so the force axis
    // moves at a steady velocity the hold must not reset.
    rig.ft.force_n_in_tool = [-4.0, 0.0, 0.0];
    rig.send_action(pushing_action());
    for _ in 0..5 {
        rig.tick();
    }
    let mut last_hold = None;
    for _ in 0..100 {
        let out = rig.tick();
        assert_eq!(out.status.hold_reason, Some(HoldReason::ActionExpired));
        last_hold = out.law;
    }
    let last_hold = last_hold.expect("the law ran while holding");
    let mut fresh = pushing_action();
    fresh.seq = 2;
    rig.send_action(fresh);
    let out = rig.tick();
    assert_eq!(out.status.state, ExecutorState::Running);
    let resumed = out.law.expect("ran");
    // The force axis goes on at the hold's velocity (same frame: admittance state kept) ...
    let force_axis_change = (resumed.body_twist_in_hand[0] - last_hold.body_twist_in_hand[0]).abs();
    assert!(force_axis_change < 1e-4, "Δvx = {force_axis_change} m/s");
    // ... and the velocity axes start from the action's set-points (hand y 0.01 m/s).
    assert_eq!(resumed.body_twist_in_hand[1], 0.01);
}

#[test]
fn a_zero_grace_and_ramp_time_out_at_once() {
    let mut setup = setup();
    setup.executor.hold_grace_s = 0.0;
    setup.executor.hold_force_ramp_s = 0.0;
    let mut rig = Rig::armed(&setup);
    rig.send_action(pushing_action());
    for _ in 0..4 {
        rig.tick();
    }
    let out = rig.tick();
    assert_eq!(out.new_fault, Some(FaultCode::HoldTimeout));
    assert_eq!(kind(&out), CommandKind::Hold);
}

#[test]
fn nan_and_malformed_actions_are_rejected_counted_and_never_move() {
    let mut rig = Rig::armed(&setup());
    let mut nan = velocity_action();
    nan.w_av[0] = f64::NAN;
    rig.send_action(nan);
    let (arm, ft) = rig.next_inputs();
    let out = rig.tick_with(arm, Some(ft));
    assert_eq!(out.status.state, ExecutorState::Holding);
    assert_eq!(out.status.hold_reason, Some(HoldReason::ActionRejected));
    assert_eq!(out.status.rejected_action_count, 1);
    assert_eq!(out.status.action_seq, 0);
    assert_holds_at(&out, &arm);

    // The same sample again is not counted twice.
    let out = rig.tick();
    assert_eq!(out.status.rejected_action_count, 1);

    // A valid action runs; then a malformed one (n_af = 3) blocks it: the previous one is not
    // used.
    let mut good = velocity_action();
    good.seq = 2;
    rig.send_action(good);
    assert_eq!(rig.tick().status.state, ExecutorState::Running);
    let mut malformed = velocity_action();
    malformed.seq = 3;
    malformed.n_af = 3;
    malformed.n_av = 0;
    rig.send_action(malformed);
    let (arm, ft) = rig.next_inputs();
    let out = rig.tick_with(arm, Some(ft));
    assert_eq!(out.status.hold_reason, Some(HoldReason::ActionRejected));
    assert_eq!(out.status.rejected_action_count, 2);
    assert_holds_at(&out, &arm);
}

#[test]
fn no_action_ever_freezes_at_the_measured_pose() {
    let mut rig = Rig::armed(&setup());
    let (arm, ft) = rig.next_inputs();
    let out = rig.tick_with(arm, Some(ft));
    assert_eq!(out.status.hold_reason, Some(HoldReason::NoAction));
    assert_holds_at(&out, &arm);
}

/// Runs one good tick, then one with `spoil` applied to the inputs, and returns the second.
fn fault_after(
    setup: &sg_config::RobotSetup,
    spoil: impl FnOnce(&mut ArmState, &mut Option<sg_msgs::FtSample>, u64),
) -> (Rig, TickOutput) {
    let mut rig = Rig::armed(setup);
    let mut a = velocity_action();
    a.valid_for_ns = 1_000_000_000;
    rig.send_action(a);
    assert_eq!(rig.tick().status.state, ExecutorState::Running);
    let (mut arm, ft) = rig.next_inputs();
    let mut ft = Some(ft);
    spoil(&mut arm, &mut ft, rig.clock.now_ns());
    let out = rig.tick_with(arm, ft);
    (rig, out)
}

#[test]
fn stale_ft_latches_a_fault_until_re_armed() {
    let setup = setup();
    // Exactly 3 periods old: fresh enough.
    let (_, out) = fault_after(&setup, |_, ft, now| {
        ft.as_mut().expect("ft").stamp_ns = now - 3 * PERIOD_NS;
    });
    assert_eq!(out.status.state, ExecutorState::Running);
    // One nanosecond more: stale.
    let (mut rig, out) = fault_after(&setup, |arm, ft, now| {
        let _ = arm;
        ft.as_mut().expect("ft").stamp_ns = now - 3 * PERIOD_NS - 1;
    });
    assert_eq!(out.status.state, ExecutorState::Fault);
    assert_eq!(out.status.fault, Some(FaultCode::StaleFtSample));
    assert_eq!(out.new_fault, Some(FaultCode::StaleFtSample));
    assert_eq!(out.status.hold_reason, None);
    // Fresh inputs again: still faulted, holding at the measured pose.
    for _ in 0..5 {
        let (arm, ft) = rig.next_inputs();
        let out = rig.tick_with(arm, Some(ft));
        assert_eq!(out.status.fault, Some(FaultCode::StaleFtSample));
        assert_eq!(out.new_fault, None);
        assert_holds_at(&out, &arm);
    }
    assert!(rig.executor.arm());
    assert_eq!(rig.tick().status.state, ExecutorState::Running);
}

#[test]
fn a_missing_ft_sample_is_stale() {
    let (_, out) = fault_after(&setup(), |_, ft, _| *ft = None);
    assert_eq!(out.status.fault, Some(FaultCode::StaleFtSample));
}

#[test]
fn stale_arm_state_faults_at_the_configured_age() {
    // Default: 3 servo periods (6 ms).
    let (_, ok) = fault_after(&setup(), |arm, _, now| arm.stamp_ns = now - 6_000_000);
    assert_eq!(ok.status.state, ExecutorState::Running);
    let (_, stale) = fault_after(&setup(), |arm, _, now| arm.stamp_ns = now - 6_000_001);
    assert_eq!(stale.status.fault, Some(FaultCode::StaleArmState));
    // Configured: 10 ms.
    let mut setup = setup();
    setup.timeouts.max_state_age_s = Some(0.010);
    let (_, ok) = fault_after(&setup, |arm, _, now| arm.stamp_ns = now - 10_000_000);
    assert_eq!(ok.status.state, ExecutorState::Running);
    let (_, stale) = fault_after(&setup, |arm, _, now| arm.stamp_ns = now - 10_000_001);
    assert_eq!(stale.status.fault, Some(FaultCode::StaleArmState));
    assert_holds_at(&stale, &arm_state_of(&stale));
}

/// The arm state a Hold output answered (its pose is the command's).
fn arm_state_of(out: &TickOutput) -> ArmState {
    let c = out.command.expect("a command");
    let mut arm = arm_state(c.answers_state_seq, 0);
    arm.position_m_in_base = c.target_position_m_in_base;
    arm.orientation_wxyz_in_base = c.target_orientation_wxyz_in_base;
    arm
}

#[test]
fn a_wrench_over_its_limit_latches_until_re_armed() {
    let setup = setup(); // 40 N, 2 N·m per axis
    let (_, at_limit) = fault_after(&setup, |_, ft, _| {
        let ft = ft.as_mut().expect("ft");
        ft.force_n_in_tool = [40.0, -40.0, 40.0];
        ft.torque_n_m_in_tool = [-2.0, 2.0, 2.0];
    });
    assert_ne!(at_limit.status.state, ExecutorState::Fault);
    let (mut rig, over) = fault_after(&setup, |_, ft, _| {
        ft.as_mut().expect("ft").force_n_in_tool[2] = -40.001;
    });
    assert_eq!(over.status.fault, Some(FaultCode::WrenchLimit));
    let out = rig.tick();
    assert_eq!(out.status.fault, Some(FaultCode::WrenchLimit));
    let (_, torque) = fault_after(&setup, |_, ft, _| {
        ft.as_mut().expect("ft").torque_n_m_in_tool[0] = 2.5;
    });
    assert_eq!(torque.status.fault, Some(FaultCode::WrenchLimit));
    rig.executor.disarm();
    let out = rig.tick();
    assert_eq!(out.status.state, ExecutorState::Idle);
    assert_eq!(out.status.fault, None);
    assert_eq!(kind(&out), CommandKind::Hold);
    rig.executor.arm();
    assert_eq!(rig.tick().status.state, ExecutorState::Running);
}

/// Spoils one tick's inputs.
type Spoil = fn(&mut ArmState, &mut Option<sg_msgs::FtSample>, u64);

#[test]
fn input_faults_name_their_cause() {
    let setup = setup();
    let cases: [(FaultCode, Spoil); 7] = [
        (FaultCode::InvalidArmState, |arm, _, _| {
            arm.position_m_in_base[0] = f64::NAN
        }),
        (FaultCode::InvalidFtSample, |_, ft, _| {
            ft.as_mut().expect("ft").force_n_in_tool[1] = f64::INFINITY
        }),
        (FaultCode::FtSensorStatus, |_, ft, _| {
            ft.as_mut().expect("ft").status = FtStatus::Saturated.as_u8()
        }),
        (FaultCode::DriverFault, |arm, _, _| {
            arm.status = DriverStatus::ProtectiveStop.as_u8()
        }),
        (FaultCode::DriverFault, |arm, _, _| {
            arm.status = DriverStatus::EmergencyStop.as_u8()
        }),
        (FaultCode::SequenceRegression, |arm, _, _| arm.seq = 0),
        (FaultCode::Workspace, |arm, _, _| {
            arm.position_m_in_base[1] = 0.06 // box y is ±0.05
        }),
    ];
    for (code, spoil) in cases {
        let (_, out) = fault_after(&setup, spoil);
        assert_eq!(out.status.fault, Some(code));
        out.command.expect("a command").validate().expect("valid");
        assert_eq!(kind(&out), CommandKind::Hold);
    }
}

#[test]
fn an_invalid_arm_state_holds_at_the_last_valid_pose() {
    let mut rig = Rig::armed(&setup());
    let (good, ft) = rig.next_inputs();
    rig.tick_with(good, Some(ft));
    let (mut bad, ft) = rig.next_inputs();
    bad.orientation_wxyz_in_base = [f64::NAN; 4];
    let out = rig.tick_with(bad, Some(ft));
    assert_eq!(out.status.fault, Some(FaultCode::InvalidArmState));
    let c = out.command.expect("a command");
    assert_eq!(c.answers_state_seq, bad.seq);
    assert_eq!(c.target_position_m_in_base, good.position_m_in_base);
    assert_eq!(
        c.target_orientation_wxyz_in_base,
        good.orientation_wxyz_in_base
    );
}

#[test]
fn no_valid_pose_ever_means_no_command() {
    let mut executor = HfvcExecutor::new(&setup()).expect("valid");
    executor.arm();
    let mut arm = arm_state(1, 0);
    arm.position_m_in_base = [f64::NAN; 3];
    let out = executor.tick(
        &TickInputs {
            arm,
            ft: Some(ft_sample(1, 0)),
            action: None,
        },
        0,
    );
    assert_eq!(out.command, None);
    assert_eq!(out.status.fault, Some(FaultCode::InvalidArmState));
}

#[test]
fn a_target_past_the_step_limit_faults_instead_of_moving() {
    let mut rig = Rig::armed(&setup());
    let mut fast = velocity_action();
    fast.w_av = [3.0, 0.0, 0.0]; // 6 mm per tick > 5 mm
    rig.send_action(fast);
    let (arm, ft) = rig.next_inputs();
    let out = rig.tick_with(arm, Some(ft));
    assert_eq!(out.status.fault, Some(FaultCode::IncrementLimit));
    assert_holds_at(&out, &arm);
    let mut spin = velocity_action();
    spin.seq = 2;
    spin.w_av = [0.0, 0.15 * 30.0, 0.0]; // ω = 30 rad/s: 0.06 rad per tick > 0.05
    let mut rig = Rig::armed(&setup());
    rig.send_action(spin);
    assert_eq!(rig.tick().status.fault, Some(FaultCode::IncrementLimit));
}

#[test]
fn a_target_outside_the_workspace_faults() {
    let mut rig = Rig::armed(&setup());
    // Box z max is 0.4 m: plane y 0.38 m is base z 0.4 m; move up the plane.
    rig.place_hand(&Pose2::new(0.0, Vector2::new(0.0, 0.38 - 1e-6)));
    let mut up = velocity_action();
    up.w_av = [1.0, 0.0, 0.0]; // 2 mm up
    rig.send_action(up);
    assert_eq!(rig.tick().status.fault, Some(FaultCode::Workspace));
}

#[test]
fn a_driver_that_is_idle_makes_the_executor_hold_without_a_fault() {
    let (mut rig, out) = fault_after(&setup(), |arm, _, _| {
        arm.status = DriverStatus::Idle.as_u8()
    });
    assert_eq!(out.status.state, ExecutorState::Holding);
    assert_eq!(out.status.hold_reason, Some(HoldReason::DriverIdle));
    assert_eq!(kind(&out), CommandKind::Hold);
    assert_eq!(rig.tick().status.state, ExecutorState::Running);
}

#[test]
fn idle_and_shutting_down_hold_at_the_measured_pose() {
    let mut rig = Rig::armed(&setup());
    rig.executor.disarm();
    rig.send_action(velocity_action());
    let (arm, ft) = rig.next_inputs();
    let out = rig.tick_with(arm, Some(ft));
    assert_eq!(out.status.state, ExecutorState::Idle);
    assert_holds_at(&out, &arm);
    rig.executor.arm();
    assert_eq!(rig.tick().status.state, ExecutorState::Running);
    rig.executor.begin_shutdown();
    let (arm, ft) = rig.next_inputs();
    let out = rig.tick_with(arm, Some(ft));
    assert_eq!(out.status.hold_reason, Some(HoldReason::ShuttingDown));
    assert_holds_at(&out, &arm);
    let stop = rig
        .executor
        .stop_command(arm.seq, 5)
        .expect("a pose is known");
    assert_eq!(stop.kind().expect("kind"), CommandKind::Stop);
    assert_eq!(stop.target_position_m_in_base, arm.position_m_in_base);
}

#[test]
fn the_out_of_plane_residual_captured_when_armed_is_held() {
    let plane = plane();
    let residual = |dz: f64, tilt: f64| {
        Isometry3::from_parts(
            nalgebra::Translation3::new(0.0, 0.0, dz),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt),
        )
    };
    let tool = |hand: &Pose2, r: &Isometry3<f64>| {
        sg_geometry::ToolPose::from_isometry(&plane.lift(hand, r))
    };
    let mut rig = Rig::armed(&setup());
    let hand = home_hand();
    let armed_with = residual(0.002, 0.01);
    rig.tool = tool(&hand, &armed_with);
    let mut a = velocity_action();
    a.w_av = [0.0; 3];
    a.valid_for_ns = 1_000_000_000;
    rig.send_action(a);
    // First armed tick: the target is the measured pose (zero twist), residual kept.
    let first = rig.tick().command.expect("command");
    let p = first.target_position_m_in_base;
    for (got, want) in p.iter().zip(rig.tool.position_m_in_base.iter()) {
        assert!((got - want).abs() < 1e-12);
    }
    // The tool drifts 1 mm further off the plane: the target pulls it back to the armed
    // residual (the out-of-plane axes are held), in-plane it stays put.
    rig.tool = tool(&hand, &residual(0.003, 0.01));
    let out = rig.tick();
    let target = out.command.expect("command").target_position_m_in_base;
    let expected = plane.lift(&hand, &armed_with).translation.vector;
    assert!((Vector3::from(target) - expected).norm() < 1e-12);
    assert_eq!(out.status.state, ExecutorState::Running);
}
