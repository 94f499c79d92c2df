//! What the stereo stages (docs/method.md §1, step 2) pass each other: the keypoints they
//! measure (a left-image point of the thread's centre line and its disparity), and the column
//! profiles of both images (the thread's height per column) they are measured against where
//! the rows say nothing.

use opencv::prelude::*;

use crate::error::{CvContext, PerceptionError};
use crate::segmentation::Segmentation;

/// A 2D keypoint on the left image thread centre line, with its disparity when measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keypoint2 {
    pub u: f64,
    pub v: f64,
    /// x_L − x_R (pixels), None where not measurable.
    pub disparity: Option<f64>,
    /// Standard deviation of the disparity (pixels).
    pub disparity_sigma: f64,
    /// Position along the ordered path (pixels).
    pub path_pos: f64,
    /// |sin| of the angle between the thread and the image rows.
    pub row_sine: f64,
    /// On a straight line the ordering drew across a join nobody saw
    /// ([`crate::ordering::OrderedPath::bridged`]): no thread there, no disparity.
    pub bridged: bool,
    /// The disparity is the tips' ([`super::tip_disparity`]): a shallow end whose tip, not its
    /// rows or its height profile, says where it is in the right view.
    pub tip: bool,
    /// The share of `disparity_sigma` (pixels) that is the views' vertical offset, carried
    /// into the disparity: σ_δ·cot θ ([`super::OffsetField`]); 0 where none was measured.
    pub offset_sigma_px: f64,
}

/// Weighted centroids of the vertical thread runs of every column of an image.
pub struct ColumnProfiles {
    cols: Vec<Vec<f64>>,
}

impl ColumnProfiles {
    /// Profiles from given centroids per column (tests).
    #[cfg(test)]
    pub(super) fn from_columns(cols: Vec<Vec<f64>>) -> Self {
        Self { cols }
    }

    /// The profiles of a segmented image.
    pub fn of(seg: &Segmentation) -> Result<Self, PerceptionError> {
        let (mask, weight) = (&seg.mask, &seg.weight);
        let (h, w) = (mask.rows(), mask.cols() as usize);
        let mut on = vec![false; w];
        let mut acc = vec![(0.0f64, 0.0f64); w]; // (Σw, Σw·y) of the open run
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); w];
        let mut prev_w: Vec<f32> = vec![0.0; w];
        for y in 0..=h {
            let (mrow, wrow): (Vec<u8>, Vec<f32>) = if y < h { (mask.at_row::<u8>(y).stage("match")?.to_vec(), weight.at_row::<f32>(y).stage("match")?.to_vec()) } else { (vec![0; w], vec![0.0; w]) };
            for x in 0..w {
                let m = mrow[x] != 0;
                if m && !on[x] {
                    // run starts: include the anti-aliased pixel above
                    on[x] = true;
                    acc[x] = (prev_w[x] as f64, prev_w[x] as f64 * (y as f64 - 1.0));
                }
                if on[x] {
                    let wt = wrow[x] as f64;
                    acc[x].0 += wt;
                    acc[x].1 += wt * y as f64;
                    if !m {
                        // this pixel (the one below the run) was included; close the run
                        on[x] = false;
                        if acc[x].0 > 0.0 {
                            cols[x].push(acc[x].1 / acc[x].0);
                        }
                    }
                }
            }
            prev_w = wrow;
        }
        Ok(Self { cols })
    }

    /// The profiles of the rows instead (the thread's x per row): those of the transposed
    /// segmentation, so `near(y, x, …)` is the run centroid of row y nearest x.
    pub fn rows_of(seg: &Segmentation) -> Result<Self, PerceptionError> {
        let (mut mask, mut weight) = (opencv::core::Mat::default(), opencv::core::Mat::default());
        opencv::core::transpose(&seg.mask, &mut mask).stage("match")?;
        opencv::core::transpose(&seg.weight, &mut weight).stage("match")?;
        Self::of(&Segmentation { mask, weight })
    }

    /// How many centroids column x has within `search` of `v`.
    pub(super) fn count_near(&self, x: i32, v: f64, search: f64) -> usize {
        usize::try_from(x).ok().and_then(|x| self.cols.get(x)).map_or(0, |c| c.iter().filter(|&&y| (y - v).abs() <= search).count())
    }

    /// The centroid of column x nearest to `v`, within `search`.
    pub(super) fn near(&self, x: i32, v: f64, search: f64) -> Option<f64> {
        let c = self.cols.get(usize::try_from(x).ok()?)?;
        c.iter().copied().filter(|&y| (y - v).abs() <= search).min_by(|a, b| (a - v).abs().total_cmp(&(b - v).abs()))
    }
}
