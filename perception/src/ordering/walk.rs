//! The walk over the skeleton graph from the needle end (docs/method.md §1, step 3: the
//! paper orders keypoints by hand; here they are ordered automatically).
//!
//! The thread is one curve through all of its visible pixels, so the walk covers every branch
//! of the skeleton as often as strands run along it: once, or twice where two strands touch and
//! the mask merged them into one band (`strands.rs`: a hairpin folded tighter than the thread
//! is wide, a loop lying against the thread, a shallow crossing). The thread's ends are then
//! the nodes where an odd number of strands arrive (a merged hairpin's fold is not an end).
//! At every crossing the walk continues on the branch with the best direction continuity
//! (largest cosine between the incoming and the outgoing tangent), with the depth of the
//! branches (when known) as a tie-breaker, so that a loop is run through and a crossing is
//! passed straight — among the branches after which the rest of the piece can still be
//! walked (Fleury's rule; only when none is left is a branch that strands others taken).
//! Gaps (occlusions, broken masks) are bridged to the nearest unused end point in the walking
//! direction; longer gaps only where the thread runs on across them on both sides (an
//! occluder); and pieces still left (the thread left the view and came back, or passed under an
//! occluder wider than that) are joined last, nearest first: what nobody saw in between is
//! bridged, and the reliability says so. Two repairs follow: a loop that touches the thread
//! instead of crossing it whose band was not seen as two strands is spliced in (band, loop,
//! band again), and when branches are left unused the walks taking another branch at one
//! crossing are tried and the one covering clearly more of the skeleton wins.

use super::ends::line_pixels;
use super::path::{NeedleEnd, OrderedPath, OrderingConfig};
use super::skeleton::{direction_out, oriented, piece_lengths, pieces, unit, Graph};
use super::strands::StrandInk;
use crate::error::PerceptionError;

/// The automatic ordering of a mask's skeleton. `depth_at` optionally gives a disparity at
/// a pixel (used as a tie-breaker at crossings); `ink` the thread's ink along the skeleton
/// ([`StrandInk::of`]), which says where two strands run merged (without it every branch
/// carries one).
pub fn order_skeleton(
    skel: &[(i32, i32)],
    width: i32,
    height: i32,
    needle: NeedleEnd,
    cfg: &OrderingConfig,
    depth_at: Option<&dyn Fn(i32, i32) -> Option<f64>>,
    ink: Option<&StrandInk>,
) -> Result<OrderedPath, PerceptionError> {
    if skel.len() < 2 {
        return Err(PerceptionError::NoThread { reason: "the thread mask has no skeleton".into() });
    }
    let mut g = Graph::build(skel);
    g.simplify(cfg);
    g.drop_bubbles(BUBBLE_PX);
    if let Some(ink) = ink {
        g.count_strands(ink);
    }
    g.pair_odd_junctions(cfg.band_pair_length);
    // the thread's ends: where an odd number of strands arrive (not the tip of a hairpin's
    // stem, nor the fold of a merged hairpin: a fold in the middle of the thread)
    let ends: Vec<usize> = (0..g.nodes.len()).filter(|&n| g.degree(n) > 0 && g.strand_degree(n) % 2 == 1).collect();
    let start_candidates: Vec<usize> = if ends.is_empty() { (0..g.nodes.len()).filter(|&n| g.degree(n) > 0).collect() } else { ends };
    if start_candidates.is_empty() {
        return Err(PerceptionError::NoThread { reason: "the skeleton has no branches".into() });
    }
    let start = match needle {
        NeedleEnd::NearPixel(u, v) => *start_candidates
            .iter()
            .min_by(|&&a, &&b| {
                let (ca, cb) = (g.centroid(a), g.centroid(b));
                let da = (ca.0 - u).powi(2) + (ca.1 - v).powi(2);
                let db = (cb.0 - u).powi(2) + (cb.1 - v).powi(2);
                da.total_cmp(&db)
            })
            .unwrap_or(&start_candidates[0]),
        NeedleEnd::Auto => return auto_walk(&g, &start_candidates, width, height, cfg, depth_at),
    };
    walk(&g, start, cfg, depth_at)
}

/// Most candidate starts walked when the needle end is not given.
const MAX_START_CANDIDATES: usize = 8;

