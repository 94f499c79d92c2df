//! `lengthen`: docs/method.md §6. With the thread hanging along the tissue normal n, the
//! gripper translates along n by d_l (`distance`), clipped so it ends at most `h_workspace`
//! above the tissue, measured along n from the nearest tissue point (not along the camera's z,
//! which is depth). Streamed as `servo_cp` setpoints through the safety filter; a halt holds
//! the arm. A gripper already at h_workspace does not move.

use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry};
use reel_engine::value::Shared;
use reel_geometry::frames::Pose;
use reel_perception::TissueEstimate;
use reel_robot::SafeRobot;

use super::stream::{motion_ports, register_motion};
use super::{SkillContext, failure};
use crate::manipulation::lift::{lengthen_distance, straight_path};

fn plan(p: &Ports, _robot: &SafeRobot, start: Pose, step_m: f64) -> Result<Vec<Pose>, ActionError> {
    let tissue: Shared<TissueEstimate> = p.get("tissue")?;
    let n = tissue.surface.normal();
    let height = tissue.surface.clearance(&start.translation.vector);
    let d = lengthen_distance(height, p.get("distance")?, p.get("h_workspace")?).map_err(failure)?;
    p.set("moved", d)?;
    p.set("height", height + d)?;
    if d <= 0.0 {
        return Ok(Vec::new());
    }
    straight_path(start, n * d, step_m).map_err(failure)
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("lengthen", "Raise the gripper along the tissue normal by `distance`, at most to `h_workspace` above the tissue (docs/method.md §6).")
        .port(PortSpec::typed("tissue", Direction::In, Shared::<TissueEstimate>::port_type()).doc("the tissue estimate: n and the height above it"))
        .port(PortSpec::typed("distance", Direction::In, PortType::Length).default("30mm").doc("d_l, how far to raise the gripper along n"))
        .port(PortSpec::typed("h_workspace", Direction::In, PortType::Length).default("60mm").doc("the highest the gripper may end above the tissue, along n"));
    let spec = motion_ports(spec, "0.01")
        .port(PortSpec::typed("moved", Direction::Out, PortType::Length).doc("the distance after clipping"))
        .port(PortSpec::typed("height", Direction::Out, PortType::Length).doc("the gripper's height above the tissue along n at the end"));
    register_motion(reg, ctx, spec, plan);
}
