//! `select_grasp`: the grasp point on the thread (eqs. 9–12) and the gripper pose and
//! pre-grasp pose (eq. 13), from the `reconstruct` node's estimates.
//!
//! With `reach_depth_bound` (default), the grasp pose's tool tip goes along its approach axis
//! y to the depth of the point's upper depth bound k̄ rather than to the estimated point: the
//! thread is then between the blades wherever it lies within its reliability region, and
//! constraint (10) keeps that depth δs in front of the tissue, so the tips do not pinch it.

use nalgebra::Vector3;
use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry};

use super::SkillContext;
use super::convert::from_isometry;
use crate::manipulation::grasp_selection::SampleM;
use crate::manipulation::{GraspParams, grasp_pose, select_grasp};
use reel_perception::{ThreadEstimate, TissueEstimate};

pub fn register(reg: &mut Registry, _ctx: &SkillContext) {
    let d = GraspParams::default();
    let spec = NodeSpec::condition("select_grasp", "Choose the grasp point on the thread (closest to the needle, far from the tissue, reliable, not steep) and the grasp and pre-grasp poses.")
        .port(PortSpec::typed("thread", Direction::In, Shared::<ThreadEstimate>::port_type()).doc("from reconstruct"))
        .port(PortSpec::typed("tissue", Direction::In, Shared::<TissueEstimate>::port_type()).doc("from reconstruct"))
        .port(PortSpec::typed("alpha", Direction::In, PortType::Float).default(&d.alpha.to_string()).doc("weight of the arc length to the needle"))
        .port(PortSpec::typed("beta", Direction::In, PortType::Float).default(&d.beta.to_string()).doc("weight of the distance to the tissue"))
        .port(PortSpec::typed("safety_margin", Direction::In, PortType::Length).default("1mm").doc("δs above the tissue"))
        .port(PortSpec::typed("min_reliability", Direction::In, PortType::Float).default(&d.min_reliability.to_string()).doc("δr"))
        .port(PortSpec::typed("max_depth_step", Direction::In, PortType::Length).default("0.6mm").doc("δv between neighbouring samples"))
        .port(PortSpec::typed("offset", Direction::In, PortType::Length).default("20mm").doc("δoffset of the pre-grasp point along the gripper y axis"))
        .port(PortSpec::typed("approach", Direction::In, PortType::Choice(&["view", "normal"])).default("view").doc("gripper y axis: eq. 13 (from the view ray) or along the tissue normal (blades parallel to the tissue)"))
        .port(PortSpec::typed("reach_depth_bound", Direction::In, PortType::Bool).default("true").doc("tips to the upper depth bound k̄ instead of the estimate"))
        .port(PortSpec::typed("grasp", Direction::Out, PortType::Pose).doc("grasp pose (camera frame)"))
        .port(PortSpec::typed("pre_grasp", Direction::Out, PortType::Pose).doc("pre-grasp pose (camera frame)"))
        .port(PortSpec::typed("arc_length", Direction::Out, PortType::Length).doc("thread length from the needle to the grasp point"))
        .port(PortSpec::typed("candidates", Direction::Out, PortType::Int).doc("number of samples that met every constraint"));
    reg.add_condition(spec, |_| {
        Ok(Box::new(|p: &Ports| -> Result<bool, ActionError> {
            let thread: Shared<ThreadEstimate> = p.get("thread")?;
            let tissue: Shared<TissueEstimate> = p.get("tissue")?;
            let params = GraspParams {
                alpha: p.get("alpha")?,
                beta: p.get("beta")?,
                safety_margin_m: p.get("safety_margin")?,
                min_reliability: p.get("min_reliability")?,
                max_depth_step_m: p.get("max_depth_step")?,
            };
            let offset: f64 = p.get("offset")?;
            let unit = thread.unit_to_m.unwrap_or(1.0);
            let samples: Vec<SampleM> = thread
                .samples
                .iter()
                .map(|s| SampleM { position: s.position * unit, arc_length: s.arc_length * unit, reliability: s.reliability, depth_upper: s.depth_upper * unit })
                .collect();
            let sel = select_grasp(&samples, &tissue.surface, &params).map_err(ActionError::failure)?;
            let i = sel.best.index;
            let prev = if i > 0 { samples[i - 1].position } else { 2.0 * samples[i].position - samples[(i + 1).min(samples.len() - 1)].position };
            let approach: String = p.get("approach")?;
            let mut pose = if approach == "normal" { crate::manipulation::grasp_pose_normal(samples[i].position, prev, tissue.surface.normal(), offset) } else { grasp_pose(samples[i].position, prev, tissue.surface.normal(), offset) }
                .ok_or_else(|| ActionError::failure("grasp point geometry is degenerate (thread along the line of sight)"))?;
            if p.get::<bool>("reach_depth_bound")? {
                let y = pose.grasp.rotation * Vector3::y();
                let extra_depth = (samples[i].depth_upper - samples[i].position.z).max(0.0);
                // Along y until the depth (z) has grown by the bound; y points into the tissue.
                if y.z > 0.2 {
                    pose.grasp.translation.vector += y * (extra_depth / y.z);
                }
            }
            p.set("grasp", from_isometry(&pose.grasp))?;
            p.set("pre_grasp", from_isometry(&pose.pre_grasp))?;
            p.set("arc_length", sel.best.arc_length_m)?;
            p.set("candidates", sel.candidates.len() as i64)?;
            Ok(true)
        }))
    });
}
