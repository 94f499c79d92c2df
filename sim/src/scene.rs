//! Scene files of the simulated dVRK: the YAML format, loading, and validation with
//! `file:line:col` errors.
//!
//! Coordinates are in the simulator world frame (z up, gravity −z, tissue near z = 0), SI
//! units. Unknown fields are refused (`deny_unknown_fields`); syntax and type errors carry
//! serde_yaml_ng's position; semantic errors (negative lengths, a thread starting inside the
//! tissue, …) are located with [`reel_engine::yaml::parse`] at the offending value.

use std::path::Path;

use serde::{Deserialize, Serialize};

use reel_robot::safety_filter::SafetyConfig;
pub use crate::tissue::{BumpConfig, TissueConfig};
use crate::tissue::HeightField;

/// A whole scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Free-form name (e.g. `hard-7`).
    #[serde(default)]
    pub name: String,
    /// Which of the paper's setups this scene was generated for, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setup: Option<String>,
    #[serde(default)]
    pub tissue: TissueConfig,
    pub thread: ThreadConfig,
    #[serde(default)]
    pub needle: NeedleConfig,
    /// Rigid cylinders lying on the tissue ("phantoms") the thread can drape over.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub props: Vec<PropConfig>,
    /// Gauze pieces lying over the tissue and thread (visual occluders).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gauze: Vec<GauzeConfig>,
    #[serde(default)]
    pub camera: CameraConfig,
    #[serde(default)]
    pub arms: ArmsConfig,
    #[serde(default)]
    pub jaw: JawConfig,
    #[serde(default)]
    pub sim: SimConfig,
    /// Safety limits (camera frame); derived from the tissue and camera when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<SafetyConfig>,
}

/// The suture thread: an elastic rod (see `rod`) with a suture's properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThreadConfig {
    /// The suture, by USP size and material: `2-0 silk`, `3-0 silk`, `2-0 nylon`, `3-0 nylon`
    /// (properties in `suture`). The fields below override single properties.
    #[serde(default = "d_suture")]
    pub suture: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_density_kg_m: Option<f64>,
    /// Bending stiffness EI (N·m²).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bending_stiffness_n_m2: Option<f64>,
    /// Axial stiffness EA (N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial_stiffness_n: Option<f64>,
    /// Coulomb friction on tissue, on itself, and between the jaws and the thread.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tissue_friction: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub self_friction: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jaw_friction: Option<f64>,
    #[serde(default = "d_thread_len")]
    pub length_m: f64,
    /// Rest length of one rod segment (m).
    #[serde(default = "d_seg")]
    pub segment_length_m: f64,
    /// Share of the initial shape's curvature the thread keeps as its rest shape (0: straight
    /// at rest, 1: it keeps the shape it was laid in, as a suture keeps the coils of its packet).
    #[serde(default = "d_memory")]
    pub memory: f64,
    /// Linear velocity damping (1/s).
    #[serde(default = "d_damping")]
    pub damping_per_s: f64,
    /// Colour of the thread (sRGB).
    #[serde(default = "d_thread_color")]
    pub color_rgb: [u8; 3],
    /// Initial centreline, needle end first (world, m). The thread follows it for `length_m`
    /// and continues straight past its end if it is shorter.
    pub path_m: Vec<[f64; 3]>,
}

impl ThreadConfig {
    /// The suture's properties: the preset with this scene's overrides; `None` for an unknown
    /// preset name.
    pub fn properties(&self) -> Option<crate::suture::SutureProperties> {
        let mut p = crate::suture::preset(&self.suture)?;
        let set = |dst: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *dst = v;
            }
        };
        set(&mut p.diameter_m, self.diameter_m);
        set(&mut p.linear_density_kg_m, self.linear_density_kg_m);
        set(&mut p.bending_stiffness_n_m2, self.bending_stiffness_n_m2);
        set(&mut p.axial_stiffness_n, self.axial_stiffness_n);
        set(&mut p.tissue_friction, self.tissue_friction);
        set(&mut p.self_friction, self.self_friction);
        set(&mut p.jaw_friction, self.jaw_friction);
        Some(p)
    }

    /// The thread's radius (m), 0 for an unknown preset.
    pub fn radius_m(&self) -> f64 {
        self.properties().map_or(0.0, |p| p.diameter_m / 2.0)
    }
}

