//! Contact-mode enumeration (`ALGORITHMS.md` §3) as a real enumeration of the faces of a
//! hyperplane arrangement, not a table.
//!
//! For one body with contacts k (point p_k, normal n_k, in that body's frame) a twist ξ ≠ 0
//! realizes a sign pattern of the rows `a_k = s(p_k, n_k)` (normal velocity) and
//! `d_k = s(p_k, right_of(n_k))` (right-tangential velocity). The modes are the patterns of the
//! faces of the central arrangement `{a_k·ξ = 0, d_k·ξ = 0}` inside the non-penetration cone
//! `{a_k·ξ ≥ 0}` (§3.1). Twist space is R³, so every face has a sample point of a known form:
//!
//! * a 1-face (ray) lies on the line where two non-parallel planes meet: `±(h_i × h_j)`;
//! * a 2-face is a sector of one plane `X` between consecutive lines where the other planes cut
//!   `X`: its angular bisector;
//! * a 3-face (chamber) borders some 2-face `y`: its sign vector is that of `y` with the signs of
//!   the planes through `y` (exactly the planes parallel to `X`) replaced by those of `±h_X`.
//!
//! Signs are read with [`Tolerances::mode_enumeration`] on unit vectors of the scaled space.
//! `tests/mode_enumeration.rs` checks the result against a brute-force LP over all 4ⁿ patterns.

use std::collections::BTreeSet;
use std::f64::consts::PI;

use nalgebra::{Vector2, Vector3};
use sg_geometry::{contact_screw, right_of};
use smallvec::SmallVec;

use crate::cone::orthogonal_unit;
use crate::mode::{ContactMode, Mode};
use crate::scene::{Contact, MAX_CONTACTS, Scene};
use crate::tolerances::Tolerances;

/// Sign of `x` with a dead band: `-1`, `0` or `1`.
fn sign(x: f64, tolerance: f64) -> i8 {
    if x > tolerance {
        1
    } else if x < -tolerance {
        -1
    } else {
        0
    }
}

/// The hyperplane normals `[a_1, d_1, a_2, d_2, …]`, scaled by `length` and normalized.
fn hyperplanes(points_normals: &[(Vector2<f64>, Vector2<f64>)], length: f64) -> Vec<Vector3<f64>> {
    let unit_scaled = |p: &Vector2<f64>, d: &Vector2<f64>| {
        let s = contact_screw(p, d);
        let v = Vector3::new(s[0], s[1], s[2] / length);
        v / v.norm()
    };
    points_normals
        .iter()
        .flat_map(|(p, n)| [unit_scaled(p, n), unit_scaled(p, &right_of(n))])
        .collect()
}

/// Sign vectors live on the stack: at most 2 · 16 hyperplanes per body.
type Signs = SmallVec<[i8; 2 * MAX_CONTACTS]>;

/// The mode of a sign vector over `[a_1, d_1, …]` packed as base-4 digits of its letter codes,
/// first contact most significant (so numeric order is the authors' lexicographic order), or
/// `None` if it penetrates some contact.
fn pattern_of(signs: &[i8]) -> Option<u64> {
    signs.chunks_exact(2).try_fold(0u64, |code, ad| {
        let letter = match (ad[0], ad[1]) {
            (a, _) if a < 0 => return None,
            (a, _) if a > 0 => ContactMode::Separating,
            (_, 0) => ContactMode::Fixed,
            (_, d) if d > 0 => ContactMode::SlidingRight,
            _ => ContactMode::SlidingLeft,
        };
        Some(code * 4 + letter as u64)
    })
}

/// The mode of a packed pattern of `n` contacts.
fn unpack(code: u64, n: usize) -> Mode {
    Mode(
        (0..n)
            .rev()
            .map(|k| ContactMode::ALL[((code >> (2 * k)) & 3) as usize])
            .collect(),
    )
}

