//! The renderer as it was before the per-row rasteriser, kept as a reference: the benchmark
//! prints its time beside the current renderer's (`sim_render/*_before`), and the tests check
//! that the current renderer draws the same images and pixel owners. Its rasteriser, capsule
//! drawing, buffers and blur are the former ones, copied on purpose; it shares with the
//! current renderer only what both do alike (the camera, which tissue vertices and which gauze
//! vertices are drawn, the noise).
//!
//! Not part of the simulator's interface; nothing outside benchmarks and tests calls it.

use nalgebra::{Isometry3, Vector3};
use reel_robot::interface::StereoCalibration;
use crate::tissue::Texture;
use crate::world::World;

use super::grid::{Sheet, tissue_cells};
use super::{Cam, Capsule, ID_GAUZE, ID_NONE, ID_TISSUE, NEAR, Renderer, View, capsules};

type V3 = Vector3<f64>;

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

/// Renders the view of a camera at `eye_t_world`, calibration `cal` (the former `Renderer::render_view`).
pub fn render_view(renderer: &Renderer, world: &World, cal: &StereoCalibration, eye_t_world: Isometry3<f64>, extra: &[Capsule]) -> View {
    // Fresh buffers, as the former renderer allocated them (not the spare ones of `View::new`).
    let (width, height) = (cal.width_px as usize, cal.height_px as usize);
    let mut view = View { width, height, color: vec![[0.02, 0.02, 0.03]; width * height], depth: vec![f32::INFINITY; width * height], id: vec![ID_NONE; width * height] };
    let cam = Cam { cal, t: eye_t_world };
    let eye_w = eye_t_world.inverse().translation.vector;
    // Tissue: only the part of the grid around the view.
    let hf = &world.env.tissue;
    if let Some(((i0, i1), (j0, j1))) = tissue_cells(&cam, world) {
        let pos = |i: usize, j: usize| {
            let v = hf.vertex(i0 + i, j0 + j);
            (v, [v.x, v.y], hf.vertex_normal(i0 + i, j0 + j))
        };
        draw_grid(&mut view, &cam, &eye_w, i1 - i0 + 1, j1 - j0 + 1, &pos, &renderer.tissue_texture, ID_TISSUE, 1.0);
    }
    for c in capsules(world).iter().chain(extra) {
        draw_capsule(&mut view, &cam, c);
    }
    // Gauze sheets draped above the tissue.
    for g in &world.scene.gauze {
        let sheet = Sheet::new(hf, g);
        draw_grid(&mut view, &cam, &eye_w, sheet.nx, sheet.ny, &|i, j| sheet.vertex(i, j), &renderer.gauze_texture, ID_GAUZE, 1.0);
    }
    view
}


/// Renders the rectified pair (the former `Renderer::render_stereo`).
pub fn render_stereo(renderer: &Renderer, world: &World, extra: &[Capsule]) -> (View, View) {
    let cal = world.calibration;
    let left_t_world = world.world_t_camera.inverse();
    let right_t_world = Isometry3::translation(-cal.baseline_m, 0.0, 0.0) * left_t_world;
    (render_view(renderer, world, &cal, left_t_world, extra), render_view(renderer, world, &cal, right_t_world, extra))
}

/// Applies box blur of `radius` px and Gaussian noise of `std` (0–255 units), seeded (the former `degrade`).
pub fn degrade(view: &mut View, blur_px: u32, noise_std: f64, seed: u64) {
    if blur_px > 0 {
        let r = blur_px as i64;
        let (w, h) = (view.width as i64, view.height as i64);
        let src = view.color.clone();
        for y in 0..h {
            for x in 0..w {
                let mut acc = [0.0f32; 3];
                let mut n = 0.0f32;
                for dy in -r..=r {
                    for dx in -r..=r {
                        let (xx, yy) = ((x + dx).clamp(0, w - 1), (y + dy).clamp(0, h - 1));
                        let c = src[(yy * w + xx) as usize];
                        acc[0] += c[0];
                        acc[1] += c[1];
                        acc[2] += c[2];
                        n += 1.0;
                    }
                }
                view.color[(y * w + x) as usize] = [acc[0] / n, acc[1] / n, acc[2] / n];
            }
        }
    }
    if noise_std > 0.0 {
        super::post::add_noise(view, noise_std, seed);
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::SimRobot;
    use crate::scene::SceneConfig;

    /// Per channel, the mean absolute difference of two views' 8-bit images; the largest
    /// difference; the fraction of pixels whose 8-bit colour differs, and of those whose
    /// owner differs.
    fn compare(new: &View, old: &View) -> ([f64; 3], u8, f64, f64) {
        let (a, b) = (new.to_image(), old.to_image());
        let (mut mad, mut worst, mut recoloured) = ([0.0; 3], 0u8, 0usize);
        for (p, q) in a.rgb.chunks_exact(3).zip(b.rgb.chunks_exact(3)) {
            for c in 0..3 {
                mad[c] += p[c].abs_diff(q[c]) as f64;
                worst = worst.max(p[c].abs_diff(q[c]));
            }
            recoloured += usize::from(p != q);
        }
        let n = new.id.len() as f64;
        let moved = new.id.iter().zip(&old.id).filter(|(p, q)| p != q).count() as f64;
        (mad.map(|m| m / n), worst, recoloured as f64 / n, moved / n)
    }

    /// The renderer draws the scenes of `scenes/` as the former one did, but for anti-aliased
    /// edges. With `REEL_RENDER_DIFF_DIR` set, both renders are written there as PNG.
    #[test]
    fn renders_match_the_former_renderer() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
        let out = std::env::var_os("REEL_RENDER_DIFF_DIR").map(std::path::PathBuf::from);
        for name in ["easy-7", "medium-7", "hard-7", "occlusion-7"] {
            let scene = SceneConfig::from_file(&dir.join(format!("{name}.yaml"))).expect("scene");
            let world = SimRobot::settled_world(scene, 0);
            let r = Renderer::new(&world);
            let new = r.render_stereo(&world, &[]);
            let old = render_stereo(&r, &world, &[]);
            for (eye, n, o) in [("left", &new.0, &old.0), ("right", &new.1, &old.1)] {
                let (mad, worst, recoloured, moved) = compare(n, o);
                println!(
                    "{name} {eye}: mean |Δ| per channel (0–255) {:.4} {:.4} {:.4}, largest {worst}, colour changed {:.3} %, owner changed {:.4} % of the pixels",
                    mad[0],
                    mad[1],
                    mad[2],
                    100.0 * recoloured,
                    100.0 * moved
                );
                assert!(mad.iter().all(|&m| m < 0.5), "{name} {eye}: mean |Δ| {mad:?}");
                assert!(moved < 0.002, "{name} {eye}: owner changed for {:.3} % of the pixels", 100.0 * moved);
                if let Some(out) = &out {
                    std::fs::create_dir_all(out).expect("output folder");
                    for (tag, v) in [("new", n), ("old", o)] {
                        let png = crate::render::encode_png(&v.to_image()).expect("png");
                        std::fs::write(out.join(format!("{name}-{eye}-{tag}.png")), png).expect("write");
                    }
                }
            }
        }
    }
}
