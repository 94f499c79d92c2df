//! Contacts of the thread: against the tissue, props and gauze; against the tools (jaw blades,
//! wrist, shaft — kinematic, so only the thread moves); against the needle; and against itself,
//! so loops and crossings rest on each other.
//!
//! Contacts with the surroundings and the tools are found before the thread's solve and enter
//! it as one-sided penalties with Coulomb friction ([`gather`]; the friction limit is μ times
//! the normal force of the step before, bounded by [`friction_load`]), so a stiff thread bends as a whole around a blade
//! that pushes one of its points, and sticks or slides consistently with its own elasticity,
//! instead of fighting corrections made after the solve; a strand lying on another rests on it
//! the same way ([`SelfContact::planes`]). The position passes after the solve
//! ([`environment`], [`tool`], [`needle`], [`SelfContact`]) are the safety net for what the
//! solve left, and self-contact (with friction: the tangential displacement of the step is
//! removed up to μ·depth, shortened by μ·depth beyond).
//!
//! Tools can move faster than a thread point's radius per step; a point that crossed a blade's
//! mid-plane since the start of the step is put back on the side it came from, so a closing
//! jaw squeezes the thread between its blades instead of passing through it.

use nalgebra::Vector3;

use crate::environment::Environment;
use crate::needle::Needle;
use crate::rod::ContactPlane;
use crate::tool::ToolShape;

type V3 = Vector3<f64>;

/// Removes the tangential part of `moved` (a step's displacement at a contact with normal `n`
/// and depth `depth`) as Coulomb friction allows; returns the correction to add.
fn friction(moved: &V3, n: &V3, depth: f64, mu: f64) -> V3 {
    let tangential = moved - n * moved.dot(n);
    let l = tangential.norm();
    if l < 1e-15 {
        return V3::zeros();
    }
    if l <= mu * depth { -tangential } else { -tangential * (mu * depth / l) }
}

/// The normal load a particle's friction may take from the step before, in multiples of its
/// weight. A penalty's force in the step a point lands is an impact transient, thousands of
/// times its weight; as a friction limit in the next step it made the sticking light particles
/// ring against their stiff segments until the thread exploded (above about 1000 weights on the
/// generated scenes; stable at 1 to 100). A thread lying, sliding, or pulled over a bump is
/// pressed well below this bound, except under a strong tension around a sharp bend, where the
/// simulated friction is then lower than a real one (docs/simulator.md, "Limits").
pub const FRICTION_LOAD_MAX_WEIGHTS: f64 = 100.0;

/// The normal forces the next step's friction limits use: the last step's, bounded by
/// [`FRICTION_LOAD_MAX_WEIGHTS`] times each particle's weight.
pub fn friction_load(normal_force: &[f64], mass_kg: &[f64], gravity_m_s2: f64) -> Vec<f64> {
    normal_force.iter().zip(mass_kg).map(|(f, m)| f.min(FRICTION_LOAD_MAX_WEIGHTS * m * gravity_m_s2)).collect()
}

/// Stiffness of the contact penalties in the thread's solve (N/m).
pub const CONTACT_STIFFNESS_N_M: f64 = 1.0e4;

/// Contacts this far from touching are included in a step's solve (they may close during it).
const SKIN_M: f64 = 0.0005;

