//! The safety filter: rules every arm command passes before it reaches a backend.
//!
//! Rules (all in the left camera frame, SI units):
//! - **workspace**: the goal position lies inside an axis-aligned box;
//! - **tissue clearance**: the goal is at least `min_clearance_m` above the tissue, measured
//!   along the tissue normal from the nearest point of the current tissue estimate, or from a
//!   configured plane when no estimate has been given;
//! - **max step**: a `move_cp` goal is at most `max_step_m` from the current setpoint, a
//!   `servo_cp` setpoint at most `max_servo_step_m` from the previous one;
//! - **max speed**: streamed setpoints do not ask for more than `max_speed_m_s`;
//! - **jaw limits**: jaw angles within `[jaw_min_rad, jaw_max_rad]`.
//!
//! A refused command is a [`SafetyViolation`] naming the arm, the command, the rule and the
//! values; the command is not forwarded, so the arm does not move. The configuration is a
//! YAML mapping (the `safety:` section of a scene or of a backend configuration).

use nalgebra::{Point3, Vector3};
use reel_geometry::TissueSurface;
use serde::{Deserialize, Serialize};

use reel_geometry::frames::Pose;

/// A plane standing for the tissue surface (camera frame), normal pointing out of the tissue.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneConfig {
    pub point_m: [f64; 3],
    pub normal: [f64; 3],
}

/// Safety limits of one backend (camera frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyConfig {
    /// Lower corner of the workspace box (camera frame, m).
    pub workspace_min_m: [f64; 3],
    /// Upper corner of the workspace box (camera frame, m).
    pub workspace_max_m: [f64; 3],
    /// Minimum height of a goal above the tissue (m).
    #[serde(default = "default_clearance")]
    pub min_clearance_m: f64,
    /// Tissue plane used while no tissue estimate is set.
    #[serde(default)]
    pub tissue_plane: Option<PlaneConfig>,
    /// Largest distance of a `move_cp` goal from the current setpoint (m).
    #[serde(default = "default_max_step")]
    pub max_step_m: f64,
    /// Largest distance between consecutive `servo_cp` setpoints (m).
    #[serde(default = "default_max_servo_step")]
    pub max_servo_step_m: f64,
    /// Largest speed asked by streamed setpoints (m/s).
    #[serde(default = "default_max_speed")]
    pub max_speed_m_s: f64,
    /// Jaw angle limits (rad).
    #[serde(default = "default_jaw_min")]
    pub jaw_min_rad: f64,
    #[serde(default = "default_jaw_max")]
    pub jaw_max_rad: f64,
}

fn default_clearance() -> f64 {
    0.0005
}
fn default_max_step() -> f64 {
    0.08
}
fn default_max_servo_step() -> f64 {
    0.005
}
fn default_max_speed() -> f64 {
    0.1
}
fn default_jaw_min() -> f64 {
    -0.35
}
fn default_jaw_max() -> f64 {
    1.1
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig {
            workspace_min_m: [-0.1, -0.1, 0.02],
            workspace_max_m: [0.1, 0.1, 0.25],
            min_clearance_m: default_clearance(),
            tissue_plane: None,
            max_step_m: default_max_step(),
            max_servo_step_m: default_max_servo_step(),
            max_speed_m_s: default_max_speed(),
            jaw_min_rad: default_jaw_min(),
            jaw_max_rad: default_jaw_max(),
        }
    }
}

