//! Thread reconstruction on the simulated dVRK's renders, against the simulator's ground truth,
//! at chosen levels of image noise and blur (what `reel eval reconstruct-sim` prints).
//!
//! Each scene is built and settled once with its seed (the same seed gives the same thread);
//! each case sets the camera's `noise_std` / `blur_px` on a copy of that world (the
//! simulator's own image degradation, seeded per frame), renders one stereo pair and
//! reconstructs the thread. The error is the curve error ([`polyline_curve_error`]) between
//! the polyline of the reconstruction's samples and the *visible* part of the true centreline
//! (segments that own a pixel in both images; a thread that leaves the view or hides under an
//! instrument cannot be reconstructed there): the mean of the two directions' mean
//! point-to-curve distances, and the larger of their maxima, in millimetres.

use std::time::Instant;

use nalgebra::Vector3;

use reel_perception::{Reconstructor, ThreadHints};
use reel_sim::SimRobot;
use reel_sim::ground_truth::GroundTruth;
use reel_sim::world::World;

use crate::eval::curve_error::polyline_curve_error;

/// One evaluated render. Field names are stable (scripts read the JSON).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct SimEvalResult {
    pub scene: String,
    pub seed: u64,
    /// Image noise σ (grey levels, 0–255) and box-blur radius (pixels) of the render.
    pub noise_std: f64,
    pub blur_px: u32,
    pub ok: bool,
    pub failure: Option<String>,
    pub mean_curve_error_mm: Option<f64>,
    pub max_curve_error_mm: Option<f64>,
    pub length_mm: Option<f64>,
    /// Length of the thread visible in the left image.
    pub visible_length_mm: f64,
    pub min_reliability: Option<f64>,
    /// Distance (mm) from the estimate's first sample (its needle end) to the needle's end of
    /// the visible true centreline, and whether the first sample is nearer that end than the
    /// last sample is (the curve is ordered from the needle; the curve error cannot tell).
    pub needle_end_error_mm: Option<f64>,
    pub needle_end_ok: Option<bool>,
    pub thread_ms: f64,
    /// The depth bounds against the truth ([`DepthBoundCheck`]), over the samples the truth
    /// matches in the left image.
    pub depth_bounds: Option<DepthBoundCheck>,
    /// The picture of this case's reconstruction, when pictures were asked for.
    pub picture: Option<String>,
}

/// How well the samples' upper depth bounds k̄ (docs/method.md §1, step 6; what eq. 10 tests
/// against the tissue) hold the true depth: over the samples whose nearest true point in the
/// left image is within [`BOUND_MATCH_PX`], the share with true depth ≤ k̄, and what the bound's
/// half-width k̄ − z and the actual error |z_true − z| are (median and 95th percentile, mm).
/// A bound that covers every sample with half-widths many times the errors is loose: it
/// rejects grasps the thread's true height allows.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct DepthBoundCheck {
    pub samples: usize,
    pub upper_coverage: f64,
    pub half_width_median_mm: f64,
    pub half_width_p95_mm: f64,
    pub error_median_mm: f64,
    pub error_p95_mm: f64,
}

/// A sample matches a true point this close in the left image (px).
pub const BOUND_MATCH_PX: f64 = 2.0;

/// The `q` quantile of `v` (sorted in place; the nearest rank).
pub fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// [`DepthBoundCheck`] of samples (position, upper depth bound; metres) against the dense true
/// centreline, `None` when no sample matches.
pub fn depth_bound_check(samples: &[(Vector3<f64>, f64)], truth: &[Vector3<f64>], cam: &reel_perception::RectifiedCamera) -> Option<DepthBoundCheck> {
    let pts: Vec<Vector3<f64>> = samples.iter().map(|s| s.0).collect();
    // the truth matched to each sample: the reverse of TruthMatch (samples onto truth)
    let m = crate::eval::truth_match::TruthMatch::new(truth, &pts, cam, BOUND_MATCH_PX);
    let mut covered = 0usize;
    let (mut widths, mut errors) = (Vec::new(), Vec::new());
    for (s, &(d_px, truth_minus_sample)) in samples.iter().zip(&m.matches) {
        if d_px > BOUND_MATCH_PX || !truth_minus_sample.is_finite() {
            continue;
        }
        let z_true = s.0.z + truth_minus_sample;
        covered += usize::from(z_true <= s.1);
        widths.push((s.1 - s.0.z) * 1e3);
        errors.push(truth_minus_sample.abs() * 1e3);
    }
    if widths.is_empty() {
        return None;
    }
    let n = widths.len();
    Some(DepthBoundCheck {
        samples: n,
        upper_coverage: covered as f64 / n as f64,
        half_width_median_mm: quantile(&mut widths, 0.5),
        half_width_p95_mm: quantile(&mut widths, 0.95),
        error_median_mm: quantile(&mut errors, 0.5),
        error_p95_mm: quantile(&mut errors, 0.95),
    })
}

/// A polyline with points inserted so that consecutive ones are at most `step_m` apart.
fn subdivide(pts: &[Vector3<f64>], step_m: f64) -> Vec<Vector3<f64>> {
    let mut out: Vec<Vector3<f64>> = pts.first().copied().into_iter().collect();
    for w in pts.windows(2) {
        let k = ((w[1] - w[0]).norm() / step_m).ceil().max(1.0) as usize;
        out.extend((1..=k).map(|i| w[0] + (w[1] - w[0]) * (i as f64 / k as f64)));
    }
    out
}

