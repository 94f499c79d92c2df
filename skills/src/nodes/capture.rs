//! `capture_stereo`: the latest synchronized rectified stereo pair from the endoscope, on the
//! blackboard as a `StereoFrame` for perception nodes.

use reel_engine::value::Shared;
use reel_engine::{Direction, NodeSpec, PortSpec, PortValue, Ports, Registry, Status};

use super::{SkillContext, add_simple_action, failure};
use reel_engine::ActionError;
use reel_robot::{SafeRobot, StereoFrame};

/// The perception nodes' `frame` input when given, else the latest pair grabbed now.
pub(crate) async fn frame_or_latest(ports: &Ports, robot: &SafeRobot) -> Result<Shared<StereoFrame>, ActionError> {
    Ok(match ports.get_opt("frame")? {
        Some(f) => f,
        None => Shared::new(robot.latest_frame().await.map_err(failure)?),
    })
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("capture_stereo", "Grab the latest rectified stereo pair.")
        .port(PortSpec::typed("frame", Direction::Out, Shared::<StereoFrame>::port_type()).doc("the stereo pair"))
        .resource("camera");
    add_simple_action(reg, spec, ctx, |ctx: SkillContext, ports: Ports| async move {
        let robot = ctx.robot(ports.node_path())?;
        let frame = robot.latest_frame().await.map_err(failure)?;
        ports.set("frame", Shared::new(frame))?;
        Ok(Status::Success)
    });
}
