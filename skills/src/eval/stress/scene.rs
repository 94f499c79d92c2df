//! One stress pair's ground truth, drawn from its seed: the calibration, the thread's 3D
//! centreline with the failure-prone features of docs/perception.md (Stress suite), its look
//! (width, contrast, background, image noise), occluders in front of it and the residual
//! vertical misalignment of the views.
//!
//! The thread is laid out in the left image first, where the features are defined, and then
//! given depth: a shape (a free arm, an arm ending at a border, a fold of 10–40° in the image or
//! a few pixels from a border, a hairpin, two strands side by side, or a bend outside the image
//! so that the strand leaves the view and comes back) whose arms wander with a smooth random
//! curvature, optionally with a loop that crosses the thread; then a depth profile along it
//! (137–220 mm, slopes |dz/ds| ≤ 0.7), back-projected through the left camera. Every point of
//! the centreline says whether both views see it ([`StressScene::visible`]).

use nalgebra::Vector3;

use reel_perception::calibration::{Calibration, RectifiedCamera};

use super::rng::Rng;
use crate::eval::misalignment::Misalignment;

/// Image size of the stress pairs (the dVRK endoscope's).
pub const WIDTH: i32 = 640;
pub const HEIGHT: i32 = 480;
/// Steps of the centreline in the left image (pixels).
const STEP_PX: f64 = 0.5;
/// Least length (pixels) of thread both views see, or the layout is drawn again.
const MIN_VISIBLE_PX: f64 = 150.0;

/// What a pair was made to test (a pair has one shape and any of the modifiers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Feature {
    /// A free strand.
    Plain,
    /// A fold of 10–40° between its arms, inside the image.
    AcuteFold,
    /// A fold of 10–40° whose tip is 1.5–5 px from a border.
    BorderFold,
    /// The class a real image failed on: a thin (1–2 px), low-contrast thread folding back at
    /// 15–25° with the fold's tip 1.5–5 px from the top border.
    ThinFoldAtTop,
    /// A 180° turn of 1.5–6 px radius (the strands touch or nearly).
    Hairpin,
    /// Two strands 5–14 px apart side by side for 60–200 px.
    Parallel,
    /// An end of the thread 1–5 px from a border (in the view where it is nearer).
    BorderTip,
    /// The strand leaves the view and comes back.
    LeavesView,
    /// The thread crosses itself.
    Crossing,
    /// 1–2 px wide (else 2–4 px).
    Thin,
    /// A fully covered pixel 26–40 grey levels darker than the background (else 50–140).
    LowContrast,
    /// A bright bar in front of the thread hides part of it.
    Occluded,
}

impl Feature {
    pub const ALL: [Feature; 12] = [
        Feature::Plain,
        Feature::AcuteFold,
        Feature::BorderFold,
        Feature::ThinFoldAtTop,
        Feature::Hairpin,
        Feature::Parallel,
        Feature::BorderTip,
        Feature::LeavesView,
        Feature::Crossing,
        Feature::Thin,
        Feature::LowContrast,
        Feature::Occluded,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Feature::Plain => "plain",
            Feature::AcuteFold => "acute_fold",
            Feature::BorderFold => "border_fold",
            Feature::ThinFoldAtTop => "thin_fold_at_top",
            Feature::Hairpin => "hairpin",
            Feature::Parallel => "parallel",
            Feature::BorderTip => "border_tip",
            Feature::LeavesView => "leaves_view",
            Feature::Crossing => "crossing",
            Feature::Thin => "thin",
            Feature::LowContrast => "low_contrast",
            Feature::Occluded => "occluded",
        }
    }
}

/// The background the thread lies on: a grey level with a gradient and a smooth texture.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Background {
    pub level: f64,
    /// Change of the level across the image (grey levels), along u and v.
    pub gradient: (f64, f64),
    /// Amplitude (grey levels) of the texture (blobs of about 16 px).
    pub texture: f64,
    #[serde(skip)]
    pub texture_seed: u64,
}

/// A bright bar in front of the thread (a fronto-parallel quad, left camera frame, mm).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Occluder {
    pub corners: [Vector3<f64>; 4],
    /// Its grey level.
    pub level: f64,
}

