//! Grasp-point selection on the reconstructed thread (the paper's eqs. 9–12, docs/method.md §3).
//!
//! argmin over samples i of α·l(p_i) − β·d(p_i, Q), where l is the arc length from the needle
//! end and d the distance to the nearest tissue point q*_i (kiddo), subject to
//! - above tissue (eq. 10): k̄_{i,z} + δs < q*_{i,z} — the deepest the thread point can be,
//!   plus a margin, is still in front of the tissue — and at least δs above the tissue as the
//!   safety filter measures it, so the grasp it picks is one the arm may approach. With
//!   [`GraspParams::height_along_normal`] only the latter: the deepest the point can be (its
//!   viewing ray at k̄) at least δs above the tissue along its normal. The paper's form compares
//!   depths with the nearest tissue point, which lies beside the thread rather than under it
//!   (the cloud has no points under the thread, docs/method.md §2; on tissue tilted towards the
//!   camera the nearest point left lies up the slope), so a thread millimetres above the tissue
//!   fails it (docs/method.md §3);
//! - reliable (eq. 11): r_i > δr, and the spline fit kept the reliability regions there (a fit
//!   that needed the QP relaxation, docs/method.md §1 step 5, and leaves the region of the
//!   keypoint nearest the sample is not reliable whatever r_i says);
//! - not steep (eq. 12): |p_{i±1,z} − p_{i,z}| ≤ δv·|l(p_{i±1}) − l(p_i)|, δv being a slope (mm
//!   of depth per mm of arc), so the limit does not change with the thread's length or the
//!   number of samples (docs/method.md §3);
//! - not excluded: outside every arc-length range and away from every point a recovery branch
//!   excluded ([`GraspExclusions`]);
//! - beyond the paper, off by default: not near another strand
//!   ([`GraspParams::crossing_clearance_m`]): no sample of the thread that is more than
//!   [`CROSSING_ARC_FACTOR`] times that clearance away along the curve lies within it, measured
//!   across the tissue normal (a strand passing over or under, or lying alongside). The jaw
//!   closing there may take the other strand, or both (docs/method.md §3, "Crossings").
//!
//! Positions are in metres (the camera frame: z is depth). The result ranks every candidate,
//! best first, so a later node can take the next-best one. No candidate left is the typed
//! failure [`GraspSelectionError::NoSafeGraspPoint`], with how many samples each constraint
//! removed, so a tree can recover (re-image, change the situation, ask the operator).

use nalgebra::Vector3;
use reel_geometry::TissueSurface;

/// With [`GraspParams::crossing_clearance_m`] c: samples nearer than c across the tissue normal
/// count as another strand when they are more than this times c apart along the thread (a
/// strand's own neighbours within c of a point are at most a few c away along it, unless it
/// turns back within a circle of that size, a hairpin, which is another strand for the jaw).
pub const CROSSING_ARC_FACTOR: f64 = 3.0;

/// One thread sample as grasp selection needs it (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleM {
    pub position: Vector3<f64>,
    /// Arc length from the needle end.
    pub arc_length: f64,
    pub reliability: f64,
    /// Upper depth bound k̄ (the larger z).
    pub depth_upper: f64,
    /// The spline fit satisfies the reliability region of the keypoint nearest this sample
    /// (false where a relaxed fit left it).
    pub region_ok: bool,
}

