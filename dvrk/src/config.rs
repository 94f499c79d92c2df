//! The dVRK backend configuration (`reel run … --backend dvrk --robot dvrk.yaml`): the ROS
//! master, each arm's namespace and registration file, the camera topics or calibration,
//! timing (liveness, deadlines), speed limits and the safety section. The reference with
//! every field is docs/dvrk.md; `examples/dvrk.yaml` is a commented example.
//!
//! Relative paths in the file are relative to the file's folder. Loading checks every value
//! and names the file and the field of the first one that cannot work.

use std::path::{Path, PathBuf};

use reel_robot::{ArmId, SafetyConfig};
use serde::Deserialize;

use crate::error::DvrkError;

/// The whole configuration file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DvrkConfig {
    /// `http://host:port` of the ROS master; default: the `ROS_MASTER_URI` environment
    /// variable, else `http://localhost:11311`.
    #[serde(default)]
    pub master_uri: Option<String>,
    /// This node's name (default `reel`).
    #[serde(default = "default_node_name")]
    pub node_name: String,
    /// How long connecting (master, topics, first samples) may take (s).
    #[serde(default = "default_connect_timeout")]
    pub connect_timeout_s: f64,
    /// The two PSMs.
    pub arms: ArmsConfig,
    /// The stereo endoscope; without it, `capture_stereo` fails with a camera error.
    #[serde(default)]
    pub camera: Option<CameraConfig>,
    /// Liveness, deadlines and waits.
    #[serde(default)]
    pub timing: TimingConfig,
    /// The safety filter's limits (camera frame), as on the simulator.
    #[serde(default)]
    pub safety: SafetyConfig,
    /// Where the file was read from (set by [`DvrkConfig::from_file`]).
    #[serde(skip)]
    pub source: PathBuf,
}

/// `psm1` and `psm2`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmsConfig {
    pub psm1: ArmConfig,
    pub psm2: ArmConfig,
}

impl ArmsConfig {
    /// The configuration of one arm.
    pub fn get(&self, id: ArmId) -> &ArmConfig {
        match id {
            ArmId::Psm1 => &self.psm1,
            ArmId::Psm2 => &self.psm2,
        }
    }
}

/// One PSM.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// The arm's topic namespace, e.g. `/PSM1` (topics `/PSM1/measured_cp`, …).
    pub namespace: String,
    /// `camera_T_base` from a dVRK camera-registration JSON file.
    pub registration: RegistrationConfig,
    /// Sent on `set_tool_type` when the arm asks for a tool type (e.g.
    /// `LARGE_NEEDLE_DRIVER:400006`); without it such an arm fails to home.
    #[serde(default)]
    pub tool_type: Option<String>,
    /// Speed the arm's `move_cp` trajectories reach (m/s): sets the move deadline.
    #[serde(default = "default_speed")]
    pub max_speed_m_s: f64,
    /// Angular speed of `move_cp` trajectories (rad/s): sets the move deadline.
    #[serde(default = "default_angular_speed")]
    pub max_angular_speed_rad_s: f64,
    /// Jaw speed (rad/s): sets the jaw deadline.
    #[serde(default = "default_jaw_speed")]
    pub jaw_speed_rad_s: f64,
}

/// Which camera frame a registration file is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RegistrationFrame {
    /// `PSMn-registration-dVRK.json`: the dVRK camera frame (x left, y up, z forward).
    Dvrk,
    /// `PSMn-registration-open-cv.json`: the OpenCV camera frame (x right, y down, z forward),
    /// the frame perception works in.
    Opencv,
}

/// A registration file and its frame.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegistrationConfig {
    pub file: PathBuf,
    /// Default: from the file name (`…-dVRK.json` or `…-open-cv.json`).
    #[serde(default)]
    pub frame: Option<RegistrationFrame>,
}

