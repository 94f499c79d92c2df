//! Ground truth of the simulated scene for tests and evaluation: the thread centreline, the
//! needle pose, which thread segments are visible in each image, the arms, and the events.
//! Poses are given in the left camera frame (and the centreline also in the world frame).

use nalgebra::{Point3, Vector3};
use serde::Serialize;

use reel_geometry::frames::Pose;
use reel_robot::interface::StereoCalibration;
use crate::render::{ID_THREAD, View};
use crate::world::{SimEvent, World};

/// A pose as translation + unit quaternion (x, y, z, w).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseJson {
    pub translation_m: [f64; 3],
    pub quaternion_xyzw: [f64; 4],
}

impl From<&Pose> for PoseJson {
    fn from(p: &Pose) -> Self {
        let t = p.translation.vector;
        let q = p.rotation.coords;
        PoseJson { translation_m: [t.x, t.y, t.z], quaternion_xyzw: [q.x, q.y, q.z, q.w] }
    }
}

/// The needle's ground truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NeedleTruth {
    /// `camera_T_needle`: origin at the circle centre, arc in the local xy plane from +x
    /// (swage, attached to the thread) to −x (tip).
    pub pose_camera: PoseJson,
    pub swage_camera_m: [f64; 3],
    pub tip_camera_m: [f64; 3],
    pub radius_m: f64,
    /// Tangential slip of the needle over the tissue since the scene was loaded (m): its
    /// points in contact, averaged over them each step, summed over time.
    pub drag_m: f64,
    pub touching_tissue: bool,
    /// The arm whose jaw holds the needle, if any.
    pub held_by: Option<String>,
}

/// One arm's ground truth.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmTruth {
    pub name: String,
    pub tip_camera: PoseJson,
    pub jaw_rad: f64,
    pub held_particles: Vec<usize>,
    pub busy: bool,
}

/// Everything a test or an evaluation may compare against.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroundTruth {
    pub scene: String,
    pub time_s: f64,
    pub calibration: StereoCalibration,
    /// `camera_T_world`.
    pub camera_t_world: PoseJson,
    pub thread_radius_m: f64,
    pub thread_length_m: f64,
    pub thread_rest_length_m: f64,
    /// Centreline from the needle to the tail (left camera frame).
    pub centerline_camera_m: Vec<[f64; 3]>,
    pub centerline_world_m: Vec<[f64; 3]>,
    /// Per thread segment: owns at least one pixel of the left / right image.
    pub visible_left: Vec<bool>,
    pub visible_right: Vec<bool>,
    /// Length of the thread visible in the left image (m).
    pub visible_length_left_m: f64,
    /// Largest height of the centreline above the tissue directly below it (m).
    pub max_elevation_m: f64,
    pub needle: NeedleTruth,
    /// Tissue normal at the camera target, in the camera frame (pointing out of the tissue).
    pub tissue_normal_camera: [f64; 3],
    pub arms: Vec<ArmTruth>,
    pub events: Vec<SimEvent>,
}

fn arr(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Which thread segments own pixels of a view.
pub fn visible_segments(view: &View, segments: usize) -> Vec<bool> {
    let mut vis = vec![false; segments];
    for &id in &view.id {
        if id >= ID_THREAD {
            let k = (id - ID_THREAD) as usize;
            if k < segments {
                vis[k] = true;
            }
        }
    }
    vis
}

impl GroundTruth {
    /// Ground truth of a world; visibility from rendered views when given.
    pub fn of(world: &World, views: Option<(&View, &View)>) -> GroundTruth {
        let c_t_w = world.world_t_camera.inverse();
        let to_c = |p: &Vector3<f64>| arr((c_t_w * Point3::from(*p)).coords);
        let thread = &world.thread;
        let x = thread.centerline();
        let nseg = thread.segment_count();
        let (visible_left, visible_right) = match views {
            Some((l, r)) => (visible_segments(l, nseg), visible_segments(r, nseg)),
            None => (vec![false; nseg], vec![false; nseg]),
        };
        let visible_length_left_m = (0..nseg).filter(|&k| visible_left[k]).map(|k| (x[k + 1] - x[k]).norm()).sum();
        let n = &world.needle;
        let needle_pose = c_t_w * n.pose;
        let target = world.scene.camera.target_m;
        let (_, nrm) = world.env.tissue.height_normal(target[0], target[1]);
        GroundTruth {
            scene: world.scene.name.clone(),
            time_s: world.time_s,
            calibration: world.calibration,
            camera_t_world: (&c_t_w).into(),
            thread_radius_m: thread.radius_m,
            thread_length_m: thread.length(),
            thread_rest_length_m: thread.rest_length(),
            centerline_camera_m: x.iter().map(to_c).collect(),
            centerline_world_m: x.iter().map(|p| arr(*p)).collect(),
            visible_left,
            visible_right,
            visible_length_left_m,
            max_elevation_m: x.iter().map(|p| p.z - world.env.tissue.height(p.x, p.y)).fold(f64::NEG_INFINITY, f64::max),
            needle: NeedleTruth {
                pose_camera: (&needle_pose).into(),
                swage_camera_m: to_c(&n.swage()),
                tip_camera_m: to_c(&n.tip()),
                radius_m: n.radius_m,
                drag_m: world.needle_drag_m,
                touching_tissue: n.in_contact,
                held_by: n.held.map(|(a, _)| world.arms[a].id.name().to_string()),
            },
            tissue_normal_camera: arr(c_t_w.rotation * nrm),
            arms: world
                .arms
                .iter()
                .enumerate()
                .map(|(k, a)| ArmTruth {
                    name: a.id.name().to_string(),
                    tip_camera: (&(c_t_w * a.tip)).into(),
                    jaw_rad: a.jaw_rad,
                    held_particles: world.held_particles(k),
                    busy: a.state.is_busy,
                })
                .collect(),
            events: world.events.clone(),
        }
    }
}
