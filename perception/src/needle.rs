//! Locating the suture needle in the rectified stereo pair: where its swage (the end the thread
//! is attached to) and its tip are, and the circle it is an arc of. The pickup's circular lift
//! turns about the needle end, and fishing is done when the holding gripper is within reach of
//! the needle (docs/method.md §5, §7); the thread estimate's first sample is only a guess of
//! where the needle is (docs/perception.md, Needle).
//!
//! 1. Segment: the needle is bare metal, grey or white with highlights, so of low colour
//!    saturation and not dark, where the thread is coloured or dark and the tissue red
//!    ([`candidate_mask`]: HSV saturation ≤ `max_saturation`, value ≥ `min_value`, a small
//!    closing over the thread where it crosses the wire).
//! 2. Choose: the connected components that are needle-shaped (not too wide for a wire, not
//!    too big, long enough, bent: a straight streak is a tool's highlight or jaw, a wide blob
//!    gauze or a shaft), the nearest one to the thread estimate's needle end (its first
//!    sample, projected into each view), with thin fragments beside it joined to it.
//! 3. Match: on each row (the pair is rectified) the needle's runs of pixels in the left and
//!    right views, by their sub-pixel centroids (weighted by how unsaturated each pixel is),
//!    within the disparities of a needle near the thread's end; a run with several partners is
//!    matched in a second pass to the disparity the first fit predicts. z = f·b/d.
//! 4. Fit: a circle in 3D ([`crate::circle_fit`]: plane by PCA, least-squares circle in it,
//!    outliers dropped).
//! 5. Ends: the fitted circle projected into the left view, followed along the needle's mask;
//!    the arc's two ends (less the wire's round cap), the one nearer the thread's needle end
//!    in the image is the swage, the other the tip.
//!
//! Limits: a needle seen edge-on is a straight line (rejected as a tool); a needle end hidden
//! under gauze or a jaw ends the arc where it disappears; a needle whose saturation the
//! lighting raises above `max_saturation` is not seen.

use std::time::Instant;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use opencv::core::{self, Mat, Point, Rect, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;

use crate::calibration::RectifiedCamera;
use crate::circle_fit::{Circle3, CircleFitError, fit_circle_robust};
use crate::error::{CvContext, PerceptionError};
use crate::ordering::skeletonize;
use crate::thread_estimate::ThreadEstimate;

/// What the needle looks like and how far from the thread's needle end it may be. Lengths in
/// metres (converted with the calibration's `unit_to_m`; without one the unit is taken for
/// metres), colours in OpenCV's HSV (0..255 for saturation and value).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NeedleConfig {
    /// Highest saturation of a needle pixel (the simulator's needle ≈ 20, its edges up to 60;
    /// the tissue ≥ 113, the thread ≥ 110).
    pub max_saturation: f64,
    /// Lowest value (brightness) of a needle pixel: below it are the instruments' dark shafts.
    pub min_value: f64,
    /// A pixel's weight in the sub-pixel centroids is max(0, this − saturation).
    pub weight_saturation: f64,
    /// Side of the closing of the mask (bridges the thread crossing the wire; 0 or 1 = none).
    pub close_px: i32,
    /// Components narrower than this are wire (the simulator's is 0.8 mm).
    pub max_wire_width_m: f64,
    /// Components whose bounding box has a longer diagonal are not a needle.
    pub max_extent_m: f64,
    /// Components with a shorter skeleton are specks.
    pub min_length_m: f64,
    /// Least bend: the spread of the pixels across their main direction over the spread along
    /// it (√(λ₂/λ₁)): a straight streak has about width / length, a half circle 0.44 seen
    /// face-on.
    pub min_bend: f64,
    /// Farthest a needle may be from the thread's needle end (in each image, at the depth of
    /// that end).
    pub max_end_distance_m: f64,
    /// Thin fragments this close to the chosen component are joined to it (px).
    pub merge_gap_px: i32,
    /// Depths searched for matches: the thread's needle end ± this. A needle hanging under the
    /// holder reaches deeper than the thread's end by the thread below the holder (up to the
    /// 10 mm fishing stops at) and its own height (the simulator's half circle: 23 mm).
    pub depth_window_m: f64,
    /// Fewest matched points a fit is made from.
    pub min_points: usize,
    /// Smallest and largest needle radius accepted.
    pub min_radius_m: f64,
    pub max_radius_m: f64,
}

impl Default for NeedleConfig {
    fn default() -> Self {
        NeedleConfig {
            max_saturation: 60.0,
            min_value: 90.0,
            weight_saturation: 110.0,
            close_px: 3,
            max_wire_width_m: 0.002,
            max_extent_m: 0.06,
            min_length_m: 0.004,
            min_bend: 0.1,
            max_end_distance_m: 0.01,
            merge_gap_px: 6,
            depth_window_m: 0.045,
            min_points: 20,
            min_radius_m: 0.002,
            max_radius_m: 0.04,
        }
    }
}

