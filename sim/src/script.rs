//! Scripted arm moves for debugging scenes (`reel sim step SCENE --script moves.yaml`).
//!
//! ```yaml
//! steps:
//!   - {arm: psm1, move_to_thread: 0.3, offset_m: [0, 0, 0.01]}  # above the thread point at 30 % of its length
//!   - {arm: psm1, jaw_rad: 0.8}
//!   - {arm: psm1, move_to_thread: 0.3}
//!   - {arm: psm1, jaw_rad: -0.3}
//!   - {arm: psm1, move_to_m: [0.0, 0.0, 0.04]}
//!   - {wait_s: 0.5}
//! ```
//! Positions are in the simulator world frame (z up). The gripper points down (approach along
//! world −z), jaws closing across world y, turned by `yaw_rad` about world z. Every command
//! goes through [`SafeRobot`], so the safety filter applies.

use std::path::Path;
use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};

use reel_robot::error::RobotError;
use reel_robot::interface::ArmId;
use reel_robot::safe_robot::SafeRobot;
use crate::SimRobot;
use crate::arm::downward_gripper;
use crate::scene::SceneError;

/// A moves script.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Script {
    pub steps: Vec<Step>,
}

/// One step: exactly one of `move_to_m`, `move_to_thread`, `jaw_rad`, `wait_s`.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    #[serde(default)]
    pub arm: Option<ArmId>,
    #[serde(default)]
    pub move_to_m: Option<[f64; 3]>,
    #[serde(default)]
    pub move_to_thread: Option<f64>,
    #[serde(default)]
    pub offset_m: Option<[f64; 3]>,
    #[serde(default)]
    pub yaw_rad: Option<f64>,
    #[serde(default)]
    pub jaw_rad: Option<f64>,
    #[serde(default)]
    pub wait_s: Option<f64>,
}

impl Script {
    /// Reads a script; errors are `file:line:col: message`.
    pub fn from_file(path: &Path) -> Result<Script, SceneError> {
        let src = reel_engine::read::read_text_io(path).map_err(|source| SceneError::Read { path: path.display().to_string(), source })?;
        Self::from_yaml(&src, &path.display().to_string())
    }

    /// Parses a script; `file` names the source in errors.
    pub fn from_yaml(src: &str, file: &str) -> Result<Script, SceneError> {
        let file = file.to_string();
        let script: Script = serde_yaml_ng::from_str(src).map_err(|e| {
            let (line, col) = e.location().map(|l| (l.line(), l.column())).unwrap_or((1, 1));
            SceneError::Invalid { file: file.clone(), line, col, message: e.to_string() }
        })?;
        for (k, s) in script.steps.iter().enumerate() {
            let n = [s.move_to_m.is_some(), s.move_to_thread.is_some(), s.jaw_rad.is_some(), s.wait_s.is_some()].iter().filter(|b| **b).count();
            let at = |field: Option<&str>| {
                let root = reel_engine::yaml::parse(src).ok();
                let step = root.as_ref().and_then(|r| r.at_path(&["steps", &k.to_string()]));
                let node = match field {
                    Some(f) => step.and_then(|s| s.get(f)).or(step),
                    None => step,
                };
                node.map(|n| (n.span.line as usize, n.span.col as usize)).unwrap_or((1, 1))
            };
            if n != 1 {
                let (line, col) = at(None);
                return Err(SceneError::Invalid { file, line, col, message: format!("step {} needs exactly one of move_to_m, move_to_thread, jaw_rad, wait_s", k + 1) });
            }
            let max = reel_engine::limits::MAX_SIM_STEP_WAIT_S;
            if let Some(w) = s.wait_s
                && !(w.is_finite() && (0.0..=max).contains(&w))
            {
                let (line, col) = at(Some("wait_s"));
                return Err(SceneError::Invalid { file, line, col, message: format!("step {}: wait_s must be between 0 and {max} s (see docs/limits.md), got {w}", k + 1) });
            }
        }
        Ok(script)
    }
}

/// What one step did.
#[derive(Debug, Clone)]
pub struct StepReport {
    pub index: usize,
    pub what: String,
    pub start_s: f64,
    pub end_s: f64,
    pub result: Result<(), RobotError>,
    /// Simulator events during the step, one line each.
    pub events: Vec<String>,
}

impl std::fmt::Display for StepReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let r = match &self.result {
            Ok(()) => "ok".to_string(),
            Err(e) => format!("FAILED: {e}"),
        };
        write!(f, "[{:8.3} → {:8.3} s] step {}: {}: {r}", self.start_s, self.end_s, self.index + 1, self.what)?;
        for e in &self.events {
            write!(f, "\n    {e}")?;
        }
        Ok(())
    }
}

/// Runs a script on a simulated robot through the safety filter; calls `report` per step.
pub async fn run(robot: &SimRobot, script: &Script, mut report: impl FnMut(&StepReport)) -> Vec<StepReport> {
    let safe = SafeRobot::new(Arc::new(robot.clone()));
    let camera_t_world = robot.with_world(|w| w.world_t_camera.inverse()).unwrap_or_default();
    let mut out = Vec::new();
    let mut seen = robot.events().len();
    for (index, step) in script.steps.iter().enumerate() {
        let start_s = safe.now_s();
        let id = step.arm.unwrap_or(ArmId::Psm1);
        let arm = safe.arm(id);
        let (what, result) = if let Some(dt) = step.wait_s {
            safe.sleep(dt).await;
            (format!("wait {dt} s"), Ok(()))
        } else if let Some(a) = step.jaw_rad {
            (format!("{id} jaw_move {a:.3} rad"), arm.jaw_move(a).await)
        } else {
            let base = match (step.move_to_m, step.move_to_thread) {
                (Some(p), _) => Some(Vector3::from(p)),
                (None, Some(f)) => robot
                    .with_world(|w| {
                        let c = w.thread.centerline();
                        c[(f.clamp(0.0, 1.0) * (c.len() - 1) as f64).round() as usize]
                    })
                    .ok(),
                _ => None,
            };
            match base {
                Some(b) => {
                    let p = b + Vector3::from(step.offset_m.unwrap_or([0.0; 3]));
                    let mut g = downward_gripper(p);
                    if let Some(yaw) = step.yaw_rad {
                        g.rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * g.rotation;
                    }
                    (format!("{id} move_cp to world ({:.4}, {:.4}, {:.4})", p.x, p.y, p.z), arm.move_cp(camera_t_world * g).await)
                }
                None => ("no-op".to_string(), Ok(())),
            }
        };
        let events = robot.events();
        let lines = events[seen.min(events.len())..]
            .iter()
            .map(|e| format!("event at {:.3} s, {}: {}", e.t_s, e.arm, serde_json::to_string(&e.kind).unwrap_or_default()))
            .collect();
        seen = events.len();
        let r = StepReport { index, what, start_s, end_s: safe.now_s(), result, events: lines };
        report(&r);
        out.push(r);
    }
    out
}
