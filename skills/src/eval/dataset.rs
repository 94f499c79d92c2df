//! Evaluation on the thread-reconstruction dataset (Joglekar et al., ICRA 2023; its layout and
//! metrics: docs/perception.md, Evaluation): discovery of every image, ground truth, the
//! published metrics, and the comparison with the published per-image figures (read from the
//! tables of the dataset's own `README.md` when present).
//!
//! Metrics, as the published evaluation computes them: length = arc length of the fitted
//! curve; curve error ([`spline_curve_error`]) = distance from points sampled along one curve
//! to the closest point of the other, averaged both ways (mean) and the largest of both ways
//! (max), with 10 samples per unit of ground-truth length; the ground truth is a clamped cubic
//! B-spline with uniform interior knots over the .npy control points. Real pairs:
//! reprojection error (pixels) of 200 points of the fitted curve to the nearest thread pixel
//! (grey ≤ 250) in each image. Units: the dataset's (Blender units, mm for the real pairs),
//! passed through unchanged.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use nalgebra::Vector3;
use opencv::core::Mat;
use opencv::prelude::*;

use reel_geometry::spline::BSpline;

use reel_perception::calibration::Calibration;
use reel_perception::error::{CvContext, PerceptionError};
use crate::eval::curve_error::spline_curve_error;
use crate::eval::npy::{NpyError, read_npy};
use reel_perception::pair::StereoPair;
use reel_perception::{ReconstructConfig, Reconstructor, StageTimes, ThreadEstimate, ThreadHints};

/// Errors of the dataset evaluation itself (not of one image).
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    #[error("dataset directory `{path}`: {reason}")]
    Layout { path: PathBuf, reason: String },
    #[error(transparent)]
    Perception(#[from] PerceptionError),
}

/// One image (simulated) or pair (real) of the dataset.
#[derive(Debug, Clone, PartialEq)]
pub enum DatasetItem {
    Simulated { name: String, image: PathBuf, truth: PathBuf, calibration: PathBuf },
    Real { name: String, left: PathBuf, right: PathBuf, calibration: PathBuf },
}

impl DatasetItem {
    pub fn name(&self) -> &str {
        match self {
            DatasetItem::Simulated { name, .. } | DatasetItem::Real { name, .. } => name,
        }
    }
}

/// Published figures of one image (from the tables of the dataset's `README.md`).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Published {
    pub failed: bool,
    pub length: Option<f64>,
    pub true_length: Option<f64>,
    pub length_error: Option<f64>,
    pub mean_curve_error: Option<f64>,
    pub max_curve_error: Option<f64>,
    pub reproj_left_mean: Option<f64>,
    pub reproj_left_max: Option<f64>,
    pub reproj_right_mean: Option<f64>,
    pub reproj_right_max: Option<f64>,
}

/// The result for one image. Field names are stable (scripts read the JSON).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct ImageResult {
    pub name: String,
    pub kind: String,
    pub ok: bool,
    pub failure: Option<String>,
    pub length: Option<f64>,
    pub true_length: Option<f64>,
    pub length_error: Option<f64>,
    pub mean_curve_error: Option<f64>,
    pub max_curve_error: Option<f64>,
    /// How far the projected ground truth lies from the thread seen in the left image
    /// (largest distance, px, of 1000 points of the true curve to the nearest pixel of our
    /// thread mask): a data check, since the comparison is only as good as the ground truth.
    pub truth_offset_px: Option<f64>,
    /// Share of the left thread mask's skeleton within [`COVERAGE_PX`] of the projected
    /// curve: whether the estimate is the whole visible thread (the published metrics only ask
    /// whether the curve lies on the thread, not whether it misses some of it).
    pub thread_coverage: Option<f64>,
    /// How far the right image's thread sits above the left one's rows where it runs along
    /// them (px; [`reel_perception::stereo::vertical_offset`]): a check of the rectification.
    pub vertical_offset_px: Option<f64>,
    /// The views' vertical offset field measured at the thread's bends
    /// ([`reel_perception::stereo::OffsetField`]), and whether the right view was moved by it.
    pub offset_field: Option<reel_perception::stereo::OffsetField>,
    pub offset_field_corrected: bool,
    pub reproj_left_mean: Option<f64>,
    pub reproj_left_max: Option<f64>,
    pub reproj_right_mean: Option<f64>,
    pub reproj_right_max: Option<f64>,
    pub min_reliability: Option<f64>,
    pub mean_reliability: Option<f64>,
    pub fit_status: Option<String>,
    pub times: StageTimes,
    pub thread_ms: f64,
    pub published: Option<Published>,
    /// The picture of this image's reconstruction, when pictures were asked for.
    pub picture: Option<String>,
}

