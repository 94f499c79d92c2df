//! reel-sim: the simulated dVRK. The suture as an elastic rod, the needle as a rigid body,
//! textured tissue with props and gauze, two PSM tools whose blades, wrists and shafts touch
//! everything, jaws that hold by friction, a stereo renderer and the generator of the paper's
//! setups; [`SimRobot`] exposes it through the robot interface. See docs/simulator.md.
//!
//! This wing depends on the robot interface (`reel-robot`), the shared geometry, and the
//! engine's position-keeping YAML reader (for file:line:col errors in scenes) — on nothing of
//! perception or the skills, so anything it simulates is seen only through the interface.
//!
//! | module | what |
//! |---|---|
//! | [`scene`] | the scene file (YAML, validated with positions) |
//! | [`generate`] | the paper's Easy / Medium / Hard / Occlusion setups from a seed |
//! | [`tissue`] | the tissue height field and its texture |
//! | [`suture`] | suture presets by USP size and material |
//! | [`rod`] | the thread as an elastic rod: implicit step, direct banded solve |
//! | [`thread`] | the scene's thread: the rod laid along its path, with its contact state |
//! | [`needle`] | the needle as a rigid body; its drag over the tissue |
//! | [`environment`] | tissue, props and gauze as surfaces to touch |
//! | [`contact`] | the thread's contacts with friction: surroundings, tools, needle, itself |
//! | [`arm`] | a PSM's motion and its jaw angle |
//! | [`tool`] | the tool's shape: blades, wrist, shaft |
//! | [`jaw`] | clamping, grips held by friction, slips, pinches |
//! | [`events`] | the event log |
//! | [`world`] | everything together, one physics step at a time |
//! | [`render`] | the stereo renderer (z-buffer, textures, noise, blur) |
//! | [`ground_truth`] | what really is where, for scoring |
//! | [`script`] | scripted moves (`reel sim step`) |
//! | [`yaml_out`] | writing scenes back as YAML |
//!
//! Time: the simulation advances only while a command is being awaited (`move_cp`,
//! `jaw_move`, [`Robot::sleep`]), in chunks of 10 ms of simulated time; with `time_scale`
//! set each chunk also waits its (scaled) wall-clock duration, otherwise it runs as fast as
//! the CPU allows. Everything random is drawn from one ChaCha8 stream seeded at load, so a
//! seed and a sequence of commands give identical states and images.

pub mod arm;
pub mod arm_errors;
pub mod contact;
pub mod drape;
pub mod environment;
pub mod events;
pub mod generate;
pub mod ground_truth;
pub mod jaw;
pub mod needle;
pub mod particle_sleep;
pub mod reference_scenarios;
pub mod render;
pub mod rod;
pub mod scene;
pub mod scene_stats;
pub mod script;
pub mod suture;
pub mod thread;
pub mod tissue;
pub mod tool;
pub mod world;
pub mod yaml_out;

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use nalgebra::Isometry3;

use reel_geometry::frames::{Registration, rotation_distance, translation_distance};
use reel_robot::error::{RobotError, RobotResult};
use reel_robot::interface::{Arm, ArmId, ArmState, BoxFut, OperatingState, Robot, StereoCalibration, StereoCamera, StereoFrame};
use reel_robot::safety_filter::SafetyConfig;

pub use generate::{Setup, generate};
pub use ground_truth::GroundTruth;
pub use scene::{SceneConfig, SceneError};
pub use world::{EventKind, SimEvent, World};

/// The default scene of `reel run`, relative to the workspace root.
pub const DEFAULT_SCENE: &str = "scenes/default.yaml";

/// The default scene path: `scenes/default.yaml` in the current directory if it exists,
/// else the one of this source tree.
pub fn default_scene_path() -> PathBuf {
    let local = PathBuf::from(DEFAULT_SCENE);
    if local.exists() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(DEFAULT_SCENE)
}

