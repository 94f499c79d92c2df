//! The mock stereo camera: returns the pairs it is given in order (the last one repeats), or a
//! mid-grey pair.

use std::sync::{Arc, Mutex};

use super::Shared;
use crate::error::{RobotError, RobotResult};
use crate::interface::{BoxFut, Image, StereoCalibration, StereoCamera, StereoFrame};

/// The calibration of a mock camera unless set: 640×480, f = 600 px, 5 mm baseline.
pub const DEFAULT_CALIBRATION: StereoCalibration = StereoCalibration { width_px: 640, height_px: 480, fx_px: 600.0, fy_px: 600.0, cx_px: 320.0, cy_px: 240.0, baseline_m: 0.005 };

#[derive(Debug)]
struct Frames {
    pairs: Vec<StereoFrame>,
    next: usize,
}

/// A camera returning scripted stereo pairs.
#[derive(Debug)]
pub struct MockCamera {
    calibration: Mutex<StereoCalibration>,
    frames: Mutex<Frames>,
    shared: Arc<Shared>,
}

impl MockCamera {
    pub(super) fn new(shared: Arc<Shared>) -> Self {
        MockCamera { calibration: Mutex::new(DEFAULT_CALIBRATION), frames: Mutex::new(Frames { pairs: Vec::new(), next: 0 }), shared }
    }

    /// Replaces the pair the camera returns.
    pub fn set_frame(&self, frame: StereoFrame) {
        self.set_frames(vec![frame]);
    }

    /// The pairs successive captures return (the last one repeats).
    pub fn set_frames(&self, frames: Vec<StereoFrame>) {
        if let Ok(mut f) = self.frames.lock() {
            *f = Frames { pairs: frames, next: 0 };
        }
    }

    /// Sets the calibration reported for the pairs.
    pub fn set_calibration(&self, calibration: StereoCalibration) {
        if let Ok(mut c) = self.calibration.lock() {
            *c = calibration;
        }
    }
}

impl StereoCamera for MockCamera {
    fn calibration(&self) -> StereoCalibration {
        self.calibration.lock().map(|c| *c).unwrap_or(DEFAULT_CALIBRATION)
    }
    fn latest(&self) -> BoxFut<'_, RobotResult<StereoFrame>> {
        Box::pin(async move {
            let stamp_s = self.shared.start.elapsed().as_secs_f64();
            let frame = {
                let mut f = self.frames.lock().map_err(|_| RobotError::Camera("mock frames poisoned".into()))?;
                let i = f.next.min(f.pairs.len().saturating_sub(1));
                f.next += 1;
                f.pairs.get(i).cloned()
            };
            let mut frame = frame.unwrap_or_else(|| {
                let c = self.calibration();
                let grey = Image { width: c.width_px, height: c.height_px, rgb: vec![128; (c.width_px * c.height_px * 3) as usize] };
                StereoFrame { left: grey.clone(), right: grey, stamp_s }
            });
            frame.stamp_s = stamp_s;
            Ok(frame)
        })
    }
}