/// Summary over all images, with the acceptance targets (see [`summarise`]).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Summary {
    pub simulated_images: usize,
    pub real_pairs: usize,
    pub failures: usize,
    pub mean_curve_error: Option<f64>,
    pub median_curve_error: Option<f64>,
    pub mean_max_curve_error: Option<f64>,
    pub median_abs_length_error: Option<f64>,
    pub published_mean_curve_error: Option<f64>,
    /// 0.5 × the published mean over the images that have a published figure.
    pub target_mean_curve_error: Option<f64>,
    pub worse_max_error_than_published: Vec<String>,
    pub worse_length_error_than_published: Vec<String>,
    pub worse_reprojection_than_published: Vec<String>,
    /// Simulated images whose ground truth strays more than [`TRUTH_OFFSET_WARN_PX`] from
    /// the thread in the image (their curve and length errors partly measure the truth).
    pub truth_off_thread: Vec<String>,
    /// Images whose estimate covers less than [`COVERAGE_WARN`] of the thread's skeleton.
    pub incomplete: Vec<String>,
    /// Images whose views are more than [`VERTICAL_OFFSET_WARN_PX`] apart vertically.
    pub misaligned: Vec<String>,
    pub targets_met: bool,
    pub mean_thread_ms: f64,
    pub max_thread_ms: f64,
}

/// Everything the evaluation produced.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct DatasetReport {
    pub dataset: String,
    pub images: Vec<ImageResult>,
    pub summary: Summary,
}

fn sorted_dir(path: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(path).map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect()).unwrap_or_default();
    v.sort_by_key(|p| natural_key(p));
    v
}

/// Sort key that orders "blend2_10" after "blend2_9".
fn natural_key(p: &Path) -> Vec<(String, u64)> {
    let s = p.file_name().map(|f| f.to_string_lossy().to_string()).unwrap_or_default();
    let mut out = Vec::new();
    let mut text = String::new();
    let mut num = String::new();
    for c in s.chars() {
        if c.is_ascii_digit() {
            num.push(c);
        } else {
            if !num.is_empty() {
                out.push((std::mem::take(&mut text), num.parse().unwrap_or(0)));
                num.clear();
            }
            text.push(c);
        }
    }
    out.push((text, num.parse().unwrap_or(0)));
    out
}

