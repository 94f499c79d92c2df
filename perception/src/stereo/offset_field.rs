//! The views' residual vertical offset as a smooth field over the image, measured on the
//! thread where its shape pins it down (docs/perception.md, The real pairs are not quite
//! rectified).
//!
//! A 3D point seen at (u, v) in the left view is at (u − d, v − δ) in the right one; row
//! matching assumes δ = 0. On a straight stretch d and δ cannot be told apart (moving the
//! right strand along its own direction changes nothing), but where the thread changes
//! direction within a window of path (a bend, a flat top or bottom, a hook at an end: it
//! turns by ≥ [`MIN_TURN_DEG`] within ±[`HALF_WINDOW_PX`]) they can: the window's left
//! centre-line points, moved by (−d(s), −δ) with d(s) = d₀ + d₁·(s − s₀) linear along the
//! path, must land on the right view's centre line. Each point contributes its distance to
//! the right centre line along the image axis nearer the thread's normal (rows where it is
//! steep, columns where it is shallow; the right centre line from a local line fit of its
//! row or column centroids), times the normal's share of that axis, so every residual is a
//! normal distance in pixels. (d₀, d₁, δ) are fitted by Gauss–Newton with Huber weights; a
//! window is a measurement of δ where the fit's covariance says δ is determined
//! (σ ≤ [`MAX_WINDOW_SIGMA_PX`]). At a path end with a tip disparity (`tips.rs`) that
//! disparity is a prior on d₀.
//!
//! The field δ(u, v) = a + b·(u − u₀) + c·(v − v₀) is fitted to the measurements by weighted
//! least squares with the worst outlier rejected while it lies more than
//! [`REJECT_SIGMAS`] spreads off, falling back to a + c·v, a + b·u or a constant when the
//! measurements are too few or too close together in u or v to carry a gradient. Its σ is the
//! measurements' spread about it (never below their own σ), and it is held within the
//! measured values' range (± that σ), so it does not run off where nothing was measured.

use super::keypoints::{ColumnProfiles, Keypoint2};
use crate::calibration::RectifiedCamera;

/// Half-window (pixels of path) of one measurement.
const HALF_WINDOW_PX: f64 = 20.0;
/// Spacing (pixels of path) of the windows' centres.
const STEP_PX: f64 = 10.0;
/// A window whose δ comes out larger than this (pixels) is not a residual offset.
const MAX_OFFSET_PX: f64 = 3.0;
/// Path length (pixels) of the stretches whose directions say how much a window turns.
const TURN_STRETCH_PX: f64 = 6.0;
/// Least turn (degrees) of the thread within a window for a measurement: on a straight
/// stretch d and δ are one unknown.
const MIN_TURN_DEG: f64 = 30.0;
/// A gradient of the field needs the measurements to spread over at least this (pixels).
const MIN_EXTENT_PX: f64 = 80.0;
/// A measurement is rejected while its residual is more than this many spreads.
const REJECT_SIGMAS: f64 = 3.0;
/// Floor (pixels) of the spread used for rejection.
const MIN_REJECT_SPREAD_PX: f64 = 0.1;
/// Floor (pixels) of the field's σ.
const MIN_FIELD_SIGMA_PX: f64 = 0.05;

/// One direct measurement of the vertical offset over a window of the thread.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct OffsetMeasurement {
    /// The window's centre (left image pixels).
    pub u_px: f64,
    pub v_px: f64,
    /// δ = v_left − v_right there (pixels).
    pub offset_px: f64,
    /// Its standard deviation from the fit's covariance (pixels).
    pub sigma_px: f64,
    /// The disparity fitted with it at the centre (pixels).
    pub disparity_px: f64,
}

/// Which terms of the affine field the measurements carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FieldTerms {
    Constant,
    /// a + b·u
    AlongU,
    /// a + c·v
    AlongV,
    /// a + b·u + c·v
    Affine,
}

impl FieldTerms {
    fn uses(self) -> (bool, bool) {
        match self {
            Self::Constant => (false, false),
            Self::AlongU => (true, false),
            Self::AlongV => (false, true),
            Self::Affine => (true, true),
        }
    }
}

