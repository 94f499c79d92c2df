//! Keeping the handoff point in the camera's view (docs/method.md §7, "Into the view"). Fishing
//! looks at the hanging thread a step below the holder before each handoff; after the lift and
//! the lengthening the holder is often above the view's top edge (the endoscope looks down at
//! the tissue at an angle, 23° from the normal in the simulator's scenes, so 60 mm of height
//! moves a point about 200 px across the image), and a look there sees nothing to close on:
//! the free jaw then closes where the plan says the thread hangs, and a thread that does not
//! hang plumb is missed. Moving the holder parallel to the tissue, at its height, towards the
//! optical axis brings it and the point under it into the view.
//!
//! A point is in view when it projects into both images at least `margin_px` inside their
//! borders, in front of the camera. Positions are left-camera-frame metres.

use nalgebra::{Point3, Vector3};
use reel_robot::StereoCalibration;

/// Whether `p_m` projects into both images, `margin_px` inside their borders.
pub fn in_view(calib: &StereoCalibration, p_m: &Vector3<f64>, margin_px: f64) -> bool {
    let inside = |uv: Option<(f64, f64)>| {
        uv.is_some_and(|(u, v)| u >= margin_px && v >= margin_px && u <= calib.width_px as f64 - 1.0 - margin_px && v <= calib.height_px as f64 - 1.0 - margin_px)
    };
    let q = Point3::from(*p_m);
    p_m.iter().all(|c| c.is_finite()) && inside(calib.project_left(&q)) && inside(calib.project_right(&q))
}

/// The shift parallel to the tissue (perpendicular to `n`) that brings every one of `points_m`
/// into view, `None` when they are all in view already or no shift towards the optical axis
/// does it. `axis_tissue_m` is the tissue point on the optical axis. The shift goes from the
/// first point towards the optical axis at that point's height above the tissue, in `steps`
/// equal parts, and is the first of them that puts every point in view.
pub fn shift_into_view(calib: &StereoCalibration, points_m: &[Vector3<f64>], n: &Vector3<f64>, axis_tissue_m: &Vector3<f64>, margin_px: f64, steps: usize) -> Option<Vector3<f64>> {
    let first = points_m.first()?;
    let all_in = |s: &Vector3<f64>| points_m.iter().all(|p| in_view(calib, &(p + s), margin_px));
    if all_in(&Vector3::zeros()) {
        return None;
    }
    let n = n.try_normalize(1e-12)?;
    // the optical axis is the camera frame's z; the point on it as high above the tissue plane
    // through `axis_tissue_m` as the first point is: ((0, 0, z) − q0)·n = h
    if n.z.abs() < 1e-6 {
        return None;
    }
    let h = (first - axis_tissue_m).dot(&n);
    let z = (h + axis_tissue_m.dot(&n)) / n.z;
    let full = Vector3::new(0.0, 0.0, z) - first;
    let full = full - n * n.dot(&full);
    let steps = steps.max(1);
    (1..=steps).map(|k| full * (k as f64 / steps as f64)).find(all_in)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calib() -> StereoCalibration {
        StereoCalibration { width_px: 640, height_px: 480, fx_px: 883.0, fy_px: 883.0, cx_px: 320.0, cy_px: 240.0, baseline_m: 0.0059 }
    }

    #[test]
    fn a_point_is_in_view_inside_both_images_and_in_front_of_the_camera() {
        let c = calib();
        assert!(in_view(&c, &Vector3::new(0.0, 0.0, 0.15), 20.0));
        // 300 px right of the centre: past the margin
        assert!(!in_view(&c, &Vector3::new(300.0 / 883.0 * 0.15, 0.0, 0.15), 20.0));
        // 30 px from the left edge in the left image, 35 px further left in the right one
        assert!(!in_view(&c, &Vector3::new((30.0 - 320.0) / 883.0 * 0.15, 0.0, 0.15), 20.0));
        assert!(!in_view(&c, &Vector3::new(0.0, 0.0, -0.15), 20.0));
    }

    #[test]
    fn a_point_above_the_view_is_moved_towards_the_axis_at_its_height_just_enough() {
        let c = calib();
        // tissue 150 mm away, facing the camera (n = −z); a point 40 mm up and 40 mm above the
        // image's top (y = −40 mm at depth 110 mm: v = 240 − 321 < 0)
        let n = Vector3::new(0.0, 0.0, -1.0);
        let axis = Vector3::new(0.0, 0.0, 0.15);
        let p = Vector3::new(0.0, -0.04, 0.11);
        assert!(!in_view(&c, &p, 20.0));
        let s = shift_into_view(&c, &[p], &n, &axis, 20.0, 20).unwrap();
        // parallel to the tissue, towards the axis, and the first step that is in view
        assert!(s.z.abs() < 1e-12 && s.x.abs() < 1e-12 && s.y > 0.0);
        assert!(in_view(&c, &(p + s), 20.0));
        assert!(!in_view(&c, &(p + s * (1.0 - 1.0 / (s.y / 0.002))), 20.0), "not more than needed: {s:?}");
        // in view already: no shift
        assert!(shift_into_view(&c, &[axis], &n, &axis, 20.0, 20).is_none());
        // two points: the shift brings the one further out in too
        let below = p + Vector3::new(0.0, -0.01, 0.0);
        let s2 = shift_into_view(&c, &[p, below], &n, &axis, 20.0, 20).unwrap();
        assert!(s2.y > s.y && in_view(&c, &(below + s2), 20.0));
    }
}
