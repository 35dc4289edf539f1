//! `sg plot` run as a real process: the cone pictures of the Fig. 1 cube without a goal and
//! with goal P1 (Algorithm 1 and `--mode`), and the one-line error reports.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

mod common;

use common::{clean_stdout, sg};

const CUBE: &str = "config/scenes/cube_palm.json";
const P1: &str = "config/scenes/cube_palm_p1_pivot_e2.json";

/// The 13 candidate modes of the cube (`ALGORITHMS.md` §11.1).
const CANDIDATES: [&str; 13] = [
    "sfsf", "sfff", "slff", "fsfs", "fsff", "rsff", "rrsf", "rrff", "llfs", "llff", "ffsf", "fffs",
    "ffff",
];

/// P1's V-feasible competitors of sfff under the paper's LP V-test (§11.1).
const P1_COMPETITORS: [&str; 6] = ["sfsf", "slff", "rrsf", "llfs", "llff", "ffsf"];

/// Colour and stroke width used only for the highlighted mode (see `cone_plot`).
const HIGHLIGHT_STROKE: &str = r##"stroke="#C8102E" stroke-width="6""##;
const HIGHLIGHT_FILL: &str = r##"fill="#C8102E""##;
const COMPETITOR_FILL: &str = r##"fill="#762A83""##;

/// A fresh SVG path in the target directory (tests run in parallel).
fn svg_path(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    dir.join(format!("cli_plot_{}_{n}_{name}.svg", std::process::id()))
}

/// Runs `sg plot SCENE ARGS --svg PATH`, asserts a clean success and returns the SVG.
fn plot(scene: &str, args: &[&str], name: &str) -> String {
    let path = svg_path(name);
    let path_text = path.to_str().expect("a UTF-8 path");
    let mut all = vec![scene];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--svg", path_text]);
    let stdout = clean_stdout("plot", &all);
    assert!(stdout.starts_with("wrote "), "{stdout}");
    let svg = std::fs::read_to_string(&path).expect("the SVG was written");
    std::fs::remove_file(&path).expect("the SVG is removed");
    assert_is_svg(&svg);
    svg
}

fn assert_is_svg(svg: &str) {
    let trimmed = svg.trim();
    assert!(
        trimmed.starts_with("<svg") || trimmed.starts_with("<?xml"),
        "not an SVG: {}",
        &trimmed[..trimmed.len().min(80)]
    );
    assert!(trimmed.ends_with("</svg>"), "the SVG is not closed");
    assert_eq!(
        svg.matches("<text").count(),
        svg.matches("</text>").count(),
        "unbalanced <text> elements"
    );
}

/// `(opening tag, content)` of every `<text>` element.
fn texts(svg: &str) -> Vec<(&str, &str)> {
    svg.split("<text")
        .skip(1)
        .filter_map(|rest| {
            let (tag, after) = rest.split_once('>')?;
            let (content, _) = after.split_once("</text>")?;
            Some((tag, content.trim()))
        })
        .collect()
}

/// The opening tags of the `<text>` elements whose content is exactly `label`.
fn labels<'a>(svg: &'a str, label: &str) -> Vec<&'a str> {
    texts(svg)
        .into_iter()
        .filter(|(_, content)| *content == label)
        .map(|(tag, _)| tag)
        .collect()
}

fn assert_cones_and_candidates(svg: &str) {
    for mode in CANDIDATES {
        assert!(!labels(svg, mode).is_empty(), "no label {mode}");
    }
    for cone in ["C_e", "C_h"] {
        assert!(!labels(svg, cone).is_empty(), "no label {cone}");
    }
    // Each candidate's label carries its Φ_g: 13 margins in all, four of them 0.0694.
    let margins = texts(svg)
        .iter()
        .filter(|(_, c)| c.starts_with("Φ_g "))
        .count();
    assert_eq!(margins, 13);
    assert_eq!(
        texts(svg)
            .iter()
            .filter(|(_, c)| *c == "Φ_g 0.0694")
            .count(),
        4
    );
    assert!(svg.contains("gnomonic chart about a = "), "no axis label");
    // The legend says that C_h is minus the hand wrench cone.
    assert!(svg.contains("MINUS the hand wrench cone"));
}

#[test]
fn cube_without_a_goal_draws_the_cones_and_the_13_candidates_only() {
    let svg = plot(CUBE, &[], "cube");
    assert_cones_and_candidates(&svg);
    assert!(
        texts(&svg)
            .iter()
            .any(|(_, c)| c.starts_with("cube_palm: ") && c.contains("no goal")),
        "title"
    );
    assert!(!svg.contains(HIGHLIGHT_STROKE), "nothing is highlighted");
    assert!(!svg.contains(HIGHLIGHT_FILL));
    assert!(!svg.contains(COMPETITOR_FILL));
    assert!(labels(&svg, "η_af").is_empty());
    assert!(labels(&svg, "span F").is_empty());
}

