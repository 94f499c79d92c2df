//! Thread masks drawn from polylines, for the tests of the ordering and of the stages that
//! run on its path.

use opencv::core::{self, Mat, Point, Scalar};

/// A polyline drawn as a thread mask `thickness` pixels wide (CV_8U, 255 on the thread).
pub(crate) fn mask_of(pts: &[(f64, f64)], w: i32, h: i32, thickness: i32) -> Mat {
    let mut m = Mat::new_rows_cols_with_default(h, w, core::CV_8U, Scalar::all(0.0)).unwrap();
    for s in pts.windows(2) {
        let p = |q: (f64, f64)| Point::new(q.0.round() as i32, q.1.round() as i32);
        opencv::imgproc::line(&mut m, p(s[0]), p(s[1]), Scalar::all(255.0), thickness, opencv::imgproc::LINE_8, 0).unwrap();
    }
    m
}
