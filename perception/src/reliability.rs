//! Reliability regions of keypoints (docs/method.md §1, step 4) and the reliability of a
//! sample (step 6; the samples themselves: `samples.rs`).
//!
//! Each keypoint k_i gets a region: pixel bounds ±ε_px around its left-image position and
//! depth bounds k̲_i = k_{i,z} − ε_z, k̄_i = k_{i,z} + ε_z with the paper's
//! ε_z = 1.5·|L_i(k_i) − k_{i,z}|, L_i a least-squares line fitted to the neighbouring
//! keypoints (depth against position along the thread). We floor ε_z by the propagated
//! disparity noise (κ·σ_z, σ_z = z²/(f·b)·σ_d), so a keypoint that happens to sit on its line
//! is not pinned to an exact depth, and widen it by |dz/dp|·ε_px (the depth change of the
//! thread across the pixel bound, dz/dp the slope of L_i per pixel): the pixel region of a
//! keypoint where the thread is steep in depth holds thread points of very different depths.
//! Keypoints without a measured disparity (thread along the
//! image rows, crossings) get the depth interpolated between measured neighbours and a bound
//! that grows with the distance to them: a thread cannot change depth faster than its arc
//! length (|dz/ds| ≤ 1), scaled by `max_depth_slope`.
//! Sample reliability: r = exp(−(min(w, w_clip)/σ_r)²), with w the depth-bound width of the
//! nearby regions expressed in disparity pixels (so it is unit-free): a Gaussian of the
//! clipped bound width, as in the reference method.

use super::calibration::RectifiedCamera;
use super::error::PerceptionError;
use super::stereo::Keypoint2;

/// Parameters of the regions.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReliabilityConfig {
    /// The paper's factor on the line-fit residual (1.5).
    pub residual_factor: f64,
    /// Half-window (pixels along the thread) of the local line fit.
    pub line_window_px: f64,
    /// Floor of ε_z in units of the propagated depth noise σ_z.
    pub noise_floor_sigmas: f64,
    /// Pixel half-size of a region (segmentation error), pixels.
    pub pixel_bound: f64,
    /// Depth bound growth per unit of 3D distance to the nearest measured keypoint.
    pub max_depth_slope: f64,
    /// σ_r and clip of the reliability Gaussian (disparity pixels of bound width).
    pub reliability_sigma_px: f64,
    pub reliability_clip_px: f64,
    /// Fewest measured keypoints accepted.
    pub min_measured: usize,
    /// Depth across an unmeasured stretch between two measured ones: cubic Hermite with the
    /// slopes of both sides (true) or linear (false).
    pub hermite_gaps: bool,
}

impl Default for ReliabilityConfig {
    fn default() -> Self {
        Self {
            residual_factor: 1.5,
            line_window_px: 15.0,
            noise_floor_sigmas: 3.0,
            pixel_bound: 1.5,
            max_depth_slope: 1.0,
            reliability_sigma_px: 1.5,
            reliability_clip_px: 6.0,
            min_measured: 6,
            hermite_gaps: true,
        }
    }
}

/// A keypoint with its reliability region (left rectified frame, calibration units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Region {
    /// Left-image pixel of the keypoint.
    pub u: f64,
    pub v: f64,
    /// Pixel half-size ε_u = ε_v.
    pub eps_px: f64,
    /// Depth estimate and its bounds k̲ ≤ z ≤ k̄.
    pub z: f64,
    pub z_lower: f64,
    pub z_upper: f64,
    /// Depth measured by stereo (false: interpolated).
    pub measured: bool,
    /// Effective depth standard deviation for the fit's data term (∞ when not measured).
    pub sigma_z: f64,
    /// Position along the ordered path (pixels).
    pub path_pos: f64,
}

/// Weighted least-squares line z = a + b·s through (s, z, w); returns the value at `s0` and b.
fn line_at(pts: &[(f64, f64, f64)], s0: f64) -> Option<(f64, f64)> {
    let sw: f64 = pts.iter().map(|p| p.2).sum();
    if pts.len() < 2 || sw <= 0.0 {
        return None;
    }
    let ms = pts.iter().map(|p| p.2 * p.0).sum::<f64>() / sw;
    let mz = pts.iter().map(|p| p.2 * p.1).sum::<f64>() / sw;
    let sss: f64 = pts.iter().map(|p| p.2 * (p.0 - ms).powi(2)).sum();
    let ssz: f64 = pts.iter().map(|p| p.2 * (p.0 - ms) * (p.1 - mz)).sum();
    let b = if sss > 1e-12 { ssz / sss } else { 0.0 };
    Some((mz + b * (s0 - ms), b))
}

/// Whether most of a keypoint's disparity variance is the views' vertical offset
/// ([`Keypoint2::offset_sigma_px`]) rather than its own match.
fn offset_dominated(k: &Keypoint2) -> bool {
    let own2 = (k.disparity_sigma * k.disparity_sigma - k.offset_sigma_px * k.offset_sigma_px).max(0.0);
    k.offset_sigma_px * k.offset_sigma_px > own2
}

