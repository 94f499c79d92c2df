//! `next_grasp`: the next-best grasp after a failure, taken from `select_grasp`'s ranking
//! (docs/method.md §3) outside the excluded stretches and points, without re-imaging: the
//! ranking keeps every candidate's grasp and pre-grasp poses (§4, eq. 13).

use nalgebra::Vector3;
use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortValue, Ports, Registry};

use super::SkillContext;
use super::reasons;
use super::select_grasp::{RankedGrasps, exclusions, outputs, write_choice};
use crate::manipulation::GraspExclusions;

pub fn register(reg: &mut Registry, _ctx: &SkillContext) {
    let spec = NodeSpec::condition("next_grasp", "Take the best grasp candidate of a ranking (from select_grasp) outside the excluded stretches and points, without re-imaging.")
        .port(PortSpec::typed("ranked", Direction::In, Shared::<RankedGrasps>::port_type()).doc("from select_grasp"))
        .port(PortSpec::typed("exclude", Direction::In, Shared::<GraspExclusions>::port_type()).optional().unset_ok().doc("stretches and points ruled out (from exclude_grasp)"));
    reg.add_condition(outputs(spec), |_| {
        Ok(Box::new(|p: &Ports| -> Result<bool, ActionError> {
            let ranked: Shared<RankedGrasps> = p.get("ranked")?;
            let exclude = exclusions(p)?;
            let k = ranked
                .selection
                .candidates
                .iter()
                .zip(&ranked.poses)
                .position(|(c, pose)| pose.is_some() && !exclude.excludes(&Vector3::from(c.position_m), c.arc_length_m))
                .ok_or_else(|| ActionError::failure(format!("no grasp candidate left: all {} candidates are excluded", ranked.selection.candidates.len())).with_code(reasons::NO_CANDIDATE))?;
            write_choice(p, &ranked, k)?;
            Ok(true)
        }))
    });

}
