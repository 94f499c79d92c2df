//! Ordering of thread pixels from the needle end to the tail (METHOD §1.3).
//!
//! The paper orders keypoints by hand; here the mask is thinned (Zhang–Suen, OpenCV
//! ximgproc) into a one-pixel skeleton, turned into a graph (end points, junction clusters,
//! branches), cleaned (short spurs pruned, junction pairs joined by a short branch merged into
//! one crossing), and walked from the needle end: at every crossing the walk continues on the
//! branch with the best direction continuity (largest cosine between the incoming and the
//! outgoing tangent), with the depth of the branches (when known) as a tie-breaker, so that a
//! loop is run through and a crossing is passed straight. Gaps (occlusions, broken masks) are
//! bridged to the nearest unused end point in the walking direction. The thread is one curve
//! through all of its visible pixels, so two repairs follow the greedy walk: a loop that
//! touches the thread instead of crossing it (its two strands merged into one band between
//! two junctions) is spliced in (band, loop, band again), and when branches are left unused the
//! walks taking another branch at one crossing are tried and the one covering clearly more of
//! the skeleton wins.
//!
//! Which end is the needle: the end point nearest a pixel hint when one is given; otherwise
//! the default rule: the end point farthest from the image border (the tail usually runs out of
//! view or lies loose at the edge; the needle is in view), ties broken by the smaller x.
//! A manual ordering (a file of 2D pixel waypoints, "u v" or "u,v" per line, as the paper did)
//! replaces the automatic walk.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use opencv::core::{self, Mat, Rect};
use opencv::prelude::*;

use super::error::{CvContext, PerceptionError};

/// Parameters of the skeleton walk (pixels).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OrderingConfig {
    /// Spurs (end point → junction) shorter than this are pruned.
    pub spur_length: usize,
    /// Junctions joined by a branch shorter than this are one crossing.
    pub crossing_merge_length: usize,
    /// Pixels along a branch used to measure its direction at a crossing.
    pub direction_length: usize,
    /// Largest gap bridged between skeleton pieces.
    pub max_gap: f64,
    /// Weight of the depth difference (in disparity pixels) against the direction cosine when
    /// choosing a branch at a crossing.
    pub depth_weight: f64,
    /// Gaps are bridged only to skeleton pieces at least this long (pixels): noise specks
    /// are not thread.
    pub min_piece_length: usize,
    /// Smallest cosine between the walking direction and the jump across a gap.
    pub min_gap_cosine: f64,
    /// Largest gap bridged where the thread passes under an occluder (an instrument, gauze):
    /// gaps longer than `max_gap` and up to this are bridged only when both ends point across
    /// the gap (`min_occluded_gap_cosine`); 0 = never.
    pub max_occluded_gap: f64,
    /// Smallest cosine between the jump across a long gap and, on both sides, the thread's
    /// direction at the gap (walking direction in, the far piece's direction out).
    pub min_occluded_gap_cosine: f64,
    /// A spur is the stem of a hairpin (kept and walked to the fold, not pruned) when the two
    /// other branches at its junction leave with at least this direction cosine and the spur
    /// points away from both (> 1 = never).
    pub hairpin_arm_cosine: f64,
    /// Longest extension (pixels) of a path end to the tip of the thread's silhouette, where
    /// thinning stopped short of it ([`extend_ends`]; 0 = off).
    pub end_extension: usize,
    /// Longest extension (pixels) of a sharp fold to its tip, where thinning cut the corner
    /// ([`super::fold_tips::extend_folds`]; 0 = off).
    pub fold_extension: usize,
}

impl Default for OrderingConfig {
    fn default() -> Self {
        Self { spur_length: 10, crossing_merge_length: 10, direction_length: 10, max_gap: 40.0, depth_weight: 0.1, min_piece_length: 15, min_gap_cosine: 0.0, max_occluded_gap: 160.0, min_occluded_gap_cosine: 0.5, hairpin_arm_cosine: -0.25, end_extension: 20, fold_extension: 20 }
    }
}

/// An ordered chain of skeleton pixels from the needle end, with crossing proximity.
#[derive(Debug, Clone, Default)]
pub struct OrderedPath {
    /// Pixel (x, y) of each step, needle end first.
    pub pixels: Vec<(i32, i32)>,
    /// Distance (pixels along the path) to the nearest crossing, per step (∞ when none).
    pub crossing_distance: Vec<f64>,
    /// Indices where a gap was bridged (the path jumps between pieces before this index).
    pub gaps: Vec<usize>,
    /// Index ranges routed through the tip of a fold where two strands touch
    /// ([`super::fold_tips::extend_folds`]): straight lines on the modelled centre line.
    pub folds: Vec<std::ops::Range<usize>>,
}

/// Where the needle is, for choosing the start of the walk.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub enum NeedleEnd {
    /// The default rule (see the module doc).
    #[default]
    Auto,
    /// The end nearest this left-image pixel (u, v).
    NearPixel(f64, f64),
}

#[derive(Debug, Clone)]
struct Node {
    pixels: Vec<(i32, i32)>,
    edges: Vec<usize>,
    junction: bool,
}

#[derive(Debug, Clone)]
struct Edge {
    a: usize,
    b: usize,
    pixels: Vec<(i32, i32)>, // from node a to node b
    alive: bool,
    /// A short branch to the tip of a hairpin (see [`Graph::simplify`]): walked out to the
    /// tip, then the walk resumes at its junction.
    tip: bool,
}

