//! The simulator against numbers derived by hand: the paper's Fig. 7 block at rest, pressed,
//! dragged (Coulomb sliding) and pivoted; determinism; malformed commands.

use sg_config::{FtSensor, SimWorld};
use sg_geometry::{Pose2, Vector2, rotate};
use sg_msgs::{ContactBody, ModeLetter, SolverStatus};
use sg_sim::command::{self, servo_command};
use sg_sim::contact::TruthNaming;
use sg_sim::{ContactFeature, ContactReport, Simulator, TickReport};

const G: f64 = 9.81;
const MASS_KG: f64 = 0.3;
/// hand.stiffness_n_per_m of the shipped world.
const K_T: f64 = 10_000.0;

fn finger_block(mass_kg: Option<f64>, mu_table: f64) -> SimWorld {
    let mut world =
        SimWorld::from_toml_str(include_str!("../../../config/worlds/finger-block.toml"))
            .expect("the shipped world parses");
    world.object.mass_kg = mass_kg;
    world.friction.mu_object_environment = mu_table;
    world.ft_sensor = FtSensor::default();
    world
}

fn pose(x: f64, y: f64, theta: f64) -> Pose2 {
    Pose2::new(theta, Vector2::new(x, y))
}

const LEFT_CORNER: ContactFeature = ContactFeature::VertexOnSegment {
    segment: 0,
    vertex: 0,
};
const RIGHT_CORNER: ContactFeature = ContactFeature::VertexOnSegment {
    segment: 0,
    vertex: 1,
};
const FINGER: ContactFeature = ContactFeature::FingerOnEdge { edge: 2 };

fn contact(report: &TickReport, feature: ContactFeature) -> ContactReport {
    *report
        .contacts
        .iter()
        .find(|c| c.feature == feature)
        .unwrap_or_else(|| panic!("no {feature:?} in {:?}", report.contacts))
}

fn table_normal_sum(report: &TickReport) -> f64 {
    report
        .contacts
        .iter()
        .filter(|c| c.feature.body() == ContactBody::Environment)
        .map(|c| c.normal_force_n)
        .sum()
}

fn run(sim: &mut Simulator, ticks: usize) -> TickReport {
    for _ in 0..ticks {
        sim.step();
    }
    assert_eq!(sim.report().solver_status, SolverStatus::Solved);
    sim.report().clone()
}

#[test]
fn the_block_rests_and_the_table_carries_its_weight_equally() {
    for mass in [Some(MASS_KG), None] {
        let mut sim = Simulator::new(&finger_block(mass, 0.8)).expect("valid world");
        let report = run(&mut sim, 200);
        let o = report.world_from_object;
        assert!(
            (o.translation - Vector2::new(0.0, 0.05)).norm() < 1e-12 && o.theta.abs() < 1e-12,
            "{mass:?}: the block moved to {o:?}"
        );
        let weight = mass.map_or(0.0, |m| m * G);
        assert!(
            (table_normal_sum(&report) - weight).abs() < 1e-9,
            "{mass:?}: {:?}",
            report.contacts
        );
        for corner in [LEFT_CORNER, RIGHT_CORNER] {
            let c = contact(&report, corner);
            assert!((c.normal_force_n - weight / 2.0).abs() < 1e-9, "{c:?}");
            // No internal squeeze: of all force splits that hold the block, the least.
            assert!(c.tangential_force_n.abs() < 1e-9, "{c:?}");
        }
        assert_eq!(report.mode(), "fff", "{mass:?}");
        assert!(contact(&report, FINGER).normal_force_n.abs() < 1e-9);
    }
}

#[test]
fn pressing_one_millimetre_reads_k_times_a_millimetre_and_the_table_carries_it() {
    let mut sim = Simulator::new(&finger_block(Some(MASS_KG), 0.8)).expect("valid world");
    sim.set_flange_target(pose(0.0, 0.099, 0.0))
        .expect("finite");
    let report = run(&mut sim, 50);
    let press = K_T * 0.001;
    let f = report.ft.force_n_in_tool;
    assert!((f[1] + press).abs() < 1e-9 && f[0].abs() < 1e-9, "FT {f:?}");
    assert!((contact(&report, FINGER).normal_force_n - press).abs() < 1e-9);
    assert!((table_normal_sum(&report) - (press + MASS_KG * G)).abs() < 1e-9);
    // The flange is where it was sent, the tip stayed on the top face.
    assert!((report.world_from_flange.translation.y - 0.099).abs() < 1e-15);
    assert!((report.world_from_tip.translation.y - 0.1).abs() < 1e-12);
    assert_eq!(report.mode(), "fff");
}