/// The vertical offset between the views over the image, δ(u, v) = v_left − v_right (pixels).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OffsetField {
    pub terms: FieldTerms,
    /// δ at (u0_px, v0_px).
    pub offset_px: f64,
    /// ∂δ/∂u and ∂δ/∂v (pixels per pixel).
    pub grad_u: f64,
    pub grad_v: f64,
    pub u0_px: f64,
    pub v0_px: f64,
    /// The field's σ (pixels): the measurements' spread about it.
    pub sigma_px: f64,
    /// The range the field is held in (the measured values ± σ).
    pub min_px: f64,
    pub max_px: f64,
    /// The measurements it was fitted to (the rejected ones not among them), and how many
    /// were rejected.
    pub measurements: Vec<OffsetMeasurement>,
    pub rejected: usize,
}

/// Fewest window measurements of the field for a correction.
const MIN_CORRECTION_MEASUREMENTS: usize = 2;

/// Largest spread (px) of the windows about the fitted field for a correction: a smooth
/// misalignment of the views leaves them within a few tenths of a pixel of it (the real pairs:
/// 0.10–0.25 px); windows that disagree by more measure something else (on the simulator's
/// exactly rectified frames, a hanging thread in front of another strand read up to 1.5 px with
/// a spread of 0.65 px), and moving the right view by them would bias every match.
const MAX_CORRECTION_SIGMA_PX: f64 = 0.3;

/// Largest vertical offset (px) corrected by moving the right view: more than that is a
/// wrong calibration, not a residual.
const MAX_VERTICAL_CORRECTION_PX: f64 = 3.0;

impl OffsetField {
    /// Whether the views are measurably apart, so that the right view should be moved onto the
    /// left's rows: at least two windows measure more than twice their σ and the field's, the
    /// field reaches `largest_px` (its largest |δ| along the thread) above `limit_px` and twice
    /// its σ, the windows agree with it (σ at most [`MAX_CORRECTION_SIGMA_PX`]), and it is not
    /// so large as to be a wrong calibration. A `limit_px` ≤ 0 never corrects.
    pub fn warrants_correction(&self, largest_px: f64, limit_px: f64) -> bool {
        let apart = self.measurements.iter().filter(|m| m.offset_px.abs() > 2.0 * m.sigma_px.max(self.sigma_px)).count();
        limit_px > 0.0
            && apart >= MIN_CORRECTION_MEASUREMENTS
            && largest_px > limit_px.max(2.0 * self.sigma_px)
            && self.sigma_px <= MAX_CORRECTION_SIGMA_PX
            && largest_px <= MAX_VERTICAL_CORRECTION_PX
    }

    /// δ at left pixel (u, v).
    pub fn at(&self, u: f64, v: f64) -> f64 {
        (self.offset_px + self.grad_u * (u - self.u0_px) + self.grad_v * (v - self.v0_px)).clamp(self.min_px, self.max_px)
    }

    /// A constant field (tests, and callers who know the offset).
    pub fn constant(offset_px: f64, sigma_px: f64) -> Self {
        Self { terms: FieldTerms::Constant, offset_px, grad_u: 0.0, grad_v: 0.0, u0_px: 0.0, v0_px: 0.0, sigma_px, min_px: offset_px, max_px: offset_px, measurements: Vec::new(), rejected: 0 }
    }
}

/// Fewest residuals in a window.
const MIN_POINTS: usize = 16;
/// Largest σ (pixels) of a window's δ for it to count as a measurement.
const MAX_WINDOW_SIGMA_PX: f64 = 0.15;
/// Floor (pixels) of a residual's σ in the window fit: the centroids' own noise.
const RESIDUAL_SIGMA_FLOOR_PX: f64 = 0.05;
/// Huber threshold (pixels of normal distance) of the window fit.
const HUBER_PX: f64 = 0.2;
/// Gauss–Newton iterations of a window fit.
const ITERATIONS: usize = 10;
/// Largest change of d₀ or δ in one iteration (pixels).
const MAX_STEP_PX: f64 = 0.5;
/// How far (pixels) a right centroid is looked for from where the model puts it.
const SEARCH_PX: f64 = 2.0;
/// Rows (or columns) each side of a fractional position in the local line fit of the right
/// centre line.
const LOCAL_FIT_HALF_PX: i32 = 3;
/// A lookup is refused where a second strand lies within this (pixels) beyond the search.
const CROWDED_PX: f64 = 3.0;
/// Windows closer than this (pixels of path) to an end of the path are measured only with
/// a tip disparity there: an end that one view sees a little longer than the other pulls δ.
const END_MARGIN_PX: f64 = 10.0;
/// Least share of a window's points that must find the right centre line.
const MIN_FOUND_SHARE: f64 = 0.8;
/// σ (pixels) of the Gaussian weights of that fit.
const LOCAL_FIT_SIGMA_PX: f64 = 1.5;

