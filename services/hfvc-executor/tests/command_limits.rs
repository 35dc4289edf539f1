//! Property: whatever the action, wrench, pose and gains, every command the executor emits
//! validates and stays within the step limits of the measured pose (ARCHITECTURE §4: "command
//! increment within 5 mm / 0.05 rad"), and the status codes agree with the state.

mod common;

use common::*;
use nalgebra::{Rotation3, Translation3};
use proptest::prelude::*;
use sg_geometry::{Isometry3, Pose2, ToolPose, UnitQuaternion, Vector2, Vector3};
use sg_hfvc_executor::{HfvcExecutor, TickInputs};
use sg_msgs::{ArmState, CommandKind, ExecutorState, HfvcAction};

#[derive(Debug, Clone)]
struct Gains {
    translation: [f64; 5],
    rotation: [f64; 5],
}

fn gains() -> impl Strategy<Value = Gains> {
    (
        (
            0.05f64..20.0,
            1.0f64..1000.0,
            0.0f64..2000.0,
            0.0f64..50.0,
            0.0f64..20.0,
        ),
        (
            1e-5f64..0.1,
            0.01f64..5.0,
            0.0f64..10.0,
            0.0f64..50.0,
            0.0f64..2.0,
        ),
    )
        .prop_map(|(t, r)| Gains {
            translation: [t.0, t.1, t.2, t.3, t.4],
            rotation: [r.0, r.1, r.2, r.3, r.4],
        })
}