/// Every image of the layout. Simulated images use a calibration in their own folder when
/// there is one, else (as the dataset lays them out) `blend_calibration_new.yaml` for `.png`
/// groups and `blend_calibration.yaml` for `.jpg` groups.
pub fn discover(dir: &Path) -> Result<Vec<DatasetItem>, DatasetError> {
    if !dir.is_dir() {
        return Err(DatasetError::Layout { path: dir.to_path_buf(), reason: "not a directory".into() });
    }
    let mut items = Vec::new();
    let sim = dir.join("simulated");
    if sim.is_dir() {
        for group in sorted_dir(&sim).into_iter().filter(|p| p.is_dir()) {
            let local = sorted_dir(&group).into_iter().find(|p| {
                p.extension().is_some_and(|e| e == "yaml" || e == "yml") && p.file_name().is_some_and(|f| f.to_string_lossy().contains("calibration"))
            });
            for img in sorted_dir(&group) {
                let ext = img.extension().map(|e| e.to_string_lossy().to_lowercase()).unwrap_or_default();
                if ext != "jpg" && ext != "jpeg" && ext != "png" {
                    continue;
                }
                let truth = img.with_extension("npy");
                let calibration = local.clone().unwrap_or_else(|| sim.join(if ext == "png" { "blend_calibration_new.yaml" } else { "blend_calibration.yaml" }));
                let name = img.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
                items.push(DatasetItem::Simulated { name, image: img, truth, calibration });
            }
        }
    }
    let real = dir.join("real");
    if real.is_dir() {
        let calibration = real.join("camera_calibration.yaml");
        for seg in sorted_dir(&real).into_iter().filter(|p| p.is_dir()) {
            for f in sorted_dir(&seg) {
                let fname = f.file_name().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
                // threadX_left_N_final.png
                let Some(pos) = fname.find("_left_") else { continue };
                let right = f.with_file_name(fname.replacen("_left_", "_right_", 1));
                let prefix = &fname[..pos];
                let rest = &fname[pos + 6..];
                let idx: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
                let tid: String = prefix.chars().filter(|c| c.is_ascii_digit()).collect();
                let name = format!("{}_{}", if tid.is_empty() { prefix.to_string() } else { tid }, idx);
                items.push(DatasetItem::Real { name, left: f.clone(), right, calibration: calibration.clone() });
            }
        }
    }
    if items.is_empty() {
        return Err(DatasetError::Layout { path: dir.to_path_buf(), reason: "no simulated/blendN/*.jpg|png or real/*_seg/*_left_*.png images".into() });
    }
    Ok(items)
}

fn num(s: &str) -> Option<f64> {
    s.trim().trim_start_matches('+').parse().ok()
}

/// Published per-image figures from the two tables of the dataset's `README.md`, by image
/// name.
pub fn published_figures(readme: &Path) -> BTreeMap<String, Published> {
    let mut out = BTreeMap::new();
    let Ok(text) = std::fs::read_to_string(readme) else { return out };
    for line in text.lines() {
        let cells: Vec<&str> = line.trim().trim_matches('|').split('|').map(str::trim).collect();
        if cells.len() < 2 || cells[0].is_empty() || cells[0].starts_with('-') {
            continue;
        }
        let name = cells[0].to_string();
        if name.starts_with("blend") {
            let mut p = Published::default();
            if cells[1].contains("failed") {
                p.failed = true;
            } else if cells.len() >= 6 {
                p.length = num(cells[1]);
                p.true_length = num(cells[2]);
                p.length_error = num(cells[3]);
                p.mean_curve_error = num(cells[4]);
                p.max_curve_error = num(cells[5]);
            }
            out.insert(name, p);
        } else if cells.len() >= 5 && name.contains('_') && name.chars().next().is_some_and(|c| c.is_ascii_digit()) {
            let p = Published {
                reproj_left_mean: num(cells[1]),
                reproj_left_max: num(cells[2]),
                reproj_right_mean: num(cells[3]),
                reproj_right_max: num(cells[4]),
                ..Default::default()
            };
            if p.reproj_left_mean.is_some() {
                out.insert(name, p);
            }
        }
    }
    out
}

/// A ground truth farther than this from the imaged thread is reported (pixels).
pub const TRUTH_OFFSET_WARN_PX: f64 = 2.0;

/// A skeleton pixel farther than this from the projected curve is not covered by it.
pub const COVERAGE_PX: f64 = 3.0;
/// Estimates covering less than this share of the thread's skeleton are listed as incomplete.
pub const COVERAGE_WARN: f64 = 0.9;
/// Pairs whose views are further apart vertically than this (px) are listed as misaligned.
pub const VERTICAL_OFFSET_WARN_PX: f64 = 0.5;

/// Share of the skeleton of `mask` within [`COVERAGE_PX`] of the curve's left projection.
pub fn thread_coverage(est: &ThreadEstimate) -> Result<f64, PerceptionError> {
    let (skel, _) = reel_perception::ordering::skeletonize(&est.left_mask)?;
    if skel.is_empty() {
        return Ok(0.0);
    }
    let pts: Vec<[f64; 2]> = est.spline.sample_uniform_param(4000).into_iter().map(|(_, p)| { let (u, v) = est.camera.project_left(&p); [u, v] }).collect();
    let tree = kiddo::ImmutableKdTree::new_from_slice(&pts).map_err(|e| PerceptionError::NoThread { reason: format!("curve index: {e:?}") })?;
    let near = skel.iter().filter(|&&(x, y)| tree.query(&[x as f64, y as f64]).nearest_one::<kiddo::SquaredEuclidean<f64>>().execute().distance <= COVERAGE_PX * COVERAGE_PX).count();
    Ok(near as f64 / skel.len() as f64)
}

