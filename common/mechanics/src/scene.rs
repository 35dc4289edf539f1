//! Scenes: the contacts, hand pose and goal of one shared-grasp problem, and their JSON file
//! format (`ALGORITHMS.md` §1).
//!
//! A [`SceneFile`] is the file exactly as written (serde, unknown fields rejected); a [`Scene`]
//! is what the mechanics use: validated, normals normalized, frames in the field names.
//! [`SceneFile::validate`] is the only way from one to the other, so every scene the library
//! sees has passed the same checks: every number finite and within a sane range (coordinates
//! within the 10 m workspace bound and friction at most 10, as `sg_geometry::bounds` holds
//! worlds and tasks to; the characteristic length within `sg_geometry`'s 1 mm to 10 m; a goal
//! that some motion inside the planner's velocity box can meet), so that the numerics never
//! overflow on a file and every error names the field that broke a rule.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use sg_geometry::bounds::{MAX_COORDINATE_M, MAX_FORCE_MAGNITUDE_N, MAX_FRICTION_COEFFICIENT};
use sg_geometry::{
    MAX_CHARACTERISTIC_LENGTH_M, MIN_CHARACTERISTIC_LENGTH_M, Pose2, compact, compact_list,
    compact_quoted_numbers, is_sane_characteristic_length,
};
use thiserror::Error;

use crate::feasibility::VELOCITY_BOX;
use crate::mode::{ContactMode, Mode};

/// Most contacts (environment and hand together) a scene may have: mode strings, message
/// payloads and enumeration all size themselves by it.
pub const MAX_CONTACTS: usize = 16;

/// Default nominal force magnitude K (N), `ALGORITHMS.md` §1.4.
pub const DEFAULT_FORCE_MAGNITUDE: f64 = 15.0;

/// Default characteristic length L (m), `ALGORITHMS.md` §1.4.
pub const DEFAULT_CHARACTERISTIC_LENGTH: f64 = 0.15;

/// Largest accepted |entry| of a goal row G. A row is a direction, its scale is arbitrary; but
/// the decompositions square and multiply entries, and rows of 1e300 overflow there (a
/// singular value decomposition that cannot converge), so a row is written at a scale a person
/// would write it.
pub const MAX_GOAL_COEFFICIENT: f64 = 1e6;

/// One point contact with Coulomb friction.
///
/// The frame is that of the list holding it: the world frame for environment contacts, the
/// hand frame for hand contacts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Contact point (m).
    pub point: Vector2<f64>,
    /// Unit contact normal, pointing **into the object**.
    pub normal: Vector2<f64>,
    /// Coulomb friction coefficient (≥ 0, dimensionless).
    pub mu: f64,
}

/// A velocity goal `G V = b` on the generalized velocity `V = [ξ_O; ξ_H]` (both twists in the
/// hand frame; m/s and rad/s), paper eq. (5).
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityGoal {
    /// Rows of G, each acting on the 6-vector V.
    pub rows: Vec<[f64; 6]>,
    /// Right-hand side b, one entry per row.
    pub b: Vec<f64>,
}

/// A validated shared-grasp scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Short identifier, printed in reports.
    pub name: String,
    /// Free text.
    pub description: Option<String>,
    /// Environment contacts (table, walls), in the world frame.
    pub env_contacts_in_world: Vec<Contact>,
    /// Hand contacts, in the hand frame.
    pub hand_contacts_in_hand: Vec<Contact>,
    /// Pose of the hand frame in the world.
    pub world_from_hand: Pose2,
    /// Velocity goal, if the scene has one.
    pub goal: Option<VelocityGoal>,
    /// The mode the goal is meant to be achieved in, if given (environment letters first).
    pub goal_mode: Option<Mode>,
    /// Nominal force magnitude K of the force-controlled action (N).
    pub force_magnitude: f64,
    /// Characteristic length L (m) that scales torques and angular rates (§1.4).
    pub characteristic_length: f64,
}

impl Scene {
    /// Number of contacts, environment and hand together.
    pub fn contact_count(&self) -> usize {
        self.env_contacts_in_world.len() + self.hand_contacts_in_hand.len()
    }