fn d_suture() -> String {
    crate::suture::DEFAULT_PRESET.to_string()
}
fn d_thread_len() -> f64 {
    0.45
}
fn d_seg() -> f64 {
    0.002
}
fn d_memory() -> f64 {
    1.0
}
fn d_damping() -> f64 {
    2.0
}
fn d_thread_color() -> [u8; 3] {
    [52, 34, 120]
}

/// The needle: a rigid half circle at the thread's first point, lying flat.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeedleConfig {
    #[serde(default = "d_needle_arc")]
    pub arc_length_m: f64,
    #[serde(default = "d_needle_wire")]
    pub wire_radius_m: f64,
    #[serde(default = "d_needle_mass")]
    pub mass_kg: f64,
    /// Whether the arc bends to the left (true) or right of the thread direction, seen from above.
    #[serde(default = "d_true")]
    pub curls_left: bool,
    /// Points along the arc the needle touches things with (and is drawn through).
    #[serde(default = "d_needle_samples")]
    pub samples: usize,
    /// Coulomb friction of the needle on tissue and props.
    #[serde(default = "d_needle_friction")]
    pub tissue_friction: f64,
}
fn d_needle_arc() -> f64 {
    0.036
}
fn d_needle_wire() -> f64 {
    0.0004
}
fn d_needle_mass() -> f64 {
    5.0e-5
}
fn d_true() -> bool {
    true
}
fn d_needle_samples() -> usize {
    17
}
fn d_needle_friction() -> f64 {
    0.4
}
impl Default for NeedleConfig {
    fn default() -> Self {
        NeedleConfig { arc_length_m: d_needle_arc(), wire_radius_m: d_needle_wire(), mass_kg: d_needle_mass(), curls_left: true, samples: d_needle_samples(), tissue_friction: d_needle_friction() }
    }
}

/// A rigid cylinder (capsule) on the tissue.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropConfig {
    pub from_m: [f64; 3],
    pub to_m: [f64; 3],
    pub radius_m: f64,
    #[serde(default = "d_prop_color")]
    pub color_rgb: [u8; 3],
}
fn d_prop_color() -> [u8; 3] {
    [150, 170, 190]
}

/// A rectangular gauze piece draped `lift_m` above the tissue.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GauzeConfig {
    pub center_m: [f64; 2],
    pub size_m: [f64; 2],
    #[serde(default)]
    pub yaw_rad: f64,
    #[serde(default = "d_gauze_lift")]
    pub lift_m: f64,
}
fn d_gauze_lift() -> f64 {
    0.002
}

/// The rectified stereo pinhole camera. The defaults are the dVRK endoscope of the public
/// thread-reconstruction dataset (its rectified calibration: f = 883 px, principal point
/// (445.1, 190.2) px at 640 × 480, baseline 5.909 mm), looking at the tissue from about 15 cm, as
/// in that dataset's real pairs (thread depths 150–200 mm), with a little sensor noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    #[serde(default = "d_eye")]
    pub eye_m: [f64; 3],
    #[serde(default)]
    pub target_m: [f64; 3],
    #[serde(default = "d_width")]
    pub width_px: u32,
    #[serde(default = "d_height")]
    pub height_px: u32,
    #[serde(default = "d_focal")]
    pub focal_px: f64,
    /// Principal point (u, v) of the rectified pair (px); default: the dataset's at 640 × 480,
    /// the image centre at other sizes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub principal_px: Option<[f64; 2]>,
    #[serde(default = "d_baseline")]
    pub baseline_m: f64,
    /// Standard deviation of additive Gaussian noise (0–255 intensity units).
    #[serde(default = "d_noise")]
    pub noise_std: f64,
    /// Box-blur radius (px), 0 = none.
    #[serde(default)]
    pub blur_px: u32,
}
fn d_eye() -> [f64; 3] {
    [0.0, -0.06, 0.14]
}
fn d_width() -> u32 {
    640
}
fn d_height() -> u32 {
    480
}
fn d_focal() -> f64 {
    883.0
}
fn d_baseline() -> f64 {
    0.005909
}
fn d_noise() -> f64 {
    2.0
}
impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig { eye_m: d_eye(), target_m: [0.0; 3], width_px: 640, height_px: 480, focal_px: d_focal(), principal_px: None, baseline_m: d_baseline(), noise_std: d_noise(), blur_px: 0 }
    }
}

