//! What skills use to command the robot: camera-frame poses, converted to each arm's base
//! frame through its registration, with the safety filter checked before anything is sent.
//!
//! A refused command returns [`RobotError::Safety`] and never reaches the backend, so the arm
//! does not move. The filter uses the latest tissue estimate given with
//! [`SafeRobot::set_tissue`] (perception) or the backend's configured plane.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, RwLock};

use reel_geometry::frames::{Pose, Registration};
use crate::error::{RobotError, RobotResult};
use crate::interface::{Arm, ArmId, OperatingState, Robot, StereoCalibration, StereoCamera, StereoFrame};
use reel_geometry::TissueSurface;

use crate::safety_filter::{SafetyConfig, SafetyFilter};

struct Inner {
    backend: Arc<dyn Robot>,
    filter: SafetyFilter,
    tissue: RwLock<Option<Arc<TissueSurface>>>,
    /// Last servo setpoint (camera frame) and its backend time, per arm.
    last_servo: Mutex<HashMap<ArmId, (Pose, f64)>>,
}

/// A robot behind the safety filter (cheap to clone; clones share state).
#[derive(Clone)]
pub struct SafeRobot {
    inner: Arc<Inner>,
}

impl std::fmt::Debug for SafeRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SafeRobot").field("backend", &self.inner.backend.backend()).finish()
    }
}

impl SafeRobot {
    /// Wraps a backend with its own safety configuration.
    pub fn new(backend: Arc<dyn Robot>) -> Self {
        let config = backend.safety_config();
        Self::with_config(backend, config)
    }

    /// Wraps a backend with an explicit safety configuration.
    pub fn with_config(backend: Arc<dyn Robot>, config: SafetyConfig) -> Self {
        SafeRobot {
            inner: Arc::new(Inner {
                backend,
                filter: SafetyFilter::new(config),
                tissue: RwLock::new(None),
                last_servo: Mutex::new(HashMap::new()),
            }),
        }
    }

    /// The unfiltered backend (for ground truth and diagnostics, not for commands).
    pub fn backend(&self) -> &Arc<dyn Robot> {
        &self.inner.backend
    }

    /// The safety filter in use.
    pub fn filter(&self) -> &SafetyFilter {
        &self.inner.filter
    }

    /// One arm, camera frame, filtered.
    pub fn arm(&self, id: ArmId) -> SafeArm {
        SafeArm { robot: self.clone(), id, arm: self.inner.backend.arm(id), registration: self.inner.backend.registration(id) }
    }

    /// The stereo camera.
    pub fn camera(&self) -> Arc<dyn StereoCamera> {
        self.inner.backend.camera()
    }

    /// Calibration of the stereo camera.
    pub fn calibration(&self) -> StereoCalibration {
        self.inner.backend.camera().calibration()
    }

    /// The latest stereo pair.
    pub async fn latest_frame(&self) -> RobotResult<StereoFrame> {
        let cam = self.inner.backend.camera();
        cam.latest().await
    }

    /// Replaces the tissue surface used by the clearance rule (camera frame, m): the one
    /// perception built, shared, not copied.
    pub fn set_tissue(&self, surface: Option<Arc<TissueSurface>>) {
        if let Ok(mut t) = self.inner.tissue.write() {
            *t = surface;
        }
    }

    /// The tissue surface the clearance rule uses now, if perception gave one.
    pub fn tissue(&self) -> Option<Arc<TissueSurface>> {
        self.inner.tissue.read().ok().and_then(|t| t.clone())
    }

    /// Backend time (s).
    pub fn now_s(&self) -> f64 {
        self.inner.backend.now_s()
    }

    /// Waits `dt_s` of backend time.
    pub async fn sleep(&self, dt_s: f64) {
        self.inner.backend.sleep(dt_s).await
    }
}

/// One arm of a [`SafeRobot`]: camera-frame poses, every command filtered.
#[derive(Clone)]
pub struct SafeArm {
    robot: SafeRobot,
    id: ArmId,
    arm: Arc<dyn Arm>,
    registration: Registration,
}

