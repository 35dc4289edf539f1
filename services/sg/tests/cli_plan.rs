//! `sg plan` run as a real process: Algorithm 1 on the paper's Fig. 1 goals P1–P6 and the
//! Fig. 7 finger-on-block scenes (default and `--authors-compat` settings), `--mode`,
//! the HFVC invariants, determinism across processes, `--repeat`, `--format table`, and the
//! one-line error reports.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use serde_json::Value;

mod common;

use common::{clean_stdout, sg, workspace};

/// Tolerance on the paper's 6-decimal numbers.
const PAPER_TOLERANCE: f64 = 1e-5;

/// Tolerance on identities the output must satisfy exactly up to rounding.
const IDENTITY_TOLERANCE: f64 = 1e-9;

const P1: &str = "config/scenes/cube_palm_p1_pivot_e2.json";
const P3: &str = "config/scenes/cube_palm_p3_pivot_slide_e2.json";
const P4: &str = "config/scenes/cube_palm_p4_slide_right.json";
const P6: &str = "config/scenes/cube_palm_p6_pivot_slide_e1.json";

const REASONS: [&str; 6] = [
    "goal_inconsistent",
    "no_hfvc",
    "crashing",
    "goal_v_infeasible",
    "f_indistinguishable",
    "not_a_candidate",
];

/// Runs `sg plan ARGS`, asserts a clean success and returns stdout.
fn plan_stdout(args: &[&str]) -> String {
    clean_stdout("plan", args)
}

/// Runs `sg plan ARGS` and returns the parsed report.
fn plan_report(args: &[&str]) -> Value {
    serde_json::from_str(&plan_stdout(args)).expect("sg plan prints JSON")
}

fn strings(value: &Value) -> Vec<String> {
    value
        .as_array()
        .unwrap_or_else(|| panic!("{value} is an array"))
        .iter()
        .map(|m| m.as_str().expect("a string").to_owned())
        .collect()
}

fn numbers(value: &Value) -> Vec<f64> {
    value
        .as_array()
        .unwrap_or_else(|| panic!("{value} is an array"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("{x} is a number")))
        .collect()
}

fn matrix(value: &Value) -> Vec<Vec<f64>> {
    let rows: Vec<Vec<f64>> = value
        .as_array()
        .unwrap_or_else(|| panic!("{value} is an array"))
        .iter()
        .map(numbers)
        .collect();
    assert_eq!(rows.len(), 3, "{value}");
    assert!(rows.iter().all(|r| r.len() == 3), "{value}");
    rows
}

fn number(value: &Value, what: &str) -> f64 {
    value
        .as_f64()
        .unwrap_or_else(|| panic!("{what} is a number, got {value}"))
}

fn assert_close(got: f64, expected: f64, tolerance: f64, what: &str) {
    assert!(
        (got - expected).abs() < tolerance,
        "{what}: {got}, expected {expected}"
    );
}

fn assert_vec_close(got: &[f64], expected: &[f64], tolerance: f64, what: &str) {
    assert_eq!(got.len(), expected.len(), "{what}: {got:?}");
    for (i, (g, e)) in got.iter().zip(expected).enumerate() {
        assert_close(*g, *e, tolerance, &format!("{what}[{i}]"));
    }
}

fn solutions(report: &Value) -> &[Value] {
    report["solutions"]
        .as_array()
        .expect("solutions is an array")
}

fn solution<'a>(report: &'a Value, letters: &str) -> &'a Value {
    solutions(report)
        .iter()
        .find(|s| s["mode"] == letters)
        .unwrap_or_else(|| panic!("{letters} is among the solutions"))
}

fn selected(report: &Value) -> &Value {
    let s = &report["selected"];
    assert!(s.is_object(), "selected is an object: {s}");
    s
}

/// The expected winner of a plan.
struct Winner<'a> {
    mode: &'a str,
    psi: f64,
    /// `None`: no competitor, Φ_c is `null`.
    phi_c: Option<f64>,
    hand_twist: [f64; 3],
    hand_wrench: [f64; 3],
}

