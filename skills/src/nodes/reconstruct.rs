//! `reconstruct`: thread and tissue from the stereo endoscope (docs/method.md §1–2) onto the
//! blackboard, and the tissue estimate into the safety filter (minimum clearance above the
//! tissue is then checked against what was seen, not a configured plane).
//!
//! With a recording in the context (`reel run --record DIR`), every attempt leaves a picture
//! (`perception::overlay`): the fit by reliability in both views, or the pair and why it failed.
//!
//! The image work runs on tokio's blocking pool so the tree keeps ticking (other arms,
//! Ctrl-C) meanwhile — or inline when the context says so (`SkillContext::inline_compute`, on
//! simulated time, so other actions cannot step the simulation while it computes).

use std::sync::Arc;

use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry, Status};

use super::{SkillContext, add_simple_action, failure};
use reel_perception::{NeedleEnd, Reconstructor, ThreadEstimate, ThreadHints, TissueEstimate};
use reel_robot::StereoFrame;

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("reconstruct", "Reconstruct the thread (spline, reliability, depth bounds) and the tissue (cloud, normal) from a stereo pair.")
        .port(PortSpec::typed("frame", Direction::In, Shared::<StereoFrame>::port_type()).optional().doc("a stereo pair from capture_stereo; default: grab one now"))
        .port(PortSpec::typed("needle_px", Direction::In, PortType::List(Box::new(PortType::Float))).optional().doc("[u, v]: a pixel near the needle end (left image)"))
        .port(PortSpec::typed("waypoints", Direction::In, PortType::List(Box::new(PortType::Float))).optional().doc("[u1, v1, u2, v2, …]: the paper's manual ordering, pixel waypoints (left rectified image) from the needle end to the tail, at least two; replaces the automatic ordering (docs/method.md §1, step 3)"))
        .port(PortSpec::typed("waypoints_file", Direction::In, PortType::String).optional().doc("the same from a file, one \"u v\" or \"u,v\" per line, `#` comments (the format `reel eval` reads)"))
        .port(PortSpec::typed("thread", Direction::Out, Shared::<ThreadEstimate>::port_type()).doc("the thread estimate"))
        .port(PortSpec::typed("tissue", Direction::Out, Shared::<TissueEstimate>::port_type()).doc("the tissue estimate"))
        .port(PortSpec::typed("thread_length", Direction::Out, PortType::Length).doc("arc length of the thread estimate (m)"))
        .resource("camera");
    add_simple_action(reg, spec, ctx, |ctx: SkillContext, ports: Ports| async move {
        let robot = ctx.robot(ports.node_path())?;
        let frame = super::capture::frame_or_latest(&ports, &robot).await?;
        let mut hints = match ports.get_opt::<Vec<f64>>("needle_px")? {
            Some(v) if v.len() == 2 => ThreadHints { needle: NeedleEnd::NearPixel(v[0], v[1]), ..Default::default() },
            Some(v) => return Err(ActionError::fatal(format!("{}: `needle_px` needs [u, v], got {} values", ports.node_path(), v.len()))),
            None => ThreadHints::default(),
        };
        hints.waypoints = match (ports.get_opt::<Vec<f64>>("waypoints")?, ports.get_opt::<String>("waypoints_file")?) {
            (Some(_), Some(_)) => return Err(ActionError::fatal(format!("{}: give `waypoints` or `waypoints_file`, not both", ports.node_path()))),
            (Some(v), None) => Some(waypoints(&v).map_err(|e| ActionError::fatal(format!("{}: `waypoints`: {e}", ports.node_path())))?),
            (None, Some(f)) => Some(reel_perception::ordering::read_waypoints(std::path::Path::new(&f)).map_err(|e| ActionError::fatal(format!("{}: `waypoints_file`: {e}", ports.node_path())))?),
            (None, None) => None,
        };
        let (thread, Some(tissue)) = observe(&ctx, &robot, frame, hints, ports.node_path(), true).await? else {
            return Err(ActionError::fatal(format!("{}: the reconstruction gave no tissue", ports.node_path())));
        };
        let unit = thread.unit_to_m.unwrap_or(1.0);
        robot.set_tissue(Some(tissue.surface.clone()));
        ports.set("thread_length", thread.length * unit)?;
        ports.set("thread", Shared::new(thread))?;
        ports.set("tissue", Shared::new(tissue))?;
        Ok(Status::Success)
    });
}

