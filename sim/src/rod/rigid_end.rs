//! A rigid body at the rod's first particle — the needle on its swage — solved in the same
//! implicit system as the rod, so that the heavy needle and the light, stiff thread push and
//! pull each other consistently instead of one lagging the other.
//!
//! The body adds six unknowns in front of the rod's (a translation δc of its centre of mass
//! and a rotation δθ, world frame); its energy terms:
//! - inertia: m/2h²·|c − y_c|² + 1/2h²·φᵀ·I_w·φ, φ the rotation from the predicted orientation;
//! - the swage: a stiff spring between the rod's particle 0 and the body point at the swage;
//! - contacts at points of the body: one-sided penalties along each contact's normal, with
//!   Coulomb friction against the slip since the start of the step, at most μ times the last
//!   step's normal force (`friction`).
//!
//! The swage couples the body only with particle 0, which keeps the system's band (8).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use super::banded::Banded;

type V3 = Vector3<f64>;

/// The number of unknowns of the body.
pub const BODY_DOFS: usize = 6;

/// A contact of a point of the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyContact {
    /// The touching point, in the body frame (relative to the centre of mass).
    pub point_body: V3,
    /// The plane: the point stays `reach` in front of `point` along `normal`.
    pub point: V3,
    pub normal: V3,
    pub reach: f64,
    pub stiffness_n_m: f64,
    /// World position of the body point at the start of the step (where it sticks).
    pub anchor: V3,
    /// μ × the normal force of the step before (N); 0 leaves friction to the caller.
    pub friction_limit_n: f64,
    /// Coulomb friction coefficient of the contact.
    pub friction: f64,
    /// The body point pressed a surface at the end of the step before: the contact's normal
    /// stiffness stays in the Gauss–Newton model over the whole step (as the rod's, `Rod::solve`).
    pub pressed_before: bool,
}

/// The rigid body's state during a step.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidEnd {
    pub com: V3,
    pub rot: UnitQuaternion<f64>,
    pub pred_com: V3,
    pub pred_rot: UnitQuaternion<f64>,
    pub mass_kg: f64,
    pub inertia_body: Matrix3<f64>,
    /// The swage (where particle 0 hangs) relative to the centre of mass, body frame.
    pub swage_body: V3,
    pub swage_stiffness_n_m: f64,
    pub contacts: Vec<BodyContact>,
    /// Held in place (a jaw holds it): its unknowns are fixed.
    pub pinned: bool,
}

fn skew(r: &V3) -> Matrix3<f64> {
    Matrix3::new(0.0, -r.z, r.y, r.z, 0.0, -r.x, -r.y, r.x, 0.0)
}

impl RigidEnd {
    /// World position of a body point.
    pub fn point(&self, body: &V3) -> V3 {
        self.com + self.rot * body
    }

    pub fn swage(&self) -> V3 {
        self.point(&self.swage_body)
    }

    /// How far contact `c` presses now (m, > 0 when pressing).
    pub fn penetration(&self, c: &BodyContact) -> f64 {
        c.reach - (self.point(&c.point_body) - c.point).dot(&c.normal)
    }

    /// The body's share of the incremental potential (inertia, swage, contacts, friction).
    pub fn energy(&self, x0: &V3, dt: f64) -> f64 {
        let h2 = 1.0 / (dt * dt);
        let r_mat = self.rot.to_rotation_matrix();
        let iw = r_mat.matrix() * self.inertia_body * r_mat.matrix().transpose();
        let phi = (self.rot * self.pred_rot.inverse()).scaled_axis();
        let mut e = 0.0;
        if !self.pinned {
            e += 0.5 * self.mass_kg * h2 * (self.com - self.pred_com).norm_squared() + 0.5 * h2 * phi.dot(&(iw * phi));
        }
        e += 0.5 * self.swage_stiffness_n_m * (x0 - self.swage()).norm_squared();
        for c in &self.contacts {
            let pen = self.penetration(c);
            if pen > 0.0 {
                e += 0.5 * c.stiffness_n_m * pen * pen;
            }
            let rel = self.point(&c.point_body) - c.anchor;
            e += super::friction::friction_potential(&(rel - c.normal * rel.dot(&c.normal)), c.friction_limit_n);
        }
        e
    }

