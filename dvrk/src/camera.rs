//! The stereo endoscope over image topics, behind the robot interface's [`StereoCamera`]:
//! the calibration of the rectified pair comes from the rectified images' camera_info (their
//! projection matrices) or from a calibration file (perception's reader); raw images
//! (`rectify: true`) are rectified here with perception's rectifier. `latest()` returns a
//! pair taken after it was asked (left and right stamps within the sync tolerance), so a
//! picture never shows the scene from before the last motion.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use opencv::core::Mat;
use opencv::prelude::*;
use reel_perception::calibration::{Calibration, RectifiedCamera, Rectifier};
use reel_robot::{BoxFut, Image, RobotError, RobotResult, StereoCalibration, StereoCamera, StereoFrame};

use crate::camera_feed::{CameraFeed, CameraInfo, CameraState};
use crate::config::{CalibrationFiles, CameraConfig};
use crate::error::DvrkError;
use crate::image_convert::to_rgb;

/// The camera.
pub struct DvrkCamera {
    feed: Arc<CameraFeed>,
    calibration: StereoCalibration,
    rectifier: Option<Mutex<Rectifier>>,
    sync_tolerance_s: f64,
    frame_timeout: Duration,
}

fn cal_err(field: &str, reason: impl Into<String>) -> DvrkError {
    DvrkError::Calibration { field: field.into(), reason: reason.into() }
}

/// The interface's calibration of a rectified camera (baseline in metres).
fn stereo_calibration(cam: &RectifiedCamera, unit_to_m: f64, field: &str) -> Result<StereoCalibration, DvrkError> {
    if (cam.cx - cam.cx_right).abs() > 0.5 {
        return Err(cal_err(field, format!("the rectified principal points differ ({:.2} px vs {:.2} px): perception needs zero-disparity rectification", cam.cx, cam.cx_right)));
    }
    if cam.width <= 0 || cam.height <= 0 || !(cam.baseline > 0.0) || !(cam.fx > 0.0) {
        return Err(cal_err(field, "image size, focal length and baseline must be positive"));
    }
    Ok(StereoCalibration {
        width_px: cam.width as u32,
        height_px: cam.height as u32,
        fx_px: cam.fx,
        fy_px: cam.fy,
        cx_px: cam.cx,
        cy_px: cam.cy,
        baseline_m: cam.baseline * unit_to_m,
    })
}

/// The calibration from the two camera_info projection matrices (P_R[3] = −f·b).
pub fn from_camera_info(l: &CameraInfo, r: &CameraInfo) -> Result<StereoCalibration, DvrkError> {
    let f = "camera.left_info";
    if l.width != r.width || l.height != r.height {
        return Err(cal_err(f, "left and right camera_info have different image sizes"));
    }
    let (pl, pr) = (&l.p, &r.p);
    if !(pl[0] > 0.0 && pr[0] > 0.0) {
        return Err(cal_err(f, "camera_info P has no positive focal length (is the camera calibrated?)"));
    }
    let cam = RectifiedCamera {
        fx: pl[0],
        fy: pl[5],
        cx: pl[2],
        cy: pl[6],
        cx_right: pr[2],
        baseline: -(pr[3] / pr[0]) + pl[3] / pl[0],
        width: l.width as i32,
        height: l.height as i32,
    };
    stereo_calibration(&cam, 1.0, "camera.right_info")
}

impl DvrkCamera {
    /// Sets the camera up: the calibration (waiting for camera_info if it comes from there).
    pub async fn new(cfg: &CameraConfig, feed: Arc<CameraFeed>, timeout: Duration) -> Result<DvrkCamera, DvrkError> {
        let (calibration, rectifier) = match &cfg.calibration {
            Some(files) => {
                let (calib, unit) = match files {
                    CalibrationFiles::Opencv(p) => {
                        let c = Calibration::from_opencv_yaml(p).map_err(|e| cal_err("camera.calibration", e.to_string()))?;
                        let unit = cfg.calibration_unit_m.or(c.unit_to_m).ok_or_else(|| {
                            cal_err("camera.calibration_unit_m", format!("the unit of T in {} is unknown: give calibration_unit_m (1 for m, 0.001 for mm)", p.display()))
                        })?;
                        (c, unit)
                    }
                    CalibrationFiles::RosPair([l, r]) => (Calibration::from_ros_camera_info(l, r).map_err(|e| cal_err("camera.calibration", e.to_string()))?, 1.0),
                };
                let (cam, rect) = calib.rectification().map_err(|e| cal_err("camera.calibration", e.to_string()))?;
                if rect.is_some() && !cfg.rectify {
                    return Err(cal_err(
                        "camera.rectify",
                        format!("{} is the calibration of a raw pair: set `rectify: true` with raw images, or use the rectified images' camera_info", calib.source),
                    ));
                }
                (stereo_calibration(&cam, unit, "camera.calibration")?, rect.map(Mutex::new))
            }
            None => {
                if cfg.rectify {
                    return Err(cal_err("camera.rectify", "rectifying raw images needs a stereo `calibration` file"));
                }
                let mut rx = feed.subscribe();
                let end = tokio::time::Instant::now() + timeout;
                loop {
                    let st = feed.snapshot();
                    if let (Some(l), Some(r)) = (&st.left_info, &st.right_info) {
                        break (from_camera_info(l, r)?, None);
                    }
                    if tokio::time::timeout_at(end, rx.changed()).await.is_err() {
                        return Err(cal_err("camera.left_info", format!("no camera_info on both topics within {:.1} s", timeout.as_secs_f64())));
                    }
                }
            }
        };
        Ok(DvrkCamera { feed, calibration, rectifier, sync_tolerance_s: cfg.sync_tolerance_s, frame_timeout: Duration::from_secs_f64(cfg.frame_timeout_s) })
    }

