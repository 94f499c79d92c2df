//! Stereo calibration: reading OpenCV FileStorage YAML (K1, K2, D1, D2, R, T, ImageSize, as in
//! the thread-reconstruction dataset) and ROS `camera_info` YAML (one file per camera), and
//! rectification of pairs that are not rectified yet (OpenCV `stereoRectify` + `remap`).
//!
//! The rectified pinhole model is the one the spline fit linearises (docs/method.md §1, step 5):
//! [u·z, v·z, z]ᵀ = K·B(s) with K = [[f, 0, cx], [0, f, cy], [0, 0, 1]], and depth from
//! disparity z = f·b / (d − (cx_L − cx_R)). Units of T set the units of every 3D result.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use opencv::core::{self, FileStorage, Mat, Size};
use opencv::prelude::*;
use serde::Deserialize;

use super::error::{CalibrationError, CvContext, PerceptionError};

/// A stereo calibration as stored (before rectification).
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Where it was read from (for error messages), or a description.
    pub source: String,
    pub k1: Matrix3<f64>,
    pub k2: Matrix3<f64>,
    pub d1: Vec<f64>,
    pub d2: Vec<f64>,
    /// Rotation and translation from the left to the right camera (OpenCV convention).
    pub r: Matrix3<f64>,
    pub t: Vector3<f64>,
    /// Image width and height in pixels.
    pub width: i32,
    pub height: i32,
    /// Factor that converts the calibration's length unit (the unit of T) to metres, when
    /// known (1e-3 for mm); `None` for unit-less data such as Blender scene units.
    pub unit_to_m: Option<f64>,
}

/// The rectified left camera and baseline: what every 3D computation uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RectifiedCamera {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Principal point x of the rectified right camera.
    pub cx_right: f64,
    /// Baseline |T| (> 0) in the calibration's unit.
    pub baseline: f64,
    pub width: i32,
    pub height: i32,
}

impl RectifiedCamera {
    /// The dataset-like camera unit tests use (fx 889 px, 640×480, baseline 0.5).
    #[cfg(test)]
    pub(crate) fn test_camera() -> Self {
        RectifiedCamera { fx: 889.0, fy: 889.0, cx: 320.0, cy: 240.0, cx_right: 320.0, baseline: 0.5, width: 640, height: 480 }
    }
}

impl RectifiedCamera {
    /// Depth from a disparity d = x_left − x_right (pixels).
    pub fn depth_from_disparity(&self, d: f64) -> f64 {
        self.fx * self.baseline / (d - (self.cx - self.cx_right))
    }
    /// Disparity of a point at depth z.
    pub fn disparity_from_depth(&self, z: f64) -> f64 {
        self.fx * self.baseline / z + (self.cx - self.cx_right)
    }
    /// The 3D point (left rectified frame) of pixel (u, v) at depth z.
    pub fn back_project(&self, u: f64, v: f64, z: f64) -> Vector3<f64> {
        Vector3::new((u - self.cx) * z / self.fx, (v - self.cy) * z / self.fy, z)
    }
    /// Pixel of a 3D point in the left image.
    pub fn project_left(&self, p: &Vector3<f64>) -> (f64, f64) {
        (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy)
    }
    /// Pixel of a 3D point in the right rectified image.
    pub fn project_right(&self, p: &Vector3<f64>) -> (f64, f64) {
        (self.fx * (p.x - self.baseline) / p.z + self.cx_right, self.fy * p.y / p.z + self.cy)
    }
    /// dz/dd at depth z: the depth change of one pixel of disparity.
    pub fn depth_per_disparity(&self, z: f64) -> f64 {
        z * z / (self.fx * self.baseline)
    }
}

/// Remap tables that rectify a pair (computed once per calibration).
pub struct Rectifier {
    map1_l: Mat,
    map2_l: Mat,
    map1_r: Mat,
    map2_r: Mat,
}

impl std::fmt::Debug for Rectifier {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Rectifier")
    }
}

