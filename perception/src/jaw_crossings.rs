//! How many strands of thread pass through a closed jaw, from the images (docs/perception.md,
//! "Thread in the jaw"): the thread's pixels crossing a ring around the jaw's projection, kept
//! where the other view sees thread at the jaw's disparity.
//!
//! A closed jaw holding one strand has the thread leave it on both sides: in the image the
//! strand crosses a ring drawn around the blades twice (once when the jaw holds the thread's
//! end). Two strands caught together cross it three or four times; an empty jaw not at all. The
//! ring starts `margin` outside the blades and is `width` wide; the instrument itself (blades,
//! wrist, shaft, widened: `tool` below) is left out of it, since its dark edges segment like
//! thread. A thread lying behind the jaw crosses the ring in the image too, so each crossing is
//! checked in the other view: a thread point at the jaw's depth is on the same row there, the
//! jaw's disparity to the left (within the disparity `depth_tolerance` makes). Thread hanging
//! from a lifted jaw passes; thread on the tissue a few centimetres below does not. On a jaw
//! still at the tissue (just closed), thread next to it is at its depth too: the count is meant
//! for a jaw lifted off the tissue.

use nalgebra::Vector2;
use opencv::core::{CV_8UC1, Mat, Scalar};
use opencv::imgproc;
use opencv::prelude::*;

use crate::error::{CvContext, PerceptionError};

/// Disparities this far beyond the tolerance (pixels), on both sides of the jaw's, are "off
/// its depth" for the ambiguity test, over this span.
const AMBIGUITY_GAP_PX: f64 = 2.0;
const AMBIGUITY_SPAN_PX: f64 = 6.0;

/// The closed jaw as both views see it (rectified pixels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JawInImage {
    /// The tips and the pivot in the left view.
    pub tips_px: Vector2<f64>,
    pub pivot_px: Vector2<f64>,
    /// The jaw's disparity (left u − right u) at its depth.
    pub disparity_px: f64,
    /// The disparity change that `depth_tolerance` makes at the jaw's depth.
    pub disparity_tolerance_px: f64,
    /// The blades' half-width in the image.
    pub radius_px: f64,
    /// The ring: from `radius + margin` to `radius + margin + width` of the blades' axis.
    pub margin_px: f64,
    pub width_px: f64,
}

/// What the ring around the jaw shows.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JawCrossings {
    /// Thread crossings of the ring in the left view at the jaw's depth.
    pub crossings: usize,
    /// Crossings in the left view left out: the right view has no thread at the jaw's
    /// disparity there (thread behind or in front of the jaw).
    pub off_depth: usize,
    /// Crossings whose depth the views cannot tell: the thread runs along the rows there, so
    /// the right view shows it at every disparity near the jaw's. Neither for nor against.
    pub ambiguous: usize,
    /// The part of the ring the left view shows: inside the image and not behind an
    /// instrument (0–1). A jaw out of the view has no crossings and says nothing.
    pub visible: f64,
}

impl JawCrossings {
    /// Strands through the jaw: each leaves it on both sides (one crossing for the thread's
    /// end), so half the crossings, rounded up.
    pub fn strands(&self) -> usize {
        self.crossings.div_ceil(2)
    }
}

/// Distance from pixel `p` to the segment `a`–`b`.
fn to_segment(p: Vector2<f64>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 { ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + t * ab)).norm()
}

