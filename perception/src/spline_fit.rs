//! Cubic B-spline fit of the thread by iterated QP (docs/method.md §1, step 5: the paper's
//! spline optimisation; solved with clarabel instead of OSQP).
//!
//! Unknowns: the control points c_j ∈ ℝ³ of a clamped cubic B(s) = Σ N_j(s) c_j, s ∈ [0, 1].
//! Objective: the minimum-variation energy λ·∫|B'''(s)|² ds (B''' is constant on each knot
//! span, so the integral is a sum of squares of control-point differences) plus a data term
//! that pulls each keypoint's B(s_i) to the centre of its region: pixel residuals
//! (f·X + (c_x − u_i)·Z)/z_i, (f·Y + (c_y − v_i)·Z)/z_i — linear in the control points through
//! the pinhole model [u·z, v·z, z]ᵀ = K·B(s_i) — over σ_px, and (Z − z_i)/σ_{z,i} for keypoints
//! with a measured depth. Constraints (the reliability regions, hard): for every constrained
//! keypoint, u_i − ε ≤ u(B(s_i)) ≤ u_i + ε written as the two linear inequalities
//! f·X + (c_x − u_i ∓ ε)·Z ≷ 0 (same for v), and k̲_i ≤ Z(s_i) ≤ k̄_i.
//! λ is set from a cut-off wavelength in pixels so that the result does not depend on the
//! units or the number of keypoints (see `smoothing_weight`), and relieved on the knot spans
//! where the image path bends (`corner_relief`: a fold tighter than the cut-off wavelength is
//! real, and a uniform λ cuts it short). After each QP the keypoint
//! parameters s_i are re-estimated (closest point, kept monotone) and mapped to arc-length
//! fractions: the next QP then sees a constant-speed parameterisation, as the paper does.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, Vector3};

use reel_geometry::spline::BSpline;

use super::calibration::RectifiedCamera;
use super::error::PerceptionError;
use super::reliability::Region;

/// Parameters of the fit.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SplineFitConfig {
    /// One control point per this many pixels of thread (bounded below and above).
    pub control_spacing_px: f64,
    pub min_control_points: usize,
    pub max_control_points: usize,
    /// Cut-off wavelength of the smoothing, in pixels of thread in the image.
    pub smoothing_wavelength_px: f64,
    /// Standard deviation of a keypoint's pixel position (data term).
    pub pixel_sigma: f64,
    /// QP iterations (each followed by a constant-speed re-parameterisation).
    pub iterations: usize,
    /// At most this many keypoints carry hard region constraints (evenly spread).
    pub max_constrained: usize,
    /// Use the regions as hard constraints (false: data term and smoothness only).
    pub hard_regions: bool,
    /// Bounded closest-point steps refining s_i before the arc-length map (0 = pure map).
    pub closest_point_steps: usize,
    /// Less smoothing where the image path turns sharply (a corner of the thread): a knot
    /// span's weight is 1 / (1 + c·(θ/90°)²), θ the largest turn of the path over
    /// ±`corner_window_px` at the keypoints on or beside the span. 0 = uniform smoothing.
    pub corner_relief: f64,
    /// Half-length (pixels of path) over which the turn of the path is measured.
    pub corner_window_px: f64,
}

impl Default for SplineFitConfig {
    fn default() -> Self {
        Self {
            control_spacing_px: 10.0,
            min_control_points: 6,
            max_control_points: 80,
            smoothing_wavelength_px: 40.0,
            pixel_sigma: 0.3,
            iterations: 2,
            max_constrained: 60,
            hard_regions: true,
            closest_point_steps: 0,
            corner_relief: 100.0,
            corner_window_px: 6.0,
        }
    }
}

/// A fitted thread spline with the keypoint parameters.
#[derive(Debug, Clone)]
pub struct SplineFit {
    pub spline: BSpline,
    /// Parameter s_i of each region (arc-length fraction), non-decreasing.
    pub params: Vec<f64>,
    /// Solver status of the last QP ("Solved", "AlmostSolved", or a fallback note).
    pub status: String,
}

struct Problem<'a> {
    regions: &'a [Region],
    cam: &'a RectifiedCamera,
    m: usize,
}

