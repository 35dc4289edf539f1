//! The HFVC law through the executor (ARCHITECTURE §4, RUNTIME §B.2): velocity axes move the
//! target by exactly `w_av·dt`, force axes follow the discrete mass-damper, rotation goes
//! through the scaled coordinates with the action's `L`, and the axis state survives a new
//! sample with equal content.

mod common;

use common::*;
use sg_geometry::{Pose2, Vector2};
use sg_msgs::{CommandKind, ExecutorState};

const DT: f64 = 0.002;

fn identity_rows() -> [[f64; 3]; 3] {
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
}

#[test]
fn a_pure_velocity_action_moves_the_target_by_w_av_dt() {
    let mut rig = Rig::armed(&setup());
    // A turned hand, so "the right direction" means the hand's own y axis.
    let hand = Pose2::new(0.3, Vector2::new(0.02, 0.1));
    rig.place_hand(&hand);
    rig.send_action(velocity_action()); // hand y at 0.01 m/s, L·ω at 0.003 m/s, L = 0.15
    let out = rig.tick();
    assert_eq!(out.status.state, ExecutorState::Running);
    let law = out.law.expect("the law ran");
    assert_eq!(law.body_twist_in_hand, [0.0, 0.01, 0.003 / 0.15]);

    let step = law.target_in_plane.translation - hand.translation;
    let expected = Vector2::new(-(0.3f64).sin(), (0.3f64).cos()) * (0.01 * DT);
    assert!((step - expected).norm() < 1e-15, "{step:?} vs {expected:?}");
    assert!((law.target_in_plane.theta - (0.3 + 0.02 * DT)).abs() < 1e-15);

    // The 3-D target: plane x = base x, plane y = base z.
    let command = out.command.expect("a command");
    assert_eq!(command.kind().expect("kind"), CommandKind::Servo);
    let measured = rig.tool.position_m_in_base;
    let p = command.target_position_m_in_base;
    assert!((p[0] - measured[0] - expected.x).abs() < 1e-15);
    assert!((p[1] - measured[1]).abs() < 1e-15);
    assert!((p[2] - measured[2] - expected.y).abs() < 1e-15);
}

#[test]
fn the_planner_s_finger_block_action_gives_its_hand_twist() {
    // `sg plan config/scenes/finger_block_sff.json`: with no force error the hand moves at the
    // plan's hand_twist [-0.01, 0.005, 0].
    let mut action = finger_block_sff_action();
    action.eta_af = [0.0; 3];
    let mut rig = Rig::armed(&setup());
    rig.send_action(action);
    let law = rig.tick().law.expect("the law ran");
    let [vx, vy, w] = law.body_twist_in_hand;
    assert!((vx + 0.01).abs() < 1e-15 && (vy - 0.005).abs() < 1e-15 && w.abs() < 1e-15);
}

#[test]
fn a_constant_force_error_follows_the_mass_damper() {
    // x force-controlled with η = -5 N against a zero measured wrench: e = -5 N constant.
    let mut setup = setup();
    let t = &mut setup.executor.force.translation;
    t.inertia_kg = 10.0;
    t.damping_n_s_per_m = 200.0; // time constant M/D = 50 ms
    let (m, d, e) = (10.0, 200.0, -5.0);
    let mut rig = Rig::armed(&setup);
    let mut action = action_with(identity_rows(), 1, [0.0; 3], [e, 0.0, 0.0]);
    action.valid_for_ns = 1_000_000_000; // longer than the 100 ticks
    rig.send_action(action);

    let rho: f64 = m / (m + DT * d);
    let v_inf = e / d;
    for k in 1..=100u32 {
        let v = rig.tick().law.expect("the law ran").body_twist_in_hand[0];
        // The discrete recursion v_k = (M v_{k-1} + dt e) / (M + dt D), in closed form.
        let discrete = v_inf * (1.0 - rho.powi(k as i32));
        assert!((v - discrete).abs() < 1e-12, "tick {k}: {v} vs {discrete}");
        // The continuous mass-damper, within 2 % of the final speed (implicit Euler lags it).
        let t_s = f64::from(k) * DT;
        let continuous = v_inf * (1.0 - (-d * t_s / m).exp());
        assert!((v - continuous).abs() < 0.02 * v_inf.abs(), "tick {k}");
    }
}