/// The stereo endoscope.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// Left image topic (`…/left/image_rect_color`, or `…/left/image_raw` with `rectify: true`).
    pub left: String,
    /// Right image topic.
    pub right: String,
    /// Left `camera_info` topic: the calibration when no `calibration` file is given.
    #[serde(default)]
    pub left_info: Option<String>,
    /// Right `camera_info` topic.
    #[serde(default)]
    pub right_info: Option<String>,
    /// A calibration file: OpenCV FileStorage YAML (K1, K2, D1, D2, R, T, ImageSize) or
    /// `[left.yaml, right.yaml]` ROS camera_info files. Replaces the camera_info topics.
    #[serde(default)]
    pub calibration: Option<CalibrationFiles>,
    /// The length unit of an OpenCV calibration file's T, in metres (0.001 for mm); needed
    /// with an OpenCV `calibration` file (camera_info is in metres).
    #[serde(default)]
    pub calibration_unit_m: Option<f64>,
    /// The images are raw: rectify them here with the calibration.
    #[serde(default)]
    pub rectify: bool,
    /// Largest stamp difference of a left and right image taken as one pair (s).
    #[serde(default = "default_sync")]
    pub sync_tolerance_s: f64,
    /// How long `capture_stereo` waits for a pair taken after it asked (s).
    #[serde(default = "default_frame_timeout")]
    pub frame_timeout_s: f64,
}

/// One OpenCV file or two ROS camera_info files.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum CalibrationFiles {
    Opencv(PathBuf),
    RosPair([PathBuf; 2]),
}

/// Liveness, deadlines, waits (s).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimingConfig {
    /// An arm whose measured_cp and jaw/measured_js stay silent this long is lost: commands
    /// fail and nothing is sent until it is seen again. The dVRK publishes at 100 Hz.
    #[serde(default = "default_liveness")]
    pub liveness_timeout_s: f64,
    /// Deadline of a move = `deadline_factor` × (distance / speed) + `deadline_margin_s`.
    #[serde(default = "default_factor")]
    pub deadline_factor: f64,
    #[serde(default = "default_margin")]
    pub deadline_margin_s: f64,
    /// How long `enable` may take.
    #[serde(default = "default_enable")]
    pub enable_timeout_s: f64,
    /// How long `home` may take (several busy phases and the tool engagement).
    #[serde(default = "default_home")]
    pub home_timeout_s: f64,
    /// After a motion, how long to wait for a measured sample stamped after it.
    #[serde(default = "default_fresh")]
    pub fresh_sample_timeout_s: f64,
    /// How long to wait for the dVRK to connect to a command topic after advertising it.
    #[serde(default = "default_subscribe")]
    pub subscriber_timeout_s: f64,
}

impl Default for TimingConfig {
    fn default() -> Self {
        TimingConfig {
            liveness_timeout_s: default_liveness(),
            deadline_factor: default_factor(),
            deadline_margin_s: default_margin(),
            enable_timeout_s: default_enable(),
            home_timeout_s: default_home(),
            fresh_sample_timeout_s: default_fresh(),
            subscriber_timeout_s: default_subscribe(),
        }
    }
}

fn default_node_name() -> String {
    "reel".into()
}
fn default_connect_timeout() -> f64 {
    5.0
}
fn default_speed() -> f64 {
    0.02
}
fn default_angular_speed() -> f64 {
    0.5
}
fn default_jaw_speed() -> f64 {
    1.0
}
fn default_sync() -> f64 {
    0.02
}
fn default_frame_timeout() -> f64 {
    2.0
}
fn default_liveness() -> f64 {
    0.3
}
fn default_factor() -> f64 {
    2.0
}
fn default_margin() -> f64 {
    1.0
}
fn default_enable() -> f64 {
    5.0
}
fn default_home() -> f64 {
    30.0
}
fn default_fresh() -> f64 {
    0.5
}
fn default_subscribe() -> f64 {
    2.0
}