impl CameraConfig {
    /// The rectified pair's calibration.
    pub fn calibration(&self) -> reel_robot::StereoCalibration {
        let [cx_px, cy_px] = self.principal_px.unwrap_or(if (self.width_px, self.height_px) == (640, 480) {
            [445.061467, 190.240495]
        } else {
            [(self.width_px as f64 - 1.0) / 2.0, (self.height_px as f64 - 1.0) / 2.0]
        });
        reel_robot::StereoCalibration { width_px: self.width_px, height_px: self.height_px, fx_px: self.focal_px, fy_px: self.focal_px, cx_px, cy_px, baseline_m: self.baseline_m }
    }
}

/// One simulated PSM tool tip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Origin of the arm's base frame (world, m).
    pub base_m: [f64; 3],
    /// Rotation of the base frame about world z (rad).
    #[serde(default)]
    pub base_yaw_rad: f64,
    /// Initial tool-tip position (world, m); the gripper starts pointing down.
    pub tip_m: [f64; 3],
    #[serde(default = "d_speed")]
    pub max_speed_m_s: f64,
    #[serde(default = "d_ang_speed")]
    pub max_angular_speed_rad_s: f64,
    /// Farthest reachable tip distance from the base origin (m).
    #[serde(default = "d_reach")]
    pub reach_m: f64,
    /// Hand–eye error: the `camera_T_base` the arm reports is the true one times this pose
    /// (in the base frame), so goals computed in the camera frame land beside their target.
    #[serde(default, skip_serializing_if = "PoseError::is_zero")]
    pub registration_error: PoseError,
    /// Kinematic error: the true tool tip is the pose the arm reports (`measured_cp`) times this
    /// pose (in the tip frame) — joint offsets and cable stretch the encoders do not see.
    #[serde(default, skip_serializing_if = "PoseError::is_zero")]
    pub kinematic_error: PoseError,
}

/// A small rigid error: a translation and a rotation vector.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseError {
    /// Translation (m).
    #[serde(default)]
    pub offset_m: [f64; 3],
    /// Rotation vector (axis × angle, rad).
    #[serde(default)]
    pub rotation_rad: [f64; 3],
}

impl PoseError {
    pub fn is_zero(&self) -> bool {
        self.offset_m == [0.0; 3] && self.rotation_rad == [0.0; 3]
    }

    /// The error as a pose.
    pub fn pose(&self) -> nalgebra::Isometry3<f64> {
        nalgebra::Isometry3::new(nalgebra::Vector3::from(self.offset_m), nalgebra::Vector3::from(self.rotation_rad))
    }
}
fn d_speed() -> f64 {
    0.04
}
fn d_ang_speed() -> f64 {
    1.5
}
fn d_reach() -> f64 {
    0.3
}

/// Both arms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmsConfig {
    pub psm1: ArmConfig,
    pub psm2: ArmConfig,
}
impl Default for ArmsConfig {
    fn default() -> Self {
        ArmsConfig {
            psm1: ArmConfig { base_m: [-0.15, -0.1, 0.2], base_yaw_rad: 0.5, tip_m: [-0.065, -0.05, 0.04], max_speed_m_s: d_speed(), max_angular_speed_rad_s: d_ang_speed(), reach_m: d_reach(), registration_error: PoseError::default(), kinematic_error: PoseError::default() },
            psm2: ArmConfig { base_m: [0.15, -0.1, 0.2], base_yaw_rad: -0.5, tip_m: [0.065, -0.05, 0.04], max_speed_m_s: d_speed(), max_angular_speed_rad_s: d_ang_speed(), reach_m: d_reach(), registration_error: PoseError::default(), kinematic_error: PoseError::default() },
        }
    }
}

