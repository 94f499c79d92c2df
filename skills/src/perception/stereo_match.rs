//! Sub-pixel stereo correspondence of thread pixels along rectified rows (METHOD §1.2).
//!
//! Walking the ordered left skeleton, every image row the thread crosses gives one keypoint:
//! the intensity-weighted centroid of the thread run on that row in the left image, and the
//! centroids of the runs on the same row of the right image as candidate matches (disparity
//! d = x_L − x_R within the allowed range, similar run width). The candidate sequence is
//! chosen by dynamic programming along the thread so that disparity varies smoothly (a thread
//! is continuous in depth), which resolves rows where the right image shows several strands.
//! Where the thread runs nearly along the rows, rows carry no depth (epipolar ambiguity): those
//! keypoints keep their 2D position (column centroid). There a second pass registers the
//! thread's height profile instead: within a window along the thread, the right image's
//! column centroids v_R(x) must equal the left ones shifted by the disparity,
//! v_R(u_k − d) = v_k, solved for d by a 1D search with parabolic refinement; its σ_d follows
//! from the profile slopes (σ_d² = 2σ_v² / Σ (dv/du)²), so straight horizontal stretches, where
//! the disparity is unobservable, are rejected and stay without depth (their depth is bounded
//! later by the reliability regions). Depth: z = f·b / d (calibration module).

use opencv::core::Mat;
use opencv::prelude::*;

use super::error::{CvContext, PerceptionError};
use super::ordering::OrderedPath;
use super::segmentation::Segmentation;

/// Parameters of the matcher (pixels).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct StereoMatchConfig {
    /// Smallest and largest disparity searched (pixels).
    pub min_disparity: f64,
    pub max_disparity: f64,
    /// Rows are used for depth only where the thread makes at least this angle (degrees)
    /// with the image rows.
    pub min_row_angle_deg: f64,
    /// Standard deviation of a run centroid (pixels), for the disparity noise model.
    pub centroid_sigma: f64,
    /// Allowed disparity change per pixel of thread (pixels), the smoothness prior of the DP.
    pub disparity_step_sigma: f64,
    /// Cost of leaving a keypoint unmatched in the DP (in units of squared sigmas).
    pub skip_cost: f64,
    /// Keypoints closer than this (pixels along the path) to a crossing get no disparity.
    pub crossing_exclusion: f64,
    /// Steps used for the tangent of the path.
    pub tangent_half_window: usize,
    /// Half-window (pixels along the thread) of the profile registration of shallow parts.
    pub shallow_window_px: f64,
    /// Largest accepted disparity σ (pixels) of a shallow-part registration.
    pub shallow_max_sigma: f64,
    /// A row run whose centroid is farther than this from the path pixel gives no row keypoint.
    pub max_run_offset_px: f64,
    /// Runs with another run closer than this gap (pixels of background) give no disparity.
    pub min_run_gap: i32,
}

impl Default for StereoMatchConfig {
    fn default() -> Self {
        Self {
            min_disparity: 0.5,
            max_disparity: 200.0,
            min_row_angle_deg: 20.0,
            centroid_sigma: 0.1,
            disparity_step_sigma: 0.3,
            skip_cost: 4.0,
            crossing_exclusion: 6.0,
            tangent_half_window: 4,
            shallow_window_px: 12.0,
            shallow_max_sigma: 0.5,
            max_run_offset_px: 2.0,
            min_run_gap: 3,
        }
    }
}

/// A 2D keypoint on the left image thread centre line, with its disparity when measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keypoint2 {
    pub u: f64,
    pub v: f64,
    /// x_L − x_R (pixels), None where not measurable.
    pub disparity: Option<f64>,
    /// Standard deviation of the disparity (pixels).
    pub disparity_sigma: f64,
    /// Position along the ordered path (pixels).
    pub path_pos: f64,
    /// |sin| of the angle between the thread and the image rows.
    pub row_sine: f64,
}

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
pub fn match_along_path(left: &Segmentation, right: &Segmentation, path: &OrderedPath, cfg: &StereoMatchConfig) -> Result<Vec<Keypoint2>, PerceptionError> {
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
                    let vc = l.column_centroid(x, y)?;
                    items.push(Cand { kp: Keypoint2 { u: x as f64, v: vc, disparity: None, disparity_sigma: f64::INFINITY, path_pos: pos[i], row_sine: sine }, cands: Vec::new() });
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
            items.push(Cand { kp: Keypoint2 { u: run.centroid, v: y as f64, disparity: None, disparity_sigma: sigma, path_pos: pos[i], row_sine: sine }, cands });
        } else {
            // shallow: column centroid for the 2D position, no depth from this row
            let key = (false, x, y);
            if last_col == Some(x) {
                continue;
            }
            last_key = Some(key);
            last_col = Some(x);
            let vc = l.column_centroid(x, y)?;
            items.push(Cand { kp: Keypoint2 { u: x as f64, v: vc, disparity: None, disparity_sigma: f64::INFINITY, path_pos: pos[i], row_sine: sine }, cands: Vec::new() });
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
    register_shallow(&mut kps, &r, cfg, min_sine)?;
    Ok(kps)
}

