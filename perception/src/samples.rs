//! The N samples of the fitted thread (docs/method.md §1, step 6): equally spaced in arc
//! length from the needle end, each with a reliability r_i and depth bounds k̲, k̄ taken from the
//! reliability regions of the keypoints near it. A sample with no keypoint near it (a stretch
//! bridged under an occluder) gets the bound's growth with its distance from the nearest
//! keypoint, so what nobody saw is not reliable.

use crate::calibration::RectifiedCamera;
use crate::reliability::{reliability, Region, ReliabilityConfig};
use crate::spline_fit::SplineFit;
use crate::thread_estimate::ThreadSample;

/// `n` (≥ 2) samples of `fit` (whose curve is `length` long), needle end first; `regions` are
/// the keypoints' regions in the order of `fit.params`.
pub fn sample_thread(fit: &SplineFit, length: f64, regions: &[Region], cam: &RectifiedCamera, n: usize, cfg: &ReliabilityConfig) -> Vec<ThreadSample> {
    let pts = fit.spline.sample_constant_speed(n);
    let half = 0.5 / (n - 1) as f64;
    let mut samples = Vec::with_capacity(n);
    for (k, (s, p)) in pts.iter().enumerate() {
        let frac = k as f64 / (n - 1) as f64;
        // regions whose parameter falls within this sample's interval (nearest if none)
        let lo = first_at_or_after(&fit.params, frac - half);
        let hi = first_at_or_after(&fit.params, frac + half);
        // (regions, arc length from the sample to the nearest of them when none is inside)
        let (idx, away): (Vec<usize>, f64) = if hi > lo {
            ((lo..hi).collect(), 0.0)
        } else {
            let j = lo.min(regions.len() - 1);
            let j2 = j.saturating_sub(1);
            let (d, d2) = ((fit.params[j] - frac).abs(), (fit.params[j2] - frac).abs());
            if d <= d2 { (vec![j], d * length) } else { (vec![j2], d2 * length) }
        };
        // the size of the nearby regions: their mean depth-bound width, carried around the
        // fitted depth (a union of the regions would measure the scatter of the noisy
        // keypoint depths, which the residual term of ε_z already holds); a sample with no
        // keypoint near it (a stretch bridged under an occluder, where nothing was seen)
        // gets the bound's growth with its distance from the nearest one, as an
        // unmeasured keypoint would (docs/method.md §1, step 4; |dz/ds| ≤ `max_depth_slope`)
        let width = idx.iter().map(|&i| regions[i].z_upper - regions[i].z_lower).sum::<f64>() / idx.len() as f64 + 2.0 * cfg.max_depth_slope * (away - half * length).max(0.0);
        let r = reliability(width, p.z, cam, cfg);
        samples.push(ThreadSample { position: *p, s: *s, arc_length: frac * length, reliability: r, depth_lower: p.z - 0.5 * width, depth_upper: p.z + 0.5 * width });
    }
    samples
}

/// First region index whose parameter is ≥ s.
fn first_at_or_after(params: &[f64], s: f64) -> usize {
    params.partition_point(|&p| p < s)
}
