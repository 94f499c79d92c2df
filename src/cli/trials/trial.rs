//! One trial: generate the scene of a setup and seed, run the tree on the simulated dVRK, and
//! score what happened from the simulator's ground truth — never from what the tree believes.
//!
//! - grasp success: a one-strand capture, without a tissue pinch, that holds the thread point
//!   nearest the grasp point the tree chose (its blackboard `grasp` pose, against the thread as
//!   it lay before the tree ran), or any one-strand capture when the tree writes no such pose;
//! - pickup success (the paper's): at the end a jaw holds the thread and a gripper is within
//!   10 mm of the needle;
//! - tissue pinches, needle drag (mm), attempts (the blackboard `attempt`), the failure reason
//!   (the last failing node's note and code), simulated and wall time.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use nalgebra::Vector3;
use reel_engine::{BuildOptions, Library, Observer, RunOptions, Status, Transition, Value};
use reel_robot::SafeRobot;
use reel_sim::generate::{Setup, generate};
use reel_sim::{EventKind, SimRobot};
use reel_skills::nodes::SkillContext;
use serde::{Deserialize, Serialize};

/// A gripper this close to the needle counts as reaching it (the paper's pickup criterion).
pub const PICKUP_DISTANCE_M: f64 = 0.010;

/// What one trial asks for.
#[derive(Debug, Clone)]
pub struct TrialSpec {
    pub tree: PathBuf,
    /// The tree loaded once, with its `--set` and ablation inputs, shared by the trials.
    pub library: Arc<Library>,
    pub setup: Setup,
    pub seed: u64,
    /// The name in the tables: the tree's, with its ablation (`needle_pickup -reliability`).
    pub label: String,
}

/// The outcome of one trial, one JSON line of `trials.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    pub tree: String,
    pub setup: String,
    pub seed: u64,
    /// The tree's final status: `success` or `failure`.
    pub status: String,
    pub grasp_success: bool,
    pub pickup_success: bool,
    pub tissue_pinches: usize,
    pub two_strand_captures: usize,
    pub empty_closes: usize,
    pub slips: usize,
    /// Tool–tissue contact episodes deeper than 1 mm (a tool pressing into the tissue).
    #[serde(default)]
    pub tool_tissue_contacts: usize,
    /// A jaw holds the needle at the end (the grasp_needle extension).
    #[serde(default)]
    pub needle_in_jaw: bool,
    /// Where the jaw holding the needle at the end closed on it: its arc length from the swage
    /// (mm); a grip for a throw is on the needle's body, a third to a half of the arc.
    #[serde(default)]
    pub needle_grasp_arc_mm: Option<f64>,
    /// The needle's arc length (mm), for the grip's place as a fraction of it.
    #[serde(default)]
    pub needle_arc_mm: Option<f64>,
    pub needle_drag_mm: f64,
    /// The closest gripper's distance to the needle at the end (mm).
    pub needle_distance_mm: f64,
    pub attempts: Option<i64>,
    /// Why the run failed (none when the tree succeeded): the reason code and message of the
    /// last failure that carried a code, what a `failure_reason` around the whole tree would
    /// write. In a recovery tree the earlier failures were answered (an empty grasp retried
    /// elsewhere, no candidate by the depth bound grasped under the thread).
    pub reason_code: Option<String>,
    pub reason: Option<String>,
    /// The first failing node's message: what went wrong first, often recovered from.
    #[serde(default)]
    pub first_reason: Option<String>,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
}

/// Failures with notes, in order: (code, "path: note").
type FailureLog = Arc<Mutex<Vec<(Option<String>, String)>>>;

/// Collects the failures that carry a note (the leaves that failed, not the controls above).
struct Failures(FailureLog);

impl Observer for Failures {
    fn on_transition(&mut self, t: &Transition<'_>) {
        if t.to == Status::Failure
            && let Some(note) = t.note.filter(|n| !n.is_empty())
        {
            self.0.lock().unwrap_or_else(|e| e.into_inner()).push((t.code.map(str::to_string), format!("{}: {note}", t.node.path)));
        }
    }
}