/// A valid action (orthonormal `R_a`, maybe a reflection) or, one time in eight, a NaN one.
fn action() -> impl Strategy<Value = HfvcAction> {
    (
        (-3.2f64..3.2, -3.2f64..3.2, -3.2f64..3.2, any::<bool>()),
        1u8..=2,
        prop::array::uniform3(0.0f64..4.0),
        prop::array::uniform3(-60.0f64..60.0),
        0.01f64..0.5,
        1_000_000u64..50_000_000,
        0u8..8,
    )
        .prop_map(
            |((a, b, c, reflect), n_af, w, eta, l, valid_for, corrupt)| {
                let r = Rotation3::from_euler_angles(a, b, c);
                let m = r.matrix();
                let sign = if reflect { -1.0 } else { 1.0 };
                let rows = [
                    [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                    [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
                    [sign * m[(2, 0)], sign * m[(2, 1)], sign * m[(2, 2)]],
                ];
                let n_av = usize::from(3 - n_af);
                let mut w_av = [0.0; 3];
                w_av[..n_av].copy_from_slice(&w[..n_av]);
                let mut eta_af = [0.0; 3];
                eta_af[..usize::from(n_af)].copy_from_slice(&eta[..usize::from(n_af)]);
                let mut action = action_with(rows, n_af, w_av, eta_af);
                action.characteristic_length_m = l;
                action.valid_for_ns = valid_for;
                if corrupt == 0 {
                    action.eta_af[0] = f64::NAN;
                }
                action
            },
        )
}

#[derive(Debug, Clone)]
struct Tick {
    hand: (f64, f64, f64),
    force: [f64; 3],
    torque: [f64; 3],
    new_action: Option<HfvcAction>,
    nan_pose: bool,
    rearm: bool,
}

fn tick() -> impl Strategy<Value = Tick> {
    (
        (-0.35f64..0.35, -0.05f64..0.45, -3.2f64..3.2),
        prop::array::uniform3(-1.0f64..1.0),
        prop::array::uniform3(-1.0f64..1.0),
        prop::bool::weighted(0.1),
        prop::option::weighted(0.2, action()),
        prop::bool::weighted(0.05),
        prop::bool::weighted(0.2),
    )
        .prop_map(
            |(hand, force, torque, overload, new_action, nan_pose, rearm)| {
                // Mostly within the 40 N / 2 N·m limits, one tick in ten up to 1.5 times over.
                let scale = if overload { 1.5 } else { 0.99 };
                Tick {
                    hand,
                    force: force.map(|f| f * 40.0 * scale),
                    torque: torque.map(|t| t * 2.0 * scale),
                    new_action,
                    nan_pose,
                    rearm,
                }
            },
        )
}

fn increment(a: &ToolPose, b: &ToolPose) -> (f64, f64) {
    let (a, b) = (a.to_isometry(), b.to_isometry());
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn every_command_validates_and_stays_within_the_step_limits(
        g in gains(),
        first in action(),
        residual in (-0.004f64..0.004, -0.05f64..0.05),
        small_hand_steps in any::<bool>(),
        ticks in prop::collection::vec(tick(), 1..40),
    ) {
        let mut setup = setup();
        let t = &mut setup.executor.force.translation;
        [t.inertia_kg, t.damping_n_s_per_m, t.stiffness_n_per_m, t.integral_gain_per_s,
            t.integral_limit_n] = g.translation;
        let r = &mut setup.executor.force.rotation;
        [r.inertia_kg_m2, r.damping_n_m_s_per_rad, r.stiffness_n_m_per_rad,
            r.integral_gain_per_s, r.integral_limit_n_m] = g.rotation;
        let limits = setup.limits.clone();
        let plane = plane();
        let hand_from_tool = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, residual.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), residual.1),
        );

        let mut executor = HfvcExecutor::new(&setup).expect("valid setup");
        executor.arm();
        let mut action = first;
        action.stamp_ns = START_NS;
        let mut last_valid: Option<ToolPose> = None;
        for (k, tk) in ticks.iter().enumerate() {
            let k = k as u64 + 1;
            let now = START_NS + k * PERIOD_NS;
            if let Some(a) = tk.new_action {
                action = a;
                action.seq = k + 1;
                action.stamp_ns = now;
            }
            if tk.rearm {
                executor.arm();
            }
            // Either a random pose every tick or a slow walk near home.
            let hand = if small_hand_steps {
                let s = k as f64 * 1e-4;
                Pose2::new(tk.hand.2 * 0.01, Vector2::new(tk.hand.0 * 0.01 + s, 0.1 + s))
            } else {
                Pose2::new(tk.hand.2, Vector2::new(tk.hand.0, tk.hand.1))
            };
            let pose = ToolPose::from_isometry(&plane.lift(&hand, &hand_from_tool));
            let mut arm: ArmState = arm_state_at(&pose, k, now);
            if tk.nan_pose && k > 1 {
                arm.position_m_in_base[2] = f64::NAN;
            } else {
                last_valid = Some(pose);
            }
            let mut ft = ft_sample(k, now);
            ft.force_n_in_tool = tk.force;
            ft.torque_n_m_in_tool = tk.torque;
            let out = executor.tick(&TickInputs { arm, ft: Some(ft), action: Some(action) }, now);

            let command = out.command.expect("a valid pose was seen");
            prop_assert!(command.validate().is_ok(), "tick {}: {:?}", k, command);
            prop_assert_eq!(command.answers_state_seq, k);
            let target = ToolPose {
                position_m_in_base: command.target_position_m_in_base,
                orientation_wxyz_in_base: command.target_orientation_wxyz_in_base,
            };
            let reference = last_valid.expect("tick 1 is valid");
            let (dp, dr) = increment(&reference, &target);
            prop_assert!(dp <= limits.max_translation_step_m * (1.0 + 1e-12),
                "tick {}: {} m", k, dp);
            prop_assert!(dr <= limits.max_rotation_step_rad + 1e-9, "tick {}: {} rad", k, dr);

            let s = out.status;
            prop_assert_eq!(s.fault.is_some(), s.state == ExecutorState::Fault);
            prop_assert_eq!(s.hold_reason.is_some(), s.state == ExecutorState::Holding);
            prop_assert_eq!(s.fault_reaction.is_some(), s.state == ExecutorState::Fault);
            if command.kind().expect("kind") == CommandKind::Servo {
                // The law (running or holding), or a relief of a wrench over its limit.
                prop_assert!(
                    matches!(s.state, ExecutorState::Running | ExecutorState::Holding)
                        || s.fault_reaction == Some(sg_msgs::FaultReaction::Relieve)
                );
                // A servo target is inside the workspace box.
                for i in 0..3 {
                    prop_assert!(target.position_m_in_base[i] >= limits.workspace_min_in_base_m[i]);
                    prop_assert!(target.position_m_in_base[i] <= limits.workspace_max_in_base_m[i]);
                }
            } else {
                prop_assert_eq!(dp, 0.0);
            }
        }
    }
}
