//! Each arm's `camera_T_base` from a dVRK camera-registration file (the JSON written by
//! dvrk_camera_registration: `{"base-frame": {"reference-frame": …, "transform": 4×4}}`, the
//! arm's base frame in the camera frame).
//!
//! The tool writes two files: `PSMn-registration-open-cv.json` in the OpenCV camera frame
//! (x right, y down, z forward: the frame perception works in, used as is) and
//! `PSMn-registration-dVRK.json` in the dVRK camera frame, which flips x and y
//! (`T_dvrk = diag(−1, −1, 1, 1) · T_opencv`); the flip is undone here. The transform must be
//! rigid: a rotation (orthonormal, determinant +1, no reflection), a finite translation, and
//! the last row `[0, 0, 0, 1]`. See docs/dvrk.md.

use std::path::Path;

use nalgebra::{Matrix3, Matrix4, Rotation3, Vector3};
use reel_geometry::frames::{Pose, Registration, pose_from};

use crate::config::{RegistrationConfig, RegistrationFrame};
use crate::error::DvrkError;

/// How far RᵀR may be from I (registration files print about 6 digits).
const ORTHONORMAL_TOLERANCE: f64 = 1e-4;

/// The frame a file's name says it is in (`…-dVRK.json`, `…-open-cv.json`).
pub fn frame_from_name(path: &Path) -> Option<RegistrationFrame> {
    let name = path.file_name()?.to_str()?.to_ascii_lowercase();
    if name.ends_with("-dvrk.json") {
        Some(RegistrationFrame::Dvrk)
    } else if name.ends_with("-open-cv.json") || name.ends_with("-opencv.json") {
        Some(RegistrationFrame::Opencv)
    } else {
        None
    }
}

/// The OpenCV ↔ dVRK camera-frame flip (its own inverse).
pub fn dvrk_camera_flip() -> Matrix4<f64> {
    Matrix4::from_diagonal(&nalgebra::Vector4::new(-1.0, -1.0, 1.0, 1.0))
}

/// Reads an arm's registration (`field` names the configuration field in errors).
pub fn load(cfg: &RegistrationConfig, field: &str) -> Result<Registration, DvrkError> {
    let path = &cfg.file;
    let err = |reason: String| DvrkError::Registration { path: path.clone(), field: field.to_string(), reason };
    let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read it: {e}")))?;
    let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| err(format!("not JSON: {e}")))?;
    let transform = json
        .get("base-frame")
        .and_then(|b| b.get("transform"))
        .ok_or_else(|| err("no `base-frame.transform` (expected the dvrk_camera_registration format)".into()))?;
    let m = matrix4(transform).map_err(err)?;
    let frame = cfg.frame.or_else(|| frame_from_name(path)).ok_or_else(|| err("unknown camera frame: give `frame: dvrk` or `frame: opencv`".into()))?;
    let m = match frame {
        RegistrationFrame::Opencv => m,
        RegistrationFrame::Dvrk => dvrk_camera_flip() * m,
    };
    Ok(Registration::new(rigid(&m).map_err(err)?))
}

/// A 4×4 matrix from JSON rows.
fn matrix4(v: &serde_json::Value) -> Result<Matrix4<f64>, String> {
    let rows = v.as_array().filter(|r| r.len() == 4).ok_or("`transform` must be 4 rows of 4 numbers")?;
    let mut m = Matrix4::zeros();
    for (i, row) in rows.iter().enumerate() {
        let cols = row.as_array().filter(|c| c.len() == 4).ok_or(format!("`transform` row {i} must have 4 numbers"))?;
        for (j, x) in cols.iter().enumerate() {
            m[(i, j)] = x.as_f64().filter(|x| x.is_finite()).ok_or(format!("`transform[{i}][{j}]` is not a finite number"))?;
        }
    }
    Ok(m)
}