/// Asserts the selected entry and its solved twin in `solutions` against `w`.
fn assert_winner(report: &Value, w: &Winner<'_>) {
    assert_eq!(report["status"], "ok");
    let sel = selected(report);
    assert_eq!(sel["mode"], w.mode, "selected");
    assert!(sel.get("status").is_none(), "selected has no status: {sel}");
    assert_close(number(&sel["psi"], "psi"), w.psi, PAPER_TOLERANCE, "psi");
    match w.phi_c {
        Some(phi_c) => assert_close(
            number(&sel["phi_c"], "phi_c"),
            phi_c,
            PAPER_TOLERANCE,
            "phi_c",
        ),
        None => assert!(sel["phi_c"].is_null(), "phi_c {}", sel["phi_c"]),
    }
    assert_vec_close(
        &numbers(&sel["hand_twist"]),
        &w.hand_twist,
        PAPER_TOLERANCE,
        "hand_twist",
    );
    assert_vec_close(
        &numbers(&sel["hand_wrench"]),
        &w.hand_wrench,
        PAPER_TOLERANCE,
        "hand_wrench",
    );
    // The selected entry repeats the winner's solved entry.
    let entry = solution(report, w.mode);
    assert_eq!(entry["status"], "solved");
    let mut without_status = entry.clone();
    without_status
        .as_object_mut()
        .expect("an entry is an object")
        .remove("status");
    assert_eq!(&without_status, sel);
    // Ψ = min(Φ_c, Φ_g), and no solved mode beats the winner.
    let phi_g = number(&sel["phi_g"], "phi_g");
    let phi_c = sel["phi_c"].as_f64().unwrap_or(f64::INFINITY);
    assert_close(w.psi, phi_g.min(phi_c), PAPER_TOLERANCE, "psi = min");
    let best = number(&sel["psi"], "psi");
    for s in solutions(report).iter().filter(|s| s["status"] == "solved") {
        assert!(
            number(&s["psi"], "psi") <= best + 1e-9,
            "{} beats the winner",
            s["mode"]
        );
    }
}

fn p1_winner() -> Winner<'static> {
    Winner {
        mode: "sfff",
        psi: 0.069436,
        phi_c: Some(0.127221),
        hand_twist: [-0.004350, 0.002175, 0.1],
        hand_wrench: [-1.814534, -14.680516, 0.240369],
    }
}

fn p4_winner() -> Winner<'static> {
    Winner {
        mode: "rrff",
        psi: 0.108185,
        phi_c: Some(0.108185),
        hand_twist: [0.1, 0.0, 0.0],
        hand_wrench: [0.0, -14.902745, 0.080088],
    }
}

/// Every entry is `solved` or a known rejection, and rejected ones carry only Φ_g.
fn assert_entries_well_formed(report: &Value) {
    for s in solutions(report) {
        let status = s["status"].as_str().expect("status is a string");
        if status == "solved" {
            for key in ["psi", "phi_g"] {
                number(&s[key], key);
            }
            for key in [
                "hfvc",
                "hand_twist",
                "hand_wrench",
                "twist_basis",
                "wrench_basis",
            ] {
                assert!(!s[key].is_null(), "{}: {key} is null", s["mode"]);
            }
        } else {
            assert!(REASONS.contains(&status), "{}: status {status}", s["mode"]);
            for key in [
                "phi_c",
                "psi",
                "hfvc",
                "hand_twist",
                "hand_wrench",
                "twist_basis",
                "wrench_basis",
            ] {
                assert!(s[key].is_null(), "{}: {key} is {}", s["mode"], s[key]);
            }
            assert_eq!(s["competitors"], Value::Array(Vec::new()));
        }
    }
}

// ---------------------------------------------------------------- the paper's goals

#[test]
fn p1_pivot_about_e2_selects_sfff() {
    let report = plan_report(&[P1]);
    assert_eq!(report["scene"], "cube_palm_p1_pivot_e2");
    assert_eq!(report["enumerated_modes"], 81);
    assert_eq!(strings(&report["candidates"]).len(), 13);
    // With the default settings every candidate is planned, in order.
    let planned: Vec<String> = solutions(&report)
        .iter()
        .map(|s| s["mode"].as_str().expect("mode").to_owned())
        .collect();
    assert_eq!(planned, strings(&report["candidates"]));
    assert!(report.get("timing").is_none(), "no timing without --repeat");
    assert_winner(&report, &p1_winner());
    assert_eq!(
        strings(&selected(&report)["competitors"]),
        ["sfsf", "slff", "rrsf", "llfs", "llff", "ffsf"]
    );
    assert_entries_well_formed(&report);
}

