//! Where the instruments are in the images, from their kinematics: each PSM's jaw, wrist and
//! shaft as capsules at its measured pose, projected into both rectified views and widened by a
//! margin (docs/perception.md, "Instruments in the view"). Needle location ignores those
//! pixels: a wrist's bare metal and a shaft's highlight are as grey as the needle's wire, and
//! once the arms hold the thread they are next to the needle in every picture.
//!
//! The sizes are an 8 mm needle driver's (the simulator's instrument): 9 mm blades from the
//! pivot to the tips, a 10 mm wrist of 2.5 mm radius behind the pivot, a shaft of 4 mm radius.
//! Gripper frame as everywhere (docs/method.md §4): +y from the wrist to the tips, the blades
//! opening about x = 0. An arm whose pose cannot be read is left out, with a warning.

use nalgebra::{Isometry3, Point3, Vector3};
use opencv::core::{Mat, Point, Scalar};
use opencv::imgproc;

use reel_perception::{IgnoreMasks, RectifiedCamera};
use reel_robot::{ArmId, SafeRobot};

/// An instrument's outline behind its tool tip (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolOutline {
    pub jaw_length_m: f64,
    pub blade_half_thickness_m: f64,
    pub wrist_length_m: f64,
    pub wrist_radius_m: f64,
    pub shaft_length_m: f64,
    pub shaft_radius_m: f64,
}

impl Default for ToolOutline {
    fn default() -> Self {
        ToolOutline { jaw_length_m: 0.009, blade_half_thickness_m: 0.0005, wrist_length_m: 0.010, wrist_radius_m: 0.0025, shaft_length_m: 0.10, shaft_radius_m: 0.004 }
    }
}

/// A segment swept by a sphere, in the camera frame (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: Vector3<f64>,
    pub b: Vector3<f64>,
    pub radius_m: f64,
}

impl ToolOutline {
    /// The instrument at the tool-tip pose `tip` (camera frame) with the jaw open by `jaw_rad`:
    /// each blade as a capsule along its middle from the pivot to its tip, at half the jaw
    /// angle from the midplane, as thick as the blade (its 3 mm width across the closing plane
    /// lies within the 1.5 mm of the margin the masks are drawn with), then the wrist and the
    /// shaft. The space between open blades is not the instrument: a needle hanging from one
    /// jaw is often seen through the other's open jaw. A closed jaw's two blades are one
    /// capsule from the tips to the pivot.
    pub fn capsules(&self, tip: &Isometry3<f64>, jaw_rad: f64) -> [Capsule; 4] {
        let at = |p: Point3<f64>| (tip * p).coords;
        let pivot = -self.jaw_length_m;
        let wrist_end = pivot - self.wrist_length_m;
        let half = 0.5 * jaw_rad.max(0.0);
        let blade = |side: f64| Capsule { a: at(Point3::new(0.0, pivot, 0.0)), b: at(Point3::new(side * self.jaw_length_m * half.sin(), pivot + self.jaw_length_m * half.cos(), 0.0)), radius_m: self.blade_half_thickness_m };
        [
            blade(1.0),
            blade(-1.0),
            Capsule { a: at(Point3::new(0.0, pivot, 0.0)), b: at(Point3::new(0.0, wrist_end, 0.0)), radius_m: self.wrist_radius_m },
            Capsule { a: at(Point3::new(0.0, wrist_end, 0.0)), b: at(Point3::new(0.0, wrist_end - self.shaft_length_m, 0.0)), radius_m: self.shaft_radius_m },
        ]
    }

    /// The jaw as one capsule from the tips to the pivot, as wide as the open tips (the
    /// envelope of both blades).
    pub fn jaw_envelope(&self, tip: &Isometry3<f64>, jaw_rad: f64) -> Capsule {
        let at = |y: f64| (tip * Point3::new(0.0, y, 0.0)).coords;
        let half_gap = self.jaw_length_m * (0.5 * jaw_rad.max(0.0)).sin();
        Capsule { a: at(0.0), b: at(-self.jaw_length_m), radius_m: half_gap + self.blade_half_thickness_m }
    }
}

/// Nearest depth a capsule point is drawn at (m): the shaft can reach past the camera.
const MIN_DEPTH_M: f64 = 0.01;

/// Draws `capsules` (metres, camera frame) widened by `margin_m` into a `width`×`height`
/// mask of the left (`right == false`) or right rectified view of `cam` (calibration units,
/// `unit_to_m` metres each): discs along each axis, their radius projected at their depth.
pub fn draw_capsules(capsules: &[Capsule], cam: &RectifiedCamera, unit_to_m: f64, margin_m: f64, right: bool) -> opencv::Result<Mat> {
    let mut mask = Mat::new_rows_cols_with_default(cam.height as i32, cam.width as i32, opencv::core::CV_8UC1, Scalar::all(0.0))?;
    for c in capsules {
        let r = c.radius_m + margin_m.max(0.0);
        let len = (c.b - c.a).norm();
        let steps = ((len / (0.5 * r).max(1e-4)).ceil() as usize).clamp(1, 2000);
        for k in 0..=steps {
            let p = c.a + (c.b - c.a) * (k as f64 / steps as f64);
            if p.z < MIN_DEPTH_M {
                continue;
            }
            let q = p / unit_to_m;
            let (u, v) = if right { cam.project_right(&q) } else { cam.project_left(&q) };
            let rad_px = (cam.fx * r / p.z).ceil();
            if !(u.is_finite() && v.is_finite()) || u < -rad_px - 1.0 || v < -rad_px - 1.0 || u > cam.width as f64 + rad_px + 1.0 || v > cam.height as f64 + rad_px + 1.0 {
                continue;
            }
            imgproc::circle(&mut mask, Point::new(u.round() as i32, v.round() as i32), rad_px.min(4000.0) as i32, Scalar::all(255.0), imgproc::FILLED, imgproc::LINE_8, 0)?;
        }
    }
    Ok(mask)
}

