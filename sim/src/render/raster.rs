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

/// The weight a pixel may fall short of 0 by and still be drawn.
const EPS: f64 = -1e-9;

/// A texture's texels, row-major, for nearest-texel lookups in texel units.
#[derive(Debug, Clone)]
pub(super) struct Texels {
    size: usize,
    /// log2 of the size where it is a power of two (up to 2^11): wrapping is then a mask.
    pow2: Option<u32>,
    /// Texels per metre of the tile.
    pub(super) per_m: f64,
    rgb: Vec<[f32; 3]>,
}

/// 1.5·2^23: an f32 in [2^23, 2^24) holds an integer in its low mantissa bits.
const MAGIC: f32 = 12_582_912.0;

impl Texels {
    /// The texels of a texture (read back at the texel centres).
    pub(super) fn of(t: &Texture) -> Self {
        let n = t.size;
        let step = t.tile_m / n as f64;
        let rgb = (0..n * n).map(|k| t.sample(((k % n) as f64 + 0.5) * step, ((k / n) as f64 + 0.5) * step)).collect();
        let pow2 = (n.is_power_of_two() && n <= 1 << 11).then_some(n.trailing_zeros());
        Texels { size: n, pow2, per_m: n as f64 / t.tile_m, rgb }
    }

    /// Fills triangle `t` with this texture, through a lookup made for the texture's size.
    #[inline(always)]
    fn fill(&self, view: &mut View, t: &Setup) {
        match self.pow2 {
            Some(log2) => {
                // floor(u) mod n from the bits of u − ½ + 1.5·2^23 (rounded to an integer by the
                // addition), cheaper than a saturating conversion; u, v ≥ 0 and below 2^21. A
                // rounding error below 0 wraps to the last texel as floor would.
                let m = (1u32 << log2) - 1;
                t.rows(view, |u, v| {
                    let (i, j) = ((u - 0.5 + MAGIC).to_bits() & m, (v - 0.5 + MAGIC).to_bits() & m);
                    self.rgb[((j << log2) | i) as usize]
                })
            }
            None => {
                let n = self.size;
                t.rows(view, |u, v| {
                    let (i, j) = ((u as i32).max(0) as usize, (v as i32).max(0) as usize);
                    let (i, j) = (if i < n { i } else { i % n }, if j < n { j } else { j % n });
                    self.rgb[j * n + i]
                })
            }
        }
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
    // w ≥ EPS bounds x from below where a > 0 and from above where a < 0: x ≷ p + q y. A
    // triangle has one or two of each (the a sum to 0; a row is inside for a = 0 edges, or
    // not, by y). Unused bounds stay at ∓∞.
    let (mut left, mut right) = ([(f64::NEG_INFINITY, 0.0); 2], [(f64::INFINITY, 0.0); 2]);
    let (mut nl, mut nr) = (0, 0);
    let (mut miny, mut maxy) = (miny, maxy);
    for [a, b, c] in edges {
        if a > 0.0 {
            left[nl.min(1)] = ((EPS - c) / a, -b / a);
            nl += 1;
        } else if a < 0.0 {
            right[nr.min(1)] = ((EPS - c) / a, -b / a);
            nr += 1;
        } else if b > 0.0 {
            miny = miny.max(ceil((EPS - c) / b));
        } else if b < 0.0 {
            maxy = maxy.min(floor((EPS - c) / b));
        } else if c < EPS {
            return;
        }
    }
    if miny > maxy {
        return;
    }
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
    tex.fill(view, &Setup { id, rows: (miny as usize, maxy as usize), cols: (minx as i32, maxx as i32), left, right, plane });
}

/// A triangle ready to fill: its rows and columns on screen, the bounds of its runs, and the
/// planes of 1/z and the attributes over z.
struct Setup {
    id: u32,
    rows: (usize, usize),
    cols: (i32, i32),
    /// x ≥ p + q·y for both (p, q) of `left`, x ≤ p + q·y for both of `right`.
    left: [(f64, f64); 2],
    right: [(f64, f64); 2],
    /// 1/z, u/z, v/z, shade/z as (∂/∂x, ∂/∂y, value at the origin).
    plane: [[f64; 3]; 4],
}

impl Setup {
    /// Fills every row's run, `texel(u, v)` giving the texture at texel coordinates.
    #[inline(always)]
    fn rows(&self, view: &mut View, texel: impl Fn(f32, f32) -> [f32; 3]) {
        let (x0, x1) = self.cols;
        let (l, r) = (self.left, self.right);
        let step = self.plane.map(|p| p[0] as f32);
        for py in self.rows.0..=self.rows.1 {
            let y = py as f64;
            // The run of pixels where every weight is ≥ EPS (comparisons, not f64::max: the
            // bounds are not NaN, and the run is clamped to the triangle's box).
            let (la, lb) = (l[0].0 + l[0].1 * y, l[1].0 + l[1].1 * y);
            let (ra, rb) = (r[0].0 + r[0].1 * y, r[1].0 + r[1].1 * y);
            let lo = if la > lb { la } else { lb };
            let hi = if ra < rb { ra } else { rb };
            let lo = if lo > x0 as f64 { small_ceil(if lo < x1 as f64 + 1.0 { lo } else { x1 as f64 + 1.0 }) } else { x0 };
            let hi = if hi < x1 as f64 { small_floor(if hi > x0 as f64 - 1.0 { hi } else { x0 as f64 - 1.0 }) } else { x1 };
            if lo > hi {
                continue;
            }
            let [mut iz, mut uz, mut vz, mut sz] = self.plane.map(|p| (p[0] * lo as f64 + p[1] * y + p[2]) as f32);
            let a = py * view.width + lo as usize;
            let len = (hi - lo) as usize + 1;
            let (depth, color, owner) = (&mut view.depth[a..a + len], &mut view.color[a..a + len], &mut view.id[a..a + len]);
            for k in 0..len {
                let z = 1.0 / iz;
                if z < depth[k] {
                    depth[k] = z;
                    owner[k] = self.id;
                    let s = sz * z;
                    color[k] = texel(uz * z, vz * z).map(|c| c * s);
                }
                iz += step[0];
                uz += step[1];
                vz += step[2];
                sz += step[3];
            }
        }
    }
}
/// `x.floor()` for |x| < 2^31.
#[inline(always)]
fn small_floor(x: f64) -> i32 {
    let t = x as i32;
    if t as f64 > x { t - 1 } else { t }
}

/// `x.ceil()` for |x| < 2^31.
#[inline(always)]
fn small_ceil(x: f64) -> i32 {
    let t = x as i32;
    if (t as f64) < x { t + 1 } else { t }
}

/// `x.floor()`, without the library call the baseline x86-64 target makes of it.
#[inline(always)]
pub(super) fn floor(x: f64) -> f64 {
    // Beyond 2^52 every f64 is whole; NaN and infinities go to the library too.
    if x.is_nan() || x.abs() >= 4.5e15 {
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
