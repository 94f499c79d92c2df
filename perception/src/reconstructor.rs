//! The reconstruction entry point a behaviour-tree node calls: [`Reconstructor`] runs the
//! thread pipeline of docs/method.md §1 (segmentation → ordering → stereo → regions →
//! iterated QP → N samples with reliability r_i and depth bounds k̲, k̄, step 6) and the tissue
//! pipeline of §2, and returns [`ThreadEstimate`] / [`TissueEstimate`] with per-stage times.
//! Also its configuration ([`ReconstructConfig`], one section per stage) and the optional
//! inputs of the thread ([`ThreadHints`]).

use std::sync::Mutex;
use std::time::Instant;

use opencv::core::Mat;
use opencv::prelude::*;

use super::calibration::{Calibration, RectifiedCamera, Rectifier};
use super::error::PerceptionError;
use super::needle::{self, NeedleConfig, NeedleError, NeedleEstimate};
use super::ordering::{self, NeedleEnd, OrderingConfig};
use super::pair::StereoPair;
use super::reliability::{self, ReliabilityConfig};
use super::samples;
use super::segmentation::{Segmentation, SegmentationConfig, Segmenter, ThresholdSegmenter};
use super::spline_fit::{self, SplineFitConfig};
use super::stereo::{self, StereoMatchConfig};
use super::thread_estimate::{Skipped, StageTimes, ThreadEstimate};
use super::tissue::{self, TissueConfig, TissueEstimate};

/// All parameters of the reconstruction (serde: every field optional, defaults documented
/// in docs/perception.md).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReconstructConfig {
    pub segmentation: SegmentationConfig,
    pub ordering: OrderingConfig,
    pub stereo: StereoMatchConfig,
    pub reliability: ReliabilityConfig,
    pub spline: SplineFitConfig,
    pub tissue: TissueConfig,
    /// Needle location (`Reconstructor::locate_needle`).
    pub needle: NeedleConfig,
    /// Number N of samples of the thread estimate (0 = 100).
    pub samples: usize,
}

impl ReconstructConfig {
    /// Read a configuration from YAML (or JSON, a subset of YAML); missing fields default.
    pub fn from_file(path: impl AsRef<std::path::Path>) -> Result<Self, PerceptionError> {
        let p = path.as_ref();
        let text = std::fs::read_to_string(p).map_err(|e| PerceptionError::ConfigFile { path: p.to_path_buf(), reason: e.to_string() })?;
        serde_yaml_ng::from_str(&text).map_err(|e| PerceptionError::ConfigFile { path: p.to_path_buf(), reason: e.to_string() })
    }
}

/// Optional inputs for the thread: where the needle is, or a manual ordering.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ThreadHints {
    pub needle: NeedleEnd,
    /// 2D pixel waypoints (left rectified image) from the needle to the tail; replaces the
    /// automatic ordering (see `ordering::read_waypoints`).
    pub waypoints: Option<Vec<(f64, f64)>>,
}

/// The last calibration and its rectification.
type CachedRectification = (Calibration, RectifiedCamera, Option<std::sync::Arc<Rectifier>>);

/// Runs thread and tissue reconstruction with one configuration.
pub struct Reconstructor {
    config: ReconstructConfig,
    segmenter: Box<dyn Segmenter>,
    cache: Mutex<Option<CachedRectification>>,
}

impl std::fmt::Debug for Reconstructor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Reconstructor").field("config", &self.config).finish_non_exhaustive()
    }
}

/// A rectified pair ready for matching.
pub struct Rectified {
    pub left: Mat,
    pub right: Mat,
    pub camera: RectifiedCamera,
}

impl Reconstructor {
    /// A reconstructor with the default classical segmenter configured by `config`.
    pub fn new(config: ReconstructConfig) -> Result<Self, PerceptionError> {
        let seg = ThresholdSegmenter::new(config.segmentation.clone());
        Self::with_segmenter(config, Box::new(seg))
    }