/// Regions for ordered keypoints.
pub fn regions(kps: &[Keypoint2], cam: &RectifiedCamera, cfg: &ReliabilityConfig) -> Result<Vec<Region>, PerceptionError> {
    let measured: Vec<usize> = kps.iter().enumerate().filter(|(_, k)| k.disparity.is_some_and(|d| cam.depth_from_disparity(d) > 0.0)).map(|(i, _)| i).collect();
    if measured.len() < cfg.min_measured {
        return Err(PerceptionError::TooFewCorrespondences { found: measured.len(), need: cfg.min_measured });
    }
    let mut out: Vec<Region> = kps
        .iter()
        .map(|k| Region { u: k.u, v: k.v, eps_px: cfg.pixel_bound, z: f64::NAN, z_lower: f64::NAN, z_upper: f64::NAN, measured: false, sigma_z: f64::INFINITY, path_pos: k.path_pos })
        .collect();
    // measured: depth, noise, local line residual
    let zs: Vec<(f64, f64, f64)> = measured
        .iter()
        .map(|&i| {
            let z = cam.depth_from_disparity(kps[i].disparity.unwrap_or(f64::NAN));
            let sz = cam.depth_per_disparity(z) * kps[i].disparity_sigma;
            (kps[i].path_pos, z, sz)
        })
        .collect();
    let mut lo = 0usize;
    let mut hi = 0usize;
    // signed depth slope dz/ds (per path pixel) of the local line at each measured keypoint
    let mut slope_at = vec![0.0; kps.len()];
    for (m, &i) in measured.iter().enumerate() {
        let (s, z, sz) = zs[m];
        while zs[lo].0 < s - cfg.line_window_px {
            lo += 1;
        }
        while hi < zs.len() && zs[hi].0 <= s + cfg.line_window_px {
            hi += 1;
        }
        let nb: Vec<(f64, f64, f64)> = zs[lo..hi].iter().map(|p| (p.0, p.1, 1.0 / (p.2 * p.2).max(1e-18))).collect();
        let (resid, signed) = line_at(&nb, s).map(|(l, b)| ((l - z).abs(), b)).unwrap_or((0.0, 0.0));
        let slope = signed.abs();
        slope_at[i] = signed;
        let eps = (cfg.residual_factor * resid).max(cfg.noise_floor_sigmas * sz) + slope * cfg.pixel_bound;
        let r = &mut out[i];
        r.z = z;
        r.z_lower = z - eps;
        r.z_upper = z + eps;
        r.measured = true;
        r.sigma_z = (sz * sz + resid * resid).sqrt();
    }
    // unmeasured: interpolate between measured neighbours along the path
    let mut prev: Option<usize> = None;
    let mut next_of = vec![None; kps.len()];
    let mut nx: Option<usize> = None;
    for i in (0..kps.len()).rev() {
        if out[i].measured {
            nx = Some(i);
        }
        next_of[i] = nx;
    }
    for i in 0..kps.len() {
        if out[i].measured {
            prev = Some(i);
            continue;
        }
        let s = out[i].path_pos;
        let (z, half, dist_px) = match (prev, next_of[i]) {
            (Some(a), Some(b)) => {
                let (ra, rb) = (out[a], out[b]);
                let t = if rb.path_pos > ra.path_pos { (s - ra.path_pos) / (rb.path_pos - ra.path_pos) } else { 0.5 };
                let linear = ra.z + t * (rb.z - ra.z);
                let half = (ra.z_upper - ra.z).max(rb.z_upper - rb.z);
                let dist_px = (s - ra.path_pos).min(rb.path_pos - s);
                let z = if cfg.hermite_gaps {
                    // cubic Hermite with the depth slopes of both sides (a fold whose bottom is
                    // hidden from stereo keeps the trend of its arms), kept within the growth
                    // of the bound
                    let span = rb.path_pos - ra.path_pos;
                    // a side whose keypoint the views' vertical offset made uncertain (its
                    // disparity leans on the offset's correction) gives no slope: linear there
                    let secant = if span > 0.0 { (rb.z - ra.z) / span } else { 0.0 };
                    let slope = |j: usize| if offset_dominated(&kps[j]) { secant } else { slope_at[j] };
                    let (t2, t3) = (t * t, t * t * t);
                    let h = (2.0 * t3 - 3.0 * t2 + 1.0) * ra.z + (t3 - 2.0 * t2 + t) * span * slope(a) + (-2.0 * t3 + 3.0 * t2) * rb.z + (t3 - t2) * span * slope(b);
                    let room = 0.5 * cfg.max_depth_slope * dist_px * linear / cam.fx;
                    linear + (h - linear).clamp(-room, room)
                } else {
                    linear
                };
                (z, half, dist_px)
            }
            (Some(a), None) | (None, Some(a)) => {
                let ra = out[a];
                (ra.z, ra.z_upper - ra.z, (s - ra.path_pos).abs())
            }
            (None, None) => unreachable!("at least min_measured measured keypoints"),
        };
        let dist3d = dist_px * z / cam.fx;
        let eps = half + cfg.max_depth_slope * dist3d;
        let r = &mut out[i];
        r.z = z;
        r.z_lower = (z - eps).max(z * 0.05);
        r.z_upper = z + eps;
    }
    Ok(out)
}

