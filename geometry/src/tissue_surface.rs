//! The tissue surface every room shares: what perception saw of the tissue, in metres in the
//! left camera frame, with the neighbour search built once.
//!
//! Perception builds it (docs/method.md §2: the filtered cloud Q, per-point normals, the mean
//! normal n); grasp selection asks for the nearest tissue point of each thread sample
//! (d(p_i, Q) and q*_i of §3), the safety filter for the height of every goal above the
//! tissue. The normal points out of the tissue, towards the camera.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::{Unit, Vector3};

/// Why a surface could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TissueSurfaceError {
    #[error("a tissue surface needs at least one point")]
    NoPoints,
    #[error("tissue point {index} is not finite: {point:?}")]
    NonFinite { index: usize, point: [f64; 3] },
    #[error("{normals} normals for {points} points")]
    NormalCount { points: usize, normals: usize },
    #[error("the tissue normal {normal:?} is zero or not finite")]
    BadNormal { normal: [f64; 3] },
}

/// Tissue points (camera frame, m), their normals, the mean normal, and a kd-tree over them.
#[derive(Clone)]
pub struct TissueSurface {
    points: Vec<Vector3<f64>>,
    normals: Vec<Vector3<f64>>,
    normal: Unit<Vector3<f64>>,
    /// Shared between clones (the tree itself cannot be cloned).
    tree: std::sync::Arc<ImmutableKdTree<f64, 3>>,
}

impl std::fmt::Debug for TissueSurface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TissueSurface").field("points", &self.points.len()).field("normal", &self.normal.into_inner()).finish()
    }
}

/// How many of the nearest tissue points a clearance is the median over.
pub const CLEARANCE_NEIGHBOURS: usize = 12;

/// The nearest tissue point of a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearestTissue {
    /// Index into [`TissueSurface::points`].
    pub index: usize,
    pub point_m: Vector3<f64>,
    /// Euclidean distance from the query (m).
    pub distance_m: f64,
}

impl TissueSurface {
    /// A surface from points (m), per-point normals (empty, or one per point) and the mean normal.
    pub fn new(points: Vec<Vector3<f64>>, normals: Vec<Vector3<f64>>, normal: Vector3<f64>) -> Result<Self, TissueSurfaceError> {
        if points.is_empty() {
            return Err(TissueSurfaceError::NoPoints);
        }
        if let Some((index, p)) = points.iter().enumerate().find(|(_, p)| !p.iter().all(|v| v.is_finite())) {
            return Err(TissueSurfaceError::NonFinite { index, point: [p.x, p.y, p.z] });
        }
        if !normals.is_empty() && normals.len() != points.len() {
            return Err(TissueSurfaceError::NormalCount { points: points.len(), normals: normals.len() });
        }
        let bad = TissueSurfaceError::BadNormal { normal: [normal.x, normal.y, normal.z] };
        if !normal.iter().all(|v| v.is_finite()) {
            return Err(bad);
        }
        let normal = Unit::try_new(normal, 1e-12).ok_or(bad)?;
        let pts: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
        let tree = std::sync::Arc::new(ImmutableKdTree::new_from_slice(&pts).map_err(|_| TissueSurfaceError::NoPoints)?);
        Ok(TissueSurface { points, normals, normal, tree })
    }

    /// A surface in other units scaled to metres (`unit_to_m` = 1e-3 for millimetres).
    pub fn scaled(points: &[Vector3<f64>], normals: Vec<Vector3<f64>>, normal: Vector3<f64>, unit_to_m: f64) -> Result<Self, TissueSurfaceError> {
        Self::new(points.iter().map(|p| p * unit_to_m).collect(), normals, normal)
    }

