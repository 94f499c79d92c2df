//! Tissue reconstruction (docs/method.md §2: the paper's tissue point cloud Q and normal n):
//! SGBM disparity on the rectified pair (optionally at reduced resolution) → point cloud;
//! pixels on the (dilated) thread mask are dropped, then points within radius r of the
//! thread samples (kiddo nearest neighbour); the cloud is downsampled on a regular pixel grid;
//! per-point normals are the smallest-eigenvalue eigenvectors of the covariance of the k
//! nearest neighbours, oriented consistently towards the camera (n·(−p) > 0, so n_i·n_j ≥ 0
//! for a surface seen from one side); the tissue normal n is their normalised mean.

use std::time::Instant;

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use opencv::core::{self, Mat, Point, Scalar, Size};
use opencv::imgproc;
use opencv::prelude::*;

use reel_geometry::TissueSurface;

use super::calibration::RectifiedCamera;
use super::error::{CvContext, PerceptionError};
use super::thread_estimate::ThreadEstimate;

/// Parameters of the tissue reconstruction.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TissueConfig {
    /// Disparity search range in full-resolution pixels (SGBM).
    pub min_disparity: i32,
    pub num_disparities: i32,
    /// SGBM block size (odd).
    pub block_size: i32,
    /// Match at 1/downscale resolution (1 = full).
    pub downscale: i32,
    /// Thread-mask dilation before dropping pixels (full-resolution pixels).
    pub mask_dilation_px: i32,
    /// Points closer than this to the thread are dropped, as a multiple of the pixel size at
    /// the thread's depth (r = thread_radius_px · z / f), so it is unit-free.
    pub thread_radius_px: f64,
    /// At most this many points are kept (regular grid downsampling).
    pub max_points: usize,
    /// Neighbours for each normal.
    pub normal_neighbours: usize,
}

impl Default for TissueConfig {
    fn default() -> Self {
        Self { min_disparity: 0, num_disparities: 64, block_size: 5, downscale: 2, mask_dilation_px: 4, thread_radius_px: 8.0, max_points: 4000, normal_neighbours: 100 }
    }
}

/// Times of the tissue stages, milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct TissueTimes {
    pub rectify_ms: f64,
    pub sgbm_ms: f64,
    pub cloud_ms: f64,
    pub normals_ms: f64,
}

impl TissueTimes {
    pub fn total_ms(&self) -> f64 {
        self.rectify_ms + self.sgbm_ms + self.cloud_ms + self.normals_ms
    }
}

/// The tissue estimate: the filtered, downsampled cloud Q with per-point normals and the mean
/// normal n as the shared [`TissueSurface`] (metres, left camera frame; in the calibration's
/// unit when that unit is not known), and the stage times.
#[derive(Debug, Clone)]
pub struct TissueEstimate {
    /// Shared with whoever needs the tissue (grasp selection, the safety filter): built once.
    pub surface: std::sync::Arc<TissueSurface>,
    pub times: TissueTimes,
}

fn grey(m: &Mat, ds: i32) -> Result<Mat, PerceptionError> {
    let mut g = Mat::default();
    if m.channels() == 3 {
        imgproc::cvt_color_def(m, &mut g, imgproc::COLOR_BGR2GRAY).stage("tissue grey")?;
    } else {
        g = m.clone();
    }
    if ds > 1 {
        let mut s = Mat::default();
        imgproc::resize(&g, &mut s, Size::new(g.cols() / ds, g.rows() / ds), 0.0, 0.0, imgproc::INTER_AREA).stage("tissue downscale")?;
        g = s;
    }
    Ok(g)
}

