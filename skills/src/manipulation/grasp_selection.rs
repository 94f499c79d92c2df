//! Grasp-point selection on the reconstructed thread (the paper's eqs. 9–12, docs/method.md §3).
//!
//! argmin over samples i of α·l(p_i) − β·d(p_i, Q), where l is the arc length from the needle
//! end and d the distance to the nearest tissue point q*_i (kiddo), subject to
//! - above tissue (eq. 10/12): k̄_{i,z} + δs < q*_{i,z} — the deepest the thread point can be,
//!   plus a margin, is still in front of the tissue — and the point is at least δs above the
//!   tissue as the safety filter measures it, so the grasp it picks is one the arm may approach;
//! - reliable (eq. 11): r_i > δr;
//! - not steep: |p_{i−1,z} − p_{i,z}| ≤ δv and |p_{i+1,z} − p_{i,z}| ≤ δv.
//!
//! Positions are in metres (the camera frame: z is depth). No candidate left is the typed
//! failure [`GraspSelectionError::NoSafeGraspPoint`], with how many samples each constraint
//! removed, so a tree can recover (re-image, re-segment, ask the operator).

use nalgebra::Vector3;
use reel_geometry::TissueSurface;

/// One thread sample as grasp selection needs it (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleM {
    pub position: Vector3<f64>,
    /// Arc length from the needle end.
    pub arc_length: f64,
    pub reliability: f64,
    /// Upper depth bound k̄ (the larger z).
    pub depth_upper: f64,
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
    /// δv: largest depth step between neighbouring samples (m).
    pub max_depth_step_m: f64,
}

impl Default for GraspParams {
    fn default() -> Self {
        GraspParams { alpha: 0.7, beta: 1.0, safety_margin_m: 1e-3, min_reliability: 0.4, max_depth_step_m: 0.6e-3 }
    }
}

/// A sample that satisfies every constraint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GraspCandidate {
    /// Index of the sample (0 = needle end).
    pub index: usize,
    pub position_m: [f64; 3],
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
    pub steep: usize,
}

/// The result: the best candidate and every candidate (for views), best first.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GraspSelection {
    pub best: GraspCandidate,
    pub candidates: Vec<GraspCandidate>,
    pub rejected: Rejections,
    pub samples: usize,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspSelectionError {
    #[error("no thread samples")]
    NoThread,
    #[error("no safe grasp point: of {samples} samples {} are too close to the tissue, {} unreliable (r <= {min_reliability}), {} on steep segments", rejected.below_tissue, rejected.unreliable, rejected.steep)]
    NoSafeGraspPoint { samples: usize, rejected: Rejections, min_reliability: f64 },
    #[error("invalid parameter {name} = {value}")]
    InvalidParameter { name: &'static str, value: f64 },
}

/// Selects the grasp point.
pub fn select_grasp(samples: &[SampleM], tissue: &TissueSurface, params: &GraspParams) -> Result<GraspSelection, GraspSelectionError> {
    for (name, value) in [("alpha", params.alpha), ("beta", params.beta), ("safety_margin_m", params.safety_margin_m), ("max_depth_step_m", params.max_depth_step_m)] {
        if !value.is_finite() || value < 0.0 {
            return Err(GraspSelectionError::InvalidParameter { name, value });
        }
    }
    if samples.is_empty() {
        return Err(GraspSelectionError::NoThread);
    }
    let mut rejected = Rejections::default();
    let mut candidates = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        let nn = tissue.nearest(&s.position);
        let (q, d) = (nn.point_m, nn.distance_m);
        let mut ok = true;
        // Also as the safety filter measures it (along the surface's normal from the nearest
        // point), at the deepest the thread point can be (where the grasp goes when it reaches
        // for the depth bound): a point the arm may not approach is no candidate.
        let deepest = Vector3::new(s.position.x, s.position.y, s.depth_upper.max(s.position.z));
        if !(s.depth_upper + params.safety_margin_m < q.z) || tissue.clearance(&deepest) < params.safety_margin_m {
            rejected.below_tissue += 1;
            ok = false;
        }
        if !(s.reliability > params.min_reliability) {
            rejected.unreliable += 1;
            ok = false;
        }
        let z = s.position.z;
        let steep_prev = i > 0 && (samples[i - 1].position.z - z).abs() > params.max_depth_step_m;
        let steep_next = i + 1 < samples.len() && (samples[i + 1].position.z - z).abs() > params.max_depth_step_m;
        if steep_prev || steep_next {
            rejected.steep += 1;
            ok = false;
        }
        if ok {
            candidates.push(GraspCandidate {
                index: i,
                position_m: [s.position.x, s.position.y, s.position.z],
                arc_length_m: s.arc_length,
                tissue_distance_m: d,
                score: params.alpha * s.arc_length - params.beta * d,
            });
        }
    }
    candidates.sort_by(|a, b| a.score.total_cmp(&b.score).then(a.index.cmp(&b.index)));
    match candidates.first() {
        Some(best) => Ok(GraspSelection { best: *best, candidates, rejected, samples: samples.len() }),
        None => Err(GraspSelectionError::NoSafeGraspPoint { samples: samples.len(), rejected, min_reliability: params.min_reliability }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight thread along x at depth 0.1 m, 1 mm samples, above a tissue plane at 0.11 m.
    fn thread(n: usize) -> Vec<SampleM> {
        (0..n)
            .map(|i| SampleM { position: Vector3::new(i as f64 * 1e-3, 0.0, 0.1), arc_length: i as f64 * 1e-3, reliability: 0.9, depth_upper: 0.1005 })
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
            let got = select_grasp(&t, &plane(0.11), &GraspParams::default()).map(|s| s.best.index).ok();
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
        let near = select_grasp(&t, &plane(0.11), &GraspParams::default()).unwrap().best.index;
        let far = select_grasp(&t, &plane(0.11), &GraspParams { alpha: 0.1, beta: 10.0, ..Default::default() }).unwrap().best.index;
        assert_eq!(near, 0);
        assert!(far > 30, "{far}");
    }

    #[test]
    fn no_candidate_explains_why() {
        let mut t = thread(10);
        t.iter_mut().for_each(|s| s.reliability = 0.1);
        let e = select_grasp(&t, &plane(0.11), &GraspParams::default()).unwrap_err();
        assert!(e.to_string().contains("10 unreliable"), "{e}");
        assert_eq!(select_grasp(&[], &plane(0.11), &GraspParams::default()).unwrap_err(), GraspSelectionError::NoThread);
    }
}
