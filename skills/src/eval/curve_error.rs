//! The curve error between a reconstructed thread and its ground truth, the metric the paper
//! reports (docs/method.md §8; how it is computed: docs/perception.md, Evaluation): points
//! taken on each curve are measured to the closest point of the other curve, searched over the
//! whole of it; mean = the average of the two directions' mean distances, max = the larger of
//! the two directions' maxima. One implementation for the harnesses: the dataset eval takes
//! its points on splines as the published evaluation does ([`spline_curve_error`]), the
//! simulator eval on polylines ([`polyline_curve_error`]), the stress suite on dense point
//! sets whose truth comes in pieces (the parts both views see; [`dense_curve_error`]).

use nalgebra::Vector3;

use reel_geometry::spline::{BSpline, point_polyline_distance};

/// One curve as the metric sees it: the points measured from it to the other curve, and the
/// polyline the other curve's points are measured to.
#[derive(Debug, Clone, Copy)]
pub struct SampledCurve<'a> {
    pub points: &'a [Vector3<f64>],
    pub polyline: &'a [Vector3<f64>],
}

/// (mean, max) curve error between two sampled curves.
pub fn curve_error(fit: SampledCurve<'_>, truth: SampledCurve<'_>) -> (f64, f64) {
    let a: Vec<f64> = fit.points.iter().map(|p| point_polyline_distance(p, truth.polyline)).collect();
    let b: Vec<f64> = truth.points.iter().map(|p| point_polyline_distance(p, fit.polyline)).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    (0.5 * (mean(&a) + mean(&b)), a.iter().chain(&b).copied().fold(0.0, f64::max))
}

/// Curve error between two splines as the published evaluation computes it
/// (ucsdarclab/thread-reconstruction, branch `legacy`, `src/fit_eval.py`, `curve_error`):
/// n = ⌊10 × ground-truth length⌋ points at uniform *parameter* steps over each curve's knot
/// range (both ends included), each to the closest point of the other curve (a dense polyline
/// of 4000 points at constant arc-length steps over the whole curve).
pub fn spline_curve_error(fit: &BSpline, truth: &BSpline) -> (f64, f64) {
    let n = ((10.0 * truth.length()).floor() as usize).max(2);
    let dense = |s: &BSpline| -> Vec<Vector3<f64>> { s.sample_constant_speed(4000).into_iter().map(|x| x.1).collect() };
    let points = |s: &BSpline| -> Vec<Vector3<f64>> { s.sample_uniform_param(n).into_iter().map(|x| x.1).collect() };
    let (df, dt) = (dense(fit), dense(truth));
    let (pf, pt) = (points(fit), points(truth));
    curve_error(SampledCurve { points: &pf, polyline: &df }, SampledCurve { points: &pt, polyline: &dt })
}

/// Curve error between two polylines, each point of one measured to the other polyline.
pub fn polyline_curve_error(fit: &[Vector3<f64>], truth: &[Vector3<f64>]) -> (f64, f64) {
    curve_error(SampledCurve { points: fit, polyline: fit }, SampledCurve { points: truth, polyline: truth })
}

/// Curve error between two dense point sets (points well under the error's scale apart, e.g.
/// half a pixel), each point to the nearest point of the other set: a curve in several
/// pieces needs no polyline, which would join them across their gaps. `None` when either set
/// is empty.
pub fn dense_curve_error(fit: &[Vector3<f64>], truth: &[Vector3<f64>]) -> Option<(f64, f64)> {
    if fit.is_empty() || truth.is_empty() {
        return None;
    }
    let tree = |pts: &[Vector3<f64>]| -> Option<kiddo::ImmutableKdTree<f64, 3>> {
        let v: Vec<[f64; 3]> = pts.iter().map(|p| [p.x, p.y, p.z]).collect();
        kiddo::ImmutableKdTree::new_from_slice(&v).ok()
    };
    let (tf, tt) = (tree(fit)?, tree(truth)?);
    let dist = |t: &kiddo::ImmutableKdTree<f64, 3>, p: &Vector3<f64>| t.query(&[p.x, p.y, p.z]).nearest_one::<kiddo::SquaredEuclidean<f64>>().execute().distance.sqrt();
    let a: Vec<f64> = fit.iter().map(|p| dist(&tt, p)).collect();
    let b: Vec<f64> = truth.iter().map(|p| dist(&tf, p)).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    Some((0.5 * (mean(&a) + mean(&b)), a.iter().chain(&b).copied().fold(0.0, f64::max)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_error_of_offset_splines() {
        let a = BSpline::clamped_cubic((0..5).map(|i| Vector3::new(i as f64, 0.0, 10.0)).collect()).unwrap();
        let b = BSpline::clamped_cubic((0..5).map(|i| Vector3::new(i as f64, 0.1, 10.0)).collect()).unwrap();
        let (mean, max) = spline_curve_error(&a, &b);
        assert!((mean - 0.1).abs() < 1e-6 && (max - 0.1).abs() < 1e-6, "{mean} {max}");
        let (m0, x0) = spline_curve_error(&a, &a);
        assert!(m0 < 1e-9 && x0 < 1e-9);
    }

    #[test]
    fn curve_error_of_parallel_polylines_is_their_offset() {
        let a: Vec<Vector3<f64>> = (0..=10).map(|i| Vector3::new(i as f64, 0.0, 1.0)).collect();
        let b: Vec<Vector3<f64>> = (0..=10).map(|i| Vector3::new(i as f64, 0.003, 1.0)).collect();
        let (mean, max) = polyline_curve_error(&a, &b);
        assert!((mean - 0.003).abs() < 1e-12 && (max - 0.003).abs() < 1e-12, "{mean} {max}");
    }

    #[test]
    fn dense_sets_agree_with_polylines_and_keep_pieces_apart() {
        let a: Vec<Vector3<f64>> = (0..=1000).map(|i| Vector3::new(i as f64 * 0.01, 0.0, 1.0)).collect();
        let b: Vec<Vector3<f64>> = (0..=1000).map(|i| Vector3::new(i as f64 * 0.01, 0.003, 1.0)).collect();
        let (mean, max) = dense_curve_error(&a, &b).unwrap();
        assert!((mean - 0.003).abs() < 1e-9 && (max - 0.003).abs() < 1e-9, "{mean} {max}");
        // a truth in two pieces with a gap: a fit point in the gap is far from both pieces
        let truth: Vec<Vector3<f64>> = a.iter().filter(|p| p.x < 3.0 || p.x > 7.0).copied().collect();
        let (_, max) = dense_curve_error(&a, &truth).unwrap();
        assert!((max - 2.0).abs() < 0.011, "{max}");
        assert!(dense_curve_error(&[], &truth).is_none());
    }

    #[test]
    fn the_two_directions_are_averaged_and_the_larger_maximum_kept() {
        // the fit covers half the truth: fit → truth is 0 everywhere, truth → fit is 0 on the
        // first half and grows to 1 on the other
        let truth: Vec<Vector3<f64>> = (0..=10).map(|i| Vector3::new(0.2 * i as f64, 0.0, 1.0)).collect();
        let fit: Vec<Vector3<f64>> = (0..=5).map(|i| Vector3::new(0.2 * i as f64, 0.0, 1.0)).collect();
        let (mean, max) = polyline_curve_error(&fit, &truth);
        let back = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 0.4, 0.6, 0.8, 1.0].iter().sum::<f64>() / 11.0;
        assert!((mean - 0.5 * back).abs() < 1e-12 && (max - 1.0).abs() < 1e-12, "{mean} {max}");
    }
}
