//! The open jaw's footprint at a grasp pose, checked against the tissue (docs/method.md §3,
//! "The open jaw"): eq. 10 keeps the thread's deepest possible point δs in front of the
//! tissue, but the gripper reaches that point with its jaws open, and the open blades' tips
//! lie half the opening to either side of it and the blades' width along the thread. Where
//! the tissue curves, slopes, or the approach is oblique, a tip corner goes into the tissue
//! while the point itself is clear: in the simulator every pinch of a grasp that met eq. 10
//! was at an open tip's corner, 1–3 mm deep.
//!
//! Gripper frame (as eq. 13's): the tips at the origin when closed, y along the blades towards
//! the tips, x across the gap, z across the blades' width. With the jaw open by φ each blade
//! turns φ/2 about the pivot at (0, −L, 0): its tip is at (±L·sin(φ/2), −L·(1 − cos(φ/2)), ·).

use nalgebra::{Isometry3, Point3, Vector3};
use reel_geometry::tissue_surface::TissueSurface;

/// The jaw's size and the opening it approaches with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JawGeometry {
    /// Pivot to tips (m).
    pub length_m: f64,
    /// A blade's width across the closing plane (m).
    pub width_m: f64,
    /// The opening φ (rad).
    pub open_rad: f64,
}

impl JawGeometry {
    /// Points of the open blades in the gripper frame: along each blade at a third, two thirds
    /// and the tip, at both edges of its width; and the closed tips' edges.
    pub fn local_points(&self) -> Vec<Vector3<f64>> {
        let (l, h, w) = (self.length_m, self.open_rad.max(0.0) / 2.0, self.width_m / 2.0);
        let mut pts = vec![Vector3::new(0.0, 0.0, w), Vector3::new(0.0, 0.0, -w)];
        for side in [1.0, -1.0] {
            for f in [1.0 / 3.0, 2.0 / 3.0, 1.0] {
                let r = f * l;
                for z in [w, -w] {
                    pts.push(Vector3::new(side * r * h.sin(), -l + r * h.cos(), z));
                }
            }
        }
        pts
    }

    /// The smallest clearance above the tissue (along its normal) of the footprint at `grasp`
    /// (camera frame, m).
    pub fn clearance(&self, grasp: &Isometry3<f64>, tissue: &TissueSurface) -> f64 {
        self.local_points().iter().map(|p| tissue.clearance(&(grasp * Point3::from(*p)).coords)).fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion};

    fn plane(tilt_rad: f64) -> TissueSurface {
        // tissue z = 0.1 + x·tan(tilt) in the camera frame, normal towards the camera (−z)
        let pts: Vec<Vector3<f64>> = (-40..=40).flat_map(|i| (-40..=40).map(move |j| (i, j))).map(|(i, j)| {
            let (x, y) = (i as f64 * 1e-3, j as f64 * 1e-3);
            Vector3::new(x, y, 0.1 + x * tilt_rad.tan())
        }).collect();
        let n = Vector3::new(tilt_rad.sin(), 0.0, -tilt_rad.cos());
        TissueSurface::new(pts.clone(), vec![n; pts.len()], n).unwrap()
    }

    /// The tips at `p`, blades pointing along +z (into the tissue), opening along x.
    fn down_at(p: Vector3<f64>) -> Isometry3<f64> {
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[Vector3::x(), Vector3::z(), -Vector3::y()]));
        Isometry3::from_parts(Translation3::from(p), UnitQuaternion::from_rotation_matrix(&r))
    }

    #[test]
    fn the_open_tips_lie_half_the_opening_aside_and_behind_the_closed_tips() {
        let jaw = JawGeometry { length_m: 0.009, width_m: 0.003, open_rad: 60f64.to_radians() };
        let pts = jaw.local_points();
        let tip = pts.iter().copied().fold(Vector3::zeros(), |a, p| if p.x > a.x { p } else { a });
        assert!((tip.x - 0.0045).abs() < 1e-12 && (tip.y + 0.009 * (1.0 - 30f64.to_radians().cos())).abs() < 1e-12);
        assert!(pts.iter().all(|p| p.z.abs() == 0.0015));
    }

    #[test]
    fn on_flat_tissue_the_clearance_is_the_tips_height_and_on_a_slope_the_lower_tip_decides() {
        let jaw = JawGeometry { length_m: 0.009, width_m: 0.003, open_rad: 60f64.to_radians() };
        // tips 1 mm in front of flat tissue, approaching along the normal: the open tips are
        // 9·(1 − cos 30°) = 1.2 mm further back, the closed tips decide: 1 mm
        let flat = plane(0.0);
        let c = jaw.clearance(&down_at(Vector3::new(0.0, 0.0, 0.099)), &flat);
        assert!((c - 0.001).abs() < 1e-6, "{c}");
        // tissue sloping 30° across the opening: under the open tip 4.5 mm aside it is
        // 4.5·tan 30° = 2.6 mm nearer the camera than under the centre, more than the 1 mm
        // the tips are clear plus the 1.2 mm the open tip is drawn back
        let slope = plane(30f64.to_radians());
        let c = jaw.clearance(&down_at(Vector3::new(0.0, 0.0, 0.099)), &slope);
        assert!(c < 0.0, "one open tip is in the sloping tissue: {c}");
        // a narrower opening (20°: the tips 1.6 mm aside) keeps it out
        let narrow = JawGeometry { open_rad: 20f64.to_radians(), ..jaw };
        assert!(narrow.clearance(&down_at(Vector3::new(0.0, 0.0, 0.099)), &slope) > 0.0);
    }
}