    /// A reconstructor with a custom segmenter (e.g. a learned one).
    pub fn with_segmenter(config: ReconstructConfig, segmenter: Box<dyn Segmenter>) -> Result<Self, PerceptionError> {
        let c = &config;
        let bad = |field: &'static str, reason: &str| Err(PerceptionError::Config { field, reason: reason.into() });
        if c.stereo.max_disparity <= c.stereo.min_disparity || c.stereo.min_disparity < 0.0 {
            return bad("stereo.max_disparity", "needs 0 ≤ min_disparity < max_disparity");
        }
        if c.spline.pixel_sigma <= 0.0 || c.spline.smoothing_wavelength_px <= 0.0 || c.spline.control_spacing_px <= 0.0 {
            return bad("spline", "pixel_sigma, smoothing_wavelength_px and control_spacing_px must be positive");
        }
        if c.reliability.reliability_sigma_px <= 0.0 || c.reliability.pixel_bound <= 0.0 {
            return bad("reliability", "reliability_sigma_px and pixel_bound must be positive");
        }
        Ok(Self { config, segmenter, cache: Mutex::new(None) })
    }

    pub fn config(&self) -> &ReconstructConfig {
        &self.config
    }

    fn camera_for(&self, calib: &Calibration) -> Result<(RectifiedCamera, Option<std::sync::Arc<Rectifier>>), PerceptionError> {
        let mut guard = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((c, cam, r)) = guard.as_ref()
            && c == calib
        {
            return Ok((*cam, r.clone()));
        }
        let (cam, r) = calib.rectification()?;
        let r = r.map(std::sync::Arc::new);
        *guard = Some((calib.clone(), cam, r.clone()));
        Ok((cam, r))
    }

    /// Check sizes and rectify when the calibration says the pair is not rectified.
    pub fn rectify(&self, pair: &StereoPair, calib: &Calibration) -> Result<Rectified, PerceptionError> {
        if pair.width() != calib.width || pair.height() != calib.height {
            return Err(PerceptionError::CalibrationSize { calib: calib.source.clone(), w: pair.width(), h: pair.height(), cw: calib.width, ch: calib.height });
        }
        let (camera, rect) = self.camera_for(calib)?;
        let (left, right) = match rect {
            Some(r) => r.apply(&pair.left, &pair.right)?,
            None => (pair.left.clone(), pair.right.clone()),
        };
        Ok(Rectified { left, right, camera })
    }

    /// The thread's masks in both rectified views (the segmentation of §1, step 1) and the
    /// rectified camera: for checks that look at the thread near a point, not along it.
    pub fn thread_masks(&self, pair: &StereoPair, calib: &Calibration) -> Result<(Mat, Mat, RectifiedCamera), PerceptionError> {
        let rect = self.rectify(pair, calib)?;
        let left = self.segmenter.segment(&rect.left)?;
        let right = self.segmenter.segment(&rect.right)?;
        Ok((left.mask, right.mask, rect.camera))
    }

    /// The needle near the thread estimate's needle end (`needle.rs`; docs/perception.md, Needle).
    pub fn locate_needle(&self, pair: &StereoPair, calib: &Calibration, thread: &ThreadEstimate) -> Result<NeedleEstimate, NeedleError> {
        self.locate_needle_ignoring(pair, calib, thread, None)
    }

    /// The needle as [`Self::locate_needle`] finds it, not looked for in the pixels `ignore`
    /// marks in the rectified views (the instruments where their kinematics put them).
    pub fn locate_needle_ignoring(&self, pair: &StereoPair, calib: &Calibration, thread: &ThreadEstimate, ignore: Option<&needle::IgnoreMasks>) -> Result<NeedleEstimate, NeedleError> {
        let rect = self.rectify(pair, calib)?;
        needle::locate_needle(&rect.left, &rect.right, thread, &self.config.needle, ignore)
    }

    /// The needle near `near_m` (left rectified camera frame, metres: e.g. the tips of the
    /// gripper the needle hangs from) instead of a thread estimate's needle end; the swage is
    /// the arc's end nearer it. Not looked for in the pixels `ignore` marks.
    pub fn locate_needle_near(&self, pair: &StereoPair, calib: &Calibration, near_m: &nalgebra::Vector3<f64>, ignore: Option<&needle::IgnoreMasks>) -> Result<NeedleEstimate, NeedleError> {
        let rect = self.rectify(pair, calib)?;
        let unit = calib.unit_to_m.filter(|u| u.is_finite() && *u > 0.0).unwrap_or(1.0);
        needle::locate_near(&rect.left, &rect.right, &rect.camera, calib.unit_to_m, &(near_m / unit), &self.config.needle, ignore)
    }