struct Graph {
    nodes: Vec<Node>,
    edges: Vec<Edge>,
}

const NB8: [(i32, i32); 8] = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)];

/// One-pixel skeleton of a mask, as a set of (x, y) in image coordinates.
pub fn skeletonize(mask: &Mat) -> Result<(Vec<(i32, i32)>, Rect), PerceptionError> {
    let mut nz = core::Vector::<core::Point>::new();
    core::find_non_zero(mask, &mut nz).stage("skeleton")?;
    if nz.is_empty() {
        return Ok((Vec::new(), Rect::default()));
    }
    let bb = opencv::imgproc::bounding_rect(&nz).stage("skeleton")?;
    let pad = 2;
    let x0 = (bb.x - pad).max(0);
    let y0 = (bb.y - pad).max(0);
    let x1 = (bb.x + bb.width + pad).min(mask.cols());
    let y1 = (bb.y + bb.height + pad).min(mask.rows());
    let roi = Rect::new(x0, y0, x1 - x0, y1 - y0);
    let (w, h) = (roi.width as usize, roi.height as usize);
    let mut img = vec![0u8; w * h];
    for y in 0..h {
        let row = mask.at_row::<u8>(y as i32 + y0).stage("skeleton")?;
        for x in 0..w {
            // `thinning` scales the input by 1/255 with rounding: ≥ 128 is foreground
            img[y * w + x] = u8::from(row[x + x0 as usize] >= 128);
        }
    }
    zhang_suen(&mut img, w, h);
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if img[y * w + x] != 0 {
                out.push((x as i32 + x0, y as i32 + y0));
            }
        }
    }
    Ok((out, roi))
}

/// Zhang–Suen thinning of a 0/1 image in place, the same result as OpenCV's
/// `ximgproc::thinning(THINNING_ZHANGSUEN)` (pixels on the image border are never removed; each
/// sub-iteration marks from the image as it was at its start, then removes the marks; repeated
/// until a full iteration removes nothing), visiting only foreground pixels.
fn zhang_suen(img: &mut [u8], w: usize, h: usize) {
    if w < 3 || h < 3 {
        return;
    }
    let mut fg: Vec<usize> = (0..w * h).filter(|&i| img[i] != 0 && i % w != 0 && i % w != w - 1 && i / w != 0 && i / w != h - 1).collect();
    let mut marked = Vec::new();
    loop {
        let mut changed = false;
        for iter in 0..2 {
            marked.clear();
            for &i in &fg {
                let p2 = img[i - w];
                let p3 = img[i - w + 1];
                let p4 = img[i + 1];
                let p5 = img[i + w + 1];
                let p6 = img[i + w];
                let p7 = img[i + w - 1];
                let p8 = img[i - 1];
                let p9 = img[i - w - 1];
                let ring = [p2, p3, p4, p5, p6, p7, p8, p9, p2];
                let a = ring.windows(2).filter(|q| q[0] == 0 && q[1] == 1).count();
                let b: u32 = ring[..8].iter().map(|&q| q as u32).sum();
                let (m1, m2) = if iter == 0 { (p2 * p4 * p6, p4 * p6 * p8) } else { (p2 * p4 * p8, p2 * p6 * p8) };
                if a == 1 && (2..=6).contains(&b) && m1 == 0 && m2 == 0 {
                    marked.push(i);
                }
            }
            if !marked.is_empty() {
                changed = true;
                for &i in &marked {
                    img[i] = 0;
                }
                fg.retain(|&i| img[i] != 0);
            }
        }
        if !changed {
            break;
        }
    }
}