#[test]
fn dragging_the_block_left_slides_it_with_coulomb_friction_at_both_corners() {
    let mu = 0.3;
    let mut sim = Simulator::new(&finger_block(Some(MASS_KG), mu)).expect("valid world");
    sim.set_flange_target(pose(0.0, 0.099, 0.0))
        .expect("finite");
    run(&mut sim, 20);
    // Flange left at 5 mm/s: the spring stretches until friction gives, then the block slides.
    let speed = 0.005;
    let h = sim.time_step_s();
    let mut sliding_ticks = 0;
    for k in 1..=400 {
        let x = -speed * h * f64::from(k);
        sim.set_flange_target(pose(x, 0.099, 0.0)).expect("finite");
        let report = sim.step().clone();
        assert_eq!(report.solver_status, SolverStatus::Solved);
        if k < 200 {
            continue;
        }
        sliding_ticks += 1;
        let (left, right, finger) = (
            contact(&report, LEFT_CORNER),
            contact(&report, RIGHT_CORNER),
            contact(&report, FINGER),
        );
        assert_eq!(report.mode(), "llf", "tick {k}: {:?}", report.contacts);
        // Coulomb at both corners: |f_t| = μ f_n, friction pushing the block right (+x,
        // along −t at the table whose left tangent is −x).
        for c in [left, right] {
            assert!(c.normal_force_n > 0.5, "{c:?}");
            assert!(
                (c.tangential_force_n.abs() - mu * c.normal_force_n).abs()
                    < 1e-9 * c.normal_force_n,
                "{c:?}"
            );
            assert!(c.tangential_force_n < 0.0);
            assert!((c.slip_velocity_m_s - speed).abs() < 0.1 * speed, "{c:?}");
            // The relaxation lifts a sliding contact by about μ·slip per step, no more.
            assert!(c.gap_m.abs() < 2.0 * mu * speed * h, "{c:?}");
        }
        // Torque about the block centre (finger at the top centre pulling with F = its
        // tangential force, table friction μN at both corners, drag at the centre):
        // F = (1 − μ) N_left − (1 + μ) N_right.
        let pull = -finger.tangential_force_n; // the finger's left tangent is +x, it pulls −x
        let torque_balance = (1.0 - mu) * left.normal_force_n - (1.0 + mu) * right.normal_force_n;
        assert!(
            (pull - torque_balance).abs() < 1e-9 * pull,
            "{pull} vs {torque_balance}"
        );
        // Vertical balance, and the leading (left) corner carries about 4× the right one,
        // (1 + 2μ)/(1 − 2μ) without drag.
        let n = left.normal_force_n + right.normal_force_n;
        assert!((n - finger.normal_force_n - MASS_KG * G).abs() < 1e-9 * n);
        let ratio = left.normal_force_n / right.normal_force_n;
        assert!((ratio - 4.0).abs() < 0.1, "ratio {ratio}");
        // The finger sticks: its force is inside the hand's cone (μ_h = 1).
        assert!(finger.tangential_force_n.abs() < finger.normal_force_n);
    }
    assert_eq!(sliding_ticks, 201);
    let x = sim.report().world_from_object.translation.x;
    assert!(x < -0.0005, "the block moved left: {x}");
}

/// The flange circles the left corner at 0.1 rad/s, pressing 1 mm into the top face.
fn pivot_targets(sim: &Simulator, ticks: u32) -> Vec<Pose2> {
    let corner = Vector2::new(-0.05, 0.0);
    let pressed = Vector2::new(0.0, 0.099);
    let omega = 0.1;
    (1..=ticks)
        .map(|k| {
            let alpha = omega * sim.time_step_s() * f64::from(k);
            Pose2::new(alpha, corner + rotate(&(pressed - corner), alpha))
        })
        .collect()
}