    /// Thread reconstruction (docs/method.md §1).
    pub fn reconstruct_thread(&self, pair: &StereoPair, calib: &Calibration, hints: &ThreadHints) -> Result<ThreadEstimate, PerceptionError> {
        let mut times = StageTimes::default();
        let t = Instant::now();
        let rect = self.rectify(pair, calib)?;
        times.rectify_ms = ms(t);
        let t = Instant::now();
        let seg_l = self.segmenter.segment(&rect.left)?;
        let seg_r = self.segmenter.segment(&rect.right)?;
        times.segmentation_ms = ms(t);
        self.thread_from_segmentation(&seg_l, &seg_r, rect.camera, calib.unit_to_m, hints, times)
    }

    /// The thread pipeline after segmentation (for callers with their own masks).
    pub fn thread_from_segmentation(
        &self,
        seg_l: &Segmentation,
        seg_r: &Segmentation,
        cam: RectifiedCamera,
        unit_to_m: Option<f64>,
        hints: &ThreadHints,
        mut times: StageTimes,
    ) -> Result<ThreadEstimate, PerceptionError> {
        let cfg = &self.config;
        if seg_l.count()? == 0 {
            return Err(PerceptionError::EmptyMask { side: "left" });
        }
        if seg_r.count()? == 0 {
            return Err(PerceptionError::EmptyMask { side: "right" });
        }
        let t = Instant::now();
        let (skel, _) = ordering::skeletonize(&seg_l.mask)?;
        let mut path = match &hints.waypoints {
            Some(w) => ordering::order_from_waypoints(&skel, w, 5.0)?,
            None => {
                let ink = ordering::StrandInk::of(&seg_l.weight, &skel)?;
                ordering::order_skeleton(&skel, seg_l.mask.cols(), seg_l.mask.rows(), hints.needle, &cfg.ordering, None, Some(&ink))?
            }
        };
        let mut skipped = Vec::new();
        if path.unwalked_px > 2 * cfg.ordering.spur_length {
            skipped.push(Skipped::ThreadLeftOut { px: path.unwalked_px });
        }
        // gaps longer than the ordinary ones: nobody saw the thread there
        let unseen: Vec<f64> = path.gaps.iter().filter(|&&g| g > 0 && g < path.pixels.len()).map(|&g| { let (a, b) = (path.pixels[g - 1], path.pixels[g]); ((a.0 - b.0) as f64).hypot((a.1 - b.1) as f64) }).filter(|&d| d > cfg.ordering.max_gap).collect();
        if !unseen.is_empty() {
            skipped.push(Skipped::UnseenBridged { gaps: unseen.len(), px: unseen.iter().sum::<f64>().round() as usize });
        }
        // thread width = mask area / skeleton length
        let half_width = 0.5 * seg_l.count()? as f64 / skel.len().max(1) as f64;
        ordering::extend_ends(&mut path, &seg_l.mask, cfg.ordering.end_extension, cfg.ordering.direction_length, half_width)?;
        ordering::extend_folds(&mut path, &seg_l.mask, cfg.ordering.direction_length, cfg.ordering.fold_extension, half_width)?;
        times.ordering_ms = ms(t);
        let t = Instant::now();
        let profiles = (stereo::ColumnProfiles::of(seg_l)?, stereo::ColumnProfiles::of(seg_r)?);
        let kps = stereo::match_along_path(seg_l, seg_r, (&profiles.0, &profiles.1), &path, &cfg.stereo)?;
        times.matching_ms = ms(t);
        let t = Instant::now();
        let mut regions = reliability::regions(&kps, &cam, &cfg.reliability)?;
        let depths: Vec<f64> = regions.iter().map(|r| r.z).collect();
        let vertical_offset_px = stereo::vertical_offset(&kps, &depths, &profiles.0, &profiles.1, &cam);
        if let Some(dv) = vertical_offset_px.filter(|d| d.abs() > 0.5) {
            tracing::warn!(offset_px = dv, "rectification: where the thread runs along the rows it is {:.2} px {} in the right image than in the left; row matching is biased by about that × cot(angle to the rows)", dv.abs(), if dv > 0.0 { "higher" } else { "lower" });
        }
        times.regions_ms = ms(t);
        // the views' vertical offset as a field over the image, measured at the bends; where
        // the views are measurably apart the right view is moved onto the left's rows and
        // matched again, and what is left of the offset (the field's σ) goes into every
        // disparity's σ. A field indistinguishable from zero is taken as zero: on exactly
        // rectified pairs its σ is the windows' noise, and carrying it cost the simulated
        // images accuracy (docs/perception.md)
        let mut offset_field = None;
        let mut vertical_offset_corrected_px = None;
        if cfg.stereo.offset_field {
            let t = Instant::now();
            let rows = stereo::ColumnProfiles::rows_of(seg_r)?;
            let measured = stereo::measure_offsets(&kps, &depths, &stereo::RightProfiles { columns: &profiles.1, rows: &rows }, &cam);
            if let Some(field) = stereo::fit_field(&measured) {
                let largest = kps.iter().map(|k| field.at(k.u, k.v).abs()).fold(0.0, f64::max);
                if field.warrants_correction(largest, cfg.stereo.correct_vertical_offset_px) {
                    let mut ds: Vec<f64> = kps.iter().filter_map(|k| k.disparity).collect();
                    ds.sort_by(f64::total_cmp);
                    let typical = ds.get(ds.len() / 2).copied().unwrap_or(0.0);
                    let shifted = stereo::shift_onto_left_rows(seg_r, &field, typical)?;
                    let right = stereo::ColumnProfiles::of(&shifted)?;
                    let mut again = stereo::match_along_path(seg_l, &shifted, (&profiles.0, &right), &path, &cfg.stereo)?;
                    stereo::carry_offset_sigma(&mut again, |_, _| field.sigma_px);
                    // the corrected match, unless it leaves too little to reconstruct from
                    // (then the uncorrected one stands, and the field is still reported)
                    match reliability::regions(&again, &cam, &cfg.reliability) {
                        Ok(r) => {
                            vertical_offset_corrected_px = again.get(again.len() / 2).map(|m| field.at(m.u, m.v));
                            tracing::info!(largest_px = largest, sigma_px = field.sigma_px, windows = field.measurements.len(), "the right view moved onto the left's rows by the measured vertical offset field (up to {largest:.2} px along the thread) and matched again");
                            tracing::debug!("the offset field's windows (u, v, δ ± σ px): {}", field.measurements.iter().map(|m| format!("({:.0}, {:.0}, {:+.2} ± {:.2})", m.u_px, m.v_px, m.offset_px, m.sigma_px)).collect::<Vec<_>>().join(", "));
                            regions = r;
                        }
                        Err(e) => tracing::warn!(error = %e, "the match corrected for the views' vertical offset field failed; the uncorrected one stands"),
                    }
                }
                offset_field = Some(field);
            }
            times.matching_ms += ms(t);
        }
        let t = Instant::now();
        let fit = spline_fit::fit_spline(&regions, &cam, &cfg.spline)?;
        times.fit_ms = ms(t);
        let t = Instant::now();
        let n = if cfg.samples == 0 { 100 } else { cfg.samples.max(2) };
        let length = fit.spline.length();
        let samples = samples::sample_thread(&fit, length, &regions, &cam, n, &cfg.reliability);
        times.sampling_ms = ms(t);
        Ok(ThreadEstimate {
            spline: fit.spline,
            samples,
            length,
            regions,
            region_params: fit.params,
            camera: cam,
            unit_to_m,
            left_mask: seg_l.mask.clone(),
            right_mask: seg_r.mask.clone(),
            vertical_offset_px,
            vertical_offset_corrected_px,
            offset_field,
            fit_status: fit.status,
            skipped,
            times,
        })
    }

