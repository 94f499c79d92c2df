//! Scriptable mock robot for unit tests of skills.
//!
//! Every command is recorded with its time ([`Recorded`]); the outcome of each motion command
//! (`move_cp`, `jaw_move`) is taken in order from a per-arm script ([`Outcome`]): succeed,
//! fail with FAULT or an IK error after N ms, never finish (until cancelled), or — for a jaw
//! close — slip (the grasp is lost N ms after the jaw closed). Time is tokio time, so tests
//! run instantly under `#[tokio::test(start_paused = true)]`.
//!
//! Jaw semantics match the simulator: a successful close "holds something" and the jaw stops
//! at [`HOLDING_JAW_RAD`]; after a slip the jaw reaches the commanded angle.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use nalgebra::Isometry3;
use tokio::time::Instant;

use reel_geometry::frames::{Pose, Registration};
use crate::error::{RobotError, RobotResult};
use crate::interface::{
    Arm, ArmId, ArmState, BoxFut, Image, OperatingState, Robot, StereoCalibration, StereoCamera, StereoFrame,
};
use crate::safety_filter::SafetyConfig;

/// The jaw angle a mock jaw stops at when it closes on something (rad).
pub const HOLDING_JAW_RAD: f64 = 0.1;

/// What the next motion command of an arm does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// Busy for `after_ms`, then reaches the goal.
    Succeed { after_ms: u64 },
    /// Busy for `after_ms`, then the arm goes FAULT (stays where it was).
    Fault { after_ms: u64 },
    /// Fails with an IK error after `after_ms` without moving.
    IkError { after_ms: u64 },
    /// Busy forever; only cancelling (dropping the future) ends it.
    NeverFinish,
    /// Jaw close succeeds after `after_ms`, then the grasp slips `slip_after_ms` later.
    Slip { after_ms: u64, slip_after_ms: u64 },
}

/// The default outcome when an arm's script is empty.
pub const DEFAULT_OUTCOME: Outcome = Outcome::Succeed { after_ms: 10 };

/// A recorded command.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    Enable,
    Home,
    MoveCp { goal: Pose },
    ServoCp { setpoint: Pose },
    Hold,
    JawMove { angle_rad: f64 },
    /// A motion future was dropped before it finished.
    Cancelled { command: &'static str },
    /// The scripted slip happened.
    Slipped,
}

/// A command with the arm and the time since the mock was created.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    pub t_s: f64,
    pub arm: ArmId,
    pub command: Command,
}

#[derive(Debug)]
struct ArmInner {
    state: OperatingState,
    measured: Pose,
    setpoint: Pose,
    jaw_rad: f64,
    holding: bool,
    /// Commanded jaw angle (reached once nothing is held).
    jaw_commanded_rad: f64,
    slip_at: Option<Instant>,
    script: VecDeque<Outcome>,
}

#[derive(Debug)]
struct Shared {
    start: Instant,
    log: Mutex<Vec<Recorded>>,
}

impl Shared {
    fn record(&self, arm: ArmId, command: Command) {
        let t_s = self.start.elapsed().as_secs_f64();
        if let Ok(mut l) = self.log.lock() {
            l.push(Recorded { t_s, arm, command });
        }
    }
}

/// One mock arm.
#[derive(Debug)]
pub struct MockArm {
    id: ArmId,
    shared: Arc<Shared>,
    inner: Mutex<ArmInner>,
}

/// Marks a motion as cancelled if dropped before completion.
struct CancelGuard<'a> {
    arm: &'a MockArm,
    command: &'static str,
    done: bool,
}

impl Drop for CancelGuard<'_> {
    fn drop(&mut self) {
        if !self.done {
            if let Ok(mut a) = self.arm.inner.lock() {
                a.state.is_busy = false;
                a.setpoint = a.measured;
            }
            self.arm.shared.record(self.arm.id, Command::Cancelled { command: self.command });
        }
    }
}

impl MockArm {
    fn new(id: ArmId, shared: Arc<Shared>, start: Pose) -> Self {
        MockArm {
            id,
            shared,
            inner: Mutex::new(ArmInner {
                state: OperatingState { state: ArmState::Enabled, is_homed: true, is_busy: false },
                measured: start,
                setpoint: start,
                jaw_rad: 0.5,
                holding: false,
                jaw_commanded_rad: 0.5,
                slip_at: None,
                script: VecDeque::new(),
            }),
        }
    }

