//! The suture as an elastic rod: a chain of particles along its centreline, advanced by an
//! implicit (backward Euler) step solved directly.
//!
//! Energy of the chain (particle i at x_i, n particles, rest segment length l):
//! - **stretch**: k_s/2 · Σ (|x_{i+1} − x_i| − l)², k_s = EA / l — a real suture's axial
//!   stiffness, so the thread stretches by F/EA under a pull F (0.5 % at 0.5 N for 3-0 nylon);
//! - **bending**: k_b/2 · Σ |x_{i−1} − 2x_i + x_{i+1} − b⁰_i|², k_b = EI / l³. For an
//!   inextensible chain |x_{i−1} − 2x_i + x_{i+1}| = 2l·sin(θ_i/2) with θ_i the turning angle,
//!   so near straight this is EI·θ²/(2l) per joint: the discrete elastic rod's energy, quadratic
//!   in curvature (a chain bent through (i, i+2) distances instead goes as θ⁴ and has no
//!   stiffness near straight). b⁰_i is the rest curvature (a suture's memory of its coils),
//!   carried along as the joint turns (time-parallel transport of the joint's tangent);
//! - **attachments**: k_a/2 · |point on the thread − target|², how a jaw holds the thread.
//!
//! Twist is not modelled: for a rod with a round cross-section the twist relaxes without
//! moving the centreline, which is all that is simulated here.
//!
//! Each step minimises inertia + these energies, (1/2h²)·Σ m_i|x_i − y_i|² + E(x), with y the
//! position inertia and gravity predict, by Gauss–Newton iterations. Every energy couples
//! particles at most two apart, so each iteration is one banded L·D·Lᵀ solve ([`banded`]),
//! linear in the number of particles: stiff bending and near-inextensibility converge in one or
//! two iterations where Gauss–Seidel sweeps would need hundreds. Pinned particles (held by a
//! jaw with the needle, asleep at rest on a support) are fixed and left out of the system: the
//! unknowns are the free particles in chain order, which keeps the band (two particles apart in
//! the chain are at most two apart among the free ones), so a step costs in proportion to the
//! particles that move. Contacts are resolved after the solve, in position (the contact module
//! of the world).

pub mod banded;
pub mod friction;
pub mod rigid_end;

use nalgebra::Vector3;

use banded::Banded;
pub use rigid_end::{BODY_DOFS, BodyContact, RigidEnd};

type V3 = Vector3<f64>;

/// Half-bandwidth of the system: 3 coordinates × 2 particles + 2.
const BAND: usize = 8;

/// The unknown index of a particle left out of the system.
const FIXED: usize = usize::MAX;

/// The most Gauss–Newton iterations of one step.
const MAX_ITERATIONS: usize = 8;

/// The most halvings of one Gauss–Newton step in its backtracking line search.
const MAX_HALVINGS: usize = 7;

/// A step has converged when no unknown moved more than this in the last iteration (m): a
/// micrometre, 1/160 of a 2-0 suture's radius and 1/160 of what a thread dragged at 4 cm/s
/// moves in a step. (At 10 nm, half the steps of a needle pickup ran all iterations for
/// updates of 0.1 µm at the swage, where the needle's rotation makes the Gauss–Newton model
/// inexact, for no visible difference: twice the cost.)
const CONVERGED_M: f64 = 1e-6;

/// The mechanical properties of the thread the rod needs (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodMaterial {
    /// Rest length of one segment (m).
    pub segment_m: f64,
    /// Mass per metre (kg/m).
    pub linear_density_kg_m: f64,
    /// Bending stiffness EI (N·m²).
    pub bending_stiffness_n_m2: f64,
    /// Axial stiffness EA (N).
    pub axial_stiffness_n: f64,
    /// Velocity damping (1/s).
    pub damping_per_s: f64,
}

/// A point of the thread held towards a target: `(1 − t)·x_seg + t·x_{seg+1}` → `target`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attachment {
    pub segment: usize,
    pub t: f64,
    pub target: V3,
    /// N/m.
    pub stiffness_n_m: f64,
}

impl Attachment {
    /// Where the attached thread point is now.
    pub fn point(&self, x: &[V3]) -> V3 {
        x[self.segment] * (1.0 - self.t) + x[self.segment + 1] * self.t
    }
    /// The force the attachment exerts on the thread (N).
    pub fn force(&self, x: &[V3]) -> V3 {
        (self.target - self.point(x)) * self.stiffness_n_m
    }
}

