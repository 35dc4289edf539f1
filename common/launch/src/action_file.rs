//! `sg action publish`: publish one fixed HFVC action on `sg/plan/action`, so the servo half
//! (driver or simulator + executor) runs without the planner.
//!
//! The action file is what `sg plan` prints (its `selected` block and top-level
//! `characteristic_length` are used), or just such a block with a `characteristic_length` key
//! of its own. Only `mode`, `psi` and `hfvc` (`n_af`, `n_av`, `R_a`, `w_av`, `eta_af`) are
//! read.

use std::path::Path;

use serde::Deserialize;
use sg_msgs::{ActionStamp, HfvcAction, MsgError, PlannedControl};
use thiserror::Error;

/// Why an action file cannot become an [`HfvcAction`].
#[derive(Debug, Error)]
pub enum ActionFileError {
    /// The file cannot be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not JSON of the expected shape.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// What is wrong (with the JSON path of the offending field).
        message: String,
    },
    /// A `sg plan` output whose planner selected no mode.
    #[error("{path}: the plan selected no mode (status {status:?}), there is no action to publish")]
    NothingSelected {
        /// The file.
        path: String,
        /// The plan's status.
        status: String,
    },
    /// No characteristic length in the file and none given.
    #[error(
        "{path}: no characteristic_length (neither at the top level nor in the action block); pass --characteristic-length"
    )]
    NoCharacteristicLength {
        /// The file.
        path: String,
    },
    /// `n_af + n_av` is not 3.
    #[error("{path}: n_af = {n_af} and n_av = {n_av} must add up to 3 (the planar twist's axes)")]
    AxisCount {
        /// The file.
        path: String,
        /// Force-controlled axes.
        n_af: u8,
        /// Velocity-controlled axes.
        n_av: u8,
    },
    /// `w_av` / `eta_af` do not have `n_av` / `n_af` entries.
    #[error("{path}: {field} has {got} entries, expected {expected}")]
    Length {
        /// The file.
        path: String,
        /// `w_av` or `eta_af`.
        field: &'static str,
        /// Entries found.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// The assembled action fails [`HfvcAction::validate`].
    #[error("{path}: the action is invalid: {source}")]
    Invalid {
        /// The file.
        path: String,
        /// The validation error.
        #[source]
        source: MsgError,
    },
}

/// The `hfvc` block of a plan entry.
#[derive(Debug, Deserialize)]
struct HfvcBlock {
    n_af: u8,
    n_av: u8,
    #[serde(rename = "R_a")]
    r_a: [[f64; 3]; 3],
    w_av: Vec<f64>,
    eta_af: Vec<f64>,
}

/// A selected plan entry (extra keys such as `twist_basis` are ignored).
#[derive(Debug, Deserialize)]
struct ActionBlock {
    mode: String,
    psi: f64,
    hfvc: HfvcBlock,
    #[serde(default)]
    characteristic_length: Option<f64>,
}

/// A whole `sg plan` output.
#[derive(Debug, Deserialize)]
struct PlanOutput {
    #[serde(default)]
    characteristic_length: Option<f64>,
    selected: Option<ActionBlock>,
    #[serde(default)]
    status: String,
}

/// What the file holds, before the wire fields are filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionSpec {
    /// The action with `seq = 0`, `stamp_ns = 0`, `based_on_estimate_seq = 0`; the publisher
    /// fills them per send.
    pub action: HfvcAction,
}

/// Reads an action file (see the module docs) into an action with the given validity horizon
/// and stage; `characteristic_length_m` overrides the file's.
///
/// # Errors
///
/// [`ActionFileError`] naming the file and what is wrong.
pub fn load_action(
    path: &Path,
    valid_for_ns: u64,
    stage: u32,
    characteristic_length_m: Option<f64>,
) -> Result<ActionSpec, ActionFileError> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ActionFileError::Read {
        path: shown.clone(),
        source,
    })?;
    parse_action(&shown, &text, valid_for_ns, stage, characteristic_length_m)
}

