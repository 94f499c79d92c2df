//! Conversions between the engine's [`reel_engine::Pose`] (blackboard values, YAML literals)
//! and nalgebra poses used by the skills.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use reel_geometry::frames::Pose;

/// Engine pose → nalgebra isometry (the quaternion is normalised).
pub fn to_isometry(p: &reel_engine::Pose) -> Pose {
    let [x, y, z, w] = p.quat_xyzw;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
    Isometry3::from_parts(Translation3::new(p.xyz_m[0], p.xyz_m[1], p.xyz_m[2]), q)
}

/// nalgebra isometry → engine pose.
pub fn from_isometry(p: &Pose) -> reel_engine::Pose {
    let q = p.rotation.quaternion();
    reel_engine::Pose { xyz_m: [p.translation.x, p.translation.y, p.translation.z], quat_xyzw: [q.i, q.j, q.k, q.w] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let p = reel_engine::Pose::from_xyz_rpy([0.01, -0.02, 0.1], [0.1, 0.2, 0.3]);
        let back = from_isometry(&to_isometry(&p));
        for (a, b) in p.xyz_m.iter().chain(p.quat_xyzw.iter()).zip(back.xyz_m.iter().chain(back.quat_xyzw.iter())) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