/// Largest distance (px) from the projected ground truth to the nearest pixel of `mask`
/// (CV_8U, left rectified image).
fn truth_offset(truth: &BSpline, mask: &Mat, cam: &reel_perception::calibration::RectifiedCamera) -> Result<f64, PerceptionError> {
    let mut inv = Mat::default();
    opencv::core::bitwise_not_def(mask, &mut inv).stage("truth offset")?;
    let mut dist = Mat::default();
    opencv::imgproc::distance_transform_def(&inv, &mut dist, opencv::imgproc::DIST_L2, opencv::imgproc::DIST_MASK_PRECISE).stage("truth offset")?;
    let (w, h) = (dist.cols(), dist.rows());
    let mut worst = 0.0f64;
    for (_, p) in truth.sample_uniform_param(1000) {
        let (u, v) = cam.project_left(&p);
        let (x, y) = (u.round() as i32, v.round() as i32);
        if p.z <= 0.0 || x < 0 || y < 0 || x >= w || y >= h {
            continue;
        }
        worst = worst.max(*dist.at_2d::<f32>(y, x).stage("truth offset")? as f64);
    }
    Ok(worst)
}

/// Thread pixels (grey ≤ 250) of an image, as a 2-D kd-tree (the published reprojection
/// metric's pixel set).
pub fn thread_pixels(img: &Mat) -> Result<kiddo::ImmutableKdTree<f64, 2>, PerceptionError> {
    let mut g = Mat::default();
    opencv::imgproc::cvt_color_def(img, &mut g, opencv::imgproc::COLOR_BGR2GRAY).stage("reprojection grey")?;
    let mut pts = Vec::new();
    for y in 0..g.rows() {
        for (x, &v) in g.at_row::<u8>(y).stage("reprojection")?.iter().enumerate() {
            if v <= 250 {
                pts.push([x as f64, y as f64]);
            }
        }
    }
    if pts.is_empty() {
        return Err(PerceptionError::NoThread { reason: "no pixel ≤ 250 in the image".into() });
    }
    kiddo::ImmutableKdTree::new_from_slice(&pts).map_err(|e| PerceptionError::NoThread { reason: format!("pixel index: {e:?}") })
}

/// Published reprojection error of image points: (mean, max) distance to the nearest thread
/// pixel centre of `tree` ([`thread_pixels`]).
pub fn reprojection(tree: &kiddo::ImmutableKdTree<f64, 2>, pts: &[(f64, f64)]) -> (f64, f64) {
    let d: Vec<f64> = pts.iter().map(|&(u, v)| tree.query(&[u, v]).nearest_one::<kiddo::SquaredEuclidean<f64>>().execute().distance.sqrt()).collect();
    (d.iter().sum::<f64>() / d.len().max(1) as f64, d.iter().copied().fold(0.0, f64::max))
}

/// Evaluate one item; with `pictures`, also write `pictures/<name>.png`
/// ([`reel_perception::overlay::record`]: the fit, its reliability, and the ground truth where there is one).
/// A NaN or infinite ground-truth point would make every error infinite (or NaN) and poison
/// the summary: such a ground truth is refused, naming the point.
fn finite_truth(rows: &[Vec<f64>], path: &Path) -> Result<(), String> {
    match rows.iter().position(|r| !r.iter().all(|v| v.is_finite())) {
        Some(i) => Err(format!("`{}`: ground-truth point {i} is not finite ({:?})", path.display(), rows[i])),
        None => Ok(()),
    }
}

