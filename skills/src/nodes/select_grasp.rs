//! `select_grasp`: the grasp point on the thread (docs/method.md §3, eqs. 9–12) and the
//! gripper pose and pre-grasp pose (§4, eq. 13), from the `reconstruct` node's estimates.
//!
//! Besides the chosen grasp it writes the thread length from the needle end to the grasp point
//! along the curve (`arc_length`, Algorithm 1's threadLength), the sample's index, and the
//! ranked candidates ([`RankedGrasps`], with the poses of each) from which `next_grasp` takes
//! the next-best point after a failure without re-imaging. An `exclude` input
//! ([`GraspExclusions`], from `exclude_grasp`) removes stretches and points that failed.
//!
//! Samples where the spline fit needed the QP relaxation (docs/method.md §1, step 5) and does
//! not stay inside the reliability region of the nearest keypoint are not reliable.
//!
//! With `reel run --record DIR`, every selection leaves a picture of the ranked candidates,
//! the chosen point with its gripper frame and what each constraint removed
//! ([`super::grasp_picture`]); on the left image when the node is given the `frame`.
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
use super::reasons;
use crate::manipulation::grasp_selection::SampleM;
use crate::manipulation::jaw_footprint::JawGeometry;
use crate::manipulation::{GraspExclusions, GraspParams, GraspPose, GraspSelection, grasp_pose, grasp_pose_normal, select_grasp};
use reel_geometry::TissueSurface;
use reel_perception::{ThreadEstimate, TissueEstimate};

/// The ranked grasp candidates of one selection, best first, each with its grasp and
/// pre-grasp poses (camera frame): what `next_grasp` takes the next-best point from.
#[derive(Debug, Clone)]
pub struct RankedGrasps {
    pub selection: GraspSelection,
    /// The poses of `selection.candidates[k]` (`None` where eq. 13 is degenerate there).
    pub poses: Vec<Option<GraspPose>>,
}

/// How the gripper approaches (the `approach`, `offset` and `reach_depth_bound` ports).
#[derive(Debug, Clone, Copy)]
struct Approach {
    along_normal: bool,
    offset_m: f64,
    reach_depth_bound: bool,
    /// Grasping under the thread: the tips no nearer the tissue than this (δs), measured along
    /// its normal (m).
    min_tip_clearance_m: Option<f64>,
}

/// The grasp and pre-grasp poses at sample `i` (eq. 13 or its normal variant).
fn pose_at(samples: &[SampleM], i: usize, tissue: &TissueSurface, a: Approach) -> Option<GraspPose> {
    let normal = tissue.normal();
    let prev = if i > 0 { samples[i - 1].position } else { 2.0 * samples[i].position - samples[(i + 1).min(samples.len() - 1)].position };
    let mut pose = if a.along_normal { grasp_pose_normal(samples[i].position, prev, normal, a.offset_m) } else { grasp_pose(samples[i].position, prev, normal, a.offset_m) }?;
    if a.reach_depth_bound {
        let y = pose.grasp.rotation * Vector3::y();
        let extra_depth = (samples[i].depth_upper - samples[i].position.z).max(0.0);
        // Along y until the depth (z) has grown by the bound; y points into the tissue.
        if y.z > 0.2 {
            pose.grasp.translation.vector += y * (extra_depth / y.z);
        }
    }
    if let Some(min_clearance) = a.min_tip_clearance_m {
        // Back along y (towards the camera, on the line to the pre-grasp point, which stays)
        // until the tips are δs above the tissue: y goes
        // into it, at `into` metres of height per metre. The clearance is a median over the
        // nearest cloud points, so measured again after each step.
        let y = pose.grasp.rotation * Vector3::y();
        let into = -y.dot(&normal);
        if into > 0.2 {
            for _ in 0..3 {
                let short = min_clearance - tissue.clearance(&pose.grasp.translation.vector);
                if short <= 1e-6 {
                    break;
                }
                pose.grasp.translation.vector -= y * (short / into);
            }
        }
    }
    Some(pose)
}

/// Which region constraints a fit dropped, from its `fit_status` (docs/method.md §1, step 5:
/// "pixel bounds relaxed" kept only the depth bounds, "regions relaxed" dropped both).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Relaxation {
    pub pixels_dropped: bool,
    pub depth_dropped: bool,
}

