//! `direct_lift`: the paper's baseline for the circular lift (docs/method.md §5): the gripper
//! goes straight up along the tissue normal n from the grasp, keeping its orientation, to the
//! height above the needle end that `circular_lift` ends at (|v| along n), so the two can be
//! compared on the same scene (the needle drags with this one). Streamed like `circular_lift`.

use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, Ports, Registry};
use reel_geometry::frames::Pose;
use reel_robot::SafeRobot;

use super::stream::{geometry_ports, motion_ports, needle_end, register_motion, tissue_normal};
use super::{SkillContext, failure};
use crate::manipulation::lift::{direct_lift_offset, straight_path};

fn plan(p: &Ports, _robot: &SafeRobot, start: Pose, step_m: f64) -> Result<Vec<Pose>, ActionError> {
    let offset = direct_lift_offset(start, needle_end(p)?, tissue_normal(p)?).map_err(failure)?;
    p.set("distance", offset.norm())?;
    straight_path(start, offset, step_m).map_err(failure)
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("direct_lift", "Lift the grasped thread straight along the tissue normal to the height the circular lift ends at (the paper's baseline, docs/method.md §5).");
    let spec = geometry_ports(motion_ports(spec, "0.01")).port(PortSpec::typed("distance", Direction::Out, PortType::Length).doc("how far the gripper rose along n"));
    register_motion(reg, ctx, spec, plan);
}
