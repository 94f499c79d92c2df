//! The row matcher (docs/method.md §1, step 2): keypoints with disparities along the ordered
//! left path.
//!
//! Every image row the thread crosses gives one keypoint: the intensity-weighted centroid of
//! the thread run on that row in the left image, with the centroids of the runs on the same
//! row of the right image as candidate matches. The candidate sequence is chosen by dynamic
//! programming along the thread, so that disparity varies smoothly. Where the thread runs
//! along the rows the keypoint is the column centroid, without a row match; the height-profile
//! fit (`profiles.rs`) and, at shallow ends, the tips (`tips.rs`) give those keypoints their
//! disparity. Last, end keypoints whose right-image point is off the right mask are dropped.

use opencv::core::Mat;
use opencv::prelude::*;

use super::config::StereoMatchConfig;
use super::keypoints::{ColumnProfiles, Keypoint2};
use super::profiles::fit_profile_disparities;
use super::tips::tip_disparity;
use crate::error::{CvContext, PerceptionError};
use crate::ordering::OrderedPath;
use crate::segmentation::Segmentation;

#[derive(Debug, Clone, Copy)]
struct Run {
    start: i32,
    end: i32, // inclusive
    centroid: f64,
}

/// Runs of mask pixels on one row, with weighted centroids over the run ± 1 pixel.
fn row_runs(mask: &[u8], weight: &[f32]) -> Vec<Run> {
    let mut out = Vec::new();
    let n = mask.len() as i32;
    let mut x = 0;
    while x < n {
        if mask[x as usize] == 0 {
            x += 1;
            continue;
        }
        let s = x;
        while x < n && mask[x as usize] != 0 {
            x += 1;
        }
        let e = x - 1;
        let (mut sw, mut sx) = (0.0f64, 0.0f64);
        for k in (s - 1).max(0)..=(e + 1).min(n - 1) {
            let w = weight[k as usize] as f64;
            sw += w;
            sx += w * k as f64;
        }
        let c = if sw > 0.0 { sx / sw } else { 0.5 * (s + e) as f64 };
        out.push(Run { start: s, end: e, centroid: c });
    }
    out
}

struct Img<'a> {
    mask: &'a Mat,
    weight: &'a Mat,
}

impl Img<'_> {
    fn row(&self, y: i32) -> Result<(&[u8], &[f32]), PerceptionError> {
        Ok((self.mask.at_row::<u8>(y).stage("match")?, self.weight.at_row::<f32>(y).stage("match")?))
    }
    /// Weighted centroid (in y) of the vertical run through (x, y).
    fn column_centroid(&self, x: i32, y: i32) -> Result<f64, PerceptionError> {
        let h = self.mask.rows();
        let on = |yy: i32| -> Result<bool, PerceptionError> { Ok(*self.mask.at_2d::<u8>(yy, x).stage("match")? != 0) };
        let (mut a, mut b) = (y, y);
        while a > 0 && on(a - 1)? {
            a -= 1;
        }
        while b < h - 1 && on(b + 1)? {
            b += 1;
        }
        let (mut sw, mut sy) = (0.0, 0.0);
        for yy in (a - 1).max(0)..=(b + 1).min(h - 1) {
            let w = *self.weight.at_2d::<f32>(yy, x).stage("match")? as f64;
            sw += w;
            sy += w * yy as f64;
        }
        Ok(if sw > 0.0 { sy / sw } else { y as f64 })
    }
}