/// The pose of a rigid 4×4 transform, or why it is not one.
pub fn rigid(m: &Matrix4<f64>) -> Result<Pose, String> {
    let last = m.row(3);
    if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > 1e-9 {
        return Err(format!("not a rigid transform: the last row is {:?}, expected [0, 0, 0, 1]", [last[0], last[1], last[2], last[3]]));
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let off = (r.transpose() * r - Matrix3::identity()).abs().max();
    if off > ORTHONORMAL_TOLERANCE {
        return Err(format!("not a rigid transform: the rotation part is not orthonormal (|RᵀR − I| = {off:.2e}; scaled or sheared?)"));
    }
    let det = r.determinant();
    if det < 0.0 {
        return Err(format!("not a rigid transform: the rotation part is a reflection (determinant {det:.4})"));
    }
    let t: Vector3<f64> = m.fixed_view::<3, 1>(0, 3).into_owned();
    Ok(pose_from(Rotation3::from_matrix_unchecked(r).renormalize_owned(), t))
}

/// Writes `camera_T_base` as a dvrk_camera_registration file in `frame` (what the tool
/// writes; `reel sim serve-ros --registration-out` uses it for the simulator's arms).
pub fn write(path: &Path, registration: &Registration, frame: RegistrationFrame) -> std::io::Result<()> {
    let m = registration.camera_t_base.to_homogeneous();
    let m = match frame {
        RegistrationFrame::Opencv => m,
        RegistrationFrame::Dvrk => dvrk_camera_flip() * m,
    };
    let rows: Vec<Vec<f64>> = (0..4).map(|i| (0..4).map(|j| m[(i, j)]).collect()).collect();
    let json = serde_json::json!({"base-frame": {"reference-frame": "camera", "transform": rows}});
    std::fs::write(path, format!("{}\n", serde_json::to_string_pretty(&json).unwrap_or_default()))
}

trait Renormalize {
    fn renormalize_owned(self) -> Rotation3<f64>;
}

impl Renormalize for Rotation3<f64> {
    fn renormalize_owned(mut self) -> Rotation3<f64> {
        self.renormalize();
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    fn file(dir: &Path, name: &str, m: &Matrix4<f64>) -> std::path::PathBuf {
        let rows: Vec<Vec<f64>> = (0..4).map(|i| (0..4).map(|j| m[(i, j)]).collect()).collect();
        let p = dir.join(name);
        std::fs::write(&p, serde_json::json!({"base-frame": {"reference-frame": "cam", "transform": rows}}).to_string()).unwrap();
        p
    }

    #[test]
    fn dvrk_frame_is_flipped_back_and_opencv_is_kept() {
        let d = tempfile::tempdir().unwrap();
        let pose = Isometry3::from_parts(Translation3::new(0.1, -0.05, 0.2), UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0));
        let reg = Registration::new(pose);
        let p1 = d.path().join("PSM1-registration-dVRK.json");
        write(&p1, &reg, RegistrationFrame::Dvrk).unwrap();
        let p2 = d.path().join("PSM1-registration-open-cv.json");
        write(&p2, &reg, RegistrationFrame::Opencv).unwrap();
        for p in [p1.clone(), p2] {
            let r = load(&RegistrationConfig { file: p, frame: None }, "arms.psm1.registration").unwrap();
            assert!((r.camera_t_base.to_homogeneous() - pose.to_homogeneous()).abs().max() < 1e-9);
        }
        // The dVRK file holds the flipped transform: x and y rows negated.
        let raw: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p1).unwrap()).unwrap();
        let t03 = raw["base-frame"]["transform"][0][3].as_f64().unwrap();
        assert!((t03 + 0.1).abs() < 1e-12);
    }

    #[test]
    fn non_rigid_transforms_are_refused_with_the_file_and_field() {
        let d = tempfile::tempdir().unwrap();
        let mut scaled = Matrix4::identity();
        scaled[(0, 0)] = 2.0;
        let mut reflect = Matrix4::identity();
        reflect[(2, 2)] = -1.0;
        let mut last = Matrix4::identity();
        last[(3, 0)] = 0.5;
        for (name, m, why) in [("a-open-cv.json", scaled, "orthonormal"), ("b-open-cv.json", reflect, "reflection"), ("c-open-cv.json", last, "last row")] {
            let p = file(d.path(), name, &m);
            let e = load(&RegistrationConfig { file: p, frame: None }, "arms.psm2.registration").unwrap_err().to_string();
            assert!(e.contains(name) && e.contains("arms.psm2.registration") && e.contains(why), "{e}");
        }
        let p = d.path().join("bad-open-cv.json");
        std::fs::write(&p, "{\"base-frame\": {\"transform\": [[1, 0, 0]]}}").unwrap();
        let e = load(&RegistrationConfig { file: p, frame: None }, "f").unwrap_err().to_string();
        assert!(e.contains("4 rows"), "{e}");
    }
}
