//! The `[ft_sensor]` section of a setup lives in `sg-config` ([`sg_config::NetFtConfig`]), so
//! that one setup file validates as a whole; this module turns it into the client's working
//! types: the sensor mounting as an isometry and the tool's gravity and offset compensation.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use sg_config::{FramePose, NetFtConfig};

use super::compensation::ToolCompensation;

/// A validated [`FramePose`] as an isometry (the quaternion is renormalised).
#[must_use]
pub fn isometry(pose: &FramePose) -> Isometry3<f64> {
    let [w, x, y, z] = pose.orientation_wxyz;
    let [px, py, pz] = pose.position_m;
    Isometry3::from_parts(
        Translation3::new(px, py, pz),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

/// The gravity and offset part of an `[ft_sensor]` section.
#[must_use]
pub fn tool_compensation(config: &NetFtConfig) -> ToolCompensation {
    ToolCompensation {
        tool_gravity_in_base_n: Vector3::from(config.tool_gravity_in_base_n),
        tool_com_in_tool_m: Vector3::from(config.tool_com_in_tool_m),
        force_offset_in_tool_n: Vector3::from(config.force_offset_in_tool_n),
        torque_offset_in_tool_n_m: Vector3::from(config.torque_offset_in_tool_n_m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sensor_mounting_becomes_an_isometry() {
        let pose = FramePose {
            position_m: [0.0, 0.0, -0.0654],
            orientation_wxyz: [0.0, 0.0, 0.0, 1.0], // half a turn about z
        };
        let iso = isometry(&pose);
        let p = iso * nalgebra::Point3::new(1.0, 0.0, 0.0);
        assert!((p - nalgebra::Point3::new(-1.0, 0.0, -0.0654)).norm() < 1e-15);
    }
}