/// Keypoints with disparities along an ordered left path.
/// `profiles`: the left and right images' column profiles ([`ColumnProfiles::of`]), for the
/// shallow parts.
pub fn match_along_path(left: &Segmentation, right: &Segmentation, profiles: (&ColumnProfiles, &ColumnProfiles), path: &OrderedPath, cfg: &StereoMatchConfig) -> Result<Vec<Keypoint2>, PerceptionError> {
    let l = Img { mask: &left.mask, weight: &left.weight };
    let r = Img { mask: &right.mask, weight: &right.weight };
    let px = &path.pixels;
    let n = px.len();
    if n < 2 {
        return Err(PerceptionError::NoThread { reason: "ordered path is empty".into() });
    }
    let h = left.mask.rows();
    let w = left.mask.cols();
    // cumulative path length
    let mut pos = vec![0.0; n];
    for i in 1..n {
        let d = (((px[i].0 - px[i - 1].0).pow(2) + (px[i].1 - px[i - 1].1).pow(2)) as f64).sqrt();
        pos[i] = pos[i - 1] + d;
    }
    let min_sine = cfg.min_row_angle_deg.to_radians().sin();
    struct Cand {
        kp: Keypoint2,
        cands: Vec<f64>,
    }
    let mut items: Vec<Cand> = Vec::new();
    let mut last_key: Option<(bool, i32, i32)> = None; // (row mode, row/col, run start)
    let mut last_col: Option<i32> = None;
    let k = cfg.tangent_half_window.max(1);
    for i in 0..n {
        let (x, y) = px[i];
        if x < 0 || y < 0 || x >= w || y >= h {
            continue;
        }
        // on a line drawn across a join nobody saw: a 2D keypoint on the line, no depth
        if path.bridged.iter().any(|r| r.contains(&i)) {
            last_key = None;
            last_col = None;
            items.push(Cand { kp: Keypoint2 { u: x as f64, v: y as f64, disparity: None, disparity_sigma: f64::INFINITY, path_pos: pos[i], row_sine: 0.0, bridged: true, tip: false, offset_sigma_px: 0.0 }, cands: Vec::new() });
            continue;
        }
        // routed through a fold's tip, where the two strands touch: a column run there can
        // be both strands' cross-section, and its centroid lies between them
        let in_fold = path.folds.iter().any(|f| f.contains(&i));
        let column_v = |vc: f64| if in_fold && (vc - y as f64).abs() > cfg.max_run_offset_px { y as f64 } else { vc };
        let a = px[i.saturating_sub(k)];
        let b = px[(i + k).min(n - 1)];
        let (tx, ty) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
        let tn = (tx * tx + ty * ty).sqrt().max(1e-9);
        let sine = (ty / tn).abs();
        // the row run through this path pixel; a run whose centroid is far from the pixel is
        // a shallow stretch (or two strands merged) and gives no row keypoint
        let runs = if sine >= min_sine { let (lm, lw) = l.row(y)?; row_runs(lm, lw) } else { Vec::new() };
        let row_run = if sine >= min_sine {
            runs.iter()
                .find(|r| r.start <= x && x <= r.end)
                .copied()
                .or_else(|| runs.iter().min_by_key(|r| (r.start - x).abs().min((r.end - x).abs())).copied().filter(|r| (r.start - x).abs().min((r.end - x).abs()) <= 2))
                .filter(|r| (r.centroid - x as f64).abs() <= cfg.max_run_offset_px)
        } else {
            None
        };
        if let Some(run) = row_run {
            let key = (true, y, run.start);
            if last_key == Some(key) {
                // same run as the previous keypoint: a 2D-only keypoint (column centroid)
                if last_col != Some(x) {
                    last_col = Some(x);
                    let vc = column_v(l.column_centroid(x, y)?);
                    items.push(Cand { kp: Keypoint2 { u: x as f64, v: vc, disparity: None, disparity_sigma: f64::INFINITY, path_pos: pos[i], row_sine: sine, bridged: false, tip: false, offset_sigma_px: 0.0 }, cands: Vec::new() });
                }
                continue;
            }
            last_key = Some(key);
            last_col = Some(x);
            let near_cross = path.crossing_distance.get(i).is_some_and(|&d| d < cfg.crossing_exclusion);
            // strands closer than min_run_gap (hairpins, touching loops) bias each other's
            // centroids through their shared anti-aliased edge: no depth from such rows
            let crowded = |runs: &[Run], r: &Run| runs.iter().any(|o| o.start != r.start && (o.start - r.end - 1).max(r.start - o.end - 1) < cfg.min_run_gap);
            let lwid = (run.end - run.start + 1) as f64;
            let mut cands = Vec::new();
            if !near_cross && !crowded(&runs, &run) {
                let (rm, rw) = r.row(y)?;
                let rruns = row_runs(rm, rw);
                for rr in rruns.iter().copied().filter(|rr| !crowded(&rruns, rr)) {
                    let d = run.centroid - rr.centroid;
                    let rwid = (rr.end - rr.start + 1) as f64;
                    if d >= cfg.min_disparity && d <= cfg.max_disparity && (rwid - lwid).abs() <= (0.5 * lwid).max(2.0) {
                        cands.push(d);
                    }
                }
            }
            let sigma = cfg.centroid_sigma * std::f64::consts::SQRT_2 / sine.max(1e-3);
            items.push(Cand { kp: Keypoint2 { u: run.centroid, v: y as f64, disparity: None, disparity_sigma: sigma, path_pos: pos[i], row_sine: sine, bridged: false, tip: false, offset_sigma_px: 0.0 }, cands });
        } else {
            // shallow: column centroid for the 2D position, no depth from this row
            let key = (false, x, y);
            if last_col == Some(x) {
                continue;
            }
            last_key = Some(key);
            last_col = Some(x);
            let vc = column_v(l.column_centroid(x, y)?);
            items.push(Cand { kp: Keypoint2 { u: x as f64, v: vc, disparity: None, disparity_sigma: f64::INFINITY, path_pos: pos[i], row_sine: sine, bridged: false, tip: false, offset_sigma_px: 0.0 }, cands: Vec::new() });
        }
    }
    // DP over the keypoints that have candidates: choose one candidate for each or skip it;
    // a transition between chosen ones costs (Δd)² / (σ² Δs) with Δs the path distance, and
    // every skipped keypoint costs skip_cost.
    let ci: Vec<usize> = (0..items.len()).filter(|&i| !items[i].cands.is_empty()).collect();
    let m = ci.len();
    let window = 60usize;
    type State = (f64, Option<(usize, usize)>); // cost, back pointer
    let mut best: Vec<Vec<State>> = ci.iter().map(|&i| vec![(f64::INFINITY, None); items[i].cands.len()]).collect();
    let s2 = cfg.disparity_step_sigma * cfg.disparity_step_sigma;
    for a in 0..m {
        let ia = ci[a];
        for c in 0..items[ia].cands.len() {
            let d = items[ia].cands[c];
            let mut bc = cfg.skip_cost * a as f64; // start here
            let mut bp = None;
            for b in a.saturating_sub(window)..a {
                let ib = ci[b];
                let skips = (a - b - 1) as f64;
                let ds = (items[ia].kp.path_pos - items[ib].kp.path_pos).abs().max(1.0);
                for (cb, &db) in items[ib].cands.iter().enumerate() {
                    let prev = best[b][cb].0;
                    if !prev.is_finite() {
                        continue;
                    }
                    let cost = prev + (d - db).powi(2) / (s2 * ds) + cfg.skip_cost * skips;
                    if cost < bc {
                        bc = cost;
                        bp = Some((b, cb));
                    }
                }
            }
            best[a][c] = (bc, bp);
        }
    }
    let mut end: Option<(usize, usize)> = None;
    let mut end_cost = f64::INFINITY;
    for a in 0..m {
        for c in 0..best[a].len() {
            let cost = best[a][c].0 + cfg.skip_cost * (m - a - 1) as f64;
            if cost < end_cost {
                end_cost = cost;
                end = Some((a, c));
            }
        }
    }
    let mut cur = end;
    while let Some((a, c)) = cur {
        let i = ci[a];
        items[i].kp.disparity = Some(items[i].cands[c]);
        cur = best[a][c].1;
    }
    if tracing::enabled!(tracing::Level::DEBUG) {
        let rows = items.iter().filter(|it| it.kp.disparity_sigma.is_finite()).count();
        let with = items.iter().filter(|it| !it.cands.is_empty()).count();
        let chosen = items.iter().filter(|it| it.kp.disparity.is_some()).count();
        tracing::debug!(keypoints = items.len(), rows, with_candidates = with, chosen, "row matching");
    }
    let mut kps: Vec<Keypoint2> = items.into_iter().map(|it| it.kp).collect();
    if cfg.tip_sigma > 0.0 {
        match_tips(&mut kps, px, left, right, cfg, min_sine)?;
    }
    fit_profile_disparities(&mut kps, profiles.1, profiles.0, cfg);
    trim_ends_to_right_view(kps, &right.mask, cfg.end_trim_px)
}