/// The weights and thresholds (paper's values by default).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct GraspParams {
    /// α: weight of the arc length to the needle.
    pub alpha: f64,
    /// β: weight of the distance to the tissue.
    pub beta: f64,
    /// δs: margin between the thread's deepest bound and the tissue (m).
    pub safety_margin_m: f64,
    /// δr: reliability threshold.
    pub min_reliability: f64,
    /// δv as a slope: the largest depth change per unit of arc length between neighbouring
    /// samples (m/m, i.e. mm of depth per mm of arc).
    pub max_depth_slope: f64,
    /// Eq. 10 with the thread's upper depth bound k̄ (the paper's reliability-aware selection);
    /// false takes the depth estimate itself (the reliability ablation, with δr = 0).
    pub use_depth_bound: bool,
    /// Eq. 10 as the height of the deepest point (along its viewing ray) above the tissue along
    /// its normal alone, without the paper's depth comparison with the nearest tissue point.
    pub height_along_normal: bool,
    /// Grasping under the thread (docs/method.md §3, "Grasping under the thread"): when given,
    /// eq. 10 asks the estimated point itself to be δs plus this margin above the tissue along
    /// its normal, instead of its depth bound k̄ to be δs above it; the tips then go to k̄ but
    /// never nearer the tissue than δs (the `select_grasp` node's poses), so a thread that lies
    /// between δs and k̄ is still between the blades when they close, and one that lies lower
    /// is missed (an empty grasp), not pinched with the tissue (m).
    pub capture_margin_m: Option<f64>,
    /// Beyond the paper: a sample with another strand of the thread within this distance across
    /// the tissue normal is no candidate (module doc); 0 turns it off (m).
    pub crossing_clearance_m: f64,
}

impl Default for GraspParams {
    fn default() -> Self {
        GraspParams { alpha: 0.7, beta: 1.0, safety_margin_m: 1e-3, min_reliability: 0.4, max_depth_slope: 0.6, use_depth_bound: true, height_along_normal: false, capture_margin_m: None, crossing_clearance_m: 0.0 }
    }
}

/// Stretches and points of the thread a recovery branch ruled out (a grasp that failed there,
/// two strands caught, a crossing): samples inside are not candidates.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct GraspExclusions {
    /// Arc-length ranges [from, to] from the needle end (m).
    pub arc_ranges_m: Vec<[f64; 2]>,
    /// Camera-frame points with a radius (m): samples nearer than the radius are excluded.
    pub points_m: Vec<([f64; 3], f64)>,
}

impl GraspExclusions {
    /// The arc-length range [from, to] (either order) added.
    pub fn with_arc_range(mut self, from_m: f64, to_m: f64) -> Self {
        self.arc_ranges_m.push([from_m.min(to_m), from_m.max(to_m)]);
        self
    }
    /// A ball of `radius_m` about `point_m` added.
    pub fn with_point(mut self, point_m: [f64; 3], radius_m: f64) -> Self {
        self.points_m.push((point_m, radius_m));
        self
    }
    /// Whether a sample at `position` and arc length `arc_length_m` is excluded.
    pub fn excludes(&self, position: &Vector3<f64>, arc_length_m: f64) -> bool {
        self.arc_ranges_m.iter().any(|[a, b]| arc_length_m >= *a && arc_length_m <= *b)
            || self.points_m.iter().any(|(p, r)| (Vector3::from(*p) - position).norm() < *r)
    }
    pub fn is_empty(&self) -> bool {
        self.arc_ranges_m.is_empty() && self.points_m.is_empty()
    }
}

/// A sample that satisfies every constraint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GraspCandidate {
    /// Index of the sample (0 = needle end).
    pub index: usize,
    pub position_m: [f64; 3],
    /// Thread length from the needle end to this sample along the curve (Algorithm 1's
    /// threadLength at this point).
    pub arc_length_m: f64,
    pub tissue_distance_m: f64,
    /// α·l − β·d (smaller is better).
    pub score: f64,
}

/// How many samples each constraint removed (a sample can fail several).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Rejections {
    pub below_tissue: usize,
    pub unreliable: usize,
    /// Where the fit needed the QP relaxation and left the keypoint's region.
    pub relaxed_fit: usize,
    pub steep: usize,
    pub excluded: usize,
    /// Near another strand ([`GraspParams::crossing_clearance_m`]).
    pub crossing: usize,
    /// Where the open jaw at the grasp pose would reach into the tissue
    /// ([`super::jaw_footprint`], checked by the caller that knows the pose).
    pub open_jaw: usize,
}

