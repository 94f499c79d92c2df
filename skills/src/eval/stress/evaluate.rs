//! Reconstructing a stress pair and judging it against its ground truth, and the summary by
//! feature (docs/perception.md, Stress suite).
//!
//! A pair fails when the reconstruction returns no curve, or one covering less than
//! [`MIN_COVERAGE`] of the thread both views see (a truth point is covered when the estimate's
//! left projection passes within [`COVER_PX`] of its own). Otherwise its errors, in mm:
//! - curve error ([`dense_curve_error`]) between the estimate where it lies on the visible
//!   thread in the image (its points within [`COVER_PX`] of a visible truth point's projection:
//!   what it says about stretches nobody saw, bridged under an occluder or outside the view, is
//!   not an error of what was seen) and the visible truth, both dense;
//! - depth error: |z| of the estimate against the truth at the covered truth points;
//! - `unseen_reliable_px`: how much of the estimate (left image px) lies off the visible thread
//!   and is still called reliable (r > 0.4, the grasp threshold of docs/method.md §3): what a
//!   grasp could pick although nobody saw it there.

use std::time::Instant;

use nalgebra::Vector3;

use reel_perception::{Reconstructor, StageTimes, ThreadEstimate, ThreadHints};

use super::render::render;
use super::scene::{Feature, StressScene};
use crate::eval::cpu_time;
use crate::eval::curve_error::dense_curve_error;
use crate::eval::misalignment::Misalignment;
use crate::eval::truth_match::TruthMatch;

/// A truth point is covered when the estimate passes within this (left image px).
pub const COVER_PX: f64 = 3.0;
/// Least share of the visible thread an estimate must cover.
pub const MIN_COVERAGE: f64 = 0.9;
/// Reliability above which a sample is graspable (δr of docs/method.md §3).
const GRASPABLE: f64 = 0.4;

/// One evaluated pair. Field names are stable (scripts read the JSON).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct StressResult {
    /// The pair's seed: `reel eval reconstruct-stress --seed S --n 1` draws it again.
    pub seed: u64,
    pub features: Vec<&'static str>,
    pub ok: bool,
    pub failure: Option<String>,
    /// Share of the visible thread the estimate covers.
    pub coverage: Option<f64>,
    pub mean_curve_error_mm: Option<f64>,
    pub max_curve_error_mm: Option<f64>,
    pub mean_depth_error_mm: Option<f64>,
    pub max_depth_error_mm: Option<f64>,
    pub length_mm: Option<f64>,
    /// Length of the thread both views see.
    pub visible_length_mm: f64,
    pub unseen_reliable_px: Option<f64>,
    pub min_reliability: Option<f64>,
    /// What the reconstruction skipped or relaxed on this pair.
    pub skipped: Vec<String>,
    pub width_px: f64,
    pub contrast: f64,
    pub noise_std: f64,
    pub misalignment: Misalignment,
    /// The vertical offset the reconstruction estimated at the image centre (px).
    pub estimated_offset_px: Option<f64>,
    /// Where the right view was moved onto the left's rows by the measured offset field: the
    /// field at the thread's middle keypoint (px; `ThreadEstimate::vertical_offset_corrected_px`).
    pub offset_corrected_px: Option<f64>,
    pub thread_ms: f64,
    /// On-CPU time of the reconstruction (ms; OpenCV on one thread).
    pub cpu_ms: Option<f64>,
    pub times: StageTimes,
    pub picture: Option<String>,
}

/// The visible truth of a scene: its points both views see, and their 3D length.
pub fn visible_truth(scene: &StressScene) -> (Vec<Vector3<f64>>, f64) {
    let vis = scene.visible();
    let pts: Vec<Vector3<f64>> = scene.curve.iter().zip(&vis).filter(|(_, v)| **v).map(|(p, _)| *p).collect();
    let len = (1..vis.len()).filter(|&i| vis[i] && vis[i - 1]).map(|i| (scene.curve[i] - scene.curve[i - 1]).norm()).sum();
    (pts, len)
}