    /// Adds the body's terms to the system (body unknowns 0..6, particle 0 at 6..9).
    pub fn assemble(&self, matrix: &mut Banded<8>, rhs: &mut [f64], x0: &V3, dt: f64) {
        let h2 = 1.0 / (dt * dt);
        let r_mat = self.rot.to_rotation_matrix();
        let iw = r_mat.matrix() * self.inertia_body * r_mat.matrix().transpose();
        // Inertia.
        let gc = (self.com - self.pred_com) * (self.mass_kg * h2);
        let phi = (self.rot * self.pred_rot.inverse()).scaled_axis();
        let gr = iw * phi * h2;
        for a in 0..3 {
            rhs[a] -= gc[a];
            rhs[3 + a] -= gr[a];
            matrix.add(a, a, self.mass_kg * h2);
            for b in 0..=a {
                matrix.add(3 + a, 3 + b, iw[(a, b)] * h2);
            }
        }
        // The swage spring: e = x0 − (c + r), δe = δx0 − δc + [r]×·δθ.
        let r = self.rot * self.swage_body;
        let e = x0 - (self.com + r);
        let k = self.swage_stiffness_n_m;
        let rx = skew(&r);
        // gradient: x0: k·e; c: −k·e; θ: [r]×ᵀ·k·e
        let gth = rx.transpose() * e * k;
        for a in 0..3 {
            rhs[6 + a] -= k * e[a];
            rhs[a] += k * e[a];
            rhs[3 + a] -= gth[a];
        }
        // Hessian k·JᵀJ with J = [−I, [r]×, I] over (c, θ, x0).
        let rtr = rx.transpose() * rx;
        for a in 0..3 {
            matrix.add(a, a, k); // cc
            matrix.add(6 + a, 6 + a, k); // x0 x0
            matrix.add(6 + a, a, -k); // x0 c
            for b in 0..3 {
                if b <= a {
                    matrix.add(3 + a, 3 + b, k * rtr[(a, b)]); // θθ
                }
                matrix.add(3 + a, b, -k * rx[(b, a)]); // θ c: (−I)ᵀ… JθᵀJc = [r]×ᵀ·(−I)
                matrix.add(6 + a, 3 + b, k * rx[(a, b)]); // x0 θ: I·[r]×
            }
        }
        // Contacts: the normal penalty while pressing, its stiffness in the model also while a
        // contact that pressed in the step before is a hair off (as the rod's, `Rod::solve`);
        // friction whenever the contact pressed in
        // the step before (its limit is μ times that step's force), so that the set of friction
        // terms does not change between the iterations of a step.
        for c in &self.contacts {
            let pen = self.penetration(c);
            let rk = self.rot * c.point_body;
            let n = c.normal;
            // ∂pen/∂(c, θ) = (−n, n × r)
            let g = [-n, n.cross(&rk)];
            let kc = c.stiffness_n_m;
            for (bi, gb) in g.iter().enumerate() {
                if pen <= 0.0 {
                    break;
                }
                for a in 0..3 {
                    rhs[3 * bi + a] -= kc * pen * gb[a];
                }
            }
            for bi in 0..2 {
                if pen <= 0.0 && !c.pressed_before {
                    break;
                }
                for bj in 0..=bi {
                    for a in 0..3 {
                        for b in 0..3 {
                            if bi == bj && b > a {
                                continue;
                            }
                            matrix.add(3 * bi + a, 3 * bj + b, kc * g[bi][a] * g[bj][b]);
                        }
                    }
                }
            }
            // Friction: r_t = P·(p − anchor); δp = δc − [r_k]×·δθ.
            let p = self.com + rk;
            let rel = p - c.anchor;
            let rt = rel - n * rel.dot(&n);
            if c.friction_limit_n <= 0.0 {
                continue;
            }
            let (force, kp) = super::friction::friction_term(&rt, &n, c.friction_limit_n);
            let rkx = skew(&rk);
            // Jp = [I, −[r_k]×]
            let grad_c = force;
            let grad_th = -(rkx.transpose() * force);
            for a in 0..3 {
                rhs[a] -= grad_c[a];
                rhs[3 + a] -= grad_th[a];
            }
            let hcc = kp;
            let hct = -(kp * rkx); // Jcᵀ·K·Jθ
            let htt = rkx.transpose() * kp * rkx;
            for a in 0..3 {
                for b in 0..3 {
                    if b <= a {
                        matrix.add(a, b, hcc[(a, b)]);
                        matrix.add(3 + a, 3 + b, htt[(a, b)]);
                    }
                    matrix.add(3 + a, b, hct[(b, a)]);
                }
            }
        }
        if self.pinned {
            for d in 0..BODY_DOFS {
                matrix.pin(d);
                rhs[d] = 0.0;
            }
        }
    }

