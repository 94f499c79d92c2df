//! Per-particle sleeping: the parts of the thread that lie still on a support are left out of
//! the implicit solve until something could move them, so a step costs in proportion to the
//! thread that moves (a jaw lifting one end of a 45 cm suture moves a few centimetres of it).
//!
//! A particle falls asleep after it has been slower than [`SLEEP_SPEED_M_S`] for
//! [`REST_S`] while touching a support (tissue, a prop, gauze) with no tool near it; asleep it
//! is a pinned particle of the rod ([`crate::rod::Rod::pinned`]). It wakes when
//! - a tool comes within [`TOOL_MARGIN_M`] of it or a jaw holds it;
//! - a particle within [`CHAIN_REACH`] along the chain moves faster than [`WAKE_SPEED_M_S`];
//! - static friction could no longer hold it. Friction is judged per *island*, a run of
//!   consecutive sleeping particles, as a rigid piece: the elastic force its awake neighbours
//!   exert on it plus its weight must stay inside the friction cone of its supports (μ times
//!   the island's normal load, on the mean support normal), or the whole island wakes. This
//!   is the condition under which a real thread starts to slide, so a taut thread being
//!   pulled drags its sleeping part along instead of being anchored by it. (Judged particle
//!   by particle it misfires: an awake neighbour hands a resting particle a micro-newton of its
//!   own balance through a stretch of 10 pm, about that particle's whole friction limit, and a
//!   dragged thread's resting far half woke and fell asleep again forever.) An island's end
//!   also wakes when its neighbour pulls it off the support (lifting peels the thread).
//!
//! Sleeping is on when the scene's `sim.sleep` is (the default), with the whole-thread sleep of
//! the world.

use nalgebra::Vector3;

use crate::rod::{ContactPlane, Rod};
use crate::tool::ToolShape;

type V3 = Vector3<f64>;

/// Slower than this a particle is still (m/s).
pub const SLEEP_SPEED_M_S: f64 = 1e-3;
/// A neighbour faster than this wakes a sleeping particle (m/s).
pub const WAKE_SPEED_M_S: f64 = 2e-3;
/// How long a particle must be still before it sleeps (s).
pub const REST_S: f64 = 0.25;
/// How far along the chain a moving particle wakes its neighbours (particles).
pub const CHAIN_REACH: usize = 3;
/// A tool this close to a particle's position (beyond the tool's bounding sphere) wakes it (m).
pub const TOOL_MARGIN_M: f64 = 0.005;
/// Static friction is trusted up to this share of its limit before an island is woken.
const FRICTION_SHARE: f64 = 0.8;
/// An island's end peels off the support when pulled away from it by this many of its own
/// weights beyond its weight.
const PEEL_WEIGHTS: f64 = 0.5;

/// The sleep state of each particle.
#[derive(Debug, Clone, Default)]
pub struct ParticleSleep {
    /// How long each awake particle has been still (s).
    still_s: Vec<f64>,
    /// The support of each sleeping particle: its contact normal and friction coefficient.
    support: Vec<Option<(V3, f64)>>,
}

impl ParticleSleep {
    /// How many particles sleep.
    pub fn sleeping(&self) -> usize {
        self.support.iter().filter(|s| s.is_some()).count()
    }

    /// Wakes every sleeping particle. Only the pins sleeping set are released: a particle
    /// pinned by whoever built the rod (a clamped end) stays pinned.
    pub fn wake_all(&mut self, rod: &mut Rod) {
        for (i, s) in self.support.iter_mut().enumerate() {
            if s.take().is_some() {
                rod.pinned[i] = false;
            }
        }
        self.still_s.iter_mut().for_each(|s| *s = 0.0);
    }

