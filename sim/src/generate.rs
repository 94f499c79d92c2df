//! Scene generator for the paper's four setups (docs/method.md §8):
//!
//! | setup | visible thread | elevation above tissue | overlaps | occluders |
//! |---|---|---|---|---|
//! | Easy | 30–50 mm | highest point ≥ 10 mm (draped over a phantom) | none | none |
//! | Medium | 50–90 mm | < 10 mm | none | none |
//! | Hard | 50–180 mm | < 10 mm | 1–2 loops / crossings | none |
//! | Occlusion | 50–180 mm | < 10 mm | sometimes | 1–2 gauze pieces over thread (and needle) |
//!
//! The thread starts at the needle inside the camera view, wanders for its visible length
//! while staying in view (curvature random walk, steered away from the image border; loops
//! are deliberate curls), then leaves the view and lies off-camera for the rest of its 45 cm.
//! Where the path crosses itself the later strand is lifted over the earlier one
//! ([`lift_crossings`]) so the physics starts without interpenetration; Medium, Hard and
//! Occlusion threads also arch off the tissue in one or two places (a suture keeps the coils of
//! its packet: the thread's memory holds the arches up), Easy threads drape over a phantom.
//! Loading a scene then lets it settle. Deterministic per seed.
//!
//! | setup | elevation of the highest point |
//! |---|---|
//! | Easy | ≥ 10 mm (the phantom's top) |
//! | Medium, Hard, Occlusion | < 10 mm (arches of 1.5–8 mm, crossings, small phantoms) |

use std::fmt;
use std::str::FromStr;

use nalgebra::{Point3, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use reel_geometry::frames::look_at_camera;
use reel_robot::interface::StereoCalibration;
use crate::scene::{BumpConfig, GauzeConfig, PropConfig, SceneConfig, ThreadConfig};
use crate::tissue::HeightField;

/// The paper's setups.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Setup {
    Easy,
    Medium,
    Hard,
    Occlusion,
}

impl Setup {
    pub const ALL: [Setup; 4] = [Setup::Easy, Setup::Medium, Setup::Hard, Setup::Occlusion];
    pub fn name(self) -> &'static str {
        match self {
            Setup::Easy => "easy",
            Setup::Medium => "medium",
            Setup::Hard => "hard",
            Setup::Occlusion => "occlusion",
        }
    }
    /// Range of the visible thread length (m).
    pub fn visible_length_m(self) -> (f64, f64) {
        match self {
            Setup::Easy => (0.03, 0.05),
            Setup::Medium => (0.05, 0.09),
            Setup::Hard | Setup::Occlusion => (0.05, 0.18),
        }
    }
}

impl fmt::Display for Setup {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown setup name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown setup `{0}` (expected easy, medium, hard or occlusion)")]
pub struct UnknownSetup(pub String);

impl FromStr for Setup {
    type Err = UnknownSetup;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Setup::ALL.into_iter().find(|x| x.name().eq_ignore_ascii_case(s)).ok_or_else(|| UnknownSetup(s.to_string()))
    }
}

/// Generation failed (no valid path found for this seed within the attempt budget).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("could not generate a {setup} scene for seed {seed} after {attempts} attempts")]
pub struct GenerateError {
    pub setup: Setup,
    pub seed: u64,
    pub attempts: usize,
}

/// Projects world points with the scene's default camera to test visibility.
struct View {
    cam_t_world: nalgebra::Isometry3<f64>,
    cal: StereoCalibration,
}

impl View {
    fn new(scene: &SceneConfig) -> View {
        let c = &scene.camera;
        let w_t_c = look_at_camera(Point3::from(c.eye_m), Point3::from(c.target_m), Vector3::y()).unwrap_or_else(nalgebra::Isometry3::identity);
        View {
            cam_t_world: w_t_c.inverse(),
            cal: c.calibration(),
        }
    }
    /// Distance (px) inside the left image border, negative outside.
    fn inside_px(&self, p: &Vector3<f64>) -> f64 {
        let pc = self.cam_t_world * Point3::from(*p);
        match self.cal.project_left(&pc) {
            Some((u, v)) => u.min(v).min(self.cal.width_px as f64 - 1.0 - u).min(self.cal.height_px as f64 - 1.0 - v),
            None => -1e9,
        }
    }
    /// Also inside the right image.
    fn inside_both_px(&self, p: &Vector3<f64>) -> f64 {
        let pc = self.cam_t_world * Point3::from(*p);
        let r = match self.cal.project_right(&pc) {
            Some((u, v)) => u.min(v).min(self.cal.width_px as f64 - 1.0 - u).min(self.cal.height_px as f64 - 1.0 - v),
            None => -1e9,
        };
        self.inside_px(p).min(r)
    }
}