    /// The points (camera frame, m).
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points
    }

    /// Per-point normals (unit, towards the camera; empty when not estimated).
    pub fn normals(&self) -> &[Vector3<f64>] {
        &self.normals
    }

    /// The mean normal (unit, out of the tissue, towards the camera).
    pub fn normal(&self) -> Vector3<f64> {
        self.normal.into_inner()
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no points (never true for a built surface).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The tissue point nearest `p` (m).
    pub fn nearest(&self, p: &Vector3<f64>) -> NearestTissue {
        let nn = self.tree.query(&[p.x, p.y, p.z]).nearest_one::<SquaredEuclidean<f64>>().execute();
        let index = nn.item as usize;
        NearestTissue { index, point_m: self.points[index], distance_m: nn.distance.sqrt() }
    }

    /// Height of `p` above the tissue along the mean normal (m; negative below the surface):
    /// the median of its heights above the [`CLEARANCE_NEIGHBOURS`] nearest tissue points, so
    /// that one stray stereo point does not decide it (measured from the single nearest point,
    /// the safety filter refused 15 of 200 simulated pickups on such points; the median leaves
    /// 1, with as many pickups and pinch-free trials: docs/trials.md).
    pub fn clearance(&self, p: &Vector3<f64>) -> f64 {
        let k = std::num::NonZeroUsize::new(CLEARANCE_NEIGHBOURS.min(self.points.len())).expect("a built surface has points");
        let mut h: Vec<f64> = self.tree.query(&[p.x, p.y, p.z]).nearest_n::<SquaredEuclidean<f64>>(k).execute().iter().map(|n| (p - self.points[n.item as usize]).dot(&self.normal)).collect();
        h.sort_by(f64::total_cmp);
        let m = h.len();
        if m % 2 == 1 { h[m / 2] } else { 0.5 * (h[m / 2 - 1] + h[m / 2]) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(z: f64) -> TissueSurface {
        let pts: Vec<Vector3<f64>> = (0..21).flat_map(|i| (0..21).map(move |j| Vector3::new(-0.01 + 0.001 * i as f64, -0.01 + 0.001 * j as f64, z))).collect();
        TissueSurface::new(pts, vec![], Vector3::new(0.0, 0.0, -2.0)).unwrap()
    }

    #[test]
    fn nearest_and_clearance() {
        let s = plane(0.1);
        let q = Vector3::new(0.0021, 0.0, 0.095);
        let nn = s.nearest(&q);
        assert!((nn.point_m - Vector3::new(0.002, 0.0, 0.1)).norm() < 1e-12);
        assert!((nn.distance_m - (0.0001f64.powi(2) + 0.005f64.powi(2)).sqrt()).abs() < 1e-12);
        assert!((s.clearance(&q) - 0.005).abs() < 1e-12, "normal is unit, towards the camera");
        assert!(s.clearance(&Vector3::new(0.0, 0.0, 0.102)) < 0.0, "behind the surface");
        assert_eq!(s.normal(), Vector3::new(0.0, 0.0, -1.0));
    }

    #[test]
    fn a_stray_point_does_not_move_the_clearance() {
        // a 1 mm grid at z = 0.1 (the camera looks along +z) with one stray point 3 mm towards
        // the camera right under the query: the nearest point alone would read 2 mm, the
        // median of the neighbours reads the surface's 5 mm
        let mut pts = plane(0.1).points().to_vec();
        pts.push(Vector3::new(0.0, 0.0, 0.097));
        let s = TissueSurface::new(pts, vec![], Vector3::new(0.0, 0.0, -1.0)).unwrap();
        let q = Vector3::new(0.0, 0.0, 0.095);
        assert!((s.nearest(&q).point_m.z - 0.097).abs() < 1e-12);
        assert!((s.clearance(&q) - 0.005).abs() < 1e-12, "{}", s.clearance(&q));
        // and a surface with fewer points than the neighbourhood still answers
        let few = TissueSurface::new(vec![Vector3::new(0.0, 0.0, 0.1), Vector3::new(0.001, 0.0, 0.1)], vec![], Vector3::new(0.0, 0.0, -1.0)).unwrap();
        assert!((few.clearance(&q) - 0.005).abs() < 1e-12);
    }

    #[test]
    fn bad_input_table() {
        let p = vec![Vector3::new(0.0, 0.0, 0.1)];
        let n = Vector3::new(0.0, 0.0, -1.0);
        assert_eq!(TissueSurface::new(vec![], vec![], n).unwrap_err(), TissueSurfaceError::NoPoints);
        assert!(matches!(TissueSurface::new(vec![Vector3::new(f64::NAN, 0.0, 0.0)], vec![], n), Err(TissueSurfaceError::NonFinite { index: 0, .. })));
        assert!(matches!(TissueSurface::new(p.clone(), vec![n, n], n), Err(TissueSurfaceError::NormalCount { points: 1, normals: 2 })));
        assert!(matches!(TissueSurface::new(p.clone(), vec![], Vector3::zeros()), Err(TissueSurfaceError::BadNormal { .. })));
        assert!(matches!(TissueSurface::new(p, vec![], Vector3::new(f64::INFINITY, 0.0, 0.0)), Err(TissueSurfaceError::BadNormal { .. })));
    }

    #[test]
    fn scaled_from_millimetres() {
        let s = TissueSurface::scaled(&[Vector3::new(0.0, 0.0, 100.0)], vec![], Vector3::new(0.0, 0.0, -1.0), 1e-3).unwrap();
        assert!((s.points()[0].z - 0.1).abs() < 1e-15);
    }
}
