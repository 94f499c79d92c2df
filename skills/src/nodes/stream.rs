//! Streaming a path of gripper poses as `servo_cp` setpoints paced by the robot's clock
//! (`Robot::sleep`: simulated time on the simulator, virtual time on the mock), for the motion
//! skills of docs/method.md §5–7 (`circular_lift`, `direct_lift`, `lengthen`, `fishing`).
//!
//! Every setpoint goes through the safety filter ([`reel_robot::SafeArm::servo_cp`]), and the
//! whole path is checked against it before the first one is sent, so a refused path does not
//! move the arm at all. After the last setpoint the node waits (at most `settle`) until the
//! measured pose reaches it. A halt drops the stream between two setpoints and the node's
//! cleanup holds the arm where it is ([`super::MovingArm`]).

use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, Ports};
use reel_geometry::frames::{Pose, translation_distance};
use reel_robot::{SafeArm, SafeRobot};

use super::{ARM, MovingArm, failure, reasons};

/// How fast and how densely a path is streamed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamParams {
    /// Gripper speed along the path (m/s).
    pub speed_m_s: f64,
    /// Setpoint rate (Hz of robot time).
    pub rate_hz: f64,
    /// Longest wait for the arm to reach the last setpoint (s).
    pub settle_s: f64,
}

impl StreamParams {
    /// Distance between setpoints (m).
    pub fn step_m(&self) -> f64 {
        self.speed_m_s / self.rate_hz
    }

    /// From the `speed`, `rate_hz` and `settle` ports.
    pub fn from_ports(p: &Ports) -> Result<Self, ActionError> {
        let s = StreamParams { speed_m_s: p.get("speed_m_s")?, rate_hz: p.get("rate_hz")?, settle_s: p.get::<std::time::Duration>("settle")?.as_secs_f64() };
        if !(s.speed_m_s.is_finite() && s.speed_m_s > 0.0) {
            return Err(ActionError::failure(format!("{}: `speed_m_s` must be positive, got {}", p.node_path(), s.speed_m_s)).with_code(reasons::INVALID_PARAMETER));
        }
        if !(s.rate_hz.is_finite() && s.rate_hz >= MIN_RATE_HZ) {
            return Err(ActionError::failure(format!("{}: `rate_hz` must be at least {MIN_RATE_HZ} Hz, got {}", p.node_path(), s.rate_hz)).with_code(reasons::INVALID_PARAMETER));
        }
        Ok(s)
    }
}

/// The lowest setpoint rate the motion skills stream at.
pub const MIN_RATE_HZ: f64 = 100.0;

/// The ports every streaming motion node has: `arm`, `speed_m_s`, `rate_hz`, `settle` and the
/// `reached` output; the node holds the arm as its resource.
pub fn motion_ports(spec: NodeSpec, default_speed_m_s: &str) -> NodeSpec {
    spec.port(PortSpec::typed("arm", Direction::In, ARM).doc("psm1 or psm2"))
        .port(PortSpec::typed("speed_m_s", Direction::In, PortType::Float).default(default_speed_m_s).doc("gripper speed along the path (m/s)"))
        .port(PortSpec::typed("rate_hz", Direction::In, PortType::Float).default("100").doc("servo_cp setpoints per second of robot time (at least 100)"))
        .port(PortSpec::typed("settle", Direction::In, PortType::Duration).default("1s").doc("longest wait for the arm to reach the last setpoint"))
        .port(PortSpec::typed("reached", Direction::Out, PortType::Pose).doc("measured pose at the end"))
        .resource_from_port("arm")
}

/// Checks every setpoint of `path` (from the arm's current setpoint) against the safety filter.
pub fn check_path(robot: &SafeRobot, arm: &SafeArm, path: &[Pose], params: &StreamParams) -> Result<(), ActionError> {
    let tissue = robot.tissue();
    let mut prev = arm.setpoint_cp().map_err(failure)?;
    let dt = 1.0 / params.rate_hz;
    for sp in path {
        robot.filter().check_servo(arm.id().name(), &prev, sp, dt, tissue.as_deref()).map_err(failure)?;
        prev = *sp;
    }
    Ok(())
}

/// Streams `path` (checked first), then waits for the arm to reach its end.
pub(crate) async fn stream_path(robot: &SafeRobot, arm: &SafeArm, path: &[Pose], params: &StreamParams, moving: &MovingArm) -> Result<(), ActionError> {
    check_path(robot, arm, path, params)?;
    let dt = 1.0 / params.rate_hz;
    moving.start(arm);
    let r = async {
        for sp in path {
            arm.servo_cp(*sp).map_err(failure)?;
            robot.sleep(dt).await;
        }
        settle(robot, arm, path.last(), params).await
    }
    .await;
    moving.finish();
    r
}