impl Graph {
    /// Build the graph of a skeleton pixel set. Diagonal links are dropped where a common
    /// 4-neighbour exists, so staircases are simple chains.
    fn build(pix: &[(i32, i32)]) -> Graph {
        let set: HashSet<(i32, i32)> = pix.iter().copied().collect();
        let nbrs = |p: (i32, i32)| -> Vec<(i32, i32)> {
            let mut v = Vec::with_capacity(4);
            for (dx, dy) in NB8 {
                let q = (p.0 + dx, p.1 + dy);
                if !set.contains(&q) {
                    continue;
                }
                if dx != 0 && dy != 0 && (set.contains(&(p.0 + dx, p.1)) || set.contains(&(p.0, p.1 + dy))) {
                    continue;
                }
                v.push(q);
            }
            v
        };
        let adj: HashMap<(i32, i32), Vec<(i32, i32)>> = pix.iter().map(|&p| (p, nbrs(p))).collect();
        // nodes: degree != 2; cluster adjacent junction pixels
        let mut node_of: HashMap<(i32, i32), usize> = HashMap::new();
        let mut nodes: Vec<Node> = Vec::new();
        let mut sorted: Vec<(i32, i32)> = pix.to_vec();
        sorted.sort_by_key(|p| (p.1, p.0));
        for &p in &sorted {
            let d = adj[&p].len();
            if d == 2 || d == 0 || node_of.contains_key(&p) {
                continue;
            }
            let id = nodes.len();
            let junction = d >= 3;
            let mut members = vec![p];
            node_of.insert(p, id);
            if junction {
                let mut stack = vec![p];
                while let Some(c) = stack.pop() {
                    for (dx, dy) in NB8 {
                        let q = (c.0 + dx, c.1 + dy);
                        if let Some(a) = adj.get(&q)
                            && a.len() >= 3
                            && !node_of.contains_key(&q)
                        {
                            node_of.insert(q, id);
                            members.push(q);
                            stack.push(q);
                        }
                    }
                }
            }
            nodes.push(Node { pixels: members, edges: Vec::new(), junction });
        }
        // cycles without nodes: make one pixel an end point of each
        let mut visited: HashSet<(i32, i32)> = HashSet::new();
        let mut edges: Vec<Edge> = Vec::new();
        let mut seen_pairs: HashSet<((i32, i32), (i32, i32))> = HashSet::new();
        let trace = |start: (i32, i32), first: (i32, i32), visited: &mut HashSet<(i32, i32)>, node_of: &HashMap<(i32, i32), usize>| -> Vec<(i32, i32)> {
            let mut path = vec![start, first];
            let (mut prev, mut cur) = (start, first);
            while !node_of.contains_key(&cur) {
                visited.insert(cur);
                let next = adj[&cur].iter().copied().find(|&q| q != prev && (node_of.contains_key(&q) || !visited.contains(&q)));
                match next {
                    Some(n) => {
                        prev = cur;
                        cur = n;
                        path.push(cur);
                    }
                    None => break,
                }
            }
            path
        };
        for nid in 0..nodes.len() {
            let members = nodes[nid].pixels.clone();
            for &p in &members {
                for &q in &adj[&p] {
                    if node_of.get(&q) == Some(&nid) || visited.contains(&q) {
                        continue;
                    }
                    if let Some(&other) = node_of.get(&q) {
                        if !seen_pairs.insert((p.min(q), p.max(q))) {
                            continue;
                        }
                        edges.push(Edge { a: nid, b: other, pixels: vec![p, q], alive: true, tip: false });
                        continue;
                    }
                    let path = trace(p, q, &mut visited, &node_of);
                    let last = *path.last().unwrap_or(&p);
                    let b = node_of.get(&last).copied().unwrap_or(nid);
                    edges.push(Edge { a: nid, b, pixels: path, alive: true, tip: false });
                }
            }
        }
        // closed loops of degree-2 pixels (no node): open them at their first pixel
        for &p in &sorted {
            if adj[&p].len() == 2 && !visited.contains(&p) && !node_of.contains_key(&p) {
                let id = nodes.len();
                nodes.push(Node { pixels: vec![p], edges: Vec::new(), junction: false });
                node_of.insert(p, id);
                let q = adj[&p][0];
                let path = trace(p, q, &mut visited, &node_of);
                edges.push(Edge { a: id, b: id, pixels: path, alive: true, tip: false });
            }
        }
        for (i, e) in edges.iter().enumerate() {
            nodes[e.a].edges.push(i);
            if e.b != e.a {
                nodes[e.b].edges.push(i);
            } else {
                nodes[e.a].edges.push(i);
            }
        }
        Graph { nodes, edges }
    }

    fn degree(&self, n: usize) -> usize {
        self.nodes[n].edges.iter().filter(|&&e| self.edges[e].alive).count()
    }

    fn centroid(&self, n: usize) -> (f64, f64) {
        let p = &self.nodes[n].pixels;
        let k = p.len().max(1) as f64;
        (p.iter().map(|q| q.0 as f64).sum::<f64>() / k, p.iter().map(|q| q.1 as f64).sum::<f64>() / k)
    }

    /// Whether spur `e` at junction `j` is the tip of a hairpin: where a thread folds back on
    /// itself tighter than it is wide, the two strands merge into one blob near the fold and
    /// thinning turns the blob into a Y — two arms leaving the junction side by side and a
    /// short stem running the other way to the fold. That stem is thread, not a spur.
    fn is_hairpin_tip(&self, e: usize, j: usize, cfg: &OrderingConfig) -> bool {
        let others: Vec<usize> = self.nodes[j].edges.iter().copied().filter(|&o| o != e && self.edges[o].alive).collect();
        if others.len() != 2 || others[0] == others[1] {
            return false;
        }
        let k = cfg.direction_length;
        let ds = direction_out(&oriented(self, e, j), k);
        let d1 = direction_out(&oriented(self, others[0], j), k);
        let d2 = direction_out(&oriented(self, others[1], j), k);
        let cos = |a: (f64, f64), b: (f64, f64)| a.0 * b.0 + a.1 * b.1;
        // both arms long enough to have a direction, turning back by at least ~75° between
        // them, and the stem pointing away from both (the bisector of a fold of θ makes
        // −cos(θ/2) ≤ −0.6 with each arm)
        let long = others.iter().all(|&o| self.edges[o].pixels.len() >= cfg.spur_length);
        long && cos(d1, d2) >= cfg.hairpin_arm_cosine && cos(ds, d1) <= -0.5 && cos(ds, d2) <= -0.5
    }

