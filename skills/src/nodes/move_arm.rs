//! `move_arm` (to a camera-frame pose) and `move_arm_by` (a camera-frame translation from the
//! current pose). The path is split into waypoints at most `step` apart (interpolating the
//! orientation), so the arm follows a straight Cartesian line rather than the joint-space path the dVRK's
//! `move_cp` takes between poses (it goes through inverse kinematics), and no single command exceeds the safety filter's step limit. Every waypoint
//! goes through the safety filter and completes on the arm's busy → idle transition; a halt
//! stops the arm at its current setpoint.

use reel_engine::{Direction, FnAction, NodeSpec, PortSpec, PortType, Ports, Registry, Status};

use super::convert::{from_isometry, to_isometry};
use reel_geometry::frames::{interpolate, translation_distance};
use super::{ARM, MovingArm, SkillContext, arm_id, failure};

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("move_arm", "Move an arm's tool tip to a camera-frame pose (safety-filtered).")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("psm1 or psm2"))
        .port(PortSpec::typed("goal", Direction::In, PortType::Pose).doc("tool-tip pose in the camera frame"))
        .port(PortSpec::typed("step", Direction::In, PortType::Length).default("20mm").doc("largest distance between waypoints"))
        .port(PortSpec::typed("reached", Direction::Out, PortType::Pose).doc("measured pose after the move"))
        .resource_from_port("arm");
    let c = ctx.clone();
    reg.add_action(spec, move |_| Ok(Box::new(arm_action(c.clone(), |p: &Ports, _current| Ok(to_isometry(&p.get("goal")?))))));

    let spec = NodeSpec::action("move_arm_by", "Translate an arm's tool tip by a camera-frame offset, keeping its orientation.")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("psm1 or psm2"))
        .port(PortSpec::typed("offset", Direction::In, PortType::List(Box::new(PortType::Length))).doc("[dx, dy, dz] in the camera frame (z = depth)"))
        .port(PortSpec::typed("step", Direction::In, PortType::Length).default("20mm").doc("largest distance between waypoints"))
        .port(PortSpec::typed("reached", Direction::Out, PortType::Pose).doc("measured pose after the move"))
        .resource_from_port("arm");
    let c = ctx.clone();
    reg.add_action(spec, move |_| {
        Ok(Box::new(arm_action(c.clone(), |p: &Ports, current: reel_geometry::frames::Pose| {
            let d: Vec<f64> = p.get("offset")?;
            if d.len() != 3 {
                return Err(reel_engine::ActionError::fatal(format!("{}: `offset` needs 3 values, got {}", p.node_path(), d.len())));
            }
            let mut goal = current;
            goal.translation.vector += nalgebra::Vector3::new(d[0], d[1], d[2]);
            Ok(goal)
        })))
    });
}

type GoalFn = fn(&Ports, reel_geometry::frames::Pose) -> Result<reel_geometry::frames::Pose, reel_engine::ActionError>;

/// A move action: compute the goal from the ports (and the current pose), move, report.
/// On halt the arm holds its current setpoint.
fn arm_action(ctx: SkillContext, goal: GoalFn) -> impl reel_engine::Action {
    let moving = MovingArm::default();
    let m2 = moving.clone();
    FnAction::with_cleanup(
        move |ports: Ports| {
            let ctx = ctx.clone();
            let moving = moving.clone();
            async move {
                let _ = arm_id(&ports)?;
                let arm = ctx.arm(&ports)?;
                let current = arm.setpoint_cp().map_err(failure)?;
                let g = goal(&ports, current)?;
                let step: f64 = ports.get("step")?;
                if !(step.is_finite() && step > 0.0) {
                    return Err(reel_engine::ActionError::fatal(format!("{}: `step` must be positive, got {step}", ports.node_path())));
                }
                let n = (translation_distance(&current, &g) / step).ceil().max(1.0) as usize;
                let waypoints: Vec<_> = (1..=n).map(|k| if k == n { g } else { interpolate(&current, &g, k as f64 / n as f64) }).collect();
                // Check the whole path before the first command: a refused path moves nothing.
                let robot = ctx.robot(ports.node_path())?;
                let mut prev = current;
                for w in &waypoints {
                    robot.filter().check_move(&arm.id().to_string(), &prev, w, None).map_err(failure)?;
                    prev = *w;
                }
                moving.start(&arm);
                let mut r = Ok(());
                for waypoint in waypoints {
                    r = arm.move_cp(waypoint).await;
                    if r.is_err() {
                        break;
                    }
                }
                moving.finish();
                r.map_err(failure)?;
                if let Ok(p) = arm.measured_cp() {
                    ports.set("reached", from_isometry(&p))?;
                }
                Ok(Status::Success)
            }
        },
        move || m2.hold_on_halt(),
    )
}
