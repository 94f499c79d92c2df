//! Scriptable mock robot for unit tests of skills and trees.
//!
//! Every arm command is recorded with its time ([`Recorded`]); the outcome of each motion
//! command is taken in order from the arm's script ([`Outcome`], see [`arm`]): succeed, fail
//! with a reason, FAULT or an IK error after N ms, stay busy (until cancelled), or — for a jaw
//! close — hold, close on nothing, or slip. The camera returns scripted stereo pairs
//! ([`camera`]). A whole set-up can be written as a YAML file ([`script`], docs/testing.md:
//! `reel run --backend mock --mock FILE`). Time is tokio time, so tests run instantly under
//! `#[tokio::test(start_paused = true)]` (and `reel` runs the mock on virtual time).
//!
//! Jaw semantics match the simulator: a successful close "holds something" and the jaw stops
//! at [`HOLDING_JAW_RAD`]; after a slip the jaw reaches the commanded angle.

pub mod arm;
pub mod camera;
pub mod script;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use nalgebra::Isometry3;
use tokio::time::Instant;

use reel_geometry::frames::{Pose, Registration};
use crate::interface::{Arm, ArmId, BoxFut, Robot, StereoCamera};
use crate::safety_filter::SafetyConfig;

pub use arm::{DEFAULT_OUTCOME, HOLDING_JAW_RAD, MockArm, Outcome};
pub use camera::MockCamera;
pub use script::{MockScript, MockScriptError};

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

impl Command {
    /// The command's name as written in logs and test expectations (`move_cp`, `jaw_move`).
    pub fn name(&self) -> &'static str {
        match self {
            Command::Enable => "enable",
            Command::Home => "home",
            Command::MoveCp { .. } => "move_cp",
            Command::ServoCp { .. } => "servo_cp",
            Command::Hold => "hold",
            Command::JawMove { .. } => "jaw_move",
            Command::Cancelled { .. } => "cancelled",
            Command::Slipped => "slipped",
        }
    }
}

/// A command with the arm and the time since the mock was created.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    pub t_s: f64,
    pub arm: ArmId,
    pub command: Command,
}

impl Recorded {
    /// One JSON object: `{"t", "arm", "command", ...}` with the goal as `xyz_m` and `quat_xyzw`
    /// (base frame), the jaw angle as `angle_rad`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::json!({"t": (self.t_s * 1e6).round() / 1e6, "arm": self.arm, "command": self.command.name()});
        let pose = |p: &Pose| {
            let q = p.rotation.coords;
            (serde_json::json!([p.translation.x, p.translation.y, p.translation.z]), serde_json::json!([q.x, q.y, q.z, q.w]))
        };
        match &self.command {
            Command::MoveCp { goal: p } | Command::ServoCp { setpoint: p } => {
                let (xyz, q) = pose(p);
                v["xyz_m"] = xyz;
                v["quat_xyzw"] = q;
            }
            Command::JawMove { angle_rad } => v["angle_rad"] = (*angle_rad).into(),
            Command::Cancelled { command } => v["of"] = (*command).into(),
            _ => {}
        }
        v
    }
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

/// The mock robot: two [`MockArm`]s, a [`MockCamera`], identity registrations by default.
#[derive(Debug)]
pub struct MockRobot {
    shared: Arc<Shared>,
    arms: [Arc<MockArm>; 2],
    camera: Arc<MockCamera>,
    registrations: Mutex<[Registration; 2]>,
    safety: SafetyConfig,
}

impl MockRobot {
    /// Both arms enabled and homed at 10 cm depth (camera frame), identity registrations.
    pub fn new() -> Self {
        let shared = Arc::new(Shared { start: Instant::now(), log: Mutex::new(Vec::new()) });
        let start = [Isometry3::translation(-0.01, 0.0, 0.1), Isometry3::translation(0.01, 0.0, 0.1)];
        MockRobot {
            arms: [Arc::new(MockArm::new(ArmId::Psm1, shared.clone(), start[0])), Arc::new(MockArm::new(ArmId::Psm2, shared.clone(), start[1]))],
            camera: Arc::new(MockCamera::new(shared.clone())),
            registrations: Mutex::new([Registration::new(Isometry3::identity()); 2]),
            safety: SafetyConfig::default(),
            shared,
        }
    }

    /// Sets an arm's registration.
    pub fn with_registration(self, id: ArmId, registration: Registration) -> Self {
        self.set_registration(id, registration);
        self
    }

    /// Sets an arm's registration (`camera_T_base`).
    pub fn set_registration(&self, id: ArmId, registration: Registration) {
        if let Ok(mut r) = self.registrations.lock() {
            r[id as usize] = registration;
        }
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
        self.registrations.lock().map(|r| r[id as usize]).unwrap_or_else(|_| Registration::new(Isometry3::identity()))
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
    use crate::error::RobotError;
    use crate::interface::{ArmState, OperatingState};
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
            mock.mock_arm(ArmId::Psm1).script([outcome.clone()]);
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
    async fn moves_and_jaw_commands_take_their_own_outcomes() {
        let mock = MockRobot::new();
        let m = mock.mock_arm(ArmId::Psm1).clone();
        m.script_moves([Outcome::Fail { after_ms: 5, unreachable: true, reason: "too far".into() }]);
        m.script_jaw([Outcome::Empty { after_ms: 20 }, Outcome::Hold { after_ms: 20 }]);
        m.jaw_move(-0.3).await.unwrap();
        assert!(!m.holding(), "the jaw's first outcome (closes on nothing), not the move's");
        assert_eq!(m.jaw_measured().unwrap(), -0.3);
        let e = m.move_cp(goal(0.0)).await.unwrap_err();
        assert!(matches!(&e, RobotError::Unreachable { reason, .. } if reason == "too far"), "{e}");
        m.jaw_move(-0.3).await.unwrap();
        assert!(m.holding());
        assert_eq!(m.jaw_measured().unwrap(), HOLDING_JAW_RAD);
        let names: Vec<&str> = mock.log().iter().map(|r| r.command.name()).collect();
        assert_eq!(names, ["jaw_move", "move_cp", "jaw_move"]);
        assert_eq!(mock.log()[1].to_json()["xyz_m"], serde_json::json!([0.0, 0.0, 0.1]));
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
