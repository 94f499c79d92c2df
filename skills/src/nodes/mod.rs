//! The skills as behaviour-tree nodes: ports, resources and registration.
//!
//! [`register`] adds every skill to an engine [`Registry`] and puts the registry on the robot's
//! clock ([`clock::RobotClock`]). Nodes that command the robot take it from the
//! [`SkillContext`]; without one (for `reel check` and `reel schema`) the nodes still load and
//! type-check, and fail with a clear error if run.
//!
//! | node | file |
//! |---|---|
//! | `enable_arm` | [`enable_arm`] |
//! | `move_arm`, `move_arm_by` | [`move_arm`] |
//! | `open_jaw`, `close_jaw` | [`jaw`] |
//! | `jaw_holds`, `arm_pose`, `closest_arm` | [`arm_state`] |
//! | `capture_stereo` | [`capture`] |
//! | `reconstruct` | [`reconstruct`] |
//! | `locate_needle` | [`locate_needle`] |
//! | `select_grasp` | [`select_grasp`] |
//! | `next_grasp` | [`next_grasp`] |
//! | `exclude_grasp` | [`exclude_grasp`] |
//! | `circular_lift` | [`circular_lift`] |
//! | `direct_lift` | [`direct_lift`] |
//! | `lengthen` | [`lengthen`] |
//! | `fishing` | [`fishing`] |

pub mod arm_state;
pub mod capture;
pub mod circular_lift;
pub mod clock;
pub mod convert;
pub mod direct_lift;
pub mod enable_arm;
pub mod exclude_grasp;
pub mod grasp_picture;
pub mod fishing;
pub mod fishing_picture;
pub mod jaw;
pub mod lengthen;
pub mod locate_needle;
pub mod move_arm;
pub mod needle_grasp;
pub mod next_grasp;
pub mod reasons;
pub mod reconstruct;
pub mod robot_adapters;
pub mod select_grasp;
pub mod stream;
pub mod thread_in_cone;
pub mod thread_in_jaw;
pub mod tool_mask;
pub mod view_pose;

use reel_engine::{ActionError, PortType, Ports, Registry};

use reel_robot::{ArmId, SafeArm, SafeRobot};

/// What skill nodes need from the outside world.
#[derive(Clone, Default)]
pub struct SkillContext {
    /// The robot behind the safety filter; `None` for checking trees without a backend.
    pub robot: Option<SafeRobot>,
    /// Perception settings (thread appearance etc.) for `reconstruct`.
    pub perception: reel_perception::ReconstructConfig,
    reconstructor: std::sync::Arc<std::sync::OnceLock<Result<std::sync::Arc<reel_perception::Reconstructor>, String>>>,
    /// Where `reconstruct` writes a picture of every attempt (`reel run --record DIR`).
    pub recording: Option<std::sync::Arc<PerceptionRecording>>,
    /// Run CPU-bound work (perception) inline in the tree's own polling instead of on tokio's
    /// blocking pool. Set for backends whose time is simulated: while perception computes on
    /// another thread, other actions would go on stepping the simulation by an amount that
    /// depends on the machine's load; inline, the same tree, scene and seed give the same run.
    pub inline_compute: bool,
}

/// A directory receiving one numbered picture per reconstruction attempt
/// (`reconstruct_001.png`, …; see [`reel_perception::overlay`]).
#[derive(Debug)]
pub struct PerceptionRecording {
    pub dir: std::path::PathBuf,
    written: std::sync::atomic::AtomicUsize,
    /// Pictures of other kinds (`select_grasp`, `fishing`), counted per kind.
    named: std::sync::Mutex<std::collections::BTreeMap<String, usize>>,
}

impl PerceptionRecording {
    pub fn new(dir: impl Into<std::path::PathBuf>) -> Self {
        PerceptionRecording { dir: dir.into(), written: Default::default(), named: Default::default() }
    }

    /// The next picture's file stem (numbered from 1).
    pub fn next_stem(&self) -> String {
        let n = self.written.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        format!("reconstruct_{n:03}")
    }