/// Pixel waypoints from a flat list [u1, v1, u2, v2, …]: an even number of finite values, at
/// least two waypoints.
pub fn waypoints(flat: &[f64]) -> Result<Vec<(f64, f64)>, String> {
    if flat.len() % 2 != 0 || flat.len() < 4 {
        return Err(format!("needs [u1, v1, u2, v2, …], at least two waypoints; got {} values", flat.len()));
    }
    if let Some((i, v)) = flat.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(format!("value {} ({}) is not a finite pixel coordinate", i + 1, v));
    }
    Ok(flat.chunks(2).map(|c| (c[0], c[1])).collect())
}

/// Thread (and, with `with_tissue`, tissue) from `frame` with the context's reconstructor, on
/// tokio's blocking pool or inline ([`SkillContext::inline_compute`]); with a recording, the
/// attempt's picture. Shared by `reconstruct` and the skills that look again mid-task
/// (`fishing` with `look`).
pub(crate) async fn observe(ctx: &SkillContext, robot: &reel_robot::SafeRobot, frame: Shared<StereoFrame>, hints: ThreadHints, node: &str, with_tissue: bool) -> Result<(ThreadEstimate, Option<TissueEstimate>), ActionError> {
    let rec = ctx.reconstructor().map_err(|e| ActionError::fatal(format!("{node}: {e}")))?;
    let calib = super::robot_adapters::calibration(&robot.calibration());
    let recording = ctx.recording.clone();
    let node = node.to_string();
    let work = move || -> Result<(ThreadEstimate, Option<TissueEstimate>), String> {
        let pair = super::robot_adapters::stereo_pair(&frame).map_err(|e| e.to_string())?;
        let thread = rec.reconstruct_thread(&pair, &calib, &hints);
        if let Some(r) = &recording {
            // A picture that cannot be written is reported, never a reason to stop the task.
            let stem = r.next_stem();
            if let Err(e) = reel_perception::overlay::record(&r.dir, &stem, &rec, &pair, &calib, thread.as_ref(), None, &format!("{stem} {node}")) {
                tracing::warn!("{node}: {e}");
            }
        }
        let thread = thread.map_err(|e| e.to_string())?;
        let tissue = if with_tissue { Some(rec.reconstruct_tissue(&pair, &calib, Some(&thread)).map_err(|e| e.to_string())?) } else { None };
        Ok((thread, tissue))
    };
    let result = if ctx.inline_compute { work() } else { tokio::task::spawn_blocking(work).await.map_err(|e| ActionError::fatal(format!("reconstruction task: {e}")))? };
    result.map_err(failure)
}

/// The reconstructor of a context, made on first use.
pub(crate) fn make(config: &reel_perception::ReconstructConfig) -> Result<Arc<Reconstructor>, String> {
    Reconstructor::new(config.clone()).map(Arc::new).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::waypoints;

    #[test]
    fn waypoints_are_pairs_of_finite_pixels() {
        assert_eq!(waypoints(&[1.0, 2.0, 3.0, 4.5]).unwrap(), vec![(1.0, 2.0), (3.0, 4.5)]);
        for (bad, says) in [(vec![1.0, 2.0, 3.0], "3 values"), (vec![1.0, 2.0], "2 values"), (vec![], "0 values"), (vec![1.0, 2.0, f64::NAN, 4.0], "value 3 (NaN)"), (vec![1.0, f64::INFINITY, 3.0, 4.0], "value 2 (inf)")] {
            let e = waypoints(&bad).unwrap_err();
            assert!(e.contains(says), "{bad:?}: {e}");
        }
    }
}
