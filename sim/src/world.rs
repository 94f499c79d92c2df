//! The simulated world: tissue, thread + needle, two arms with jaws, the clock, the seeded
//! random source, and the event log (captures, pinches, slips, releases). One
//! [`World::step`] advances everything by one physics step; nothing here is async.

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use reel_geometry::frames::{Pose, look_at_camera};
use reel_robot::interface::{ArmId, StereoCalibration};
use reel_robot::safety_filter::{PlaneConfig, SafetyConfig};
use crate::arm::SimArm;
use crate::rope::{Environment, Rope};
use crate::scene::SceneConfig;
use crate::tissue::HeightField;

/// Something that happened in the simulation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimEvent {
    pub t_s: f64,
    pub arm: ArmId,
    pub kind: EventKind,
}

/// The kinds of [`SimEvent`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum EventKind {
    /// The jaw closed on thread: which particles, in how many separate strands.
    Capture { particles: Vec<usize>, strands: usize },
    /// The jaw closed with tissue inside its volume.
    Pinch { depth_m: f64, point_m: [f64; 3] },
    /// The jaw opened and let go of the thread.
    Release { particles: usize },
    /// The grasp slipped.
    Slip { particles: usize },
    /// The jaw closed on nothing.
    EmptyClose,
}

/// The whole simulated state.
#[derive(Debug, Clone)]
pub struct World {
    pub scene: SceneConfig,
    pub env: Environment,
    pub rope: Rope,
    pub arms: [SimArm; 2],
    pub time_s: f64,
    pub events: Vec<SimEvent>,
    /// Needle displacement accumulated while touching the tissue (m).
    pub needle_drag_m: f64,
    pub world_t_camera: Pose,
    pub calibration: StereoCalibration,
    rng: ChaCha8Rng,
    /// How long the thread has been at rest (s).
    rest_s: f64,
    /// The thread is asleep (not integrated) until woken.
    pub asleep: bool,
}

/// Groups sorted particle indices into strands (runs with gaps ≤ `max_gap`).
pub fn count_strands(sorted: &[usize], max_gap: usize) -> usize {
    if sorted.is_empty() {
        return 0;
    }
    1 + sorted.windows(2).filter(|w| w[1] - w[0] > max_gap).count()
}

impl World {
    /// Builds the world of a (validated) scene; `seed` drives every random draw.
    pub fn new(scene: SceneConfig, seed: u64) -> World {
        let tissue = HeightField::from_config(&scene.tissue);
        let env = Environment { tissue, tissue_friction: scene.tissue.friction, props: scene.props.clone() };
        let rope = Rope::new(&scene.thread, &scene.needle, &env);
        let arms = [
            SimArm::new(ArmId::Psm1, scene.arms.psm1.clone(), scene.jaw.clone()),
            SimArm::new(ArmId::Psm2, scene.arms.psm2.clone(), scene.jaw.clone()),
        ];
        let c = &scene.camera;
        let world_t_camera = look_at_camera(Point3::from(c.eye_m), Point3::from(c.target_m), Vector3::y()).unwrap_or_else(Pose::identity);
        let calibration = StereoCalibration {
            width_px: c.width_px,
            height_px: c.height_px,
            fx_px: c.focal_px,
            fy_px: c.focal_px,
            cx_px: (c.width_px as f64 - 1.0) / 2.0,
            cy_px: (c.height_px as f64 - 1.0) / 2.0,
            baseline_m: c.baseline_m,
        };
        World { scene, env, rope, arms, time_s: 0.0, events: Vec::new(), needle_drag_m: 0.0, world_t_camera, calibration, rng: ChaCha8Rng::seed_from_u64(seed), rest_s: 0.0, asleep: false }
    }

    /// `camera_T_base` of an arm.
    pub fn camera_t_base(&self, id: ArmId) -> Pose {
        self.world_t_camera.inverse() * self.arms[id as usize].world_t_base
    }

