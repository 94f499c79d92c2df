//! The thread and needle as one position-based-dynamics (XPBD) particle system.
//!
//! - Thread: particles 0..n along the centreline (particle 0 at the needle's swage end),
//!   inextensible distance constraints (alternating sweeps), XPBD bending via compression of
//!   the (i, i+2) distances, gravity, velocity damping, long-range attachments (tethers) to
//!   grasped particles so a hanging thread does not stretch, and extra inextensibility sweeps
//!   while a jaw holds the thread so a taut thread slides over the tissue instead of
//!   stretching. Each sweep solves contacts first and the thread's own constraints last.
//! - Contact: particles against the tissue height field and the props (Coulomb friction,
//!   static and kinetic, position based), and segment–segment self-contact (thread on thread
//!   and thread on needle) with neighbours from a spatial hash of segment midpoints, so loops
//!   and crossings rest on each other without passing through.
//! - Needle: a rigid half circle of particles (the first is thread particle 0) kept rigid by
//!   shape matching (best-fit rotation by SVD); its pose is read from the fit.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::scene::{NeedleConfig, PropConfig, ThreadConfig};
use crate::tissue::HeightField;

/// Gravity (world, m/s²).
pub const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

type V3 = Vector3<f64>;

/// The static environment the rope touches.
#[derive(Debug, Clone)]
pub struct Environment {
    pub tissue: HeightField,
    pub tissue_friction: f64,
    pub props: Vec<PropConfig>,
}

impl Environment {
    /// Signed distance of `p` from the environment surface, and the outward normal there.
    pub fn distance(&self, p: &V3) -> (f64, V3) {
        let h = self.tissue.height(p.x, p.y);
        let mut best = if p.z - h > 0.002 {
            // Far above the surface: the vertical gap is distance enough, no normal needed.
            (p.z - h, V3::z())
        } else {
            let (_, n) = self.tissue.height_normal(p.x, p.y);
            ((p.z - h) * n.z, n)
        };
        for pr in &self.props {
            let a = V3::from(pr.from_m);
            let b = V3::from(pr.to_m);
            let ab = b - a;
            let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-18)).clamp(0.0, 1.0);
            let d = p - (a + ab * t);
            let dn = d.norm();
            let dist = dn - pr.radius_m;
            if dist < best.0 {
                let n = if dn > 1e-12 { d / dn } else { V3::z() };
                best = (dist, n);
            }
        }
        best
    }
}

/// The rigid needle: which particles form it and its rest shape.
#[derive(Debug, Clone)]
pub struct Needle {
    /// Particle indices; `idx[0]` is thread particle 0 (swage end), the last is the tip.
    pub idx: Vec<usize>,
    /// Rest positions in the needle frame (circle centre at the origin, arc in the xy plane).
    pub rest: Vec<V3>,
    pub mass: Vec<f64>,
    rest_com: V3,
    /// `world_T_needle` from the last shape-matching fit.
    pub pose: Isometry3<f64>,
    pub radius_m: f64,
    pub wire_radius_m: f64,
}

impl Needle {
    fn fit(&mut self, x: &mut [V3], w: &[f64]) {
        let mut total = 0.0;
        let mut c = V3::zeros();
        for (k, &i) in self.idx.iter().enumerate() {
            c += x[i] * self.mass[k];
            total += self.mass[k];
        }
        c /= total;
        let mut a = Matrix3::zeros();
        for (k, &i) in self.idx.iter().enumerate() {
            a += (x[i] - c) * (self.rest[k] - self.rest_com).transpose() * self.mass[k];
        }
        let svd = a.svd(true, true);
        let (Some(u), Some(vt)) = (svd.u, svd.v_t) else { return };
        let mut r = u * vt;
        if r.determinant() < 0.0 {
            let mut u2 = u;
            // Flip the axis of the smallest singular value.
            let (kmin, _) = svd.singular_values.iter().enumerate().fold((0, f64::INFINITY), |m, (k, &s)| if s < m.1 { (k, s) } else { m });
            u2.column_mut(kmin).neg_mut();
            r = u2 * vt;
        }
        let rot = UnitQuaternion::from_matrix(&r);
        let rm = rot.to_rotation_matrix();
        for (k, &i) in self.idx.iter().enumerate() {
            if w[i] > 0.0 {
                x[i] = c + rm * (self.rest[k] - self.rest_com);
            }
        }
        self.pose = Isometry3::from_parts(Translation3::from(c - rm * self.rest_com), rot);
    }

