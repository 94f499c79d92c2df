//! The tissue and the gauze sheets as regular grids of textured quads, each drawn as two
//! triangles: vertex positions, texture coordinates and headlight shading per vertex, then the
//! quads in view handed to the rasteriser.

use super::raster::{self, Texels, Vert};
use super::{Cam, ID_GAUZE, ID_TISSUE, NEAR, V3, View};
use crate::scene::GauzeConfig;
use crate::tissue::HeightField;
use crate::world::World;

/// Draws the part of the tissue height field around the view.
pub(super) fn tissue(view: &mut View, cam: &Cam, world: &World, tex: &Texels, verts: &mut Vec<Option<Vert>>) {
    let hf = &world.env.tissue;
    if let Some(((i0, i1), (j0, j1))) = tissue_cells(cam, world) {
        let pos = |i: usize, j: usize| {
            let v = hf.vertex(i0 + i, j0 + j);
            (v, [v.x, v.y], hf.vertex_normal(i0 + i, j0 + j))
        };
        draw(view, cam, &cam.eye_world(), (i1 - i0 + 1, j1 - j0 + 1), pos, tex, ID_TISSUE, verts);
    }
}

/// The tissue grid's vertices around the view, (i0, i1) and (j0, j1) inclusive: the view's
/// footprint on the plane through the camera target, plus a margin for relief.
pub(super) fn tissue_cells(cam: &Cam, world: &World) -> Option<((usize, usize), (usize, usize))> {
    let hf = &world.env.tissue;
    let cal = cam.cal;
    let target = V3::from(world.scene.camera.target_m);
    let w_t_eye = cam.t.inverse();
    let eye_w = w_t_eye.translation.vector;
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
    (i1 > i0 && j1 > j0).then_some(((i0, i1), (j0, j1)))
}

/// Draws a gauze sheet.
pub(super) fn gauze(view: &mut View, cam: &Cam, hf: &HeightField, g: &GauzeConfig, tex: &Texels, verts: &mut Vec<Option<Vert>>) {
    let sheet = Sheet::new(hf, g);
    draw(view, cam, &cam.eye_world(), (sheet.nx, sheet.ny), |i, j| sheet.vertex(i, j), tex, ID_GAUZE, verts);
}

/// A gauze sheet's grid: a soft, slightly wrinkled sheet draped `lift_m` above the tissue,
/// a vertex every millimetre.
pub(super) struct Sheet<'a> {
    hf: &'a HeightField,
    g: &'a GauzeConfig,
    /// cos and sin of the yaw.
    cs: f64,
    sn: f64,
    pub(super) nx: usize,
    pub(super) ny: usize,
}

impl<'a> Sheet<'a> {
    pub(super) fn new(hf: &'a HeightField, g: &'a GauzeConfig) -> Self {
        let cell = 0.001;
        let nx = ((g.size_m[0] / cell).ceil() as usize).max(1) + 1;
        let ny = ((g.size_m[1] / cell).ceil() as usize).max(1) + 1;
        Sheet { hf, g, cs: g.yaw_rad.cos(), sn: g.yaw_rad.sin(), nx, ny }
    }

    /// Vertex (i, j): world position, texture coordinates (m on the sheet) and normal.
    pub(super) fn vertex(&self, i: usize, j: usize) -> (V3, [f64; 2], V3) {
        let g = self.g;
        let u = -g.size_m[0] / 2.0 + g.size_m[0] * i as f64 / (self.nx - 1) as f64;
        let v = -g.size_m[1] / 2.0 + g.size_m[1] * j as f64 / (self.ny - 1) as f64;
        let (x, y) = (g.center_m[0] + self.cs * u - self.sn * v, g.center_m[1] + self.sn * u + self.cs * v);
        let (h, n) = self.hf.height_normal(x, y);
        let wr = 0.0004 * ((u * 900.0).sin() * (v * 700.0).cos());
        (V3::new(x, y, h + g.lift_m + wr), [u, v], n)
    }
}

/// Draws a regular grid mesh given per-vertex world positions, texture coordinates (m on the
/// texture's tile) and normals (row-major `nx`×`ny`). Quads with a vertex nearer than
/// [`NEAR`] or wholly beside the view are left out.
#[allow(clippy::too_many_arguments)] // a private helper; the grid, camera and shading inputs
fn draw(view: &mut View, cam: &Cam, eye_w: &V3, (nx, ny): (usize, usize), pos: impl Fn(usize, usize) -> (V3, [f64; 2], V3), tex: &Texels, id: u32, verts: &mut Vec<Option<Vert>>) {
    verts.clear();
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
            // Headlight: the half vector is the view direction.
            let lambert = n.dot(&l).max(0.0);
            let spec = lambert.powi(60);
            verts.push(Some(Vert { x, y, z: pc.z, u: uv[0] * tex.per_m, v: uv[1] * tex.per_m, shade: 0.32 + 0.68 * lambert + 0.25 * spec }));
        }
    }
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let q = [verts[j * nx + i], verts[j * nx + i + 1], verts[(j + 1) * nx + i + 1], verts[(j + 1) * nx + i]];
            let [Some(a), Some(b), Some(c), Some(d)] = q else { continue };
            let xs = [a.x, b.x, c.x, d.x];
            let ys = [a.y, b.y, c.y, d.y];
            if xs.iter().all(|&x| x < -1.0) || xs.iter().all(|&x| x > w) || ys.iter().all(|&y| y < -1.0) || ys.iter().all(|&y| y > h) {
                continue;
            }
            raster::triangle(view, [a, b, c], id, tex);
            raster::triangle(view, [a, c, d], id, tex);
        }
    }
}