    /// Tissue reconstruction (docs/method.md §2). With a thread estimate, its mask pixels and the
    /// points within `tissue.thread_radius` of it are removed.
    pub fn reconstruct_tissue(&self, pair: &StereoPair, calib: &Calibration, thread: Option<&ThreadEstimate>) -> Result<TissueEstimate, PerceptionError> {
        let t = Instant::now();
        let rect = self.rectify(pair, calib)?;
        let rect_ms = ms(t);
        let mut est = tissue::reconstruct(&rect.left, &rect.right, &rect.camera, calib.unit_to_m.unwrap_or(1.0), thread, &self.config.tissue)?;
        est.times.rectify_ms = rect_ms;
        Ok(est)
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use nalgebra::Vector3;
    use opencv::core::{self, Point, Scalar};

    #[test]
    fn a_misspelt_config_field_is_an_error_naming_it_and_its_place() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("perception.yaml");
        std::fs::write(&path, "stereo:\n  tip_sigm: 0.2\n").unwrap();
        let e = ReconstructConfig::from_file(&path).unwrap_err().to_string();
        assert!(e.contains("perception.yaml") && e.contains("unknown field `tip_sigm`") && e.contains("tip_sigma") && e.contains("line 2 column 3"), "{e}");
        std::fs::write(&path, "stereo:\n  tip_sigma: 0.2\n").unwrap();
        assert_eq!(ReconstructConfig::from_file(&path).unwrap().stereo.tip_sigma, 0.2);
    }