/// The part of the true centreline seen in both images (left camera frame, metres).
pub fn visible_centreline(truth: &GroundTruth) -> Vec<Vector3<f64>> {
    let c = &truth.centerline_camera_m;
    let seen = |k: usize| truth.visible_left.get(k).copied().unwrap_or(false) && truth.visible_right.get(k).copied().unwrap_or(false);
    (0..c.len()).filter(|&i| (i > 0 && seen(i - 1)) || seen(i)).map(|i| Vector3::new(c[i][0], c[i][1], c[i][2])).collect()
}

/// Render a settled world ([`SimRobot::settled_world`] of the scene and `seed`) with the given
/// noise and blur, and reconstruct its thread. `name` labels the result; with `pictures`, the
/// picture of the attempt goes to `pictures/<name>_noise<σ>_blur<px>.png` (true centreline in yellow).
pub fn evaluate_case(rec: &Reconstructor, settled: &World, name: &str, seed: u64, noise_std: f64, blur_px: u32, pictures: Option<&std::path::Path>) -> SimEvalResult {
    let mut res = SimEvalResult { scene: name.to_string(), seed, noise_std, blur_px, ..Default::default() };
    let mut world = settled.clone();
    world.scene.camera.noise_std = noise_std;
    world.scene.camera.blur_px = blur_px;
    let robot = SimRobot::from_world(world, seed);
    let run = |res: &mut SimEvalResult| -> Result<(), String> {
        let (frame, truth) = robot.render().map_err(|e| format!("render: {e}"))?;
        res.visible_length_mm = truth.visible_length_left_m * 1e3;
        let gt = visible_centreline(&truth);
        if gt.len() < 2 {
            return Err("no visible thread in the render".into());
        }
        let calib = crate::nodes::robot_adapters::calibration(&truth.calibration);
        let pair = crate::nodes::robot_adapters::stereo_pair(&frame).map_err(|e| e.to_string())?;
        let t0 = Instant::now();
        let est = rec.reconstruct_thread(&pair, &calib, &ThreadHints::default());
        res.thread_ms = t0.elapsed().as_secs_f64() * 1e3;
        if let Some(dir) = pictures {
            let stem = format!("{name}_noise{noise_std}_blur{blur_px}");
            res.picture = reel_perception::overlay::record_for_eval(dir, &stem, rec, &pair, &calib, est.as_ref(), Some(&gt), &format!("{name} σ={noise_std} blur={blur_px}"))?;
        }
        let est = est.map_err(|e| e.to_string())?;
        let pts: Vec<Vector3<f64>> = est.samples.iter().map(|s| s.position).collect();
        let (mean, max) = polyline_curve_error(&pts, &gt);
        res.mean_curve_error_mm = Some(mean * 1e3);
        res.max_curve_error_mm = Some(max * 1e3);
        res.length_mm = Some(est.length * 1e3);
        res.min_reliability = est.samples.iter().map(|s| s.reliability).reduce(f64::min);
        let unit = est.unit_to_m.unwrap_or(1.0);
        let bounded: Vec<(Vector3<f64>, f64)> = est.samples.iter().map(|s| (s.position * unit, s.depth_upper * unit)).collect();
        let dense_truth = subdivide(&gt, 2e-4);
        res.depth_bounds = depth_bound_check(&bounded, &dense_truth, &est.camera);
        if let (Some(first), Some(last)) = (pts.first(), pts.last()) {
            let needle = gt[0];
            res.needle_end_error_mm = Some((first - needle).norm() * 1e3);
            res.needle_end_ok = Some((first - needle).norm() < (last - needle).norm());
        }
        Ok(())
    };
    match run(&mut res) {
        Ok(()) => res.ok = true,
        Err(e) => res.failure = Some(e),
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_depth_bound_check_counts_the_samples_whose_upper_bound_holds_the_true_depth() {
        let cam = reel_perception::RectifiedCamera { fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0, cx_right: 320.0, baseline: 0.005, width: 640, height: 480 };
        // the truth a straight thread at depth 0.1 m; the samples 0.5 mm nearer the camera,
        // their upper bounds 1 mm deeper than the samples on the first half, 0.2 mm on the second
        let truth = subdivide(&[Vector3::new(-0.01, 0.0, 0.1), Vector3::new(0.01, 0.0, 0.1)], 1e-4);
        let samples: Vec<(Vector3<f64>, f64)> = (0..20).map(|i| {
            let p = Vector3::new(-0.0095 + i as f64 * 1e-3, 0.0, 0.0995);
            (p, p.z + if i < 10 { 1e-3 } else { 2e-4 })
        }).collect();
        let b = depth_bound_check(&samples, &truth, &cam).unwrap();
        assert_eq!(b.samples, 20);
        assert!((b.upper_coverage - 0.5).abs() < 1e-12, "{b:?}");
        assert!((b.error_median_mm - 0.5).abs() < 1e-3 && (b.error_p95_mm - 0.5).abs() < 1e-3);
        assert!((b.half_width_p95_mm - 1.0).abs() < 1e-9, "{b:?}");
        // nothing near the truth in the image: no check
        let far: Vec<(Vector3<f64>, f64)> = vec![(Vector3::new(0.05, 0.05, 0.1), 0.101)];
        assert!(depth_bound_check(&far, &truth, &cam).is_none());
    }
}
