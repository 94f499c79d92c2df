//! Pictures of a reconstruction, for people to look at (no equation of the paper; it shows
//! the outputs of docs/method.md §1 where they came from).
//!
//! One picture is the rectified pair side by side, left | right:
//! - the thread mask tinted blue in each view, so a segmentation miss is visible;
//! - in the left view, dark dots on the keypoints whose depth was interpolated, not measured
//!   (step 4);
//! - the fitted curve in both views, coloured by the reliability r_i of the nearest sample
//!   (red 0 → green 1). In the left view it lies on the thread by construction; in the right
//!   view it is the left curve *reprojected at its estimated depth*, so a depth error shows
//!   as a sideways offset from the right thread;
//! - the needle end (s = 0) ringed, and, when there is one, the ground truth in cyan;
//! - both views cropped to the thread and magnified (nearest neighbour: pixels stay pixels);
//! - a caption line (what, length, minimum reliability, or why it failed).
//!
//! [`thread_picture`] draws it, [`failure_picture`] draws the pair with a reason when
//! reconstruction failed, [`write_png`] saves either, naming the file on error, and
//! [`record`] does all three for one attempt (what `reel eval … --pictures` and
//! `reel run --record` call).

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use opencv::core::{self, Mat, Point, Rect, Scalar, Vector};
use opencv::imgproc;
use opencv::prelude::*;

use super::calibration::{Calibration, RectifiedCamera};
use super::pair::StereoPair;
use super::error::{CvContext, PerceptionError};
use super::reconstructor::Reconstructor;
use super::thread_estimate::ThreadEstimate;

/// Fixed-point bits of the sub-pixel coordinates handed to OpenCV's drawing.
pub(crate) const SHIFT: i32 = 4;
/// Height of the caption strip (px).
const CAPTION_PX: i32 = 22;

pub(crate) fn bgr(b: f64, g: f64, r: f64) -> Scalar {
    Scalar::new(b, g, r, 0.0)
}

/// Red (r = 0) through yellow to green (r = 1).
pub fn reliability_colour(r: f64) -> Scalar {
    let r = r.clamp(0.0, 1.0);
    bgr(0.0, 255.0 * (2.0 * r).min(1.0), 255.0 * (2.0 * (1.0 - r)).min(1.0))
}

/// One view in the picture: the crop `x0, y0, w, h` of an image, magnified `scale` times and
/// placed at column `at` of the canvas.
#[derive(Clone, Copy)]
pub(crate) struct Panel {
    pub(crate) x0: i32,
    pub(crate) y0: i32,
    pub(crate) w: i32,
    pub(crate) h: i32,
    pub(crate) scale: i32,
    pub(crate) at: i32,
}

impl Panel {
    /// Canvas point (fixed point, [`SHIFT`] bits) of image pixel coordinates (u, v), pixel
    /// centres at integers.
    pub(crate) fn px(&self, (u, v): (f64, f64)) -> Point {
        let k = (1 << SHIFT) as f64;
        let s = self.scale as f64;
        let x = (u - self.x0 as f64 + 0.5) * s - 0.5 + self.at as f64;
        let y = (v - self.y0 as f64 + 0.5) * s - 0.5;
        Point::new((x * k).round() as i32, (y * k).round() as i32)
    }
}

/// Largest canvas (both views side by side) a magnified crop may fill.
const MAX_CANVAS: (i32, i32) = (1600, 900);
/// Margin around the thread's bounding box (image px).
const MARGIN_PX: i32 = 20;

