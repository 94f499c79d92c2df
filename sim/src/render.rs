//! Software stereo renderer with a z-buffer: textured, shaded tissue mesh (perspective-correct
//! texture), gauze sheets, and capsules (thread segments as a tube of the thread's real
//! radius, needle, props, jaws) shaded analytically with anti-aliased silhouettes.
//!
//! Each view also yields a depth buffer and an id buffer (which primitive owns each pixel),
//! from which the ground truth's visible thread segments are derived. Optional Gaussian noise
//! and box blur are applied after shading, seeded for determinism.

mod post;
#[doc(hidden)]
pub mod reference;

use nalgebra::{Isometry3, Point3, Vector3};

use reel_robot::interface::{Image, StereoCalibration};
use crate::tissue::Texture;
use crate::world::World;

pub use post::degrade;

/// Pixel owner ids.
pub const ID_NONE: u32 = 0;
pub const ID_TISSUE: u32 = 1;
pub const ID_GAUZE: u32 = 2;
pub const ID_PROP: u32 = 3;
pub const ID_NEEDLE: u32 = 4;
pub const ID_TOOL: u32 = 5;
/// Thread segment k has id `ID_THREAD + k`.
pub const ID_THREAD: u32 = 16;

type V3 = Vector3<f64>;

/// A capsule to draw (world coordinates).
#[derive(Debug, Clone, Copy)]
pub struct Capsule {
    pub a: V3,
    pub b: V3,
    pub radius_m: f64,
    pub color: [f32; 3],
    pub specular: f32,
    pub id: u32,
}

/// One rendered view.
#[derive(Debug, Clone)]
pub struct View {
    pub width: usize,
    pub height: usize,
    pub color: Vec<[f32; 3]>,
    /// Camera-frame z of the nearest surface (f32::INFINITY where empty).
    pub depth: Vec<f32>,
    pub id: Vec<u32>,
}

impl View {
    fn new(width: usize, height: usize) -> Self {
        View { width, height, color: vec![[0.02, 0.02, 0.03]; width * height], depth: vec![f32::INFINITY; width * height], id: vec![ID_NONE; width * height] }
    }

    /// Converts to 8-bit RGB.
    pub fn to_image(&self) -> Image {
        let mut rgb = Vec::with_capacity(self.width * self.height * 3);
        for c in &self.color {
            for ch in c {
                rgb.push((ch.clamp(0.0, 1.0) * 255.0 + 0.5) as u8);
            }
        }
        Image { width: self.width as u32, height: self.height as u32, rgb }
    }
}

/// The renderer's fixed resources (textures).
#[derive(Debug, Clone)]
pub struct Renderer {
    pub tissue_texture: Texture,
    pub gauze_texture: Texture,
}

struct Cam<'a> {
    cal: &'a StereoCalibration,
    /// eye_T_world.
    t: Isometry3<f64>,
}

impl Cam<'_> {
    fn to_cam(&self, p: &V3) -> V3 {
        (self.t * Point3::from(*p)).coords
    }
    fn project(&self, p: &V3) -> (f64, f64) {
        (self.cal.fx_px * p.x / p.z + self.cal.cx_px, self.cal.fy_px * p.y / p.z + self.cal.cy_px)
    }
    fn ray(&self, u: f64, v: f64) -> V3 {
        V3::new((u - self.cal.cx_px) / self.cal.fx_px, (v - self.cal.cy_px) / self.cal.fy_px, 1.0).normalize()
    }
}

const NEAR: f64 = 0.005;

/// A vertex ready for rasterisation: screen position, 1/z and attributes (u, v, shade).
#[derive(Clone, Copy)]
struct SV {
    x: f64,
    y: f64,
    z: f64,
    attr: [f64; 3],
}

