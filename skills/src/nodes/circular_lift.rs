//! `circular_lift`: docs/method.md §5, eqs. 14–16. From the grasp, the gripper moves on the arc
//! of radius |v| about the needle end p_1 (v = p_grasp − p_1) to p_1 + |v|·n, its orientation
//! turning by the same fraction of ΔR = AxisAngle(unit(v̂ × n), arccos(v̂·n)) as its position
//! along the arc, so the thread between the needle and the gripper swings up without dragging
//! the needle. Streamed as `servo_cp` setpoints (100 Hz of robot time by default), every one
//! through the safety filter; a halt holds the arm.

use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, Ports, Registry};
use reel_geometry::frames::Pose;
use reel_robot::SafeRobot;

use super::stream::{geometry_ports, motion_ports, needle_end, register_motion, tissue_normal};
use super::{SkillContext, failure};
use crate::manipulation::lift::CircularLift;

fn plan(p: &Ports, _robot: &SafeRobot, start: Pose, step_m: f64) -> Result<Vec<Pose>, ActionError> {
    let lift = CircularLift::new(start, needle_end(p)?, tissue_normal(p)?).map_err(failure)?;
    p.set("radius", lift.radius_m())?;
    p.set("angle", lift.angle_rad)?;
    lift.path(step_m).map_err(failure)
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("circular_lift", "Lift the grasped thread on the arc about the needle end to straight above it along the tissue normal, turning the gripper with it (docs/method.md §5).");
    let spec = geometry_ports(motion_ports(spec, "0.01"))
        .port(PortSpec::typed("radius", Direction::Out, PortType::Length).doc("|v|, the arc's radius (grasp point to needle end)"))
        .port(PortSpec::typed("angle", Direction::Out, PortType::Angle).doc("φ, the angle the thread turns through"));
    register_motion(reg, ctx, spec, plan);
}