#[test]
fn circling_the_left_corner_pivots_the_block_about_it() {
    let mut sim = Simulator::new(&finger_block(Some(MASS_KG), 0.8)).expect("valid world");
    sim.set_flange_target(pose(0.0, 0.099, 0.0))
        .expect("finite");
    run(&mut sim, 20);
    let mut checked = 0;
    for target in pivot_targets(&sim, 500) {
        sim.set_flange_target(target).expect("finite");
        let report = sim.step().clone();
        assert_eq!(report.solver_status, SolverStatus::Solved);
        let o = report.world_from_object;
        // The left corner stays on the table where it was.
        let left = o.transform_point(&Vector2::new(-0.05, -0.05));
        assert!((left - Vector2::new(-0.05, 0.0)).norm() < 2e-6, "{left:?}");
        let right = o.transform_point(&Vector2::new(0.05, -0.05));
        if o.theta > 0.01 && o.theta < 0.04 {
            checked += 1;
            // The right corner lifts as the chord of the rotation: 0.1 m · sin θ.
            assert!((right.y - 0.1 * o.theta.sin()).abs() < 2e-6);
            let (r, l, f) = (
                contact(&report, RIGHT_CORNER),
                contact(&report, LEFT_CORNER),
                contact(&report, FINGER),
            );
            assert_eq!(r.letter, ModeLetter::Separating, "{r:?}");
            assert_eq!(l.letter, ModeLetter::Fixed, "{l:?}");
            assert_eq!(f.letter, ModeLetter::Fixed, "{f:?}");
            assert!(r.normal_force_n.abs() < 1e-6 && r.gap_m > 1e-3);
            // In the planner's order (e1 right, e2 left, finger): "sff".
            assert!(l.normal_force_n > MASS_KG * G);
            assert!(l.tangential_force_n.abs() < 0.8 * l.normal_force_n);
        }
    }
    assert!(
        checked > 50,
        "the block pivoted through 0.01..0.04 rad ({checked} ticks)"
    );
}

#[test]
fn equal_inputs_give_bit_identical_runs() {
    // The shipped world with its FT noise on.
    let world = SimWorld::from_toml_str(include_str!("../../../config/worlds/finger-block.toml"))
        .expect("the shipped world parses");
    let once = || {
        let mut sim = Simulator::new(&world).expect("valid world");
        sim.set_flange_target(pose(0.0, 0.099, 0.0))
            .expect("finite");
        let mut reports = vec![run(&mut sim, 20)];
        for target in pivot_targets(&sim, 200) {
            sim.set_flange_target(target).expect("finite");
            reports.push(sim.step().clone());
        }
        reports
    };
    let (a, b) = (once(), once());
    let bits = |r: &TickReport| {
        let mut v: Vec<u64> = [r.world_from_object, r.world_from_tip, r.world_from_flange]
            .iter()
            .flat_map(|p| [p.translation.x, p.translation.y, p.theta])
            .chain(r.ft.force_n_in_tool)
            .chain(r.ft.torque_n_m_in_tool)
            .map(f64::to_bits)
            .collect();
        for c in &r.contacts {
            v.extend(
                [
                    c.normal_force_n,
                    c.tangential_force_n,
                    c.gap_m,
                    c.slip_velocity_m_s,
                ]
                .map(f64::to_bits),
            );
        }
        v
    };
    assert_eq!(a.len(), b.len());
    for (ra, rb) in a.iter().zip(&b) {
        assert_eq!(bits(ra), bits(rb), "tick {}", ra.tick);
        assert_eq!(ra.mode(), rb.mode());
    }
    // The noise is there: the FT x force is not exactly the spring's.
    assert_ne!(a[5].ft.force_n_in_tool[0], a[5].spring_wrench_in_flange[0]);
}

#[test]
fn malformed_commands_never_move_the_flange() {
    let plane = sg_test_kit::fig7_plane();
    let mut sim = Simulator::new(&finger_block(Some(MASS_KG), 0.8)).expect("valid world");
    // First a valid command moving the flange left, so "holding" differs from "keep going".
    let valid = servo_command(&plane, &pose(-0.01, 0.12, 0.0), 1, 0, 1);
    command::apply(&mut sim, &valid, &plane).expect("valid");
    run(&mut sim, 5);
    let held = sim.world_from_flange();
    let mut nan = servo_command(&plane, &pose(-0.02, 0.12, 0.0), 2, 0, 2);
    nan.target_position_m_in_base[0] = f64::NAN;
    let mut not_unit = servo_command(&plane, &pose(-0.02, 0.12, 0.0), 3, 0, 3);
    not_unit.target_orientation_wxyz_in_base = [0.9, 0.0, 0.0, 0.0];
    let mut infinite = servo_command(&plane, &pose(-0.02, 0.12, 0.0), 4, 0, 4);
    infinite.target_position_m_in_base[2] = f64::INFINITY;
    for bad in [nan, not_unit, infinite] {
        assert!(command::apply(&mut sim, &bad, &plane).is_err());
        for _ in 0..5 {
            let report = sim.step();
            let f = report.world_from_flange;
            assert_eq!(f.translation.x.to_bits(), held.translation.x.to_bits());
            assert_eq!(f.translation.y.to_bits(), held.translation.y.to_bits());
            assert_eq!(f.theta.to_bits(), held.theta.to_bits());
            assert!(f.is_finite() && report.world_from_tip.is_finite());
        }
    }
    // A non-finite target given directly is refused the same way.
    assert!(sim.set_flange_target(pose(f64::NAN, 0.0, 0.0)).is_err());
    sim.step();
    assert_eq!(sim.world_from_flange(), held);
}

