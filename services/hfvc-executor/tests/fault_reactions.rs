//! Fault reactions that leave the arm safer (ARCHITECTURE.md, "Falling behind without falling over"): a wrench over
//! its limit is relieved, never held while pressing; transient input gaps hold and resume when
//! the setup allows it; every fault occurrence is counted; actions stamped in the future or
//! asking for more force than the limits allow are rejected.
//!
//! The plant of the relief tests is an ideal position-controlled arm (the measured pose is the
//! last command's target) whose hand presses on a stiff wall: the force the robot applies is
//! `k · (y − y_wall)` along +y once the hand is past the wall, as the simulator's fingertip
//! spring (10 kN/m) gives it.

mod common;

use common::*;
use sg_geometry::ToolPose;
use sg_hfvc_executor::TickOutput;
use sg_ipc::Clock;
use sg_msgs::{CommandKind, ExecutorState, FaultCode, FaultReaction, HoldReason};

/// Wall stiffness (N/m), the simulator's fingertip spring.
const WALL_N_PER_M: f64 = 10_000.0;

/// The rig's hand pressing up into a wall at `y_wall` (plane y, m).
struct Wall {
    y_wall: f64,
}

impl Wall {
    /// The force the robot applies on the wall at hand height `y` (N, along +y).
    fn force(&self, y: f64) -> f64 {
        (WALL_N_PER_M * (y - self.y_wall)).max(0.0)
    }

    /// One tick of the plant: FT from the current pose, tick, the arm goes to the target.
    fn tick(&self, rig: &mut Rig) -> (TickOutput, f64) {
        let y = hand_y(&rig.tool);
        let force = self.force(y);
        rig.ft.force_n_in_tool = [0.0, force, 0.0];
        let out = rig.tick();
        if let Some(command) = out.command {
            rig.tool = ToolPose {
                position_m_in_base: command.target_position_m_in_base,
                orientation_wxyz_in_base: command.target_orientation_wxyz_in_base,
            };
        }
        (out, force)
    }
}

/// Hand height in the plane (plane y = base z - 0.02 in the test setup).
fn hand_y(tool: &ToolPose) -> f64 {
    tool.position_m_in_base[2] - 0.02
}

#[test]
fn a_wrench_over_the_limit_is_relieved_then_the_position_is_held() {
    let setup = setup(); // 40 N limit, relief 0.05 m/s, released below 20 N
    let mut rig = Rig::armed(&setup);
    let wall = Wall { y_wall: 0.1 };
    // Hand y is a velocity axis at 0.01 m/s: it drives into the wall without limit, as a
    // velocity-controlled direction blocked by the environment does.
    let mut push = velocity_action();
    push.valid_for_ns = 60_000_000_000;
    rig.send_action(push);
    let mut fault_tick = None;
    let mut forces = Vec::new();
    for k in 0..400 {
        let (out, force) = wall.tick(&mut rig);
        forces.push(force);
        if out.new_fault.is_some() {
            assert_eq!(out.new_fault, Some(FaultCode::WrenchLimit));
            fault_tick = Some(k);
            break;
        }
        assert_eq!(out.status.state, ExecutorState::Running, "tick {k}");
    }
    let fault_tick = fault_tick.expect("the push reaches the limit");
    assert!(forces[fault_tick] > 40.0, "{}", forces[fault_tick]);

    // The reaction: relieve (Servo away from the wall) ...
    let mut reactions = Vec::new();
    for _ in 0..100 {
        let (out, force) = wall.tick(&mut rig);
        assert_eq!(out.status.state, ExecutorState::Fault);
        assert_eq!(out.status.fault, Some(FaultCode::WrenchLimit));
        reactions.push((out.status.fault_reaction.expect("a reaction"), force, out));
    }
    assert_eq!(reactions[0].0, FaultReaction::Relieve);
    assert_eq!(
        reactions[0]
            .2
            .command
            .expect("command")
            .kind()
            .expect("kind"),
        CommandKind::Servo
    );
    // ... below the limit within 50 ms (25 ticks) of the fault and ever after ...
    assert!(
        reactions[..25].iter().any(|(_, f, _)| *f < 40.0),
        "{:?}",
        reactions.iter().map(|r| r.1).collect::<Vec<_>>()
    );
    let first_below = reactions
        .iter()
        .position(|(_, f, _)| *f < 40.0)
        .expect("below");
    assert!(reactions[first_below..].iter().all(|(_, f, _)| *f < 40.0));
    // ... at no more than the relief speed (0.05 m/s = 0.1 mm per tick = 1 N per tick) ...
    for pair in reactions.windows(2) {
        assert!(
            pair[0].1 - pair[1].1 <= 1.0 + 1e-9,
            "{} -> {}",
            pair[0].1,
            pair[1].1
        );
    }
    // ... until well below the limit (release below 50 %: 20 N), then holding position.
    let released = reactions
        .iter()
        .position(|(r, _, _)| *r == FaultReaction::HoldPosition)
        .expect("released");
    assert!(
        reactions[released].1 <= 20.0 + 1e-9,
        "{}",
        reactions[released].1
    );
    assert!(reactions[released - 1].1 > 20.0 - 1.0);
    for (reaction, force, out) in &reactions[released..] {
        assert_eq!(*reaction, FaultReaction::HoldPosition);
        assert!(*force <= 20.0 + 1e-9);
        assert_eq!(
            out.command.expect("cmd").kind().expect("kind"),
            CommandKind::Hold
        );
    }
}

