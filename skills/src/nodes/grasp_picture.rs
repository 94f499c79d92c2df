//! The picture `select_grasp` leaves with `reel run --record DIR` (`DIR/select_grasp_001.png`,
//! …): what grasp selection (docs/method.md §3–4) did with every thread sample, in the left
//! view, cropped to the thread and magnified.
//!
//! - candidates coloured by rank, green (best) through yellow to red (worst), as in the paper's
//!   figure of ranked grasp points;
//! - every other sample coloured by the first constraint that removed it: too close to the
//!   tissue (eq. 10) blue, unreliable (eq. 11) grey, off its region in a relaxed fit purple,
//!   steep (eq. 12) orange, near another strand cyan, the open jaw at its pose in the tissue
//!   pink, excluded by a recovery branch white;
//! - the chosen point ringed, with its gripper frame (eq. 13) drawn 8 mm long: x red, y green
//!   (the approach), z blue (along the thread), and the pre-grasp point;
//! - a caption with how many samples each constraint removed.
//!
//! The background is the left image when the node was given the frame, else the thread mask.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use opencv::core::{self, Mat, Point, Rect, Scalar};
use opencv::imgproc;
use opencv::prelude::*;
use reel_perception::ThreadEstimate;
use reel_perception::overlay::{reliability_colour, write_png};

use crate::manipulation::grasp_selection::{SampleM, Verdict};
use crate::manipulation::{GraspPose, Rejections};

/// Why a picture could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    #[error("grasp picture: OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
    #[error("grasp picture: {0}")]
    Write(#[from] reel_perception::PerceptionError),
}

fn bgr(b: f64, g: f64, r: f64) -> Scalar {
    Scalar::new(b, g, r, 0.0)
}

const BELOW_TISSUE: (f64, f64, f64) = (255.0, 128.0, 0.0);
const UNRELIABLE: (f64, f64, f64) = (150.0, 150.0, 150.0);
const RELAXED: (f64, f64, f64) = (200.0, 0.0, 200.0);
const STEEP: (f64, f64, f64) = (0.0, 140.0, 255.0);
const EXCLUDED: (f64, f64, f64) = (255.0, 255.0, 255.0);
/// BGR: the open jaw would reach into the tissue (pink).
const OPEN_JAW: (f64, f64, f64) = (180.0, 105.0, 255.0);
/// Near another strand: cyan.
const CROSSING: (f64, f64, f64) = (255.0, 255.0, 0.0);
const CAPTION_PX: i32 = 56;
const MARGIN_PX: f64 = 25.0;
const AXIS_M: f64 = 0.008;

/// What to draw: the samples (m) with their verdicts, the candidates' indices best first, and
/// the chosen grasp.
pub struct GraspPicture<'a> {
    pub thread: &'a ThreadEstimate,
    pub samples: &'a [SampleM],
    pub verdicts: &'a [Verdict],
    pub ranked: &'a [usize],
    pub chosen: Option<(usize, GraspPose)>,
    pub rejected: Rejections,
    pub title: String,
}