/// Why the needle could not be located.
#[derive(Debug, thiserror::Error)]
pub enum NeedleError {
    #[error("needle not found: {reason}")]
    NotFound { reason: String },
    #[error("needle: too few stereo matches along the needle ({found}, need {need})")]
    TooFewPoints { found: usize, need: usize },
    #[error("needle: no circle fits the needle's points: {reason}")]
    DegenerateFit { reason: String },
    #[error("needle: invalid configuration: field `needle.{field}`: {reason}")]
    Config { field: &'static str, reason: String },
    #[error("needle: the mask of pixels to ignore is {mw}x{mh}, the images {w}x{h}")]
    IgnoreMaskSize { w: i32, h: i32, mw: i32, mh: i32 },
    #[error(transparent)]
    Perception(#[from] PerceptionError),
}

/// Pixels the needle is not looked for in, one mask per rectified view (CV_8U, non-zero =
/// ignore): the instruments as their kinematics put them in the images, whose metal wrists
/// and highlights look like wire.
#[derive(Debug, Clone)]
pub struct IgnoreMasks {
    pub left: Mat,
    pub right: Mat,
}

impl From<CircleFitError> for NeedleError {
    fn from(e: CircleFitError) -> Self {
        match e {
            CircleFitError::TooFewPoints { found, need } => NeedleError::TooFewPoints { found, need },
            e => NeedleError::DegenerateFit { reason: e.to_string() },
        }
    }
}

/// Where the needle is (left rectified camera frame, metres).
#[derive(Debug)]
pub struct NeedleEstimate {
    /// The arc's end nearest the thread's needle end, where the thread is attached.
    pub swage_m: Vector3<f64>,
    /// The other end.
    pub tip_m: Vector3<f64>,
    pub centre_m: Vector3<f64>,
    pub radius_m: f64,
    /// Unit normal of the needle's plane: swage → tip turns positively about it (the
    /// simulator's needle frame: x from the centre to the swage, the arc through +y).
    pub normal: Vector3<f64>,
    /// The circle in metres with angle 0 at the swage and the tip at `sweep_rad`.
    pub circle: Circle3,
    /// The arc's angle from swage to tip (π for a half circle).
    pub sweep_rad: f64,
    /// The matched 3D points the circle was fitted to (outliers left out).
    pub points_m: Vec<Vector3<f64>>,
    /// Matched points the fit left out.
    pub outliers: usize,
    /// RMS distance of the points to the circle.
    pub rms_m: f64,
    /// The wire's width in the left view (mask area / skeleton length), in metres at its depth.
    pub wire_width_m: f64,
    /// Distance from the swage to the thread estimate's needle end (a large one says the
    /// needle's end near the thread is hidden, or the thread's end is off).
    pub thread_end_distance_m: f64,
    /// The needle's pixels in the left and right rectified images (CV_8U, 0 or 255).
    pub left_mask: Mat,
    pub right_mask: Mat,
    /// The thread's needle end in the left image (px).
    pub thread_end_px: (f64, f64),
    pub camera: RectifiedCamera,
    /// Calibration unit → metres used.
    pub unit_to_m: f64,
    /// Wall time of the whole location (ms).
    pub time_ms: f64,
}

impl NeedleEstimate {
    /// The pose at the swage: origin at the swage, x from the centre to the swage, z the
    /// plane's normal (the needle frame's axes, moved to the swage).
    pub fn swage_pose(&self) -> Isometry3<f64> {
        let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[self.circle.u, self.circle.v, self.circle.normal]));
        Isometry3::from_parts(Translation3::from(self.swage_m), UnitQuaternion::from_rotation_matrix(&rot))
    }

    /// `n` ≥ 2 points along the arc from the swage to the tip (metres).
    pub fn arc_points_m(&self, n: usize) -> Vec<Vector3<f64>> {
        let n = n.max(2);
        (0..n).map(|k| self.circle.at(self.sweep_rad * k as f64 / (n - 1) as f64)).collect()
    }

    /// Left-image pixel of a point in metres.
    pub fn project_left(&self, p_m: &Vector3<f64>) -> (f64, f64) {
        self.camera.project_left(&(p_m / self.unit_to_m))
    }
}

/// Needle-coloured pixels (CV_8U 0/255, closed) and each pixel's centroid weight (CV_32F) of a
/// BGR image. Wide regions of the colour (gauze, a shaft's highlight) are taken out with a
/// margin of 2 px, so that a wire running into one stays a wire: the mask less its opening by
/// a disc wider than `max_wire_px`.
pub fn candidate_mask(bgr: &Mat, cfg: &NeedleConfig, max_wire_px: f64) -> Result<(Mat, Mat), PerceptionError> {
    let mut hsv = Mat::default();
    imgproc::cvt_color_def(bgr, &mut hsv, imgproc::COLOR_BGR2HSV).stage("needle hsv")?;
    let mut mask = Mat::default();
    core::in_range(&hsv, &Scalar::new(0.0, 0.0, cfg.min_value, 0.0), &Scalar::new(255.0, cfg.max_saturation, 255.0, 0.0), &mut mask).stage("needle colour")?;
    let disc = |side: i32| imgproc::get_structuring_element(imgproc::MORPH_ELLIPSE, Size::new(side, side), Point::new(-1, -1)).stage("needle kernel");
    if cfg.close_px > 1 {
        let mut closed = Mat::default();
        imgproc::morphology_ex(&mask, &mut closed, imgproc::MORPH_CLOSE, &disc(cfg.close_px)?, Point::new(-1, -1), 1, core::BORDER_CONSTANT, Scalar::all(0.0)).stage("needle closing")?;
        mask = closed;
    }
    if max_wire_px.is_finite() && max_wire_px < 250.0 {
        let side = (max_wire_px.max(0.0).ceil() as i32 + 2) | 1;
        let mut wide = Mat::default();
        imgproc::morphology_ex(&mask, &mut wide, imgproc::MORPH_OPEN, &disc(side)?, Point::new(-1, -1), 1, core::BORDER_CONSTANT, Scalar::all(0.0)).stage("needle opening")?;
        let mut margin = Mat::default();
        imgproc::dilate(&wide, &mut margin, &disc(5)?, Point::new(-1, -1), 1, core::BORDER_CONSTANT, Scalar::all(0.0)).stage("needle opening")?;
        let mut thin = Mat::default();
        core::subtract(&mask, &margin, &mut thin, &core::no_array(), -1).stage("needle opening")?;
        mask = thin;
    }
    let mut ch = core::Vector::<Mat>::new();
    core::split(&hsv, &mut ch).stage("needle hsv split")?;
    let sat = ch.get(1).stage("needle hsv split")?;
    let mut w = Mat::default();
    // weight = max(0, weight_saturation − S)
    sat.convert_to(&mut w, core::CV_32F, -1.0, cfg.weight_saturation).stage("needle weight")?;
    let mut weight = Mat::default();
    imgproc::threshold(&w, &mut weight, 0.0, 0.0, imgproc::THRESH_TOZERO).stage("needle weight")?;
    Ok((mask, weight))
}

/// Why a component was not taken for the needle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Rejections {
    small: usize,
    big: usize,
    straight: usize,
    wide: usize,
    far: usize,
}

impl std::fmt::Display for Rejections {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let r = self;
        write!(f, "{} too small or short, {} too big, {} too straight, {} too wide, {} too far", r.small, r.big, r.straight, r.wide, r.far)
    }
}

/// One connected component's statistics.
#[derive(Debug, Clone, Copy, Default)]
struct Component {
    area: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    syy: f64,
    sxy: f64,
    /// Squared distance (px²) of the nearest pixel to the target.
    d2: f64,
    bbox: (i32, i32, i32, i32),
}

