//! The servo half as real processes in lockstep: `sg-sim` (the Fig. 7 finger and
//! block), `sg action publish` with one fixed action planned by `sg plan` at the start pose, and
//! `sg-hfvc-executor`, each under the test's own iceoryx2 prefix. The simulator's truth trace
//! decides: the "sff" pivot, the "llf" slide, the same "sff" on a μ = 0.25 table (where the
//! static analysis predicts sliding), and bit-identical truth over two runs.

use std::time::Duration;

use serde_json::Value;
use sg_ipc::testing::IsolatedPrefix;
use sg_mechanics::{AnalysisSettings, Scene, analyze_modes};
use sg_system_tests::{
    TempDir, fixed_action, lockstep_executor, lockstep_sim, plan_file, workspace,
};

const SETUP: &str = sg_test_kit::FIG7_SETUP;
const WORLD_PIVOT: &str = "config/worlds/finger-block.toml";
const WORLD_SLIDE: &str = "config/worlds/finger-block-slide.toml";
const WORLD_SLIPPERY: &str = "config/worlds/finger-block-slippery.toml";
const SCENE_SFF: &str = "config/scenes/finger_block_sff.json";
const SCENE_LLF: &str = "config/scenes/finger_block_llf.json";

/// Half the block's side (m): object frame at the block's centre.
const HALF: f64 = 0.05;

/// One simulated tick of the truth trace.
#[derive(Debug, Clone)]
struct Tick {
    object: [f64; 3],
    hand: [f64; 3],
    contacts: Vec<Value>,
}

/// Runs sim + action publisher + executor in lockstep for `ticks` ticks on `world` with the
/// action planned for `scene`; returns the raw truth trace.
fn run_lockstep(tag: &str, scene: &str, world: &str, ticks: u64) -> String {
    let dir = TempDir::new(tag);
    let plan = plan_file(scene, &dir);
    let trace = dir.file("truth.jsonl");
    let iso = IsolatedPrefix::new(tag);
    let prefix = iso.prefix();
    let ticks = ticks.to_string();
    let trace_arg = trace.to_str().expect("utf-8 path");
    let extra = [
        "--world",
        world,
        "--trace",
        trace_arg,
        "--max-ticks",
        &ticks,
    ];
    let mut sim = lockstep_sim(SETUP, &extra, prefix);
    let mut action = fixed_action(&plan, prefix);
    let mut executor = lockstep_executor(SETUP, prefix);
    let sim_status = sim.wait_exit(Duration::from_secs(300));
    assert!(sim_status.success(), "sim failed:\n{}", sim.stderr());
    executor.signal("INT");
    let exec_status = executor.wait_exit(Duration::from_secs(30));
    assert!(exec_status.success(), "executor:\n{}", executor.stderr());
    action.signal("INT");
    let action_status = action.wait_exit(Duration::from_secs(30));
    assert!(
        action_status.success(),
        "action publisher:\n{}",
        action.stderr()
    );
    std::fs::read_to_string(&trace).expect("the simulator wrote its trace")
}

fn parse(trace: &str) -> Vec<Tick> {
    trace
        .lines()
        .map(|line| {
            let v: Value = serde_json::from_str(line).expect("a JSON line");
            let pose = |key: &str| -> [f64; 3] {
                let p = &v[key];
                [0, 1, 2].map(|i| {
                    p[i].as_f64()
                        .unwrap_or_else(|| panic!("{key}[{i}]: {line}"))
                })
            };
            Tick {
                object: pose("world_from_object"),
                hand: pose("world_from_tip"),
                contacts: v["contacts"].as_array().cloned().unwrap_or_default(),
            }
        })
        .collect()
}

/// A point given in the object frame, in the world, at object pose `o`.
fn to_world(o: &[f64; 3], p: [f64; 2]) -> [f64; 2] {
    let (s, c) = o[2].sin_cos();
    [o[0] + c * p[0] - s * p[1], o[1] + s * p[0] + c * p[1]]
}