/// Bounding box of what is drawn in one view: its mask and its points.
pub(crate) fn bounds(mask: &Mat, pts: impl Iterator<Item = (f64, f64)>) -> Result<Option<(f64, f64, f64, f64)>, PerceptionError> {
    let mut b: Option<(f64, f64, f64, f64)> = None;
    let mut add = |u: f64, v: f64| {
        if u.is_finite() && v.is_finite() {
            b = Some(match b {
                None => (u, v, u, v),
                Some((a, c, d, e)) => (a.min(u), c.min(v), d.max(u), e.max(v)),
            });
        }
    };
    let mut nz = Mat::default();
    if !mask.empty() {
        core::find_non_zero(mask, &mut nz).stage("overlay")?;
    }
    if !nz.empty() {
        let r = imgproc::bounding_rect(&nz).stage("overlay")?;
        add(r.x as f64, r.y as f64);
        add((r.x + r.width - 1) as f64, (r.y + r.height - 1) as f64);
    }
    pts.for_each(|(u, v)| add(u, v));
    Ok(b)
}

/// Two panels of equal size around the thread in each view (rows shared: the pair is rectified).
pub(crate) fn panels(w: i32, h: i32, left: Option<(f64, f64, f64, f64)>, right: Option<(f64, f64, f64, f64)>) -> (Panel, Panel) {
    let full = |at| Panel { x0: 0, y0: 0, w, h, scale: 1, at };
    let (Some(l), Some(r)) = (left, right) else { return (full(0), full(w)) };
    let y0 = (l.1.min(r.1).floor() as i32 - MARGIN_PX).clamp(0, h - 1);
    let y1 = (l.3.max(r.3).ceil() as i32 + MARGIN_PX).clamp(y0 + 1, h);
    let cw = ((l.2 - l.0).max(r.2 - r.0).ceil() as i32 + 2 * MARGIN_PX).clamp(1, w);
    let x_of = |b: (f64, f64, f64, f64)| ((0.5 * (b.0 + b.2)).round() as i32 - cw / 2).clamp(0, w - cw);
    let ch = y1 - y0;
    let scale = (MAX_CANVAS.0 / (2 * cw)).min(MAX_CANVAS.1 / ch).clamp(1, 4);
    (Panel { x0: x_of(l), y0, w: cw, h: ch, scale, at: 0 }, Panel { x0: x_of(r), y0, w: cw, h: ch, scale, at: cw * scale })
}

/// The two panels' crops, masks tinted blue, magnified, side by side above a caption strip.
pub(crate) fn canvas(views: [(&Mat, Option<&Mat>, Panel); 2]) -> Result<Mat, PerceptionError> {
    let p = views[0].2;
    let mut out = Mat::new_rows_cols_with_default(p.h * p.scale + CAPTION_PX, 2 * p.w * p.scale, core::CV_8UC3, Scalar::all(0.0)).stage("overlay")?;
    for (img, mask, p) in views {
        let mut c = if img.channels() == 1 {
            let mut c = Mat::default();
            imgproc::cvt_color_def(img, &mut c, imgproc::COLOR_GRAY2BGR).stage("overlay")?;
            c
        } else {
            img.try_clone().stage("overlay")?
        };
        if let Some(m) = mask {
            tint(&mut c, m)?;
        }
        let crop = Mat::roi(&c, Rect::new(p.x0, p.y0, p.w, p.h)).stage("overlay")?;
        let mut big = Mat::default();
        imgproc::resize(&crop, &mut big, core::Size::new(p.w * p.scale, p.h * p.scale), 0.0, 0.0, imgproc::INTER_NEAREST).stage("overlay")?;
        let mut roi = out.roi_mut(Rect::new(p.at, 0, p.w * p.scale, p.h * p.scale)).stage("overlay")?;
        big.copy_to(&mut roi).stage("overlay")?;
    }
    Ok(out)
}

/// Text for OpenCV's Hershey fonts, which draw ASCII only.
pub(crate) fn ascii(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            ' '..='~' => out.push(c),
            'σ' => out.push('s'),
            '≤' => out.push_str("<="),
            '≥' => out.push_str(">="),
            '—' | '–' | '−' => out.push('-'),
            '…' => out.push_str("..."),
            '×' => out.push('x'),
            'µ' | 'μ' => out.push('u'),
            '°' => out.push_str(" deg"),
            '‘' | '’' => out.push('\''),
            _ => out.push('?'),
        }
    }
    out
}

