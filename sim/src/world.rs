//! The simulated world: tissue, props and gauze, the thread (an elastic rod) and its needle
//! (a rigid body), two arms with their tools, the clock, the seeded random source and the event
//! log. One [`World::step`] advances everything by one physics step; nothing here is async.
//!
//! A step: the arms move (kinematic, at their speed limits); the needle and the thread are
//! predicted forward (gravity, inertia); the thread's implicit solve runs with the jaws' grips
//! as attachments and the needle's effective mass at the swage; the needle follows its swage
//! and resolves its contacts; the thread's contacts (tissue, props, gauze, tools, needle,
//! itself) are resolved with friction; then the jaws act (clamp, pinch, release, slip) and
//! tool contacts are logged.

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use reel_geometry::frames::{Pose, look_at_camera};
use reel_robot::safety_filter::{PlaneConfig, SafetyConfig};
use reel_robot::{ArmId, StereoCalibration};


use crate::arm::SimArm;
use crate::contact;
use crate::environment::Environment;
pub use crate::events::{EventKind, SimEvent, SlipCause, count_strands};
use crate::jaw::{self, Grip};
use crate::needle::Needle;
use crate::particle_sleep::{self, ParticleSleep};
use crate::scene::SceneConfig;
use crate::thread::Thread;
use crate::tissue::HeightField;
use crate::tool::{ToolPart, ToolShape};

type V3 = Vector3<f64>;

/// Gravity (world, m/s²).
pub const GRAVITY: V3 = V3::new(0.0, 0.0, -9.81);

/// A tool pressing deeper than this into the tissue is an event (m).
pub const TOOL_TISSUE_EVENT_M: f64 = 0.001;

/// Open contact episodes, so that one contact is one event (whose depth grows to its deepest).
#[derive(Debug, Clone, Default)]
struct Episodes {
    /// Per arm and part (blade, wrist, shaft): the event index of an open tool–tissue contact.
    tissue: [[Option<usize>; 3]; 2],
    /// Per arm and part: open tool–prop contact.
    prop: [[Option<usize>; 3]; 2],
    collision: Option<usize>,
}

fn part_index(p: ToolPart) -> usize {
    match p {
        ToolPart::Blade => 0,
        ToolPart::Wrist => 1,
        ToolPart::Shaft => 2,
    }
}

/// The whole simulated state.
#[derive(Debug, Clone)]
pub struct World {
    pub scene: SceneConfig,
    pub env: Environment,
    pub thread: Thread,
    pub needle: Needle,
    pub arms: [SimArm; 2],
    /// Thread points held by the jaws.
    pub grips: Vec<Grip>,
    pub time_s: f64,
    pub events: Vec<SimEvent>,
    /// Tangential slip of the needle over the tissue, integrated (m; see `needle`).
    pub needle_drag_m: f64,
    pub world_t_camera: Pose,
    pub calibration: StereoCalibration,
    rng: ChaCha8Rng,
    /// How long the thread has been at rest (s).
    rest_s: f64,
    /// The thread's contacts of the current step (kept to reuse the allocation).
    planes: Vec<crate::rod::ContactPlane>,
    /// The thread and needle are asleep (not integrated) until a tool comes near or a jaw acts.
    pub asleep: bool,
    /// Which particles of the awake thread sleep on their supports (`particle_sleep`).
    pub particle_sleep: ParticleSleep,
    episodes: Episodes,
}