/// The right view's profiles the window fits need: the thread's height per column and its
/// position per row ([`ColumnProfiles::of`] of the segmentation and of its transpose).
pub struct RightProfiles<'a> {
    pub columns: &'a ColumnProfiles,
    pub rows: &'a ColumnProfiles,
}

/// The right centre line at fractional position y along one image axis and its slope there,
/// from a Gaussian-weighted line fit of the profile's centroids within ±[`LOCAL_FIT_HALF_PX`].
/// A line fit rather than an interpolation between the two nearest centroids: that averages
/// two centroids' noise at half-pixel positions and one at whole ones, and so pulls every
/// window's δ towards half a pixel.
fn local_line(prof: &ColumnProfiles, y: f64, x: f64) -> Option<(f64, f64)> {
    let y0 = y.round() as i32;
    let (mut sw, mut st, mut sx, mut stt, mut stx) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut n = 0;
    for r in y0 - LOCAL_FIT_HALF_PX..=y0 + LOCAL_FIT_HALF_PX {
        let t = r as f64 - y;
        // the thread leans at most 1 px per px along the axis it is matched on
        let Some(c) = prof.near(r, x, SEARCH_PX + t.abs()) else { continue };
        // another strand close by (a hairpin, a crossing): which one is meant is not clear
        if prof.count_near(r, x, SEARCH_PX + t.abs() + CROWDED_PX) > 1 {
            return None;
        }
        let w = (-0.5 * (t / LOCAL_FIT_SIGMA_PX).powi(2)).exp();
        sw += w;
        st += w * t;
        sx += w * c;
        stt += w * t * t;
        stx += w * t * c;
        n += 1;
    }
    let det = sw * stt - st * st;
    if n < 4 || det <= 1e-9 {
        return None;
    }
    let slope = (sw * stx - st * sx) / det;
    Some(((sx - slope * st) / sw, slope))
}

/// One window's points: left centre-line point, path offset from the centre, |sin| of the
/// angle to the rows.
struct WindowPoint {
    u: f64,
    v: f64,
    ds: f64,
    sine: f64,
}

/// The normal-distance residual of one point under (d₀, d₁, δ) and its gradient, or `None`
/// where the right view has no centre line near where the model puts it.
fn residual(p: &WindowPoint, right: &RightProfiles, x: &[f64; 3]) -> Option<(f64, [f64; 3])> {
    let d = x[0] + x[1] * p.ds;
    let (ur, vr) = (p.u - d, p.v - x[2]);
    let cosine = (1.0 - p.sine * p.sine).max(0.0).sqrt();
    if p.sine >= cosine {
        // r = (u − d − x_R(v − δ))·sin θ
        let (xr, slope) = local_line(right.rows, vr, ur)?;
        Some(((ur - xr) * p.sine, [-p.sine, -p.sine * p.ds, slope * p.sine]))
    } else {
        // r = (v − δ − v_R(u − d))·cos θ
        let (yr, slope) = local_line(right.columns, ur, vr)?;
        Some(((vr - yr) * cosine, [slope * cosine, slope * cosine * p.ds, -cosine]))
    }
}

