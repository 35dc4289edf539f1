//! debug (not committed)
use nalgebra::{DMatrix, DVector};
use sg_mechanics::hfvc::{ModeConstraints, solve_hfvc};
use sg_mechanics::linalg::{RankTolerance, Svd};
use sg_mechanics::*;
fn main() {
    let scene = Scene::from_json(&std::fs::read_to_string("/tmp/fail1.json").unwrap()).unwrap();
    let jac = ContactJacobians::new(&scene);
    let rows = |m: &str| {
        let r = jac.mode_rows(&m.parse().unwrap()).unwrap();
        (
            DMatrix::from_fn(r.equality.len(), 6, |i, j| r.equality[i][j]),
            DMatrix::from_fn(r.inequality.len(), 6, |i, j| r.inequality[i][j]),
        )
    };
    let (ng, _) = rows("llff");
    let g = DMatrix::from_row_slice(1, 6, &[0.0, 0.0, 1.0 / 0.15, 0.0, 0.0, 0.0]);
    let b = DVector::from_vec(vec![-0.1]);
    let h = solve_hfvc(&ng, &g, &b, true).unwrap();
    println!("hfvc n_av {} w {:?} r_a {}", h.n_av, h.w_av, h.r_a);
    let (n, nu) = rows("sfsf");
    let c = ModeConstraints::new(&n).unwrap();
    println!("rank {} U {}", c.rank, c.free_motions);
    let a_free = &nu * &c.free_motions;
    let u = &c.free_motions;
    let c_h = DMatrix::from_fn(h.n_av, 3, |i, j| h.r_a[(h.n_af + i, j)]);
    let m = c_h * u.rows(3, 3);
    let svd = Svd::new(&m).unwrap();
    let w = DVector::from_column_slice(&h.w_av);
    let z0 = svd.solve(&w, RankTolerance::Absolute(1e-7)).unwrap();
    println!("M {} z0 {} resid {:e}", m, z0, (&m * &z0 - &w).amax());
    println!("c = A z0 = {}", &a_free * &z0);
    let z = svd.null_space(RankTolerance::Absolute(1e-7)).unwrap();
    println!("Z {} A Z {}", z, &a_free * &z);
    println!(
        "feasible {:?}",
        feasibility::is_v_feasible(&n, &nu, &h, VTest::Lp, &Tolerances::default())
    );
}