    /// Applies a solved update (δc, δθ).
    pub fn apply(&mut self, delta: &[f64]) -> f64 {
        if self.pinned {
            return 0.0;
        }
        let dc = V3::new(delta[0], delta[1], delta[2]);
        let dth = V3::new(delta[3], delta[4], delta[5]);
        self.com += dc;
        self.rot = UnitQuaternion::from_scaled_axis(dth) * self.rot;
        dc.norm().max(dth.norm() * 0.01)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn energy(b: &RigidEnd, x0: &V3, dt: f64) -> f64 {
        b.energy(x0, dt)
    }

    #[test]
    fn the_assembled_gradient_is_the_energy_s() {
        let rot = UnitQuaternion::from_scaled_axis(V3::new(0.3, -0.2, 0.5));
        let b = RigidEnd {
            com: V3::new(0.001, 0.002, 0.0003),
            rot,
            pred_com: V3::new(0.0011, 0.0019, 0.0002),
            pred_rot: UnitQuaternion::from_scaled_axis(V3::new(0.31, -0.18, 0.52)),
            mass_kg: 5e-5,
            inertia_body: Matrix3::new(2e-9, 1e-10, 0.0, 1e-10, 3e-9, 0.0, 0.0, 0.0, 4e-9),
            swage_body: V3::new(0.005, -0.003, 0.0),
            swage_stiffness_n_m: 2e4,
            contacts: vec![
                BodyContact { point_body: V3::new(-0.004, 0.006, 0.0), point: V3::new(0.0, 0.0, 0.0), normal: V3::z(), reach: 0.0004, stiffness_n_m: 1e4, anchor: V3::new(-0.002, 0.006, 0.0), friction_limit_n: 1e-4, friction: 0.4, pressed_before: false },
                BodyContact { point_body: V3::new(0.003, 0.001, 0.0), point: V3::new(0.0, 0.0, 0.0), normal: V3::z(), reach: 0.0004, stiffness_n_m: 1e4, anchor: V3::new(0.0041, 0.00300000003, 0.0), friction_limit_n: 2e-4, friction: 0.4, pressed_before: false },
            ],
            pinned: false,
        };
        // near the swage: the Gauss–Newton Hessian leaves out terms of the order of the
        // spring's stretch
        let x0 = b.swage() + V3::new(1e-7, -2e-7, 1e-7);
        let dt = 0.004;
        let mut m = Banded::<8>::zeros(9);
        let mut rhs = vec![0.0; 9];
        b.assemble(&mut m, &mut rhs, &x0, dt);
        let h = 1e-9;
        let perturbed = |d: usize, h: f64| {
            let (mut bp, mut xp) = (b.clone(), x0);
            match d {
                0..=2 => bp.com[d] += h,
                3..=5 => {
                    let mut w = V3::zeros();
                    w[d - 3] = h;
                    bp.rot = UnitQuaternion::from_scaled_axis(w) * bp.rot;
                }
                _ => xp[d - 6] += h,
            }
            (bp, xp)
        };
        for d in 0..9 {
            let ((bp, xp), (bm, xm)) = (perturbed(d, h), perturbed(d, -h));
            let fd = (energy(&bp, &xp, dt) - energy(&bm, &xm, dt)) / (2.0 * h);
            let an = -rhs[d];
            assert!((fd - an).abs() <= 1e-4 * fd.abs().max(an.abs()).max(1e-3), "dof {d}: finite difference {fd}, assembled {an}");
            // the Hessian's column d against the change of the gradient
            let grad = |b: &RigidEnd, x: &V3| {
                let mut mm = Banded::<8>::zeros(9);
                let mut r = vec![0.0; 9];
                b.assemble(&mut mm, &mut r, x, dt);
                r
            };
            let (rp, rm) = (grad(&bp, &xp), grad(&bm, &xm));
            for e in 0..9 {
                let fdh = -(rp[e] - rm[e]) / (2.0 * h);
                let anh = m.get(e, d);
                let scale = fdh.abs().max(anh.abs()).max(1.0);
                assert!((fdh - anh).abs() <= 0.02 * scale, "H[{e}][{d}]: finite difference {fdh}, assembled {anh}");
            }
        }
    }

    #[test]
    fn a_contact_that_pressed_before_keeps_its_stiffness_in_the_model_not_in_the_gradient() {
        // a contact point a hair off its plane: no push, but the model keeps k·nnᵀ
        let mut b = RigidEnd {
            com: V3::zeros(),
            rot: UnitQuaternion::identity(),
            pred_com: V3::zeros(),
            pred_rot: UnitQuaternion::identity(),
            mass_kg: 5e-5,
            inertia_body: Matrix3::identity() * 2e-9,
            swage_body: V3::new(0.005, 0.0, 0.0),
            swage_stiffness_n_m: 1e3,
            contacts: vec![BodyContact { point_body: V3::zeros(), point: V3::new(0.0, 0.0, -0.0004 - 1e-9), normal: V3::z(), reach: 0.0004, stiffness_n_m: 1e4, anchor: V3::zeros(), friction_limit_n: 0.0, friction: 0.4, pressed_before: false }],
            pinned: false,
        };
        let x0 = b.swage();
        let assemble = |b: &RigidEnd| {
            let mut m = Banded::<8>::zeros(9);
            let mut r = vec![0.0; 9];
            b.assemble(&mut m, &mut r, &x0, 0.004);
            (m, r)
        };
        let (m_free, r_free) = assemble(&b);
        b.contacts[0].pressed_before = true;
        let (m_kept, r_kept) = assemble(&b);
        assert_eq!(r_free, r_kept);
        assert!((m_kept.get(2, 2) - m_free.get(2, 2) - 1e4).abs() < 1e-9, "{} vs {}", m_kept.get(2, 2), m_free.get(2, 2));
        assert_eq!(m_kept.get(0, 0), m_free.get(0, 0));
    }
}
