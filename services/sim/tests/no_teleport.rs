//! The simulator's teleport (found by the fault-injection runs): in 3 of ~30 off-nominal cube runs the cube moved
//! 29–35 mm and turned exactly 1.2 rad in one 2 ms step. Reproduced here from off-nominal
//! cube–palm states (the cube tilted on its corner or lying on a side, the palm at an angle on
//! it, planner-like pushes, the executor's 40 N freeze): a palm end resting on a cube side
//! near a corner paired, as a phantom, with the adjacent perpendicular edge, whose line it is
//! "inside" by its distance from the corner; the step QP pushed the cube out of that phantom
//! penetration, turning it by μ = 1.2 rad (`sg_geometry::contact_pairs`, `PointedFeature`).
//! Every episode must now pass the simulator's physics check on every step, with no object
//! step beyond what the physics allows.

use sg_geometry::contact_pairs::ContactFeature;
use sg_geometry::{Pose2, Vector2};
use sg_rng::GaussianRng;
use sg_sim::Simulator;

fn world() -> sg_config::SimWorld {
    sg_config::load_sim_world(sg_test_kit::config_path("worlds/cube-palm.toml"))
        .expect("the cube-palm world")
}

/// What one episode did.
struct Episode {
    /// Whether the start was admissible (no initial interpenetration).
    started: bool,
    /// Steps whose solution failed the physics check.
    rejected: u64,
    /// Largest object translation and rotation in one step.
    max_step_m: f64,
    max_step_rad: f64,
}

/// Episode `seed`: the cube tilted about its left corner by a random angle (up to 80°), the
/// palm on its top vertex at a random angle and offset, pushed at a constant planner-like
/// twist until the FT reads 40 N (then held, as the executor's wrench fault would).
fn episode(seed: u64, ticks: u64) -> Episode {
    let mut rng = GaussianRng::new(seed);
    let mut u = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    let mut world = world();
    let h = 0.02175;
    let tilt = u() * 1.4;
    let rotation = nalgebra::Rotation2::new(tilt);
    let centre = Vector2::new(-h, 0.0) + rotation * Vector2::new(h, h);
    world.object.initial_world_from_object = sg_config::Pose2 {
        x_m: centre.x,
        y_m: centre.y,
        theta_rad: tilt,
    };
    let top = [[-h, -h], [h, -h], [h, h], [-h, h]]
        .iter()
        .map(|v| centre + rotation * Vector2::new(v[0], v[1]))
        .fold(
            Vector2::new(0.0, -1.0),
            |a, b| if b.y > a.y { b } else { a },
        );
    let palm_angle = (u() - 0.5) * 1.6;
    let palm = Pose2::new(palm_angle, top + Vector2::new((u() - 0.5) * 0.05, 0.0005));
    world.hand.initial_world_from_hand = sg_config::Pose2 {
        x_m: palm.translation.x,
        y_m: palm.translation.y,
        theta_rad: palm_angle,
    };
    let (vx, vy, w) = ((u() - 0.5) * 0.02, -u() * 0.02, (u() - 0.5) * 0.4);
    let mut sim = Simulator::new(&world).expect("valid world");
    // A start where the palm already cuts into the cube is not a state the task reaches.
    let object = Pose2::new(tilt, centre);
    let interpenetrating = (0..4)
        .map(|vertex| ContactFeature::VertexOnPalm { vertex })
        .chain((0..2).flat_map(|endpoint| {
            (0..4).map(move |edge| ContactFeature::PalmEndOnEdge { endpoint, edge })
        }))
        .filter_map(|f| sg_sim::contact::evaluate(sim.bodies(), f, &object, &palm))
        .any(|g| (0.0..=1.0).contains(&g.projection) && g.gap_m < -1e-6 && g.gap_m > -0.05);
    let mut out = Episode {
        started: !interpenetrating,
        rejected: 0,
        max_step_m: 0.0,
        max_step_rad: 0.0,
    };
    if interpenetrating {
        return out;
    }
    let mut frozen = false;
    for _ in 0..ticks {
        let f = sim.world_from_flange();
        let ft = sim.report().ft.force_n_in_tool;
        frozen |= ft[0].abs() > 40.0 || ft[1].abs() > 40.0;
        let target = if frozen {
            f
        } else {
            Pose2::new(
                f.theta + w * 0.002,
                f.translation + Vector2::new(vx, vy) * 0.002,
            )
        };
        sim.set_flange_target(target).expect("finite");
        let before = sim.report().world_from_object;
        let report = sim.step();
        if report.rejection.is_some() {
            out.rejected += 1;
        }
        let after = report.world_from_object;
        out.max_step_m = out
            .max_step_m
            .max((after.translation - before.translation).norm());
        out.max_step_rad = out.max_step_rad.max((after.theta - before.theta).abs());
    }
    out
}

#[test]
fn the_episode_that_teleported_the_cube_passes_every_physics_check() {
    // Seed 1038: the cube lies on its side (θ = 90°), the palm's start end on its right side
    // 3 mm below the corner; at tick 365 the phantom pair turned the cube by exactly 1.2 rad
    // and moved it 35 mm in one step (the step check rejected it; before the check it was
    // applied).
    let e = episode(1038, 400);
    assert!(e.started);
    assert_eq!(e.rejected, 0, "steps failed the physics check");
    assert!(e.max_step_m < 1e-3, "object step {} m", e.max_step_m);
    assert!(e.max_step_rad < 0.02, "object step {} rad", e.max_step_rad);
}

#[test]
fn off_nominal_cube_palm_episodes_never_fail_the_physics_check() {
    // Seeds 1000.. in steps of 7: a spread of tilts, palm angles and pushes (the four other
    // teleports found among 600 episodes were at seeds 1170, 1259, 1319 and 1368).
    let mut started = 0;
    for seed in (1000..1600).step_by(7).chain([1170, 1259, 1319, 1368]) {
        let e = episode(seed, 300);
        if !e.started {
            continue;
        }
        started += 1;
        assert_eq!(e.rejected, 0, "seed {seed}: steps failed the physics check");
        assert!(
            e.max_step_m < 5e-3,
            "seed {seed}: object step {} m",
            e.max_step_m
        );
        assert!(
            e.max_step_rad < 0.1,
            "seed {seed}: object step {} rad",
            e.max_step_rad
        );
    }
    assert!(started >= 20, "{started} admissible episodes");
}
