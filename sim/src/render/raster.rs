//! The triangle rasteriser: fills a textured, shaded triangle into a view's colour, depth and
//! id buffers, with a z-test and perspective-correct texture coordinates and shade.
//!
//! A pixel (px, py) is sampled at the integer screen position (px, py) and drawn when all three
//! barycentric weights are ≥ −1e-9, so triangles sharing an edge leave no gap between them.
//! Each row's run of such pixels is found from the three edge equations before the row is
//! filled, so no pixel outside the triangle is visited. Along the run 1/z and the attributes
//! divided by z change by a constant step per pixel; one division per pixel recovers z.

use super::View;
use crate::tissue::Texture;

/// A texture's texels, row-major, for nearest-texel lookups in texel units.
#[derive(Debug, Clone)]
pub(super) struct Texels {
    size: usize,
    /// Texels per metre of the tile.
    pub(super) per_m: f64,
    rgb: Vec<[f32; 3]>,
}

impl Texels {
    /// The texels of a texture (read back at the texel centres).
    pub(super) fn of(t: &Texture) -> Self {
        let n = t.size;
        let step = t.tile_m / n as f64;
        let rgb = (0..n * n).map(|k| t.sample(((k % n) as f64 + 0.5) * step, ((k / n) as f64 + 0.5) * step)).collect();
        Texels { size: n, per_m: n as f64 / t.tile_m, rgb }
    }

    /// The texel at non-negative texel coordinates (u, v), wrapping, times `scale`.
    #[inline(always)]
    fn at(&self, u: f32, v: f32, scale: f32) -> [f32; 3] {
        let n = self.size;
        // Truncation is floor for u, v ≥ 0 (a rounding error below 0 gives texel 0).
        let (i, j) = ((u as i32).max(0) as usize, (v as i32).max(0) as usize);
        let i = if i < n { i } else { i % n };
        let j = if j < n { j } else { j % n };
        self.rgb[j * n + i].map(|c| c * scale)
    }
}

/// A vertex ready for rasterisation: screen position (px), camera z (m), texture coordinates
/// (texels) and shade factor.
#[derive(Debug, Clone, Copy)]
pub(super) struct Vert {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub u: f64,
    pub v: f64,
    pub shade: f64,
}

/// Fills triangle `v` with texture `tex` times the interpolated shade, owner `id`, where it is
/// nearer than what is drawn.
pub(super) fn triangle(view: &mut View, v: [Vert; 3], id: u32, tex: &Texels) {
    let (w, h) = (view.width as f64, view.height as f64);
    let minx = ceil(v[0].x.min(v[1].x).min(v[2].x)).max(0.0);
    let maxx = floor(v[0].x.max(v[1].x).max(v[2].x)).min(w - 1.0);
    let miny = ceil(v[0].y.min(v[1].y).min(v[2].y)).max(0.0);
    let maxy = floor(v[0].y.max(v[1].y).max(v[2].y)).min(h - 1.0);
    if minx > maxx || miny > maxy {
        return;
    }
    let area = (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[2].x - v[0].x) * (v[1].y - v[0].y);
    if area.abs() < 1e-12 {
        return;
    }
    let ia = 1.0 / area;
    // Barycentric weights as affine functions of (x, y): w_i = a_i x + b_i y + c_i.
    let e = |p: &Vert, q: &Vert| [(p.y - q.y) * ia, (q.x - p.x) * ia, (p.x * q.y - q.x * p.y) * ia];
    let edges = [e(&v[1], &v[2]), e(&v[2], &v[0]), e(&v[0], &v[1])];
    // Per edge, with 1/a: w ≥ EPS ⇔ x ≥ (EPS − b y − c)/a for a > 0, x ≤ … for a < 0.
    let bounds = edges.map(|[a, b, c]| [a, if a != 0.0 { 1.0 / a } else { 0.0 }, b, c]);
    // Texture coordinates moved by whole tiles to be non-negative over the triangle (so that
    // truncation is floor) and small (so that f32 keeps them to a small fraction of a texel).
    let n = tex.size as f64;
    let shift = |c: f64| -floor(c / n) * n;
    let su = shift(v[0].u.min(v[1].u).min(v[2].u));
    let sv = shift(v[0].v.min(v[1].v).min(v[2].v));
    // 1/z and the attributes divided by z are affine in (x, y): q = qa x + qb y + qc.
    let per_vertex = v.map(|p| {
        let iz = 1.0 / p.z;
        [iz, (p.u + su) * iz, (p.v + sv) * iz, p.shade * iz]
    });
    let plane: [[f64; 3]; 4] = std::array::from_fn(|c| std::array::from_fn(|k| (0..3).map(|i| edges[i][k] * per_vertex[i][c]).sum()));
    let step = plane.map(|p| p[0] as f32);
    const EPS: f64 = -1e-9;
    for py in miny as usize..=maxy as usize {
        let y = py as f64;
        // The run of pixels where every weight is ≥ EPS.
        let (mut lo, mut hi) = (minx, maxx);
        for [a, ia, b, c] in bounds {
            let k = b * y + c;
            if a > 0.0 {
                lo = lo.max(ceil((EPS - k) * ia));
            } else if a < 0.0 {
                hi = hi.min(floor((EPS - k) * ia));
            } else if k < EPS {
                hi = -1.0;
            }
        }
        if lo > hi {
            continue;
        }
        let [mut iz, mut uz, mut vz, mut sz] = plane.map(|p| (p[0] * lo + p[1] * y + p[2]) as f32);
        let (a, b) = (py * view.width + lo as usize, py * view.width + hi as usize + 1);
        let pixels = view.depth[a..b].iter_mut().zip(&mut view.color[a..b]).zip(&mut view.id[a..b]);
        for ((depth, color), owner) in pixels {
            let z = 1.0 / iz;
            if z < *depth {
                *depth = z;
                *owner = id;
                *color = tex.at(uz * z, vz * z, sz * z);
            }
            iz += step[0];
            uz += step[1];
            vz += step[2];
            sz += step[3];
        }
    }
}

/// `x.floor()`, without the library call the baseline x86-64 target makes of it.
#[inline(always)]
pub(super) fn floor(x: f64) -> f64 {
    // Beyond 2^52 every f64 is whole; NaN and infinities go to the library too.
    if !(x.abs() < 4.5e15) {
        return x.floor();
    }
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// `x.ceil()`, as [`floor`].
#[inline(always)]
pub(super) fn ceil(x: f64) -> f64 {
    -floor(-x)
}