    /// The next grasp-selection picture's file stem (`select_grasp_001`, …).
    pub fn next_grasp_stem(&self) -> String {
        self.next_named("select_grasp")
    }

    /// How many grasp selections were recorded.
    pub fn grasp_count(&self) -> usize {
        self.named_count("select_grasp")
    }

    /// The next file stem of a kind of picture (`fishing_001`, …), numbered per kind from 1.
    pub fn next_named(&self, kind: &str) -> String {
        let mut c = self.named.lock().unwrap_or_else(|p| p.into_inner());
        let n = c.entry(kind.to_string()).or_insert(0);
        *n += 1;
        format!("{kind}_{:03}", *n)
    }

    /// How many pictures of a kind were recorded.
    pub fn named_count(&self, kind: &str) -> usize {
        self.named.lock().unwrap_or_else(|p| p.into_inner()).get(kind).copied().unwrap_or(0)
    }

    /// How many attempts were recorded.
    pub fn count(&self) -> usize {
        self.written.load(std::sync::atomic::Ordering::Relaxed)
    }
}

impl SkillContext {
    /// Skills on `robot`; CPU-bound work runs inline when its time is simulated.
    pub fn new(robot: SafeRobot) -> Self {
        let inline_compute = reel_engine::Clock::kind(&clock::RobotClock::new(robot.backend().clone())) == reel_engine::ClockKind::Simulated;
        SkillContext { robot: Some(robot), inline_compute, ..Default::default() }
    }

    /// The clock of the robot (the wall clock without one).
    pub fn clock(&self) -> std::sync::Arc<dyn reel_engine::Clock> {
        match &self.robot {
            Some(r) => std::sync::Arc::new(clock::RobotClock::new(r.backend().clone())),
            None => reel_engine::WallClock::shared(),
        }
    }

    /// With perception settings (e.g. the simulator's coloured thread).
    pub fn with_perception(mut self, config: reel_perception::ReconstructConfig) -> Self {
        self.perception = config;
        self.reconstructor = Default::default();
        self
    }

    /// With a picture of every reconstruction attempt written to `dir`.
    pub fn with_recording(mut self, dir: impl Into<std::path::PathBuf>) -> Self {
        self.recording = Some(std::sync::Arc::new(PerceptionRecording::new(dir)));
        self
    }

    /// The shared reconstructor, made on first use.
    pub fn reconstructor(&self) -> Result<std::sync::Arc<reel_perception::Reconstructor>, String> {
        self.reconstructor.get_or_init(|| reconstruct::make(&self.perception)).clone()
    }

    /// The robot, or a fatal error naming the node.
    pub fn robot(&self, node: &str) -> Result<SafeRobot, ActionError> {
        self.robot.clone().ok_or_else(|| ActionError::fatal(format!("{node}: this skill needs a robot and the run has none (`--backend none`, or skills registered without a robot): run it on the simulator (`reel run`'s default), `--mock FILE` or `--backend dvrk`")))
    }

    /// The arm named by the node's `arm` port.
    pub fn arm(&self, ports: &Ports) -> Result<SafeArm, ActionError> {
        let id = arm_id(ports)?;
        Ok(self.robot(ports.node_path())?.arm(id))
    }
}

/// The type of `arm` ports.
pub const ARM: PortType = PortType::Choice(&["psm1", "psm2"]);

/// Reads the `arm` port.
pub fn arm_id(ports: &Ports) -> Result<ArmId, ActionError> {
    let s: String = ports.get("arm")?;
    match s.to_ascii_lowercase().as_str() {
        "psm1" => Ok(ArmId::Psm1),
        "psm2" => Ok(ArmId::Psm2),
        other => Err(ActionError::fatal(format!("{}: unknown arm `{other}` (psm1 or psm2)", ports.node_path()))),
    }
}