/// The value of the blackboard key `name` (in any subtree's scope: the last one written).
fn find_value(snapshot: &[(String, Value)], name: &str) -> Option<Value> {
    snapshot.iter().rev().find(|(k, _)| k == name || k.ends_with(&format!(":{name}"))).map(|(_, v)| v.clone())
}

/// Runs one trial. Errors are the trial's own failures to start (a scene the generator cannot
/// make, a tree that does not build); a tree that fails is a scored trial, not an error.
pub fn run_trial(spec: &TrialSpec, perception: &reel_perception::ReconstructConfig) -> Result<TrialRecord, String> {
    let wall = Instant::now();
    let scene = generate(spec.setup, spec.seed).map_err(|e| e.to_string())?;
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().map_err(|e| format!("cannot start the async runtime: {e}"))?;
    let _in_runtime = rt.enter();
    let sim = SimRobot::from_scene(scene, spec.seed);
    sim.set_time_scale(None);
    let ctx = SkillContext::new(SafeRobot::new(Arc::new(sim.clone()))).with_perception(perception.clone());
    let (mut tree, _warnings) = reel_engine::build(&spec.library, &super::super::registry_with(ctx), &BuildOptions::default()).map_err(|e| format!("{}: {e}", spec.tree.display()))?;
    // The thread as it lies before the tree touches it (camera frame), to find the point the
    // tree's grasp pose aims at; read from the world directly (a render would draw camera
    // noise from the trial's random stream).
    let initial: Vec<Vector3<f64>> = sim
        .with_world(|w| {
            let c_t_w = w.world_t_camera.inverse();
            w.thread.centerline().iter().map(|p| (c_t_w * nalgebra::Point3::from(*p)).coords).collect()
        })
        .map_err(|e| format!("the simulated world: {e}"))?;
    let failures: FailureLog = Arc::new(Mutex::new(Vec::new()));
    tree.add_observer(Box::new(Failures(failures.clone())));
    let outcome = rt.block_on(tree.run_with(RunOptions::default(), std::future::pending::<()>())).map_err(|e| format!("tree `{}` stopped: {e}", tree.name()))?;
    let truth = sim.ground_truth().map_err(|e| format!("ground truth: {e}"))?;
    let snapshot = tree.blackboard().snapshot();

    let chosen = match find_value(&snapshot, "grasp") {
        Some(Value::Pose(p)) => {
            let g = Vector3::from(p.xyz_m);
            (0..initial.len()).min_by(|&a, &b| (initial[a] - g).norm().total_cmp(&(initial[b] - g).norm()))
        }
        _ => None,
    };
    let (mut pinches, mut two_strands, mut empty, mut slips, mut tool_tissue, mut grasp_success) = (0, 0, 0, 0, 0, false);
    let mut needle_grasps: Vec<(String, f64)> = Vec::new();
    for e in &truth.events {
        match &e.kind {
            EventKind::Capture { particles, strands, .. } => {
                // the chosen point within the jaw: the particle nearest it, or its neighbour at
                // the jaw's edge, is among those caught
                if *strands == 1 && chosen.is_none_or(|c| particles.iter().any(|&p| p.abs_diff(c) <= 1)) {
                    grasp_success = true;
                }
                if *strands > 1 {
                    two_strands += 1;
                }
            }
            EventKind::Pinch { .. } => pinches += 1,
            EventKind::EmptyClose { .. } => empty += 1,
            EventKind::Slip { .. } => slips += 1,
            EventKind::ToolTissue { .. } => tool_tissue += 1,
            EventKind::NeedleGrasp { arc_from_swage_m } => needle_grasps.push((e.arm.name().to_string(), *arc_from_swage_m)),
            EventKind::Release { .. } | EventKind::ToolProp { .. } | EventKind::ToolCollision { .. } => {}
        }
    }
    // A grasp that pinched tissue is a failure, never a success.
    grasp_success &= pinches == 0;
    // the needle: points along its whole arc (a jaw holding it on its body is at the needle,
    // though 16 mm from either end of a half circle)
    let needle = needle_arc_points(&truth.needle);
    let needle_distance_m = truth
        .arms
        .iter()
        .map(|a| {
            let tip = Vector3::from(a.tip_camera.translation_m);
            needle.iter().map(|n| (tip - n).norm()).fold(f64::INFINITY, f64::min)
        })
        .fold(f64::INFINITY, f64::min);
    // a jaw holds the thread, or the needle it hangs from (a handoff that closes on the needle's
    // wire picks up the thread with it)
    let holding = truth.arms.iter().any(|a| !a.held_particles.is_empty()) || truth.needle.held_by.is_some();
    let pickup_success = holding && needle_distance_m <= PICKUP_DISTANCE_M && pinches == 0;
    let attempts = match find_value(&snapshot, "attempt") {
        Some(Value::Int(i)) => Some(i),
        _ => None,
    };
    let failures = failures.lock().unwrap_or_else(|e| e.into_inner()).clone();
    let ended = failures.iter().rev().find(|(code, _)| code.is_some()).or(failures.last());
    let (reason_code, reason, first_reason) = match (outcome.status, ended, failures.first()) {
        (Status::Success, _, _) | (_, None, _) | (_, _, None) => (None, None, None),
        (_, Some((code, message)), Some((_, first))) => (code.clone(), Some(message.clone()), Some(first.clone())),
    };
    Ok(TrialRecord {
        tree: spec.label.clone(),
        setup: spec.setup.to_string(),
        seed: spec.seed,
        status: if outcome.status == Status::Success { "success".into() } else { "failure".into() },
        grasp_success,
        pickup_success,
        tissue_pinches: pinches,
        two_strand_captures: two_strands,
        empty_closes: empty,
        slips,
        tool_tissue_contacts: tool_tissue,
        needle_in_jaw: truth.needle.held_by.is_some(),
        // the holder's last grasp of the needle (the needle is held from its grasp on)
        needle_grasp_arc_mm: truth.needle.held_by.as_ref().and_then(|arm| needle_grasps.iter().rev().find(|(a, _)| a == arm)).map(|(_, arc)| arc * 1e3),
        needle_arc_mm: Some(std::f64::consts::PI * truth.needle.radius_m * 1e3),
        needle_drag_mm: truth.needle.drag_m * 1e3,
        needle_distance_mm: needle_distance_m * 1e3,
        attempts,
        reason_code,
        reason,
        first_reason,
        sim_time_s: truth.time_s,
        wall_time_s: wall.elapsed().as_secs_f64(),
    })
}

