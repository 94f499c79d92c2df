//! Where and how a jaw takes the needle itself (docs/method.md §10, "Grasping the needle"):
//! on its body, a fraction of the arc from the swage, held the way a needle driver holds a
//! needle for a throw — the needle's plane perpendicular to the jaw.
//!
//! In the gripper frame (docs/method.md §4: +y the approach from the wrist to the tips, the
//! blades closing along ±x, a grasped wire running along z) that is
//! - z = the wire's tangent t at the grasp point (swage → tip),
//! - y = ±n, the normal of the needle's plane: the jaw points through the plane,
//! - x = y × z = ∓ the radial direction: the blades squeeze the wire across the circle.
//!
//! The sign of y is chosen so the jaw comes from above the tissue (y·(−n_tissue) > 0), so the
//! wrist and the shaft stay on the camera's side of the needle; when the needle's plane is
//! within [`UPRIGHT_RAD`] of upright (a needle hanging from the thread) the tissue does not
//! decide and the jaw comes from the arm's side (y·(p − base) > 0, the shaft never reaching
//! across the needle). Then y is tilted about the wire until it descends by at least
//! [`MIN_DESCENT_RAD`], so the shaft rises behind the jaw instead of running level over the
//! tissue. The wire sits `bite_m` inside the jaws: the tool-tip origin is that
//! far past the wire along y. The pre-grasp pose is `offset_m` back along −y.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::GraspPose;

/// A needle's plane whose normal is within this of horizontal (the plane within 15° of
/// upright) leaves the approach's sign to the arm's side, not to the tissue.
pub const UPRIGHT_RAD: f64 = 15.0 * std::f64::consts::PI / 180.0;

/// The approach descends at least this steeply (y·(−n_tissue) ≥ its sine), so the wrist and
/// the shaft behind the jaw rise away from the tissue: taking a needle hanging upright straight
/// from the side put the free arm's shaft 2 mm into the tissue on scenes/medium-7.yaml. The
/// needle's plane is then up to this far from perpendicular to the jaw.
pub const MIN_DESCENT_RAD: f64 = 45.0 * std::f64::consts::PI / 180.0;

/// The needle as the grasp needs it (camera frame, metres): its circle with angle 0 at the
/// swage, the arc turning from `u` towards `v` to the tip at `sweep_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeedleArc {
    pub centre_m: Vector3<f64>,
    pub radius_m: f64,
    /// Unit vector from the centre to the swage.
    pub u: Vector3<f64>,
    /// Unit vector in the plane, a quarter turn on from `u` towards the tip.
    pub v: Vector3<f64>,
    pub sweep_rad: f64,
}

impl NeedleArc {
    /// The point `theta` along the arc from the swage.
    pub fn at(&self, theta: f64) -> Vector3<f64> {
        self.centre_m + self.radius_m * (theta.cos() * self.u + theta.sin() * self.v)
    }

    /// The unit tangent at `theta`, swage → tip.
    pub fn tangent(&self, theta: f64) -> Vector3<f64> {
        -theta.sin() * self.u + theta.cos() * self.v
    }

    /// The unit normal of the needle's plane (u × v).
    pub fn normal(&self) -> Vector3<f64> {
        self.u.cross(&self.v)
    }

    /// The distance from `p` to the arc's nearest point (m): at p's angle about the centre
    /// when that lies on the arc (the whole circle's nearest point), else at the end nearer in
    /// angle (the distance grows with the angle from there).
    pub fn distance_m(&self, p: &Vector3<f64>) -> f64 {
        let d = p - self.centre_m;
        let theta = d.dot(&self.v).atan2(d.dot(&self.u)).rem_euclid(std::f64::consts::TAU);
        if theta <= self.sweep_rad { (p - self.at(theta)).norm() } else { (p - self.at(0.0)).norm().min((p - self.at(self.sweep_rad)).norm()) }
    }
}

/// A needle grasp: the poses and where on the needle the jaw closes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeedleGrasp {
    pub pose: GraspPose,
    /// The wire point the jaw closes on (m).
    pub wire_m: Vector3<f64>,
    /// Its arc length from the swage (m).
    pub arc_from_swage_m: f64,
}