/// Registers an action without cleanup whose work gets the context and the ports.
pub(crate) fn add_simple_action<F, Fut>(reg: &mut Registry, spec: reel_engine::NodeSpec, ctx: &SkillContext, work: F)
where
    F: Fn(SkillContext, Ports) -> Fut + Clone + Send + Sync + 'static,
    Fut: std::future::Future<Output = Result<reel_engine::Status, ActionError>> + Send + 'static,
{
    let ctx = ctx.clone();
    reg.add_action(spec, move |_| {
        let (ctx, work) = (ctx.clone(), work.clone());
        Ok(Box::new(reel_engine::FnAction::new(move |ports: Ports| work(ctx.clone(), ports))))
    });
}

/// The arm a running motion command moves, so the action's halt can hold it (stop at the
/// current setpoint). Shared by the work future and the cleanup.
#[derive(Clone, Default)]
pub(crate) struct MovingArm(std::sync::Arc<std::sync::Mutex<Option<SafeArm>>>);

impl MovingArm {
    fn slot(&self) -> std::sync::MutexGuard<'_, Option<SafeArm>> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
    /// The command on `arm` starts.
    pub(crate) fn start(&self, arm: &SafeArm) {
        *self.slot() = Some(arm.clone());
    }
    /// The command finished (nothing to hold on a later halt).
    pub(crate) fn finish(&self) {
        self.slot().take();
    }
    /// The cleanup: hold the arm if a command was running.
    pub(crate) fn hold_on_halt(&self) -> impl std::future::Future<Output = ()> + Send + use<> {
        let arm = self.slot().take();
        async move {
            if let Some(arm) = arm {
                let _ = arm.hold();
            }
        }
    }
}

/// Errors are failures of the node (a tree may recover), with the message in the trace and
/// their reason code ([`reasons`]) beside it.
pub(crate) fn failure<E: reasons::ReasonCode + std::fmt::Display>(e: E) -> ActionError {
    let code = e.reason_code();
    ActionError::failure(e).with_code(code)
}

/// Registers every skill node, on the robot's clock.
pub fn register(registry: &mut Registry, ctx: SkillContext) {
    registry.set_clock(ctx.clock());
    registry.add_reason_codes(reasons::CODES);
    summaries();
    enable_arm::register(registry, &ctx);
    move_arm::register(registry, &ctx);
    jaw::register(registry, &ctx);
    arm_state::register(registry, &ctx);
    capture::register(registry, &ctx);
    reconstruct::register(registry, &ctx);
    locate_needle::register(registry, &ctx);
    thread_in_jaw::register(registry, &ctx);
    thread_in_cone::register(registry, &ctx);
    needle_grasp::register(registry, &ctx);
    view_pose::register(registry, &ctx);
    select_grasp::register(registry, &ctx);
    next_grasp::register(registry, &ctx);
    exclude_grasp::register(registry, &ctx);
    circular_lift::register(registry, &ctx);
    direct_lift::register(registry, &ctx);
    lengthen::register(registry, &ctx);
    fishing::register(registry, &ctx);
}

/// How traces and views show the domain values skills put on the blackboard.
fn summaries() {
    use reel_engine::value::register_summary;
    register_summary::<reel_robot::StereoFrame>(|f| format!("{}x{} stereo pair at {:.3} s", f.left.width, f.left.height, f.stamp_s));
    register_summary::<reel_perception::ThreadEstimate>(|t| {
        let unit = t.unit_to_m.unwrap_or(1.0);
        format!("thread {:.1} mm, {} samples, {} keypoints", t.length * unit * 1e3, t.samples.len(), t.regions.len())
    });
    register_summary::<reel_perception::NeedleEstimate>(|n| {
        let s = n.swage_m * 1e3;
        format!("needle of radius {:.1} mm, arc {:.0}°, swage at [{:.1}, {:.1}, {:.1}] mm, {} points", n.radius_m * 1e3, n.sweep_rad.to_degrees(), s.x, s.y, s.z, n.points_m.len())
    });
    register_summary::<reel_perception::TissueEstimate>(|t| format!("tissue surface, {} points", t.surface.len()));
}