#[test]
fn a_palm_pressing_the_cube_loads_both_top_corners() {
    let mut world = SimWorld::from_toml_str(include_str!("../../../config/worlds/cube-palm.toml"))
        .expect("the shipped world parses");
    world.ft_sensor = FtSensor::default();
    let mass = world.object.mass_kg.expect("the cube has a mass");
    let mut sim = Simulator::new(&world).expect("valid world");
    sim.set_flange_target(pose(0.0, 0.0425, 0.0))
        .expect("finite");
    let report = run(&mut sim, 50);
    let palm: Vec<&ContactReport> = report
        .contacts
        .iter()
        .filter(|c| c.feature.body() == ContactBody::Hand)
        .collect();
    assert_eq!(palm.len(), 2, "{:?}", report.contacts);
    for c in &palm {
        assert!((c.normal_force_n - 5.0).abs() < 1e-9, "{c:?}");
    }
    assert!((report.ft.force_n_in_tool[1] + 10.0).abs() < 1e-9);
    assert!(report.ft.torque_n_m_in_tool[2].abs() < 1e-12);
    assert!((table_normal_sum(&report) - 10.0 - mass * G).abs() < 1e-9);
    assert_eq!(report.mode(), "ffff");
}

#[test]
fn a_free_block_falls_at_the_speed_the_damping_allows() {
    let mut world = finger_block(Some(MASS_KG), 0.8);
    world.environment.clear();
    let mut sim = Simulator::new(&world).expect("valid world");
    let report = run(&mut sim, 10);
    // Each tick minimizes ½ k δy² + m g δy: δy = −m g / k, 1.18 mm per 2 ms (0.59 m/s).
    let per_tick = MASS_KG * G / sg_sim::simulator::OBJECT_DAMPING_N_PER_M;
    let y = report.world_from_object.translation.y;
    assert!((y - (0.05 - 10.0 * per_tick)).abs() < 1e-12, "{y}");
    assert!(report.world_from_object.theta.abs() < 1e-15);
    // The finger stayed where the flange holds it, unloaded.
    assert!((report.world_from_tip.translation.y - 0.1).abs() < 1e-15);
    assert!(report.ft.force_n_in_tool.iter().all(|f| f.abs() < 1e-12));
}

#[test]
fn an_infeasible_step_is_reported_failed_and_the_world_holds() {
    // Floor and ceiling 9.9 cm apart squeeze the 10 cm block: no motion clears both.
    let mut world = finger_block(Some(MASS_KG), 0.8);
    world.environment.push(sg_config::EnvironmentSegment {
        name: Some("ceiling".into()),
        start_in_world_m: [0.5, 0.0995],
        end_in_world_m: [-0.5, 0.0995],
        mu: None,
    });
    world.object.initial_world_from_object.y_m = 0.0495;
    world.hand.initial_world_from_hand.y_m = 0.3;
    let mut sim = Simulator::new(&world).expect("valid world");
    let before = sim.report().world_from_object;
    for _ in 0..3 {
        let report = sim.step();
        assert_eq!(report.solver_status, SolverStatus::Failed);
        assert_eq!(report.world_from_object, before);
        assert!(report.contacts.iter().all(|c| c.normal_force_n == 0.0));
    }
    assert_eq!(sim.tick(), 3, "the simulator keeps running");
}

mod random_paths {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

        /// Whatever path the flange takes over the top face, every tick solves, every number
        /// is finite, and nothing penetrates beyond the linearization's second-order error.
        #[test]
        fn flange_paths_over_the_block_keep_the_world_sane(
            waypoints in proptest::collection::vec(
                (-0.04f64..0.04, 0.095f64..0.11, -0.1f64..0.1), 3),
            mu_table in 0.1f64..1.0,
        ) {
            let mut sim = Simulator::new(&finger_block(Some(MASS_KG), mu_table))
                .expect("valid world");
            for (x, y, theta) in waypoints {
                sim.set_flange_target(pose(x, y, theta)).expect("finite");
                for _ in 0..50 {
                    let r = sim.step();
                    prop_assert_ne!(r.solver_status, SolverStatus::Failed);
                    prop_assert!(r.world_from_object.is_finite() && r.world_from_tip.is_finite());
                    prop_assert!(r.ft.force_n_in_tool.iter().all(|f| f.is_finite()));
                    for c in &r.contacts {
                        prop_assert!(c.gap_m > -1e-6, "{:?}", c);
                        prop_assert!(c.normal_force_n >= 0.0 && c.normal_force_n.is_finite());
                        prop_assert!(
                            c.tangential_force_n.abs() <= 1.0 * c.normal_force_n + 1e-9,
                            "{:?}", c
                        );
                    }
                }
            }
        }
    }
}