impl Problem<'_> {
    /// Upper-triangular P (dense, small) and q of ½xᵀPx + qᵀx for given parameters.
    fn objective(&self, params: &[f64], turns: &[f64], spline_knots: &BSpline, lambda: f64, cfg: &SplineFitConfig) -> (DMatrix<f64>, Vec<f64>) {
        let n = 3 * self.m;
        let mut p = DMatrix::<f64>::zeros(n, n);
        let mut q = vec![0.0; n];
        let add_row = |row: &[(usize, f64)], target: f64, w: f64, p: &mut DMatrix<f64>, q: &mut Vec<f64>| {
            for &(i, a) in row {
                q[i] -= 2.0 * w * a * target;
                for &(j, b) in row {
                    p[(i, j)] += 2.0 * w * a * b;
                }
            }
        };
        let c = self.cam;
        for (r, &s) in self.regions.iter().zip(params) {
            let (j0, nb) = spline_knots.basis(s);
            let z = r.z.max(1e-9);
            let mut ru = Vec::with_capacity(8);
            let mut rv = Vec::with_capacity(8);
            let mut rz = Vec::with_capacity(4);
            for (k, &nv) in nb.iter().enumerate() {
                let j = j0 + k;
                ru.push((3 * j, c.fx * nv / z));
                ru.push((3 * j + 2, (c.cx - r.u) * nv / z));
                rv.push((3 * j + 1, c.fy * nv / z));
                rv.push((3 * j + 2, (c.cy - r.v) * nv / z));
                rz.push((3 * j + 2, nv));
            }
            let wp = 1.0 / (cfg.pixel_sigma * cfg.pixel_sigma);
            add_row(&ru, 0.0, wp, &mut p, &mut q);
            add_row(&rv, 0.0, wp, &mut p, &mut q);
            if r.measured && r.sigma_z.is_finite() && r.sigma_z > 0.0 {
                add_row(&rz, r.z, 1.0 / (r.sigma_z * r.sigma_z), &mut p, &mut q);
            } else {
                // the interpolated depth as a prior with σ = ε/2 (the region is a 2σ bound):
                // without it the smoothness term pulls unmeasured bends towards the camera
                // (a bend closer to the camera is smaller, hence "smoother")
                let sig = (0.25 * (r.z_upper - r.z_lower)).max(1e-9);
                add_row(&rz, r.z, 1.0 / (sig * sig), &mut p, &mut q);
            }
        }
        // minimum variation: Σ_spans h·|Σ d_j c_j|² per coordinate
        let knots = spline_knots.knots();
        for span in 3..self.m {
            let (a, b) = (knots[span], knots[span + 1]);
            if b <= a {
                continue;
            }
            let (j0, ders) = spline_knots.basis_derivs(0.5 * (a + b), 3);
            let d3 = &ders[3];
            let lambda = if cfg.corner_relief > 0.0 {
                let h = b - a;
                let theta = params.iter().zip(turns).filter(|(s, _)| **s >= a - h && **s <= b + h).map(|(_, t)| *t).fold(0.0, f64::max);
                lambda / (1.0 + cfg.corner_relief * (theta / std::f64::consts::FRAC_PI_2).powi(2))
            } else {
                lambda
            };
            for axis in 0..3 {
                for (k1, &a1) in d3.iter().enumerate() {
                    for (k2, &a2) in d3.iter().enumerate() {
                        p[(3 * (j0 + k1) + axis, 3 * (j0 + k2) + axis)] += 2.0 * lambda * (b - a) * a1 * a2;
                    }
                }
            }
        }
        (p, q)
    }
}

fn dense_to_csc_upper(p: &DMatrix<f64>) -> CscMatrix<f64> {
    let n = p.ncols();
    let (mut ii, mut jj, mut vv) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            let v = p[(i, j)];
            if v != 0.0 {
                ii.push(i);
                jj.push(j);
                vv.push(v);
            }
        }
    }
    CscMatrix::new_from_triplets(n, n, ii, jj, vv)
}

