//! `view_pose`: where an arm shows the camera what hangs from its jaw — its tool tip `height`
//! above the tissue on the camera's optical axis, its orientation kept. After fishing the holder
//! is at the top of the workspace, often at the image's edge or past it, with the needle
//! hanging below; brought there, the needle hangs whole in the middle of the view for
//! `locate_needle` (docs/method.md §10, "Grasping the needle").
//!
//! The point on the axis is found on the tissue estimate: its point nearest the optical axis
//! (in the image: nearest the principal point), raised by `height` along the tissue normal.

use nalgebra::{Isometry3, Translation3, Vector3};
use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry};
use reel_perception::TissueEstimate;

use super::convert::from_isometry;
use super::{ARM, SkillContext, failure};

/// The tissue point nearest the optical axis (the camera frame's +z; metres) raised by
/// `height_m` along the tissue normal `n` (towards the camera).
pub fn point_on_axis(points: &[Vector3<f64>], n: &Vector3<f64>, height_m: f64) -> Option<Vector3<f64>> {
    let q = points.iter().filter(|p| p.z > 0.0).min_by(|a, b| (a.xy() / a.z).norm_squared().total_cmp(&(b.xy() / b.z).norm_squared()))?;
    Some(q + height_m * n.try_normalize(1e-12)?)
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::condition("view_pose", "The arm's tool tip moved onto the camera's optical axis, `height` above the tissue, its orientation kept: where what hangs from its jaw is seen whole.")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("psm1 or psm2"))
        .port(PortSpec::typed("tissue", Direction::In, Shared::<TissueEstimate>::port_type()).doc("the tissue estimate"))
        .port(PortSpec::typed("height", Direction::In, PortType::Length).default("45mm").doc("the tips' height above the tissue (the needle hanging below must clear it)"))
        .port(PortSpec::typed("pose", Direction::Out, PortType::Pose).doc("the goal for move_arm (camera frame)"));
    let ctx = ctx.clone();
    reg.add_condition(spec, move |_| {
        let ctx = ctx.clone();
        Ok(Box::new(move |p: &Ports| -> Result<bool, ActionError> {
            let arm = ctx.arm(p)?;
            let tissue: Shared<TissueEstimate> = p.get("tissue")?;
            let height: f64 = p.get("height")?;
            let now = arm.measured_cp().map_err(failure)?;
            let at = point_on_axis(tissue.surface.points(), &tissue.surface.normal(), height).ok_or_else(|| ActionError::failure(format!("{}: the tissue estimate has no point in front of the camera", p.node_path())).with_code(super::reasons::PERCEPTION))?;
            p.set("pose", from_isometry(&Isometry3::from_parts(Translation3::from(at), now.rotation)))?;
            Ok(true)
        }))
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_point_is_above_the_tissue_point_on_the_axis() {
        // a tissue plane 100 mm in front of the camera, tilted; normal towards the camera
        let n = Vector3::new(0.3, 0.0, -1.0).normalize();
        let pts: Vec<Vector3<f64>> = (-20..=20).flat_map(|i| (-20..=20).map(move |j| Vector3::new(i as f64 * 1e-3, j as f64 * 1e-3, 0.1 + 0.3 * i as f64 * 1e-3))).collect();
        let p = point_on_axis(&pts, &n, 0.045).unwrap();
        assert!((p - (Vector3::new(0.0, 0.0, 0.1) + 0.045 * n)).norm() < 1e-12, "{p:?}");
        assert!(point_on_axis(&[Vector3::new(0.0, 0.0, -0.1)], &n, 0.01).is_none(), "behind the camera");
    }
}
