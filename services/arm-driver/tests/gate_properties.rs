//! Property test of the servo gate: whatever a misbehaving process sends (NaN, infinities,
//! non-unit quaternions, unknown kinds, wild targets, repeated and shuffled sequence numbers,
//! clocks that jump), every set-point the gate lets the program servo to lies inside the
//! workspace box and within one step of the measured pose, and it never panics.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;
use sg_arm_driver::servo_gate::{GateLimits, MeasuredPose, OutputMode, ServoGate};
use sg_msgs::ArmCommand;

/// The limits of the shipped `config/ur5e-mini40.toml` (5 mm / 0.05 rad, its workspace box,
/// 20 ms command timeout).
fn limits() -> GateLimits {
    let path = sg_test_kit::config_path("ur5e-mini40.toml");
    GateLimits::of_setup(&sg_config::load_robot_setup(path).expect("the shipped setup loads"))
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -1.0..1.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-0.0),
    ]
}

/// A command near the measured pose most of the time (up to 7 mm and 0.07 rad away, so some
/// break the step limit), garbage otherwise; kinds 1-3 mostly, anything sometimes.
fn command() -> impl Strategy<Value = (u64, i64, [f64; 3], [f64; 4], u8, bool)> {
    let finite = || -1.0..1.0f64;
    (
        0u64..200,
        prop_oneof![9 => 0i64..3_000_000, 1 => -5_000_000i64..30_000_000],
        prop_oneof![
            4 => [finite(), finite(), finite()],
            1 => [any_f64(), any_f64(), any_f64()],
        ],
        prop_oneof![
            4 => [finite(), finite(), finite(), finite()],
            1 => [any_f64(), any_f64(), any_f64(), any_f64()],
        ],
        prop_oneof![9 => 1u8..3, 1 => 0u8..6],
        prop::bool::weighted(0.95),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn servo_set_points_stay_in_the_box_and_within_one_step(
        ticks in proptest::collection::vec((command(), prop::bool::weighted(0.9), [-0.002..0.002f64, -0.002..0.002f64, -0.002..0.002f64]), 1..60)
    ) {
        let limits = limits();
        let mut gate = ServoGate::new(limits.clone());
        let mut measured = MeasuredPose::from_pose_vector(&[0.5, 0.0, 0.15, std::f64::consts::FRAC_PI_2, 0.0, 0.0]);
        let mut now_ns = 1_000_000_000u64;
        // A valid first command: every case checks at least one set-point.
        let first = ArmCommand {
            seq: 1_000,
            stamp_ns: now_ns,
            answers_state_seq: 1,
            target_position_m_in_base: measured.position_m,
            target_orientation_wxyz_in_base: {
                let q = measured.orientation.quaternion();
                [q.w, q.i, q.j, q.k]
            },
            kind: sg_msgs::CommandKind::Servo.as_u8(),
        };
        let out = gate.tick(&measured, true, Some(&first), now_ns);
        prop_assert!(out.mode == OutputMode::Servo && out.new_set_point);
        let mut set_points = 1u32;
        for ((seq, stamp_offset, dp, dq, kind, near), robot_ready, drift) in ticks {
            now_ns += 2_000_000;
            // The arm drifts a little each tick (it follows the last set-point, roughly).
            for (p, d) in measured.position_m.iter_mut().zip(drift) {
                *p += d;
            }
            let (position, orientation) = if near {
                // Within a few mm and a few hundredths of a radian: some over the limit.
                let p = [
                    measured.position_m[0] + dp[0] * 0.0033,
                    measured.position_m[1] + dp[1] * 0.0033,
                    measured.position_m[2] + dp[2] * 0.0033,
                ];
                let turn = UnitQuaternion::from_scaled_axis(Vector3::new(dq[0], dq[1], dq[2]) * 0.03);
                let t = if turn.quaternion().coords.iter().all(|c| c.is_finite()) {
                    (measured.orientation * turn).into_inner()
                } else {
                    Quaternion::new(dq[0], dq[1], dq[2], dq[3])
                };
                (p, [t.w, t.i, t.j, t.k])
            } else {
                (dp, dq)
            };
            let command = ArmCommand {
                seq,
                stamp_ns: now_ns.saturating_add_signed(-stamp_offset),
                answers_state_seq: seq,
                target_position_m_in_base: position,
                target_orientation_wxyz_in_base: orientation,
                kind,
            };
            let before = measured;
            let out = gate.tick(&before, robot_ready, Some(&command), now_ns);
            if out.mode == OutputMode::Servo && out.new_set_point {
                set_points += 1;
                let target = MeasuredPose::from_pose_vector(&out.target_pose);
                for i in 0..3 {
                    prop_assert!(target.position_m[i] >= limits.workspace_min_in_base_m[i]);
                    prop_assert!(target.position_m[i] <= limits.workspace_max_in_base_m[i]);
                }
                let step = (Vector3::from(target.position_m) - Vector3::from(before.position_m)).norm();
                prop_assert!(step <= limits.max_translation_step_m + 1e-12, "step {step}");
                let turn = before.orientation.angle_to(&target.orientation);
                prop_assert!(turn <= limits.max_rotation_step_rad + 1e-9, "turn {turn}");
                prop_assert!(out.target_pose.iter().all(|v| v.is_finite()));
                prop_assert!(robot_ready, "never a new set-point for a robot that is not ready");
            }
        }
        prop_assert!(set_points >= 1);
    }
}
