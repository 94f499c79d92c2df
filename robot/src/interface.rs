//! The robot interface every backend implements (real dVRK, simulated dVRK, mock), shaped
//! after CRTK: `move_cp` / `servo_cp` / `measured_cp` / `setpoint_cp`, `jaw/move_jp`,
//! `jaw/measured_js`, the operating state (DISABLED, ENABLED, PAUSED, FAULT) with `is_homed`
//! and `is_busy`.
//!
//! Poses here are in the **arm's base frame** (as the dVRK reports them). Skills do not use
//! these traits directly: they use [`crate::SafeRobot`], which works in the camera
//! frame and runs the safety filter under every command.
//!
//! The traits are object safe (`Arc<dyn Robot>`); async methods return boxed futures.
//! Dropping a `move_cp` or `jaw_move` future cancels the motion: the arm stops at its current
//! setpoint (like CRTK `hold`).

use std::fmt;
use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;

use nalgebra::{Isometry3, Matrix3};

use reel_geometry::frames::Registration;
use crate::error::RobotResult;
use crate::safety_filter::SafetyConfig;

/// A boxed, sendable future (object-safe async trait methods).
pub type BoxFut<'a, T> = Pin<Box<dyn Future<Output = T> + Send + 'a>>;

/// The two patient-side manipulators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmId {
    Psm1,
    Psm2,
}

impl ArmId {
    /// Both arms, PSM1 first.
    pub const ALL: [ArmId; 2] = [ArmId::Psm1, ArmId::Psm2];
    /// The dVRK name (`PSM1`).
    pub fn name(self) -> &'static str {
        match self {
            ArmId::Psm1 => "PSM1",
            ArmId::Psm2 => "PSM2",
        }
    }
    /// The other arm (for hand-offs).
    pub fn other(self) -> ArmId {
        match self {
            ArmId::Psm1 => ArmId::Psm2,
            ArmId::Psm2 => ArmId::Psm1,
        }
    }
}

impl fmt::Display for ArmId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// CRTK operating state names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum ArmState {
    Disabled,
    Enabled,
    Paused,
    Fault,
}

impl fmt::Display for ArmState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ArmState::Disabled => "DISABLED",
            ArmState::Enabled => "ENABLED",
            ArmState::Paused => "PAUSED",
            ArmState::Fault => "FAULT",
        })
    }
}

/// `crtk_msgs/OperatingState` without the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct OperatingState {
    pub state: ArmState,
    pub is_homed: bool,
    pub is_busy: bool,
}

impl OperatingState {
    /// Enabled and homed: accepts motion commands.
    pub fn is_ready(&self) -> bool {
        self.state == ArmState::Enabled && self.is_homed
    }
}

/// One arm (PSM tool tip with its jaw), in its base frame.
///
/// Jaw angles follow the dVRK: about −0.35 rad (−20°) fully closed, 1.05 rad (60°) open. A
/// jaw that closes on a thread stops at the angle where it touches the thread (slightly above
/// 0 rad); an empty jaw reaches the commanded angle.
pub trait Arm: Send + Sync {
    /// The arm's name (`PSM1`).
    fn name(&self) -> &str;
    /// The latest operating state.
    fn operating_state(&self) -> OperatingState;
    /// `state_command enable`: completes when the state is ENABLED.
    fn enable(&self) -> BoxFut<'_, RobotResult<()>>;
    /// `state_command home`: completes when homed and not busy.
    fn home(&self) -> BoxFut<'_, RobotResult<()>>;
    /// The measured tool-tip pose (base frame).
    fn measured_cp(&self) -> RobotResult<Isometry3<f64>>;
    /// The current setpoint (base frame).
    fn setpoint_cp(&self) -> RobotResult<Isometry3<f64>>;
    /// Moves to `goal` (base frame) and completes on the busy → idle transition after the
    /// command. Fails fast with FAULT or unreachable; times out when busy for too long.
    /// Dropping the future stops the arm at its current setpoint.
    fn move_cp(&self, goal: Isometry3<f64>) -> BoxFut<'_, RobotResult<()>>;
    /// Streams one setpoint (base frame); the arm tracks it at its speed limit.
    fn servo_cp(&self, setpoint: Isometry3<f64>) -> RobotResult<()>;
    /// Stops at the current setpoint (CRTK `hold`).
    fn hold(&self) -> RobotResult<()>;
    /// `jaw/move_jp`: moves the jaw to `angle_rad`; completes on busy → idle.
    fn jaw_move(&self, angle_rad: f64) -> BoxFut<'_, RobotResult<()>>;
    /// `jaw/measured_js`: the jaw angle (rad).
    fn jaw_measured(&self) -> RobotResult<f64>;
}