    /// Parses and validates a scene from JSON text.
    ///
    /// # Errors
    /// [`SceneError::Parse`] for malformed JSON, unknown or missing fields (the message names
    /// the field and its path); any other variant for a scene that parses but is invalid.
    pub fn from_json(text: &str) -> Result<Scene, SceneError> {
        let deserializer = &mut serde_json::Deserializer::from_str(text);
        let file: SceneFile = serde_path_to_error::deserialize(&mut *deserializer)
            .map_err(|err| SceneError::from_json(Some(err.path()), err.inner()))?;
        deserializer
            .end()
            .map_err(|err| SceneError::from_json(None, &err))?;
        file.validate()
    }

    /// The input number of the scene farthest from 1 in order of magnitude (largest
    /// `|ln |x||`, zeros skipped), with its JSON path: what to look at first when the numerics
    /// overflow or do not converge. Normals are left out (they are normalized on reading).
    pub fn most_extreme_input(&self) -> Option<(String, f64)> {
        let mut inputs: Vec<(String, f64)> = Vec::new();
        for (list, contacts) in [
            ("env_contacts", &self.env_contacts_in_world),
            ("hand_contacts", &self.hand_contacts_in_hand),
        ] {
            for (i, c) in contacts.iter().enumerate() {
                inputs.push((format!("{list}[{i}].p[0]"), c.point.x));
                inputs.push((format!("{list}[{i}].p[1]"), c.point.y));
                inputs.push((format!("{list}[{i}].mu"), c.mu));
            }
        }
        let p = self.world_from_hand.translation;
        inputs.push(("hand_pose.p[0]".to_owned(), p.x));
        inputs.push(("hand_pose.p[1]".to_owned(), p.y));
        inputs.push(("hand_pose.theta".to_owned(), self.world_from_hand.theta));
        if let Some(goal) = &self.goal {
            for (i, row) in goal.rows.iter().enumerate() {
                for (j, &g) in row.iter().enumerate() {
                    inputs.push((format!("goal.G[{i}][{j}]"), g));
                }
            }
            for (i, &b) in goal.b.iter().enumerate() {
                inputs.push((format!("goal.b[{i}]"), b));
            }
        }
        inputs.push(("force_magnitude".to_owned(), self.force_magnitude));
        inputs.push((
            "characteristic_length".to_owned(),
            self.characteristic_length,
        ));
        inputs
            .into_iter()
            .filter(|(_, x)| *x != 0.0)
            .max_by(|(_, a), (_, b)| a.abs().ln().abs().total_cmp(&b.abs().ln().abs()))
    }

    /// "the scene's most extreme input is `goal.b[0]` = 1e308", for numerical errors.
    pub(crate) fn extreme_input_note(&self) -> String {
        self.most_extreme_input().map_or_else(
            || "the scene has no non-zero input".to_owned(),
            |(field, x)| {
                format!(
                    "the scene's most extreme input is `{field}` = {}",
                    compact(x)
                )
            },
        )
    }

    /// The file form of this scene (normals written as stored, i.e. unit length).
    pub fn to_file(&self) -> SceneFile {
        let contact = |c: &Contact| ContactFile {
            p: [c.point.x, c.point.y],
            n: [c.normal.x, c.normal.y],
            mu: c.mu,
        };
        SceneFile {
            name: self.name.clone(),
            description: self.description.clone(),
            env_contacts: self.env_contacts_in_world.iter().map(contact).collect(),
            hand_contacts: self.hand_contacts_in_hand.iter().map(contact).collect(),
            hand_pose: PoseFile {
                p: [
                    self.world_from_hand.translation.x,
                    self.world_from_hand.translation.y,
                ],
                theta: self.world_from_hand.theta,
            },
            goal: self.goal.as_ref().map(|g| GoalFile {
                g: g.rows.iter().map(|r| r.to_vec()).collect(),
                b: g.b.clone(),
            }),
            goal_mode: self.goal_mode.as_ref().map(Mode::to_string),
            force_magnitude: self.force_magnitude,
            characteristic_length: self.characteristic_length,
        }
    }
}

