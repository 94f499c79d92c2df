//! The thread mask's skeleton as a graph (docs/method.md §1, step 3, before the walk).
//!
//! The mask is thinned (Zhang–Suen, the same result as OpenCV's ximgproc, visiting only the
//! foreground) into a one-pixel skeleton, which becomes a graph: end points and junction
//! clusters as nodes, the pixel chains between them as branches. The graph is then cleaned:
//! the stems of hairpins are marked (where a fold is tighter than the thread is wide, the
//! strands merge and thinning makes a Y whose stem is thread, not a spur), short spurs are
//! pruned, and junctions joined by a short branch are merged into one crossing. The walk
//! (`walk.rs`) runs over the result.

use std::collections::{HashMap, HashSet};

use opencv::core::{self, Mat, Rect};
use opencv::prelude::*;

use super::path::OrderingConfig;
use super::strands::{StrandInk, STRAND_INK_RATIO};
use crate::error::{CvContext, PerceptionError};

/// A node of the skeleton graph: an end point, or a cluster of adjacent junction pixels.
#[derive(Debug, Clone)]
pub(super) struct Node {
    pub(super) pixels: Vec<(i32, i32)>,
    pub(super) edges: Vec<usize>,
    pub(super) junction: bool,
}

/// A branch of the skeleton graph: the pixel chain between two nodes.
#[derive(Debug, Clone)]
pub(super) struct Edge {
    pub(super) a: usize,
    pub(super) b: usize,
    pub(super) pixels: Vec<(i32, i32)>, // from node a to node b
    pub(super) alive: bool,
    /// A short branch to the tip of a hairpin (see [`Graph::simplify`]): walked out to the
    /// tip, then the walk resumes at its junction.
    pub(super) tip: bool,
    /// How many strands of thread the branch carries (2 where two strands touch and the mask
    /// merged them; [`Graph::count_strands`]): how often the walk runs along it.
    pub(super) strands: u8,
}

/// The skeleton graph; a removed branch stays in `edges` with `alive` false.
pub(super) struct Graph {
    pub(super) nodes: Vec<Node>,
    pub(super) edges: Vec<Edge>,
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
    pub(super) fn build(pix: &[(i32, i32)]) -> Graph {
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
                        edges.push(Edge { a: nid, b: other, pixels: vec![p, q], alive: true, tip: false, strands: 1 });
                        continue;
                    }
                    let path = trace(p, q, &mut visited, &node_of);
                    let last = *path.last().unwrap_or(&p);
                    let b = node_of.get(&last).copied().unwrap_or(nid);
                    edges.push(Edge { a: nid, b, pixels: path, alive: true, tip: false, strands: 1 });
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
                edges.push(Edge { a: id, b: id, pixels: path, alive: true, tip: false, strands: 1 });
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

    pub(super) fn degree(&self, n: usize) -> usize {
        self.nodes[n].edges.iter().filter(|&&e| self.edges[e].alive).count()
    }

    /// How many strands of thread arrive at node `n`: its branches counted by their strands
    /// (a hairpin's stem twice: out to the fold and back). Odd at the thread's ends.
    pub(super) fn strand_degree(&self, n: usize) -> usize {
        self.nodes[n].edges.iter().filter(|&&e| self.edges[e].alive).map(|&e| if self.edges[e].tip { 2 } else { self.edges[e].strands as usize }).sum()
    }