/// The result: the best candidate and every candidate, best first.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GraspSelection {
    pub best: GraspCandidate,
    pub candidates: Vec<GraspCandidate>,
    pub rejected: Rejections,
    pub samples: usize,
    /// Every sample's verdict, in sample order (for pictures).
    pub verdicts: Vec<Verdict>,
}

impl GraspSelection {
    /// Removes the candidates `reject` names (their verdicts marked `open_jaw`, counted in
    /// `rejected.open_jaw`); whether any is left (then `best` is the best of them).
    pub fn reject_open_jaw(&mut self, reject: impl Fn(&GraspCandidate) -> bool) -> bool {
        let (out, keep): (Vec<GraspCandidate>, Vec<GraspCandidate>) = std::mem::take(&mut self.candidates).into_iter().partition(|c| reject(c));
        for c in &out {
            self.verdicts[c.index].open_jaw = true;
        }
        self.rejected.open_jaw += out.len();
        self.candidates = keep;
        match self.candidates.first() {
            Some(best) => {
                self.best = *best;
                true
            }
            None => false,
        }
    }

    /// The best candidate not excluded by `exclude` (the next-best after a failure).
    pub fn best_outside(&self, exclude: &GraspExclusions) -> Option<&GraspCandidate> {
        self.candidates.iter().find(|c| !exclude.excludes(&Vector3::from(c.position_m), c.arc_length_m))
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspSelectionError {
    #[error("no thread samples")]
    NoThread,
    #[error(
        "no safe grasp point: of {samples} samples {} are too close to the tissue, {} unreliable (r <= {min_reliability}), {} off their region in a relaxed fit, {} on steep segments, {} excluded, {} near another strand, {} with the open jaw in the tissue",
        rejected.below_tissue, rejected.unreliable, rejected.relaxed_fit, rejected.steep, rejected.excluded, rejected.crossing, rejected.open_jaw
    )]
    NoSafeGraspPoint { samples: usize, rejected: Rejections, min_reliability: f64 },
    #[error("invalid parameter {name} = {value}")]
    InvalidParameter { name: &'static str, value: f64 },
}

/// What the constraints say about one sample (a sample can fail several).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Verdict {
    pub below_tissue: bool,
    pub unreliable: bool,
    pub relaxed_fit: bool,
    pub steep: bool,
    pub excluded: bool,
    /// Another strand within the crossing clearance.
    pub crossing: bool,
    /// The open jaw at this sample's grasp pose would reach into the tissue.
    pub open_jaw: bool,
    /// d(p_i, Q), the distance to the nearest tissue point (m).
    pub tissue_distance_m: f64,
}

impl Verdict {
    /// The sample meets every constraint.
    pub fn ok(&self) -> bool {
        !(self.below_tissue || self.unreliable || self.relaxed_fit || self.steep || self.excluded || self.crossing || self.open_jaw)
    }
}

fn check_params(params: &GraspParams) -> Result<(), GraspSelectionError> {
    for (name, value) in [("alpha", params.alpha), ("beta", params.beta), ("safety_margin_m", params.safety_margin_m), ("max_depth_slope", params.max_depth_slope), ("capture_margin_m", params.capture_margin_m.unwrap_or(0.0)), ("crossing_clearance_m", params.crossing_clearance_m)] {
        if !value.is_finite() || value < 0.0 {
            return Err(GraspSelectionError::InvalidParameter { name, value });
        }
    }
    Ok(())
}

/// Whether another strand of the thread passes within `clearance_m` of each sample across the
/// unit normal `n` (more than [`CROSSING_ARC_FACTOR`]·clearance away along the thread); all
/// false for a clearance of 0.
pub fn near_another_strand(samples: &[SampleM], n: &Vector3<f64>, clearance_m: f64) -> Vec<bool> {
    if clearance_m.is_nan() || clearance_m <= 0.0 {
        return vec![false; samples.len()];
    }
    let across = |d: Vector3<f64>| (d - n * d.dot(n)).norm();
    let min_arc = CROSSING_ARC_FACTOR * clearance_m;
    samples
        .iter()
        .map(|a| samples.iter().any(|b| (a.arc_length - b.arc_length).abs() > min_arc && across(b.position - a.position) < clearance_m))
        .collect()
}