/// Lifts later strands over earlier ones where a path (sampled densely, ≤ 0.5 mm) comes
/// within `2·radius_m` of itself horizontally, with a gentle ramp; `base_z` gives the height
/// of a single strand resting at each point.
pub fn lift_crossings(xy: &[Vector2<f64>], base_z: &[f64], radius_m: f64) -> Vec<f64> {
    let n = xy.len();
    let mut s = vec![0.0; n];
    for k in 1..n {
        s[k] = s[k - 1] + (xy[k] - xy[k - 1]).norm();
    }
    let clear = 2.0 * radius_m + 0.0002;
    let mut z = base_z.to_vec();
    // Greedy in path order: each point rests on the highest earlier strand below it.
    let mut need = vec![0.0f64; n];
    for k in 0..n {
        let mut top = z[k];
        for j in 0..k {
            if s[k] - s[j] < 0.006 {
                break;
            }
            if (xy[k] - xy[j]).norm() < clear {
                top = top.max(z[j] + clear);
            }
        }
        need[k] = top - base_z[k];
        if need[k] > 0.0 {
            // Provisional height so later strands stack on this one.
            z[k] = top;
        }
    }
    // Ramp: each point is at least (need_j − slope·|s_k − s_j|).
    let slope = 0.25;
    let reach = 0.008;
    let mut out = base_z.to_vec();
    for k in 0..n {
        let mut lift = need[k];
        let mut j = k;
        while j > 0 && s[k] - s[j - 1] < reach {
            j -= 1;
            lift = lift.max(need[j] - slope * (s[k] - s[j]));
        }
        let mut j = k;
        while j + 1 < n && s[j + 1] - s[k] < reach {
            j += 1;
            lift = lift.max(need[j] - slope * (s[j] - s[k]));
        }
        out[k] = base_z[k] + lift.max(0.0);
    }
    out
}

/// Smooths a height profile (sampled every `ds` along the path) so that it has no corners —
/// the thread keeps its initial shape as its rest shape, and a drape over a phantom or a lift
/// over a strand must be a smooth bend, as a real suture's — while staying at or above
/// `floor` (where the thread rests on something): repeated Gaussian smoothing (σ = 2 mm) and
/// clamping.
pub fn smooth_above(z: &[f64], floor: &[f64], ds: f64) -> Vec<f64> {
    let sigma = 0.002 / ds;
    let half = (3.0 * sigma).ceil() as isize;
    let w: Vec<f64> = (-half..=half).map(|k| (-(k as f64).powi(2) / (2.0 * sigma * sigma)).exp()).collect();
    let n = z.len() as isize;
    let mut out = z.to_vec();
    for _ in 0..6 {
        let prev = out.clone();
        for i in 0..n {
            let (mut acc, mut sum) = (0.0, 0.0);
            for (k, wk) in (-half..=half).zip(&w) {
                let j = (i + k).clamp(0, n - 1) as usize;
                acc += prev[j] * wk;
                sum += wk;
            }
            out[i as usize] = (acc / sum).max(floor[i as usize]);
        }
    }
    out
}

/// Horizontal self-crossings of a polyline (pairs of points farther than 6 mm along the path
/// but closer than `d` horizontally), counted once per crossing region.
pub fn count_crossings(xy: &[Vector2<f64>], d: f64) -> usize {
    let n = xy.len();
    let mut s = vec![0.0; n];
    for k in 1..n {
        s[k] = s[k - 1] + (xy[k] - xy[k - 1]).norm();
    }
    let mut count = 0;
    let mut last_k = f64::NEG_INFINITY;
    for k in 0..n {
        let hit = (0..k).any(|j| s[k] - s[j] > 0.006 && (xy[k] - xy[j]).norm() < d);
        if hit && s[k] - last_k > 0.006 {
            count += 1;
        }
        if hit {
            last_k = s[k];
        }
    }
    count
}

