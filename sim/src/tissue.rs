//! The tissue: a smooth height field (tilted plane plus Gaussian bumps) sampled on a grid,
//! with exact-enough height and normal queries for contact, and a procedural, seamless
//! texture (pink tissue, vessels, speckle) so stereo matching finds features.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use serde::{Deserialize, Serialize};

/// A Gaussian bump of the tissue surface.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BumpConfig {
    pub center_m: [f64; 2],
    /// Peak height (negative for a dip).
    pub height_m: f64,
    /// Standard deviation of the Gaussian (m).
    pub radius_m: f64,
}

/// The tissue: a height field z = slope·(x, y) + Σ bumps, textured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TissueConfig {
    /// Extent (x, y), centred on the origin (m).
    #[serde(default = "d_tissue_size")]
    pub size_m: [f64; 2],
    /// Grid cell of the height field (m).
    #[serde(default = "d_tissue_cell")]
    pub cell_m: f64,
    /// dz/dx and dz/dy of the base plane.
    #[serde(default)]
    pub slope: [f64; 2],
    #[serde(default)]
    pub bumps: Vec<BumpConfig>,
    /// Seed of the procedural texture (default: the scene seed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub texture_seed: Option<u64>,
}
fn d_tissue_size() -> [f64; 2] {
    [0.4, 0.4]
}
fn d_tissue_cell() -> f64 {
    0.002
}
impl Default for TissueConfig {
    fn default() -> Self {
        TissueConfig { size_m: d_tissue_size(), cell_m: d_tissue_cell(), slope: [0.0, 0.0], bumps: vec![], texture_seed: None }
    }
}

/// A height field z = h(x, y) on a regular grid, bilinearly interpolated.
#[derive(Debug, Clone)]
pub struct HeightField {
    pub x0: f64,
    pub y0: f64,
    pub cell_m: f64,
    pub nx: usize,
    pub ny: usize,
    heights: Vec<f64>,
}

impl HeightField {
    /// Samples the analytic surface of a configuration on its grid.
    pub fn from_config(c: &TissueConfig) -> Self {
        let cell = if c.cell_m > 0.0 && c.cell_m.is_finite() { c.cell_m } else { 0.002 };
        let sx = if c.size_m[0].is_finite() { c.size_m[0].clamp(cell, 4000.0 * cell) } else { 0.4 };
        let sy = if c.size_m[1].is_finite() { c.size_m[1].clamp(cell, 4000.0 * cell) } else { 0.4 };
        let nx = (sx / cell).ceil() as usize + 1;
        let ny = (sy / cell).ceil() as usize + 1;
        let (x0, y0) = (-sx / 2.0, -sy / 2.0);
        let mut heights = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                heights.push(analytic_height(c, x0 + i as f64 * cell, y0 + j as f64 * cell));
            }
        }
        HeightField { x0, y0, cell_m: cell, nx, ny, heights }
    }

    /// Whether (x, y) is inside the grid.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x0 && y >= self.y0 && x <= self.x0 + (self.nx - 1) as f64 * self.cell_m && y <= self.y0 + (self.ny - 1) as f64 * self.cell_m
    }

    /// Grid height at vertex (i, j).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.heights[j.min(self.ny - 1) * self.nx + i.min(self.nx - 1)]
    }

    /// World position of grid vertex (i, j).
    pub fn vertex(&self, i: usize, j: usize) -> Vector3<f64> {
        Vector3::new(self.x0 + i as f64 * self.cell_m, self.y0 + j as f64 * self.cell_m, self.at(i, j))
    }

    fn cell_of(&self, x: f64, y: f64) -> (usize, usize, f64, f64) {
        let fx = ((x - self.x0) / self.cell_m).clamp(0.0, (self.nx - 1) as f64 - 1e-9);
        let fy = ((y - self.y0) / self.cell_m).clamp(0.0, (self.ny - 1) as f64 - 1e-9);
        let (i, j) = (fx as usize, fy as usize);
        (i, j, fx - i as f64, fy - j as f64)
    }

    /// Height at (x, y) (clamped to the border outside).
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let (i, j, u, v) = self.cell_of(x, y);
        let (h00, h10, h01, h11) = (self.at(i, j), self.at(i + 1, j), self.at(i, j + 1), self.at(i + 1, j + 1));
        h00 * (1.0 - u) * (1.0 - v) + h10 * u * (1.0 - v) + h01 * (1.0 - u) * v + h11 * u * v
    }

    /// Height and unit upward normal at (x, y).
    pub fn height_normal(&self, x: f64, y: f64) -> (f64, Vector3<f64>) {
        let (i, j, u, v) = self.cell_of(x, y);
        let (h00, h10, h01, h11) = (self.at(i, j), self.at(i + 1, j), self.at(i, j + 1), self.at(i + 1, j + 1));
        let h = h00 * (1.0 - u) * (1.0 - v) + h10 * u * (1.0 - v) + h01 * (1.0 - u) * v + h11 * u * v;
        let dhdx = ((h10 - h00) * (1.0 - v) + (h11 - h01) * v) / self.cell_m;
        let dhdy = ((h01 - h00) * (1.0 - u) + (h11 - h10) * u) / self.cell_m;
        (h, Vector3::new(-dhdx, -dhdy, 1.0).normalize())
    }

    /// Unit upward normal at grid vertex (i, j) (central differences).
    pub fn vertex_normal(&self, i: usize, j: usize) -> Vector3<f64> {
        let (il, ir) = (i.saturating_sub(1), (i + 1).min(self.nx - 1));
        let (jd, ju) = (j.saturating_sub(1), (j + 1).min(self.ny - 1));
        let dhdx = (self.at(ir, j) - self.at(il, j)) / (((ir - il).max(1)) as f64 * self.cell_m);
        let dhdy = (self.at(i, ju) - self.at(i, jd)) / (((ju - jd).max(1)) as f64 * self.cell_m);
        Vector3::new(-dhdx, -dhdy, 1.0).normalize()
    }
}

