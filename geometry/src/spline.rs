//! Cubic B-splines in 3D: evaluation, derivatives, arc length, uniform and constant-speed
//! sampling, closest points.
//!
//! This is the curve representation B(s), s ∈ [0, 1], of the thread (docs/method.md §1,
//! step 5): a clamped B-spline of degree 3 with knots
//! `[0,0,0] ++ linspace(0, 1, M−2) ++ [1,1,1]` (clamped, uniform interior knots), evaluated by
//! the Cox–de Boor recursion. Third derivatives are piecewise constant, which is what the
//! minimum-variation objective of the fit (`perception::spline_fit`) integrates.

use nalgebra::Vector3;

/// A clamped B-spline curve in 3D of any degree (the thread uses degree 3).
#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    degree: usize,
    knots: Vec<f64>,
    ctrl: Vec<Vector3<f64>>,
}

/// Errors building a spline.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SplineError {
    #[error("a degree-{degree} B-spline needs at least {need} control points, got {got}")]
    TooFewControlPoints { degree: usize, need: usize, got: usize },
    #[error("knot vector has {got} entries, expected {expected} (control points + degree + 1)")]
    KnotCount { got: usize, expected: usize },
    #[error("knot vector is not non-decreasing or not finite")]
    BadKnots,
    #[error("degree {0} is above the supported maximum {MAX_DEGREE}")]
    DegreeTooHigh(usize),
}

/// Highest supported degree (fixed-size work arrays keep evaluation allocation-free).
pub const MAX_DEGREE: usize = 7;
const W: usize = MAX_DEGREE + 1;

/// Gauss–Legendre nodes and weights on [−1, 1], 5 points.
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_08),
    (0.906_179_845_938_664, 0.236_926_885_056_189_08),
];

/// The clamped knot vector with uniform interior knots on [0, 1] for `n_ctrl` control points:
/// `[0;degree] ++ linspace(0, 1, n_ctrl − degree + 1) ++ [1;degree]`.
pub fn clamped_uniform_knots(n_ctrl: usize, degree: usize) -> Vec<f64> {
    let inner = n_ctrl.saturating_sub(degree) + 1;
    let mut k = vec![0.0; degree];
    for i in 0..inner {
        k.push(if inner > 1 { i as f64 / (inner - 1) as f64 } else { 0.0 });
    }
    k.extend(std::iter::repeat_n(1.0, degree));
    k
}

impl BSpline {
    /// A spline from explicit knots (length = control points + degree + 1, non-decreasing).
    pub fn new(degree: usize, knots: Vec<f64>, ctrl: Vec<Vector3<f64>>) -> Result<Self, SplineError> {
        if degree > MAX_DEGREE {
            return Err(SplineError::DegreeTooHigh(degree));
        }
        if ctrl.len() < degree + 1 {
            return Err(SplineError::TooFewControlPoints { degree, need: degree + 1, got: ctrl.len() });
        }
        let expected = ctrl.len() + degree + 1;
        if knots.len() != expected {
            return Err(SplineError::KnotCount { got: knots.len(), expected });
        }
        if knots.iter().any(|k| !k.is_finite()) || knots.windows(2).any(|w| w[1] < w[0]) {
            return Err(SplineError::BadKnots);
        }
        Ok(Self { degree, knots, ctrl })
    }

    /// A clamped cubic with uniform interior knots on [0, 1] (the dataset's convention).
    pub fn clamped_cubic(ctrl: Vec<Vector3<f64>>) -> Result<Self, SplineError> {
        let knots = clamped_uniform_knots(ctrl.len(), 3);
        Self::new(3, knots, ctrl)
    }