/// Generates a scene of `setup` for `seed`.
pub fn generate(setup: Setup, seed: u64) -> Result<SceneConfig, GenerateError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_0000 ^ (setup as u64) << 32);
    let attempts = 3000;
    for _ in 0..attempts {
        if let Some(scene) = attempt(setup, seed, &mut rng) {
            return Ok(scene);
        }
    }
    Err(GenerateError { setup, seed, attempts })
}

fn attempt(setup: Setup, seed: u64, rng: &mut ChaCha8Rng) -> Option<SceneConfig> {
    let mut scene = SceneConfig::from_yaml("thread:\n  path_m: [[0, 0, 0.001], [0.01, 0, 0.001]]\n", "generator").ok()?;
    scene.name = format!("{}-{seed}", setup.name());
    scene.setup = Some(setup.name().to_string());
    scene.sim.seed = seed;
    scene.tissue.texture_seed = Some(seed);
    scene.tissue.slope = [rng.random_range(-0.05..0.05), rng.random_range(-0.05..0.05)];
    let nb = rng.random_range(2..=4);
    scene.tissue.bumps = (0..nb)
        .map(|_| BumpConfig {
            center_m: [rng.random_range(-0.06..0.06), rng.random_range(-0.05..0.05)],
            height_m: rng.random_range(-0.002..0.003),
            radius_m: rng.random_range(0.01..0.025),
        })
        .collect();
    let hf = HeightField::from_config(&scene.tissue);
    let view = View::new(&scene);
    let r = scene.thread.radius_m();
    let ds = 0.0005;

    let on = |p: &Vector2<f64>| Vector3::new(p.x, p.y, hf.height(p.x, p.y));
    let (lo, hi) = setup.visible_length_m();
    let l_vis = rng.random_range(lo..hi);
    // Exit point on the view border, then the needle within reach of it, well inside.
    let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let dir_e = Vector2::new(phi.cos(), phi.sin());
    let center = Vector2::new(scene.camera.target_m[0], scene.camera.target_m[1]);
    let mut exit = center;
    while view.inside_both_px(&on(&(exit + dir_e * 0.0005))) > 4.0 && (exit - center).norm() < 0.15 {
        exit += dir_e * 0.0005;
    }
    let d0 = l_vis * rng.random_range(0.35..0.7);
    let mut p0 = None;
    for _ in 0..50 {
        let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let cand = exit + Vector2::new(a.cos(), a.sin()) * d0;
        if view.inside_both_px(&on(&cand)) > 90.0 {
            p0 = Some(cand);
            break;
        }
    }
    let p0 = p0?;
    let loops = match setup {
        Setup::Hard => rng.random_range(1..=2),
        Setup::Occlusion => rng.random_range(0..=1),
        _ => 0,
    };
    // Loop curls: (start arc length, radius).
    let mut curls: Vec<(f64, f64, f64)> = Vec::new();
    for k in 0..loops {
        let rad = rng.random_range(0.006..0.012);
        let start = l_vis * (0.15 + 0.6 * (k as f64 + rng.random_range(0.0..1.0)) / loops as f64);
        // A bit more than a full turn, so the loop crosses the incoming strand at an angle.
        let turns = rng.random_range(1.15..1.3);
        if start + std::f64::consts::TAU * rad * turns < l_vis - 0.01 {
            curls.push((start, rad, turns));
        }
    }
    if loops > 0 && curls.is_empty() && setup == Setup::Hard {
        return None;
    }
    let mut heading: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let wrap = |mut d: f64| {
        while d > std::f64::consts::PI {
            d -= std::f64::consts::TAU;
        }
        while d < -std::f64::consts::PI {
            d += std::f64::consts::TAU;
        }
        d
    };
    let mut kappa = 0.0f64;
    let kmax = 1.0 / 0.02;
    let mut xy = vec![p0];
    let total = scene.thread.length_m + 0.01;
    let mut s = 0.0;
    let mut exited = false;
    let mut s_exit = 0.0;
    while s < total {
        let p = *xy.last()?;
        let in_curl = curls.iter().find(|(c0, rad, turns)| s >= *c0 && s < c0 + std::f64::consts::TAU * rad * turns).map(|c| c.1);
        let inside = view.inside_both_px(&on(&p));
        if s < l_vis {
            if let Some(rad) = in_curl {
                kappa = 1.0 / rad * if kappa < 0.0 { -1.0 } else { 1.0 };
            } else {
                kappa += rng.random_range(-1.0..1.0) * 6.0;
                kappa = kappa.clamp(-kmax, kmax);
                let to_e = exit - p;
                let remaining = l_vis - s;
                let curl_ahead = curls.iter().any(|(c0, _, _)| *c0 > s);
                if !curl_ahead && to_e.norm() > 0.8 * remaining {
                    // Home in on the exit point so the visible length is l_vis.
                    let diff = wrap(to_e.y.atan2(to_e.x) - heading);
                    kappa = (diff * 120.0).clamp(-kmax * 2.0, kmax * 2.0);
                } else if inside < 110.0 {
                    // Steer towards the view centre.
                    let to_c = center - p;
                    let want = to_c.y.atan2(to_c.x);
                    let mut diff = want - heading;
                    while diff > std::f64::consts::PI {
                        diff -= std::f64::consts::TAU;
                    }
                    while diff < -std::f64::consts::PI {
                        diff += std::f64::consts::TAU;
                    }
                    kappa = diff.signum() * kmax;
                }
            }
            if inside < 15.0 && l_vis - s > 0.01 {
                return None;
            }
        } else {
            // Leave the view and stay out of it, on the tissue.
            let from_c = p - center;
            let want = from_c.y.atan2(from_c.x);
            let mut diff = want - heading;
            while diff > std::f64::consts::PI {
                diff -= std::f64::consts::TAU;
            }
            while diff < -std::f64::consts::PI {
                diff += std::f64::consts::TAU;
            }
            let border = 0.17;
            if p.x.abs() > border || p.y.abs() > border {
                // Turn along the border (keep circling outside the view).
                kappa = kmax * 1.5 * if diff >= 0.0 { -1.0 } else { 1.0 };
            } else if !exited {
                kappa = (diff * 40.0).clamp(-kmax, kmax);
            } else {
                kappa = (kappa + rng.random_range(-1.0..1.0) * 4.0).clamp(-kmax / 2.0, kmax / 2.0);
            }
            if inside < 0.0 {
                if !exited {
                    s_exit = s;
                }
                exited = true;
            } else if exited {
                return None; // came back into view
            }
            if p.x.abs() > 0.19 || p.y.abs() > 0.19 {
                return None;
            }
        }
        heading += kappa * ds;
        xy.push(p + Vector2::new(heading.cos(), heading.sin()) * ds);
        s += ds;
    }
    // The thread leaves the view after its visible length (within the setup's range).
    if !exited || s_exit < lo + 0.002 || s_exit > hi - 0.003 {
        return None;
    }
    // Visible part really is l_vis (the path leaves the image right after).
    let n_vis = (l_vis / ds) as usize;
    let crossings_vis = count_crossings(&xy[..n_vis.min(xy.len())], 2.0 * r + 0.0003);
    match setup {
        Setup::Easy | Setup::Medium if crossings_vis > 0 => return None,
        Setup::Hard if crossings_vis == 0 => return None,
        _ => {}
    }
    // Needle clearance: the needle (radius ≈ 11.5 mm) must not sit on the thread.
    let rad_n = scene.needle.arc_length_m / std::f64::consts::PI;
    let dir0 = (xy[1] - xy[0]).normalize();
    let left = Vector2::new(-dir0.y, dir0.x);
    scene.needle.curls_left = rng.random_bool(0.5);
    // The arc leaves the swage backwards (against the thread) and curls to its own left, so
    // its centre lies to the right of the thread's direction when `curls_left`.
    let nc = xy[0] - left * rad_n * if scene.needle.curls_left { 1.0 } else { -1.0 };
    if xy.iter().skip(30).any(|p| ((p - nc).norm() - rad_n).abs() < 0.002 || (p - nc).norm() < rad_n) {
        return None;
    }
    let needle_center3 = on(&nc);
    if view.inside_both_px(&needle_center3) < 60.0 {
        return None;
    }

    // Props and gauze.
    let mut props = Vec::new();
    let prop_r = match setup {
        Setup::Easy => Some(rng.random_range(0.0055..0.007)),
        Setup::Medium if rng.random_bool(0.5) => Some(rng.random_range(0.002..0.0038)),
        Setup::Hard if rng.random_bool(0.3) => Some(rng.random_range(0.002..0.0038)),
        _ => None,
    };
    if let Some(pr) = prop_r {
        let k = ((l_vis * rng.random_range(0.5..0.8)) / ds) as usize;
        let k = k.min(n_vis.saturating_sub(1)).max(1);
        let d = (xy[k + 1] - xy[k - 1]).normalize();
        let perp = Vector2::new(-d.y, d.x);
        let half = 0.02;
        let (a, b) = (xy[k] - perp * half, xy[k] + perp * half);
        // Keep it away from the needle and from other strands of the visible thread.
        if (xy[k] - nc).norm() < rad_n + pr + 0.01 {
            return None;
        }
        // The draped part must be well inside the view.
        if view.inside_both_px(&on(&xy[k])) < 40.0 {
            return None;
        }
        let seg_d = |p: &Vector2<f64>| {
            let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
            (p - (a + (b - a) * t)).norm()
        };
        let sk = k as f64 * ds;
        if xy.iter().enumerate().any(|(j, p)| ((j as f64 * ds) - sk).abs() > 0.02 && seg_d(p) < pr + 0.004) {
            return None;
        }
        props.push(PropConfig {
            from_m: [a.x, a.y, hf.height(a.x, a.y) + pr],
            to_m: [b.x, b.y, hf.height(b.x, b.y) + pr],
            radius_m: pr,
            color_rgb: [140, 165, 200],
        });
    }
    let mut gauze = Vec::new();
    if setup == Setup::Occlusion {
        let ng = rng.random_range(1..=2);
        for g in 0..ng {
            let frac = if g == 0 { rng.random_range(0.3..0.8) } else { rng.random_range(0.0..0.15) };
            let k = ((l_vis * frac) / ds) as usize;
            let c = xy[k.min(n_vis - 1)];
            let size = [rng.random_range(0.014..0.024), rng.random_range(0.012..0.02)];
            gauze.push(GauzeConfig { center_m: [c.x, c.y], size_m: size, yaw_rad: rng.random_range(0.0..std::f64::consts::PI), lift_m: 0.0025 });
        }
    }

    // Heights: resting on the tissue (or prop), lifted over earlier strands.
    let base: Vec<f64> = xy
        .iter()
        .map(|p| {
            let mut z = hf.height(p.x, p.y) + r + 0.0001;
            for pr in &props {
                let a = Vector3::from(pr.from_m);
                let b = Vector3::from(pr.to_m);
                let ab = b - a;
                let q = Vector3::new(p.x, p.y, 0.0);
                let t = (((q - a).xy()).dot(&ab.xy()) / ab.xy().norm_squared()).clamp(0.0, 1.0);
                let c = a + ab * t;
                let dh = (q.xy() - c.xy()).norm();
                let rr = pr.radius_m + r + 0.0002;
                if dh < rr {
                    z = z.max(c.z + (rr * rr - dh * dh).sqrt());
                }
            }
            z
        })
        .collect();
    // Over a phantom the thread spans down to the tissue over its elastic length instead of
    // hugging the phantom's sides (crate::drape).
    let base = if props.is_empty() {
        base
    } else {
        let rest: Vec<f64> = xy.iter().map(|p| hf.height(p.x, p.y) + r + 0.0001).collect();
        let h: Vec<f64> = base.iter().zip(&rest).map(|(z, t)| z - t).collect();
        let supported: Vec<bool> = h.iter().map(|h| *h > 1e-9).collect();
        let span = scene.thread.properties().map_or(0.0, |p| crate::drape::elastic_length_m(p.bending_stiffness_n_m2, p.linear_density_kg_m, -crate::world::GRAVITY.z));
        crate::drape::span_supports(&h, &supported, ds, span).iter().zip(&rest).map(|(h, t)| h + t).collect()
    };
    // Arches: a suture is not glued to the tissue — its memory of the packet's coils lifts
    // stretches of it off the surface. Medium, Hard and Occlusion threads arch 1.5–8 mm high over
    // 12–25 mm (their highest point stays under 10 mm); Easy threads are lifted by the phantom.
    let mut base = base;
    if setup != Setup::Easy {
        let arches = rng.random_range(1..=2);
        for _ in 0..arches {
            let span = rng.random_range(0.012..0.025);
            let height = rng.random_range(0.0015..0.008);
            let s0 = l_vis * rng.random_range(0.15..0.8) - span / 2.0;
            for (k, z) in base.iter_mut().enumerate() {
                let sk = k as f64 * ds;
                if sk > s0 && sk < s0 + span {
                    *z += height * (std::f64::consts::PI * (sk - s0) / span).sin().powi(2);
                }
            }
        }
    }
    // Convex parts (a drape's top, a lift over a strand) stay, concave corners fill in.
    let lifted = lift_crossings(&xy, &base, r);
    let z = smooth_above(&lifted, &lifted, ds);
    let highest = xy.iter().zip(&z).take(n_vis).map(|(p, z)| z - r - hf.height(p.x, p.y)).fold(0.0, f64::max);
    match setup {
        Setup::Easy if highest < 0.010 => return None,
        Setup::Medium | Setup::Hard | Setup::Occlusion if highest >= 0.0098 => return None,
        _ => {}
    }
    // Keep 1 mm resolution in the file (the loader resamples to the segment length).
    let step = 2;
    let mut path: Vec<[f64; 3]> = xy.iter().zip(&z).step_by(step).map(|(p, z)| [round6(p.x), round6(p.y), round6(*z + 0.000001)]).collect();
    if let (Some(lp), Some(lz)) = (xy.last(), z.last()) {
        path.push([round6(lp.x), round6(lp.y), round6(*lz + 0.000001)]);
    }
    scene.thread = ThreadConfig { path_m: path, ..scene.thread.clone() };
    scene.props = props;
    scene.gauze = gauze;
    // Readable numbers (µm / µrad resolution) in the file.
    let r6 = |v: &mut f64| *v = round6(*v);
    scene.tissue.slope.iter_mut().for_each(r6);
    for b in &mut scene.tissue.bumps {
        b.center_m.iter_mut().for_each(r6);
        r6(&mut b.height_m);
        r6(&mut b.radius_m);
    }
    for p in &mut scene.props {
        p.from_m.iter_mut().chain(p.to_m.iter_mut()).for_each(r6);
        r6(&mut p.radius_m);
    }
    for g in &mut scene.gauze {
        g.center_m.iter_mut().chain(g.size_m.iter_mut()).for_each(r6);
        r6(&mut g.yaw_rad);
    }
    scene.validate().ok()?;
    Some(scene)
}

