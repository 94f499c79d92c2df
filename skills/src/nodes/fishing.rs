//! `fishing`: bimanual needle fishing, docs/method.md §7 (Algorithm 2). Holding the thread with
//! `arm` after the lift, the node walks down the hanging thread with both grippers: for each
//! goal (p_hold − i·s·n, s = w / tan θ, the thread points i steps below the first hold,
//! [`crate::manipulation::fishing`]), the free gripper goes open, in R_bi-grasp, to its
//! pre-approach point `approach_offset` back along its approach axis, moves in to the thread
//! one step below the holder and closes; if its jaw holds something, the holder opens and
//! retracts `retract` back along its own approach axis, the new holder lifts the thread and
//! needle along n back up to the old holder's height, and the roles swap. It is done when the
//! holder is within `reach` (10 mm) of the needle: the `needle_end` estimate when given (a
//! needle locator's), else the thread left between the holder and the needle, l_thread less
//! what the lifts reeled in.
//!
//! With `look`, before each handoff the node takes a fresh stereo pair, reconstructs the
//! hanging thread and aims the free gripper at the thread point at the planned depth below the
//! holder instead of at p_hold − depth·n ([`crate::manipulation::hanging_thread`]): a suture
//! with bending stiffness, or pulled sideways by the needle still on the tissue, does not hang
//! plumb, and the planned point then lies beside it. A point outside the cone is counted
//! (`cone_escapes`) and aimed at all the same; the thread left to the needle is then what the
//! observation measured along the curve. Without a usable observation (the reconstruction
//! failed, nothing far enough from the needle) the handoff falls back on the plan. Each look
//! also locates the needle near the thread's needle end (`locate_needle`'s perception), and
//! the holder's distance to it (to the nearest point of its located arc, as the pickup is
//! judged), as seen since the last handoff, decides "within reach"
//! (the needle rises with every handoff, so an older sighting, or a `needle_end` given at the
//! start, would be stale; unseen, the thread left decides); a last look after the last
//! handoff measures where it ended. When the thread below the holder is too short for another
//! handoff, the distance is at most the thread left (the thread does not stretch; under the
//! holder's jaw the located needle can look farther than it is).
//!
//! With `reel run --record DIR` each handoff leaves a picture of the cone under the holder
//! ([`super::fishing_picture`]), with the observed point when it looked.
//!
//! Holds both arms as resources. Every motion is streamed as `servo_cp` setpoints through the
//! safety filter (the whole path checked first); a halt holds both arms. A free gripper that
//! closes on nothing fails the node with `handoff_missed` after reopening and backing off, the
//! holder still holding, and writes `holder`, `steps` and `needle_distance` so a recovery can
//! fish on from there, `lower` on the thread. A handoff that would take less than 5 mm of
//! thread below the holder (two jaws that close would close on each other) is not tried: the
//! distance to the needle then decides, `needle_not_reached` beyond `reach`.

use nalgebra::Vector3;
use reel_engine::value::Shared;
use reel_engine::{ActionError, Direction, FnAction, NodeSpec, PortSpec, PortType, PortValue, Ports, Registry, Status};
use reel_geometry::frames::Pose;
use reel_perception::TissueEstimate;
use reel_robot::{ArmId, SafeArm, SafeRobot};

use super::convert::from_isometry;
use super::stream::{StreamParams, stream_path};
use super::fishing_picture::FishingPicture;
use super::{ARM, MovingArm, SkillContext, arm_id, failure, reasons};
use crate::manipulation::camera_view::shift_into_view;
use crate::manipulation::fishing::{FishingPlan, bi_grasp_rotation, fishing_step, pose, pose_path};
use crate::manipulation::hanging_thread::{HandoffPoint, SeenThread};
use crate::manipulation::lift::straight_path;
use crate::manipulation::needle_grasp::NeedleArc;

/// The angular speed of the grippers' turns (rad/s).
const ANGULAR_SPEED_RAD_S: f64 = 0.5;