    fn lock(&self) -> RobotResult<std::sync::MutexGuard<'_, ArmInner>> {
        self.inner.lock().map_err(|_| RobotError::Backend { backend: "mock".into(), message: "arm state poisoned".into() })
    }

    /// Appends outcomes for the next motion commands.
    pub fn script(&self, outcomes: impl IntoIterator<Item = Outcome>) {
        if let Ok(mut a) = self.inner.lock() {
            a.script.extend(outcomes);
        }
    }

    /// Forces an operating state (e.g. DISABLED to test "arm not ready").
    pub fn set_state(&self, state: OperatingState) {
        if let Ok(mut a) = self.inner.lock() {
            a.state = state;
        }
    }

    /// Whether the jaw currently holds something (ground truth of the mock).
    pub fn holding(&self) -> bool {
        self.update_slip();
        self.inner.lock().map(|a| a.holding).unwrap_or(false)
    }

    /// Applies a due scripted slip.
    fn update_slip(&self) {
        let slipped = match self.inner.lock() {
            Ok(mut a) => match a.slip_at {
                Some(t) if Instant::now() >= t => {
                    a.slip_at = None;
                    a.holding = false;
                    a.jaw_rad = a.jaw_commanded_rad;
                    true
                }
                _ => false,
            },
            Err(_) => false,
        };
        if slipped {
            self.shared.record(self.id, Command::Slipped);
        }
    }

    fn check_ready(&self, command: &str) -> RobotResult<()> {
        let a = self.lock()?;
        if a.state.state == ArmState::Fault {
            return Err(RobotError::Fault { arm: self.id.name().into(), command: command.into(), reason: "arm is in FAULT".into() });
        }
        if !a.state.is_ready() {
            return Err(RobotError::NotReady { arm: self.id.name().into(), command: command.into(), state: a.state.state.to_string() });
        }
        Ok(())
    }

    fn next_outcome(&self) -> Outcome {
        self.inner.lock().ok().and_then(|mut a| a.script.pop_front()).unwrap_or(DEFAULT_OUTCOME)
    }

    async fn run_motion(&self, command: &'static str, apply: impl FnOnce(&mut ArmInner, bool)) -> RobotResult<()> {
        self.check_ready(command)?;
        let outcome = self.next_outcome();
        let name = self.id.name().to_string();
        let mut guard = CancelGuard { arm: self, command, done: false };
        self.lock()?.state.is_busy = !matches!(outcome, Outcome::IkError { .. });
        let result = match outcome {
            Outcome::Succeed { after_ms } => {
                tokio::time::sleep(Duration::from_millis(after_ms)).await;
                apply(&mut *self.lock()?, true);
                Ok(())
            }
            Outcome::Slip { after_ms, slip_after_ms } => {
                tokio::time::sleep(Duration::from_millis(after_ms)).await;
                let mut a = self.lock()?;
                apply(&mut a, true);
                if a.holding {
                    a.slip_at = Some(Instant::now() + Duration::from_millis(slip_after_ms));
                }
                Ok(())
            }
            Outcome::Fault { after_ms } => {
                tokio::time::sleep(Duration::from_millis(after_ms)).await;
                let mut a = self.lock()?;
                a.state.state = ArmState::Fault;
                a.state.is_busy = false;
                Err(RobotError::Fault { arm: name, command: command.into(), reason: "scripted FAULT".into() })
            }
            Outcome::IkError { after_ms } => {
                tokio::time::sleep(Duration::from_millis(after_ms)).await;
                Err(RobotError::Unreachable { arm: name, command: command.into(), reason: "scripted IK error".into() })
            }
            Outcome::NeverFinish => {
                std::future::pending::<()>().await;
                Ok(())
            }
        };
        if let Ok(mut a) = self.lock() {
            a.state.is_busy = false;
        }
        guard.done = true;
        result
    }
}

impl Arm for MockArm {
    fn name(&self) -> &str {
        self.id.name()
    }

    fn operating_state(&self) -> OperatingState {
        self.inner.lock().map(|a| a.state).unwrap_or(OperatingState { state: ArmState::Fault, is_homed: false, is_busy: false })
    }