impl GraspPicture<'_> {
    /// Left-image pixel of a camera-frame point in metres.
    fn px(&self, p: &Vector3<f64>) -> (f64, f64) {
        let unit = self.thread.unit_to_m.unwrap_or(1.0);
        self.thread.camera.project_left(&(p / unit))
    }

    /// Draws the picture on `left` (BGR, the rectified left image) or, without one, the mask.
    pub fn draw(&self, left: Option<&Mat>) -> Result<Mat, PictureError> {
        let cam = &self.thread.camera;
        let base = match left {
            Some(img) => {
                let mut dark = Mat::default();
                img.convert_to(&mut dark, -1, 0.6, 0.0)?;
                dark
            }
            None if !self.thread.left_mask.empty() => {
                let mut m = Mat::default();
                self.thread.left_mask.convert_to(&mut m, -1, 0.3, 0.0)?;
                let mut c = Mat::default();
                imgproc::cvt_color_def(&m, &mut c, imgproc::COLOR_GRAY2BGR)?;
                c
            }
            None => Mat::new_rows_cols_with_default(cam.height, cam.width, core::CV_8UC3, Scalar::all(0.0))?,
        };
        // The crop: every sample and the chosen frame, with a margin; magnified up to 4×.
        let mut pts: Vec<(f64, f64)> = self.samples.iter().map(|s| self.px(&s.position)).collect();
        if let Some((_, g)) = &self.chosen {
            let o = g.grasp.translation.vector;
            for a in [Vector3::x(), Vector3::y(), Vector3::z()] {
                pts.push(self.px(&(o + g.grasp.rotation * a * AXIS_M)));
            }
            pts.push(self.px(&g.pre_grasp.translation.vector));
        }
        let (w, h) = (base.cols(), base.rows());
        let fin = pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
        let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for p in fin {
            (x0, y0, x1, y1) = (x0.min(p.0), y0.min(p.1), x1.max(p.0), y1.max(p.1));
        }
        let (cx0, cy0, cx1, cy1) = if x0.is_finite() {
            (((x0 - MARGIN_PX).floor() as i32).clamp(0, w - 1), ((y0 - MARGIN_PX).floor() as i32).clamp(0, h - 1), ((x1 + MARGIN_PX).ceil() as i32).clamp(1, w), ((y1 + MARGIN_PX).ceil() as i32).clamp(1, h))
        } else {
            (0, 0, w, h)
        };
        let (cw, ch) = ((cx1 - cx0).max(1), (cy1 - cy0).max(1));
        let scale = (1200 / cw).min(800 / ch).clamp(1, 4);
        let crop = Mat::roi(&base, Rect::new(cx0, cy0, cw, ch))?;
        let mut big = Mat::default();
        imgproc::resize(&crop, &mut big, core::Size::new(cw * scale, ch * scale), 0.0, 0.0, imgproc::INTER_NEAREST)?;
        let mut out = Mat::new_rows_cols_with_default(ch * scale + CAPTION_PX, (cw * scale).max(900), core::CV_8UC3, Scalar::all(0.0))?;
        {
            let mut roi = out.roi_mut(Rect::new(0, 0, cw * scale, ch * scale))?;
            big.copy_to(&mut roi)?;
        }
        let s = scale as f64;
        let at = |(u, v): (f64, f64)| Point::new(((u - cx0 as f64 + 0.5) * s) as i32, ((v - cy0 as f64 + 0.5) * s) as i32);
        // Rejected samples first, candidates on top, the best last.
        let rank_of: std::collections::HashMap<usize, usize> = self.ranked.iter().enumerate().map(|(r, &i)| (i, r)).collect();
        let dot = (2 * scale).max(2);
        for (i, v) in self.verdicts.iter().enumerate() {
            if rank_of.contains_key(&i) {
                continue;
            }
            let c = if v.below_tissue {
                BELOW_TISSUE
            } else if v.unreliable {
                UNRELIABLE
            } else if v.relaxed_fit {
                RELAXED
            } else if v.steep {
                STEEP
            } else if v.crossing {
                CROSSING
            } else if v.open_jaw {
                OPEN_JAW
            } else {
                EXCLUDED
            };
            imgproc::circle(&mut out, at(pts[i]), dot, bgr(c.0, c.1, c.2), -1, imgproc::LINE_AA, 0)?;
        }
        let n = self.ranked.len().max(2) - 1;
        for (r, &i) in self.ranked.iter().enumerate().rev() {
            imgproc::circle(&mut out, at(pts[i]), dot + 1, reliability_colour(1.0 - r as f64 / n as f64), -1, imgproc::LINE_AA, 0)?;
        }
        if let Some((i, g)) = &self.chosen {
            let o = g.grasp.translation.vector;
            let po = at(self.px(&o));
            for (a, c) in [(Vector3::x(), bgr(0.0, 0.0, 255.0)), (Vector3::y(), bgr(0.0, 255.0, 0.0)), (Vector3::z(), bgr(255.0, 0.0, 0.0))] {
                imgproc::arrowed_line(&mut out, po, at(self.px(&(o + g.grasp.rotation * a * AXIS_M))), c, 2, imgproc::LINE_AA, 0, 0.15)?;
            }
            imgproc::circle(&mut out, at(pts[*i]), 6 * scale, bgr(255.0, 255.0, 255.0), 2, imgproc::LINE_AA, 0)?;
            imgproc::circle(&mut out, at(self.px(&g.pre_grasp.translation.vector)), 3 * scale, bgr(0.0, 255.0, 0.0), 1, imgproc::LINE_AA, 0)?;
            imgproc::line(&mut out, at(self.px(&g.pre_grasp.translation.vector)), po, bgr(0.0, 160.0, 0.0), 1, imgproc::LINE_AA, 0)?;
        }
        if let Some(&q) = pts.first() {
            imgproc::put_text(&mut out, "needle end", at(q), imgproc::FONT_HERSHEY_SIMPLEX, 0.45, bgr(255.0, 0.0, 255.0), 1, imgproc::LINE_AA, false)?;
        }
        let r = self.rejected;
        let lines = [
            self.title.clone(),
            format!(
                "{} candidates (green best .. red worst){}",
                self.ranked.len(),
                self.chosen.map(|(i, _)| format!("; chosen: sample {i} (ringed), gripper x red, y green, z blue; pre-grasp: green circle")).unwrap_or_default()
            ),
            format!(
                "removed of {}: too close to tissue {} (blue), unreliable {} (grey), relaxed fit {} (purple), steep {} (orange), near another strand {} (cyan), open jaw in tissue {} (pink), excluded {} (white)",
                self.samples.len(),
                r.below_tissue,
                r.unreliable,
                r.relaxed_fit,
                r.steep,
                r.crossing,
                r.open_jaw,
                r.excluded
            ),
        ];
        let y = out.rows() - CAPTION_PX;
        for (k, t) in lines.iter().enumerate() {
            imgproc::put_text(&mut out, t, Point::new(6, y + 16 + 16 * k as i32), imgproc::FONT_HERSHEY_SIMPLEX, 0.4, bgr(255.0, 255.0, 255.0), 1, imgproc::LINE_AA, false)?;
        }
        Ok(out)
    }

    /// Draws and writes `dir/<stem>.png`.
    pub fn record(&self, dir: &Path, stem: &str, left: Option<&Mat>) -> Result<PathBuf, PictureError> {
        let img = self.draw(left)?;
        let path = dir.join(format!("{stem}.png"));
        write_png(&path, &img)?;
        Ok(path)
    }
}
