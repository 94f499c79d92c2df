//! Bimanual needle fishing (docs/method.md §7, Algorithm 2) as plain functions: the step, the
//! goals down the hanging thread, the bimanual grasp orientation R_bi-grasp, and pose paths.
//!
//! - Step: s = w / tan θ, w half the jaw opening at the thread, θ the half-angle of the cone
//!   the hanging thread may occupy under the holder (the paper's s = 15 mm by default).
//! - Goals: with l_thread the thread between the holder and the needle, N_f = ⌈l_thread / s⌉
//!   goals p_hold − i·s·n (i = 1..N_f, the last clipped to l_thread) when l_thread >
//!   h_workspace, otherwise the one goal p_hold − l_thread·n. They are points of the thread as it
//!   hung at the start, i·s below the first holding point; each handoff's lift raises the
//!   thread by the step just taken, so the free gripper meets goal i one step below the
//!   current holder ([`FishingPlan::approach_point`]).
//! - R_bi-grasp (the paper does not spell it out; docs/method.md §7): the thread hangs along
//!   n at the goal, so the gripper's z (the direction a grasped thread runs in, eq. 13's
//!   convention: away from the needle) is n; its approach axis y is horizontal (perpendicular
//!   to n), from the free arm's side towards the thread; x = y × z, so the jaws close across
//!   the thread in the horizontal plane and the gripper comes in beneath the holder without
//!   crossing it.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use reel_geometry::frames::{Pose, interpolate, rotation_distance, translation_distance};

/// Why fishing cannot be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FishingError {
    #[error("invalid {name} = {value}")]
    InvalidParameter { name: &'static str, value: f64 },
    #[error("the tissue normal is zero or not finite")]
    BadNormal,
    #[error("the free gripper is on the thread's vertical line: no horizontal approach direction")]
    NoApproachDirection,
}

/// s = w / tan θ.
pub fn fishing_step(jaw_half_opening_m: f64, cone_half_angle_rad: f64) -> Result<f64, FishingError> {
    if !(jaw_half_opening_m.is_finite() && jaw_half_opening_m > 0.0) {
        return Err(FishingError::InvalidParameter { name: "jaw_half_opening_m", value: jaw_half_opening_m });
    }
    if !(cone_half_angle_rad > 0.0 && cone_half_angle_rad < std::f64::consts::FRAC_PI_2) {
        return Err(FishingError::InvalidParameter { name: "cone_half_angle_rad", value: cone_half_angle_rad });
    }
    Ok(jaw_half_opening_m / cone_half_angle_rad.tan())
}

/// The goals of Algorithm 2 as distances down the thread from the first holding point.
#[derive(Debug, Clone, PartialEq)]
pub struct FishingPlan {
    /// i·s (the last clipped to l_thread), or [l_thread] when l_thread ≤ h_workspace.
    pub depths_m: Vec<f64>,
    pub step_m: f64,
    pub thread_length_m: f64,
}

impl FishingPlan {
    pub fn new(thread_length_m: f64, h_workspace_m: f64, step_m: f64) -> Result<Self, FishingError> {
        for (name, value) in [("thread_length_m", thread_length_m), ("h_workspace_m", h_workspace_m), ("step_m", step_m)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(FishingError::InvalidParameter { name, value });
            }
        }
        let depths_m = if thread_length_m > h_workspace_m {
            let n_f = (thread_length_m / step_m).ceil() as usize;
            (1..=n_f).map(|i| (i as f64 * step_m).min(thread_length_m)).collect()
        } else {
            vec![thread_length_m]
        };
        Ok(FishingPlan { depths_m, step_m, thread_length_m })
    }

    /// Goal i (1-based) in the thread as it hung at the start: p_hold − depth_i·n.
    pub fn goal(&self, p_hold: Vector3<f64>, n: Vector3<f64>, i: usize) -> Vector3<f64> {
        p_hold - self.depths_m[i - 1] * n
    }

    /// Where the free gripper meets goal i when the thread has been reeled in by `reeled_m`
    /// (the lifts so far) under a holder at `holder`: `depth_i − reeled` below it.
    pub fn approach_point(&self, holder: Vector3<f64>, n: Vector3<f64>, i: usize, reeled_m: f64) -> Vector3<f64> {
        holder - (self.depths_m[i - 1] - reeled_m) * n
    }
}