fn round6(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setups_parse() {
        assert_eq!("Hard".parse::<Setup>().unwrap(), Setup::Hard);
        assert!("extreme".parse::<Setup>().is_err());
    }

    #[test]
    fn lift_puts_the_later_strand_on_top() {
        // A figure crossing: along x, then back along y through the same point.
        let mut xy = Vec::new();
        for k in 0..=80 {
            xy.push(Vector2::new(-0.02 + k as f64 * 0.0005, 0.0));
        }
        for k in 0..=40 {
            let th = std::f64::consts::PI * k as f64 / 40.0;
            xy.push(Vector2::new(0.02 + 0.01 * th.sin(), 0.01 - 0.01 * th.cos()));
        }
        for k in 0..=80 {
            xy.push(Vector2::new(0.02 - k as f64 * 0.0005, 0.02 - k as f64 * 0.0005));
        }
        let base = vec![0.0003; xy.len()];
        let z = lift_crossings(&xy, &base, 0.00025);
        let (k_upper, _) = xy.iter().enumerate().skip(125).min_by(|a, b| a.1.norm().partial_cmp(&b.1.norm()).unwrap()).unwrap();
        assert!(z[k_upper] >= 0.0003 + 0.0005, "upper strand lifted: {}", z[k_upper]);
        assert!((z[40] - 0.0003).abs() < 1e-12, "lower strand untouched");
        assert_eq!(count_crossings(&xy, 0.0008), 1);
    }

    #[test]
    fn every_setup_generates_valid_deterministic_scenes() {
        for setup in Setup::ALL {
            let a = generate(setup, 11).unwrap();
            let b = generate(setup, 11).unwrap();
            assert_eq!(a, b, "{setup} must be deterministic");
            assert!(a.validate().is_ok());
            match setup {
                Setup::Easy => assert_eq!(a.props.len(), 1),
                Setup::Occlusion => assert!(!a.gauze.is_empty()),
                _ => {}
            }
        }
    }
}
