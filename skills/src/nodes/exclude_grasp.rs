//! `exclude_grasp`: rules a stretch of thread (an arc-length range about a point that failed)
//! and/or a camera-frame point out of grasp selection (docs/method.md §3): after two strands
//! were caught, a pinch, or a grasp that closed on nothing there, `select_grasp` and
//! `next_grasp` choose elsewhere.

use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry};

use super::SkillContext;
use crate::manipulation::GraspExclusions;

pub fn register(reg: &mut Registry, _ctx: &SkillContext) {
    let spec = NodeSpec::condition("exclude_grasp", "Add a stretch of thread (about an arc length) and/or a point to the grasp exclusions, so select_grasp and next_grasp do not choose there again.")
        .port(PortSpec::typed("exclude", Direction::In, Shared::<GraspExclusions>::port_type()).optional().unset_ok().doc("the exclusions so far (none when unset)"))
        .port(PortSpec::typed("arc_length", Direction::In, PortType::Length).optional().doc("centre of the stretch to exclude (arc length from the needle end)"))
        .port(PortSpec::typed("half_width", Direction::In, PortType::Length).default("5mm").doc("half the length of the excluded stretch"))
        .port(PortSpec::typed("point", Direction::In, PortType::Pose).optional().doc("a camera-frame point to exclude (e.g. the grasp that failed)"))
        .port(PortSpec::typed("radius", Direction::In, PortType::Length).default("3mm").doc("radius about `point`"))
        .port(PortSpec::typed("excluded", Direction::Out, Shared::<GraspExclusions>::port_type()).doc("the exclusions with this one added"));
    reg.add_condition(spec, |_| {
        Ok(Box::new(|p: &Ports| -> Result<bool, ActionError> {
            let mut ex: GraspExclusions = p.get_opt::<Shared<GraspExclusions>>("exclude")?.map(|s| (*s).clone()).unwrap_or_default();
            let arc: Option<f64> = p.get_opt("arc_length")?;
            let point: Option<reel_engine::Pose> = p.get_opt("point")?;
            if arc.is_none() && point.is_none() {
                return Err(ActionError::fatal(format!("{}: give `arc_length` or `point` (or both)", p.node_path())));
            }
            if let Some(l) = arc {
                let h: f64 = p.get("half_width")?;
                ex = ex.with_arc_range(l - h, l + h);
            }
            if let Some(pt) = point {
                ex = ex.with_point(pt.xyz_m, p.get("radius")?);
            }
            p.set("excluded", Shared::new(ex))?;
            Ok(true)
        }))
    });
}