/// The contacts of the thread's particles (at their first iterate `x0`) with the surroundings
/// and the tools, for the solve. `held[a][i]`: particle i is held by arm a's jaw (left to the
/// grip). Pinned particles have none.
#[allow(clippy::too_many_arguments)]
pub fn gather(x0: &[V3], start: &[V3], pinned: &[bool], held: &[Vec<bool>; 2], normal_force: &[f64], env: &Environment, shapes: &[ToolShape; 2], radius: f64, mu_tissue: f64, mu_jaw: f64, out: &mut Vec<ContactPlane>) {
    out.clear();
    let k = CONTACT_STIFFNESS_N_M;
    let bounds = [shapes[0].bounds(), shapes[1].bounds()];
    for i in 0..x0.len() {
        if pinned[i] {
            continue;
        }
        let p = x0[i];
        let pressed = normal_force[i] > 0.0;
        if let Some(t) = env.touch(&p, &start[i], radius + SKIN_M, mu_tissue) {
            let point = p - t.normal * (radius + SKIN_M - t.depth_m);
            out.push(ContactPlane { particle: i, point, normal: t.normal, reach: radius, stiffness_n_m: k, friction: t.friction, anchor: start[i], friction_limit_n: t.friction * normal_force[i], pressed_before: pressed });
        }
        for (a, shape) in shapes.iter().enumerate() {
            let (c, r) = bounds[a];
            if held[a][i] || (p - c).norm() > r + radius + SKIN_M {
                continue;
            }
            for b in &shape.blades {
                let n = b.normal();
                let q = b.closest(&p);
                let reach = b.radius + radius;
                let side0 = (start[i] - b.closest(&start[i])).dot(&n);
                let d = p - q;
                let dist = d.norm();
                let normal = if b.over(&p) && side0 != 0.0 {
                    n * side0.signum()
                } else if dist > 1e-12 {
                    d / dist
                } else {
                    continue;
                };
                if d.dot(&normal) < reach + SKIN_M {
                    out.push(ContactPlane { particle: i, point: q, normal, reach, stiffness_n_m: k, friction: mu_jaw, anchor: start[i], friction_limit_n: mu_jaw * normal_force[i], pressed_before: pressed });
                }
            }
            for cap in [&shape.wrist, &shape.shaft] {
                let q = cap.closest(&p);
                let d = p - q;
                let dist = d.norm();
                let reach = cap.radius + radius;
                if dist < reach + SKIN_M && dist > 1e-12 {
                    out.push(ContactPlane { particle: i, point: q, normal: d / dist, reach, stiffness_n_m: k, friction: mu_jaw, anchor: start[i], friction_limit_n: mu_jaw * normal_force[i], pressed_before: pressed });
                }
            }
        }
    }
}

/// After the solve: the normal force each particle's contacts carried (N, for the next step's
/// friction limits), the touching particles marked, and what a penalty left inside pushed out.
pub fn settle_contacts(x: &mut [V3], planes: &[ContactPlane], normal_force: &mut [f64], touching: &mut [bool]) {
    normal_force.iter_mut().for_each(|f| *f = 0.0);
    touching.iter_mut().for_each(|t| *t = false);
    for c in planes {
        let i = c.particle;
        let pen = c.penetration(&x[i]);
        if pen <= -1e-6 {
            continue;
        }
        touching[i] = true;
        normal_force[i] += c.stiffness_n_m * pen.max(0.0);
    }
    for c in planes {
        let left = c.penetration(&x[c.particle]);
        if left > 0.0 {
            x[c.particle] += c.normal * left;
        }
    }
}

/// Thread particles against the tissue, props and gauze; returns how many touched.
pub fn environment(x: &mut [V3], start: &[V3], pinned: &[bool], env: &Environment, radius: f64, mu: f64, touching: &mut [bool]) -> usize {
    let mut count = 0;
    for i in 0..x.len() {
        touching[i] = false;
        if pinned[i] {
            continue;
        }
        let Some(t) = env.touch(&x[i], &start[i], radius, mu) else { continue };
        x[i] += t.normal * t.depth_m;
        x[i] += friction(&(x[i] - start[i]), &t.normal, t.depth_m, t.friction);
        touching[i] = true;
        count += 1;
    }
    count
}

/// What a tool contact pass reports.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ToolContacts {
    pub touched: usize,
}

