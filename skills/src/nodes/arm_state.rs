//! Conditions on arms: `jaw_holds` (the jaw stopped above `min_angle` when closed, so it
//! holds something; otherwise it fails with reason code `code`, `empty_grasp` by default; with
//! `max_angle`, a jaw stopped wider than that holds something thicker than a thread, tissue,
//! and fails with `tissue_pinch`: a closed 9 mm jaw on a 0.3 mm suture stops below 4° unless
//! the thread sits within 5 mm of the pivot, on a bite of tissue that stays 1–2 mm thick above
//! 6°; the simulator crushes pinched tissue thin, so there it does not fire), `arm_pose` (writes the measured camera-frame pose), `closest_arm`
//! (which PSM's base is nearer a target, for choosing the arm that reaches it) and `other_arm`
//! (the PSM that is not the given one: the free gripper beside the holder).

use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, Ports, Registry};

use super::convert::from_isometry;
use super::{ARM, SkillContext, failure};

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::condition("jaw_holds", "Succeed when the arm's jaw is stopped above `min_angle` (something between the jaws).")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("psm1 or psm2"))
        .port(PortSpec::typed("min_angle", Direction::In, PortType::Angle).default("-10deg").doc("a closed empty jaw goes below this"))
        .port(PortSpec::typed("max_angle", Direction::In, PortType::Angle).optional().doc("a jaw stopped above this holds tissue (`tissue_pinch`)"))
        .port(PortSpec::typed("code", Direction::In, PortType::String).default(super::reasons::EMPTY_GRASP).reason_codes().doc("the reason code of the failure when the jaw holds nothing (`slipped` after a lift)"));
    let c = ctx.clone();
    reg.add_condition(spec, move |_| {
        let c = c.clone();
        Ok(Box::new(move |p: &Ports| -> Result<bool, ActionError> {
            let arm = c.arm(p)?;
            let min: f64 = p.get("min_angle")?;
            let angle = arm.jaw_measured().map_err(failure)?;
            if let Some(max) = p.get_opt::<f64>("max_angle")?
                && angle > max
            {
                return Err(ActionError::failure(format!("{}: the jaw stopped at {:.1}°, above {:.1}°: something thicker than the thread between the blades (tissue)", arm.id(), angle.to_degrees(), max.to_degrees())).with_code(super::reasons::TISSUE_PINCH));
            }
            if angle > min {
                return Ok(true);
            }
            let code: String = p.get("code")?;
            Err(ActionError::failure(format!("{}: the jaw is at {:.1}°, below {:.1}°: nothing between the blades", arm.id(), angle.to_degrees(), min.to_degrees())).with_code(code))
        }))
    });

    let spec = NodeSpec::condition("closest_arm", "Write to `arm` the PSM whose base (from its registration) is nearest `pose`.")
        .port(PortSpec::typed("pose", Direction::In, PortType::Pose).doc("target pose (camera frame)"))
        .port(PortSpec::typed("arm", Direction::Out, ARM).doc("psm1 or psm2"));
    let c = ctx.clone();
    reg.add_condition(spec, move |_| {
        let c = c.clone();
        Ok(Box::new(move |p: &Ports| -> Result<bool, ActionError> {
            let robot = c.robot(p.node_path())?;
            let target = super::convert::to_isometry(&p.get("pose")?).translation.vector;
            let dist = |id: reel_robot::ArmId| (robot.arm(id).registration().camera_t_base.translation.vector - target).norm();
            let best = reel_robot::ArmId::ALL.into_iter().min_by(|a, b| dist(*a).total_cmp(&dist(*b))).unwrap_or(reel_robot::ArmId::Psm1);
            p.set("arm", best.name().to_ascii_lowercase())?;
            Ok(true)
        }))
    });

    let spec = NodeSpec::condition("other_arm", "Write to `other` the PSM that is not `arm` (the free gripper beside a holder).")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("psm1 or psm2"))
        .port(PortSpec::typed("other", Direction::Out, ARM).doc("the other one"));
    reg.add_condition(spec, move |_| {
        Ok(Box::new(move |p: &Ports| -> Result<bool, ActionError> {
            let id = super::arm_id(p)?;
            p.set("other", id.other().name().to_ascii_lowercase())?;
            Ok(true)
        }))
    });

    let spec = NodeSpec::condition("arm_pose", "Write the arm's measured tool-tip pose (camera frame) to `pose`.")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("psm1 or psm2"))
        .port(PortSpec::typed("pose", Direction::Out, PortType::Pose).doc("measured pose"));
    let c = ctx.clone();
    reg.add_condition(spec, move |_| {
        let c = c.clone();
        Ok(Box::new(move |p: &Ports| -> Result<bool, ActionError> {
            let arm = c.arm(p)?;
            p.set("pose", from_isometry(&arm.measured_cp().map_err(failure)?))?;
            Ok(true)
        }))
    });
}
