//! `locate_needle`: where the suture needle is, from the stereo pair and the thread estimate
//! (`reel_perception::needle`; docs/perception.md, Needle): the swage (the needle end the
//! thread leaves from, p1 of the circular lift, docs/method.md §5, and what fishing must reach,
//! §7), the tip, and the circle the needle is an arc of.
//!
//! The needle is looked for near the thread estimate's needle end (its first sample), so
//! `reconstruct` runs first — or near a point given as `near` (the tips of the gripper it
//! hangs from) — and not where the instruments are (`tool_mask`: their kinematics projected
//! into the views, widened by `tool_margin`; a wrist's metal looks like wire). Fails with
//! `needle_not_found` when no needle-shaped component is there in both views, or its points
//! give no circle.
//!
//! With a recording in the context (`reel run --record DIR`), every attempt leaves
//! `DIR/locate_needle_001.png`, …: the needle's pixels, the fitted arc in both views, swage and
//! tip labelled (`reel_perception::needle_overlay`), or the pair and why it failed.
//!
//! The image work runs like `reconstruct`'s: on tokio's blocking pool, or inline when the
//! context says so (`SkillContext::inline_compute`, on simulated time).

use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry, Status};

use super::convert::from_isometry;
use super::reasons::{self, ReasonCode};
use super::{SkillContext, add_simple_action, failure};
use reel_perception::needle_overlay::LookedNear;
use reel_perception::{NeedleError, NeedleEstimate, ThreadEstimate};
use reel_robot::StereoFrame;

/// A swage this far from the thread's needle end (m) most likely is not the swage: that end of
/// the needle is hidden and the arc stops where it disappears (docs/perception.md, Needle).
const SWAGE_WARNING_M: f64 = 0.005;

impl ReasonCode for NeedleError {
    fn reason_code(&self) -> &'static str {
        match self {
            NeedleError::NotFound { .. } | NeedleError::TooFewPoints { .. } | NeedleError::DegenerateFit { .. } => reasons::NEEDLE_NOT_FOUND,
            NeedleError::Config { .. } => reasons::INVALID_PARAMETER,
            NeedleError::Perception(_) | NeedleError::IgnoreMaskSize { .. } => reasons::PERCEPTION,
        }
    }
}

/// Where the needle is looked for.
#[derive(Clone)]
pub(crate) enum Near {
    /// Near the thread estimate's needle end (its first sample).
    ThreadEnd(Shared<ThreadEstimate>),
    /// Near a point (camera frame, metres): the tips of the gripper the needle hangs from.
    Point(nalgebra::Vector3<f64>),
}