/// Fit (d₀, d₁, δ) over one window; `prior`: a disparity measurement (d, σ) of d₀. Returns
/// (d₀, δ, σ_δ, how many points found the right centre line).
fn fit_window(pts: &[WindowPoint], right: &RightProfiles, start: [f64; 3], prior: Option<(f64, f64)>) -> Option<(f64, f64, f64, usize)> {
    let mut x = start;
    let mut last: Option<(nalgebra::Matrix3<f64>, f64, usize)> = None;
    for _ in 0..ITERATIONS {
        let mut h = nalgebra::Matrix3::<f64>::zeros();
        let mut g = nalgebra::Vector3::<f64>::zeros();
        let (mut ss, mut n) = (0.0, 0usize);
        for p in pts {
            let Some((r, jac)) = residual(p, right, &x) else { continue };
            let j = nalgebra::Vector3::from(jac);
            let w = if r.abs() <= HUBER_PX { 1.0 } else { HUBER_PX / r.abs() };
            h += w * j * j.transpose();
            g += w * r * j;
            ss += w * r * r;
            n += 1;
        }
        if let Some((d, s)) = prior {
            let w = (RESIDUAL_SIGMA_FLOOR_PX / s.max(1e-3)).powi(2);
            h[(0, 0)] += w;
            g[0] += w * (x[0] - d);
        }
        if n < MIN_POINTS {
            return None;
        }
        // a little damping keeps d₁ finite on short windows
        let mut hd = h;
        hd[(1, 1)] += 1.0;
        let step = hd.try_inverse()? * g;
        x[0] -= step[0].clamp(-MAX_STEP_PX, MAX_STEP_PX);
        x[1] -= step[1].clamp(-0.05, 0.05);
        x[2] -= step[2].clamp(-MAX_STEP_PX, MAX_STEP_PX);
        last = Some((h, ss, n));
    }
    let (h, ss, n) = last?;
    let s2 = (ss / (n as f64 - 3.0).max(1.0)).max(RESIDUAL_SIGMA_FLOOR_PX.powi(2));
    let cov = h.try_inverse()? * s2;
    let sigma = cov[(2, 2)].max(0.0).sqrt();
    (x[2].abs() <= MAX_OFFSET_PX && sigma.is_finite()).then_some((x[0], x[2], sigma, n))
}