/// With `look`, how far beyond the thread left (its estimate's error) a point may lie from the
/// holder and still be on the thread between it and the needle (m).
const LOOK_MARGIN_M: f64 = 0.005;

/// The jaw half-opening the pictures assume when only the step is given (m).
const PICTURE_W_M: f64 = 0.004;

/// The least thread a handoff can take below the holder (m): the free jaw's blades are 3 mm
/// wide along n in R_bi-grasp, like the holder's, so two jaws closer than that would close on
/// each other rather than on thread between them. With less thread left (by the estimate), no
/// further handoff is tried and the distance to the needle decides the outcome.
const MIN_HANDOFF_DEPTH_M: f64 = 0.005;

/// With `into_view`: the shift towards the optical axis is tried in this many equal parts, the
/// first that brings the goal into view taken.
const INTO_VIEW_STEPS: usize = 20;

struct Params {
    stream: StreamParams,
    step_m: f64,
    jaw_half_opening_m: f64,
    cone_half_angle_rad: f64,
    thread_length_m: f64,
    h_workspace_m: f64,
    reach_m: f64,
    approach_offset_m: f64,
    retract_m: f64,
    open_rad: f64,
    close_rad: f64,
    min_jaw_rad: f64,
    needle_end: Option<Vector3<f64>>,
    lower_m: f64,
    look: bool,
    min_arc_m: f64,
    min_reliability: f64,
    max_lateral_error_m: f64,
    tissue_clearance_m: f64,
    bite_m: f64,
    into_view: bool,
    view_margin_px: f64,
}

fn params(p: &Ports) -> Result<Params, ActionError> {
    let w: Option<f64> = p.get_opt("jaw_half_opening")?;
    let theta: Option<f64> = p.get_opt("cone_half_angle")?;
    let (step_m, jaw_half_opening_m, cone_half_angle_rad) = match (w, theta) {
        (Some(w), Some(t)) => (fishing_step(w, t).map_err(|e| ActionError::failure(e).with_code(reasons::INVALID_PARAMETER))?, w, t),
        (None, None) => {
            // The step given; for the pictures, the cone it implies with a 4 mm half-opening.
            let s: f64 = p.get("step")?;
            (s, PICTURE_W_M, (PICTURE_W_M / s).atan())
        }
        _ => return Err(ActionError::fatal(format!("{}: give both `jaw_half_opening` and `cone_half_angle` (s = w / tan θ), or neither", p.node_path()))),
    };
    let non_negative = |name: &str| -> Result<f64, ActionError> {
        let v: f64 = p.get(name)?;
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(ActionError::failure(format!("{}: `{name}` must be a non-negative length, got {v}", p.node_path())).with_code(reasons::INVALID_PARAMETER))
        }
    };
    Ok(Params {
        stream: StreamParams::from_ports(p)?,
        step_m,
        jaw_half_opening_m,
        cone_half_angle_rad,
        thread_length_m: p.get("thread_length")?,
        h_workspace_m: p.get("h_workspace")?,
        reach_m: p.get("reach")?,
        approach_offset_m: p.get("approach_offset")?,
        retract_m: p.get("retract")?,
        open_rad: p.get("open_angle")?,
        close_rad: p.get("close_angle")?,
        min_jaw_rad: p.get("min_jaw_angle")?,
        needle_end: p.get_opt::<reel_engine::Pose>("needle_end")?.map(|q| Vector3::from(q.xyz_m)),
        lower_m: p.get("lower")?,
        look: p.get("look")?,
        min_arc_m: p.get("min_arc")?,
        min_reliability: p.get("min_reliability")?,
        max_lateral_error_m: non_negative("max_lateral_error")?,
        tissue_clearance_m: non_negative("tissue_clearance")?,
        bite_m: non_negative("bite")?,
        into_view: p.get("into_view")?,
        view_margin_px: {
            let v: f64 = p.get("view_margin")?;
            if !(v.is_finite() && v >= 0.0) {
                return Err(ActionError::failure(format!("{}: `view_margin` must be a non-negative number of pixels, got {v}", p.node_path())).with_code(reasons::INVALID_PARAMETER));
            }
            v
        },
    })
}