#[test]
fn p1_authors_compat_has_fewer_competitors() {
    let report = plan_report(&[P1, "--authors-compat"]);
    assert_winner(&report, &p1_winner());
    assert_eq!(
        strings(&selected(&report)["competitors"]),
        ["sfsf", "rrsf", "llff", "ffsf"]
    );
    assert_entries_well_formed(&report);
}

#[test]
fn p4_slide_right_selects_rrff() {
    let report = plan_report(&[P4]);
    assert_winner(&report, &p4_winner());
    let fsff = solution(&report, "fsff");
    assert_eq!(fsff["status"], "solved");
    assert_close(
        number(&fsff["psi"], "psi"),
        0.069436,
        PAPER_TOLERANCE,
        "fsff psi",
    );
    for letters in ["rsff", "rrsf"] {
        assert_eq!(
            solution(&report, letters)["status"],
            "f_indistinguishable",
            "{letters}"
        );
    }
    assert_entries_well_formed(&report);
}

#[test]
fn p3_pivot_slide_depends_on_the_settings() {
    let report = plan_report(&[P3]);
    assert_winner(
        &report,
        &Winner {
            mode: "slff",
            psi: 0.069436,
            phi_c: None,
            hand_twist: [-0.121750, 0.010875, 0.5],
            hand_wrench: [0.0, -14.844756, 0.322873],
        },
    );
    assert_eq!(selected(&report)["competitors"], Value::Array(Vec::new()));
    let authors = plan_report(&[P3, "--authors-compat"]);
    assert_eq!(selected(&authors)["mode"], "llff");
    assert_close(
        number(&selected(&authors)["psi"], "psi"),
        0.108185,
        PAPER_TOLERANCE,
        "llff psi",
    );
}

#[test]
fn p6_pivot_slide_depends_on_the_settings() {
    assert_eq!(selected(&plan_report(&[P6]))["mode"], "rsff");
    assert_eq!(
        selected(&plan_report(&[P6, "--authors-compat"]))["mode"],
        "rrff"
    );
}

#[test]
fn finger_block_sff_reproduces_paper_fig7() {
    let report = plan_report(&["config/scenes/finger_block_sff.json"]);
    assert_eq!(report["enumerated_modes"], 27);
    assert_winner(
        &report,
        &Winner {
            mode: "sff",
            psi: 0.261157,
            phi_c: None,
            hand_twist: [-0.01, 0.005, 0.0],
            hand_wrench: [-6.708204, -13.416408, 0.0],
        },
    );
    let hfvc = &selected(&report)["hfvc"];
    assert_eq!(
        (hfvc["n_af"].as_u64(), hfvc["n_av"].as_u64()),
        (Some(2), Some(1))
    );
}

#[test]
fn finger_block_llf_reproduces_paper_fig7() {
    let report = plan_report(&["config/scenes/finger_block_llf.json"]);
    let sel = selected(&report);
    assert_eq!(sel["mode"], "llf");
    assert_close(number(&sel["psi"], "psi"), 0.127023, PAPER_TOLERANCE, "psi");
    assert_vec_close(
        &numbers(&sel["hand_wrench"]),
        &[0.0, -15.0, 0.0],
        PAPER_TOLERANCE,
        "wrench",
    );
    assert_vec_close(
        &numbers(&sel["hand_twist"]),
        &[-0.1, 0.0, 0.0],
        PAPER_TOLERANCE,
        "twist",
    );
}

#[test]
fn scene_without_goal_has_nothing_to_plan() {
    let report = plan_report(&["config/scenes/cube_palm.json"]);
    assert_eq!(report["status"], "no_goal");
    assert_eq!(report["solutions"], Value::Array(Vec::new()));
    assert!(report["selected"].is_null());
    assert_eq!(report["enumerated_modes"], 81);
    assert_eq!(strings(&report["candidates"]).len(), 13);
}

