//! The gripper orientation at the grasp point and the pre-grasp point (the paper's eq. 13,
//! docs/method.md §4).
//!
//! z = unit(p_grasp − p_prev) with p_prev the neighbouring sample closer to the needle,
//! x = unit(p̂_grasp × z), y = z × x, R = [x y z]; x and y are flipped so that y·n < 0 (y
//! points into the tissue, n being the tissue normal towards the camera). The gripper first
//! aligns with R at the pre-grasp point p_grasp − δoffset·y, then moves to p_grasp.
//! (The paper's text says z points "towards the needle" while its formula points away from
//! it; we follow the formula; docs/method.md §4.)

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Grasp and pre-grasp poses in the camera frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspPose {
    pub grasp: Isometry3<f64>,
    pub pre_grasp: Isometry3<f64>,
}

/// Eq. 13. `None` when the geometry is degenerate (the thread tangent along the line of sight,
/// or coincident points).
pub fn grasp_pose(p_grasp: Vector3<f64>, p_prev: Vector3<f64>, tissue_normal: Vector3<f64>, offset_m: f64) -> Option<GraspPose> {
    let z = (p_grasp - p_prev).try_normalize(1e-12)?;
    let p_hat = p_grasp.try_normalize(1e-12)?;
    let mut x = p_hat.cross(&z).try_normalize(1e-9)?;
    let mut y = z.cross(&x);
    if y.dot(&tissue_normal) > 0.0 {
        x = -x;
        y = -y;
    }
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    let q = UnitQuaternion::from_rotation_matrix(&r);
    let grasp = Isometry3::from_parts(Translation3::from(p_grasp), q);
    let pre_grasp = Isometry3::from_parts(Translation3::from(p_grasp - offset_m * y), q);
    Some(GraspPose { grasp, pre_grasp })
}

/// A variant of eq. 13 that approaches along the tissue normal: y = −n made perpendicular to
/// the thread tangent z, x = y × z. The blades then open parallel to the tissue, which avoids
/// pinching it with one blade when the camera looks at the tissue obliquely (with eq. 13 the
/// opening plane follows the view ray).
pub fn grasp_pose_normal(p_grasp: Vector3<f64>, p_prev: Vector3<f64>, tissue_normal: Vector3<f64>, offset_m: f64) -> Option<GraspPose> {
    let z = (p_grasp - p_prev).try_normalize(1e-12)?;
    let down = -tissue_normal.try_normalize(1e-12)?;
    let y = (down - z * down.dot(&z)).try_normalize(1e-6)?;
    let x = y.cross(&z);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    let q = UnitQuaternion::from_rotation_matrix(&r);
    Some(GraspPose { grasp: Isometry3::from_parts(Translation3::from(p_grasp), q), pre_grasp: Isometry3::from_parts(Translation3::from(p_grasp - offset_m * y), q) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn y_points_into_the_tissue_and_z_along_the_thread() {
        // Camera looks down +z at tissue; normal towards the camera is -z.
        let n = Vector3::new(0.0, 0.0, -1.0);
        let g = grasp_pose(Vector3::new(0.01, 0.0, 0.1), Vector3::new(0.009, 0.0, 0.1), n, 0.02).unwrap();
        let r = g.grasp.rotation.to_rotation_matrix();
        let (x, y, z) = (r.matrix().column(0).into_owned(), r.matrix().column(1).into_owned(), r.matrix().column(2).into_owned());
        assert!((z - Vector3::x()).norm() < 1e-9, "z along the thread: {z}");
        assert!(y.dot(&n) < 0.0, "y into the tissue: {y}");
        assert!((x.cross(&y) - z).norm() < 1e-9, "right-handed");
        // The pre-grasp point is 20 mm back along y, i.e. towards the camera.
        let d = g.pre_grasp.translation.vector - g.grasp.translation.vector;
        assert!((d.norm() - 0.02).abs() < 1e-12 && d.z < 0.0, "{d}");
    }

    #[test]
    fn normal_approach_opens_the_blades_parallel_to_the_tissue() {
        let n = Vector3::new(0.0, -0.5, -1.0).normalize(); // tilted tissue
        let g = grasp_pose_normal(Vector3::new(0.01, 0.0, 0.1), Vector3::new(0.009, 0.0, 0.1), n, 0.02).unwrap();
        let r = g.grasp.rotation.to_rotation_matrix();
        let x = r.matrix().column(0).into_owned();
        assert!(x.dot(&n).abs() < 1e-9, "blade opening axis lies in the tissue plane: {x}");
        assert!((r.matrix().column(1).into_owned() + n).norm() < 1e-9);
    }

    #[test]
    fn degenerate_geometry_is_none() {
        let n = Vector3::new(0.0, 0.0, -1.0);
        assert!(grasp_pose(Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.0, 0.0, 0.09), n, 0.02).is_none(), "tangent along the line of sight");
        assert!(grasp_pose(Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.0, 0.0, 0.1), n, 0.02).is_none());
    }
}