/// `p`, raised along `n` until it is at least `clearance_m` above the tissue.
fn above_tissue(tissue: &TissueEstimate, p: Vector3<f64>, n: Vector3<f64>, clearance_m: f64) -> Vector3<f64> {
    let low = clearance_m - tissue.surface.clearance(&p);
    if low > 0.0 { p + low * n } else { p }
}

/// One streamed move of `arm` to `goal` (pose path), through the safety filter.
async fn go(robot: &SafeRobot, arm: &SafeArm, goal: Pose, s: &StreamParams, moving: &MovingArm) -> Result<(), ActionError> {
    let start = arm.setpoint_cp().map_err(failure)?;
    let path = pose_path(&start, &goal, s.step_m(), ANGULAR_SPEED_RAD_S / s.rate_hz);
    stream_path(robot, arm, &path, s, moving).await
}

/// A straight streamed move of `arm` by `offset`, keeping its orientation.
async fn go_by(robot: &SafeRobot, arm: &SafeArm, offset: Vector3<f64>, s: &StreamParams, moving: &MovingArm) -> Result<(), ActionError> {
    let start = arm.setpoint_cp().map_err(failure)?;
    let path = straight_path(start, offset, s.step_m()).map_err(failure)?;
    stream_path(robot, arm, &path, s, moving).await
}

fn position(arm: &SafeArm) -> Result<Vector3<f64>, ActionError> {
    Ok(arm.measured_cp().map_err(failure)?.translation.vector)
}

/// What a look (`look`) saw: the thread point to close on, and the needle.
#[derive(Default)]
struct Seen {
    point: Option<HandoffPoint>,
    needle: Option<NeedleArc>,
}

/// With `look`: the hanging thread from a fresh pair, its point `depth_m` below the holder,
/// and the needle located near the thread's needle end.
#[allow(clippy::too_many_arguments)]
async fn look(ctx: &SkillContext, robot: &SafeRobot, p: &Ports, prm: &Params, holder: Vector3<f64>, thread_left_m: f64, n: Vector3<f64>, depth_m: f64) -> Result<Seen, ActionError> {
    let frame = match robot.latest_frame().await {
        Ok(f) => Shared::new(f),
        Err(e) => {
            tracing::warn!("{}: no stereo pair to look at the hanging thread ({e}); handing off on the plan", p.node_path());
            return Ok(Seen::default());
        }
    };
    let thread = match super::reconstruct::observe(ctx, robot, frame.clone(), Default::default(), p.node_path(), false).await {
        Ok((t, _)) => t,
        Err(e) => {
            tracing::warn!("{}: the hanging thread was not reconstructed ({e}); handing off on the plan", p.node_path());
            return Ok(Seen::default());
        }
    };
    let seen = SeenThread::from_estimate(&thread, prm.min_reliability, prm.max_lateral_error_m);
    let point = seen.handoff_point(holder, thread_left_m + LOOK_MARGIN_M, n, depth_m, prm.cone_half_angle_rad, prm.min_arc_m);
    if point.is_none() && depth_m > 0.0 {
        tracing::info!("{}: no trusted thread crossing {:.1} mm below the holder in the fresh pair; handing off on the plan", p.node_path(), depth_m * 1e3);
    }
    // The instruments are not masked here: the needle hangs from the holder's jaw, and with the
    // jaw's pixels ignored its swage end would look as far from the holder as the mask reaches
    // (on scenes/easy-7.yaml 14 mm for a true 5: fishing would go on past the needle).
    let needle = match super::locate_needle::locate(ctx, robot, frame, super::locate_needle::Near::ThreadEnd(Shared::new(thread)), None, p.node_path()).await? {
        Ok(needle) => Some(NeedleArc::from(&needle)),
        Err(e) => {
            tracing::info!("{}: the needle was not located ({e}); its distance is the thread left", p.node_path());
            None
        }
    };
    Ok(Seen { point, needle })
}

