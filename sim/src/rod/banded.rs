//! A symmetric positive-definite banded matrix and its in-place L·D·Lᵀ (Cholesky) factorisation: the
//! direct, linear-time solve behind the thread's implicit step.
//!
//! The thread's unknowns are ordered along the chain (3 coordinates per particle), and every
//! energy term couples particles at most two apart, so the system matrix is banded with a
//! half-bandwidth of 8. Factoring costs O(n·p²) and a solve O(n·p) — a few tens of
//! microseconds for a 45 cm thread — instead of the many Gauss–Seidel sweeps a chain that stiff
//! would need to converge.

/// Lower band of an n×n symmetric matrix with half-bandwidth `P`: row `i` stores the entries
/// `(i, i−P) … (i, i)`, the diagonal last.
#[derive(Debug, Clone)]
pub struct Banded<const P: usize> {
    n: usize,
    /// `n × (P + 1)` entries, row-major.
    data: Vec<f64>,
    /// The reciprocals of D (the factorisation's diagonal), once factored.
    inv_diag: Vec<f64>,
}

/// The factorisation met a non-positive pivot (the matrix is not positive definite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotPositiveDefinite {
    pub row: usize,
}

impl<const P: usize> Banded<P> {
    /// An all-zero n×n matrix.
    pub fn zeros(n: usize) -> Self {
        Banded { n, data: vec![0.0; n * (P + 1)], inv_diag: Vec::new() }
    }

    /// Resets to zero, keeping the size (and the allocation) when it does not change.
    pub fn reset(&mut self, n: usize) {
        self.n = n;
        self.data.clear();
        self.data.resize(n * (P + 1), 0.0);
    }

    pub fn size(&self) -> usize {
        self.n
    }

    #[inline]
    fn idx(i: usize, j: usize) -> usize {
        // j in i−P ..= i
        i * (P + 1) + (P + j - i)
    }

    /// Adds `v` to entry (i, j) (and so to (j, i)); |i − j| must be ≤ P.
    #[inline]
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        debug_assert!(i - j <= P, "entry ({i}, {j}) outside the band {P}");
        self.data[Self::idx(i, j)] += v;
    }

    /// Entry (i, j).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > P { 0.0 } else { self.data[Self::idx(i, j)] }
    }

    /// Makes row and column `i` those of the identity (a fixed unknown: its update is zero).
    pub fn pin(&mut self, i: usize) {
        for j in i.saturating_sub(P)..i {
            self.data[Self::idx(i, j)] = 0.0;
        }
        for k in i + 1..(i + P + 1).min(self.n) {
            self.data[Self::idx(k, i)] = 0.0;
        }
        self.data[Self::idx(i, i)] = 1.0;
    }

    /// Factorisation A = L·D·Lᵀ in place (L unit lower triangular in the lower band below the
    /// diagonal, D on it), column by column ("right-looking"): each column is scaled by its
    /// pivot's reciprocal and its outer product taken off the P×P block below it. The entries
    /// of a column, and the updates of the block, are independent of one another, so only the
    /// pivot's reciprocal lies on the chain from one column to the next; the row-by-row (dot
    /// product) Cholesky order instead waits on every entry of a row in turn and on a square
    /// root per row, and took twice as long here. (D > 0 throughout is the test of positive
    /// definiteness, as the square root's argument is for Cholesky.)
    pub fn factor(&mut self) -> Result<(), NotPositiveDefinite> {
        let n = self.n;
        self.inv_diag.clear();
        self.inv_diag.resize(n, 0.0);
        for k in 0..n {
            let d = self.data[Self::idx(k, k)];
            if !(d > 0.0) {
                return Err(NotPositiveDefinite { row: k });
            }
            let r = 1.0 / d;
            self.inv_diag[k] = r;
            let hi = (k + P).min(n - 1);
            // The column unscaled (A's entries, for the update) and L's entries (scaled).
            let mut col = [0.0f64; P];
            for i in k + 1..=hi {
                let v = self.data[Self::idx(i, k)];
                col[i - k - 1] = v;
                self.data[Self::idx(i, k)] = v * r;
            }
            for i in k + 1..=hi {
                let lik = col[i - k - 1] * r;
                let row = Self::idx(i, k + 1);
                for (a, aj) in self.data[row..row + (i - k)].iter_mut().zip(&col[..i - k]) {
                    *a -= lik * aj;
                }
            }
        }
        Ok(())
    }

    /// Solves L·D·Lᵀ·x = b in place (after [`Banded::factor`]), both triangles column by
    /// column.
    pub fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        debug_assert_eq!(b.len(), n);
        // L·y = b: y_k once known is taken off the rows below it.
        for k in 0..n {
            let yk = b[k];
            for i in k + 1..(k + P + 1).min(n) {
                b[i] -= self.data[Self::idx(i, k)] * yk;
            }
        }
        // D·z = y, then Lᵀ·x = z: x_k once known is taken off the rows above it (row k of L,
        // contiguous).
        for (bk, r) in b.iter_mut().zip(&self.inv_diag) {
            *bk *= r;
        }
        for k in (0..n).rev() {
            let xk = b[k];
            let j0 = k.saturating_sub(P);
            let row = Self::idx(k, j0);
            for (bj, l) in b[j0..k].iter_mut().zip(&self.data[row..row + (k - j0)]) {
                *bj -= l * xk;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random SPD banded matrix: diagonally dominant.
    fn matrix(n: usize) -> (Banded<3>, Vec<Vec<f64>>) {
        let mut b = Banded::<3>::zeros(n);
        let mut dense = vec![vec![0.0; n]; n];
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        for i in 0..n {
            for j in i.saturating_sub(3)..i {
                let v = rnd();
                b.add(i, j, v);
                dense[i][j] += v;
                dense[j][i] += v;
            }
        }
        for i in 0..n {
            b.add(i, i, 8.0);
            dense[i][i] += 8.0;
        }
        (b, dense)
    }

    #[test]
    fn solves_like_a_dense_system() {
        let n = 40;
        let (mut b, dense) = matrix(n);
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut rhs: Vec<f64> = (0..n).map(|i| (0..n).map(|j| dense[i][j] * x_true[j]).sum()).collect();
        b.factor().unwrap();
        b.solve(&mut rhs);
        for (a, t) in rhs.iter().zip(&x_true) {
            assert!((a - t).abs() < 1e-12, "{a} vs {t}");
        }
    }

    #[test]
    fn pinned_unknowns_stay_zero_and_the_rest_is_solved() {
        let n = 12;
        let (mut b, _) = matrix(n);
        b.pin(5);
        assert_eq!(b.get(5, 4), 0.0);
        assert_eq!(b.get(7, 5), 0.0);
        assert_eq!(b.get(5, 5), 1.0);
        let mut rhs = vec![1.0; n];
        rhs[5] = 0.0;
        b.factor().unwrap();
        b.solve(&mut rhs);
        assert_eq!(rhs[5], 0.0);
    }

    #[test]
    fn indefinite_matrix_is_reported() {
        let mut b = Banded::<2>::zeros(3);
        b.add(0, 0, 1.0);
        b.add(1, 1, -1.0);
        b.add(2, 2, 1.0);
        assert_eq!(b.factor(), Err(NotPositiveDefinite { row: 1 }));
    }
}