pub(crate) fn caption(out: &mut Mat, text: &str) -> Result<(), PerceptionError> {
    let y = out.rows() - 6;
    imgproc::put_text(out, &ascii(text), Point::new(6, y), imgproc::FONT_HERSHEY_SIMPLEX, 0.45, bgr(255.0, 255.0, 255.0), 1, imgproc::LINE_AA, false).stage("overlay")
}

/// Tint the mask's pixels blue.
fn tint(img: &mut Mat, mask: &Mat) -> Result<(), PerceptionError> {
    for y in 0..mask.rows().min(img.rows()) {
        let row = mask.at_row::<u8>(y).stage("overlay")?;
        for (x, &m) in row.iter().enumerate().take(img.cols() as usize) {
            if m != 0 {
                let p = img.at_2d_mut::<core::Vec3b>(y, x as i32).stage("overlay")?;
                p[0] = ((p[0] as u16 + 255) / 2) as u8;
                p[1] = (p[1] as u16 * 2 / 3) as u8;
                p[2] = (p[2] as u16 * 2 / 3) as u8;
            }
        }
    }
    Ok(())
}

/// A polyline of image points (sub-pixel) in one panel.
pub(crate) fn polyline(out: &mut Mat, pts: &[(f64, f64)], p: &Panel, colour: Scalar, thickness: i32) -> Result<(), PerceptionError> {
    let line: Vector<Point> = pts.iter().map(|&q| p.px(q)).collect();
    let lines: Vector<Vector<Point>> = std::iter::once(line).collect();
    imgproc::polylines(out, &lines, false, colour, thickness, imgproc::LINE_AA, SHIFT).stage("overlay")
}

/// Colour of the ground truth (cyan: apart from the reliability colours).
const TRUTH: (f64, f64, f64) = (255.0, 255.0, 0.0);
/// Neighbouring ground-truth points farther apart than this (image px) are not joined.
const TRUTH_GAP_PX: f64 = 12.0;