/// The thread's ends as both views see them: keypoints at either end of the path whose point
/// in the right image, (u − d, v) with d their own disparity or the nearest measured one, is
/// off the right mask (no mask pixel in its 3×3 neighbourhood) are dropped, up to `max_px` of
/// path from each end. A left mask that runs a pixel or two past the right one at an end (the
/// two segmentations differ there) would otherwise put the end where only one view has thread.
fn trim_ends_to_right_view(mut kps: Vec<Keypoint2>, right: &Mat, max_px: f64) -> Result<Vec<Keypoint2>, PerceptionError> {
    if max_px <= 0.0 || kps.len() < 3 {
        return Ok(kps);
    }
    let (w, h) = (right.cols(), right.rows());
    let on_right = |u: f64, v: f64| -> Result<bool, PerceptionError> {
        let (x, y) = (u.round() as i32, v.round() as i32);
        for yy in (y - 1).max(0)..=(y + 1).min(h - 1) {
            for xx in (x - 1).max(0)..=(x + 1).min(w - 1) {
                if *right.at_2d::<u8>(yy, xx).stage("trim ends")? != 0 {
                    return Ok(true);
                }
            }
        }
        Ok(false)
    };
    let Some(first_d) = kps.iter().find_map(|k| k.disparity) else { return Ok(kps) };
    let last_d = kps.iter().rev().find_map(|k| k.disparity).unwrap_or(first_d);
    let (p0, p1) = (kps[0].path_pos, kps[kps.len() - 1].path_pos);
    let mut lo = 0;
    while lo + 2 < kps.len() && kps[lo].path_pos - p0 <= max_px && !on_right(kps[lo].u - kps[lo].disparity.unwrap_or(first_d), kps[lo].v)? {
        lo += 1;
    }
    let mut hi = kps.len();
    while hi > lo + 2 && p1 - kps[hi - 1].path_pos <= max_px && !on_right(kps[hi - 1].u - kps[hi - 1].disparity.unwrap_or(last_d), kps[hi - 1].v)? {
        hi -= 1;
    }
    kps.truncate(hi);
    kps.drain(..lo);
    Ok(kps)
}

