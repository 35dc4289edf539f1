//! A wrench over its limit makes the arm safer, never keeps pressing, on the
//! real processes in lockstep (`sg-sim` with the Fig. 7 finger on the block, `sg action
//! publish`, `sg-hfvc-executor`), judged on the simulator's truth trace (the simulated FT is
//! the fingertip spring: the force the hand applies):
//!
//! - the issue's "100 N push" (a force set-point of −100 N against the 40 N limit) is rejected
//!   by the executor, so the true force never exceeds the limit;
//! - a velocity-controlled direction driven into the block (20 mm/s straight down: nothing
//!   stops a velocity axis but the wrench limit) latches `WrenchLimit` at 40 N, and the relief
//!   brings the true force below the limit within 50 ms and keeps it there, holding position
//!   once below half the limit.

use std::time::Duration;

use serde_json::Value;
use sg_ipc::testing::IsolatedPrefix;
use sg_system_tests::{TempDir, fixed_action, lockstep_executor, lockstep_sim};

const SETUP: &str = sg_test_kit::FIG7_SETUP;
/// The setup's `limits.max_force_in_tool_n`.
const LIMIT_N: f64 = 40.0;

/// Writes the action file `name` (what `sg action publish` reads) with the given JSON.
fn action_file(dir: &TempDir, name: &str, json: &str) -> std::path::PathBuf {
    let path = dir.file(name);
    std::fs::write(&path, json).expect("write the action");
    path
}

/// Runs the servo half on `action` for `ticks` ticks; returns the per-tick largest |FT force|
/// and the executor's stderr.
fn run(tag: &str, action: &std::path::Path, ticks: u64) -> (Vec<f64>, String) {
    let dir = TempDir::new(tag);
    let trace = dir.file("truth.jsonl");
    let iso = IsolatedPrefix::new(tag);
    let prefix = iso.prefix();
    let ticks = ticks.to_string();
    let extra = [
        "--trace",
        trace.to_str().expect("utf-8"),
        "--max-ticks",
        &ticks,
    ];
    let mut sim = lockstep_sim(SETUP, &extra, prefix);
    let mut publisher = fixed_action(action, prefix);
    let mut executor = lockstep_executor(SETUP, prefix);
    let status = sim.wait_exit(Duration::from_secs(300));
    assert!(status.success(), "sim:\n{}", sim.stderr());
    executor.signal("INT");
    let _ = executor.wait_exit(Duration::from_secs(30));
    publisher.signal("INT");
    let _ = publisher.wait_exit(Duration::from_secs(30));
    let forces = std::fs::read_to_string(&trace)
        .expect("trace")
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).expect("trace line");
            v["ft_force_n_in_tool"]
                .as_array()
                .expect("ft")
                .iter()
                .filter_map(Value::as_f64)
                .fold(0.0, |m: f64, f| m.max(f.abs()))
        })
        .collect();
    (forces, executor.stderr())
}

#[test]
fn a_100_n_push_is_refused_and_the_true_force_never_exceeds_the_limit() {
    let dir = TempDir::new("push100");
    let action = action_file(
        &dir,
        "push.json",
        r#"{"characteristic_length": 0.15, "mode": "fff", "psi": 0.0,
            "hfvc": {"n_af": 1, "n_av": 2,
                     "R_a": [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
                     "w_av": [0.0, 0.0], "eta_af": [-100.0]}}"#,
    );
    let (forces, log) = run("push100", &action, 500);
    let max = forces.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "100 N push: largest true force {max:.2} N over {} ticks",
        forces.len()
    );
    assert!(max < LIMIT_N, "{max} N\n{log}");
    assert!(
        log.contains("rejected action seq 1") && log.contains("beyond the limit 40"),
        "{log}"
    );
}

#[test]
fn a_velocity_axis_driven_into_the_block_is_relieved_within_50_ms() {
    let dir = TempDir::new("relief");
    // x force-controlled at 0 N; hand y (row [0, -1, 0]: down) at 20 mm/s; θ held.
    let action = action_file(
        &dir,
        "drive.json",
        r#"{"characteristic_length": 0.15, "mode": "fff", "psi": 0.0,
            "hfvc": {"n_af": 1, "n_av": 2,
                     "R_a": [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
                     "w_av": [0.02, 0.0], "eta_af": [0.0]}}"#,
    );
    let (forces, log) = run("relief", &action, 600);
    let first_over = forces
        .iter()
        .position(|f| *f > LIMIT_N)
        .unwrap_or_else(|| panic!("the drive never reached the limit: {forces:?}\n{log}"));
    assert!(log.contains("fault WrenchLimit latched"), "{log}");
    // 50 ms = 25 ticks of 2 ms.
    let window = &forces[first_over..(first_over + 25).min(forces.len())];
    let below = window
        .iter()
        .position(|f| *f < LIMIT_N)
        .unwrap_or_else(|| panic!("still over the limit 50 ms after the fault: {window:?}"));
    eprintln!(
        "velocity drive: over the limit at tick {first_over} ({:.2} N), below it {} tick(s) \
         later, largest {:.2} N; {:.2} N at the end",
        forces[first_over],
        below,
        forces.iter().copied().fold(0.0, f64::max),
        forces.last().copied().unwrap_or(f64::NAN)
    );
    assert!(
        forces[first_over + below..].iter().all(|f| *f < LIMIT_N),
        "the force came back over the limit"
    );
    // Relieved to below half the limit, then held there (the block does not push back).
    let end = forces.last().copied().unwrap_or(f64::NAN);
    assert!(end <= 0.5 * LIMIT_N + 0.5, "{end} N at the end");
    assert!(
        log.contains("Fault (HoldPosition)") || log.contains("(HoldPosition)"),
        "{log}"
    );
}
