//! Capsules (a segment thickened by a radius: thread segments, needle, props, tool parts)
//! ray-cast per pixel and shaded analytically as a lit tube, with an anti-aliased silhouette:
//! a pixel's coverage is how far inside the tube's radius its ray passes, in pixel footprints
//! at that depth. A pixel takes the capsule's depth and id where the coverage is ≥ ½.
//!
//! Only pixels that can be covered are ray-cast: those within a bound on the screen distance
//! to the projected axis (the capsule's projection lies in that stadium), row by row.

use super::raster::{ceil, floor};
use super::{Cam, Capsule, NEAR, V3, View};

/// Draws capsule `c` where it is nearer than what is drawn.
pub(super) fn draw(view: &mut View, cam: &Cam, c: &Capsule) {
    let r = c.radius_m;
    let a = cam.to_cam(&c.a);
    let b = cam.to_cam(&c.b);
    if a.z < NEAR + r || b.z < NEAR + r {
        return;
    }
    let (ua, va) = cam.project(&a);
    let (ub, vb) = cam.project(&b);
    let (fx, fy) = (cam.cal.fx_px, cam.cal.fy_px);
    let zmin = a.z.min(b.z) - r;
    let pad = r * fx / zmin + 2.0;
    let minx = floor(ua.min(ub) - pad).max(0.0) as i64;
    let maxx = ceil(ua.max(ub) + pad).min(view.width as f64 - 1.0) as i64;
    let miny = floor(va.min(vb) - pad).max(0.0) as i64;
    let maxy = ceil(va.max(vb) + pad).min(view.height as f64 - 1.0) as i64;
    if minx > maxx || miny > maxy {
        return;
    }
    let stadium = Stadium { a: (ua, va), b: (ub, vb), r: reach_px(cam, &a, &b, r) };
    let tube = Tube::new(a, b, r, fx);
    for py in miny..=maxy {
        let Some((lo, hi)) = stadium.row(py as f64) else { continue };
        let (lo, hi) = ((ceil(lo) as i64).max(minx), (floor(hi) as i64).min(maxx));
        let ry = (py as f64 - cam.cal.cy_px) / fy;
        for px in lo..=hi {
            let rx = (px as f64 - cam.cal.cx_px) / fx;
            let k = py as usize * view.width + px as usize;
            tube.shade(view, k, V3::new(rx, ry, 1.0).normalize(), c);
        }
    }
}

/// A bound (px) on the screen distance from the projected axis a–b (camera frame) of a
/// capsule of radius `r` to any pixel that it covers, or infinity where none is found.
///
/// A pixel is covered when its ray passes within ρ = r + ½·(pixel footprint at the ray's
/// closest point Q) of some axis point P; the pixel is the projection of Q, and along Q–P the
/// projection stretches lengths by at most f/z·√(1 + |(x, y)/z|²).
fn reach_px(cam: &Cam, a: &V3, b: &V3, r: f64) -> f64 {
    let (fx, fy) = (cam.cal.fx_px, cam.cal.fy_px);
    let rho = (r + a.z.max(b.z) / (2.0 * fx)) / (1.0 - 1.0 / (2.0 * fx));
    let zlow = a.z.min(b.z) - rho;
    if !(zlow > 0.0 && fx > 1.0) {
        return f64::INFINITY;
    }
    let off_axis = (a.xy().norm().max(b.xy().norm()) + rho) / zlow;
    rho * fx.max(fy) / zlow * (1.0 + off_axis * off_axis).sqrt() + 0.5
}

/// The points of the screen within `r` of the segment a–b.
struct Stadium {
    a: (f64, f64),
    b: (f64, f64),
    r: f64,
}