#[test]
fn p1_highlights_sfff_its_competitors_force_plane_and_action() {
    let svg = plot(P1, &[], "p1");
    assert_cones_and_candidates(&svg);
    assert!(
        texts(&svg)
            .iter()
            .any(|(_, c)| c.starts_with("cube_palm_p1_pivot_e2: ")
                && c.contains("Algorithm 1 selects sfff")),
        "title"
    );
    // sfff is drawn (chart, overview, legend) with the highlight stroke, and labelled with it.
    assert!(svg.matches(HIGHLIGHT_STROKE).count() >= 2);
    let sfff = labels(&svg, "sfff");
    assert_eq!(sfff.len(), 1);
    assert!(sfff[0].contains(HIGHLIGHT_FILL), "{}", sfff[0]);
    // Only sfff's two label lines use the highlight as text colour.
    let highlighted: Vec<&str> = texts(&svg)
        .into_iter()
        .filter(|(tag, _)| tag.contains(HIGHLIGHT_FILL))
        .map(|(_, c)| c)
        .collect();
    assert_eq!(highlighted, ["sfff", "Φ_g 0.0694"]);
    // The competitors and only they are labelled in the competitor colour.
    for mode in CANDIDATES {
        let tag = labels(&svg, mode)[0];
        assert_eq!(
            tag.contains(COMPETITOR_FILL),
            P1_COMPETITORS.contains(&mode),
            "{mode}: {tag}"
        );
    }
    // Their cones are dashed segments (many short strokes) and rings in the competitor colour.
    let competitor_strokes = svg.matches(r##"stroke="#762A83""##).count();
    assert!(
        competitor_strokes > 20,
        "{competitor_strokes} competitor strokes"
    );
    assert_eq!(labels(&svg, "η_af").len(), 1);
    assert_eq!(labels(&svg, "span F").len(), 1);
    assert!(svg.contains("n_af = 2"));
    assert!(svg.contains("sfsf, slff, rrsf, llfs, llff, ffsf"));
}

#[test]
fn mode_stamps_that_mode_instead_of_running_algorithm_1() {
    let svg = plot(P1, &["--mode", "sfff"], "p1_sfff");
    assert!(
        texts(&svg)
            .iter()
            .any(|(_, c)| c.contains("WrenchStamping of sfff"))
    );
    assert_eq!(labels(&svg, "η_af").len(), 1);
    // A mode the goal contradicts is still highlighted, without a control.
    let svg = plot(P1, &["--mode", "llff"], "p1_llff");
    assert!(
        texts(&svg)
            .iter()
            .any(|(_, c)| c.contains("WrenchStamping of llff: rejected (goal_inconsistent)"))
    );
    assert!(labels(&svg, "llff")[0].contains(HIGHLIGHT_FILL));
    assert!(labels(&svg, "η_af").is_empty());
    // Without a goal: highlighted, no control.
    let svg = plot(CUBE, &["--mode", "ffsf"], "cube_ffsf");
    assert!(labels(&svg, "ffsf")[0].contains(HIGHLIGHT_FILL));
    assert!(labels(&svg, "η_af").is_empty());
}

/// Asserts exit status 1 with exactly one stderr line containing every one of `expected`.
fn assert_one_line_error(args: &[&str], expected: &[&str]) {
    let out = sg(args);
    assert_eq!(out.status.code(), Some(1), "sg {args:?}");
    assert!(out.stdout.is_empty(), "sg {args:?} wrote to stdout");
    let stderr = String::from_utf8(out.stderr).expect("stderr is UTF-8");
    assert_eq!(stderr.lines().count(), 1, "sg {args:?}: {stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    for e in expected {
        assert!(stderr.contains(e), "sg {args:?}: {stderr:?} lacks {e:?}");
    }
}

#[test]
fn bad_inputs_exit_1_with_one_line() {
    let path = svg_path("bad");
    let svg = path.to_str().expect("a UTF-8 path");
    assert_one_line_error(
        &["plot", "config/scenes/missing.json", "--svg", svg],
        &["missing.json"],
    );
    assert_one_line_error(
        &["plot", P1, "--mode", "sfxf", "--svg", svg],
        &["cube_palm_p1_pivot_e2.json", "'x'"],
    );
    assert_one_line_error(
        &["plot", P1, "--mode", "sff", "--svg", svg],
        &["\"sff\"", "3 letters", "4 contacts"],
    );
    assert_one_line_error(
        &["plot", P1, "--mode", "sfrr", "--svg", svg],
        &["mode sfrr is not F-feasible"],
    );
    assert_one_line_error(
        &["plot", CUBE, "--svg", "/nonexistent-dir/cones.svg"],
        &["/nonexistent-dir/cones.svg"],
    );
    assert!(!path.exists(), "no SVG is written on failure");
    // A usage error (no --svg) is clap's: exit status 2.
    assert_eq!(sg(&["plot", CUBE]).status.code(), Some(2));
}
