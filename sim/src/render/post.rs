//! Post-processing of a rendered view, as a camera degrades its image: box blur, then Gaussian
//! noise, seeded for determinism.
//!
//! The blur is separable — a (2r+1)² box with clamped edges is a (2r+1) box along rows, then
//! along columns — and each pass keeps a running sum, so it costs the same per pixel for any
//! radius. The noise is drawn by the ziggurat method from a SplitMix64 stream.

use std::sync::OnceLock;

use super::View;

/// Applies box blur of `radius` px and Gaussian noise of `std` (0–255 units), seeded.
pub fn degrade(view: &mut View, blur_px: u32, noise_std: f64, seed: u64) {
    if blur_px > 0 {
        box_blur(view, blur_px as usize);
    }
    if noise_std > 0.0 {
        let mut normal = Normal::new(seed);
        let s = (noise_std / 255.0) as f32;
        for ch in view.color.as_flattened_mut() {
            *ch += normal.sample() * s;
        }
    }
}

/// Replaces every pixel by the mean of the (2r+1)² box around it, edge pixels repeated.
fn box_blur(view: &mut View, r: usize) {
    let (w, h) = (view.width, view.height);
    if w == 0 || h == 0 {
        return;
    }
    let n = ((2 * r + 1) * (2 * r + 1)) as f64;
    // Along rows: sums of 2r+1 pixels. The sums are f64 over f32 values: adding and removing
    // is exact for colours in the usual range, so a running sum does not drift.
    let mut rows = vec![[0.0f64; 3]; w * h];
    for (src, dst) in view.color.chunks_exact(w).zip(rows.chunks_exact_mut(w)) {
        running_sums(r, w, |x| src[x].map(f64::from), |x, s| dst[x] = s);
    }
    // Along columns, over the row sums.
    for x in 0..w {
        running_sums(r, h, |y| rows[y * w + x], |y, s| view.color[y * w + x] = s.map(|c| (c / n) as f32));
    }
}

/// Calls `put(i, Σ get(clamp(j)))` for i in 0..len, j over i−r..=i+r, indices clamped to the
/// ends, adding the sample that enters the window and removing the one that leaves it.
fn running_sums(r: usize, len: usize, get: impl Fn(usize) -> [f64; 3], mut put: impl FnMut(usize, [f64; 3])) {
    let add = |acc: &mut [f64; 3], c: [f64; 3], sign: f64| {
        for k in 0..3 {
            acc[k] += sign * c[k];
        }
    };
    let mut acc = [0.0f64; 3];
    for j in 0..=2 * r {
        add(&mut acc, get(j.saturating_sub(r).min(len - 1)), 1.0);
    }
    for i in 0..len {
        put(i, acc);
        add(&mut acc, get((i + r + 1).min(len - 1)), 1.0);
        add(&mut acc, get(i.saturating_sub(r)), -1.0);
    }
}

/// Standard normal samples: the ziggurat method (Marsaglia and Tsang, 256 layers) over a
/// SplitMix64 stream. Each 64-bit draw gives two samples but in the rare slow cases.
struct Normal {
    state: u64,
    /// The other half of the last draw, when it has not been used yet.
    spare: Option<u32>,
}

/// Right edge of the base layer and the area of every layer of the 256-layer ziggurat.
const ZIG_R: f64 = 3.654_152_885_361_009;
const ZIG_V: f64 = 0.004_928_673_233_99;

/// Layer edges x_i (x_0 the base layer's equivalent width, x_256 = 0) and the density there.
struct Ziggurat {
    x: [f32; 257],
    f: [f64; 257],
}

fn ziggurat() -> &'static Ziggurat {
    static Z: OnceLock<Ziggurat> = OnceLock::new();
    Z.get_or_init(|| {
        let pdf = |x: f64| (-0.5 * x * x).exp();
        let mut x = [0.0f64; 257];
        x[0] = ZIG_V / pdf(ZIG_R);
        x[1] = ZIG_R;
        for i in 1..255 {
            x[i + 1] = (-2.0 * (ZIG_V / x[i] + pdf(x[i])).ln()).sqrt();
        }
        x[256] = 0.0;
        Ziggurat { x: x.map(|v| v as f32), f: x.map(pdf) }
    })
}