/// The walk when no needle hint is given (docs/perception.md, departures: the needle end).
/// The thread is one curve, so walked from either of its true ends it needs the least of what
/// nobody saw: gaps jumped, pieces joined across nothing, skeleton left out ([`unseen_px`]).
/// A walk from an end beside a break in the mask runs to one true end first and must then
/// jump back across the thread to the rest (the tail leaving the view and coming back, a
/// break in a thin thread). So every end of a substantial piece is walked, and of the walks
/// within `spur_length` of the least unseen, the one starting farther from the image border
/// is taken: the needle end (the tail usually runs out of view), ties to the smaller x.
fn auto_walk(g: &Graph, candidates: &[usize], width: i32, height: i32, cfg: &OrderingConfig, depth_at: Option<&dyn Fn(i32, i32) -> Option<f64>>) -> Result<OrderedPath, PerceptionError> {
    let border = |c: (i32, i32)| (c.0 as f64).min(c.1 as f64).min(width as f64 - 1.0 - c.0 as f64).min(height as f64 - 1.0 - c.1 as f64);
    let piece_len = piece_lengths(g);
    let best_len = candidates.iter().map(|&n| piece_len[n]).max().unwrap_or(0);
    let mut starts: Vec<usize> = candidates.iter().copied().filter(|&n| piece_len[n] * 2 >= best_len || piece_len[n] >= 2 * cfg.min_piece_length).collect();
    if starts.is_empty() {
        starts = candidates.to_vec();
    }
    // the longest pieces first, so the cap drops specks, not thread
    starts.sort_by(|&a, &b| piece_len[b].cmp(&piece_len[a]).then({
        let c = |n: usize| g.centroid(n);
        border((c(a).0 as i32, c(a).1 as i32)).total_cmp(&border((c(b).0 as i32, c(b).1 as i32)))
    }));
    starts.truncate(MAX_START_CANDIDATES);
    let mut walks = Vec::new();
    let mut err = None;
    for &n in &starts {
        match walk(g, n, cfg, depth_at) {
            Ok(p) => walks.push((unseen_px(&p), p)),
            Err(e) => err = Some(e),
        }
    }
    let least = walks.iter().map(|w| w.0).fold(f64::INFINITY, f64::min);
    let tolerance = cfg.spur_length as f64;
    walks
        .into_iter()
        .filter(|w| w.0 <= least + tolerance)
        .map(|w| w.1)
        .max_by(|a, b| border(a.pixels[0]).total_cmp(&border(b.pixels[0])).then(b.pixels[0].0.cmp(&a.pixels[0].0)))
        .ok_or_else(|| err.unwrap_or(PerceptionError::NoThread { reason: "the skeleton walk found no path".into() }))
}

/// What a walk covers without seeing it (pixels): the jumps across gaps, the lines drawn
/// across joined pieces, and the skeleton it left out.
fn unseen_px(p: &OrderedPath) -> f64 {
    let jumps: f64 = p
        .pixels
        .windows(2)
        .map(|w| (((w[1].0 - w[0].0).pow(2) + (w[1].1 - w[0].1).pow(2)) as f64).sqrt())
        .filter(|&d| d > 1.5)
        .sum();
    let lines: usize = p.bridged.iter().map(|r| r.len()).sum();
    jumps + lines as f64 + p.unwalked_px as f64
}

/// Most alternative walks tried when the greedy walk leaves thread unused.
const MAX_ALTERNATIVE_WALKS: usize = 24;

/// The walk from `start`: greedy (the most direction-continuous branch at each crossing that
/// leaves the rest walkable), and, when that leaves skeleton branches unused, the greedy walks
/// that take another branch at one of its crossings are tried too; the walk covering the most
/// skeleton wins if it covers clearly more (by the larger of 2 × `spur_length` and 5 % of the
/// skeleton), else the greedy one stays.
fn walk(g: &Graph, start: usize, cfg: &OrderingConfig, depth_at: Option<&dyn Fn(i32, i32) -> Option<f64>>) -> Result<OrderedPath, PerceptionError> {
    let total: usize = g.edges.iter().enumerate().filter(|(_, e)| e.alive).map(|(i, e)| e.pixels.len() * strands_of(g, i)).sum();
    let (mut best, decisions) = walk_greedy(g, start, cfg, depth_at, None)?;
    if best.covered >= total {
        best.path.unwalked_px = 0;
        return Ok(best.path);
    }
    let margin = (2 * cfg.spur_length).max(total / 20);
    let mut tried = 0;
    'search: for (k, d) in decisions.iter().enumerate() {
        for &alt in &d.others {
            if tried >= MAX_ALTERNATIVE_WALKS {
                break 'search;
            }
            tried += 1;
            if let Ok((w, _)) = walk_greedy(g, start, cfg, depth_at, Some((k, alt))) {
                // only a clearly longer cover overrides direction continuity: a few pixels
                // more (a spur, a ragged end) are not worth a wrong turn
                if w.covered >= best.covered + margin {
                    best = w;
                }
            }
        }
    }
    best.path.unwalked_px = total.saturating_sub(best.covered);
    Ok(best.path)
}

/// How often the walk runs along branch `e`: its strands (a hairpin's stem once: out and back
/// is one traversal).
fn strands_of(g: &Graph, e: usize) -> usize {
    if g.edges[e].tip { 1 } else { g.edges[e].strands as usize }
}