impl Rectifier {
    /// Rectify a left/right pair (any type OpenCV `remap` accepts).
    pub fn apply(&self, left: &Mat, right: &Mat) -> Result<(Mat, Mat), PerceptionError> {
        let mut l = Mat::default();
        let mut r = Mat::default();
        opencv::imgproc::remap(left, &mut l, &self.map1_l, &self.map2_l, opencv::imgproc::INTER_LINEAR,
            core::BORDER_CONSTANT, core::Scalar::all(255.0)).stage("rectify left")?;
        opencv::imgproc::remap(right, &mut r, &self.map1_r, &self.map2_r, opencv::imgproc::INTER_LINEAR,
            core::BORDER_CONSTANT, core::Scalar::all(255.0)).stage("rectify right")?;
        Ok((l, r))
    }
}

fn mat_to_vec(m: &Mat) -> Result<Vec<f64>, String> {
    let mut f = Mat::default();
    m.convert_to(&mut f, core::CV_64F, 1.0, 0.0).map_err(|e| e.to_string())?;
    let f = if f.is_continuous() { f } else { f.try_clone().map_err(|e| e.to_string())? };
    Ok(f.data_typed::<f64>().map_err(|e| e.to_string())?.to_vec())
}

fn m3(v: &[f64]) -> Matrix3<f64> {
    Matrix3::from_row_slice(&v[..9])
}

