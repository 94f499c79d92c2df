//! What a jaw does to what is between its blades: clamping the thread (grips held by
//! friction), clamping the needle, pinching tissue, releasing, slipping.
//!
//! - **Clamp.** While the jaw closes, the blades push the thread towards the mid-plane (the
//!   contact pass). A thread particle between the blades where the gap has shrunk to the
//!   thread's diameter is clamped: the jaw stops at that angle and holds the particle with a
//!   grip. Particles near the tips are squeezed outwards by the closing wedge (the blades'
//!   inner faces lean towards the tips) unless friction holds them — a grasp at the very tips
//!   can miss. Two strands clamped together are one capture with `strands: 2`.
//! - **Grip.** A grip ties a point of the thread to a point of the jaw's mid-plane (a stiff
//!   attachment in the thread's solve). The jaw holds it by friction: at most
//!   2·μ·F_clamp, with F_clamp = torque / r at the distance r from the pivot, shared by the
//!   clamped points. A pull beyond that slides the grip along the blades; past the tips or the
//!   blades' edges the thread is lost (a slip).
//! - **Needle.** The needle's wire clamped between the blades is held rigidly in the jaw. A
//!   jaw closing on a needle the other jaw holds takes it over (a regrasp): the later grip
//!   holds it, the earlier jaw stays closed on the wire and lets it slide.
//! - **Pinch.** Tissue between the blades at any time while they close.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::events::{EventKind, SlipCause, count_strands};
use crate::needle::Needle;
use crate::rod::{Attachment, Rod};
use crate::tissue::HeightField;
use crate::tool::ToolShape;

type V3 = Vector3<f64>;

/// Stiffness of a grip's attachment (N/m).
pub const GRIP_STIFFNESS_N_M: f64 = 2000.0;

/// A thread point held by a jaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grip {
    pub arm: usize,
    /// The held thread point: `(1 − t)·x_segment + t·x_{segment+1}`.
    pub segment: usize,
    pub t: f64,
    /// Where the jaw holds it, in the gripper frame (on the mid-plane, x = 0).
    pub local: V3,
}

impl Grip {
    /// The attachment the thread's solve uses.
    pub fn attachment(&self, tip: &Isometry3<f64>) -> Attachment {
        Attachment { segment: self.segment, t: self.t, target: (tip * Point3::from(self.local)).coords, stiffness_n_m: GRIP_STIFFNESS_N_M }
    }
    /// The particle nearest the held point.
    pub fn particle(&self) -> usize {
        if self.t < 0.5 { self.segment } else { self.segment + 1 }
    }
}

/// Thread particles the jaw clamps now, if any: those between the blades where the gap is no
/// wider than the thread (grouped into strands by the caller).
pub fn clamped_particles(shape: &ToolShape, rod: &Rod, thread_radius: f64) -> Vec<usize> {
    let (c, r) = shape.bounds();
    let mut out = Vec::new();
    for (i, p) in rod.x.iter().enumerate() {
        if (p - c).norm() > r {
            continue;
        }
        let local = shape.local(p);
        if !shape.in_wedge(&local, thread_radius) {
            continue;
        }
        let r_pivot = local.y + shape.jaw_length_m;
        if shape.half_gap_at(r_pivot) <= thread_radius * 1.05 {
            out.push(i);
        }
    }
    out
}

/// The needle sample the jaw clamps, if any (index into the needle's samples).
pub fn clamped_needle(shape: &ToolShape, needle: &Needle) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (k, p) in needle.points().iter().enumerate() {
        let local = shape.local(p);
        if !shape.in_wedge(&local, needle.wire_radius_m) {
            continue;
        }
        let r_pivot = local.y + shape.jaw_length_m;
        if shape.half_gap_at(r_pivot) <= needle.wire_radius_m * 1.05 {
            let depth = -local.y; // deeper in the jaw is better
            if best.is_none_or(|(_, d)| depth > d) {
                best = Some((k, depth));
            }
        }
    }
    best.map(|(k, _)| k)
}

/// The deepest tissue point between the blades (depth below the surface, point), if any.
pub fn tissue_between_blades(shape: &ToolShape, tissue: &HeightField) -> Option<(f64, V3)> {
    let l = shape.jaw_length_m;
    let mut deepest: Option<(f64, V3)> = None;
    for i in 1..=6 {
        let r = l * i as f64 / 6.0;
        let half = shape.half_gap_at(r);
        for j in -2..=2 {
            for k in -1..=1 {
                let local = V3::new(half * j as f64 / 2.0, r - l, shape.jaw_depth_m / 2.0 * k as f64);
                let p = (shape.tip * Point3::from(local)).coords;
                let depth = tissue.height(p.x, p.y) - p.z;
                if depth > 0.0 && deepest.is_none_or(|(d, _)| depth > d) {
                    deepest = Some((depth, p));
                }
            }
        }
    }
    deepest
}

/// Grips for the clamped particles, and the capture event.
pub fn grip_particles(arm: usize, shape: &ToolShape, rod: &Rod, clamped: &[usize]) -> (Vec<Grip>, EventKind) {
    let n = rod.x.len();
    let grips: Vec<Grip> = clamped
        .iter()
        .map(|&i| {
            let (segment, t) = if i + 1 < n { (i, 0.0) } else { (n - 2, 1.0) };
            let mut local = shape.local(&rod.x[i]);
            local.x = 0.0;
            Grip { arm, segment, t, local }
        })
        .collect();
    let strands = count_strands(clamped, 2);
    // arc length of each strand's middle particle
    let l = rod.material.segment_m;
    let mut arc_m = Vec::new();
    let mut start = 0;
    for k in 1..=clamped.len() {
        if k == clamped.len() || clamped[k] - clamped[k - 1] > 2 {
            let mid = clamped[(start + k - 1) / 2];
            arc_m.push(mid as f64 * l);
            start = k;
        }
    }
    (grips, EventKind::Capture { particles: clamped.to_vec(), strands, arc_m })
}

