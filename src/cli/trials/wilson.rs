//! Interval and test statistics for trial tables: the Wilson score interval of a success rate
//! and McNemar's exact test for two trees (or a tree and its ablation) run on the same seeds.

/// The 95 % Wilson score interval of `k` successes in `n` trials, as fractions; (0, 1) for n = 0.
pub fn wilson_95(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let (n, p) = (n as f64, k as f64 / n as f64);
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// McNemar's exact (binomial) two-sided p-value for paired outcomes: `b` seeds where only the
/// first succeeded, `c` where only the second did.
pub fn mcnemar_exact(b: usize, c: usize) -> f64 {
    let n = b + c;
    if n == 0 {
        return 1.0;
    }
    let k = b.min(c);
    // P(X ≤ k) for X ~ Binomial(n, ½), doubled, in logs to stay finite for large n.
    let ln_half_n = -(n as f64) * std::f64::consts::LN_2;
    let mut ln_choose = 0.0f64; // ln C(n, 0)
    let mut tail = 0.0;
    for i in 0..=k {
        if i > 0 {
            ln_choose += ((n - i + 1) as f64).ln() - (i as f64).ln();
        }
        tail += (ln_choose + ln_half_n).exp();
    }
    (2.0 * tail).min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_published_values() {
        // (k, n, low, high) from the closed form, e.g. 19/20: 0.764–0.991.
        for (k, n, lo, hi) in [(19, 20, 0.7639, 0.9911), (0, 10, 0.0, 0.2775), (10, 10, 0.7225, 1.0), (50, 100, 0.4038, 0.5962)] {
            let (l, h) = wilson_95(k, n);
            assert!((l - lo).abs() < 1e-3 && (h - hi).abs() < 1e-3, "{k}/{n}: {l:.4}–{h:.4}, expected {lo}–{hi}");
        }
        assert_eq!(wilson_95(0, 0), (0.0, 1.0));
    }

    #[test]
    fn mcnemar_is_exact_binomial() {
        // 15/15 against 7/15 with 8 discordant seeds all one way: p = 2 · 0.5⁸.
        assert!((mcnemar_exact(8, 0) - 2.0 * 0.5f64.powi(8)).abs() < 1e-12);
        assert_eq!(mcnemar_exact(0, 0), 1.0);
        assert!((mcnemar_exact(3, 3) - 1.0).abs() < 1e-12);
        // symmetric, and finite for many seeds
        assert_eq!(mcnemar_exact(2, 9), mcnemar_exact(9, 2));
        assert!(mcnemar_exact(400, 600) > 0.0 && mcnemar_exact(400, 600) < 1e-8);
    }
}