/// [`load_action`] on text; `path` is only used in messages.
///
/// # Errors
///
/// As [`load_action`].
pub fn parse_action(
    path: &str,
    text: &str,
    valid_for_ns: u64,
    stage: u32,
    characteristic_length_m: Option<f64>,
) -> Result<ActionSpec, ActionFileError> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| ActionFileError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
    // Deserialized from the text (not the value) so that an error has its line and column too.
    let parse_err = |e: serde_path_to_error::Error<serde_json::Error>| ActionFileError::Parse {
        path: path.to_owned(),
        message: format!("at {}: {}", e.path(), e.inner()),
    };
    let (block, top_length) = if value.get("selected").is_some() {
        let plan: PlanOutput =
            serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text))
                .map_err(parse_err)?;
        let Some(block) = plan.selected else {
            return Err(ActionFileError::NothingSelected {
                path: path.to_owned(),
                status: plan.status,
            });
        };
        (block, plan.characteristic_length)
    } else {
        let block: ActionBlock =
            serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(text))
                .map_err(parse_err)?;
        (block, None)
    };
    let length = characteristic_length_m
        .or(block.characteristic_length)
        .or(top_length)
        .ok_or_else(|| ActionFileError::NoCharacteristicLength {
            path: path.to_owned(),
        })?;
    let h = &block.hfvc;
    if usize::from(h.n_af) + usize::from(h.n_av) != 3 {
        return Err(ActionFileError::AxisCount {
            path: path.to_owned(),
            n_af: h.n_af,
            n_av: h.n_av,
        });
    }
    // The file's counts and lists must agree (named in the file's terms before the action
    // itself is built and validated).
    for (field, values, expected) in [("w_av", &h.w_av, h.n_av), ("eta_af", &h.eta_af, h.n_af)] {
        let expected = usize::from(expected);
        if values.len() != expected {
            return Err(ActionFileError::Length {
                path: path.to_owned(),
                field,
                got: values.len(),
                expected,
            });
        }
    }
    let control = PlannedControl {
        mode: &block.mode,
        r_a: h.r_a,
        w_av: &h.w_av,
        eta_af: &h.eta_af,
        psi: block.psi,
        characteristic_length_m: length,
    };
    let stamp = ActionStamp {
        valid_for_ns,
        stage,
        ..ActionStamp::default()
    };
    let action = HfvcAction::new(&control, &stamp).map_err(|source| ActionFileError::Invalid {
        path: path.to_owned(),
        source,
    })?;
    Ok(ActionSpec { action })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLAN: &str = r#"{
      "scene": "finger_block_sff", "characteristic_length": 0.15, "status": "ok",
      "selected": {
        "mode": "sff", "phi_g": 0.26, "phi_c": null, "psi": 0.26,
        "hfvc": {"n_af": 2, "n_av": 1,
                 "R_a": [[0.4472135954999579, 0.8944271909999159, 0.0], [0.0, 0.0, 1.0],
                         [-0.8944271909999159, 0.4472135954999579, 0.0]],
                 "w_av": [0.011180339887498947], "eta_af": [-15.0, 0.0]},
        "competitors": []
      }
    }"#;

    #[test]
    fn a_plan_output_becomes_its_selected_action() {
        let spec = parse_action("plan.json", PLAN, 10_000_000_000, 0, None).expect("valid");
        let a = spec.action;
        assert_eq!(a.mode_str(), "sff");
        assert_eq!((a.n_af, a.n_av), (2, 1));
        assert_eq!(a.w_av, [0.011180339887498947, 0.0, 0.0]);
        assert_eq!(a.eta_af, [-15.0, 0.0, 0.0]);
        assert_eq!(a.characteristic_length_m, 0.15);
        assert_eq!(a.valid_for_ns, 10_000_000_000);
    }

    #[test]
    fn a_bare_block_needs_a_length() {
        let block = PLAN
            .split_once("\"selected\": ")
            .and_then(|(_, rest)| rest.rsplit_once('}'))
            .map(|(b, _)| b.to_owned())
            .expect("block");
        let err = parse_action("b.json", &block, 1, 0, None).expect_err("no length");
        assert!(matches!(
            err,
            ActionFileError::NoCharacteristicLength { .. }
        ));
        let spec = parse_action("b.json", &block, 1, 3, Some(0.1)).expect("with a length");
        assert_eq!(spec.action.characteristic_length_m, 0.1);
        assert_eq!(spec.action.stage, 3);
    }

    #[test]
    fn bad_files_get_clear_errors() {
        let none = r#"{"scene": "x", "status": "no_feasible_mode", "selected": null}"#;
        assert!(matches!(
            parse_action("p.json", none, 1, 0, Some(0.1)),
            Err(ActionFileError::NothingSelected { .. })
        ));
        let short = PLAN.replace("\"eta_af\": [-15.0, 0.0]", "\"eta_af\": [-15.0]");
        assert!(matches!(
            parse_action("p.json", &short, 1, 0, None),
            Err(ActionFileError::Length {
                field: "eta_af",
                got: 1,
                expected: 2,
                ..
            })
        ));
        let skew = PLAN.replace("[0.0, 0.0, 1.0]", "[0.0, 0.0, 2.0]");
        assert!(matches!(
            parse_action("p.json", &skew, 1, 0, None),
            Err(ActionFileError::Invalid { .. })
        ));
        let nan_like = PLAN.replace("\"psi\": 0.26", "\"psi\": \"x\"");
        let err = parse_action("p.json", &nan_like, 1, 0, None).expect_err("psi is a string");
        assert!(err.to_string().contains("selected.psi"), "{err}");
        assert!(err.to_string().contains("line 4 column"), "{err}");
        let broken = PLAN.replace("\"status\": \"ok\",", "\"status\": \"ok\"");
        let err = parse_action("p.json", &broken, 1, 0, None).expect_err("missing comma");
        assert!(err.to_string().starts_with("p.json: expected `,`"), "{err}");
        assert!(err.to_string().contains("line 3 column"), "{err}");
        // n_af = 4: one message about the axis count, not "4 entries, expected 4".
        let four = PLAN.replace("\"n_af\": 2", "\"n_af\": 4").replace(
            "\"eta_af\": [-15.0, 0.0]",
            "\"eta_af\": [-15.0, 0.0, 0.0, 0.0]",
        );
        let err = parse_action("p.json", &four, 1, 0, None).expect_err("4 force axes");
        assert_eq!(
            err.to_string(),
            "p.json: n_af = 4 and n_av = 1 must add up to 3 (the planar twist's axes)"
        );
        // An absurd characteristic length is refused (the action's sane range).
        for l in [1e-300, 1e300, 5e-324] {
            let err = parse_action("p.json", PLAN, 1, 0, Some(l)).expect_err("absurd L");
            assert!(
                err.to_string().contains("characteristic_length_m = ")
                    && err.to_string().contains("is outside [0.001, 10]"),
                "{err}"
            );
        }
        let zero = parse_action("p.json", PLAN, 0, 0, None).expect_err("zero horizon");
        assert!(matches!(zero, ActionFileError::Invalid { .. }));
    }
}