/// Both views' masks of every arm's instrument as measured now, widened by `margin_m`.
pub fn tool_masks(robot: &SafeRobot, cam: &RectifiedCamera, unit_to_m: f64, margin_m: f64, node: &str) -> opencv::Result<IgnoreMasks> {
    let outline = ToolOutline::default();
    let mut capsules = Vec::new();
    for id in ArmId::ALL {
        let arm = robot.arm(id);
        match (arm.measured_cp(), arm.jaw_measured()) {
            (Ok(tip), Ok(jaw)) => capsules.extend(outline.capsules(&tip, jaw)),
            (Err(e), _) | (_, Err(e)) => tracing::warn!("{node}: {id:?}'s instrument is not masked out of the images (its pose: {e})"),
        }
    }
    Ok(IgnoreMasks { left: draw_capsules(&capsules, cam, unit_to_m, margin_m, false)?, right: draw_capsules(&capsules, cam, unit_to_m, margin_m, true)? })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use opencv::prelude::*;

    fn camera() -> RectifiedCamera {
        RectifiedCamera { fx: 600.0, fy: 600.0, cx: 320.0, cy: 240.0, cx_right: 320.0, baseline: 0.005, width: 640, height: 480 }
    }

    fn at(mask: &Mat, u: i32, v: i32) -> u8 {
        *mask.at_2d::<u8>(v, u).unwrap()
    }

    #[test]
    fn the_instrument_is_drawn_where_it_projects_and_nowhere_else() {
        // tips 100 mm in front of the camera on its axis, the tool pointing along +x (y_tool = x)
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -std::f64::consts::FRAC_PI_2);
        let tip = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.1), q);
        assert!(((tip.rotation * Vector3::y()) - Vector3::x()).norm() < 1e-9);
        let caps = ToolOutline::default().capsules(&tip, 0.0);
        let m = draw_capsules(&caps, &camera(), 1.0, 0.0, false).unwrap();
        // the blades from u = 320 back (−x) 9 mm = 54 px; the wrist 60 px more; the shaft beyond
        assert_eq!(at(&m, 320, 240), 255);
        assert_eq!(at(&m, 300, 240), 255, "blade");
        assert_eq!(at(&m, 230, 240), 255, "wrist");
        assert_eq!(at(&m, 100, 240), 255, "shaft");
        assert_eq!(at(&m, 100, 240 + 20), 255, "shaft radius 4 mm = 24 px");
        assert_eq!(at(&m, 100, 240 + 30), 0);
        assert_eq!(at(&m, 330, 240), 0, "nothing past the tips");
        assert_eq!(at(&m, 320, 300), 0);
        // the right view: shifted left by the disparity f·b/z = 30 px
        let r = draw_capsules(&caps, &camera(), 1.0, 0.0, true).unwrap();
        assert_eq!(at(&r, 290, 240), 255);
        assert_eq!(at(&r, 305, 240), 0);
        // a margin widens it
        let wide = draw_capsules(&caps, &camera(), 1.0, 0.002, false).unwrap();
        assert_eq!(at(&wide, 100, 240 + 30), 255);
    }

    #[test]
    fn the_open_jaw_is_its_two_blades_and_points_behind_the_camera_are_skipped() {
        // tips 100 mm in front of the camera, the tool pointing down the image (+y), the jaw
        // open by 60°: the blades' tips 4.5 mm either side of the midplane (27 px at 600 px
        // per 100 mm), the space between them free
        let q = UnitQuaternion::identity();
        let tip = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.1), q);
        let open = ToolOutline::default().capsules(&tip, 60f64.to_radians());
        let m = draw_capsules(&open, &camera(), 1.0, 0.0, false).unwrap();
        let (half_gap_px, back_px) = (0.009 * 30f64.to_radians().sin() * 6000.0, 0.009 * (1.0 - 30f64.to_radians().cos()) * 6000.0);
        let (tip_u, tip_v) = ((320.0 + half_gap_px).round() as i32, (240.0 - back_px).round() as i32);
        assert_eq!(at(&m, tip_u, tip_v), 255, "a blade's tip");
        assert_eq!(at(&m, 640 - tip_u, tip_v), 255, "the other blade's tip");
        assert_eq!(at(&m, 320, 235), 0, "between the open blades");
        assert_eq!(at(&m, 320, 240 - 54 - 10), 255, "the wrist behind the pivot");
        // the envelope, for a check inside the jaw: as wide as the open tips
        let env = ToolOutline::default().jaw_envelope(&tip, 60f64.to_radians());
        assert!((env.radius_m - (0.009 * 0.5 + 0.0005)).abs() < 1e-12);
        // a closed jaw: one capsule from the tips to the pivot, as thick as a blade (3 px)
        let closed = ToolOutline::default().capsules(&tip, 0.0);
        assert!((closed[0].a - closed[1].a).norm() < 1e-12 && (closed[0].b - closed[1].b).norm() < 1e-12);
        let c = draw_capsules(&closed, &camera(), 1.0, 0.0, false).unwrap();
        assert_eq!(at(&c, 320, 220), 255);
        assert_eq!(at(&c, 326, 220), 0);
        // a tool pointing at the camera: its shaft runs through z < 0, drawn only in front
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let towards = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.05), q);
        let caps = ToolOutline::default().capsules(&towards, 0.0);
        assert!(caps[3].b.z < 0.0);
        let m = draw_capsules(&caps, &camera(), 1.0, 0.0, false).unwrap();
        assert_eq!(at(&m, 320, 240), 255);
    }
}