/// Tissue from a rectified pair; `unit_to_m` scales the camera's unit to metres for the surface.
pub fn reconstruct(left: &Mat, right: &Mat, cam: &RectifiedCamera, unit_to_m: f64, thread: Option<&ThreadEstimate>, cfg: &TissueConfig) -> Result<TissueEstimate, PerceptionError> {
    let ds = cfg.downscale.max(1);
    if cfg.num_disparities < 16 || cfg.block_size < 1 || cfg.block_size % 2 == 0 {
        return Err(PerceptionError::Config { field: "tissue", reason: "num_disparities ≥ 16 and an odd block_size are needed".into() });
    }
    let mut times = TissueTimes::default();
    let t = Instant::now();
    let gl = grey(left, ds)?;
    let gr = grey(right, ds)?;
    let min_d = cfg.min_disparity / ds;
    let num_d = (((cfg.num_disparities + ds - 1) / ds + 15) / 16 * 16).max(16);
    let b = cfg.block_size;
    let mut sgbm = opencv::calib3d::StereoSGBM::create(min_d, num_d, b, 8 * b * b, 32 * b * b, 1, 31, 10, 100, 1, opencv::calib3d::StereoSGBM_MODE_SGBM).stage("SGBM create")?;
    let mut disp = Mat::default();
    sgbm.compute(&gl, &gr, &mut disp).stage("SGBM")?;
    times.sgbm_ms = t.elapsed().as_secs_f64() * 1e3;

    let t = Instant::now();
    // thread mask (full resolution, dilated)
    let mask = match thread {
        Some(th) if !th.left_mask.empty() => {
            let k = 2 * cfg.mask_dilation_px.max(0) + 1;
            let kernel = imgproc::get_structuring_element(imgproc::MORPH_ELLIPSE, Size::new(k, k), Point::new(-1, -1)).stage("kernel")?;
            let mut d = Mat::default();
            imgproc::dilate(&th.left_mask, &mut d, &kernel, Point::new(-1, -1), 1, core::BORDER_CONSTANT, Scalar::all(0.0)).stage("dilate")?;
            Some(d)
        }
        _ => None,
    };
    let (h, w) = (disp.rows(), disp.cols());
    let valid = (0..h).map(|y| disp.at_row::<i16>(y).map(|r| r.iter().filter(|&&d| d > (min_d * 16) as i16).count())).sum::<Result<usize, _>>().stage("tissue cloud")?;
    let stride = (((valid as f64) / cfg.max_points.max(1) as f64).sqrt().ceil() as i32).max(1);
    let thread_tree = thread.and_then(|th| {
        let pts: Vec<[f64; 3]> = th.samples.iter().map(|s| [s.position.x, s.position.y, s.position.z]).collect();
        let z = th.samples.iter().map(|s| s.position.z).sum::<f64>() / th.samples.len().max(1) as f64;
        kiddo::ImmutableKdTree::<f64, 3>::new_from_slice(&pts).ok().map(|t| (t, cfg.thread_radius_px * z / cam.fx))
    });
    let mut points = Vec::new();
    for y in (0..h).step_by(stride as usize) {
        let row = disp.at_row::<i16>(y).stage("tissue cloud")?;
        for x in (0..w).step_by(stride as usize) {
            let d16 = row[x as usize];
            if d16 <= (min_d * 16) as i16 {
                continue;
            }
            let u = (x * ds) as f64 + 0.5 * (ds - 1) as f64;
            let v = (y * ds) as f64 + 0.5 * (ds - 1) as f64;
            if let Some(m) = &mask
                && *m.at_2d::<u8>((v.round() as i32).min(m.rows() - 1), (u.round() as i32).min(m.cols() - 1)).stage("tissue mask")? != 0
            {
                continue;
            }
            let d = d16 as f64 / 16.0 * ds as f64;
            let z = cam.depth_from_disparity(d);
            if !(z.is_finite() && z > 0.0) {
                continue;
            }
            let p = cam.back_project(u, v, z);
            if let Some((tree, r)) = &thread_tree {
                let nn = tree.query(&[p.x, p.y, p.z]).nearest_one::<kiddo::SquaredEuclidean<f64>>().execute();
                if nn.distance < r * r {
                    continue;
                }
            }
            points.push(p);
        }
    }
    times.cloud_ms = t.elapsed().as_secs_f64() * 1e3;
    if points.len() < cfg.normal_neighbours.max(3) + 1 {
        return Err(PerceptionError::Tissue { reason: format!("only {} valid tissue points", points.len()) });
    }
    let t = Instant::now();
    let (normals, tensor) = point_normals_with_tensor(&points, cfg.normal_neighbours.max(3))?;
    // the average normal: the smallest-eigenvalue direction of the summed neighbourhood
    // covariances (the average structure tensor), oriented like the per-point normals; a plain
    // mean of unit normals is biased towards the optical axis by stereo depth noise
    let eig = SymmetricEigen::new(tensor);
    let imin = (0..3).min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b])).unwrap_or(0);
    let mut normal: Vector3<f64> = eig.eigenvectors.column(imin).into_owned();
    let sum: Vector3<f64> = normals.iter().sum();
    if normal.dot(&sum) < 0.0 {
        normal = -normal;
    }
    let normal = normal.try_normalize(1e-12).ok_or_else(|| PerceptionError::Tissue { reason: "degenerate normals".into() })?;
    times.normals_ms = t.elapsed().as_secs_f64() * 1e3;
    let surface = TissueSurface::scaled(&points, normals, normal, unit_to_m).map_err(|e| PerceptionError::Tissue { reason: e.to_string() })?;
    Ok(TissueEstimate { surface: std::sync::Arc::new(surface), times })
}

/// PCA normals of the k nearest neighbours, oriented towards the camera at the origin.
pub fn point_normals(points: &[Vector3<f64>], k: usize) -> Result<Vec<Vector3<f64>>, PerceptionError> {
    point_normals_with_tensor(points, k).map(|x| x.0)
}

