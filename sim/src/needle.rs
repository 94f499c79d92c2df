//! The suture needle: a rigid half circle of wire on the thread's first particle (its swage),
//! moved as a rigid body inside the thread's implicit solve (`rod::rigid_end`), touching the
//! tissue, props, gauze and the tools at points along its arc, grasped by a jaw.
//!
//! Needle frame: the circle's centre at the origin, the arc in the xy plane from the swage at
//! (+R, 0, 0) through +y to the tip at (−R, 0, 0).
//!
//! Drag (what the circular lift of docs/method.md §5 keeps small): the tangential slip over the
//! tissue of the needle's points in contact, averaged over those points each step and summed
//! over time. Lifting the swage end while the tip rests pivots about the tip and slips little;
//! pulling the needle along the tissue slips its whole length.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::contact::CONTACT_STIFFNESS_N_M;
use crate::environment::{Environment, Surface};
use crate::rod::{BodyContact, RigidEnd};
use crate::tool::ToolShape;

type V3 = Vector3<f64>;

/// Stiffness of the swage, the joint between the needle and the thread (N/m).
pub const SWAGE_STIFFNESS_N_M: f64 = 1.0e3;

/// Damping of a needle's turning and sliding while it touches something (1/s).
const CONTACT_ANGULAR_DAMPING_PER_S: f64 = 50.0;
const CONTACT_LINEAR_DAMPING_PER_S: f64 = 10.0;

/// Contacts this close are part of a step's solve (m).
const SKIN_M: f64 = 0.0005;

/// The rigid needle.
#[derive(Debug, Clone)]
pub struct Needle {
    /// world_T_needle.
    pub pose: Isometry3<f64>,
    /// Linear velocity of the centre of mass and angular velocity (world).
    pub v: V3,
    pub w: V3,
    pub mass_kg: f64,
    /// Centre of mass in the needle frame.
    pub com: V3,
    /// Inertia about the centre of mass, needle frame.
    pub inertia: Matrix3<f64>,
    /// Points along the arc (needle frame), swage first, tip last.
    pub samples: Vec<V3>,
    pub radius_m: f64,
    pub wire_radius_m: f64,
    pub friction: f64,
    /// Held by a jaw: (arm index, gripper_T_needle).
    pub held: Option<(usize, Isometry3<f64>)>,
    /// Whether any point touched the tissue, a prop or gauze in the last step.
    pub in_contact: bool,
    /// Pose at the start of the step.
    pub pose_start: Isometry3<f64>,
    /// Normal force at each sample in the last step (N), for the friction limits.
    normal_force: Vec<f64>,
    /// Which samples touched the tissue in the last step.
    touching: Vec<bool>,
}