#[test]
fn paper_phi_g_variant_is_accepted() {
    let report = plan_report(&[P1, "--phi-g", "paper"]);
    assert_eq!(strings(&report["candidates"]).len(), 11);
    assert_entries_well_formed(&report);
    assert_eq!(plan_report(&[P1, "--phi-g", "authors"]), plan_report(&[P1]));
}

// ---------------------------------------------------------------- --mode

#[test]
fn mode_sfff_stamps_one_candidate() {
    let report = plan_report(&[P1, "--mode", "sfff"]);
    assert_eq!(solutions(&report).len(), 1);
    assert_eq!(strings(&report["candidates"]).len(), 13);
    assert_winner(&report, &p1_winner());
    // The competitors are still all records: the same as in the full plan.
    assert_eq!(selected(&report), selected(&plan_report(&[P1])));
}

/// `ffff` fixes both corners to the table and the palm to the cube, so the contacts force
/// `V = 0`, which contradicts the goal ω = 0.1: goal-inconsistent. The authors' settings skip
/// that check and hybrid servoing finds nothing left to command.
#[test]
fn mode_ffff_cannot_reach_the_goal() {
    for (args, reason) in [
        (vec![P1, "--mode", "ffff"], "goal_inconsistent"),
        (vec![P1, "--mode", "ffff", "--authors-compat"], "no_hfvc"),
    ] {
        let report = plan_report(&args);
        assert_eq!(report["status"], "no_feasible_mode", "{args:?}");
        assert!(report["selected"].is_null());
        assert_eq!(solutions(&report).len(), 1);
        let entry = &solutions(&report)[0];
        assert_eq!(entry["mode"], "ffff");
        assert_eq!(entry["status"], reason, "{args:?}");
        assert_close(
            number(&entry["phi_g"], "phi_g"),
            0.273007,
            PAPER_TOLERANCE,
            "phi_g",
        );
        assert_entries_well_formed(&report);
    }
}

#[test]
fn mode_that_is_not_a_candidate_is_reported() {
    // `ssss` leaves the cube free: not F-feasible, so not among the records.
    let report = plan_report(&[P1, "--mode", "ssss"]);
    assert_eq!(report["status"], "no_feasible_mode");
    let entry = &solutions(&report)[0];
    assert_eq!(entry["status"], "not_a_candidate");
    assert!(entry["phi_g"].is_null(), "{entry}");
}

// ---------------------------------------------------------------- HFVC invariants

#[test]
fn hfvc_bases_are_consistent_with_the_commands() {
    let scenes = [
        P1,
        "config/scenes/cube_palm_p2_pivot_e1.json",
        P3,
        P4,
        "config/scenes/cube_palm_p5_slide_left.json",
        P6,
        "config/scenes/fig9_step_crawling.json",
        "config/scenes/finger_block_sff.json",
        "config/scenes/finger_block_llf.json",
    ];
    let mut checked = 0;
    for scene in scenes {
        for extra in [None, Some("--authors-compat")] {
            let mut args = vec![scene];
            args.extend(extra);
            let report = plan_report(&args);
            assert_eq!(report["status"], "ok", "{args:?}");
            let entries = solutions(&report)
                .iter()
                .filter(|s| s["status"] == "solved")
                .chain([selected(&report)]);
            for entry in entries {
                let what = format!("{args:?} {}", entry["mode"]);
                assert_hfvc_invariants(entry, &what);
                checked += 1;
            }
        }
    }
    assert!(checked >= 36, "{checked} entries checked");
}

