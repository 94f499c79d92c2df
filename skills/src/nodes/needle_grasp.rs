//! `needle_grasp`: the grasp and pre-grasp poses that take the needle itself on its body
//! (`manipulation::needle_grasp`; docs/method.md §10, "Grasping the needle"), from
//! `locate_needle`'s estimate: `fraction` of the arc from the swage, the needle's plane
//! perpendicular to the jaw, the wire `bite` inside the jaws, the approach from above the
//! tissue (from the arm's side for a needle hanging upright).
//!
//! With the tissue estimate, a grasp whose tips or open blades would come within
//! `safety_margin` of the tissue is refused with `needle_on_tissue` before any arm moves: a
//! needle lying on the tissue cannot be taken without pinching it (lift the thread further
//! and look again). The trees compose the grasp itself from this node, `open_jaw`, `move_arm`
//! (to `via`, the pre-grasp raised along the tissue normal, where the gripper turns: turning on
//! the way down swept the free arm's shaft end into the tissue), `close_jaw` and `jaw_holds`
//! (trees/needle_pickup.yaml, `grasp_needle`).

use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry};
use reel_perception::{NeedleEstimate, TissueEstimate};

use super::convert::from_isometry;
use super::{ARM, SkillContext, reasons};
use crate::manipulation::jaw_footprint::JawGeometry;
use crate::manipulation::needle_grasp::{NeedleArc, NeedleGraspError, needle_grasp};

impl From<&NeedleEstimate> for NeedleArc {
    fn from(n: &NeedleEstimate) -> NeedleArc {
        NeedleArc { centre_m: n.circle.centre, radius_m: n.circle.radius, u: n.circle.u, v: n.circle.v, sweep_rad: n.sweep_rad }
    }
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::condition("needle_grasp", "The grasp and pre-grasp poses that take the needle on its body, the needle's plane perpendicular to the jaw (from locate_needle's estimate).")
        .port(PortSpec::typed("needle", Direction::In, Shared::<NeedleEstimate>::port_type()).doc("from locate_needle"))
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("the arm that will grasp (its base decides the side an upright needle is taken from)"))
        .port(PortSpec::typed("tissue", Direction::In, Shared::<TissueEstimate>::port_type()).optional().doc("the tissue estimate: the approach comes from above it, and a grasp too near it is refused"))
        .port(PortSpec::typed("fraction", Direction::In, PortType::Float).default("0.4").doc("where on the needle: this fraction of the arc from the swage (a third to a half for a throw)"))
        .port(PortSpec::typed("bite", Direction::In, PortType::Length).default("3mm").doc("the wire this far inside the jaws from the tips"))
        .port(PortSpec::typed("offset", Direction::In, PortType::Length).default("10mm").doc("the pre-grasp pose this far back along the approach"))
        .port(PortSpec::typed("safety_margin", Direction::In, PortType::Length).default("1mm").doc("with tissue: the tips and the open blades at least this far above it"))
        .port(PortSpec::typed("open_angle", Direction::In, PortType::Angle).default("40deg").doc("the opening the jaw approaches with (for the blades' clearance)"))
        .port(PortSpec::typed("jaw_length", Direction::In, PortType::Length).default("9mm").doc("the jaw from pivot to tips"))
        .port(PortSpec::typed("rise", Direction::In, PortType::Length).default("20mm").doc("the `via` pose this far above the pre-grasp along the tissue normal"))
        .port(PortSpec::typed("via", Direction::Out, PortType::Pose).doc("the pre-grasp pose raised by `rise`: the gripper turns to the grasp's orientation up there, its shaft clear of the tissue"))
        .port(PortSpec::typed("grasp", Direction::Out, PortType::Pose).doc("tool-tip pose at the grasp (camera frame)"))
        .port(PortSpec::typed("pre_grasp", Direction::Out, PortType::Pose).doc("tool-tip pose before it, back along the approach"))
        .port(PortSpec::typed("arc_from_swage", Direction::Out, PortType::Length).doc("where the jaw closes, along the arc from the swage"));
    let ctx = ctx.clone();
    reg.add_condition(spec, move |_| {
        let ctx = ctx.clone();
        Ok(Box::new(move |p: &Ports| -> Result<bool, ActionError> {
            let needle: Shared<NeedleEstimate> = p.get("needle")?;
            let tissue: Option<Shared<TissueEstimate>> = p.get_opt("tissue")?;
            let arm = ctx.arm(p)?;
            let base = arm.registration().camera_t_base.translation.vector;
            let normal = tissue.as_ref().map_or(-nalgebra::Vector3::z(), |t| t.surface.normal());
            let fraction: f64 = p.get("fraction")?;
            let g = needle_grasp(&NeedleArc::from(&*needle), fraction, p.get("bite")?, p.get("offset")?, normal, base).map_err(|e| {
                let code = match e {
                    NeedleGraspError::Fraction(_) => reasons::INVALID_PARAMETER,
                    NeedleGraspError::Degenerate { .. } => reasons::DEGENERATE_GEOMETRY,
                };
                ActionError::failure(format!("{}: {e}", p.node_path())).with_code(code)
            })?;
            if let Some(t) = &tissue {
                let margin: f64 = p.get("safety_margin")?;
                let jaw = JawGeometry { length_m: p.get("jaw_length")?, width_m: 0.0, open_rad: p.get("open_angle")? };
                let clear = jaw.clearance(&g.pose.grasp, &t.surface).min(t.surface.clearance(&g.wire_m));
                if clear < margin {
                    return Err(ActionError::failure(format!(
                        "{}: the needle lies too near the tissue to take: at its grasp point {:.1} mm along the arc the jaw would come {:.1} mm above the tissue (at least {:.1} mm); lift the thread further and look again",
                        p.node_path(),
                        g.arc_from_swage_m * 1e3,
                        clear * 1e3,
                        margin * 1e3
                    ))
                    .with_code(reasons::NEEDLE_ON_TISSUE));
                }
            }
            let mut via = g.pose.pre_grasp;
            via.translation.vector += p.get::<f64>("rise")? * normal.try_normalize(1e-12).unwrap_or(-nalgebra::Vector3::z());
            p.set("via", from_isometry(&via))?;
            p.set("grasp", from_isometry(&g.pose.grasp))?;
            p.set("pre_grasp", from_isometry(&g.pose.pre_grasp))?;
            p.set("arc_from_swage", g.arc_from_swage_m)?;
            Ok(true)
        }))
    });
}