#[test]
fn holding_position_while_pressing_is_never_the_reaction_to_a_wrench_fault() {
    // A force that comes back over the limit while the fault is latched is relieved again.
    let setup = setup();
    let mut rig = Rig::armed(&setup);
    rig.ft.force_n_in_tool = [0.0, 45.0, 0.0];
    let out = rig.tick();
    assert_eq!(out.new_fault, Some(FaultCode::WrenchLimit));
    assert_eq!(out.status.fault_reaction, Some(FaultReaction::Relieve));
    let command = out.command.expect("command");
    assert_eq!(command.kind().expect("kind"), CommandKind::Servo);
    // Away from the force: down (base z) by 0.05 m/s · 2 ms.
    let dz = command.target_position_m_in_base[2] - rig.tool.position_m_in_base[2];
    assert!((dz + 1e-4).abs() < 1e-12, "{dz}");
    rig.ft.force_n_in_tool = [0.0, 10.0, 0.0];
    assert_eq!(
        rig.tick().status.fault_reaction,
        Some(FaultReaction::HoldPosition)
    );
    rig.ft.force_n_in_tool = [0.0, 30.0, 0.0];
    assert_eq!(
        rig.tick().status.fault_reaction,
        Some(FaultReaction::HoldPosition),
        "within the limit: no new relief"
    );
    rig.ft.force_n_in_tool = [0.0, 41.0, 0.0];
    assert_eq!(
        rig.tick().status.fault_reaction,
        Some(FaultReaction::Relieve)
    );
    // Without a trustworthy FT sample nothing is relieved: the arm holds position.
    let (arm, mut ft) = rig.next_inputs();
    ft.force_n_in_tool = [0.0, f64::NAN, 0.0];
    let out = rig.tick_with(arm, Some(ft));
    assert_eq!(
        out.command.expect("cmd").kind().expect("kind"),
        CommandKind::Hold
    );
    assert_eq!(
        out.command.expect("cmd").target_position_m_in_base,
        arm.position_m_in_base
    );
}