    /// World position of the needle tip.
    pub fn tip(&self) -> Point3<f64> {
        self.pose * Point3::from(*self.rest.last().unwrap_or(&V3::zeros()))
    }
}

/// A segment between two particles with a contact radius.
#[derive(Debug, Clone, Copy)]
struct Segment {
    a: u32,
    b: u32,
    r: f64,
    /// Thread segment index, or None for needle segments.
    thread: Option<u32>,
}

/// A spatial hash of segment midpoints (counting sort into buckets).
#[derive(Debug, Clone, Default)]
struct SpatialHash {
    cell: f64,
    start: Vec<u32>,
    entries: Vec<u32>,
    keys: Vec<(i64, i64, i64)>,
}

impl SpatialHash {
    fn bucket(&self, k: (i64, i64, i64)) -> usize {
        let h = (k.0.wrapping_mul(73_856_093)) ^ (k.1.wrapping_mul(19_349_663)) ^ (k.2.wrapping_mul(83_492_791));
        (h.rem_euclid((self.start.len() - 1) as i64)) as usize
    }
    fn build(&mut self, mids: &[V3], cell: f64) {
        self.cell = cell;
        let nb = (mids.len() * 2).next_power_of_two().max(16);
        self.start.clear();
        self.start.resize(nb + 1, 0);
        self.keys.clear();
        for m in mids {
            self.keys.push(((m.x / cell).floor() as i64, (m.y / cell).floor() as i64, (m.z / cell).floor() as i64));
        }
        for k in 0..mids.len() {
            let b = self.bucket(self.keys[k]);
            self.start[b + 1] += 1;
        }
        for b in 0..nb {
            self.start[b + 1] += self.start[b];
        }
        let mut fill = self.start.clone();
        self.entries.clear();
        self.entries.resize(mids.len(), 0);
        for k in 0..mids.len() {
            let b = self.bucket(self.keys[k]);
            self.entries[fill[b] as usize] = k as u32;
            fill[b] += 1;
        }
    }
}

/// Contact of a particle with the environment during the current step.
#[derive(Debug, Clone, Copy, Default)]
struct EnvContact {
    depth: f64,
    normal: V3,
}

/// The thread + needle particle system.
#[derive(Debug, Clone)]
pub struct Rope {
    pub x: Vec<V3>,
    pub v: Vec<V3>,
    prev: Vec<V3>,
    /// Inverse masses (0 while a particle is held by a jaw).
    pub w: Vec<f64>,
    free_w: Vec<f64>,
    pub radius: Vec<f64>,
    /// Number of thread particles (0..n_thread).
    pub n_thread: usize,
    pub seg_len: f64,
    pub thread_radius: f64,
    pub needle: Needle,
    segments: Vec<Segment>,
    bend_compliance: f64,
    damping: f64,
    self_friction: f64,
    pairs: Vec<(u32, u32)>,
    hash: SpatialHash,
    contact: Vec<EnvContact>,
    /// Thread particles held kinematically (sorted), for the tethers.
    anchors: Vec<usize>,
    /// Whether any needle particle touched the environment in the last step.
    pub needle_in_contact: bool,
    /// Steps until the self-contact candidate pairs are rebuilt.
    pairs_age: usize,
    /// Nearest held particle of each thread particle (u32::MAX: none).
    tether_to: Vec<u32>,
}

/// Self-contact candidates are rebuilt every this many steps (with a margin that covers the
/// relative motion in between).
const PAIR_REBUILD_STEPS: usize = 5;
/// Stretch sweeps added after the friction passes while a jaw holds the thread.
const EXTRA_SWEEPS_WHEN_HELD: usize = 24;
/// Extra search distance for self-contact candidates (m).
const PAIR_MARGIN_M: f64 = 0.001;

