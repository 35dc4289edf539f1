//! The planar contact screw and the small 2-D vector helpers it needs (`ALGORITHMS.md` §2.1).

use nalgebra::{Rotation2, RowVector3, Vector2};

/// The planar cross product `a × b = a_x b_y − a_y b_x` (the z-component of the 3-D product).
pub fn cross2(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// `d` rotated counter-clockwise by `angle` (rad).
pub fn rotate(d: &Vector2<f64>, angle: f64) -> Vector2<f64> {
    Rotation2::new(angle) * d
}

/// The "left" direction of a normal: `ẑ × n = (−n_y, n_x)` (n rotated +90°).
pub fn left_of(n: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-n.y, n.x)
}

/// The "right" direction of a normal: `(n_y, −n_x)` (n rotated −90°).
pub fn right_of(n: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(n.y, -n.x)
}

/// The planar contact screw `s(p, d) = (d_x, d_y, p_x d_y − p_y d_x)` (`ALGORITHMS.md` §2.1).
///
/// This one row is both the wrench of a unit force along `d` applied at `p` (about the frame's
/// origin), and the row that maps a twist to the velocity along `d` of the body point at `p`;
/// `p` and `d` must be expressed in the same frame.
pub fn contact_screw(p: &Vector2<f64>, d: &Vector2<f64>) -> RowVector3<f64> {
    RowVector3::new(d.x, d.y, cross2(p, d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn screw_is_force_and_torque_about_the_origin() {
        let p = Vector2::new(0.3, -0.2);
        let d = Vector2::new(0.6, 0.8);
        let s = contact_screw(&p, &d);
        // torque = p × f computed in 3-D
        let torque = Vector3::new(p.x, p.y, 0.0)
            .cross(&Vector3::new(d.x, d.y, 0.0))
            .z;
        assert_eq!(s, RowVector3::new(0.6, 0.8, torque));
    }

    #[test]
    fn screw_row_gives_the_point_velocity_along_d() {
        // twist (vx, vy, w): velocity of point p is v + w ẑ × p
        let p = Vector2::new(0.3, -0.2);
        let d = Vector2::new(0.0, 1.0);
        let (vx, vy, w) = (0.1, -0.4, 2.0);
        let v_point = Vector2::new(vx - w * p.y, vy + w * p.x);
        let s = contact_screw(&p, &d);
        let via_row = s[0] * vx + s[1] * vy + s[2] * w;
        assert!((via_row - v_point.dot(&d)).abs() < 1e-15);
    }

    #[test]
    fn left_and_right_are_plus_and_minus_ninety_degrees() {
        let n = Vector2::new(0.0, 1.0);
        assert_eq!(left_of(&n), Vector2::new(-1.0, 0.0));
        assert_eq!(right_of(&n), Vector2::new(1.0, 0.0));
        let rotated = rotate(&n, std::f64::consts::FRAC_PI_2);
        assert!((rotated - left_of(&n)).amax() < 1e-15);
    }
}