/// A stress pair's ground truth and look.
#[derive(Debug, Clone)]
pub struct StressScene {
    pub seed: u64,
    pub features: Vec<Feature>,
    pub calibration: Calibration,
    pub camera: RectifiedCamera,
    /// The thread's centreline (left camera frame, mm), about half a pixel apart in the left image.
    pub curve: Vec<Vector3<f64>>,
    pub width_px: f64,
    /// Grey levels a fully covered pixel is darker than the background.
    pub contrast: f64,
    /// Image noise σ (grey levels).
    pub noise_std: f64,
    pub background: Background,
    pub occluders: Vec<Occluder>,
    pub misalignment: Misalignment,
    /// Seeds of the two views' image noise.
    pub noise_seeds: (u64, u64),
    /// Index in `curve` of the layout's seed point: the end at a border, or the fold's apex.
    pub apex: usize,
}

/// A curve segment of the layout: `len` pixels with curvature κ(s) = bias + amp·sin(2πs/λ + φ).
#[derive(Debug, Clone, Copy)]
struct Seg {
    len: f64,
    bias: f64,
    amp: f64,
    wavelength: f64,
    phase: f64,
}

impl Seg {
    fn straight(len: f64) -> Self {
        Seg { len, bias: 0.0, amp: 0.0, wavelength: 1.0, phase: 0.0 }
    }
    fn arc(len: f64, curvature: f64) -> Self {
        Seg { len, bias: curvature, amp: 0.0, wavelength: 1.0, phase: 0.0 }
    }
    fn wander(rng: &mut Rng, len: f64) -> Self {
        Seg { len, bias: rng.range(-1.0, 1.0) / 400.0, amp: rng.range(0.0, 1.0) / 60.0, wavelength: rng.range(80.0, 300.0), phase: rng.range(0.0, std::f64::consts::TAU) }
    }
}

/// The points of an arm from `start` with `heading` (radians), following `segs`, `STEP_PX` apart
/// (the start included).
fn trace(start: (f64, f64), heading: f64, segs: &[Seg]) -> Vec<(f64, f64)> {
    let mut out = vec![start];
    let (mut p, mut h) = (start, heading);
    for seg in segs {
        let n = (seg.len / STEP_PX).round() as usize;
        for k in 0..n {
            let s = k as f64 * STEP_PX;
            let kappa = seg.bias + seg.amp * (std::f64::consts::TAU * s / seg.wavelength + seg.phase).sin();
            h += kappa * STEP_PX;
            p = (p.0 + STEP_PX * h.cos(), p.1 + STEP_PX * h.sin());
            out.push(p);
        }
    }
    out
}

/// A fold at `apex` (the outermost point of its centre line): arms leaving along `inward`
/// ± `opening`/2 (radians), joined by an arc of `radius` px; returns the path (arm A reversed,
/// the arc, arm B) and the index of the apex.
fn fold(apex: (f64, f64), inward: f64, opening: f64, radius: f64, arm_a: &[Seg], arm_b: &[Seg]) -> (Vec<(f64, f64)>, usize) {
    let (ha, hb) = (inward + 0.5 * opening, inward - 0.5 * opening);
    let c = (apex.0 + radius * inward.cos(), apex.1 + radius * inward.sin());
    let (na, nb) = (ha + std::f64::consts::FRAC_PI_2, hb - std::f64::consts::FRAC_PI_2);
    let pa = (c.0 + radius * na.cos(), c.1 + radius * na.sin());
    // the arc from na through inward + π to nb (the turn π − opening)
    let span = std::f64::consts::PI - opening;
    let n_arc = ((radius * span / STEP_PX).ceil() as usize).max(1);
    let arc: Vec<(f64, f64)> = (1..n_arc).map(|k| { let a = na + span * k as f64 / n_arc as f64; (c.0 + radius * a.cos(), c.1 + radius * a.sin()) }).collect();
    let pb = (c.0 + radius * nb.cos(), c.1 + radius * nb.sin());
    let a = trace(pa, ha, arm_a);
    let b = trace(pb, hb, arm_b);
    let mut path: Vec<(f64, f64)> = a.into_iter().rev().collect();
    let apex_at = path.len() + arc.len() / 2;
    path.extend(arc);
    path.extend(b);
    let apex_at = apex_at.min(path.len() - 1);
    (path, apex_at)
}

/// The four borders: top, bottom, left, right.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Border {
    Top,
    Bottom,
    Left,
    Right,
}