    /// Runs the physics for `duration_s` (e.g. to settle after loading).
    pub fn run_for(&mut self, duration_s: f64) {
        let dt = self.scene.sim.dt_s;
        let n = (duration_s / dt).round() as usize;
        for _ in 0..n {
            self.step();
        }
    }

    /// One physics step of `sim.dt_s`.
    pub fn step(&mut self) {
        let dt = self.scene.sim.dt_s;
        for a in 0..2 {
            self.step_arm(a, dt);
        }
        let held = self.arms.iter().any(|a| !a.captured.is_empty());
        if held {
            self.asleep = false;
        }
        if !self.asleep {
            let com_before = self.needle_com();
            self.rope.step(&self.env, dt, self.scene.sim.iterations);
            if self.rope.needle_in_contact {
                self.needle_drag_m += (self.needle_com() - com_before).norm();
            }
            if !held && self.scene.sim.sleep && self.rope.max_speed() < 1e-3 {
                self.rest_s += dt;
                if self.rest_s >= 0.25 {
                    self.asleep = true;
                    self.rope.v.iter_mut().for_each(|v| *v = Vector3::zeros());
                }
            } else {
                self.rest_s = 0.0;
            }
        }
        self.time_s += dt;
    }

    /// Wakes the thread (after changing the world from outside).
    pub fn wake(&mut self) {
        self.asleep = false;
        self.rest_s = 0.0;
    }

    /// Centre of mass of the needle (world).
    pub fn needle_com(&self) -> Vector3<f64> {
        let n = &self.rope.needle;
        let total: f64 = n.mass.iter().sum();
        n.idx.iter().zip(&n.mass).map(|(&i, m)| self.rope.x[i] * *m).sum::<Vector3<f64>>() / total
    }

    fn step_arm(&mut self, a: usize, dt: f64) {
        let before = self.arms[a].jaw_rad;
        self.arms[a].advance(dt);
        let after = self.arms[a].jaw_rad;
        let id = self.arms[a].id;
        // Closing past the contact angle: capture what is between the blades.
        let contact = self.arms[a].contact_angle(self.rope.thread_radius);
        if before > contact && after <= contact && self.arms[a].captured.is_empty() {
            self.close_jaw(a);
        }
        // Opening (a jaw command above the holding angle) releases.
        let opening = self.arms[a].stop_rad.is_some_and(|s| self.arms[a].jaw_target_rad > s + 1e-6);
        if opening && after > before && !self.arms[a].captured.is_empty() {
            let n = self.release(a);
            self.events.push(SimEvent { t_s: self.time_s, arm: id, kind: EventKind::Release { particles: n } });
        }
        if let Some(t) = self.arms[a].slip_at_s
            && self.time_s >= t
        {
            let n = self.release(a);
            self.events.push(SimEvent { t_s: self.time_s, arm: id, kind: EventKind::Slip { particles: n } });
        }
        // Held particles follow the jaw.
        let tip = self.arms[a].tip;
        for &(i, local) in &self.arms[a].captured {
            self.rope.x[i] = (tip * Point3::from(local)).coords;
        }
    }

    fn release(&mut self, a: usize) -> usize {
        self.wake();
        let arm = &mut self.arms[a];
        let n = arm.captured.len();
        for (i, _) in arm.captured.drain(..) {
            self.rope.set_held(i, false);
        }
        arm.stop_rad = None;
        arm.slip_at_s = None;
        n
    }