/// Simulated time per stepping chunk (s).
const CHUNK_S: f64 = 0.01;

struct Shared {
    world: Mutex<World>,
    renderer: render::Renderer,
    seed: u64,
    time_scale: Mutex<Option<f64>>,
    safety: SafetyConfig,
}

impl Shared {
    fn lock(&self) -> RobotResult<MutexGuard<'_, World>> {
        self.world.lock().map_err(|_| RobotError::Backend { backend: "sim".into(), message: "world state poisoned by a panic".into() })
    }

    /// Steps one chunk; returns early if `done` says so (checked after every physics step).
    async fn advance<T>(&self, mut done: impl FnMut(&mut World) -> Option<T>) -> RobotResult<T> {
        loop {
            {
                let mut w = self.lock()?;
                if let Some(r) = done(&mut w) {
                    return Ok(r);
                }
                let steps = (CHUNK_S / w.scene.sim.dt_s).round().max(1.0) as usize;
                for _ in 0..steps {
                    w.step();
                    if let Some(r) = done(&mut w) {
                        return Ok(r);
                    }
                }
            }
            self.pace().await;
        }
    }

    async fn pace(&self) {
        let ts = self.time_scale.lock().ok().and_then(|t| *t);
        match ts {
            Some(s) if s > 0.0 => tokio::time::sleep(Duration::from_secs_f64(CHUNK_S / s)).await,
            _ => tokio::task::yield_now().await,
        }
    }
}

/// One simulated arm behind the [`Arm`] interface.
pub struct SimArmHandle {
    id: ArmId,
    shared: Arc<Shared>,
}

/// Stops the arm if a motion future is dropped before it finished.
struct StopOnDrop<'a> {
    shared: &'a Shared,
    id: ArmId,
    seq: u64,
    done: bool,
}

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        if !self.done
            && let Ok(mut w) = self.shared.world.lock()
        {
            let arm = &mut w.arms[self.id as usize];
            if arm.command_seq == self.seq {
                arm.hold();
                arm.jaw_target_rad = arm.jaw_rad;
            }
        }
    }
}

impl SimArmHandle {
    fn ready(&self, w: &World, command: &str) -> RobotResult<()> {
        let st = w.arms[self.id as usize].state;
        if st.state == ArmState::Fault {
            return Err(RobotError::Fault { arm: self.id.name().into(), command: command.into(), reason: "arm is in FAULT".into() });
        }
        if !st.is_ready() {
            return Err(RobotError::NotReady { arm: self.id.name().into(), command: command.into(), state: st.state.to_string() });
        }
        Ok(())
    }

    fn finite(&self, p: &Isometry3<f64>, command: &str) -> RobotResult<()> {
        if p.translation.vector.iter().chain(p.rotation.coords.iter()).all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(RobotError::NonFinite { arm: self.id.name().into(), command: command.into() })
        }
    }

    /// Waits for the arm's motion (`jaw` = the jaw motion) started with `seq` to end.
    async fn wait(&self, seq: u64, deadline_s: f64, command: &'static str, jaw: bool) -> RobotResult<()> {
        let mut guard = StopOnDrop { shared: &self.shared, id: self.id, seq, done: false };
        let name = self.id.name();
        let r = self
            .shared
            .advance(|w| {
                let now = w.time_s;
                let arm = &mut w.arms[self.id as usize];
                if arm.state.state == ArmState::Fault {
                    return Some(Err(RobotError::Fault { arm: name.into(), command: command.into(), reason: "arm went to FAULT".into() }));
                }
                if arm.command_seq != seq {
                    return Some(Err(RobotError::Backend { backend: "sim".into(), message: format!("{name}: {command} superseded by a newer command") }));
                }
                let busy = if jaw { arm.jaw_moving() } else { arm.motion.is_some() };
                if !busy {
                    return Some(Ok(()));
                }
                if now > deadline_s {
                    arm.hold();
                    arm.jaw_target_rad = arm.jaw_rad;
                    return Some(Err(RobotError::Timeout { arm: name.into(), command: command.into(), timeout_s: deadline_s }));
                }
                None
            })
            .await;
        guard.done = true;
        r?
    }
}