impl Border {
    fn random(rng: &mut Rng) -> Self {
        [Border::Top, Border::Bottom, Border::Left, Border::Right][rng.int(0, 3) as usize]
    }
    /// A point `dist` px inside the border (along the image's inside), at a random place along
    /// it away from the corners, and the inward direction (radians).
    fn point(self, rng: &mut Rng, dist: f64) -> ((f64, f64), f64) {
        let (w, h) = (WIDTH as f64, HEIGHT as f64);
        let along = |len: f64, rng: &mut Rng| rng.range(0.2 * len, 0.8 * len);
        match self {
            Border::Top => ((along(w, rng), dist), std::f64::consts::FRAC_PI_2),
            Border::Bottom => ((along(w, rng), h - 1.0 - dist), -std::f64::consts::FRAC_PI_2),
            Border::Left => ((dist, along(h, rng)), 0.0),
            Border::Right => ((w - 1.0 - dist, along(h, rng)), std::f64::consts::PI),
        }
    }
}

/// Two wandering arms of `len` px, the first `parallel` px of both the same (so that arms
/// leaving a hairpin side by side stay side by side), and an optional loop in one.
fn arms(rng: &mut Rng, len: (f64, f64), parallel: f64, with_loop: bool) -> (Vec<Seg>, Vec<Seg>) {
    let mut a = Vec::new();
    let mut b = Vec::new();
    if parallel > 0.0 {
        let s = Seg { len: parallel, bias: rng.range(-1.0, 1.0) / 1500.0, amp: 0.0, wavelength: 1.0, phase: 0.0 };
        a.push(s);
        b.push(s);
    }
    a.push(Seg::wander(rng, (len.0 - parallel).max(20.0)));
    b.push(Seg::wander(rng, (len.1 - parallel).max(20.0)));
    if with_loop {
        let radius = rng.range(12.0, 45.0);
        let turn = std::f64::consts::TAU * rng.range(0.85, 1.1);
        let arm = if rng.chance(0.5) { &mut a } else { &mut b };
        let at = arm.len().saturating_sub(1);
        let rest = arm[at];
        let first = Seg { len: rest.len * rng.range(0.2, 0.6), ..rest };
        let last = Seg { len: rest.len - first.len, ..rest };
        arm.splice(at..=at, [first, Seg::arc(radius * turn, rng.sign() / radius), Seg::straight(rng.range(5.0, 30.0)), last]);
    }
    (a, b)
}

/// True when the polyline crosses itself (segments more than a few steps apart intersect).
fn self_crosses(p: &[(f64, f64)]) -> bool {
    let q: Vec<(f64, f64)> = p.iter().step_by(4).copied().collect();
    let n = q.len();
    let cross = |a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)| {
        let o = |p: (f64, f64), q: (f64, f64), r: (f64, f64)| (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0);
        o(a, b, c) * o(a, b, d) < 0.0 && o(c, d, a) * o(c, d, b) < 0.0
    };
    for i in 0..n.saturating_sub(1) {
        for j in i + 4..n.saturating_sub(1) {
            if (q[i].0 - q[j].0).abs() < 4.0 && (q[i].1 - q[j].1).abs() < 4.0 && cross(q[i], q[i + 1], q[j], q[j + 1]) {
                return true;
            }
        }
    }
    false
}

impl StressScene {
    /// The pair of `seed` (the same seed, the same pair).
    pub fn generate(seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        for attempt in 0..200u64 {
            let mut r = Rng::new(rng.fork(attempt));
            if let Some(s) = Self::attempt(seed, &mut r) {
                return s;
            }
        }
        // every attempt left too little thread in view (never seen): a plain thread
        let mut r = Rng::new(seed ^ 0xFFFF);
        loop {
            if let Some(s) = Self::attempt_shape(seed, &mut r, Some(Feature::Plain)) {
                return s;
            }
        }
    }

    fn attempt(seed: u64, rng: &mut Rng) -> Option<Self> {
        Self::attempt_shape(seed, rng, None)
    }

