//! Contact Jacobians: velocity rows, friction-cone edges, and the rows each mode letter selects
//! (`ALGORITHMS.md` §2), all in the **scaled** space of §1.4.

use nalgebra::{DMatrix, RowVector3, RowVector6, Vector2, Vector3};
use sg_geometry::{Matrix3, contact_screw, left_of, rotate};
use thiserror::Error;

use crate::cone::{Cone3, ConeError};
use crate::mode::{ContactMode, Mode};
use crate::scene::{Contact, Scene};
use crate::tolerances::Tolerances;

/// The two velocity rows of one contact, acting on the scaled `V = [ξ_O; ξ_H]` (§2.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactRows {
    /// `A`: normal velocity of the object relative to the other body at the contact.
    pub normal: RowVector6<f64>,
    /// `T`: its velocity along the left tangent `ẑ × n`.
    pub tangent: RowVector6<f64>,
}

/// The two friction-cone edges of one contact as scaled wrenches on the object, in the hand
/// frame (§2.3). For hand contacts these are the **negated** screws, so the hand cone is minus
/// the cone of hand wrenches (convention 3 of §0.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionEdges {
    /// Edge along `Rot(+arctan μ)·n` (leaning towards the left tangent).
    pub left: Vector3<f64>,
    /// Edge along `Rot(−arctan μ)·n`.
    pub right: Vector3<f64>,
}

/// A generator of a mode's environment or hand cone, with its row in `J_e` / `J_h`
/// (`2·contact + 0` for the left edge, `+1` for the right edge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Generator {
    /// Row index in the full edge Jacobian of its body.
    pub row: usize,
    /// The scaled wrench `(f_x, f_y, τ/L)`.
    pub wrench: Vector3<f64>,
}

/// The rows a mode selects (table of §2.4).
#[derive(Debug, Clone, PartialEq)]
pub struct ModeRows {
    /// `N_m`: rows with `N_m V = 0` (A for f, r, l; T for f).
    pub equality: Vec<RowVector6<f64>>,
    /// `N_u`: rows with `N_u V ≥ 0` (A for s, −T for r, +T for l).
    pub inequality: Vec<RowVector6<f64>>,
    /// Generators of the environment cone `C_e^(m)`.
    pub env_generators: Vec<Generator>,
    /// Generators of the hand cone `C_h^(m)`.
    pub hand_generators: Vec<Generator>,
}

/// A mode with the wrong number of letters for the scene.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("mode {mode} has {len} letters but the scene has {contacts} contacts")]
pub struct ModeLengthError {
    /// The mode.
    pub mode: String,
    /// Its length.
    pub len: usize,
    /// Contacts in the scene.
    pub contacts: usize,
}

/// Velocity rows and friction edges of every contact of a scene (§2.2–§2.3), scaled.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactJacobians {
    /// Per environment contact, in scene order.
    pub env_velocity: Vec<ContactRows>,
    /// Per hand contact, in scene order.
    pub hand_velocity: Vec<ContactRows>,
    /// Per environment contact.
    pub env_edges: Vec<FrictionEdges>,
    /// Per hand contact.
    pub hand_edges: Vec<FrictionEdges>,
}

/// `diag(1, 1, 1/L)`: scales the torque of a wrench row (or the ω column of a velocity row).
fn scale3(row: RowVector3<f64>, length: f64) -> RowVector3<f64> {
    RowVector3::new(row[0], row[1], row[2] / length)
}

fn join(object: RowVector3<f64>, hand: RowVector3<f64>) -> RowVector6<f64> {
    RowVector6::new(object[0], object[1], object[2], hand[0], hand[1], hand[2])
}

/// Unit edge directions `(Rot(+θ)·n, Rot(−θ)·n)` with `θ = arctan μ`.
pub(crate) fn edge_directions(contact: &Contact) -> (Vector2<f64>, Vector2<f64>) {
    let theta = contact.mu.atan();
    (
        rotate(&contact.normal, theta),
        rotate(&contact.normal, -theta),
    )
}

