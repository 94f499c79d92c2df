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
    /// The picture of this case's reconstruction, when pictures were asked for.
    pub picture: Option<String>,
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