/// A finished walk and how much of the skeleton (alive branch pixels, by strands) it used.
struct Walk {
    path: OrderedPath,
    covered: usize,
}

/// A crossing where the greedy walk chose: the branches it did not take.
struct Decision {
    others: Vec<usize>,
}

/// Strand traversals left (`left[e]` per branch) that can be reached from `node`.
fn reachable_left(g: &Graph, node: usize, left: &[usize]) -> usize {
    let mut seen = vec![false; g.nodes.len()];
    let mut counted = vec![false; g.edges.len()];
    let mut stack = vec![node];
    seen[node] = true;
    let mut sum = 0;
    while let Some(n) = stack.pop() {
        for &e in &g.nodes[n].edges {
            if left[e] == 0 || !g.edges[e].alive {
                continue;
            }
            if !counted[e] {
                counted[e] = true;
                sum += left[e];
            }
            let o = if g.edges[e].a == n { g.edges[e].b } else { g.edges[e].a };
            if !seen[o] {
                seen[o] = true;
                stack.push(o);
            }
        }
    }
    sum
}

/// The greedy walk; `force` = (k, e): at the k-th crossing with a choice, take branch e.
fn walk_greedy(g: &Graph, start: usize, cfg: &OrderingConfig, depth_at: Option<&dyn Fn(i32, i32) -> Option<f64>>, force: Option<(usize, usize)>) -> Result<(Walk, Vec<Decision>), PerceptionError> {
    let piece_len = piece_lengths(g);
    let piece_of = pieces(g);
    let mut entered = vec![false; g.nodes.len()];
    entered[piece_of[start]] = true;
    let mut decisions: Vec<Decision> = Vec::new();
    // strand traversals left per branch
    let mut left: Vec<usize> = (0..g.edges.len()).map(|e| if g.edges[e].alive { strands_of(g, e) } else { 0 }).collect();
    let mut covered = 0usize;
    let mut out = OrderedPath::default();
    let mut crossings: Vec<usize> = Vec::new();
    let mut node = start;
    let mut incoming: Option<(f64, f64)> = None;
    let mut last_px: Option<(i32, i32)> = None;
    let mut route: Vec<Traversal> = Vec::new();
    let disparity_near = |px: &[(i32, i32)]| -> Option<f64> {
        let f = depth_at?;
        let v: Vec<f64> = px.iter().take(cfg.direction_length.max(3)).filter_map(|p| f(p.0, p.1)).collect();
        if v.is_empty() { None } else { Some(v.iter().sum::<f64>() / v.len() as f64) }
    };
    loop {
        let cands: Vec<usize> = g.nodes[node].edges.iter().copied().filter(|&e| g.edges[e].alive && left[e] > 0).collect();
        let cands: Vec<usize> = { let mut c = cands; c.sort(); c.dedup(); c };
        // Fleury's rule: the branches after which everything left of this piece can still be
        // walked (a tip's stem returns here; a branch run the last time leads on from its far end)
        let here_left = reachable_left(g, node, &left);
        let safe: Vec<usize> = cands
            .iter()
            .copied()
            .filter(|&e| {
                let ed = &g.edges[e];
                let mut l2 = left.clone();
                l2[e] -= 1;
                let far = if ed.tip { node } else if ed.a == node { ed.b } else { ed.a };
                reachable_left(g, far, &l2) == here_left - 1
            })
            .collect();
        let pool: &[usize] = if safe.is_empty() { &cands } else { &safe };
        let next = if pool.is_empty() {
            None
        } else if let Some(din) = incoming {
            let din_disp = disparity_near(&out.pixels.iter().rev().copied().collect::<Vec<_>>());
            let greedy = pool
                .iter()
                .map(|&e| {
                    let px = oriented(g, e, node);
                    let d = direction_out(&px, cfg.direction_length);
                    let mut score = din.0 * d.0 + din.1 * d.1;
                    if let (Some(a), Some(b)) = (din_disp, disparity_near(&px)) {
                        score -= cfg.depth_weight * (a - b).abs();
                    }
                    (e, score)
                })
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|x| x.0);
            if cands.len() > 1 {
                let k = decisions.len();
                decisions.push(Decision { others: cands.iter().copied().filter(|&e| Some(e) != greedy).collect() });
                match force {
                    Some((fk, fe)) if fk == k && cands.contains(&fe) => Some(fe),
                    _ => greedy,
                }
            } else {
                greedy
            }
        } else {
            pool.first().copied()
        };
        if let Some(e) = next {
            left[e] -= 1;
            covered += g.edges[e].pixels.len();
            if g.nodes[node].junction && !out.pixels.is_empty() {
                crossings.push(out.pixels.len());
            }
            let px = oriented(g, e, node);
            let skip = usize::from(last_px == px.first().copied());
            let start_idx = out.pixels.len();
            out.pixels.extend_from_slice(&px[skip..]);
            let ed = &g.edges[e];
            if !ed.tip {
                route.push(Traversal { edge: e, from: node, to: if ed.a == node { ed.b } else { ed.a }, start: start_idx, end: out.pixels.len() });
            }
            let n = out.pixels.len();
            let k = cfg.direction_length.min(n - 1).max(1);
            let (a, b) = (out.pixels[n - 1 - k], out.pixels[n - 1]);
            let heading = unit(((b.0 - a.0) as f64, (b.1 - a.1) as f64));
            last_px = out.pixels.last().copied();
            let far_end = if g.edges[e].a == node { g.edges[e].b } else { g.edges[e].a };
            if g.edges[e].tip && g.edges[e].a != g.edges[e].b && g.degree(far_end) == 1 {
                // out to the fold and back: the walk resumes at the junction, heading away
                // from the tip (the stem's pixels are not repeated: the spline bridges them)
                incoming = Some((-heading.0, -heading.1));
                crossings.push(n);
                continue;
            }
            incoming = Some(heading);
            node = far_end;
            continue;
        }
        // dead end: bridge a gap to the nearest unused end in the walking direction, or, when
        // there is none, to the nearest end of a piece still left
        let here = match last_px {
            Some(p) => p,
            None => break,
        };
        let dir = incoming.unwrap_or((0.0, 0.0));
        let mut best: Option<(usize, f64)> = None;
        let mut leftover: Option<(usize, f64)> = None;
        for n in 0..g.nodes.len() {
            let free = g.nodes[n].edges.iter().filter(|&&e| g.edges[e].alive && left[e] > 0).count();
            if free == 0 || n == node || piece_len[n] < cfg.min_piece_length {
                continue;
            }
            // an end of a strand: one branch left there, or an odd number of strands
            let left_here: usize = g.nodes[n].edges.iter().filter(|&&e| g.edges[e].alive).map(|&e| left[e]).sum();
            if left_here % 2 == 0 && g.degree(n) != 1 {
                continue;
            }
            let c = g.centroid(n);
            let d = (c.0 - here.0 as f64, c.1 - here.1 as f64);
            let dist = (d.0 * d.0 + d.1 * d.1).sqrt();
            if !entered[piece_of[n]] && leftover.is_none_or(|b| dist < b.1) {
                leftover = Some((n, dist));
            }
            if dist > cfg.max_gap.max(cfg.max_occluded_gap) {
                continue;
            }
            let u = unit(d);
            let cosv = u.0 * dir.0 + u.1 * dir.1;
            if cosv < cfg.min_gap_cosine {
                continue;
            }
            if dist > cfg.max_gap {
                // under an occluder: the thread must run on across the gap on both sides
                let Some(&e) = g.nodes[n].edges.iter().find(|&&e| g.edges[e].alive && left[e] > 0) else { continue };
                let onward = direction_out(&oriented(g, e, n), cfg.direction_length);
                if cosv < cfg.min_occluded_gap_cosine || onward.0 * u.0 + onward.1 * u.1 < cfg.min_occluded_gap_cosine {
                    continue;
                }
            }
            let cost = dist * (2.0 - cosv);
            if best.is_none_or(|b| cost < b.1) {
                best = Some((n, cost));
            }
        }
        // a piece not entered yet is thread too (the view or an occluder cut it off): joined
        // last, when it is substantial (not a speck of noise); branches left in a piece
        // already walked are not jumped to across nothing
        let leftover = leftover.filter(|&(n, _)| cfg.join_left_pieces && piece_len[n] >= 2 * cfg.min_piece_length);
        let joined = best.is_none() && leftover.is_some();
        match best.or(leftover) {
            Some((n, _)) => {
                out.gaps.push(out.pixels.len());
                if joined {
                    // nothing to follow across: a straight line to the piece (no depth there)
                    let line = line_pixels(here, g.centroid(n));
                    let line = &line[..line.len().saturating_sub(1)];
                    let at = out.pixels.len();
                    out.pixels.extend_from_slice(line);
                    out.bridged.push(at..out.pixels.len());
                }
                entered[piece_of[n]] = true;
                node = n;
                last_px = None;
                // keep the incoming direction across the gap
            }
            None => break,
        }
    }
    if out.pixels.len() < 2 {
        return Err(PerceptionError::NoThread { reason: "the skeleton walk found no path".into() });
    }
    let mut used: Vec<bool> = (0..g.edges.len()).map(|e| g.edges[e].alive && left[e] < strands_of(g, e)).collect();
    covered += splice_passed_loops(g, &mut used, &mut route, &mut out, &mut crossings);
    // crossing distance along the path
    let n = out.pixels.len();
    out.crossing_distance = vec![f64::INFINITY; n];
    for &c in &crossings {
        for (i, d) in out.crossing_distance.iter_mut().enumerate() {
            let di = (i as f64 - c as f64).abs();
            if di < *d {
                *d = di;
            }
        }
    }
    Ok((Walk { path: out, covered }, decisions))
}