/// With `reel run --record`, the picture of the cone under the holder before a handoff.
#[allow(clippy::too_many_arguments)]
async fn record(ctx: &SkillContext, robot: &SafeRobot, p: &Ports, prm: &Params, holder: Vector3<f64>, goal: Vector3<f64>, n: Vector3<f64>, observed: Option<Vector3<f64>>) {
    let Some(rec) = &ctx.recording else { return };
    let Ok(frame) = robot.latest_frame().await else { return };
    let stem = rec.next_named("fishing");
    let picture = FishingPicture { holder_m: holder, goal_m: goal, observed_m: observed, normal: n, cone_half_angle_rad: prm.cone_half_angle_rad, jaw_half_opening_m: prm.jaw_half_opening_m, title: format!("{stem} {}", p.node_path()) };
    if let Err(e) = picture.record(&rec.dir, &stem, &frame, &robot.calibration()) {
        tracing::warn!("{}: {e}", p.node_path());
    }
}

async fn run(ctx: SkillContext, robot: SafeRobot, p: Ports, moving: [MovingArm; 2]) -> Result<Status, ActionError> {
    let prm = params(&p)?;
    let tissue: Shared<TissueEstimate> = p.get("tissue")?;
    let n = tissue.surface.normal();
    let first = arm_id(&p)?;
    let mut holder = robot.arm(first);
    let mut free = robot.arm(first.other());
    let slot = |id: ArmId| &moving[id as usize];
    let p_hold = position(&holder)?;
    // Algorithm 2's h_workspace is where the holder is: a holder below it (fishing on from
    // where it showed the camera the needle, docs/method.md §10) takes a thread longer than
    // its height in steps, not in one reach under the tissue.
    let held_height_m = tissue.surface.clearance(&p_hold);
    let h_workspace_m = if held_height_m.is_finite() && held_height_m > 0.0 { prm.h_workspace_m.min(held_height_m) } else { prm.h_workspace_m };
    let mut plan = FishingPlan::new(prm.thread_length_m, h_workspace_m, prm.step_m).map_err(|e| ActionError::failure(e).with_code(reasons::INVALID_PARAMETER))?;
    if !(prm.lower_m.is_finite() && prm.lower_m >= 0.0) {
        return Err(ActionError::failure(format!("{}: `lower` must be a non-negative length, got {}", p.node_path(), prm.lower_m)).with_code(reasons::INVALID_PARAMETER));
    }
    // A re-approach after a missed handoff: every goal `lower` further down the thread.
    for d in &mut plan.depths_m {
        *d = (*d + prm.lower_m).min(prm.thread_length_m);
    }
    plan.depths_m.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let goals: Vec<reel_engine::Pose> = (1..=plan.depths_m.len()).map(|i| from_isometry(&pose(plan.goal(p_hold, n, i), Default::default()))).collect();
    p.set("goals", goals)?;
    // The thread left between the holder and the needle: l_thread less what the lifts reeled
    // in, or after a handoff at an observed point, the thread the observation measured there.
    // With `look`, the needle as located since the last handoff (it rises with every one)
    // before the one given.
    let needle_distance = |holder: &SafeArm, thread_left: f64, seen: Option<NeedleArc>| -> Result<f64, ActionError> {
        Ok(match (seen, prm.needle_end) {
            (Some(arc), _) => arc.distance_m(&position(holder)?),
            (None, Some(e)) => (position(holder)? - e).norm(),
            (None, None) => thread_left.max(0.0),
        })
    };
    let mut needle_seen: Option<NeedleArc> = None;
    // Whether a look has been taken since the last handoff (the needle has not moved since).
    let mut looked = false;
    let mut thread_left = prm.thread_length_m;
    let mut steps = 0i64;
    let mut cone_escapes = 0i64;
    // Set when the thread below the holder was too short for another handoff.
    let mut thread_ran_out = false;
    // Looking may take less thread per handoff than planned: a few handoffs more are allowed.
    let max_handoffs = plan.depths_m.len() + if prm.look { 2 } else { 0 };
    for i in 1..=max_handoffs {
        let mut hold_at = position(&holder)?;
        let planned = if i <= plan.depths_m.len() {
            let at = plan.approach_point(hold_at, n, i, prm.thread_length_m - thread_left);
            // After handoffs at observed points the thread taken is not the plan's steps: the
            // schedule can put the next goal a few millimetres under the holder with thread
            // still left, so a goal of a stepped plan is never nearer than a step (or the
            // thread left) below it.
            let least = if plan.depths_m.len() > 1 { prm.step_m.min(thread_left) } else { 0.0 };
            if (hold_at - at).dot(&n) < least { hold_at - least * n } else { at }
        } else {
            hold_at - prm.step_m.min(thread_left) * n
        };
        // Handoffs happen in the air: a goal nearer the tissue than `tissue_clearance` (the
        // thread there lies on it) is raised along n to it, so that the free jaw's blades do
        // not close on the tissue.
        let mut planned = above_tissue(&tissue, planned, n, prm.tissue_clearance_m);
        // With `into_view`: a holder or goal out of the camera's view is brought into it first,
        // the holder moving parallel to the tissue towards the optical axis (docs/method.md §7,
        // "Into the view"), so that the look can see the thread hanging between them.
        if prm.look && prm.into_view {
            let calib = robot.calibration();
            if let Some(axis) = super::view_pose::point_on_axis(tissue.surface.points(), &n, 0.0) {
                if let Some(shift) = shift_into_view(&calib, &[hold_at, planned], &n, &axis, prm.view_margin_px, INTO_VIEW_STEPS) {
                    tracing::info!("{}: handoff {i}: {} or the goal {:.1} mm below it is out of the camera's view; the holder moves {:.1} mm towards the optical axis first", p.node_path(), holder.id(), (hold_at - planned).dot(&n) * 1e3, shift.norm() * 1e3);
                    go_by(&robot, &holder, shift, &prm.stream, slot(holder.id())).await?;
                    let moved = position(&holder)? - hold_at;
                    hold_at += moved;
                    planned += moved;
                }
            }
        }
        let seen = if prm.look { look(&ctx, &robot, &p, &prm, hold_at, thread_left, n, (hold_at - planned).dot(&n)).await? } else { Seen::default() };
        needle_seen = seen.needle;
        looked = prm.look;
        if needle_distance(&holder, thread_left, needle_seen)? <= prm.reach_m {
            break;
        }
        let mut observed = seen.point;
        let planned_goal = above_tissue(&tissue, planned, n, prm.tissue_clearance_m);
        let mut goal = observed.map_or(planned_goal, |o| above_tissue(&tissue, o.point_m, n, prm.tissue_clearance_m));
        // A crossing seen less than a handoff's depth under the holder (the thread by its own
        // jaw, or above it) is no handoff point where the plan has one lower down.
        if observed.is_some() && (hold_at - goal).dot(&n) < MIN_HANDOFF_DEPTH_M && (hold_at - planned_goal).dot(&n) >= MIN_HANDOFF_DEPTH_M {
            tracing::info!("{}: handoff {i}: the thread seen {:.1} mm below {} is too near it to hand off; on the plan", p.node_path(), (hold_at - goal).dot(&n) * 1e3, holder.id());
            observed = None;
            goal = planned_goal;
        }
        // (checked before the observation counts: a handoff not tried escapes no cone)
        let depth = (hold_at - goal).dot(&n);
        if depth < MIN_HANDOFF_DEPTH_M {
            tracing::info!("{}: handoff {i}: only {:.1} mm of thread below {} to hand off (at least {:.0} mm); no further handoff", p.node_path(), depth * 1e3, holder.id(), MIN_HANDOFF_DEPTH_M * 1e3);
            thread_ran_out = true;
            break;
        }
        if let Some(o) = &observed {
            if !o.inside_cone() {
                cone_escapes += 1;
            }
            tracing::info!(
                "{}: handoff {i}: the thread is {:.1} mm from the cone's axis {:.1} mm below {} (cone radius {:.1} mm{}), {:.1} mm from the planned point",
                p.node_path(),
                o.radial_m * 1e3,
                o.depth_m * 1e3,
                holder.id(),
                o.allowed_m * 1e3,
                if o.inside_cone() { "" } else { ": outside" },
                (o.point_m - planned).norm() * 1e3
            );
        }
        // The free gripper: open, to the pre-approach point in R_bi-grasp, in to the thread, close.
        record(&ctx, &robot, &p, &prm, hold_at, planned, n, observed.map(|o| o.point_m)).await;
        let free_at = position(&free)?;
        let q = bi_grasp_rotation(n, free_at, goal).map_err(|e| ActionError::failure(e).with_code(reasons::DEGENERATE_GEOMETRY))?;
        let y = q * Vector3::y();
        free.jaw_move(prm.open_rad).await.map_err(failure)?;
        // The tips go `bite` past the thread, so that it sits inside the jaws: closing blades
        // squeeze a thread at their very tips out.
        let tip = goal + prm.bite_m * y;
        go(&robot, &free, pose(tip - prm.approach_offset_m * y, q), &prm.stream, slot(free.id())).await?;
        go(&robot, &free, pose(tip, q), &prm.stream, slot(free.id())).await?;
        free.jaw_move(prm.close_rad).await.map_err(failure)?;
        let jaw = free.jaw_measured().map_err(failure)?;
        if jaw <= prm.min_jaw_rad {
            // Missed: reopen and back off; the holder still holds.
            free.jaw_move(prm.open_rad).await.map_err(failure)?;
            go_by(&robot, &free, -prm.approach_offset_m * y, &prm.stream, slot(free.id())).await?;
            p.set("steps", steps)?;
            p.set("cone_escapes", cone_escapes)?;
            p.set("holder", holder.id().name().to_ascii_lowercase())?;
            p.set("needle_distance", needle_distance(&holder, thread_left, needle_seen)?)?;
            return Err(ActionError::failure(format!(
                "handoff {i}: {} closed on nothing {:.1} mm below {} (jaw at {:.1}°)",
                free.id(),
                (hold_at - goal).norm() * 1e3,
                holder.id(),
                jaw.to_degrees()
            ))
            .with_code(reasons::HANDOFF_MISSED));
        }
        // The holder lets go and backs off along its own approach axis.
        holder.jaw_move(prm.open_rad).await.map_err(failure)?;
        let back = holder.measured_cp().map_err(failure)?.rotation * Vector3::y();
        go_by(&robot, &holder, -prm.retract_m * back, &prm.stream, slot(holder.id())).await?;
        // The new holder lifts the thread and needle back up to the old holder's height.
        let rise = (hold_at - position(&free)?).dot(&n);
        if rise > 1e-6 {
            go_by(&robot, &free, rise * n, &prm.stream, slot(free.id())).await?;
        }
        let left_below = (hold_at - position(&free)?).dot(&n);
        let taken = (hold_at - goal).dot(&n);
        // The thread left by the bookkeeping: what the new holder took below the old one, less
        // what still hangs between them. An observation measures it along the curve, but only
        // a curve that ends at the needle (located there) measures it to the needle: a curve
        // that ends where the thread goes behind an instrument or under gauze measures less,
        // and fishing would stop short.
        let booked = thread_left - (taken - left_below.max(0.0));
        thread_left = match observed {
            Some(o) if needle_seen.is_some() => o.arc_from_needle_m,
            Some(o) => o.arc_from_needle_m.max(booked),
            None => booked,
        };
        // The needle rose with the lift: where it was seen before no longer holds.
        needle_seen = None;
        looked = false;
        std::mem::swap(&mut holder, &mut free);
        steps += 1;
    }
    // Out of handoffs right after one: the needle hangs higher than last seen, look once more.
    if prm.look && !looked {
        let hold_at = position(&holder)?;
        needle_seen = look(&ctx, &robot, &p, &prm, hold_at, thread_left, n, 0.0).await?.needle;
    }
    let mut d = needle_distance(&holder, thread_left, needle_seen)?;
    if thread_ran_out && needle_seen.is_some() && thread_left < d {
        // No thread left for a handoff: the holder is as near the needle as fishing brings it,
        // and no farther from it than the thread between them is long (the located needle
        // under the holder's jaw, its swage hidden, can look farther).
        tracing::info!("{}: the needle as located is {:.1} mm from {}, the thread left to it {:.1} mm: the thread's length bounds the distance", p.node_path(), d * 1e3, holder.id(), thread_left * 1e3);
        d = thread_left.max(0.0);
    }
    p.set("steps", steps)?;
    p.set("cone_escapes", cone_escapes)?;
    p.set("holder", holder.id().name().to_ascii_lowercase())?;
    p.set("needle_distance", d)?;
    if d > prm.reach_m {
        return Err(ActionError::failure(format!("after {steps} handoffs {} is {:.1} mm from the needle (reach {:.1} mm)", holder.id(), d * 1e3, prm.reach_m * 1e3)).with_code(reasons::NEEDLE_NOT_REACHED));
    }
    Ok(Status::Success)
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let spec = NodeSpec::action("fishing", "Walk down the hanging thread with both grippers, handing it over, until the holder is within reach of the needle (docs/method.md §7, Algorithm 2).")
        .port(PortSpec::typed("arm", Direction::In, ARM).doc("the arm holding the thread now"))
        .port(PortSpec::typed("tissue", Direction::In, Shared::<TissueEstimate>::port_type()).doc("the tissue estimate: its normal n"))
        .port(PortSpec::typed("thread_length", Direction::In, PortType::Length).doc("l_thread: thread from the holder to the needle (select_grasp's arc_length)"))
        .port(PortSpec::typed("step", Direction::In, PortType::Length).default("15mm").doc("s, when jaw_half_opening and cone_half_angle are not given"))
        .port(PortSpec::typed("jaw_half_opening", Direction::In, PortType::Length).optional().doc("w: half the jaw opening at the thread (s = w / tan θ)"))
        .port(PortSpec::typed("cone_half_angle", Direction::In, PortType::Angle).optional().doc("θ: half-angle of the cone the hanging thread may occupy"))
        .port(PortSpec::typed("h_workspace", Direction::In, PortType::Length).default("60mm").doc("above this (or the holder's height above the tissue, when lower) l_thread is taken in steps of s, else in one"))
        .port(PortSpec::typed("needle_end", Direction::In, PortType::Pose).optional().doc("the needle's position from a locator (else estimated from the thread left)"))
        .port(PortSpec::typed("lower", Direction::In, PortType::Length).default("0").doc("take every goal this much further down the thread (a re-approach after a missed handoff)"))
        .port(PortSpec::typed("into_view", Direction::In, PortType::Bool).default("false").doc("with look: a holder or goal out of the camera's view is brought into it before the look, the holder moving parallel to the tissue towards the optical axis"))
        .port(PortSpec::typed("view_margin", Direction::In, PortType::Float).default("40").doc("with into_view: pixels the holder and the goal must keep from the borders of both images"))
        .port(PortSpec::typed("look", Direction::In, PortType::Bool).default("false").doc("before each handoff, reconstruct the hanging thread and close on it where it is, not where the plan puts it"))
        .port(PortSpec::typed("min_arc", Direction::In, PortType::Length).default("3mm").doc("with look: close on the thread at least this far from the needle end"))
        .port(PortSpec::typed("min_reliability", Direction::In, PortType::Float).default("0.4").doc("with look: trust the thread seen where its reliability is at least this"))
        .port(PortSpec::typed("max_lateral_error", Direction::In, PortType::Length).default("0").doc("with look: or, when above 0, where its depth error moves it at most this far across the thread (the hanging strand runs along the line of sight; docs/method.md §7)"))
        .port(PortSpec::typed("reach", Direction::In, PortType::Length).default("10mm").doc("done when the holder is this close to the needle"))
        .port(PortSpec::typed("approach_offset", Direction::In, PortType::Length).default("20mm").doc("the free gripper's pre-approach distance along its approach axis"))
        .port(PortSpec::typed("tissue_clearance", Direction::In, PortType::Length).default("4mm").doc("no handoff nearer the tissue than this (along n): the blades are 1.5 mm either side of the goal, δs 1 mm, and the open jaw reaches 9 mm over a tissue that may slope"))
        .port(PortSpec::typed("bite", Direction::In, PortType::Length).default("0").doc("the free gripper's tips go this far past the thread along its approach axis, so the thread sits inside the jaws"))
        .port(PortSpec::typed("retract", Direction::In, PortType::Length).default("20mm").doc("how far the releasing holder backs off"))
        .port(PortSpec::typed("open_angle", Direction::In, PortType::Angle).default("60deg").doc("jaw open"))
        .port(PortSpec::typed("close_angle", Direction::In, PortType::Angle).default("-20deg").doc("jaw closed"))
        .port(PortSpec::typed("min_jaw_angle", Direction::In, PortType::Angle).default("-10deg").doc("a closed jaw below this holds nothing"))
        .port(PortSpec::typed("speed_m_s", Direction::In, PortType::Float).default("0.01").doc("gripper speed (m/s)"))
        .port(PortSpec::typed("rate_hz", Direction::In, PortType::Float).default("100").doc("servo_cp setpoints per second of robot time (at least 100)"))
        .port(PortSpec::typed("settle", Direction::In, PortType::Duration).default("1s").doc("longest wait for an arm to reach a path's end"))
        .port(PortSpec::typed("goals", Direction::Out, PortType::List(Box::new(PortType::Pose))).doc("the goals p_hold − i·s·n (camera frame, as the thread hung at the start)"))
        .port(PortSpec::typed("steps", Direction::Out, PortType::Int).doc("handoffs done"))
        .port(PortSpec::typed("cone_escapes", Direction::Out, PortType::Int).doc("with look: handoffs where the thread lay outside the cone under the holder"))
        .port(PortSpec::typed("holder", Direction::Out, ARM).doc("the arm holding the thread at the end"))
        .port(PortSpec::typed("needle_distance", Direction::Out, PortType::Length).doc("the holder's distance to the needle at the end, also after a missed handoff (estimate: the thread left below the holder without needle_end)"))
        .resource("psm1")
        .resource("psm2");
    let ctx = ctx.clone();
    reg.add_action(spec, move |_| {
        let ctx = ctx.clone();
        let moving = [MovingArm::default(), MovingArm::default()];
        let m2 = moving.clone();
        Ok(Box::new(FnAction::with_cleanup(
            move |ports: Ports| {
                let ctx = ctx.clone();
                let moving = moving.clone();
                async move {
                    let robot = ctx.robot(ports.node_path())?;
                    run(ctx, robot, ports, moving).await
                }
            },
            move || {
                let (a, b) = (m2[0].hold_on_halt(), m2[1].hold_on_halt());
                async move {
                    a.await;
                    b.await;
                }
            },
        )))
    });
}