/// A one-sided contact of a particle, linearised for one step: the particle stays at least
/// `reach` in front of the plane through `point` with unit `normal` (a penalty of
/// `stiffness_n_m` in the solve, so the rod bends around what it touches as a whole).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPlane {
    pub particle: usize,
    pub point: V3,
    pub normal: V3,
    pub reach: f64,
    pub stiffness_n_m: f64,
    /// Coulomb friction coefficient of the surface.
    pub friction: f64,
    /// Where the particle sticks (its position at the start of the step).
    pub anchor: V3,
    /// The largest friction force (N): μ times the normal force the contact carried in the
    /// last step (the normal force is lagged by a step, so friction stays a smooth term).
    pub friction_limit_n: f64,
    /// The particle pressed a surface at the end of the step before (its normal force was
    /// positive): the contact's normal stiffness stays in the Gauss–Newton model over the whole
    /// step (see [`Rod::solve`]).
    pub pressed_before: bool,
}

impl ContactPlane {
    /// How far the particle at `x` is inside the contact (m, > 0 when pressing).
    pub fn penetration(&self, x: &V3) -> f64 {
        self.reach - (x - self.point).dot(&self.normal)
    }
}

/// The chain of particles and what the implicit step needs.
#[derive(Debug, Clone)]
pub struct Rod {
    pub x: Vec<V3>,
    pub v: Vec<V3>,
    /// Positions at the start of the current step.
    pub x_start: Vec<V3>,
    /// Mass of each particle (kg); particle 0 may carry the needle's effective mass.
    pub mass: Vec<f64>,
    /// Rest curvature b⁰_i of each joint (index = the middle particle; 0 and n−1 unused).
    pub rest_bend: Vec<V3>,
    /// Particles fixed during the solve.
    pub pinned: Vec<bool>,
    pub material: RodMaterial,
    k_stretch: f64,
    k_bend: f64,
    matrix: Banded<BAND>,
    rhs: Vec<f64>,
    /// First unknown of each particle in the system, [`FIXED`] for a pinned one (particle 0,
    /// which the needle's body couples to, always has unknowns; pinned, they are fixed rows).
    dof: Vec<usize>,
    /// Gauss–Newton iterations and backtracking halvings of all solves so far (diagnostics).
    pub iterations_total: usize,
    pub halvings_total: usize,
}

/// Joint j's bending residual x_{j−1} − 2x_j + x_{j+1} − b⁰_j (its energy is k_b/2 · |·|²).
fn bend_residual(x: &[V3], rest_bend: &[V3], j: usize) -> V3 {
    x[j - 1] - x[j] * 2.0 + x[j + 1] - rest_bend[j]
}

/// Rotation of `b` by the smallest rotation taking unit `from` to unit `to`.
fn transport(b: &V3, from: &V3, to: &V3) -> V3 {
    let c = from.dot(to);
    if c > 1.0 - 1e-15 {
        return *b;
    }
    if c < -1.0 + 1e-9 {
        return -*b; // a reversal: any half turn about an axis ⟂ from
    }
    let axis = from.cross(to);
    *b * c + axis.cross(b) + axis * (axis.dot(b) / (1.0 + c))
}

