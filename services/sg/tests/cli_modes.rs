//! `sg modes` run as a real process: the paper's worked examples from the shipped scene files
//! (Fig. 1 cube on a palm, Fig. 7 finger on a block), the `--phi-g paper` variant, and the
//! one-line error reports for unusable scene files.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::Value;

mod common;

use common::{clean_stdout, sg, workspace};

const PHI_TOLERANCE: f64 = 1e-6;

/// Runs `sg modes ARGS`, asserts a clean success and returns the parsed report.
fn modes_report(args: &[&str]) -> Value {
    serde_json::from_str(&clean_stdout("modes", args)).expect("sg modes prints JSON")
}

fn candidates(report: &Value) -> Vec<String> {
    report["candidates"]
        .as_array()
        .expect("candidates is an array")
        .iter()
        .map(|m| m.as_str().expect("a candidate is a string").to_owned())
        .collect()
}

fn modes(report: &Value) -> &[Value] {
    report["modes"].as_array().expect("modes is an array")
}

fn mode<'a>(report: &'a Value, letters: &str) -> &'a Value {
    modes(report)
        .iter()
        .find(|m| m["mode"] == letters)
        .unwrap_or_else(|| panic!("mode {letters} is in the report"))
}

fn assert_phi(report: &Value, expected: &[(&str, f64)]) {
    for &(letters, phi) in expected {
        let entry = mode(report, letters);
        assert_eq!(entry["f_feasible"], true, "{letters} is F-feasible");
        let got = entry["phi_g"]
            .as_f64()
            .unwrap_or_else(|| panic!("{letters}: phi_g is a number, got {}", entry["phi_g"]));
        assert!(
            (got - phi).abs() < PHI_TOLERANCE,
            "{letters}: phi_g {got}, expected {phi}"
        );
    }
}

/// Every mode outside the candidates is not F-feasible, has no Φ_g and no cone.
fn assert_non_candidates_infeasible(report: &Value) {
    let cands = candidates(report);
    let mut infeasible = 0;
    for entry in modes(report) {
        let letters = entry["mode"].as_str().expect("mode is a string");
        if cands.iter().any(|c| c == letters) {
            continue;
        }
        assert_eq!(entry["f_feasible"], false, "{letters} is not F-feasible");
        assert!(
            entry["phi_g"].is_null(),
            "{letters}: phi_g {}",
            entry["phi_g"]
        );
        assert_eq!(
            entry["cone"].as_array().map(Vec::len),
            Some(0),
            "{letters}: cone {}",
            entry["cone"]
        );
        infeasible += 1;
    }
    assert_eq!(infeasible, modes(report).len() - cands.len());
}

fn assert_unit_rays(entry: &Value, count: usize) {
    let rays = entry["cone"].as_array().expect("cone is an array");
    assert_eq!(rays.len(), count, "rays of {}", entry["mode"]);
    for ray in rays {
        let xyz: Vec<f64> = ray
            .as_array()
            .expect("a ray is an array")
            .iter()
            .map(|x| x.as_f64().expect("a ray entry is a number"))
            .collect();
        assert_eq!(xyz.len(), 3, "ray {ray}");
        let norm = xyz.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-9, "ray {ray} has length {norm}");
    }
}

const CUBE_CANDIDATES: [&str; 13] = [
    "sfsf", "sfff", "slff", "fsfs", "fsff", "rsff", "rrsf", "rrff", "llfs", "llff", "ffsf", "fffs",
    "ffff",
];

#[test]
fn cube_palm_reproduces_paper_fig1() {
    let report = modes_report(&["config/scenes/cube_palm.json"]);
    assert_eq!(report["scene"], "cube_palm");
    assert_eq!(report["enumerated_modes"], 81);
    assert_eq!(modes(&report).len(), 81);
    assert_eq!(candidates(&report), CUBE_CANDIDATES);
    assert_phi(
        &report,
        &[
            ("sfsf", 0.249470),
            ("sfff", 0.069436),
            ("slff", 0.069436),
            ("fsfs", 0.249470),
            ("fsff", 0.069436),
            ("rsff", 0.069436),
            ("rrsf", 0.068202),
            ("rrff", 0.208308),
            ("llfs", 0.068202),
            ("llff", 0.208308),
            ("ffsf", 0.066254),
            ("fffs", 0.066254),
            ("ffff", 0.273007),
        ],
    );
    assert_non_candidates_infeasible(&report);
    assert_unit_rays(mode(&report, "ffff"), 6);
    for letters in CUBE_CANDIDATES {
        let rays = mode(&report, letters)["cone"]
            .as_array()
            .map(Vec::len)
            .expect("cone is an array");
        assert!(rays >= 1, "{letters} is a candidate with an empty cone");
    }
}

#[test]
fn cube_palm_mode_names_are_unique_and_well_formed() {
    let report = modes_report(&["config/scenes/cube_palm.json"]);
    let mut names: Vec<&str> = modes(&report)
        .iter()
        .map(|m| m["mode"].as_str().expect("mode is a string"))
        .collect();
    for name in &names {
        assert_eq!(name.len(), 4, "{name}");
        assert!(name.chars().all(|c| "sfrl".contains(c)), "{name}");
    }
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), 81);
}

