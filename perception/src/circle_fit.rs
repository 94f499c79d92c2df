//! A circle in 3D fitted to points (the suture needle's arc, `needle.rs`): the plane by PCA
//! (the total-least-squares plane through the centroid), then the circle in that plane by an
//! algebraic (Kåsa) fit refined by Gauss–Newton on the geometric distances, with outliers
//! dropped by a robust residual threshold. Also the angular extent of points on a circle.
//!
//! No image here: points in, circle out, in whatever unit the points are in.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// A circle in space: p(θ) = centre + radius·(cos θ·u + sin θ·v), with u, v, normal a
/// right-handed orthonormal frame (normal = u × v).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Circle3 {
    pub centre: Vector3<f64>,
    pub radius: f64,
    pub normal: Vector3<f64>,
    pub u: Vector3<f64>,
    pub v: Vector3<f64>,
}

/// Why no circle fits.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CircleFitError {
    #[error("too few points for a circle ({found}, need {need})")]
    TooFewPoints { found: usize, need: usize },
    #[error("the points lie on a line (spread across {ratio:.3} of the spread along it)")]
    Collinear { ratio: f64 },
    #[error("no finite circle fits the points: {reason}")]
    NoCircle { reason: String },
}

/// A robust fit: the circle, which points it kept, their RMS distance to the circle.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleFit {
    pub circle: Circle3,
    pub inliers: Vec<bool>,
    pub rms: f64,
}

impl Circle3 {
    /// The point at angle θ.
    pub fn at(&self, theta: f64) -> Vector3<f64> {
        self.centre + self.radius * (theta.cos() * self.u + theta.sin() * self.v)
    }

    /// The angle of `p` about the centre, in the circle's plane (−π, π].
    pub fn angle_of(&self, p: &Vector3<f64>) -> f64 {
        let d = p - self.centre;
        d.dot(&self.v).atan2(d.dot(&self.u))
    }

    /// Distance from `p` to the circle (the nearest point of the whole circle).
    pub fn distance(&self, p: &Vector3<f64>) -> f64 {
        let d = p - self.centre;
        let h = d.dot(&self.normal);
        let rho = (d - h * self.normal).norm();
        h.hypot(rho - self.radius)
    }

    /// The same circle with the angle origin turned to θ0 and, with `flip`, the direction of
    /// increasing angle reversed (normal negated): `at(0)` of the result is `self.at(θ0)`.
    pub fn rebased(&self, theta0: f64, flip: bool) -> Circle3 {
        let u = theta0.cos() * self.u + theta0.sin() * self.v;
        let v0 = -theta0.sin() * self.u + theta0.cos() * self.v;
        let (v, normal) = if flip { (-v0, -self.normal) } else { (v0, self.normal) };
        Circle3 { centre: self.centre, radius: self.radius, normal, u, v }
    }
}

