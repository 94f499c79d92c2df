//! Correcting the stereo match for the views' vertical offset field ([`super::OffsetField`];
//! docs/perception.md, The real pairs are not quite rectified): the right view's segmentation
//! moved onto the left's rows before matching, and what is left of the offset, its σ_δ,
//! carried into every keypoint's disparity.
//!
//! A row match or a height-profile match on a strand at angle θ to the rows is off by δ·cot θ
//! when the views are δ apart vertically (`offset.rs`), so an offset known to σ_δ leaves a
//! disparity error of σ_δ·cot θ: σ_d² += (σ_δ·cot θ)². The tips' disparities (`tips.rs`), read
//! off where a shallow end stops along its row, do not depend on the row and are left as they
//! are.

use opencv::core::{self, Mat, Scalar};
use opencv::prelude::*;

use super::keypoints::Keypoint2;
use super::offset_field::OffsetField;
use crate::error::{CvContext, PerceptionError};
use crate::segmentation::Segmentation;

/// Largest cot θ an offset's σ is multiplied by (a strand within 3° of the rows).
const MAX_COT: f64 = 20.0;
/// A remapped mask pixel is thread when at least this much of it (of 255) was.
const MASK_LEVEL: f64 = 64.0;

/// The right view's segmentation as a pair without the offset would show it: what the right
/// view shows at row v − δ appears at row v (δ taken at the left pixel (x + `disparity_px`, v),
/// `disparity_px` a typical disparity of the thread), by `remap` with linear interpolation.
pub fn shift_onto_left_rows(seg: &Segmentation, field: &OffsetField, disparity_px: f64) -> Result<Segmentation, PerceptionError> {
    let (w, h) = (seg.mask.cols(), seg.mask.rows());
    let mut map_x = Mat::new_rows_cols_with_default(h, w, core::CV_32F, Scalar::all(0.0)).stage("offset correction")?;
    let mut map_y = Mat::new_rows_cols_with_default(h, w, core::CV_32F, Scalar::all(0.0)).stage("offset correction")?;
    for y in 0..h {
        for (x, m) in map_x.at_row_mut::<f32>(y).stage("offset correction")?.iter_mut().enumerate() {
            *m = x as f32;
        }
        for (x, m) in map_y.at_row_mut::<f32>(y).stage("offset correction")?.iter_mut().enumerate() {
            *m = (y as f64 - field.at(x as f64 + disparity_px, y as f64)) as f32;
        }
    }
    let remap = |src: &Mat| -> Result<Mat, PerceptionError> {
        let mut out = Mat::default();
        opencv::imgproc::remap(src, &mut out, &map_x, &map_y, opencv::imgproc::INTER_LINEAR, core::BORDER_CONSTANT, Scalar::all(0.0)).stage("offset correction")?;
        Ok(out)
    };
    let weight = remap(&seg.weight)?;
    let soft = remap(&seg.mask)?;
    let mut mask = Mat::default();
    opencv::imgproc::threshold(&soft, &mut mask, MASK_LEVEL - 1.0, 255.0, opencv::imgproc::THRESH_BINARY).stage("offset correction")?;
    Ok(Segmentation { mask, weight })
}

/// σ_d² += (σ·cot θ)² for every measured keypoint but the tips, σ = `sigma_at(u, v)` (pixels):
/// the field's σ where it was corrected, and where it was not the offset itself as well.
pub fn carry_offset_sigma(kps: &mut [Keypoint2], sigma_at: impl Fn(f64, f64) -> f64) {
    for k in kps.iter_mut().filter(|k| k.disparity.is_some() && !k.tip) {
        let sine = k.row_sine.clamp(0.0, 1.0);
        let cot = ((1.0 - sine * sine).sqrt() / sine.max(1e-9)).min(MAX_COT);
        let s = sigma_at(k.u, k.v).abs() * cot;
        k.offset_sigma_px = s;
        k.disparity_sigma = k.disparity_sigma.hypot(s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_right_rows_move_onto_the_left_ones() {
        // a thread on row 20 of the right view; with δ = 1 (the right view's thread higher)
        // it belongs on the left's row 21
        let mut mask = Mat::new_rows_cols_with_default(40, 30, core::CV_8U, Scalar::all(0.0)).unwrap();
        let mut weight = Mat::new_rows_cols_with_default(40, 30, core::CV_32F, Scalar::all(0.0)).unwrap();
        for x in 0..30 {
            *mask.at_2d_mut::<u8>(20, x).unwrap() = 255;
            *weight.at_2d_mut::<f32>(20, x).unwrap() = 100.0;
        }
        let seg = Segmentation { mask, weight };
        let out = shift_onto_left_rows(&seg, &OffsetField::constant(1.0, 0.1), 5.0).unwrap();
        assert_eq!(*out.mask.at_2d::<u8>(21, 10).unwrap(), 255);
        assert_eq!(*out.mask.at_2d::<u8>(20, 10).unwrap(), 0);
        // half a pixel: the weight is split between the rows, its centroid at 20.5
        let out = shift_onto_left_rows(&seg, &OffsetField::constant(0.5, 0.1), 5.0).unwrap();
        let (a, b) = (*out.weight.at_2d::<f32>(20, 10).unwrap() as f64, *out.weight.at_2d::<f32>(21, 10).unwrap() as f64);
        assert!(((20.0 * a + 21.0 * b) / (a + b) - 20.5).abs() < 1e-3, "{a} {b}");
    }

    #[test]
    fn shallow_keypoints_take_the_offset_sigma_and_tips_do_not() {
        let k = |sine: f64, tip: bool| Keypoint2 { u: 0.0, v: 0.0, disparity: Some(10.0), disparity_sigma: 0.1, path_pos: 0.0, row_sine: sine, bridged: false, tip, offset_sigma_px: 0.0 };
        let mut kps = vec![k(1.0, false), k(0.6, false), k(0.2, true), k(0.0, false)];
        carry_offset_sigma(&mut kps, |_, _| 0.2);
        assert!((kps[0].disparity_sigma - 0.1).abs() < 1e-9, "along the columns: no change");
        let s = 0.2 * 0.8 / 0.6;
        assert!((kps[1].offset_sigma_px - s).abs() < 1e-9 && (kps[1].disparity_sigma - 0.1f64.hypot(s)).abs() < 1e-9);
        assert_eq!((kps[2].disparity_sigma, kps[2].offset_sigma_px), (0.1, 0.0), "a tip");
        assert!((kps[3].offset_sigma_px - 0.2 * MAX_COT).abs() < 1e-9, "along the rows: capped, finite");
    }
}