fn assert_hfvc_invariants(entry: &Value, what: &str) {
    let hfvc = &entry["hfvc"];
    let n_af = usize::try_from(hfvc["n_af"].as_u64().expect("n_af")).expect("small");
    let n_av = usize::try_from(hfvc["n_av"].as_u64().expect("n_av")).expect("small");
    assert_eq!(n_af + n_av, 3, "{what}");
    let r = matrix(&hfvc["R_a"]);
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| r[i][k] * r[j][k]).sum();
            let identity = if i == j { 1.0 } else { 0.0 };
            assert_close(
                dot,
                identity,
                IDENTITY_TOLERANCE,
                &format!("{what}: (R Rᵀ)[{i}][{j}]"),
            );
        }
    }
    let w_av = numbers(&hfvc["w_av"]);
    let eta_af = numbers(&hfvc["eta_af"]);
    assert_eq!((w_av.len(), eta_af.len()), (n_av, n_af), "{what}");
    assert!(w_av.iter().all(|&w| w >= 0.0), "{what}: w_av {w_av:?}");
    let mul = |m: &[Vec<f64>], v: &[f64]| -> Vec<f64> {
        m.iter()
            .map(|row| row.iter().zip(v).map(|(a, b)| a * b).sum())
            .collect()
    };
    let twist_coords = mul(
        &matrix(&entry["twist_basis"]),
        &numbers(&entry["hand_twist"]),
    );
    let mut expected = vec![0.0; n_af];
    expected.extend(&w_av);
    assert_vec_close(
        &twist_coords,
        &expected,
        IDENTITY_TOLERANCE,
        &format!("{what}: T V_T"),
    );
    let wrench_coords = mul(
        &matrix(&entry["wrench_basis"]),
        &numbers(&entry["hand_wrench"]),
    );
    let mut expected = eta_af.clone();
    expected.extend(vec![0.0; n_av]);
    assert_vec_close(
        &wrench_coords,
        &expected,
        IDENTITY_TOLERANCE,
        &format!("{what}: T F_T"),
    );
}

// ---------------------------------------------------------------- determinism, timing, table

#[test]
fn output_is_byte_identical_across_processes() {
    let first = plan_stdout(&[P4]);
    for i in 1..10 {
        assert_eq!(plan_stdout(&[P4]), first, "process {i} differs");
    }
    assert!(
        !first.contains("NaN") && !first.contains("Infinity"),
        "{first}"
    );
}

#[test]
fn repeat_adds_timing() {
    let report = plan_report(&[P1, "--repeat", "20"]);
    let timing = &report["timing"];
    assert_eq!(timing["runs"], 20);
    let median = number(&timing["median_us"], "median_us");
    let p90 = number(&timing["p90_us"], "p90_us");
    assert!(median > 0.0, "median {median}");
    assert!(p90 >= median, "p90 {p90} < median {median}");
    // The printed plan is the same as without --repeat.
    let mut without = report.clone();
    without
        .as_object_mut()
        .expect("the report is an object")
        .remove("timing");
    assert_eq!(without, plan_report(&[P1]));
    // --repeat also works with --mode.
    let stamped = plan_report(&[P1, "--mode", "sfff", "--repeat", "3"]);
    assert_eq!(stamped["timing"]["runs"], 3);
}

#[test]
fn repeat_zero_is_a_usage_error() {
    let out = sg(&["plan", P1, "--repeat", "0"]);
    assert_eq!(out.status.code(), Some(2), "clap usage errors exit 2");
    assert!(out.stdout.is_empty());
}

#[test]
fn table_format_is_human_readable() {
    let text = plan_stdout(&[P4, "--format", "table"]);
    assert!(!text.starts_with('{'), "{text}");
    let header = text.lines().next().expect("a header line");
    assert!(
        header.contains("cube_palm_p4_slide_right") && header.contains("rrff"),
        "{header}"
    );
    assert!(
        text.lines()
            .any(|l| l.starts_with("rrff") && l.contains("solved")),
        "{text}"
    );
    assert!(text.contains("R_a") && text.contains("w_av"), "{text}");
    let no_goal = plan_stdout(&["config/scenes/cube_palm.json", "--format", "table"]);
    assert!(no_goal.contains("no_goal"), "{no_goal}");
}

// ---------------------------------------------------------------- errors

/// A fresh path in the temp directory, unique to this process and call.
fn temp_path(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("sg_cli_plan_{}_{n}_{tag}.json", std::process::id()))
}