pub fn evaluate_item(rec: &Reconstructor, item: &DatasetItem, calibs: &mut BTreeMap<PathBuf, Calibration>, pictures: Option<&Path>) -> ImageResult {
    let mut res = ImageResult { name: item.name().to_string(), ..Default::default() };
    let run = |res: &mut ImageResult, calibs: &mut BTreeMap<PathBuf, Calibration>| -> Result<(), String> {
        let calib_path = match item {
            DatasetItem::Simulated { calibration, .. } | DatasetItem::Real { calibration, .. } => calibration.clone(),
        };
        if !calibs.contains_key(&calib_path) {
            let c = Calibration::from_opencv_yaml(&calib_path).map_err(|e| e.to_string())?;
            calibs.insert(calib_path.clone(), c);
        }
        let calib = &calibs[&calib_path];
        match item {
            DatasetItem::Simulated { image, truth, .. } => {
                res.kind = "simulated".into();
                let gt = read_npy(truth).map_err(|e: NpyError| e.to_string())?;
                let rows = gt.rows(3).ok_or_else(|| format!("`{}`: expected shape (M, 3), got {:?}", truth.display(), gt.shape))?;
                finite_truth(&rows, truth)?;
                let gt = BSpline::clamped_cubic(rows.iter().map(|r| Vector3::new(r[0], r[1], r[2])).collect()).map_err(|e| format!("`{}`: {e}", truth.display()))?;
                let pair = StereoPair::from_side_by_side_file(image).map_err(|e| e.to_string())?;
                let t0 = Instant::now();
                let est = rec.reconstruct_thread(&pair, calib, &ThreadHints::default());
                res.thread_ms = t0.elapsed().as_secs_f64() * 1e3;
                let truth: Option<Vec<Vector3<f64>>> = pictures.map(|_| gt.sample_constant_speed(400).into_iter().map(|x| x.1).collect());
                if let Some(dir) = pictures {
                    res.picture = reel_perception::overlay::record_for_eval(dir, &res.name, rec, &pair, calib, est.as_ref(), truth.as_deref(), &res.name)?;
                }
                let est = est.map_err(|e| e.to_string())?;
                res.times = est.times;
                let (mean, max) = spline_curve_error(&est.spline, &gt);
                res.length = Some(est.length);
                res.true_length = Some(gt.length());
                res.length_error = Some(est.length - gt.length());
                res.mean_curve_error = Some(mean);
                res.max_curve_error = Some(max);
                res.truth_offset_px = truth_offset(&gt, &est.left_mask, &est.camera).ok();
                res.thread_coverage = thread_coverage(&est).ok();
                res.vertical_offset_px = est.vertical_offset_px;
                res.offset_field = est.offset_field.clone();
                res.offset_field_corrected = est.vertical_offset_corrected_px.is_some();
                fill_reliability(res, &est);
            }
            DatasetItem::Real { left, right, .. } => {
                res.kind = "real".into();
                let pair = StereoPair::from_files(left, right).map_err(|e| e.to_string())?;
                let t0 = Instant::now();
                let est = rec.reconstruct_thread(&pair, calib, &ThreadHints::default());
                res.thread_ms = t0.elapsed().as_secs_f64() * 1e3;
                if let Some(dir) = pictures {
                    res.picture = reel_perception::overlay::record_for_eval(dir, &res.name, rec, &pair, calib, est.as_ref(), None, &res.name)?;
                }
                let est = est.map_err(|e| e.to_string())?;
                res.times = est.times;
                res.length = Some(est.length);
                // Published `reprojection_error`: 200 points at uniform parameter steps.
                let pts: Vec<Vector3<f64>> = est.spline.sample_uniform_param(200).into_iter().map(|x| x.1).collect();
                let lp: Vec<(f64, f64)> = pts.iter().map(|p| est.camera.project_left(p)).collect();
                let rp: Vec<(f64, f64)> = pts.iter().map(|p| est.camera.project_right(p)).collect();
                let tl = thread_pixels(&pair.left).map_err(|e| format!("{}: {e}", left.display()))?;
                let tr = thread_pixels(&pair.right).map_err(|e| format!("{}: {e}", right.display()))?;
                let (lm, lx) = reprojection(&tl, &lp);
                let (rm, rx) = reprojection(&tr, &rp);
                res.reproj_left_mean = Some(lm);
                res.reproj_left_max = Some(lx);
                res.reproj_right_mean = Some(rm);
                res.reproj_right_max = Some(rx);
                res.thread_coverage = thread_coverage(&est).ok();
                res.vertical_offset_px = est.vertical_offset_px;
                res.offset_field = est.offset_field.clone();
                res.offset_field_corrected = est.vertical_offset_corrected_px.is_some();
                fill_reliability(res, &est);
            }
        }
        Ok(())
    };
    match run(&mut res, calibs) {
        Ok(()) => res.ok = true,
        Err(e) => {
            res.ok = false;
            res.failure = Some(e);
            if res.kind.is_empty() {
                res.kind = match item {
                    DatasetItem::Simulated { .. } => "simulated".into(),
                    DatasetItem::Real { .. } => "real".into(),
                };
            }
        }
    }
    res
}