/// PCA normals and the sum of the normalised neighbourhood covariances.
fn point_normals_with_tensor(points: &[Vector3<f64>], k: usize) -> Result<(Vec<Vector3<f64>>, Matrix3<f64>), PerceptionError> {
    let mut tensor = Matrix3::zeros();
    let pts: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
    let tree: kiddo::ImmutableKdTree<f64, 3> = kiddo::ImmutableKdTree::new_from_slice(&pts).map_err(|e| PerceptionError::Tissue { reason: format!("kd-tree: {e:?}") })?;
    let k = std::num::NonZeroUsize::new(k.min(points.len())).ok_or_else(|| PerceptionError::Tissue { reason: "no points".into() })?;
    let mut out = Vec::with_capacity(points.len());
    for p in points {
        let nn = tree.query(&[p.x, p.y, p.z]).nearest_n::<kiddo::SquaredEuclidean<f64>>(k).execute();
        let idx: Vec<usize> = nn.iter().map(|n| n.item as usize).collect();
        let mean: Vector3<f64> = idx.iter().map(|&i| points[i]).sum::<Vector3<f64>>() / idx.len() as f64;
        let mut cov = Matrix3::zeros();
        for &i in &idx {
            let d = points[i] - mean;
            cov += d * d.transpose();
        }
        let tr = cov.trace();
        if tr > 0.0 {
            tensor += cov / tr;
        }
        let eig = SymmetricEigen::new(cov);
        let (mut imin, mut vmin) = (0, f64::INFINITY);
        for (i, &v) in eig.eigenvalues.iter().enumerate() {
            if v < vmin {
                vmin = v;
                imin = i;
            }
        }
        let mut n: Vector3<f64> = eig.eigenvectors.column(imin).into_owned();
        if n.dot(p) > 0.0 {
            n = -n;
        }
        out.push(n);
    }
    Ok((out, tensor))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic value noise on the plane (bilinear between hashed grid values).
    fn texture(a: f64, b: f64) -> f64 {
        let cell = 0.0008;
        let (x, y) = (a / cell, b / cell);
        let (x0, y0) = (x.floor(), y.floor());
        let h = |i: f64, j: f64| -> f64 {
            let mut v = (i as i64).wrapping_mul(73_856_093) ^ (j as i64).wrapping_mul(19_349_663);
            v = v.wrapping_mul(0x5DEECE66D).wrapping_add(11);
            ((v >> 16) & 0xff) as f64
        };
        let (fx, fy) = (x - x0, y - y0);
        let top = h(x0, y0) * (1.0 - fx) + h(x0 + 1.0, y0) * fx;
        let bot = h(x0, y0 + 1.0) * (1.0 - fx) + h(x0 + 1.0, y0 + 1.0) * fx;
        top * (1.0 - fy) + bot * fy
    }

    fn render(cam: &RectifiedCamera, n: &Vector3<f64>, p0: &Vector3<f64>, centre: Vector3<f64>) -> Mat {
        let e1 = n.cross(&Vector3::x()).normalize();
        let e2 = n.cross(&e1);
        let mut img = Mat::new_rows_cols_with_default(cam.height, cam.width, core::CV_8UC3, Scalar::all(0.0)).unwrap();
        for v in 0..cam.height {
            for u in 0..cam.width {
                let dir = Vector3::new((u as f64 - cam.cx) / cam.fx, (v as f64 - cam.cy) / cam.fy, 1.0);
                let t = n.dot(&(p0 - centre)) / n.dot(&dir);
                let x = centre + dir * t;
                let g = texture(e1.dot(&x), e2.dot(&x)).clamp(0.0, 255.0) as u8;
                *img.at_2d_mut::<core::Vec3b>(v, u).unwrap() = core::Vec3b::from([g, g, g]);
            }
        }
        img
    }

    #[test]
    fn normal_of_a_tilted_plane() {
        // metres: f = 800 px, baseline 5 mm, a plane 10 cm away tilted 30° about x
        let cam = RectifiedCamera { fx: 800.0, fy: 800.0, cx: 320.0, cy: 240.0, cx_right: 320.0, baseline: 0.005, width: 640, height: 480 };
        let tilt = 30f64.to_radians();
        let n_true = Vector3::new(0.0, -tilt.sin(), -tilt.cos()); // towards the camera
        let p0 = Vector3::new(0.0, 0.0, 0.1);
        let left = render(&cam, &n_true, &p0, Vector3::zeros());
        let right = render(&cam, &n_true, &p0, Vector3::new(cam.baseline, 0.0, 0.0));
        let cfg = TissueConfig { min_disparity: 16, num_disparities: 48, ..Default::default() };
        let est = reconstruct(&left, &right, &cam, 1.0, None, &cfg).unwrap().surface;
        assert!(est.points().len() > 1000, "{}", est.points().len());
        assert!(est.points().len() <= cfg.max_points * 2);
        let angle = est.normal().dot(&n_true).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(angle < 3.0, "normal {:?} is {angle}° off", est.normal());
        // every point normal faces the camera, so they agree pairwise in sign
        assert!(est.normals().iter().all(|n| n.dot(&est.normal()) > 0.0));
        // points lie on the plane (median distance below 1 mm, 0.4 px of disparity here)
        let mut d: Vec<f64> = est.points().iter().map(|p| n_true.dot(&(p - p0)).abs()).collect();
        d.sort_by(f64::total_cmp);
        assert!(d[d.len() / 2] < 1e-3, "median plane distance {}", d[d.len() / 2]);
    }
}