/// Resamples a polyline at arc-length spacing `ds` for total length `len` (extends the last
/// segment straight if the polyline is shorter).
pub fn resample_polyline(path: &[V3], len: f64, ds: f64) -> Vec<V3> {
    let n = (len / ds).round().max(1.0) as usize;
    let ds = len / n as f64;
    let mut out = Vec::with_capacity(n + 1);
    let mut seg = 0usize;
    let mut seg_start_s = 0.0;
    for k in 0..=n {
        let s = k as f64 * ds;
        loop {
            let l = (path[seg + 1] - path[seg]).norm();
            if s <= seg_start_s + l || seg + 2 >= path.len() {
                let t = if l > 1e-15 { (s - seg_start_s) / l } else { 0.0 };
                out.push(path[seg] + (path[seg + 1] - path[seg]) * t);
                break;
            }
            seg_start_s += l;
            seg += 1;
        }
    }
    out
}

impl Rope {
    /// Builds the thread along its path and the needle at its start, lying flat (normal to
    /// world z), the arc continuing the thread's direction backwards.
    pub fn new(thread: &ThreadConfig, needle: &NeedleConfig, env: &Environment) -> Rope {
        let path: Vec<V3> = thread.path_m.iter().map(|p| V3::from(*p)).collect();
        let xs = resample_polyline(&path, thread.length_m, thread.segment_length_m);
        let n_thread = xs.len();
        let seg_len = thread.length_m / (n_thread - 1) as f64;
        let m_thread = thread.mass_kg / n_thread as f64;
        let mut x = xs;
        let mut mass = vec![m_thread; n_thread];
        let mut radius = vec![thread.radius_m; n_thread];

        // Needle: half circle, swage at particle 0, tangent there = −thread direction.
        let rad = needle.arc_length_m / std::f64::consts::PI;
        let mut dir = x[1] - x[0];
        dir.z = 0.0;
        let dir = dir.try_normalize(1e-12).unwrap_or(V3::x());
        let up = V3::z();
        let side = if needle.curls_left { 1.0 } else { -1.0 };
        // Frame: local y = tangent at the swage (−dir), local z = ±up, local x = y × z.
        let ly = -dir;
        let lz = up * side;
        let lx = ly.cross(&lz);
        let rot = nalgebra::Rotation3::from_basis_unchecked(&[lx, ly, lz]);
        let center = x[0] - lx * rad;
        let np = needle.particles;
        let mut idx = vec![0usize];
        let mut rest = vec![V3::new(rad, 0.0, 0.0)];
        let m_needle = needle.mass_kg / np as f64;
        mass[0] += m_needle;
        radius[0] = needle.wire_radius_m;
        for k in 1..np {
            let th = std::f64::consts::PI * k as f64 / (np - 1) as f64;
            let local = V3::new(rad * th.cos(), rad * th.sin(), 0.0);
            let mut p = center + rot * local;
            // Rest on the tissue below.
            let (d, n) = env.distance(&p);
            if d < needle.wire_radius_m {
                p += n * (needle.wire_radius_m - d);
            }
            idx.push(x.len());
            rest.push(local);
            x.push(p);
            mass.push(m_needle);
            radius.push(needle.wire_radius_m);
        }
        let nmass: Vec<f64> = idx.iter().map(|&i| mass[i]).collect();
        let total: f64 = nmass.iter().sum();
        let rest_com = rest.iter().zip(&nmass).map(|(r, m)| r * *m).sum::<V3>() / total;
        let mut segments = Vec::new();
        for i in 0..n_thread - 1 {
            segments.push(Segment { a: i as u32, b: i as u32 + 1, r: thread.radius_m, thread: Some(i as u32) });
        }
        for k in 0..np - 1 {
            segments.push(Segment { a: idx[k] as u32, b: idx[k + 1] as u32, r: needle.wire_radius_m, thread: None });
        }
        let w: Vec<f64> = mass.iter().map(|m| 1.0 / m).collect();
        let n = x.len();
        let mut rope = Rope {
            v: vec![V3::zeros(); n],
            prev: x.clone(),
            x,
            free_w: w.clone(),
            w,
            radius,
            n_thread,
            seg_len,
            thread_radius: thread.radius_m,
            needle: Needle { idx, rest, mass: nmass, rest_com, pose: Isometry3::identity(), radius_m: rad, wire_radius_m: needle.wire_radius_m },
            segments,
            bend_compliance: thread.bending_compliance_m_per_n,
            damping: thread.damping_per_s,
            self_friction: thread.self_friction,
            pairs: Vec::new(),
            hash: SpatialHash::default(),
            contact: vec![EnvContact::default(); n],
            anchors: Vec::new(),
            needle_in_contact: false,
            pairs_age: 0,
            tether_to: Vec::new(),
        };
        let (mut x, w) = (std::mem::take(&mut rope.x), rope.w.clone());
        rope.needle.fit(&mut x, &w);
        rope.x = x;
        rope
    }