impl SafetyConfig {
    /// Checks the configuration itself (finite values, min ≤ max, positive limits).
    pub fn validate(&self) -> Result<(), String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.workspace_min_m) || !finite(&self.workspace_max_m) {
            return Err("workspace corners must be finite".into());
        }
        for i in 0..3 {
            if self.workspace_min_m[i] > self.workspace_max_m[i] {
                return Err(format!("workspace_min_m[{i}] = {} > workspace_max_m[{i}] = {}", self.workspace_min_m[i], self.workspace_max_m[i]));
            }
        }
        for (name, v) in [
            ("min_clearance_m", self.min_clearance_m),
            ("max_step_m", self.max_step_m),
            ("max_servo_step_m", self.max_servo_step_m),
            ("max_speed_m_s", self.max_speed_m_s),
        ] {
            if !v.is_finite() || v < 0.0 {
                return Err(format!("{name} must be a non-negative number, got {v}"));
            }
        }
        if self.jaw_min_rad.is_nan() || self.jaw_max_rad.is_nan() || self.jaw_min_rad > self.jaw_max_rad {
            return Err(format!("jaw_min_rad = {} > jaw_max_rad = {}", self.jaw_min_rad, self.jaw_max_rad));
        }
        if let Some(p) = &self.tissue_plane
            && Vector3::from(p.normal).norm() < 1e-9
        {
            return Err("tissue_plane.normal must not be zero".into());
        }
        Ok(())
    }
}

/// Which rule refused a command, with the values involved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SafetyRule {
    #[error("workspace: goal {point_m:?} m is outside the box {min_m:?}..{max_m:?} m (camera frame)")]
    Workspace { point_m: [f64; 3], min_m: [f64; 3], max_m: [f64; 3] },
    #[error("tissue clearance: goal {point_m:?} m is {clearance_m:.5} m above the tissue ({source_name}), minimum {min_clearance_m:.5} m")]
    TissueClearance { point_m: [f64; 3], clearance_m: f64, min_clearance_m: f64, source_name: &'static str },
    #[error("max step: {step_m:.5} m from the current setpoint, maximum {max_step_m:.5} m")]
    MaxStep { step_m: f64, max_step_m: f64 },
    #[error("max speed: {speed_m_s:.4} m/s ({step_m:.5} m in {dt_s:.4} s), maximum {max_speed_m_s:.4} m/s")]
    MaxSpeed { speed_m_s: f64, step_m: f64, dt_s: f64, max_speed_m_s: f64 },
    #[error("jaw limits: {angle_rad:.4} rad is outside [{min_rad:.4}, {max_rad:.4}] rad")]
    JawLimit { angle_rad: f64, min_rad: f64, max_rad: f64 },
    #[error("non-finite value in the command")]
    NonFinite,
}

/// A command refused by the safety filter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{arm}: safety filter refused {command}: {rule}")]
pub struct SafetyViolation {
    pub arm: String,
    pub command: String,
    #[source]
    pub rule: SafetyRule,
}

/// The rules, applied to camera-frame commands.
#[derive(Debug, Clone)]
pub struct SafetyFilter {
    config: SafetyConfig,
}

impl SafetyFilter {
    pub fn new(config: SafetyConfig) -> Self {
        SafetyFilter { config }
    }
    pub fn config(&self) -> &SafetyConfig {
        &self.config
    }

    fn violation(arm: &str, command: &str, rule: SafetyRule) -> Box<SafetyViolation> {
        Box::new(SafetyViolation { arm: arm.to_string(), command: command.to_string(), rule })
    }

    fn check_point(&self, arm: &str, command: &str, goal: &Pose, tissue: Option<&TissueSurface>) -> Result<(), Box<SafetyViolation>> {
        let p = goal.translation.vector;
        let q = goal.rotation.coords;
        if !p.iter().chain(q.iter()).all(|v| v.is_finite()) {
            return Err(Self::violation(arm, command, SafetyRule::NonFinite));
        }
        let c = &self.config;
        if (0..3).any(|i| p[i] < c.workspace_min_m[i] || p[i] > c.workspace_max_m[i]) {
            return Err(Self::violation(
                arm,
                command,
                SafetyRule::Workspace { point_m: [p.x, p.y, p.z], min_m: c.workspace_min_m, max_m: c.workspace_max_m },
            ));
        }
        let pt = Point3::from(p);
        let clearance = match (tissue, &c.tissue_plane) {
            (Some(t), _) => Some((t.clearance(&pt.coords), "tissue estimate")),
            (None, Some(plane)) => {
                let n = Vector3::from(plane.normal).normalize();
                Some(((pt - Point3::from(plane.point_m)).dot(&n), "configured plane"))
            }
            (None, None) => None,
        };
        if let Some((clearance_m, source_name)) = clearance
            && clearance_m < c.min_clearance_m
        {
            return Err(Self::violation(
                arm,
                command,
                SafetyRule::TissueClearance { point_m: [p.x, p.y, p.z], clearance_m, min_clearance_m: c.min_clearance_m, source_name },
            ));
        }
        Ok(())
    }

