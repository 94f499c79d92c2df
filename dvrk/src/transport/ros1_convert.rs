//! Conversions between the ROS 1 messages and the backend's types. Malformed messages (a
//! non-finite value, a zero quaternion, an empty joint state) convert to `None`: they are
//! counted and ignored, never a panic.

use std::time::{SystemTime, UNIX_EPOCH};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use roslibrust::codegen::integral_types::Time;

use crate::msgs::{geometry_msgs, sensor_msgs, std_msgs};

/// Seconds of a ROS time (0 for a zero stamp).
pub fn time_s(t: &Time) -> f64 {
    t.secs as f64 + t.nsecs as f64 * 1e-9
}

/// The ROS time of now (wall clock, as ROS 1 nodes stamp).
pub fn now_time() -> Time {
    time_of(SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0))
}

/// The ROS time of `s` seconds since the epoch.
pub fn time_of(s: f64) -> Time {
    let s = s.max(0.0);
    let secs = s.floor();
    Time { secs: secs.min(i32::MAX as f64) as i32, nsecs: (((s - secs) * 1e9) as i32).clamp(0, 999_999_999) }
}

/// A header stamped now.
pub fn header(frame_id: &str) -> std_msgs::Header {
    std_msgs::Header { seq: 0, stamp: now_time(), frame_id: frame_id.to_string() }
}

/// The pose of a geometry_msgs/Pose, None if not finite or the quaternion is degenerate.
pub fn pose_of(p: &geometry_msgs::Pose) -> Option<Isometry3<f64>> {
    let (t, q) = (&p.position, &p.orientation);
    let v = [t.x, t.y, t.z, q.x, q.y, q.z, q.w];
    if !v.iter().all(|x| x.is_finite()) {
        return None;
    }
    let quat = Quaternion::new(q.w, q.x, q.y, q.z);
    let n = quat.norm();
    if !(0.5..=1.5).contains(&n) {
        return None;
    }
    Some(Isometry3::from_parts(Translation3::new(t.x, t.y, t.z), UnitQuaternion::from_quaternion(quat)))
}

/// A geometry_msgs/Pose of an isometry.
pub fn pose_msg(p: &Isometry3<f64>) -> geometry_msgs::Pose {
    let q = p.rotation.quaternion();
    geometry_msgs::Pose {
        position: geometry_msgs::Point { x: p.translation.x, y: p.translation.y, z: p.translation.z },
        orientation: geometry_msgs::Quaternion { x: q.i, y: q.j, z: q.k, w: q.w },
    }
}

/// A PoseStamped stamped now.
pub fn pose_stamped(p: &Isometry3<f64>, frame_id: &str) -> geometry_msgs::PoseStamped {
    geometry_msgs::PoseStamped { header: header(frame_id), pose: pose_msg(p) }
}

/// The first position of a JointState (the jaw angle), None if missing or not finite.
pub fn first_position(js: &sensor_msgs::JointState) -> Option<f64> {
    js.position.first().copied().filter(|x| x.is_finite())
}

/// A JointState with one position, stamped now.
pub fn joint_state(position: f64, name: &str) -> sensor_msgs::JointState {
    sensor_msgs::JointState { header: header(""), name: vec![name.to_string()], position: vec![position], velocity: vec![], effort: vec![] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn malformed_poses_are_none() {
        let mut p = pose_msg(&Isometry3::translation(0.1, 0.2, 0.3));
        assert!(pose_of(&p).is_some());
        p.orientation.w = 0.0;
        assert!(pose_of(&p).is_none());
        let mut p = pose_msg(&Isometry3::identity());
        p.position.x = f64::NAN;
        assert!(pose_of(&p).is_none());
        assert!(first_position(&sensor_msgs::JointState::default()).is_none());
        assert!((time_s(&time_of(12.25)) - 12.25).abs() < 1e-6);
    }
}
