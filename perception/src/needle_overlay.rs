//! The picture of one needle location (`needle.rs`), for people to look at: what the
//! `locate_needle` skill leaves with `reel run --record DIR` (`DIR/locate_needle_001.png`, …).
//! Drawn like the thread's pictures (`overlay.rs`): the rectified pair side by side, cropped
//! to the needle and magnified, with
//! - the needle's pixels tinted blue in each view (the segmented component);
//! - the fitted circle thin grey and the located arc from the swage to the tip green, in the
//!   left view and, reprojected at its estimated depth, in the right view (a depth error shows
//!   as a sideways offset from the right image's needle);
//! - the matched 3D points as yellow dots in the left view;
//! - the swage ringed magenta, the tip orange, where it was looked for (the thread estimate's
//!   needle end, or the tips of the gripper it hangs from) a cyan cross;
//! - a caption: radius, arc, points, RMS, distance to the thread's end, time.
//!
//! When the needle was not located: the whole pair with every needle-coloured pixel tinted,
//! the thread's needle end marked, and why.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use opencv::core::{self, Mat, Point, Scalar};
use opencv::imgproc;
use opencv::prelude::*;

use super::calibration::{Calibration, RectifiedCamera};
use super::error::{CvContext, PerceptionError};
use super::needle::{NeedleError, NeedleEstimate, candidate_mask};
use super::overlay::{Panel, SHIFT, ascii, bgr, bounds, canvas, panels, polyline, write_png};
use super::pair::StereoPair;
use super::reconstructor::Reconstructor;
use super::thread_estimate::ThreadEstimate;

const SWAGE: (f64, f64, f64) = (255.0, 0.0, 255.0);
const TIP: (f64, f64, f64) = (0.0, 150.0, 255.0);
const THREAD_END: (f64, f64, f64) = (255.0, 255.0, 0.0);

/// Height of a caption line (px) and the width of a character of the caption font (px, about).
const LINE_PX: i32 = 18;
const CHAR_PX: i32 = 9;

