//! The suture thread of a scene: the elastic rod laid along the scene's path with the suture's
//! properties, and the state its contacts keep between steps.

use nalgebra::Vector3;

use crate::contact::SelfContact;
use crate::rod::{Rod, RodMaterial};
use crate::scene::ThreadConfig;
use crate::suture::SutureProperties;

type V3 = Vector3<f64>;

/// Resamples a polyline at arc-length spacing close to `ds` for total length `len` (so that the
/// segments are equal; extends the last segment straight if the polyline is shorter).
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

/// Points along a polyline spaced by the straight-line distance `l` (each the first point of the
/// polyline at that distance from the one before), `n` of them; the last segment is continued
/// straight when the polyline ends. Chords of exactly the rest length start the rod at rest.
pub fn chord_points(path: &[V3], l: f64, n: usize) -> Vec<V3> {
    let mut out = Vec::with_capacity(n);
    let mut cur = path[0];
    out.push(cur);
    let mut seg = 0usize;
    while out.len() < n {
        // the first point after `cur` on segments seg.. at distance l from cur
        let mut found = None;
        while seg + 1 < path.len() {
            let (a, b) = (path[seg], path[seg + 1]);
            let d = b - a;
            // |a + t·d − cur| = l, t ∈ [0, 1], the largest root
            let f = a - cur;
            let (qa, qb, qc) = (d.dot(&d), 2.0 * f.dot(&d), f.dot(&f) - l * l);
            if qa > 1e-30 {
                let disc = qb * qb - 4.0 * qa * qc;
                if disc >= 0.0 {
                    let t = (-qb + disc.sqrt()) / (2.0 * qa);
                    if (0.0..=1.0).contains(&t) && (a + d * t - cur).norm() > 0.5 * l {
                        found = Some(a + d * t);
                        break;
                    }
                }
            }
            seg += 1;
        }
        let next = match found {
            Some(p) => p,
            None => {
                let dir = if out.len() >= 2 { (cur - out[out.len() - 2]).normalize() } else { (path[path.len() - 1] - path[0]).normalize() };
                cur + dir * l
            }
        };
        out.push(next);
        cur = next;
    }
    out
}

/// The thread: rod, suture properties, contact state.
#[derive(Debug, Clone)]
pub struct Thread {
    pub rod: Rod,
    pub props: SutureProperties,
    pub radius_m: f64,
    pub self_contact: SelfContact,
    /// Which particles touched the tissue, a prop, gauze or a tool in the last step.
    pub touching: Vec<bool>,
    /// The normal force each particle's contacts carried in the last step (N).
    pub normal_force: Vec<f64>,
    /// Particle 0's own mass (the needle's is added to it while the needle hangs on it).
    pub own_mass0: f64,
}

impl Thread {
    /// The thread of a (validated) scene.
    pub fn new(config: &ThreadConfig, props: SutureProperties) -> Thread {
        let path: Vec<V3> = config.path_m.iter().map(|p| V3::from(*p)).collect();
        let n = (config.length_m / config.segment_length_m).round().max(2.0) as usize + 1;
        let segment_m = config.length_m / (n - 1) as f64;
        let points = chord_points(&path, segment_m, n);
        let material = RodMaterial {
            segment_m,
            linear_density_kg_m: props.linear_density_kg_m,
            bending_stiffness_n_m2: props.bending_stiffness_n_m2,
            axial_stiffness_n: props.axial_stiffness_n,
            damping_per_s: config.damping_per_s,
        };
        let rod = Rod::new(points, material, config.memory);
        let own_mass0 = rod.mass[0];
        Thread { rod, props, radius_m: props.diameter_m / 2.0, self_contact: SelfContact::default(), touching: vec![false; n], normal_force: vec![0.0; n], own_mass0 }
    }

    /// The centreline, needle end first.
    pub fn centerline(&self) -> &[V3] {
        &self.rod.x
    }

    /// Current arc length (m).
    pub fn length(&self) -> f64 {
        self.rod.length()
    }

    /// Rest length (m).
    pub fn rest_length(&self) -> f64 {
        self.rod.rest_length()
    }

    /// Number of segments.
    pub fn segment_count(&self) -> usize {
        self.rod.x.len() - 1
    }

    /// Rest length of one segment (m).
    pub fn segment_m(&self) -> f64 {
        self.rod.material.segment_m
    }

    /// The largest particle speed (m/s).
    pub fn max_speed(&self) -> f64 {
        self.rod.max_speed()
    }

    /// Axis-aligned bounds of the centreline.
    pub fn bounds(&self) -> (V3, V3) {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for p in &self.rod.x {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chord_points_are_a_rest_length_apart_and_follow_the_path() {
        let path: Vec<V3> = (0..=200).map(|k| {
            let a = k as f64 * 0.01;
            V3::new(0.01 * a.sin(), 0.01 * (1.0 - a.cos()), 0.0)
        }).collect();
        let pts = chord_points(&path, 0.002, 9);
        assert_eq!(pts.len(), 9);
        for w in pts.windows(2) {
            assert!(((w[1] - w[0]).norm() - 0.002).abs() < 1e-12);
        }
        for p in &pts {
            assert!(((p - V3::new(0.0, 0.01, 0.0)).norm() - 0.01).abs() < 1e-6, "on the circle: {p}");
        }
        // past the end of the path: straight on
        let short = vec![V3::zeros(), V3::new(0.003, 0.0, 0.0)];
        let pts = chord_points(&short, 0.002, 4);
        assert!((pts[3] - V3::new(0.006, 0.0, 0.0)).norm() < 1e-12);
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