/// Why no needle grasp could be planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NeedleGraspError {
    #[error("port `fraction`: the grasp's place on the needle must be a fraction of its arc in (0, 1), got {0}")]
    Fraction(f64),
    #[error("the needle's circle is degenerate (radius {radius_m} m, sweep {sweep_rad} rad)")]
    Degenerate { radius_m: f64, sweep_rad: f64 },
}

/// The grasp on the needle `fraction` of its arc from the swage, the tool tips `bite_m` past
/// the wire and the pre-grasp `offset_m` back, approaching from above `tissue_normal` (towards
/// the camera) or, for an upright needle, from the side of `arm_base_m`.
pub fn needle_grasp(needle: &NeedleArc, fraction: f64, bite_m: f64, offset_m: f64, tissue_normal: Vector3<f64>, arm_base_m: Vector3<f64>) -> Result<NeedleGrasp, NeedleGraspError> {
    if !(fraction > 0.0 && fraction < 1.0) {
        return Err(NeedleGraspError::Fraction(fraction));
    }
    let degenerate = || NeedleGraspError::Degenerate { radius_m: needle.radius_m, sweep_rad: needle.sweep_rad };
    if !(needle.radius_m > 0.0 && needle.sweep_rad > 0.0 && needle.radius_m.is_finite() && needle.sweep_rad.is_finite()) {
        return Err(degenerate());
    }
    let theta = fraction * needle.sweep_rad;
    let wire = needle.at(theta);
    let z = needle.tangent(theta).try_normalize(1e-9).ok_or_else(degenerate)?;
    let n = needle.normal();
    // y: the needle's normal made exactly perpendicular to the tangent
    let mut y = (n - z * n.dot(&z)).try_normalize(1e-9).ok_or_else(degenerate)?;
    let down = -tissue_normal.try_normalize(1e-12).unwrap_or_else(Vector3::z);
    let upright = y.dot(&down).abs() < UPRIGHT_RAD.sin();
    let flip = if upright { y.dot(&(wire - arm_base_m)) < 0.0 } else { y.dot(&down) < 0.0 };
    if flip {
        y = -y;
    }
    // the shaft behind the jaw must rise: tilt y about the wire until it descends by at least
    // MIN_DESCENT_RAD (a wire running straight down leaves nothing to tilt)
    let down_across = down - z * down.dot(&z);
    if let Some(d) = down_across.try_normalize(1e-6)
        && y.dot(&down) < MIN_DESCENT_RAD.sin()
    {
        // y = cos φ·a + sin φ·d in the plane across the wire, y·down = sin φ·|down_across|
        let across = (y - d * y.dot(&d)).try_normalize(1e-9).unwrap_or_else(|| z.cross(&d));
        let sin_phi = (MIN_DESCENT_RAD.sin() / down_across.norm()).min(1.0);
        y = (1.0 - sin_phi * sin_phi).sqrt() * across + sin_phi * d;
    }
    let x = y.cross(&z);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z])));
    let tips = wire + bite_m * y;
    let grasp = Isometry3::from_parts(Translation3::from(tips), q);
    let pre_grasp = Isometry3::from_parts(Translation3::from(tips - offset_m * y), q);
    Ok(NeedleGrasp { pose: GraspPose { grasp, pre_grasp }, wire_m: wire, arc_from_swage_m: theta * needle.radius_m })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A half-circle needle of radius 10 mm centred 100 mm in front of the camera.
    #[test]
    fn the_distance_to_the_needle_is_to_the_nearest_point_of_its_arc() {
        // a half circle of 10 mm about (0, 0, 0.1), swage at +x, through +y to the tip at −x
        let n = needle(Vector3::x(), Vector3::y());
        let c = Vector3::new(0.0, 0.0, 0.1);
        // (point, distance): over the middle of the arc, beside the swage, below the arc's
        // open side (nearest: an end), above the plane at the swage, the centre
        for (p, want) in [
            (c + Vector3::new(0.0, 0.015, 0.0), 0.005),
            (c + Vector3::new(0.013, 0.0, 0.0), 0.003),
            (c + Vector3::new(0.0, -0.01, 0.0), 0.01 * 2f64.sqrt()),
            (c + Vector3::new(0.01, 0.0, 0.004), 0.004),
            (c, 0.01),
        ] {
            assert!((n.distance_m(&p) - want).abs() < 1e-12, "{p:?}: {} against {want}", n.distance_m(&p));
        }
    }

    fn needle(u: Vector3<f64>, v: Vector3<f64>) -> NeedleArc {
        NeedleArc { centre_m: Vector3::new(0.0, 0.0, 0.1), radius_m: 0.01, u, v, sweep_rad: PI }
    }

    fn axes(g: &NeedleGrasp) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let r = g.pose.grasp.rotation;
        (r * Vector3::x(), r * Vector3::y(), r * Vector3::z())
    }

    #[test]
    fn a_needle_lying_flat_is_taken_from_above_perpendicular_to_its_plane() {
        // tissue facing the camera (normal −z); needle in the tissue's plane
        let n = needle(Vector3::x(), Vector3::y());
        let g = needle_grasp(&n, 0.5, 0.003, 0.01, -Vector3::z(), Vector3::new(0.1, 0.0, 0.0)).unwrap();
        let (x, y, z) = axes(&g);
        assert!((g.wire_m - Vector3::new(0.0, 0.01, 0.1)).norm() < 1e-12, "half-way along the arc");
        assert!((g.arc_from_swage_m - 0.005 * PI).abs() < 1e-12);
        assert!((z - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-12, "the wire runs along z, swage → tip");
        assert!((y - Vector3::z()).norm() < 1e-12, "approach away from the camera, into the tissue");
        assert!(x.dot(&(g.wire_m - n.centre_m)).abs() > 0.99 * 0.01, "the blades close across the circle");
        assert!((g.pose.grasp.translation.vector - (g.wire_m + 0.003 * y)).norm() < 1e-12, "the wire 3 mm inside the jaws");
        assert!((g.pose.pre_grasp.translation.vector - (g.pose.grasp.translation.vector - 0.01 * y)).norm() < 1e-12);
    }

    #[test]
    fn an_upright_needle_is_taken_from_the_arms_side() {
        // the needle's plane upright (contains the tissue normal −z): the base decides
        let n = needle(Vector3::x(), Vector3::z());
        for (base_x, sign) in [(0.2, -1.0f64), (-0.2, 1.0)] {
            let g = needle_grasp(&n, 0.4, 0.0, 0.01, -Vector3::z(), Vector3::new(0.0, base_x, 0.1)).unwrap();
            let (_, y, z) = axes(&g);
            assert!(y.dot(&Vector3::y()) * sign > 0.5, "base at y {base_x}: approach {y:?} from the arm's side");
            // tilted down about the wire by the least descent, the shaft rising behind the jaw
            assert!((y.dot(&Vector3::z()) - MIN_DESCENT_RAD.sin()).abs() < 1e-9, "{y:?}");
            assert!(y.dot(&z).abs() < 1e-9);
        }
    }

    #[test]
    fn the_frame_is_right_handed_and_the_fraction_checked() {
        let n = needle(Vector3::new(1.0, 0.0, 1.0).normalize(), Vector3::y());
        for f in [0.1, 0.33, 0.5, 0.9] {
            let g = needle_grasp(&n, f, 0.002, 0.01, -Vector3::z(), Vector3::new(0.1, 0.0, 0.0)).unwrap();
            let (x, y, z) = axes(&g);
            assert!((x.cross(&y) - z).norm() < 1e-9);
            assert!(z.dot(&n.normal()).abs() < 1e-9 && y.cross(&n.normal()).norm() < 1e-9);
        }
        for bad in [0.0, 1.0, -0.2, f64::NAN] {
            assert!(matches!(needle_grasp(&n, bad, 0.0, 0.01, -Vector3::z(), Vector3::zeros()), Err(NeedleGraspError::Fraction(_))));
        }
        let flat = NeedleArc { radius_m: 0.0, ..n };
        assert!(matches!(needle_grasp(&flat, 0.5, 0.0, 0.01, -Vector3::z(), Vector3::zeros()), Err(NeedleGraspError::Degenerate { .. })));
    }
}
