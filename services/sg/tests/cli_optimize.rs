//! `sg optimize` end to end: the authors' Fig. 8 runs from the shipped finger-block scenes, the
//! exact gradient, and bad input.

mod common;

use common::{clean_stdout, sg};

fn json(args: &[&str]) -> serde_json::Value {
    let (subcommand, rest) = args.split_first().expect("a subcommand");
    serde_json::from_str(&clean_stdout(subcommand, rest)).expect("JSON on stdout")
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().expect("a number")
}

#[test]
fn the_llf_run_of_fig_8() {
    let d = json(&[
        "optimize",
        "config/scenes/finger_block_llf.json",
        "--mode",
        "llf",
        "--param",
        "hand0.x",
    ]);
    let it = d["iterations"].as_array().expect("iterations");
    assert_eq!(it.len(), 200);
    // Appendix C rows 1 and 200, and the recorded maximum (iteration 108).
    assert!((f(&it[0]["phi_g"]) - 0.127022574839).abs() < 1e-9);
    assert!((f(&it[1]["params"]["hand0.x"]) - 0.000165159743).abs() < 1e-9);
    assert!((f(&it[199]["phi_g"]) - 0.298540935400).abs() < 1e-8);
    assert!((f(&d["final_params"]["hand0.x"]) - 0.027517409979).abs() < 1e-9);
    assert!((f(&d["best"]["phi_g"]) - 0.299612512).abs() < 1e-8);
    assert_eq!(d["best"]["i"], 107);
    assert_eq!(d["stop"], "iteration_limit");
    assert_eq!(d["gradient"], "authors");
}

#[test]
fn the_sff_run_of_fig_8() {
    let d = json(&[
        "optimize",
        "config/scenes/finger_block_sff.json",
        "--mode",
        "sff",
        "--param",
        "hand0.x",
    ]);
    assert!((f(&d["final_params"]["hand0.x"]) + 0.045958549339).abs() < 1e-9);
    assert!((f(&d["best"]["phi_g"]) - 0.715704744).abs() < 1e-8);
    assert_eq!(d["best"]["i"], 79);
}

#[test]
fn exact_gradient_with_backtracking_and_a_plateau_stop() {
    let d = json(&[
        "optimize",
        "config/scenes/finger_block_llf.json",
        "--mode",
        "llf",
        "--param",
        "hand0.x",
        "--param",
        "hand0.mu",
        "--gradient",
        "exact",
        "--backtracking",
        "--plateau",
        "30",
    ]);
    assert_eq!(d["gradient"], "exact");
    assert_eq!(d["stop"], "plateau");
    let it = d["iterations"].as_array().expect("iterations");
    assert!(it.len() < 200);
    // Both parameters are reported, in the order given (checked on the text: a parsed JSON
    // object sorts its keys).
    assert!(it[0]["params"]["hand0.mu"].is_number());
    let out = sg(&[
        "optimize",
        "config/scenes/finger_block_llf.json",
        "--mode",
        "llf",
        "--param",
        "hand0.x",
        "--param",
        "hand0.mu",
        "--gradient",
        "exact",
        "--iters",
        "1",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    let (x, mu) = (
        text.find("\"hand0.x\"").expect("x"),
        text.find("\"hand0.mu\"").expect("mu"),
    );
    assert!(x < mu, "{text}");
    assert!(f(&d["best"]["phi_g"]) >= 0.2996);
}

#[test]
fn bad_input_is_one_line_and_a_failure() {
    for (args, needle) in [
        (vec!["--param", "hand9.x", "--mode", "llf"], "hand9.x"),
        (vec!["--param", "hand0.q", "--mode", "llf"], "hand0.q"),
        (
            vec!["--param", "hand0.mu", "--mode", "llf"],
            "exact gradient",
        ),
        (
            vec!["--param", "hand0.x", "--mode", "ll"],
            "mode \"ll\" has 2 letters",
        ),
        (vec!["--param", "hand0.x", "--mode", "llx"], "\"llx\""),
    ] {
        let mut all = vec!["optimize", "config/scenes/finger_block_llf.json"];
        all.extend(args);
        let out = sg(&all);
        assert!(!out.status.success(), "{all:?}");
        assert!(out.stdout.is_empty());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.starts_with("error: ") && err.contains(needle), "{err}");
    }
    // An error of Algorithm 2 itself names the scene file.
    let out = sg(&[
        "optimize",
        "config/scenes/finger_block_llf.json",
        "--param",
        "hand0.mu",
        "--mode",
        "llf",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with("error: config/scenes/finger_block_llf.json: "),
        "{err}"
    );
}

#[test]
fn svg_shows_the_margin_and_the_parameter_against_iteration() {
    let path = std::env::temp_dir().join(format!("sg-optimize-{}.svg", std::process::id()));
    let path_text = path.to_string_lossy().into_owned();
    let out = sg(&[
        "optimize",
        "config/scenes/finger_block_sff.json",
        "--mode",
        "sff",
        "--param",
        "hand0.x",
        "--svg",
        &path_text,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(&path).expect("the SVG was written");
    std::fs::remove_file(&path).expect("removable");
    assert!(svg.trim_start().starts_with("<svg") || svg.trim_start().starts_with("<?xml"));
    assert!(svg.trim_end().ends_with("</svg>"));
    for text in ["Φ_g", "hand0.x", "iteration", "finger_block_sff", "best"] {
        assert!(svg.contains(text), "missing {text}");
    }
    // Two curves of 200 points each (Φ_g and x) are polylines.
    assert!(svg.matches("<polyline").count() >= 2);
}