    /// Thread centreline (needle end first).
    pub fn centerline(&self) -> &[V3] {
        &self.x[..self.n_thread]
    }

    /// Arc length of the current centreline (m).
    pub fn thread_length(&self) -> f64 {
        self.centerline().windows(2).map(|p| (p[1] - p[0]).norm()).sum()
    }

    /// Rest length of the thread (m).
    pub fn rest_length(&self) -> f64 {
        self.seg_len * (self.n_thread - 1) as f64
    }

    /// Number of thread segments.
    pub fn segment_count(&self) -> usize {
        self.n_thread - 1
    }

    /// Makes particle `i` kinematic (held) or free again.
    pub fn set_held(&mut self, i: usize, held: bool) {
        self.w[i] = if held { 0.0 } else { self.free_w[i] };
        self.anchors.retain(|&a| a != i);
        if held && i < self.n_thread {
            self.anchors.push(i);
            self.anchors.sort_unstable();
        }
        self.update_tether_targets();
        if !held {
            self.v[i] = V3::zeros();
        }
    }

    /// Whether particle `i` is held.
    pub fn is_held(&self, i: usize) -> bool {
        self.w[i] == 0.0
    }

    /// The largest speed of any particle (m/s).
    pub fn max_speed(&self) -> f64 {
        self.v.iter().map(|v| v.norm()).fold(0.0, f64::max)
    }