/// The picture of a thread estimate on its rectified pair (`left`, `right`: the images the
/// estimate was made from, after rectification; see [`super::Reconstructor::rectify`]),
/// with an optional ground-truth curve (3D points in the same camera frame) and a title.
/// The views are cropped to the thread and magnified (at most 4×) to fill about 1600×900.
pub fn thread_picture(left: &Mat, right: &Mat, est: &ThreadEstimate, truth: Option<&[Vector3<f64>]>, title: &str) -> Result<Mat, PerceptionError> {
    let cam: &RectifiedCamera = &est.camera;
    let pl: Vec<(f64, f64)> = est.samples.iter().map(|s| cam.project_left(&s.position)).collect();
    let pr: Vec<(f64, f64)> = est.samples.iter().map(|s| cam.project_right(&s.position)).collect();
    let tl: Vec<(f64, f64)> = truth.unwrap_or(&[]).iter().map(|p| cam.project_left(p)).collect();
    let tr: Vec<(f64, f64)> = truth.unwrap_or(&[]).iter().map(|p| cam.project_right(p)).collect();
    let bl = bounds(&est.left_mask, pl.iter().chain(&tl).copied())?;
    let br = bounds(&est.right_mask, pr.iter().chain(&tr).copied())?;
    let (lp, rp) = panels(left.cols(), left.rows(), bl, br);
    let mut out = canvas([(left, Some(&est.left_mask), lp), (right, Some(&est.right_mask), rp)])?;
    let thick = lp.scale.clamp(1, 2);
    // The curve, a segment per pair of neighbouring samples, coloured by their reliability.
    for (i, pair) in est.samples.windows(2).enumerate() {
        let colour = reliability_colour(0.5 * (pair[0].reliability + pair[1].reliability));
        for (p, pts) in [(&lp, &pl), (&rp, &pr)] {
            imgproc::line(&mut out, p.px(pts[i]), p.px(pts[i + 1]), colour, thick, imgproc::LINE_AA, SHIFT).stage("overlay")?;
        }
    }
    // Keypoints whose depth was interpolated, not measured, on top of the curve.
    for r in est.regions.iter().filter(|r| !r.measured) {
        imgproc::circle(&mut out, lp.px((r.u, r.v)), lp.scale.max(1) << SHIFT >> 1, bgr(90.0, 90.0, 90.0), -1, imgproc::LINE_AA, SHIFT).stage("overlay")?;
    }
    // The truth may have gaps (the simulator's visible part only): no chords across them.
    for (pts, p) in [(&tl, &lp), (&tr, &rp)] {
        for piece in pts.chunk_by(|a, b| (a.0 - b.0).hypot(a.1 - b.1) <= TRUTH_GAP_PX) {
            polyline(&mut out, piece, p, bgr(TRUTH.0, TRUTH.1, TRUTH.2), 1)?;
        }
    }
    if let Some(&q) = pl.first() {
        imgproc::circle(&mut out, lp.px(q), (6 * lp.scale) << SHIFT, bgr(255.0, 0.0, 255.0), 2, imgproc::LINE_AA, SHIFT).stage("overlay")?;
        let at = lp.px(q);
        let org = Point::new((at.x >> SHIFT) + 8 * lp.scale, (at.y >> SHIFT) - 8 * lp.scale);
        imgproc::put_text(&mut out, "needle end", org, imgproc::FONT_HERSHEY_SIMPLEX, 0.5, bgr(255.0, 0.0, 255.0), 1, imgproc::LINE_AA, false).stage("overlay")?;
    }
    let r_min = est.samples.iter().map(|s| s.reliability).fold(f64::INFINITY, f64::min);
    let unit = est.unit_to_m.map(|k| format!("{:.1} mm", est.length * k * 1e3)).unwrap_or_else(|| format!("{:.3}", est.length));
    let measured = est.regions.iter().filter(|r| r.measured).count();
    let mut text = format!(
        "{title}  length {unit}, min reliability {r_min:.2}, depth measured at {measured}/{} keypoints (dark dots: interpolated)  {}x",
        est.regions.len(),
        lp.scale
    );
    if truth.is_some() {
        text.push_str("  cyan: ground truth");
    }
    caption(&mut out, &text)?;
    Ok(out)
}

/// The pair with the reason reconstruction failed, for a recording of a failed attempt.
pub fn failure_picture(left: &Mat, right: &Mat, title: &str, reason: &str) -> Result<Mat, PerceptionError> {
    let (lp, rp) = panels(left.cols(), left.rows(), None, None);
    let mut out = canvas([(left, None, lp), (right, None, rp)])?;
    caption(&mut out, &format!("{title}  FAILED: {reason}"))?;
    Ok(out)
}

/// Draw the picture of one reconstruction attempt (the estimate, or why it failed) on the
/// rectified pair and write it to `dir/<stem>.png`; returns the path written.
#[allow(clippy::too_many_arguments)]
pub fn record(dir: &Path, stem: &str, rec: &Reconstructor, pair: &StereoPair, calib: &Calibration, outcome: Result<&ThreadEstimate, &PerceptionError>, truth: Option<&[Vector3<f64>]>, title: &str) -> Result<PathBuf, PerceptionError> {
    let path = dir.join(format!("{stem}.png"));
    let img = match rec.rectify(pair, calib) {
        Ok(r) => match outcome {
            Ok(est) => thread_picture(&r.left, &r.right, est, truth, title)?,
            Err(e) => failure_picture(&r.left, &r.right, title, &e.to_string())?,
        },
        // Rectification itself failed (e.g. sizes): the raw pair with the reason.
        Err(e) => failure_picture(&pair.left, &pair.right, title, &e.to_string())?,
    };
    write_png(&path, &img)?;
    Ok(path)
}