/// Calibration of a rectified stereo pair (both images share K; the right camera sits at
/// +baseline along the left camera's x axis, so disparity = fx · baseline / z).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StereoCalibration {
    pub width_px: u32,
    pub height_px: u32,
    pub fx_px: f64,
    pub fy_px: f64,
    pub cx_px: f64,
    pub cy_px: f64,
    pub baseline_m: f64,
}

impl StereoCalibration {
    /// The 3×3 intrinsic matrix K.
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx_px, 0.0, self.cx_px, 0.0, self.fy_px, self.cy_px, 0.0, 0.0, 1.0)
    }
    /// Pixel (u, v) of a left-camera-frame point in the left image (None behind the camera).
    pub fn project_left(&self, p: &nalgebra::Point3<f64>) -> Option<(f64, f64)> {
        (p.z > 0.0).then(|| (self.fx_px * p.x / p.z + self.cx_px, self.fy_px * p.y / p.z + self.cy_px))
    }
    /// Pixel (u, v) of a left-camera-frame point in the right image.
    pub fn project_right(&self, p: &nalgebra::Point3<f64>) -> Option<(f64, f64)> {
        (p.z > 0.0).then(|| (self.fx_px * (p.x - self.baseline_m) / p.z + self.cx_px, self.fy_px * p.y / p.z + self.cy_px))
    }
}

/// An 8-bit RGB image, row-major, 3 bytes per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Self {
        Image { width, height, rgb: vec![0; width as usize * height as usize * 3] }
    }
    /// The RGB value at (x, y), None outside.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 3;
        Some([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }
}

/// A synchronized rectified stereo pair.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoFrame {
    pub left: Image,
    pub right: Image,
    /// Backend time of the exposure (s).
    pub stamp_s: f64,
}

/// The stereo endoscope.
pub trait StereoCamera: Send + Sync {
    /// Calibration of the rectified pair.
    fn calibration(&self) -> StereoCalibration;
    /// The latest synchronized rectified pair.
    fn latest(&self) -> BoxFut<'_, RobotResult<StereoFrame>>;
}

/// A whole robot backend: two PSMs, the stereo camera, and each arm's registration.
pub trait Robot: Send + Sync {
    /// A short backend name (`sim`, `mock`, `dvrk`).
    fn backend(&self) -> &str;
    /// One arm (base-frame interface).
    fn arm(&self, id: ArmId) -> Arc<dyn Arm>;
    /// The stereo camera.
    fn camera(&self) -> Arc<dyn StereoCamera>;
    /// `camera_T_base` of an arm.
    fn registration(&self, id: ArmId) -> Registration;
    /// The safety configuration of this backend.
    fn safety_config(&self) -> SafetyConfig;
    /// Backend time (s): simulated time for the simulator, monotonic time otherwise.
    fn now_s(&self) -> f64;
    /// Waits `dt_s` of backend time (the simulator advances its physics meanwhile). Skills that
    /// stream `servo_cp` setpoints pace themselves with this, not with `tokio::time::sleep`.
    fn sleep(&self, dt_s: f64) -> BoxFut<'_, ()>;
}