impl SafeArm {
    /// Which arm.
    pub fn id(&self) -> ArmId {
        self.id
    }
    /// `camera_T_base` of this arm.
    pub fn registration(&self) -> Registration {
        self.registration
    }
    /// The operating state.
    pub fn operating_state(&self) -> OperatingState {
        self.arm.operating_state()
    }
    /// Enables the arm.
    pub async fn enable(&self) -> RobotResult<()> {
        self.arm.enable().await
    }
    /// Homes the arm.
    pub async fn home(&self) -> RobotResult<()> {
        self.arm.home().await
    }
    /// Measured tool-tip pose in the camera frame.
    pub fn measured_cp(&self) -> RobotResult<Pose> {
        Ok(self.registration.to_camera(&self.arm.measured_cp()?))
    }
    /// Setpoint in the camera frame.
    pub fn setpoint_cp(&self) -> RobotResult<Pose> {
        Ok(self.registration.to_camera(&self.arm.setpoint_cp()?))
    }

    /// Fails fast, before anything is sent, when the arm cannot take motion commands: in
    /// FAULT (it stays there until re-enabled), or not enabled and homed.
    fn ensure_ready(&self, command: &str) -> RobotResult<()> {
        let st = self.arm.operating_state();
        if st.state == crate::interface::ArmState::Fault {
            return Err(RobotError::Fault { arm: self.id.name().into(), command: command.into(), reason: "arm is in FAULT (re-enable it first)".into() });
        }
        if !st.is_ready() {
            return Err(RobotError::NotReady { arm: self.id.name().into(), command: command.into(), state: format!("{}{}", st.state, if st.is_homed { "" } else { ", not homed" }) });
        }
        Ok(())
    }

    /// Moves to a camera-frame goal (busy → idle). Refused goals never reach the backend, nor
    /// do commands to an arm in FAULT or not ready. Dropping the future stops the arm at its
    /// current setpoint.
    pub async fn move_cp(&self, goal: Pose) -> RobotResult<()> {
        self.ensure_ready("move_cp")?;
        let current = self.setpoint_cp()?;
        let tissue = self.robot.tissue();
        self.robot.inner.filter.check_move(self.id.name(), &current, &goal, tissue.as_deref())?;
        let base_goal = self.registration.to_base(&goal);
        self.arm.move_cp(base_goal).await
    }

    /// Streams one camera-frame setpoint (checked for step, speed, workspace, clearance).
    pub fn servo_cp(&self, setpoint: Pose) -> RobotResult<()> {
        self.ensure_ready("servo_cp")?;
        let now = self.robot.now_s();
        let tissue = self.robot.tissue();
        let mut last = self
            .robot
            .inner
            .last_servo
            .lock()
            .map_err(|_| RobotError::Backend { backend: "safety".into(), message: "servo state poisoned".into() })?;
        let setpoint_now = self.setpoint_cp()?;
        let (previous, dt_s) = match last.get(&self.id) {
            // Continue a stream only if the arm is still at the last streamed setpoint.
            Some((p, t)) if reel_geometry::frames::translation_distance(p, &setpoint_now) < 1e-6 => (*p, now - t),
            _ => (setpoint_now, f64::INFINITY),
        };
        self.robot.inner.filter.check_servo(self.id.name(), &previous, &setpoint, dt_s, tissue.as_deref())?;
        self.arm.servo_cp(self.registration.to_base(&setpoint))?;
        last.insert(self.id, (setpoint, now));
        Ok(())
    }

    /// Stops at the current setpoint.
    pub fn hold(&self) -> RobotResult<()> {
        self.arm.hold()
    }

    /// Moves the jaw (limits checked).
    pub async fn jaw_move(&self, angle_rad: f64) -> RobotResult<()> {
        self.ensure_ready("jaw_move")?;
        self.robot.inner.filter.check_jaw(self.id.name(), angle_rad)?;
        self.arm.jaw_move(angle_rad).await
    }

    /// The measured jaw angle (rad).
    pub fn jaw_measured(&self) -> RobotResult<f64> {
        self.arm.jaw_measured()
    }
}