impl Component {
    /// √(λ₂/λ₁) of the pixel coordinates' covariance.
    fn bend(&self) -> f64 {
        let n = self.area.max(1.0);
        let (mx, my) = (self.sx / n, self.sy / n);
        let (cxx, cyy, cxy) = (self.sxx / n - mx * mx, self.syy / n - my * my, self.sxy / n - mx * my);
        let tr = cxx + cyy;
        let det = cxx * cyy - cxy * cxy;
        let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
        let (l1, l2) = (0.5 * tr + disc, (0.5 * tr - disc).max(0.0));
        if l1 > 0.0 { (l2 / l1).sqrt() } else { 0.0 }
    }
}

/// The needle's component in one view: the mask of the chosen component (with the thin
/// fragments beside it) and its width in px, or why there is none.
/// With `allow_straight` (the instruments masked out, so no straight streak is a tool's
/// highlight), a straight component is a needle seen edge-on when no bent one is near: its
/// points' 3D circle decides.
fn choose_component(mask: &Mat, target: (f64, f64), px_per_m: f64, cfg: &NeedleConfig, side: &str, allow_straight: bool) -> Result<Result<(Mat, f64), String>, PerceptionError> {
    let mut labels = Mat::default();
    let mut stats = Mat::default();
    let mut cents = Mat::default();
    let n = imgproc::connected_components_with_stats(mask, &mut labels, &mut stats, &mut cents, 8, core::CV_32S).stage("needle components")? as usize;
    let mut comps = vec![Component { d2: f64::INFINITY, ..Default::default() }; n];
    for (i, c) in comps.iter_mut().enumerate().skip(1) {
        let s = |k| stats.at_2d::<i32>(i as i32, k).copied().stage("needle components");
        c.bbox = (s(imgproc::CC_STAT_LEFT)?, s(imgproc::CC_STAT_TOP)?, s(imgproc::CC_STAT_WIDTH)?, s(imgproc::CC_STAT_HEIGHT)?);
    }
    for y in 0..labels.rows() {
        let row = labels.at_row::<i32>(y).stage("needle components")?;
        let (fy, dy2) = (y as f64, (y as f64 - target.1).powi(2));
        for (x, &l) in row.iter().enumerate() {
            if l > 0 {
                let c = &mut comps[l as usize];
                let fx = x as f64;
                c.area += 1.0;
                c.sx += fx;
                c.sy += fy;
                c.sxx += fx * fx;
                c.syy += fy * fy;
                c.sxy += fx * fy;
                c.d2 = c.d2.min((fx - target.0).powi(2) + dy2);
            }
        }
    }
    let min_len_px = cfg.min_length_m * px_per_m;
    let mut rej = Rejections::default();
    // (label, distance, width px) of the components that may be needle, and of those that may be
    // a fragment of one (thin, not too big)
    let mut needles: Vec<(usize, f64, f64)> = Vec::new();
    let mut straight: Vec<(usize, f64, f64)> = Vec::new();
    let mut thin: Vec<(usize, f64)> = Vec::new();
    let component_mask = |l: usize| -> Result<Mat, PerceptionError> {
        let mut m = Mat::default();
        core::compare(&labels, &Scalar::all(l as f64), &mut m, core::CMP_EQ).stage("needle component")?;
        Ok(m)
    };
    for (l, c) in comps.iter().enumerate().skip(1) {
        if c.area < min_len_px.max(4.0) {
            rej.small += 1;
            continue;
        }
        let (x, y, w, h) = c.bbox;
        if (w as f64).hypot(h as f64) > cfg.max_extent_m * px_per_m {
            rej.big += 1;
            continue;
        }
        // the skeleton of the component inside its bounding box (its length is all that counts)
        let mut own = Mat::default();
        core::compare(&Mat::roi(&labels, Rect::new(x, y, w, h)).stage("needle component")?, &Scalar::all(l as f64), &mut own, core::CMP_EQ).stage("needle component")?;
        let (skel, _) = skeletonize(&own)?;
        let len = (skel.len() as f64).max(1.0);
        let width = c.area / len;
        if width > cfg.max_wire_width_m * px_per_m {
            rej.wide += 1;
            continue;
        }
        thin.push((l, width));
        if len < min_len_px {
            rej.small += 1;
        } else if c.bend() < cfg.min_bend {
            rej.straight += 1;
            if allow_straight && c.d2.sqrt() <= cfg.max_end_distance_m * px_per_m {
                straight.push((l, c.d2.sqrt(), width));
            }
        } else if c.d2.sqrt() > cfg.max_end_distance_m * px_per_m {
            rej.far += 1;
        } else {
            needles.push((l, c.d2.sqrt(), width));
        }
    }
    let nearest = |v: &[(usize, f64, f64)]| v.iter().min_by(|a, b| a.1.total_cmp(&b.1)).copied();
    let Some((best, dist, width)) = nearest(&needles).or_else(|| nearest(&straight)) else {
        return Ok(Err(format!(
            "no needle-shaped component within {:.0} px of where it was looked for (the thread's needle end, or the point given) at ({:.0}, {:.0}) in the {side} image ({} components: {rej})",
            cfg.max_end_distance_m * px_per_m,
            target.0,
            target.1,
            n.saturating_sub(1)
        )));
    };
    tracing::debug!(side, label = best, dist, width, "needle component");
    let mut chosen = component_mask(best)?;
    if cfg.merge_gap_px > 0 && thin.len() > 1 {
        let k = 2 * cfg.merge_gap_px + 1;
        let kernel = imgproc::get_structuring_element(imgproc::MORPH_ELLIPSE, Size::new(k, k), Point::new(-1, -1)).stage("needle kernel")?;
        let mut near = Mat::default();
        imgproc::dilate(&chosen, &mut near, &kernel, Point::new(-1, -1), 1, core::BORDER_CONSTANT, Scalar::all(0.0)).stage("needle merge")?;
        for &(l, _) in thin.iter().filter(|(l, _)| *l != best) {
            let (x, y, w, h) = comps[l].bbox;
            let roi = Rect::new(x, y, w, h);
            let lab = Mat::roi(&labels, roi).stage("needle merge")?;
            let nr = Mat::roi(&near, roi).stage("needle merge")?;
            let mut touches = false;
            'rows: for yy in 0..h {
                let (lr, nrr) = (lab.at_row::<i32>(yy).stage("needle merge")?, nr.at_row::<u8>(yy).stage("needle merge")?);
                for (a, b) in lr.iter().zip(nrr) {
                    if *a == l as i32 && *b > 0 {
                        touches = true;
                        break 'rows;
                    }
                }
            }
            if touches {
                let m = component_mask(l)?;
                let mut both = Mat::default();
                core::bitwise_or_def(&chosen, &m, &mut both).stage("needle merge")?;
                chosen = both;
            }
        }
    }
    Ok(Ok((chosen, width)))
}