/// Counts the thread's crossings of the ring around `jaw` in the left view's thread mask,
/// leaving out the pixels `tool_left` marks (the instrument, widened) and crossings the right
/// view's thread mask does not confirm at the jaw's disparity. Masks CV_8U, nonzero = set.
pub fn jaw_crossings(thread_left: &Mat, thread_right: &Mat, tool_left: &Mat, jaw: &JawInImage) -> Result<JawCrossings, PerceptionError> {
    let (w, h) = (thread_left.cols(), thread_left.rows());
    for (name, m) in [("right thread mask", thread_right), ("tool mask", tool_left)] {
        if m.cols() != w || m.rows() != h {
            return Err(PerceptionError::Config { field: "jaw_crossings", reason: format!("the {name} is {}×{}, the left thread mask {w}×{h}", m.cols(), m.rows()) });
        }
    }
    let inner = jaw.radius_px + jaw.margin_px;
    let outer = inner + jaw.width_px;
    let lo = jaw.tips_px.inf(&jaw.pivot_px).add_scalar(-outer - 1.0);
    let hi = jaw.tips_px.sup(&jaw.pivot_px).add_scalar(outer + 1.0);
    let (u0, v0) = ((lo.x.floor() as i32).max(0), (lo.y.floor() as i32).max(0));
    let (u1, v1) = ((hi.x.ceil() as i32).min(w - 1), (hi.y.ceil() as i32).min(h - 1));
    let mut ring = Mat::new_rows_cols_with_default(h, w, CV_8UC1, Scalar::all(0.0)).stage("jaw ring")?;
    // the ring's whole area (a stadium's annulus), against what the view shows of it
    let ring_area = 2.0 * (jaw.tips_px - jaw.pivot_px).norm() * (outer - inner) + std::f64::consts::PI * (outer * outer - inner * inner);
    if u0 > u1 || v0 > v1 {
        return Ok(JawCrossings::default());
    }
    let mut shown = 0usize;
    for v in v0..=v1 {
        for u in u0..=u1 {
            let d = to_segment(Vector2::new(u as f64, v as f64), jaw.tips_px, jaw.pivot_px);
            if d >= inner && d <= outer && *tool_left.at_2d::<u8>(v, u).stage("jaw ring")? == 0 {
                shown += 1;
                if *thread_left.at_2d::<u8>(v, u).stage("jaw ring")? != 0 {
                    *ring.at_2d_mut::<u8>(v, u).stage("jaw ring")? = 255;
                }
            }
        }
    }
    let visible = if ring_area > 0.0 { (shown as f64 / ring_area).min(1.0) } else { 0.0 };
    let mut labels = Mat::default();
    let mut stats = Mat::default();
    let mut centroids = Mat::default();
    let n = imgproc::connected_components_with_stats(&ring, &mut labels, &mut stats, &mut centroids, 8, opencv::core::CV_32S).stage("jaw ring")?;
    let mut out = JawCrossings { visible, ..Default::default() };
    // the right view's thread on row `v` between columns a and b (inclusive, clipped)
    let any = |v: i32, a: f64, b: f64| -> Result<bool, PerceptionError> {
        let (a, b) = ((a.floor() as i32).max(0), (b.ceil() as i32).min(w - 1));
        for x in a..=b {
            if *thread_right.at_2d::<u8>(v, x).stage("jaw ring")? != 0 {
                return Ok(true);
            }
        }
        Ok(false)
    };
    let tol = jaw.disparity_tolerance_px.max(0.0) + 1.0;
    for label in 1..n {
        // Each pixel of the crossing looked for in the right view on its row (±1): thread at the
        // jaw's disparity (± the tolerance and a pixel for the rounding) puts it at the jaw's
        // depth, unless the row has thread at disparities well off it on both sides too (a
        // stretch running along the rows matches at any depth). The crossing is at the jaw's
        // depth when at least half its pixels are.
        let (mut pixels, mut matched, mut unsure) = (0usize, 0usize, 0usize);
        for v in v0..=v1 {
            for u in u0..=u1 {
                if *labels.at_2d::<i32>(v, u).stage("jaw ring")? != label {
                    continue;
                }
                pixels += 1;
                let ur = u as f64 - jaw.disparity_px;
                let mut here = false;
                for vr in (v - 1).max(0)..=(v + 1).min(h - 1) {
                    here |= any(vr, ur - tol, ur + tol)?;
                }
                if !here {
                    continue;
                }
                let (near, far) = (tol + AMBIGUITY_GAP_PX, tol + AMBIGUITY_GAP_PX + AMBIGUITY_SPAN_PX);
                if any(v, ur - far, ur - near)? && any(v, ur + near, ur + far)? {
                    unsure += 1;
                } else {
                    matched += 1;
                }
            }
        }
        // most of the crossing's pixels, not a few where the other view's thread happens to
        // pass at the jaw's disparity
        let at_depth = 2 * matched >= pixels;
        let ambiguous = !at_depth && 2 * (matched + unsure) >= pixels;
        if at_depth {
            out.crossings += 1;
        } else if ambiguous {
            out.ambiguous += 1;
        } else {
            out.off_depth += 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::Point;

    fn blank() -> Mat {
        Mat::new_rows_cols_with_default(200, 300, CV_8UC1, Scalar::all(0.0)).unwrap()
    }

    fn line(m: &mut Mat, a: (i32, i32), b: (i32, i32)) {
        imgproc::line(m, Point::new(a.0, a.1), Point::new(b.0, b.1), Scalar::all(255.0), 2, imgproc::LINE_8, 0).unwrap();
    }

    /// A horizontal jaw from its pivot at (100, 100) to its tips at (150, 100), 20 px of
    /// disparity, the instrument drawn behind the pivot (its wrist to the left).
    fn jaw() -> (JawInImage, Mat) {
        let j = JawInImage { tips_px: Vector2::new(150.0, 100.0), pivot_px: Vector2::new(100.0, 100.0), disparity_px: 20.0, disparity_tolerance_px: 1.0, radius_px: 3.0, margin_px: 5.0, width_px: 8.0 };
        let mut tool = blank();
        imgproc::rectangle(&mut tool, opencv::core::Rect::new(0, 94, 156, 13), Scalar::all(255.0), imgproc::FILLED, imgproc::LINE_8, 0).unwrap();
        (j, tool)
    }

    #[test]
    fn strands_through_the_jaw_are_counted_at_its_depth() {
        let (j, tool) = jaw();
        // (what the thread does, left segments, right shift (disparity), crossings, off depth)
        type Case = (&'static str, &'static [((i32, i32), (i32, i32))], i32, usize, usize);
        // (crossings and off depth; a thread along the rows is ambiguous, checked below)
        let cases: &[Case] = &[
            ("empty jaw", &[], 20, 0, 0),
            ("one strand across the blades", &[((125, 40), (125, 160))], 20, 2, 0),
            ("the thread's end in the jaw", &[((125, 100), (125, 160))], 20, 1, 0),
            ("two strands", &[((115, 40), (115, 160)), ((138, 40), (138, 160))], 20, 4, 0),
            ("one strand, 6 px of disparity off (behind the jaw)", &[((125, 40), (125, 160))], 14, 0, 2),
            ("a strand far from the jaw", &[((250, 40), (250, 160))], 20, 0, 0),
        ];
        for (name, segs, disparity, crossings, off) in cases {
            let (mut l, mut r) = (blank(), blank());
            for (a, b) in segs.iter() {
                line(&mut l, *a, *b);
                line(&mut r, (a.0 - disparity, a.1), (b.0 - disparity, b.1));
            }
            let c = jaw_crossings(&l, &r, &tool, &j).unwrap();
            assert_eq!((c.crossings, c.off_depth), (*crossings, *off), "{name}");
            // the instrument drawn here stays inside the ring's inner edge: all of it shown
            assert!(c.visible > 0.95, "{name}: {}", c.visible);
        }
        // a thread along the rows just below the jaw, 10 px of disparity off: the right view
        // shows it at every disparity near the jaw's, so it is neither counted nor denied
        let (mut l, mut r) = (blank(), blank());
        line(&mut l, (60, 112), (200, 112));
        line(&mut r, (50, 112), (190, 112));
        let c = jaw_crossings(&l, &r, &tool, &j).unwrap();
        assert_eq!((c.crossings, c.off_depth), (0, 0), "{c:?}");
        assert!(c.ambiguous >= 1, "{c:?}");
        let k = |crossings| JawCrossings { crossings, off_depth: 0, ambiguous: 0, visible: 1.0 }.strands();
        assert_eq!((k(0), k(1), k(2), k(3)), (0, 1, 1, 2));
        // a jaw above the image: nothing of the ring shown
        let above = JawInImage { tips_px: Vector2::new(150.0, -40.0), pivot_px: Vector2::new(100.0, -40.0), ..j };
        let c = jaw_crossings(&blank(), &blank(), &tool, &above).unwrap();
        assert_eq!((c.crossings, c.visible), (0, 0.0));
        // a wrist as wide as the ring behind the pivot hides the ring's far half there
        let mut wide = tool.clone();
        imgproc::rectangle(&mut wide, opencv::core::Rect::new(0, 80, 100, 41), Scalar::all(255.0), imgproc::FILLED, imgproc::LINE_8, 0).unwrap();
        let c = jaw_crossings(&blank(), &blank(), &wide, &j).unwrap();
        assert!(c.visible > 0.6 && c.visible < 0.9, "{}", c.visible);
    }

    #[test]
    fn masks_of_another_size_are_an_error_naming_them() {
        let (j, tool) = jaw();
        let small = Mat::new_rows_cols_with_default(10, 10, CV_8UC1, Scalar::all(0.0)).unwrap();
        let e = jaw_crossings(&blank(), &small, &tool, &j).unwrap_err().to_string();
        assert!(e.contains("right thread mask is 10×10") && e.contains("300×200"), "{e}");
    }
}
