//! `sg sweep` run as a real process on the Fig. 9 scene: the JSON shape (ordered `params`,
//! `stable_fraction` consistent with the samples), grids with a dependent bound, ties, `--hfvc`,
//! determinism over seeds and threads, the SVG plot, and the one-line error reports.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::Value;

mod common;

use common::{clean_stdout, sg};

const FIG9: &str = "config/scenes/fig9_step_crawling.json";

/// The Fig. 9 sweep (§11.3) without a sample count.
const FIG9_ARGS: [&str; 7] = [
    FIG9,
    "--mode",
    "llf",
    "--vary",
    "env0.x=-0.2:0.2",
    "--vary",
    "env1.x=-0.2:env0.x",
];

/// Runs `sg sweep ARGS`, asserts a clean success (nothing on stderr: no progress bar into a
/// pipe) and returns stdout.
fn sweep_stdout(args: &[&str]) -> String {
    clean_stdout("sweep", args)
}

fn fig9_args(extra: &[&'static str]) -> Vec<&'static str> {
    let mut args = FIG9_ARGS.to_vec();
    args.extend_from_slice(extra);
    args
}

fn report(args: &[&str]) -> Value {
    serde_json::from_str(&sweep_stdout(args)).expect("sg sweep prints JSON")
}

fn samples(report: &Value) -> &Vec<Value> {
    report["samples"].as_array().expect("samples is an array")
}

fn value(sample: &Value, name: &str) -> f64 {
    sample["params"][name]
        .as_f64()
        .unwrap_or_else(|| panic!("{sample} has {name}"))
}

#[test]
fn json_shape_of_a_small_fig9_sweep() {
    let text = sweep_stdout(&fig9_args(&["--samples", "40", "--seed", "7"]));
    let r: Value = serde_json::from_str(&text).expect("JSON");
    let keys: Vec<&str> = r
        .as_object()
        .expect("an object")
        .keys()
        .map(String::as_str)
        .collect();
    for key in [
        "scene",
        "mode",
        "evaluate",
        "sampling",
        "vary",
        "samples",
        "stable_fraction",
        "nominal",
    ] {
        assert!(keys.contains(&key), "{key} missing from {keys:?}");
    }
    assert!(!keys.contains(&"tie"));
    // Top-level order as documented (top-level keys are indented by two spaces).
    let at = |key: &str| text.find(&format!("\n  \"{key}\":")).expect("printed");
    let order = [
        "scene",
        "mode",
        "evaluate",
        "sampling",
        "vary",
        "samples",
        "stable_fraction",
    ];
    assert!(order.windows(2).all(|w| at(w[0]) < at(w[1])), "{text}");
    assert_eq!(r["scene"], "fig9_step_crawling");
    assert_eq!(r["mode"], "llf");
    assert_eq!(r["evaluate"], "phi_g");
    assert_eq!(
        r["sampling"],
        serde_json::json!({"kind": "uniform", "samples": 40, "seed": 7})
    );
    assert_eq!(r["vary"][1]["high"], "env0.x");

    let list = samples(&r);
    assert_eq!(list.len(), 40);
    let mut stable = 0;
    for s in list {
        let fields: Vec<&String> = s.as_object().expect("object").keys().collect();
        assert_eq!(fields.len(), 3, "params, phi_g, stable only: {s}");
        assert!(s.get("psi").is_none(), "psi only with --hfvc: {s}");
        let params = s["params"].as_object().expect("params is an object");
        assert_eq!(params.len(), 2);
        let (x1, x2) = (value(s, "env0.x"), value(s, "env1.x"));
        assert!(
            (-0.2..0.2).contains(&x1) && (-0.2..=x1).contains(&x2),
            "{s}"
        );
        let is_stable = s["stable"].as_bool().expect("a bool");
        assert_eq!(
            is_stable,
            s["phi_g"].as_f64().is_some_and(|p| p > 1e-7),
            "{s}"
        );
        stable += usize::from(is_stable);
    }
    let fraction = r["stable_fraction"].as_f64().expect("a number");
    assert_eq!(fraction, stable as f64 / 40.0);
    // The params object keeps the --vary order in the printed text.
    let first = text.find("\"params\"").expect("params printed");
    let (a, b) = (
        text[first..].find("\"env0.x\"").expect("env0.x"),
        text[first..].find("\"env1.x\"").expect("env1.x"),
    );
    assert!(a < b, "{}", &text[first..first + 120]);
    // The nominal point is the scene file's.
    let nominal = &r["nominal"];
    assert_eq!(value(nominal, "env0.x"), 0.05);
    assert_eq!(value(nominal, "env1.x"), -0.05);
    let phi = nominal["phi_g"].as_f64().expect("F-feasible");
    assert!((phi - 0.283010).abs() < 1e-6, "{phi}");
    assert_eq!(nominal["stable"], true);
}

#[test]
fn params_follow_the_order_of_the_vary_flags() {
    let text = sweep_stdout(&[
        FIG9,
        "--mode",
        "llf",
        "--vary",
        "hand0.x=-0.02:0.05",
        "--vary",
        "env1.x=-0.2:0.0",
        "--vary",
        "env0.x=0.0:0.2",
        "--samples",
        "3",
    ]);
    let first = text.find("\"params\"").expect("params printed");
    let pos = |name: &str| text[first..].find(&format!("\"{name}\"")).expect("printed");
    assert!(pos("hand0.x") < pos("env1.x") && pos("env1.x") < pos("env0.x"));
}

#[test]
fn same_seed_same_output_for_any_thread_count() {
    let one = sweep_stdout(&fig9_args(&[
        "--samples",
        "200",
        "--seed",
        "3",
        "--threads",
        "1",
    ]));
    let two = sweep_stdout(&fig9_args(&[
        "--samples",
        "200",
        "--seed",
        "3",
        "--threads",
        "2",
    ]));
    let default = sweep_stdout(&fig9_args(&["--samples", "200", "--seed", "3"]));
    assert_eq!(one, two);
    assert_eq!(one, default);
    let other = sweep_stdout(&fig9_args(&["--samples", "200", "--seed", "4"]));
    assert_ne!(one, other);
}

#[test]
fn grid_of_5_gives_25_samples_under_the_bound() {
    let r = report(&fig9_args(&["--grid", "5"]));
    assert_eq!(
        r["sampling"],
        serde_json::json!({"kind": "grid", "per_axis": 5})
    );
    let list = samples(&r);
    assert_eq!(list.len(), 25);
    for (i, row) in list.chunks(5).enumerate() {
        let x1 = -0.2 + 0.1 * i as f64;
        for (j, s) in row.iter().enumerate() {
            assert!((value(s, "env0.x") - x1).abs() < 1e-12, "{s}");
            // env1.x spreads over [−0.2, x1], both ends included.
            let x2 = -0.2 + (x1 + 0.2) * j as f64 / 4.0;
            assert!((value(s, "env1.x") - x2).abs() < 1e-12, "{s}");
        }
    }
    let stable = list.iter().filter(|s| s["stable"] == true).count();
    assert_eq!(r["stable_fraction"].as_f64(), Some(stable as f64 / 25.0));
}

#[test]
fn tie_shifts_both_corners() {
    let r = report(&[
        FIG9,
        "--mode",
        "llf",
        "--vary",
        "env0.x=-0.02:0.12",
        "--tie",
        "env1.x=env0.x-0.1",
        "--grid",
        "15",
    ]);
    assert_eq!(
        r["tie"],
        serde_json::json!([{"name": "env1.x", "leader": "env0.x", "offset": -0.1}])
    );
    for s in samples(&r) {
        let (x1, x2) = (value(s, "env0.x"), value(s, "env1.x"));
        assert!((x2 - (x1 - 0.1)).abs() < 1e-12);
        // Stable exactly while the corners straddle x = 0 (the ≈ ±0.05 m safety range).
        let straddles = x1 > 1e-9 && x2 < -1e-9;
        assert_eq!(s["stable"] == true, straddles, "{s}");
    }
}

#[test]
fn hfvc_reports_psi_under_the_nominal_control() {
    let r = report(&fig9_args(&["--samples", "30", "--seed", "7", "--hfvc"]));
    assert_eq!(r["evaluate"], "psi");
    let nominal = &r["nominal"];
    let (phi, psi) = (
        nominal["phi_g"].as_f64().expect("Φ_g"),
        nominal["psi"].as_f64().expect("Ψ"),
    );
    assert!(psi <= phi + 1e-12 && psi > 0.0, "Ψ {psi}, Φ_g {phi}");
    for s in samples(&r) {
        assert!(
            s.get("psi").is_some(),
            "psi printed (maybe null) with --hfvc: {s}"
        );
        assert_eq!(
            s["stable"] == true,
            s["psi"].as_f64().is_some_and(|p| p > 1e-7),
            "{s}"
        );
    }
}

/// A fresh path in the temp directory, unique to this process and call.
fn temp_path(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("sg_cli_sweep_{}_{n}_{tag}", std::process::id()))
}

/// A temp file removed when dropped.
struct TempFile(PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn svg_plot_is_written() {
    let file = TempFile(temp_path("plot.svg"));
    let path = file.0.to_str().expect("temp paths are UTF-8").to_owned();
    let r = report(&[
        FIG9,
        "--mode",
        "llf",
        "--vary",
        "env0.x=-0.2:0.2",
        "--vary",
        "env1.x=-0.2:env0.x",
        "--samples",
        "60",
        "--svg",
        &path,
    ]);
    let svg = std::fs::read_to_string(&file.0).expect("the SVG is written");
    assert!(
        svg.starts_with("<svg") || svg.starts_with("<?xml"),
        "{}",
        &svg[..80]
    );
    assert!(svg.trim_end().ends_with("</svg>"));
    // 60 samples, the nominal point and the three legend markers.
    assert_eq!(svg.matches("<circle").count(), 60 + 1 + 3);
    for text in [
        "env0.x (m)",
        "env1.x (m)",
        "fig9_step_crawling",
        "mode llf",
        "stable",
        "nominal",
    ] {
        assert!(svg.contains(text), "the SVG lacks {text:?}");
    }
    // Green, red and black dots.
    for color in ["#00963C", "#D22828", "#000000"] {
        assert!(svg.contains(color), "the SVG lacks {color}");
    }
    assert_eq!(samples(&r).len(), 60);
}

// ---------------------------------------------------------------- errors

/// Runs `sg sweep ARGS`, asserts exit 1 with one `error: ` line containing every needle.
fn assert_sweep_fails(args: &[&str], needles: &[&str]) -> String {
    let mut all = vec!["sweep"];
    all.extend_from_slice(args);
    let out = sg(&all);
    assert_eq!(out.status.code(), Some(1), "sg {all:?}: {:?}", out.status);
    assert!(out.stdout.is_empty());
    let stderr = String::from_utf8(out.stderr).expect("stderr is UTF-8");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "stderr is one line: {stderr:?}");
    let line = lines[0];
    assert!(line.starts_with("error: "), "{line:?}");
    for needle in needles {
        assert!(line.contains(needle), "{line:?} lacks {needle:?}");
    }
    assert!(!line.contains("panicked"), "{line:?}");
    line.to_owned()
}

#[test]
fn unknown_parameter_is_one_line_error() {
    assert_sweep_fails(
        &[FIG9, "--mode", "llf", "--vary", "env9.x=-0.2:0.2"],
        &[FIG9, "env9.x", "2 env contacts"],
    );
    assert_sweep_fails(
        &[FIG9, "--mode", "llf", "--vary", "env0.z=-0.2:0.2"],
        &[FIG9, "env0.z"],
    );
}

#[test]
fn malformed_vary_is_one_line_error() {
    for bad in [
        "env0.x",
        "env0.x=0.1",
        "env0.x=low:0.2",
        "env0.x=-0.2:0.2:0.3",
    ] {
        assert_sweep_fails(
            &[FIG9, "--mode", "llf", "--vary", bad],
            &[FIG9, "--vary", bad],
        );
    }
    assert_sweep_fails(
        &[
            FIG9,
            "--mode",
            "llf",
            "--vary",
            "env0.x=0:0.1",
            "--tie",
            "env1.x~env0.x",
        ],
        &[FIG9, "--tie"],
    );
}

#[test]
fn empty_range_is_one_line_error() {
    assert_sweep_fails(
        &[FIG9, "--mode", "llf", "--vary", "env0.x=0.2:-0.2"],
        &[FIG9, "env0.x", "empty"],
    );
    assert_sweep_fails(
        &[FIG9, "--mode", "llf", "--vary", "env0.x=0.1:0.1"],
        &[FIG9, "env0.x", "empty"],
    );
    // A bound varied after the parameter.
    assert_sweep_fails(
        &[
            FIG9,
            "--mode",
            "llf",
            "--vary",
            "env1.x=-0.2:env0.x",
            "--vary",
            "env0.x=-0.2:0.2",
        ],
        &[FIG9, "env1.x", "env0.x", "before"],
    );
}

#[test]
fn bad_mode_is_one_line_error() {
    assert_sweep_fails(
        &[FIG9, "--mode", "llff", "--vary", "env0.x=-0.2:0.2"],
        &[FIG9, "llff", "4 letters", "3 contacts"],
    );
    assert_sweep_fails(
        &[FIG9, "--mode", "llx", "--vary", "env0.x=-0.2:0.2"],
        &[FIG9, "--mode"],
    );
}

#[test]
fn missing_scene_is_one_line_error() {
    let path = temp_path("missing.json");
    let text = path.to_str().expect("temp paths are UTF-8");
    assert_sweep_fails(
        &[text, "--mode", "llf", "--vary", "env0.x=-0.2:0.2"],
        &[text],
    );
}

#[test]
fn hfvc_without_goal_is_one_line_error() {
    assert_sweep_fails(
        &[
            "config/scenes/cube_palm.json",
            "--mode",
            "sfff",
            "--vary",
            "env0.x=0.0:0.04",
            "--hfvc",
        ],
        &["cube_palm.json", "no HFVC", "no_goal"],
    );
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        vec![FIG9, "--vary", "env0.x=-0.2:0.2"],
        vec![FIG9, "--mode", "llf"],
        vec![
            FIG9,
            "--mode",
            "llf",
            "--vary",
            "env0.x=-0.2:0.2",
            "--samples",
            "0",
        ],
        vec![
            FIG9,
            "--mode",
            "llf",
            "--vary",
            "env0.x=-0.2:0.2",
            "--grid",
            "1",
        ],
        vec![
            FIG9,
            "--mode",
            "llf",
            "--vary",
            "env0.x=-0.2:0.2",
            "--grid",
            "4",
            "--seed",
            "3",
        ],
        vec![
            FIG9,
            "--mode",
            "llf",
            "--vary",
            "env0.x=-0.2:0.2",
            "--threads",
            "0",
        ],
    ] {
        let mut all = vec!["sweep"];
        all.extend_from_slice(&args);
        let out = sg(&all);
        assert_eq!(
            out.status.code(),
            Some(2),
            "sg {all:?}: clap usage errors exit 2"
        );
        assert!(out.stdout.is_empty());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.starts_with("error: "), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let out = sg(&["sweep", FIG9, "--vary", "env0.x=-0.2:0.2"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--mode"));
}
