//! Where the hanging thread is under a holding gripper, from a fresh reconstruction
//! (docs/method.md §7, "Looking before each handoff"): the point the free gripper should close
//! on, and whether the thread lies inside the uncertainty cone of Algorithm 2.
//!
//! Algorithm 2 aims each handoff at p_hold − depth·n, i.e. it assumes the thread hangs plumb
//! along −n below the holder, within a cone of half-angle θ. A real suture has bending stiffness
//! and memory, and the needle still lying on the tissue pulls it sideways, so it often does not.
//! Given the thread re-reconstructed (points ordered from the needle end, metres, camera frame),
//! [`handoff_point`] finds the point of the thread at the planned depth below the holder:
//!
//! - depth of a point p below the holder: h(p) = (p_hold − p)·n (n the unit tissue normal,
//!   pointing away from the tissue);
//! - only the stretch from the needle end to the curve's point nearest the holder, when the
//!   curve passes within `HOLDER_NEAR_M` of it: the reconstruction often follows the thread on
//!   through the jaw into the tail hanging on the holder's other side, which crosses the same
//!   depths;
//! - the first crossing of h = depth from the needle end (a thread lying on the tissue from
//!   the needle and rising to the holder crosses each depth once, on the rise), interpolated
//!   linearly between the two samples around it, at least `min_arc_m` from the needle end
//!   along the thread, so the jaw closes on thread, not on the swage;
//! - only points within `thread_left_m` of the holder: with that much thread between the
//!   holder and the needle, nothing farther is on it (the other strand, the tail on the
//!   tissue);
//! - only where the jaw can trust the reconstruction (both samples around the crossing
//!   [`trusted_samples`]): reliable (at least `min_reliability`; near the jaws the thread is
//!   occluded and its depth guessed), or, when asked for (`max_lateral_error_m` > 0), with a
//!   small *lateral* error. A reconstructed point's depth error moves it along its line of
//!   sight, and a jaw closing across the thread misses by the part of that move perpendicular
//!   to the thread ([`lateral_error_m`]). A thread hanging from the holder runs nearly along
//!   the line of sight of an endoscope looking down at the tissue (23° off the normal on the
//!   simulated dVRK), so its depth bounds are wide (the reliability widens them by the depth
//!   change across a pixel, docs/method.md §1) and its reliability near zero, while that
//!   error is a fraction of a millimetre. Off in the trees: over 200 trials it changed
//!   nothing measurable, and the bounds are not a guarantee (docs/method.md §7);
//! - when the depth reaches past the lowest thread seen (the last handoff, aimed at l_thread
//!   below the holder, while the thread does not hang plumb and the needle hangs higher): the
//!   first reliable point `min_arc_m` or more up the thread from the needle end;
//! - otherwise no crossing (the holder, high after lengthening, is often above the view):
//!   nothing was observed there, and the handoff keeps the plan.
//!
//! The cone check: the point's distance from the cone axis (the line p_hold − t·n) against the
//! cone's radius at its depth, h·tan θ. A point outside is the paper's main pickup failure (the
//! `cone_escape` reason); aiming at the observed point is its recovery.

use nalgebra::Vector3;

/// A curve passing this close to the holder passes through its jaw (m).
pub const HOLDER_NEAR_M: f64 = 0.01;

/// The observed point to close on, with the cone check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandoffPoint {
    /// The thread point (camera frame, m).
    pub point_m: Vector3<f64>,
    /// h: its depth below the holder along n (m).
    pub depth_m: f64,
    /// Its distance from the cone axis (m).
    pub radial_m: f64,
    /// The cone's radius at its depth, h·tan θ (m).
    pub allowed_m: f64,
    /// Thread between it and the needle end, along the curve (m).
    pub arc_from_needle_m: f64,
}

impl HandoffPoint {
    /// The thread lies inside the cone at this point.
    pub fn inside_cone(&self) -> bool {
        self.radial_m <= self.allowed_m
    }
}