/// The scene file, field for field (see the README for the schema).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Short identifier.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Environment contacts, world frame.
    pub env_contacts: Vec<ContactFile>,
    /// Hand contacts, hand frame.
    pub hand_contacts: Vec<ContactFile>,
    /// Hand pose in the world.
    pub hand_pose: PoseFile,
    /// Velocity goal `G V = b`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<GoalFile>,
    /// Goal mode letters, environment contacts first.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_mode: Option<String>,
    /// Nominal force magnitude K (N, default 15, > 0, at most 10⁴).
    #[serde(default = "default_force_magnitude")]
    pub force_magnitude: f64,
    /// Characteristic length L (m, default 0.15, 0.001 to 10).
    #[serde(default = "default_characteristic_length")]
    pub characteristic_length: f64,
}

fn default_force_magnitude() -> f64 {
    DEFAULT_FORCE_MAGNITUDE
}

fn default_characteristic_length() -> f64 {
    DEFAULT_CHARACTERISTIC_LENGTH
}

/// A contact as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFile {
    /// Point (m, each coordinate within ±10).
    pub p: [f64; 2],
    /// Normal into the object (any non-zero length).
    pub n: [f64; 2],
    /// Friction coefficient (0 to 10).
    pub mu: f64,
}

/// The hand pose as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseFile {
    /// Position of the hand frame's origin in the world (m, each coordinate within ±10).
    pub p: [f64; 2],
    /// Angle of the hand frame's x-axis in the world (rad).
    pub theta: f64,
}

/// The goal as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalFile {
    /// Rows of G (6 entries each, each within ±10⁶).
    #[serde(rename = "G")]
    pub g: Vec<Vec<f64>>,
    /// Right-hand side: `|b_i|` at most what a motion inside the planner's velocity box can
    /// give, `1000 · Σ_k |G_ik| s_k` with `s_k = 1/L` for the angular columns, else 1.
    pub b: Vec<f64>,
}

/// Why a scene was rejected. Every variant names the offending field (as a JSON path such as
/// `hand_contacts[1].n`) and value.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The text is not valid JSON for the schema (syntax, unknown field, missing field, type).
    #[error(
        "line {line}, column {column}: {}{message}",
        path.as_ref().map_or_else(String::new, |p| format!("{p}: "))
    )]
    Parse {
        /// Where in the document (`hand_contacts[1].n`); `None` at the top level and where
        /// the parser cannot tell (a syntax error such as a key that is not a string: the line
        /// and column say where).
        path: Option<String>,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// The parser's message, without its position and with numbers compacted.
        message: String,
    },
    /// A number is NaN or infinite.
    #[error("{field}: {value} is not a finite number")]
    NonFinite {
        /// The field.
        field: String,
        /// The value.
        value: f64,
    },
    /// A contact normal has (almost) zero length and so no direction.
    #[error("{field}: normal {} has zero length", compact_list(value))]
    ZeroNormal {
        /// The field.
        field: String,
        /// The value.
        value: [f64; 2],
    },
    /// A friction coefficient is negative.
    #[error("{field}: friction coefficient {} is negative", compact(*value))]
    NegativeFriction {
        /// The field.
        field: String,
        /// The value.
        value: f64,
    },
    /// A quantity that must be positive is not.
    #[error("{field}: {} must be positive", compact(*value))]
    NotPositive {
        /// The field.
        field: String,
        /// The value.
        value: f64,
    },
    /// A finite number outside its sane range (a position beyond the workspace bound, a
    /// friction coefficient above 10, a characteristic length outside 1 mm to 10 m, a goal no
    /// motion within the planner's velocity box can meet).
    #[error("{field}: {} {why}", compact(*value))]
    OutOfRange {
        /// The field.
        field: String,
        /// The value.
        value: f64,
        /// The range it breaks and why the range is there.
        why: String,
    },
    /// A contact list is empty: a shared grasp needs both environment and hand contacts.
    #[error("{field}: at least one contact is needed")]
    NoContacts {
        /// The field.
        field: String,
    },
    /// More contacts than [`MAX_CONTACTS`].
    #[error("env_contacts + hand_contacts: {count} contacts, at most {max} are supported")]
    TooManyContacts {
        /// Contacts in the scene.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// A row of G does not have 6 entries.
    #[error("{field}: a goal row needs 6 entries (object twist, hand twist), found {len}")]
    GoalRowLength {
        /// The field.
        field: String,
        /// Its length.
        len: usize,
    },
    /// G and b have different numbers of rows.
    #[error("goal: G has {rows} rows but b has {b_len} entries")]
    GoalRowCount {
        /// Rows of G.
        rows: usize,
        /// Entries of b.
        b_len: usize,
    },
    /// The goal has no rows at all.
    #[error("goal.G: a goal needs at least one row")]
    EmptyGoal,
    /// The goal mode has a letter other than s, f, r, l.
    #[error("goal_mode: {mode:?} has {letter:?} at position {index}, expected one of s, f, r, l")]
    GoalModeLetter {
        /// The value.
        mode: String,
        /// The offending character.
        letter: char,
        /// Its 0-based position.
        index: usize,
    },
    /// The goal mode does not have one letter per contact.
    #[error("goal_mode: {mode:?} has {len} letters but the scene has {contacts} contacts")]
    GoalModeLength {
        /// The value.
        mode: String,
        /// Its length.
        len: usize,
        /// Contacts in the scene.
        contacts: usize,
    },
}