fn raster_triangle(view: &mut View, v: [SV; 3], id: u32, shade: &dyn Fn(f64, f64, f64) -> [f32; 3]) {
    let (w, h) = (view.width as f64, view.height as f64);
    let minx = v[0].x.min(v[1].x).min(v[2].x).ceil().max(0.0);
    let maxx = v[0].x.max(v[1].x).max(v[2].x).floor().min(w - 1.0);
    let miny = v[0].y.min(v[1].y).min(v[2].y).ceil().max(0.0);
    let maxy = v[0].y.max(v[1].y).max(v[2].y).floor().min(h - 1.0);
    if minx > maxx || miny > maxy {
        return;
    }
    let area = (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[2].x - v[0].x) * (v[1].y - v[0].y);
    if area.abs() < 1e-12 {
        return;
    }
    let ia = 1.0 / area;
    // Barycentric weights as affine functions of (x, y): w_i = a_i x + b_i y + c_i.
    let e = |p: &SV, q: &SV| ((p.y - q.y) * ia, (q.x - p.x) * ia, (p.x * q.y - q.x * p.y) * ia);
    let (a0, b0, c0) = e(&v[1], &v[2]);
    let (a1, b1, c1) = e(&v[2], &v[0]);
    let inv_z = [1.0 / v[0].z, 1.0 / v[1].z, 1.0 / v[2].z];
    // Attributes divided by z, interpolated linearly in screen space.
    let az: [[f64; 3]; 3] = std::array::from_fn(|c| [v[0].attr[c] * inv_z[0], v[1].attr[c] * inv_z[1], v[2].attr[c] * inv_z[2]]);
    const EPS: f64 = -1e-9;
    for py in miny as usize..=maxy as usize {
        let y = py as f64;
        let row = py * view.width;
        let mut w0 = a0 * minx + b0 * y + c0;
        let mut w1 = a1 * minx + b1 * y + c1;
        for px in minx as usize..=maxx as usize {
            let w2 = 1.0 - w0 - w1;
            if w0 >= EPS && w1 >= EPS && w2 >= EPS {
                let iz = w0 * inv_z[0] + w1 * inv_z[1] + w2 * inv_z[2];
                let z = 1.0 / iz;
                let k = row + px;
                if (z as f32) < view.depth[k] {
                    let at = |c: usize| (w0 * az[c][0] + w1 * az[c][1] + w2 * az[c][2]) * z;
                    view.depth[k] = z as f32;
                    view.id[k] = id;
                    view.color[k] = shade(at(0), at(1), at(2));
                }
            }
            w0 += a0;
            w1 += a1;
        }
    }
}

/// Draws a regular grid mesh given per-vertex world positions, texture coordinates and
/// normals (row-major `nx`×`ny`).
#[allow(clippy::too_many_arguments)] // a private helper; the grid, camera and shading inputs
fn draw_grid(view: &mut View, cam: &Cam, eye_w: &V3, nx: usize, ny: usize, pos: &dyn Fn(usize, usize) -> (V3, [f64; 2], V3), tex: &Texture, id: u32, albedo: f32) {
    let mut verts: Vec<Option<SV>> = Vec::with_capacity(nx * ny);
    let (w, h) = (view.width as f64, view.height as f64);
    for j in 0..ny {
        for i in 0..nx {
            let (p, uv, n) = pos(i, j);
            let pc = cam.to_cam(&p);
            if pc.z < NEAR {
                verts.push(None);
                continue;
            }
            let (x, y) = cam.project(&pc);
            let l = (eye_w - p).normalize();
            let lambert = n.dot(&l).max(0.0);
            let hv = l; // headlight: half vector = view direction
            let spec = n.dot(&hv).max(0.0).powi(60);
            verts.push(Some(SV { x, y, z: pc.z, attr: [uv[0], uv[1], 0.32 + 0.68 * lambert + 0.25 * spec] }));
        }
    }
    let shade = |u: f64, v: f64, s: f64| {
        let c = tex.sample(u, v);
        let s = s as f32 * albedo;
        [c[0] * s, c[1] * s, c[2] * s]
    };
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let q = [verts[j * nx + i], verts[j * nx + i + 1], verts[(j + 1) * nx + i + 1], verts[(j + 1) * nx + i]];
            let [Some(a), Some(b), Some(c), Some(d)] = q else { continue };
            let xs = [a.x, b.x, c.x, d.x];
            let ys = [a.y, b.y, c.y, d.y];
            if xs.iter().all(|&x| x < -1.0) || xs.iter().all(|&x| x > w) || ys.iter().all(|&y| y < -1.0) || ys.iter().all(|&y| y > h) {
                continue;
            }
            raster_triangle(view, [a, b, c], id, &shade);
            raster_triangle(view, [a, c, d], id, &shade);
        }
    }
}

/// Closest approach between the ray `t·d` (t > 0, unit d) and segment a–b: (t, s, distance).
fn ray_segment(d: &V3, a: &V3, b: &V3) -> (f64, f64, f64) {
    let ba = b - a;
    let bb = ba.dot(&ba);
    let bd = ba.dot(d);
    let ad = a.dot(d);
    let ab = a.dot(&ba);
    let denom = bb - bd * bd;
    let mut s = if denom > 1e-18 { ((ad * bd - ab) / denom).clamp(0.0, 1.0) } else { 0.0 };
    let mut t = (a + ba * s).dot(d);
    if t < 0.0 {
        t = 0.0;
        s = if bb > 0.0 { (-ab / bb).clamp(0.0, 1.0) } else { 0.0 };
    }
    let p = a + ba * s;
    let t2 = p.dot(d).max(0.0);
    let _ = t;
    (t2, s, (p - d * t2).norm())
}