/// Thread particles against one tool (pushed out of blades, wrist and shaft); particles the
/// tool's own jaw holds (`held`) are left to the grip.
pub fn tool(x: &mut [V3], start: &[V3], pinned: &[bool], held: &[bool], shape: &ToolShape, radius: f64, mu: f64) -> ToolContacts {
    let (c, r) = shape.bounds();
    let mut out = ToolContacts::default();
    for i in 0..x.len() {
        if pinned[i] || held[i] || (x[i] - c).norm() > r + radius {
            continue;
        }
        for b in &shape.blades {
            let n = b.normal();
            let q = b.closest(&x[i]);
            let reach = b.radius + radius;
            // Which side of the blade the point came from (the blade moved since: compare with
            // where the blade is now, as tools move little per step).
            let side0 = (start[i] - b.closest(&start[i])).dot(&n);
            let d = x[i] - q;
            let side = d.dot(&n);
            let crossed = b.over(&x[i]) && side0 != 0.0 && side.signum() != side0.signum();
            let dist = d.norm();
            if crossed || dist < reach {
                let normal = if crossed || dist < 1e-12 { n * side0.signum() } else { d / dist };
                let target = q + normal * reach;
                let depth = (target - x[i]).dot(&normal);
                x[i] = target + (x[i] - q - normal * (x[i] - q).dot(&normal));
                x[i] += friction(&(x[i] - start[i]), &normal, depth.max(0.0), mu);
                out.touched += 1;
            }
        }
        for cap in [&shape.wrist, &shape.shaft] {
            let q = cap.closest(&x[i]);
            let d = x[i] - q;
            let dist = d.norm();
            let reach = cap.radius + radius;
            if dist < reach {
                let normal = if dist > 1e-12 { d / dist } else { V3::z() };
                let depth = reach - dist;
                x[i] += normal * depth;
                x[i] += friction(&(x[i] - start[i]), &normal, depth, mu);
                out.touched += 1;
            }
        }
    }
    out
}

