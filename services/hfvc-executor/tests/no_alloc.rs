//! The tick path allocates nothing (STYLE §4.4 "no allocation ... on the tick path"): every
//! branch of `HfvcExecutor::tick` (running, holding with the ramp, rejecting, faulting, idle)
//! runs under `assert_no_alloc`'s counting allocator. Debug builds only (the counter does not
//! exist in release builds).
#![cfg(debug_assertions)]

mod common;

use assert_no_alloc::{AllocDisabler, assert_no_alloc, reset_violation_count, violation_count};
use common::*;
use sg_msgs::ExecutorState;

#[global_allocator]
static ALLOCATOR: AllocDisabler = AllocDisabler;

#[test]
fn the_counter_sees_an_allocation() {
    reset_violation_count();
    assert_no_alloc(|| drop(std::hint::black_box(vec![1u8; 64])));
    assert!(violation_count() > 0);
    reset_violation_count();
}

#[test]
fn no_branch_of_the_tick_allocates() {
    let mut rig = Rig::armed(&setup());
    let mut pushing = finger_block_sff_action(); // n_af = 2, η = -15 N
    pushing.valid_for_ns = 20_000_000;
    rig.send_action(pushing);
    let mut nan = velocity_action();
    nan.seq = 9;
    nan.w_av[0] = f64::NAN;
    reset_violation_count();
    let states = assert_no_alloc(|| {
        let mut seen = [0u32; 4];
        let mut count = |s: ExecutorState| seen[usize::from(s.as_u8() - 1)] += 1;
        for k in 0..200u64 {
            match k {
                // Running, then expired: holding with the force ramp.
                0..=59 => {}
                60 => rig.action = Some(nan),
                70 => {
                    rig.ft.force_n_in_tool = [99.0, 0.0, 0.0];
                }
                80 => {
                    rig.ft.force_n_in_tool = [0.0; 3];
                    rig.executor.arm();
                }
                90 => rig.executor.disarm(),
                _ => {}
            }
            count(rig.tick().status.state);
        }
        seen
    });
    assert_eq!(violation_count(), 0, "the tick allocated");
    // Idle, Running, Holding, Fault were all visited.
    assert!(states.iter().all(|&n| n > 0), "{states:?}");
}