/// What a grip update found for one arm.
#[derive(Debug, Default, PartialEq)]
pub struct GripUpdate {
    /// Grips that slid out of the jaw.
    pub lost: usize,
}

/// Friction limit of the jaw on each of its `count` grips at gripper-frame `local` (N).
pub fn grip_limit_n(local: &V3, count: usize, jaw_length_m: f64, torque_n_m: f64, mu: f64) -> f64 {
    let r = (local.y + jaw_length_m).max(0.001);
    2.0 * mu * (torque_n_m / r) / count.max(1) as f64
}

/// Lets grips that are pulled harder than friction holds slide along the blades, re-anchors
/// them on the thread, and drops those that left the jaw. Returns how many were lost.
pub fn update_grips(grips: &mut Vec<Grip>, arm: usize, shape: &ToolShape, rod: &Rod, torque_n_m: f64, mu: f64) -> GripUpdate {
    let count = grips.iter().filter(|g| g.arm == arm).count();
    let mut lost = 0;
    let inv = shape.tip.inverse();
    let n = rod.x.len();
    grips.retain_mut(|g| {
        if g.arm != arm {
            return true;
        }
        let att = g.attachment(&shape.tip);
        let f = att.force(&rod.x);
        let limit = grip_limit_n(&g.local, count, shape.jaw_length_m, torque_n_m, mu);
        let fl = f.norm();
        if fl > limit {
            // slide: the held point moves towards where the thread pulls it
            let target = att.target - f / fl * ((fl - limit) / att.stiffness_n_m);
            let mut local = (inv * Point3::from(target)).coords;
            local.x = 0.0;
            g.local = local;
            // re-anchor to the thread point nearest the new target
            let world = (shape.tip * Point3::from(local)).coords;
            let (mut best, mut best_d) = ((g.segment, g.t), f64::INFINITY);
            let lo = g.segment.saturating_sub(3);
            let hi = (g.segment + 3).min(n - 2);
            for s in lo..=hi {
                let (a, b) = (rod.x[s], rod.x[s + 1]);
                let ab = b - a;
                let t = ((world - a).dot(&ab) / ab.norm_squared().max(1e-18)).clamp(0.0, 1.0);
                let d = (a + ab * t - world).norm();
                if d < best_d {
                    best = (s, t);
                    best_d = d;
                }
            }
            (g.segment, g.t) = best;
        }
        let inside = g.local.y <= 0.0005 && g.local.y >= -shape.jaw_length_m && g.local.z.abs() <= shape.jaw_depth_m / 2.0 + 0.0005;
        if !inside {
            lost += 1;
        }
        inside
    });
    GripUpdate { lost }
}

/// The slip event for grips lost this way.
pub fn slip(particles: usize, cause: SlipCause) -> EventKind {
    EventKind::Slip { particles, cause }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rod::RodMaterial;
    use crate::scene::JawConfig;
    use crate::tool::InstrumentShape;

    fn mat() -> RodMaterial {
        RodMaterial { segment_m: 0.002, linear_density_kg_m: 4e-5, bending_stiffness_n_m2: 3e-7, axial_stiffness_n: 95.0, damping_per_s: 2.0 }
    }

    #[test]
    fn the_grip_limit_is_larger_near_the_pivot() {
        let near = grip_limit_n(&V3::new(0.0, -0.008, 0.0), 1, 0.009, 0.03, 0.3);
        let tip = grip_limit_n(&V3::new(0.0, 0.0, 0.0), 1, 0.009, 0.03, 0.3);
        assert!(near > 5.0 * tip, "{near} vs {tip}");
        assert!((tip - 2.0 * 0.3 * 0.03 / 0.009).abs() < 1e-12);
    }

    #[test]
    fn a_hard_pull_slides_the_grip_out_of_the_tips() {
        // A gripper at the origin; the thread along z through the jaw, pulled 10 cm out along +y
        // (out of the tips) by moving its point far from the jaw.
        let jaw = JawConfig::default();
        let shape = ToolShape::new(Isometry3::identity(), 0.05, &jaw, &InstrumentShape::default());
        let pts: Vec<V3> = (0..5).map(|i| V3::new(0.0, -0.004, -0.004 + 0.002 * i as f64)).collect();
        let mut rod = Rod::new(pts, mat(), 0.0);
        let mut grips = vec![Grip { arm: 0, segment: 2, t: 0.0, local: V3::new(0.0, -0.004, 0.0) }];
        // the thread is held elsewhere 10 cm away: the jaw feels ~ k·0.1 m
        for x in rod.x.iter_mut() {
            x.y += 0.1;
        }
        let mut lost = 0;
        for _ in 0..50 {
            lost += update_grips(&mut grips, 0, &shape, &rod, jaw.torque_n_m, 0.3).lost;
        }
        assert_eq!(lost, 1, "{grips:?}");
        assert!(grips.is_empty());
        // A light pull (within friction) keeps it.
        let pts: Vec<V3> = (0..5).map(|i| V3::new(0.0, -0.004, -0.004 + 0.002 * i as f64)).collect();
        rod = Rod::new(pts, mat(), 0.0);
        let mut grips = vec![Grip { arm: 0, segment: 2, t: 0.0, local: V3::new(0.0, -0.004, 0.0) }];
        for x in rod.x.iter_mut() {
            x.y += 0.0001;
        }
        assert_eq!(update_grips(&mut grips, 0, &shape, &rod, jaw.torque_n_m, 0.3).lost, 0);
        assert_eq!(grips[0].local, V3::new(0.0, -0.004, 0.0));
    }
}
