//! `thread_in_jaw`: whether the thread passes between `arm`'s closed jaw, and how many strands,
//! from a stereo pair rather than from the jaw's angle (docs/perception.md, "Thread in the
//! jaw"). The jaw's angle says something is between the blades; it cannot tell one strand from
//! two, or thread from the needle's wire. This node projects the closed jaw (tips to pivot, at
//! the arm's measured pose) into both rectified views and counts the thread crossing a ring
//! around it at the jaw's depth ([`reel_perception::jaw_crossings`]), the instruments' own
//! pixels left out (their outline from the kinematics, [`super::tool_mask`]).
//!
//! Meant for a jaw lifted off the tissue (after a lift): at the tissue, thread lying next to
//! the jaw is at its depth too. Fails with `empty_grasp` when no strand passes the jaw and with
//! `two_strands` when more than `max_strands` do; writes `strands` either way. A jaw the images
//! cannot judge — out of the view (after a lift it is often above the image), or with only
//! thread running along the image rows near it, whose depth rectified stereo cannot tell —
//! fails with `perception`, or with `unseen: succeed` leaves the verdict to the jaw's angle.

use nalgebra::{Point3, Vector2};
use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry, Status};
use reel_perception::jaw_crossings::{JawCrossings, JawInImage, jaw_crossings};
use reel_robot::StereoFrame;

use super::tool_mask::{ToolOutline, tool_masks};
use super::{ARM, SkillContext, add_simple_action, arm_id, failure, reasons};
use reel_robot::ArmId;

/// Less of the ring than this in the view (inside the image, not behind an instrument) is a
/// jaw the view does not show.
const MIN_VISIBLE: f64 = 0.5;

/// Half a blade's width across its closing plane (m): the 3 mm blades of the simulator's needle
/// driver (`select_grasp`'s `jaw_width`). The outline's blade capsule is as thin as the blades
/// are (it masks them seen edge-on); seen from the side a blade is this wide.
const BLADE_HALF_WIDTH_M: f64 = 1.5e-3;

/// The ring's geometry around the blades (metres) and the depth a crossing may be off.
#[derive(Debug, Clone, Copy)]
struct Ring {
    margin_m: f64,
    width_m: f64,
    depth_tolerance_m: f64,
    tool_margin_m: f64,
}