impl DvrkConfig {
    /// Reads and checks a configuration file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<DvrkConfig, DvrkError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| DvrkError::ReadConfig { path: path.to_path_buf(), source })?;
        Self::from_yaml(&text, path)
    }

    /// Parses and checks a configuration given as text (`path` names it in errors and
    /// anchors relative paths).
    pub fn from_yaml(text: &str, path: &Path) -> Result<DvrkConfig, DvrkError> {
        let mut cfg: DvrkConfig =
            serde_yaml_ng::from_str(text).map_err(|e| DvrkError::ParseConfig { path: path.to_path_buf(), message: e.to_string() })?;
        cfg.source = path.to_path_buf();
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let anchor = |p: &mut PathBuf| {
            if p.is_relative() {
                *p = dir.join(&*p);
            }
        };
        anchor(&mut cfg.arms.psm1.registration.file);
        anchor(&mut cfg.arms.psm2.registration.file);
        if let Some(c) = cfg.camera.as_mut() {
            match c.calibration.as_mut() {
                Some(CalibrationFiles::Opencv(p)) => anchor(p),
                Some(CalibrationFiles::RosPair([l, r])) => {
                    anchor(l);
                    anchor(r);
                }
                None => {}
            }
        }
        cfg.validate()?;
        Ok(cfg)
    }

    fn field(&self, field: impl Into<String>, reason: impl Into<String>) -> DvrkError {
        DvrkError::Field { path: self.source.clone(), field: field.into(), reason: reason.into() }
    }

    /// The master URI in use and where it came from (for error messages).
    pub fn master(&self) -> (String, String) {
        match &self.master_uri {
            Some(u) => (u.clone(), format!(" in {}", self.source.display())),
            None => match std::env::var("ROS_MASTER_URI") {
                Ok(u) if !u.is_empty() => (u, ", from ROS_MASTER_URI".into()),
                _ => ("http://localhost:11311".into(), ", the default".into()),
            },
        }
    }

    fn validate(&self) -> Result<(), DvrkError> {
        let (uri, _) = self.master();
        if !(uri.starts_with("http://") && uri.len() > "http://".len()) {
            return Err(self.field("master_uri", format!("`{uri}` is not an http://host:port URI")));
        }
        if !valid_ros_name(&format!("/{}", self.node_name.trim_start_matches('/'))) {
            return Err(self.field("node_name", format!("`{}` is not a valid ROS name", self.node_name)));
        }
        positive(self, "connect_timeout_s", self.connect_timeout_s)?;
        for id in ArmId::ALL {
            let a = self.arms.get(id);
            let f = |name: &str| format!("arms.{}.{name}", id.name().to_lowercase());
            if !a.namespace.starts_with('/') || !valid_ros_name(&a.namespace) {
                return Err(self.field(f("namespace"), format!("`{}` is not an absolute ROS namespace such as /PSM1", a.namespace)));
            }
            positive(self, &f("max_speed_m_s"), a.max_speed_m_s)?;
            positive(self, &f("max_angular_speed_rad_s"), a.max_angular_speed_rad_s)?;
            positive(self, &f("jaw_speed_rad_s"), a.jaw_speed_rad_s)?;
            if a.registration.frame.is_none() && crate::registration::frame_from_name(&a.registration.file).is_none() {
                return Err(self.field(
                    f("registration.frame"),
                    format!("cannot tell the frame of `{}` from its name: give `frame: dvrk` or `frame: opencv`", a.registration.file.display()),
                ));
            }
        }
        if self.arms.psm1.namespace == self.arms.psm2.namespace {
            return Err(self.field("arms.psm2.namespace", format!("both arms use the namespace `{}`", self.arms.psm1.namespace)));
        }
        if let Some(c) = &self.camera {
            for (name, t) in [("camera.left", &c.left), ("camera.right", &c.right)] {
                if !t.starts_with('/') || !valid_ros_name(t) {
                    return Err(self.field(name, format!("`{t}` is not an absolute ROS topic name")));
                }
            }
            for (name, t) in [("camera.left_info", &c.left_info), ("camera.right_info", &c.right_info)] {
                if let Some(t) = t
                    && (!t.starts_with('/') || !valid_ros_name(t))
                {
                    return Err(self.field(name, format!("`{t}` is not an absolute ROS topic name")));
                }
            }
            if c.calibration.is_none() && (c.left_info.is_none() || c.right_info.is_none()) {
                return Err(self.field("camera", "give either `calibration` (a file) or both `left_info` and `right_info` (camera_info topics)"));
            }
            positive(self, "camera.sync_tolerance_s", c.sync_tolerance_s)?;
            positive(self, "camera.frame_timeout_s", c.frame_timeout_s)?;
        }
        let t = &self.timing;
        for (name, v) in [
            ("timing.liveness_timeout_s", t.liveness_timeout_s),
            ("timing.deadline_factor", t.deadline_factor),
            ("timing.enable_timeout_s", t.enable_timeout_s),
            ("timing.home_timeout_s", t.home_timeout_s),
            ("timing.fresh_sample_timeout_s", t.fresh_sample_timeout_s),
            ("timing.subscriber_timeout_s", t.subscriber_timeout_s),
        ] {
            positive(self, name, v)?;
        }
        if !(t.deadline_margin_s.is_finite() && t.deadline_margin_s >= 0.0) {
            return Err(self.field("timing.deadline_margin_s", "must be a number ≥ 0"));
        }
        self.safety.validate().map_err(|r| self.field("safety", r))?;
        Ok(())
    }
}