fn fill_reliability(res: &mut ImageResult, est: &ThreadEstimate) {
    let r: Vec<f64> = est.samples.iter().map(|s| s.reliability).collect();
    res.min_reliability = r.iter().copied().reduce(f64::min);
    res.mean_reliability = Some(r.iter().sum::<f64>() / r.len().max(1) as f64);
    res.fit_status = Some(est.fit_status.clone());
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
}

/// Summary and targets: no failures; mean curve error ≤ 0.5 × the published mean (over the
/// images with a published figure); on no image a max curve error or |length error| worse
/// than published; reprojection means and maxima ≤ published on the real pairs.
pub fn summarise(images: &[ImageResult]) -> Summary {
    let mut s = Summary::default();
    let sim: Vec<&ImageResult> = images.iter().filter(|r| r.kind == "simulated").collect();
    s.simulated_images = sim.len();
    s.real_pairs = images.iter().filter(|r| r.kind == "real").count();
    s.failures = images.iter().filter(|r| !r.ok).count();
    let means: Vec<f64> = sim.iter().filter_map(|r| r.mean_curve_error).collect();
    if !means.is_empty() {
        s.mean_curve_error = Some(means.iter().sum::<f64>() / means.len() as f64);
    }
    s.median_curve_error = median(means.clone());
    let maxes: Vec<f64> = sim.iter().filter_map(|r| r.max_curve_error).collect();
    if !maxes.is_empty() {
        s.mean_max_curve_error = Some(maxes.iter().sum::<f64>() / maxes.len() as f64);
    }
    s.median_abs_length_error = median(sim.iter().filter_map(|r| r.length_error.map(f64::abs)).collect());
    let pubm: Vec<f64> = sim.iter().filter_map(|r| r.published.and_then(|p| p.mean_curve_error)).collect();
    if !pubm.is_empty() {
        let m = pubm.iter().sum::<f64>() / pubm.len() as f64;
        s.published_mean_curve_error = Some(m);
        s.target_mean_curve_error = Some(0.5 * m);
    }
    s.truth_off_thread = sim.iter().filter(|r| r.truth_offset_px.is_some_and(|d| d > TRUTH_OFFSET_WARN_PX)).map(|r| r.name.clone()).collect();
    s.incomplete = images.iter().filter(|r| r.thread_coverage.is_some_and(|c| c < COVERAGE_WARN)).map(|r| r.name.clone()).collect();
    s.misaligned = images.iter().filter(|r| r.vertical_offset_px.is_some_and(|d| d.abs() > VERTICAL_OFFSET_WARN_PX)).map(|r| r.name.clone()).collect();
    for r in images {
        let Some(p) = r.published else { continue };
        if let (Some(a), Some(b)) = (r.max_curve_error, p.max_curve_error)
            && a > b
        {
            s.worse_max_error_than_published.push(r.name.clone());
        }
        if let (Some(a), Some(b)) = (r.length_error, p.length_error)
            && a.abs() > b.abs()
        {
            s.worse_length_error_than_published.push(r.name.clone());
        }
        let pairs = [
            (r.reproj_left_mean, p.reproj_left_mean),
            (r.reproj_left_max, p.reproj_left_max),
            (r.reproj_right_mean, p.reproj_right_mean),
            (r.reproj_right_max, p.reproj_right_max),
        ];
        if pairs.iter().any(|(a, b)| matches!((a, b), (Some(a), Some(b)) if a > b)) {
            s.worse_reprojection_than_published.push(r.name.clone());
        }
    }
    let times: Vec<f64> = images.iter().filter(|r| r.ok).map(|r| r.times.thread_total_ms()).collect();
    s.mean_thread_ms = times.iter().sum::<f64>() / times.len().max(1) as f64;
    s.max_thread_ms = times.iter().copied().fold(0.0, f64::max);
    let mean_ok = match (s.mean_curve_error, s.target_mean_curve_error) {
        (Some(a), Some(t)) => a <= t,
        (None, _) => s.simulated_images == 0,
        (Some(_), None) => true,
    };
    s.targets_met = s.failures == 0
        && mean_ok
        && s.worse_max_error_than_published.is_empty()
        && s.worse_length_error_than_published.is_empty()
        && s.worse_reprojection_than_published.is_empty();
    s
}

