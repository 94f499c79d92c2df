//! The truth's points matched to an estimate in the left image, for what the curve error does
//! not say: how much of the visible thread the estimate covers (a curve that leaves part of the
//! thread out can still lie on it), and its depth error where it covers it (the depth a grasp
//! is planned at; a vertical misalignment of the views shows here first).
//!
//! Each truth point (left camera frame) is matched to the estimate's point nearest to it in the
//! left image; the truth point is covered when that is within `cover_px`.

use nalgebra::Vector3;

use reel_perception::calibration::RectifiedCamera;

/// The truth's points matched to the estimate's (both dense, in the same camera frame).
#[derive(Debug, Clone, Default)]
pub struct TruthMatch {
    /// Per truth point: the image distance (px) to the nearest estimate point, and that point's
    /// depth minus the truth's.
    pub matches: Vec<(f64, f64)>,
    pub cover_px: f64,
}

impl TruthMatch {
    pub fn new(estimate: &[Vector3<f64>], truth: &[Vector3<f64>], cam: &RectifiedCamera, cover_px: f64) -> Self {
        let pts: Vec<[f64; 2]> = estimate.iter().map(|p| { let (u, v) = cam.project_left(p); [u, v] }).collect();
        let unmatched = || Self { matches: truth.iter().map(|_| (f64::INFINITY, f64::NAN)).collect(), cover_px };
        if pts.is_empty() {
            return unmatched();
        }
        let Ok(tree) = kiddo::ImmutableKdTree::<f64, 2>::new_from_slice(&pts) else { return unmatched() };
        let matches = truth
            .iter()
            .map(|t| {
                let (u, v) = cam.project_left(t);
                let nn = tree.query(&[u, v]).nearest_one::<kiddo::SquaredEuclidean<f64>>().execute();
                (nn.distance.sqrt(), estimate[nn.item as usize].z - t.z)
            })
            .collect();
        Self { matches, cover_px }
    }

    /// Share of the truth's points the estimate covers (0 for no points).
    pub fn coverage(&self) -> f64 {
        if self.matches.is_empty() {
            return 0.0;
        }
        self.matches.iter().filter(|m| m.0 <= self.cover_px).count() as f64 / self.matches.len() as f64
    }

    /// Mean and largest |depth error| over the covered truth points, `None` when none is.
    pub fn depth_error(&self) -> Option<(f64, f64)> {
        let e: Vec<f64> = self.matches.iter().filter(|m| m.0 <= self.cover_px).map(|m| m.1.abs()).collect();
        (!e.is_empty()).then(|| (e.iter().sum::<f64>() / e.len() as f64, e.iter().copied().fold(0.0, f64::max)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_and_depth_error_of_a_half_estimate() {
        let cam = RectifiedCamera { fx: 800.0, fy: 800.0, cx: 320.0, cy: 240.0, cx_right: 320.0, baseline: 5.0, width: 640, height: 480 };
        let truth: Vec<Vector3<f64>> = (0..=100).map(|i| cam.back_project(200.0 + i as f64, 240.0, 150.0)).collect();
        let est: Vec<Vector3<f64>> = (0..=50).map(|i| cam.back_project(200.0 + i as f64, 240.5, 152.0)).collect();
        let m = TruthMatch::new(&est, &truth, &cam, 3.0);
        assert!((m.coverage() - 53.0 / 101.0).abs() < 1e-9, "{}", m.coverage());
        let (mean, max) = m.depth_error().unwrap();
        assert!((mean - 2.0).abs() < 1e-9 && (max - 2.0).abs() < 1e-9);
    }
}
