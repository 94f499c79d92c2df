//! Coulomb friction as a smooth term of the implicit solve.
//!
//! A contact point that has moved `r_t` along the surface since the start of the step feels a
//! force against that motion of at most `limit` (μ times the contact's normal force). Below a
//! slip of `EPS_M` the force grows smoothly from zero, `limit·(2x − x²)` with x = |r_t| / ε
//! (the mollified Coulomb law of incremental-potential contact), beyond it stays at `limit`.
//! The force's derivative is continuous, so Newton converges where a sign switch between
//! sticking and sliding would make it overshoot (a light body that barely moves — the needle
//! turning about its normal — is pushed back and forth by the full friction force).

use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;

/// The slip below which friction is not yet fully mobilised (m per step): the creep a held
/// contact allows.
pub const EPS_M: f64 = 2e-6;

/// The potential whose gradient is [`friction_term`]'s force: limit·(r²/ε − r³/3ε²) below ε,
/// limit·(r − ε/3) beyond (r = |r_t|).
pub fn friction_potential(rt: &V3, limit: f64) -> f64 {
    if limit <= 0.0 {
        return 0.0;
    }
    let r = rt.norm();
    if r < EPS_M { limit * (r * r / EPS_M - r * r * r / (3.0 * EPS_M * EPS_M)) } else { limit * (r - EPS_M / 3.0) }
}

/// The friction force (the gradient of its potential: it points along the slip, the force on
/// the point is its negative) and its Jacobian, for a tangential slip `rt` (⟂ `n`).
pub fn friction_term(rt: &V3, n: &V3, limit: f64) -> (V3, Matrix3<f64>) {
    let l = rt.norm();
    let p = Matrix3::identity() - n * n.transpose();
    if limit <= 0.0 {
        return (V3::zeros(), Matrix3::zeros());
    }
    if l < 1e-18 {
        return (V3::zeros(), p * (2.0 * limit / EPS_M));
    }
    let t = rt / l;
    let x = l / EPS_M;
    if x < 1.0 {
        let c = limit * (2.0 - x) / EPS_M;
        (rt * c, (p * (2.0 - x) - t * t.transpose() * x) * (limit / EPS_M))
    } else {
        (t * limit, (p - t * t.transpose()) * (limit / l))
    }
}

/// What the thread's Gauss–Newton model adds to [`friction_term`]'s Jacobian for a sliding
/// contact (slip beyond ε): the stiffness limit/|r_t| along the slip that the exact Jacobian
/// lacks (there the force is constant, so the exact stiffness along the slip is zero). Without
/// it a resting stretch of thread whose friction is just mobilised has only its inertia
/// (m/h², 0.01 N/m for 2 mm of suture) against the micro-newtons left over along the slip, the
/// Newton step moves it by tens of micrometres, the next finds it sticking again, and the
/// iterations see-saw without converging. The model only shapes the path (the gradient is
/// unchanged, so is the minimiser): at most limit/ε, the stiffness of sticking, and for a
/// thread dragged through a step's worth of slip no more than its inertia.
pub fn sliding_model_stiffness(rt: &V3, limit: f64) -> Matrix3<f64> {
    let l = rt.norm();
    if limit <= 0.0 || l < EPS_M {
        return Matrix3::zeros();
    }
    let t = rt / l;
    t * t.transpose() * (limit / l)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_force_is_capped_and_continuous() {
        let n = V3::z();
        let limit = 1e-3;
        let mut last = 0.0;
        for k in 1..40 {
            let r = V3::new(k as f64 * 0.1 * EPS_M, 0.0, 0.0);
            let (f, h) = friction_term(&r, &n, limit);
            assert!(f.x >= last - 1e-15 && f.x <= limit + 1e-15, "{k}: {}", f.x);
            assert!(h.symmetric_eigen().eigenvalues.iter().all(|e| *e >= -1e-9));
            last = f.x;
        }
        assert!((last - limit).abs() < 1e-12);
        assert_eq!(friction_term(&V3::new(1e-3, 0.0, 0.0), &n, 0.0).0, V3::zeros());
    }
}