    pub fn degree(&self) -> usize {
        self.degree
    }
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }
    pub fn control_points(&self) -> &[Vector3<f64>] {
        &self.ctrl
    }
    /// Parameter domain [s0, s1].
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.ctrl.len()])
    }

    /// Index `i` of the knot span with knots[i] ≤ s < knots[i+1] (clamped to the domain).
    fn span(&self, s: f64) -> usize {
        let n = self.ctrl.len();
        let p = self.degree;
        if s >= self.knots[n] {
            // last non-empty span
            let mut i = n - 1;
            while i > p && self.knots[i] >= self.knots[n] {
                i -= 1;
            }
            return i;
        }
        if s <= self.knots[p] {
            let mut i = p;
            while i < n - 1 && self.knots[i + 1] <= self.knots[p] {
                i += 1;
            }
            return i;
        }
        // binary search in [p, n)
        let (mut lo, mut hi) = (p, n);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if s < self.knots[mid] {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        lo
    }

    /// The non-zero basis functions at `s`: (first control index, values N_{first..=first+p}).
    pub fn basis(&self, s: f64) -> (usize, Vec<f64>) {
        let (first, rows) = self.basis_derivs(s, 0);
        (first, rows.into_iter().next().unwrap_or_default())
    }

    /// Basis functions and their derivatives up to `nd` at `s` (The NURBS Book, A2.3).
    /// Returns the first control index and `ders[k][j]` = d^k N_{first+j} / ds^k.
    pub fn basis_derivs(&self, s: f64, nd: usize) -> (usize, Vec<Vec<f64>>) {
        let p = self.degree;
        let nd = nd.min(p);
        let (first, d) = self.basis_derivs_fixed(s, nd);
        (first, (0..=nd).map(|k| d[k][..=p].to_vec()).collect())
    }

    /// Allocation-free core of [`Self::basis_derivs`] (nd ≤ degree).
    fn basis_derivs_fixed(&self, s: f64, nd: usize) -> (usize, [[f64; W]; W]) {
        let p = self.degree;
        let (s0, s1) = self.domain();
        let s = s.clamp(s0, s1);
        let i = self.span(s);
        let u = &self.knots;
        let mut ndu = [[0.0; W]; W];
        let mut left = [0.0; W];
        let mut right = [0.0; W];
        ndu[0][0] = 1.0;
        for j in 1..=p {
            left[j] = s - u[i + 1 - j];
            right[j] = u[i + j] - s;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j][r] = right[r + 1] + left[j - r];
                let temp = if ndu[j][r] != 0.0 { ndu[r][j - 1] / ndu[j][r] } else { 0.0 };
                ndu[r][j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j][j] = saved;
        }
        let mut ders = [[0.0; W]; W];
        for j in 0..=p {
            ders[0][j] = ndu[j][p];
        }
        let mut a = [[0.0; W]; 2];
        for r in 0..=p {
            let (mut s1i, mut s2i) = (0usize, 1usize);
            a[0][0] = 1.0;
            for k in 1..=nd {
                let mut d = 0.0;
                let rk = r as isize - k as isize;
                let pk = p - k;
                if r >= k {
                    let den = ndu[pk + 1][rk as usize];
                    a[s2i][0] = if den != 0.0 { a[s1i][0] / den } else { 0.0 };
                    d = a[s2i][0] * ndu[rk as usize][pk];
                }
                let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2 = if (r as isize - 1) <= pk as isize { k - 1 } else { p - r };
                for j in j1..=j2 {
                    let idx = (rk + j as isize) as usize;
                    let den = ndu[pk + 1][idx];
                    a[s2i][j] = if den != 0.0 { (a[s1i][j] - a[s1i][j - 1]) / den } else { 0.0 };
                    d += a[s2i][j] * ndu[idx][pk];
                }
                if r <= pk {
                    let den = ndu[pk + 1][r];
                    a[s2i][k] = if den != 0.0 { -a[s1i][k - 1] / den } else { 0.0 };
                    d += a[s2i][k] * ndu[r][pk];
                }
                ders[k][r] = d;
                std::mem::swap(&mut s1i, &mut s2i);
            }
        }
        let mut fac = p as f64;
        for k in 1..=nd {
            for v in ders[k].iter_mut().take(p + 1) {
                *v *= fac;
            }
            fac *= (p - k) as f64;
        }
        (i - p, ders)
    }

    /// B(s).
    pub fn eval(&self, s: f64) -> Vector3<f64> {
        self.derivative(s, 0)
    }

    /// d^k B / ds^k at `s` (zero above the degree).
    pub fn derivative(&self, s: f64, k: usize) -> Vector3<f64> {
        if k > self.degree {
            return Vector3::zeros();
        }
        let (first, ders) = self.basis_derivs_fixed(s, k);
        (0..=self.degree).fold(Vector3::zeros(), |acc, j| acc + self.ctrl[first + j] * ders[k][j])
    }

    /// Arc length between parameters a < b (Gauss–Legendre per knot span).
    pub fn arc_length_between(&self, a: f64, b: f64) -> f64 {
        let (s0, s1) = self.domain();
        let (a, b) = (a.clamp(s0, s1), b.clamp(s0, s1));
        if b <= a {
            return 0.0;
        }
        let mut breaks: Vec<f64> = vec![a];
        for &k in &self.knots {
            if k > a && k < b && breaks.last().is_none_or(|&l| k > l) {
                breaks.push(k);
            }
        }
        breaks.push(b);
        let mut total = 0.0;
        for w in breaks.windows(2) {
            // split each span in 4 for accuracy on strongly curved spans
            let sub = 4;
            let h = (w[1] - w[0]) / sub as f64;
            for q in 0..sub {
                let lo = w[0] + q as f64 * h;
                let mid = lo + 0.5 * h;
                for (x, wt) in GL5 {
                    total += wt * 0.5 * h * self.derivative(mid + 0.5 * h * x, 1).norm();
                }
            }
        }
        total
    }

    /// Total arc length.
    pub fn length(&self) -> f64 {
        let (s0, s1) = self.domain();
        self.arc_length_between(s0, s1)
    }

    /// A table of (s, cumulative arc length) at `n + 1` uniform parameters.
    pub fn arc_length_table(&self, n: usize) -> Vec<(f64, f64)> {
        let n = n.max(1);
        let (s0, s1) = self.domain();
        let mut out = Vec::with_capacity(n + 1);
        let mut acc = 0.0;
        out.push((s0, 0.0));
        for i in 1..=n {
            let a = s0 + (s1 - s0) * (i - 1) as f64 / n as f64;
            let b = s0 + (s1 - s0) * i as f64 / n as f64;
            let h = b - a;
            let mid = 0.5 * (a + b);
            let seg: f64 = GL5.iter().map(|(x, w)| w * 0.5 * h * self.derivative(mid + 0.5 * h * x, 1).norm()).sum();
            acc += seg;
            out.push((b, acc));
        }
        out
    }

    /// Parameter at which the arc length from the start is `frac` of the total, from a table.
    pub fn param_at_length_fraction(table: &[(f64, f64)], frac: f64) -> f64 {
        let total = table.last().map(|t| t.1).unwrap_or(0.0);
        if table.len() < 2 || total <= 0.0 {
            return table.first().map(|t| t.0).unwrap_or(0.0);
        }
        let target = frac.clamp(0.0, 1.0) * total;
        let idx = table.partition_point(|t| t.1 < target).clamp(1, table.len() - 1);
        let (sa, la) = table[idx - 1];
        let (sb, lb) = table[idx];
        if lb - la <= 0.0 { sa } else { sa + (sb - sa) * (target - la) / (lb - la) }
    }

    /// Arc-length fraction at parameter `s`, from a table.
    pub fn length_fraction_at_param(table: &[(f64, f64)], s: f64) -> f64 {
        let total = table.last().map(|t| t.1).unwrap_or(0.0);
        if table.len() < 2 || total <= 0.0 {
            return 0.0;
        }
        let idx = table.partition_point(|t| t.0 < s).clamp(1, table.len() - 1);
        let (sa, la) = table[idx - 1];
        let (sb, lb) = table[idx];
        let l = if sb - sa <= 0.0 { la } else { la + (lb - la) * ((s - sa) / (sb - sa)).clamp(0.0, 1.0) };
        l / total
    }

    /// `n` points at uniform parameter steps (n ≥ 2 includes both ends).
    pub fn sample_uniform_param(&self, n: usize) -> Vec<(f64, Vector3<f64>)> {
        let (s0, s1) = self.domain();
        (0..n)
            .map(|i| {
                let s = if n > 1 { s0 + (s1 - s0) * i as f64 / (n - 1) as f64 } else { s0 };
                (s, self.eval(s))
            })
            .collect()
    }

    /// `n` points equally spaced in arc length (constant speed), with their parameters.
    pub fn sample_constant_speed(&self, n: usize) -> Vec<(f64, Vector3<f64>)> {
        let table = self.arc_length_table((self.ctrl.len() * 8).max(128));
        (0..n)
            .map(|i| {
                let f = if n > 1 { i as f64 / (n - 1) as f64 } else { 0.0 };
                let s = Self::param_at_length_fraction(&table, f);
                (s, self.eval(s))
            })
            .collect()
    }

    /// The parameter of the point of the curve closest to `q` (dense search, then Newton).
    pub fn closest_param(&self, q: &Vector3<f64>) -> f64 {
        let (s0, s1) = self.domain();
        let n = (self.ctrl.len() * 16).max(64);
        let mut best = (f64::INFINITY, s0);
        for i in 0..=n {
            let s = s0 + (s1 - s0) * i as f64 / n as f64;
            let d = (self.eval(s) - q).norm_squared();
            if d < best.0 {
                best = (d, s);
            }
        }
        let mut s = best.1;
        for _ in 0..8 {
            let p = self.eval(s) - q;
            let d1 = self.derivative(s, 1);
            let d2 = self.derivative(s, 2);
            let g = p.dot(&d1);
            let h = d1.norm_squared() + p.dot(&d2);
            if h <= 1e-15 {
                break;
            }
            let ns = (s - g / h).clamp(s0, s1);
            if (ns - s).abs() < 1e-12 {
                s = ns;
                break;
            }
            s = ns;
        }
        if (self.eval(s) - q).norm_squared() <= best.0 { s } else { best.1 }
    }
}