#[test]
fn every_fault_occurrence_is_counted_per_code() {
    let setup = setup();
    let mut rig = Rig::armed(&setup);
    for _ in 0..2 {
        rig.ft.force_n_in_tool = [0.0, 45.0, 0.0];
        assert_eq!(rig.tick().new_fault, Some(FaultCode::WrenchLimit));
        rig.ft.force_n_in_tool = [0.0; 3];
        rig.tick();
        rig.executor.arm();
    }
    let (arm, ft) = rig.next_inputs();
    let out = rig.tick_with(
        arm,
        Some(ft).map(|mut f| {
            f.stamp_ns -= 50_000_000;
            f
        }),
    );
    assert_eq!(out.new_fault, Some(FaultCode::StaleFtSample));
    let counts = out.status.fault_counts;
    assert_eq!(counts[FaultCode::WrenchLimit.as_u8() as usize], 2);
    assert_eq!(counts[FaultCode::StaleFtSample.as_u8() as usize], 1);
    assert_eq!(counts.iter().sum::<u32>(), 3);
}

#[test]
fn a_short_input_gap_holds_and_resumes_when_the_setup_allows_it() {
    let mut setup = setup();
    setup.timeouts.input_gap_hold_s = Some(0.1);
    let mut rig = Rig::armed(&setup);
    let mut action = velocity_action();
    action.valid_for_ns = 60_000_000_000;
    rig.send_action(action);
    assert_eq!(rig.tick().status.state, ExecutorState::Running);
    // A state 30 ms old (the process was descheduled): hold position, no fault.
    let (mut arm, ft) = rig.next_inputs();
    arm.stamp_ns -= 30_000_000;
    let out = rig.tick_with(arm, Some(ft));
    assert_eq!(out.status.state, ExecutorState::Holding);
    assert_eq!(out.status.hold_reason, Some(HoldReason::InputGap));
    assert_eq!(out.new_fault, None);
    assert_eq!(
        out.command.expect("cmd").kind().expect("kind"),
        CommandKind::Hold
    );
    // Fresh again: running again, by itself.
    assert_eq!(rig.tick().status.state, ExecutorState::Running);
    // A gap beyond the bound latches the fault.
    let (arm, mut ft) = rig.next_inputs();
    ft.stamp_ns -= 100_000_001;
    assert_eq!(
        rig.tick_with(arm, Some(ft)).new_fault,
        Some(FaultCode::StaleFtSample)
    );
}

#[test]
fn without_a_gap_bound_a_stale_input_faults_at_once() {
    let setup = setup(); // the robot's strict default
    assert_eq!(setup.timeouts.input_gap_hold_s, None);
    let mut rig = Rig::armed(&setup);
    rig.send_action(velocity_action());
    rig.tick();
    let (mut arm, ft) = rig.next_inputs();
    arm.stamp_ns -= 6_000_001;
    assert_eq!(
        rig.tick_with(arm, Some(ft)).new_fault,
        Some(FaultCode::StaleArmState)
    );
}

#[test]
fn actions_from_the_future_or_beyond_the_force_limit_are_rejected_and_never_run() {
    let setup = setup();
    let mut rig = Rig::armed(&setup);
    // Stamped an hour ahead with a 10 ms horizon.
    let mut future = velocity_action();
    future.stamp_ns = rig.clock.now_ns() + 3_600_000_000_000;
    future.valid_for_ns = 10_000_000;
    rig.action = Some(future);
    for _ in 0..10 {
        let out = rig.tick();
        assert_eq!(out.status.hold_reason, Some(HoldReason::ActionRejected));
        assert_eq!(out.status.rejected_action_count, 1);
    }
    // Pushing 100 N against a 40 N limit.
    let mut hard = velocity_action();
    hard.seq = 2;
    hard.eta_af = [-100.0, 0.0, 0.0];
    rig.send_action(hard);
    let out = rig.tick();
    assert_eq!(out.status.hold_reason, Some(HoldReason::ActionRejected));
    assert_eq!(out.status.rejected_action_count, 2);
    assert_eq!(
        out.command.expect("cmd").kind().expect("kind"),
        CommandKind::Hold
    );
    // A sane action runs.
    let mut good = velocity_action();
    good.seq = 3;
    rig.send_action(good);
    assert_eq!(rig.tick().status.state, ExecutorState::Running);
}
