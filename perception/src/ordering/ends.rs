//! The path's ends, extended to the tips of the thread's silhouette (docs/method.md §1, step 3):
//! thinning stops short of a thread's ends, more so at a tapered or faint end, so the walk's
//! path does too. Also the two searches the fold routing (`folds.rs`) shares with the ends: the
//! farthest mask pixel ahead of a point along a direction ([`silhouette_tip`]), and the pixels
//! of a straight line ([`line_pixels`]).

use opencv::core::Mat;
use opencv::prelude::*;

use super::path::OrderedPath;
use super::skeleton::unit;
use crate::error::{CvContext, PerceptionError};

/// The 8-connected pixels of the straight line from pixel `from` (left out) to the point
/// `to` (rounded), in order.
pub(super) fn line_pixels(from: (i32, i32), to: (f64, f64)) -> Vec<(i32, i32)> {
    let (dx, dy) = (to.0 - from.0 as f64, to.1 - from.1 as f64);
    let steps = (dx.hypot(dy) * 1.5).ceil() as usize;
    let mut line: Vec<(i32, i32)> = Vec::new();
    for s in 1..=steps {
        let t = s as f64 / steps as f64;
        let q = ((from.0 as f64 + dx * t).round() as i32, (from.1 as f64 + dy * t).round() as i32);
        if q != from && line.last() != Some(&q) {
            line.push(q);
        }
    }
    line
}

/// The farthest mask pixel ahead of `from` in direction `dir` (a unit vector): a flood fill
/// over the mask pixels connected to `from` that lie ahead of it, within `corridor` pixels of
/// the ray (and within ±45° of it near `from`) and at most `range` along it. Returns how far
/// along the ray that pixel lies, and the pixel (`from` itself, at 0, when nothing is ahead).
pub(super) fn silhouette_tip(mask: &Mat, from: (i32, i32), dir: (f64, f64), range: f64, corridor: f64) -> Result<(f64, (i32, i32)), PerceptionError> {
    let (w, h) = (mask.cols(), mask.rows());
    let on = |x: i32, y: i32| -> Result<bool, PerceptionError> {
        if x < 0 || y < 0 || x >= w || y >= h {
            return Ok(false);
        }
        Ok(*mask.at_2d::<u8>(y, x).stage("silhouette tip")? != 0)
    };
    let ahead = |q: (i32, i32)| -> (f64, f64) {
        let (dx, dy) = ((q.0 - from.0) as f64, (q.1 - from.1) as f64);
        (dx * dir.0 + dy * dir.1, (dx * dir.1 - dy * dir.0).abs())
    };
    let mut seen = std::collections::HashSet::from([from]);
    let mut stack = vec![from];
    let mut tip = (0.0f64, from);
    while let Some(q) = stack.pop() {
        for (dx, dy) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
            let c = (q.0 + dx, q.1 + dy);
            let (along, across) = ahead(c);
            if along <= 0.0 || across > corridor.min(along + 1.0) || along > range || seen.contains(&c) || !on(c.0, c.1)? {
                continue;
            }
            seen.insert(c);
            stack.push(c);
            if along > tip.0 {
                tip = (along, c);
            }
        }
    }
    Ok(tip)
}

