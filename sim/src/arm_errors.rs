//! Seeded registration and kinematic errors for the arms of a scene, so a grasp planned in the
//! camera frame can miss by millimetres as it does on a real dVRK (hand–eye calibration error is
//! a main cause of missed grasps there). Each component of each error is drawn from a normal
//! distribution with the given spread; the same scene seed gives the same errors.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::scene::{ArmsConfig, PoseError};

/// Standard deviations of the errors, per axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmErrorSpread {
    /// Registration translation (m per axis).
    pub registration_m: f64,
    /// Registration rotation (rad per axis).
    pub registration_rad: f64,
    /// Kinematic translation at the tip (m per axis).
    pub kinematic_m: f64,
    /// Kinematic rotation at the tip (rad per axis).
    pub kinematic_rad: f64,
}

impl ArmErrorSpread {
    /// A spread like a registration with the dVRK's camera-registration tool and a calibrated
    /// arm: ≈ 1 mm and 0.3° per axis of registration, 0.5 mm and 0.3° of kinematics.
    pub const TYPICAL: ArmErrorSpread = ArmErrorSpread { registration_m: 0.001, registration_rad: 0.005, kinematic_m: 0.0005, kinematic_rad: 0.005 };
}

/// One standard-normal draw (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn draw(rng: &mut ChaCha8Rng, sigma_m: f64, sigma_rad: f64) -> PoseError {
    let mut e = PoseError::default();
    for v in &mut e.offset_m {
        *v = normal(rng) * sigma_m;
    }
    for v in &mut e.rotation_rad {
        *v = normal(rng) * sigma_rad;
    }
    e
}

/// Sets both arms' registration and kinematic errors (a scene's `arms`) from `spread`, seeded
/// by `seed`.
pub fn apply_arm_errors(arms: &mut ArmsConfig, spread: &ArmErrorSpread, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_a4e5_e440_0001);
    for arm in [&mut arms.psm1, &mut arms.psm2] {
        arm.registration_error = draw(&mut rng, spread.registration_m, spread.registration_rad);
        arm.kinematic_error = draw(&mut rng, spread.kinematic_m, spread.kinematic_rad);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_errors_and_the_spread_scales_them() {
        let mut a = ArmsConfig::default();
        let mut b = ArmsConfig::default();
        apply_arm_errors(&mut a, &ArmErrorSpread::TYPICAL, 3);
        apply_arm_errors(&mut b, &ArmErrorSpread::TYPICAL, 3);
        assert_eq!(a, b);
        assert_ne!(a.psm1.registration_error, a.psm2.registration_error);
        // Over many seeds the drawn offsets have about the requested spread.
        let mut sq = 0.0;
        let n = 400;
        for seed in 0..n {
            let mut s = ArmsConfig::default();
            apply_arm_errors(&mut s, &ArmErrorSpread::TYPICAL, seed);
            sq += s.psm1.registration_error.offset_m.iter().map(|v| v * v).sum::<f64>();
        }
        let sigma = (sq / (3 * n) as f64).sqrt();
        assert!((sigma - 0.001).abs() < 0.0001, "spread {sigma}");
        let mut z = ArmsConfig::default();
        apply_arm_errors(&mut z, &ArmErrorSpread::default(), 3);
        assert!(z.psm1.registration_error.is_zero() && z.psm2.kinematic_error.is_zero());
    }
}