/// Reliability of a sample from the depth-bound width `width` (calibration units) at depth z.
pub fn reliability(width: f64, z: f64, cam: &RectifiedCamera, cfg: &ReliabilityConfig) -> f64 {
    let w_px = width / cam.depth_per_disparity(z).max(1e-12);
    let w = w_px.min(cfg.reliability_clip_px);
    (-(w / cfg.reliability_sigma_px).powi(2)).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> RectifiedCamera {
        RectifiedCamera::test_camera()
    }

    #[test]
    fn steep_and_unmeasured_parts_are_less_reliable() {
        let c = cam();
        let cfg = ReliabilityConfig::default();
        // a thread at depth 10 for 100 px, then a part rising steeply in depth (0.1 depth
        // units per pixel, ~8x the lateral step z/f), then rows without disparity; the same
        // small disparity noise (±0.05 px) everywhere
        let mut kps = Vec::new();
        for i in 0..300 {
            let s = i as f64;
            let z = if i < 100 { 10.0 } else { 10.0 + (s.min(200.0) - 100.0) * 0.1 };
            let mut d = c.disparity_from_depth(z);
            d += if i % 2 == 0 { 0.05 } else { -0.05 };
            let disparity = if i < 200 { Some(d) } else { None };
            kps.push(Keypoint2 { u: 300.0, v: s, disparity, disparity_sigma: 0.14, path_pos: s, row_sine: 1.0, bridged: false, tip: false, offset_sigma_px: 0.0 });
        }
        let regs = regions(&kps, &c, &cfg).unwrap();
        let width = |r: &Region| r.z_upper - r.z_lower;
        let rel = |r: &Region| reliability(width(r), r.z, &c, &cfg);
        let flat: f64 = regs[10..90].iter().map(rel).sum::<f64>() / 80.0;
        let steep: f64 = regs[110..190].iter().map(rel).sum::<f64>() / 80.0;
        let none: f64 = regs[250..300].iter().map(rel).sum::<f64>() / 50.0;
        assert!(flat > 0.7, "flat {flat}");
        assert!(steep < flat - 0.3, "steep {steep} flat {flat}");
        assert!(none < 0.1, "unmeasured {none}");
        // bounds contain the estimate and grow away from the last measurement
        assert!(regs.iter().all(|r| r.z_lower <= r.z && r.z <= r.z_upper));
        assert!(width(&regs[290]) > width(&regs[210]));
    }

    #[test]
    fn a_hidden_fold_keeps_the_depth_trend_of_its_arms() {
        // depth rises along the path to a fold at s = 110 and falls after it (a V in depth);
        // the rows over the fold (s in 100..120) give no disparity
        let c = cam();
        let truth = |s: f64| 10.0 + 0.02 * (110.0 - (s - 110.0).abs());
        let kps: Vec<Keypoint2> = (0..=220)
            .map(|i| {
                let s = i as f64;
                let disparity = if (100..=120).contains(&i) && i != 100 && i != 120 { None } else { Some(c.disparity_from_depth(truth(s))) };
                Keypoint2 { u: 300.0, v: s, disparity, disparity_sigma: 0.05, path_pos: s, row_sine: 1.0, bridged: false, tip: false, offset_sigma_px: 0.0 }
            })
            .collect();
        let at = |cfg: &ReliabilityConfig| regions(&kps, &c, cfg).unwrap()[110];
        let linear = at(&ReliabilityConfig { hermite_gaps: false, ..Default::default() });
        let hermite = at(&ReliabilityConfig::default());
        let (t, lin) = (truth(110.0), truth(100.0));
        assert!((linear.z - lin).abs() < 1e-6, "linear {}", linear.z);
        // the arms' slopes carry the fold deeper, towards the truth, never past it
        assert!(hermite.z > linear.z + 0.05 && hermite.z <= t + 1e-9, "hermite {} linear {} truth {t}", hermite.z, linear.z);
        assert!(hermite.z_lower <= t && t <= hermite.z_upper);
    }

    #[test]
    fn too_few_measurements_is_an_error() {
        let kps = vec![Keypoint2 { u: 1.0, v: 1.0, disparity: None, disparity_sigma: 1.0, path_pos: 0.0, row_sine: 0.0, bridged: false, tip: false, offset_sigma_px: 0.0 }; 10];
        assert!(matches!(regions(&kps, &cam(), &ReliabilityConfig::default()), Err(PerceptionError::TooFewCorrespondences { .. })));
    }
}