/// Points along the needle's arc (camera frame, m): the simulator's half circle from the swage
/// (local +x) through +y to the tip (−x), every 1/32 of it.
fn needle_arc_points(n: &reel_sim::ground_truth::NeedleTruth) -> Vec<Vector3<f64>> {
    let [qx, qy, qz, qw] = n.pose_camera.quaternion_xyzw;
    let rot = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qw, qx, qy, qz));
    let centre = Vector3::from(n.pose_camera.translation_m);
    (0..=32).map(|k| std::f64::consts::PI * k as f64 / 32.0).map(|t| centre + rot * (n.radius_m * Vector3::new(t.cos(), t.sin(), 0.0))).collect()
}

/// A tree's name in tables: its file name without the extension.
pub fn tree_name(path: &Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_needle_s_arc_runs_from_the_swage_to_the_tip() {
        // a half circle of radius 10 mm, its centre 100 mm ahead, turned a quarter about z
        let q = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let n = reel_sim::ground_truth::NeedleTruth {
            pose_camera: (&nalgebra::Isometry3::from_parts(nalgebra::Translation3::new(0.0, 0.0, 0.1), q)).into(),
            swage_camera_m: [0.0, 0.01, 0.1],
            tip_camera_m: [0.0, -0.01, 0.1],
            radius_m: 0.01,
            drag_m: 0.0,
            touching_tissue: false,
            held_by: None,
        };
        let pts = needle_arc_points(&n);
        assert!((pts[0] - Vector3::from(n.swage_camera_m)).norm() < 1e-12);
        assert!((pts[32] - Vector3::from(n.tip_camera_m)).norm() < 1e-12);
        // half-way: local +y turned to −x
        assert!((pts[16] - Vector3::new(-0.01, 0.0, 0.1)).norm() < 1e-12, "{:?}", pts[16]);
    }
}