    fn pair_after(&self, st: &CameraState, asked: Instant) -> Option<(Image, Image, f64, Option<String>)> {
        let (l, r) = (st.left.as_ref()?, st.right.as_ref()?);
        if l.received <= asked || r.received <= asked || (l.stamp_s - r.stamp_s).abs() > self.sync_tolerance_s {
            return None;
        }
        match (to_rgb(&l.value), to_rgb(&r.value)) {
            (Ok(a), Ok(b)) => Some((a, b, l.stamp_s, None)),
            (Err(e), _) | (_, Err(e)) => Some((Image::new(0, 0), Image::new(0, 0), 0.0, Some(e))),
        }
    }

    fn rectify(&self, left: Image, right: Image) -> RobotResult<(Image, Image)> {
        let Some(rect) = &self.rectifier else { return Ok((left, right)) };
        let cam_err = |e: String| RobotError::Camera(format!("rectification: {e}"));
        let to_mat = |im: &Image| -> Result<Mat, String> {
            let flat = Mat::from_slice(&im.rgb).map_err(|e| e.to_string())?;
            flat.reshape(3, im.height as i32).map_err(|e| e.to_string())?.try_clone().map_err(|e| e.to_string())
        };
        let (l, r) = (to_mat(&left).map_err(cam_err)?, to_mat(&right).map_err(cam_err)?);
        let rect = rect.lock().map_err(|_| cam_err("poisoned".into()))?;
        let (l, r) = rect.apply(&l, &r).map_err(|e| cam_err(e.to_string()))?;
        let back = |m: &Mat, like: &Image| -> Result<Image, String> {
            let bytes = m.data_bytes().map_err(|e| e.to_string())?.to_vec();
            Ok(Image { width: like.width, height: like.height, rgb: bytes })
        };
        Ok((back(&l, &left).map_err(cam_err)?, back(&r, &right).map_err(cam_err)?))
    }
}

impl StereoCamera for DvrkCamera {
    fn calibration(&self) -> StereoCalibration {
        self.calibration
    }

    fn latest(&self) -> BoxFut<'_, RobotResult<StereoFrame>> {
        Box::pin(async move {
            let asked = Instant::now();
            let mut rx = self.feed.subscribe();
            let end = tokio::time::Instant::now() + self.frame_timeout;
            loop {
                if let Some((l, r, stamp, err)) = self.pair_after(&self.feed.snapshot(), asked) {
                    if let Some(e) = err {
                        return Err(RobotError::Camera(e));
                    }
                    let c = &self.calibration;
                    if l.width != c.width_px || l.height != c.height_px || r.width != c.width_px || r.height != c.height_px {
                        return Err(RobotError::Camera(format!(
                            "images are {}×{} and {}×{}, the calibration is for {}×{}",
                            l.width, l.height, r.width, r.height, c.width_px, c.height_px
                        )));
                    }
                    let (left, right) = self.rectify(l, r)?;
                    return Ok(StereoFrame { left, right, stamp_s: stamp });
                }
                if tokio::time::timeout_at(end, rx.changed()).await.is_err() {
                    return Err(RobotError::Camera(format!(
                        "no synchronized stereo pair taken after the request within {:.1} s",
                        self.frame_timeout.as_secs_f64()
                    )));
                }
            }
        })
    }
}

/// A camera that is not configured: every capture fails with a camera error.
pub struct NoCamera;

impl StereoCamera for NoCamera {
    fn calibration(&self) -> StereoCalibration {
        StereoCalibration { width_px: 0, height_px: 0, fx_px: 1.0, fy_px: 1.0, cx_px: 0.0, cy_px: 0.0, baseline_m: 0.0 }
    }
    fn latest(&self) -> BoxFut<'_, RobotResult<StereoFrame>> {
        Box::pin(async { Err(RobotError::Camera("no camera in the dVRK configuration (section `camera`)".into())) })
    }
}