/// Distance from `q` to the polyline `pts` (segments between consecutive points).
pub fn point_polyline_distance(q: &Vector3<f64>, pts: &[Vector3<f64>]) -> f64 {
    if pts.len() == 1 {
        return (pts[0] - q).norm();
    }
    let mut best = f64::INFINITY;
    for w in pts.windows(2) {
        let d = w[1] - w[0];
        let l2 = d.norm_squared();
        let t = if l2 > 0.0 { ((q - w[0]).dot(&d) / l2).clamp(0.0, 1.0) } else { 0.0 };
        best = best.min((w[0] + d * t - q).norm());
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line() -> BSpline {
        let ctrl = (0..6).map(|i| Vector3::new(i as f64, 2.0 * i as f64, 0.0)).collect();
        BSpline::clamped_cubic(ctrl).unwrap()
    }

    #[test]
    fn knots_match_dataset_convention() {
        // M = 7 control points: [0,0,0] + linspace(0,1,5) + [1,1,1]
        let k = clamped_uniform_knots(7, 3);
        assert_eq!(k, vec![0.0, 0.0, 0.0, 0.0, 0.25, 0.5, 0.75, 1.0, 1.0, 1.0, 1.0]);
    }

    #[test]
    fn partition_of_unity_and_endpoints() {
        let s = line();
        for i in 0..=20 {
            let (_, b) = s.basis(i as f64 / 20.0);
            assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        assert!((s.eval(0.0) - Vector3::new(0.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((s.eval(1.0) - Vector3::new(5.0, 10.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn length_of_collinear_spline() {
        let s = line();
        assert!((s.length() - 125f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let ctrl = vec![
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(1.0, 2.0, 0.0),
            Vector3::new(3.0, -1.0, 2.0),
            Vector3::new(4.0, 0.5, 1.0),
            Vector3::new(6.0, 2.0, 3.0),
        ];
        let s = BSpline::clamped_cubic(ctrl).unwrap();
        let h = 1e-6;
        for &t in &[0.1, 0.37, 0.5, 0.81] {
            for k in 1..=2 {
                let fd = (s.derivative(t + h, k - 1) - s.derivative(t - h, k - 1)) / (2.0 * h);
                assert!((fd - s.derivative(t, k)).norm() < 1e-4, "k={k} t={t}");
            }
        }
    }

    #[test]
    fn constant_speed_samples_are_equally_spaced() {
        let ctrl = vec![
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.1, 3.0, 0.0),
            Vector3::new(3.0, 3.1, 1.0),
            Vector3::new(3.2, 0.0, 2.0),
            Vector3::new(6.0, 0.2, 2.0),
        ];
        let s = BSpline::clamped_cubic(ctrl).unwrap();
        let pts = s.sample_constant_speed(41);
        let l = s.length() / 40.0;
        for w in pts.windows(2) {
            let seg = s.arc_length_between(w[0].0, w[1].0);
            assert!((seg - l).abs() < 1e-3 * l.max(1.0), "{seg} vs {l}");
        }
    }

    #[test]
    fn closest_param_finds_point_on_curve() {
        let s = line();
        let q = s.eval(0.3) + Vector3::new(2.0, -1.0, 0.0); // perpendicular offset to (1,2,0)
        let t = s.closest_param(&q);
        assert!((s.eval(t) - s.eval(0.3)).norm() < 1e-6);
    }

    #[test]
    fn bad_construction_is_an_error() {
        assert!(matches!(
            BSpline::clamped_cubic(vec![Vector3::zeros(); 2]),
            Err(SplineError::TooFewControlPoints { .. })
        ));
        assert!(matches!(BSpline::new(3, vec![0.0; 3], vec![Vector3::zeros(); 4]), Err(SplineError::KnotCount { .. })));
    }
}