impl World {
    /// Builds the world of a (validated) scene; `seed` drives every random draw.
    pub fn new(scene: SceneConfig, seed: u64) -> World {
        let tissue = HeightField::from_config(&scene.tissue);
        let env = Environment::new(tissue, scene.props.clone(), &scene.gauze);
        let props = scene.thread.properties().unwrap_or_else(|| crate::suture::preset(crate::suture::DEFAULT_PRESET).expect("the default preset exists"));
        let thread = Thread::new(&scene.thread, props);
        let x = &thread.rod.x;
        let mut dir = x[1] - x[0];
        dir.z = 0.0;
        let dir = dir.try_normalize(1e-12).unwrap_or(V3::x());
        let nc = &scene.needle;
        let up = if nc.curls_left { V3::z() } else { -V3::z() };
        let mut needle = Needle::new(nc.arc_length_m, nc.wire_radius_m, nc.mass_kg, nc.samples, nc.tissue_friction, x[0], -dir, up);
        // Rest it on the tissue (and props) under it rather than inside them.
        let sink = needle.points().iter().map(|p| nc.wire_radius_m - env.distance(p).0).fold(0.0, f64::max);
        needle.pose.translation.vector.z += sink;
        // The thread starts in the swage, the first millimetres rising to it.
        let mut thread = thread;
        let lift = needle.swage() - thread.rod.x[0];
        for (i, x) in thread.rod.x.iter_mut().enumerate() {
            let w = (1.0 - i as f64 * thread.rod.material.segment_m / 0.006).max(0.0);
            *x += lift * w;
        }
        thread.rod.x_start.clone_from(&thread.rod.x);
        let arms = [
            SimArm::new(ArmId::Psm1, scene.arms.psm1.clone(), scene.jaw.clone()),
            SimArm::new(ArmId::Psm2, scene.arms.psm2.clone(), scene.jaw.clone()),
        ];
        let c = &scene.camera;
        let world_t_camera = look_at_camera(Point3::from(c.eye_m), Point3::from(c.target_m), Vector3::y()).unwrap_or_else(Pose::identity);
        let calibration = c.calibration();
        World {
            scene,
            env,
            thread,
            needle,
            arms,
            grips: Vec::new(),
            time_s: 0.0,
            events: Vec::new(),
            needle_drag_m: 0.0,
            world_t_camera,
            calibration,
            rng: ChaCha8Rng::seed_from_u64(seed),
            rest_s: 0.0,
            planes: Vec::new(),
            asleep: false,
            particle_sleep: ParticleSleep::default(),
            episodes: Episodes::default(),
        }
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

    /// Wakes the thread, every particle of it (after changing the world from outside).
    pub fn wake(&mut self) {
        self.asleep = false;
        self.rest_s = 0.0;
        self.particle_sleep.wake_all(&mut self.thread.rod);
    }

    /// Whether arm `a` holds anything (thread or needle).
    pub fn holds(&self, a: usize) -> bool {
        self.grips.iter().any(|g| g.arm == a) || self.needle.held.is_some_and(|(h, _)| h == a)
    }

    /// Thread particles arm `a` holds (nearest each grip).
    pub fn held_particles(&self, a: usize) -> Vec<usize> {
        self.grips.iter().filter(|g| g.arm == a).map(|g| g.particle()).collect()
    }

    /// Centre of mass of the needle (world).
    pub fn needle_com(&self) -> V3 {
        self.needle.com_world()
    }

    /// One physics step of `sim.dt_s`.
    pub fn step(&mut self) {
        let dt = self.scene.sim.dt_s;
        let jaw_before = [self.arms[0].jaw_rad, self.arms[1].jaw_rad];
        for a in 0..2 {
            self.arms[a].advance(dt);
        }
        let shapes = [self.arms[0].shape(), self.arms[1].shape()];
        if self.asleep && (!self.grips.is_empty() || self.needle.held.is_some() || self.tools_near_thread(&shapes)) {
            // the particles still asleep on their supports stay so until something moves them
            self.asleep = false;
            self.rest_s = 0.0;
        }
        if !self.asleep {
            self.physics(dt, &shapes);
        }
        for a in 0..2 {
            self.jaw(a, jaw_before[a], &shapes[a]);
        }
        self.tool_contacts(&shapes);
        self.time_s += dt;
    }

    /// Whether any tool is within a few millimetres of the thread's or the needle's bounds.
    fn tools_near_thread(&self, shapes: &[ToolShape; 2]) -> bool {
        let (mut lo, mut hi) = self.thread.bounds();
        for p in self.needle.points() {
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        let margin = 0.005;
        shapes.iter().any(|s| {
            let (c, r) = s.bounds();
            let q = c.sup(&lo).inf(&hi);
            (c - q).norm() < r + margin
        })
    }

    fn physics(&mut self, dt: f64, shapes: &[ToolShape; 2]) {
        // The needle: a rigid body in the thread's solve, posed by its jaw when held.
        let held_pose = self.needle.held.map(|(a, g_t_n)| self.arms[a].tip * g_t_n);
        let mut body = self.needle.begin_step(dt, GRAVITY, held_pose, &self.env, shapes);
        let y = self.thread.rod.predict(dt, GRAVITY);
        let attachments: Vec<_> = self.grips.iter().map(|g| g.attachment(&self.arms[g.arm].tip)).collect();
        let n = self.thread.rod.x.len();
        let mut held = [vec![false; n], vec![false; n]];
        for g in &self.grips {
            held[g.arm][g.segment] = true;
            held[g.arm][g.segment + 1] = true;
        }
        let radius = self.thread.radius_m;
        let props = self.thread.props;
        // The planes before `supports` are the surroundings' and the tools'; after, the
        // thread's own (not a support a particle may sleep on: the strand below can move).
        let supports;
        {
            let rod = &self.thread.rod;
            let x0: Vec<V3> = (0..n).map(|i| if rod.pinned[i] { rod.x[i] } else { rod.x_start[i] + rod.v[i] * dt }).collect();
            let mut pinned = rod.pinned.clone();
            pinned[0] = true; // the swage: the needle's contacts hold it
            let load = contact::friction_load(&self.thread.normal_force, &rod.mass, GRAVITY.norm());
            contact::gather(&x0, &rod.x_start, &pinned, &held, &load, &self.env, shapes, radius, props.tissue_friction, props.jaw_friction, &mut self.planes);
            supports = self.planes.len();
            self.thread.self_contact.planes(&x0, &rod.x_start, &pinned, radius, props.self_friction, &load, &mut self.planes);
        }
        let iterations = self.scene.sim.iterations;
        self.thread.rod.solve(dt, &y, &attachments, &self.planes, Some(&mut body), iterations);
        self.needle_drag_m += self.needle.finish(&body, dt, &self.env);
        // The thread's contacts: forces and residues of the solve's, then the position passes.
        let rod = &mut self.thread.rod;
        contact::settle_contacts(&mut rod.x, &self.planes, &mut self.thread.normal_force, &mut self.thread.touching);
        let mut pinned = rod.pinned.clone();
        pinned[0] = true;
        let mut touching = vec![false; n];
        contact::environment(&mut rod.x, &rod.x_start, &pinned, &self.env, radius, 0.0, &mut touching);
        for (t, u) in self.thread.touching.iter_mut().zip(&touching) {
            *t |= *u;
        }
        for (a, shape) in shapes.iter().enumerate() {
            contact::tool(&mut rod.x, &rod.x_start, &pinned, &held[a], shape, radius, 0.0);
        }
        contact::needle(&mut rod.x, &pinned, &self.needle, radius);
        let speed = rod.max_speed();
        self.thread.self_contact.resolve(&mut rod.x, &rod.x_start, &pinned, radius, props.self_friction, speed, dt);
        rod.finish(dt);
        if self.scene.sim.sleep {
            let mut held_any: Vec<bool> = (0..n).map(|i| held[0][i] || held[1][i]).collect();
            // the swage's particles follow the needle, which is integrated whenever the thread is
            held_any.iter_mut().take(particle_sleep::CHAIN_REACH).for_each(|h| *h = true);
            self.particle_sleep.update(rod, &held_any, &self.planes[..supports], shapes, GRAVITY.norm(), dt);
        }
        // Rest and sleep.
        let held = !self.grips.is_empty() || self.needle.held.is_some();
        if !held && self.scene.sim.sleep && self.thread.max_speed() < 1e-3 && self.needle.v.norm() < 1e-3 && !self.tools_near_thread(shapes) {
            self.rest_s += dt;
            if self.rest_s >= 0.25 {
                self.asleep = true;
                self.thread.rod.v.iter_mut().for_each(|v| *v = V3::zeros());
                self.needle.v = V3::zeros();
                self.needle.w = V3::zeros();
            }
        } else {
            self.rest_s = 0.0;
        }
    }

    /// The jaw of arm `a` after this step's motion: clamps, pinches, releases, slips.
    fn jaw(&mut self, a: usize, before: f64, shape: &ToolShape) {
        let id = self.arms[a].id;
        let now = self.time_s;
        let after = self.arms[a].jaw_rad;
        let opening = after > before + 1e-12;
        let closing = after < before - 1e-12;
        // Opening past the holding angle lets go.
        if opening && self.holds(a) {
            let particles = self.grips.iter().filter(|g| g.arm == a).count();
            self.grips.retain(|g| g.arm != a);
            let needle = self.needle.held.is_some_and(|(h, _)| h == a);
            if needle {
                self.needle.held = None;
            }
            self.arms[a].stop_rad = None;
            self.arms[a].slip_at_s = None;
            self.wake();
            self.events.push(SimEvent { t_s: now, arm: id, kind: EventKind::Release { particles, needle } });
        }
        // a jaw stopped on a wire it no longer holds (the needle taken over by the other jaw)
        // is stopped no more once it opens
        if opening && !self.holds(a) {
            self.arms[a].stop_rad = None;
        }
        if closing {
            if !self.arms[a].pinched
                && let Some((depth_m, p)) = jaw::tissue_between_blades(shape, &self.env.tissue)
            {
                self.arms[a].pinched = true;
                let local = shape.local(&p);
                self.events.push(SimEvent { t_s: now, arm: id, kind: EventKind::Pinch { depth_m, point_m: [p.x, p.y, p.z], jaw_local_m: [local.x, local.y, local.z] } });
            }
            if !self.holds(a) {
                self.clamp(a, shape);
            }
        }
        // A close that ended without clamping anything closed on nothing.
        if self.arms[a].closing && !self.arms[a].jaw_moving() {
            self.arms[a].closing = false;
            if !self.holds(a) {
                // where the thread was left, for the user: its nearest particle in the jaw's frame
                let tip = shape.tip.translation.vector;
                let nearest = self.thread.rod.x.iter().min_by(|p, q| (*p - tip).norm_squared().total_cmp(&(*q - tip).norm_squared()));
                let (thread_distance_m, thread_jaw_local_m) = match nearest {
                    Some(p) => {
                        let l = shape.local(p);
                        (Some((p - tip).norm()), Some([l.x, l.y, l.z]))
                    }
                    None => (None, None),
                };
                // and the needle's wire: its nearest point, on the polyline through its samples
                let wire = self.needle.points();
                let nearest_wire = wire.windows(2).map(|s| s[0] + (s[1] - s[0]) * contact::closest_params(&tip, &tip, &s[0], &s[1]).1).min_by(|p, q| (*p - tip).norm_squared().total_cmp(&(*q - tip).norm_squared()));
                let (needle_distance_m, needle_jaw_local_m) = match nearest_wire {
                    Some(p) => {
                        let l = shape.local(&p);
                        (Some((p - tip).norm()), Some([l.x, l.y, l.z]))
                    }
                    None => (None, None),
                };
                self.events.push(SimEvent { t_s: now, arm: id, kind: EventKind::EmptyClose { thread_distance_m, thread_jaw_local_m, needle_distance_m, needle_jaw_local_m } });
            }
        }
        // Grips pulled harder than friction holds slide, and may leave the jaw.
        if self.grips.iter().any(|g| g.arm == a) {
            let jaw = &self.scene.jaw;
            let had = self.grips.iter().filter(|g| g.arm == a).count();
            let upd = jaw::update_grips(&mut self.grips, a, shape, &self.thread.rod, jaw.torque_n_m, self.thread.props.jaw_friction);
            if upd.lost > 0 && !self.grips.iter().any(|g| g.arm == a) {
                if self.needle.held.is_none_or(|(h, _)| h != a) {
                    self.arms[a].stop_rad = None;
                }
                self.events.push(SimEvent { t_s: now, arm: id, kind: jaw::slip(had, SlipCause::Pulled) });
            }
        }
        if let Some(t) = self.arms[a].slip_at_s
            && now >= t
        {
            self.arms[a].slip_at_s = None;
            let particles = self.grips.iter().filter(|g| g.arm == a).count();
            if particles > 0 {
                self.grips.retain(|g| g.arm != a);
                if self.needle.held.is_none_or(|(h, _)| h != a) {
                    self.arms[a].stop_rad = None;
                }
                self.wake();
                self.events.push(SimEvent { t_s: now, arm: id, kind: jaw::slip(particles, SlipCause::Injected) });
            }
        }
    }

    /// Clamps what lies between the closing blades of arm `a`, if the gap has closed on it.
    fn clamp(&mut self, a: usize, shape: &ToolShape) {
        let id = self.arms[a].id;
        let now = self.time_s;
        let other: Vec<usize> = self.grips.iter().filter(|g| g.arm != a).map(|g| g.particle()).collect();
        let mut clamped = jaw::clamped_particles(shape, &self.thread.rod, self.thread.radius_m);
        clamped.retain(|i| !other.contains(i));
        // a needle the other jaw holds is taken over (a regrasp: the later grip holds it; the
        // earlier jaw stays closed on the wire and lets it slide)
        let needle = if self.needle.held.is_none_or(|(h, _)| h != a) { jaw::clamped_needle(shape, &self.needle) } else { None };
        if clamped.is_empty() && needle.is_none() {
            return;
        }
        self.arms[a].stop_rad = Some(self.arms[a].jaw_rad);
        self.wake();
        if let Some(k) = needle {
            let g_t_n = shape.tip.inverse() * self.needle.pose;
            self.needle.held = Some((a, g_t_n));
            let arc = k as f64 / (self.needle.samples.len() - 1) as f64 * std::f64::consts::PI * self.needle.radius_m;
            self.events.push(SimEvent { t_s: now, arm: id, kind: EventKind::NeedleGrasp { arc_from_swage_m: arc } });
        }
        if !clamped.is_empty() {
            let (grips, event) = jaw::grip_particles(a, shape, &self.thread.rod, &clamped);
            self.grips.extend(grips);
            self.events.push(SimEvent { t_s: now, arm: id, kind: event });
            let p = self.scene.jaw.slip_probability;
            let slips = p > 0.0 && self.rng.random::<f64>() < p;
            let delay = self.rng.random_range(0.1..1.0);
            self.arms[a].slip_at_s = slips.then_some(now + delay);
        }
    }

    /// Logs tools pressing into the tissue or props, and the tools touching each other.
    fn tool_contacts(&mut self, shapes: &[ToolShape; 2]) {
        let now = self.time_s;
        for a in 0..2 {
            let id = self.arms[a].id;
            let down = -V3::z();
            let mut deepest = [None::<(f64, V3)>; 3];
            let mut prop_deepest = [None::<(usize, f64)>; 3];
            for (part, p) in shapes[a].probe_points(&down) {
                let k = part_index(part);
                let depth = self.env.tissue.height(p.x, p.y) - p.z;
                if depth > 0.0 && deepest[k].is_none_or(|(d, _)| depth > d) {
                    deepest[k] = Some((depth, p));
                }
                for (j, pr) in self.env.props.iter().enumerate() {
                    let cap = crate::tool::Capsule { a: V3::from(pr.from_m), b: V3::from(pr.to_m), radius: pr.radius_m };
                    let d = pr.radius_m - (p - cap.closest(&p)).norm();
                    if d > 0.0 && prop_deepest[k].is_none_or(|(_, dd)| d > dd) {
                        prop_deepest[k] = Some((j, d));
                    }
                }
            }
            for (k, part) in [ToolPart::Blade, ToolPart::Wrist, ToolPart::Shaft].into_iter().enumerate() {
                match (deepest[k], self.episodes.tissue[a][k]) {
                    (Some((d, p)), None) if d > TOOL_TISSUE_EVENT_M => {
                        self.episodes.tissue[a][k] = Some(self.events.len());
                        self.events.push(SimEvent { t_s: now, arm: id, kind: EventKind::ToolTissue { part, depth_m: d, point_m: [p.x, p.y, p.z] } });
                    }
                    (Some((d, p)), Some(e)) => {
                        if let EventKind::ToolTissue { depth_m, point_m, .. } = &mut self.events[e].kind
                            && d > *depth_m
                        {
                            *depth_m = d;
                            *point_m = [p.x, p.y, p.z];
                        }
                        if d < TOOL_TISSUE_EVENT_M / 2.0 {
                            self.episodes.tissue[a][k] = None;
                        }
                    }
                    (None, Some(_)) => self.episodes.tissue[a][k] = None,
                    _ => {}
                }
                match (prop_deepest[k], self.episodes.prop[a][k]) {
                    (Some((prop, d)), None) if d > TOOL_TISSUE_EVENT_M => {
                        self.episodes.prop[a][k] = Some(self.events.len());
                        self.events.push(SimEvent { t_s: now, arm: id, kind: EventKind::ToolProp { part, prop, depth_m: d } });
                    }
                    (Some((_, d)), Some(e)) => {
                        if let EventKind::ToolProp { depth_m, .. } = &mut self.events[e].kind
                            && d > *depth_m
                        {
                            *depth_m = d;
                        }
                    }
                    (None, Some(_)) => self.episodes.prop[a][k] = None,
                    _ => {}
                }
            }
        }
        // The tools against each other: their wrist and shaft capsules and blade centre lines.
        let caps = |s: &ToolShape| {
            let mut v = vec![s.wrist, s.shaft];
            for b in &s.blades {
                v.push(crate::tool::Capsule { a: b.origin, b: b.origin + b.u * b.length, radius: b.radius.max(b.half_width) });
            }
            v
        };
        let (c0, c1) = (caps(&shapes[0]), caps(&shapes[1]));
        let mut depth: f64 = 0.0;
        for p in &c0 {
            for q in &c1 {
                let (s, t) = contact::closest_params(&p.a, &p.b, &q.a, &q.b);
                let d = (p.a + (p.b - p.a) * s - (q.a + (q.b - q.a) * t)).norm();
                depth = depth.max(p.radius + q.radius - d);
            }
        }
        match self.episodes.collision {
            None if depth > 0.0005 => {
                self.episodes.collision = Some(self.events.len());
                self.events.push(SimEvent { t_s: now, arm: ArmId::Psm1, kind: EventKind::ToolCollision { depth_m: depth } });
            }
            Some(e) if depth > 0.0 => {
                if let EventKind::ToolCollision { depth_m } = &mut self.events[e].kind
                    && depth > *depth_m
                {
                    *depth_m = depth;
                }
            }
            Some(_) => self.episodes.collision = None,
            None => {}
        }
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