/// The needle in `frame` near `near` with the context's reconstructor, the instruments masked
/// with `tool_margin_m` (none: not masked), on tokio's blocking pool or inline; with a
/// recording, its picture. Shared by `locate_needle` and `fishing` with `look` (which locates
/// the needle again before each handoff).
pub(crate) async fn locate(ctx: &SkillContext, robot: &reel_robot::SafeRobot, frame: Shared<StereoFrame>, near: Near, tool_margin_m: Option<f64>, node: &str) -> Result<Result<NeedleEstimate, NeedleError>, ActionError> {
    let rec = ctx.reconstructor().map_err(|e| ActionError::fatal(format!("{node}: {e}")))?;
    let calib = super::robot_adapters::calibration(&robot.calibration());
    // the instruments where their kinematics put them now (the arms stand still between the
    // capture and this), in the rectified views (the robot's pair is rectified: the camera
    // frame is the left rectified camera's, in metres)
    let (camera, _) = calib.rectification().map_err(|e| ActionError::fatal(format!("{node}: {e}")))?;
    let ignore = match tool_margin_m {
        Some(margin) => Some(super::tool_mask::tool_masks(robot, &camera, 1.0, margin, node).map_err(|e| ActionError::fatal(format!("{node}: the instruments' mask: {e}")))?),
        None => None,
    };
    let recording = ctx.recording.clone();
    let name = node.to_string();
    let work = move || -> Result<NeedleEstimate, NeedleError> {
        let pair = super::robot_adapters::stereo_pair(&frame)?;
        let est = match &near {
            Near::ThreadEnd(thread) => rec.locate_needle_ignoring(&pair, &calib, thread, ignore.as_ref()),
            Near::Point(p) => rec.locate_needle_near(&pair, &calib, p, ignore.as_ref()),
        };
        if let Some(r) = &recording {
            // A picture that cannot be written is reported, never a reason to stop the task.
            let stem = r.next_named("locate_needle");
            let looked = match &near {
                Near::ThreadEnd(thread) => LookedNear::thread_end(thread),
                Near::Point(p) => Some(LookedNear { camera: &camera, point: *p, label: "looked near" }),
            };
            if let Err(e) = reel_perception::needle_overlay::record(&r.dir, &stem, &rec, &pair, &calib, looked, est.as_ref(), &format!("{stem} {name}")) {
                tracing::warn!("{name}: {e}");
            }
        }
        est
    };
    Ok(if ctx.inline_compute { work() } else { tokio::task::spawn_blocking(work).await.map_err(|e| ActionError::fatal(format!("needle location task: {e}")))? })
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("locate_needle", "Locate the suture needle near the thread's needle end: its swage, tip and circle, from a stereo pair.")
        .port(PortSpec::typed("frame", Direction::In, Shared::<StereoFrame>::port_type()).optional().doc("a stereo pair from capture_stereo; default: grab one now"))
        .port(PortSpec::typed("thread", Direction::In, Shared::<ThreadEstimate>::port_type()).optional().doc("from reconstruct: the needle is looked for near its first sample"))
        .port(PortSpec::typed("near", Direction::In, PortType::Pose).optional().doc("instead of a thread: look near this point (camera frame), e.g. the tips of the gripper the needle hangs from (arm_pose); the swage is the arc's end nearer it"))
        .port(PortSpec::typed("mask_tools", Direction::In, PortType::Bool).default("true").doc("ignore the instruments' pixels, where their kinematics put them (their metal looks like wire)"))
        .port(PortSpec::typed("tool_margin", Direction::In, PortType::Length).default("1.5mm").doc("with mask_tools: the instruments' outline widened by this (kinematics and registration error)"))
        .port(PortSpec::typed("needle_end", Direction::Out, PortType::Pose).doc("the swage (camera frame): x from the needle's centre to the swage, z the normal of its plane, the arc turning from x through y to the tip"))
        .port(PortSpec::typed("needle", Direction::Out, Shared::<NeedleEstimate>::port_type()).doc("the needle estimate: swage, tip, centre, radius, normal, points"))
        .port(PortSpec::typed("needle_radius", Direction::Out, PortType::Length).doc("radius of the needle's circle (m)"))
        .resource("camera");
    add_simple_action(reg, spec, ctx, |ctx: SkillContext, ports: Ports| async move {
        let node = ports.node_path().to_string();
        let robot = ctx.robot(&node)?;
        let near = match (ports.get_opt::<reel_engine::Pose>("near")?, ports.get_opt::<Shared<ThreadEstimate>>("thread")?) {
            (Some(p), _) => Near::Point(nalgebra::Vector3::from(p.xyz_m)),
            (None, Some(t)) => Near::ThreadEnd(t),
            (None, None) => return Err(ActionError::fatal(format!("{node}: give `thread` (look near its needle end) or `near` (a point)"))),
        };
        let frame = super::capture::frame_or_latest(&ports, &robot).await?;
        let margin = if ports.get::<bool>("mask_tools")? { Some(ports.get::<f64>("tool_margin")?) } else { None };
        let from_thread = matches!(near, Near::ThreadEnd(_));
        let est = locate(&ctx, &robot, frame, near, margin, &node).await?.map_err(failure)?;
        if from_thread && est.thread_end_distance_m > SWAGE_WARNING_M {
            tracing::warn!("{node}: the located swage is {:.1} mm from the thread's needle end: that end of the needle may be hidden (the arc stops where it disappears), or the thread's end is off", est.thread_end_distance_m * 1e3);
        }
        ports.set("needle_end", from_isometry(&est.swage_pose()))?;
        ports.set("needle_radius", est.radius_m)?;
        ports.set("needle", Shared::new(est))?;
        Ok(Status::Success)
    });
}