/// Evaluate every image of a dataset directory (pictures into `pictures` when given);
/// `progress` is called after each image.
pub fn evaluate_dataset(dir: &Path, config: &ReconstructConfig, pictures: Option<&Path>, mut progress: impl FnMut(usize, usize, &ImageResult)) -> Result<DatasetReport, DatasetError> {
    let items = discover(dir)?;
    let published = published_figures(&dir.join("README.md"));
    let rec = Reconstructor::new(config.clone())?;
    let mut calibs = BTreeMap::new();
    let mut images = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let mut r = evaluate_item(&rec, item, &mut calibs, pictures);
        r.published = published.get(item.name()).copied();
        progress(i + 1, items.len(), &r);
        images.push(r);
    }
    let summary = summarise(&images);
    Ok(DatasetReport { dataset: dir.display().to_string(), images, summary })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_targets() {
        let p = Published { mean_curve_error: Some(0.1), max_curve_error: Some(0.5), length_error: Some(-0.2), ..Default::default() };
        let good = ImageResult { name: "a".into(), kind: "simulated".into(), ok: true, mean_curve_error: Some(0.04), max_curve_error: Some(0.3), length_error: Some(0.1), published: Some(p), ..Default::default() };
        assert!(summarise(std::slice::from_ref(&good)).targets_met);
        let long = ImageResult { length_error: Some(0.3), ..good.clone() };
        let s = summarise(&[long]);
        assert!(!s.targets_met && s.worse_length_error_than_published == vec!["a".to_string()]);
        let failed = ImageResult { ok: false, failure: Some("x".into()), mean_curve_error: None, ..good };
        assert!(!summarise(&[failed]).targets_met);
    }

    #[test]
    fn a_ground_truth_that_is_not_finite_is_refused() {
        let p = Path::new("gt.npy");
        assert!(finite_truth(&[vec![0.0, 1.0, 2.0], vec![3.0, 4.0, 5.0]], p).is_ok());
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = finite_truth(&[vec![0.0, 1.0, 2.0], vec![3.0, bad, 5.0]], p).unwrap_err();
            assert!(e.contains("`gt.npy`: ground-truth point 1 is not finite"), "{e}");
        }
    }

    #[test]
    fn published_table_is_parsed() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("README.md");
        std::fs::write(&p, "| image | a | b | c | d | e |\n|---|---|---|---|---|---|\n| blend1_1 | 8.755 | 8.624 | +0.131 | 0.070 | 0.150 |\n| blend5_3 | failed | | | | |\n\n| pair | l | lm | r | rm |\n|---|---|---|---|---|\n| 1_99 | 0.434 | 2.040 | 0.483 | 2.239 |\n").unwrap();
        let t = published_figures(&p);
        assert_eq!(t["blend1_1"].length_error, Some(0.131));
        assert!(t["blend5_3"].failed);
        assert_eq!(t["1_99"].reproj_right_max, Some(2.239));
    }
}