impl Arm for SimArmHandle {
    fn name(&self) -> &str {
        self.id.name()
    }

    fn operating_state(&self) -> OperatingState {
        self.shared.lock().map(|w| w.arms[self.id as usize].state).unwrap_or(OperatingState { state: ArmState::Fault, is_homed: false, is_busy: false })
    }

    fn enable(&self) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            let mut w = self.shared.lock()?;
            let a = &mut w.arms[self.id as usize];
            a.state.state = ArmState::Enabled;
            Ok(())
        })
    }

    fn home(&self) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            let mut w = self.shared.lock()?;
            let a = &mut w.arms[self.id as usize];
            if a.state.state != ArmState::Enabled {
                return Err(RobotError::NotReady { arm: self.id.name().into(), command: "home".into(), state: a.state.state.to_string() });
            }
            a.state.is_homed = true;
            Ok(())
        })
    }

    fn measured_cp(&self) -> RobotResult<Isometry3<f64>> {
        let w = self.shared.lock()?;
        let a = &w.arms[self.id as usize];
        Ok(a.reported(&a.tip))
    }

    fn setpoint_cp(&self) -> RobotResult<Isometry3<f64>> {
        let w = self.shared.lock()?;
        let a = &w.arms[self.id as usize];
        Ok(a.reported(&a.setpoint))
    }

    fn move_cp(&self, goal: Isometry3<f64>) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            self.finite(&goal, "move_cp")?;
            let (seq, deadline) = {
                let mut w = self.shared.lock()?;
                self.ready(&w, "move_cp")?;
                let now = w.time_s;
                let arm = &mut w.arms[self.id as usize];
                let world_goal = arm.actual(&goal);
                let dist_base = goal.translation.vector.norm();
                if dist_base > 1.5 * arm.config.reach_m {
                    return Err(RobotError::Unreachable {
                        arm: self.id.name().into(),
                        command: "move_cp".into(),
                        reason: format!("goal is {dist_base:.3} m from the base, reach {:.3} m (IK failed)", arm.config.reach_m),
                    });
                }
                let expected = (translation_distance(&arm.setpoint, &world_goal) / arm.config.max_speed_m_s)
                    .max(rotation_distance(&arm.setpoint, &world_goal) / arm.config.max_angular_speed_rad_s);
                arm.start_move(world_goal);
                (arm.command_seq, now + 2.0 * expected + 1.0)
            };
            self.wait(seq, deadline, "move_cp", false).await
        })
    }

    fn servo_cp(&self, setpoint: Isometry3<f64>) -> RobotResult<()> {
        self.finite(&setpoint, "servo_cp")?;
        let mut w = self.shared.lock()?;
        self.ready(&w, "servo_cp")?;
        let arm = &mut w.arms[self.id as usize];
        let target = arm.actual(&setpoint);
        arm.servo(target);
        Ok(())
    }

    fn hold(&self) -> RobotResult<()> {
        let mut w = self.shared.lock()?;
        w.arms[self.id as usize].hold();
        Ok(())
    }

    fn jaw_move(&self, angle_rad: f64) -> BoxFut<'_, RobotResult<()>> {
        Box::pin(async move {
            if !angle_rad.is_finite() {
                return Err(RobotError::NonFinite { arm: self.id.name().into(), command: "jaw_move".into() });
            }
            let (seq, deadline) = {
                let mut w = self.shared.lock()?;
                self.ready(&w, "jaw_move")?;
                let now = w.time_s;
                let arm = &mut w.arms[self.id as usize];
                let expected = (arm.jaw_rad - angle_rad).abs() / arm.jaw_config.speed_rad_s;
                arm.start_jaw(angle_rad);
                (arm.command_seq, now + 2.0 * expected + 0.5)
            };
            self.wait(seq, deadline, "jaw_move", true).await
        })
    }

    fn jaw_measured(&self) -> RobotResult<f64> {
        Ok(self.shared.lock()?.arms[self.id as usize].jaw_rad)
    }
}