    fn enable(&self) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.shared.record(self.id, Command::Enable);
            let mut a = self.lock()?;
            a.state.state = ArmState::Enabled;
            Ok(())
        })
    }

    fn home(&self) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.shared.record(self.id, Command::Home);
            let mut a = self.lock()?;
            if a.state.state != ArmState::Enabled {
                return Err(RobotError::NotReady { arm: self.id.name().into(), command: "home".into(), state: a.state.state.to_string() });
            }
            a.state.is_homed = true;
            Ok(())
        })
    }

    fn measured_cp(&self) -> RobotResult<Pose> {
        Ok(self.lock()?.measured)
    }

    fn setpoint_cp(&self) -> RobotResult<Pose> {
        Ok(self.lock()?.setpoint)
    }

    fn move_cp(&self, goal: Pose) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.shared.record(self.id, Command::MoveCp { goal });
            self.lock()?.setpoint = goal;
            self.run_motion("move_cp", move |a, ok| {
                if ok {
                    a.measured = goal;
                    a.setpoint = goal;
                }
            })
            .await
            .inspect_err(|_| {
                if let Ok(mut a) = self.inner.lock() {
                    a.setpoint = a.measured;
                }
            })
        })
    }

    fn servo_cp(&self, setpoint: Pose) -> RobotResult<()> {
        self.shared.record(self.id, Command::ServoCp { setpoint });
        self.check_ready("servo_cp")?;
        let mut a = self.lock()?;
        a.setpoint = setpoint;
        a.measured = setpoint;
        Ok(())
    }

    fn hold(&self) -> RobotResult<()> {
        self.shared.record(self.id, Command::Hold);
        let mut a = self.lock()?;
        a.setpoint = a.measured;
        Ok(())
    }

    fn jaw_move(&self, angle_rad: f64) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.shared.record(self.id, Command::JawMove { angle_rad });
            self.run_motion("jaw_move", move |a, ok| {
                if ok {
                    a.jaw_commanded_rad = angle_rad;
                    a.slip_at = None;
                    if angle_rad <= HOLDING_JAW_RAD {
                        a.holding = true;
                        a.jaw_rad = HOLDING_JAW_RAD;
                    } else {
                        a.holding = false;
                        a.jaw_rad = angle_rad;
                    }
                }
            })
            .await
        })
    }

    fn jaw_measured(&self) -> RobotResult<f64> {
        self.update_slip();
        Ok(self.lock()?.jaw_rad)
    }
}

/// A camera that returns a fixed (by default mid-grey) stereo pair.
#[derive(Debug)]
pub struct MockCamera {
    calibration: StereoCalibration,
    frame: Mutex<Option<StereoFrame>>,
    shared: Arc<Shared>,
}

impl MockCamera {
    /// Replaces the pair the camera returns.
    pub fn set_frame(&self, frame: StereoFrame) {
        if let Ok(mut f) = self.frame.lock() {
            *f = Some(frame);
        }
    }
}

impl StereoCamera for MockCamera {
    fn calibration(&self) -> StereoCalibration {
        self.calibration
    }
    fn latest(&self) -> BoxFut<'_, RobotResult<StereoFrame>> {
        Box::pin(async move {
            let stamp_s = self.shared.start.elapsed().as_secs_f64();
            let set = self.frame.lock().map_err(|_| RobotError::Camera("mock frame poisoned".into()))?.clone();
            Ok(set.unwrap_or_else(|| {
                let (w, h) = (self.calibration.width_px, self.calibration.height_px);
                let grey = Image { width: w, height: h, rgb: vec![128; (w * h * 3) as usize] };
                StereoFrame { left: grey.clone(), right: grey, stamp_s }
            }))
        })
    }
}

/// The mock robot: two [`MockArm`]s, a [`MockCamera`], identity registrations by default.
#[derive(Debug)]
pub struct MockRobot {
    shared: Arc<Shared>,
    arms: [Arc<MockArm>; 2],
    camera: Arc<MockCamera>,
    registrations: [Registration; 2],
    safety: SafetyConfig,
}

impl MockRobot {
    /// Both arms enabled and homed at 10 cm depth (camera frame), identity registrations.
    pub fn new() -> Self {
        let shared = Arc::new(Shared { start: Instant::now(), log: Mutex::new(Vec::new()) });
        let start = [Isometry3::translation(-0.01, 0.0, 0.1), Isometry3::translation(0.01, 0.0, 0.1)];
        MockRobot {
            arms: [Arc::new(MockArm::new(ArmId::Psm1, shared.clone(), start[0])), Arc::new(MockArm::new(ArmId::Psm2, shared.clone(), start[1]))],
            camera: Arc::new(MockCamera {
                calibration: StereoCalibration { width_px: 640, height_px: 480, fx_px: 600.0, fy_px: 600.0, cx_px: 320.0, cy_px: 240.0, baseline_m: 0.005 },
                frame: Mutex::new(None),
                shared: shared.clone(),
            }),
            registrations: [Registration::new(Isometry3::identity()); 2],
            safety: SafetyConfig::default(),
            shared,
        }
    }