/// How far a jaw closing across the thread at `point_m` can miss it because of the point's
/// depth error (m): the point moves along its line of sight (the camera at the origin of the
/// frame) by `depth_half_range_m` / cos of the ray's angle to the optical axis, and only the
/// part of that move perpendicular to the thread's `tangent` takes the thread away from the
/// jaw. Infinite for a point behind the camera or a degenerate tangent.
pub fn lateral_error_m(point_m: Vector3<f64>, tangent: Vector3<f64>, depth_half_range_m: f64) -> f64 {
    let (Some(ray), Some(t)) = (point_m.try_normalize(1e-12), tangent.try_normalize(1e-12)) else { return f64::INFINITY };
    if ray.z <= 1e-6 || !depth_half_range_m.is_finite() {
        return f64::INFINITY;
    }
    depth_half_range_m.abs() / ray.z * (ray - ray.dot(&t) * t).norm()
}

/// Which of the thread's samples a jaw can close on (module doc): reliability at least
/// `min_reliability`, or a lateral error ([`lateral_error_m`], the tangent from the
/// neighbouring samples) of at most `max_lateral_error_m` (0: reliability alone).
pub fn trusted_samples(points_m: &[Vector3<f64>], reliability: &[f64], depth_half_range_m: &[f64], min_reliability: f64, max_lateral_error_m: f64) -> Vec<bool> {
    let n = points_m.len();
    (0..n)
        .map(|k| {
            if reliability.get(k).is_some_and(|r| *r >= min_reliability) {
                return true;
            }
            if n < 2 || max_lateral_error_m <= 0.0 {
                return false;
            }
            let tangent = points_m[(k + 1).min(n - 1)] - points_m[k.saturating_sub(1)];
            depth_half_range_m.get(k).is_some_and(|&dz| lateral_error_m(points_m[k], tangent, dz) <= max_lateral_error_m)
        })
        .collect()
}

/// A reconstructed thread as a handoff sees it: samples from the needle end, in metres, and
/// which of them a jaw can close on.
#[derive(Debug, Clone, Default)]
pub struct SeenThread {
    /// Sample positions (camera frame, m).
    pub points_m: Vec<Vector3<f64>>,
    /// Arc length of each from the needle end (m).
    pub arc_m: Vec<f64>,
    /// [`trusted_samples`].
    pub trusted: Vec<bool>,
}

impl SeenThread {
    /// From a reconstruction (its calibration unit converted to metres).
    pub fn from_estimate(thread: &reel_perception::ThreadEstimate, min_reliability: f64, max_lateral_error_m: f64) -> Self {
        let unit = thread.unit_to_m.unwrap_or(1.0);
        let points_m: Vec<Vector3<f64>> = thread.samples.iter().map(|s| s.position * unit).collect();
        let arc_m = thread.samples.iter().map(|s| s.arc_length * unit).collect();
        let reliability: Vec<f64> = thread.samples.iter().map(|s| s.reliability).collect();
        let half: Vec<f64> = thread.samples.iter().map(|s| 0.5 * (s.depth_upper - s.depth_lower) * unit).collect();
        let trusted = trusted_samples(&points_m, &reliability, &half, min_reliability, max_lateral_error_m);
        Self { points_m, arc_m, trusted }
    }

    /// [`handoff_point`] on this thread.
    pub fn handoff_point(&self, holder_m: Vector3<f64>, thread_left_m: f64, n: Vector3<f64>, depth_m: f64, cone_half_angle_rad: f64, min_arc_m: f64) -> Option<HandoffPoint> {
        handoff_point(&self.points_m, &self.arc_m, &self.trusted, holder_m, thread_left_m, n, depth_m, cone_half_angle_rad, min_arc_m)
    }
}