fn draw_capsule(view: &mut View, cam: &Cam, c: &Capsule) {
    let a = cam.to_cam(&c.a);
    let b = cam.to_cam(&c.b);
    if a.z < NEAR + c.radius_m || b.z < NEAR + c.radius_m {
        return;
    }
    let (ua, va) = cam.project(&a);
    let (ub, vb) = cam.project(&b);
    let zmin = a.z.min(b.z) - c.radius_m;
    let pad = c.radius_m * cam.cal.fx_px / zmin + 2.0;
    let minx = (ua.min(ub) - pad).floor().max(0.0) as i64;
    let maxx = (ua.max(ub) + pad).ceil().min(view.width as f64 - 1.0) as i64;
    let miny = (va.min(vb) - pad).floor().max(0.0) as i64;
    let maxy = (va.max(vb) + pad).ceil().min(view.height as f64 - 1.0) as i64;
    if minx > maxx || miny > maxy {
        return;
    }
    let axis = (b - a).try_normalize(1e-15).unwrap_or(V3::z());
    for py in miny..=maxy {
        for px in minx..=maxx {
            let d = cam.ray(px as f64, py as f64);
            let (t, s, dist) = ray_segment(&d, &a, &b);
            let pix_m = t * d.z / cam.cal.fx_px; // pixel footprint at that depth
            let cov = ((c.radius_m - dist) / pix_m + 0.5).clamp(0.0, 1.0);
            if cov <= 0.0 {
                continue;
            }
            let q = (dist / c.radius_m).min(1.0);
            let front = (1.0 - q * q).max(0.0).sqrt();
            let p_axis = a + (b - a) * s;
            let p_ray = d * t;
            let mut perp = p_ray - p_axis;
            perp -= axis * perp.dot(&axis);
            let perp = perp.try_normalize(1e-15).unwrap_or(V3::zeros());
            // Surface normal: towards the viewer, tilted sideways at the silhouette.
            let n = (perp * q - d * front).try_normalize(1e-15).unwrap_or(-d);
            let z = ((t - c.radius_m * front) * d.z) as f32;
            let k = py as usize * view.width + px as usize;
            if z >= view.depth[k] {
                continue;
            }
            let lambert = n.dot(&(-d)).max(0.0) as f32;
            let spec = (n.dot(&(-d)).max(0.0) as f32).powi(40) * c.specular;
            let col = [
                c.color[0] * (0.3 + 0.7 * lambert) + spec,
                c.color[1] * (0.3 + 0.7 * lambert) + spec,
                c.color[2] * (0.3 + 0.7 * lambert) + spec,
            ];
            let cov = cov as f32;
            let old = view.color[k];
            view.color[k] = [col[0] * cov + old[0] * (1.0 - cov), col[1] * cov + old[1] * (1.0 - cov), col[2] * cov + old[2] * (1.0 - cov)];
            if cov >= 0.5 {
                view.depth[k] = z;
                view.id[k] = c.id;
            }
        }
    }
}

fn srgb(c: [u8; 3]) -> [f32; 3] {
    [c[0] as f32 / 255.0, c[1] as f32 / 255.0, c[2] as f32 / 255.0]
}

/// Every capsule of the world: thread, needle, props, tools.
pub fn capsules(world: &World) -> Vec<Capsule> {
    let mut out = Vec::new();
    let rope = &world.rope;
    let tc = srgb(world.scene.thread.color_rgb);
    for k in 0..rope.segment_count() {
        out.push(Capsule { a: rope.x[k], b: rope.x[k + 1], radius_m: rope.thread_radius, color: tc, specular: 0.25, id: ID_THREAD + k as u32 });
    }
    let n = &rope.needle;
    for k in 0..n.idx.len() - 1 {
        out.push(Capsule { a: rope.x[n.idx[k]], b: rope.x[n.idx[k + 1]], radius_m: n.wire_radius_m, color: [0.55, 0.57, 0.6], specular: 0.35, id: ID_NEEDLE });
    }
    for p in &world.scene.props {
        out.push(Capsule { a: V3::from(p.from_m), b: V3::from(p.to_m), radius_m: p.radius_m, color: srgb(p.color_rgb), specular: 0.15, id: ID_PROP });
    }
    for arm in &world.arms {
        for (p, t) in arm.blade_segments() {
            out.push(Capsule { a: p.coords, b: t.coords, radius_m: 0.0006, color: [0.22, 0.22, 0.24], specular: 0.6, id: ID_TOOL });
        }
        let back = arm.tip.rotation * V3::y();
        let pivot = arm.tip.translation.vector - back * arm.jaw_config.length_m;
        out.push(Capsule { a: pivot, b: pivot - back * 0.004, radius_m: 0.0012, color: [0.3, 0.3, 0.32], specular: 0.5, id: ID_TOOL });
        out.push(Capsule { a: pivot - back * 0.005, b: pivot - back * 0.03, radius_m: 0.0028, color: [0.12, 0.12, 0.13], specular: 0.3, id: ID_TOOL });
    }
    out
}