#[test]
fn cube_palm_paper_phi_g_variant() {
    let report = modes_report(&["config/scenes/cube_palm.json", "--phi-g", "paper"]);
    assert_eq!(report["enumerated_modes"], 81);
    assert_phi(
        &report,
        &[("ffff", 0.276518), ("sfff", 0.069492), ("slff", 0.0)],
    );
    let cands = candidates(&report);
    assert_eq!(cands.len(), 11, "{cands:?}");
    assert!(
        !cands.iter().any(|c| c == "slff" || c == "rsff"),
        "{cands:?}"
    );
    // The default is the authors' variant.
    let explicit = modes_report(&["config/scenes/cube_palm.json", "--phi-g", "authors"]);
    assert_eq!(explicit, modes_report(&["config/scenes/cube_palm.json"]));
}

#[test]
fn finger_block_sff_reproduces_paper_fig7() {
    let report = modes_report(&["config/scenes/finger_block_sff.json"]);
    assert_eq!(report["enumerated_modes"], 27);
    assert_eq!(candidates(&report), ["sff", "fsf", "fff"]);
    assert_phi(
        &report,
        &[("sff", 0.261157), ("fsf", 0.261157), ("fff", 0.478091)],
    );
    assert_non_candidates_infeasible(&report);
}

#[test]
fn finger_block_llf_reproduces_paper_fig7() {
    let report = modes_report(&["config/scenes/finger_block_llf.json"]);
    assert_eq!(report["enumerated_modes"], 27);
    assert_eq!(candidates(&report), ["rrf", "llf", "fff"]);
    assert_phi(
        &report,
        &[("rrf", 0.127023), ("llf", 0.127023), ("fff", 0.409584)],
    );
    assert_non_candidates_infeasible(&report);
}

// ---------------------------------------------------------------- errors

/// A fresh path in the temp directory, unique to this process and call.
fn temp_path(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!(
        "sg_cli_modes_{}_{n}_{tag}.json",
        std::process::id()
    ))
}

/// A temp file removed when dropped.
struct TempFile(PathBuf);

impl TempFile {
    fn new(tag: &str, text: &str) -> Self {
        let path = temp_path(tag);
        std::fs::write(&path, text).expect("the temp file is written");
        Self(path)
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Runs `sg modes PATH`, asserts a clean one-line failure naming the path and every needle,
/// and returns the line.
fn assert_modes_fails(path: &Path, needles: &[&str]) -> String {
    let path_text = path.to_str().expect("temp paths are UTF-8");
    let out = sg(&["modes", path_text]);
    assert!(!out.status.success(), "sg modes {path_text} succeeded");
    assert!(
        matches!(out.status.code(), Some(code) if code != 0),
        "exit status {:?} is a non-zero exit code, not a signal",
        out.status
    );
    assert!(
        out.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let stderr = String::from_utf8(out.stderr).expect("stderr is UTF-8");
    assert!(stderr.ends_with('\n'), "stderr {stderr:?} ends its line");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "stderr is one line: {stderr:?}");
    let line = lines[0];
    assert!(line.starts_with("error: "), "{line:?}");
    assert!(line.contains(path_text), "{line:?} names {path_text}");
    for needle in needles {
        assert!(line.contains(needle), "{line:?} lacks {needle:?}");
    }
    for bad in ["panicked", "RUST_BACKTRACE", "stack backtrace"] {
        assert!(!line.contains(bad), "{line:?}");
    }
    line.to_owned()
}

fn cube_json() -> Value {
    let text = std::fs::read_to_string(workspace().join("config/scenes/cube_palm.json"))
        .expect("the cube scene is readable");
    serde_json::from_str(&text).expect("the cube scene is JSON")
}

#[test]
fn missing_file_is_one_line_error() {
    let path = temp_path("missing");
    assert!(!path.exists());
    let line = assert_modes_fails(&path, &[]);
    assert!(
        line.contains("No such file") || line.contains("not found"),
        "{line:?}"
    );
}

#[test]
fn invalid_json_is_one_line_error() {
    let file = TempFile::new(
        "invalid_json",
        "{\"name\": \"cube\",\n  \"env_contacts\": [\n",
    );
    let line = assert_modes_fails(file.path(), &["EOF while parsing"]);
    let located = format!("{}:3:", file.path().display());
    assert!(
        line.contains(&located),
        "{line:?} gives the position as FILE:LINE:COLUMN"
    );
}

#[test]
fn unknown_field_is_one_line_error() {
    let mut scene = cube_json();
    scene["hand_contacts"][1]["friction"] = Value::from(1.2);
    let file = TempFile::new("unknown_field", &scene.to_string());
    assert_modes_fails(
        file.path(),
        &["hand_contacts[1].friction", "unknown field `friction`"],
    );
}

#[test]
fn zero_normal_is_one_line_error() {
    let mut scene = cube_json();
    scene["env_contacts"][0]["n"] = serde_json::json!([0.0, 0.0]);
    let file = TempFile::new(
        "zero_normal",
        &serde_json::to_string_pretty(&scene).expect("JSON"),
    );
    assert_modes_fails(file.path(), &["env_contacts[0].n", "zero length"]);
}

#[test]
fn unknown_phi_g_variant_is_a_usage_error() {
    let out = sg(&["modes", "config/scenes/cube_palm.json", "--phi-g", "bogus"]);
    assert_eq!(out.status.code(), Some(2), "clap usage errors exit 2");
    assert!(out.stdout.is_empty());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("bogus"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
