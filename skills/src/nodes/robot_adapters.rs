//! Adapters between the robot interface's types and perception's, so that neither room knows
//! the other: a stereo frame becomes perception's OpenCV pair, the camera's calibration
//! perception's calibration.

use reel_perception::{Calibration, PerceptionError, StereoPair};
use reel_robot::{StereoCalibration, StereoFrame};

/// A robot-interface stereo frame (two RGB8 images) as perception's pair.
pub fn stereo_pair(frame: &StereoFrame) -> Result<StereoPair, PerceptionError> {
    let (l, r) = (&frame.left, &frame.right);
    if (l.width, l.height) != (r.width, r.height) {
        return Err(PerceptionError::SizeMismatch { what: "stereo frame".into(), left_w: l.width as i32, left_h: l.height as i32, right_w: r.width as i32, right_h: r.height as i32 });
    }
    StereoPair::from_rgb8(l.width as usize, l.height as usize, &l.rgb, &r.rgb)
}

/// The calibration of the robot's rectified stereo camera (metres, no distortion, baseline along x).
pub fn calibration(c: &StereoCalibration) -> Calibration {
    Calibration::rectified_pinhole("robot stereo calibration", c.width_px, c.height_px, c.fx_px, c.fy_px, c.cx_px, c.cy_px, c.baseline_m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use reel_robot::Image;

    #[test]
    fn frames_of_two_sizes_are_refused() {
        let f = StereoFrame { left: Image::new(8, 4), right: Image::new(6, 4), stamp_s: 0.0 };
        assert!(matches!(stereo_pair(&f), Err(PerceptionError::SizeMismatch { .. })));
        let f = StereoFrame { left: Image::new(8, 4), right: Image::new(8, 4), stamp_s: 0.0 };
        assert_eq!(stereo_pair(&f).unwrap().width(), 8);
    }

    #[test]
    fn calibration_keeps_the_baseline_along_x() {
        let c = StereoCalibration { width_px: 640, height_px: 480, fx_px: 883.0, fy_px: 883.0, cx_px: 320.0, cy_px: 240.0, baseline_m: 0.0059 };
        let k = calibration(&c);
        assert_eq!(k.t.x, -0.0059);
        assert_eq!((k.width, k.height), (640, 480));
        assert_eq!(k.unit_to_m, Some(1.0));
    }
}