/// The simulated stereo endoscope.
pub struct SimCamera {
    shared: Arc<Shared>,
}

impl SimCamera {
    /// A copy of the world to render from: the lock is held for the copy only, so the arms'
    /// states and the physics go on while a frame is drawn (a debug build takes a large part of
    /// a second per stereo pair; a server publishing the arms over ROS must not stall for it).
    fn snapshot(&self) -> RobotResult<World> {
        Ok((*self.shared.lock()?).clone())
    }

    /// The ground truth of the current world, from a noise-free render. It takes no frame: the
    /// camera noise of the frames the skills see does not depend on whether (or how often) a
    /// test or a trial looked at the truth.
    fn truth(&self) -> RobotResult<GroundTruth> {
        let w = self.snapshot()?;
        let (l, r) = self.shared.renderer.render_stereo(&w, &[]);
        Ok(GroundTruth::of(&w, Some((&l, &r))))
    }

    /// The camera frame of the current instant (its noise drawn from the seed and the
    /// simulated time, so a frame taken only to record a picture, `reel run --record`, does not
    /// change the noise of the frames after it: a recorded run is the run without recording)
    /// and its ground truth.
    fn render(&self) -> RobotResult<(StereoFrame, GroundTruth)> {
        let w = self.snapshot()?;
        let (mut l, mut r) = self.shared.renderer.render_stereo(&w, &[]);
        let truth = GroundTruth::of(&w, Some((&l, &r)));
        let cam = &w.scene.camera;
        // the instant in microseconds (physics steps are far longer): two frames of one instant
        // are the same frame
        let instant_us = (w.time_s * 1e6).round() as u64;
        let s = self.shared.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ instant_us.wrapping_mul(2);
        render::degrade(&mut l, cam.blur_px, cam.noise_std, s);
        render::degrade(&mut r, cam.blur_px, cam.noise_std, s ^ 1);
        Ok((StereoFrame { left: l.to_image(), right: r.to_image(), stamp_s: w.time_s }, truth))
    }
}

impl StereoCamera for SimCamera {
    fn calibration(&self) -> StereoCalibration {
        self.shared.lock().map(|w| w.calibration).unwrap_or(StereoCalibration { width_px: 0, height_px: 0, fx_px: 1.0, fy_px: 1.0, cx_px: 0.0, cy_px: 0.0, baseline_m: 0.0 })
    }
    fn latest(&self) -> BoxFut<'_, RobotResult<StereoFrame>> {
        Box::pin(async move { self.render().map(|(f, _)| f) })
    }
}

/// The simulated dVRK behind the [`Robot`] interface.
#[derive(Clone)]
pub struct SimRobot {
    shared: Arc<Shared>,
    arms: [Arc<SimArmHandle>; 2],
    camera: Arc<SimCamera>,
}

impl std::fmt::Debug for SimRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimRobot").field("seed", &self.shared.seed).finish()
    }
}

impl SimRobot {
    /// Loads a scene file, builds the world with `seed` and lets the thread settle.
    pub fn from_scene_file(path: impl AsRef<Path>, seed: u64) -> Result<SimRobot, SceneError> {
        Ok(Self::from_scene(SceneConfig::from_file(path.as_ref())?, seed))
    }

    /// Builds from a validated scene and lets the thread settle (`sim.settle_s`).
    pub fn from_scene(scene: SceneConfig, seed: u64) -> SimRobot {
        Self::from_world(Self::settled_world(scene, seed), seed)
    }

