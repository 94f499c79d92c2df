//! The rectification residual seen on the thread: how far the right image's thread sits above
//! or below the left one's rows (a check of the premise of docs/method.md §1, step 2, that
//! matching points share a row).
//!
//! Row matching assumes that a point of the thread is on the same row in both rectified
//! images. A calibration that is slightly off breaks that: a vertical offset δ shifts what row
//! v of the right image shows, and a strand at angle θ to the rows then gets a disparity error
//! of about δ·cot θ (a 1-px offset multiplies the simulator's curve error by ten, test
//! `a_vertical_offset_between_the_views_is_measured_and_corrected` of
//! `skills/tests/reconstruct_sim.rs`).
//!
//! In a rectified pair a 3D point has the same row v = f·Y/Z + c_y in both views, so the
//! thread's highest and lowest points in the image (its tops and bottoms, where it runs along
//! the rows for an instant) are at the same heights in both views, whatever their disparity.
//! The estimate compares them: at every top or bottom of the left path (a keypoint that is the
//! highest or lowest within ±`EXTREMUM_HALF_WINDOW_PX` of path, with the thread falling away
//! by ≥ `MIN_RISE_PX` on both sides), the extreme height of the column centroids around it in
//! the left view and around u − d in the right view (d roughly, from its depth; a parabola
//! through the columns at the extreme), and δ is the median of the differences. Not measured
//! with fewer than `MIN_EXTREMA` tops and bottoms.
//!
//! Tried before and not kept: comparing the heights on flat stretches at the disparity the
//! height-profile fit found (that fit chose d so that the heights agree, so it saw only part of
//! δ), or at a disparity interpolated from the row matches (pixels off on long flat stretches,
//! where a slope a turns Δd into a·Δd of height); and δ as the one number that leaves the row
//! matches smooth, d_row = d − δ·du/dv (where the lean du/dv changes smoothly along a curve,
//! δ·du/dv is itself smooth and passes for disparity).

use super::keypoints::{ColumnProfiles, Keypoint2};
use crate::calibration::RectifiedCamera;

/// Path half-window (pixels) in which a keypoint must be the highest or lowest to be a top or
/// a bottom of the thread in the image.
const EXTREMUM_HALF_WINDOW_PX: f64 = 15.0;
/// The thread must fall away from a top or bottom by at least this much (pixels) within the
/// window on both sides: a real bend, not a flat stretch's noise.
const MIN_RISE_PX: f64 = 0.5;
/// Columns on each side of a top or bottom searched in a view.
const COLUMNS_PX: i32 = 10;
/// Columns each side of the most extreme one in the parabola fit.
const FIT_COLUMNS: i32 = 3;
/// Fewest tops and bottoms for an estimate (each one alone reads δ to ≈ 0.15 px on the
/// simulator's renders).
const MIN_EXTREMA: usize = 1;

/// δ = v_left − v_right (pixels; positive: the right image's thread is higher), or `None`
/// when the thread has too few tops and bottoms. `depths` are the keypoints' depths, in the
/// same order (the reliability regions' `z`, measured or interpolated): they say roughly where
/// a top is in the right view.
pub fn vertical_offset(kps: &[Keypoint2], depths: &[f64], left: &ColumnProfiles, right: &ColumnProfiles, cam: &RectifiedCamera) -> Option<f64> {
    let n = kps.len();
    let mut deltas = Vec::new();
    let mut last_at = f64::NEG_INFINITY;
    for i in 0..n {
        let k = &kps[i];
        if k.path_pos - last_at < EXTREMUM_HALF_WINDOW_PX {
            continue;
        }
        // the keypoints within [lo, hi] of path (positions are non-decreasing along the path)
        let window = |lo: f64, hi: f64| -> Vec<f64> {
            let (a, b) = (kps.partition_point(|o| o.path_pos < lo), kps.partition_point(|o| o.path_pos <= hi));
            kps[a..b.max(a)].iter().map(|o| o.v).collect()
        };
        let before = window(k.path_pos - EXTREMUM_HALF_WINDOW_PX, k.path_pos - 0.5);
        let after = window(k.path_pos + 0.5, k.path_pos + EXTREMUM_HALF_WINDOW_PX);
        if before.len() < 5 || after.len() < 5 || kps.first().is_none_or(|f| k.path_pos - f.path_pos < EXTREMUM_HALF_WINDOW_PX) || kps.last().is_none_or(|l| l.path_pos - k.path_pos < EXTREMUM_HALF_WINDOW_PX) {
            continue;
        }
        let lowest = before.iter().chain(&after).all(|&v| v <= k.v); // a bottom (largest v)
        let highest = before.iter().chain(&after).all(|&v| v >= k.v); // a top
        let drop = |vs: &[f64]| vs.iter().map(|&v| (v - k.v).abs()).fold(0.0, f64::max);
        if !(lowest || highest) || drop(&before) < MIN_RISE_PX || drop(&after) < MIN_RISE_PX {
            continue;
        }
        let Some(z) = depths.get(i).copied().filter(|z| z.is_finite() && *z > 0.0) else { continue };
        let d = cam.disparity_from_depth(z);
        let (Some(vl), Some(vr)) = (extreme(left, k.u, k.v, lowest), extreme(right, k.u - d, k.v, lowest)) else { continue };
        deltas.push(vl - vr);
        last_at = k.path_pos;
    }
    if deltas.len() < MIN_EXTREMA {
        return None;
    }
    deltas.sort_by(f64::total_cmp);
    let m = deltas.len();
    Some(if m % 2 == 1 { deltas[m / 2] } else { 0.5 * (deltas[m / 2 - 1] + deltas[m / 2]) })
}