/// A horizontal run of needle pixels: first and last column, sub-pixel centroid.
#[derive(Debug, Clone, Copy)]
struct Run {
    x0: i32,
    x1: i32,
    c: f64,
}

impl Run {
    fn len(&self) -> i32 {
        self.x1 - self.x0 + 1
    }
}

/// The runs of row `y` of `mask`, each with the centroid of `weight` over it and one pixel
/// either side (the anti-aliased edges).
fn runs(mask: &Mat, weight: &Mat, y: i32) -> Result<Vec<Run>, PerceptionError> {
    let m = mask.at_row::<u8>(y).stage("needle runs")?;
    let w = weight.at_row::<f32>(y).stage("needle runs")?;
    let mut out = Vec::new();
    let mut x = 0usize;
    while x < m.len() {
        if m[x] == 0 {
            x += 1;
            continue;
        }
        let x0 = x;
        while x < m.len() && m[x] > 0 {
            x += 1;
        }
        let x1 = x - 1;
        let (a, b) = (x0.saturating_sub(1), (x1 + 1).min(m.len() - 1));
        let (mut sw, mut swx) = (0.0, 0.0);
        for (k, &wk) in w.iter().enumerate().take(b + 1).skip(a) {
            sw += wk as f64;
            swx += wk as f64 * k as f64;
        }
        let c = if sw > 0.0 { swx / sw } else { 0.5 * (x0 + x1) as f64 };
        out.push(Run { x0: x0 as i32, x1: x1 as i32, c });
    }
    Ok(out)
}

/// The rows' runs of both views.
struct RowRuns {
    left: Vec<Vec<Run>>,
    right: Vec<Vec<Run>>,
}

/// A needle's plane within this cosine of containing the view ray (within 10° of edge-on) has
/// its arc's ends from its 3D points, the image showing a line.
const EDGE_ON_COS: f64 = 0.174;

/// Most runs of one row paired by their order (more is a tangle, not a needle's arc).
const MAX_ORDERED_RUNS: usize = 3;

/// Triangulated centroid pairs: with `predict`, each left run is matched to the right run
/// nearest the disparity the circle predicts (within 2 px); without, only unambiguous pairs:
/// unique both ways, or the row's runs paired in order (as many in both views, each pair
/// fitting).
fn match_rows(rr: &RowRuns, cam: &RectifiedCamera, d_range: (f64, f64), max_run: i32, predict: Option<&Circle3>) -> Vec<Vector3<f64>> {
    let mut pts = Vec::new();
    for (y, (lr, rr)) in rr.left.iter().zip(&rr.right).enumerate() {
        let y = y as f64;
        let fits = |l: &Run, r: &Run| {
            let d = l.c - r.c;
            let (ll, rl) = (l.len(), r.len());
            d >= d_range.0 && d <= d_range.1 && (ll - rl).abs() <= 2.max(ll.max(rl) / 2)
        };
        // The ordering constraint: as many wire runs on the row in both views (a needle seen
        // nearly edge-on crosses a row twice, close together) pair in their left-to-right
        // order, when every pair fits.
        let ls: Vec<&Run> = lr.iter().filter(|l| l.len() <= max_run).collect();
        let rs: Vec<&Run> = rr.iter().filter(|r| r.len() <= max_run).collect();
        let in_order = ls.len() == rs.len() && ls.len() <= MAX_ORDERED_RUNS && ls.iter().zip(&rs).all(|(l, r)| fits(l, r));
        for (k, l) in ls.iter().enumerate() {
            let l: &Run = l;
            let cands: Vec<&Run> = rs.iter().copied().filter(|r| fits(l, r)).collect();
            let chosen = match predict {
                None => {
                    // unique both ways, or in order
                    if cands.len() == 1 && ls.iter().filter(|l2| fits(l2, cands[0])).count() == 1 {
                        cands[0]
                    } else if in_order {
                        rs[k]
                    } else {
                        continue;
                    }
                }
                Some(circle) => {
                    let Some(d_pred) = predicted_disparity(cam, circle, l.c, y) else { continue };
                    match cands.iter().min_by(|a, b| (l.c - a.c - d_pred).abs().total_cmp(&(l.c - b.c - d_pred).abs())) {
                        Some(r) if (l.c - r.c - d_pred).abs() <= 2.0 => r,
                        _ => continue,
                    }
                }
            };
            let z = cam.depth_from_disparity(l.c - chosen.c);
            if z.is_finite() && z > 0.0 {
                pts.push(cam.back_project(l.c, y, z));
            }
        }
    }
    pts
}

/// The disparity of the point where the view ray of left pixel (u, v) meets the circle's plane.
fn predicted_disparity(cam: &RectifiedCamera, c: &Circle3, u: f64, v: f64) -> Option<f64> {
    let ray = cam.back_project(u, v, 1.0);
    let den = ray.dot(&c.normal);
    if den.abs() < 1e-9 {
        return None;
    }
    let z = c.centre.dot(&c.normal) / den;
    (z > 0.0).then(|| cam.disparity_from_depth(z))
}