/// The largest angle (degrees) between the directions of the window's stretches of
/// [`TURN_STRETCH_PX`] of path: how much the thread turns in it.
fn turn_deg(window: &[Keypoint2]) -> f64 {
    let mut dirs: Vec<(f64, f64)> = Vec::new();
    let mut i = 0;
    while i < window.len() {
        let j = window.partition_point(|k| k.path_pos < window[i].path_pos + TURN_STRETCH_PX).min(window.len() - 1);
        if j <= i {
            break;
        }
        let (du, dv) = (window[j].u - window[i].u, window[j].v - window[i].v);
        let n = du.hypot(dv);
        if n > 1.0 {
            dirs.push((du / n, dv / n));
        }
        i = j;
    }
    let mut worst = 1.0f64;
    for a in &dirs {
        for b in &dirs {
            worst = worst.min(a.0 * b.0 + a.1 * b.1);
        }
    }
    worst.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Direct measurements of δ along the thread: windows of ±[`HALF_WINDOW_PX`] of path every
/// [`STEP_PX`] (and one at each end) in which the thread turns by ≥ [`MIN_TURN_DEG`], fitted
/// where the shape determines δ (σ ≤ [`MAX_WINDOW_SIGMA_PX`]). `depths`: the keypoints'
/// depths (the reliability regions' z), a start for d.
pub fn measure_offsets(kps: &[Keypoint2], depths: &[f64], right: &RightProfiles, cam: &RectifiedCamera) -> Vec<OffsetMeasurement> {
    let (Some(first), Some(last)) = (kps.first(), kps.last()) else { return Vec::new() };
    let (s_first, s_last) = (first.path_pos, last.path_pos);
    if s_last - s_first < 2.0 * HALF_WINDOW_PX {
        return Vec::new();
    }
    let mut centres = vec![s_first + HALF_WINDOW_PX];
    while let Some(&c) = centres.last() {
        if c + STEP_PX > s_last - HALF_WINDOW_PX {
            break;
        }
        centres.push(c + STEP_PX);
    }
    if centres.last().is_some_and(|&c| c < s_last - HALF_WINDOW_PX - 1.0) {
        centres.push(s_last - HALF_WINDOW_PX);
    }
    let mut out = Vec::new();
    for &s0 in &centres {
        let (a, b) = (kps.partition_point(|k| k.path_pos < s0 - HALF_WINDOW_PX), kps.partition_point(|k| k.path_pos <= s0 + HALF_WINDOW_PX));
        let window = &kps[a..b.max(a)];
        if window.is_empty() || window.iter().any(|k| k.bridged) || turn_deg(window) < MIN_TURN_DEG {
            continue;
        }
        let Some(ic) = (a..b).min_by(|&i, &j| (kps[i].path_pos - s0).abs().total_cmp(&(kps[j].path_pos - s0).abs())) else { continue };
        let z_at = |i: usize| depths.get(i).copied().filter(|z| z.is_finite() && *z > 0.0);
        let (Some(zc), Some(za), Some(zb)) = (z_at(ic), z_at(a), z_at(b - 1)) else { continue };
        let span = (kps[b - 1].path_pos - kps[a].path_pos).max(1.0);
        let d0 = cam.disparity_from_depth(zc);
        let d1 = (cam.disparity_from_depth(zb) - cam.disparity_from_depth(za)) / span;
        let pts: Vec<WindowPoint> = window.iter().map(|k| WindowPoint { u: k.u, v: k.v, ds: k.path_pos - kps[ic].path_pos, sine: k.row_sine }).collect();
        // a tip disparity at an end of the path, in this window
        let prior = [0, kps.len() - 1].into_iter().filter(|&i| (a..b).contains(&i) && kps[i].tip).find_map(|i| Some((kps[i].disparity? - d1 * (kps[i].path_pos - kps[ic].path_pos), kps[i].disparity_sigma)));
        let near_end = s0 - HALF_WINDOW_PX - s_first < END_MARGIN_PX || s_last - s0 - HALF_WINDOW_PX < END_MARGIN_PX;
        if near_end && prior.is_none() {
            continue;
        }
        let Some((d, delta, sigma, found)) = fit_window(&pts, right, [d0, d1, 0.0], prior) else { continue };
        if (found as f64) < MIN_FOUND_SHARE * pts.len() as f64 {
            continue;
        }
        if sigma <= MAX_WINDOW_SIGMA_PX {
            out.push(OffsetMeasurement { u_px: kps[ic].u, v_px: kps[ic].v, offset_px: delta, sigma_px: sigma, disparity_px: d });
        }
    }
    out
}

/// Weighted least squares of δ on the chosen terms; (coefficients a, b, c, residuals).
fn solve(ms: &[&OffsetMeasurement], terms: FieldTerms, u0: f64, v0: f64) -> Option<([f64; 3], Vec<f64>)> {
    let (use_u, use_v) = terms.uses();
    let cols: Vec<usize> = [Some(0), use_u.then_some(1), use_v.then_some(2)].into_iter().flatten().collect();
    let p = cols.len();
    let mut a = nalgebra::DMatrix::<f64>::zeros(p, p);
    let mut r = nalgebra::DVector::<f64>::zeros(p);
    // coordinates in hundreds of pixels, for conditioning
    let row = |m: &OffsetMeasurement| [1.0, (m.u_px - u0) / 100.0, (m.v_px - v0) / 100.0];
    for m in ms {
        let w = 1.0 / (m.sigma_px * m.sigma_px + MIN_FIELD_SIGMA_PX.powi(2));
        let x = row(m);
        for (i, &ci) in cols.iter().enumerate() {
            r[i] += w * x[ci] * m.offset_px;
            for (j, &cj) in cols.iter().enumerate() {
                a[(i, j)] += w * x[ci] * x[cj];
            }
        }
    }
    let sol = a.try_inverse()? * r;
    let mut coef = [0.0; 3];
    for (i, &ci) in cols.iter().enumerate() {
        coef[ci] = sol[i];
    }
    let res = ms.iter().map(|m| { let x = row(m); m.offset_px - (coef[0] + coef[1] * x[1] + coef[2] * x[2]) }).collect();
    Some((coef, res))
}

/// The terms the measurements can carry: a gradient along u (v) needs them spread over
/// [`MIN_EXTENT_PX`] in u (v) and one more measurement than parameters.
fn terms_for(ms: &[&OffsetMeasurement]) -> FieldTerms {
    let extent = |f: fn(&OffsetMeasurement) -> f64| {
        let (lo, hi) = ms.iter().map(|m| f(m)).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(x), h.max(x)));
        hi - lo
    };
    let (eu, ev) = (extent(|m| m.u_px), extent(|m| m.v_px));
    let n = ms.len();
    if n >= 4 && eu >= MIN_EXTENT_PX && ev >= MIN_EXTENT_PX {
        FieldTerms::Affine
    } else if n >= 3 && eu.max(ev) >= MIN_EXTENT_PX {
        if eu >= ev { FieldTerms::AlongU } else { FieldTerms::AlongV }
    } else {
        FieldTerms::Constant
    }
}