    /// After a step: wakes the particles something could move, then puts to sleep those that
    /// have been still on a support long enough. `held[i]`: a jaw holds particle i; `planes`:
    /// the step's contacts (the supports); `gravity_m_s2` its magnitude.
    pub fn update(&mut self, rod: &mut Rod, held: &[bool], planes: &[ContactPlane], shapes: &[ToolShape; 2], gravity_m_s2: f64, dt: f64) {
        let n = rod.len();
        self.still_s.resize(n, 0.0);
        self.support.resize(n, None);
        let bounds = [shapes[0].bounds(), shapes[1].bounds()];
        let near_tool = |p: &V3| bounds.iter().any(|(c, r)| (p - c).norm() < r + TOOL_MARGIN_M);
        // Speeds of the awake particles, as they were at the end of this step.
        let moving: Vec<bool> = (0..n).map(|i| !rod.pinned[i] && rod.v[i].norm() > WAKE_SPEED_M_S).collect();
        let mut wake = vec![false; n];
        for i in 0..n {
            if self.support[i].is_none() {
                continue;
            }
            let lo = i.saturating_sub(CHAIN_REACH);
            let hi = (i + CHAIN_REACH).min(n - 1);
            if held[i] || near_tool(&rod.x[i]) || (lo..=hi).any(|j| moving[j]) {
                wake[i] = true;
            }
        }
        // Static friction, per island of consecutive sleeping particles (see the module doc).
        let weight = |i: usize| V3::new(0.0, 0.0, -rod.mass[i] * gravity_m_s2);
        let mut a = 0;
        while a < n {
            if self.support[a].is_none() {
                a += 1;
                continue;
            }
            let mut b = a;
            while b + 1 < n && self.support[b + 1].is_some() {
                b += 1;
            }
            // the island's load, mean support normal and mass-weighted friction coefficient
            let (mut load, mut normal, mut mass, mut mu_mass) = (rod.external_force(a, b), V3::zeros(), 0.0, 0.0);
            for i in a..=b {
                let (n_i, mu_i) = self.support[i].expect("an island's particles sleep");
                load += weight(i);
                normal += n_i;
                mass += rod.mass[i];
                mu_mass += rod.mass[i] * mu_i;
            }
            let normal = normal.try_normalize(1e-12).unwrap_or(V3::z());
            let mu = mu_mass / mass;
            let press = -load.dot(&normal);
            let tangential = (load + normal * press).norm();
            let slides = press <= 0.0 || tangential > FRICTION_SHARE * mu * press;
            // An end of the island peels off when its neighbour pulls it away from the support
            // by more than its own weight (by [`PEEL_WEIGHTS`] of it: the smaller forces are the
            // awake neighbour's own balance, carried through the stiff stretch).
            let peels = |i: usize| {
                let (n_i, _) = self.support[i].expect("an island's particles sleep");
                -(rod.elastic_force(i) + weight(i)).dot(&n_i) < -PEEL_WEIGHTS * rod.mass[i] * gravity_m_s2
            };
            if slides {
                wake[a..=b].iter_mut().for_each(|w| *w = true);
            } else {
                if a > 0 && peels(a) {
                    wake[a] = true;
                }
                if b + 1 < n && peels(b) {
                    wake[b] = true;
                }
            }
            a = b + 1;
        }
        for i in 0..n {
            if wake[i] {
                self.support[i] = None;
                self.still_s[i] = 0.0;
                rod.pinned[i] = false;
            }
        }
        // Supports of this step, by particle (the last plane of a particle wins; tools are
        // never a support, as no tool may be near a sleeping particle).
        let mut support: Vec<Option<(V3, f64)>> = vec![None; n];
        for c in planes {
            if c.penetration(&rod.x[c.particle]) > -1e-6 {
                support[c.particle] = Some((c.normal, c.friction));
            }
        }
        for i in 0..n {
            if rod.pinned[i] {
                continue;
            }
            let still = rod.v[i].norm() < SLEEP_SPEED_M_S && support[i].is_some() && !held[i] && !near_tool(&rod.x[i]);
            self.still_s[i] = if still { self.still_s[i] + dt } else { 0.0 };
            if self.still_s[i] >= REST_S {
                self.support[i] = support[i];
                rod.pinned[i] = true;
                rod.v[i] = V3::zeros();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rod::RodMaterial;

    #[test]
    fn waking_releases_the_sleeping_particles_only() {
        let mat = RodMaterial { segment_m: 0.002, linear_density_kg_m: 4e-5, bending_stiffness_n_m2: 3e-7, axial_stiffness_n: 95.0, damping_per_s: 2.0 };
        let pts: Vec<V3> = (0..5).map(|i| V3::new(0.002 * i as f64, 0.0, 0.0)).collect();
        let mut rod = Rod::new(pts, mat, 0.0);
        rod.pinned[4] = true; // an end clamped by whoever built the rod
        let mut sleep = ParticleSleep { still_s: vec![0.0; 5], support: vec![None; 5] };
        sleep.support[1] = Some((V3::z(), 0.3));
        rod.pinned[1] = true; // asleep on its support
        sleep.wake_all(&mut rod);
        assert_eq!(rod.pinned, vec![false, false, false, false, true]);
        assert_eq!(sleep.sleeping(), 0);
    }
}
