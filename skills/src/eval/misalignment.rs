//! A residual vertical misalignment of a stereo pair, injected into rectified renders so that
//! what real pairs suffer from is tested where ground truth exists (docs/perception.md, The real
//! pairs are not quite rectified): the right view shows the scene δ(u, v) pixels higher than
//! the left view's rows, δ varying smoothly over the image.
//!
//! δ(u, v) = offset + grad_u·x + grad_v·y + quad_u·(x² − ⅓), with x = (u − W/2)/(W/2) and
//! y = (v − H/2)/(H/2) in [−1, 1]: a shift, a roll-like and a scale-like gradient, and a bend
//! that no affine model follows exactly. δ = v_left − v_right, the sign perception reports
//! (`ThreadEstimate::vertical_offset_px`).

use opencv::core::{self, Mat, Scalar};
use opencv::prelude::*;

use reel_perception::error::{CvContext, PerceptionError};

/// The field's coefficients (pixels).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Misalignment {
    pub offset_px: f64,
    pub grad_u_px: f64,
    pub grad_v_px: f64,
    pub quad_u_px: f64,
}

impl Misalignment {
    /// δ at pixel (u, v) of a `w`×`h` image.
    pub fn at(&self, u: f64, v: f64, w: i32, h: i32) -> f64 {
        let x = (u - 0.5 * w as f64) / (0.5 * w as f64);
        let y = (v - 0.5 * h as f64) / (0.5 * h as f64);
        self.offset_px + self.grad_u_px * x + self.grad_v_px * y + self.quad_u_px * (x * x - 1.0 / 3.0)
    }

    /// The largest |δ| over a `w`×`h` image (at its corners or along its middle row).
    pub fn max_abs(&self, w: i32, h: i32) -> f64 {
        let (wf, hf) = (w as f64, h as f64);
        [(0.0, 0.0), (wf, 0.0), (0.0, hf), (wf, hf), (0.5 * wf, 0.0), (0.5 * wf, hf)].iter().map(|&(u, v)| self.at(u, v, w, h).abs()).fold(0.0, f64::max)
    }

    pub fn is_zero(&self) -> bool {
        *self == Self::default()
    }

    /// Parse "offset,grad_u,grad_v[,quad_u]" (pixels), naming `what` (a flag) on error.
    pub fn parse(text: &str, what: &str) -> Result<Self, String> {
        let vals: Vec<f64> = text
            .split(',')
            .map(|s| s.trim().parse::<f64>().map_err(|_| format!("{what}: `{}` is not a number (expected offset,grad_u,grad_v[,quad_u] in pixels, got `{text}`)", s.trim())))
            .collect::<Result<_, _>>()?;
        if !(3..=4).contains(&vals.len()) {
            return Err(format!("{what}: expected 3 or 4 comma-separated numbers (offset,grad_u,grad_v[,quad_u] in pixels), got {} in `{text}`", vals.len()));
        }
        if let Some(bad) = vals.iter().find(|v| !v.is_finite() || v.abs() > 10.0) {
            return Err(format!("{what}: {bad} px is not a residual misalignment (|value| ≤ 10 px) in `{text}`"));
        }
        Ok(Self { offset_px: vals[0], grad_u_px: vals[1], grad_v_px: vals[2], quad_u_px: vals.get(3).copied().unwrap_or(0.0) })
    }

    /// The right image as a camera with this misalignment would take it: what the rectified
    /// image shows at row v + δ appears at row v (`remap`, linear interpolation, the border
    /// repeated).
    pub fn apply(&self, right: &Mat) -> Result<Mat, PerceptionError> {
        if self.is_zero() {
            return right.try_clone().stage("misalignment");
        }
        let (w, h) = (right.cols(), right.rows());
        let mut map_x = Mat::new_rows_cols_with_default(h, w, core::CV_32F, Scalar::all(0.0)).stage("misalignment")?;
        let mut map_y = Mat::new_rows_cols_with_default(h, w, core::CV_32F, Scalar::all(0.0)).stage("misalignment")?;
        for y in 0..h {
            let mx = map_x.at_row_mut::<f32>(y).stage("misalignment")?;
            for (x, m) in mx.iter_mut().enumerate() {
                *m = x as f32;
            }
            let my = map_y.at_row_mut::<f32>(y).stage("misalignment")?;
            for (x, m) in my.iter_mut().enumerate() {
                *m = (y as f64 + self.at(x as f64, y as f64, w, h)) as f32;
            }
        }
        let mut out = Mat::default();
        opencv::imgproc::remap(right, &mut out, &map_x, &map_y, opencv::imgproc::INTER_LINEAR, core::BORDER_REPLICATE, Scalar::default()).stage("misalignment")?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_field_and_its_flag() {
        let m = Misalignment::parse("0.5, 1, -0.5", "--misalign").unwrap();
        assert_eq!(m.at(320.0, 240.0, 640, 480), 0.5);
        assert_eq!(m.at(640.0, 240.0, 640, 480), 1.5);
        assert_eq!(m.max_abs(640, 480), 2.0);
        let e = Misalignment::parse("0.5,x,1", "--misalign").unwrap_err();
        assert!(e.contains("--misalign") && e.contains("`x`"), "{e}");
        assert!(Misalignment::parse("1,2", "--misalign").unwrap_err().contains("3 or 4"));
        assert!(Misalignment::parse("1,2,40", "--misalign").unwrap_err().contains("40"));
    }

    #[test]
    fn a_row_moves_up_by_the_offset() {
        // a dark row 20 in the rectified image: with δ = 1 everywhere it appears on row 19
        let mut img = Mat::new_rows_cols_with_default(40, 30, core::CV_8U, Scalar::all(200.0)).unwrap();
        for x in 0..30 {
            *img.at_2d_mut::<u8>(20, x).unwrap() = 0;
        }
        let out = Misalignment { offset_px: 1.0, ..Default::default() }.apply(&img).unwrap();
        assert_eq!(*out.at_2d::<u8>(19, 10).unwrap(), 0);
        assert_eq!(*out.at_2d::<u8>(20, 10).unwrap(), 200);
    }
}