/// A temp file removed when dropped.
struct TempFile(PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Runs `sg plan ARGS`, asserts exit 1 with one `error: ` line containing every needle, and
/// returns the line.
fn assert_plan_fails(args: &[&str], needles: &[&str]) -> String {
    let mut all = vec!["plan"];
    all.extend_from_slice(args);
    let out = sg(&all);
    assert_eq!(out.status.code(), Some(1), "sg {all:?}: {:?}", out.status);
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
    for needle in needles {
        assert!(line.contains(needle), "{line:?} lacks {needle:?}");
    }
    for bad in ["panicked", "RUST_BACKTRACE", "stack backtrace"] {
        assert!(!line.contains(bad), "{line:?}");
    }
    line.to_owned()
}

#[test]
fn bad_mode_letters_are_one_line_error() {
    assert_plan_fails(&[P1, "--mode", "sfx"], &[P1, "sfx", "'x'"]);
}

#[test]
fn wrong_mode_length_is_one_line_error() {
    assert_plan_fails(
        &[P1, "--mode", "sff"],
        &[P1, "sff", "3 letters", "4 contacts"],
    );
}

#[test]
fn missing_file_is_one_line_error() {
    let path = temp_path("missing");
    assert!(!path.exists());
    let text = path.to_str().expect("temp paths are UTF-8");
    let line = assert_plan_fails(&[text], &[text]);
    assert!(
        line.contains("No such file") || line.contains("not found"),
        "{line:?}"
    );
}

#[test]
fn zero_normal_is_one_line_error() {
    let source = std::fs::read_to_string(workspace().join(P1)).expect("P1 is readable");
    let mut scene: Value = serde_json::from_str(&source).expect("P1 is JSON");
    scene["env_contacts"][0]["n"] = serde_json::json!([0.0, 0.0]);
    let file = TempFile(temp_path("zero_normal"));
    std::fs::write(&file.0, serde_json::to_string_pretty(&scene).expect("JSON"))
        .expect("the temp file is written");
    let text = file.0.to_str().expect("temp paths are UTF-8");
    assert_plan_fails(&[text], &[text, "env_contacts[0].n", "zero length"]);
}

// ---------------------------------------------------------------- errors that name what is wrong

/// P1 with `edit` applied, written to a temp file.
fn edited_p1(tag: &str, edit: impl FnOnce(&mut Value)) -> TempFile {
    let source = std::fs::read_to_string(workspace().join(P1)).expect("P1 is readable");
    let mut scene: Value = serde_json::from_str(&source).expect("P1 is JSON");
    edit(&mut scene);
    let file = TempFile(temp_path(tag));
    std::fs::write(&file.0, serde_json::to_string_pretty(&scene).expect("JSON"))
        .expect("the temp file is written");
    file
}

/// The length of the longest run of digits in `text`: a number echoed in full is hundreds.
fn longest_digit_run(text: &str) -> usize {
    text.split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}

#[test]
fn a_goal_of_1e308_is_refused_naming_the_field_not_planned_ok() {
    let file = edited_p1("huge_b", |s| s["goal"]["b"] = serde_json::json!([1e308]));
    let text = file.0.to_str().expect("temp paths are UTF-8");
    let line = assert_plan_fails(
        &[text],
        &[
            &format!("{text}: goal.b[0]: 1e308 asks for more than any motion"),
            "|V| ≤ 1000",
        ],
    );
    assert!(longest_digit_run(&line) < 20, "{line}");
}

#[test]
fn an_out_of_range_characteristic_length_is_refused_naming_the_field() {
    let file = edited_p1("tiny_l", |s| {
        s["characteristic_length"] = serde_json::json!(5e-324)
    });
    let text = file.0.to_str().expect("temp paths are UTF-8");
    assert_plan_fails(
        &[text],
        &[&format!(
            "{text}: characteristic_length: 5e-324 is outside 0.001 to 10 m, the sane range"
        )],
    );
}

#[test]
fn positions_and_friction_out_of_range_are_refused_naming_the_field() {
    let file = edited_p1("far", |s| s["hand_pose"]["p"][1] = serde_json::json!(1e308));
    let text = file.0.to_str().expect("temp paths are UTF-8");
    assert_plan_fails(
        &[text],
        &[&format!(
            "{text}: hand_pose.p[1]: 1e308 is outside ±10 m, the workspace bound"
        )],
    );
    let file = edited_p1("sticky", |s| {
        s["env_contacts"][1]["mu"] = serde_json::json!(1e6)
    });
    let text = file.0.to_str().expect("temp paths are UTF-8");
    assert_plan_fails(&[text], &["env_contacts[1].mu: 1000000 is above 10"]);
}

#[test]
fn json_syntax_errors_give_file_line_and_column() {
    let file = TempFile(temp_path("key"));
    std::fs::write(&file.0, "{\n  \"name\": \"x\",\n  5: 1\n}\n").expect("written");
    let text = file.0.to_str().expect("temp paths are UTF-8");
    let line = assert_plan_fails(&[text], &[&format!("{text}:3:3: key must be a string")]);
    assert!(!line.contains("?:"), "no unknown path: {line}");
    // A type error gives the position and the field.
    let file = edited_p1("type", |s| {
        s["env_contacts"][0]["mu"] = serde_json::json!("high")
    });
    let text = file.0.to_str().expect("temp paths are UTF-8");
    let line = assert_plan_fails(
        &[text],
        &["env_contacts[0].mu: invalid type: string \"high\""],
    );
    assert!(line.starts_with(&format!("error: {text}:")), "{line}");
}

/// Every number of a report entry that must be finite, as `(path, value)`; `phi_c` may be
/// null (Φ_c = ∞: no competitors).
fn nulls_in(entry: &Value, path: &str, out: &mut Vec<String>) {
    match entry {
        Value::Null => out.push(path.to_owned()),
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                nulls_in(item, &format!("{path}[{i}]"), out);
            }
        }
        Value::Object(map) => {
            for (key, item) in map {
                if key != "phi_c" {
                    nulls_in(item, &format!("{path}.{key}"), out);
                }
            }
        }
        _ => {}
    }
}