/// Weighted centroids of the vertical thread runs of every column of an image.
struct ColumnProfiles {
    cols: Vec<Vec<f64>>,
}

impl ColumnProfiles {
    fn new(img: &Img) -> Result<Self, PerceptionError> {
        let (h, w) = (img.mask.rows(), img.mask.cols() as usize);
        let mut on = vec![false; w];
        let mut acc = vec![(0.0f64, 0.0f64); w]; // (Σw, Σw·y) of the open run
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); w];
        let mut prev_w: Vec<f32> = vec![0.0; w];
        for y in 0..=h {
            let (mrow, wrow): (Vec<u8>, Vec<f32>) = if y < h { (img.mask.at_row::<u8>(y).stage("match")?.to_vec(), img.weight.at_row::<f32>(y).stage("match")?.to_vec()) } else { (vec![0; w], vec![0.0; w]) };
            for x in 0..w {
                let m = mrow[x] != 0;
                if m && !on[x] {
                    // run starts: include the anti-aliased pixel above
                    on[x] = true;
                    acc[x] = (prev_w[x] as f64, prev_w[x] as f64 * (y as f64 - 1.0));
                }
                if on[x] {
                    let wt = wrow[x] as f64;
                    acc[x].0 += wt;
                    acc[x].1 += wt * y as f64;
                    if !m {
                        // this pixel (the one below the run) was included; close the run
                        on[x] = false;
                        if acc[x].0 > 0.0 {
                            cols[x].push(acc[x].1 / acc[x].0);
                        }
                    }
                }
            }
            prev_w = wrow;
        }
        Ok(Self { cols })
    }

    fn near(&self, x: i32, v: f64, search: f64) -> Option<f64> {
        let c = self.cols.get(usize::try_from(x).ok()?)?;
        c.iter().copied().filter(|&y| (y - v).abs() <= search).min_by(|a, b| (a - v).abs().total_cmp(&(b - v).abs()))
    }
}