#[test]
fn torque_enters_as_tau_over_l_and_the_physical_response_is_independent_of_l() {
    // θ force-controlled, η = 0, measured torque 0.3 N·m about the plane normal.
    let rows = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let (inertia, damping, tau) = (0.0025, 0.5, 0.3); // the default rotation gains
    for l in [0.15, 0.05] {
        let mut action = action_with(rows, 1, [0.0; 3], [0.0; 3]);
        action.characteristic_length_m = l;
        action.valid_for_ns = 1_000_000_000;
        let mut rig = Rig::armed(&setup());
        rig.ft.torque_n_m_in_tool = [0.0, 0.0, tau];
        rig.send_action(action);
        let w1 = rig.tick().law.expect("ran").body_twist_in_hand[2];
        // v_f = dt (−τ/L) / (I/L² + dt D/L²), ω = v_f / L = −dt τ / (I + dt D).
        let expected = -DT * tau / (inertia + DT * damping);
        assert!((w1 - expected).abs() < 1e-12, "L = {l}: {w1} vs {expected}");
        let mut w = w1;
        for _ in 0..200 {
            w = rig.tick().law.expect("ran").body_twist_in_hand[2];
        }
        assert!((w + tau / damping).abs() < 1e-9, "steady −τ/D: {w}");
    }
}

#[test]
fn a_force_axis_mixing_translation_and_rotation_uses_l() {
    // Force axis (x + Lθ)/√2: the scaled wrench [fx, fy, τ/L] and the scaled gains mix.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let rows = [[s, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, s]];
    let l = 0.15;
    let tau = 0.3;
    let mut rig = Rig::armed(&setup());
    rig.ft.torque_n_m_in_tool = [0.0, 0.0, tau];
    rig.send_action(action_with(rows, 1, [0.0; 3], [0.0; 3]));
    let [vx, vy, w] = rig.tick().law.expect("ran").body_twist_in_hand;
    let e = -(tau / l) * s;
    let m_f = 0.5 * (1.0 + 0.0025 / (l * l));
    let d_f = 0.5 * (200.0 + 0.5 / (l * l));
    let v_f = DT * e / (m_f + DT * d_f);
    assert!((vx - s * v_f).abs() < 1e-15, "{vx}");
    assert_eq!(vy, 0.0);
    assert!((w - s * v_f / l).abs() < 1e-13, "{w}");
}

#[test]
fn equal_content_keeps_the_axis_state_and_new_content_restarts_it_continuously() {
    let mut rig = Rig::armed(&setup());
    let pushing = action_with(identity_rows(), 1, [0.0; 3], [-5.0, 0.0, 0.0]);
    rig.send_action(pushing);
    let v1 = rig.tick().law.expect("ran").body_twist_in_hand[0];
    // A new sample (seq, stamp, set-point) with the same R_a, n_af, L and mode.
    let mut again = pushing;
    again.seq += 1;
    rig.send_action(again);
    let v2 = rig.tick().law.expect("ran").body_twist_in_hand[0];
    let rho: f64 = 1.0 / (1.0 + DT * 200.0);
    assert!(
        (v2 - (-5.0 / 200.0) * (1.0 - rho * rho)).abs() < 1e-15,
        "kept: {v2}"
    );
    assert!(v2 < v1);

    // New content: hand y force-controlled with η = 0. Its v_f starts at the current twist
    // projected on the new axis (0), and hand x becomes a velocity axis at w_av.
    let rows = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    let mut turned = action_with(rows, 1, [0.002, 0.0, 0.0], [0.0; 3]);
    turned.seq = again.seq + 1;
    rig.send_action(turned);
    let twist = rig.tick().law.expect("ran").body_twist_in_hand;
    assert_eq!(twist, [0.002, 0.0, 0.0]);
}
