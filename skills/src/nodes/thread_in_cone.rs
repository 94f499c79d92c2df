//! `thread_in_cone`: whether the thread hanging from `arm` lies inside the uncertainty cone of
//! Algorithm 2 (docs/method.md §7) at `depth` below the holder, from a fresh reconstruction of
//! the hanging thread — the paper's main pickup failure is slack letting the needle leave that
//! cone. The check is [`crate::manipulation::hanging_thread::handoff_point`], the one
//! `fishing` makes before each handoff with `look`; as a node, a tree can test the cone after a
//! lift or before it fishes, and branch on `cone_escape` (re-plan, or hand off where the thread
//! is: the point is written either way).
//!
//! Fails with `cone_escape` when the thread at that depth is outside the cone (radius
//! depth·tan θ about the line p_hold − t·n), and with `perception` when the reconstruction
//! fails or no trusted thread crosses that depth (nothing observed: the holder above the view,
//! the thread behind an instrument). Writes `point` (the thread there, camera frame, with the
//! holder's orientation), `radial` (its distance from the cone's axis) and `allowed` (the
//! cone's radius there).

use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry, Status};
use reel_perception::TissueEstimate;
use reel_robot::StereoFrame;

use super::convert::from_isometry;
use super::{ARM, SkillContext, add_simple_action, arm_id, failure, reasons};
use crate::manipulation::hanging_thread::SeenThread;

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("thread_in_cone", "Reconstruct the thread hanging from the arm and check that it lies inside the uncertainty cone under the holder at the given depth.")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("the arm holding the thread"))
        .port(PortSpec::typed("tissue", Direction::In, Shared::<TissueEstimate>::port_type()).doc("from reconstruct: its normal n is the cone's axis, −n downwards"))
        .port(PortSpec::typed("frame", Direction::In, Shared::<StereoFrame>::port_type()).optional().doc("a stereo pair from capture_stereo, taken with the arm where it is now; default: grab one now"))
        .port(PortSpec::typed("depth", Direction::In, PortType::Length).default("15mm").doc("how far below the holder, along −n (fishing's step s)"))
        .port(PortSpec::typed("cone_half_angle", Direction::In, PortType::Angle).default("15deg").doc("θ: the cone's radius is depth·tan θ (with w = 4 mm and s = 15 mm, atan(w / s) ≈ 15°)"))
        .port(PortSpec::typed("thread_length", Direction::In, PortType::Length).optional().doc("the thread between the holder and the needle: nothing farther from the holder is on it (default: any)"))
        .port(PortSpec::typed("min_reliability", Direction::In, PortType::Float).default("0.4").doc("thread reconstructed at least this reliably counts as seen"))
        .port(PortSpec::typed("max_lateral_error", Direction::In, PortType::Length).default("0").doc("when above 0, less reliable thread counts where its depth error moves it at most this far across the thread (a strand along the line of sight; docs/method.md §7)"))
        .port(PortSpec::typed("min_arc", Direction::In, PortType::Length).default("3mm").doc("the point at least this far up the thread from the needle end"))
        .port(PortSpec::typed("point", Direction::Out, PortType::Pose).doc("the thread at that depth (camera frame; the holder's orientation)"))
        .port(PortSpec::typed("radial", Direction::Out, PortType::Length).doc("its distance from the cone's axis"))
        .port(PortSpec::typed("allowed", Direction::Out, PortType::Length).doc("the cone's radius at its depth"))
        .resource("camera");
    add_simple_action(reg, spec, ctx, |ctx: SkillContext, ports: Ports| async move {
        let node = ports.node_path().to_string();
        let robot = ctx.robot(&node)?;
        let id = arm_id(&ports)?;
        let tissue: Shared<TissueEstimate> = ports.get("tissue")?;
        let depth_m: f64 = ports.get("depth")?;
        let theta: f64 = ports.get("cone_half_angle")?;
        let thread_left_m = ports.get_opt::<f64>("thread_length")?.unwrap_or(f64::INFINITY);
        let min_reliability: f64 = ports.get("min_reliability")?;
        let min_arc_m: f64 = ports.get("min_arc")?;
        let max_lateral_error_m: f64 = ports.get("max_lateral_error")?;
        for (name, v, ok) in [
            ("depth", depth_m, depth_m.is_finite() && depth_m > 0.0),
            ("cone_half_angle", theta, theta.is_finite() && theta > 0.0 && theta < std::f64::consts::FRAC_PI_2),
            ("thread_length", thread_left_m, thread_left_m > 0.0),
            ("min_arc", min_arc_m, min_arc_m.is_finite() && min_arc_m >= 0.0),
            ("max_lateral_error", max_lateral_error_m, max_lateral_error_m >= 0.0),
        ] {
            if !ok {
                return Err(ActionError::failure(format!("{node}: `{name}` out of range: {v}")).with_code(reasons::INVALID_PARAMETER));
            }
        }
        let frame = super::capture::frame_or_latest(&ports, &robot).await?;
        let hold = robot.arm(id).measured_cp().map_err(failure)?;
        let holder = hold.translation.vector;
        let (thread, _) = super::reconstruct::observe(&ctx, &robot, frame, Default::default(), &node, false).await?;
        let seen = SeenThread::from_estimate(&thread, min_reliability, max_lateral_error_m);
        let n = tissue.surface.normal();
        let Some(hp) = seen.handoff_point(holder, thread_left_m, n, depth_m, theta, min_arc_m) else {
            // what was seen, for the message: the trusted samples' depths below the holder
            let below: Vec<f64> = seen.points_m.iter().zip(&seen.trusted).filter(|(_, t)| **t).map(|(p, _)| (holder - p).dot(&n)).collect();
            let seen = if below.is_empty() {
                "no trusted thread at all".to_string()
            } else {
                format!("trusted thread from {:.1} to {:.1} mm below it", below.iter().cloned().fold(f64::INFINITY, f64::min) * 1e3, below.iter().cloned().fold(f64::NEG_INFINITY, f64::max) * 1e3)
            };
            return Err(ActionError::failure(format!("{node}: no trusted thread crossing {:.1} mm below {id} ({seen}; the holder out of the view, or the thread there hidden or unreliable)", depth_m * 1e3)).with_code(reasons::PERCEPTION));
        };
        let mut at = hold;
        at.translation.vector = hp.point_m;
        ports.set("point", from_isometry(&at))?;
        ports.set("radial", hp.radial_m)?;
        ports.set("allowed", hp.allowed_m)?;
        if !hp.inside_cone() {
            return Err(ActionError::failure(format!(
                "{node}: {:.1} mm below {id} the thread is {:.1} mm from the cone's axis (cone radius {:.1} mm)",
                hp.depth_m * 1e3,
                hp.radial_m * 1e3,
                hp.allowed_m * 1e3
            ))
            .with_code(reasons::CONE_ESCAPE));
        }
        tracing::info!("{node}: {:.1} mm below {id} the thread is {:.1} mm from the cone's axis, inside (radius {:.1} mm)", hp.depth_m * 1e3, hp.radial_m * 1e3, hp.allowed_m * 1e3);
        Ok(Status::Success)
    });
}
