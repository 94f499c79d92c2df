//! Disparity of the thread where rows carry no depth, by one regularised least-squares fit
//! along the whole path (docs/method.md §1, step 2, the shallow parts).
//!
//! Where the thread runs within a few tens of degrees of the image rows, a row cuts it in a
//! long run and the run centroids give no usable disparity (epipolar ambiguity). What the
//! images still say there is the thread's *height profile*: a left keypoint at (u, v) on the
//! centre line must land on the right image's centre line at (u − d, v), so with v_R(x) the
//! right column centroids, v_R(u − d) = v. Where the profile has a slope this fixes d; where it
//! is flat it says nothing.
//!
//! Instead of registering a window of the profile with one constant disparity (which a corner
//! or a hook, where the disparity changes fast, biases), every keypoint gets its own
//! disparity d_j and all of them are fitted at once:
//!
//! E(d) = Σ_rows (d_j − m_j)² / σ_j²  +  Σ_profile ρ((v_R(u_j − d_j) − v_j) / σ_v)
//!        + Σ_j (d_{j+1} − d_j)² / (σ_s² Δs_j)
//!
//! with m_j the row matches (kept as they are), σ_v = √2 · centroid σ, ρ the Huber loss
//! (a profile point that does not fit, a stray run, weighs less), and the last term the same
//! smoothness prior as the row DP (σ_s = `disparity_step_sigma` per √pixel of path). The
//! normal equations are tridiagonal; Gauss–Newton steps (clamped to ±0.5 px) are solved with
//! the Thomas algorithm, O(n) each. A keypoint is given the fitted disparity only where the
//! profile itself determines it: σ_d = σ_v / √(Σ J²) over the profile points within
//! `shallow_window_px`, J the right profile's slope, must be ≤ `shallow_max_sigma`, and the
//! window's profile points must fit (mean squared residual ≤ (3 σ_centroid)² + 0.05 px²).
//! Elsewhere the keypoint stays unmeasured and the reliability regions bound its depth.

use super::config::StereoMatchConfig;
use super::keypoints::{ColumnProfiles, Keypoint2};

/// Gauss–Newton iterations of the fit.
const ITERATIONS: usize = 10;
/// Largest change of a disparity in one iteration (pixels).
const MAX_STEP_PX: f64 = 0.5;
/// Largest distance (pixels) of an accepted disparity from the interpolation of the row
/// matches it started from (the search range of a registration).
const MAX_FROM_START_PX: f64 = 2.0;
/// Huber threshold of the profile residuals, in σ_v.
const HUBER_SIGMAS: f64 = 2.0;
/// Baseline (pixels) of the right profile's slope: wide enough that centroid noise does not
/// pass for slope.
const SLOPE_BASELINE_PX: f64 = 3.0;

/// One profile observation at the current disparity: residual v_R(u − d) − v and its
/// derivative with respect to d.
fn profile_residual(prof: &ColumnProfiles, u: f64, v: f64, d: f64) -> Option<(f64, f64)> {
    let at = |x: f64| -> Option<f64> {
        let x0 = x.floor() as i32;
        let f = x - x0 as f64;
        Some(prof.near(x0, v, 3.0)? * (1.0 - f) + prof.near(x0 + 1, v, 3.0)? * f)
    };
    let x = u - d;
    let vr = at(x)?;
    // dv_R/dx; d/dd of v_R(u − d) is its negative
    let h = 0.5 * SLOPE_BASELINE_PX;
    let slope = (at(x + h)? - at(x - h)?) / SLOPE_BASELINE_PX;
    Some((vr - v, -slope))
}

/// Solve A x = r for a symmetric tridiagonal A (diagonal `diag`, off-diagonal `off`, `off[j]`
/// coupling j and j+1). A must be positive definite.
fn thomas(diag: &[f64], off: &[f64], rhs: &[f64]) -> Vec<f64> {
    let n = diag.len();
    let mut c = vec![0.0; n];
    let mut x = vec![0.0; n];
    let mut denom = diag[0];
    c[0] = if n > 1 { off[0] / denom } else { 0.0 };
    x[0] = rhs[0] / denom;
    for j in 1..n {
        denom = diag[j] - off[j - 1] * c[j - 1];
        c[j] = if j + 1 < n { off[j] / denom } else { 0.0 };
        x[j] = (rhs[j] - off[j - 1] * x[j - 1]) / denom;
    }
    for j in (0..n.saturating_sub(1)).rev() {
        x[j] -= c[j] * x[j + 1];
    }
    x
}