/// The least-squares circle through `points` (at least 3, not collinear).
pub fn fit_circle(points: &[Vector3<f64>]) -> Result<(Circle3, f64), CircleFitError> {
    if points.len() < 3 {
        return Err(CircleFitError::TooFewPoints { found: points.len(), need: 3 });
    }
    let n = points.len() as f64;
    let mean = points.iter().sum::<Vector3<f64>>() / n;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p - mean;
        cov += d * d.transpose();
    }
    let eig = SymmetricEigen::new(cov / n);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let (l1, l2) = (eig.eigenvalues[order[0]].max(0.0), eig.eigenvalues[order[1]].max(0.0));
    let ratio = if l1 > 0.0 { (l2 / l1).sqrt() } else { 0.0 };
    if !ratio.is_finite() || ratio < 1e-3 {
        return Err(CircleFitError::Collinear { ratio: if ratio.is_finite() { ratio } else { 0.0 } });
    }
    let e1: Vector3<f64> = eig.eigenvectors.column(order[0]).into_owned();
    let normal: Vector3<f64> = eig.eigenvectors.column(order[2]).into_owned().normalize();
    let e1 = (e1 - normal * e1.dot(&normal)).normalize();
    let e2 = normal.cross(&e1);
    let xy: Vec<(f64, f64)> = points.iter().map(|p| ((p - mean).dot(&e1), (p - mean).dot(&e2))).collect();
    // Kåsa: x² + y² + D x + E y + F = 0 in the least-squares sense.
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for &(x, y) in &xy {
        let row = Vector3::new(x, y, 1.0);
        a += row * row.transpose();
        b -= row * (x * x + y * y);
    }
    let sol = a.lu().solve(&b).ok_or_else(|| CircleFitError::NoCircle { reason: "the algebraic fit is singular".into() })?;
    let (mut cx, mut cy) = (-0.5 * sol.x, -0.5 * sol.y);
    let r2 = cx * cx + cy * cy - sol.z;
    if !(r2.is_finite() && r2 > 0.0) {
        return Err(CircleFitError::NoCircle { reason: format!("the algebraic fit gives r² = {r2}") });
    }
    let mut r = r2.sqrt();
    // Gauss–Newton on the geometric residuals ρ_i − r.
    for _ in 0..20 {
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for &(x, y) in &xy {
            let (dx, dy) = (x - cx, y - cy);
            let rho = dx.hypot(dy).max(1e-300);
            let j = Vector3::new(-dx / rho, -dy / rho, -1.0);
            let res = rho - r;
            jtj += j * j.transpose();
            jtr += j * res;
        }
        let Some(step) = jtj.lu().solve(&(-jtr)) else { break };
        cx += step.x;
        cy += step.y;
        r += step.z;
        if step.norm() <= 1e-12 * r.abs().max(1e-300) {
            break;
        }
    }
    if !(r.is_finite() && r > 0.0 && cx.is_finite() && cy.is_finite()) {
        return Err(CircleFitError::NoCircle { reason: format!("the geometric fit diverged (r = {r})") });
    }
    let circle = Circle3 { centre: mean + cx * e1 + cy * e2, radius: r, normal, u: e1, v: e2 };
    let rms = (points.iter().map(|p| circle.distance(p).powi(2)).sum::<f64>() / n).sqrt();
    Ok((circle, rms))
}

/// [`fit_circle`] with outliers dropped: points farther from the circle than
/// max(`floor`, k·1.4826·MAD of the distances) are left out and the circle fitted again,
/// until nothing changes (at most `rounds` times).
pub fn fit_circle_robust(points: &[Vector3<f64>], k: f64, floor: f64, rounds: usize) -> Result<CircleFit, CircleFitError> {
    let mut inliers = vec![true; points.len()];
    let mut fit = fit_circle(points)?;
    for _ in 0..rounds {
        let dist: Vec<f64> = points.iter().map(|p| fit.0.distance(p)).collect();
        let kept: Vec<f64> = dist.iter().zip(&inliers).filter(|(_, k)| **k).map(|(d, _)| *d).collect();
        let med = median(&kept);
        let mad = median(&kept.iter().map(|d| (d - med).abs()).collect::<Vec<_>>());
        let tol = floor.max(med + k * 1.4826 * mad);
        let next: Vec<bool> = dist.iter().map(|&d| d <= tol).collect();
        if next == inliers {
            break;
        }
        let pts: Vec<Vector3<f64>> = points.iter().zip(&next).filter(|(_, k)| **k).map(|(p, _)| *p).collect();
        fit = fit_circle(&pts)?;
        inliers = next;
    }
    let kept: Vec<&Vector3<f64>> = points.iter().zip(&inliers).filter(|(_, k)| **k).map(|(p, _)| p).collect();
    let rms = (kept.iter().map(|p| fit.0.distance(p).powi(2)).sum::<f64>() / kept.len().max(1) as f64).sqrt();
    Ok(CircleFit { circle: fit.0, inliers, rms })
}

fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