/// The estimate's curve, about half a pixel apart in the left image, with each point's
/// reliability (that of the nearest sample).
fn dense_estimate(est: &ThreadEstimate) -> Vec<(Vector3<f64>, f64)> {
    let coarse: Vec<(f64, f64)> = est.samples.iter().map(|s| est.camera.project_left(&s.position)).collect();
    let px_len: f64 = coarse.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).sum();
    let n = ((2.0 * px_len) as usize).clamp(200, 8000);
    let m = est.samples.len();
    est.spline
        .sample_constant_speed(n)
        .into_iter()
        .enumerate()
        .map(|(k, (_, p))| {
            let j = ((k as f64 / (n - 1) as f64) * (m - 1) as f64).round() as usize;
            (p, est.samples[j.min(m - 1)].reliability)
        })
        .collect()
}

/// Reconstruct one scene's pair and judge it; with `pictures`, the picture of the attempt goes
/// to `pictures/stress_<seed>.png`.
pub fn evaluate_scene(rec: &Reconstructor, scene: &StressScene, pictures: Option<&std::path::Path>) -> StressResult {
    let mut res = StressResult {
        seed: scene.seed,
        features: scene.features.iter().map(|f| f.name()).collect(),
        width_px: scene.width_px,
        contrast: scene.contrast,
        noise_std: scene.noise_std,
        misalignment: scene.misalignment,
        ..Default::default()
    };
    let (truth, visible_len) = visible_truth(scene);
    res.visible_length_mm = visible_len;
    let pair = match render(scene) {
        Ok(p) => p,
        Err(e) => {
            res.failure = Some(format!("render: {e}"));
            return res;
        }
    };
    let t0 = Instant::now();
    let (est, cpu) = cpu_time::measure(|| rec.reconstruct_thread(&pair, &scene.calibration, &ThreadHints::default()));
    res.thread_ms = t0.elapsed().as_secs_f64() * 1e3;
    res.cpu_ms = cpu;
    if let Some(dir) = pictures {
        let title = format!("stress {} [{}]", scene.seed, res.features.join(" "));
        match reel_perception::overlay::record_for_eval(dir, &format!("stress_{}", scene.seed), rec, &pair, &scene.calibration, est.as_ref(), Some(&truth), &title) {
            Ok(p) => res.picture = p,
            Err(e) => {
                res.failure = Some(e);
                return res;
            }
        }
    }
    let est = match est {
        Ok(e) => e,
        Err(e) => {
            res.failure = Some(format!("no curve: {e}"));
            return res;
        }
    };
    res.times = est.times;
    res.length_mm = Some(est.length);
    res.min_reliability = est.samples.iter().map(|s| s.reliability).reduce(f64::min);
    res.skipped = est.skipped.iter().map(|s| s.to_string()).collect();
    res.estimated_offset_px = est.vertical_offset_px;
    res.offset_corrected_px = est.vertical_offset_corrected_px;
    let dense = dense_estimate(&est);
    let pts: Vec<Vector3<f64>> = dense.iter().map(|d| d.0).collect();
    let m = TruthMatch::new(&pts, &truth, &est.camera, COVER_PX);
    let coverage = m.coverage();
    res.coverage = Some(coverage);
    if let Some((mean, max)) = m.depth_error() {
        res.mean_depth_error_mm = Some(mean);
        res.max_depth_error_mm = Some(max);
    }
    // the estimate where it lies on the visible thread in the image, and where not
    let back = TruthMatch::new(&truth, &pts, &est.camera, COVER_PX);
    let on: Vec<Vector3<f64>> = pts.iter().zip(&back.matches).filter(|(_, m)| m.0 <= COVER_PX).map(|(p, _)| *p).collect();
    let px_step = |i: usize| { let (a, b) = (est.camera.project_left(&pts[i]), est.camera.project_left(&pts[i - 1])); (a.0 - b.0).hypot(a.1 - b.1) };
    res.unseen_reliable_px = Some((1..pts.len()).filter(|&i| back.matches[i].0 > COVER_PX && dense[i].1 > GRASPABLE).map(px_step).sum());
    if let Some((mean, max)) = dense_curve_error(&on, &truth) {
        res.mean_curve_error_mm = Some(mean);
        res.max_curve_error_mm = Some(max);
    }
    if coverage < MIN_COVERAGE {
        res.failure = Some(format!("the curve covers {:.0} % of the visible thread", 100.0 * coverage));
        return res;
    }
    res.ok = true;
    res
}