/// A world point in the object frame at object pose `o`.
fn to_object(o: &[f64; 3], p: [f64; 2]) -> [f64; 2] {
    let (s, c) = o[2].sin_cos();
    let (dx, dy) = (p[0] - o[0], p[1] - o[1]);
    [c * dx + s * dy, -s * dx + c * dy]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Mode letters the truth gave the contact at object vertex `vertex` (on the table).
fn vertex_letters(ticks: &[Tick], vertex: u64) -> String {
    ticks
        .iter()
        .filter_map(|t| {
            t.contacts.iter().find(|c| {
                c["feature"]["pair"] == "vertex_on_segment"
                    && c["feature"]["vertex"].as_u64() == Some(vertex)
            })
        })
        .filter_map(|c| c["letter"].as_str().map(str::to_owned))
        .collect()
}

#[test]
fn sff_pivots_the_block_about_its_left_corner() {
    let ticks = parse(&run_lockstep("sff", SCENE_SFF, WORLD_PIVOT, 1_100));
    let (first, last) = (&ticks[0], ticks.last().expect("ticks"));
    let angle = last.object[2] - first.object[2];
    // The left bottom corner, vertex 0, is the pivot (e2 of the scene).
    let corner = [-HALF, -HALF];
    let corner_moved = dist(
        to_world(&first.object, corner),
        to_world(&last.object, corner),
    );
    // Finger slip: the fingertip in the object frame.
    let slip = dist(
        to_object(&first.object, [first.hand[0], first.hand[1]]),
        to_object(&last.object, [last.hand[0], last.hand[1]]),
    );
    eprintln!(
        "sff: rotated {:.2}°, pivot corner moved {:.3} mm, finger slipped {:.3} mm",
        angle.to_degrees(),
        corner_moved * 1e3,
        slip * 1e3
    );
    assert!(angle >= 10f64.to_radians(), "rotated only {angle} rad");
    assert!(corner_moved < 1e-3, "pivot corner moved {corner_moved} m");
    assert!(slip < 1e-3, "finger slipped {slip} m");
    // The truth saw the pivot corner stick throughout.
    let letters = vertex_letters(&ticks, 0);
    assert!(
        !letters.is_empty() && letters.chars().all(|c| c == 'f'),
        "{letters}"
    );
}

#[test]
fn llf_slides_the_block_left_without_turning_it() {
    let ticks = parse(&run_lockstep("llf", SCENE_LLF, WORLD_SLIDE, 500));
    let (first, last) = (&ticks[0], ticks.last().expect("ticks"));
    let dx = last.object[0] - first.object[0];
    let turned = (last.object[2] - first.object[2]).abs();
    eprintln!(
        "llf: slid {:.2} cm, turned {:.3}°",
        dx * 100.0,
        turned.to_degrees()
    );
    assert!(dx <= -0.03, "slid only {dx} m");
    assert!(turned < 1f64.to_radians(), "turned {turned} rad");
    let letters = vertex_letters(&ticks, 0);
    assert!(
        letters.contains('l'),
        "the left corner slid left: {letters}"
    );
}

#[test]
fn sff_on_a_slippery_table_slides_the_pivot_corner() {
    // The static analysis: with μ = 0.25 "sff" has no positive margin (not a candidate).
    let text = std::fs::read_to_string(workspace().join(SCENE_SFF)).expect("scene");
    let slippery = text.replace("\"mu\": 0.8", "\"mu\": 0.25");
    let candidates = |json: &str| {
        let scene = Scene::from_json(json).expect("scene");
        let modes = analyze_modes(&scene, &AnalysisSettings::default());
        modes
            .candidates
            .iter()
            .map(|&i| modes.modes[i].mode.to_string())
            .collect::<Vec<_>>()
    };
    assert!(candidates(&text).contains(&"sff".to_owned()));
    assert!(!candidates(&slippery).contains(&"sff".to_owned()));

    let ticks = parse(&run_lockstep("slip", SCENE_SFF, WORLD_SLIPPERY, 600));
    let (first, last) = (&ticks[0], ticks.last().expect("ticks"));
    let corner = [-HALF, -HALF];
    let corner_moved = dist(
        to_world(&first.object, corner),
        to_world(&last.object, corner),
    );
    let letters = vertex_letters(&ticks, 0);
    eprintln!(
        "sff on mu 0.25: pivot corner moved {:.2} mm, sliding in {} ticks",
        corner_moved * 1e3,
        letters.chars().filter(|&c| c != 'f').count()
    );
    assert!(
        corner_moved > 2e-3,
        "the pivot corner held: moved {corner_moved} m"
    );
    assert!(
        letters.contains('l') || letters.contains('r'),
        "truth shows the corner sliding: {letters}"
    );
}

#[test]
fn two_lockstep_runs_give_bit_identical_truth() {
    let a = run_lockstep("det_a", SCENE_SFF, WORLD_PIVOT, 300);
    let b = run_lockstep("det_b", SCENE_SFF, WORLD_PIVOT, 300);
    assert_eq!(a.lines().count(), 301, "ticks 0..=300");
    assert!(a == b, "the two truth traces differ");
}