/// The extreme height (largest v for a bottom, smallest for a top) of the thread's column
/// centroids around column `x` near height `v` in one view, refined by a parabola through the
/// columns around the most extreme one.
fn extreme(prof: &ColumnProfiles, x: f64, v: f64, bottom: bool) -> Option<f64> {
    let x0 = x.round() as i32;
    let cols: Vec<(i32, f64)> = (x0 - COLUMNS_PX..=x0 + COLUMNS_PX).filter_map(|c| Some((c, prof.near(c, v, 3.0)?))).collect();
    let sign = if bottom { 1.0 } else { -1.0 };
    let &(c_best, _) = cols.iter().max_by(|a, b| (sign * a.1).total_cmp(&(sign * b.1)))?;
    // the extreme must be inside the searched columns, not at their edge
    if (c_best - x0).abs() >= COLUMNS_PX {
        return None;
    }
    let pts: Vec<(f64, f64)> = cols.iter().filter(|(c, _)| (c - c_best).abs() <= FIT_COLUMNS).map(|&(c, y)| ((c - c_best) as f64, y)).collect();
    if pts.len() < 5 {
        return None;
    }
    // least-squares parabola y = a t² + b t + e
    let (mut s, mut rhs) = ([[0.0f64; 3]; 3], [0.0f64; 3]);
    for &(t, y) in &pts {
        let row = [t * t, t, 1.0];
        for i in 0..3 {
            rhs[i] += row[i] * y;
            for j in 0..3 {
                s[i][j] += row[i] * row[j];
            }
        }
    }
    let m = nalgebra::Matrix3::from_fn(|i, j| s[i][j]);
    let sol = m.try_inverse()? * nalgebra::Vector3::new(rhs[0], rhs[1], rhs[2]);
    let (a, b, e) = (sol[0], sol[1], sol[2]);
    let raw = pts.iter().map(|p| p.1).fold(if bottom { f64::NEG_INFINITY } else { f64::INFINITY }, |acc, y| if bottom { acc.max(y) } else { acc.min(y) });
    // a parabola opening the right way with its vertex among the fitted columns; else the raw extreme
    if sign * a < 0.0 && (b / (2.0 * a)).abs() <= FIT_COLUMNS as f64 {
        Some(e - b * b / (4.0 * a))
    } else {
        Some(raw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> RectifiedCamera {
        RectifiedCamera::test_camera()
    }

    /// A wavy thread at depth 10 (v = 100 + 8 sin(u/15), u 40–300, two tops and two bottoms
    /// inside), its right view `delta` px higher; keypoints every pixel.
    fn wave(delta: f64) -> (Vec<Keypoint2>, Vec<f64>, ColumnProfiles, ColumnProfiles) {
        let c = cam();
        let d = c.disparity_from_depth(10.0);
        let v = |u: f64| 100.0 + 8.0 * (u / 15.0).sin();
        let kps: Vec<Keypoint2> = (40..=300).map(|u| Keypoint2 { u: u as f64, v: v(u as f64), disparity: None, disparity_sigma: f64::INFINITY, path_pos: u as f64, row_sine: 0.3, bridged: false, tip: false, offset_sigma_px: 0.0 }).collect();
        let depths = vec![10.0; kps.len()];
        let left = (0..640).map(|x| if (40..=300).contains(&x) { vec![v(x as f64)] } else { Vec::new() }).collect();
        let right = (0..640).map(|x| { let u = x as f64 + d; if (40.0..=300.0).contains(&u) { vec![v(u) - delta] } else { Vec::new() } }).collect();
        (kps, depths, ColumnProfiles::from_columns(left), ColumnProfiles::from_columns(right))
    }

    #[test]
    fn the_offset_is_read_off_the_tops_and_bottoms() {
        for delta in [0.0, 0.4, -1.0] {
            let (kps, depths, left, right) = wave(delta);
            let got = vertical_offset(&kps, &depths, &left, &right, &cam()).expect("an estimate");
            assert!((got - delta).abs() < 0.02, "δ {delta}: got {got}");
        }
    }

    #[test]
    fn a_wrong_depth_does_not_matter_at_a_top() {
        // the depths say 12 instead of 10: the right view's tops are then looked for some
        // pixels off, but found, and their height is what it is
        let (kps, mut depths, left, right) = wave(0.7);
        depths.iter_mut().for_each(|z| *z = 12.0);
        let got = vertical_offset(&kps, &depths, &left, &right, &cam()).expect("an estimate");
        assert!((got - 0.7).abs() < 0.02, "got {got}");
    }

    #[test]
    fn a_straight_thread_gives_no_estimate() {
        let (mut kps, depths, left, right) = wave(0.5);
        kps.iter_mut().enumerate().for_each(|(i, k)| k.v = 100.0 + 0.3 * i as f64);
        assert_eq!(vertical_offset(&kps, &depths, &left, &right, &cam()), None);
    }
}