/// One edge as the walk traversed it: `out.pixels[start..end]`, from node `from` to `to`.
#[derive(Debug, Clone, Copy)]
struct Traversal {
    edge: usize,
    from: usize,
    to: usize,
    start: usize,
    end: usize,
}

/// Branches between the same two junctions that stay this close (pixels) are a hole in the
/// mask, not a loop.
const BUBBLE_PX: f64 = 6.0;

/// Loops the greedy walk passed by. Where a thread's loop touches the thread itself (strands
/// side by side instead of crossing), the mask merges the two strands into one band and the
/// skeleton has two branches between the same two junctions: the band and the rest of the
/// loop. Both continue the incoming direction about equally well, and the walk takes one and
/// leaves the other. But the thread is one curve through every branch: with junctions of
/// degree 3 at both ends, it runs band → loop → band (the band carries both strands). So for
/// every unused branch e between the junctions u, v of a branch f the walk took (u → v), the
/// walk's f is replaced by f, e back (v → u), f again, where f is the shorter of the two, or
/// by e, f back, e when e is the shorter. An unused branch from a visited junction back to
/// itself is inserted where the walk passed that junction. Two branches that never get more
/// than `BUBBLE_PX` apart are one strand around a hole in the mask: the walked one stays.
fn splice_passed_loops(g: &Graph, used: &mut [bool], route: &mut [Traversal], out: &mut OrderedPath, crossings: &mut Vec<usize>) -> usize {
    let mut added_px = 0;
    for (e, ed) in g.edges.iter().enumerate() {
        if used[e] || !ed.alive || ed.tip || !g.nodes[ed.a].junction || !g.nodes[ed.b].junction {
            continue;
        }
        // the walk's traversal to replace (or, for a loop back to one junction, to insert
        // after) and the pieces of the new stretch
        let (ti, replace, pieces) = if ed.a == ed.b {
            let Some(ti) = route.iter().position(|t| t.to == ed.a) else { continue };
            (ti, false, vec![oriented(g, e, ed.a)])
        } else {
            let Some(ti) = route.iter().position(|t| t.edge != e && ((t.from == ed.a && t.to == ed.b) || (t.from == ed.b && t.to == ed.a))) else { continue };
            let (u, v, f) = (route[ti].from, route[ti].to, route[ti].edge);
            // two branches never farther apart than a few pixels are one strand around a hole
            // in the mask, not a loop: the walked one stands for both
            let apart = ed.pixels.iter().map(|p| g.edges[f].pixels.iter().map(|q| (p.0 - q.0).pow(2) + (p.1 - q.1).pow(2)).min().unwrap_or(0)).max().unwrap_or(0);
            if (apart as f64).sqrt() <= BUBBLE_PX {
                used[e] = true;
                added_px += ed.pixels.len();
                continue;
            }
            let (short, long) = if g.edges[f].pixels.len() <= ed.pixels.len() { (f, e) } else { (e, f) };
            (ti, true, vec![oriented(g, short, u), oriented(g, long, v), oriented(g, short, u)])
        };
        used[e] = true;
        added_px += ed.pixels.len();
        let t = route[ti];
        let (at, old_len) = if replace { (t.start, t.end - t.start) } else { (t.end, 0) };
        let mut px: Vec<(i32, i32)> = Vec::new();
        let mut joints = Vec::new();
        let mut prev = if at > 0 { out.pixels.get(at - 1).copied() } else { None };
        for piece in &pieces {
            if !px.is_empty() {
                joints.push(at + px.len());
            }
            let skip = usize::from(prev == piece.first().copied());
            px.extend_from_slice(&piece[skip..]);
            prev = px.last().copied();
        }
        let added = px.len() as isize - old_len as isize;
        let new_len = px.len();
        out.pixels.splice(at..at + old_len, px);
        let shift = |i: &mut usize| {
            if *i >= at + old_len {
                *i = (*i as isize + added) as usize;
            }
        };
        for r in route.iter_mut() {
            shift(&mut r.start);
            shift(&mut r.end);
        }
        route[ti].end = if replace { at + new_len } else { route[ti].end };
        out.gaps.iter_mut().for_each(shift);
        crossings.iter_mut().for_each(shift);
        for r in out.bridged.iter_mut() {
            let (mut a, mut b) = (r.start, r.end);
            shift(&mut a);
            shift(&mut b);
            *r = a..b;
        }
        // the junctions passed inside the new stretch are crossings of the path too
        crossings.push(at);
        crossings.extend(joints);
        crossings.push(at + new_len);
    }
    added_px
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ordering::skeleton::skeletonize;
    use crate::ordering::test_masks::mask_of;
    use opencv::core::{self, Mat, Point, Scalar};

    /// An open figure-eight (lemniscate of Gerono, t from −π/2+ε to 3π/2−ε): one crossing.
    fn figure_eight() -> Vec<(f64, f64)> {
        let n = 400;
        let (a, b, cx, cy) = (70.0, 90.0, 100.0, 110.0);
        (0..=n)
            .map(|i| {
                let t = -std::f64::consts::FRAC_PI_2 + 0.25 + (2.0 * std::f64::consts::PI - 0.5) * i as f64 / n as f64;
                (cx + a * (2.0 * t).sin() * 0.5, cy + b * t.sin())
            })
            .collect()
    }

    #[test]
    fn figure_eight_is_walked_through_its_crossing() {
        let curve = figure_eight();
        let m = mask_of(&curve, 200, 220, 3);
        let (skel, _) = skeletonize(&m).unwrap();
        let start = curve[0];
        let path = order_skeleton(&skel, 200, 220, NeedleEnd::NearPixel(start.0, start.1), &OrderingConfig::default(), None, None).unwrap();
        // every path pixel is near the curve, and the curve parameter of consecutive path
        // pixels increases monotonically (the crossing was passed straight, not turned at)
        let param = |p: (i32, i32)| -> (usize, f64) {
            curve.iter().enumerate().map(|(i, c)| (i, (c.0 - p.0 as f64).powi(2) + (c.1 - p.1 as f64).powi(2))).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap()
        };
        let mut last = 0usize;
        let mut back = 0;
        for &p in &path.pixels {
            let (i, d2) = param(p);
            assert!(d2 < 9.0, "pixel {p:?} off the curve");
            // near the crossing the nearest curve point may belong to the other strand
            let near_cross = (p.0 - 100).abs() < 6 && (p.1 - 110).abs() < 6;
            if !near_cross {
                if i + 10 < last {
                    back += 1;
                }
                last = last.max(i);
            }
        }
        assert_eq!(back, 0, "the walk went backwards along the curve");
        assert!(last > 380, "the walk did not reach the far end: {last}");
        assert!(path.crossing_distance.contains(&0.0), "crossing not recorded");
        // starting from the other end reverses the order
        let end = *curve.last().unwrap();
        let rev = order_skeleton(&skel, 200, 220, NeedleEnd::NearPixel(end.0, end.1), &OrderingConfig::default(), None, None).unwrap();
        let f = rev.pixels[0];
        assert!(((f.0 as f64 - end.0).powi(2) + (f.1 as f64 - end.1).powi(2)).sqrt() < 6.0);
    }

    #[test]
    fn hairpin_fold_is_walked_to_its_tip() {
        // a thread folded back tighter than it is wide: the strands merge into one blob over
        // the last pixels before the fold at (50, 60), which thinning turns into a Y
        let curve = [(42.0, 10.0), (50.0, 60.0), (58.0, 10.0)];
        let m = mask_of(&curve, 100, 80, 3);
        let (skel, _) = skeletonize(&m).unwrap();
        let walk_with = |cosine: f64| {
            let cfg = OrderingConfig { hairpin_arm_cosine: cosine, ..Default::default() };
            order_skeleton(&skel, 100, 80, NeedleEnd::NearPixel(42.0, 10.0), &cfg, None, None).unwrap()
        };
        let deepest = |p: &OrderedPath| p.pixels.iter().map(|q| q.1).max().unwrap();
        let path = walk_with(OrderingConfig::default().hairpin_arm_cosine);
        // from one arm's end, down to the fold, up the other arm
        let (first, last) = (path.pixels[0], *path.pixels.last().unwrap());
        assert!(first.0 < 46 && first.1 < 14, "starts at {first:?}");
        assert!(last.0 > 54 && last.1 < 14, "ends at {last:?}");
        assert!(deepest(&path) >= 58, "the walk turned {} px before the fold", 60 - deepest(&path));
        // the fold's pixels come once, between the two arms, and the order stays monotone:
        // down to the tip, then up
        let tip = path.pixels.iter().position(|q| q.1 == deepest(&path)).unwrap();
        assert!(path.pixels[..tip].windows(2).all(|w| w[1].1 >= w[0].1 - 1));
        assert!(path.pixels[tip + 1..].windows(2).all(|w| w[1].1 <= w[0].1 + 1));
        // without the rule, the greedy walk runs into the stem and stops at the fold; the
        // search for a walk that covers the thread then takes the second arm, but it turns at
        // the Y, short of the fold
        let short_cut = walk_with(2.0);
        assert!(short_cut.pixels.last().unwrap().1 < 14, "both arms: {:?}", short_cut.pixels.last());
        assert!(deepest(&short_cut) < deepest(&path) - 3, "{} against {}", deepest(&short_cut), deepest(&path));
    }

    #[test]
    fn gap_is_bridged_and_auto_end_rule() {
        // a line with a 12-px gap; it touches the right border, so the needle is at the left
        let mut pts = vec![(20.0, 50.0), (90.0, 52.0)];
        let m1 = mask_of(&pts, 200, 100, 3);
        pts = vec![(102.0, 52.0), (199.0, 55.0)];
        let m2 = mask_of(&pts, 200, 100, 3);
        let mut m = Mat::default();
        core::bitwise_or_def(&m1, &m2, &mut m).unwrap();
        let (skel, _) = skeletonize(&m).unwrap();
        let path = order_skeleton(&skel, 200, 100, NeedleEnd::Auto, &OrderingConfig::default(), None, None).unwrap();
        assert!(path.pixels[0].0 < 25, "{:?}", path.pixels[0]);
        assert!(path.pixels.last().unwrap().0 > 190);
        assert_eq!(path.gaps.len(), 1);
    }

    /// The tail leaves the view at the left border and comes back in at the top left corner
    /// (docs/perception.md, the needle end): walked from the border end, the walk reaches the
    /// needle and must jump back across the image to the corner piece; from the needle end it
    /// runs to the border and joins the corner piece beside it. The needle end is chosen.
    #[test]
    fn the_needle_end_is_the_start_of_the_walk_that_sees_the_most() {
        let mut m = Mat::default();
        core::bitwise_or_def(&mask_of(&[(150.0, 60.0), (80.0, 62.0), (0.0, 60.0)], 200, 100, 3), &mask_of(&[(0.0, 25.0), (20.0, 10.0), (35.0, 0.0)], 200, 100, 3), &mut m).unwrap();
        let (skel, _) = skeletonize(&m).unwrap();
        let path = order_skeleton(&skel, 200, 100, NeedleEnd::Auto, &OrderingConfig::default(), None, None).unwrap();
        assert!(path.pixels[0].0 > 140, "walk starts at {:?}", path.pixels[0]);
        assert_eq!(path.bridged.len(), 1, "the corner piece is joined once");
        let last = *path.pixels.last().unwrap();
        assert!(last.0 < 40 && last.1 < 30, "ends in the corner piece, at {last:?}");
    }

    /// A thread passing under an occluder: two pieces 100 px apart in line are joined; when the
    /// far piece leaves at a right angle (no thread runs on like that) they are not.
    #[test]
    fn a_long_gap_is_bridged_only_where_the_thread_runs_on_across_it() {
        let walk = |far: &[(f64, f64)]| {
            let m1 = mask_of(&[(10.0, 50.0), (90.0, 50.0)], 320, 200, 3);
            let m2 = mask_of(far, 320, 200, 3);
            let mut m = Mat::default();
            core::bitwise_or_def(&m1, &m2, &mut m).unwrap();
            let (skel, _) = skeletonize(&m).unwrap();
            order_skeleton(&skel, 320, 200, NeedleEnd::NearPixel(10.0, 50.0), &OrderingConfig::default(), None, None).unwrap()
        };
        let joined = walk(&[(190.0, 52.0), (300.0, 55.0)]);
        assert_eq!(joined.gaps.len(), 1);
        assert!(joined.pixels.last().unwrap().0 > 290, "{:?}", joined.pixels.last());
        // a far piece leaving at a right angle is not bridged as an occlusion; it is thread
        // too, so it is joined last by a line nobody saw (no depth), or, with that off, left out
        let apart = walk(&[(190.0, 52.0), (190.0, 190.0)]);
        assert_eq!(apart.bridged.len(), 1, "{:?}", apart.pixels.last());
        let apart_left = {
            let (a, b) = (mask_of(&[(10.0, 50.0), (90.0, 50.0)], 320, 200, 3), mask_of(&[(190.0, 52.0), (190.0, 190.0)], 320, 200, 3));
            let mut m = Mat::default();
            core::bitwise_or_def(&a, &b, &mut m).unwrap();
            let (skel, _) = skeletonize(&m).unwrap();
            order_skeleton(&skel, 320, 200, NeedleEnd::NearPixel(10.0, 50.0), &OrderingConfig { join_left_pieces: false, ..Default::default() }, None, None).unwrap()
        };
        assert!(apart_left.gaps.is_empty() && apart_left.pixels.iter().all(|p| p.0 < 100) && apart_left.unwalked_px > 100, "{:?}", apart_left.pixels.last());
        assert!(joined.bridged.is_empty(), "an occlusion gap is not a line nobody saw");
        // the same in-line pieces with long gaps switched off
        let m = {
            let (a, b) = (mask_of(&[(10.0, 50.0), (90.0, 50.0)], 320, 200, 3), mask_of(&[(190.0, 52.0), (300.0, 55.0)], 320, 200, 3));
            let mut m = Mat::default();
            core::bitwise_or_def(&a, &b, &mut m).unwrap();
            m
        };
        let (skel, _) = skeletonize(&m).unwrap();
        let cfg = OrderingConfig { max_occluded_gap: 0.0, join_left_pieces: false, ..Default::default() };
        assert!(order_skeleton(&skel, 320, 200, NeedleEnd::NearPixel(10.0, 50.0), &cfg, None, None).unwrap().gaps.is_empty());
    }

    #[test]
    fn empty_skeleton_is_no_thread() {
        let e = order_skeleton(&[], 10, 10, NeedleEnd::Auto, &OrderingConfig::default(), None, None).unwrap_err();
        assert!(e.to_string().contains("no thread found"));
    }

    #[test]
    fn a_loop_that_touches_its_own_thread_is_run_through() {
        // a thread down x = 100 that makes a loop (radius 30) touching itself on the way: the
        // two strands merge where the loop meets the line, and the loop's far side must be in
        // the path, not skipped as the walk's more direction-continuous shortcut
        let line: Vec<(f64, f64)> = vec![(100.0, 10.0), (100.0, 200.0)];
        let circle: Vec<(f64, f64)> = (0..=96).map(|k| { let a = std::f64::consts::TAU * k as f64 / 96.0; (130.0 - 30.0 * a.cos(), 100.0 + 30.0 * a.sin()) }).collect();
        let (a, b) = (mask_of(&line, 240, 220, 3), mask_of(&circle, 240, 220, 3));
        let mut m = Mat::default();
        core::bitwise_or_def(&a, &b, &mut m).unwrap();
        let (skel, _) = skeletonize(&m).unwrap();
        let path = order_skeleton(&skel, 240, 220, NeedleEnd::NearPixel(100.0, 10.0), &OrderingConfig::default(), None, None).unwrap();
        let near = |p: (i32, i32), q: (f64, f64)| ((p.0 as f64 - q.0).powi(2) + (p.1 as f64 - q.1).powi(2)).sqrt() <= 2.5;
        assert!(path.pixels.iter().any(|&p| near(p, (160.0, 100.0))), "the loop's far side is in the path");
        assert!(near(path.pixels[0], (100.0, 11.0)) && near(*path.pixels.last().unwrap(), (100.0, 199.0)), "end to end: {:?} … {:?}", path.pixels[0], path.pixels.last());
        assert!(path.pixels.len() >= 330, "{} px: line and loop", path.pixels.len());
        assert!(path.gaps.is_empty());
    }

    #[test]
    fn a_hole_in_the_mask_is_one_strand() {
        // a thick strand with a small hole: the skeleton goes round it on both sides; the
        // path takes one side, once
        let mut m = Mat::new_rows_cols_with_default(60, 200, core::CV_8U, Scalar::all(0.0)).unwrap();
        opencv::imgproc::line(&mut m, Point::new(10, 30), Point::new(190, 30), Scalar::all(255.0), 7, opencv::imgproc::LINE_8, 0).unwrap();
        opencv::imgproc::circle(&mut m, Point::new(100, 30), 1, Scalar::all(0.0), -1, opencv::imgproc::LINE_8, 0).unwrap();
        let (skel, _) = skeletonize(&m).unwrap();
        let path = order_skeleton(&skel, 200, 60, NeedleEnd::NearPixel(10.0, 30.0), &OrderingConfig::default(), None, None).unwrap();
        assert!(path.pixels.len() <= 200, "{} px for a 180-px strand", path.pixels.len());
        let xs: Vec<i32> = path.pixels.iter().map(|p| p.0).collect();
        assert!(xs.windows(2).all(|w| w[1] >= w[0]), "no going back");
    }

    #[test]
    fn the_walk_does_not_strand_the_long_part_of_the_thread() {
        // from a short end, a junction where a short branch runs straight on and the long
        // rest of the thread bends away at 50°: direction continuity alone takes the short
        // branch and strands 300 px; the walk covering the thread takes the long one
        let stub = vec![(20.0, 100.0), (40.0, 100.0)];
        let short = vec![(40.0, 100.0), (80.0, 100.0)];
        let long = vec![(40.0, 100.0), (40.0 + 300.0 * 50f64.to_radians().cos(), 100.0 + 300.0 * 50f64.to_radians().sin())];
        let mut m = mask_of(&stub, 320, 340, 3);
        for p in [&short, &long] {
            let o = mask_of(p, 320, 340, 3);
            let mut u = Mat::default();
            core::bitwise_or_def(&m, &o, &mut u).unwrap();
            m = u;
        }
        let (skel, _) = skeletonize(&m).unwrap();
        let path = order_skeleton(&skel, 320, 340, NeedleEnd::NearPixel(20.0, 100.0), &OrderingConfig::default(), None, None).unwrap();
        let last = *path.pixels.last().unwrap();
        assert!(last.1 > 300, "the path ends at the long branch's end, not at {last:?}");
    }
}