/// The closed jaw of the arm with tool-tip pose `tip` (camera frame, metres) in the views.
fn jaw_in_image(tip: &nalgebra::Isometry3<f64>, jaw_rad: f64, cam: &reel_perception::RectifiedCamera, ring: &Ring) -> Option<JawInImage> {
    let outline = ToolOutline::default();
    let blades = outline.jaw_envelope(tip, jaw_rad);
    let tips = tip * Point3::origin();
    let pivot = tip * Point3::new(0.0, -outline.jaw_length_m, 0.0);
    let z = 0.5 * (tips.z + pivot.z);
    if !(tips.z > 0.0 && pivot.z > 0.0) {
        return None;
    }
    let (ut, vt) = cam.project_left(&tips.coords);
    let (up, vp) = cam.project_left(&pivot.coords);
    let px = |m: f64| cam.fx * m / z;
    // left u − right u of a point at `depth`
    let disparity = |depth: f64| cam.fx * cam.baseline / depth + (cam.cx - cam.cx_right);
    Some(JawInImage {
        tips_px: Vector2::new(ut, vt),
        pivot_px: Vector2::new(up, vp),
        disparity_px: disparity(z),
        disparity_tolerance_px: disparity(z) - disparity(z + ring.depth_tolerance_m),
        radius_px: px(blades.radius_m.max(BLADE_HALF_WIDTH_M)),
        margin_px: px(ring.margin_m),
        width_px: px(ring.width_m),
    })
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("thread_in_jaw", "Count the thread strands passing between the arm's closed jaw, from a stereo pair: fails with empty_grasp (none) or two_strands (more than max_strands).")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("the arm whose closed jaw is checked"))
        .port(PortSpec::typed("frame", Direction::In, Shared::<StereoFrame>::port_type()).optional().doc("a stereo pair from capture_stereo, taken with the arm where it is now; default: grab one now"))
        .port(PortSpec::typed("max_strands", Direction::In, PortType::Int).default("1").doc("more strands than this fail with two_strands"))
        .port(PortSpec::typed("margin", Direction::In, PortType::Length).default("1mm").doc("the ring starts this far outside the blades"))
        .port(PortSpec::typed("width", Direction::In, PortType::Length).default("1.5mm").doc("the ring's width"))
        .port(PortSpec::typed("depth_tolerance", Direction::In, PortType::Length).default("5mm").doc("a crossing counts when the other view sees thread within this depth of the jaw's"))
        .port(PortSpec::typed("tool_margin", Direction::In, PortType::Length).default("0.5mm").doc("the instruments' outline, left out of the ring, widened by this"))
        .port(PortSpec::typed("unseen", Direction::In, PortType::Choice(&["fail", "succeed"])).default("fail").doc("what a jaw the images cannot judge gives (under half the ring in the view, not behind an instrument; or the only thread near it running along the rows, its depth unknown): `fail` with `perception`, or `succeed`, leaving the verdict to the jaw's angle"))
        .port(PortSpec::typed("strands", Direction::Out, PortType::Int).doc("strands through the jaw (half the crossings, rounded up)"))
        .port(PortSpec::typed("crossings", Direction::Out, PortType::Int).doc("the thread's crossings of the ring at the jaw's depth"))
        .resource("camera");
    add_simple_action(reg, spec, ctx, |ctx: SkillContext, ports: Ports| async move {
        let node = ports.node_path().to_string();
        let robot = ctx.robot(&node)?;
        let id: ArmId = arm_id(&ports)?;
        let max_strands: i64 = ports.get("max_strands")?;
        let ring = Ring { margin_m: ports.get("margin")?, width_m: ports.get("width")?, depth_tolerance_m: ports.get("depth_tolerance")?, tool_margin_m: ports.get("tool_margin")? };
        for (name, v) in [("margin", ring.margin_m), ("width", ring.width_m), ("depth_tolerance", ring.depth_tolerance_m), ("tool_margin", ring.tool_margin_m)] {
            if !(v.is_finite() && v >= 0.0) || (name == "width" && v == 0.0) {
                return Err(ActionError::failure(format!("{node}: `{name}` must be a {} length, got {v} m", if name == "width" { "positive" } else { "non-negative" })).with_code(reasons::INVALID_PARAMETER));
            }
        }
        let frame = super::capture::frame_or_latest(&ports, &robot).await?;
        let arm = robot.arm(id);
        let tip = arm.measured_cp().map_err(failure)?;
        let jaw_rad = arm.jaw_measured().map_err(failure)?;
        let rec = ctx.reconstructor().map_err(|e| ActionError::fatal(format!("{node}: {e}")))?;
        let calib = super::robot_adapters::calibration(&robot.calibration());
        let (camera, _) = calib.rectification().map_err(|e| ActionError::fatal(format!("{node}: {e}")))?;
        let Some(jaw) = jaw_in_image(&tip, jaw_rad, &camera, &ring) else {
            return Err(ActionError::failure(format!("{node}: {id}'s jaw is not in front of the camera")).with_code(reasons::PERCEPTION));
        };
        // every instrument's outline: the other arm's blades can be next to this one's
        let tool = tool_masks(&robot, &camera, 1.0, ring.tool_margin_m, &node).map_err(|e| ActionError::fatal(format!("{node}: the instruments' mask: {e}")))?.left;
        let work = move || -> Result<JawCrossings, ActionError> {
            let pair = super::robot_adapters::stereo_pair(&frame).map_err(|e| ActionError::failure(e).with_code(reasons::PERCEPTION))?;
            let (left, right, _) = rec.thread_masks(&pair, &calib).map_err(|e| ActionError::failure(e).with_code(reasons::PERCEPTION))?;
            jaw_crossings(&left, &right, &tool, &jaw).map_err(|e| ActionError::failure(e).with_code(reasons::PERCEPTION))
        };
        let c = if ctx.inline_compute { work()? } else { tokio::task::spawn_blocking(work).await.map_err(|e| ActionError::fatal(format!("{node}: {e}")))?? };
        let unseen = if c.visible < MIN_VISIBLE {
            Some(format!("{node}: {id}'s jaw is out of the view ({:.0} % of the ring around it shown; tips at {:.0}, {:.0} px)", c.visible * 100.0, jaw.tips_px.x, jaw.tips_px.y))
        } else if c.crossings == 0 && c.ambiguous > 0 {
            Some(format!("{node}: the thread near {id}'s jaw runs along the image rows ({} crossing(s) of the ring whose depth the views cannot tell)", c.ambiguous))
        } else {
            None
        };
        if let Some(message) = unseen {
            if ports.get::<String>("unseen")? == "succeed" {
                tracing::info!("{message}: not checked");
                return Ok(Status::Success);
            }
            return Err(ActionError::failure(message).with_code(reasons::PERCEPTION));
        }
        let strands = c.strands() as i64;
        ports.set("strands", strands)?;
        ports.set("crossings", c.crossings as i64)?;
        tracing::info!("{node}: {strands} strand(s) through {id}'s jaw ({} crossing(s) of the ring at its depth, {} off it, {} of a depth the views cannot tell; {:.0} % of the ring shown)", c.crossings, c.off_depth, c.ambiguous, c.visible * 100.0);
        if strands == 0 {
            return Err(ActionError::failure(format!("{node}: no thread passes {id}'s jaw ({} crossing(s) of the ring off its depth)", c.off_depth)).with_code(reasons::EMPTY_GRASP));
        }
        if strands > max_strands {
            return Err(ActionError::failure(format!("{node}: {strands} strands pass {id}'s jaw ({} crossings of the ring), more than {max_strands}", c.crossings)).with_code(reasons::TWO_STRANDS));
        }
        Ok(Status::Success)
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

    #[test]
    fn the_closed_jaw_projects_from_its_tips_to_its_pivot_with_its_disparity() {
        let cam = reel_perception::RectifiedCamera { fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0, cx_right: 320.0, baseline: 0.005, width: 640, height: 480 };
        // tips 100 mm in front of the camera on its axis, the tool pointing along +x
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_2);
        let tip = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.1), q);
        let ring = Ring { margin_m: 1e-3, width_m: 1.5e-3, depth_tolerance_m: 5e-3, tool_margin_m: 5e-4 };
        let j = jaw_in_image(&tip, 0.0, &cam, &ring).unwrap();
        assert!((j.tips_px - Vector2::new(320.0, 240.0)).norm() < 1e-9);
        assert!((j.pivot_px - Vector2::new(320.0 - 54.0, 240.0)).norm() < 1e-9, "9 mm at 600 px per 100 mm");
        assert!((j.disparity_px - 30.0).abs() < 1e-9);
        // 5 mm deeper: 600·0.005/0.105 = 28.57 px
        assert!((j.disparity_tolerance_px - (30.0 - 600.0 * 0.005 / 0.105)).abs() < 1e-9);
        // the blades 3 mm wide seen from the side: 1.5 mm = 9 px each way
        assert!((j.margin_px - 6.0).abs() < 1e-9 && (j.width_px - 9.0).abs() < 1e-9 && (j.radius_px - 9.0).abs() < 1e-9);
        // behind the camera: none
        assert!(jaw_in_image(&Isometry3::translation(0.0, 0.0, -0.01), 0.0, &cam, &ring).is_none());
    }
}