    /// Checks a `move_cp` goal against the current setpoint.
    pub fn check_move(&self, arm: &str, current: &Pose, goal: &Pose, tissue: Option<&TissueSurface>) -> Result<(), Box<SafetyViolation>> {
        self.check_point(arm, "move_cp", goal, tissue)?;
        let step_m = (goal.translation.vector - current.translation.vector).norm();
        if step_m > self.config.max_step_m {
            return Err(Self::violation(arm, "move_cp", SafetyRule::MaxStep { step_m, max_step_m: self.config.max_step_m }));
        }
        Ok(())
    }

    /// Checks a streamed `servo_cp` setpoint against the previous one, `dt_s` later.
    pub fn check_servo(&self, arm: &str, previous: &Pose, setpoint: &Pose, dt_s: f64, tissue: Option<&TissueSurface>) -> Result<(), Box<SafetyViolation>> {
        self.check_point(arm, "servo_cp", setpoint, tissue)?;
        let step_m = (setpoint.translation.vector - previous.translation.vector).norm();
        if step_m > self.config.max_servo_step_m {
            return Err(Self::violation(arm, "servo_cp", SafetyRule::MaxStep { step_m, max_step_m: self.config.max_servo_step_m }));
        }
        let speed_m_s = if step_m <= 1e-12 { 0.0 } else if dt_s > 0.0 { step_m / dt_s } else { f64::INFINITY };
        if speed_m_s > self.config.max_speed_m_s {
            return Err(Self::violation(
                arm,
                "servo_cp",
                SafetyRule::MaxSpeed { speed_m_s, step_m, dt_s, max_speed_m_s: self.config.max_speed_m_s },
            ));
        }
        Ok(())
    }