impl Calibration {
    /// Read an OpenCV FileStorage YAML/XML file with K1, K2, D1, D2, R, T, ImageSize.
    /// ImageSize is `[rows, cols]` (the dataset's convention) as a matrix or a sequence.
    pub fn from_opencv_yaml(path: impl AsRef<Path>) -> Result<Self, CalibrationError> {
        let path = path.as_ref();
        let pb = || path.to_path_buf();
        if !path.is_file() {
            return Err(CalibrationError::Open { path: pb(), reason: "no such file".into() });
        }
        let p = path.to_str().ok_or_else(|| CalibrationError::Open { path: pb(), reason: "path is not UTF-8".into() })?;
        // OpenCV answers an empty file with a raw assertion.
        if std::fs::metadata(path).is_ok_and(|m| m.len() == 0) {
            return Err(CalibrationError::Open { path: pb(), reason: "the file is empty".into() });
        }
        let fs = FileStorage::new(p, core::FileStorage_Mode::READ as i32, "")
            .map_err(|e| CalibrationError::Open { path: pb(), reason: e.message.clone() })?;
        if !fs.is_opened().unwrap_or(false) {
            return Err(CalibrationError::Open { path: pb(), reason: "OpenCV could not parse it".into() });
        }
        let read = |field: &'static str, len: usize| -> Result<Vec<f64>, CalibrationError> {
            let node = fs.get(field).map_err(|e| CalibrationError::BadField { path: pb(), field, reason: e.message.clone() })?;
            if node.empty().unwrap_or(true) || node.is_none().unwrap_or(true) {
                return Err(CalibrationError::MissingField { path: pb(), field });
            }
            let v = if node.is_seq().unwrap_or(false) {
                let n = node.size().unwrap_or(0);
                let mut v = Vec::with_capacity(n);
                for i in 0..n {
                    let e = node.at(i as i32).map_err(|e| CalibrationError::BadField { path: pb(), field, reason: e.message.clone() })?;
                    if !(e.is_real().unwrap_or(false) || e.is_int().unwrap_or(false)) {
                        return Err(CalibrationError::BadField { path: pb(), field, reason: format!("element {i} is not a number") });
                    }
                    v.push(e.to_f64().unwrap_or(f64::NAN));
                }
                v
            } else {
                let m = node.mat().map_err(|e| CalibrationError::BadField { path: pb(), field, reason: e.message.clone() })?;
                if m.empty() {
                    return Err(CalibrationError::BadField { path: pb(), field, reason: "not a matrix".into() });
                }
                mat_to_vec(&m).map_err(|reason| CalibrationError::BadField { path: pb(), field, reason })?
            };
            if v.len() < len {
                return Err(CalibrationError::BadField { path: pb(), field, reason: format!("expected {len} numbers, found {}", v.len()) });
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(CalibrationError::BadField { path: pb(), field, reason: "contains a non-finite number".into() });
            }
            Ok(v)
        };
        let k1 = m3(&read("K1", 9)?);
        let k2 = m3(&read("K2", 9)?);
        let d1 = read("D1", 0)?;
        let d2 = read("D2", 0)?;
        let r = m3(&read("R", 9)?);
        let tv = read("T", 3)?;
        let size = read("ImageSize", 2)?;
        let calib = Calibration {
            source: path.display().to_string(),
            k1,
            k2,
            d1,
            d2,
            r,
            t: Vector3::new(tv[0], tv[1], tv[2]),
            height: size[0].round() as i32,
            width: size[1].round() as i32,
            unit_to_m: None,
        };
        calib.validate(path)?;
        Ok(calib)
    }

    /// Read a pair of ROS `camera_info` YAML files (as written by camera_calibration /
    /// camera_info_manager). The baseline comes from the right projection matrix:
    /// `P_R[0][3]` = −f·b. ROS stereo calibrations are in metres.
    pub fn from_ros_camera_info(left: impl AsRef<Path>, right: impl AsRef<Path>) -> Result<Self, CalibrationError> {
        let l = RosCameraInfo::read(left.as_ref())?;
        let r = RosCameraInfo::read(right.as_ref())?;
        let path = right.as_ref().to_path_buf();
        if l.image_width != r.image_width || l.image_height != r.image_height {
            return Err(CalibrationError::Invalid { path, reason: "left and right camera_info have different image sizes".into() });
        }
        let pr = &r.projection_matrix.data;
        let fx = pr[0];
        if fx <= 0.0 {
            return Err(CalibrationError::BadField { path, field: "projection_matrix", reason: "fx must be positive".into() });
        }
        // Rectified camera model: K from the projection matrices, no distortion left.
        let pl = &l.projection_matrix.data;
        let k1 = Matrix3::new(pl[0], pl[1], pl[2], pl[4], pl[5], pl[6], pl[8], pl[9], pl[10]);
        let k2 = Matrix3::new(pr[0], pr[1], pr[2], pr[4], pr[5], pr[6], pr[8], pr[9], pr[10]);
        let calib = Calibration {
            source: format!("{} + {}", left.as_ref().display(), right.as_ref().display()),
            k1,
            k2,
            d1: vec![0.0; 5],
            d2: vec![0.0; 5],
            r: Matrix3::identity(),
            t: Vector3::new(pr[3] / fx - pl[3] / pl[0].max(f64::MIN_POSITIVE), 0.0, 0.0),
            width: l.image_width,
            height: l.image_height,
            unit_to_m: Some(1.0),
        };
        calib.validate(&path)?;
        Ok(calib)
    }

    /// The calibration of an already rectified pinhole pair in metres: both views share K, no
    /// distortion, the right camera `baseline_m` along the left camera's +x (what the robot
    /// interface reports; its adapter lives with the skill nodes).
    #[allow(clippy::too_many_arguments)]
    pub fn rectified_pinhole(source: &str, width_px: u32, height_px: u32, fx_px: f64, fy_px: f64, cx_px: f64, cy_px: f64, baseline_m: f64) -> Self {
        let k = Matrix3::new(fx_px, 0.0, cx_px, 0.0, fy_px, cy_px, 0.0, 0.0, 1.0);
        Calibration {
            source: source.into(),
            k1: k,
            k2: k,
            d1: vec![0.0; 5],
            d2: vec![0.0; 5],
            r: Matrix3::identity(),
            t: Vector3::new(-baseline_m, 0.0, 0.0),
            width: width_px as i32,
            height: height_px as i32,
            unit_to_m: Some(1.0),
        }
    }

    fn validate(&self, path: &Path) -> Result<(), CalibrationError> {
        let bad = |field: &'static str, reason: &str| CalibrationError::BadField { path: path.to_path_buf(), field, reason: reason.into() };
        if self.k1[(0, 0)] <= 0.0 || self.k1[(1, 1)] <= 0.0 || (self.k1[(2, 2)] - 1.0).abs() > 1e-9 {
            return Err(bad("K1", "not a camera matrix (fx, fy > 0, K[2][2] = 1)"));
        }
        if self.k2[(0, 0)] <= 0.0 || self.k2[(1, 1)] <= 0.0 || (self.k2[(2, 2)] - 1.0).abs() > 1e-9 {
            return Err(bad("K2", "not a camera matrix (fx, fy > 0, K[2][2] = 1)"));
        }
        if self.t.norm() <= 0.0 {
            return Err(bad("T", "baseline is zero"));
        }
        // Matching runs along image rows: the cameras must sit side by side.
        if self.t.x.abs() < self.t.y.abs().max(self.t.z.abs()) {
            return Err(bad("T", &format!("the baseline ({:.4}, {:.4}, {:.4}) is not horizontal: the left and right cameras must be side by side (T mostly along x)", self.t.x, self.t.y, self.t.z)));
        }
        if (self.r.determinant() - 1.0).abs() > 1e-3 {
            return Err(bad("R", "not a rotation matrix"));
        }
        if self.width <= 0 || self.height <= 0 {
            return Err(bad("ImageSize", "width and height must be positive"));
        }
        Ok(())
    }

    /// True when the pair is already rectified: no distortion, R = I, K1 = K2 up to cx, and
    /// T along x only. Such pairs are used as they are.
    pub fn is_rectified(&self) -> bool {
        let tol = 1e-6;
        let no_dist = self.d1.iter().chain(&self.d2).all(|d| d.abs() < tol);
        let r_id = (self.r - Matrix3::identity()).abs().max() < tol;
        let k_same = (self.k1[(0, 0)] - self.k2[(0, 0)]).abs() < 1e-3
            && (self.k1[(1, 1)] - self.k2[(1, 1)]).abs() < 1e-3
            && (self.k1[(1, 2)] - self.k2[(1, 2)]).abs() < 1e-3;
        let t_x = self.t.y.abs() < tol * self.t.norm().max(1.0) && self.t.z.abs() < tol * self.t.norm().max(1.0);
        no_dist && r_id && k_same && t_x
    }

    /// The rectified camera, and the remap tables when the pair still needs rectifying.
    pub fn rectification(&self) -> Result<(RectifiedCamera, Option<Rectifier>), PerceptionError> {
        if self.is_rectified() {
            let cam = RectifiedCamera {
                fx: self.k1[(0, 0)],
                fy: self.k1[(1, 1)],
                cx: self.k1[(0, 2)],
                cy: self.k1[(1, 2)],
                cx_right: self.k2[(0, 2)],
                baseline: self.t.norm(),
                width: self.width,
                height: self.height,
            };
            return Ok((cam, None));
        }
        let to_mat = |m: &Matrix3<f64>| -> opencv::Result<Mat> {
            let rows: Vec<Vec<f64>> = (0..3).map(|i| (0..3).map(|j| m[(i, j)]).collect()).collect();
            Mat::from_slice_2d(&rows)
        };
        let st = "stereo rectification";
        let k1 = to_mat(&self.k1).stage(st)?;
        let k2 = to_mat(&self.k2).stage(st)?;
        let r = to_mat(&self.r).stage(st)?;
        let d1 = Mat::from_slice(&self.d1).stage(st)?.try_clone().stage(st)?;
        let d2 = Mat::from_slice(&self.d2).stage(st)?.try_clone().stage(st)?;
        let t = Mat::from_slice(self.t.as_slice()).stage(st)?.reshape(1, 3).stage(st)?.try_clone().stage(st)?;
        let size = Size::new(self.width, self.height);
        let (mut r1, mut r2, mut p1, mut p2, mut q) = (Mat::default(), Mat::default(), Mat::default(), Mat::default(), Mat::default());
        let mut roi1 = core::Rect::default();
        let mut roi2 = core::Rect::default();
        opencv::calib3d::stereo_rectify(&k1, &d1, &k2, &d2, size, &r, &t, &mut r1, &mut r2, &mut p1, &mut p2, &mut q,
            opencv::calib3d::CALIB_ZERO_DISPARITY, 0.0, size, Some(&mut roi1), Some(&mut roi2)).stage(st)?;
        let (mut m1l, mut m2l, mut m1r, mut m2r) = (Mat::default(), Mat::default(), Mat::default(), Mat::default());
        opencv::calib3d::init_undistort_rectify_map(&k1, &d1, &r1, &p1, size, core::CV_32FC1, &mut m1l, &mut m2l).stage(st)?;
        opencv::calib3d::init_undistort_rectify_map(&k2, &d2, &r2, &p2, size, core::CV_32FC1, &mut m1r, &mut m2r).stage(st)?;
        let p1v = mat_to_vec(&p1).map_err(|reason| PerceptionError::Calibration(CalibrationError::Invalid { path: PathBuf::from(&self.source), reason }))?;
        let p2v = mat_to_vec(&p2).map_err(|reason| PerceptionError::Calibration(CalibrationError::Invalid { path: PathBuf::from(&self.source), reason }))?;
        let fx = p1v[0];
        let cam = RectifiedCamera {
            fx,
            fy: p1v[5],
            cx: p1v[2],
            cy: p1v[6],
            cx_right: p2v[2],
            baseline: (p2v[3] / p2v[0]).abs(),
            width: self.width,
            height: self.height,
        };
        Ok((cam, Some(Rectifier { map1_l: m1l, map2_l: m2l, map1_r: m1r, map2_r: m2r })))
    }
}

