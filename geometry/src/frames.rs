//! Frames and poses: the conventions every room shares, registrations and small pose helpers.
//!
//! Conventions (SI units everywhere):
//! - **Camera frame** (left rectified camera): x right, y down, z forward = depth.
//! - **Arm base frame**: what the dVRK reports in `measured_cp`; each arm has a registration
//!   `camera_T_base` ([`Registration`]) so that `p_camera = camera_T_base · p_base`.
//! - **Gripper (tool-tip) frame** (docs/method.md §4, eq. 13): origin at the jaw tips, +y is the
//!   approach direction (from the wrist towards the tips; "y points into the tissue"), the jaws
//!   close along ±x, and a grasped thread runs along z.
//! - **Simulator world frame**: z up (gravity is −z), the tissue lies near z = 0.

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A rigid pose `a_T_b` (maps points of frame b into frame a).
pub type Pose = Isometry3<f64>;

/// The registration of one arm: its base frame expressed in the camera frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Registration {
    /// `camera_T_base`: p_camera = camera_T_base · p_base.
    pub camera_t_base: Pose,
}

impl Registration {
    /// Wraps a `camera_T_base` transform.
    pub fn new(camera_t_base: Pose) -> Self {
        Registration { camera_t_base }
    }
    /// A pose given in the camera frame, expressed in the base frame.
    pub fn to_base(&self, camera_pose: &Pose) -> Pose {
        self.camera_t_base.inverse() * camera_pose
    }
    /// A pose given in the base frame, expressed in the camera frame.
    pub fn to_camera(&self, base_pose: &Pose) -> Pose {
        self.camera_t_base * base_pose
    }
}

/// A pose from a translation and a rotation matrix.
pub fn pose_from(rotation: Rotation3<f64>, translation: Vector3<f64>) -> Pose {
    Isometry3::from_parts(Translation3::from(translation), UnitQuaternion::from_rotation_matrix(&rotation))
}

/// The pose of a camera (x right, y down, z forward) at `eye` looking at `target`, with
/// `up` (world) appearing upwards in the image (i.e. along −y of the camera).
/// Returns `world_T_camera`, or `None` when the view direction is degenerate.
pub fn look_at_camera(eye: Point3<f64>, target: Point3<f64>, up: Vector3<f64>) -> Option<Pose> {
    let z = (target - eye).try_normalize(1e-12)?;
    let x = (-up).cross(&z).try_normalize(1e-9)?; // image right (y down = −up, x = y × z)
    let y = z.cross(&x);
    let r = Rotation3::from_basis_unchecked(&[x, y, z]);
    Some(pose_from(r, eye.coords))
}

/// Translation distance between two poses (m).
pub fn translation_distance(a: &Pose, b: &Pose) -> f64 {
    (a.translation.vector - b.translation.vector).norm()
}

/// Rotation angle between two poses (rad, in [0, π]).
pub fn rotation_distance(a: &Pose, b: &Pose) -> f64 {
    a.rotation.angle_to(&b.rotation)
}

/// Interpolates two poses: linear in translation, slerp in rotation; `t` in [0, 1].
pub fn interpolate(a: &Pose, b: &Pose, t: f64) -> Pose {
    let t = t.clamp(0.0, 1.0);
    let p = a.translation.vector.lerp(&b.translation.vector, t);
    let q = a.rotation.try_slerp(&b.rotation, t, 1e-9).unwrap_or(if t < 0.5 { a.rotation } else { b.rotation });
    Isometry3::from_parts(Translation3::from(p), q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registration_round_trip() {
        let reg = Registration::new(Isometry3::new(Vector3::new(0.1, -0.02, 0.3), Vector3::new(0.2, 0.1, -0.4)));
        let p = Isometry3::new(Vector3::new(0.01, 0.02, 0.03), Vector3::new(0.0, 0.3, 0.0));
        let back = reg.to_camera(&reg.to_base(&p));
        assert!(translation_distance(&p, &back) < 1e-12);
        assert!(rotation_distance(&p, &back) < 1e-9);
    }

    #[test]
    fn look_at_down_has_world_up_towards_image_top() {
        let cam = look_at_camera(Point3::new(0.0, 0.0, 0.1), Point3::origin(), Vector3::y()).unwrap();
        // The optical axis points down (world −z).
        let z = cam.rotation * Vector3::z();
        assert!((z - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        // A world point further along +y appears with smaller image y (higher in the image).
        let p = cam.inverse_transform_point(&Point3::new(0.0, 0.01, 0.0));
        assert!(p.y < 0.0);
        assert!((p.z - 0.1).abs() < 1e-12);
    }

    #[test]
    fn interpolate_endpoints_and_middle() {
        let a = Isometry3::new(Vector3::zeros(), Vector3::zeros());
        let b = Isometry3::new(Vector3::new(0.02, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0));
        assert!(translation_distance(&interpolate(&a, &b, 0.0), &a) < 1e-12);
        assert!(translation_distance(&interpolate(&a, &b, 1.0), &b) < 1e-12);
        let m = interpolate(&a, &b, 0.5);
        assert!((m.translation.x - 0.01).abs() < 1e-12);
        assert!((rotation_distance(&a, &m) - 0.5).abs() < 1e-9);
    }
}