/// Jaw geometry and behaviour (both arms).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JawConfig {
    /// Jaw length from the pivot to the tips (m).
    #[serde(default = "d_jaw_len")]
    pub length_m: f64,
    /// Width of a jaw blade across the closing plane (m).
    #[serde(default = "d_jaw_depth")]
    pub depth_m: f64,
    /// Jaw speed (rad/s).
    #[serde(default = "d_jaw_speed")]
    pub speed_rad_s: f64,
    /// Half the thickness of a blade (m).
    #[serde(default = "d_blade")]
    pub blade_half_thickness_m: f64,
    /// Closing torque at the pivot (N·m): the grip force at r from the pivot is torque / r.
    #[serde(default = "d_jaw_torque")]
    pub torque_n_m: f64,
    /// Fault injection: probability that a grasp slips 0.1–1 s after closing, whatever the
    /// grip force (the physics slips a grasp only when the pull exceeds the friction).
    #[serde(default)]
    pub slip_probability: f64,
    /// Initial jaw angle (rad).
    #[serde(default = "d_jaw_open")]
    pub initial_rad: f64,
}
fn d_jaw_len() -> f64 {
    0.009
}
fn d_jaw_depth() -> f64 {
    0.003
}
fn d_jaw_speed() -> f64 {
    1.5
}
fn d_blade() -> f64 {
    0.0004
}
fn d_jaw_torque() -> f64 {
    0.03
}
fn d_jaw_open() -> f64 {
    0.0
}
impl Default for JawConfig {
    fn default() -> Self {
        JawConfig {
            length_m: d_jaw_len(),
            depth_m: d_jaw_depth(),
            speed_rad_s: d_jaw_speed(),
            blade_half_thickness_m: d_blade(),
            torque_n_m: d_jaw_torque(),
            slip_probability: 0.0,
            initial_rad: d_jaw_open(),
        }
    }
}

/// Integrator settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Physics step (s).
    #[serde(default = "d_dt")]
    pub dt_s: f64,
    /// Gauss–Newton iterations of the thread's implicit solve per step.
    #[serde(default = "d_iter")]
    pub iterations: usize,
    /// Simulated time to let the thread settle after loading (s).
    #[serde(default = "d_settle")]
    pub settle_s: f64,
    /// Real-time factor while commands run (1 = real time); absent = as fast as possible.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_scale: Option<f64>,
    /// Default seed (slip draws, noise) when none is given on the command line.
    #[serde(default)]
    pub seed: u64,
    /// Let a thread that has come to rest (nothing held, every particle slower than
    /// 1 mm/s for 0.25 s, no tool near) sleep until a tool comes near or a jaw acts.
    #[serde(default = "d_true")]
    pub sleep: bool,
}
fn d_dt() -> f64 {
    0.004
}
fn d_iter() -> usize {
    2
}
fn d_settle() -> f64 {
    1.0
}
impl Default for SimConfig {
    fn default() -> Self {
        SimConfig { dt_s: d_dt(), iterations: d_iter(), settle_s: d_settle(), time_scale: None, seed: 0, sleep: true }
    }
}

/// Why a scene could not be loaded. Displays as `file:line:col: message`.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("cannot read scene `{path}`: {source}")]
    Read { path: String, #[source] source: std::io::Error },
    #[error("{file}:{line}:{col}: {message}")]
    Invalid { file: String, line: usize, col: usize, message: String },
}

impl SceneError {
    /// (line, col) of an `Invalid` error.
    pub fn position(&self) -> Option<(usize, usize)> {
        match self {
            SceneError::Invalid { line, col, .. } => Some((*line, *col)),
            _ => None,
        }
    }
}

/// Pixels of one camera image: the renderer's buffers grow with them (an 8192 × 8192 camera
/// needed 2.7 GB).
pub const MAX_CAMERA_PIXELS: u64 = 4_194_304;
/// Blur radius in pixels: the blur costs its square per pixel.
pub const MAX_BLUR_PX: u32 = 25;
/// Bumps of the tissue surface: each is evaluated at every height query.
pub const MAX_BUMPS: usize = 1_000;