impl Needle {
    /// A needle of `arc_length_m` (a half circle) posed so that its swage is at `swage`, lying
    /// in the plane with normal `up`, the arc leaving the swage along `tangent` (unit).
    #[allow(clippy::too_many_arguments)]
    pub fn new(arc_length_m: f64, wire_radius_m: f64, mass_kg: f64, samples: usize, friction: f64, swage: V3, tangent: V3, up: V3) -> Needle {
        let r = arc_length_m / std::f64::consts::PI;
        let pts: Vec<V3> = (0..samples)
            .map(|k| {
                let th = std::f64::consts::PI * k as f64 / (samples - 1) as f64;
                V3::new(r * th.cos(), r * th.sin(), 0.0)
            })
            .collect();
        let m = mass_kg / samples as f64;
        let com = pts.iter().sum::<V3>() / samples as f64;
        let mut inertia = Matrix3::zeros();
        for p in &pts {
            let d = p - com;
            inertia += (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
        }
        // A wire has some inertia about its own axis too; keep the tensor invertible.
        inertia += Matrix3::identity() * (mass_kg * wire_radius_m * wire_radius_m);
        let ly = tangent.normalize();
        let lz = (up - ly * up.dot(&ly)).normalize();
        let lx = ly.cross(&lz);
        let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[lx, ly, lz]));
        let pose = Isometry3::from_parts(Translation3::from(swage - rot * pts[0]), rot);
        Needle {
            pose,
            v: V3::zeros(),
            w: V3::zeros(),
            mass_kg,
            com,
            inertia,
            samples: pts,
            radius_m: r,
            wire_radius_m,
            friction,
            held: None,
            in_contact: false,
            pose_start: pose,
            normal_force: vec![0.0; samples],
            touching: vec![false; samples],
        }
    }

    /// World position of sample `k`.
    pub fn point(&self, k: usize) -> V3 {
        (self.pose * Point3::from(self.samples[k])).coords
    }

    /// World positions of every sample.
    pub fn points(&self) -> Vec<V3> {
        (0..self.samples.len()).map(|k| self.point(k)).collect()
    }

    pub fn swage(&self) -> V3 {
        self.point(0)
    }

    pub fn tip(&self) -> V3 {
        self.point(self.samples.len() - 1)
    }

    /// The total normal force on the needle's points in the last step (N).
    pub fn normal_force_total(&self) -> f64 {
        self.normal_force.iter().sum()
    }

    /// Centre of mass (world).
    pub fn com_world(&self) -> V3 {
        (self.pose * Point3::from(self.com)).coords
    }

    /// The rigid body for this step's solve: started from inertia (`v·h`, `ω·h`), predicted with
    /// gravity, with its contacts gathered. A held needle is posed by `held_pose` and pinned.
    pub fn begin_step(&mut self, dt: f64, gravity: V3, held_pose: Option<Isometry3<f64>>, env: &Environment, tools: &[ToolShape]) -> RigidEnd {
        self.pose_start = self.pose;
        let c0 = self.com_world();
        let r0 = self.pose.rotation;
        let spin = UnitQuaternion::from_scaled_axis(self.w * dt);
        let mut body = RigidEnd {
            com: c0 + self.v * dt,
            rot: spin * r0,
            pred_com: c0 + self.v * dt + gravity * (dt * dt),
            pred_rot: spin * r0,
            mass_kg: self.mass_kg,
            inertia_body: self.inertia,
            swage_body: self.samples[0] - self.com,
            swage_stiffness_n_m: SWAGE_STIFFNESS_N_M,
            contacts: Vec::new(),
            pinned: false,
        };
        if let Some(p) = held_pose {
            body.com = (p * Point3::from(self.com)).coords;
            body.rot = p.rotation;
            body.pinned = true;
            return body;
        }
        let start: Vec<V3> = self.points();
        let pressed: Vec<bool> = self.normal_force.iter().map(|f| *f > 0.0).collect();
        for k in 0..self.samples.len() {
            let body_pt = self.samples[k] - self.com;
            let p = body.point(&body_pt);
            if let Some(t) = env.touch(&p, &start[k], self.wire_radius_m + SKIN_M, self.friction) {
                let point = p - t.normal * (self.wire_radius_m + SKIN_M - t.depth_m);
                body.contacts.push(BodyContact {
                    point_body: body_pt,
                    point,
                    normal: t.normal,
                    reach: self.wire_radius_m,
                    stiffness_n_m: CONTACT_STIFFNESS_N_M,
                    anchor: start[k],
                    friction_limit_n: 0.0,
                    friction: t.friction,
                    pressed_before: pressed[k],
                });
            }
            for tool in tools {
                let (c, r) = tool.bounds();
                if (p - c).norm() > r + self.wire_radius_m + SKIN_M {
                    continue;
                }
                let mut add = |q: V3, normal: V3, reach: f64| {
                    body.contacts.push(BodyContact { point_body: body_pt, point: q, normal, reach, stiffness_n_m: CONTACT_STIFFNESS_N_M, anchor: start[k], friction_limit_n: 0.0, friction: 0.3, pressed_before: pressed[k] });
                };
                for b in &tool.blades {
                    let q = b.closest(&p);
                    let d = p - q;
                    let dist = d.norm();
                    let reach = b.radius + self.wire_radius_m;
                    let side0 = (start[k] - b.closest(&start[k])).dot(&b.normal());
                    let normal = if b.over(&p) && side0 != 0.0 { b.normal() * side0.signum() } else if dist > 1e-12 { d / dist } else { continue };
                    if d.dot(&normal) < reach + SKIN_M {
                        add(q, normal, reach);
                    }
                }
                for cap in [&tool.wrist, &tool.shaft] {
                    let q = cap.closest(&p);
                    let d = p - q;
                    let dist = d.norm();
                    if dist < cap.radius + self.wire_radius_m + SKIN_M && dist > 1e-12 {
                        add(q, d / dist, cap.radius + self.wire_radius_m);
                    }
                }
            }
        }
        body
    }

    fn inverse_mass_at(&self, p: &V3, n: &V3) -> f64 {
        let r = p - self.com_world();
        let rn = r.cross(n);
        let rm = self.pose.rotation.to_rotation_matrix();
        let iw_inv = rm.matrix() * self.inertia.try_inverse().unwrap_or_else(Matrix3::identity) * rm.matrix().transpose();
        1.0 / self.mass_kg + rn.dot(&(iw_inv * rn))
    }

    /// Applies point corrections computed at the same pose, averaged (Jacobi): the body moves by
    /// the mean of what each would do alone, so many simultaneous contacts (a needle lying flat)
    /// settle without rocking.
    fn correct_all(&mut self, corrections: &[(V3, V3)]) {
        if corrections.is_empty() {
            return;
        }
        let com = self.com_world();
        let rm = self.pose.rotation.to_rotation_matrix();
        let iw_inv = rm.matrix() * self.inertia.try_inverse().unwrap_or_else(Matrix3::identity) * rm.matrix().transpose();
        let mut dx = V3::zeros();
        let mut dtheta = V3::zeros();
        for (p, delta) in corrections {
            let len = delta.norm();
            if len < 1e-15 {
                continue;
            }
            let n = delta / len;
            let impulse = n * (len / self.inverse_mass_at(p, &n));
            dx += impulse / self.mass_kg;
            dtheta += iw_inv * (p - com).cross(&impulse);
        }
        let k = corrections.len() as f64;
        let c = self.com_world();
        self.pose.rotation = UnitQuaternion::from_scaled_axis(dtheta / k) * self.pose.rotation;
        let c_new = self.com_world();
        self.pose.translation.vector += c - c_new + dx / k;
    }

    /// Coulomb friction after the solve, from the normal force each contact carries now: the
    /// tangential motion of a pressed point since the start of the step is taken back as far as
    /// μ·F·h² (the displacement that force stops in a step) allows. After the solve rather than in
    /// it: a friction force proportional to a normal force that the same step changes feeds back
    /// on itself through the needle's turning, where the penalties' forces are large.
    fn apply_friction(&mut self, body: &RigidEnd, dt: f64) {
        for _ in 0..2 {
            let mut corr = Vec::new();
            for c in &body.contacts {
                let p = (self.pose * Point3::from(self.com + c.point_body)).coords;
                let pen = c.reach - (p - c.point).dot(&c.normal);
                if pen <= 0.0 || c.friction <= 0.0 {
                    continue;
                }
                let moved = p - c.anchor;
                let tangential = moved - c.normal * moved.dot(&c.normal);
                let l = tangential.norm();
                if l < 1e-15 {
                    continue;
                }
                let w = self.inverse_mass_at(&p, &(tangential / l));
                let cap = c.friction * c.stiffness_n_m * pen * dt * dt * w;
                corr.push((p, -tangential * (l.min(cap) / l)));
            }
            self.correct_all(&corr);
        }
    }

    /// Ends a step from the solved body: the pose, velocities and contact forces; returns this
    /// step's drag, the mean tangential slip over the tissue of the points touching it (m).
    pub fn finish(&mut self, body: &RigidEnd, dt: f64, env: &Environment) -> f64 {
        let rot = body.rot;
        let com_world = body.com;
        self.pose = Isometry3::from_parts(Translation3::from(com_world - rot * self.com), rot);
        if self.held.is_some() {
            self.v = V3::zeros();
            self.w = V3::zeros();
            self.in_contact = false;
            self.normal_force.iter_mut().for_each(|f| *f = 0.0);
            return 0.0;
        }
        self.apply_friction(body, dt);
        let com_world = self.com_world();
        let rot = self.pose.rotation;
        let c0 = (self.pose_start * Point3::from(self.com)).coords;
        self.v = (com_world - c0) / dt;
        self.w = (rot * self.pose_start.rotation.inverse()).scaled_axis() / dt;
        self.normal_force.iter_mut().for_each(|f| *f = 0.0);
        self.touching.iter_mut().for_each(|t| *t = false);
        for c in &body.contacts {
            let pen = body.penetration(c);
            if pen <= -1e-6 {
                continue;
            }
            let k = self.samples.iter().position(|s| (s - self.com - c.point_body).norm() < 1e-12).unwrap_or(0);
            self.normal_force[k] += c.stiffness_n_m * pen.max(0.0);
            self.touching[k] = true;
        }
        self.in_contact = self.touching.iter().any(|&t| t);
        if self.in_contact {
            // The wet tissue's film damps a needle lying on it (no rocking or spinning on a
            // contact that only the next step's friction would stop).
            self.w *= (-CONTACT_ANGULAR_DAMPING_PER_S * dt).exp();
            self.v *= (-CONTACT_LINEAR_DAMPING_PER_S * dt).exp();
        }
        let mut slip = 0.0;
        let mut count = 0;
        for k in 0..self.samples.len() {
            if !self.touching[k] {
                continue;
            }
            let a = (self.pose_start * Point3::from(self.samples[k])).coords;
            let b = self.point(k);
            let (_, n, surface) = env.distance(&b);
            if surface != Surface::Tissue {
                continue;
            }
            let m = b - a;
            slip += (m - n * m.dot(&n)).norm();
            count += 1;
        }
        if count == 0 { 0.0 } else { slip / count as f64 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rod::{Rod, RodMaterial};
    use crate::tissue::{HeightField, TissueConfig};

    fn env() -> Environment {
        Environment::new(HeightField::from_config(&TissueConfig::default()), vec![], &[])
    }

    fn needle_at(z: f64) -> Needle {
        Needle::new(0.036, 0.0004, 5e-5, 17, 0.4, V3::new(0.0, 0.0, z), -V3::x(), V3::z())
    }

    /// A needle on 1 cm of light thread lying along +x.
    fn with_thread(z: f64) -> (Needle, Rod) {
        let n = needle_at(z);
        let mat = RodMaterial { segment_m: 0.002, linear_density_kg_m: 4e-5, bending_stiffness_n_m2: 3e-7, axial_stiffness_n: 95.0, damping_per_s: 2.0 };
        let rod = Rod::new((0..6).map(|i| V3::new(0.002 * i as f64, 0.0, z)).collect(), mat, 0.0);
        (n, rod)
    }

    fn step(n: &mut Needle, rod: &mut Rod, e: &Environment, push: V3) -> f64 {
        let dt = 0.004;
        let g = V3::new(0.0, 0.0, -9.81);
        let mut body = n.begin_step(dt, g, None, e, &[]);
        body.com += push;
        body.pred_com += push;
        let y = rod.predict(dt, g);
        // the thread lies on the tissue plane z = 0 too
        let r = 0.0001;
        let planes: Vec<crate::rod::ContactPlane> = (1..rod.x.len())
            .filter(|&i| rod.x_start[i].z + rod.v[i].z * dt < r + 0.0005)
            .map(|i| crate::rod::ContactPlane { particle: i, point: V3::new(rod.x[i].x, rod.x[i].y, 0.0), normal: V3::z(), reach: r, stiffness_n_m: 1e4, friction: 0.3, anchor: rod.x_start[i], friction_limit_n: 0.0, pressed_before: false })
            .collect();
        rod.solve(dt, &y, &[], &planes, Some(&mut body), 2);
        rod.finish(dt);
        n.finish(&body, dt, e)
    }

    #[test]
    fn the_swage_is_where_it_was_put_and_the_arc_has_its_length() {
        let n = needle_at(0.01);
        assert!((n.swage() - V3::new(0.0, 0.0, 0.01)).norm() < 1e-12);
        let len: f64 = n.points().windows(2).map(|p| (p[1] - p[0]).norm()).sum();
        assert!((len - 0.036).abs() < 0.001, "{len}");
        assert!((n.tip() - n.swage()).norm() - 2.0 * n.radius_m < 1e-9);
        // Lying flat: every point at the swage's height.
        assert!(n.points().iter().all(|p| (p.z - 0.01).abs() < 1e-12));
    }

    #[test]
    fn a_dropped_needle_comes_to_rest_on_the_tissue_and_keeps_its_thread() {
        let e = env();
        let (mut n, mut rod) = with_thread(0.005);
        for _ in 0..400 {
            step(&mut n, &mut rod, &e, V3::zeros());
        }
        for p in n.points() {
            assert!((p.z - 0.0004).abs() < 5e-5, "{p:?}");
        }
        assert!(n.v.norm() < 1e-3 && n.in_contact, "v {}", n.v.norm());
        assert!((rod.x[0] - n.swage()).norm() < 1e-5, "the thread stays on the swage");
    }

    #[test]
    fn sliding_along_the_tissue_counts_as_drag_and_resting_does_not() {
        let e = env();
        let (mut n, mut rod) = with_thread(0.0004);
        for _ in 0..50 {
            step(&mut n, &mut rod, &e, V3::zeros());
        }
        let mut rest = 0.0;
        for _ in 0..50 {
            rest += step(&mut n, &mut rod, &e, V3::zeros());
        }
        assert!(rest < 1e-5, "at rest it does not drag: {rest}");
        let mut drag = 0.0;
        for _ in 0..100 {
            drag += step(&mut n, &mut rod, &e, V3::new(0.0001, 0.0, 0.0));
        }
        assert!(drag > 0.005, "pushed 10 mm over the tissue, counted {drag}");
    }
}