    /// Sets an arm's registration.
    pub fn with_registration(mut self, id: ArmId, registration: Registration) -> Self {
        self.registrations[id as usize] = registration;
        self
    }

    /// Sets the safety configuration reported to [`crate::SafeRobot`].
    pub fn with_safety(mut self, safety: SafetyConfig) -> Self {
        self.safety = safety;
        self
    }

    /// The concrete mock arm (to script it).
    pub fn mock_arm(&self, id: ArmId) -> &Arc<MockArm> {
        &self.arms[id as usize]
    }

    /// The mock camera.
    pub fn mock_camera(&self) -> &Arc<MockCamera> {
        &self.camera
    }

    /// Everything recorded so far, in order.
    pub fn log(&self) -> Vec<Recorded> {
        self.shared.log.lock().map(|l| l.clone()).unwrap_or_default()
    }
}

impl Default for MockRobot {
    fn default() -> Self {
        Self::new()
    }
}

impl Robot for MockRobot {
    fn backend(&self) -> &str {
        "mock"
    }
    fn arm(&self, id: ArmId) -> Arc<dyn Arm> {
        self.arms[id as usize].clone()
    }
    fn camera(&self) -> Arc<dyn StereoCamera> {
        self.camera.clone()
    }
    fn registration(&self, id: ArmId) -> Registration {
        self.registrations[id as usize]
    }
    fn safety_config(&self) -> SafetyConfig {
        self.safety.clone()
    }
    fn now_s(&self) -> f64 {
        self.shared.start.elapsed().as_secs_f64()
    }
    fn sleep(&self, dt_s: f64) -> BoxFut<'_, ()> {
        Box::pin(tokio::time::sleep(Duration::from_secs_f64(dt_s.max(0.0))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::safe_robot::SafeRobot;
    use crate::safety_filter::SafetyRule;

    fn goal(x: f64) -> Pose {
        Isometry3::translation(x, 0.0, 0.1)
    }

    #[tokio::test(start_paused = true)]
    async fn scripted_outcomes_table() {
        let cases: Vec<(Outcome, &str)> = vec![
            (Outcome::Succeed { after_ms: 40 }, "ok"),
            (Outcome::Fault { after_ms: 30 }, "fault"),
            (Outcome::IkError { after_ms: 5 }, "unreachable"),
        ];
        for (outcome, expect) in cases {
            let mock = MockRobot::new();
            mock.mock_arm(ArmId::Psm1).script([outcome]);
            let arm = mock.arm(ArmId::Psm1);
            let start = Instant::now();
            let r = arm.move_cp(goal(0.0)).await;
            let waited = start.elapsed().as_millis() as u64;
            match (expect, &r) {
                ("ok", Ok(())) => {
                    assert_eq!(waited, 40);
                    assert_eq!(arm.measured_cp().unwrap(), goal(0.0));
                }
                ("fault", Err(RobotError::Fault { arm, .. })) => {
                    assert_eq!(arm, "PSM1");
                    assert_eq!(waited, 30);
                    assert_eq!(mock.arm(ArmId::Psm1).operating_state().state, ArmState::Fault);
                    // A FAULTed arm refuses further commands.
                    assert!(matches!(mock.arm(ArmId::Psm1).move_cp(goal(0.0)).await, Err(RobotError::Fault { .. })));
                }
                ("unreachable", Err(RobotError::Unreachable { .. })) => {
                    assert_eq!(waited, 5);
                    assert_eq!(arm.measured_cp().unwrap(), Isometry3::translation(-0.01, 0.0, 0.1));
                }
                _ => panic!("{outcome:?}: expected {expect}, got {r:?}"),
            }
            assert!(matches!(mock.log()[0].command, Command::MoveCp { .. }));
        }
    }

    #[tokio::test(start_paused = true)]
    async fn never_finish_is_cancelled_by_timeout_and_recorded() {
        let mock = MockRobot::new();
        mock.mock_arm(ArmId::Psm2).script([Outcome::NeverFinish]);
        let arm = mock.arm(ArmId::Psm2);
        let r = tokio::time::timeout(Duration::from_secs(2), arm.move_cp(goal(0.02))).await;
        assert!(r.is_err(), "must not finish");
        assert!(!arm.operating_state().is_busy);
        let log = mock.log();
        assert_eq!(log.len(), 2);
        assert_eq!(log[1].command, Command::Cancelled { command: "move_cp" });
        assert!((log[1].t_s - 2.0).abs() < 1e-6, "cancel recorded at {}", log[1].t_s);
        // Stopped where it was, not at the goal.
        assert_eq!(arm.setpoint_cp().unwrap(), Isometry3::translation(0.01, 0.0, 0.1));
    }

    #[tokio::test(start_paused = true)]
    async fn slip_loses_the_grasp_later() {
        let mock = MockRobot::new();
        let m = mock.mock_arm(ArmId::Psm1).clone();
        m.script([Outcome::Slip { after_ms: 100, slip_after_ms: 500 }]);
        m.jaw_move(-0.3).await.unwrap();
        assert!(m.holding());
        assert_eq!(m.jaw_measured().unwrap(), HOLDING_JAW_RAD);
        tokio::time::sleep(Duration::from_millis(499)).await;
        assert!(m.holding());
        tokio::time::sleep(Duration::from_millis(2)).await;
        assert!(!m.holding());
        assert_eq!(m.jaw_measured().unwrap(), -0.3);
        let log = mock.log();
        assert_eq!(log.last().unwrap().command, Command::Slipped);
        assert!((log.last().unwrap().t_s - 0.601).abs() < 1e-6);
    }

    #[tokio::test(start_paused = true)]
    async fn disabled_arm_is_not_ready() {
        let mock = MockRobot::new();
        mock.mock_arm(ArmId::Psm1).set_state(OperatingState { state: ArmState::Disabled, is_homed: false, is_busy: false });
        let r = mock.arm(ArmId::Psm1).move_cp(goal(0.0)).await;
        assert!(matches!(r, Err(RobotError::NotReady { .. })), "{r:?}");
        mock.arm(ArmId::Psm1).enable().await.unwrap();
        mock.arm(ArmId::Psm1).home().await.unwrap();
        assert!(mock.arm(ArmId::Psm1).move_cp(goal(0.0)).await.is_ok());
    }

    #[tokio::test(start_paused = true)]
    async fn safe_robot_refuses_without_forwarding_and_converts_frames() {
        // PSM1's base is 5 cm to the right of the camera (camera_T_base = translation).
        let reg = Registration::new(Isometry3::translation(0.05, 0.0, 0.0));
        let mock = Arc::new(MockRobot::new().with_registration(ArmId::Psm1, reg));
        let safe = SafeRobot::new(mock.clone());
        let arm = safe.arm(ArmId::Psm1);
        // Camera-frame setpoint = reg · base setpoint.
        assert!((arm.setpoint_cp().unwrap().translation.x - 0.04).abs() < 1e-12);
        let refused = arm.move_cp(Isometry3::translation(0.5, 0.0, 0.1)).await.unwrap_err();
        assert!(matches!(&refused, RobotError::Safety(v) if matches!(v.rule, SafetyRule::Workspace { .. })), "{refused}");
        let refused = arm.jaw_move(2.0).await.unwrap_err();
        assert!(matches!(&refused, RobotError::Safety(v) if matches!(v.rule, SafetyRule::JawLimit { .. })));
        assert!(mock.log().is_empty(), "refused commands must not reach the backend: {:?}", mock.log());
        arm.move_cp(Isometry3::translation(0.03, 0.0, 0.1)).await.unwrap();
        match &mock.log()[0].command {
            Command::MoveCp { goal } => assert!((goal.translation.x - (-0.02)).abs() < 1e-12),
            c => panic!("{c:?}"),
        }
        // Servo stream: a step faster than the limit is refused, a slow one passes.
        arm.servo_cp(Isometry3::translation(0.031, 0.0, 0.1)).unwrap();
        let fast = arm.servo_cp(Isometry3::translation(0.035, 0.0, 0.1)).unwrap_err();
        assert!(matches!(&fast, RobotError::Safety(v) if matches!(v.rule, SafetyRule::MaxSpeed { .. })), "{fast}");
        safe.sleep(0.1).await;
        arm.servo_cp(Isometry3::translation(0.035, 0.0, 0.1)).unwrap();
        assert_eq!(mock.log().len(), 3);
    }
}