impl SceneConfig {
    /// Reads and validates a scene file.
    pub fn from_file(path: &Path) -> Result<SceneConfig, SceneError> {
        let src = reel_engine::read::read_text_io(path).map_err(|source| SceneError::Read { path: path.display().to_string(), source })?;
        Self::from_yaml(&src, &path.display().to_string())
    }

    /// Parses and validates scene YAML; `file` names the source in errors.
    pub fn from_yaml(src: &str, file: &str) -> Result<SceneConfig, SceneError> {
        let scene: SceneConfig = serde_yaml_ng::from_str(src).map_err(|e| {
            let (line, col) = e.location().map(|l| (l.line(), l.column())).unwrap_or((1, 1));
            SceneError::Invalid { file: file.to_string(), line, col, message: e.to_string() }
        })?;
        if let Err((path, message)) = scene.validate() {
            let (line, col) = locate(src, &path);
            return Err(SceneError::Invalid { file: file.to_string(), line, col, message: format!("{}: {message}", path.join(".")) });
        }
        Ok(scene)
    }

    /// Writes the scene as YAML (number lists in flow style).
    pub fn to_yaml(&self) -> String {
        crate::yaml_out::to_yaml(self).unwrap_or_else(|_| serde_yaml_ng::to_string(self).unwrap_or_default())
    }