/// The analytic surface of a configuration.
pub fn analytic_height(c: &TissueConfig, x: f64, y: f64) -> f64 {
    let mut h = c.slope[0] * x + c.slope[1] * y;
    for b in &c.bumps {
        if b.radius_m > 0.0 {
            let d2 = (x - b.center_m[0]).powi(2) + (y - b.center_m[1]).powi(2);
            h += b.height_m * (-d2 / (2.0 * b.radius_m * b.radius_m)).exp();
        }
    }
    h
}

/// A seamless RGB texture tile mapped onto world (x, y).
#[derive(Debug, Clone)]
pub struct Texture {
    pub size: usize,
    /// Metres covered by one tile side.
    pub tile_m: f64,
    rgb: Vec<[f32; 3]>,
}

fn hash2(seed: u64, i: i64, j: i64) -> f32 {
    let mut h = seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    h = h.wrapping_mul(0xC4CE_B9FE_1A85_EC53);
    h ^= h >> 33;
    (h >> 40) as f32 / (1u64 << 24) as f32
}

/// Periodic value noise in [0, 1]: `period` lattice cells across the unit tile.
fn value_noise(seed: u64, u: f32, v: f32, period: i64) -> f32 {
    let (x, y) = (u * period as f32, v * period as f32);
    let (xi, yi) = (x.floor(), y.floor());
    let (fx, fy) = (x - xi, y - yi);
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let (i, j) = (xi as i64, yi as i64);
    let w = |a: i64, b: i64| hash2(seed, a.rem_euclid(period), b.rem_euclid(period));
    let a = w(i, j) + (w(i + 1, j) - w(i, j)) * sx;
    let b = w(i, j + 1) + (w(i + 1, j + 1) - w(i, j + 1)) * sx;
    a + (b - a) * sy
}