/// `text` below the picture, wrapped at spaces to its width: the canvas's caption strip and as
/// many lines more as it needs.
fn captions(out: Mat, text: &str) -> Result<Mat, PerceptionError> {
    let per_line = (out.cols() / CHAR_PX).max(20) as usize;
    let mut lines: Vec<String> = vec![String::new()];
    for word in ascii(text).split(' ') {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.len() + 1 + word.len() > per_line {
            lines.push(word.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    let extra = LINE_PX * (lines.len() as i32 - 1);
    let mut big = Mat::default();
    core::copy_make_border(&out, &mut big, 0, extra.max(0), 0, 0, core::BORDER_CONSTANT, Scalar::all(0.0)).stage("needle picture")?;
    // the canvas's strip is black: write over it
    let top = out.rows() - LINE_PX - 4;
    for (k, line) in lines.iter().enumerate() {
        let y = top + LINE_PX * (k as i32 + 1) - 2;
        imgproc::put_text(&mut big, line, Point::new(6, y), imgproc::FONT_HERSHEY_SIMPLEX, 0.45, bgr(255.0, 255.0, 255.0), 1, imgproc::LINE_AA, false).stage("needle picture")?;
    }
    Ok(big)
}

fn ring(out: &mut Mat, p: &Panel, q: (f64, f64), colour: (f64, f64, f64), label: &str) -> Result<(), PerceptionError> {
    let c = bgr(colour.0, colour.1, colour.2);
    imgproc::circle(out, p.px(q), (5 * p.scale) << SHIFT, c, 2, imgproc::LINE_AA, SHIFT).stage("needle picture")?;
    if !label.is_empty() {
        let at = p.px(q);
        let org = Point::new((at.x >> SHIFT) + 7 * p.scale, (at.y >> SHIFT) - 6 * p.scale);
        imgproc::put_text(out, label, org, imgproc::FONT_HERSHEY_SIMPLEX, 0.5, c, 1, imgproc::LINE_AA, false).stage("needle picture")?;
    }
    Ok(())
}

fn cross(out: &mut Mat, p: &Panel, q: (f64, f64), label: &str) -> Result<(), PerceptionError> {
    let c = bgr(THREAD_END.0, THREAD_END.1, THREAD_END.2);
    let at = p.px(q);
    let d = (4 * p.scale) << SHIFT;
    imgproc::line(out, Point::new(at.x - d, at.y - d), Point::new(at.x + d, at.y + d), c, 1, imgproc::LINE_AA, SHIFT).stage("needle picture")?;
    imgproc::line(out, Point::new(at.x - d, at.y + d), Point::new(at.x + d, at.y - d), c, 1, imgproc::LINE_AA, SHIFT).stage("needle picture")?;
    let org = Point::new((at.x >> SHIFT) + 6 * p.scale, (at.y >> SHIFT) + 12 * p.scale);
    imgproc::put_text(out, label, org, imgproc::FONT_HERSHEY_SIMPLEX, 0.45, c, 1, imgproc::LINE_AA, false).stage("needle picture")
}

/// The picture of a needle estimate on the rectified pair it was located in.
pub fn needle_picture(left: &Mat, right: &Mat, est: &NeedleEstimate, near_label: &str, title: &str) -> Result<Mat, PerceptionError> {
    let cam = &est.camera;
    let unit = est.unit_to_m;
    let full: Vec<Vector3<f64>> = (0..=180).map(|k| est.circle.at(std::f64::consts::TAU * k as f64 / 180.0) / unit).collect();
    let arc: Vec<Vector3<f64>> = est.arc_points_m(120).iter().map(|p| p / unit).collect();
    let proj = |pts: &[Vector3<f64>], right: bool| -> Vec<(f64, f64)> { pts.iter().map(|p| if right { cam.project_right(p) } else { cam.project_left(p) }).collect() };
    let (arc_l, arc_r) = (proj(&arc, false), proj(&arc, true));
    let bl = bounds(&est.left_mask, arc_l.iter().copied().chain(std::iter::once(est.thread_end_px)))?;
    let br = bounds(&est.right_mask, arc_r.iter().copied())?;
    let (lp, rp) = panels(left.cols(), left.rows(), bl, br);
    let mut out = canvas([(left, Some(&est.left_mask), lp), (right, Some(&est.right_mask), rp)])?;
    for (p, right) in [(&lp, false), (&rp, true)] {
        polyline(&mut out, &proj(&full, right), p, bgr(150.0, 150.0, 150.0), 1)?;
        polyline(&mut out, &proj(&arc, right), p, bgr(0.0, 220.0, 0.0), 2)?;
    }
    for q in &est.points_m {
        let c = lp.px(cam.project_left(&(q / unit)));
        imgproc::circle(&mut out, c, (lp.scale.max(2) << SHIFT) / 2, bgr(0.0, 230.0, 255.0), -1, imgproc::LINE_AA, SHIFT).stage("needle picture")?;
    }
    cross(&mut out, &lp, est.thread_end_px, near_label)?;
    ring(&mut out, &lp, arc_l[0], SWAGE, "swage")?;
    ring(&mut out, &lp, arc_l[arc_l.len() - 1], TIP, "tip")?;
    ring(&mut out, &rp, arc_r[0], SWAGE, "swage")?;
    ring(&mut out, &rp, arc_r[arc_r.len() - 1], TIP, "tip")?;
    let text = format!(
        "{title}  radius {:.2} mm, arc {:.0} deg, {} points ({} outliers), rms {:.2} mm, wire {:.2} mm, swage {:.1} mm from the thread's end, {:.1} ms  {}x",
        est.radius_m * 1e3,
        est.sweep_rad.to_degrees(),
        est.points_m.len(),
        est.outliers,
        est.rms_m * 1e3,
        est.wire_width_m * 1e3,
        est.thread_end_distance_m * 1e3,
        est.time_ms,
        lp.scale
    );
    captions(out, &text)
}

/// Where the needle was looked for: near a point (left rectified camera frame, calibration
/// units) — the thread estimate's needle end, or the tips of the gripper it hangs from.
#[derive(Debug, Clone, Copy)]
pub struct LookedNear<'a> {
    pub camera: &'a RectifiedCamera,
    pub point: Vector3<f64>,
    pub label: &'a str,
}

impl<'a> LookedNear<'a> {
    /// Near the thread estimate's needle end (its first sample); `None` without samples.
    pub fn thread_end(thread: &'a ThreadEstimate) -> Option<LookedNear<'a>> {
        thread.samples.first().map(|s| LookedNear { camera: &thread.camera, point: s.position, label: "thread end" })
    }
}

/// The pair, every needle-coloured pixel tinted, where the needle was looked for marked, and
/// why it was not located.
pub fn failure_picture(left: &Mat, right: &Mat, rec: &Reconstructor, near: Option<LookedNear>, title: &str, reason: &str) -> Result<Mat, PerceptionError> {
    let cfg = &rec.config().needle;
    // no opening: the picture shows what has the needle's colour, wide or thin
    let (ml, _) = candidate_mask(left, cfg, f64::INFINITY)?;
    let (mr, _) = candidate_mask(right, cfg, f64::INFINITY)?;
    let (lp, rp) = panels(left.cols(), left.rows(), None, None);
    let mut out = canvas([(left, Some(&ml), lp), (right, Some(&mr), rp)])?;
    if let Some(n) = near {
        cross(&mut out, &lp, n.camera.project_left(&n.point), n.label)?;
        cross(&mut out, &rp, n.camera.project_right(&n.point), n.label)?;
    }
    captions(out, &format!("{title}  FAILED: {reason}"))
}

/// Draws the picture of one location (the estimate, or why it failed) on the rectified pair and
/// writes it to `dir/<stem>.png`; returns the path written.
#[allow(clippy::too_many_arguments)]
pub fn record(dir: &Path, stem: &str, rec: &Reconstructor, pair: &StereoPair, calib: &Calibration, near: Option<LookedNear>, outcome: Result<&NeedleEstimate, &NeedleError>, title: &str) -> Result<PathBuf, PerceptionError> {
    let path = dir.join(format!("{stem}.png"));
    let label = near.map_or("looked near", |n| n.label);
    let img = match rec.rectify(pair, calib) {
        Ok(r) => match outcome {
            Ok(est) => needle_picture(&r.left, &r.right, est, label, title)?,
            Err(e) => failure_picture(&r.left, &r.right, rec, near, title, &e.to_string())?,
        },
        Err(e) => super::overlay::failure_picture(&pair.left, &pair.right, title, &e.to_string())?,
    };
    write_png(&path, &img)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::needle::{NeedleConfig, locate_near};
    use crate::{ReconstructConfig, ThreadHints};

    #[test]
    fn a_located_needle_is_drawn_with_its_arc_in_both_views() {
        let ((l, r), _, end) = crate::needle::tests::needle_scene();
        let est = locate_near(&l, &r, &crate::needle::tests::camera(), Some(1.0), &end, &NeedleConfig::default(), None).unwrap();
        let img = needle_picture(&l, &r, &est, "thread end", "test").unwrap();
        assert!(img.cols() > l.cols() && img.rows() > 100, "{}x{}", img.cols(), img.rows());
        // the arc's green is drawn in both halves
        let half = img.cols() / 2;
        let mut green = [0usize; 2];
        for y in 0..img.rows() {
            for x in 0..img.cols() {
                let p = img.at_2d::<opencv::core::Vec3b>(y, x).unwrap();
                if p[1] > 200 && p[0] < 40 && p[2] < 40 {
                    green[(x >= half) as usize] += 1;
                }
            }
        }
        assert!(green[0] > 50 && green[1] > 50, "{green:?}");
    }

    #[test]
    fn a_failed_location_is_recorded_with_its_reason() {
        let (pair, calib) = crate::reconstructor::tests::synthetic_pair();
        let rec = Reconstructor::new(ReconstructConfig::default()).unwrap();
        let thread = rec.reconstruct_thread(&pair, &calib, &ThreadHints::default()).unwrap();
        let err = rec.locate_needle(&pair, &calib, &thread).unwrap_err();
        let dir = tempfile::tempdir().unwrap();
        let path = record(dir.path(), "locate_needle_001", &rec, &pair, &calib, LookedNear::thread_end(&thread), Err(&err), "test").unwrap();
        assert!(path.is_file() && path.ends_with("locate_needle_001.png"));
    }
}