/// R_bi-grasp: z = n, y horizontal from `free_tip` towards `goal`, x = y × z.
pub fn bi_grasp_rotation(n: Vector3<f64>, free_tip: Vector3<f64>, goal: Vector3<f64>) -> Result<UnitQuaternion<f64>, FishingError> {
    let z = n.try_normalize(1e-12).ok_or(FishingError::BadNormal)?;
    let d = goal - free_tip;
    let y = (d - z * d.dot(&z)).try_normalize(1e-6).ok_or(FishingError::NoApproachDirection)?;
    let x = y.cross(&z);
    Ok(UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]))))
}

/// A pose at `p` with rotation `q`.
pub fn pose(p: Vector3<f64>, q: UnitQuaternion<f64>) -> Pose {
    Isometry3::from_parts(Translation3::from(p), q)
}

/// From `a` to `b` (not including `a`): translation at most `step_m` and rotation at most
/// `step_rad` between consecutive poses.
pub fn pose_path(a: &Pose, b: &Pose, step_m: f64, step_rad: f64) -> Vec<Pose> {
    let k = (translation_distance(a, b) / step_m).max(rotation_distance(a, b) / step_rad).ceil().max(1.0) as usize;
    (1..=k).map(|i| if i == k { *b } else { interpolate(a, b, i as f64 / k as f64) }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_step_keeps_a_thread_inside_the_cone_within_the_jaw() {
        // w = 4 mm, θ = 15°: s = 14.93 mm (the paper's 15 mm)
        let s = fishing_step(4e-3, 15f64.to_radians()).unwrap();
        assert!((s - 4e-3 / 15f64.to_radians().tan()).abs() < 1e-15 && (s - 0.0149).abs() < 1e-4);
        // at depth s a thread on the cone's surface is w off the centre line
        assert!((s * 15f64.to_radians().tan() - 4e-3).abs() < 1e-15);
        assert!(fishing_step(0.0, 0.2).is_err() && fishing_step(4e-3, 0.0).is_err() && fishing_step(4e-3, 1.6).is_err());
    }

    #[test]
    fn goals_are_steps_down_the_thread_or_one_goal_when_it_fits_the_workspace() {
        let n = Vector3::new(0.0, 0.0, -1.0);
        let hold = Vector3::new(0.0, 0.01, 0.05);
        let p = FishingPlan::new(0.05, 0.04, 0.015).unwrap();
        assert_eq!(p.depths_m.len(), 4); // ⌈50 / 15⌉
        for (i, want) in [(1, 0.015), (2, 0.03), (3, 0.045), (4, 0.05)] {
            assert!((p.goal(hold, n, i) - (hold - want * n)).norm() < 1e-15, "goal {i}");
        }
        // after reeling in 2 steps, goal 3 is one step below the holder
        assert!((p.approach_point(hold, n, 3, 0.03) - (hold - 0.015 * n)).norm() < 1e-15);
        let short = FishingPlan::new(0.03, 0.04, 0.015).unwrap();
        assert_eq!(short.depths_m, vec![0.03]);
        assert!(FishingPlan::new(0.05, 0.04, 0.0).is_err());
    }

    #[test]
    fn the_bimanual_grasp_holds_the_hanging_thread_along_z_approaching_horizontally() {
        let n = Vector3::new(0.0, -0.6, -0.8);
        let goal = Vector3::new(0.0, 0.0, 0.1);
        let free = Vector3::new(0.03, 0.01, 0.1);
        let q = bi_grasp_rotation(n, free, goal).unwrap();
        let (x, y, z) = (q * Vector3::x(), q * Vector3::y(), q * Vector3::z());
        assert!((z - n).norm() < 1e-12, "the thread runs along z = n");
        assert!(y.dot(&n).abs() < 1e-12, "approach perpendicular to n");
        assert!(y.dot(&(goal - free)) > 0.0, "towards the thread");
        assert!((x - y.cross(&z)).norm() < 1e-12);
        assert!(matches!(bi_grasp_rotation(n, goal + 0.02 * n, goal), Err(FishingError::NoApproachDirection)));
    }

    #[test]
    fn pose_paths_bound_both_steps() {
        let a = pose(Vector3::zeros(), UnitQuaternion::identity());
        let b = pose(Vector3::new(0.01, 0.0, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0));
        let path = pose_path(&a, &b, 1e-3, 0.01);
        assert_eq!(path.len(), 100);
        assert_eq!(*path.last().unwrap(), b);
    }
}