impl Normal {
    fn new(seed: u64) -> Self {
        Normal { state: seed, spare: None }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1).
    fn open01(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    fn next_u32(&mut self) -> u32 {
        match self.spare.take() {
            Some(w) => w,
            None => {
                let b = self.next_u64();
                self.spare = Some((b >> 32) as u32);
                b as u32
            }
        }
    }

    fn sample(&mut self) -> f32 {
        let z = ziggurat();
        loop {
            // Low 8 bits: the layer; high 24 bits: the position in it, in [−1, 1).
            let w = self.next_u32();
            let i = (w & 0xff) as usize;
            let u = (w >> 8) as f32 * (2.0 / (1u32 << 24) as f32) - 1.0;
            let x = u * z.x[i];
            if x.abs() < z.x[i + 1] {
                return x;
            }
            if i == 0 {
                // The tail beyond R (Marsaglia's method).
                loop {
                    let t = -self.open01().ln() / ZIG_R;
                    let y = -self.open01().ln();
                    if 2.0 * y >= t * t {
                        return (ZIG_R + t).copysign(u as f64) as f32;
                    }
                }
            }
            let xd = x as f64;
            if z.f[i + 1] + (z.f[i] - z.f[i + 1]) * self.open01() < (-0.5 * xd * xd).exp() {
                return x;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::reference;

    fn random_view(w: usize, h: usize, seed: u64) -> View {
        let mut n = Normal::new(seed);
        let color = (0..w * h).map(|_| [0.0; 3].map(|_: f32| (n.next_u64() >> 40) as f32 / (1u64 << 24) as f32)).collect();
        View { width: w, height: h, color, depth: vec![f32::INFINITY; w * h], id: vec![0; w * h] }
    }

    #[test]
    fn blur_is_the_clamped_box_of_the_reference() {
        for (w, h, r) in [(37, 23, 1), (37, 23, 3), (16, 9, 12), (5, 40, 2), (1, 1, 4)] {
            let mut fast = random_view(w, h, 11);
            let mut slow = fast.clone();
            degrade(&mut fast, r, 0.0, 0);
            reference::degrade(&mut slow, r, 0.0, 0);
            let worst = fast.color.as_flattened().iter().zip(slow.color.as_flattened()).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
            assert!(worst < 1e-5, "{w}×{h}, r = {r}: differs by {worst}");
        }
    }

    #[test]
    fn noise_is_standard_normal_and_seeded() {
        let mut g = Normal::new(3);
        let xs: Vec<f64> = (0..1_000_000).map(|_| g.sample() as f64).collect();
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let kurt = xs.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n / (var * var);
        let beyond = |t: f64| xs.iter().filter(|x| x.abs() > t).count() as f64 / n;
        assert!(mean.abs() < 0.004, "mean {mean}");
        assert!((var - 1.0).abs() < 0.006, "variance {var}");
        assert!((kurt - 3.0).abs() < 0.03, "kurtosis {kurt}");
        assert!((beyond(1.0) - 0.3173).abs() < 0.002, "P(|x| > 1) = {}", beyond(1.0));
        assert!((beyond(2.0) - 0.0455).abs() < 0.001, "P(|x| > 2) = {}", beyond(2.0));
        assert!((beyond(3.0) - 0.0027).abs() < 0.0003, "P(|x| > 3) = {}", beyond(3.0));
        assert!(beyond(ZIG_R) > 0.0, "the tail beyond R is drawn");
        let (mut a, mut b) = (random_view(8, 8, 1), random_view(8, 8, 1));
        degrade(&mut a, 0, 3.0, 42);
        degrade(&mut b, 0, 3.0, 42);
        assert_eq!(a.color, b.color);
        let mut c = random_view(8, 8, 1);
        degrade(&mut c, 0, 3.0, 43);
        assert_ne!(a.color, c.color);
    }
}