impl Rod {
    /// A rod through `points` (already spaced by the segment length), at rest, with the given
    /// share of its initial curvature as rest curvature (0: straight at rest, 1: keeps its shape).
    pub fn new(points: Vec<V3>, material: RodMaterial, memory: f64) -> Rod {
        let n = points.len();
        assert!(n >= 3, "a rod needs at least 3 particles");
        let l = material.segment_m;
        let m = material.linear_density_kg_m * l;
        let mut mass = vec![m; n];
        mass[0] = m / 2.0;
        mass[n - 1] = m / 2.0;
        let mut rest_bend = vec![V3::zeros(); n];
        for i in 1..n - 1 {
            rest_bend[i] = (points[i - 1] - points[i] * 2.0 + points[i + 1]) * memory;
        }
        Rod {
            v: vec![V3::zeros(); n],
            x_start: points.clone(),
            x: points,
            mass,
            rest_bend,
            pinned: vec![false; n],
            material,
            k_stretch: material.axial_stiffness_n / l,
            k_bend: material.bending_stiffness_n_m2 / (l * l * l),
            matrix: Banded::zeros(3 * n),
            rhs: vec![0.0; 3 * n],
            dof: vec![FIXED; n],
            iterations_total: 0,
            halvings_total: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Rest length of the whole thread (m).
    pub fn rest_length(&self) -> f64 {
        self.material.segment_m * (self.x.len() - 1) as f64
    }

    /// Current arc length of the centreline (m).
    pub fn length(&self) -> f64 {
        self.x.windows(2).map(|p| (p[1] - p[0]).norm()).sum()
    }

    /// The largest relative stretch of any segment.
    pub fn max_strain(&self) -> f64 {
        let l = self.material.segment_m;
        self.x.windows(2).map(|p| ((p[1] - p[0]).norm() - l).abs() / l).fold(0.0, f64::max)
    }

    /// Starts a step: remembers the positions and returns the inertial prediction
    /// y = x + h·v + h²·g of every particle (pinned ones stay).
    pub fn predict(&mut self, dt: f64, gravity: V3) -> Vec<V3> {
        self.x_start.clone_from(&self.x);
        self.x
            .iter()
            .zip(&self.v)
            .zip(&self.pinned)
            .map(|((x, v), &p)| if p { *x } else { x + v * dt + gravity * (dt * dt) })
            .collect()
    }

    /// Minimises inertia + elastic energy + attachments by `iterations` Gauss–Newton steps,
    /// starting from the prediction `y` (which becomes the new positions of pinned particles
    /// only if they were moved there by the caller beforehand).
    ///
    /// A contact's one-sided penalty has a kink where it starts pressing, and a thread resting
    /// on the tissue sits on it: a particle's weight presses it in by 0.3 nm (m·g / 10⁴ N/m).
    /// Modelled exactly, a resting particle a hair above its plane has no contact stiffness in
    /// the model, and the step lets it fall the whole h²·g (0.16 mm at 4 ms) into the tissue;
    /// the line search then shortens the step of the whole chain, and a dragged thread ran all
    /// eight iterations in 87 % of its steps. So the contacts of a particle that pressed a surface
    /// at the end of the step before (`pressed_before`) keep their normal stiffness in the model
    /// (not in the gradient) for the whole step: the model is stiffer than the energy only where
    /// the particle lifts off, which its neighbours' stretch dominates anyway, and the minimiser
    /// is unchanged (measured on the dragged thread, this change alone: 2–4 iterations in most
    /// steps, 12× fewer halvings per step).
    pub fn solve(&mut self, dt: f64, y: &[V3], attachments: &[Attachment], contacts: &[ContactPlane], mut body: Option<&mut RigidEnd>, iterations: usize) {
        let n = self.x.len();
        // Start from the velocity extrapolation, not from y: y also carries gravity's h²·g,
        // a uniform shift a clamped or supported chain cannot follow, and starting there costs
        // iterations (the lengths near a support change to second order).
        for i in 0..n {
            if !self.pinned[i] {
                self.x[i] = self.x_start[i] + self.v[i] * dt;
            }
        }
        // At least `iterations` Gauss–Newton steps, more (up to MAX_ITERATIONS) until the update
        // is below `CONVERGED_M`: a step with an impact or a new contact needs them, a resting or
        // freely moving thread converges in one or two. `e_now`: the energy at the current
        // positions, once known (the accepted trial's), so each iteration evaluates it once less.
        let mut e_now: Option<f64> = None;
        for it in 0..iterations.max(MAX_ITERATIONS) {
            self.iterations_total += 1;
            self.assemble(dt, y, attachments, contacts, body.as_deref());
            if self.matrix.factor().is_err() {
                // Cannot happen for positive masses; keep the prediction rather than explode.
                return;
            }
            self.matrix.solve(&mut self.rhs);
            // Backtracking: take the longest step (1, ½, ¼, …) that lowers the incremental
            // potential. Newton steps across contact and friction regime changes can overshoot
            // where the energy is far from its quadratic model.
            let e0 = match e_now {
                Some(e) => e,
                None => self.energy(dt, y, attachments, contacts, body.as_deref()),
            };
            let x_before = self.x.clone();
            let body_before = body.as_deref().cloned();
            let mut alpha = 1.0;
            let mut largest = 0.0f64;
            for _ in 0..=MAX_HALVINGS {
                largest = 0.0;
                if let (Some(b), Some(b0)) = (body.as_deref_mut(), body_before.as_ref()) {
                    *b = b0.clone();
                    let step: Vec<f64> = self.rhs[..BODY_DOFS].iter().map(|d| d * alpha).collect();
                    largest = b.apply(&step);
                }
                for i in 0..n {
                    if self.pinned[i] {
                        continue;
                    }
                    let k = self.dof[i];
                    let d = V3::new(self.rhs[k], self.rhs[k + 1], self.rhs[k + 2]) * alpha;
                    largest = largest.max(d.norm());
                    self.x[i] = x_before[i] + d;
                }
                let e = self.energy(dt, y, attachments, contacts, body.as_deref());
                e_now = Some(e);
                if e <= e0 + 1e-15 * e0.abs() {
                    break;
                }
                alpha *= 0.5;
                self.halvings_total += 1;
            }
            if largest < 1e-9 || (it + 1 >= iterations && largest < CONVERGED_M) {
                break;
            }
        }
    }

    /// The incremental potential the step minimises: inertia, elasticity, attachments,
    /// contacts with their friction, and the body's terms.
    pub fn energy(&self, dt: f64, y: &[V3], attachments: &[Attachment], contacts: &[ContactPlane], body: Option<&RigidEnd>) -> f64 {
        let h2 = 1.0 / (dt * dt);
        let n = self.x.len();
        let mut e = 0.0;
        for i in 0..n {
            if !self.pinned[i] {
                e += 0.5 * self.mass[i] * h2 * (self.x[i] - y[i]).norm_squared();
            }
        }
        // Terms among pinned particles only are constants of the step: left out.
        let p = &self.pinned;
        for j in 1..n - 1 {
            if p[j - 1] && p[j] && p[j + 1] {
                continue;
            }
            let c = bend_residual(&self.x, &self.rest_bend, j);
            e += 0.5 * self.k_bend * c.norm_squared();
        }
        for i in 0..n - 1 {
            if p[i] && p[i + 1] {
                continue;
            }
            let l = (self.x[i + 1] - self.x[i]).norm() - self.material.segment_m;
            e += 0.5 * self.k_stretch * l * l;
        }
        for a in attachments {
            e += 0.5 * a.stiffness_n_m * (a.point(&self.x) - a.target).norm_squared();
        }
        for c in contacts {
            let pen = c.penetration(&self.x[c.particle]);
            if pen > 0.0 {
                e += 0.5 * c.stiffness_n_m * pen * pen;
            }
            let rel = self.x[c.particle] - c.anchor;
            e += friction::friction_potential(&(rel - c.normal * rel.dot(&c.normal)), c.friction_limit_n);
        }
        if let Some(b) = body {
            e += b.energy(&self.x[0], dt);
        }
        e
    }

    /// The Gauss–Newton system H·Δ = −∇ at the current positions, over the free particles.
    fn assemble(&mut self, dt: f64, y: &[V3], attachments: &[Attachment], contacts: &[ContactPlane], body: Option<&RigidEnd>) {
        let n = self.x.len();
        let o = if body.is_some() { BODY_DOFS } else { 0 };
        let mut size = o;
        for i in 0..n {
            if i == 0 || !self.pinned[i] {
                self.dof[i] = size;
                size += 3;
            } else {
                self.dof[i] = FIXED;
            }
        }
        self.matrix.reset(size);
        self.rhs.clear();
        self.rhs.resize(size, 0.0);
        let (dof, matrix, rhs) = (&self.dof, &mut self.matrix, &mut self.rhs);
        let h2 = 1.0 / (dt * dt);
        // Inertia.
        for i in 0..n {
            if dof[i] == FIXED {
                continue;
            }
            let m = self.mass[i] * h2;
            let g = (self.x[i] - y[i]) * m;
            for a in 0..3 {
                matrix.add(dof[i] + a, dof[i] + a, m);
                rhs[dof[i] + a] -= g[a];
            }
        }
        // Bending: constant Hessian k_b·[1 −2 1]ᵀ[1 −2 1] ⊗ I₃ per joint.
        let kb = self.k_bend;
        let w = [1.0, -2.0, 1.0];
        for j in 1..n - 1 {
            if dof[j - 1] == FIXED && dof[j] == FIXED && dof[j + 1] == FIXED {
                continue;
            }
            let c = bend_residual(&self.x, &self.rest_bend, j);
            for (p, wp) in w.iter().enumerate() {
                let dp = dof[j - 1 + p];
                if dp == FIXED {
                    continue;
                }
                for a in 0..3 {
                    rhs[dp + a] -= kb * wp * c[a];
                }
                for (q, wq) in w.iter().enumerate().take(p + 1) {
                    let dq = dof[j - 1 + q];
                    if dq == FIXED {
                        continue;
                    }
                    let v = kb * wp * wq;
                    for a in 0..3 {
                        matrix.add(dp + a, dq + a, v);
                    }
                }
            }
        }
        // Stretch: k_s·ê·êᵀ along the segment, plus the (positive) geometric stiffness of a
        // stretched segment across it.
        let (ks, l) = (self.k_stretch, self.material.segment_m);
        for i in 0..n - 1 {
            let (di, dn) = (dof[i], dof[i + 1]);
            if di == FIXED && dn == FIXED {
                continue;
            }
            let e = self.x[i + 1] - self.x[i];
            let len = e.norm();
            if len < 1e-15 {
                continue;
            }
            let d = e / len;
            let f = d * (ks * (len - l));
            let across = ks * (1.0 - l / len).max(0.0);
            let mut k = [[0.0; 3]; 3];
            for (a, row) in k.iter_mut().enumerate() {
                for (b, v) in row.iter_mut().enumerate() {
                    let id = if a == b { 1.0 } else { 0.0 };
                    *v = ks * d[a] * d[b] + across * (id - d[a] * d[b]);
                }
            }
            for a in 0..3 {
                if dn != FIXED {
                    rhs[dn + a] -= f[a];
                }
                if di != FIXED {
                    rhs[di + a] += f[a];
                }
                for b in 0..=a {
                    if di != FIXED {
                        matrix.add(di + a, di + b, k[a][b]);
                    }
                    if dn != FIXED {
                        matrix.add(dn + a, dn + b, k[a][b]);
                    }
                }
                if di != FIXED && dn != FIXED {
                    for b in 0..3 {
                        matrix.add(dn + a, di + b, -k[a][b]);
                    }
                }
            }
        }
        // Attachments.
        for att in attachments {
            let (j, t, k) = (att.segment, att.t, att.stiffness_n_m);
            let r = att.point(&self.x) - att.target;
            let ws = [(dof[j], 1.0 - t), (dof[j + 1], t)];
            for &(dp, wp) in &ws {
                if dp == FIXED {
                    continue;
                }
                for a in 0..3 {
                    rhs[dp + a] -= k * wp * r[a];
                }
                for &(dq, wq) in &ws {
                    if dq != FIXED && dq <= dp {
                        for a in 0..3 {
                            matrix.add(dp + a, dq + a, k * wp * wq);
                        }
                    }
                }
            }
        }
        // Contacts: a one-sided push along the normal while pressing, and Coulomb friction
        // against the slip since the start of the step (`friction`).
        for c in contacts {
            let i = c.particle;
            if dof[i] == FIXED || self.pinned[i] {
                continue;
            }
            let pen = c.penetration(&self.x[i]);
            let (nrm, k) = (c.normal, c.stiffness_n_m);
            let r = self.x[i] - c.anchor;
            let rt = r - nrm * r.dot(&nrm);
            // friction whenever the contact pressed in the step before (a fixed set of terms
            // over the iterations of a step), the normal push while it presses now
            let (grad_t, hess_t) = friction::friction_term(&rt, &nrm, c.friction_limit_n);
            let hess_t = hess_t + friction::sliding_model_stiffness(&rt, c.friction_limit_n);
            // The push acts while pressing; its stiffness stays in the model also for a contact
            // that pressed in the step before and is a hair off now (see `solve`).
            let kn = if pen > 0.0 { k } else { 0.0 };
            let kn_model = if pen > 0.0 || c.pressed_before { k } else { 0.0 };
            if kn_model == 0.0 && c.friction_limit_n <= 0.0 {
                continue;
            }
            for a in 0..3 {
                rhs[dof[i] + a] += kn * pen * nrm[a] - grad_t[a];
                for b in 0..=a {
                    matrix.add(dof[i] + a, dof[i] + b, kn_model * nrm[a] * nrm[b] + hess_t[(a, b)]);
                }
            }
        }
        if let Some(b) = body {
            // particle 0's unknowns follow the body's (`dof[0] == BODY_DOFS`)
            b.assemble(matrix, rhs, &self.x[0], dt);
        }
        if self.pinned[0] {
            for a in 0..3 {
                matrix.pin(dof[0] + a);
                rhs[dof[0] + a] = 0.0;
            }
        }
    }

    /// Ends a step: velocities from the displacement, damped, and the rest curvature carried
    /// along with each joint's turn.
    pub fn finish(&mut self, dt: f64) {
        let decay = (-self.material.damping_per_s * dt).exp();
        let n = self.x.len();
        for i in 0..n {
            self.v[i] = if self.pinned[i] { (self.x[i] - self.x_start[i]) / dt } else { (self.x[i] - self.x_start[i]) / dt * decay };
        }
        for j in 1..n - 1 {
            if self.rest_bend[j] == V3::zeros() {
                continue;
            }
            let (Some(from), Some(to)) = ((self.x_start[j + 1] - self.x_start[j - 1]).try_normalize(1e-15), (self.x[j + 1] - self.x[j - 1]).try_normalize(1e-15)) else {
                continue;
            };
            self.rest_bend[j] = transport(&self.rest_bend[j], &from, &to);
        }
    }

    /// The elastic force (stretch and bending) on particle `i` from its neighbours (N).
    pub fn elastic_force(&self, i: usize) -> V3 {
        let n = self.x.len();
        let mut f = V3::zeros();
        let l = self.material.segment_m;
        for (a, b) in [(i.wrapping_sub(1), i), (i, i + 1)] {
            if a >= n || b >= n {
                continue;
            }
            let e = self.x[b] - self.x[a];
            let len = e.norm();
            if len < 1e-15 {
                continue;
            }
            let pull = e / len * (self.k_stretch * (len - l));
            f += if a == i { pull } else { -pull };
        }
        let w = [1.0, -2.0, 1.0];
        for j in i.saturating_sub(1)..=(i + 1) {
            if j == 0 || j + 1 >= n {
                continue;
            }
            let c = bend_residual(&self.x, &self.rest_bend, j);
            f -= c * (self.k_bend * w[i + 1 - j]);
        }
        f
    }

    /// The net elastic force on the particles `a..=b` from the rest of the chain (N): the
    /// stretch of the two segments leaving the run and the bending of the joints it shares
    /// with its neighbours. (The sum of [`Rod::elastic_force`] over the run, whose terms within
    /// the run cancel in pairs, without computing them.)
    pub fn external_force(&self, a: usize, b: usize) -> V3 {
        let n = self.x.len();
        let l = self.material.segment_m;
        let mut f = V3::zeros();
        let mut stretch = |p: usize, q: usize, on_p: bool| {
            let e = self.x[q] - self.x[p];
            let len = e.norm();
            if len > 1e-15 {
                let pull = e / len * (self.k_stretch * (len - l));
                f += if on_p { pull } else { -pull };
            }
        };
        if a > 0 {
            stretch(a - 1, a, false);
        }
        if b + 1 < n {
            stretch(b, b + 1, true);
        }
        let w = [1.0, -2.0, 1.0];
        let mut joints = [a.wrapping_sub(1), a, b, b + 1];
        joints.sort_unstable();
        for (k, &j) in joints.iter().enumerate() {
            if j == usize::MAX || j == 0 || j + 1 >= n || (k > 0 && joints[k - 1] == j) || (a <= j - 1 && j + 1 <= b) {
                continue;
            }
            let c = bend_residual(&self.x, &self.rest_bend, j);
            for (p, wp) in w.iter().enumerate() {
                if (a..=b).contains(&(j - 1 + p)) {
                    f -= c * (self.k_bend * wp);
                }
            }
        }
        f
    }

    /// The largest particle speed (m/s).
    pub fn max_speed(&self) -> f64 {
        self.v.iter().map(|v| v.norm()).fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_runs_external_force_is_the_sum_of_its_particles_forces() {
        let pts: Vec<V3> = (0..12).map(|i| { let t = i as f64 * 0.3; V3::new(0.0021 * i as f64, 0.001 * t.sin(), 0.0005 * t.cos()) }).collect();
        let rod = Rod::new(pts, nylon(0.002), 0.0);
        for (a, b) in [(0, 11), (0, 3), (3, 8), (5, 5), (6, 7), (9, 11), (10, 11), (0, 0), (11, 11)] {
            let sum: V3 = (a..=b).map(|i| rod.elastic_force(i)).sum();
            let ext = rod.external_force(a, b);
            assert!((sum - ext).norm() <= 1e-9 * sum.norm().max(1e-6), "run {a}..={b}: {ext:?} against {sum:?}");
        }
    }

    /// 3-0 nylon: EI from E = 2.5 GPa and d = 0.22 mm.
    fn nylon(segment_m: f64) -> RodMaterial {
        let r: f64 = 0.11e-3;
        RodMaterial {
            segment_m,
            linear_density_kg_m: 1140.0 * std::f64::consts::PI * r * r,
            bending_stiffness_n_m2: 2.5e9 * std::f64::consts::PI * r.powi(4) / 4.0,
            axial_stiffness_n: 2.5e9 * std::f64::consts::PI * r * r,
            damping_per_s: 5.0,
        }
    }

    fn straight(n: usize, l: f64) -> Vec<V3> {
        (0..n).map(|i| V3::new(i as f64 * l, 0.0, 0.0)).collect()
    }

    fn settle(rod: &mut Rod, seconds: f64, dt: f64) {
        let g = V3::new(0.0, 0.0, -9.81);
        for _ in 0..(seconds / dt).round() as usize {
            let y = rod.predict(dt, g);
            rod.solve(dt, &y, &[], &[], None, 2);
            rod.finish(dt);
        }
    }

    #[test]
    fn transport_rotates_with_the_tangent() {
        let b = V3::new(0.0, 1.0, 0.0);
        let out = transport(&b, &V3::x(), &V3::y());
        assert!((out - V3::new(-1.0, 0.0, 0.0)).norm() < 1e-12, "{out}");
        assert_eq!(transport(&b, &V3::x(), &V3::x()), b);
    }

    #[test]
    fn cantilever_droops_by_the_beam_formula() {
        // Clamped at particles 0 and 1 (position and slope), 5 cm sticking out: the linear
        // beam deflection w·L⁴ / (8·EI) is a few percent of the length here.
        let l = 0.002;
        let mat = nylon(l);
        let n = 27; // 25 segments beyond the clamp = 5 cm
        let mut rod = Rod::new(straight(n, l), mat, 0.0);
        rod.pinned[0] = true;
        rod.pinned[1] = true;
        settle(&mut rod, 3.0, 0.004);
        let length = (n - 2) as f64 * l;
        let w = mat.linear_density_kg_m * 9.81;
        let expect = w * length.powi(4) / (8.0 * mat.bending_stiffness_n_m2);
        let droop = -rod.x[n - 1].z;
        assert!((droop - expect).abs() < 0.1 * expect, "droop {droop:.5} m, beam formula {expect:.5} m");
        assert!(rod.max_speed() < 1e-3, "still moving {}", rod.max_speed());
        assert!(rod.max_strain() < 1e-4, "strain {}", rod.max_strain());
    }

    #[test]
    fn a_pull_stretches_by_f_over_ea() {
        let l = 0.002;
        let mat = nylon(l);
        let n = 51;
        let mut rod = Rod::new(straight(n, l), mat, 0.0);
        rod.pinned[0] = true;
        // 0.5 N along the thread at the free end, through a soft attachment far ahead.
        let k = 100.0;
        let target = rod.x[n - 1] + V3::new(0.5 / k, 0.0, 0.0);
        let g = V3::zeros();
        for _ in 0..400 {
            let att = [Attachment { segment: n - 2, t: 1.0, target: target + (rod.x[n - 1] - V3::new((n - 1) as f64 * l, 0.0, 0.0)), stiffness_n_m: k }];
            let y = rod.predict(0.004, g);
            rod.solve(0.004, &y, &att, &[], None, 2);
            rod.finish(0.004);
        }
        let strain = (rod.length() - rod.rest_length()) / rod.rest_length();
        let expect = 0.5 / mat.axial_stiffness_n;
        assert!((strain - expect).abs() < 0.1 * expect, "strain {strain:.5}, F/EA {expect:.5}");
        assert!(strain < 0.01, "inextensible to 1 % under 0.5 N");
    }

    #[test]
    fn a_thread_held_at_one_end_keeps_a_shape_that_depends_on_its_length() {
        // Held by its first two particles pointing sideways, then let hang. 3-0 nylon's elastic
        // length (EI / w)^(1/3) is about 9 cm: a 2 cm piece sticks out straight, 10 cm droops a
        // few centimetres, 40 cm bends down but still reaches out sideways — never a plumb line.
        let l = 0.002;
        let mat = nylon(l);
        let mut shapes = Vec::new();
        for n in [11usize, 51, 201] {
            let mut rod = Rod::new(straight(n, l), mat, 0.0);
            rod.pinned[0] = true;
            rod.pinned[1] = true;
            settle(&mut rod, 4.0, 0.004);
            let reach = rod.x.iter().map(|p| p.x - rod.x[1].x).fold(0.0, f64::max);
            let drop = -rod.x[n - 1].z;
            shapes.push(((n - 1) as f64 * l, reach, drop));
        }
        let [short, mid, long] = [shapes[0], shapes[1], shapes[2]];
        assert!(short.2 < 0.001 * short.0 * 10.0 && short.1 > 0.99 * (short.0 - l), "2 cm: {short:?}");
        assert!(mid.2 > 0.01 && mid.2 < 0.03, "10 cm droops by centimetres: {mid:?}");
        assert!(long.1 > 0.05 && long.1 < 0.2, "40 cm still reaches out sideways: {long:?}");
        assert!(long.2 > 0.25 && long.2 < long.0, "40 cm hangs down: {long:?}");
    }

    #[test]
    fn rest_curvature_keeps_a_coil() {
        // A quarter circle of 1 cm radius with full memory, pinned at one end, in no gravity:
        // it stays a quarter circle.
        let r = 0.01;
        let l = 0.001;
        let n = (r * std::f64::consts::FRAC_PI_2 / l) as usize + 1;
        let pts: Vec<V3> = (0..n).map(|i| {
            let a = i as f64 * l / r;
            V3::new(r * a.sin(), r * (1.0 - a.cos()), 0.0)
        }).collect();
        let mut rod = Rod::new(pts.clone(), nylon(l), 1.0);
        rod.pinned[0] = true;
        rod.pinned[1] = true;
        for _ in 0..100 {
            let y = rod.predict(0.004, V3::zeros());
            rod.solve(0.004, &y, &[], &[], None, 2);
            rod.finish(0.004);
        }
        let off = rod.x.iter().zip(&pts).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
        assert!(off < 1e-5, "the coil moved by {off} m");
    }
}

#[cfg(test)]
mod gradient_tests {
    use super::*;

    fn energy(rod: &Rod, y: &[V3], dt: f64, contacts: &[ContactPlane]) -> f64 {
        rod.energy(dt, y, &[], contacts, None)
    }

    #[test]
    fn the_assembled_gradient_and_hessian_are_the_energy_s() {
        let l = 0.002;
        let mat = RodMaterial { segment_m: l, linear_density_kg_m: 4e-5, bending_stiffness_n_m2: 3e-7, axial_stiffness_n: 95.0, damping_per_s: 2.0 };
        let pts: Vec<V3> = (0..6).map(|i| V3::new(i as f64 * l, 0.0002 * (i as f64).sin(), 0.0001 * (i as f64 * 0.7).cos())).collect();
        let mut rod = Rod::new(pts.clone(), mat, 0.5);
        // near the rest lengths, where the Gauss–Newton Hessian is close to the true one
        for i in 1..6 {
            let d = (rod.x[i] - rod.x[i - 1]).normalize();
            rod.x[i] = rod.x[i - 1] + d * (l * (1.0 + 1e-7));
        }
        let y: Vec<V3> = rod.x.iter().map(|p| p + V3::new(1e-6, -2e-6, 3e-6)).collect();
        let contacts = vec![
            ContactPlane { particle: 2, point: V3::new(0.0, 0.0, -0.0003), normal: V3::z(), reach: 0.0004, stiffness_n_m: 1e4, friction: 0.3, anchor: rod.x[2] - V3::new(3e-8, 1e-8, 0.0), friction_limit_n: 1e-4, pressed_before: true },
            ContactPlane { particle: 4, point: V3::new(0.0, 0.0, -0.0003), normal: V3::z(), reach: 0.0004, stiffness_n_m: 1e4, friction: 0.3, anchor: rod.x[4] - V3::new(3e-6, 0.0, 0.0), friction_limit_n: 1e-4, pressed_before: true },
        ];
        let dt = 0.004;
        rod.assemble(dt, &y, &[], &contacts, None);
        let rhs0 = rod.rhs.clone();
        let m0 = rod.matrix.clone();
        let h = 1e-9;
        for d in 0..rod.x.len() * 3 {
            let (i, a) = (d / 3, d % 3);
            let mut rp = rod.clone();
            rp.x[i][a] += h;
            let mut rm = rod.clone();
            rm.x[i][a] -= h;
            let fd = (energy(&rp, &y, dt, &contacts) - energy(&rm, &y, dt, &contacts)) / (2.0 * h);
            assert!((fd + rhs0[d]).abs() <= 1e-4 * fd.abs().max(1e-3), "dof {d}: finite difference {fd}, assembled {}", -rhs0[d]);
            rp.assemble(dt, &y, &[], &contacts, None);
            rm.assemble(dt, &y, &[], &contacts, None);
            for e in 0..rod.x.len() * 3 {
                let fdh = -(rp.rhs[e] - rm.rhs[e]) / (2.0 * h);
                let anh = m0.get(e, d);
                assert!((fdh - anh).abs() <= 0.02 * fdh.abs().max(anh.abs()).max(1.0), "H[{e}][{d}]: finite difference {fdh}, assembled {anh}");
            }
        }
    }
}