impl Relaxation {
    pub fn of(fit_status: &str) -> Self {
        Relaxation { pixels_dropped: fit_status.contains("pixel bounds relaxed") || fit_status.contains("regions relaxed"), depth_dropped: fit_status.contains("regions relaxed") }
    }
}

/// Whether the curve's point `p` at a keypoint's parameter lies in that keypoint's region, for
/// the constraints the fit dropped (the ones it kept hold by construction).
pub fn region_kept(p: &Vector3<f64>, region: &reel_perception::reliability::Region, camera: &reel_perception::RectifiedCamera, relaxed: Relaxation) -> bool {
    let depth_ok = !relaxed.depth_dropped || (p.z >= region.z_lower - 1e-9 && p.z <= region.z_upper + 1e-9);
    let pixel_ok = !relaxed.pixels_dropped || {
        let (u, v) = camera.project_left(p);
        (u - region.u).abs() <= region.eps_px + 1e-9 && (v - region.v).abs() <= region.eps_px + 1e-9
    };
    depth_ok && pixel_ok
}

/// Whether the fit stays inside each keypoint's region.
fn regions_kept(thread: &ThreadEstimate) -> Vec<bool> {
    let relaxed = Relaxation::of(&thread.fit_status);
    thread.regions.iter().zip(&thread.region_params).map(|(r, &s)| region_kept(&thread.spline.eval(s), r, &thread.camera, relaxed)).collect()
}

/// The samples in metres, each marked with whether the fit kept the region of the keypoint
/// nearest it (by spline parameter).
pub fn samples_m(thread: &ThreadEstimate) -> Vec<SampleM> {
    let unit = thread.unit_to_m.unwrap_or(1.0);
    let kept = regions_kept(thread);
    thread
        .samples
        .iter()
        .map(|s| {
            let nearest = thread.region_params.iter().enumerate().min_by(|a, b| (a.1 - s.s).abs().total_cmp(&(b.1 - s.s).abs())).map(|(j, _)| j);
            let region_ok = nearest.map(|j| kept[j]).unwrap_or(true);
            SampleM { position: s.position * unit, arc_length: s.arc_length * unit, reliability: s.reliability, depth_upper: s.depth_upper * unit, region_ok }
        })
        .collect()
}

/// Writes one candidate's outputs.
pub(crate) fn write_choice(p: &Ports, ranked: &RankedGrasps, k: usize) -> Result<(), ActionError> {
    let c = &ranked.selection.candidates[k];
    let pose = ranked.poses[k].ok_or_else(|| ActionError::failure("grasp point geometry is degenerate (thread along the line of sight)").with_code(reasons::NO_CANDIDATE))?;
    p.set("grasp", from_isometry(&pose.grasp))?;
    p.set("pre_grasp", from_isometry(&pose.pre_grasp))?;
    p.set("arc_length", c.arc_length_m)?;
    p.set("index", c.index as i64)?;
    Ok(())
}

pub(crate) fn outputs(spec: NodeSpec) -> NodeSpec {
    spec.port(PortSpec::typed("grasp", Direction::Out, PortType::Pose).doc("grasp pose (camera frame)"))
        .port(PortSpec::typed("pre_grasp", Direction::Out, PortType::Pose).doc("pre-grasp pose (camera frame)"))
        .port(PortSpec::typed("arc_length", Direction::Out, PortType::Length).doc("thread length from the needle end to the grasp point along the curve"))
        .port(PortSpec::typed("index", Direction::Out, PortType::Int).doc("the grasp sample's index (0 = needle end)"))
}

pub(crate) fn exclusions(p: &Ports) -> Result<Shared<GraspExclusions>, ActionError> {
    Ok(p.get_opt::<Shared<GraspExclusions>>("exclude")?.unwrap_or_else(|| Shared::new(GraspExclusions::default())))
}