fn positive(cfg: &DvrkConfig, field: &str, v: f64) -> Result<(), DvrkError> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(cfg.field(field, format!("must be a positive number, got {v}"))) }
}

/// A ROS graph name: `/`-separated tokens of letters, digits and underscores, each starting
/// with a letter (or `~`/`_` rules we do not need).
pub fn valid_ros_name(name: &str) -> bool {
    let body = name.strip_prefix('/').unwrap_or(name);
    !body.is_empty()
        && body.split('/').all(|tok| {
            let mut c = tok.chars();
            matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic()) && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "
master_uri: http://127.0.0.1:11311
arms:
  psm1: {namespace: /PSM1, registration: {file: PSM1-registration-dVRK.json}}
  psm2: {namespace: /PSM2, registration: {file: r2.json, frame: opencv}}
";

    #[test]
    fn reads_a_minimal_file_and_anchors_paths() {
        let c = DvrkConfig::from_yaml(GOOD, Path::new("/cfg/dvrk.yaml")).unwrap();
        assert_eq!(c.arms.psm1.registration.file, Path::new("/cfg/PSM1-registration-dVRK.json"));
        assert_eq!(c.arms.psm2.registration.frame, Some(RegistrationFrame::Opencv));
        assert_eq!(c.timing.liveness_timeout_s, 0.3);
    }

    #[test]
    fn errors_name_the_file_and_field() {
        let bad = GOOD.replace("/PSM2", "PSM2");
        let e = DvrkConfig::from_yaml(&bad, Path::new("x/dvrk.yaml")).unwrap_err().to_string();
        assert!(e.contains("x/dvrk.yaml") && e.contains("arms.psm2.namespace"), "{e}");
        let bad = GOOD.replace("r2.json, frame: opencv", "r2.json");
        let e = DvrkConfig::from_yaml(&bad, Path::new("dvrk.yaml")).unwrap_err().to_string();
        assert!(e.contains("arms.psm2.registration.frame"), "{e}");
        let bad = format!("{GOOD}timing: {{liveness_timeout_s: -1}}\n");
        let e = DvrkConfig::from_yaml(&bad, Path::new("dvrk.yaml")).unwrap_err().to_string();
        assert!(e.contains("timing.liveness_timeout_s"), "{e}");
        let bad = format!("{GOOD}camera: {{left: /l/image_rect_color, right: /r/image_rect_color}}\n");
        let e = DvrkConfig::from_yaml(&bad, Path::new("dvrk.yaml")).unwrap_err().to_string();
        assert!(e.contains("`camera`"), "{e}");
        let e = DvrkConfig::from_yaml(&format!("{GOOD}typo: 1\n"), Path::new("dvrk.yaml")).unwrap_err().to_string();
        assert!(e.contains("typo"), "{e}");
        let bad = GOOD.replace("http://127.0.0.1:11311", "127.0.0.1:11311");
        let e = DvrkConfig::from_yaml(&bad, Path::new("dvrk.yaml")).unwrap_err().to_string();
        assert!(e.contains("master_uri"), "{e}");
    }

    #[test]
    fn ros_names() {
        assert!(valid_ros_name("/PSM1"));
        assert!(valid_ros_name("/rig/left/image_rect_color"));
        assert!(!valid_ros_name("/"));
        assert!(!valid_ros_name("/1abc"));
        assert!(!valid_ros_name("/a b"));
    }
}