    /// Checks a jaw angle.
    pub fn check_jaw(&self, arm: &str, angle_rad: f64) -> Result<(), Box<SafetyViolation>> {
        if !angle_rad.is_finite() {
            return Err(Self::violation(arm, "jaw_move", SafetyRule::NonFinite));
        }
        let (min_rad, max_rad) = (self.config.jaw_min_rad, self.config.jaw_max_rad);
        if angle_rad < min_rad || angle_rad > max_rad {
            return Err(Self::violation(arm, "jaw_move", SafetyRule::JawLimit { angle_rad, min_rad, max_rad }));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Vector3};

    fn at(x: f64, y: f64, z: f64) -> Pose {
        Isometry3::translation(x, y, z)
    }

    fn config() -> SafetyConfig {
        SafetyConfig {
            tissue_plane: Some(PlaneConfig { point_m: [0.0, 0.0, 0.12], normal: [0.0, 0.0, -1.0] }),
            min_clearance_m: 0.001,
            ..SafetyConfig::default()
        }
    }

    #[test]
    fn move_rules_table() {
        let f = SafetyFilter::new(config());
        let cur = at(0.0, 0.0, 0.10);
        // (goal, expected rule name or None)
        let cases: Vec<(Pose, Option<&str>)> = vec![
            (at(0.01, 0.0, 0.10), None),
            (at(0.15, 0.0, 0.10), Some("workspace")),
            (at(0.0, 0.0, 0.01), Some("workspace")),
            (at(0.0, 0.0, 0.1195), Some("tissue clearance")),
            (at(0.0, 0.0, 0.13), Some("tissue clearance")),
            (at(0.09, 0.0, 0.10), Some("max step")),
            (at(f64::NAN, 0.0, 0.10), Some("non-finite")),
        ];
        for (goal, expect) in cases {
            let r = f.check_move("PSM1", &cur, &goal, None);
            match (expect, r) {
                (None, Ok(())) => {}
                (Some(name), Err(v)) => {
                    let msg = v.to_string();
                    assert!(msg.contains(name), "expected rule {name}, got {msg}");
                    assert!(msg.contains("PSM1") && msg.contains("move_cp"));
                }
                (e, r) => panic!("goal {goal:?}: expected {e:?}, got {r:?}"),
            }
        }
    }

    #[test]
    fn clearance_reports_values() {
        let f = SafetyFilter::new(config());
        let err = f.check_move("PSM2", &at(0.0, 0.0, 0.1), &at(0.0, 0.0, 0.1195), None).unwrap_err();
        match err.rule {
            SafetyRule::TissueClearance { clearance_m, min_clearance_m, source_name, .. } => {
                assert!((clearance_m - 0.0005).abs() < 1e-9);
                assert_eq!(min_clearance_m, 0.001);
                assert_eq!(source_name, "configured plane");
            }
            r => panic!("unexpected rule {r:?}"),
        }
    }

    #[test]
    fn tissue_estimate_overrides_plane() {
        let f = SafetyFilter::new(config());
        // A tissue bump at z = 0.105 near the goal: 0.104 is only 1 mm ... above it, 0.1045 is 0.5 mm.
        let pts: Vec<Vector3<f64>> = (0..21).flat_map(|i| (0..21).map(move |j| Vector3::new(-0.01 + 0.001 * i as f64, -0.01 + 0.001 * j as f64, 0.105))).collect();
        let est = TissueSurface::new(pts, vec![], Vector3::new(0.0, 0.0, -1.0)).unwrap();
        assert!(f.check_move("PSM1", &at(0.0, 0.0, 0.1), &at(0.0, 0.0, 0.1035), Some(&est)).is_ok());
        let err = f.check_move("PSM1", &at(0.0, 0.0, 0.1), &at(0.0, 0.0, 0.1045), Some(&est)).unwrap_err();
        assert!(matches!(err.rule, SafetyRule::TissueClearance { source_name: "tissue estimate", .. }));
    }

    #[test]
    fn servo_step_and_speed() {
        let f = SafetyFilter::new(config());
        let a = at(0.0, 0.0, 0.1);
        assert!(f.check_servo("PSM1", &a, &at(0.001, 0.0, 0.1), 0.02, None).is_ok());
        let e = f.check_servo("PSM1", &a, &at(0.006, 0.0, 0.1), 1.0, None).unwrap_err();
        assert!(matches!(e.rule, SafetyRule::MaxStep { .. }));
        let e = f.check_servo("PSM1", &a, &at(0.004, 0.0, 0.1), 0.01, None).unwrap_err();
        match e.rule {
            SafetyRule::MaxSpeed { speed_m_s, .. } => assert!((speed_m_s - 0.4).abs() < 1e-9),
            r => panic!("{r:?}"),
        }
        assert!(f.check_servo("PSM1", &a, &a, 0.0, None).is_ok());
    }

    #[test]
    fn jaw_limits() {
        let f = SafetyFilter::new(config());
        assert!(f.check_jaw("PSM1", 0.5).is_ok());
        assert!(matches!(f.check_jaw("PSM1", 1.5).unwrap_err().rule, SafetyRule::JawLimit { .. }));
        assert!(matches!(f.check_jaw("PSM1", -0.5).unwrap_err().rule, SafetyRule::JawLimit { .. }));
        assert!(matches!(f.check_jaw("PSM1", f64::NAN).unwrap_err().rule, SafetyRule::NonFinite));
    }

    #[test]
    fn config_yaml_rejects_unknown_fields_and_validates() {
        let ok: SafetyConfig = serde_yaml_ng::from_str("workspace_min_m: [-0.1, -0.1, 0.0]\nworkspace_max_m: [0.1, 0.1, 0.2]\n").unwrap();
        assert!(ok.validate().is_ok());
        let err = serde_yaml_ng::from_str::<SafetyConfig>("workspace_min_m: [0,0,0]\nworkspace_max_m: [1,1,1]\nmax_stepp: 1\n").unwrap_err();
        assert!(err.to_string().contains("max_stepp"));
        let bad = SafetyConfig { workspace_min_m: [0.2, 0.0, 0.0], ..SafetyConfig::default() };
        assert!(bad.validate().is_err());
    }
}