pub fn register(reg: &mut Registry, ctx: &SkillContext) {
    let d = GraspParams::default();
    let spec = NodeSpec::condition("select_grasp", "Choose the grasp point on the thread (closest to the needle, far from the tissue, reliable, not steep, not excluded) and the grasp and pre-grasp poses; rank every candidate.")
        .port(PortSpec::typed("thread", Direction::In, Shared::<ThreadEstimate>::port_type()).doc("from reconstruct"))
        .port(PortSpec::typed("tissue", Direction::In, Shared::<TissueEstimate>::port_type()).doc("from reconstruct"))
        .port(PortSpec::typed("exclude", Direction::In, Shared::<GraspExclusions>::port_type()).optional().unset_ok().doc("stretches and points ruled out (from exclude_grasp)"))
        .port(PortSpec::typed("frame", Direction::In, Shared::<reel_robot::StereoFrame>::port_type()).optional().doc("the stereo pair the thread came from: the background of the --record picture"))
        .port(PortSpec::typed("alpha", Direction::In, PortType::Float).default(&d.alpha.to_string()).doc("weight of the arc length to the needle"))
        .port(PortSpec::typed("beta", Direction::In, PortType::Float).default(&d.beta.to_string()).doc("weight of the distance to the tissue"))
        .port(PortSpec::typed("safety_margin", Direction::In, PortType::Length).default("1mm").doc("δs above the tissue"))
        .port(PortSpec::typed("min_reliability", Direction::In, PortType::Float).default(&d.min_reliability.to_string()).doc("δr"))
        .port(PortSpec::typed("max_depth_slope", Direction::In, PortType::Float).default(&d.max_depth_slope.to_string()).doc("δv: largest depth change per unit of arc between neighbouring samples (mm per mm)"))
        .port(PortSpec::typed("offset", Direction::In, PortType::Length).default("20mm").doc("δoffset of the pre-grasp point along the gripper y axis"))
        .port(PortSpec::typed("approach", Direction::In, PortType::Choice(&["view", "normal"])).default("view").doc("gripper y axis: eq. 13 (from the view ray) or along the tissue normal (blades parallel to the tissue)"))
        .port(PortSpec::typed("reach_depth_bound", Direction::In, PortType::Bool).default("true").doc("tips to the upper depth bound k̄ instead of the estimate"))
        .port(PortSpec::typed("jaw_margin", Direction::In, PortType::Length).optional().doc("when given, the open jaw's footprint at each candidate's pose must stay this far in front of the tissue (off by default)"))
        .port(PortSpec::typed("jaw_length", Direction::In, PortType::Length).default("9mm").doc("the jaw from pivot to tips (the open jaw's footprint must be δs clear of the tissue)"))
        .port(PortSpec::typed("jaw_width", Direction::In, PortType::Length).default("3mm").doc("a blade's width across the closing plane"))
        .port(PortSpec::typed("open_angle", Direction::In, PortType::Angle).default("60deg").doc("the opening the jaw approaches with (open_jaw's angle)"))
        .port(PortSpec::typed("use_depth_bound", Direction::In, PortType::Bool).default("true").doc("eq. 10 with the upper depth bound k̄; false takes the estimate (the reliability ablation, with min_reliability 0)"))
        .port(PortSpec::typed("capture_margin", Direction::In, PortType::Length).optional().doc("grasping under the thread: eq. 10 asks the estimate to be δs + this above the tissue along its normal (not k̄ δs above it), and the tips go to k̄ but never nearer the tissue than δs (docs/method.md §3)"))
        .port(PortSpec::typed("crossing_clearance", Direction::In, PortType::Length).default("0mm").doc("beyond the paper: no candidate with another strand of the thread within this distance across the tissue normal (a crossing, or a strand alongside: the jaw may take it, or both); 0 (the default) turns it off (docs/method.md §3, \"Crossings\")"))
        .port(PortSpec::typed("height_along_normal", Direction::In, PortType::Bool).default("false").doc("eq. 10 as the deepest point's height above the tissue along its normal alone (as the safety filter measures it), without the paper's depth comparison with the nearest tissue point"));
    let spec = outputs(spec)
        .port(PortSpec::typed("ranked", Direction::Out, Shared::<RankedGrasps>::port_type()).doc("every candidate, best first, with its poses (for next_grasp)"))
        .port(PortSpec::typed("candidates", Direction::Out, PortType::Int).doc("number of samples that met every constraint"));
    let ctx = ctx.clone();
    reg.add_condition(spec, move |_| {
        let ctx = ctx.clone();
        Ok(Box::new(move |p: &Ports| -> Result<bool, ActionError> {
            let thread: Shared<ThreadEstimate> = p.get("thread")?;
            let tissue: Shared<TissueEstimate> = p.get("tissue")?;
            let exclude = exclusions(p)?;
            let params = GraspParams {
                alpha: p.get("alpha")?,
                beta: p.get("beta")?,
                safety_margin_m: p.get("safety_margin")?,
                min_reliability: p.get("min_reliability")?,
                max_depth_slope: p.get("max_depth_slope")?,
                use_depth_bound: p.get("use_depth_bound")?,
                height_along_normal: p.get("height_along_normal")?,
                capture_margin_m: p.get_opt("capture_margin")?,
                crossing_clearance_m: p.get("crossing_clearance")?,
            };
            let approach = Approach {
                along_normal: p.get::<String>("approach")? == "normal",
                offset_m: p.get("offset")?,
                reach_depth_bound: p.get("reach_depth_bound")?,
                min_tip_clearance_m: params.capture_margin_m.map(|_| params.safety_margin_m),
            };
            let samples = samples_m(&thread);
            let record = |verdicts: &[crate::manipulation::Verdict], ranked: &[usize], chosen: Option<(usize, GraspPose)>, rejected: crate::manipulation::Rejections| {
                let Some(rec) = &ctx.recording else { return };
                let frame = p.get_opt::<Shared<reel_robot::StereoFrame>>("frame").ok().flatten();
                let left = frame.and_then(|f| super::robot_adapters::stereo_pair(&f).ok()).map(|pair| pair.left);
                let stem = rec.next_grasp_stem();
                let picture = super::grasp_picture::GraspPicture { thread: &thread, samples: &samples, verdicts, ranked, chosen, rejected, title: format!("{stem} {}", p.node_path()) };
                if let Err(e) = picture.record(&rec.dir, &stem, left.as_ref()) {
                    tracing::warn!("{}: {e}", p.node_path());
                }
            };
            let mut sel = match select_grasp(&samples, &tissue.surface, &params, &exclude) {
                Ok(sel) => sel,
                Err(e) => {
                    if let crate::manipulation::GraspSelectionError::NoSafeGraspPoint { rejected, .. } = &e {
                        record(&crate::manipulation::classify(&samples, &tissue.surface, &params, &exclude), &[], None, *rejected);
                    }
                    // A parameter out of range is the tree's mistake, not the scene's: it stops
                    // the run (a fallback to another selection would hide it).
                    if matches!(e, crate::manipulation::GraspSelectionError::InvalidParameter { .. }) {
                        return Err(ActionError::fatal(format!("{}: {e}", p.node_path())).with_code(reasons::INVALID_PARAMETER));
                    }
                    return Err(ActionError::failure(e).with_code(reasons::NO_CANDIDATE));
                }
            };
            // Each candidate's poses, by sample index, computed once.
            let pose_of: std::collections::HashMap<usize, Option<GraspPose>> = sel.candidates.iter().map(|c| (c.index, pose_at(&samples, c.index, &tissue.surface, approach))).collect();
            // With `jaw_margin`, the open jaw at each candidate's pose must stay that far in
            // front of the tissue.
            if let Some(margin) = p.get_opt::<f64>("jaw_margin")? {
                let jaw = JawGeometry { length_m: p.get("jaw_length")?, width_m: p.get("jaw_width")?, open_rad: p.get("open_angle")? };
                if !sel.reject_open_jaw(|c| pose_of[&c.index].is_some_and(|g| jaw.clearance(&g.grasp, &tissue.surface) < margin)) {
                    record(&sel.verdicts, &[], None, sel.rejected);
                    let e = crate::manipulation::GraspSelectionError::NoSafeGraspPoint { samples: sel.samples, rejected: sel.rejected, min_reliability: params.min_reliability };
                    return Err(ActionError::failure(e).with_code(reasons::NO_CANDIDATE));
                }
            }
            let poses = sel.candidates.iter().map(|c| pose_of[&c.index]).collect();
            let ranked = RankedGrasps { selection: sel, poses };
            // The best candidate whose geometry is not degenerate.
            let k = ranked.poses.iter().position(|p| p.is_some()).unwrap_or(0);
            let order: Vec<usize> = ranked.selection.candidates.iter().map(|c| c.index).collect();
            let chosen = ranked.poses.get(k).copied().flatten().map(|g| (ranked.selection.candidates[k].index, g));
            record(&ranked.selection.verdicts, &order, chosen, ranked.selection.rejected);
            write_choice(p, &ranked, k)?;
            p.set("candidates", ranked.selection.candidates.len() as i64)?;
            p.set("ranked", Shared::new(ranked))?;
            Ok(true)
        }))
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use reel_perception::RectifiedCamera;
    use reel_perception::reliability::Region;

    #[test]
    fn under_the_thread_the_tips_reach_for_the_depth_bound_but_stop_delta_s_above_the_tissue() {
        // tissue plane at z 0.104 seen from above (normal towards the camera), a thread along x
        // at 0.1; approach along the normal, δs 2 mm
        let pts: Vec<Vector3<f64>> = (-20..=20).flat_map(|i| (-20..=20).map(move |j| Vector3::new(i as f64 * 1e-3, j as f64 * 1e-3, 0.104))).collect();
        let tissue = TissueSurface::new(pts, vec![], Vector3::new(0.0, 0.0, -1.0)).unwrap();
        let thread = |upper: f64| -> Vec<SampleM> { (0..5).map(|i| SampleM { position: Vector3::new(i as f64 * 1e-3, 0.0, 0.1), arc_length: i as f64 * 1e-3, reliability: 0.9, depth_upper: upper, region_ok: true }).collect() };
        let approach = |under: bool| Approach { along_normal: true, offset_m: 0.02, reach_depth_bound: true, min_tip_clearance_m: under.then_some(0.002) };
        // (k̄, grasping under the thread, the tips' depth)
        for (upper, under, tip_z) in [(0.1025, false, 0.1025), (0.1025, true, 0.102), (0.101, true, 0.101)] {
            let pose = pose_at(&thread(upper), 2, &tissue, approach(under)).unwrap();
            let tip = pose.grasp.translation.vector;
            assert!((tip.z - tip_z).abs() < 1e-6 && (tip.x - 0.002).abs() < 1e-9, "k̄ {upper}, under {under}: tips at {tip:?}");
            // the pre-grasp point stays on the approach line, 20 mm above the point
            assert!((pose.pre_grasp.translation.vector - Vector3::new(0.002, 0.0, 0.08)).norm() < 1e-6);
        }
    }

    #[test]
    fn a_relaxed_fit_is_checked_against_the_constraints_it_dropped() {
        let cam = RectifiedCamera { fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0, cx_right: 320.0, baseline: 0.005, width: 640, height: 480 };
        // a keypoint at pixel (320, 240), depth 0.1 ± 1 mm, 2 px
        let region = Region { u: 320.0, v: 240.0, eps_px: 2.0, z: 0.1, z_lower: 0.099, z_upper: 0.101, measured: true, sigma_z: 1e-3, path_pos: 0.0 };
        let inside = Vector3::new(0.0, 0.0, 0.1);
        let too_deep = Vector3::new(0.0, 0.0, 0.103);
        let off_pixel = Vector3::new(0.001, 0.0, 0.1); // 6 px to the right
        let none = Relaxation::of("Solved");
        let pixels = Relaxation::of("Solved (pixel bounds relaxed)");
        let all = Relaxation::of("AlmostSolved (regions relaxed) after PrimalInfeasible,PrimalInfeasible");
        assert_eq!(none, Relaxation { pixels_dropped: false, depth_dropped: false });
        assert_eq!(pixels, Relaxation { pixels_dropped: true, depth_dropped: false });
        assert_eq!(all, Relaxation { pixels_dropped: true, depth_dropped: true });
        // (point, relaxation, kept)
        for (p, rel, want) in [
            (too_deep, none, true),   // a constrained fit holds its regions
            (off_pixel, none, true),
            (inside, all, true),
            (too_deep, all, false),
            (off_pixel, all, false),
            (off_pixel, pixels, false),
            (too_deep, pixels, true), // the depth bounds were kept
        ] {
            assert_eq!(region_kept(&p, &region, &cam, rel), want, "{p:?} {rel:?}");
        }
    }
}