    /// Semantic checks (with the scene limits of docs/limits.md). On failure returns the path
    /// of the offending value and a message.
    pub fn validate(&self) -> Result<(), (Vec<String>, String)> {
        fn p(parts: &[&str]) -> Vec<String> {
            parts.iter().map(|s| s.to_string()).collect()
        }
        let positive = |path: &[&str], v: f64| -> Result<(), (Vec<String>, String)> {
            if v.is_finite() && v > 0.0 { Ok(()) } else { Err((p(path), format!("must be a positive length/quantity, got {v}"))) }
        };
        let t = &self.thread;
        let Some(props) = t.properties() else {
            return Err((p(&["thread", "suture"]), format!("unknown suture `{}` (presets: {})", t.suture, crate::suture::PRESETS.join(", "))));
        };
        positive(&["thread", "length_m"], t.length_m)?;
        positive(&["thread", "segment_length_m"], t.segment_length_m)?;
        for (name, v) in [("diameter_m", props.diameter_m), ("linear_density_kg_m", props.linear_density_kg_m), ("bending_stiffness_n_m2", props.bending_stiffness_n_m2), ("axial_stiffness_n", props.axial_stiffness_n)] {
            positive(&["thread", name], v)?;
        }
        if !(0.0005..=0.005).contains(&t.segment_length_m) {
            return Err((p(&["thread", "segment_length_m"]), format!("must be between 0.0005 and 0.005 m, got {}", t.segment_length_m)));
        }
        if t.length_m / t.segment_length_m > 4000.0 {
            return Err((p(&["thread", "length_m"]), "more than 4000 segments".into()));
        }
        if t.length_m / t.segment_length_m < 3.0 {
            return Err((p(&["thread", "length_m"]), format!("{} m is fewer than 3 segments of {} m", t.length_m, t.segment_length_m)));
        }
        if props.diameter_m > t.segment_length_m {
            return Err((p(&["thread", "diameter_m"]), format!("thread diameter {} m exceeds the segment length", props.diameter_m)));
        }
        for (name, v) in [("tissue_friction", props.tissue_friction), ("self_friction", props.self_friction), ("jaw_friction", props.jaw_friction), ("damping_per_s", t.damping_per_s)] {
            if !v.is_finite() || v < 0.0 {
                return Err((p(&["thread", name]), format!("must be non-negative, got {v}")));
            }
        }
        if !(t.memory.is_finite() && (0.0..=1.0).contains(&t.memory)) {
            return Err((p(&["thread", "memory"]), format!("must be within [0, 1], got {}", t.memory)));
        }
        if t.path_m.len() < 2 {
            return Err((p(&["thread", "path_m"]), "needs at least two points".into()));
        }
        let tissue = &self.tissue;
        positive(&["tissue", "cell_m"], tissue.cell_m)?;
        positive(&["tissue", "size_m", "0"], tissue.size_m[0])?;
        positive(&["tissue", "size_m", "1"], tissue.size_m[1])?;
        if tissue.size_m[0] / tissue.cell_m > 2000.0 || tissue.size_m[1] / tissue.cell_m > 2000.0 {
            return Err((p(&["tissue", "cell_m"]), "more than 2000 cells per side".into()));
        }
        if tissue.bumps.len() > MAX_BUMPS {
            return Err((p(&["tissue", "bumps"]), format!("{} bumps, more than the limit of {MAX_BUMPS} (see docs/limits.md)", tissue.bumps.len())));
        }
        for (i, b) in tissue.bumps.iter().enumerate() {
            positive(&["tissue", "bumps", &i.to_string(), "radius_m"], b.radius_m)?;
        }
        let hf = HeightField::from_config(tissue);
        for (i, q) in t.path_m.iter().enumerate() {
            let path = ["thread", "path_m", &i.to_string()];
            if !q.iter().all(|v| v.is_finite()) {
                return Err((p(&path), "non-finite coordinate".into()));
            }
            if !hf.contains(q[0], q[1]) {
                return Err((p(&path), format!("point ({:.4}, {:.4}) is outside the tissue extent", q[0], q[1])));
            }
            let h = hf.height(q[0], q[1]);
            if q[2] < h + 0.5 * t.radius_m() {
                let what = if i == 0 { "the thread starts inside the tissue" } else { "the thread passes inside the tissue" };
                return Err((p(&path), format!("{what}: z = {:.5} m but the tissue surface is at {:.5} m", q[2], h)));
            }
        }
        let n = &self.needle;
        positive(&["needle", "arc_length_m"], n.arc_length_m)?;
        positive(&["needle", "wire_radius_m"], n.wire_radius_m)?;
        positive(&["needle", "mass_kg"], n.mass_kg)?;
        if !(3..=64).contains(&n.samples) {
            return Err((p(&["needle", "samples"]), format!("must be between 3 and 64, got {}", n.samples)));
        }
        if !(n.tissue_friction.is_finite() && n.tissue_friction >= 0.0) {
            return Err((p(&["needle", "tissue_friction"]), format!("must be non-negative, got {}", n.tissue_friction)));
        }
        for (i, pr) in self.props.iter().enumerate() {
            positive(&["props", &i.to_string(), "radius_m"], pr.radius_m)?;
            // A thread point inside the rod is pushed out at once: metres of thread from nothing.
            let (a, b) = (nalgebra::Vector3::from(pr.from_m), nalgebra::Vector3::from(pr.to_m));
            for (k, q) in t.path_m.iter().enumerate() {
                let q = nalgebra::Vector3::from(*q);
                let ab = b - a;
                let s = if ab.norm_squared() > 0.0 { ((q - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
                let d = (q - (a + ab * s)).norm();
                if d < pr.radius_m {
                    let msg = format!("point {k} of the thread is inside prop {i} ({d:.4} m from its axis, radius {} m)", pr.radius_m);
                    return Err((p(&["thread", "path_m", &k.to_string()]), msg));
                }
            }
        }
        for (i, g) in self.gauze.iter().enumerate() {
            positive(&["gauze", &i.to_string(), "size_m", "0"], g.size_m[0])?;
            positive(&["gauze", &i.to_string(), "size_m", "1"], g.size_m[1])?;
            for k in 0..2 {
                if g.size_m[k] > tissue.size_m[k] {
                    let msg = format!("{} m, larger than the tissue ({} m; see docs/limits.md)", g.size_m[k], tissue.size_m[k]);
                    return Err((p(&["gauze", &i.to_string(), "size_m", &k.to_string()]), msg));
                }
            }
            if !g.lift_m.is_finite() || g.lift_m < 0.0 {
                return Err((p(&["gauze", &i.to_string(), "lift_m"]), format!("must be non-negative, got {}", g.lift_m)));
            }
        }
        let c = &self.camera;
        positive(&["camera", "focal_px"], c.focal_px)?;
        positive(&["camera", "baseline_m"], c.baseline_m)?;
        if c.width_px == 0 || c.height_px == 0 || c.width_px > 8192 || c.height_px > 8192 {
            return Err((p(&["camera", "width_px"]), "image size must be between 1 and 8192 px".into()));
        }
        if u64::from(c.width_px) * u64::from(c.height_px) > MAX_CAMERA_PIXELS {
            let msg = format!("{} × {} px is more than the limit of {MAX_CAMERA_PIXELS} pixels per image (see docs/limits.md)", c.width_px, c.height_px);
            return Err((p(&["camera", "width_px"]), msg));
        }
        if c.blur_px > MAX_BLUR_PX {
            return Err((p(&["camera", "blur_px"]), format!("must be at most {MAX_BLUR_PX} px (its cost grows with its square; see docs/limits.md), got {}", c.blur_px)));
        }
        if !(c.noise_std.is_finite() && c.noise_std >= 0.0) {
            return Err((p(&["camera", "noise_std"]), "must be non-negative".into()));
        }
        if c.eye_m[2] <= hf.height(c.eye_m[0], c.eye_m[1]) {
            let msg = format!("the camera is below the tissue surface (eye z = {} m, surface at {:.4} m)", c.eye_m[2], hf.height(c.eye_m[0], c.eye_m[1]));
            return Err((p(&["camera", "eye_m"]), msg));
        }
        if reel_geometry::frames::look_at_camera(c.eye_m.into(), c.target_m.into(), nalgebra::Vector3::y()).is_none() {
            return Err((p(&["camera", "target_m"]), "camera eye and target coincide or look along world y".into()));
        }
        for (name, a) in [("psm1", &self.arms.psm1), ("psm2", &self.arms.psm2)] {
            positive(&["arms", name, "max_speed_m_s"], a.max_speed_m_s)?;
            positive(&["arms", name, "max_angular_speed_rad_s"], a.max_angular_speed_rad_s)?;
            positive(&["arms", name, "reach_m"], a.reach_m)?;
            for (field, e) in [("registration_error", &a.registration_error), ("kinematic_error", &a.kinematic_error)] {
                let offset = nalgebra::Vector3::from(e.offset_m);
                let rotation = nalgebra::Vector3::from(e.rotation_rad);
                if !(offset.iter().chain(rotation.iter()).all(|v| v.is_finite())) || offset.norm() > 0.05 {
                    return Err((p(&["arms", name, field, "offset_m"]), format!("must be finite and at most 0.05 m long, got {:?}", e.offset_m)));
                }
                if rotation.norm() > 0.5 {
                    return Err((p(&["arms", name, field, "rotation_rad"]), format!("must be at most 0.5 rad, got {:?}", e.rotation_rad)));
                }
            }
        }
        let j = &self.jaw;
        positive(&["jaw", "length_m"], j.length_m)?;
        positive(&["jaw", "depth_m"], j.depth_m)?;
        positive(&["jaw", "speed_rad_s"], j.speed_rad_s)?;
        positive(&["jaw", "blade_half_thickness_m"], j.blade_half_thickness_m)?;
        positive(&["jaw", "torque_n_m"], j.torque_n_m)?;
        if !(0.0..=1.0).contains(&j.slip_probability) {
            return Err((p(&["jaw", "slip_probability"]), format!("must be within [0, 1], got {}", j.slip_probability)));
        }
        let s = &self.sim;
        positive(&["sim", "dt_s"], s.dt_s)?;
        if s.dt_s > 0.01 {
            return Err((p(&["sim", "dt_s"]), format!("at most 0.01 s for a stable thread, got {}", s.dt_s)));
        }
        if s.iterations == 0 || s.iterations > 20 {
            return Err((p(&["sim", "iterations"]), "must be between 1 and 20".into()));
        }
        if !(s.settle_s.is_finite() && (0.0..=60.0).contains(&s.settle_s)) {
            return Err((p(&["sim", "settle_s"]), "must be within [0, 60] s".into()));
        }
        if let Some(ts) = s.time_scale {
            reel_engine::limits::check_range("time_scale", ts, &reel_engine::limits::TIME_SCALE, " (times real time, see docs/limits.md)")
                .map_err(|m| (p(&["sim", "time_scale"]), m))?;
        }
        if let Some(sf) = &self.safety {
            sf.validate().map_err(|m| (p(&["safety"]), m))?;
        }
        Ok(())
    }
}

/// Line and column of the value at `path` (falls back to the deepest existing parent).
fn locate(src: &str, path: &[String]) -> (usize, usize) {
    let Ok(root) = reel_engine::yaml::parse(src) else { return (1, 1) };
    for n in (0..=path.len()).rev() {
        if let Some(node) = root.at_path(&path[..n]) {
            return (node.span.line as usize, node.span.col as usize);
        }
    }
    (1, 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const OK: &str = "thread:\n  length_m: 0.1\n  path_m:\n    - [0.0, 0.0, 0.0005]\n    - [0.1, 0.0, 0.0005]\n";

    #[test]
    fn minimal_scene_loads() {
        let s = SceneConfig::from_yaml(OK, "ok.yaml").unwrap();
        assert_eq!(s.thread.length_m, 0.1);
        assert_eq!(s.camera.width_px, 640);
    }

    #[test]
    fn invalid_scenes_point_at_the_value() {
        // (source, expected line, expected col, text in message)
        let cases: Vec<(String, usize, usize, &str)> = vec![
            (OK.replace("length_m: 0.1", "length_m: -0.1"), 2, 13, "thread.length_m"),
            (OK.replace("[0.0, 0.0, 0.0005]", "[0.0, 0.0, -0.002]"), 4, 7, "starts inside the tissue"),
            (OK.replace("  length_m: 0.1\n", "  length_m: 0.1\n  lenght_m: 2\n"), 3, 3, "unknown field `lenght_m`"),
            (format!("{OK}jaw:\n  slip_probability: 1.5\n"), 7, 21, "slip_probability"),
            (format!("{OK}gauze:\n  - center_m: [0, 0]\n    size_m: [0.02, -0.01]\n"), 8, 20, "gauze.0.size_m.1"),
            // Unaffordable sizes and costs (docs/limits.md).
            (format!("{OK}camera:\n  width_px: 8192\n  height_px: 8192\n"), 7, 13, "8192 × 8192 px is more than the limit"),
            (format!("{OK}camera:\n  blur_px: 500\n"), 7, 12, "must be at most 25 px"),
            (format!("{OK}gauze:\n  - center_m: [0, 0]\n    size_m: [10, 0.01]\n"), 8, 14, "larger than the tissue"),
            (format!("{OK}tissue:\n  bumps:\n{}", "    - {center_m: [0, 0], height_m: 0.001, radius_m: 0.01}\n".repeat(MAX_BUMPS + 1)), 8, 5, "1001 bumps, more than the limit"),
            (format!("{OK}sim:\n  time_scale: 1e-300\n"), 7, 15, "time_scale must be between 0.001 and 1000000"),
            (format!("{OK}camera:\n  eye_m: [0, 0, -0.1]\n"), 7, 10, "the camera is below the tissue surface"),
            (format!("{OK}props:\n  - {{from_m: [-0.01, 0, 0], to_m: [0.01, 0, 0], radius_m: 0.005}}\n"), 4, 7, "point 0 of the thread is inside prop 0"),
        ];
        for (src, line, col, text) in cases {
            let err = SceneConfig::from_yaml(&src, "s.yaml").unwrap_err();
            let msg = err.to_string();
            assert!(msg.contains(text), "{msg}");
            assert!(msg.starts_with(&format!("s.yaml:{line}:{col}:")), "expected s.yaml:{line}:{col}, got {msg}");
            assert_eq!(err.position(), Some((line, col)));
        }
    }

    #[test]
    fn round_trips_through_yaml() {
        let s = SceneConfig::from_yaml(OK, "ok.yaml").unwrap();
        let back = SceneConfig::from_yaml(&s.to_yaml(), "back.yaml").unwrap();
        assert_eq!(s, back);
    }
}