/// Thread particles against the needle's wire (the needle is far heavier: only the thread
/// moves). Particle 0 and its neighbours are the swage and are left alone.
pub fn needle(x: &mut [V3], pinned: &[bool], needle: &Needle, radius: f64) {
    let pts = needle.points();
    let reach = radius + needle.wire_radius_m;
    let swage = pts[0];
    for i in 3..x.len() {
        if pinned[i] || (x[i] - swage).norm() > 2.0 * needle.radius_m + reach {
            continue;
        }
        for s in pts.windows(2) {
            let ab = s[1] - s[0];
            let t = ((x[i] - s[0]).dot(&ab) / ab.norm_squared().max(1e-18)).clamp(0.0, 1.0);
            let q = s[0] + ab * t;
            let d = x[i] - q;
            let dist = d.norm();
            if dist < reach && dist > 1e-12 {
                x[i] += d / dist * (reach - dist);
            }
        }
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

/// A spatial hash of segment midpoints (counting sort into buckets).
#[derive(Debug, Clone, Default)]
struct SpatialHash {
    start: Vec<u32>,
    entries: Vec<u32>,
    keys: Vec<(i64, i64, i64)>,
}

impl SpatialHash {
    fn bucket(&self, k: (i64, i64, i64)) -> usize {
        let h = (k.0.wrapping_mul(73_856_093)) ^ (k.1.wrapping_mul(19_349_663)) ^ (k.2.wrapping_mul(83_492_791));
        // the bucket count is a power of two
        (h as u64 & (self.start.len() as u64 - 2)) as usize
    }
    fn build(&mut self, mids: &[V3], cell: f64) {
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

/// The closest points of the thread's segments (a, a + 1) and (b, b + 1) at positions `x`:
/// their parameters along each segment and the points.
fn segments_closest(x: &[V3], a: usize, b: usize) -> (f64, f64, V3, V3) {
    let (s, t) = closest_params(&x[a], &x[a + 1], &x[b], &x[b + 1]);
    (s, t, x[a] + (x[a + 1] - x[a]) * s, x[b] + (x[b + 1] - x[b]) * t)
}

/// Self-contact of the thread: candidate segment pairs from a spatial hash, rebuilt when a
/// particle has moved by half the search margin since the last build (until then no pair
/// outside the list can have come into contact).
#[derive(Debug, Clone, Default)]
pub struct SelfContact {
    pairs: Vec<(u32, u32)>,
    hash: SpatialHash,
    /// The positions the pairs were found at.
    built_at: Vec<V3>,
}

/// Extra search distance for candidates (m).
const PAIR_MARGIN_M: f64 = 0.002;

/// A strand rests on another where the normal from the other to it is within 60° of up:
/// only the upper strand of a crossing gets a plane (the lower one rests on the tissue, and
/// strands side by side are left to the position pass).
const RESTS_ON_COS: f64 = 0.5;

/// Segments closer than this share of a diameter at the start of a step overlap: they get no
/// plane in the solve ([`SelfContact::planes`]).
const OVERLAP_SHARE: f64 = 0.9;

impl SelfContact {
    /// Segments this close along the thread never collide (they are neighbours).
    const EXCLUDED: usize = 2;

    fn build(&mut self, x: &[V3], radius: f64) {
        let n = x.len() - 1;
        let lens: Vec<f64> = (0..n).map(|k| (x[k + 1] - x[k]).norm()).collect();
        let max_len = lens.iter().copied().fold(0.0, f64::max);
        let cell = max_len + 2.0 * radius + PAIR_MARGIN_M;
        let mids: Vec<V3> = (0..n).map(|k| (x[k] + x[k + 1]) * 0.5).collect();
        self.hash.build(&mids, cell);
        self.pairs.clear();
        // Stamps instead of sorting: a bucket reached through two neighbour cells (hash
        // collision) must not yield a pair twice.
        let mut stamp = vec![u32::MAX; n];
        for si in 0..n {
            let k = self.hash.keys[si];
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let b = self.hash.bucket((k.0 + dx, k.1 + dy, k.2 + dz));
                        for e in self.hash.start[b]..self.hash.start[b + 1] {
                            let sj = self.hash.entries[e as usize] as usize;
                            if sj <= si + Self::EXCLUDED || stamp[sj] == si as u32 {
                                continue;
                            }
                            stamp[sj] = si as u32;
                            let reach = 0.5 * (lens[si] + lens[sj]) + 2.0 * radius + PAIR_MARGIN_M;
                            if (mids[si] - mids[sj]).norm_squared() < reach * reach {
                                self.pairs.push((si as u32, sj as u32));
                            }
                        }
                    }
                }
            }
        }
    }

    /// The thread's contacts with itself for the solve, appended to `out`: for each pair of
    /// segments closer than a diameter plus the skin at the first iterate `x0`, one lying on
    /// the other ([`RESTS_ON_COS`]), the particles of the upper segment get a one-sided plane
    /// at the lower segment's closest point, facing away from it, at a diameter's reach (one
    /// plane per particle, its nearest). A strand lying across another then rests on it inside
    /// the solve, as on the tissue, instead of falling through it in every step's solve and
    /// being pushed back by [`SelfContact::resolve`] after it (which, with the Newton
    /// iterations chasing the fall, kept a crossing awake and unconverged: 7–8 iterations per
    /// step on most Hard scenes). `load`: the friction load of each particle
    /// ([`friction_load`]).
    pub fn planes(&mut self, x0: &[V3], start: &[V3], pinned: &[bool], radius: f64, mu: f64, load: &[f64], out: &mut Vec<ContactPlane>) {
        self.refresh(x0, radius);
        let rr = 2.0 * radius;
        let mut nearest: Vec<Option<(f64, V3, V3)>> = vec![None; x0.len()];
        for &(si, sj) in &self.pairs {
            let (a0, a1, b0, b1) = (si as usize, si as usize + 1, sj as usize, sj as usize + 1);
            let (_, _, p, q) = segments_closest(x0, a0, b0);
            let d = p - q;
            let dist = d.norm();
            // close, and one of the two lying on the other
            if dist >= rr + SKIN_M || dist < 1e-12 || (d.z / dist).abs() <= RESTS_ON_COS {
                continue;
            }
            // Strands that overlapped at the start of the step (a loop laid down crossing
            // itself) are parted by `resolve`'s position pass alone: a penalty a fraction of a
            // diameter deep is an impulse that flings a light thread.
            let (_, _, p0, q0) = segments_closest(start, a0, b0);
            let gap0 = (p0 - q0).norm();
            if gap0 < OVERLAP_SHARE * rr {
                continue;
            }
            let nrm = d / dist;
            // Each particle's plane is offset by the particle's height above its segment's
            // contact point along the normal, so that at x0 it is exactly as deep as the contact
            // point: the far end of a segment tilted against the other strand is not pushed.
            for (i, other, own, normal) in [(a0, q, p, nrm), (a1, q, p, nrm), (b0, p, q, -nrm), (b1, p, q, -nrm)] {
                if !pinned[i] && normal.z > RESTS_ON_COS && nearest[i].is_none_or(|(best, _, _)| dist < best) {
                    nearest[i] = Some((dist, other + normal * (x0[i] - own).dot(&normal), normal));
                }
            }
        }
        for (i, c) in nearest.iter().enumerate() {
            if let Some((dist, point, normal)) = *c {
                // a contact already a little deep at x0 is held where it is
                out.push(ContactPlane { particle: i, point, normal, reach: rr.min(dist), stiffness_n_m: CONTACT_STIFFNESS_N_M, friction: mu, anchor: start[i], friction_limit_n: mu * load[i], pressed_before: load[i] > 0.0 });
            }
        }
    }

    /// Rebuilds the candidate pairs if a particle has moved by half the search margin since.
    fn refresh(&mut self, x: &[V3], radius: f64) {
        let half = 0.5 * PAIR_MARGIN_M;
        if self.built_at.len() != x.len() || x.iter().zip(&self.built_at).any(|(p, q)| (p - q).norm_squared() > half * half) {
            self.build(x, radius);
            self.built_at.clear();
            self.built_at.extend_from_slice(x);
        }
    }

    /// Pushes crossing segments apart (with friction), given the largest particle speed.
    pub fn resolve(&mut self, x: &mut [V3], start: &[V3], pinned: &[bool], radius: f64, mu: f64, max_speed: f64, dt: f64) {
        let _ = (max_speed, dt);
        self.refresh(x, radius);
        let rr = 2.0 * radius;
        let w = |i: usize| if pinned[i] { 0.0 } else { 1.0 };
        for &(si, sj) in &self.pairs {
            let (a0, a1, b0, b1) = (si as usize, si as usize + 1, sj as usize, sj as usize + 1);
            let (s, t, p, q) = segments_closest(x, a0, b0);
            let d = p - q;
            let dist = d.norm();
            if dist >= rr {
                continue;
            }
            let nrm = if dist > 1e-12 { d / dist } else { V3::z() };
            let (wa0, wa1, wb0, wb1) = ((1.0 - s) * (1.0 - s) * w(a0), s * s * w(a1), (1.0 - t) * (1.0 - t) * w(b0), t * t * w(b1));
            let wsum = wa0 + wa1 + wb0 + wb1;
            if wsum == 0.0 {
                continue;
            }
            let lam = (rr - dist) / wsum;
            let pa_prev = start[a0] * (1.0 - s) + start[a1] * s;
            let pb_prev = start[b0] * (1.0 - t) + start[b1] * t;
            let rel = (p - pa_prev) - (q - pb_prev);
            let fr = -friction(&rel, &nrm, rr - dist, mu);
            let da = nrm * lam - fr / wsum;
            x[a0] += da * ((1.0 - s) * w(a0));
            x[a1] += da * (s * w(a1));
            x[b0] -= da * ((1.0 - t) * w(b0));
            x[b1] -= da * (t * w(b1));
        }
    }

    /// Smallest distance between non-neighbouring segments minus the thread diameter
    /// (negative = interpenetration), over all pairs (O(n²), for tests and diagnostics).
    pub fn min_clearance(x: &[V3], radius: f64) -> f64 {
        let n = x.len() - 1;
        let mut best = f64::INFINITY;
        for si in 0..n {
            for sj in si + Self::EXCLUDED + 1..n {
                let (s, t) = closest_params(&x[si], &x[si + 1], &x[sj], &x[sj + 1]);
                let p = x[si] + (x[si + 1] - x[si]) * s;
                let q = x[sj] + (x[sj + 1] - x[sj]) * t;
                best = best.min((p - q).norm() - 2.0 * radius);
            }
        }
        best
    }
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
    fn friction_is_static_then_kinetic() {
        let n = V3::z();
        assert_eq!(friction(&V3::new(0.001, 0.0, 0.0), &n, 0.01, 0.5), V3::new(-0.001, 0.0, 0.0));
        let k = friction(&V3::new(0.01, 0.0, 0.0), &n, 0.001, 0.5);
        assert!((k.x + 0.0005).abs() < 1e-15);
    }
}