/// Disparity of shallow keypoints by registering height profiles (see the module doc).
fn register_shallow(kps: &mut [Keypoint2], r: &Img, cfg: &StereoMatchConfig, min_sine: f64) -> Result<(), PerceptionError> {
    let prof = ColumnProfiles::new(r)?;
    let n = kps.len();
    let measured: Vec<usize> = (0..n).filter(|&i| kps[i].disparity.is_some()).collect();
    if measured.is_empty() {
        return Ok(());
    }
    let orig: Vec<Option<f64>> = kps.iter().map(|k| k.disparity).collect();
    let sorted = kps.windows(2).all(|w| w[0].path_pos <= w[1].path_pos);
    let mut out = kps.to_vec();
    let mut mi = 0usize;
    for i in 0..n {
        if orig[i].is_some() || kps[i].row_sine >= min_sine && kps[i].disparity_sigma.is_finite() {
            continue;
        }
        let s = kps[i].path_pos;
        while mi + 1 < measured.len() && kps[measured[mi + 1]].path_pos <= s {
            mi += 1;
        }
        // guess: interpolate between the measured neighbours along the path
        let a = measured[mi];
        let b = measured.get(mi + 1).copied();
        let guess = match b {
            Some(b) if kps[a].path_pos <= s && kps[b].path_pos > kps[a].path_pos => {
                let t = (s - kps[a].path_pos) / (kps[b].path_pos - kps[a].path_pos);
                orig[a].unwrap_or(0.0) * (1.0 - t) + orig[b].unwrap_or(0.0) * t
            }
            _ => orig[a].unwrap_or(0.0),
        };
        // window of 2D keypoints around i
        let near_s = |k: &&Keypoint2| (k.path_pos - s).abs() <= cfg.shallow_window_px;
        let win: Vec<(f64, f64)> = if sorted {
            // keypoints are in path order: the window lies in one contiguous range (taken a
            // pixel wider, then the same test, so rounding cannot drop a keypoint)
            let lo = kps.partition_point(|k| k.path_pos < s - cfg.shallow_window_px - 1.0);
            kps[lo..].iter().take_while(|k| k.path_pos <= s + cfg.shallow_window_px + 1.0).filter(near_s).map(|k| (k.u, k.v)).collect()
        } else {
            kps.iter().filter(near_s).map(|k| (k.u, k.v)).collect()
        };
        if win.len() < 5 {
            continue;
        }
        // slopes of the left profile, for σ_d
        let mut slope2 = 0.0;
        for w in win.windows(2) {
            let du = w[1].0 - w[0].0;
            if du.abs() > 1e-6 {
                slope2 += ((w[1].1 - w[0].1) / du).powi(2);
            }
        }
        let sigma = cfg.centroid_sigma * std::f64::consts::SQRT_2 / slope2.max(1e-12).sqrt();
        if sigma > cfg.shallow_max_sigma {
            continue;
        }
        let step = 0.1;
        let d_lo = (guess - 2.0).max(cfg.min_disparity);
        let d_hi = guess + 2.0;
        // the profile lookups of each window point over the columns the search can reach
        // (the same values as calling `near` for every trial disparity)
        let cache: Vec<(i32, Vec<Option<f64>>)> = win
            .iter()
            .map(|&(u, v)| {
                let base = (u - d_hi).floor() as i32 - 1;
                let top = (u - d_lo).floor() as i32 + 2;
                (base, (base..=top).map(|x| prof.near(x, v, 3.0)).collect())
            })
            .collect();
        let lookup = |j: usize, x: i32, v: f64| -> Option<f64> {
            let (base, vals) = &cache[j];
            match usize::try_from(x - *base).ok().and_then(|k| vals.get(k)) {
                Some(val) => *val,
                None => prof.near(x, v, 3.0),
            }
        };
        let cost = |d: f64| -> Option<f64> {
            let mut c = 0.0;
            let mut cnt = 0usize;
            for (j, &(u, v)) in win.iter().enumerate() {
                let x = u - d;
                let x0 = x.floor() as i32;
                let f = x - x0 as f64;
                let (Some(v0), Some(v1)) = (lookup(j, x0, v), lookup(j, x0 + 1, v)) else { continue };
                let vr = v0 * (1.0 - f) + v1 * f;
                c += (vr - v).powi(2);
                cnt += 1;
            }
            if cnt * 4 >= win.len() * 3 { Some(c / cnt as f64) } else { None }
        };
        let mut best: Option<(f64, f64)> = None;
        let mut costs = Vec::new();
        let mut d = d_lo;
        while d <= d_hi {
            let c = cost(d);
            costs.push((d, c));
            if let Some(c) = c
                && best.is_none_or(|b| c < b.1)
            {
                best = Some((d, c));
            }
            d += step;
        }
        let Some((bd, bc)) = best else { continue };
        if bc > (3.0 * cfg.centroid_sigma).powi(2) + 0.05 {
            continue;
        }
        // parabolic refinement
        let k = costs.iter().position(|c| c.0 == bd).unwrap_or(0);
        let mut dref = bd;
        if k > 0 && k + 1 < costs.len()
            && let (Some(cm), Some(cp)) = (costs[k - 1].1, costs[k + 1].1)
        {
            let den = cm - 2.0 * bc + cp;
            if den > 1e-12 {
                dref = bd + 0.5 * step * (cm - cp) / den;
            }
        } else {
            continue; // minimum at the edge of the search range
        }
        out[i].disparity = Some(dref);
        out[i].disparity_sigma = sigma;
    }
    kps.copy_from_slice(&out);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_centroids_are_subpixel() {
        let mask = [0u8, 0, 255, 255, 0, 0, 0, 255, 0];
        let weight = [0f32, 10.0, 100.0, 100.0, 10.0, 0.0, 0.0, 50.0, 0.0];
        let runs = row_runs(&mask, &weight);
        assert_eq!(runs.len(), 2);
        assert!((runs[0].centroid - 2.5).abs() < 1e-12);
        assert!((runs[1].centroid - 7.0).abs() < 1e-12);
    }
}