/// The two ends of the path, where the thread is shallow there: disparity from the tips
/// ([`tip_disparity`]), as a measurement of σ `tip_sigma`.
fn match_tips(kps: &mut [Keypoint2], px: &[(i32, i32)], left: &Segmentation, right: &Segmentation, cfg: &StereoMatchConfig, min_sine: f64) -> Result<(), PerceptionError> {
    let (n, m) = (px.len(), kps.len());
    if n < 2 || m == 0 {
        return Ok(());
    }
    let k = (2 * cfg.tangent_half_window).max(2).min(n - 1);
    for at_start in [true, false] {
        let (end, inner, ki) = if at_start { (px[0], px[k], 0) } else { (px[n - 1], px[n - 1 - k], m - 1) };
        let (tx, ty) = ((end.0 - inner.0) as f64, (end.1 - inner.1) as f64);
        let tn = tx.hypot(ty);
        if tn < 1.0 || (ty / tn).abs() >= min_sine || kps[ki].disparity.is_some() {
            continue;
        }
        // the nearest measured disparity from this end
        let guess = if at_start { kps.iter().find_map(|k| k.disparity) } else { kps.iter().rev().find_map(|k| k.disparity) };
        let Some(guess) = guess else { continue };
        let y = kps[ki].v.round() as i32;
        if let Some(d) = tip_disparity(left, right, end.0, y, tx.signum() as i32, guess, 3.0)? {
            kps[ki].disparity = Some(d);
            kps[ki].disparity_sigma = cfg.tip_sigma;
            kps[ki].tip = true;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_only_the_left_view_has_are_trimmed() {
        use opencv::core::{CV_8U, Scalar};
        // right mask: row 20, x 10..=40; left keypoints on row 20 at u 15..=55 with d = 5, so
        // the left end u > 46 has no right thread (the right strand ends at x = 40)
        let mut right = Mat::new_rows_cols_with_default(40, 80, CV_8U, Scalar::all(0.0)).unwrap();
        for x in 10..=40 {
            *right.at_2d_mut::<u8>(20, x).unwrap() = 255;
        }
        let kps: Vec<Keypoint2> = (15..=55).map(|u| Keypoint2 { u: u as f64, v: 20.0, disparity: (u <= 40).then_some(5.0), disparity_sigma: 0.1, path_pos: (u - 15) as f64, row_sine: 1.0, bridged: false, tip: false, offset_sigma_px: 0.0 }).collect();
        let kept = trim_ends_to_right_view(kps.clone(), &right, 10.0).unwrap();
        assert_eq!(kept.first().unwrap().u, 15.0);
        assert_eq!(kept.last().unwrap().u, 46.0, "x = 46 − 5 = 41 is next to the right strand");
        // at most max_px of path from an end is trimmed
        let kept = trim_ends_to_right_view(kps, &right, 4.0).unwrap();
        assert_eq!(kept.last().unwrap().u, 50.0);
    }

    #[test]
    fn run_centroids_are_subpixel() {
        let mask = [0u8, 0, 255, 255, 0, 0, 0, 255, 0];
        let weight = [0f32, 10.0, 100.0, 100.0, 10.0, 0.0, 0.0, 50.0, 0.0];
        let runs = row_runs(&mask, &weight);
        assert_eq!(runs.len(), 2);
        assert!((runs[0].centroid - 2.5).abs() < 1e-12);
        assert!((runs[1].centroid - 7.0).abs() < 1e-12);
    }

    fn polyline_distance(p: (f64, f64), line: &[(f64, f64)]) -> f64 {
        line.windows(2)
            .map(|s| {
                let (a, b) = (s[0], s[1]);
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The keypoints of the routed fold lie on the thread's centre line: where the strands
    /// touch, a column run spans both and its centroid (between them) is not used.
    #[test]
    fn keypoints_at_a_fold_stay_on_the_centre_line() {
        use crate::ordering::test_masks::mask_of;
        use crate::ordering::{extend_folds, order_skeleton, skeletonize, NeedleEnd, OrderingConfig};
        use opencv::core;
        let curve = [(120.0, 62.0), (40.0, 60.0), (100.0, 0.0)];
        let m = mask_of(&curve, 160, 80, 4);
        let mut weight = Mat::default();
        m.convert_to(&mut weight, core::CV_32F, 1.0, 0.0).unwrap();
        let seg = Segmentation { mask: m.clone(), weight };
        let profiles = ColumnProfiles::of(&seg).unwrap();
        let worst = |path: &OrderedPath| {
            let kps = match_along_path(&seg, &seg, (&profiles, &profiles), path, &StereoMatchConfig::default()).unwrap();
            // near the fold (the thread's ends are the end extension's business)
            kps.iter().filter(|k| (k.u - curve[1].0).hypot(k.v - curve[1].1) < 15.0).map(|k| polyline_distance((k.u, k.v), &curve)).fold(0.0, f64::max)
        };
        let (skel, _) = skeletonize(&m).unwrap();
        let mut path = order_skeleton(&skel, m.cols(), m.rows(), NeedleEnd::NearPixel(curve[0].0, curve[0].1), &OrderingConfig::default(), None, None).unwrap();
        let cut = worst(&path);
        extend_folds(&mut path, &m, 10, 20, 2.0).unwrap();
        let routed = worst(&path);
        assert!(routed <= 0.75, "a keypoint {routed:.2} px off the centre line (the corner cut: {cut:.2} px)");
        assert!(cut >= routed + 0.5, "the corner cut's keypoints are {cut:.2} px off, routed {routed:.2}: no test");
    }
}