/// The arc covered by angles on a circle: (start, sweep) with sweep ∈ [0, 2π), the
/// complement of the largest gap between neighbouring angles, going the positive way from
/// `start`.
pub fn arc_extent(angles: &[f64]) -> Option<(f64, f64)> {
    use std::f64::consts::TAU;
    if angles.is_empty() {
        return None;
    }
    let mut a: Vec<f64> = angles.iter().map(|t| t.rem_euclid(TAU)).collect();
    a.sort_by(f64::total_cmp);
    let mut gap = (a[0] + TAU - a[a.len() - 1], 0usize);
    for i in 1..a.len() {
        let g = a[i] - a[i - 1];
        if g > gap.0 {
            gap = (g, i);
        }
    }
    Some((a[gap.1], TAU - gap.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    fn arc(c: Vector3<f64>, r: f64, axis: Vector3<f64>, angle: f64, n: usize, from: f64, to: f64) -> Vec<Vector3<f64>> {
        let rot = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
        (0..n).map(|k| { let t = from + (to - from) * k as f64 / (n - 1) as f64; c + rot * Vector3::new(r * t.cos(), r * t.sin(), 0.0) }).collect()
    }

    #[test]
    fn a_tilted_half_circle_is_recovered() {
        let c = Vector3::new(0.01, -0.02, 0.15);
        let pts = arc(c, 0.0115, Vector3::new(1.0, 0.3, 0.0), 0.7, 40, 0.2, 0.2 + std::f64::consts::PI);
        let (circ, rms) = fit_circle(&pts).unwrap();
        assert!((circ.centre - c).norm() < 1e-9, "{:?}", circ.centre);
        assert!((circ.radius - 0.0115).abs() < 1e-9);
        assert!(rms < 1e-9);
        let n = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, 0.3, 0.0)), 0.7) * Vector3::z();
        assert!(circ.normal.dot(&n).abs() > 1.0 - 1e-9);
        // the extent of the points: half a circle
        let (_, sweep) = arc_extent(&pts.iter().map(|p| circ.angle_of(p)).collect::<Vec<_>>()).unwrap();
        assert!((sweep - std::f64::consts::PI).abs() < 1e-9, "{sweep}");
    }

    #[test]
    fn outliers_are_dropped() {
        let c = Vector3::new(0.0, 0.0, 0.1);
        let mut pts = arc(c, 0.01, Vector3::x(), 0.3, 60, 0.0, 2.5);
        // deterministic jitter of 50 µm and five wild points
        for (k, p) in pts.iter_mut().enumerate() {
            p.z += 5e-5 * ((k as f64 * 1.7).sin());
        }
        for k in 0..5 {
            pts.push(c + Vector3::new(0.003 * k as f64, 0.002, 0.004));
        }
        let fit = fit_circle_robust(&pts, 3.0, 1e-4, 5).unwrap();
        assert_eq!(fit.inliers.iter().filter(|k| !**k).count(), 5);
        assert!((fit.circle.centre - c).norm() < 1e-4 && (fit.circle.radius - 0.01).abs() < 1e-4, "{:?}", fit.circle);
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        assert!(matches!(fit_circle(&[Vector3::zeros(), Vector3::x()]), Err(CircleFitError::TooFewPoints { .. })));
        let line: Vec<Vector3<f64>> = (0..10).map(|k| Vector3::new(k as f64, 2.0 * k as f64, 1.0)).collect();
        assert!(matches!(fit_circle(&line), Err(CircleFitError::Collinear { .. })));
    }

    #[test]
    fn rebasing_moves_the_origin_and_the_direction() {
        let (circ, _) = fit_circle(&arc(Vector3::zeros(), 1.0, Vector3::z(), 0.0, 10, 0.0, 3.0)).unwrap();
        let r = circ.rebased(1.0, true);
        assert!((r.at(0.0) - circ.at(1.0)).norm() < 1e-12);
        assert!((r.at(0.5) - circ.at(0.5)).norm() < 1e-12);
        assert!((r.u.cross(&r.v) - r.normal).norm() < 1e-12);
        assert!((arc_extent(&[0.1, 6.2]).unwrap().1 - (0.1 + std::f64::consts::TAU - 6.2)).abs() < 1e-12);
    }
}