impl Renderer {
    /// Textures for a world (tissue texture seeded by the scene).
    pub fn new(world: &World) -> Self {
        let seed = world.scene.tissue.texture_seed.unwrap_or(world.scene.sim.seed);
        Renderer { tissue_texture: Texture::tissue(seed, 512, 0.08), gauze_texture: Texture::gauze(seed ^ 0xA5A5, 256, 0.02) }
    }

    /// Renders the view of a camera at `eye_t_world`, calibration `cal`.
    pub fn render_view(&self, world: &World, cal: &StereoCalibration, eye_t_world: Isometry3<f64>, extra: &[Capsule]) -> View {
        let mut view = View::new(cal.width_px as usize, cal.height_px as usize);
        let cam = Cam { cal, t: eye_t_world };
        let eye_w = eye_t_world.inverse().translation.vector;
        // Tissue: only the part of the grid around the view.
        let hf = &world.env.tissue;
        let target = V3::from(world.scene.camera.target_m);
        // Footprint of the view on the plane through the target (plus a margin for relief).
        let w_t_eye = eye_t_world.inverse();
        let (mut lo, mut hi) = (V3::repeat(f64::INFINITY), V3::repeat(f64::NEG_INFINITY));
        for (u, v) in [(0.0, 0.0), (cal.width_px as f64, 0.0), (0.0, cal.height_px as f64), (cal.width_px as f64, cal.height_px as f64)] {
            let d = w_t_eye.rotation * cam.ray(u, v);
            let t = if d.z < -1e-6 { ((eye_w.z - target.z) / -d.z).min(1.0) } else { 1.0 };
            let p = eye_w + d * t;
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        let margin = 0.02;
        let i0 = (((lo.x - margin - hf.x0) / hf.cell_m).floor().max(0.0) as usize).min(hf.nx - 1);
        let i1 = (((hi.x + margin - hf.x0) / hf.cell_m).ceil().max(0.0) as usize).min(hf.nx - 1);
        let j0 = (((lo.y - margin - hf.y0) / hf.cell_m).floor().max(0.0) as usize).min(hf.ny - 1);
        let j1 = (((hi.y + margin - hf.y0) / hf.cell_m).ceil().max(0.0) as usize).min(hf.ny - 1);
        if i1 > i0 && j1 > j0 {
            let pos = |i: usize, j: usize| {
                let v = hf.vertex(i0 + i, j0 + j);
                (v, [v.x, v.y], hf.vertex_normal(i0 + i, j0 + j))
            };
            draw_grid(&mut view, &cam, &eye_w, i1 - i0 + 1, j1 - j0 + 1, &pos, &self.tissue_texture, ID_TISSUE, 1.0);
        }
        for c in capsules(world).iter().chain(extra) {
            draw_capsule(&mut view, &cam, c);
        }
        // Gauze sheets draped above the tissue.
        for g in &world.scene.gauze {
            let (cx, cy) = (g.center_m[0], g.center_m[1]);
            let (cs, sn) = (g.yaw_rad.cos(), g.yaw_rad.sin());
            let cell = 0.001;
            let nx = ((g.size_m[0] / cell).ceil() as usize).max(1) + 1;
            let ny = ((g.size_m[1] / cell).ceil() as usize).max(1) + 1;
            let pos = |i: usize, j: usize| {
                let u = -g.size_m[0] / 2.0 + g.size_m[0] * i as f64 / (nx - 1) as f64;
                let v = -g.size_m[1] / 2.0 + g.size_m[1] * j as f64 / (ny - 1) as f64;
                let (x, y) = (cx + cs * u - sn * v, cy + sn * u + cs * v);
                let (h, n) = hf.height_normal(x, y);
                // A soft, slightly wrinkled sheet.
                let wr = 0.0004 * ((u * 900.0).sin() * (v * 700.0).cos());
                (V3::new(x, y, h + g.lift_m + wr), [u, v], n)
            };
            draw_grid(&mut view, &cam, &eye_w, nx, ny, &pos, &self.gauze_texture, ID_GAUZE, 1.0);
        }
        view
    }

    /// Renders the rectified pair: the right eye sits `baseline_m` along the left camera's +x.
    pub fn render_stereo(&self, world: &World, extra: &[Capsule]) -> (View, View) {
        let cal = world.calibration;
        let left_t_world = world.world_t_camera.inverse();
        let right_t_world = Isometry3::translation(-cal.baseline_m, 0.0, 0.0) * left_t_world;
        (self.render_view(world, &cal, left_t_world, extra), self.render_view(world, &cal, right_t_world, extra))
    }
}

/// Encodes an RGB image as PNG.
pub fn encode_png(img: &Image) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, img.width, img.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header()?;
        w.write_image_data(&img.rgb)?;
    }
    Ok(out)
}