impl ContactJacobians {
    /// Builds all rows of a scene (eqs. (2)–(3) of the paper; §2 of the spec).
    pub fn new(scene: &Scene) -> Self {
        let length = scene.characteristic_length;
        let ad_wh: Matrix3<f64> = scene.world_from_hand.twist_adjoint();
        let env_screw =
            |p: &Vector2<f64>, d: &Vector2<f64>| scale3(contact_screw(p, d) * ad_wh, length);
        let hand_screw = |p: &Vector2<f64>, d: &Vector2<f64>| scale3(contact_screw(p, d), length);

        let env_velocity = scene
            .env_contacts_in_world
            .iter()
            .map(|c| ContactRows {
                normal: join(env_screw(&c.point, &c.normal), RowVector3::zeros()),
                tangent: join(
                    env_screw(&c.point, &left_of(&c.normal)),
                    RowVector3::zeros(),
                ),
            })
            .collect();
        let hand_velocity = scene
            .hand_contacts_in_hand
            .iter()
            .map(|c| {
                let a = hand_screw(&c.point, &c.normal);
                let t = hand_screw(&c.point, &left_of(&c.normal));
                ContactRows {
                    normal: join(a, -a),
                    tangent: join(t, -t),
                }
            })
            .collect();
        let env_edges = scene
            .env_contacts_in_world
            .iter()
            .map(|c| {
                let (left, right) = edge_directions(c);
                FrictionEdges {
                    left: env_screw(&c.point, &left).transpose(),
                    right: env_screw(&c.point, &right).transpose(),
                }
            })
            .collect();
        let hand_edges = scene
            .hand_contacts_in_hand
            .iter()
            .map(|c| {
                let (left, right) = edge_directions(c);
                FrictionEdges {
                    left: -hand_screw(&c.point, &left).transpose(),
                    right: -hand_screw(&c.point, &right).transpose(),
                }
            })
            .collect();
        Self {
            env_velocity,
            hand_velocity,
            env_edges,
            hand_edges,
        }
    }

    /// `Jac_e` (2N_e × 6): `[A_1; T_1; A_2; T_2; …]` of the environment contacts.
    pub fn env_velocity_matrix(&self) -> DMatrix<f64> {
        velocity_matrix(&self.env_velocity)
    }

    /// `Jac_h` (2N_h × 6) of the hand contacts.
    pub fn hand_velocity_matrix(&self) -> DMatrix<f64> {
        velocity_matrix(&self.hand_velocity)
    }

    /// `J_e` (2N_e × 3): left and right edge of each environment contact, as rows.
    pub fn env_edge_matrix(&self) -> DMatrix<f64> {
        edge_matrix(&self.env_edges)
    }

    /// `J_h` (2N_h × 3): the negated hand edges, as rows.
    pub fn hand_edge_matrix(&self) -> DMatrix<f64> {
        edge_matrix(&self.hand_edges)
    }

    /// The cones of all environment edges and of all hand edges, `cone(J_eᵀ)` and `cone(J_hᵀ)`:
    /// the all-fixed cone `C_AF` of §4.1 is their intersection.
    ///
    /// # Errors
    /// [`ConeError`] only for non-finite edges (impossible for a validated scene).
    pub fn all_edge_cones(&self, tolerances: &Tolerances) -> Result<(Cone3, Cone3), ConeError> {
        let all = |edges: &[FrictionEdges]| -> Vec<Vector3<f64>> {
            edges.iter().flat_map(|e| [e.left, e.right]).collect()
        };
        Ok((
            Cone3::from_generators(&all(&self.env_edges), tolerances)?,
            Cone3::from_generators(&all(&self.hand_edges), tolerances)?,
        ))
    }

    /// The generators of `C_e` for the environment letters `letters` (one per environment
    /// contact; extra or missing letters are ignored).
    pub fn env_generators(&self, letters: &[ContactMode]) -> Vec<Generator> {
        body_generators(&self.env_edges, letters)
    }

    /// The generators of `C_h` for the hand letters `letters`.
    pub fn hand_generators(&self, letters: &[ContactMode]) -> Vec<Generator> {
        body_generators(&self.hand_edges, letters)
    }