/// The observed handoff point at `depth_m` below `holder_m` (see the module doc), or `None`
/// when the thread seen does not cross that depth far enough from the needle.
/// `points_m` and `arc_m` are the thread's samples from the needle end: positions and arc
/// lengths from the needle end, `trusted` which of them a jaw can close on
/// ([`trusted_samples`]); `thread_left_m` the thread between the holder and the needle (with a
/// margin for the estimate's error).
#[allow(clippy::too_many_arguments)]
pub fn handoff_point(points_m: &[Vector3<f64>], arc_m: &[f64], trusted: &[bool], holder_m: Vector3<f64>, thread_left_m: f64, n: Vector3<f64>, depth_m: f64, cone_half_angle_rad: f64, min_arc_m: f64) -> Option<HandoffPoint> {
    let n = n.try_normalize(1e-12)?;
    if points_m.len() < 2 || points_m.len() != arc_m.len() || points_m.len() != trusted.len() || !depth_m.is_finite() {
        return None;
    }
    let h = |p: &Vector3<f64>| (holder_m - p).dot(&n);
    // Up to the point nearest the holder, when the curve passes through its jaw.
    let (nearest, dist) = points_m.iter().enumerate().map(|(k, p)| (k, (p - holder_m).norm())).min_by(|a, b| a.1.total_cmp(&b.1))?;
    let end = if dist <= HOLDER_NEAR_M { nearest + 1 } else { points_m.len() };
    let make = |p: Vector3<f64>, arc: f64| {
        let d = h(&p);
        let axis = holder_m - d * n;
        HandoffPoint { point_m: p, depth_m: d, radial_m: (p - axis).norm(), allowed_m: d.max(0.0) * cone_half_angle_rad.tan(), arc_from_needle_m: arc }
    };
    let reliable = |k: usize| trusted[k] && (points_m[k] - holder_m).norm() <= thread_left_m;
    for k in 1..end {
        let (ha, hb) = (h(&points_m[k - 1]), h(&points_m[k]));
        if (ha - depth_m) * (hb - depth_m) <= 0.0 && ha != hb && reliable(k - 1) && reliable(k) {
            let t = (depth_m - ha) / (hb - ha);
            let arc = arc_m[k - 1] + t * (arc_m[k] - arc_m[k - 1]);
            if arc >= min_arc_m {
                return Some(make(points_m[k - 1] + t * (points_m[k] - points_m[k - 1]), arc));
            }
        }
    }
    // Past the lowest thread seen: just above the needle.
    let lowest = points_m[..end].iter().map(h).fold(f64::NEG_INFINITY, f64::max);
    if depth_m > lowest {
        return (0..end).find(|&k| arc_m[k] >= min_arc_m && reliable(k)).map(|k| make(points_m[k], arc_m[k]));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: Vector3<f64> = Vector3::new(0.0, 0.0, 1.0);

    fn ones(p: &[Vector3<f64>]) -> Vec<bool> {
        vec![true; p.len()]
    }

    /// A thread from the needle end at (x0, 0, 0) rising in a straight line to (0, 0, top).
    fn slanted(x0: f64, top: f64, k: usize) -> (Vec<Vector3<f64>>, Vec<f64>) {
        let pts: Vec<_> = (0..=k).map(|i| {
            let t = i as f64 / k as f64;
            Vector3::new(x0 * (1.0 - t), 0.0, top * t)
        }).collect();
        let mut arcs = vec![0.0];
        for w in pts.windows(2) {
            arcs.push(arcs.last().unwrap() + (w[1] - w[0]).norm());
        }
        (pts, arcs)
    }

    #[test]
    fn a_plumb_thread_is_met_on_the_axis_at_the_depth_asked() {
        let (pts, arcs) = slanted(0.0, 0.04, 40);
        let holder = Vector3::new(0.0, 0.0, 0.05);
        let hp = handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.015, 15f64.to_radians(), 0.002).unwrap();
        assert!((hp.point_m - Vector3::new(0.0, 0.0, 0.035)).norm() < 1e-12);
        assert!((hp.depth_m - 0.015).abs() < 1e-12 && hp.radial_m < 1e-12 && hp.inside_cone());
        assert!((hp.arc_from_needle_m - 0.035).abs() < 1e-12);
    }

    #[test]
    fn a_slanted_thread_is_met_where_it_is_and_reported_outside_the_cone() {
        // 10 mm sideways at the needle, straight up to the holder's line at 40 mm
        let (pts, arcs) = slanted(0.01, 0.04, 40);
        let holder = Vector3::new(0.0, 0.0, 0.04);
        let hp = handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.02, 10f64.to_radians(), 0.002).unwrap();
        // at 20 mm below the holder the thread is 5 mm off the axis; the cone allows 3.5 mm
        assert!((hp.point_m - Vector3::new(0.005, 0.0, 0.02)).norm() < 1e-12);
        assert!((hp.radial_m - 0.005).abs() < 1e-12 && (hp.allowed_m - 0.02 * 10f64.to_radians().tan()).abs() < 1e-12);
        assert!(!hp.inside_cone());
    }

    #[test]
    fn a_depth_the_thread_seen_does_not_reach_is_not_observed() {
        // visible up to 20 mm, the holder at 60 mm: 15 mm below it (45 mm up) is above the view
        let (pts, arcs) = slanted(0.0, 0.02, 20);
        let holder = Vector3::new(0.0, 0.0, 0.06);
        assert!(handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.015, 0.26, 0.002).is_none());
        // 59 mm below it is 1 mm up the thread: too near the needle for 2 mm, not for 0.5 mm
        assert!(handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.059, 0.26, 0.002).is_none());
        assert!(handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.059, 0.26, 0.0005).is_some());
    }

    #[test]
    fn a_depth_past_the_needle_is_met_just_above_it_where_the_thread_is_reliable() {
        let (pts, arcs) = slanted(0.005, 0.02, 20);
        let holder = Vector3::new(0.0, 0.0, 0.06);
        // 80 mm below the holder is past the needle (60 mm below it): 2 mm up from the needle
        let hp = handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.08, 0.26, 0.002).unwrap();
        assert!((hp.point_m - pts[2]).norm() < 1e-12 && (hp.arc_from_needle_m - arcs[2]).abs() < 1e-12);
        // the first 5 samples unreliable (occluded by the jaw): the first reliable one
        let mut rel = ones(&pts);
        rel[..5].fill(false);
        let hp = handoff_point(&pts, &arcs, &rel, holder, 1.0, N, 0.08, 0.26, 0.002).unwrap();
        assert!((hp.point_m - pts[5]).norm() < 1e-12);
        // an unreliable crossing is not an observation: 45 mm below the holder (15 mm up)
        assert!(handoff_point(&pts, &arcs, &rel, holder, 1.0, N, 0.045, 0.26, 0.002).is_some());
        rel[14..17].fill(false);
        assert!(handoff_point(&pts, &arcs, &rel, holder, 1.0, N, 0.045, 0.26, 0.002).is_none());
        // nor a point farther from the holder than the thread left: with 39 mm left (the
        // nearest point seen is 40 mm from the holder) there is nothing to close on
        let rel = ones(&pts);
        assert!(handoff_point(&pts, &arcs, &rel, holder, 0.039, N, 0.08, 0.26, 0.002).is_none());
        // with 58 mm left, 2 mm up (58.2 mm away) does not qualify, 3 mm up (57.2 mm) does
        let hp = handoff_point(&pts, &arcs, &rel, holder, 0.058, N, 0.08, 0.26, 0.002).unwrap();
        assert!((hp.point_m - pts[3]).norm() < 1e-12, "{:?}", hp.point_m);
    }

    #[test]
    fn a_thread_that_rises_and_falls_is_met_on_its_first_rise_and_the_tail_is_ignored() {
        // needle at 0, up to 30 mm, down to 10 mm, up to 40 mm (through the holder's jaw), then
        // the tail hanging on the other side down to 0
        let zs = [0.0, 0.01, 0.02, 0.03, 0.02, 0.01, 0.02, 0.03, 0.04, 0.03, 0.02, 0.01, 0.0];
        let x = |i: usize| if i <= 8 { 0.0 } else { (i - 8) as f64 * 1e-3 };
        let pts: Vec<_> = zs.iter().enumerate().map(|(i, &z)| Vector3::new(x(i), 0.0, z)).collect();
        let arcs: Vec<f64> = (0..pts.len()).map(|i| i as f64 * 0.01).collect();
        let holder = Vector3::new(0.0, 0.0, 0.042);
        // z = 15 mm is crossed three times before the holder and once on the tail: the first
        // crossing from the needle (indices 1–2)
        let hp = handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.027, 0.26, 0.0).unwrap();
        assert!((hp.point_m.z - 0.015).abs() < 1e-12 && (hp.arc_from_needle_m - 0.015).abs() < 1e-12);
        // at least 45 mm from the needle: the last rise (indices 7–8)
        let hp = handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.007, 0.26, 0.045).unwrap();
        assert!((hp.point_m.z - 0.035).abs() < 1e-12 && (hp.arc_from_needle_m - 0.075).abs() < 1e-12);
        // at least 80 mm from the needle only the tail crosses 5 mm up: not observed
        assert!(handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.037, 0.26, 0.08).is_none());
    }

    #[test]
    fn degenerate_input_gives_none() {
        let holder = Vector3::new(0.0, 0.0, 0.05);
        assert!(handoff_point(&[], &[], &[], holder, 1.0, N, 0.01, 0.2, 0.0).is_none());
        let (pts, arcs) = slanted(0.0, 0.01, 10);
        assert!(handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, Vector3::zeros(), 0.01, 0.2, 0.0).is_none());
        assert!(handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, f64::NAN, 0.2, 0.0).is_none());
        // every point within min_arc of the needle
        assert!(handoff_point(&pts, &arcs, &ones(&pts), holder, 1.0, N, 0.01, 0.2, 0.02).is_none());
        assert!(handoff_point(&pts, &arcs[..3], &ones(&pts), holder, 1.0, N, 0.01, 0.2, 0.0).is_none());
    }

    #[test]
    fn a_depth_error_along_the_thread_is_no_lateral_error() {
        // a point 150 mm in front of the camera, 2 mm of depth error either way
        let p = Vector3::new(0.0, 0.0, 0.15);
        // a thread along the line of sight: the error moves the point along it
        assert!(lateral_error_m(p, Vector3::z(), 0.002) < 1e-12);
        // across it: all of the move, 2 mm
        assert!((lateral_error_m(p, Vector3::x(), 0.002) - 0.002).abs() < 1e-12);
        // a ray 23° off the axis and a thread along the axis: the move is 2 mm / cos 23° along
        // the ray, of which sin 23° is across the thread
        let a = 23f64.to_radians();
        let q = Vector3::new(0.0, a.tan(), 1.0) * 0.15;
        let e = lateral_error_m(q, Vector3::z(), 0.002);
        assert!((e - 0.002 / a.cos() * a.sin()).abs() < 1e-12, "{e}");
        // behind the camera, or no tangent: no trust
        assert!(lateral_error_m(-p, Vector3::x(), 0.002).is_infinite());
        assert!(lateral_error_m(p, Vector3::zeros(), 0.002).is_infinite());
    }

    #[test]
    fn an_unreliable_sample_is_trusted_where_its_error_runs_along_the_thread() {
        // a thread hanging along the line of sight from (0, 0, 0.13) to (0, 0, 0.17), and one
        // lying across it, each with 4 mm of depth error either way and reliability 0.1
        let along: Vec<_> = (0..=8).map(|i| Vector3::new(0.0, 0.0, 0.13 + i as f64 * 0.005)).collect();
        let across: Vec<_> = (0..=8).map(|i| Vector3::new(i as f64 * 0.005, 0.0, 0.15)).collect();
        let (rel, half) = (vec![0.1; 9], vec![0.004; 9]);
        assert!(trusted_samples(&along, &rel, &half, 0.4, 0.001).iter().all(|t| *t));
        // a bound of 0 (the default): reliability alone
        assert!(trusted_samples(&along, &rel, &half, 0.4, 0.0).iter().all(|t| !*t));
        assert!(trusted_samples(&across, &rel, &half, 0.4, 0.001).iter().all(|t| !*t));
        // reliable samples are trusted whatever their error
        assert!(trusted_samples(&across, &[0.9; 9], &half, 0.4, 0.001).iter().all(|t| *t));
        // a single sample has no tangent: only its reliability counts
        assert_eq!(trusted_samples(&along[..1], &[0.1], &[0.0], 0.4, 0.001), vec![false]);
    }
}