/// [`record`] for an evaluation: the path written (as text for the JSON). A picture that cannot
/// be written fails an attempt that reconstructed; for a failed attempt, whose own error is
/// the one that counts, it is only a warning (`Ok(None)`).
#[allow(clippy::too_many_arguments)]
pub fn record_for_eval(dir: &Path, stem: &str, rec: &Reconstructor, pair: &StereoPair, calib: &Calibration, outcome: Result<&ThreadEstimate, &PerceptionError>, truth: Option<&[Vector3<f64>]>, title: &str) -> Result<Option<String>, String> {
    match record(dir, stem, rec, pair, calib, outcome, truth, title) {
        Ok(p) => Ok(Some(p.display().to_string())),
        Err(e) if outcome.is_ok() => Err(e.to_string()),
        Err(e) => {
            tracing::warn!("{e}");
            Ok(None)
        }
    }
}

/// Save a picture as PNG (or whatever the extension says), naming the file on failure. The
/// picture is encoded in memory and written with the standard library, so a failed write
/// reports its real cause (no space left on the device, permission denied, no such directory).
pub fn write_png(path: &Path, img: &Mat) -> Result<(), PerceptionError> {
    let err = |reason: String| PerceptionError::ImageWrite { path: path.to_path_buf(), reason };
    // PNG unless the extension says otherwise (a device such as /dev/full has none).
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| format!(".{e}")).unwrap_or_else(|| ".png".into());
    let mut buf = Vector::<u8>::new();
    match opencv::imgcodecs::imencode(&ext, img, &mut buf, &Vector::new()) {
        Ok(true) => {}
        Ok(false) => return Err(err(format!("OpenCV could not encode the picture as `{ext}`"))),
        Err(e) => return Err(err(format!("OpenCV could not encode the picture as `{ext}`: {e}"))),
    }
    std::fs::write(path, buf.as_slice()).map_err(|e| {
        err(match path.parent() {
            Some(d) if e.kind() == std::io::ErrorKind::NotFound && !d.as_os_str().is_empty() && !d.is_dir() => {
                format!("directory `{}` does not exist", d.display())
            }
            _ => e.to_string(),
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reliability_runs_from_red_to_green() {
        let c0 = reliability_colour(0.0);
        let c1 = reliability_colour(1.0);
        assert_eq!((c0[1], c0[2]), (0.0, 255.0));
        assert_eq!((c1[1], c1[2]), (255.0, 0.0));
        let c = reliability_colour(0.5);
        assert_eq!((c[1], c[2]), (255.0, 255.0));
    }

    #[test]
    fn a_picture_shows_the_fit_by_reliability_and_the_truth_in_both_views() {
        use crate::reconstructor::tests::{synthetic_curve, synthetic_pair};
        use crate::{ReconstructConfig, ThreadHints};
        let (pair, calib) = synthetic_pair();
        let rec = Reconstructor::new(ReconstructConfig::default()).unwrap();
        let est = rec.reconstruct_thread(&pair, &calib, &ThreadHints::default()).unwrap();
        let truth: Vec<Vector3<f64>> = (0..=200).map(|i| synthetic_curve(i as f64 / 200.0)).collect();
        let rect = rec.rectify(&pair, &calib).unwrap();
        let img = thread_picture(&rect.left, &rect.right, &est, None, "synthetic").unwrap();
        let with_truth = thread_picture(&rect.left, &rect.right, &est, Some(&truth), "synthetic").unwrap();
        let bl = bounds(&est.left_mask, std::iter::empty()).unwrap();
        let br = bounds(&est.right_mask, std::iter::empty()).unwrap();
        let (lp, rp) = panels(640, 480, bl, br);
        assert!(lp.scale >= 2, "a small thread is magnified: {}", lp.scale);
        assert_eq!((img.cols(), img.rows()), (2 * lp.w * lp.scale, lp.h * lp.scale + CAPTION_PX));
        let at = |p: &Panel, q: (f64, f64)| {
            let c = p.px(q);
            *img.at_2d::<core::Vec3b>(c.y >> SHIFT, c.x >> SHIFT).unwrap()
        };
        // mid-thread samples: drawn in a reliability colour (no blue, some green) in both views
        let mid = &est.samples[est.samples.len() / 2];
        for (p, q) in [(&lp, est.camera.project_left(&mid.position)), (&rp, est.camera.project_right(&mid.position))] {
            let c = at(p, q);
            assert!(c[0] < 60 && c[1] > 100, "fit colour at {q:?}: {c:?}");
        }
        // the truth in cyan on top (blue and green high, red low), in both views
        let q = synthetic_curve(0.5);
        for (p, q) in [(&lp, est.camera.project_left(&q)), (&rp, est.camera.project_right(&q))] {
            let c = p.px(q);
            let c = *with_truth.at_2d::<core::Vec3b>(c.y >> SHIFT, c.x >> SHIFT).unwrap();
            assert!(c[0] > 150 && c[1] > 150 && c[2] < 120, "truth colour at {q:?}: {c:?}");
        }
        // the caption strip is dark
        let c = *img.at_2d::<core::Vec3b>(img.rows() - 2, img.cols() - 2).unwrap();
        assert_eq!(c, core::Vec3b::from([0, 0, 0]));
        // writing and reading it back
        let dir = tempfile::tempdir().unwrap();
        let path = record(dir.path(), "synthetic", &rec, &pair, &calib, Ok(&est), Some(&truth), "synthetic").unwrap();
        let back = opencv::imgcodecs::imread(path.to_str().unwrap(), opencv::imgcodecs::IMREAD_COLOR).unwrap();
        assert_eq!((back.cols(), back.rows()), (img.cols(), img.rows()));
        // a failed attempt gets the full pair with its reason
        let e = PerceptionError::NoThread { reason: "nothing dark".into() };
        let path = record(dir.path(), "failed", &rec, &pair, &calib, Err(&e), None, "attempt 2").unwrap();
        let back = opencv::imgcodecs::imread(path.to_str().unwrap(), opencv::imgcodecs::IMREAD_COLOR).unwrap();
        assert_eq!((back.cols(), back.rows()), (1280, 480 + CAPTION_PX));
    }

    #[test]
    fn captions_are_made_ascii_for_the_font() {
        assert_eq!(ascii("σ=5 ≤ 2 mm — ‘x’ ✓"), "s=5 <= 2 mm - 'x' ?");
    }

    #[test]
    fn a_picture_to_a_missing_directory_names_it() {
        let img = Mat::new_rows_cols_with_default(4, 4, core::CV_8UC3, Scalar::all(0.0)).unwrap();
        let e = write_png(Path::new("/nonexistent-dir-of-reel/x.png"), &img).unwrap_err().to_string();
        assert!(e.contains("/nonexistent-dir-of-reel/x.png") && e.contains("does not exist"), "{e}");
    }

    #[test]
    fn a_failed_picture_write_reports_its_real_cause() {
        let img = Mat::new_rows_cols_with_default(4, 4, opencv::core::CV_8UC3, opencv::core::Scalar::all(0.0)).unwrap();
        let dir = tempfile::tempdir().unwrap();
        // (path, what the error must say)
        let cases = [
            (Path::new("/dev/full").to_path_buf(), "No space left on device"),
            (dir.path().join("missing").join("a.png"), "does not exist"),
            (dir.path().join("a.unknown-format"), "could not encode the picture as `.unknown-format`"),
        ];
        for (path, want) in cases {
            let e = write_png(&path, &img).unwrap_err().to_string();
            assert!(e.contains(want) && e.contains(&path.display().to_string()), "{}: {e}", path.display());
        }
        let ok = dir.path().join("ok.png");
        write_png(&ok, &img).unwrap();
        assert!(std::fs::read(&ok).unwrap().starts_with(b"\x89PNG"));
    }
}
