//! Lifting the grasped thread (docs/method.md §5, eqs. 14–16) and lengthening it (§6), as
//! paths of gripper poses (camera frame, metres) the motion nodes stream.
//!
//! Circular lift: with p_1 the needle end, v = p_grasp − p_1, φ = arccos(v̂·n),
//! a = unit(v̂ × n), ΔR = AxisAngle(a, φ). The gripper moves on the arc of radius |v| about p_1,
//! p(t) = p_1 + AxisAngle(a, t·φ)·v, t ∈ [0, 1], to p_1 + |v|·n, and its orientation turns by the
//! same fraction of ΔR, R(t) = AxisAngle(a, t·φ)·R_grasp, ending at ΔR·R_grasp.
//!
//! Direct lift (the paper's baseline): straight along n from the grasp point, orientation kept,
//! to the height above p_1 the circular lift ends at (|v| along n), so the two are compared at
//! the same final height.
//!
//! Lengthening: along n by d_l, clipped so the gripper ends at most h_workspace above the
//! tissue measured along n.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use reel_geometry::frames::Pose;

/// Why a lift or lengthening has no path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LiftError {
    #[error("the grasp point is {radius_m:.5} m from the needle end p1: no arc to lift on (at least {min_m} m)")]
    GraspAtNeedle { radius_m: f64, min_m: f64 },
    #[error("the thread from the needle end to the grasp point points into the tissue (v̂·n = {cos:.3}): the rotation axis v̂ × n is undefined")]
    Antiparallel { cos: f64 },
    #[error("the tissue normal is zero or not finite")]
    BadNormal,
    #[error("invalid {name} = {value}")]
    InvalidParameter { name: &'static str, value: f64 },
}

/// Smallest grasp-to-needle distance the arc is defined for.
pub const MIN_RADIUS_M: f64 = 1e-4;

/// The geometry of a circular lift (eqs. 14–16).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircularLift {
    /// p_1, the needle end.
    pub pivot_m: Vector3<f64>,
    /// v = p_grasp − p_1.
    pub v_m: Vector3<f64>,
    /// The unit tissue normal n.
    pub normal: Vector3<f64>,
    /// a = unit(v̂ × n) (any axis perpendicular to n when φ = 0).
    pub axis: Unit<Vector3<f64>>,
    /// φ = arccos(v̂·n).
    pub angle_rad: f64,
    /// The gripper pose at the grasp, R_grasp and p_grasp.
    pub start: Pose,
}

impl CircularLift {
    /// Eq. 14–16 from the gripper's pose at the grasp, the needle end and the tissue normal.
    pub fn new(start: Pose, pivot_m: Vector3<f64>, normal: Vector3<f64>) -> Result<Self, LiftError> {
        let n = unit_normal(normal)?;
        let v = start.translation.vector - pivot_m;
        let r = v.norm();
        if !(r >= MIN_RADIUS_M) {
            return Err(LiftError::GraspAtNeedle { radius_m: r, min_m: MIN_RADIUS_M });
        }
        let v_hat = v / r;
        let cos = v_hat.dot(&n).clamp(-1.0, 1.0);
        let angle_rad = cos.acos();
        let axis = match Unit::try_new(v_hat.cross(&n), 1e-9) {
            Some(a) => a,
            // v̂ ∥ n: already straight up, no rotation (any axis will do for a zero angle).
            None if cos > 0.0 => Unit::new_normalize(n.cross(&Vector3::x()).try_normalize(1e-9).unwrap_or_else(|| n.cross(&Vector3::y()))),
            None => return Err(LiftError::Antiparallel { cos }),
        };
        Ok(CircularLift { pivot_m, v_m: v, normal: n, axis, angle_rad, start })
    }

    /// |v|, the arc's radius.
    pub fn radius_m(&self) -> f64 {
        self.v_m.norm()
    }

    /// Length of the arc the gripper travels, |v|·φ.
    pub fn arc_length_m(&self) -> f64 {
        self.radius_m() * self.angle_rad
    }