fn finite(field: impl Fn() -> String, value: f64) -> Result<f64, SceneError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SceneError::NonFinite {
            field: field(),
            value,
        })
    }
}

fn positive(field: &str, value: f64) -> Result<f64, SceneError> {
    finite(|| field.to_owned(), value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(SceneError::NotPositive {
            field: field.to_owned(),
            value,
        })
    }
}

/// `Ok(value)` when `ok`, else [`SceneError::OutOfRange`] with `why`.
fn in_range(
    field: impl Fn() -> String,
    value: f64,
    ok: bool,
    why: impl Fn() -> String,
) -> Result<f64, SceneError> {
    if ok {
        Ok(value)
    } else {
        Err(SceneError::OutOfRange {
            field: field(),
            value,
            why: why(),
        })
    }
}

/// A point coordinate: finite and within ±[`MAX_COORDINATE_M`], the workspace bound. Also the
/// rule of a swept or optimized contact coordinate ([`crate::Parameter::set`]).
pub(crate) fn coordinate(field: impl Fn() -> String, value: f64) -> Result<f64, SceneError> {
    finite(&field, value)?;
    in_range(field, value, value.abs() <= MAX_COORDINATE_M, || {
        format!("is outside ±{MAX_COORDINATE_M} m, the workspace bound")
    })
}

/// A friction coefficient: finite, ≥ 0 and at most [`MAX_FRICTION_COEFFICIENT`]. Also the
/// rule of a swept or optimized friction coefficient ([`crate::Parameter::set`]).
pub(crate) fn friction(field: impl Fn() -> String, mu: f64) -> Result<f64, SceneError> {
    finite(&field, mu)?;
    if mu < 0.0 {
        return Err(SceneError::NegativeFriction {
            field: field(),
            value: mu,
        });
    }
    in_range(field, mu, mu <= MAX_FRICTION_COEFFICIENT, || {
        format!("is above {MAX_FRICTION_COEFFICIENT}, the largest sane friction coefficient")
    })
}

