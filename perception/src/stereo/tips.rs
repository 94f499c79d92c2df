//! Disparity at the thread's ends from the positions of its tips (docs/method.md §1, step 2,
//! the ends of shallow strands).
//!
//! Where a strand runs along the image rows up to its end, neither the rows (epipolar
//! ambiguity) nor the height profile (flat) say anything about its depth, and the depth near
//! the end would only be held from the last measurement. The tip itself is a point that both
//! views see: along the rows, the thread's extent ends at x_L in the left image and at x_R in
//! the right one, and d = x_L − x_R.
//!
//! Each tip is located to sub-pixel precision by area: the contrast summed over a column
//! cross-section c(x) is taken relative to the full cross-section c_ref a few pixels inside,
//! and tip = (first column − ½) + Σ c(x)/c_ref, counted outwards. This holds for a blunt or a
//! tapered end alike as long as both views see the same end. A tip is used only when the
//! strand is shallow at the end, the cross-section is one strand in both images (no other
//! run within the window), the tip is away from the image border, and the two
//! cross-sections carry similar contrast.

use opencv::core::Mat;
use opencv::prelude::*;

use crate::error::{CvContext, PerceptionError};
use crate::segmentation::Segmentation;

/// Rows above and below the end row summed into a cross-section.
const HALF_HEIGHT_PX: i32 = 3;
/// Columns inside the end (from the skeleton end, inwards) that give the reference
/// cross-section.
const REF_COLUMNS: std::ops::RangeInclusive<i32> = 3..=6;
/// Columns searched outwards for the tip.
const SEARCH_PX: i32 = 12;
/// A cross-section below this fraction of the reference ends the tip.
const END_FRACTION: f64 = 0.05;

/// Contrast of column x summed over rows y−h..=y+h, and whether the mask has more than one
/// run there (another strand in the window).
fn cross_section(mask: &Mat, weight: &Mat, x: i32, y: i32) -> Result<Option<f64>, PerceptionError> {
    let (h, w) = (mask.rows(), mask.cols());
    if x < 0 || x >= w || y - HALF_HEIGHT_PX < 0 || y + HALF_HEIGHT_PX >= h {
        return Ok(None);
    }
    let mut sum = 0.0;
    let mut runs = 0;
    let mut prev = false;
    for yy in y - HALF_HEIGHT_PX..=y + HALF_HEIGHT_PX {
        let on = *mask.at_2d::<u8>(yy, x).stage("tip")? != 0;
        if on && !prev {
            runs += 1;
        }
        prev = on;
        sum += *weight.at_2d::<f32>(yy, x).stage("tip")? as f64;
    }
    Ok((runs <= 1).then_some(sum))
}

/// Sub-pixel x of the tip of a strand that ends towards `dir` (±1) on row `y`, starting from
/// column `x_end` (at or just inside the end). Returns the tip and the reference contrast.
fn tip_x(mask: &Mat, weight: &Mat, x_end: i32, y: i32, dir: i32) -> Result<Option<(f64, f64)>, PerceptionError> {
    let mut refs = Vec::new();
    for k in REF_COLUMNS {
        match cross_section(mask, weight, x_end - dir * k, y)? {
            Some(c) => refs.push(c),
            None => return Ok(None),
        }
    }
    refs.sort_by(f64::total_cmp);
    let c_ref = refs[refs.len() / 2];
    if c_ref <= 0.0 {
        return Ok(None);
    }
    let first = x_end - dir * (*REF_COLUMNS.start() - 1);
    let mut area = 0.0;
    let mut ended = false;
    for k in 0..SEARCH_PX {
        let Some(c) = cross_section(mask, weight, first + dir * k, y)? else { return Ok(None) };
        let f = c / c_ref;
        if f < END_FRACTION {
            ended = true;
            break;
        }
        area += f.min(1.5);
    }
    if !ended {
        return Ok(None);
    }
    Ok(Some((first as f64 - 0.5 * dir as f64 + dir as f64 * area, c_ref)))
}

/// Disparity of a shallow end: the left skeleton end (x, y) with the thread leaving towards
/// `dir` (±1 along x), `guess` a disparity from the nearest measurements (the right tip is
/// looked for around x − guess, within ± `max_offset_px`). None when a condition of the module
/// doc fails.
pub fn tip_disparity(left: &Segmentation, right: &Segmentation, x: i32, y: i32, dir: i32, guess: f64, max_offset_px: f64) -> Result<Option<f64>, PerceptionError> {
    let w = left.mask.cols();
    let Some((tl, cl)) = tip_x(&left.mask, &left.weight, x, y, dir)? else { return Ok(None) };
    if tl < 3.0 || tl > (w - 4) as f64 {
        return Ok(None);
    }
    let xr = (x as f64 - guess).round() as i32;
    let Some((tr, cr)) = tip_x(&right.mask, &right.weight, xr, y, dir)? else { return Ok(None) };
    if tr < 3.0 || tr > (w - 4) as f64 || cr < 0.5 * cl || cr > 2.0 * cl {
        return Ok(None);
    }
    let d = tl - tr;
    Ok(((d - guess).abs() <= max_offset_px).then_some(d))
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{CV_8U, CV_32F, Scalar};

    /// A horizontal strand of rows 20..=22 from x0 to x1 (inclusive, partial coverage `frac`
    /// of the pixel x1 + 1).
    fn strand(x0: i32, x1: i32, frac: f32) -> Segmentation {
        let mut m = Mat::new_rows_cols_with_default(40, 80, CV_8U, Scalar::all(0.0)).unwrap();
        let mut w = Mat::new_rows_cols_with_default(40, 80, CV_32F, Scalar::all(0.0)).unwrap();
        for y in 20..=22 {
            for x in x0..=x1 {
                *m.at_2d_mut::<u8>(y, x).unwrap() = 255;
                *w.at_2d_mut::<f32>(y, x).unwrap() = 100.0;
            }
            *w.at_2d_mut::<f32>(y, x1 + 1).unwrap() = 100.0 * frac;
        }
        Segmentation { mask: m, weight: w }
    }

    #[test]
    fn tips_are_located_to_a_fraction_of_a_pixel() {
        let s = strand(10, 50, 0.4);
        let (t, _) = tip_x(&s.mask, &s.weight, 49, 21, 1).unwrap().unwrap();
        assert!((t - 50.9).abs() < 1e-9, "{t}");
    }

    #[test]
    fn the_disparity_of_a_shallow_end_is_the_tip_shift() {
        let left = strand(10, 50, 0.4);
        let mut right = strand(2, 42, 0.1);
        let d = tip_disparity(&left, &right, 49, 21, 1, 7.0, 3.0).unwrap().unwrap();
        assert!((d - 8.3).abs() < 1e-9, "{d}");
        // a second strand in the window: no tip
        *right.mask.at_2d_mut::<u8>(18, 40).unwrap() = 255;
        assert_eq!(tip_disparity(&left, &right, 49, 21, 1, 7.0, 3.0).unwrap(), None);
    }
}
