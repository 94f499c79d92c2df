//! The tips of sharp folds, which thinning cuts off (docs/method.md §1, step 3).
//!
//! Where the thread folds back at an acute angle, its two strands touch over the last pixels
//! before the fold and the mask there is one blob. Zhang–Suen thinning erodes a blob's corners
//! first, so the skeleton turns inside the blob, several pixels short of the fold: the path
//! cuts the corner. The thread between the cut and the fold is then missing from the estimate
//! (its length, and the depth change around the fold is squeezed into the cut).
//! The skeleton graph's hairpin rule (`skeleton.rs`) handles the tighter fold whose blob
//! thins into a Y with a stem; this is the wider one with no stem.
//!
//! At every point where the path turns back by more than [`FOLD_MIN_TURN_DEG`] over
//! ±`direction_length` pixels, the mask is searched for its farthest pixel along the fold's
//! outward bisector ([`silhouette_tip`], the search the path ends use). When the silhouette
//! reaches more than half the thread's width and a pixel past the path there, the path's turn
//! is replaced by two straight lines through the fold's tip (half a width inside the
//! silhouette, where the centre line of a folded thread turns). They leave and
//! rejoin the path where the strands part: the tip's distance plus a width either side of the
//! turn (at most `direction_length`). A rounded turn of a thread wider than the fold, or a
//! loop, leaves no silhouette beyond the path and is kept. The routed pixels are recorded in
//! [`OrderedPath::folds`]: there a column run may span both strands, and the matcher takes the
//! path pixel's height instead of its centroid.

use opencv::core::Mat;

use super::ends::{line_pixels, silhouette_tip};
use super::path::OrderedPath;
use super::skeleton::unit;
use crate::error::PerceptionError;

/// Smallest turn of the path (degrees, between the directions in and out over
/// `direction_length` pixels) that is looked at as a fold.
pub const FOLD_MIN_TURN_DEG: f64 = 100.0;
/// Half-width of the search corridor beyond the thread's half width (px), as at the ends.
const CORRIDOR_PX: f64 = 2.0;
/// Smallest distance (px) the fold's tip must lie beyond the path's turn to be added.
const MIN_REACH_PX: f64 = 1.0;

/// One fold found on the path: the turn at `apex` is replaced by lines through `tip`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fold {
    /// Index of the path pixel where the path turns most, in the path before routing.
    pub apex: usize,
    /// The fold's tip (pixels, sub-pixel): where the centre line turns.
    pub tip: (f64, f64),
    /// Path pixels on either side of the apex replaced by the lines through the tip.
    pub span: usize,
}