    fn build_pairs(&mut self) {
        let margin = PAIR_MARGIN_M;
        let lens: Vec<f64> = self.segments.iter().map(|s| (self.x[s.b as usize] - self.x[s.a as usize]).norm()).collect();
        let max_len = lens.iter().copied().fold(0.0, f64::max);
        let max_r = self.segments.iter().map(|s| s.r).fold(0.0, f64::max);
        let cell = max_len + 2.0 * max_r + margin;
        let mids: Vec<V3> = self.segments.iter().map(|s| (self.x[s.a as usize] + self.x[s.b as usize]) * 0.5).collect();
        self.hash.build(&mids, cell);
        self.pairs.clear();
        // Stamps instead of sorting: a bucket reached through two neighbour cells (hash
        // collision) must not yield a pair twice.
        let mut stamp = vec![u32::MAX; self.segments.len()];
        for si in 0..self.segments.len() {
            let k = self.hash.keys[si];
            let (la, ra) = (lens[si], self.segments[si].r);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let b = self.hash.bucket((k.0 + dx, k.1 + dy, k.2 + dz));
                        for e in self.hash.start[b]..self.hash.start[b + 1] {
                            let sj = self.hash.entries[e as usize] as usize;
                            if sj <= si || stamp[sj] == si as u32 {
                                continue;
                            }
                            stamp[sj] = si as u32;
                            let reach = 0.5 * (la + lens[sj]) + ra + self.segments[sj].r + margin;
                            if (mids[si] - mids[sj]).norm_squared() < reach * reach && !self.excluded(si, sj) {
                                self.pairs.push((si as u32, sj as u32));
                            }
                        }
                    }
                }
            }
        }
    }

    fn excluded(&self, si: usize, sj: usize) -> bool {
        let (a, b) = (self.segments[si], self.segments[sj]);
        if a.a == b.a || a.a == b.b || a.b == b.a || a.b == b.b {
            return true;
        }
        match (a.thread, b.thread) {
            (Some(i), Some(j)) => i.abs_diff(j) <= 2,
            (None, None) => true,
            (Some(i), None) | (None, Some(i)) => i <= 1,
        }
    }

    /// Advances by `dt` with `iterations` constraint sweeps.
    pub fn step(&mut self, env: &Environment, dt: f64, iterations: usize) {
        let n = self.x.len();
        for i in 0..n {
            self.prev[i] = self.x[i];
            if self.w[i] > 0.0 {
                self.v[i] += GRAVITY * dt;
                self.x[i] += self.v[i] * dt;
            }
            self.contact[i] = EnvContact::default();
        }
        if self.pairs_age == 0 || 2.0 * self.max_speed() * dt * PAIR_REBUILD_STEPS as f64 > PAIR_MARGIN_M {
            self.build_pairs();
            self.pairs_age = PAIR_REBUILD_STEPS;
        }
        self.pairs_age -= 1;
        let alpha_bend = self.bend_compliance / (dt * dt);
        let mut lambda_bend = vec![0.0; self.n_thread.saturating_sub(2)];
        // Contacts first in every sweep (friction in the first), the thread's own constraints
        // after them: friction only removes the sliding the constraints do not demand, so a
        // thread pulled over the tissue slides instead of stretching.
        for it in 0..iterations {
            self.solve_environment(env);
            if it == 0 {
                self.apply_friction(env);
            }
            self.solve_self_contact();
            self.solve_bending(alpha_bend, &mut lambda_bend);
            self.solve_stretch(it % 2 == 1);
            self.solve_tethers();
            self.fit_needle();
        }
        if !self.anchors.is_empty() {
            // Held thread is pulled: extra inextensibility sweeps (after the last friction
            // pass, so a taut tail slides over the tissue instead of stretching).
            for k in 0..EXTRA_SWEEPS_WHEN_HELD {
                self.solve_stretch(k % 2 == 1);
                if k % 4 == 3 {
                    self.solve_tethers();
                }
            }
        }
        self.solve_environment(env);
        self.fit_needle();
        let decay = (-self.damping * dt).exp();
        self.needle_in_contact = false;
        for i in 0..n {
            self.v[i] = if self.w[i] > 0.0 { (self.x[i] - self.prev[i]) / dt * decay } else { (self.x[i] - self.prev[i]) / dt };
        }
        self.needle_in_contact = self.needle.idx.iter().any(|&i| self.contact[i].depth > 0.0 || env.distance(&self.x[i]).0 < self.radius[i] + 1e-5);
    }

    fn fit_needle(&mut self) {
        let mut x = std::mem::take(&mut self.x);
        self.needle.fit(&mut x, &self.w);
        self.x = x;
    }

    fn solve_stretch(&mut self, backwards: bool) {
        let m = self.n_thread - 1;
        for k in 0..m {
            let i = if backwards { m - 1 - k } else { k };
            let (wa, wb) = (self.w[i], self.w[i + 1]);
            let ws = wa + wb;
            if ws == 0.0 {
                continue;
            }
            let d = self.x[i + 1] - self.x[i];
            let l = d.norm();
            if l < 1e-15 {
                continue;
            }
            let c = l - self.seg_len;
            let corr = d * (c / (l * ws));
            self.x[i] += corr * wa;
            self.x[i + 1] -= corr * wb;
        }
    }

    #[allow(clippy::needless_range_loop)] // i indexes x[i], x[i + 2] and lambda[i] together
    fn solve_bending(&mut self, alpha: f64, lambda: &mut [f64]) {
        let rest = 2.0 * self.seg_len;
        for i in 0..self.n_thread.saturating_sub(2) {
            let (wa, wb) = (self.w[i], self.w[i + 2]);
            let ws = wa + wb;
            if ws == 0.0 {
                continue;
            }
            let d = self.x[i + 2] - self.x[i];
            let l = d.norm();
            if l < 1e-15 || l >= rest {
                continue;
            }
            let c = l - rest;
            let dl = (-c - alpha * lambda[i]) / (ws + alpha);
            lambda[i] += dl;
            let nrm = d / l;
            self.x[i] -= nrm * (dl * wa);
            self.x[i + 2] += nrm * (dl * wb);
        }
    }

    /// For every thread particle, its nearest held particle along the thread (recomputed
    /// when the held set changes).
    fn update_tether_targets(&mut self) {
        self.tether_to.clear();
        if self.anchors.is_empty() {
            return;
        }
        for k in 0..self.n_thread {
            let pos = self.anchors.partition_point(|&a| a < k);
            let mut best: Option<usize> = None;
            for c in [pos.checked_sub(1), (pos < self.anchors.len()).then_some(pos)].into_iter().flatten() {
                let a = self.anchors[c];
                if best.is_none_or(|b| a.abs_diff(k) < b.abs_diff(k)) {
                    best = Some(a);
                }
            }
            self.tether_to.push(best.map_or(u32::MAX, |a| a as u32));
        }
    }

    fn solve_tethers(&mut self) {
        if self.anchors.is_empty() {
            return;
        }
        for k in 0..self.n_thread {
            if self.w[k] == 0.0 {
                continue;
            }
            let a = self.tether_to[k];
            if a == u32::MAX {
                continue;
            }
            let a = a as usize;
            let max = self.seg_len * a.abs_diff(k) as f64;
            let d = self.x[k] - self.x[a];
            let l2 = d.norm_squared();
            if l2 > max * max {
                self.x[k] = self.x[a] + d * (max / l2.sqrt());
            }
        }
        // The needle hangs from particle 0: bound its particles too.
        if let Some(&a) = self.anchors.first() {
            let base = self.seg_len * a as f64;
            for k in 1..self.needle.idx.len() {
                let i = self.needle.idx[k];
                let max = base + (self.needle.rest[k] - self.needle.rest[0]).norm();
                let d = self.x[i] - self.x[a];
                let l = d.norm();
                if l > max && self.w[i] > 0.0 {
                    self.x[i] = self.x[a] + d * (max / l);
                }
            }
        }
    }

    fn solve_self_contact(&mut self) {
        for &(si, sj) in &self.pairs {
            let (sa, sb) = (self.segments[si as usize], self.segments[sj as usize]);
            let (a0, a1, b0, b1) = (sa.a as usize, sa.b as usize, sb.a as usize, sb.b as usize);
            let (s, t) = closest_params(&self.x[a0], &self.x[a1], &self.x[b0], &self.x[b1]);
            let p = self.x[a0] + (self.x[a1] - self.x[a0]) * s;
            let q = self.x[b0] + (self.x[b1] - self.x[b0]) * t;
            let d = p - q;
            let dist = d.norm();
            let rr = sa.r + sb.r;
            if dist >= rr {
                continue;
            }
            let nrm = if dist > 1e-12 { d / dist } else { V3::z() };
            let wa0 = (1.0 - s) * (1.0 - s) * self.w[a0];
            let wa1 = s * s * self.w[a1];
            let wb0 = (1.0 - t) * (1.0 - t) * self.w[b0];
            let wb1 = t * t * self.w[b1];
            let wsum = wa0 + wa1 + wb0 + wb1;
            if wsum == 0.0 {
                continue;
            }
            let lam = (rr - dist) / wsum;
            // Friction: damp the relative tangential displacement of this step.
            let pa_prev = self.prev[a0] * (1.0 - s) + self.prev[a1] * s;
            let pb_prev = self.prev[b0] * (1.0 - t) + self.prev[b1] * t;
            let rel = (p - pa_prev) - (q - pb_prev);
            let rel_t = rel - nrm * rel.dot(&nrm);
            let rt = rel_t.norm();
            let fr = if rt > 1e-15 { rel_t * (((self.self_friction * (rr - dist)) / rt).min(1.0)) } else { V3::zeros() };
            let da = nrm * lam - fr / wsum;
            self.x[a0] += da * ((1.0 - s) * self.w[a0]);
            self.x[a1] += da * (s * self.w[a1]);
            self.x[b0] -= da * ((1.0 - t) * self.w[b0]);
            self.x[b1] -= da * (t * self.w[b1]);
        }
    }

    fn solve_environment(&mut self, env: &Environment) {
        for i in 0..self.x.len() {
            if self.w[i] == 0.0 {
                continue;
            }
            let (d, nrm) = env.distance(&self.x[i]);
            let pen = self.radius[i] - d;
            if pen > 0.0 {
                self.x[i] += nrm * pen;
                let c = &mut self.contact[i];
                c.depth += pen;
                c.normal = nrm;
            }
        }
        let _ = env.tissue_friction;
    }

    fn apply_friction(&mut self, env: &Environment) {
        let mu = env.tissue_friction;
        for i in 0..self.x.len() {
            let c = self.contact[i];
            if c.depth <= 0.0 || self.w[i] == 0.0 {
                continue;
            }
            let dx = self.x[i] - self.prev[i];
            let dt_ = dx - c.normal * dx.dot(&c.normal);
            let l = dt_.norm();
            if l < mu * c.depth {
                self.x[i] -= dt_;
            } else if l > 1e-15 {
                self.x[i] -= dt_ * (mu * c.depth / l);
            }
        }
    }

    /// Smallest distance between non-adjacent thread segments minus the thread diameter
    /// (negative = interpenetration), over all pairs (O(n²), for tests and diagnostics).
    pub fn min_self_clearance(&self) -> f64 {
        let mut best = f64::INFINITY;
        for (si, sa) in self.segments.iter().enumerate() {
            for (sj, sb) in self.segments.iter().enumerate().skip(si + 1) {
                if self.excluded(si, sj) {
                    continue;
                }
                let (a0, a1, b0, b1) = (sa.a as usize, sa.b as usize, sb.a as usize, sb.b as usize);
                let (s, t) = closest_params(&self.x[a0], &self.x[a1], &self.x[b0], &self.x[b1]);
                let p = self.x[a0] + (self.x[a1] - self.x[a0]) * s;
                let q = self.x[b0] + (self.x[b1] - self.x[b0]) * t;
                best = best.min((p - q).norm() - (sa.r + sb.r));
            }
        }
        best
    }
}

