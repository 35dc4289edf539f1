//! Contact Jacobians of the Fig. 1 cube against `ALGORITHMS.md` §2.5, and the rows each mode
//! letter selects (§2.4).

mod common;

use common::{CUBE, assert_close, cube_palm};
use nalgebra::{DMatrix, RowVector6};
use sg_mechanics::{ContactJacobians, Mode};

fn assert_matrix(actual: &DMatrix<f64>, expected: &[&[f64]], tol: f64, what: &str) {
    assert_eq!(actual.nrows(), expected.len(), "{what}: rows");
    for (i, row) in expected.iter().enumerate() {
        for (j, &e) in row.iter().enumerate() {
            assert_close(actual[(i, j)], e, tol, &format!("{what}[{i}][{j}]"));
        }
    }
}

#[test]
fn velocity_rows_match_the_spec_unscaled() {
    let jac = ContactJacobians::new(&cube_palm());
    // Undo the scaling of the ω columns (multiplied by 1/L) to compare with §2.5.
    let unscale = |mut m: DMatrix<f64>| {
        for i in 0..m.nrows() {
            m[(i, 2)] *= 0.15;
            m[(i, 5)] *= 0.15;
        }
        m
    };
    let h = CUBE / 2.0;
    assert_matrix(
        &unscale(jac.env_velocity_matrix()),
        &[
            &[0.0, 1.0, h, 0.0, 0.0, 0.0],
            &[-1.0, 0.0, -CUBE, 0.0, 0.0, 0.0],
            &[0.0, 1.0, -h, 0.0, 0.0, 0.0],
            &[-1.0, 0.0, -CUBE, 0.0, 0.0, 0.0],
        ],
        1e-12,
        "Jac_e",
    );
    assert_matrix(
        &unscale(jac.hand_velocity_matrix()),
        &[
            &[0.0, -1.0, -h, 0.0, 1.0, h],
            &[1.0, 0.0, 0.0, -1.0, 0.0, 0.0],
            &[0.0, -1.0, h, 0.0, 1.0, -h],
            &[1.0, 0.0, 0.0, -1.0, 0.0, 0.0],
        ],
        1e-12,
        "Jac_h",
    );
}

#[test]
fn friction_edges_match_the_spec_scaled() {
    let jac = ContactJacobians::new(&cube_palm());
    assert_matrix(
        &jac.env_edge_matrix(),
        &[
            &[-0.242536, 0.970143, 0.070335],
            &[0.242536, 0.970143, 0.211006],
            &[-0.242536, 0.970143, -0.211006],
            &[0.242536, 0.970143, -0.070335],
        ],
        1e-6,
        "J_e",
    );
    assert_matrix(
        &jac.hand_edge_matrix(),
        &[
            &[-0.768221, 0.640184, 0.092827],
            &[0.768221, 0.640184, 0.092827],
            &[-0.768221, 0.640184, -0.092827],
            &[0.768221, 0.640184, -0.092827],
        ],
        1e-6,
        "J_h",
    );
}

fn mode(s: &str) -> Mode {
    s.parse().expect("valid mode letters")
}

/// Each letter on the first environment contact, the rest separating, so only that contact
/// contributes rows (plus the hand contacts' s rows).
#[test]
fn each_letter_selects_its_rows_and_edges() {
    let jac = ContactJacobians::new(&cube_palm());
    let a = jac.env_velocity[0].normal;
    let t = jac.env_velocity[0].tangent;
    let edges = jac.env_edges[0];
    let hand_normals: Vec<RowVector6<f64>> = jac.hand_velocity.iter().map(|c| c.normal).collect();

    let s = jac.mode_rows(&mode("ssss")).expect("4 letters");
    assert!(s.equality.is_empty() && s.env_generators.is_empty());
    assert_eq!(s.inequality[0], a);
    assert_eq!(s.inequality[2..], hand_normals[..]);

    let f = jac.mode_rows(&mode("fsss")).expect("4 letters");
    assert_eq!(f.equality, vec![a, t]);
    assert_eq!(f.inequality[..1], [jac.env_velocity[1].normal]);
    let rows: Vec<usize> = f.env_generators.iter().map(|g| g.row).collect();
    assert_eq!(rows, [0, 1]);
    assert_eq!(f.env_generators[0].wrench, edges.left);
    assert_eq!(f.env_generators[1].wrench, edges.right);

    // r: object slides along n rotated −90° (+x on the table); friction opposes it, so only the
    // left edge (leaning to −x) remains, and −T·V ≥ 0.
    let r = jac.mode_rows(&mode("rsss")).expect("4 letters");
    assert_eq!(r.equality, vec![a]);
    assert_eq!(r.inequality[0], -t);
    assert_eq!(r.env_generators.len(), 1);
    assert_eq!(
        (r.env_generators[0].row, r.env_generators[0].wrench),
        (0, edges.left)
    );
    assert!(edges.left.x < 0.0, "the left edge pushes towards −x");

    let l = jac.mode_rows(&mode("lsss")).expect("4 letters");
    assert_eq!(l.equality, vec![a]);
    assert_eq!(l.inequality[0], t);
    assert_eq!(
        (l.env_generators[0].row, l.env_generators[0].wrench),
        (1, edges.right)
    );
}

#[test]
fn hand_letters_select_hand_rows_after_the_environment() {
    let jac = ContactJacobians::new(&cube_palm());
    let rows = jac.mode_rows(&mode("sfsl")).expect("4 letters");
    // e1 s, e2 f, h1 s, h2 l.
    assert_eq!(
        rows.equality,
        vec![
            jac.env_velocity[1].normal,
            jac.env_velocity[1].tangent,
            jac.hand_velocity[1].normal
        ]
    );
    assert_eq!(
        rows.inequality,
        vec![
            jac.env_velocity[0].normal,
            jac.hand_velocity[0].normal,
            jac.hand_velocity[1].tangent
        ]
    );
    let env_rows: Vec<usize> = rows.env_generators.iter().map(|g| g.row).collect();
    let hand_rows: Vec<usize> = rows.hand_generators.iter().map(|g| g.row).collect();
    assert_eq!((env_rows, hand_rows), (vec![2, 3], vec![3]));
    assert_eq!(rows.hand_generators[0].wrench, jac.hand_edges[1].right);
}

#[test]
fn a_mode_of_the_wrong_length_is_an_error() {
    let jac = ContactJacobians::new(&cube_palm());
    let err = jac
        .mode_rows(&mode("sff"))
        .expect_err("3 letters for 4 contacts");
    assert_eq!((err.len, err.contacts), (3, 4));
}

#[test]
fn hand_edges_are_minus_the_hand_wrench() {
    // A unit hand force along the left edge at h1, as a wrench on the object about H's origin:
    // the row of J_h is its negative (convention 3 of §0.5).
    let jac = ContactJacobians::new(&cube_palm());
    let theta = 1.2f64.atan();
    let force = nalgebra::Vector2::new(theta.sin(), -theta.cos()); // Rot(+θ)·(0, −1)
    let p = nalgebra::Vector2::new(CUBE / 2.0, 0.0);
    let torque = p.x * force.y - p.y * force.x;
    let expected = -nalgebra::Vector3::new(force.x, force.y, torque / 0.15);
    assert!((jac.hand_edges[0].left - expected).norm() < 1e-15);
}