    /// The rows and generators that `mode` selects (§2.4), contact by contact, environment
    /// contacts first.
    ///
    /// # Errors
    /// [`ModeLengthError`] if `mode` does not have one letter per contact.
    pub fn mode_rows(&self, mode: &Mode) -> Result<ModeRows, ModeLengthError> {
        let contacts = self.env_velocity.len() + self.hand_velocity.len();
        if mode.len() != contacts {
            return Err(ModeLengthError {
                mode: mode.to_string(),
                len: mode.len(),
                contacts,
            });
        }
        let mut rows = ModeRows {
            equality: Vec::with_capacity(2 * contacts),
            inequality: Vec::with_capacity(contacts),
            env_generators: Vec::with_capacity(2 * self.env_velocity.len()),
            hand_generators: Vec::with_capacity(2 * self.hand_velocity.len()),
        };
        let n_env = self.env_velocity.len();
        let (env_mode, hand_mode) = mode.0.split_at(n_env);
        for (k, &letter) in env_mode.iter().enumerate() {
            select(
                letter,
                k,
                &self.env_velocity[k],
                &self.env_edges[k],
                &mut rows.equality,
                &mut rows.inequality,
                &mut rows.env_generators,
            );
        }
        for (k, &letter) in hand_mode.iter().enumerate() {
            select(
                letter,
                k,
                &self.hand_velocity[k],
                &self.hand_edges[k],
                &mut rows.equality,
                &mut rows.inequality,
                &mut rows.hand_generators,
            );
        }
        Ok(rows)
    }
}

/// The §2.4 table for one contact: its velocity rows, then [`push_generators`].
fn select(
    letter: ContactMode,
    contact: usize,
    velocity: &ContactRows,
    edges: &FrictionEdges,
    equality: &mut Vec<RowVector6<f64>>,
    inequality: &mut Vec<RowVector6<f64>>,
    generators: &mut Vec<Generator>,
) {
    match letter {
        ContactMode::Separating => inequality.push(velocity.normal),
        ContactMode::Fixed => {
            equality.push(velocity.normal);
            equality.push(velocity.tangent);
        }
        ContactMode::SlidingRight => {
            equality.push(velocity.normal);
            inequality.push(-velocity.tangent);
        }
        ContactMode::SlidingLeft => {
            equality.push(velocity.normal);
            inequality.push(velocity.tangent);
        }
    }
    push_generators(letter, contact, edges, generators);
}

/// The friction edges a letter keeps (§2.4): both for `f`, the left edge for `r` (friction
/// opposes sliding right), the right edge for `l`, none for `s`.
fn push_generators(
    letter: ContactMode,
    contact: usize,
    edges: &FrictionEdges,
    generators: &mut Vec<Generator>,
) {
    let left = Generator {
        row: 2 * contact,
        wrench: edges.left,
    };
    let right = Generator {
        row: 2 * contact + 1,
        wrench: edges.right,
    };
    match letter {
        ContactMode::Separating => {}
        ContactMode::Fixed => generators.extend([left, right]),
        ContactMode::SlidingRight => generators.push(left),
        ContactMode::SlidingLeft => generators.push(right),
    }
}

/// The generators that one body's letters select from its edges.
fn body_generators(edges: &[FrictionEdges], letters: &[ContactMode]) -> Vec<Generator> {
    let mut generators = Vec::with_capacity(2 * letters.len());
    for (k, (&letter, e)) in letters.iter().zip(edges).enumerate() {
        push_generators(letter, k, e, &mut generators);
    }
    generators
}

fn velocity_matrix(rows: &[ContactRows]) -> DMatrix<f64> {
    DMatrix::from_fn(2 * rows.len(), 6, |i, j| {
        let contact = &rows[i / 2];
        if i % 2 == 0 {
            contact.normal[j]
        } else {
            contact.tangent[j]
        }
    })
}

fn edge_matrix(edges: &[FrictionEdges]) -> DMatrix<f64> {
    DMatrix::from_fn(2 * edges.len(), 3, |i, j| {
        let contact = &edges[i / 2];
        if i % 2 == 0 {
            contact.left[j]
        } else {
            contact.right[j]
        }
    })
}