/// Every sample's verdict under eqs. 10–12 and the exclusions.
pub fn classify(samples: &[SampleM], tissue: &TissueSurface, params: &GraspParams, exclude: &GraspExclusions) -> Vec<Verdict> {
    let crossing = near_another_strand(samples, &tissue.normal(), params.crossing_clearance_m);
    let steep = |a: &SampleM, b: &SampleM| (a.position.z - b.position.z).abs() > params.max_depth_slope * (a.arc_length - b.arc_length).abs() + 1e-12;
    samples
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let nn = tissue.nearest(&s.position);
            let below_tissue = if let Some(capture) = params.capture_margin_m {
                // under the thread: the estimate δs + the capture margin above the tissue
                !(tissue.clearance(&s.position) >= params.safety_margin_m + capture)
            } else if params.height_along_normal {
                // the deepest the point can be: along its viewing ray (from the camera at the
                // origin) to the upper depth bound
                let deepest = if params.use_depth_bound && s.position.z > 0.0 { s.position * (s.depth_upper.max(s.position.z) / s.position.z) } else { s.position };
                !(tissue.clearance(&deepest) >= params.safety_margin_m)
            } else {
                // also as the safety filter measures it (along the surface's normal from the
                // nearest point) at the depth the grasp reaches for: a point the arm may not
                // approach is no candidate
                !((if params.use_depth_bound { s.depth_upper } else { s.position.z }) + params.safety_margin_m < nn.point_m.z)
                    || tissue.clearance(&Vector3::new(s.position.x, s.position.y, if params.use_depth_bound { s.depth_upper.max(s.position.z) } else { s.position.z })) < params.safety_margin_m
            };
            Verdict {
                below_tissue,
                unreliable: !(s.reliability > params.min_reliability),
                relaxed_fit: !s.region_ok,
                steep: (i > 0 && steep(&samples[i - 1], s)) || (i + 1 < samples.len() && steep(&samples[i + 1], s)),
                excluded: exclude.excludes(&s.position, s.arc_length),
                crossing: crossing[i],
                open_jaw: false,
                tissue_distance_m: nn.distance_m,
            }
        })
        .collect()
}

