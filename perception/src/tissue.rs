//! Tissue reconstruction (docs/method.md §2: the paper's tissue point cloud Q and normal n):
//! SGBM disparity on the rectified pair (full resolution by default, optionally reduced) →
//! point cloud; pixels on the (dilated) thread mask are dropped, then points within radius r
//! of the thread samples (kiddo nearest neighbour); the cloud is downsampled on a regular pixel
//! grid; per-point normals are the smallest-eigenvalue eigenvectors of the covariance of the
//! points in a window of that grid about each (about k neighbours), oriented consistently
//! towards the camera (n·(−p) > 0, so n_i·n_j ≥ 0 for a surface seen from one side); the tissue
//! normal n is the smallest-eigenvalue direction of the windows' summed normalised covariances.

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
    /// Match at 1/downscale resolution (1 = full). Full resolution halves the error of the
    /// height above the tissue that grasp selection and the safety filter rely on (on the
    /// simulator's renders, its 5th–95th percentile ±2 mm at half resolution, ±1 mm at full;
    /// docs/perception.md, "Tissue: the height above it").
    pub downscale: i32,
    /// OpenCV's SGBM variant: `sgbm` (5 directions), `3way` (3 directions, about half the
    /// time at full resolution and as accurate here), `hh` (8 directions, full-image memory),
    /// `hh4` (4 directions).
    pub mode: SgbmMode,
    /// Thread-mask dilation before dropping pixels (full-resolution pixels).
    pub mask_dilation_px: i32,
    /// Points closer than this to the thread are dropped, as a multiple of the pixel size at
    /// the thread's depth (r = thread_radius_px · z / f), so it is unit-free.
    pub thread_radius_px: f64,
    /// At most this many points are kept (regular grid downsampling).
    pub max_points: usize,
    /// About how many neighbours each point's normal is fitted to: the square window of
    /// ⌈√k⌉ downsampling-grid cells about the point.
    pub normal_neighbours: usize,
}

impl Default for TissueConfig {
    fn default() -> Self {
        Self { min_disparity: 0, num_disparities: 64, block_size: 5, downscale: 1, mode: SgbmMode::ThreeWay, mask_dilation_px: 4, thread_radius_px: 8.0, max_points: 4000, normal_neighbours: 100 }
    }
}

/// OpenCV's semi-global matching variants (`StereoSGBM`'s `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SgbmMode {
    /// Five directions (OpenCV's `MODE_SGBM`).
    #[serde(rename = "sgbm")]
    Sgbm,
    /// Three directions, faster (`MODE_SGBM_3WAY`).
    #[serde(rename = "3way")]
    ThreeWay,
    /// Eight directions over the full image (`MODE_HH`).
    #[serde(rename = "hh")]
    Hh,
    /// Four directions (`MODE_HH4`).
    #[serde(rename = "hh4")]
    Hh4,
}

impl SgbmMode {
    fn opencv(self) -> i32 {
        match self {
            SgbmMode::Sgbm => opencv::calib3d::StereoSGBM_MODE_SGBM,
            SgbmMode::ThreeWay => opencv::calib3d::StereoSGBM_MODE_SGBM_3WAY,
            SgbmMode::Hh => opencv::calib3d::StereoSGBM_MODE_HH,
            SgbmMode::Hh4 => opencv::calib3d::StereoSGBM_MODE_HH4,
        }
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
    let mut sgbm = opencv::calib3d::StereoSGBM::create(min_d, num_d, b, 8 * b * b, 32 * b * b, 1, 31, 10, 100, 1, cfg.mode.opencv()).stage("SGBM create")?;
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
    // each point's cell in the downsampling grid, for the windowed normals
    let mut cells = Vec::new();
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
            cells.push(((y / stride) as usize, (x / stride) as usize));
        }
    }
    times.cloud_ms = t.elapsed().as_secs_f64() * 1e3;
    if points.len() < cfg.normal_neighbours.max(3) + 1 {
        return Err(PerceptionError::Tissue { reason: format!("only {} valid tissue points", points.len()) });
    }
    let t = Instant::now();
    let grid = (((h + stride - 1) / stride) as usize, ((w + stride - 1) / stride) as usize);
    let (normals, tensor) = grid_normals_with_tensor(&points, &cells, grid, cfg.normal_neighbours.max(3))?;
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

/// PCA normals over the downsampling grid: each point's normal is the smallest-eigenvalue
/// direction of the covariance of the points in the square window of grid cells about it
/// (side ⌈√k⌉ cells, so about `k` neighbours where the cloud is complete), oriented towards
/// the camera at the origin; also the sum of the windows' normalised covariances (the average
/// structure tensor). The window sums come from summed-area tables of the points' first and
/// second moments, so a normal costs the same whatever `k` (a k-nearest search of 100
/// neighbours per point took about 30 ms for 4000 points).
fn grid_normals_with_tensor(points: &[Vector3<f64>], cells: &[(usize, usize)], grid: (usize, usize), k: usize) -> Result<(Vec<Vector3<f64>>, Matrix3<f64>), PerceptionError> {
    if points.is_empty() {
        return Err(PerceptionError::Tissue { reason: "no points".into() });
    }
    // moments about the centroid (the window covariances then do not lose precision)
    let centre = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let (gh, gw) = grid;
    let stride = gw + 1;
    // per cell: count, x, y, z, xx, xy, xz, yy, yz, zz, as summed-area tables
    let mut sat = vec![[0.0f64; 10]; (gh + 1) * stride];
    for (p, &(r, c)) in points.iter().zip(cells) {
        let d = p - centre;
        let m = &mut sat[(r + 1) * stride + c + 1];
        *m = [m[0] + 1.0, m[1] + d.x, m[2] + d.y, m[3] + d.z, m[4] + d.x * d.x, m[5] + d.x * d.y, m[6] + d.x * d.z, m[7] + d.y * d.y, m[8] + d.y * d.z, m[9] + d.z * d.z];
    }
    for r in 1..=gh {
        for c in 1..=gw {
            for i in 0..10 {
                sat[r * stride + c][i] += sat[(r - 1) * stride + c][i] + sat[r * stride + c - 1][i] - sat[(r - 1) * stride + c - 1][i];
            }
        }
    }
    let half = ((k as f64).sqrt().ceil() as usize).max(2) / 2;
    let mut tensor = Matrix3::zeros();
    let mut out = Vec::with_capacity(points.len());
    for (p, &(r, c)) in points.iter().zip(cells) {
        let (r0, r1, c0, c1) = (r.saturating_sub(half), (r + half + 1).min(gh), c.saturating_sub(half), (c + half + 1).min(gw));
        let mut m = [0.0; 10];
        for (i, v) in m.iter_mut().enumerate() {
            *v = sat[r1 * stride + c1][i] - sat[r0 * stride + c1][i] - sat[r1 * stride + c0][i] + sat[r0 * stride + c0][i];
        }
        let n = m[0];
        let mean = Vector3::new(m[1], m[2], m[3]) / n;
        let second = Matrix3::new(m[4], m[5], m[6], m[5], m[7], m[8], m[6], m[8], m[9]) / n;
        let cov = second - mean * mean.transpose();
        let tr = cov.trace();
        if n >= 3.0 && tr > 0.0 {
            tensor += cov / tr;
        }
        let eig = SymmetricEigen::new(cov);
        let imin = (0..3).min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b])).unwrap_or(0);
        let mut normal: Vector3<f64> = eig.eigenvectors.column(imin).into_owned();
        if normal.dot(p) > 0.0 {
            normal = -normal;
        }
        out.push(normal);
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