/// Every contact mode of one body realized by a non-zero twist, sorted lexicographically by
/// letter code (the authors' order, §3.1). Includes the all-separating pattern if it is
/// realizable; the all-fixed pattern appears only if a non-zero twist realizes it.
///
/// `points_normals` are the contacts in the body's frame (normals of any length are
/// normalized by the caller's [`Scene`] validation; here they only need to be non-zero);
/// `length` is the characteristic length L (m) that makes the rows dimensionless.
pub fn enumerate_body_modes(
    points_normals: &[(Vector2<f64>, Vector2<f64>)],
    length: f64,
    tolerances: &Tolerances,
) -> Vec<Mode> {
    let planes = hyperplanes(points_normals, length);
    let tol = tolerances.mode_enumeration;
    let mut modes: BTreeSet<u64> = BTreeSet::new();
    if planes.is_empty() {
        return vec![Mode(Vec::new())];
    }
    let signs_at =
        |x: &Vector3<f64>| -> Signs { planes.iter().map(|h| sign(h.dot(x), tol)).collect() };
    let parallel = |a: &Vector3<f64>, b: &Vector3<f64>| a.cross(b).norm() <= tol;
    let mut record = |signs: &[i8]| {
        if let Some(mode) = pattern_of(signs) {
            modes.insert(mode);
        }
    };

    // 1-faces: rays on the lines where two planes meet.
    for (i, hi) in planes.iter().enumerate() {
        for hj in &planes[i + 1..] {
            if parallel(hi, hj) {
                continue;
            }
            let cross = hi.cross(hj);
            let ray = cross / cross.norm();
            record(&signs_at(&ray));
            record(&signs_at(&-ray));
        }
    }

    // 2-faces of each distinct plane, and the chambers on either side of them.
    for (i, hx) in planes.iter().enumerate() {
        if planes[..i].iter().any(|h| parallel(h, hx)) {
            continue; // the same plane was handled already
        }
        let b1 = orthogonal_unit(hx);
        let b2 = hx.cross(&b1);
        let mut angles: Vec<f64> = planes
            .iter()
            .filter(|h| !parallel(h, hx))
            .flat_map(|h| {
                let u = hx.cross(h);
                let phi = u.dot(&b2).atan2(u.dot(&b1));
                [phi.rem_euclid(2.0 * PI), (phi + PI).rem_euclid(2.0 * PI)]
            })
            .collect();
        // Lines closer than the tolerance are one line (concurrent planes, e.g. contacts with
        // parallel normals, cut X in the same line up to rounding); a sliver between two copies
        // would be a face that does not exist. The list is circular: 0 and 2π are one angle.
        angles.sort_by(f64::total_cmp);
        angles.dedup_by(|a, b| (*a - *b).abs() <= tol);
        if angles.len() > 1 && angles[0] + 2.0 * PI - angles[angles.len() - 1] <= tol {
            angles.pop();
        }
        let samples: Vec<Vector3<f64>> = if angles.is_empty() {
            vec![b1]
        } else {
            (0..angles.len())
                .map(|k| {
                    let from = angles[k];
                    let to = if k + 1 < angles.len() {
                        angles[k + 1]
                    } else {
                        angles[0] + 2.0 * PI
                    };
                    let mid = 0.5 * (from + to);
                    b1 * mid.cos() + b2 * mid.sin()
                })
                .collect()
        };
        for y in samples {
            let on_plane: Signs = planes
                .iter()
                .map(|h| {
                    if parallel(h, hx) {
                        0
                    } else {
                        sign(h.dot(&y), 0.0)
                    }
                })
                .collect();
            record(&on_plane);
            for side in [1.0, -1.0] {
                let beside: Signs = planes
                    .iter()
                    .zip(&on_plane)
                    .map(|(h, &s)| {
                        if parallel(h, hx) {
                            sign(side * h.dot(hx), 0.0)
                        } else {
                            s
                        }
                    })
                    .collect();
                record(&beside);
            }
        }
    }
    let n = points_normals.len();
    modes.into_iter().map(|code| unpack(code, n)).collect()
}

/// One body's list after the authors' post-processing (§3.2): all-separating removed, all-fixed
/// appended at the end if absent.
fn post_processed(mut modes: Vec<Mode>, contacts: usize) -> Vec<Mode> {
    let separating = Mode::uniform(ContactMode::Separating, contacts);
    let fixed = Mode::uniform(ContactMode::Fixed, contacts);
    modes.retain(|m| *m != separating);
    if !modes.contains(&fixed) {
        modes.push(fixed);
    }
    modes
}

/// The per-body mode lists of a scene after post-processing: environment contacts for the
/// object moving in the world (world frame), hand contacts for the object moving relative to
/// the hand (hand frame).
pub fn body_mode_lists(scene: &Scene, tolerances: &Tolerances) -> (Vec<Mode>, Vec<Mode>) {
    let list = |contacts: &[Contact]| {
        let pn: Vec<_> = contacts.iter().map(|c| (c.point, c.normal)).collect();
        post_processed(
            enumerate_body_modes(&pn, scene.characteristic_length, tolerances),
            contacts.len(),
        )
    };
    (
        list(&scene.env_contacts_in_world),
        list(&scene.hand_contacts_in_hand),
    )
}

/// The shared-grasp modes of a scene in the authors' processing order (§3.2): the Cartesian
/// product of the environment list (outer loop) and the hand list (inner loop).
pub fn shared_grasp_modes(scene: &Scene, tolerances: &Tolerances) -> Vec<Mode> {
    let (env, hand) = body_mode_lists(scene, tolerances);
    env.iter()
        .flat_map(|e| hand.iter().map(move |h| e.concat(h)))
        .collect()
}