    /// Mark the branches that carry two strands: where strands merge and part again there is a
    /// junction of three or more branches, and a merged band holds the ink of the two strands
    /// that leave it there. So a branch with such a junction at an end carries two strands when
    /// its ink per pixel, away from its ends (where branches share ink), is at least
    /// [`STRAND_INK_RATIO`] × the mean ink of the other branches there, next to the junction
    /// (a thread's ink changes along it with its depth and lighting: compared locally).
    pub(super) fn count_strands(&mut self, ink: &StrandInk) {
        const END_PX: usize = 4;
        const MIN_INTERIOR_PX: usize = 4;
        const NEAR_PX: usize = 20;
        let mean = |px: &[(i32, i32)]| -> Option<f64> { (!px.is_empty()).then(|| px.iter().map(|p| ink.at(p.0, p.1)).sum::<f64>() / px.len() as f64) };
        let mut two = Vec::new();
        for e in 0..self.edges.len() {
            let ed = &self.edges[e];
            let n = ed.pixels.len();
            if !ed.alive || ed.tip || ed.a == ed.b || n < 2 * END_PX + MIN_INTERIOR_PX {
                continue;
            }
            let Some(own) = mean(&ed.pixels[END_PX..n - END_PX]) else { continue };
            // the other branches at this branch's junctions of three or more, next to them
            let mut near = Vec::new();
            for j in [ed.a, ed.b] {
                if self.degree(j) < 3 {
                    continue;
                }
                // the strands that leave the band here: branches long enough to have an interior
                let parting: Vec<f64> = self.nodes[j]
                    .edges
                    .iter()
                    .filter(|&&f| f != e && self.edges[f].alive && !self.edges[f].tip && self.edges[f].pixels.len() >= END_PX + MIN_INTERIOR_PX)
                    .filter_map(|&f| {
                        let px = oriented(self, f, j);
                        mean(&px[END_PX..px.len().min(END_PX + NEAR_PX)])
                    })
                    .collect();
                if parting.len() >= 2 {
                    near.extend(parting);
                }
            }
            if near.is_empty() {
                continue;
            }
            let reference = near.iter().sum::<f64>() / near.len() as f64;
            if reference > 0.0 && own >= STRAND_INK_RATIO * reference {
                two.push(e);
            }
        }
        for e in two {
            self.edges[e].strands = 2;
        }
    }

    /// Two branches between the same two junctions that never get more than `max_px` apart
    /// are one strand around a hole in the mask, not a loop: the longer is dropped.
    pub(super) fn drop_bubbles(&mut self, max_px: f64) {
        let max2 = (max_px * max_px) as i32;
        for e in 0..self.edges.len() {
            for f in e + 1..self.edges.len() {
                let (a, b) = (&self.edges[e], &self.edges[f]);
                if !a.alive || !b.alive || a.tip || b.tip || a.a == a.b || !((a.a == b.a && a.b == b.b) || (a.a == b.b && a.b == b.a)) {
                    continue;
                }
                let apart = |p: &[(i32, i32)], q: &[(i32, i32)]| p.iter().map(|x| q.iter().map(|y| (x.0 - y.0).pow(2) + (x.1 - y.1).pow(2)).min().unwrap_or(0)).max().unwrap_or(0);
                if apart(&a.pixels, &b.pixels).max(apart(&b.pixels, &a.pixels)) <= max2 {
                    let longer = if a.pixels.len() >= b.pixels.len() { e } else { f };
                    self.edges[longer].alive = false;
                }
            }
        }
    }