impl SceneError {
    /// A `serde_json` error as [`SceneError::Parse`]: the known part of `path` (up to the
    /// first segment the parser could not name; none for the top level), the position, and the
    /// message without the " at line L column C" that `serde_json` appends.
    fn from_json(path: Option<&serde_path_to_error::Path>, err: &serde_json::Error) -> Self {
        use serde_path_to_error::Segment;
        let mut known = String::new();
        for segment in path.into_iter().flat_map(serde_path_to_error::Path::iter) {
            match segment {
                Segment::Seq { index } => known.push_str(&format!("[{index}]")),
                Segment::Map { key } | Segment::Enum { variant: key } => {
                    if !known.is_empty() {
                        known.push('.');
                    }
                    known.push_str(key);
                }
                Segment::Unknown => break,
            }
        }
        let shown = err.to_string();
        let position = format!(" at line {} column {}", err.line(), err.column());
        let message = shown.strip_suffix(&position).unwrap_or(&shown);
        Self::Parse {
            path: (!known.is_empty()).then_some(known),
            line: err.line(),
            column: err.column(),
            message: compact_quoted_numbers(message),
        }
    }
}

/// Normals whose largest component is below this have no usable direction.
const MIN_NORMAL_LENGTH: f64 = 1e-9;

/// `n / ‖n‖` without overflow for huge components, and the identity on a vector that is
/// already unit up to rounding, so that writing a scene and reading it back is exact.
fn unit_normal(n: Vector2<f64>) -> Vector2<f64> {
    let scaled = n / n.amax();
    let length = scaled.norm() * n.amax();
    if (length - 1.0).abs() <= 4.0 * f64::EPSILON {
        n
    } else {
        scaled / scaled.norm()
    }
}

impl ContactFile {
    fn validate(&self, list: &str, index: usize) -> Result<Contact, SceneError> {
        let field = |name: &str| format!("{list}[{index}].{name}");
        for (k, &v) in self.p.iter().enumerate() {
            coordinate(|| format!("{}[{k}]", field("p")), v)?;
        }
        for (k, &v) in self.n.iter().enumerate() {
            finite(|| format!("{}[{k}]", field("n")), v)?;
        }
        friction(|| field("mu"), self.mu)?;
        let normal = Vector2::new(self.n[0], self.n[1]);
        if normal.amax() < MIN_NORMAL_LENGTH {
            return Err(SceneError::ZeroNormal {
                field: field("n"),
                value: self.n,
            });
        }
        Ok(Contact {
            point: Vector2::new(self.p[0], self.p[1]),
            normal: unit_normal(normal),
            mu: self.mu,
        })
    }
}

impl GoalFile {
    /// Checks the goal's shape and numbers; `length` is the scene's (validated)
    /// characteristic length, which scales the angular columns of G.
    fn validate(&self, length: f64) -> Result<VelocityGoal, SceneError> {
        let mut rows = Vec::with_capacity(self.g.len());
        for (i, row) in self.g.iter().enumerate() {
            let fixed: [f64; 6] =
                row.as_slice()
                    .try_into()
                    .map_err(|_| SceneError::GoalRowLength {
                        field: format!("goal.G[{i}]"),
                        len: row.len(),
                    })?;
            for (k, &v) in fixed.iter().enumerate() {
                let field = || format!("goal.G[{i}][{k}]");
                finite(field, v)?;
                in_range(field, v, v.abs() <= MAX_GOAL_COEFFICIENT, || {
                    format!(
                        "is outside ±{}, the largest goal coefficient (a row is a direction: \
                         write it at a readable scale)",
                        compact(MAX_GOAL_COEFFICIENT)
                    )
                })?;
            }
            rows.push(fixed);
        }
        for (i, &v) in self.b.iter().enumerate() {
            finite(|| format!("goal.b[{i}]"), v)?;
        }
        if rows.len() != self.b.len() {
            return Err(SceneError::GoalRowCount {
                rows: rows.len(),
                b_len: self.b.len(),
            });
        }
        if rows.is_empty() {
            return Err(SceneError::EmptyGoal);
        }
        for (i, (row, &b)) in rows.iter().zip(&self.b).enumerate() {
            // Row i in the scaled space is G_i · diag(1, 1, 1/L, 1, 1, 1/L); a V inside the
            // planner's velocity box (|V_k| ≤ B) reaches at most B · Σ_k |G_s,ik|.
            let reach: f64 = row
                .iter()
                .enumerate()
                .map(|(k, g)| {
                    if k == 2 || k == 5 {
                        g.abs() / length
                    } else {
                        g.abs()
                    }
                })
                .sum::<f64>()
                * VELOCITY_BOX;
            in_range(
                || format!("goal.b[{i}]"),
                b,
                b.abs() <= reach,
                || {
                    format!(
                        "asks for more than any motion the planner considers can give: with \
                     |V| ≤ {} (scaled m/s, the V-feasibility box) row {i} of G reaches |b| ≤ {}",
                        compact(VELOCITY_BOX),
                        compact(reach)
                    )
                },
            )?;
        }
        Ok(VelocityGoal {
            rows,
            b: self.b.clone(),
        })
    }
}

