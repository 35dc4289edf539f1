//! One `Simulator::step()` on the Fig. 7 finger-block world (`config/worlds/finger-block.toml`),
//! criterion. Run with `cargo bench -p sg-sim --bench step`.
//!
//! - `step/finger_block_resting`: the block on the table, the flange held where it starts.
//! - `step/finger_block_pivot`: pressed 1 mm into the top face, the flange target circling the
//!   left corner at 0.1 rad/s (as `tests/physics.rs` does), so the corner and finger contacts
//!   carry load; the run restarts from the pressed state every [`PIVOT_TICKS`] steps (0.1 rad),
//!   the restart untimed.
//! - `step/free_fall`: the same block with the table removed, restarted every
//!   [`FALL_TICKS`] steps (untimed).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use sg_config::SimWorld;
use sg_geometry::{Pose2, Vector2, rotate};
use sg_msgs::SolverStatus;
use sg_sim::Simulator;

/// Steps of one pivot run: 1 s at 500 Hz, 0.1 rad about the left corner.
const PIVOT_TICKS: u32 = 500;
/// Steps of one free-fall run: 0.2 s, about 0.24 m.
const FALL_TICKS: u32 = 100;

fn world() -> SimWorld {
    sg_config::load_sim_world(sg_test_kit::config_path("worlds/finger-block.toml"))
        .expect("config/worlds/finger-block.toml loads")
}

/// Times `iters` steps of `run` (given the step index within a run), restarting from `start`
/// every `ticks` steps; only the steps are timed.
fn time_runs(
    start: &Simulator,
    ticks: u32,
    iters: u64,
    mut step: impl FnMut(&mut Simulator, u32),
) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        let n = left.min(u64::from(ticks));
        let mut sim = start.clone();
        let t0 = Instant::now();
        for k in 0..n as u32 {
            step(&mut sim, k);
        }
        total += t0.elapsed();
        black_box(&sim);
        left -= n;
    }
    total
}

fn step(c: &mut Criterion) {
    let world = world();

    let mut resting = Simulator::new(&world).expect("valid world");
    resting.hold_flange();
    c.bench_function("step/finger_block_resting", |b| {
        b.iter(|| black_box(resting.step()).solver_status)
    });
    assert_eq!(resting.report().solver_status, SolverStatus::Solved);
    assert_eq!(resting.report().mode(), "fff");

    // Pressed 1 mm into the top face, then circling the left corner (tests/physics.rs).
    let mut pressed = Simulator::new(&world).expect("valid world");
    pressed
        .set_flange_target(Pose2::new(0.0, Vector2::new(0.0, 0.099)))
        .expect("finite");
    for _ in 0..20 {
        pressed.step();
    }
    let corner = Vector2::new(-0.05, 0.0);
    let press = Vector2::new(0.0, 0.099);
    let targets: Vec<Pose2> = (1..=PIVOT_TICKS)
        .map(|k| {
            let alpha = 0.1 * pressed.time_step_s() * f64::from(k);
            Pose2::new(alpha, corner + rotate(&(press - corner), alpha))
        })
        .collect();
    let pivot = |sim: &mut Simulator, k: u32| {
        sim.set_flange_target(targets[k as usize]).expect("finite");
        black_box(sim.step());
    };
    let mut check = pressed.clone();
    for k in 0..PIVOT_TICKS {
        pivot(&mut check, k);
        assert_eq!(check.report().solver_status, SolverStatus::Solved);
    }
    let theta = check.report().world_from_object.theta;
    assert!(theta > 0.05, "the block pivoted: θ = {theta}");
    c.bench_function("step/finger_block_pivot", |b| {
        b.iter_custom(|iters| time_runs(&pressed, PIVOT_TICKS, iters, pivot))
    });

    let mut free = world.clone();
    free.environment.clear();
    let mut falling = Simulator::new(&free).expect("valid world");
    falling.hold_flange();
    c.bench_function("step/free_fall", |b| {
        b.iter_custom(|iters| {
            time_runs(&falling, FALL_TICKS, iters, |sim, _| {
                black_box(sim.step());
            })
        })
    });
}

criterion_group!(benches, step);
criterion_main!(benches);