    /// The world of a scene after the thread has settled, with no events yet (what
    /// [`SimRobot::from_scene`] starts from; clone it to start several robots from one settling).
    pub fn settled_world(scene: SceneConfig, seed: u64) -> World {
        let mut world = World::new(scene, seed);
        let settle = world.scene.sim.settle_s;
        world.run_for(settle);
        world.events.clear();
        world.needle_drag_m = 0.0;
        world
    }

    /// Wraps an already built world (no settling).
    pub fn from_world(world: World, seed: u64) -> SimRobot {
        let renderer = render::Renderer::new(&world);
        let safety = world.scene.safety.clone().unwrap_or_else(|| world.default_safety());
        let time_scale = world.scene.sim.time_scale;
        let shared = Arc::new(Shared { world: Mutex::new(world), renderer, seed, time_scale: Mutex::new(time_scale), safety });
        SimRobot {
            arms: [Arc::new(SimArmHandle { id: ArmId::Psm1, shared: shared.clone() }), Arc::new(SimArmHandle { id: ArmId::Psm2, shared: shared.clone() })],
            camera: Arc::new(SimCamera { shared: shared.clone() }),
            shared,
        }
    }

    /// Real-time factor (1 = real time), or `None` to run as fast as possible.
    pub fn set_time_scale(&self, time_scale: Option<f64>) {
        if let Ok(mut t) = self.shared.time_scale.lock() {
            *t = time_scale.filter(|s| reel_engine::limits::TIME_SCALE.contains(s));
        }
    }

    /// Reads the world (ground truth, diagnostics).
    pub fn with_world<R>(&self, f: impl FnOnce(&World) -> R) -> RobotResult<R> {
        let w = self.shared.lock()?;
        Ok(f(&w))
    }

    /// Changes the world (test set-ups, fault injection); wakes the thread.
    pub fn with_world_mut<R>(&self, f: impl FnOnce(&mut World) -> R) -> RobotResult<R> {
        let mut w = self.shared.lock()?;
        w.wake();
        Ok(f(&mut w))
    }

    /// Puts an arm into FAULT (its running and future commands fail).
    pub fn inject_fault(&self, id: ArmId) -> RobotResult<()> {
        self.with_world_mut(|w| {
            let a = &mut w.arms[id as usize];
            a.state.state = ArmState::Fault;
            a.hold();
        })
    }

    /// Ground truth now (visibility from a fresh render).
    pub fn ground_truth(&self) -> RobotResult<GroundTruth> {
        self.camera.truth()
    }

    /// Renders the current stereo pair with its ground truth.
    pub fn render(&self) -> RobotResult<(StereoFrame, GroundTruth)> {
        self.camera.render()
    }

    /// Events so far.
    pub fn events(&self) -> Vec<SimEvent> {
        self.with_world(|w| w.events.clone()).unwrap_or_default()
    }
}

impl Robot for SimRobot {
    fn backend(&self) -> &str {
        "sim"
    }
    fn arm(&self, id: ArmId) -> Arc<dyn Arm> {
        self.arms[id as usize].clone()
    }
    fn camera(&self) -> Arc<dyn StereoCamera> {
        self.camera.clone()
    }
    fn registration(&self, id: ArmId) -> Registration {
        // The registration a hand–eye calibration would have found: off by the scene's error.
        Registration::new(self.shared.lock().map(|w| w.camera_t_base(id) * w.arms[id as usize].registration_error).unwrap_or_else(|_| Isometry3::identity()))
    }
    fn safety_config(&self) -> SafetyConfig {
        self.shared.safety.clone()
    }
    fn now_s(&self) -> f64 {
        self.shared.lock().map(|w| w.time_s).unwrap_or(0.0)
    }
    fn sleep(&self, dt_s: f64) -> BoxFut<'_, ()> {
        Box::pin(async move {
            let Ok(end) = self.shared.lock().map(|w| w.time_s + dt_s.max(0.0)) else { return };
            let _ = self.shared.advance(|w| (w.time_s >= end - 1e-12).then_some(())).await;
        })
    }
}