/// Parameters (s, t) ∈ [0,1]² of the closest points of segments p1–q1 and p2–q2 (Ericson).
pub fn closest_params(p1: &V3, q1: &V3, p2: &V3, q2: &V3) -> (f64, f64) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(&d1);
    let e = d2.dot(&d2);
    let f = d2.dot(&r);
    const EPS: f64 = 1e-18;
    if a <= EPS && e <= EPS {
        return (0.0, 0.0);
    }
    if a <= EPS {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e <= EPS {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let mut s = if denom > EPS { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_params_of_crossing_segments() {
        let (s, t) = closest_params(&V3::new(-1.0, 0.0, 0.0), &V3::new(1.0, 0.0, 0.0), &V3::new(0.0, -1.0, 1.0), &V3::new(0.0, 1.0, 1.0));
        assert!((s - 0.5).abs() < 1e-12 && (t - 0.5).abs() < 1e-12);
        let (s, t) = closest_params(&V3::zeros(), &V3::x(), &V3::new(2.0, 1.0, 0.0), &V3::new(3.0, 1.0, 0.0));
        assert_eq!((s, t), (1.0, 0.0));
    }

    #[test]
    fn resample_keeps_length_and_extends() {
        let path = vec![V3::zeros(), V3::new(0.01, 0.0, 0.0), V3::new(0.01, 0.01, 0.0)];
        let pts = resample_polyline(&path, 0.03, 0.001);
        assert_eq!(pts.len(), 31);
        let len: f64 = pts.windows(2).map(|p| (p[1] - p[0]).norm()).sum();
        assert!((len - 0.03).abs() < 1e-9, "{len}");
        assert!((pts[30] - V3::new(0.01, 0.02, 0.0)).norm() < 1e-9);
    }
}