impl Stadium {
    /// The x-interval of row `y` inside the stadium (it is convex: the union of the discs at
    /// the ends and the band along the segment is one interval); all of it for an infinite `r`.
    fn row(&self, y: f64) -> Option<(f64, f64)> {
        if !self.r.is_finite() {
            return Some((f64::NEG_INFINITY, f64::INFINITY));
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (cx, cy) in [self.a, self.b] {
            let h2 = self.r * self.r - (y - cy) * (y - cy);
            if h2 >= 0.0 {
                let h = h2.sqrt();
                lo = lo.min(cx - h);
                hi = hi.max(cx + h);
            }
        }
        let (dx, dy) = (self.b.0 - self.a.0, self.b.1 - self.a.1);
        let l2 = dx * dx + dy * dy;
        if l2 > 0.0 {
            let l = l2.sqrt();
            let ry = y - self.a.1;
            // Along the segment: 0 ≤ ((x − ax)·dx + ry·dy)/l² ≤ 1; across: |(−(x − ax)·dy + ry·dx)/l| ≤ r.
            let along = clip(dx / l2, (ry * dy - self.a.0 * dx) / l2, 0.0, 1.0);
            let across = clip(-dy / l, (ry * dx + self.a.0 * dy) / l, -self.r, self.r);
            if let (Some(s), Some(t)) = (along, across) {
                let (l, h) = (s.0.max(t.0), s.1.min(t.1));
                if l <= h {
                    lo = lo.min(l);
                    hi = hi.max(h);
                }
            }
        }
        (lo <= hi).then_some((lo, hi))
    }
}

/// The x with `lo ≤ alpha·x + beta ≤ hi`, as an interval (possibly unbounded).
fn clip(alpha: f64, beta: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if alpha > 0.0 {
        Some(((lo - beta) / alpha, (hi - beta) / alpha))
    } else if alpha < 0.0 {
        Some(((hi - beta) / alpha, (lo - beta) / alpha))
    } else {
        (lo <= beta && beta <= hi).then_some((f64::NEG_INFINITY, f64::INFINITY))
    }
}

/// A capsule's axis in the camera frame, with what every pixel's ray cast reuses.
struct Tube {
    a: V3,
    ba: V3,
    /// |b − a|², a·(b − a).
    bb: f64,
    ab: f64,
    axis: V3,
    r: f64,
    fx: f64,
}

impl Tube {
    fn new(a: V3, b: V3, r: f64, fx: f64) -> Self {
        let ba = b - a;
        Tube { a, ba, bb: ba.dot(&ba), ab: a.dot(&ba), axis: ba.try_normalize(1e-15).unwrap_or(V3::z()), r, fx }
    }

    /// Closest approach between the ray `t·d` (t ≥ 0, unit d) and the axis: (t, s, distance)
    /// with s the fraction along the axis.
    #[inline]
    fn closest(&self, d: &V3) -> (f64, f64, f64) {
        let bd = self.ba.dot(d);
        let ad = self.a.dot(d);
        let denom = self.bb - bd * bd;
        let mut s = if denom > 1e-18 { ((ad * bd - self.ab) / denom).clamp(0.0, 1.0) } else { 0.0 };
        if ad + bd * s < 0.0 {
            s = if self.bb > 0.0 { (-self.ab / self.bb).clamp(0.0, 1.0) } else { 0.0 };
        }
        let p = self.a + self.ba * s;
        let t = p.dot(d).max(0.0);
        (t, s, (p - d * t).norm())
    }

    /// Casts the ray `d` of pixel `k` and blends the tube's colour in by coverage.
    #[inline]
    fn shade(&self, view: &mut View, k: usize, d: V3, c: &Capsule) {
        let (t, s, dist) = self.closest(&d);
        let pix_m = t * d.z / self.fx; // pixel footprint at that depth
        let cov = ((self.r - dist) / pix_m + 0.5).clamp(0.0, 1.0);
        if cov <= 0.0 {
            return;
        }
        let q = (dist / self.r).min(1.0);
        let front = (1.0 - q * q).max(0.0).sqrt();
        let z = ((t - self.r * front) * d.z) as f32;
        if z >= view.depth[k] {
            return;
        }
        let p_axis = self.a + self.ba * s;
        let mut perp = d * t - p_axis;
        perp -= self.axis * perp.dot(&self.axis);
        let perp = perp.try_normalize(1e-15).unwrap_or(V3::zeros());
        // Surface normal: towards the viewer, tilted sideways at the silhouette.
        let n = (perp * q - d * front).try_normalize(1e-15).unwrap_or(-d);
        let lambert = n.dot(&(-d)).max(0.0) as f32;
        let spec = lambert.powi(40) * c.specular;
        let lit = 0.3 + 0.7 * lambert;
        let cov = cov as f32;
        let old = view.color[k];
        view.color[k] = std::array::from_fn(|i| (c.color[i] * lit + spec) * cov + old[i] * (1.0 - cov));
        if cov >= 0.5 {
            view.depth[k] = z;
            view.id[k] = c.id;
        }
    }
}