/// Waits until the measured pose is within 0.2 mm of `goal`, at most `settle_s`.
async fn settle(robot: &SafeRobot, arm: &SafeArm, goal: Option<&Pose>, params: &StreamParams) -> Result<(), ActionError> {
    let Some(goal) = goal else { return Ok(()) };
    let dt = 1.0 / params.rate_hz;
    let deadline = robot.now_s() + params.settle_s;
    loop {
        let d = translation_distance(&arm.measured_cp().map_err(failure)?, goal);
        if d < 2e-4 {
            return Ok(());
        }
        if robot.now_s() >= deadline {
            return Err(ActionError::failure(format!("{}: {:.1} mm short of the last setpoint {:.2} s after it was sent", arm.id(), d * 1e3, params.settle_s)).with_code(reasons::TIMEOUT));
        }
        robot.sleep(dt).await;
    }
}

/// Plans a node's path from its ports, the robot, the arm's current setpoint and the distance
/// between setpoints; it may write outputs (the lift's radius, the clipped distance).
pub type PlanFn = fn(&Ports, &SafeRobot, Pose, f64) -> Result<Vec<Pose>, ActionError>;

/// Registers a streaming motion action: plan, check, stream, settle, write `reached`; a halt
/// holds the arm.
pub fn register_motion(reg: &mut reel_engine::Registry, ctx: &super::SkillContext, spec: NodeSpec, plan: PlanFn) {
    let ctx = ctx.clone();
    reg.add_action(spec, move |_| {
        let ctx = ctx.clone();
        let moving = MovingArm::default();
        let m2 = moving.clone();
        Ok(Box::new(reel_engine::FnAction::with_cleanup(
            move |ports: Ports| {
                let ctx = ctx.clone();
                let moving = moving.clone();
                async move {
                    let robot = ctx.robot(ports.node_path())?;
                    let arm = ctx.arm(&ports)?;
                    let params = StreamParams::from_ports(&ports)?;
                    let start = arm.setpoint_cp().map_err(failure)?;
                    let path = plan(&ports, &robot, start, params.step_m())?;
                    stream_path(&robot, &arm, &path, &params, &moving).await?;
                    ports.set("reached", super::convert::from_isometry(&arm.measured_cp().map_err(failure)?))?;
                    Ok(reel_engine::Status::Success)
                }
            },
            move || m2.hold_on_halt(),
        )))
    });
}

/// The needle end p_1 (camera frame, m): the `needle_end` port if given, else the first
/// sample of the `thread` estimate (the needle end of the thread, docs/method.md §1).
pub fn needle_end(p: &Ports) -> Result<nalgebra::Vector3<f64>, ActionError> {
    if let Some(pose) = p.get_opt::<reel_engine::Pose>("needle_end")? {
        return Ok(nalgebra::Vector3::from(pose.xyz_m));
    }
    let Some(thread) = p.get_opt::<reel_engine::value::Shared<reel_perception::ThreadEstimate>>("thread")? else {
        return Err(ActionError::fatal(format!("{}: give `thread` or `needle_end`", p.node_path())));
    };
    let unit = thread.unit_to_m.unwrap_or(1.0);
    thread.samples.first().map(|s| s.position * unit).ok_or_else(|| ActionError::failure(format!("{}: the thread estimate has no samples", p.node_path())).with_code(reasons::PERCEPTION))
}

/// The tissue normal n (unit, out of the tissue), from the `tissue` estimate.
pub fn tissue_normal(p: &Ports) -> Result<nalgebra::Vector3<f64>, ActionError> {
    let tissue: reel_engine::value::Shared<reel_perception::TissueEstimate> = p.get("tissue")?;
    Ok(tissue.surface.normal())
}

/// The `thread`, `needle_end` and `tissue` inputs of the lifts and fishing.
pub fn geometry_ports(spec: NodeSpec) -> NodeSpec {
    use reel_engine::PortValue;
    spec.port(PortSpec::typed("thread", Direction::In, reel_engine::value::Shared::<reel_perception::ThreadEstimate>::port_type()).optional().doc("the thread estimate; its first sample is the needle end p1"))
        .port(PortSpec::typed("needle_end", Direction::In, PortType::Pose).optional().doc("p1, overriding the thread's needle end (e.g. from a needle locator)"))
        .port(PortSpec::typed("tissue", Direction::In, reel_engine::value::Shared::<reel_perception::TissueEstimate>::port_type()).doc("the tissue estimate; its mean normal is n"))
}