/// The field through the measurements, or `None` without any.
pub fn fit_field(measurements: &[OffsetMeasurement]) -> Option<OffsetField> {
    let mut kept: Vec<&OffsetMeasurement> = measurements.iter().collect();
    if kept.is_empty() {
        return None;
    }
    let (u0, v0) = (kept.iter().map(|m| m.u_px).sum::<f64>() / kept.len() as f64, kept.iter().map(|m| m.v_px).sum::<f64>() / kept.len() as f64);
    let mut rejected = 0;
    loop {
        let terms = terms_for(&kept);
        let p = 1 + terms.uses().0 as usize + terms.uses().1 as usize;
        let (coef, res) = solve(&kept, terms, u0, v0)?;
        let n = kept.len();
        let spread = if n > p { (res.iter().map(|r| r * r).sum::<f64>() / (n - p) as f64).sqrt() } else { 0.0 };
        let own = (kept.iter().map(|m| m.sigma_px * m.sigma_px).sum::<f64>() / n as f64).sqrt();
        let (worst, wr) = res.iter().enumerate().map(|(i, r)| (i, r.abs())).fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        // the spread of the others, so one outlier does not hide itself
        let others = if n > p + 1 { (res.iter().enumerate().filter(|(i, _)| *i != worst).map(|(_, r)| r * r).sum::<f64>() / (n - 1 - p) as f64).sqrt() } else { f64::INFINITY };
        if n > 2 && wr > REJECT_SIGMAS * others.max(own).max(MIN_REJECT_SPREAD_PX) {
            kept.remove(worst);
            rejected += 1;
            continue;
        }
        let sigma = spread.max(own).max(MIN_FIELD_SIGMA_PX);
        let (lo, hi) = kept.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), m| (l.min(m.offset_px), h.max(m.offset_px)));
        return Some(OffsetField {
            terms,
            offset_px: coef[0],
            grad_u: coef[1] / 100.0,
            grad_v: coef[2] / 100.0,
            u0_px: u0,
            v0_px: v0,
            sigma_px: sigma,
            min_px: lo - sigma,
            max_px: hi + sigma,
            measurements: kept.into_iter().copied().collect(),
            rejected,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segmentation::Segmentation;
    use opencv::core::{self, Mat, Point, Scalar, Vector};
    use opencv::prelude::*;

    fn cam() -> RectifiedCamera {
        RectifiedCamera::test_camera()
    }

    /// A constant field of `offset` through windows reading `readings` (σ 0.05 px each), its
    /// spread `sigma`.
    fn constant(offset: f64, sigma: f64, readings: &[f64]) -> OffsetField {
        let measurements = readings.iter().enumerate().map(|(k, &d)| OffsetMeasurement { u_px: 100.0 * k as f64, v_px: 200.0, offset_px: d, sigma_px: 0.05, disparity_px: 30.0 }).collect();
        OffsetField { terms: FieldTerms::Constant, offset_px: offset, grad_u: 0.0, grad_v: 0.0, u0_px: 0.0, v0_px: 0.0, sigma_px: sigma, min_px: -5.0, max_px: 5.0, measurements, rejected: 0 }
    }

    #[test]
    fn a_correction_needs_two_windows_apart_a_field_above_the_limit_and_windows_that_agree() {
        // (case, field, largest |δ| along the thread, limit, corrected)
        let cases = [
            ("views 0.8 px apart, three windows agreeing", constant(0.8, 0.1, &[0.8, 0.75, 0.85]), 0.8, 0.2, true),
            ("the limit off", constant(0.8, 0.1, &[0.8, 0.75, 0.85]), 0.8, 0.0, false),
            ("one window apart only", constant(0.8, 0.1, &[0.8, 0.05, 0.0]), 0.8, 0.2, false),
            ("below the limit", constant(0.15, 0.02, &[0.15, 0.15, 0.15]), 0.15, 0.2, false),
            ("within twice the field's σ", constant(0.5, 0.28, &[0.9, 0.7, 0.1]), 0.5, 0.2, false),
            ("windows that disagree (σ 0.65)", constant(1.5, 0.65, &[1.5, 2.9, 1.6]), 1.5, 0.2, false),
            ("a wrong calibration, not a residual", constant(3.5, 0.1, &[3.5, 3.4, 3.6]), 3.5, 0.2, false),
        ];
        for (name, field, largest, limit, want) in cases {
            assert_eq!(field.warrants_correction(largest, limit), want, "{name}");
        }
    }

    /// The profiles (columns, rows) of a thread 2 px wide drawn anti-aliased through `pts`.
    fn profiles(pts: &[(f64, f64)]) -> (ColumnProfiles, ColumnProfiles) {
        let mut img = Mat::new_rows_cols_with_default(480, 640, core::CV_8U, Scalar::all(0.0)).unwrap();
        let poly: Vector<Point> = pts.iter().map(|p| Point::new((p.0 * 16.0).round() as i32, (p.1 * 16.0).round() as i32)).collect();
        let polys: Vector<Vector<Point>> = std::iter::once(poly).collect();
        opencv::imgproc::polylines(&mut img, &polys, false, Scalar::all(200.0), 2, opencv::imgproc::LINE_AA, 4).unwrap();
        let mut weight = Mat::default();
        img.convert_to(&mut weight, core::CV_32F, 1.0, 0.0).unwrap();
        let mut mask = Mat::default();
        opencv::imgproc::threshold(&img, &mut mask, 60.0, 255.0, opencv::imgproc::THRESH_BINARY).unwrap();
        let seg = Segmentation { mask, weight };
        (ColumnProfiles::of(&seg).unwrap(), ColumnProfiles::rows_of(&seg).unwrap())
    }

    /// Keypoints as the matcher makes them along the left centre line `pts` (dense): a column
    /// centroid at every column where the thread runs within 45° of the rows, a row centroid at
    /// every row elsewhere; at depth 10.
    fn keypoints(pts: &[(f64, f64)]) -> (Vec<Keypoint2>, Vec<f64>) {
        let (cols, rows) = profiles(pts);
        let mut kps: Vec<Keypoint2> = Vec::new();
        let mut pos = 0.0;
        for i in 1..pts.len() {
            let (p, q) = (pts[i - 1], pts[i]);
            pos += (q.0 - p.0).hypot(q.1 - p.1);
            let (a, b) = (pts[i.saturating_sub(5)], pts[(i + 5).min(pts.len() - 1)]);
            let sine = (b.1 - a.1).abs() / (b.0 - a.0).hypot(b.1 - a.1);
            let kp = if sine < std::f64::consts::FRAC_1_SQRT_2 {
                // a whole column crossed between p and q
                if p.0.floor() == q.0.floor() { continue }
                let x = q.0.floor();
                cols.near(x as i32, q.1, 3.0).map(|v| (x, v))
            } else {
                if p.1.floor() == q.1.floor() { continue }
                let y = p.1.max(q.1).floor();
                rows.near(y as i32, q.0, 3.0).map(|u| (u, y))
            };
            if let Some((u, v)) = kp {
                kps.push(Keypoint2 { u, v, disparity: None, disparity_sigma: f64::INFINITY, path_pos: pos, row_sine: sine, bridged: false, tip: false, offset_sigma_px: 0.0 });
            }
        }
        let depths = vec![10.0; kps.len()];
        (kps, depths)
    }

    /// A wavy thread at depth 10 (v = 200 + 50 sin(u/30), u 40–600), the right view
    /// `field(u, v)` px higher.
    fn wave(field: impl Fn(f64, f64) -> f64) -> (Vec<Keypoint2>, Vec<f64>, ColumnProfiles, ColumnProfiles) {
        let d = cam().disparity_from_depth(10.0);
        let fine: Vec<(f64, f64)> = (0..=28000).map(|i| { let u = 40.0 + i as f64 * 0.02; (u, 200.0 + 50.0 * (u / 30.0).sin()) }).collect();
        let (cols, rows) = profiles(&fine.iter().map(|&(u, v)| (u - d, v - field(u, v))).collect::<Vec<_>>());
        let (kps, depths) = keypoints(&fine);
        (kps, depths, cols, rows)
    }

    #[test]
    fn an_affine_field_is_measured_at_the_bends() {
        let field = |u: f64, v: f64| 0.3 + 0.002 * (u - 320.0) - 0.003 * (v - 200.0);
        let (kps, depths, cols, rows) = wave(field);
        let ms = measure_offsets(&kps, &depths, &RightProfiles { columns: &cols, rows: &rows }, &cam());
        assert!(ms.len() >= 8, "{} measurements", ms.len());
        let off: Vec<(f64, f64, f64)> = ms.iter().map(|m| (m.u_px, m.v_px, m.offset_px - field(m.u_px, m.v_px))).collect();
        // a window reads one δ where the field varies across it (here by up to 0.1 px), and the
        // thread's shape in the right view is then not the left's moved: up to 0.3 px off
        let bad: Vec<_> = off.iter().filter(|o| o.2.abs() >= 0.3).collect();
        assert!(bad.is_empty(), "measurements 0.3 px or more off the field: {bad:?}");
        let f = fit_field(&ms).expect("a field");
        assert_eq!(f.terms, FieldTerms::Affine);
        for (u, v) in [(100.0, 180.0), (320.0, 220.0), (550.0, 200.0)] {
            assert!((f.at(u, v) - field(u, v)).abs() < 0.1, "at ({u},{v}): {} against {} ({f:?})", f.at(u, v), field(u, v));
        }
        assert!(f.sigma_px < 0.2, "σ {}", f.sigma_px);
    }

    #[test]
    fn no_offset_measures_zero() {
        let (kps, depths, cols, rows) = wave(|_, _| 0.0);
        let f = fit_field(&measure_offsets(&kps, &depths, &RightProfiles { columns: &cols, rows: &rows }, &cam())).expect("a field");
        // the tops and bottoms of a drawn 2-px thread read a few hundredths of a pixel apart
        let worst = kps.iter().map(|k| f.at(k.u, k.v).abs()).fold(0.0, f64::max);
        assert!(worst < 0.15, "{worst} px: {f:?}");
    }

    #[test]
    fn a_straight_thread_gives_no_measurement() {
        let d = cam().disparity_from_depth(10.0);
        let line: Vec<(f64, f64)> = (0..=4000).map(|i| { let t = i as f64 / 4000.0; (100.0 + 400.0 * t, 150.0 + 120.0 * t) }).collect();
        let (cols, rows) = profiles(&line.iter().map(|&(u, v)| (u - d, v - 0.5)).collect::<Vec<_>>());
        let (kps, depths) = keypoints(&line);
        assert!(measure_offsets(&kps, &depths, &RightProfiles { columns: &cols, rows: &rows }, &cam()).is_empty());
    }

    fn m(u: f64, v: f64, delta: f64) -> OffsetMeasurement {
        OffsetMeasurement { u_px: u, v_px: v, offset_px: delta, sigma_px: 0.05, disparity_px: 20.0 }
    }

    #[test]
    fn few_or_clustered_measurements_carry_fewer_terms_and_an_outlier_is_rejected() {
        // one: a constant, its own σ
        let f = fit_field(&[m(100.0, 100.0, 0.7)]).unwrap();
        assert_eq!(f.terms, FieldTerms::Constant);
        assert!((f.at(500.0, 400.0) - 0.7).abs() < 1e-9 && (f.sigma_px - 0.05).abs() < 1e-9);
        // spread along u only
        let f = fit_field(&[m(100.0, 100.0, 0.1), m(300.0, 110.0, 0.5), m(500.0, 105.0, 0.9)]).unwrap();
        assert_eq!(f.terms, FieldTerms::AlongU);
        assert!((f.grad_u - 0.002).abs() < 1e-4, "{f:?}");
        // held within the measured range: no run-off far from the measurements
        assert!(f.at(2000.0, 100.0) <= 0.9 + f.sigma_px + 1e-9);
        // an outlier among an affine field's measurements
        let g = |u: f64, v: f64| 0.2 + 0.001 * u - 0.002 * v;
        let mut ms: Vec<OffsetMeasurement> = [(50.0, 50.0), (300.0, 60.0), (600.0, 80.0), (100.0, 400.0), (350.0, 300.0), (580.0, 420.0)].iter().map(|&(u, v)| m(u, v, g(u, v))).collect();
        ms.push(m(320.0, 240.0, g(320.0, 240.0) + 1.5));
        let f = fit_field(&ms).unwrap();
        assert_eq!((f.terms, f.rejected), (FieldTerms::Affine, 1));
        assert!((f.at(200.0, 200.0) - g(200.0, 200.0)).abs() < 0.01);
    }
}
