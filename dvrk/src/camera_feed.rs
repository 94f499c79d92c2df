//! The latest stereo images and camera_info as a transport received them, with their header
//! stamps and receive times; the camera pairs them and converts them when asked.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use tokio::sync::watch;

use crate::feed::Stamped;

/// An image as sent (`sensor_msgs/Image` without the header).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawImage {
    pub width: u32,
    pub height: u32,
    pub encoding: String,
    pub step: u32,
    pub data: Vec<u8>,
}

/// The parts of `sensor_msgs/CameraInfo` the calibration needs.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfo {
    pub width: u32,
    pub height: u32,
    /// The projection matrix P (3×4, row-major) of the rectified image.
    pub p: [f64; 12],
}

/// Left or right.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

/// Everything received from the camera.
#[derive(Debug, Clone, Default)]
pub struct CameraState {
    pub left: Option<Stamped<Arc<RawImage>>>,
    pub right: Option<Stamped<Arc<RawImage>>>,
    pub left_info: Option<CameraInfo>,
    pub right_info: Option<CameraInfo>,
}

/// The shared camera feed.
#[derive(Debug)]
pub struct CameraFeed {
    state: Mutex<CameraState>,
    changed: watch::Sender<u64>,
}

impl Default for CameraFeed {
    fn default() -> Self {
        CameraFeed { state: Mutex::new(CameraState::default()), changed: watch::channel(0).0 }
    }
}

impl CameraFeed {
    fn lock(&self) -> MutexGuard<'_, CameraState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
    /// A copy of the state (images are shared, not copied).
    pub fn snapshot(&self) -> CameraState {
        self.lock().clone()
    }
    /// A receiver that sees every change.
    pub fn subscribe(&self) -> watch::Receiver<u64> {
        self.changed.subscribe()
    }
    /// Records an image.
    pub fn on_image(&self, side: Side, image: RawImage, stamp_s: f64) {
        let s = Some(Stamped { value: Arc::new(image), stamp_s, received: Instant::now() });
        {
            let mut st = self.lock();
            match side {
                Side::Left => st.left = s,
                Side::Right => st.right = s,
            }
        }
        self.changed.send_modify(|v| *v = v.wrapping_add(1));
    }
    /// Records a camera_info.
    pub fn on_info(&self, side: Side, info: CameraInfo) {
        {
            let mut st = self.lock();
            match side {
                Side::Left => st.left_info = Some(info),
                Side::Right => st.right_info = Some(info),
            }
        }
        self.changed.send_modify(|v| *v = v.wrapping_add(1));
    }
}