/// λ for a cut-off wavelength ℓ (pixels) — the wavelength at which smoothness and the pixel
/// data term balance for a sinusoidal perturbation: λ·L⁵·(2π/ℓ_w)⁶ = ρ·(f/z)²/σ_px², with
/// ℓ_w = ℓ·z/f the wavelength in world units, ρ keypoints per unit length and L the length.
fn smoothing_weight(n_kp: usize, length: f64, z: f64, cam: &RectifiedCamera, cfg: &SplineFitConfig) -> f64 {
    let l = length.max(1e-9);
    let rho = n_kp as f64 / l;
    let lw = cfg.smoothing_wavelength_px * z / cam.fx;
    let k = 2.0 * std::f64::consts::PI / lw;
    rho * (cam.fx / z).powi(2) / (cfg.pixel_sigma * cfg.pixel_sigma) / (l.powi(5) * k.powi(6))
}

/// The turn of the image path at each keypoint: the angle between the directions from the
/// keypoint `window_px` of path back and to the keypoint `window_px` ahead (0 near the ends).
fn path_turns(regions: &[Region], window_px: f64) -> Vec<f64> {
    let n = regions.len();
    let mut out = vec![0.0; n];
    let (mut lo, mut hi) = (0usize, 0usize);
    for i in 0..n {
        let p = regions[i].path_pos;
        while lo < i && regions[lo + 1].path_pos <= p - window_px {
            lo += 1;
        }
        hi = hi.max(i);
        while hi + 1 < n && regions[hi].path_pos < p + window_px {
            hi += 1;
        }
        let (a, b, c) = (&regions[lo], &regions[i], &regions[hi]);
        if b.path_pos - a.path_pos < 0.5 * window_px || c.path_pos - b.path_pos < 0.5 * window_px {
            continue;
        }
        let d1 = (b.u - a.u, b.v - a.v);
        let d2 = (c.u - b.u, c.v - b.v);
        let (n1, n2) = (d1.0.hypot(d1.1), d2.0.hypot(d2.1));
        if n1 > 1e-9 && n2 > 1e-9 {
            out[i] = ((d1.0 * d2.0 + d1.1 * d2.1) / (n1 * n2)).clamp(-1.0, 1.0).acos();
        }
    }
    out
}

