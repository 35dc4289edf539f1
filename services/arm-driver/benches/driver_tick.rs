//! The driver's work per controller cycle, without the sockets and IPC, criterion. Run with
//! `cargo bench -p sg-arm-driver --bench driver_tick`.
//!
//! - `driver/decode_state`: one RTDE output package payload → `RobotState`.
//! - `driver/arm_state`: `RobotState` → `ArmState` (rotation vector → quaternion, status).
//! - `driver/gate_servo`: one `ServoGate::tick` forwarding a fresh command (checks: validate,
//!   box, step and rotation against the measured pose).
//! - `driver/encode_registers`: `ServoRegisters` → the 60-byte input package.
//! - `driver/cycle`: the four together, what the loop does between receive and send.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use sg_arm_driver::service::{arm_state, driver_status};
use sg_arm_driver::servo_gate::{GateLimits, GateState, MeasuredPose, ServoGate};
use sg_arm_driver::ur::rtde::{RobotState, ServoRegisters};
use sg_msgs::{ArmCommand, CommandKind};

const RECIPE: u8 = 1;

/// The limits of the shipped `config/ur5e-mini40.toml` (5 mm / 0.05 rad, its workspace box,
/// 20 ms command timeout).
fn limits() -> GateLimits {
    let path = sg_test_kit::config_path("ur5e-mini40.toml");
    GateLimits::of_setup(&sg_config::load_robot_setup(path).expect("the shipped setup loads"))
}

fn robot() -> RobotState {
    RobotState {
        timestamp_s: 12.5,
        actual_tcp_pose: [0.5, 0.0, 0.12, std::f64::consts::FRAC_PI_2, 0.0, 0.0],
        actual_tcp_speed: [0.01, 0.0, 0.0, 0.0, 0.0, 0.1],
        robot_mode: 7,
        safety_mode: 1,
        runtime_state: 2,
        script_state: 2,
        script_counter: 41,
    }
}

/// The output package payload of `robot()`, big-endian in recipe order.
fn payload(r: &RobotState) -> Vec<u8> {
    let mut p = vec![RECIPE];
    p.extend_from_slice(&r.timestamp_s.to_be_bytes());
    for v in r.actual_tcp_pose.iter().chain(&r.actual_tcp_speed) {
        p.extend_from_slice(&v.to_be_bytes());
    }
    for v in [r.robot_mode, r.safety_mode] {
        p.extend_from_slice(&v.to_be_bytes());
    }
    p.extend_from_slice(&r.runtime_state.to_be_bytes());
    for v in [r.script_state, r.script_counter] {
        p.extend_from_slice(&v.to_be_bytes());
    }
    p
}

fn command(seq: u64, measured: &MeasuredPose) -> ArmCommand {
    let q = measured.orientation.quaternion();
    let p = measured.position_m;
    ArmCommand {
        seq,
        stamp_ns: seq * 2_000_000,
        answers_state_seq: seq,
        target_position_m_in_base: [p[0] + 1e-4, p[1], p[2]],
        target_orientation_wxyz_in_base: [q.w, q.i, q.j, q.k],
        kind: CommandKind::Servo.as_u8(),
    }
}

fn bench(c: &mut Criterion) {
    let r = robot();
    let bytes = payload(&r);
    assert_eq!(RobotState::decode(&bytes, RECIPE).expect("decodes"), r);
    let measured = MeasuredPose::from_pose_vector(&r.actual_tcp_pose);
    let mut g = c.benchmark_group("driver");
    g.bench_function("decode_state", |b| {
        b.iter(|| RobotState::decode(black_box(&bytes), RECIPE))
    });
    g.bench_function("arm_state", |b| {
        b.iter(|| {
            let status = driver_status(black_box(&r), &GateState::Servoing);
            arm_state(black_box(&r), status, 7, 1_000)
        })
    });
    let mut gate = ServoGate::new(limits());
    let mut seq = 0u64;
    g.bench_function("gate_servo", |b| {
        b.iter(|| {
            seq += 1;
            let c = command(seq, &measured);
            gate.tick(black_box(&measured), true, Some(&c), seq * 2_000_000)
        })
    });
    let mut out = Vec::with_capacity(64);
    let registers = ServoRegisters {
        mode: 1,
        counter: 42,
        target_pose: r.actual_tcp_pose,
    };
    g.bench_function("encode_registers", |b| {
        b.iter(|| {
            out.clear();
            black_box(&registers).encode_into(RECIPE, &mut out);
            out.len()
        })
    });
    let mut gate = ServoGate::new(limits());
    let mut seq = 0u64;
    g.bench_function("cycle", |b| {
        b.iter(|| {
            seq += 1;
            let robot = RobotState::decode(black_box(&bytes), RECIPE).expect("decodes");
            let measured = MeasuredPose::from_pose_vector(&robot.actual_tcp_pose);
            let state = arm_state(&robot, driver_status(&robot, gate.state()), seq, seq);
            let c = command(seq, &measured);
            let o = gate.tick(&measured, true, Some(&c), seq * 2_000_000);
            out.clear();
            ServoRegisters {
                mode: 1,
                counter: seq as i32,
                target_pose: o.target_pose,
            }
            .encode_into(RECIPE, &mut out);
            (state.seq, out.len())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