    /// AxisAngle(a, t·φ).
    pub fn rotation_at(&self, t: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&self.axis, t * self.angle_rad)
    }

    /// The gripper pose at fraction t ∈ [0, 1] of the arc.
    pub fn pose_at(&self, t: f64) -> Pose {
        let q = self.rotation_at(t);
        Isometry3::from_parts(Translation3::from(self.pivot_m + q * self.v_m), q * self.start.rotation)
    }

    /// p_1 + |v|·n, where the arc ends.
    pub fn end_point_m(&self) -> Vector3<f64> {
        self.pivot_m + self.radius_m() * self.normal
    }

    /// The poses at most `step_m` of arc apart, from (not including) the start to the end.
    pub fn path(&self, step_m: f64) -> Result<Vec<Pose>, LiftError> {
        check_step(step_m)?;
        let k = (self.arc_length_m() / step_m).ceil().max(1.0) as usize;
        Ok((1..=k).map(|i| self.pose_at(i as f64 / k as f64)).collect())
    }
}

fn check_step(step_m: f64) -> Result<(), LiftError> {
    if step_m.is_finite() && step_m > 0.0 { Ok(()) } else { Err(LiftError::InvalidParameter { name: "step_m", value: step_m }) }
}

fn unit_normal(n: Vector3<f64>) -> Result<Vector3<f64>, LiftError> {
    if !n.iter().all(|x| x.is_finite()) {
        return Err(LiftError::BadNormal);
    }
    n.try_normalize(1e-12).ok_or(LiftError::BadNormal)
}

/// A straight path from `start` by `offset_m`, orientation kept, at most `step_m` apart (from,
/// not including, the start).
pub fn straight_path(start: Pose, offset_m: Vector3<f64>, step_m: f64) -> Result<Vec<Pose>, LiftError> {
    check_step(step_m)?;
    let k = (offset_m.norm() / step_m).ceil().max(1.0) as usize;
    Ok((1..=k).map(|i| Isometry3::from_parts(Translation3::from(start.translation.vector + offset_m * (i as f64 / k as f64)), start.rotation)).collect())
}

/// The direct lift's offset: along n, to the height above p_1 the circular lift ends at (|v|).
pub fn direct_lift_offset(start: Pose, pivot_m: Vector3<f64>, normal: Vector3<f64>) -> Result<Vector3<f64>, LiftError> {
    let n = unit_normal(normal)?;
    let v = start.translation.vector - pivot_m;
    let r = v.norm();
    if !(r >= MIN_RADIUS_M) {
        return Err(LiftError::GraspAtNeedle { radius_m: r, min_m: MIN_RADIUS_M });
    }
    Ok(n * (r - v.dot(&n)).max(0.0))
}