    fn simplify(&mut self, cfg: &OrderingConfig) {
        // 1. mark the stems of hairpins (also when longer than a spur: where the strands
        // merge over a longer stretch, a walk into the stem must come back out), up to twice
        // the spur length: a longer branch is a strand of its own (a free end lying back
        // along the thread)
        if cfg.hairpin_arm_cosine <= 1.0 {
            for e in 0..self.edges.len() {
                let (a, b) = (self.edges[e].a, self.edges[e].b);
                if !self.edges[e].alive || a == b || self.edges[e].pixels.len() > 2 * cfg.spur_length {
                    continue;
                }
                let junction = match (self.degree(a), self.degree(b)) {
                    (1, 3) => b,
                    (3, 1) => a,
                    _ => continue,
                };
                if self.is_hairpin_tip(e, junction, cfg) {
                    self.edges[e].tip = true;
                }
            }
        }
        // 2. prune short spurs at junctions (repeat: pruning can expose new spurs), except the
        // stems of hairpins
        for _ in 0..3 {
            let mut changed = false;
            for e in 0..self.edges.len() {
                if !self.edges[e].alive || self.edges[e].tip || self.edges[e].pixels.len() >= cfg.spur_length {
                    continue;
                }
                let (a, b) = (self.edges[e].a, self.edges[e].b);
                let (da, db) = (self.degree(a), self.degree(b));
                if (da == 1 && db >= 3) || (db == 1 && da >= 3) {
                    self.edges[e].alive = false;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        // 3. merge junctions joined by a short branch into one crossing node
        for e in 0..self.edges.len() {
            let ed = &self.edges[e];
            if !ed.alive || ed.a == ed.b || ed.pixels.len() >= cfg.crossing_merge_length {
                continue;
            }
            let (a, b) = (ed.a, ed.b);
            if !(self.nodes[a].junction && self.nodes[b].junction) {
                continue;
            }
            self.edges[e].alive = false;
            let moved: Vec<usize> = std::mem::take(&mut self.nodes[b].edges);
            let bpix = std::mem::take(&mut self.nodes[b].pixels);
            self.nodes[a].pixels.extend(bpix);
            self.nodes[a].pixels.extend(self.edges[e].pixels.iter().copied());
            for m in moved {
                if self.edges[m].a == b {
                    self.edges[m].a = a;
                }
                if self.edges[m].b == b {
                    self.edges[m].b = a;
                }
                self.nodes[a].edges.push(m);
            }
        }
    }
}

/// `d` scaled to length 1 ((0, 0) for a zero vector).
pub(super) fn unit(d: (f64, f64)) -> (f64, f64) {
    let n = (d.0 * d.0 + d.1 * d.1).sqrt();
    if n > 0.0 { (d.0 / n, d.1 / n) } else { (0.0, 0.0) }
}

/// Oriented pixels of edge `e` leaving node `from`.
fn oriented(g: &Graph, e: usize, from: usize) -> Vec<(i32, i32)> {
    let ed = &g.edges[e];
    if ed.a == from { ed.pixels.clone() } else { ed.pixels.iter().rev().copied().collect() }
}

fn direction_out(px: &[(i32, i32)], k: usize) -> (f64, f64) {
    let k = k.min(px.len() - 1).max(1).min(px.len() - 1);
    if px.len() < 2 {
        return (0.0, 0.0);
    }
    unit(((px[k].0 - px[0].0) as f64, (px[k].1 - px[0].1) as f64))
}

/// The automatic ordering of a mask's skeleton. `depth_at` optionally gives a disparity at
/// a pixel (used as a tie-breaker at crossings).
pub fn order_skeleton(
    skel: &[(i32, i32)],
    width: i32,
    height: i32,
    needle: NeedleEnd,
    cfg: &OrderingConfig,
    depth_at: Option<&dyn Fn(i32, i32) -> Option<f64>>,
) -> Result<OrderedPath, PerceptionError> {
    if skel.len() < 2 {
        return Err(PerceptionError::NoThread { reason: "the thread mask has no skeleton".into() });
    }
    let mut g = Graph::build(skel);
    g.simplify(cfg);
    let ends: Vec<usize> = (0..g.nodes.len()).filter(|&n| g.degree(n) == 1).collect();
    let start_candidates: Vec<usize> = if ends.is_empty() { (0..g.nodes.len()).filter(|&n| g.degree(n) > 0).collect() } else { ends.clone() };
    if start_candidates.is_empty() {
        return Err(PerceptionError::NoThread { reason: "the skeleton has no branches".into() });
    }
    // total alive length per connected piece, so the start is on a substantial piece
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
        NeedleEnd::Auto => {
            let border = |n: usize| {
                let c = g.centroid(n);
                c.0.min(c.1).min(width as f64 - 1.0 - c.0).min(height as f64 - 1.0 - c.1)
            };
            // provisional start: the end of the largest piece nearest the border (a true end
            // of the thread, not one beside a gap); the walk decides the orientation below
            let piece_len = piece_lengths(&g);
            let best_len = start_candidates.iter().map(|&n| piece_len[n]).max().unwrap_or(0);
            *start_candidates
                .iter()
                .filter(|&&n| piece_len[n] * 2 >= best_len)
                .min_by(|&&a, &&b| border(a).total_cmp(&border(b)))
                .unwrap_or(&start_candidates[0])
        }
    };

    let path = walk(&g, start, cfg, depth_at)?;
    if let NeedleEnd::Auto = needle {
        // the walk ends at the other end of the thread: the needle is the end farther from
        // the image border
        let border = |c: (f64, f64)| c.0.min(c.1).min(width as f64 - 1.0 - c.0).min(height as f64 - 1.0 - c.1);
        let first = path.pixels[0];
        let last = *path.pixels.last().unwrap_or(&first);
        let bf = border((first.0 as f64, first.1 as f64));
        let bl = border((last.0 as f64, last.1 as f64));
        if (bl > bf || (bl == bf && last.0 < first.0))
            && let Some(end_node) = (0..g.nodes.len()).find(|&n| g.nodes[n].pixels.contains(&last) && g.degree(n) == 1)
        {
            return walk(&g, end_node, cfg, depth_at);
        }
    }
    Ok(path)
}

/// Most alternative walks tried when the greedy walk leaves thread unused.
const MAX_ALTERNATIVE_WALKS: usize = 24;

/// The walk from `start`: greedy (the most direction-continuous branch at each crossing), and,
/// when that leaves skeleton branches unused, the greedy walks that take another branch at one
/// of its crossings are tried too; the walk covering the most skeleton wins if it covers
/// clearly more (by the larger of 2 × `spur_length` and 5 % of the skeleton), else the greedy
/// one stays. A thread is one curve through all of its visible pixels, so a walk that strands
/// a long branch took a wrong turn: where a strand meets a loop or a small hole in the mask at
/// a shallow angle, direction continuity alone cannot tell.
fn walk(g: &Graph, start: usize, cfg: &OrderingConfig, depth_at: Option<&dyn Fn(i32, i32) -> Option<f64>>) -> Result<OrderedPath, PerceptionError> {
    let total: usize = g.edges.iter().filter(|e| e.alive).map(|e| e.pixels.len()).sum();
    let (mut best, decisions) = walk_greedy(g, start, cfg, depth_at, None)?;
    if best.covered >= total {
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
    Ok(best.path)
}

/// A finished walk and how much of the skeleton (alive branch pixels) it used.
struct Walk {
    path: OrderedPath,
    covered: usize,
}

/// A crossing where the greedy walk chose: the branches it did not take.
struct Decision {
    others: Vec<usize>,
}

/// The greedy walk; `force` = (k, e): at the k-th crossing with a choice, take branch e.
fn walk_greedy(g: &Graph, start: usize, cfg: &OrderingConfig, depth_at: Option<&dyn Fn(i32, i32) -> Option<f64>>, force: Option<(usize, usize)>) -> Result<(Walk, Vec<Decision>), PerceptionError> {
    let piece_len = piece_lengths(g);
    let mut decisions: Vec<Decision> = Vec::new();
    let mut used = vec![false; g.edges.len()];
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
        let cands: Vec<usize> = g.nodes[node].edges.iter().copied().filter(|&e| g.edges[e].alive && !used[e]).collect();
        let cands: Vec<usize> = { let mut c = cands; c.sort(); c.dedup(); c };
        let next = if cands.is_empty() {
            None
        } else if let Some(din) = incoming {
            let din_disp = disparity_near(&out.pixels.iter().rev().copied().collect::<Vec<_>>());
            let greedy = cands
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
            cands.first().copied()
        };
        if let Some(e) = next {
            used[e] = true;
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
            if g.edges[e].tip && g.edges[e].a != g.edges[e].b {
                // out to the fold and back: the walk resumes at the junction, heading away
                // from the tip (the stem's pixels are not repeated: the spline bridges them)
                incoming = Some((-heading.0, -heading.1));
                crossings.push(n);
                continue;
            }
            incoming = Some(heading);
            let ed = &g.edges[e];
            node = if ed.a == node { ed.b } else { ed.a };
            if ed.a == ed.b {
                node = ed.a;
            }
            continue;
        }
        // dead end: bridge a gap to the nearest unused end in the walking direction
        let here = match last_px {
            Some(p) => p,
            None => break,
        };
        let dir = incoming.unwrap_or((0.0, 0.0));
        let mut best: Option<(usize, f64)> = None;
        for n in 0..g.nodes.len() {
            let free = g.nodes[n].edges.iter().filter(|&&e| g.edges[e].alive && !used[e]).count();
            if free == 0 || n == node {
                continue;
            }
            if g.nodes[n].edges.iter().filter(|&&e| g.edges[e].alive).count() != 1 || piece_len[n] < cfg.min_piece_length {
                continue;
            }
            let c = g.centroid(n);
            let d = (c.0 - here.0 as f64, c.1 - here.1 as f64);
            let dist = (d.0 * d.0 + d.1 * d.1).sqrt();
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
                let Some(&e) = g.nodes[n].edges.iter().find(|&&e| g.edges[e].alive) else { continue };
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
        match best {
            Some((n, _)) => {
                out.gaps.push(out.pixels.len());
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
    splice_passed_loops(g, &mut used, &mut route, &mut out, &mut crossings);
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
    let covered = g.edges.iter().zip(&used).filter(|(e, u)| e.alive && **u).map(|(e, _)| e.pixels.len()).sum();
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
fn splice_passed_loops(g: &Graph, used: &mut [bool], route: &mut [Traversal], out: &mut OrderedPath, crossings: &mut Vec<usize>) {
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
                continue;
            }
            let (short, long) = if g.edges[f].pixels.len() <= ed.pixels.len() { (f, e) } else { (e, f) };
            (ti, true, vec![oriented(g, short, u), oriented(g, long, v), oriented(g, short, u)])
        };
        used[e] = true;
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
        // the junctions passed inside the new stretch are crossings of the path too
        crossings.push(at);
        crossings.extend(joints);
        crossings.push(at + new_len);
    }
}

fn piece_lengths(g: &Graph) -> Vec<usize> {
    // union-find over alive edges
    let n = g.nodes.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], x: usize) -> usize {
        let mut r = x;
        while p[r] != r {
            r = p[r];
        }
        let mut c = x;
        while p[c] != r {
            let nx = p[c];
            p[c] = r;
            c = nx;
        }
        r
    }
    for e in g.edges.iter().filter(|e| e.alive) {
        let (a, b) = (find(&mut parent, e.a), find(&mut parent, e.b));
        parent[a] = b;
    }
    let mut len = vec![0usize; n];
    for e in g.edges.iter().filter(|e| e.alive) {
        let r = find(&mut parent, e.a);
        len[r] += e.pixels.len();
    }
    (0..n).map(|i| { let r = find(&mut parent, i); len[r] }).collect()
}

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

/// Read a manual ordering: 2D pixel waypoints (left image), one per line as "u v" or "u,v";
/// blank lines and lines starting with '#' are ignored.
pub fn read_waypoints(path: &Path) -> Result<Vec<(f64, f64)>, PerceptionError> {
    let err = |reason: String| PerceptionError::ManualOrdering { path: path.to_path_buf(), reason };
    let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let nums: Vec<&str> = l.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty()).collect();
        if nums.len() != 2 {
            return Err(err(format!("line {}: expected two numbers, found `{l}`", i + 1)));
        }
        let u: f64 = nums[0].parse().map_err(|_| err(format!("line {}: `{}` is not a number", i + 1, nums[0])))?;
        let v: f64 = nums[1].parse().map_err(|_| err(format!("line {}: `{}` is not a number", i + 1, nums[1])))?;
        if !u.is_finite() || !v.is_finite() {
            return Err(err(format!("line {}: non-finite coordinate", i + 1)));
        }
        out.push((u, v));
    }
    if out.len() < 2 {
        return Err(err("needs at least two waypoints".into()));
    }
    Ok(out)
}