/// The arc of the circle the left mask covers: (start, end) angles going the positive way,
/// gaps up to `max_gap` bridged; `None` when the mask covers none or all of it. A point of the
/// circle is on the mask when its pixel, or one `half_width_px` either side across the
/// projected curve, is.
fn arc_on_mask(circle: &Circle3, cam: &RectifiedCamera, mask: &Mat, half_width_px: f64, max_gap: f64) -> Result<Option<(f64, f64)>, PerceptionError> {
    use std::f64::consts::TAU;
    const STEPS: usize = 1440;
    let (w, h) = (mask.cols(), mask.rows());
    let mut on = vec![false; STEPS];
    let dt = TAU / STEPS as f64;
    for (k, o) in on.iter_mut().enumerate() {
        let t = dt * k as f64;
        let (u, v) = cam.project_left(&circle.at(t));
        let (u1, v1) = cam.project_left(&circle.at(t + dt));
        let len = (u1 - u).hypot(v1 - v).max(1e-9);
        let (nx, ny) = (-(v1 - v) / len, (u1 - u) / len);
        for s in [0.0, -half_width_px, half_width_px] {
            let (x, y) = ((u + s * nx).round() as i32, (v + s * ny).round() as i32);
            if x >= 0 && y >= 0 && x < w && y < h && *mask.at_2d::<u8>(y, x).stage("needle arc")? > 0 {
                *o = true;
                break;
            }
        }
    }
    if on.iter().all(|o| *o) || !on.iter().any(|o| *o) {
        return Ok(None);
    }
    // bridge short gaps, then the longest circular run of `on`
    let gap_steps = (max_gap / TAU * STEPS as f64).round() as usize;
    // start in the middle of the longest stretch off the mask: no run wraps past it
    let start = {
        let first_on = on.iter().position(|o| *o).unwrap_or(0);
        let (mut best, mut cur) = ((0usize, 0usize), (0usize, 0usize)); // (first step, length)
        for i in 1..=STEPS {
            let k = (first_on + i) % STEPS;
            if on[k] {
                if cur.1 > best.1 {
                    best = cur;
                }
                cur = (0, 0);
            } else {
                if cur.1 == 0 {
                    cur.0 = k;
                }
                cur.1 += 1;
            }
        }
        (best.0 + best.1 / 2) % STEPS
    };
    let mut best: Option<(usize, usize)> = None; // (first step, length) of the longest run
    let (mut run_start, mut run_len, mut off) = (None::<usize>, 0usize, 0usize);
    for i in 0..=STEPS {
        let k = (start + i) % STEPS;
        if i < STEPS && on[k] {
            if run_start.is_none() {
                run_start = Some(i);
            }
            run_len = i + 1 - run_start.unwrap_or(i);
            off = 0;
        } else {
            off += 1;
            if off > gap_steps || i == STEPS {
                if let Some(s) = run_start
                    && best.is_none_or(|b| run_len > b.1)
                {
                    best = Some((s, run_len));
                }
                run_start = None;
                run_len = 0;
            }
        }
    }
    Ok(best.map(|(s, len)| {
        let a = TAU * ((start + s) % STEPS) as f64 / STEPS as f64;
        (a, a + TAU * (len.max(1) - 1) as f64 / STEPS as f64)
    }))
}

/// Locates the needle in a rectified pair (BGR) near the thread estimate's needle end.
pub fn locate_needle(left: &Mat, right: &Mat, thread: &ThreadEstimate, cfg: &NeedleConfig, ignore: Option<&IgnoreMasks>) -> Result<NeedleEstimate, NeedleError> {
    let end = thread.samples.first().map(|s| s.position).ok_or_else(|| NeedleError::NotFound { reason: "the thread estimate has no samples".into() })?;
    locate_near(left, right, &thread.camera, thread.unit_to_m, &end, cfg, ignore)
}