/// The lengthening move (§6): how far along n, given the gripper's height above the tissue
/// along n now, the wanted distance d_l and h_workspace. Never negative: a gripper already at
/// or above h_workspace (within a micrometre) does not move.
pub fn lengthen_distance(height_m: f64, distance_m: f64, h_workspace_m: f64) -> Result<f64, LiftError> {
    for (name, value) in [("height_m", height_m), ("distance_m", distance_m), ("h_workspace_m", h_workspace_m)] {
        if !value.is_finite() {
            return Err(LiftError::InvalidParameter { name, value });
        }
    }
    if distance_m < 0.0 {
        return Err(LiftError::InvalidParameter { name: "distance_m", value: distance_m });
    }
    let d = distance_m.min(h_workspace_m - height_m);
    // Below a micrometre is no move (a gripper at h_workspace up to rounding).
    Ok(if d < 1e-6 { 0.0 } else { d })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start(p: [f64; 3]) -> Pose {
        Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), UnitQuaternion::from_euler_angles(0.3, -0.2, 0.5))
    }

    #[test]
    fn the_arc_keeps_its_radius_ends_above_the_needle_and_turns_the_gripper_in_step() {
        // Camera frame: n points to the camera (−z); the grasp 20 mm from p1 along x, 1 mm up.
        let n = Vector3::new(0.0, 0.0, -1.0);
        let p1 = Vector3::new(0.01, 0.02, 0.12);
        let s = start([0.03, 0.02, 0.119]);
        let lift = CircularLift::new(s, p1, n * 3.0).unwrap();
        let r = lift.radius_m();
        let path = lift.path(0.5e-3).unwrap();
        assert!(path.len() >= (r * lift.angle_rad / 0.5e-3) as usize);
        let delta = lift.rotation_at(1.0);
        for (k, p) in path.iter().enumerate() {
            assert!(((p.translation.vector - p1).norm() - r).abs() < 1e-12, "point {k} off the circle");
            // the gripper turned by the same fraction of ΔR as the point along the arc
            let turned = (p.translation.vector - p1).angle(&lift.v_m);
            let rot = (p.rotation * s.rotation.inverse()).angle();
            assert!((turned - rot).abs() < 1e-9, "point {k}: {turned} vs {rot}");
        }
        let end = path.last().unwrap();
        assert!((end.translation.vector - (p1 + r * n)).norm() < 1e-12);
        assert!((end.rotation.angle_to(&(delta * s.rotation))) < 1e-12);
        // ΔR takes v̂ onto n
        assert!((delta * lift.v_m.normalize() - n).norm() < 1e-12);
        // consecutive points at most the step apart
        assert!(path.windows(2).all(|w| (w[1].translation.vector - w[0].translation.vector).norm() <= 0.5e-3 + 1e-12));
    }

    #[test]
    fn degenerate_geometry_is_an_error_and_a_vertical_thread_does_not_move() {
        let n = Vector3::new(0.0, 0.0, -1.0);
        let p1 = Vector3::new(0.0, 0.0, 0.1);
        assert!(matches!(CircularLift::new(start([0.0, 0.0, 0.1]), p1, n), Err(LiftError::GraspAtNeedle { .. })));
        assert!(matches!(CircularLift::new(start([0.0, 0.0, 0.11]), p1, n), Err(LiftError::Antiparallel { .. })));
        assert!(matches!(CircularLift::new(start([0.01, 0.0, 0.1]), p1, Vector3::zeros()), Err(LiftError::BadNormal)));
        let up = CircularLift::new(start([0.0, 0.0, 0.09]), p1, n).unwrap();
        assert_eq!(up.angle_rad, 0.0);
        let path = up.path(1e-3).unwrap();
        assert_eq!(path.len(), 1);
        assert!((path[0].translation.vector - Vector3::new(0.0, 0.0, 0.09)).norm() < 1e-12);
    }

    #[test]
    fn the_direct_lift_rises_along_n_to_the_same_height_keeping_the_orientation() {
        let n = Vector3::new(0.0, 0.0, -1.0);
        let p1 = Vector3::new(0.0, 0.0, 0.1);
        let s = start([0.02, 0.0, 0.099]);
        let off = direct_lift_offset(s, p1, n).unwrap();
        let r = (s.translation.vector - p1).norm();
        assert!((off - n * (r - 1e-3)).norm() < 1e-12);
        let path = straight_path(s, off, 1e-3).unwrap();
        let end = path.last().unwrap();
        assert!(((end.translation.vector - p1).dot(&n) - r).abs() < 1e-12, "same height above p1 as the arc's end");
        assert!(path.iter().all(|p| p.rotation == s.rotation));
    }

    #[test]
    fn lengthening_is_clipped_at_h_workspace() {
        // (height now, wanted, h_workspace) → distance
        let cases = [(0.02, 0.03, 0.08, 0.03), (0.06, 0.03, 0.08, 0.02), (0.08, 0.03, 0.08, 0.0), (0.09, 0.03, 0.08, 0.0)];
        for (h, d, w, want) in cases {
            assert!((lengthen_distance(h, d, w).unwrap() - want).abs() < 1e-12, "{h} {d} {w}");
        }
        assert!(lengthen_distance(0.0, -1.0, 0.08).is_err());
        assert!(lengthen_distance(f64::NAN, 0.01, 0.08).is_err());
    }
}