/// Fit the disparities of the 2D-only keypoints (no row match: σ = ∞, position from the left
/// column centroid) jointly along the path, and set them where the profile determines them.
/// Keypoints must be in path order.
pub(super) fn fit_profile_disparities(kps: &mut [Keypoint2], prof: &ColumnProfiles, left: &ColumnProfiles, cfg: &StereoMatchConfig) {
    let n = kps.len();
    let measured: Vec<usize> = (0..n).filter(|&j| kps[j].disparity.is_some()).collect();
    if measured.is_empty() || n < 2 {
        return;
    }
    // start: linear interpolation of the row matches along the path, held at the ends
    let mut d = vec![0.0; n];
    let mut mi = 0usize;
    for (j, dj) in d.iter_mut().enumerate() {
        let s = kps[j].path_pos;
        while mi + 1 < measured.len() && kps[measured[mi + 1]].path_pos <= s {
            mi += 1;
        }
        let a = measured[mi];
        let da = kps[a].disparity.unwrap_or(0.0);
        *dj = match measured.get(mi + 1) {
            Some(&b) if kps[a].path_pos <= s && kps[b].path_pos > kps[a].path_pos => {
                let t = (s - kps[a].path_pos) / (kps[b].path_pos - kps[a].path_pos);
                da * (1.0 - t) + kps[b].disparity.unwrap_or(0.0) * t
            }
            _ => da,
        };
    }
    let start = d.clone();
    // profile keypoints: shallow (no row match), and their height v a centroid of the left
    // column's thread run (not a stray column centroid off the strand)
    let profile: Vec<bool> = kps.iter().map(|k| !k.bridged && k.disparity.is_none() && !k.disparity_sigma.is_finite() && left.near(k.u.round() as i32, k.v, 1.5).is_some()).collect();
    let sv = cfg.centroid_sigma * std::f64::consts::SQRT_2;
    let huber = HUBER_SIGMAS * sv;
    let s2 = cfg.disparity_step_sigma * cfg.disparity_step_sigma;
    let link: Vec<f64> = (0..n - 1).map(|j| 1.0 / (s2 * (kps[j + 1].path_pos - kps[j].path_pos).abs().max(1.0))).collect();
    // residual and derivative of every profile keypoint at the current disparities
    let observe = |d: &[f64]| -> Vec<Option<(f64, f64)>> { (0..n).map(|j| if profile[j] { profile_residual(prof, kps[j].u, kps[j].v, d[j]) } else { None }).collect() };
    let mut obs = observe(&d);
    for _ in 0..ITERATIONS {
        let mut diag = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        for &j in &measured {
            let w = 1.0 / kps[j].disparity_sigma.max(1e-3).powi(2);
            diag[j] += w;
            rhs[j] -= w * (d[j] - kps[j].disparity.unwrap_or(d[j]));
        }
        for (j, o) in obs.iter().enumerate() {
            if let Some((r, jac)) = *o {
                let w = if r.abs() <= huber { 1.0 } else { huber / r.abs() } / (sv * sv);
                diag[j] += w * jac * jac;
                rhs[j] -= w * jac * r;
            }
        }
        let mut off = vec![0.0; n - 1];
        for j in 0..n - 1 {
            diag[j] += link[j];
            diag[j + 1] += link[j];
            off[j] = -link[j];
            let g = link[j] * (d[j + 1] - d[j]);
            rhs[j] += g;
            rhs[j + 1] -= g;
        }
        let step = thomas(&diag, &off, &rhs);
        let mut largest = 0.0f64;
        for (dj, sj) in d.iter_mut().zip(&step) {
            let sj = sj.clamp(-MAX_STEP_PX, MAX_STEP_PX);
            *dj += sj;
            largest = largest.max(sj.abs());
        }
        obs = observe(&d);
        if largest < 1e-3 {
            break;
        }
    }
    // accept where the profile within the window determines the disparity and fits:
    // prefix sums over the path of (Σ J², Σ r², observed, profile keypoints)
    let slope_noise2 = 2.0 * sv * sv / (SLOPE_BASELINE_PX * SLOPE_BASELINE_PX);
    let mut pre = vec![(0.0f64, 0.0f64, 0usize, 0usize); n + 1];
    for j in 0..n {
        let (i0, q0, c0, t0) = pre[j];
        pre[j + 1] = match (profile[j], obs[j]) {
            // J² less its expected value from centroid noise alone
            (true, Some((r, jac))) => (i0 + (jac * jac - slope_noise2).max(0.0), q0 + r * r, c0 + 1, t0 + 1),
            (true, None) => (i0, q0, c0, t0 + 1),
            _ => (i0, q0, c0, t0),
        };
    }
    let win = cfg.shallow_window_px;
    for j in 0..n {
        if !profile[j] || obs[j].is_none() || (d[j] - start[j]).abs() > MAX_FROM_START_PX {
            continue;
        }
        let s = kps[j].path_pos;
        let lo = kps.partition_point(|k| k.path_pos < s - win);
        let hi = kps.partition_point(|k| k.path_pos <= s + win);
        let (info, sq, cnt, total) = (pre[hi].0 - pre[lo].0, pre[hi].1 - pre[lo].1, pre[hi].2 - pre[lo].2, pre[hi].3 - pre[lo].3);
        if cnt < 5 || cnt * 4 < total * 3 {
            continue;
        }
        let sigma = sv / info.max(1e-12).sqrt();
        if sigma > cfg.shallow_max_sigma || sq / cnt as f64 > (3.0 * cfg.centroid_sigma).powi(2) + 0.05 {
            continue;
        }
        kps[j].disparity = Some(d[j]);
        kps[j].disparity_sigma = sigma;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thomas_solves_a_tridiagonal_system() {
        // [4 -1 0; -1 4 -1; 0 -1 4] x = [2, 4, 10] → x = [1, 2, 3]
        let x = thomas(&[4.0, 4.0, 4.0], &[-1.0, -1.0], &[2.0, 4.0, 10.0]);
        for (a, b) in x.iter().zip([1.0, 2.0, 3.0]) {
            assert!((a - b).abs() < 1e-12, "{x:?}");
        }
    }

    /// A shallow strand v(u) from u = 20 to 180 whose disparity grows linearly along it, row
    /// matches only at its two ends; the right image's profile is the left one shifted by the
    /// true disparity. Returns the keypoints, the right and left profiles and the true disparity.
    fn shallow_strand(height: impl Fn(f64) -> f64) -> (Vec<Keypoint2>, ColumnProfiles, ColumnProfiles, impl Fn(f64) -> f64) {
        let truth = |u: f64| 10.0 + 0.01 * u;
        let mut kps = Vec::new();
        let mut pos = 0.0;
        for u in 20..=180 {
            let u = u as f64;
            if u > 20.0 {
                pos += (1.0 + (height(u) - height(u - 1.0)).powi(2)).sqrt();
            }
            let end = u == 20.0 || u == 180.0;
            kps.push(Keypoint2 { u, v: height(u), disparity: end.then(|| truth(u)), disparity_sigma: if end { 0.1 } else { f64::INFINITY }, path_pos: pos, row_sine: 0.2, bridged: false, tip: false, offset_sigma_px: 0.0 });
        }
        // right column x holds the left point u with u − d(u) = x
        let cols = (0..640).map(|x| { let u = (x as f64 + 10.0) / 0.99; if (20.0..=180.0).contains(&u) { vec![height(u)] } else { Vec::new() } }).collect();
        let left = (0..640).map(|u| if (20..=180).contains(&u) { vec![height(u as f64)] } else { Vec::new() }).collect();
        (kps, ColumnProfiles::from_columns(cols), ColumnProfiles::from_columns(left), truth)
    }

    #[test]
    fn a_varying_disparity_is_recovered_from_the_height_profile() {
        let (mut kps, prof, left, truth) = shallow_strand(|u| 50.0 + 2.0 * (u / 8.0).sin());
        fit_profile_disparities(&mut kps, &prof, &left, &StereoMatchConfig::default());
        let inner: Vec<&Keypoint2> = kps.iter().filter(|k| k.u >= 40.0 && k.u <= 160.0).collect();
        let measured = inner.iter().filter(|k| k.disparity.is_some()).count();
        assert!(measured * 10 >= inner.len() * 9, "only {measured} of {} measured", inner.len());
        for k in inner.iter().filter(|k| k.disparity.is_some()) {
            let e = k.disparity.unwrap() - truth(k.u);
            assert!(e.abs() < 0.05, "at u {} disparity off by {e}", k.u);
        }
    }

    #[test]
    fn a_straight_strand_along_the_rows_gets_no_disparity() {
        let (mut kps, prof, left, _) = shallow_strand(|_| 50.0);
        fit_profile_disparities(&mut kps, &prof, &left, &StereoMatchConfig::default());
        let measured = kps.iter().filter(|k| k.disparity.is_some()).count();
        assert_eq!(measured, 2, "only the two row matches may carry a disparity");
    }
}