#[test]
fn no_ok_plan_of_a_mutated_scene_has_a_non_finite_number() {
    let source = std::fs::read_to_string(workspace().join(P1)).expect("P1 is readable");
    let scene: Value = serde_json::from_str(&source).expect("P1 is JSON");
    // JSON pointers to every kind of number of the scene.
    let mut fields: Vec<String> = Vec::new();
    for list in ["env_contacts", "hand_contacts"] {
        for i in 0..2 {
            fields.push(format!("/{list}/{i}/p/0"));
            fields.push(format!("/{list}/{i}/p/1"));
            fields.push(format!("/{list}/{i}/mu"));
        }
    }
    for field in [
        "/hand_pose/theta",
        "/goal/b/0",
        "/goal/G/0/2",
        "/force_magnitude",
    ] {
        fields.push(field.to_owned());
    }
    let mut refused = 0;
    for field in &fields {
        for x in [1e308, -1e308, 1e154, 5e-324] {
            let mut mutated = scene.clone();
            *mutated.pointer_mut(field).expect("a number of P1") = x.into();
            let file = TempFile(temp_path("mutated"));
            std::fs::write(&file.0, mutated.to_string()).expect("written");
            let text = file.0.to_str().expect("temp paths are UTF-8");
            let out = sg(&["plan", text]);
            let what = format!("{field} = {x:e}");
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(!stderr.contains("panicked"), "{what}: {stderr}");
            if !out.status.success() {
                refused += 1;
                assert!(
                    stderr.starts_with(&format!("error: {text}: ")),
                    "{what}: {stderr}"
                );
                assert!(longest_digit_run(&stderr) < 20, "{what}: {stderr}");
                continue;
            }
            let report: Value = serde_json::from_slice(&out.stdout).expect("JSON");
            let mut nulls = Vec::new();
            if report["status"] == "ok" {
                nulls_in(&report["selected"], "selected", &mut nulls);
            }
            for entry in solutions(&report)
                .iter()
                .filter(|e| e["status"] == "solved")
            {
                nulls_in(entry, "solution", &mut nulls);
            }
            assert!(nulls.is_empty(), "{what}: non-finite numbers at {nulls:?}");
        }
    }
    assert!(refused > 20, "only {refused} mutated scenes were refused");
}