/// Fit the thread spline to ordered regions.
pub fn fit_spline(regions: &[Region], cam: &RectifiedCamera, cfg: &SplineFitConfig) -> Result<SplineFit, PerceptionError> {
    let nk = regions.len();
    if nk < 4 {
        return Err(PerceptionError::SplineFit { reason: format!("{nk} keypoints, need at least 4") });
    }
    if regions.iter().any(|r| !(r.z.is_finite() && r.z > 0.0 && r.u.is_finite() && r.v.is_finite())) {
        return Err(PerceptionError::SplineFit { reason: "a keypoint has no valid position or depth".into() });
    }
    let path_len_px = (regions[nk - 1].path_pos - regions[0].path_pos).abs().max(1.0);
    let m = ((path_len_px / cfg.control_spacing_px).round() as usize).clamp(cfg.min_control_points.max(4), cfg.max_control_points.max(4)).min(nk.max(4));
    let pts: Vec<Vector3<f64>> = regions.iter().map(|r| cam.back_project(r.u, r.v, r.z)).collect();
    // initial parameters: position along the image path (depth is too noisy for chords)
    let p0 = regions[0].path_pos;
    let mut params: Vec<f64> = regions.iter().map(|r| (r.path_pos - p0) / path_len_px).collect();
    for i in 1..nk {
        if params[i] < params[i - 1] {
            params[i] = params[i - 1];
        }
    }
    let z_med = {
        let mut z: Vec<f64> = regions.iter().map(|r| r.z).collect();
        z.sort_by(f64::total_cmp);
        z[z.len() / 2]
    };
    let basis_spline = BSpline::clamped_cubic(vec![Vector3::zeros(); m]).map_err(|e| PerceptionError::SplineFit { reason: e.to_string() })?;
    let prob = Problem { regions, cam, m };
    let turns = if cfg.corner_relief > 0.0 { path_turns(regions, cfg.corner_window_px) } else { vec![0.0; nk] };
    let mut result: Option<BSpline> = None;
    let mut status = String::new();
    // the constrained subset: evenly spread, always including the ends
    let step = (nk as f64 / cfg.max_constrained.max(2) as f64).max(1.0);
    let mut constrained: Vec<usize> = (0..cfg.max_constrained.max(2)).map(|k| ((k as f64 * step).round() as usize).min(nk - 1)).collect();
    constrained.push(nk - 1);
    constrained.dedup();
    // λ from the image length at the median depth, fixed over the iterations (a λ that
    // followed the current 3D length would feed back: noise → longer → smaller λ → longer)
    let mut total = path_len_px * z_med / cam.fx;
    let lambda = smoothing_weight(nk, total, z_med, cam, cfg);
    for _iter in 0..cfg.iterations.max(1) {
        let (p, q) = prob.objective(&params, &turns, &basis_spline, lambda, cfg);
        let pm = dense_to_csc_upper(&p);
        let n = 3 * m;
        let attempts = std::cell::RefCell::new(Vec::<String>::new());
        let solve = |with_px: bool, with_z: bool| -> Option<(Vec<f64>, SolverStatus)> {
            let (mut ii, mut jj, mut vv, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            let mut row = 0usize;
            let mut push = |coefs: &[(usize, f64)], bound: f64, ii: &mut Vec<usize>, jj: &mut Vec<usize>, vv: &mut Vec<f64>, b: &mut Vec<f64>| {
                for &(j, v) in coefs {
                    ii.push(row);
                    jj.push(j);
                    vv.push(v);
                }
                b.push(bound);
                row += 1;
            };
            if cfg.hard_regions {
                for &i in &constrained {
                    let r = &regions[i];
                    let (j0, nb) = basis_spline.basis(params[i]);
                    let e = r.eps_px;
                    if with_px {
                        for (f, c, pix, axis) in [(cam.fx, cam.cx, r.u, 0usize), (cam.fy, cam.cy, r.v, 1usize)] {
                            // f·X + (c − pix − e)·Z ≤ 0
                            let hi: Vec<(usize, f64)> = nb.iter().enumerate().flat_map(|(k, &nv)| [(3 * (j0 + k) + axis, f * nv), (3 * (j0 + k) + 2, (c - pix - e) * nv)]).collect();
                            push(&hi, 0.0, &mut ii, &mut jj, &mut vv, &mut b);
                            // −(f·X + (c − pix + e)·Z) ≤ 0
                            let lo: Vec<(usize, f64)> = nb.iter().enumerate().flat_map(|(k, &nv)| [(3 * (j0 + k) + axis, -f * nv), (3 * (j0 + k) + 2, -(c - pix + e) * nv)]).collect();
                            push(&lo, 0.0, &mut ii, &mut jj, &mut vv, &mut b);
                        }
                    }
                    if with_z {
                        let zc: Vec<(usize, f64)> = nb.iter().enumerate().map(|(k, &nv)| (3 * (j0 + k) + 2, nv)).collect();
                        push(&zc, r.z_upper, &mut ii, &mut jj, &mut vv, &mut b);
                        let zn: Vec<(usize, f64)> = zc.iter().map(|&(j, v)| (j, -v)).collect();
                        push(&zn, -r.z_lower, &mut ii, &mut jj, &mut vv, &mut b);
                    }
                }
            }
            let rows = b.len();
            let a = CscMatrix::new_from_triplets(rows, n, ii, jj, vv);
            let cones = if rows > 0 { vec![SupportedConeT::NonnegativeConeT(rows)] } else { vec![] };
            let settings = DefaultSettingsBuilder::default().verbose(false).max_iter(100).build().ok()?;
            let mut solver = DefaultSolver::new(&pm, &q, &a, &b, &cones, settings).ok()?;
            solver.solve();
            let st = solver.solution.status;
            tracing::debug!(?st, rows, with_px, with_z, "thread QP");
            if matches!(st, SolverStatus::Solved | SolverStatus::AlmostSolved) { Some((solver.solution.x.clone(), st)) } else { attempts.borrow_mut().push(format!("{st:?}")); None }
        };
        let (x, st, note) = if let Some((x, st)) = solve(true, true) {
            (x, st, "")
        } else if let Some((x, st)) = solve(false, true) {
            (x, st, " (pixel bounds relaxed)")
        } else if let Some((x, st)) = solve(false, false) {
            (x, st, " (regions relaxed)")
        } else {
            return Err(PerceptionError::SplineFit { reason: "the QP has no solution even without region constraints".into() });
        };
        let failed = attempts.borrow().join(",");
        status = if failed.is_empty() { format!("{st:?}{note}") } else { format!("{st:?}{note} after {failed}") };
        let ctrl: Vec<Vector3<f64>> = (0..m).map(|j| Vector3::new(x[3 * j], x[3 * j + 1], x[3 * j + 2])).collect();
        let spline = BSpline::clamped_cubic(ctrl).map_err(|e| PerceptionError::SplineFit { reason: e.to_string() })?;
        if tracing::enabled!(tracing::Level::DEBUG) {
            let miss = regions.iter().zip(&params).filter(|(r, s)| { let (u, v) = cam.project_left(&spline.eval(**s)); (u - r.u).hypot(v - r.v) > 3.0 }).count();
            tracing::debug!(iteration = _iter, control_points = m, lambda, length = spline.length(), status = %status, misses = miss, keypoints = nk, "thread QP");
        }
        let table = spline.arc_length_table(m * 16);
        total = table.last().map(|t| t.1).unwrap_or(total);
        // keypoint parameters follow the curve: s_i ← L(B, 0..s_i) / L(B) (a monotone map,
        // so the order along the thread is kept), refined by a bounded local closest-point step
        let max_step = 0.5 / m as f64;
        let mut newp = params.clone();
        for i in 0..nk {
            let s0 = params[i];
            let z = spline.eval(s0).z;
            let qp = if regions[i].measured { pts[i] } else { cam.back_project(regions[i].u, regions[i].v, z) };
            let mut s = s0;
            let mut best = (spline.eval(s0) - qp).norm_squared();
            for _ in 0..cfg.closest_point_steps {
                let d = spline.eval(s) - qp;
                let d1 = spline.derivative(s, 1);
                let h = d1.norm_squared();
                if h <= 1e-15 {
                    break;
                }
                let cand = (s - d.dot(&d1) / h).clamp((s0 - max_step).max(0.0), (s0 + max_step).min(1.0));
                let e = (spline.eval(cand) - qp).norm_squared();
                if e >= best {
                    break;
                }
                best = e;
                s = cand;
            }
            newp[i] = BSpline::length_fraction_at_param(&table, s);
        }
        for i in 1..nk {
            if newp[i] < newp[i - 1] {
                newp[i] = newp[i - 1];
            }
        }
        newp[0] = 0.0;
        newp[nk - 1] = 1.0;
        params = newp;
        result = Some(spline);
    }
    let spline = result.ok_or_else(|| PerceptionError::SplineFit { reason: "no iteration ran".into() })?;
    Ok(SplineFit { spline, params, status })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> RectifiedCamera {
        RectifiedCamera::test_camera()
    }

    #[test]
    fn qp_recovers_a_known_spline() {
        let c = cam();
        let truth = BSpline::clamped_cubic(vec![
            Vector3::new(-2.0, -1.5, 10.0),
            Vector3::new(-1.0, 0.5, 10.5),
            Vector3::new(0.0, -0.5, 11.5),
            Vector3::new(1.0, 1.0, 11.0),
            Vector3::new(2.0, 0.0, 10.0),
            Vector3::new(2.5, 1.5, 9.5),
        ])
        .unwrap();
        // keypoints: the truth sampled densely, projected, with deterministic pseudo-noise
        // in the pixels (±0.2 px) and the depth (±0.03)
        let samples = truth.sample_constant_speed(400);
        let mut regions = Vec::new();
        let mut pos = 0.0;
        let mut last: Option<(f64, f64)> = None;
        for (i, (_, p)) in samples.iter().enumerate() {
            let (u, v) = c.project_left(p);
            if let Some((lu, lv)) = last {
                pos += ((u - lu).powi(2) + (v - lv).powi(2)).sqrt();
            }
            last = Some((u, v));
            let nz = ((i * 7919) % 13) as f64 / 12.0 - 0.5; // in [−0.5, 0.5]
            let nu = ((i * 104729) % 11) as f64 / 10.0 - 0.5;
            let z = p.z + 0.06 * nz;
            regions.push(Region { u: u + 0.4 * nu, v: v - 0.4 * nu, eps_px: 1.5, z, z_lower: z - 0.2, z_upper: z + 0.2, measured: true, sigma_z: 0.05, path_pos: pos });
        }
        let fit = fit_spline(&regions, &c, &SplineFitConfig::default()).unwrap();
        assert!(fit.status.starts_with("Solved") || fit.status.starts_with("AlmostSolved"), "{}", fit.status);
        let err = (truth.length() - fit.spline.length()).abs() / truth.length();
        assert!(err < 0.01, "length error {err}");
        let dense: Vec<Vector3<f64>> = fit.spline.sample_uniform_param(2000).into_iter().map(|x| x.1).collect();
        let worst = truth
            .sample_constant_speed(200)
            .iter()
            .map(|(_, p)| reel_geometry::spline::point_polyline_distance(p, &dense))
            .fold(0.0, f64::max);
        assert!(worst < 0.05, "max distance {worst}");
        // regions respected at the constrained keypoints
        for (r, &s) in regions.iter().zip(&fit.params).step_by(37) {
            let p = fit.spline.eval(s);
            assert!(p.z >= r.z_lower - 1e-3 && p.z <= r.z_upper + 1e-3);
        }
        assert!(fit.params.windows(2).all(|w| w[1] >= w[0]));
    }

    /// Keypoints along a V in the image (two straight arms meeting at `apex` at a right angle), at depth 10.
    fn v_regions(apex: (f64, f64), arm_px: usize) -> Vec<Region> {
        let mut out = Vec::new();
        for k in 0..=2 * arm_px {
            let t = k as f64 - arm_px as f64;
            let (u, v) = if t <= 0.0 { (apex.0 + t / std::f64::consts::SQRT_2, apex.1 + t / std::f64::consts::SQRT_2) } else { (apex.0 + t / std::f64::consts::SQRT_2, apex.1 - t / std::f64::consts::SQRT_2) };
            out.push(Region { u, v, eps_px: 1.5, z: 10.0, z_lower: 9.8, z_upper: 10.2, measured: true, sigma_z: 0.05, path_pos: k as f64 });
        }
        out
    }

    #[test]
    fn the_turn_of_the_path_is_zero_on_a_line_and_a_right_angle_at_a_corner() {
        let r = v_regions((300.0, 200.0), 40);
        let t = path_turns(&r, 6.0);
        assert!(t[10].abs() < 1e-6 && t[70].abs() < 1e-6, "straight arms: {} {}", t[10], t[70]);
        assert!((t[40] - std::f64::consts::FRAC_PI_2).abs() < 1e-6, "apex: {}", t[40]);
        assert_eq!((t[0], t[80]), (0.0, 0.0), "no turn without a window on both sides");
    }

    #[test]
    fn corner_relief_lets_the_fit_follow_a_tight_fold() {
        // a hairpin in the image: two parallel arms 24 px apart joined by a half circle of
        // radius 12 px (tighter than the 40-px smoothing wavelength), keypoints every pixel
        let c = cam();
        let (cx, cy, rad) = (300.0, 200.0, 12.0);
        let mut pts = Vec::new();
        for k in (0..=60).rev() {
            pts.push((cx - rad, cy - k as f64));
        }
        let n_arc = (std::f64::consts::PI * rad).round() as usize;
        for k in 1..n_arc {
            let a = std::f64::consts::PI * k as f64 / n_arc as f64;
            pts.push((cx - rad * a.cos(), cy + rad * a.sin()));
        }
        for k in 0..=60 {
            pts.push((cx + rad, cy - k as f64));
        }
        let regions: Vec<Region> = pts.iter().enumerate().map(|(i, &(u, v))| Region { u, v, eps_px: 1.5, z: 10.0, z_lower: 9.8, z_upper: 10.2, measured: true, sigma_z: 0.05, path_pos: i as f64 }).collect();
        let bottom = (cx, cy + rad);
        let gap = |relief: f64| {
            let cfg = SplineFitConfig { corner_relief: relief, ..Default::default() };
            let fit = fit_spline(&regions, &c, &cfg).unwrap();
            fit.spline.sample_uniform_param(4000).iter().map(|(_, p)| { let (u, v) = c.project_left(p); (u - bottom.0).hypot(v - bottom.1) }).fold(f64::INFINITY, f64::min)
        };
        let (uniform, relieved) = (gap(0.0), gap(SplineFitConfig::default().corner_relief));
        assert!(relieved < 0.5 * uniform && relieved < 0.5, "distance of the fit from the bottom of the fold: {relieved:.2} px with relief, {uniform:.2} px without");
    }
}