/// An ordered path from manual waypoints: the polyline through them at one-pixel steps, each
/// step snapped to the nearest skeleton pixel within `snap` pixels (steps with none are kept
/// where they are).
pub fn order_from_waypoints(skel: &[(i32, i32)], waypoints: &[(f64, f64)], snap: f64) -> Result<OrderedPath, PerceptionError> {
    if skel.is_empty() {
        return Err(PerceptionError::NoThread { reason: "the thread mask has no skeleton".into() });
    }
    let pts: Vec<[f64; 2]> = skel.iter().map(|p| [p.0 as f64, p.1 as f64]).collect();
    let tree: kiddo::ImmutableKdTree<f64, 2> = kiddo::ImmutableKdTree::new_from_slice(&pts)
        .map_err(|e| PerceptionError::NoThread { reason: format!("skeleton index: {e:?}") })?;
    let mut out = OrderedPath::default();
    for w in waypoints.windows(2) {
        let d = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
        let steps = d.ceil().max(1.0) as usize;
        for k in 0..steps {
            let t = k as f64 / steps as f64;
            let q = [w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1)];
            let nn = tree.query(&q).nearest_one::<kiddo::SquaredEuclidean<f64>>().execute();
            let p = if nn.distance <= snap * snap { skel[nn.item as usize] } else { (q[0].round() as i32, q[1].round() as i32) };
            if out.pixels.last() != Some(&p) {
                out.pixels.push(p);
            }
        }
    }
    out.crossing_distance = vec![f64::INFINITY; out.pixels.len()];
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_matches_opencv() {
        // random blobs and thick strokes, touching the image border too
        let mut state = 99u64;
        let mut rnd = |n: i32| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 33) % n as u64) as i32
        };
        for case in 0..20 {
            let mut m = Mat::new_rows_cols_with_default(60, 80, core::CV_8U, core::Scalar::all(0.0)).unwrap();
            for _ in 0..4 {
                let (a, b) = (core::Point::new(rnd(80), rnd(60)), core::Point::new(rnd(80), rnd(60)));
                opencv::imgproc::line(&mut m, a, b, core::Scalar::all(255.0), 1 + rnd(6), opencv::imgproc::LINE_8, 0).unwrap();
            }
            if case % 3 == 0 {
                opencv::imgproc::circle(&mut m, core::Point::new(rnd(80), rnd(60)), 3 + rnd(10), core::Scalar::all(255.0), -1, opencv::imgproc::LINE_8, 0).unwrap();
            }
            let mut cv = Mat::default();
            opencv::ximgproc::thinning(&m, &mut cv, opencv::ximgproc::THINNING_ZHANGSUEN).unwrap();
            let mut expect = Vec::new();
            for y in 0..cv.rows() {
                for (x, &v) in cv.at_row::<u8>(y).unwrap().iter().enumerate() {
                    if v > 0 {
                        expect.push((x as i32, y));
                    }
                }
            }
            let (mut ours, _) = skeletonize(&m).unwrap();
            ours.sort_by_key(|p| (p.1, p.0));
            assert_eq!(ours, expect, "case {case}");
        }
    }
    use opencv::core::{Point, Scalar};

    /// Draw a polyline as a 3-px thread mask.
    fn mask_of(pts: &[(f64, f64)], w: i32, h: i32) -> Mat {
        let mut m = Mat::new_rows_cols_with_default(h, w, core::CV_8U, Scalar::all(0.0)).unwrap();
        for s in pts.windows(2) {
            opencv::imgproc::line(&mut m, Point::new(s[0].0.round() as i32, s[0].1.round() as i32), Point::new(s[1].0.round() as i32, s[1].1.round() as i32), Scalar::all(255.0), 3, opencv::imgproc::LINE_8, 0).unwrap();
        }
        m
    }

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
        let m = mask_of(&curve, 200, 220);
        let (skel, _) = skeletonize(&m).unwrap();
        let start = curve[0];
        let path = order_skeleton(&skel, 200, 220, NeedleEnd::NearPixel(start.0, start.1), &OrderingConfig::default(), None).unwrap();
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
        let rev = order_skeleton(&skel, 200, 220, NeedleEnd::NearPixel(end.0, end.1), &OrderingConfig::default(), None).unwrap();
        let f = rev.pixels[0];
        assert!(((f.0 as f64 - end.0).powi(2) + (f.1 as f64 - end.1).powi(2)).sqrt() < 6.0);
    }

    #[test]
    fn hairpin_fold_is_walked_to_its_tip() {
        // a thread folded back tighter than it is wide: the strands merge into one blob over
        // the last pixels before the fold at (50, 60), which thinning turns into a Y
        let curve = [(42.0, 10.0), (50.0, 60.0), (58.0, 10.0)];
        let m = mask_of(&curve, 100, 80);
        let (skel, _) = skeletonize(&m).unwrap();
        let walk_with = |cosine: f64| {
            let cfg = OrderingConfig { hairpin_arm_cosine: cosine, ..Default::default() };
            order_skeleton(&skel, 100, 80, NeedleEnd::NearPixel(42.0, 10.0), &cfg, None).unwrap()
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
        let m1 = mask_of(&pts, 200, 100);
        pts = vec![(102.0, 52.0), (199.0, 55.0)];
        let m2 = mask_of(&pts, 200, 100);
        let mut m = Mat::default();
        core::bitwise_or_def(&m1, &m2, &mut m).unwrap();
        let (skel, _) = skeletonize(&m).unwrap();
        let path = order_skeleton(&skel, 200, 100, NeedleEnd::Auto, &OrderingConfig::default(), None).unwrap();
        assert!(path.pixels[0].0 < 25, "{:?}", path.pixels[0]);
        assert!(path.pixels.last().unwrap().0 > 190);
        assert_eq!(path.gaps.len(), 1);
    }

    /// A thread passing under an occluder: two pieces 100 px apart in line are joined; when the
    /// far piece leaves at a right angle (no thread runs on like that) they are not.
    #[test]
    fn a_long_gap_is_bridged_only_where_the_thread_runs_on_across_it() {
        let walk = |far: &[(f64, f64)]| {
            let m1 = mask_of(&[(10.0, 50.0), (90.0, 50.0)], 320, 200);
            let m2 = mask_of(far, 320, 200);
            let mut m = Mat::default();
            core::bitwise_or_def(&m1, &m2, &mut m).unwrap();
            let (skel, _) = skeletonize(&m).unwrap();
            order_skeleton(&skel, 320, 200, NeedleEnd::NearPixel(10.0, 50.0), &OrderingConfig::default(), None).unwrap()
        };
        let joined = walk(&[(190.0, 52.0), (300.0, 55.0)]);
        assert_eq!(joined.gaps.len(), 1);
        assert!(joined.pixels.last().unwrap().0 > 290, "{:?}", joined.pixels.last());
        let apart = walk(&[(190.0, 52.0), (190.0, 190.0)]);
        assert!(apart.gaps.is_empty() && apart.pixels.iter().all(|p| p.0 < 100), "{:?}", apart.pixels.last());
        // the same in-line pieces with long gaps switched off
        let m = {
            let (a, b) = (mask_of(&[(10.0, 50.0), (90.0, 50.0)], 320, 200), mask_of(&[(190.0, 52.0), (300.0, 55.0)], 320, 200));
            let mut m = Mat::default();
            core::bitwise_or_def(&a, &b, &mut m).unwrap();
            m
        };
        let (skel, _) = skeletonize(&m).unwrap();
        let cfg = OrderingConfig { max_occluded_gap: 0.0, ..Default::default() };
        assert!(order_skeleton(&skel, 320, 200, NeedleEnd::NearPixel(10.0, 50.0), &cfg, None).unwrap().gaps.is_empty());
    }

    #[test]
    fn ends_are_extended_to_the_mask_end() {
        let m = mask_of(&[(20.0, 50.0), (120.0, 50.0)], 160, 100);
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
        let m = mask_of(&[(20.0, 80.0), (100.0, 0.0)], 120, 100);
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

    #[test]
    fn empty_skeleton_is_no_thread() {
        let e = order_skeleton(&[], 10, 10, NeedleEnd::Auto, &OrderingConfig::default(), None).unwrap_err();
        assert!(e.to_string().contains("no thread found"));
    }

    #[test]
    fn waypoint_files() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("w.txt");
        std::fs::write(&good, "# u v\n10 20\n30,40\n").unwrap();
        assert_eq!(read_waypoints(&good).unwrap(), vec![(10.0, 20.0), (30.0, 40.0)]);
        let bad = dir.path().join("b.txt");
        std::fs::write(&bad, "10 20\n30 x\n").unwrap();
        let e = read_waypoints(&bad).unwrap_err();
        assert!(e.to_string().contains("line 2") && e.to_string().contains("b.txt"), "{e}");
        let skel: Vec<(i32, i32)> = (10..=30).map(|x| (x, 20)).collect();
        let p = order_from_waypoints(&skel, &[(10.0, 21.0), (30.0, 19.0)], 3.0).unwrap();
        assert_eq!(p.pixels.first(), Some(&(10, 20)));
        assert!(p.pixels.iter().all(|q| q.1 == 20));
    }

    #[test]
    fn a_loop_that_touches_its_own_thread_is_run_through() {
        // a thread down x = 100 that makes a loop (radius 30) touching itself on the way: the
        // two strands merge where the loop meets the line, and the loop's far side must be in
        // the path, not skipped as the walk's more direction-continuous shortcut
        let line: Vec<(f64, f64)> = vec![(100.0, 10.0), (100.0, 200.0)];
        let circle: Vec<(f64, f64)> = (0..=96).map(|k| { let a = std::f64::consts::TAU * k as f64 / 96.0; (130.0 - 30.0 * a.cos(), 100.0 + 30.0 * a.sin()) }).collect();
        let (a, b) = (mask_of(&line, 240, 220), mask_of(&circle, 240, 220));
        let mut m = Mat::default();
        core::bitwise_or_def(&a, &b, &mut m).unwrap();
        let (skel, _) = skeletonize(&m).unwrap();
        let path = order_skeleton(&skel, 240, 220, NeedleEnd::NearPixel(100.0, 10.0), &OrderingConfig::default(), None).unwrap();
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
        let path = order_skeleton(&skel, 200, 60, NeedleEnd::NearPixel(10.0, 30.0), &OrderingConfig::default(), None).unwrap();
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
        let mut m = mask_of(&stub, 320, 340);
        for p in [&short, &long] {
            let o = mask_of(p, 320, 340);
            let mut u = Mat::default();
            core::bitwise_or_def(&m, &o, &mut u).unwrap();
            m = u;
        }
        let (skel, _) = skeletonize(&m).unwrap();
        let path = order_skeleton(&skel, 320, 340, NeedleEnd::NearPixel(20.0, 100.0), &OrderingConfig::default(), None).unwrap();
        let last = *path.pixels.last().unwrap();
        assert!(last.1 > 300, "the path ends at the long branch's end, not at {last:?}");
    }

    /// Diagnostics: the skeleton graph (nodes, alive branches) and the walk, on a side-by-side
    /// pair (`REEL_SBS=file`) or a left image (`REEL_LEFT=file`, e.g. the `left.png` of
    /// `reel sim render SCENE --out DIR`, with `REEL_CONFIG=config/reconstruct-sim.yaml`):
    /// `cargo test --release -p reel-perception --lib -- dump_skeleton_graph --ignored --nocapture`.
    #[test]
    #[ignore = "diagnostics, run by hand"]
    fn dump_skeleton_graph() {
        use crate::segmentation::{Segmenter, ThresholdSegmenter};
        let cfg = match std::env::var("REEL_CONFIG") {
            Ok(c) => crate::ReconstructConfig::from_file(c).unwrap(),
            Err(_) => crate::ReconstructConfig::default(),
        };
        let pair = if let Ok(f) = std::env::var("REEL_SBS") {
            crate::StereoPair::from_side_by_side_file(&f).unwrap()
        } else {
            let f = std::env::var("REEL_LEFT").expect("set REEL_SBS=pair.png or REEL_LEFT=left.png");
            crate::StereoPair::from_files(&f, &f).unwrap()
        };
        let seg = ThresholdSegmenter::new(cfg.segmentation.clone()).segment(&pair.left).unwrap();
        let (skel, _) = skeletonize(&seg.mask).unwrap();
        let mut g = Graph::build(&skel);
        g.simplify(&cfg.ordering);
        for (i, n) in g.nodes.iter().enumerate() {
            if g.degree(i) > 0 {
                println!("node {i}: junction {} degree {} at {:?}", n.junction, g.degree(i), g.centroid(i));
            }
        }
        for (i, e) in g.edges.iter().enumerate().filter(|(_, e)| e.alive) {
            println!("edge {i}: {} -> {} len {} tip {} from {:?} to {:?}", e.a, e.b, e.pixels.len(), e.tip, e.pixels.first(), e.pixels.last());
        }
        let mut path = order_skeleton(&skel, seg.mask.cols(), seg.mask.rows(), NeedleEnd::Auto, &cfg.ordering, None).unwrap();
        let half_width = 0.5 * seg.count().unwrap() as f64 / skel.len().max(1) as f64;
        extend_ends(&mut path, &seg.mask, cfg.ordering.end_extension, cfg.ordering.direction_length, half_width).unwrap();
        let folds = crate::fold_tips::extend_folds(&mut path, &seg.mask, cfg.ordering.direction_length, cfg.ordering.fold_extension, half_width).unwrap();
        println!("half width {half_width:.2}; folds {folds:?}");
        println!("path {} px from {:?} to {:?}, gaps {:?}", path.pixels.len(), path.pixels.first(), path.pixels.last(), path.gaps);
        // REEL_WINDOW=u0,u1,v0,v1: the skeleton and the path inside that pixel window
        if let Ok(w) = std::env::var("REEL_WINDOW") {
            let w: Vec<i32> = w.split(',').map(|x| x.parse().expect("REEL_WINDOW=u0,u1,v0,v1")).collect();
            for y in w[2]..=w[3] {
                let row: String = (w[0]..=w[1])
                    .map(|x| {
                        let on_path = path.pixels.contains(&(x, y));
                        let sk = skel.contains(&(x, y));
                        let m = *seg.mask.at_2d::<u8>(y, x).unwrap() != 0;
                        match (on_path, sk, m) { (true, _, _) => '#', (_, true, _) => 's', (_, _, true) => '.', _ => ' ' }
                    })
                    .collect();
                println!("{y:4} {row}");
            }
            let inside: Vec<&(i32, i32)> = path.pixels.iter().filter(|p| p.0 >= w[0] && p.0 <= w[1] && p.1 >= w[2] && p.1 <= w[3]).collect();
            println!("path order in the window: {inside:?}");
        }
    }
}