impl SceneFile {
    /// Checks every field and builds the [`Scene`] (normals normalized).
    ///
    /// # Errors
    /// The first problem found, naming its field and value (see [`SceneError`]).
    pub fn validate(&self) -> Result<Scene, SceneError> {
        let env = self.contacts("env_contacts", &self.env_contacts)?;
        let hand = self.contacts("hand_contacts", &self.hand_contacts)?;
        let count = env.len() + hand.len();
        if count > MAX_CONTACTS {
            return Err(SceneError::TooManyContacts {
                count,
                max: MAX_CONTACTS,
            });
        }
        coordinate(|| "hand_pose.p[0]".to_owned(), self.hand_pose.p[0])?;
        coordinate(|| "hand_pose.p[1]".to_owned(), self.hand_pose.p[1])?;
        finite(|| "hand_pose.theta".to_owned(), self.hand_pose.theta)?;
        let force_magnitude = positive("force_magnitude", self.force_magnitude)?;
        in_range(
            || "force_magnitude".to_owned(),
            force_magnitude,
            force_magnitude <= MAX_FORCE_MAGNITUDE_N,
            || {
                format!(
                    "is above {}, the largest sane force magnitude (N)",
                    compact(MAX_FORCE_MAGNITUDE_N)
                )
            },
        )?;
        let length = positive("characteristic_length", self.characteristic_length)?;
        in_range(
            || "characteristic_length".to_owned(),
            length,
            is_sane_characteristic_length(length),
            || {
                format!(
                    "is outside {} to {} m, the sane range of the characteristic length (the \
                     object's size: torques are divided and angular rates multiplied by it, and \
                     far outside this range the cones and margins lose every digit)",
                    compact(MIN_CHARACTERISTIC_LENGTH_M),
                    compact(MAX_CHARACTERISTIC_LENGTH_M)
                )
            },
        )?;
        let goal = self.goal.as_ref().map(|g| g.validate(length)).transpose()?;
        let goal_mode = self
            .goal_mode
            .as_deref()
            .map(|text| parse_goal_mode(text, count))
            .transpose()?;
        Ok(Scene {
            name: self.name.clone(),
            description: self.description.clone(),
            env_contacts_in_world: env,
            hand_contacts_in_hand: hand,
            world_from_hand: Pose2::new(
                self.hand_pose.theta,
                Vector2::new(self.hand_pose.p[0], self.hand_pose.p[1]),
            ),
            goal,
            goal_mode,
            force_magnitude,
            characteristic_length: length,
        })
    }

    fn contacts(&self, list: &str, contacts: &[ContactFile]) -> Result<Vec<Contact>, SceneError> {
        if contacts.is_empty() {
            return Err(SceneError::NoContacts {
                field: list.to_owned(),
            });
        }
        contacts
            .iter()
            .enumerate()
            .map(|(i, c)| c.validate(list, i))
            .collect()
    }
}

fn parse_goal_mode(text: &str, contacts: usize) -> Result<Mode, SceneError> {
    let mut letters = Vec::with_capacity(text.len());
    for (index, letter) in text.chars().enumerate() {
        letters.push(ContactMode::from_letter(letter).ok_or_else(|| {
            SceneError::GoalModeLetter {
                mode: text.to_owned(),
                letter,
                index,
            }
        })?);
    }
    if letters.len() != contacts {
        return Err(SceneError::GoalModeLength {
            mode: text.to_owned(),
            len: letters.len(),
            contacts,
        });
    }
    Ok(Mode(letters))
}