#[derive(Debug, Deserialize)]
struct RosMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

#[derive(Debug, Deserialize)]
struct RosCameraInfo {
    image_width: i32,
    image_height: i32,
    #[allow(dead_code)]
    camera_matrix: RosMatrix,
    projection_matrix: RosMatrix,
}

impl RosCameraInfo {
    fn read(path: &Path) -> Result<Self, CalibrationError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CalibrationError::Open { path: path.to_path_buf(), reason: e.to_string() })?;
        let value: serde_yaml_ng::Value = serde_yaml_ng::from_str(&text)
            .map_err(|e| CalibrationError::Open { path: path.to_path_buf(), reason: e.to_string() })?;
        for field in ["image_width", "image_height", "camera_matrix", "projection_matrix"] {
            if value.get(field).is_none() {
                return Err(CalibrationError::MissingField { path: path.to_path_buf(), field });
            }
        }
        let info: RosCameraInfo = serde_yaml_ng::from_value(value)
            .map_err(|e| CalibrationError::Invalid { path: path.to_path_buf(), reason: e.to_string() })?;
        for (field, m, r, c) in [("camera_matrix", &info.camera_matrix, 3, 3), ("projection_matrix", &info.projection_matrix, 3, 4)] {
            if m.rows != r || m.cols != c || m.data.len() != r * c {
                return Err(CalibrationError::BadField { path: path.to_path_buf(), field, reason: format!("expected {r}x{c} with {} numbers", r * c) });
            }
        }
        Ok(info)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    const GOOD: &str = "%YAML:1.0\n---\nK1: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 888.9, 0., 320., 0., 888.9, 240., 0., 0., 1. ]\nK2: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 888.9, 0., 320., 0., 888.9, 240., 0., 0., 1. ]\nD1: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\nD2: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\nImageSize: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: d\n   data: [ 480, 640 ]  # comment\nT: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.1, 0., 0. ]\nR: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n";

    fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
        let p = dir.path().join(name);
        std::fs::File::create(&p).unwrap().write_all(text.as_bytes()).unwrap();
        p
    }

    #[test]
    fn reads_dataset_format() {
        let dir = tempfile::tempdir().unwrap();
        let c = Calibration::from_opencv_yaml(write(&dir, "c.yaml", GOOD)).unwrap();
        assert_eq!((c.width, c.height), (640, 480));
        assert!((c.t.x + 0.1).abs() < 1e-12);
        assert!(c.is_rectified());
        let (cam, rect) = c.rectification().unwrap();
        assert!(rect.is_none());
        assert!((cam.baseline - 0.1).abs() < 1e-12);
        // z = f b / d and back
        let z = cam.depth_from_disparity(8.889);
        assert!((cam.disparity_from_depth(z) - 8.889).abs() < 1e-9);
    }

    proptest::proptest! {
        /// The dataset's calibration with one number replaced by anything, or cut anywhere:
        /// a calibration or a typed error, never a panic or a raw OpenCV assertion.
        #[test]
        fn damaged_calibrations_are_typed_errors(cut in 0usize..GOOD.len(), value in "[-0-9.eEnaif]{0,8}", which in 0usize..40) {
            let dir = tempfile::tempdir().unwrap();
            let mut n = 0;
            let replaced: String = GOOD.split(", ").map(|part| { n += 1; if n == which { value.clone() } else { part.to_string() } }).collect::<Vec<_>>().join(", ");
            for (name, text) in [("replaced.yaml", replaced), ("cut.yaml", GOOD[..cut].to_string())] {
                let p = write(&dir, name, &text);
                if let Err(e) = Calibration::from_opencv_yaml(&p) {
                    proptest::prop_assert!(e.to_string().contains(name), "{e}");
                }
            }
        }
    }

    #[test]
    fn malformed_files_give_typed_errors() {
        let dir = tempfile::tempdir().unwrap();
        // table: (name, file text, check)
        let missing_t = GOOD.replace("T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.1, 0., 0. ]\n", "");
        let short_k = GOOD.replacen("data: [ 888.9, 0., 320., 0., 888.9, 240., 0., 0., 1. ]", "data: [ 888.9, 0. ]", 1).replacen("rows: 3\n   cols: 3", "rows: 1\n   cols: 2", 1);
        let zero_base = GOOD.replace("[ -0.1, 0., 0. ]", "[ 0., 0., 0. ]");
        let vertical = GOOD.replace("[ -0.1, 0., 0. ]", "[ 0., -0.1, 0. ]");
        type Check = fn(&CalibrationError) -> bool;
        let cases: Vec<(&str, String, Check)> = vec![
            ("missing_t.yaml", missing_t, |e| matches!(e, CalibrationError::MissingField { field: "T", .. })),
            ("short_k.yaml", short_k, |e| matches!(e, CalibrationError::BadField { field: "K1", .. })),
            ("zero_base.yaml", zero_base, |e| matches!(e, CalibrationError::BadField { field: "T", .. })),
            ("vertical.yaml", vertical, |e| matches!(e, CalibrationError::BadField { field: "T", reason, .. } if reason.contains("not horizontal"))),
            ("empty.yaml", String::new(), |e| matches!(e, CalibrationError::Open { reason, .. } if reason == "the file is empty")),
            ("garbage.yaml", "%YAML:1.0\n---\nK1: [ [ unclosed\n".to_string(), |e| matches!(e, CalibrationError::Open { .. } | CalibrationError::MissingField { .. })),
        ];
        for (name, text, check) in cases {
            let p = write(&dir, name, &text);
            let err = Calibration::from_opencv_yaml(&p).unwrap_err();
            assert!(check(&err), "{name}: {err}");
            assert!(err.to_string().contains(name), "{name}: message must name the file: {err}");
        }
        let err = Calibration::from_opencv_yaml(dir.path().join("absent.yaml")).unwrap_err();
        assert!(matches!(err, CalibrationError::Open { .. }));
    }

    const ROS_L: &str = "image_width: 640\nimage_height: 480\ncamera_name: left\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [800, 0, 320, 0, 800, 240, 0, 0, 1]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: [800, 0, 320, 0, 0, 800, 240, 0, 0, 0, 1, 0]\n";

    #[test]
    fn reads_ros_camera_info_pair() {
        let dir = tempfile::tempdir().unwrap();
        let l = write(&dir, "left.yaml", ROS_L);
        let r = write(&dir, "right.yaml", &ROS_L.replace("data: [800, 0, 320, 0, 0, 800", "data: [800, 0, 320, -4.0, 0, 800"));
        let c = Calibration::from_ros_camera_info(&l, &r).unwrap();
        let (cam, _) = c.rectification().unwrap();
        assert!((cam.baseline - 0.005).abs() < 1e-12, "{}", cam.baseline);
        let bad = write(&dir, "bad.yaml", &ROS_L.replace("projection_matrix", "projection_matrixx"));
        let err = Calibration::from_ros_camera_info(&l, &bad).unwrap_err();
        assert!(matches!(err, CalibrationError::MissingField { field: "projection_matrix", .. }), "{err}");
    }

    #[test]
    fn unrectified_pair_gets_remap_tables() {
        let dir = tempfile::tempdir().unwrap();
        let text = GOOD.replace("data: [ 0., 0., 0., 0., 0. ]\nD2", "data: [ -0.1, 0.01, 0., 0., 0. ]\nD2");
        let c = Calibration::from_opencv_yaml(write(&dir, "d.yaml", &text)).unwrap();
        assert!(!c.is_rectified());
        let (cam, rect) = c.rectification().unwrap();
        assert!(rect.is_some());
        assert!((cam.baseline - 0.1).abs() < 1e-6);
    }
}