    fn calib(w: i32, h: i32) -> Calibration {
        Calibration {
            source: "test".into(),
            k1: nalgebra::Matrix3::new(800.0, 0.0, w as f64 / 2.0, 0.0, 800.0, h as f64 / 2.0, 0.0, 0.0, 1.0),
            k2: nalgebra::Matrix3::new(800.0, 0.0, w as f64 / 2.0, 0.0, 800.0, h as f64 / 2.0, 0.0, 0.0, 1.0),
            d1: vec![0.0; 5],
            d2: vec![0.0; 5],
            r: nalgebra::Matrix3::identity(),
            t: Vector3::new(-0.005, 0.0, 0.0),
            width: w,
            height: h,
            unit_to_m: Some(1.0),
        }
    }

    fn blank(w: i32, h: i32) -> Mat {
        Mat::new_rows_cols_with_default(h, w, core::CV_8UC3, Scalar::all(200.0)).unwrap()
    }

    #[test]
    fn reconstructor_and_estimates_can_cross_threads() {
        fn send_sync<T: Send + Sync>() {}
        fn send<T: Send>() {}
        send_sync::<Reconstructor>();
        send::<ThreadEstimate>();
        send::<TissueEstimate>();
        send::<StereoPair>();
    }

    #[test]
    fn bad_inputs_give_typed_errors_not_panics() {
        let rec = Reconstructor::new(ReconstructConfig::default()).unwrap();
        // no thread
        let pair = StereoPair::from_mats(blank(160, 120), blank(160, 120), "blank").unwrap();
        let e = rec.reconstruct_thread(&pair, &calib(160, 120), &ThreadHints::default()).unwrap_err();
        assert!(e.to_string().contains("no thread found"), "{e}");
        // calibration for another size
        let e = rec.reconstruct_thread(&pair, &calib(640, 480), &ThreadHints::default()).unwrap_err();
        assert!(matches!(e, PerceptionError::CalibrationSize { .. }), "{e}");
        // thread only in the left image
        let mut l = blank(160, 120);
        opencv::imgproc::line(&mut l, Point::new(80, 10), Point::new(90, 110), Scalar::all(40.0), 2, opencv::imgproc::LINE_AA, 0).unwrap();
        let pair = StereoPair::from_mats(l, blank(160, 120), "left only").unwrap();
        let e = rec.reconstruct_thread(&pair, &calib(160, 120), &ThreadHints::default()).unwrap_err();
        assert!(e.to_string().contains("no thread found"), "{e}");
        // bad configuration
        let mut cfg = ReconstructConfig::default();
        cfg.stereo.max_disparity = 0.0;
        assert!(matches!(Reconstructor::new(cfg), Err(PerceptionError::Config { .. })));
    }

    /// The synthetic thread of these tests: a curve at depth 0.1–0.11 m.
    pub(crate) fn synthetic_curve(t: f64) -> Vector3<f64> {
        Vector3::new(-0.02 + 0.04 * t, -0.012 + 0.02 * (3.0 * t).sin() * 0.5 + 0.02 * t, 0.1 + 0.01 * t)
    }

    /// [`synthetic_curve`] rendered as a dark thread into both images of a 640x480 pair,
    /// with its calibration.
    pub(crate) fn synthetic_pair() -> (StereoPair, Calibration) {
        synthetic_pair_hidden(None)
    }