impl Texture {
    /// Generates a tissue texture tile (`size`² texels covering `tile_m`).
    pub fn tissue(seed: u64, size: usize, tile_m: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let s: [u64; 6] = std::array::from_fn(|_| rng.random());
        let hue: f32 = rng.random_range(-0.08..0.08);
        let mut rgb = Vec::with_capacity(size * size);
        for y in 0..size {
            for x in 0..size {
                let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
                let low = value_noise(s[0], u, v, 4) * 0.6 + value_noise(s[1], u, v, 9) * 0.4;
                let mid = value_noise(s[2], u, v, 24);
                // Vessels: thin ridges where band-limited noise crosses 0.5.
                let vn = value_noise(s[3], u, v, 7) * 0.65 + value_noise(s[4], u, v, 19) * 0.35;
                let vessel = (1.0 - ((vn - 0.5).abs() / 0.018)).clamp(0.0, 1.0);
                let fine = value_noise(s[5], u, v, 160) * 0.5 + hash2(s[5], x as i64, y as i64) * 0.5;
                let base = [0.80 + hue, 0.42 + 0.5 * hue, 0.45];
                let shade = 0.72 + 0.22 * low + 0.12 * (mid - 0.5) + 0.16 * (fine - 0.5);
                let mut c = [base[0] * shade, base[1] * shade * (0.9 + 0.2 * low), base[2] * shade * (0.85 + 0.3 * mid)];
                let vc = [0.52, 0.10, 0.14];
                for k in 0..3 {
                    c[k] = c[k] * (1.0 - 0.75 * vessel) + vc[k] * 0.75 * vessel;
                }
                rgb.push(c);
            }
        }
        Texture { size, tile_m, rgb }
    }

    /// A woven gauze texture tile.
    pub fn gauze(seed: u64, size: usize, tile_m: f64) -> Self {
        let mut rgb = Vec::with_capacity(size * size);
        let threads = 24.0; // threads per tile side
        for y in 0..size {
            for x in 0..size {
                let (u, v) = (x as f32 / size as f32, y as f32 / size as f32);
                let wu = (0.5 + 0.5 * (u * threads * std::f32::consts::TAU).cos()).powf(0.6);
                let wv = (0.5 + 0.5 * (v * threads * std::f32::consts::TAU).cos()).powf(0.6);
                let weave = wu.max(wv);
                let n = 0.9 + 0.1 * value_noise(seed, u, v, 32);
                let g = (0.55 + 0.42 * weave) * n;
                rgb.push([g, g, g * 0.97]);
            }
        }
        Texture { size, tile_m, rgb }
    }

    /// The colour at world (x, y), nearest texel, wrapping.
    #[inline]
    pub fn sample(&self, x: f64, y: f64) -> [f32; 3] {
        let n = self.size as f64;
        // Offset keeps the argument positive so truncation is floor (tissue within ±1000 tiles).
        let off = 1000.0 * n;
        let i = ((x / self.tile_m * n + off) as i64).rem_euclid(self.size as i64) as usize;
        let j = ((y / self.tile_m * n + off) as i64).rem_euclid(self.size as i64) as usize;
        self.rgb[j * self.size + i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn height_field_matches_the_analytic_surface() {
        let c = TissueConfig {
            slope: [0.05, -0.02],
            bumps: vec![BumpConfig { center_m: [0.01, 0.0], height_m: 0.004, radius_m: 0.015 }],
            cell_m: 0.001,
            ..TissueConfig::default()
        };
        let hf = HeightField::from_config(&c);
        for (x, y) in [(0.0, 0.0), (0.0123, -0.007), (-0.05, 0.031)] {
            assert!((hf.height(x, y) - analytic_height(&c, x, y)).abs() < 2e-5, "at ({x}, {y})");
        }
        let (_, n) = hf.height_normal(-0.1, 0.1);
        let expect = Vector3::new(-0.05, 0.02, 1.0).normalize();
        assert!((n - expect).norm() < 1e-3, "{n:?}");
    }

    #[test]
    fn texture_is_deterministic_and_varied() {
        let a = Texture::tissue(3, 64, 0.05);
        let b = Texture::tissue(3, 64, 0.05);
        assert_eq!(a.rgb, b.rgb);
        let mean: f32 = a.rgb.iter().map(|c| c[0]).sum::<f32>() / a.rgb.len() as f32;
        let var: f32 = a.rgb.iter().map(|c| (c[0] - mean).powi(2)).sum::<f32>() / a.rgb.len() as f32;
        assert!(var.sqrt() > 0.02, "texture must have contrast, std {}", var.sqrt());
    }
}