/// Figures of a group of pairs (one feature, or all).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct GroupSummary {
    pub feature: String,
    pub pairs: usize,
    pub failures: usize,
    /// Over the pairs that did not fail: mean of their mean curve errors, the largest max.
    pub mean_curve_error_mm: Option<f64>,
    pub max_curve_error_mm: Option<f64>,
    pub mean_depth_error_mm: Option<f64>,
    pub max_depth_error_mm: Option<f64>,
    pub min_coverage: Option<f64>,
    /// Pairs with more than 5 px of their estimate off the visible thread and still reliable.
    pub unseen_reliable_pairs: usize,
}

/// Summary of a stress run. Field names are stable.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct StressSummary {
    pub overall: GroupSummary,
    pub by_feature: Vec<GroupSummary>,
    pub failed_seeds: Vec<u64>,
    pub mean_thread_ms: f64,
    pub max_thread_ms: f64,
    pub mean_cpu_ms: Option<f64>,
    pub max_cpu_ms: Option<f64>,
    /// Mean time of each stage (ms) over the pairs that reconstructed.
    pub stage_means: StageTimes,
}

fn group(name: &str, rs: &[&StressResult]) -> GroupSummary {
    let ok: Vec<&&StressResult> = rs.iter().filter(|r| r.ok).collect();
    let mean = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let max = |v: Vec<f64>| v.into_iter().reduce(f64::max);
    GroupSummary {
        feature: name.to_string(),
        pairs: rs.len(),
        failures: rs.len() - ok.len(),
        mean_curve_error_mm: mean(ok.iter().filter_map(|r| r.mean_curve_error_mm).collect()),
        max_curve_error_mm: max(ok.iter().filter_map(|r| r.max_curve_error_mm).collect()),
        mean_depth_error_mm: mean(ok.iter().filter_map(|r| r.mean_depth_error_mm).collect()),
        max_depth_error_mm: max(ok.iter().filter_map(|r| r.max_depth_error_mm).collect()),
        min_coverage: rs.iter().map(|r| r.coverage.unwrap_or(0.0)).reduce(f64::min),
        unseen_reliable_pairs: rs.iter().filter(|r| r.unseen_reliable_px.is_some_and(|p| p > 5.0)).count(),
    }
}

/// The summary by feature of a run's results.
pub fn summarise(results: &[StressResult]) -> StressSummary {
    let all: Vec<&StressResult> = results.iter().collect();
    let by_feature = Feature::ALL
        .iter()
        .map(|f| (f.name(), results.iter().filter(|r| r.features.contains(&f.name())).collect::<Vec<_>>()))
        .filter(|(_, rs)| !rs.is_empty())
        .map(|(n, rs)| group(n, &rs))
        .collect();
    let ok: Vec<&StressResult> = results.iter().filter(|r| r.ok || r.coverage.is_some()).collect();
    let n = ok.len().max(1) as f64;
    let cpu: Vec<f64> = ok.iter().filter_map(|r| r.cpu_ms).collect();
    let m = |g: fn(&StageTimes) -> f64| ok.iter().map(|r| g(&r.times)).sum::<f64>() / n;
    StressSummary {
        overall: group("all", &all),
        by_feature,
        failed_seeds: results.iter().filter(|r| !r.ok).map(|r| r.seed).collect(),
        mean_thread_ms: ok.iter().map(|r| r.thread_ms).sum::<f64>() / n,
        max_thread_ms: ok.iter().map(|r| r.thread_ms).fold(0.0, f64::max),
        mean_cpu_ms: (!cpu.is_empty()).then(|| cpu.iter().sum::<f64>() / cpu.len() as f64),
        max_cpu_ms: cpu.iter().copied().reduce(f64::max),
        stage_means: StageTimes {
            rectify_ms: m(|t| t.rectify_ms),
            segmentation_ms: m(|t| t.segmentation_ms),
            ordering_ms: m(|t| t.ordering_ms),
            matching_ms: m(|t| t.matching_ms),
            regions_ms: m(|t| t.regions_ms),
            fit_ms: m(|t| t.fit_ms),
            sampling_ms: m(|t| t.sampling_ms),
        },
    }
}