/// Selects the grasp point.
pub fn select_grasp(samples: &[SampleM], tissue: &TissueSurface, params: &GraspParams, exclude: &GraspExclusions) -> Result<GraspSelection, GraspSelectionError> {
    check_params(params)?;
    if samples.is_empty() {
        return Err(GraspSelectionError::NoThread);
    }
    let verdicts = classify(samples, tissue, params, exclude);
    let mut rejected = Rejections::default();
    let mut candidates = Vec::new();
    for (i, (s, v)) in samples.iter().zip(&verdicts).enumerate() {
        rejected.below_tissue += v.below_tissue as usize;
        rejected.unreliable += v.unreliable as usize;
        rejected.relaxed_fit += v.relaxed_fit as usize;
        rejected.steep += v.steep as usize;
        rejected.excluded += v.excluded as usize;
        rejected.crossing += v.crossing as usize;
        if v.ok() {
            candidates.push(GraspCandidate {
                index: i,
                position_m: [s.position.x, s.position.y, s.position.z],
                arc_length_m: s.arc_length,
                tissue_distance_m: v.tissue_distance_m,
                score: params.alpha * s.arc_length - params.beta * v.tissue_distance_m,
            });
        }
    }
    candidates.sort_by(|a, b| a.score.total_cmp(&b.score).then(a.index.cmp(&b.index)));
    match candidates.first() {
        Some(best) => Ok(GraspSelection { best: *best, candidates, rejected, samples: samples.len(), verdicts }),
        None => Err(GraspSelectionError::NoSafeGraspPoint { samples: samples.len(), rejected, min_reliability: params.min_reliability }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight thread along x at depth 0.1 m, 1 mm samples, above a tissue plane at 0.11 m.
    fn thread(n: usize) -> Vec<SampleM> {
        (0..n)
            .map(|i| SampleM { position: Vector3::new(i as f64 * 1e-3, 0.0, 0.1), arc_length: i as f64 * 1e-3, reliability: 0.9, depth_upper: 0.1005, region_ok: true })
            .collect()
    }

    fn plane(z: f64) -> TissueSurface {
        let mut v = Vec::new();
        for i in -10..60 {
            for j in -10..10 {
                v.push(Vector3::new(i as f64 * 1e-3, j as f64 * 1e-3, z));
            }
        }
        TissueSurface::new(v, vec![], Vector3::new(0.0, 0.0, -1.0)).unwrap()
    }

    #[test]
    fn a_point_near_another_strand_is_no_candidate_when_asked() {
        // a thread along x at depth 0.1 m (samples 0..=40, 1 mm apart), then back across
        // itself at the same depth: from (20, -20) to (20, 20) mm along y (samples 41..=81)
        let mut t = thread(41);
        for k in 0..41 {
            let arc = 0.040 + 0.001 + k as f64 * 1e-3;
            t.push(SampleM { position: Vector3::new(0.020, -0.020 + k as f64 * 1e-3, 0.1), arc_length: arc, reliability: 0.9, depth_upper: 0.1005, region_ok: true });
        }
        let n = Vector3::new(0.0, 0.0, -1.0);
        let near = near_another_strand(&t, &n, 0.004);
        // on the first strand: x within 4 mm of 20 mm (17..=23, strictly nearer than 4 mm)
        let first: Vec<usize> = (0..41).filter(|&i| near[i]).collect();
        assert_eq!(first, (17..=23).collect::<Vec<_>>());
        // on the second: y within 4 mm of 0 (samples 41 + 17..=23)
        let second: Vec<usize> = (41..82).filter(|&i| near[i]).collect();
        assert_eq!(second, (58..=64).collect::<Vec<_>>());
        // a strand's own neighbours never count, and 0 turns it off
        assert!(near_another_strand(&thread(41), &n, 0.004).iter().all(|x| !x));
        assert!(near_another_strand(&t, &n, 0.0).iter().all(|x| !x));
        // selection: the best is no longer at the crossing when the crossing is all that is
        // high; without the clearance it is
        for s in t.iter_mut() {
            s.depth_upper = 0.1095;
        }
        for i in [20, 61] {
            t[i].depth_upper = 0.1005;
        }
        t[5].depth_upper = 0.1005;
        let off = select_grasp(&t, &plane(0.11), &GraspParams::default(), &GraspExclusions::default()).unwrap();
        assert_eq!(off.candidates.iter().map(|c| c.index).collect::<Vec<_>>(), vec![5, 20, 61]);
        let on = select_grasp(&t, &plane(0.11), &GraspParams { crossing_clearance_m: 0.004, ..Default::default() }, &GraspExclusions::default()).unwrap();
        assert_eq!((on.best.index, on.candidates.len(), on.rejected.crossing), (5, 1, 14));
        let bad = select_grasp(&t, &plane(0.11), &GraspParams { crossing_clearance_m: -1e-3, ..Default::default() }, &GraspExclusions::default());
        assert!(matches!(bad, Err(GraspSelectionError::InvalidParameter { name: "crossing_clearance_m", .. })), "{bad:?}");
    }

    #[test]
    fn constraint_table() {
        // (name, how to change the thread, expected best index or None)
        type Edit = fn(&mut Vec<SampleM>);
        let cases: &[(&str, Edit, Option<usize>)] = &[
            ("all fine: nearest the needle wins", |_| {}, Some(0)),
            ("needle end unreliable", |t| t[..5].iter_mut().for_each(|s| s.reliability = 0.2), Some(5)),
            ("needle end touches tissue", |t| t[..8].iter_mut().for_each(|s| s.depth_upper = 0.1095), Some(8)),
            (
                "steep start: samples 0..3 rise 1 mm per sample",
                |t| t[..4].iter_mut().enumerate().for_each(|(i, s)| s.position.z = 0.1 - (4 - i) as f64 * 1e-3),
                Some(5),
            ),
            ("everything unreliable", |t| t.iter_mut().for_each(|s| s.reliability = 0.1), None),
        ];
        for (name, edit, want) in cases {
            let mut t = thread(40);
            edit(&mut t);
            let got = select_grasp(&t, &plane(0.11), &GraspParams::default(), &GraspExclusions::default()).map(|s| s.best.index).ok();
            assert_eq!(got, *want, "{name}");
        }
    }

    #[test]
    fn distance_to_tissue_is_traded_against_arc_length() {
        // The thread rises away from the tissue; with β large the higher point wins.
        let mut t = thread(40);
        for (i, s) in t.iter_mut().enumerate() {
            s.position.z = 0.1 - i as f64 * 0.5e-3;
            s.depth_upper = s.position.z + 5e-4;
        }
        let near = select_grasp(&t, &plane(0.11), &GraspParams::default(), &GraspExclusions::default()).unwrap().best.index;
        let far = select_grasp(&t, &plane(0.11), &GraspParams { alpha: 0.1, beta: 10.0, ..Default::default() }, &GraspExclusions::default()).unwrap().best.index;
        assert_eq!(near, 0);
        assert!(far > 30, "{far}");
    }

    #[test]
    fn no_candidate_explains_why() {
        let mut t = thread(10);
        t.iter_mut().for_each(|s| s.reliability = 0.1);
        let e = select_grasp(&t, &plane(0.11), &GraspParams::default(), &GraspExclusions::default()).unwrap_err();
        assert!(e.to_string().contains("10 unreliable"), "{e}");
        assert_eq!(select_grasp(&[], &plane(0.11), &GraspParams::default(), &GraspExclusions::default()).unwrap_err(), GraspSelectionError::NoThread);
    }

    /// A thread rising at a fixed slope, sampled with `spacing_m` between samples.
    fn sloped(slope: f64, spacing_m: f64, length_m: f64) -> Vec<SampleM> {
        let n = (length_m / spacing_m).round() as usize + 1;
        (0..n)
            .map(|i| {
                let l = i as f64 * spacing_m;
                let z = 0.1 - slope * l;
                SampleM { position: Vector3::new(l, 0.0, z), arc_length: l, reliability: 0.9, depth_upper: z + 5e-4, region_ok: true }
            })
            .collect()
    }

    #[test]
    fn the_steepness_limit_is_a_slope_whatever_the_sample_spacing() {
        // The same curves sampled 0.25 mm and 2 mm apart: a slope of 0.5 passes δv = 0.6 mm/mm
        // at both spacings, a slope of 0.7 fails at both. Per sample (the paper's wording), a
        // 0.6 mm step would let the 0.7 slope pass at 0.25 mm spacing and fail the 0.5 slope
        // at 2 mm.
        for spacing in [0.25e-3, 2e-3] {
            let ok = select_grasp(&sloped(0.5, spacing, 0.03), &plane(0.11), &GraspParams::default(), &GraspExclusions::default());
            assert!(ok.is_ok(), "slope 0.5 at {spacing} m spacing: {ok:?}");
            let steep = select_grasp(&sloped(0.7, spacing, 0.03), &plane(0.11), &GraspParams::default(), &GraspExclusions::default()).unwrap_err();
            let GraspSelectionError::NoSafeGraspPoint { rejected, samples, .. } = steep else { panic!("{steep:?}") };
            assert_eq!(rejected.steep, samples, "slope 0.7 at {spacing} m spacing");
        }
    }

    #[test]
    fn candidates_whose_open_jaw_reaches_the_tissue_are_removed_and_counted() {
        let t = thread(40);
        let mut sel = select_grasp(&t, &plane(0.11), &GraspParams::default(), &GraspExclusions::default()).unwrap();
        assert_eq!(sel.best.index, 0);
        // the first 12 candidates' open jaws are in the tissue: the best is now the 13th
        assert!(sel.reject_open_jaw(|c| c.index < 12));
        assert_eq!((sel.best.index, sel.candidates.len(), sel.rejected.open_jaw), (12, 28, 12));
        assert!(sel.verdicts[..12].iter().all(|v| v.open_jaw && !v.ok()) && sel.verdicts[12].ok());
        // all of them: none left, and the message counts them
        assert!(!sel.reject_open_jaw(|_| true));
        let e = GraspSelectionError::NoSafeGraspPoint { samples: sel.samples, rejected: sel.rejected, min_reliability: 0.4 };
        assert!(e.to_string().contains("40 with the open jaw in the tissue"), "{e}");
    }

    #[test]
    fn samples_off_their_region_in_a_relaxed_fit_are_not_reliable() {
        let mut t = thread(40);
        t[..10].iter_mut().for_each(|s| s.region_ok = false);
        let sel = select_grasp(&t, &plane(0.11), &GraspParams::default(), &GraspExclusions::default()).unwrap();
        assert_eq!(sel.best.index, 10);
        assert_eq!(sel.rejected.relaxed_fit, 10);
        t.iter_mut().for_each(|s| s.region_ok = false);
        let e = select_grasp(&t, &plane(0.11), &GraspParams::default(), &GraspExclusions::default()).unwrap_err();
        assert!(e.to_string().contains("40 off their region in a relaxed fit"), "{e}");
    }

    #[test]
    fn exclusions_remove_arc_ranges_and_points_and_the_ranking_gives_the_next_best() {
        let t = thread(40);
        let none = GraspExclusions::default();
        let sel = select_grasp(&t, &plane(0.11), &GraspParams::default(), &none).unwrap();
        assert_eq!(sel.best.index, 0);
        // ranked best first, by score
        assert!(sel.candidates.windows(2).all(|w| w[0].score <= w[1].score));
        assert_eq!(sel.candidates.len(), 40);
        // the first 5.5 mm of arc excluded: samples 0..=5 go
        let arc = GraspExclusions::default().with_arc_range(5.5e-3, 0.0);
        let s2 = select_grasp(&t, &plane(0.11), &GraspParams::default(), &arc).unwrap();
        assert_eq!((s2.best.index, s2.rejected.excluded), (6, 6));
        // a point that failed, with a 2.5 mm radius: samples 8..=12 go
        let point = GraspExclusions::default().with_point([10e-3, 0.0, 0.1], 2.5e-3);
        let s3 = select_grasp(&t, &plane(0.11), &GraspParams::default(), &point.clone().with_arc_range(0.0, 7.5e-3)).unwrap();
        assert_eq!(s3.best.index, 13);
        // the same from the ranking, without selecting again
        assert_eq!(sel.best_outside(&point.with_arc_range(0.0, 7.5e-3)).map(|c| c.index), Some(13));
        assert_eq!(sel.best_outside(&GraspExclusions::default().with_arc_range(0.0, 1.0)), None);
    }

    #[test]
    fn without_the_depth_bound_a_point_whose_bound_reaches_the_tissue_is_a_candidate() {
        // The estimate is 5 mm in front of the tissue, its upper bound 0.5 mm: eq. 10 with the
        // bound rejects it (δs = 1 mm), the ablation with the estimate accepts it.
        let t: Vec<SampleM> = (0..20)
            .map(|i| SampleM { position: Vector3::new(i as f64 * 1e-3, 0.0, 0.105), arc_length: i as f64 * 1e-3, reliability: 0.9, depth_upper: 0.1095, region_ok: true })
            .collect();
        let with = select_grasp(&t, &plane(0.11), &GraspParams::default(), &GraspExclusions::default());
        assert!(with.is_err());
        let without = select_grasp(&t, &plane(0.11), &GraspParams { use_depth_bound: false, ..Default::default() }, &GraspExclusions::default());
        assert!(without.is_ok());
    }

    #[test]
    fn under_the_thread_the_estimate_counts_not_the_depth_bound() {
        // tissue 4 mm behind the thread (z 0.104), δs 2 mm: the depth bound k̄ 2.5 mm deeper
        // than the estimate leaves 1.5 mm, under δs; grasping under the thread asks the estimate
        // to be δs + 1 mm clear (it is 4 mm), whatever k̄
        let mut t = thread(10);
        t.iter_mut().for_each(|s| s.depth_upper = 0.1025);
        let tissue = plane(0.104);
        let bound = GraspParams { safety_margin_m: 2e-3, height_along_normal: true, ..Default::default() };
        let under = GraspParams { capture_margin_m: Some(1e-3), ..bound };
        assert!(matches!(select_grasp(&t, &tissue, &bound, &GraspExclusions::default()), Err(GraspSelectionError::NoSafeGraspPoint { .. })));
        assert_eq!(select_grasp(&t, &tissue, &under, &GraspExclusions::default()).unwrap().best.index, 0);
        // (thread, tissue z, capture margin, a candidate): the estimate's clearance against
        // δs + the margin, along the normal
        for (tissue_z, capture, want) in [(0.104, 1e-3, true), (0.1031, 1e-3, true), (0.1029, 1e-3, false), (0.1029, 0.5e-3, true), (0.1019, 0.0, false)] {
            let p = GraspParams { capture_margin_m: Some(capture), ..bound };
            assert_eq!(select_grasp(&t, &plane(tissue_z), &p, &GraspExclusions::default()).is_ok(), want, "tissue at {tissue_z}, margin {capture}");
        }
        // a negative margin is a bad parameter, named
        let bad = GraspParams { capture_margin_m: Some(-1e-3), ..bound };
        assert!(matches!(select_grasp(&t, &tissue, &bad, &GraspExclusions::default()), Err(GraspSelectionError::InvalidParameter { name: "capture_margin_m", .. })));
    }

    #[test]
    fn on_tilted_tissue_the_height_along_the_normal_keeps_a_thread_the_nearest_depth_rejects() {
        // tissue z = 0.1 + x·tan 35° (tilted towards the camera at −x), no cloud points within
        // 3 mm of the thread (as the reconstruction drops the thread's pixels); a thread along
        // y at `h` above it along the normal, its depth bound 0.5 mm deep
        let tilt = 35f64.to_radians();
        let n = Vector3::new(tilt.sin(), 0.0, -tilt.cos());
        let pts: Vec<Vector3<f64>> = (-40..=40).flat_map(|i| (-40..=40).map(move |j| (i, j))).filter(|(i, _)| (*i as i32).abs() >= 3).map(|(i, j)| Vector3::new(i as f64 * 1e-3, j as f64 * 1e-3, 0.1 + i as f64 * 1e-3 * tilt.tan())).collect();
        let tissue = TissueSurface::new(pts, vec![], n).unwrap();
        let thread = |h: f64| -> Vec<SampleM> {
            (0..20).map(|k| {
                let p = Vector3::new(0.0, (k as f64 - 10.0) * 1e-3, 0.1) + h * n;
                SampleM { position: p, arc_length: k as f64 * 1e-3, reliability: 0.9, depth_upper: p.z + 5e-4, region_ok: true }
            }).collect()
        };
        let along = GraspParams { height_along_normal: true, ..Default::default() };
        let high = thread(0.003);
        assert!(select_grasp(&high, &tissue, &GraspParams::default(), &GraspExclusions::default()).is_err(), "the paper's form: the nearest point lies up the slope");
        assert!(select_grasp(&high, &tissue, &along, &GraspExclusions::default()).is_ok(), "3 mm above, its bound 0.4 mm lower");
        // 1.2 mm above: the deepest bound is 0.8 mm above the tissue, under δs = 1 mm
        assert!(select_grasp(&thread(0.0012), &tissue, &along, &GraspExclusions::default()).is_err());
    }
}