/// Locates the needle in a rectified pair (BGR) near `thread_end`, the thread's needle end
/// (left camera frame, calibration units), not in the pixels `ignore` marks.
pub fn locate_near(left: &Mat, right: &Mat, cam: &RectifiedCamera, unit_to_m: Option<f64>, thread_end: &Vector3<f64>, cfg: &NeedleConfig, ignore: Option<&IgnoreMasks>) -> Result<NeedleEstimate, NeedleError> {
    let t0 = Instant::now();
    let bad = |field: &'static str, reason: &str| Err(NeedleError::Config { field, reason: reason.into() });
    if !(cfg.max_wire_width_m > 0.0 && cfg.max_extent_m > 0.0 && cfg.max_end_distance_m > 0.0 && cfg.depth_window_m > 0.0) {
        return bad("max_wire_width_m", "the lengths max_wire_width_m, max_extent_m, max_end_distance_m and depth_window_m must be positive");
    }
    if cfg.min_radius_m.is_nan() || cfg.max_radius_m.is_nan() || cfg.min_radius_m >= cfg.max_radius_m {
        return bad("min_radius_m", "needs min_radius_m < max_radius_m");
    }
    let unit = unit_to_m.filter(|u| u.is_finite() && *u > 0.0).unwrap_or(1.0);
    let end = *thread_end;
    if end.z.is_nan() || end.z <= 0.0 {
        return Err(NeedleError::NotFound { reason: format!("the thread's needle end is not in front of the camera (z = {})", end.z) });
    }
    // image px per metre at the thread end's depth
    let px_per_m = cam.fx / (end.z * unit);
    let target_l = cam.project_left(&end);
    let target_r = cam.project_right(&end);
    let max_wire_px = cfg.max_wire_width_m * px_per_m;
    let (mut mask_l, weight_l) = candidate_mask(left, cfg, max_wire_px)?;
    let (mut mask_r, weight_r) = candidate_mask(right, cfg, max_wire_px)?;
    if let Some(ig) = ignore {
        for (mask, drop) in [(&mut mask_l, &ig.left), (&mut mask_r, &ig.right)] {
            if drop.rows() != mask.rows() || drop.cols() != mask.cols() {
                return Err(NeedleError::IgnoreMaskSize { w: mask.cols(), h: mask.rows(), mw: drop.cols(), mh: drop.rows() });
            }
            let mut kept = Mat::default();
            core::subtract(&*mask, drop, &mut kept, &core::no_array(), -1).stage("needle ignore mask")?;
            *mask = kept;
        }
    }
    let (left_mask, width_px) = choose_component(&mask_l, target_l, px_per_m, cfg, "left", ignore.is_some())?.map_err(|reason| NeedleError::NotFound { reason })?;
    let (right_mask, _) = choose_component(&mask_r, target_r, px_per_m, cfg, "right", ignore.is_some())?.map_err(|reason| NeedleError::NotFound { reason })?;
    // runs of each row
    let mut rr = RowRuns { left: Vec::with_capacity(left.rows() as usize), right: Vec::with_capacity(left.rows() as usize) };
    for y in 0..left.rows() {
        rr.left.push(runs(&left_mask, &weight_l, y)?);
        rr.right.push(runs(&right_mask, &weight_r, y)?);
    }
    let z_near = (end.z - cfg.depth_window_m / unit).max(end.z * 0.2);
    let z_far = end.z + cfg.depth_window_m / unit;
    let d_range = (cam.disparity_from_depth(z_far), cam.disparity_from_depth(z_near));
    let max_run = (3.0 * width_px).ceil().max(4.0) as i32;
    let floor = 0.5 * cam.depth_per_disparity(end.z);
    let first = match_rows(&rr, cam, d_range, max_run, None);
    if first.len() < cfg.min_points {
        return Err(NeedleError::TooFewPoints { found: first.len(), need: cfg.min_points });
    }
    let fit = fit_circle_robust(&first, 3.0, floor, 5)?;
    let points = match_rows(&rr, cam, d_range, max_run, Some(&fit.circle));
    let fit = if points.len() >= cfg.min_points { fit_circle_robust(&points, 3.0, floor, 5)? } else { fit };
    let points = if points.len() >= cfg.min_points { points } else { first };
    let kept: Vec<Vector3<f64>> = points.iter().zip(&fit.inliers).filter(|(_, k)| **k).map(|(p, _)| *p).collect();
    if kept.len() < cfg.min_points {
        return Err(NeedleError::TooFewPoints { found: kept.len(), need: cfg.min_points });
    }
    let c = fit.circle;
    let r_m = c.radius * unit;
    if !(r_m >= cfg.min_radius_m && r_m <= cfg.max_radius_m) {
        return Err(NeedleError::DegenerateFit { reason: format!("radius {:.1} mm is outside {:.1}–{:.1} mm", r_m * 1e3, cfg.min_radius_m * 1e3, cfg.max_radius_m * 1e3) });
    }
    if fit.rms > 0.2 * c.radius {
        return Err(NeedleError::DegenerateFit { reason: format!("the points lie {:.2} mm (RMS) from the circle of radius {:.1} mm", fit.rms * unit * 1e3, r_m * 1e3) });
    }
    // the arc's ends from the mask, less the wire's cap
    let (a, b) = match arc_on_mask(&c, cam, &left_mask, 0.5 * width_px + 1.0, 10f64.to_radians())? {
        Some(ab) => ab,
        // seen edge-on the whole circle projects onto the needle's line: the arc the matched
        // points cover in 3D
        None if c.normal.dot(&c.centre.normalize()).abs() < EDGE_ON_COS => {
            let (start, sweep) = crate::circle_fit::arc_extent(&kept.iter().map(|p| c.angle_of(p)).collect::<Vec<_>>()).ok_or_else(|| NeedleError::DegenerateFit { reason: "no points on the circle".into() })?;
            (start, start + sweep)
        }
        None => return Err(NeedleError::DegenerateFit { reason: "the fitted circle does not follow the needle's pixels (or follows all of it: a ring, not a needle)".into() }),
    };
    // the mask reaches half the wire's width past each end (its round cap), in the image
    let px_per_rad = |t: f64| {
        let ((u0, v0), (u1, v1)) = (cam.project_left(&c.at(t - 1e-3)), cam.project_left(&c.at(t + 1e-3)));
        (u1 - u0).hypot(v1 - v0) / 2e-3
    };
    let cap = |t: f64| (0.5 * width_px / px_per_rad(t).max(1e-9)).min(0.25 * (b - a));
    let (a, b) = (a + cap(a), b - cap(b));
    let dist_px = |t: f64| {
        let (u, v) = cam.project_left(&c.at(t));
        (u - target_l.0).hypot(v - target_l.1)
    };
    let (swage_t, flip) = if dist_px(a) <= dist_px(b) { (a, false) } else { (b, true) };
    let sweep = b - a;
    let circle = c.rebased(swage_t, flip);
    let circle_m = Circle3 { centre: circle.centre * unit, radius: circle.radius * unit, ..circle };
    let swage_m = circle_m.at(0.0);
    let tip_m = circle_m.at(sweep);
    Ok(NeedleEstimate {
        swage_m,
        tip_m,
        centre_m: circle_m.centre,
        radius_m: circle_m.radius,
        normal: circle_m.normal,
        circle: circle_m,
        sweep_rad: sweep,
        points_m: kept.iter().map(|p| p * unit).collect(),
        outliers: points.len() - kept.len(),
        rms_m: fit.rms * unit,
        wire_width_m: width_px / px_per_m,
        thread_end_distance_m: (swage_m - end * unit).norm(),
        left_mask,
        right_mask,
        thread_end_px: target_l,
        camera: *cam,
        unit_to_m: unit,
        time_ms: t0.elapsed().as_secs_f64() * 1e3,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use nalgebra::Unit;
    use opencv::core::Vector as CvVector;

    /// The simulator's dVRK-like camera (metres).
    pub(crate) fn camera() -> RectifiedCamera {
        RectifiedCamera { fx: 883.0, fy: 883.0, cx: 320.0, cy: 240.0, cx_right: 320.0, baseline: 0.005909, width: 640, height: 480 }
    }

    /// A pink tissue-coloured pair (BGR; saturation ≈ 140).
    fn tissue() -> (Mat, Mat) {
        let m = Mat::new_rows_cols_with_default(480, 640, core::CV_8UC3, Scalar::new(120.0, 90.0, 200.0, 0.0)).unwrap();
        (m.clone(), m)
    }

    /// Draws a 3D polyline into both views (anti-aliased, sub-pixel).
    fn draw(pair: &mut (Mat, Mat), cam: &RectifiedCamera, pts: &[Vector3<f64>], colour: Scalar, thickness: i32) {
        for (img, right) in [(&mut pair.0, false), (&mut pair.1, true)] {
            let line: CvVector<Point> = pts
                .iter()
                .map(|p| {
                    let (u, v) = if right { cam.project_right(p) } else { cam.project_left(p) };
                    Point::new((u * 16.0).round() as i32, (v * 16.0).round() as i32)
                })
                .collect();
            let lines: CvVector<CvVector<Point>> = std::iter::once(line).collect();
            imgproc::polylines(img, &lines, false, colour, thickness, imgproc::LINE_AA, 4).unwrap();
        }
    }

    const GREY: (f64, f64, f64) = (150.0, 146.0, 140.0);
    const BLUE: (f64, f64, f64) = (200.0, 60.0, 20.0);

    fn scalar(c: (f64, f64, f64)) -> Scalar {
        Scalar::new(c.0, c.1, c.2, 0.0)
    }

    /// A half-circle needle of radius 11.5 mm tilted 35° from facing the camera, with a thread
    /// leaving its swage; returns the pair, the true circle (angle 0 at the swage) and the
    /// thread's needle end.
    pub(crate) fn needle_scene() -> ((Mat, Mat), Circle3, Vector3<f64>) {
        let cam = camera();
        let rot = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 0.4, 0.0)), 35f64.to_radians());
        let (u, v) = (rot * Vector3::new(0.3f64.cos(), 0.3f64.sin(), 0.0), rot * Vector3::new(-(0.3f64.sin()), 0.3f64.cos(), 0.0));
        let truth = Circle3 { centre: Vector3::new(0.004, 0.008, 0.15), radius: 0.0115, normal: u.cross(&v), u, v };
        let mut pair = tissue();
        let arc: Vec<Vector3<f64>> = (0..=64).map(|k| truth.at(std::f64::consts::PI * k as f64 / 64.0)).collect();
        draw(&mut pair, &cam, &arc, scalar(GREY), 4);
        // the thread from the swage, away from the needle
        let swage = truth.at(0.0);
        let thread: Vec<Vector3<f64>> = (0..40).map(|k| swage + Vector3::new(0.0006 * k as f64, 0.0008 * k as f64, 0.0001 * k as f64)).collect();
        draw(&mut pair, &cam, &thread, scalar(BLUE), 2);
        (pair, truth, swage + Vector3::new(0.0008, 0.0006, 0.002))
    }

    #[test]
    fn a_rendered_arc_gives_its_circle_and_ends() {
        let cam = camera();
        let ((l, r), truth, end) = needle_scene();
        let est = locate_near(&l, &r, &cam, Some(1.0), &end, &NeedleConfig::default(), None).unwrap();
        let mm = |v: Vector3<f64>| v.norm() * 1e3;
        eprintln!(
            "centre {:.3} mm, radius {:.3} mm, swage {:.3} mm, tip {:.3} mm off; normal · truth {:.4}; {} points, {} outliers, rms {:.3} mm, sweep {:.1}°",
            mm(est.centre_m - truth.centre),
            (est.radius_m - truth.radius) * 1e3,
            mm(est.swage_m - truth.at(0.0)),
            mm(est.tip_m - truth.at(std::f64::consts::PI)),
            est.normal.dot(&truth.normal),
            est.points_m.len(),
            est.outliers,
            est.rms_m * 1e3,
            est.sweep_rad.to_degrees()
        );
        // the thread is drawn over the wire's end at the swage here: the arc ends short of it
        eprintln!("along the arc: swage {:.3} mm, tip {:.3} mm short of the truth", est.circle.angle_of(&truth.at(0.0)) * est.radius_m * 1e3, (est.circle.angle_of(&truth.at(std::f64::consts::PI)).rem_euclid(std::f64::consts::TAU) - est.sweep_rad) * est.radius_m * 1e3);
        assert!(mm(est.centre_m - truth.centre) < 0.5);
        assert!((est.radius_m - truth.radius).abs() < 0.03 * truth.radius);
        assert!(mm(est.swage_m - truth.at(0.0)) < 1.2);
        assert!(mm(est.tip_m - truth.at(std::f64::consts::PI)) < 1.0);
        assert!(est.normal.dot(&truth.normal) > 0.99, "the swage → tip direction sets the normal's sign");
        assert!((est.sweep_rad - std::f64::consts::PI).abs() < 0.1);
        // the pose at the swage: x from the centre, z the normal
        let pose = est.swage_pose();
        assert!((pose.translation.vector - est.swage_m).norm() < 1e-12);
        assert!((pose.rotation * Vector3::z() - est.normal).norm() < 1e-9);
    }

    #[test]
    fn tools_and_gauze_beside_the_needle_are_not_taken_for_it() {
        let cam = camera();
        let ((mut l, mut r), truth, end) = needle_scene();
        let mut pair = (l.clone(), r.clone());
        // a straight light-grey jaw right at the swage, a white gauze pad by the tip
        let swage = truth.at(0.0);
        let jaw: Vec<Vector3<f64>> = (0..2).map(|k| swage + Vector3::new(0.004, -0.002 + 0.012 * k as f64, -0.004)).collect();
        draw(&mut pair, &cam, &jaw, Scalar::new(200.0, 200.0, 200.0, 0.0), 3);
        let tip = truth.at(std::f64::consts::PI);
        let pad: Vec<Vector3<f64>> = (0..2).map(|k| tip + Vector3::new(-0.004 - 0.01 * k as f64, 0.0, -0.003)).collect();
        draw(&mut pair, &cam, &pad, Scalar::new(230.0, 232.0, 235.0, 0.0), 40);
        (l, r) = pair;
        let est = locate_near(&l, &r, &cam, Some(1.0), &end, &NeedleConfig::default(), None).unwrap();
        assert!((est.centre_m - truth.centre).norm() < 1e-3, "{:?}", est.centre_m - truth.centre);
        assert!((est.radius_m - truth.radius).abs() < 0.05 * truth.radius);
        assert!((est.swage_m - swage).norm() < 1.5e-3);
    }

    #[test]
    fn no_needle_is_a_clear_error() {
        let cam = camera();
        let mut pair = tissue();
        let p0 = Vector3::new(0.0, 0.0, 0.15);
        let thread: Vec<Vector3<f64>> = (0..40).map(|k| p0 + Vector3::new(0.0006 * k as f64, 0.0008 * k as f64, 0.0)).collect();
        draw(&mut pair, &cam, &thread, scalar(BLUE), 2);
        let err = locate_near(&pair.0, &pair.1, &cam, Some(1.0), &p0, &NeedleConfig::default(), None).unwrap_err();
        assert!(matches!(err, NeedleError::NotFound { .. }), "{err}");
        assert!(err.to_string().starts_with("needle not found: no needle-shaped component"), "{err}");
        // a straight grey rod where the needle should be: too straight
        let rod: Vec<Vector3<f64>> = (0..2).map(|k| p0 + Vector3::new(0.001 + 0.015 * k as f64, 0.0, 0.0)).collect();
        draw(&mut pair, &cam, &rod, scalar(GREY), 4);
        let err = locate_near(&pair.0, &pair.1, &cam, Some(1.0), &p0, &NeedleConfig::default(), None).unwrap_err();
        assert!(err.to_string().contains("1 too straight"), "{err}");
    }

    fn blank_masks() -> IgnoreMasks {
        let m = Mat::new_rows_cols_with_default(480, 640, core::CV_8UC1, Scalar::all(0.0)).unwrap();
        IgnoreMasks { left: m.clone(), right: m }
    }

    #[test]
    fn pixels_to_ignore_hide_a_bent_decoy_nearer_than_the_needle() {
        let cam = camera();
        let ((l, r), truth, end) = needle_scene();
        let mut pair = (l, r);
        // a bent grey streak (a tool's rounded highlight) 2 mm from the thread's end, nearer
        // than the needle's wire
        let decoy: Vec<Vector3<f64>> = (0..=16).map(|k| end + Vector3::new(-0.002 - 0.006 * (k as f64 / 16.0 * 1.5).sin(), -0.006 * k as f64 / 16.0, 0.0)).collect();
        draw(&mut pair, &cam, &decoy, scalar(GREY), 4);
        let wrong = locate_near(&pair.0, &pair.1, &cam, Some(1.0), &end, &NeedleConfig::default(), None);
        assert!(wrong.as_ref().map_or(true, |e| (e.centre_m - truth.centre).norm() > 2e-3), "the decoy is taken without the mask");
        // the decoy's pixels marked in both views: the needle is found
        let mut ignore = blank_masks();
        let mut both = (ignore.left.clone(), ignore.right.clone());
        for (m, right) in [(&mut both.0, false), (&mut both.1, true)] {
            for p in &decoy {
                let (u, v) = if right { cam.project_right(p) } else { cam.project_left(p) };
                imgproc::circle(m, Point::new(u.round() as i32, v.round() as i32), 6, Scalar::all(255.0), imgproc::FILLED, imgproc::LINE_8, 0).unwrap();
            }
        }
        (ignore.left, ignore.right) = both;
        let est = locate_near(&pair.0, &pair.1, &cam, Some(1.0), &end, &NeedleConfig::default(), Some(&ignore)).unwrap();
        assert!((est.centre_m - truth.centre).norm() < 1e-3, "{:?}", est.centre_m - truth.centre);
        // a mask of another size is an error, not a panic
        let small = IgnoreMasks { left: Mat::new_rows_cols_with_default(10, 10, core::CV_8UC1, Scalar::all(0.0)).unwrap(), right: ignore.right.clone() };
        assert!(matches!(locate_near(&pair.0, &pair.1, &cam, Some(1.0), &end, &NeedleConfig::default(), Some(&small)), Err(NeedleError::IgnoreMaskSize { mw: 10, mh: 10, .. })));
    }

    #[test]
    fn a_needle_seen_edge_on_is_located_once_the_tools_are_masked() {
        // a half circle hanging in a plane that contains the view ray: a straight line in
        // both images, its depth changing along it (the needle under the holder, edge-on)
        let cam = camera();
        let c = Vector3::new(0.002, 0.0, 0.12);
        let (u, v) = (Vector3::new(0.0, -1.0, 0.0), (c.normalize() - Vector3::new(0.0, -1.0, 0.0) * c.normalize().dot(&Vector3::new(0.0, -1.0, 0.0))).normalize());
        let truth = Circle3 { centre: c, radius: 0.0115, normal: u.cross(&v), u, v };
        let mut pair = tissue();
        let arc: Vec<Vector3<f64>> = (0..=64).map(|k| truth.at(std::f64::consts::PI * k as f64 / 64.0)).collect();
        draw(&mut pair, &cam, &arc, scalar(GREY), 4);
        let end = truth.at(0.0) + Vector3::new(0.0, -0.001, 0.0);
        let err = locate_near(&pair.0, &pair.1, &cam, Some(1.0), &end, &NeedleConfig::default(), None).unwrap_err();
        assert!(err.to_string().contains("too straight"), "{err}");
        let est = locate_near(&pair.0, &pair.1, &cam, Some(1.0), &end, &NeedleConfig::default(), Some(&blank_masks())).unwrap();
        assert!((est.centre_m - truth.centre).norm() < 1.5e-3, "{:?}", est.centre_m - truth.centre);
        assert!((est.radius_m - truth.radius).abs() < 0.1 * truth.radius, "{}", est.radius_m);
        assert!((est.swage_m - truth.at(0.0)).norm() < 2e-3, "swage {:?}", est.swage_m - truth.at(0.0));
        assert!(est.sweep_rad > 0.8 * std::f64::consts::PI, "{}", est.sweep_rad);
    }

    #[test]
    fn two_runs_on_a_row_pair_in_their_order() {
        // a row with two wire runs in each view whose pairs are ambiguous (the second left run
        // fits both right ones, the first right run both left ones): the order tells them apart
        let run = |x0: i32, x1: i32| Run { x0, x1, c: 0.5 * (x0 + x1) as f64 };
        let rr = RowRuns { left: vec![vec![run(300, 303), run(312, 315)]], right: vec![vec![run(262, 265), run(268, 271)]] };
        let pts = match_rows(&rr, &camera(), (35.0, 55.0), 8, None);
        assert_eq!(pts.len(), 2);
        let d: Vec<f64> = pts.iter().map(|p| camera().disparity_from_depth(p.z)).collect();
        assert!((d[0] - 38.0).abs() < 1e-9 && (d[1] - 44.0).abs() < 1e-9, "{d:?}");
        // three on the left, two on the right: no order to trust
        let rr = RowRuns { left: vec![vec![run(300, 303), run(306, 308), run(312, 315)]], right: vec![vec![run(262, 265), run(268, 271)]] };
        assert!(match_rows(&rr, &camera(), (35.0, 55.0), 8, None).is_empty());
    }

    #[test]
    fn a_bad_configuration_is_refused() {
        let ((l, r), _, end) = needle_scene();
        let cfg = NeedleConfig { min_radius_m: 0.05, ..Default::default() };
        assert!(matches!(locate_near(&l, &r, &camera(), Some(1.0), &end, &cfg, None), Err(NeedleError::Config { .. })));
    }
}
