//! A symmetric positive-definite banded matrix and its in-place Cholesky factorisation: the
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
}

/// The factorisation met a non-positive pivot (the matrix is not positive definite).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotPositiveDefinite {
    pub row: usize,
}

impl<const P: usize> Banded<P> {
    /// An all-zero n×n matrix.
    pub fn zeros(n: usize) -> Self {
        Banded { n, data: vec![0.0; n * (P + 1)] }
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

    /// Cholesky factorisation A = L·Lᵀ in place (L in the lower band).
    pub fn factor(&mut self) -> Result<(), NotPositiveDefinite> {
        let n = self.n;
        let w = P + 1;
        for i in 0..n {
            // Row i's band starts at column j0; every row j of the band (j0 ≤ j ≤ i) overlaps
            // it over the columns j0..j (j − P ≤ j0), stored contiguously in both rows.
            let j0 = i.saturating_sub(P);
            let base_i = i * w + P - i;
            for j in j0..=i {
                let base_j = j * w + P - j;
                let dot: f64 = self.data[base_i + j0..base_i + j].iter().zip(&self.data[base_j + j0..base_j + j]).map(|(a, b)| a * b).sum();
                let s = self.data[base_i + j] - dot;
                if j == i {
                    if !(s > 0.0) {
                        return Err(NotPositiveDefinite { row: i });
                    }
                    self.data[base_i + i] = s.sqrt();
                } else {
                    self.data[base_i + j] = s / self.data[base_j + j];
                }
            }
        }
        Ok(())
    }

    /// Solves L·Lᵀ·x = b in place (after [`Banded::factor`]).
    pub fn solve(&self, b: &mut [f64]) {
        let n = self.n;
        let w = P + 1;
        debug_assert_eq!(b.len(), n);
        for i in 0..n {
            let k0 = i.saturating_sub(P);
            let base = i * w + P - i;
            let dot: f64 = self.data[base + k0..base + i].iter().zip(&b[k0..i]).map(|(l, x)| l * x).sum();
            b[i] = (b[i] - dot) / self.data[base + i];
        }
        for i in (0..n).rev() {
            let mut s = b[i];
            for k in i + 1..(i + P + 1).min(n) {
                s -= self.data[k * w + P - k + i] * b[k];
            }
            b[i] = s / self.data[i * w + P - i + i];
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