    fn close_jaw(&mut self, a: usize) {
        let arm = &self.arms[a];
        let id = arm.id;
        let opening = arm.closing_from_rad.unwrap_or(arm.jaw_rad).max(arm.jaw_rad);
        let inv = arm.tip.inverse();
        let margin = self.rope.thread_radius;
        // Pinch: tissue inside the swept jaw volume.
        let mut deepest: Option<(f64, Vector3<f64>)> = None;
        for s in arm.jaw_volume_samples(opening) {
            let p = (arm.tip * Point3::from(s)).coords;
            let depth = self.env.tissue.height(p.x, p.y) - p.z;
            if depth > 0.0 && deepest.is_none_or(|(d, _)| depth > d) {
                deepest = Some((depth, p));
            }
        }
        if let Some((depth_m, p)) = deepest {
            self.events.push(SimEvent { t_s: self.time_s, arm: id, kind: EventKind::Pinch { depth_m, point_m: [p.x, p.y, p.z] } });
        }
        // Capture every thread particle between the blades (not the needle's swage, not held).
        let other_held: Vec<usize> = self.arms[1 - a].captured.iter().map(|c| c.0).collect();
        let mut caught = Vec::new();
        for i in 1..self.rope.n_thread {
            if other_held.contains(&i) {
                continue;
            }
            let local = (inv * Point3::from(self.rope.x[i])).coords;
            if arm.in_jaw_volume(&local, opening, margin) {
                caught.push((i, Vector3::new(0.0, local.y, local.z)));
            }
        }
        if caught.is_empty() {
            self.events.push(SimEvent { t_s: self.time_s, arm: id, kind: EventKind::EmptyClose });
            return;
        }
        let idx: Vec<usize> = caught.iter().map(|c| c.0).collect();
        let strands = count_strands(&idx, 3);
        for &i in &idx {
            self.rope.set_held(i, true);
        }
        let contact = self.arms[a].contact_angle(self.rope.thread_radius * strands as f64);
        let slip_p = self.scene.jaw.slip_probability;
        let slips = slip_p > 0.0 && self.rng.random::<f64>() < slip_p;
        let slip_delay = self.rng.random_range(0.1..1.0);
        let arm = &mut self.arms[a];
        arm.captured = caught;
        arm.stop_rad = Some(contact);
        arm.jaw_rad = arm.jaw_rad.max(contact);
        arm.slip_at_s = slips.then_some(self.time_s + slip_delay);
        self.events.push(SimEvent { t_s: self.time_s, arm: id, kind: EventKind::Capture { particles: idx, strands } });
    }

    /// Default safety limits in the camera frame: a box around the visible workspace and the
    /// tissue's lower envelope in view as the plane.
    pub fn default_safety(&self) -> SafetyConfig {
        let cam_t_world = self.world_t_camera.inverse();
        let n_cam = cam_t_world.rotation * Vector3::z();
        // Lowest tissue point (along the mean normal) within the camera footprint area.
        let hf = &self.env.tissue;
        let mut lowest: Option<(f64, Vector3<f64>)> = None;
        let target = Vector3::from(self.scene.camera.target_m);
        for j in 0..hf.ny {
            for i in 0..hf.nx {
                let v = hf.vertex(i, j);
                if (v.xy() - target.xy()).norm() > 0.12 {
                    continue;
                }
                let pc = (cam_t_world * Point3::from(v)).coords;
                let h = pc.dot(&n_cam);
                if lowest.is_none_or(|(b, _)| h < b) {
                    lowest = Some((h, pc));
                }
            }
        }
        let plane = lowest.map(|(_, p)| PlaneConfig { point_m: [p.x, p.y, p.z], normal: [n_cam.x, n_cam.y, n_cam.z] });
        SafetyConfig {
            workspace_min_m: [-0.12, -0.12, 0.01],
            workspace_max_m: [0.12, 0.12, 0.25],
            min_clearance_m: 0.0,
            tissue_plane: plane,
            // The arms start outside the view, about 10 cm from the thread.
            max_step_m: 0.12,
            ..SafetyConfig::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strands_table() {
        for (idx, expect) in [(vec![], 0), (vec![4, 5, 6], 1), (vec![4, 5, 7], 1), (vec![4, 5, 40, 41], 2), (vec![1, 50, 90], 3)] {
            assert_eq!(count_strands(&idx, 3), expect, "{idx:?}");
        }
    }
}
