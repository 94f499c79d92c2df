//! `view_pose`: where an arm shows the camera what hangs from its jaw — its tool tip `height`
//! above the tissue on the camera's optical axis, its orientation kept (or its wrist
//! straightened, below). After fishing the holder
//! is at the top of the workspace, often at the image's edge or past it, with the needle
//! hanging below; brought there, the needle hangs whole in the middle of the view for
//! `locate_needle` (docs/method.md §10, "Grasping the needle").
//!
//! The point on the axis is found on the tissue estimate: its point nearest the optical axis
//! (in the image: nearest the principal point), raised by `height` along the tissue normal.
//!
//! With `straighten_wrist` the jaw turns in line with the instrument's shaft, which on a dVRK
//! runs from the tips through the arm's remote centre of motion (the origin of its base frame):
//! a straight wrist, which every instrument can take, and a shaft that leaves the tips towards
//! the arm, up and away from the needle hanging below. Kept as it was after fishing, the
//! bimanual grasp's horizontal approach axis (docs/method.md §7) can put the shaft between the
//! camera and the needle.

use nalgebra::{Isometry3, Translation3, Vector3};
use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry};
use reel_perception::TissueEstimate;

use super::convert::from_isometry;
use super::{ARM, SkillContext, failure};

/// The orientation with the tool's y axis (its approach axis; the shaft runs along −y) from
/// `rcm` to `tips` and its z axis as near `z_now` as that allows (`None` when the tips are at
/// the remote centre).
pub fn straight_wrist(tips: &Vector3<f64>, rcm: &Vector3<f64>, z_now: &Vector3<f64>) -> Option<nalgebra::UnitQuaternion<f64>> {
    let y = (tips - rcm).try_normalize(1e-9)?;
    let z = (z_now - y * y.dot(z_now)).try_normalize(1e-6).or_else(|| {
        let any = if y.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        (any - y * y.dot(&any)).try_normalize(1e-6)
    })?;
    let x = y.cross(&z);
    Some(nalgebra::UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[x, y, z])))
}

/// The tissue point nearest the optical axis (the camera frame's +z; metres) raised by
/// `height_m` along the tissue normal `n` (towards the camera).
pub fn point_on_axis(points: &[Vector3<f64>], n: &Vector3<f64>, height_m: f64) -> Option<Vector3<f64>> {
    let q = points.iter().filter(|p| p.z > 0.0).min_by(|a, b| (a.xy() / a.z).norm_squared().total_cmp(&(b.xy() / b.z).norm_squared()))?;
    Some(q + height_m * n.try_normalize(1e-12)?)
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::condition("view_pose", "The arm's tool tip moved onto the camera's optical axis, `height` above the tissue, its orientation kept or its wrist straightened: where what hangs from its jaw is seen whole.")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("psm1 or psm2"))
        .port(PortSpec::typed("tissue", Direction::In, Shared::<TissueEstimate>::port_type()).doc("the tissue estimate"))
        .port(PortSpec::typed("height", Direction::In, PortType::Length).default("45mm").doc("the tips' height above the tissue (the needle hanging below must clear it)"))
        .port(PortSpec::typed("straighten_wrist", Direction::In, PortType::Bool).default("false").doc("turn the jaw in line with the shaft through the arm's remote centre of motion (a straight wrist) instead of keeping its orientation"))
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
            let rotation = if p.get::<bool>("straighten_wrist")? {
                let rcm = arm.registration().camera_t_base.translation.vector;
                straight_wrist(&at, &rcm, &(now.rotation * Vector3::z())).unwrap_or(now.rotation)
            } else {
                now.rotation
            };
            p.set("pose", from_isometry(&Isometry3::from_parts(Translation3::from(at), rotation)))?;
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

    #[test]
    fn a_straight_wrist_points_the_jaw_from_the_remote_centre_and_keeps_z_as_near_as_it_can() {
        let tips = Vector3::new(0.01, 0.02, 0.12);
        let rcm = Vector3::new(-0.1, -0.05, 0.02);
        let z_now = Vector3::new(0.0, -0.3, -1.0).normalize();
        let q = straight_wrist(&tips, &rcm, &z_now).unwrap();
        let (x, y, z) = (q * Vector3::x(), q * Vector3::y(), q * Vector3::z());
        // y from the remote centre to the tips (the shaft, along −y, runs back through it)
        assert!((y - (tips - rcm).normalize()).norm() < 1e-12);
        // a right-handed frame
        assert!((x.cross(&y) - z).norm() < 1e-12);
        // z is z_now without its part along y
        let want = (z_now - y * y.dot(&z_now)).normalize();
        assert!((z - want).norm() < 1e-12);
        // z_now along the shaft: some z perpendicular to it; the tips at the centre: none
        let q = straight_wrist(&tips, &rcm, &(tips - rcm).normalize()).unwrap();
        assert!((q * Vector3::z()).dot(&(tips - rcm).normalize()).abs() < 1e-9);
        assert!(straight_wrist(&tips, &tips, &z_now).is_none());
    }
}