    fn attempt_shape(seed: u64, rng: &mut Rng, force: Option<Feature>) -> Option<Self> {
        use std::f64::consts::PI;
        let deg = |d: f64| d.to_radians();
        // camera: a dVRK-like endoscope, mm
        let f = rng.range(820.0, 940.0);
        let (cx, cy) = (WIDTH as f64 / 2.0 + rng.range(-10.0, 10.0), HEIGHT as f64 / 2.0 + rng.range(-10.0, 10.0));
        let baseline = rng.range(4.5, 6.5);
        let z0 = rng.range(140.0, 210.0);
        let d0 = f * baseline / z0;
        let shape = force.unwrap_or_else(|| {
            let p = rng.unit();
            match p {
                _ if p < 0.12 => Feature::ThinFoldAtTop,
                _ if p < 0.26 => Feature::AcuteFold,
                _ if p < 0.40 => Feature::BorderFold,
                _ if p < 0.52 => Feature::Hairpin,
                _ if p < 0.62 => Feature::Parallel,
                _ if p < 0.76 => Feature::BorderTip,
                _ if p < 0.88 => Feature::LeavesView,
                _ => Feature::Plain,
            }
        });
        let mut features = vec![shape];
        let with_loop = rng.chance(0.25);
        let mut thin = rng.chance(0.4);
        let mut low = rng.chance(0.3);
        let occluded = rng.chance(0.2);
        let len = (rng.range(100.0, 450.0), rng.range(100.0, 450.0));
        let interior = |rng: &mut Rng, margin: f64| (rng.range(margin, WIDTH as f64 - margin), rng.range(margin, HEIGHT as f64 - margin));
        let (path, seed_at) = match shape {
            Feature::Plain => {
                let (a, _) = arms(rng, (len.0 + len.1, 0.0), 0.0, with_loop);
                let p = trace(interior(rng, 60.0), rng.range(-PI, PI), &a);
                (p, 0)
            }
            Feature::BorderTip => {
                let b = Border::random(rng);
                // 1–5 px from the border in the view where it is nearer (the right view for
                // the left border: it sees the thread d px further left)
                let dist = rng.range(1.0, 5.0) + if b == Border::Left { d0 } else { 0.0 };
                let (tip, inward) = b.point(rng, dist);
                let (a, _) = arms(rng, (len.0 + len.1, 0.0), 0.0, with_loop);
                (trace(tip, inward + rng.range(-deg(60.0), deg(60.0)), &a), 0)
            }
            Feature::AcuteFold | Feature::BorderFold | Feature::ThinFoldAtTop => {
                let (apex, inward) = match shape {
                    Feature::AcuteFold => (interior(rng, 80.0), rng.range(-PI, PI)),
                    Feature::ThinFoldAtTop => {
                        let d = rng.range(1.5, 5.0);
                        Border::Top.point(rng, d)
                    }
                    _ => {
                        let b = Border::random(rng);
                        let d = rng.range(1.5, 5.0) + if b == Border::Left { d0 } else { 0.0 };
                        b.point(rng, d)
                    }
                };
                let opening = if shape == Feature::ThinFoldAtTop { deg(rng.range(15.0, 25.0)) } else { deg(rng.range(10.0, 40.0)) };
                let tilt = if shape == Feature::AcuteFold { 0.0 } else { rng.range(-deg(30.0), deg(30.0)) };
                if shape == Feature::ThinFoldAtTop {
                    thin = true;
                    low = true;
                }
                let (a, b) = arms(rng, len, 0.0, with_loop);
                fold(apex, inward + tilt, opening, rng.range(0.0, 1.0), &a, &b)
            }
            Feature::Hairpin | Feature::Parallel => {
                let (apex, inward) = if rng.chance(0.3) {
                    let b = Border::random(rng);
                    let d = rng.range(1.5, 5.0) + if b == Border::Left { d0 } else { 0.0 };
                    b.point(rng, d)
                } else {
                    (interior(rng, 80.0), rng.range(-PI, PI))
                };
                let (radius, parallel) = if shape == Feature::Hairpin { (rng.range(1.5, 6.0), rng.range(10.0, 60.0)) } else { (rng.range(2.5, 7.0), rng.range(60.0, 200.0)) };
                let (a, b) = arms(rng, (len.0.max(parallel + 40.0), len.1.max(parallel + 40.0)), parallel, with_loop);
                fold(apex, inward + rng.range(-deg(20.0), deg(20.0)), 0.0, radius, &a, &b)
            }
            Feature::LeavesView => {
                let b = Border::random(rng);
                let radius = rng.range(8.0, 35.0);
                let out = -rng.range(5.0, 40.0);
                let (apex, inward) = b.point(rng, out);
                let (a, bb) = arms(rng, len, 0.0, with_loop);
                fold(apex, inward + rng.range(-deg(35.0), deg(35.0)), deg(rng.range(20.0, 120.0)), radius, &a, &bb)
            }
            _ => unreachable!("shapes only"),
        };
        // depth along the path from the seed point (the tip, the fold's apex): z(0) = z0
        let mut sigma = vec![0.0; path.len()];
        for i in seed_at + 1..path.len() {
            sigma[i] = sigma[i - 1] + (path[i].0 - path[i - 1].0).hypot(path[i].1 - path[i - 1].1);
        }
        for i in (0..seed_at).rev() {
            sigma[i] = sigma[i + 1] - (path[i].0 - path[i + 1].0).hypot(path[i].1 - path[i + 1].1);
        }
        let lateral = z0 / f; // mm per px at z0
        let slope = rng.range(-0.3, 0.3) * lateral;
        let wavelength = rng.range(200.0, 800.0);
        let amp = rng.range(0.0, 0.4) * lateral * wavelength / std::f64::consts::TAU;
        let phase = rng.range(0.0, std::f64::consts::TAU);
        let depth = |s: f64| (z0 + slope * s + amp * ((std::f64::consts::TAU * s / wavelength + phase).sin() - phase.sin())).clamp(90.0, 320.0);
        let curve: Vec<Vector3<f64>> = path.iter().zip(&sigma).map(|(&(u, v), &s)| { let z = depth(s); Vector3::new((u - cx) * z / f, (v - cy) * z / f, z) }).collect();
        let calibration = Calibration {
            source: format!("stress pair {seed}"),
            k1: nalgebra::Matrix3::new(f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0),
            k2: nalgebra::Matrix3::new(f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0),
            d1: vec![0.0; 5],
            d2: vec![0.0; 5],
            r: nalgebra::Matrix3::identity(),
            t: Vector3::new(-baseline, 0.0, 0.0),
            width: WIDTH,
            height: HEIGHT,
            unit_to_m: Some(1e-3),
        };
        let camera = RectifiedCamera { fx: f, fy: f, cx, cy, cx_right: cx, baseline, width: WIDTH, height: HEIGHT };
        // the misalignment: an affine field of at most ±1.5 px over the image and a small bend
        let mut misalignment = Misalignment { offset_px: rng.range(-0.8, 0.8), grad_u_px: rng.range(-0.8, 0.8), grad_v_px: rng.range(-0.8, 0.8), quad_u_px: rng.range(-0.2, 0.2) };
        let m = misalignment.max_abs(WIDTH, HEIGHT);
        if m > 1.5 {
            let k = 1.5 / m;
            misalignment = Misalignment { offset_px: misalignment.offset_px * k, grad_u_px: misalignment.grad_u_px * k, grad_v_px: misalignment.grad_v_px * k, quad_u_px: misalignment.quad_u_px * k };
        }
        let width_px = if thin { rng.range(1.0, 2.0) } else { rng.range(2.0, 4.0) };
        let contrast = if low { rng.range(26.0, 40.0) } else { rng.range(50.0, 140.0) };
        let noise_std = if low { rng.range(0.5, 1.5) } else { rng.range(0.5, 3.0) };
        let background = Background { level: rng.range(165.0, 215.0), gradient: (rng.range(-20.0, 20.0), rng.range(-20.0, 20.0)), texture: rng.range(0.0, 3.0), texture_seed: rng.fork(1) };
        let mut occluders = Vec::new();
        if occluded {
            // a bar across a point of the thread, 15–40 mm in front of it
            let i = rng.int(0, curve.len() as i64 - 1) as usize;
            let q = path[i];
            if q.0 >= 0.0 && q.1 >= 0.0 && q.0 < WIDTH as f64 && q.1 < HEIGHT as f64 {
                let zo = (curve[i].z - rng.range(15.0, 40.0)).max(60.0);
                let (ang, half_w, half_l) = (rng.range(-PI, PI), 0.5 * rng.range(14.0, 50.0), 900.0);
                let (du, dv) = (ang.cos(), ang.sin());
                let (nu, nv) = (-dv, du);
                let corner = |a: f64, b: f64| { let (u, v) = (q.0 + a * half_l * du + b * half_w * nu, q.1 + a * half_l * dv + b * half_w * nv); Vector3::new((u - cx) * zo / f, (v - cy) * zo / f, zo) };
                occluders.push(Occluder { corners: [corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)], level: rng.range(225.0, 250.0) });
            }
        }
        if thin {
            features.push(Feature::Thin);
        }
        if low {
            features.push(Feature::LowContrast);
        }
        if !occluders.is_empty() {
            features.push(Feature::Occluded);
        }
        let noise_seeds = (rng.fork(2), rng.fork(3));
        let scene = StressScene { seed, features, calibration, camera, curve, width_px, contrast, noise_std, background, occluders, misalignment, noise_seeds, apex: seed_at };
        // enough thread in view, and the features that came about tagged as well
        let vis = scene.visible();
        let seen: f64 = (1..vis.len()).filter(|&i| vis[i] && vis[i - 1]).map(|i| { let (a, b) = (scene.camera.project_left(&scene.curve[i]), scene.camera.project_left(&scene.curve[i - 1])); (a.0 - b.0).hypot(a.1 - b.1) }).sum();
        if seen < MIN_VISIBLE_PX {
            return None;
        }
        let mut scene = scene;
        let in_view_pieces = {
            let inside: Vec<bool> = scene.curve.iter().map(|p| scene.in_both_views(p)).collect();
            (1..inside.len()).filter(|&i| inside[i] && !inside[i - 1]).count() + usize::from(inside[0])
        };
        if in_view_pieces > 1 && !scene.features.contains(&Feature::LeavesView) {
            scene.features.push(Feature::LeavesView);
        }
        // a loop that opened up instead of crossing is no crossing
        if self_crosses(&path) {
            scene.features.push(Feature::Crossing);
        }
        scene.features.sort();
        scene.features.dedup();
        Some(scene)
    }

    /// The right view's pixel of a point as the misaligned camera shows it.
    pub fn project_right(&self, p: &Vector3<f64>) -> (f64, f64) {
        let (u, v) = self.camera.project_right(p);
        (u, v - self.misalignment.at(u, v, WIDTH, HEIGHT))
    }

    fn in_both_views(&self, p: &Vector3<f64>) -> bool {
        let inside = |(u, v): (f64, f64)| u >= 0.0 && v >= 0.0 && u <= (WIDTH - 1) as f64 && v <= (HEIGHT - 1) as f64;
        p.z > 0.0 && inside(self.camera.project_left(p)) && inside(self.project_right(p))
    }

    /// Whether both views see each point of the centreline (inside both images, in front of
    /// every occluder in both).
    pub fn visible(&self) -> Vec<bool> {
        let quads: Vec<([(f64, f64); 4], [(f64, f64); 4])> = self
            .occluders
            .iter()
            .map(|o| (o.corners.map(|c| self.camera.project_left(&c)), o.corners.map(|c| self.project_right(&c))))
            .collect();
        let inside_quad = |q: &[(f64, f64); 4], p: (f64, f64)| {
            let mut sign = 0.0f64;
            for k in 0..4 {
                let (a, b) = (q[k], q[(k + 1) % 4]);
                let c = (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0);
                if sign == 0.0 {
                    sign = c.signum();
                } else if c.signum() != sign {
                    return false;
                }
            }
            true
        };
        self.curve
            .iter()
            .map(|p| {
                if !self.in_both_views(p) {
                    return false;
                }
                let (l, r) = (self.camera.project_left(p), self.project_right(p));
                // half a width of margin: a partly hidden cross-section is not seen whole
                let m = 0.5 * self.width_px;
                !quads.iter().any(|(ql, qr)| [(0.0, 0.0), (m, 0.0), (-m, 0.0), (0.0, m), (0.0, -m)].iter().any(|o| inside_quad(ql, (l.0 + o.0, l.1 + o.1)) || inside_quad(qr, (r.0 + o.0, r.1 + o.1))))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_one_scene() {
        let (a, b) = (StressScene::generate(17), StressScene::generate(17));
        assert_eq!(a.curve, b.curve);
        assert_eq!(a.features, b.features);
        assert_ne!(StressScene::generate(18).curve, a.curve);
    }

    #[test]
    fn every_scene_has_thread_in_view_and_a_field_within_bounds() {
        for seed in 0..60 {
            let s = StressScene::generate(seed);
            assert!(s.visible().iter().filter(|v| **v).count() as f64 * STEP_PX >= MIN_VISIBLE_PX * 0.5, "seed {seed}");
            assert!(s.misalignment.max_abs(WIDTH, HEIGHT) <= 1.5 + 1e-9, "seed {seed}");
            assert!((1.0..=4.0).contains(&s.width_px));
            assert!(!s.features.is_empty());
        }
    }

    #[test]
    fn a_border_fold_has_its_tip_near_the_border() {
        let mut found = 0;
        for seed in 0..300 {
            let s = StressScene::generate(seed);
            if !s.features.contains(&Feature::ThinFoldAtTop) {
                continue;
            }
            found += 1;
            let top = s.camera.project_left(&s.curve[s.apex]).1;
            assert!((1.0..=5.5).contains(&top), "seed {seed}: the fold's tip at v = {top}");
            assert!(s.width_px <= 2.0 && s.contrast <= 40.0);
        }
        assert!(found >= 10, "only {found} of 300 pairs of the top-border class");
    }
}