    /// The same, with the thread hidden over the curve parameters `hidden` (an occluder).
    fn synthetic_pair_hidden(hidden: Option<std::ops::Range<f64>>) -> (StereoPair, Calibration) {
        let c = calib(640, 480);
        let (cam, _) = c.rectification().unwrap();
        let curve = synthetic_curve;
        let mut l = blank(640, 480);
        let mut r = blank(640, 480);
        for i in 0..400 {
            if hidden.as_ref().is_some_and(|h| h.contains(&(i as f64 / 400.0))) {
                continue;
            }
            let (a, b) = (curve(i as f64 / 400.0), curve((i + 1) as f64 / 400.0));
            let (la, lb) = (cam.project_left(&a), cam.project_left(&b));
            let (ra, rb) = (cam.project_right(&a), cam.project_right(&b));
            let p = |x: (f64, f64)| Point::new((x.0 * 16.0).round() as i32, (x.1 * 16.0).round() as i32);
            opencv::imgproc::line(&mut l, p(la), p(lb), Scalar::all(60.0), 2, opencv::imgproc::LINE_AA, 4).unwrap();
            opencv::imgproc::line(&mut r, p(ra), p(rb), Scalar::all(60.0), 2, opencv::imgproc::LINE_AA, 4).unwrap();
        }
        (StereoPair::from_mats(l, r, "synthetic").unwrap(), c)
    }

    #[test]
    fn a_stretch_bridged_under_an_occluder_is_unreliable() {
        // the thread hidden over 10 % of its length (≈ 40 px): the walk bridges the gap, and
        // the samples there, where nothing was seen, must not pass for reliable
        let (pair, c) = synthetic_pair_hidden(Some(0.45..0.55));
        let rec = Reconstructor::new(ReconstructConfig::default()).unwrap();
        let est = rec.reconstruct_thread(&pair, &c, &ThreadHints::default()).unwrap();
        let (cam, _) = c.rectification().unwrap();
        let gap_mid = cam.project_left(&synthetic_curve(0.5));
        // seen parts that run across the rows (around t = 0.75 the curve runs along them and
        // has no measured depth, so it is unreliable anyway)
        let (seen_a, seen_b) = (cam.project_left(&synthetic_curve(0.25)), cam.project_left(&synthetic_curve(0.6)));
        let r_near = |q: (f64, f64)| est.samples.iter().min_by(|a, b| { let (pa, pb) = (cam.project_left(&a.position), cam.project_left(&b.position)); (pa.0 - q.0).hypot(pa.1 - q.1).total_cmp(&(pb.0 - q.0).hypot(pb.1 - q.1)) }).unwrap().reliability;
        assert!(r_near(gap_mid) < 0.1, "mid-gap reliability {}", r_near(gap_mid));
        assert!(r_near(seen_a) > 0.5 && r_near(seen_b) > 0.5, "seen parts: {} {}", r_near(seen_a), r_near(seen_b));
    }

    #[test]
    fn synthetic_pair_gives_samples_with_bounds() {
        let (pair, c) = synthetic_pair();
        let curve = synthetic_curve;
        let rec = Reconstructor::new(ReconstructConfig::default()).unwrap();
        let est = rec.reconstruct_thread(&pair, &c, &ThreadHints::default()).unwrap();
        assert_eq!(est.samples.len(), 100);
        let truth_len: f64 = (0..1000).map(|i| (curve((i + 1) as f64 / 1000.0) - curve(i as f64 / 1000.0)).norm()).sum();
        assert!((est.length - truth_len).abs() / truth_len < 0.05, "length {} vs {truth_len}", est.length);
        for s in &est.samples {
            assert!(s.depth_lower <= s.position.z && s.position.z <= s.depth_upper);
            assert!(s.reliability > 0.0 && s.reliability <= 1.0);
        }
        assert!(est.samples.windows(2).all(|w| w[1].arc_length > w[0].arc_length));
        // the depth read back at a left pixel of the thread is the thread's depth there
        let (cam, _) = c.rectification().unwrap();
        for t in [0.2, 0.5, 0.8] {
            let p = curve(t);
            let (u, v) = cam.project_left(&p);
            let near = est.nearest_to_left_pixel(u, v).expect("a point");
            assert!(near.distance_px < 1.5 && (near.position.z - p.z).abs() < 0.002, "t {t}: {near:?} against z {}", p.z);
        }
    }
}