/// Extend both ends of a path to where the thread's silhouette ends (at most `max_len`
/// pixels): thinning shortens a line at its ends (more so at a tapered or faint end, where
/// Zhang–Suen may also leave a sideways hook of a few pixels), so the skeleton stops short of
/// the thread's real ends.
///
/// At each end the tangent is taken from path pixels `HOOK_PX` .. `HOOK_PX + tangent_len` in
/// (so a hook does not turn it), and the mask pixels connected to that point and lying ahead of
/// it within ±45° of the tangent (and within a corridor of the thread's width) are searched
/// for the farthest one along it: the silhouette's tip. A straight line from the path's end to
/// that tip, stopped half the thread width (`half_width`) short of it (the centre line of a
/// thread ends that far inside its silhouette), is added to the path. An end where the mask
/// does not continue is left as it is.
pub fn extend_ends(path: &mut OrderedPath, mask: &Mat, max_len: usize, tangent_len: usize, half_width: f64) -> Result<(), PerceptionError> {
    /// Path pixels at an end that may be a thinning hook, left out of the tangent.
    const HOOK_PX: usize = 3;
    /// Half-width of the search corridor beyond the thread's half width (px).
    const CORRIDOR_PX: f64 = 2.0;
    let n = path.pixels.len();
    if n < 2 * (HOOK_PX + 2) || max_len == 0 {
        return Ok(());
    }
    let (w, h) = (mask.cols(), mask.rows());
    let on = |x: i32, y: i32| -> Result<bool, PerceptionError> {
        if x < 0 || y < 0 || x >= w || y >= h {
            return Ok(false);
        }
        Ok(*mask.at_2d::<u8>(y, x).stage("extend ends")? != 0)
    };
    // px: the path from its end inwards; returns the pixels to put before px[0], outermost
    // first (None: leave the end alone)
    let grow = |px: &[(i32, i32)]| -> Result<Option<Vec<(i32, i32)>>, PerceptionError> {
        let j = HOOK_PX;
        let k = tangent_len.max(2).min(px.len() - 1 - j);
        let (e, i) = (px[j], px[j + k]);
        let d = unit(((e.0 - i.0) as f64, (e.1 - i.1) as f64));
        if !on(e.0, e.1)? || !(d.0.is_finite() && d.1.is_finite()) || d == (0.0, 0.0) {
            return Ok(None);
        }
        let tip = silhouette_tip(mask, e, d, max_len as f64 + half_width.ceil() + 1.0, half_width + CORRIDOR_PX)?;
        // from the path's own end (hook included: its pixels stay) to the tip, shortened by
        // half the width
        let o = px[0];
        let (ox, oy) = ((tip.1.0 - o.0) as f64, (tip.1.1 - o.1) as f64);
        let reach = ox.hypot(oy) - half_width;
        if reach < 1.0 || ox * d.0 + oy * d.1 <= 0.0 {
            return Ok(None);
        }
        let dir = unit((ox, oy));
        let mut line = line_pixels(o, (o.0 as f64 + dir.0 * reach, o.1 as f64 + dir.1 * reach));
        line.reverse();
        Ok(Some(line))
    };
    if let Some(head) = grow(&path.pixels)? {
        let added = head.len();
        let mut px = head;
        px.extend_from_slice(&path.pixels);
        path.pixels = px;
        let first = path.crossing_distance[0];
        let mut cd: Vec<f64> = (0..added).map(|k| first + (added - k) as f64).collect();
        cd.extend_from_slice(&path.crossing_distance);
        path.crossing_distance = cd;
        path.gaps.iter_mut().for_each(|g| *g += added);
        path.folds.iter_mut().for_each(|r| *r = r.start + added..r.end + added);
        path.bridged.iter_mut().for_each(|r| *r = r.start + added..r.end + added);
    }
    let rev: Vec<(i32, i32)> = path.pixels.iter().rev().copied().collect();
    if let Some(tail) = grow(&rev)? {
        let last = path.crossing_distance.last().copied().unwrap_or(f64::INFINITY);
        for (k, q) in tail.into_iter().rev().enumerate() {
            path.pixels.push(q);
            path.crossing_distance.push(last + (k + 1) as f64);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ordering::test_masks::mask_of;

    #[test]
    fn ends_are_extended_to_the_mask_end() {
        let m = mask_of(&[(20.0, 50.0), (120.0, 50.0)], 160, 100, 3);
        let mut path = OrderedPath { pixels: (30..=110).map(|x| (x, 50)).collect(), crossing_distance: vec![f64::INFINITY; 81], ..Default::default() };
        extend_ends(&mut path, &m, 20, 8, 1.0).unwrap();
        assert!(path.pixels[0].0 <= 22 && path.pixels.last().unwrap().0 >= 118, "{:?} {:?}", path.pixels[0], path.pixels.last());
        assert_eq!(path.pixels.len(), path.crossing_distance.len());
        assert!(path.pixels.windows(2).all(|w| (w[1].0 - w[0].0).abs() <= 1 && (w[1].1 - w[0].1).abs() <= 1), "a connected path");
    }

    #[test]
    fn a_thinning_hook_at_an_end_does_not_stop_the_extension() {
        // a diagonal thread from (20, 80) to (100, 0); the skeleton stops at (40, 60) with a
        // two-pixel hook sideways, as Zhang–Suen leaves at a tapered end
        let m = mask_of(&[(20.0, 80.0), (100.0, 0.0)], 120, 100, 3);
        let mut pixels = vec![(42, 61), (41, 61)];
        pixels.extend((40..=90).map(|x| (x, 100 - x)));
        let n = pixels.len();
        let mut path = OrderedPath { pixels, crossing_distance: vec![f64::INFINITY; n], ..Default::default() };
        extend_ends(&mut path, &m, 30, 10, 1.0).unwrap();
        let first = path.pixels[0];
        assert!(first.0 <= 24 && (first.0 + first.1 - 100).abs() <= 2, "the head reaches the tip along the thread: {first:?}");
        let old_end = path.pixels.iter().position(|&q| q == (42, 61)).expect("the old end stays");
        assert!(old_end >= 10, "the extension comes before it: {:?}", &path.pixels[..old_end]);
    }
}