/// Find the folds of `path` whose tips thinning cut off, and route the path through them.
/// `k` is the direction length (pixels), `max_len` the farthest search beyond the turn
/// (0 = off), `half_width` the thread's half width (pixels). Returns the folds, in path order.
pub fn extend_folds(path: &mut OrderedPath, mask: &Mat, k: usize, max_len: usize, half_width: f64) -> Result<Vec<Fold>, PerceptionError> {
    let n = path.pixels.len();
    let k = k.max(2);
    if max_len == 0 || n < 2 * k + 1 {
        return Ok(Vec::new());
    }
    let px = &path.pixels;
    let max_cos = FOLD_MIN_TURN_DEG.to_radians().cos();
    let dir = |a: (i32, i32), b: (i32, i32)| unit(((b.0 - a.0) as f64, (b.1 - a.1) as f64));
    // cosine of the turn at every pixel that has k pixels on both sides and no bridged gap
    // within them (None: not a turning point)
    let turn: Vec<Option<f64>> = (0..n)
        .map(|i| {
            if i < k || i + k >= n || path.gaps.iter().any(|&g| g + k > i && g <= i + k) {
                return None;
            }
            let (din, dout) = (dir(px[i - k], px[i]), dir(px[i], px[i + k]));
            Some(din.0 * dout.0 + din.1 * dout.1).filter(|&c| c <= max_cos)
        })
        .collect();
    // apexes: the sharpest turn of each run of consecutive turning points
    let mut apexes: Vec<usize> = Vec::new();
    let mut i = 0;
    while i < n {
        let Some(mut sharpest) = turn[i].map(|c| (c, i)) else {
            i += 1;
            continue;
        };
        while let Some(c) = turn.get(i).copied().flatten() {
            if c < sharpest.0 {
                sharpest = (c, i);
            }
            i += 1;
        }
        if apexes.last().is_none_or(|&a| sharpest.1 >= a + 2 * k) {
            apexes.push(sharpest.1);
        }
    }
    let mut folds = Vec::new();
    for &a in &apexes {
        let (din, dout) = (dir(px[a - k], px[a]), dir(px[a], px[a + k]));
        let out = unit((din.0 - dout.0, din.1 - dout.1));
        if out == (0.0, 0.0) {
            continue;
        }
        let (along, far) = silhouette_tip(mask, px[a], out, max_len as f64 + half_width.ceil() + 1.0, half_width + CORRIDOR_PX)?;
        if along - half_width < MIN_REACH_PX {
            continue;
        }
        // the centre line turns half a width inside the silhouette, on the line from the apex
        // (at least `along` − half a width ≥ MIN_REACH_PX away)
        let (fx, fy) = ((far.0 - px[a].0) as f64, (far.1 - px[a].1) as f64);
        let reach = fx.hypot(fy) - half_width;
        let d = unit((fx, fy));
        // the lines leave the path where the strands part: the tip's distance plus a width
        let span = ((reach + 2.0 * half_width).ceil() as usize).clamp(2, k);
        folds.push(Fold { apex: a, tip: (px[a].0 as f64 + d.0 * reach, px[a].1 as f64 + d.1 * reach), span });
    }
    // splice from the last fold back, so earlier indices stay valid
    for f in folds.iter().rev() {
        let (a0, a1) = (f.apex - f.span, f.apex + f.span);
        let mut mid = line_pixels(path.pixels[a0], f.tip);
        let tip_px = *mid.last().unwrap_or(&path.pixels[a0]);
        let back = line_pixels(tip_px, (path.pixels[a1].0 as f64, path.pixels[a1].1 as f64));
        mid.extend(back.iter().take(back.len().saturating_sub(1)));
        let (c0, c1) = (path.crossing_distance[a0], path.crossing_distance[a1]);
        let m = mid.len();
        let cd: Vec<f64> = (0..m).map(|j| { let t = (j + 1) as f64 / (m + 1) as f64; c0 + (c1 - c0) * t }).collect();
        let removed = a1 - a0 - 1;
        path.pixels.splice(a0 + 1..a1, mid);
        path.crossing_distance.splice(a0 + 1..a1, cd);
        for g in path.gaps.iter_mut().filter(|g| **g >= a1) {
            *g = *g + m - removed;
        }
        for r in path.folds.iter_mut() {
            *r = r.start + m - removed..r.end + m - removed;
        }
        for r in path.bridged.iter_mut().filter(|r| r.start >= a1) {
            *r = r.start + m - removed..r.end + m - removed;
        }
        path.folds.insert(0, a0 + 1..a0 + 1 + m);
    }
    Ok(folds)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ordering::path::{NeedleEnd, OrderingConfig};
    use crate::ordering::skeleton::skeletonize;
    use crate::ordering::test_masks::mask_of;
    use crate::ordering::walk::order_skeleton;
    use opencv::prelude::*;

    fn walked(m: &Mat, from: (f64, f64)) -> OrderedPath {
        let (skel, _) = skeletonize(m).unwrap();
        order_skeleton(&skel, m.cols(), m.rows(), NeedleEnd::NearPixel(from.0, from.1), &OrderingConfig::default(), None, None).unwrap()
    }

    fn nearest(path: &OrderedPath, p: (f64, f64)) -> f64 {
        path.pixels.iter().map(|q| (q.0 as f64 - p.0).hypot(q.1 as f64 - p.1)).fold(f64::INFINITY, f64::min)
    }

    /// A thread folded at 45° (as blend3_2's tail is): the strands touch over the last pixels
    /// before the fold, and thinning turns several pixels short of it.
    #[test]
    fn the_path_is_routed_through_the_tip_of_a_sharp_fold() {
        let tip = (40.0, 60.0);
        let curve = [(120.0, 62.0), tip, (100.0, 0.0)];
        let m = mask_of(&curve, 160, 80, 4);
        let mut path = walked(&m, curve[0]);
        let before = nearest(&path, tip);
        let n0 = path.pixels.len();
        let folds = extend_folds(&mut path, &m, 10, 20, 2.0).unwrap();
        let after = nearest(&path, tip);
        assert_eq!(folds.len(), 1, "{folds:?}");
        assert!(before >= 3.0, "the skeleton already reaches the fold ({before:.1} px): no test");
        assert!(after <= 1.5, "the path passes {after:.1} px from the fold's tip (was {before:.1})");
        assert!(path.pixels.len() > n0);
        assert_eq!(path.pixels.len(), path.crossing_distance.len());
        assert!(path.pixels.windows(2).all(|w| (w[1].0 - w[0].0).abs() <= 1 && (w[1].1 - w[0].1).abs() <= 1), "a connected path");
        // the path still runs from one end to the other, through the tip once
        let at_tip: Vec<usize> = (0..path.pixels.len()).filter(|&i| { let q = path.pixels[i]; (q.0 as f64 - tip.0).hypot(q.1 as f64 - tip.1) <= 1.5 }).collect();
        assert!(at_tip.last().unwrap() - at_tip[0] <= 3, "{at_tip:?}");
    }


    /// A U-turn wider than the thread: the skeleton follows its centre line, and the path is
    /// left as it is; so is a path without turns.
    #[test]
    fn a_round_turn_and_a_straight_path_are_left_alone() {
        let u: Vec<(f64, f64)> = (0..=60)
            .map(|i| {
                let t = std::f64::consts::PI * i as f64 / 60.0;
                (80.0 + 12.0 * t.sin(), 40.0 - 12.0 * t.cos())
            })
            .collect();
        let mut curve = vec![(20.0, 28.0)];
        curve.extend(u);
        curve.push((20.0, 52.0));
        let m = mask_of(&curve, 120, 80, 3);
        let mut path = walked(&m, (20.0, 28.0));
        let orig = path.pixels.clone();
        assert!(extend_folds(&mut path, &m, 10, 20, 1.5).unwrap().is_empty());
        assert_eq!(path.pixels, orig);
        let line = mask_of(&[(10.0, 10.0), (100.0, 60.0)], 120, 80, 3);
        let mut path = walked(&line, (10.0, 10.0));
        assert!(extend_folds(&mut path, &line, 10, 20, 1.5).unwrap().is_empty());
    }
}