    /// Where a walk cannot cover every strand — more than two nodes where an odd number of
    /// strands arrive — the junctions among them are where merged strands part without the
    /// ink showing it (a shallow crossing spreads over two junctions and a band whose strands
    /// overlap): pair them, nearest first, over the branches between them (at most
    /// `max_px` of skeleton), and let one more strand run along each branch of the pair's
    /// path. The thread's ends (end points of the skeleton) stay odd.
    pub(super) fn pair_odd_junctions(&mut self, max_px: f64) {
        let odd: Vec<usize> = (0..self.nodes.len()).filter(|&n| self.degree(n) >= 3 && self.strand_degree(n) % 2 == 1).collect();
        if odd.len() < 2 {
            return;
        }
        // shortest paths (pixels of skeleton) from each odd junction over alive branches
        let dijkstra = |from: usize, g: &Graph| -> (Vec<f64>, Vec<Option<usize>>) {
            let n = g.nodes.len();
            let mut dist = vec![f64::INFINITY; n];
            let mut via: Vec<Option<usize>> = vec![None; n];
            let mut done = vec![false; n];
            dist[from] = 0.0;
            loop {
                let Some(u) = (0..n).filter(|&i| !done[i] && dist[i] <= max_px).min_by(|&a, &b| dist[a].total_cmp(&dist[b])) else { break };
                done[u] = true;
                for &e in &g.nodes[u].edges {
                    let ed = &g.edges[e];
                    if !ed.alive || ed.tip || ed.a == ed.b {
                        continue;
                    }
                    let v = if ed.a == u { ed.b } else { ed.a };
                    let d = dist[u] + ed.pixels.len() as f64;
                    if d < dist[v] {
                        dist[v] = d;
                        via[v] = Some(e);
                    }
                }
            }
            (dist, via)
        };
        let mut pairs: Vec<(f64, usize, usize, Vec<usize>)> = Vec::new();
        for (i, &a) in odd.iter().enumerate() {
            let (dist, via) = dijkstra(a, self);
            for &b in &odd[i + 1..] {
                if dist[b] <= max_px {
                    let mut path = Vec::new();
                    let mut c = b;
                    while let Some(e) = via[c] {
                        path.push(e);
                        c = if self.edges[e].a == c { self.edges[e].b } else { self.edges[e].a };
                    }
                    pairs.push((dist[b], a, b, path));
                }
            }
        }
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut paired = vec![false; self.nodes.len()];
        for (_, a, b, path) in pairs {
            if paired[a] || paired[b] {
                continue;
            }
            paired[a] = true;
            paired[b] = true;
            for e in path {
                self.edges[e].strands = self.edges[e].strands.saturating_add(1);
            }
        }
    }

    pub(super) fn centroid(&self, n: usize) -> (f64, f64) {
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

    /// Prune short spurs at junctions (repeated: pruning can expose new spurs), except the
    /// stems of hairpins.
    fn prune_spurs(&mut self, cfg: &OrderingConfig) {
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
    }

    pub(super) fn simplify(&mut self, cfg: &OrderingConfig) {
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
        self.prune_spurs(cfg);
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
        // 4. merging can leave a short spur at a junction that had only two branches before
        self.prune_spurs(cfg);
    }
}

/// `d` scaled to length 1 ((0, 0) for a zero vector).
pub(super) fn unit(d: (f64, f64)) -> (f64, f64) {
    let n = (d.0 * d.0 + d.1 * d.1).sqrt();
    if n > 0.0 { (d.0 / n, d.1 / n) } else { (0.0, 0.0) }
}

/// Oriented pixels of edge `e` leaving node `from`.
pub(super) fn oriented(g: &Graph, e: usize, from: usize) -> Vec<(i32, i32)> {
    let ed = &g.edges[e];
    if ed.a == from { ed.pixels.clone() } else { ed.pixels.iter().rev().copied().collect() }
}

/// The unit direction from a chain's first pixel to its `k`-th (fewer on a short chain).
pub(super) fn direction_out(px: &[(i32, i32)], k: usize) -> (f64, f64) {
    let k = k.min(px.len() - 1).max(1).min(px.len() - 1);
    if px.len() < 2 {
        return (0.0, 0.0);
    }
    unit(((px[k].0 - px[0].0) as f64, (px[k].1 - px[0].1) as f64))
}

/// The connected piece (over alive branches) each node belongs to, as a representative node.
pub(super) fn pieces(g: &Graph) -> Vec<usize> {
    let n = g.nodes.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], x: usize) -> usize {
        let mut r = x;
        while p[r] != r {
            r = p[r];
        }
        r
    }
    for e in g.edges.iter().filter(|e| e.alive) {
        let (a, b) = (find(&mut parent, e.a), find(&mut parent, e.b));
        parent[a] = b;
    }
    (0..n).map(|i| find(&mut parent, i)).collect()
}

/// The skeleton length (alive branch pixels) of the connected piece each node belongs to.
pub(super) fn piece_lengths(g: &Graph) -> Vec<usize> {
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
}
