//! The pictures `fishing` leaves with `reel run --record DIR` (`DIR/fishing_001.png`, …), one
//! before each handoff (docs/method.md §7): the left image as the camera sees the hanging
//! thread, with the uncertainty cone of half-angle θ about −n under the holder drawn down to
//! the goal, the jaw's catch circle of radius w at the goal (the free gripper catches a thread
//! inside it), the holder and the goal, and with `look` the thread point the handoff aims at
//! instead (cyan; [`crate::manipulation::hanging_thread`]).

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use opencv::core::{Mat, Point, Scalar};
use opencv::imgproc;
use opencv::prelude::*;
use reel_perception::overlay::write_png;
use reel_robot::{StereoCalibration, StereoFrame};

use super::grasp_picture::PictureError;

/// Largest padding around the image for geometry outside it (px).
const MAX_PAD_PX: i32 = 300;
const CAPTION_PX: i32 = 40;

fn bgr(b: f64, g: f64, r: f64) -> Scalar {
    Scalar::new(b, g, r, 0.0)
}

/// What one picture shows (camera frame, m).
pub struct FishingPicture {
    pub holder_m: Vector3<f64>,
    pub goal_m: Vector3<f64>,
    /// The observed thread point the handoff aims at (with `look`).
    pub observed_m: Option<Vector3<f64>>,
    /// The unit tissue normal n.
    pub normal: Vector3<f64>,
    /// θ.
    pub cone_half_angle_rad: f64,
    /// w.
    pub jaw_half_opening_m: f64,
    pub title: String,
}

impl FishingPicture {
    /// Points of the circle about `centre` perpendicular to n.
    fn circle(&self, centre: Vector3<f64>, radius: f64) -> Vec<Vector3<f64>> {
        let a = self.normal.cross(&Vector3::x()).try_normalize(1e-9).unwrap_or_else(|| self.normal.cross(&Vector3::y()).normalize());
        let b = self.normal.cross(&a);
        (0..=48).map(|k| {
            let t = k as f64 / 48.0 * std::f64::consts::TAU;
            centre + radius * (t.cos() * a + t.sin() * b)
        }).collect()
    }

    /// Draws on the frame's left image.
    pub fn draw(&self, frame: &StereoFrame, calib: &StereoCalibration) -> Result<Mat, PictureError> {
        let pair = super::robot_adapters::stereo_pair(frame)?;
        let raw = |p: &Vector3<f64>| calib.project_left(&Point3::from(*p));
        let depth = (self.holder_m - self.goal_m).dot(&self.normal).max(0.0);
        let base = self.holder_m - depth * self.normal;
        let rim_m = self.circle(base, depth * self.cone_half_angle_rad.tan());
        let catch_m = self.circle(self.goal_m, self.jaw_half_opening_m);
        // The image on a canvas padded (up to MAX_PAD_PX) to hold what projects outside it:
        // after lengthening the holder is often above the view.
        let (w, h) = (pair.left.cols(), pair.left.rows());
        let all: Vec<(f64, f64)> = rim_m.iter().chain(&catch_m).chain([&self.holder_m, &self.goal_m]).chain(self.observed_m.as_ref()).filter_map(raw).collect();
        let pad = |lo: f64, hi: f64, size: i32| -> (i32, i32) {
            (((-lo).max(0.0).ceil() as i32 + 20).min(MAX_PAD_PX), ((hi - size as f64).max(0.0).ceil() as i32 + 20).min(MAX_PAD_PX))
        };
        let (l, r) = pad(all.iter().map(|p| p.0).fold(0.0, f64::min), all.iter().map(|p| p.0).fold(0.0, f64::max), w);
        let (t, b) = pad(all.iter().map(|p| p.1).fold(0.0, f64::min), all.iter().map(|p| p.1).fold(0.0, f64::max), h);
        let mut out = Mat::new_rows_cols_with_default(h + t + b + CAPTION_PX, (w + l + r).max(820), opencv::core::CV_8UC3, Scalar::all(40.0))?;
        {
            let mut roi = out.roi_mut(opencv::core::Rect::new(l, t, w, h))?;
            pair.left.copy_to(&mut roi)?;
        }
        let px = |p: &Vector3<f64>| raw(p).map(|(u, v)| Point::new(u.round() as i32 + l, v.round() as i32 + t));
        let rim: Vec<Point> = rim_m.iter().filter_map(px).collect();
        let catch: Vec<Point> = catch_m.iter().filter_map(px).collect();
        let yellow = bgr(0.0, 230.0, 255.0);
        if let Some(apex) = px(&self.holder_m) {
            // The cone's outline: the apex joined to the rim points farthest apart in the image.
            if let (Some(l), Some(r)) = (rim.iter().min_by_key(|p| p.x), rim.iter().max_by_key(|p| p.x)) {
                imgproc::line(&mut out, apex, *l, yellow, 1, imgproc::LINE_AA, 0)?;
                imgproc::line(&mut out, apex, *r, yellow, 1, imgproc::LINE_AA, 0)?;
            }
            imgproc::circle(&mut out, apex, 4, bgr(255.0, 0.0, 255.0), -1, imgproc::LINE_AA, 0)?;
            imgproc::put_text(&mut out, "holder", Point::new(apex.x + 6, apex.y - 6), imgproc::FONT_HERSHEY_SIMPLEX, 0.4, bgr(255.0, 0.0, 255.0), 1, imgproc::LINE_AA, false)?;
        }
        for (pts, colour) in [(&rim, yellow), (&catch, bgr(0.0, 255.0, 0.0))] {
            for w in pts.windows(2) {
                imgproc::line(&mut out, w[0], w[1], colour, 1, imgproc::LINE_AA, 0)?;
            }
        }
        if let Some(g) = px(&self.goal_m) {
            imgproc::circle(&mut out, g, 3, bgr(0.0, 255.0, 0.0), -1, imgproc::LINE_AA, 0)?;
        }
        let cyan = bgr(255.0, 255.0, 0.0);
        if let Some(o) = self.observed_m.as_ref().and_then(px) {
            imgproc::circle(&mut out, o, 4, cyan, 2, imgproc::LINE_AA, 0)?;
            imgproc::put_text(&mut out, "observed", Point::new(o.x + 6, o.y + 4), imgproc::FONT_HERSHEY_SIMPLEX, 0.4, cyan, 1, imgproc::LINE_AA, false)?;
        }
        let lines = [
            self.title.clone(),
            format!(
                "cone (yellow): theta {:.1} deg about -n, {:.1} mm deep; catch circle (green): w {:.1} mm at the goal; grey: off the image",
                self.cone_half_angle_rad.to_degrees(),
                depth * 1e3,
                self.jaw_half_opening_m * 1e3
            ),
        ];
        let y = out.rows() - CAPTION_PX;
        for (k, text) in lines.iter().enumerate() {
            imgproc::put_text(&mut out, text, Point::new(6, y + 16 + 16 * k as i32), imgproc::FONT_HERSHEY_SIMPLEX, 0.38, bgr(255.0, 255.0, 255.0), 1, imgproc::LINE_AA, false)?;
        }
        Ok(out)
    }

    /// Draws and writes `dir/<stem>.png`.
    pub fn record(&self, dir: &Path, stem: &str, frame: &StereoFrame, calib: &StereoCalibration) -> Result<PathBuf, PictureError> {
        let img = self.draw(frame, calib)?;
        let path = dir.join(format!("{stem}.png"));
        write_png(&path, &img)?;
        Ok(path)
    }
}
