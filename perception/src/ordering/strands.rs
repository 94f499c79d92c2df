//! How many strands of thread a branch of the skeleton carries (docs/method.md §1, step 3).
//!
//! Where two strands touch — the arms of a hairpin folded tighter than the thread is wide, a
//! loop lying against the thread, two strands crossing at a shallow angle — the mask merges
//! them into one band and thinning leaves one branch for both. The walk must then run along
//! that branch twice, or it leaves thread out (and a merged hairpin's fold passes for an end of
//! the thread). The skeleton alone cannot tell; the image can: a band of two strands holds
//! twice the thread's ink (its contrast summed across the cross-section) per pixel of length.
//!
//! [`StrandInk`] gives each skeleton pixel the ink of the thread pixels nearest to it (a
//! breadth-first flood from the skeleton over the pixels with contrast); the skeleton graph
//! compares a branch's mean ink, away from its ends, with the median over the whole skeleton
//! (`skeleton.rs`, [`STRAND_INK_RATIO`]).

use std::collections::VecDeque;

use opencv::core::Mat;
use opencv::prelude::*;

use crate::error::{CvContext, PerceptionError};

/// A branch whose ink per pixel is at least this multiple of the skeleton's median carries two
/// strands (two touching strands make 2; where they overlap a little, less).
pub const STRAND_INK_RATIO: f64 = 1.55;

/// The ink of the thread around each skeleton pixel.
#[derive(Debug, Clone, Default)]
pub struct StrandInk {
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
    /// Per pixel of the window: the ink assigned to it (only skeleton pixels hold any).
    ink: Vec<f32>,
}

impl StrandInk {
    /// The ink of `skel` in the contrast map `weight` (CV_32F, ≥ 0, 0 off the thread and its
    /// edge) of the mask it was thinned from.
    pub fn of(weight: &Mat, skel: &[(i32, i32)]) -> Result<Self, PerceptionError> {
        if skel.is_empty() {
            return Ok(Self::default());
        }
        const MARGIN: i32 = 12;
        let (iw, ih) = (weight.cols(), weight.rows());
        let (mut x0, mut y0, mut x1, mut y1) = (i32::MAX, i32::MAX, i32::MIN, i32::MIN);
        for &(x, y) in skel {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        let (x0, y0, x1, y1) = ((x0 - MARGIN).max(0), (y0 - MARGIN).max(0), (x1 + MARGIN).min(iw - 1), (y1 + MARGIN).min(ih - 1));
        let (w, h) = (x1 - x0 + 1, y1 - y0 + 1);
        let idx = |x: i32, y: i32| ((y - y0) * w + (x - x0)) as usize;
        let mut wt = vec![0f32; (w * h) as usize];
        for y in y0..=y1 {
            let row = weight.at_row::<f32>(y).stage("strand ink")?;
            wt[idx(x0, y)..idx(x0, y) + w as usize].copy_from_slice(&row[x0 as usize..=x1 as usize]);
        }
        // flood from the skeleton over the pixels with contrast: each takes its nearest
        // skeleton pixel (in steps), and gives it its ink
        let mut owner = vec![u32::MAX; (w * h) as usize];
        let mut queue = VecDeque::new();
        for &(x, y) in skel {
            let i = idx(x, y);
            if owner[i] == u32::MAX {
                owner[i] = i as u32;
                queue.push_back((x, y));
            }
        }
        let mut ink = vec![0f32; (w * h) as usize];
        while let Some((x, y)) = queue.pop_front() {
            let i = idx(x, y);
            let o = owner[i];
            ink[o as usize] += wt[i];
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < x0 || ny < y0 || nx > x1 || ny > y1 {
                    continue;
                }
                let j = idx(nx, ny);
                if owner[j] == u32::MAX && wt[j] > 0.0 {
                    owner[j] = o;
                    queue.push_back((nx, ny));
                }
            }
        }
        Ok(Self { x0, y0, w, h, ink })
    }

    /// The ink held by skeleton pixel (x, y) (0 outside the skeleton).
    pub fn at(&self, x: i32, y: i32) -> f64 {
        if x < self.x0 || y < self.y0 || x >= self.x0 + self.w || y >= self.y0 + self.h {
            return 0.0;
        }
        self.ink[((y - self.y0) * self.w + (x - self.x0)) as usize] as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ordering::skeleton::skeletonize;
    use opencv::core::{self, Point, Scalar};

    #[test]
    fn two_touching_strands_hold_twice_the_ink_of_one() {
        // one strand of 3 rows at y 10..=12 from x 5 to 80, and from x 40 on a second one right
        // below it (rows 13..=15): one band of 6 rows there
        let mut m = Mat::new_rows_cols_with_default(30, 90, core::CV_8U, Scalar::all(0.0)).unwrap();
        imgproc_rect(&mut m, 5, 10, 80, 12);
        imgproc_rect(&mut m, 40, 13, 80, 15);
        let mut weight = Mat::default();
        m.convert_to(&mut weight, core::CV_32F, 100.0 / 255.0, 0.0).unwrap();
        let (skel, _) = skeletonize(&m).unwrap();
        let ink = StrandInk::of(&weight, &skel).unwrap();
        let mean = |xs: std::ops::Range<i32>| {
            let v: Vec<f64> = skel.iter().filter(|p| xs.contains(&p.0)).map(|p| ink.at(p.0, p.1)).collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        let (one, two) = (mean(12..32), mean(50..72));
        assert!((one - 300.0).abs() < 40.0, "one strand: {one}");
        assert!(two / one > 1.8, "two strands {two} against one {one}");
    }

    fn imgproc_rect(m: &mut Mat, x0: i32, y0: i32, x1: i32, y1: i32) {
        opencv::imgproc::rectangle_points(m, Point::new(x0, y0), Point::new(x1, y1), Scalar::all(255.0), -1, opencv::imgproc::LINE_8, 0).unwrap();
    }
}
