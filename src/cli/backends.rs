//! Starting a robot backend for `reel run` and `reel test`: the simulated dVRK on a scene, the
//! scriptable mock from its YAML script, or no robot; each with the skill context bound to it,
//! a one-line description and the facts a trace header records.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use reel_robot::mock::{MockRobot, MockScript};
use reel_robot::{ArmId, Robot, SafeRobot};
use reel_sim::SimRobot;
use reel_skills::nodes::SkillContext;
use serde_json::{Map, Value as J, json};

use super::CliError;

/// The perception settings shipped for the simulator's renders.
pub(super) const SIM_PERCEPTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/config/reconstruct-sim.yaml");

/// A started backend.
pub struct Started {
    pub ctx: SkillContext,
    /// "simulated dVRK, scene … seed …"
    pub description: String,
    pub sim: Option<SimRobot>,
    pub mock: Option<Arc<MockRobot>>,
    /// The dVRK over ROS 1, held when the run ends however it ends.
    pub dvrk: Option<Arc<reel_dvrk::DvrkRobot>>,
    /// `backend`, `scene`, `seed`, `mock` for the trace header.
    pub header: Map<String, J>,
    /// The wall-time pace the scene asks for (`sim.time_scale`), when `--time-scale` is not given.
    pub scene_time_scale: Option<f64>,
}

fn perception(file: Option<&Path>, default: Option<&str>) -> Result<Option<reel_perception::ReconstructConfig>, CliError> {
    let path = match (file, default) {
        (Some(p), _) => p.to_path_buf(),
        (None, Some(d)) => PathBuf::from(d),
        (None, None) => return Ok(None),
    };
    reel_perception::ReconstructConfig::from_file(&path).map(Some).map_err(|e| CliError::msg(e.to_string()))
}

/// No robot: robot skills fail if run.
pub fn none(perception_file: Option<&Path>) -> Result<Started, CliError> {
    let mut ctx = SkillContext::default();
    if let Some(p) = perception(perception_file, None)? {
        ctx = ctx.with_perception(p);
    }
    let mut header = Map::new();
    header.insert("backend".into(), "none".into());
    Ok(Started { ctx, description: "no robot".into(), sim: None, mock: None, dvrk: None, header, scene_time_scale: None })
}

/// The simulated dVRK on `scene` with `seed`. The simulation never paces itself against wall
/// time (its chunks would then interleave by the machine's timing): a scene's `time_scale` is
/// handed back for the engine to pace by.
pub fn sim(scene: &Path, seed: u64, perception_file: Option<&Path>) -> Result<Started, CliError> {
    let sim = SimRobot::from_scene_file(scene, seed).map_err(|e| CliError::Rendered(format!("error: {e}")))?;
    let scene_time_scale = sim.with_world(|w| w.scene.sim.time_scale).ok().flatten();
    sim.set_time_scale(None);
    let robot = SafeRobot::new(Arc::new(sim.clone()));
    let p = perception(perception_file, Some(SIM_PERCEPTION))?.unwrap_or_default();
    let ctx = SkillContext::new(robot).with_perception(p);
    let mut header = Map::new();
    header.insert("backend".into(), "sim".into());
    header.insert("scene".into(), scene.display().to_string().into());
    header.insert("seed".into(), seed.into());
    Ok(Started { ctx, description: format!("simulated dVRK, scene {} seed {seed}", scene.display()), sim: Some(sim), mock: None, dvrk: None, header, scene_time_scale })
}

/// The mock robot set up by its script (a `camera.scene` is rendered once, with the scene's
/// calibration, registrations and arm poses).
pub fn mock(script_path: &Path, perception_file: Option<&Path>) -> Result<Started, CliError> {
    let script = MockScript::load(script_path).map_err(|e| match e {
        reel_robot::mock::MockScriptError::Invalid { rendered, .. } => CliError::Rendered(rendered),
        e => CliError::msg(e.to_string()),
    })?;
    let mock = MockRobot::new();
    let mut header = Map::new();
    header.insert("backend".into(), "mock".into());
    header.insert("mock".into(), script_path.display().to_string().into());
    let mut default_perception = None;
    if let Some((scene, seed)) = &script.camera.scene {
        let sim = SimRobot::from_scene_file(scene, *seed).map_err(|e| CliError::Rendered(format!("error: {e}")))?;
        let cam = sim.camera();
        // The simulator renders at once: its future is ready on the first poll.
        let mut render = cam.latest();
        let frame = match render.as_mut().poll(&mut std::task::Context::from_waker(std::task::Waker::noop())) {
            std::task::Poll::Ready(f) => f.map_err(|e| CliError::msg(format!("{}: rendering `{}`: {e}", script_path.display(), scene.display())))?,
            std::task::Poll::Pending => return Err(CliError::msg(format!("{}: rendering `{}` did not finish at once", script_path.display(), scene.display()))),
        };
        drop(render);
        mock.mock_camera().set_calibration(cam.calibration());
        mock.mock_camera().set_frame(frame);
        for id in ArmId::ALL {
            mock.set_registration(id, sim.registration(id));
            if let Ok(p) = sim.arm(id).measured_cp() {
                mock.mock_arm(id).set_pose(p);
            }
        }
        header.insert("scene".into(), scene.display().to_string().into());
        header.insert("seed".into(), (*seed).into());
        default_perception = Some(SIM_PERCEPTION);
    }
    // The script's own settings come after the scene's, so they win.
    script.apply(&mock);
    let mock = Arc::new(mock);
    let p = perception(perception_file, default_perception)?.unwrap_or_default();
    let ctx = SkillContext::new(SafeRobot::new(mock.clone())).with_perception(p);
    Ok(Started { ctx, description: format!("mock robot from {}", script_path.display()), sim: None, mock: Some(mock), dvrk: None, header, scene_time_scale: None })
}

/// A dVRK (or `reel sim serve-ros`) over its CRTK ROS 1 topics, described by `--robot FILE`
/// (docs/dvrk.md); connected on `rt`.
pub fn dvrk(robot_file: &Option<PathBuf>, rt: &tokio::runtime::Runtime, perception_file: Option<&Path>) -> Result<Started, CliError> {
    let (robot, description) = rt.block_on(super::dvrk::connect(robot_file))?;
    let p = perception(perception_file, Some(SIM_PERCEPTION))?.unwrap_or_default();
    let ctx = SkillContext::new(SafeRobot::new(robot.clone())).with_perception(p);
    let mut header = Map::new();
    header.insert("backend".into(), "dvrk".into());
    if let Some(f) = robot_file {
        header.insert("robot".into(), f.display().to_string().into());
    }
    Ok(Started { ctx, description, sim: None, mock: None, dvrk: Some(robot), header, scene_time_scale: None })
}

/// The trace header of a run: the tree, its file, the backend, versions and the clock.
pub fn header(tree: &reel_engine::Tree, file: &Path, started: &Started, extra: Map<String, J>) -> Map<String, J> {
    let mut h = Map::new();
    h.insert("tree".into(), tree.name().into());
    h.insert("file".into(), file.display().to_string().into());
    h.insert("nodes".into(), tree.node_count().into());
    h.extend(started.header.clone());
    h.insert("versions".into(), json!({"reel": env!("CARGO_PKG_VERSION")}));
    let clock = tree.clock();
    h.insert("clock".into(), json!({"name": clock.name(), "kind": clock.kind()}));
    h.extend(extra);
    h
}
