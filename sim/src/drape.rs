//! How a suture lies over a support (a phantom) for the scene generator: it does not hug the
//! support's sides down to the tissue. A thread whose rest shape is straight bends over a
//! length set by its stiffness against its weight, the elastic length ℓ = (EI / (ρ_l·g))^(1/3)
//! (2-0 silk: about 24 mm), so it leaves the support's top and comes down to the tissue in free
//! spans of about that length on either side (docs/simulator.md, "The paper's setups"). The
//! generator's initial path is the thread's rest shape (its memory), so it must be that shape:
//! over each support, the height profile is raised to its upper concave hull within ℓ of the
//! support.

/// The elastic length (m) of a thread of bending stiffness `ei_n_m2` and linear density
/// `linear_density_kg_m` under `gravity_m_s2`.
pub fn elastic_length_m(ei_n_m2: f64, linear_density_kg_m: f64, gravity_m_s2: f64) -> f64 {
    (ei_n_m2 / (linear_density_kg_m * gravity_m_s2).max(1e-18)).cbrt()
}

/// Raises the heights above the tissue `h` (sampled every `ds` along the path) where a support
/// lifts the thread (`supported[i]`) and within `span_m` of it to the upper concave hull of the
/// profile there (the window's ends keep their heights), so the thread spans from the support's
/// top to the tissue instead of following the support's sides.
pub fn span_supports(h: &[f64], supported: &[bool], ds: f64, span_m: f64) -> Vec<f64> {
    let n = h.len();
    let w = (span_m / ds).round() as usize;
    let mut out = h.to_vec();
    let mut i = 0;
    while i < n {
        if !supported[i] {
            i += 1;
            continue;
        }
        let mut j = i;
        while j + 1 < n && supported[j + 1] {
            j += 1;
        }
        let (lo, hi) = (i.saturating_sub(w), (j + w).min(n - 1));
        let hull = upper_hull(&out[lo..=hi]);
        for (k, z) in out[lo..=hi].iter_mut().enumerate() {
            *z = z.max(hull[k]);
        }
        i = j + 1;
    }
    out
}

/// The upper concave hull of the points (k, h_k), evaluated at every k.
fn upper_hull(h: &[f64]) -> Vec<f64> {
    let mut hull: Vec<usize> = Vec::new();
    for k in 0..h.len() {
        while hull.len() >= 2 {
            let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            // b lies on or below the chord a–k: not on the upper hull
            let cross = (b - a) as f64 * (h[k] - h[a]) - (k - a) as f64 * (h[b] - h[a]);
            if cross >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(k);
    }
    let mut out = vec![0.0; h.len()];
    for p in hull.windows(2) {
        let (a, b) = (p[0], p[1]);
        for (k, o) in out.iter_mut().enumerate().take(b + 1).skip(a) {
            *o = h[a] + (h[b] - h[a]) * (k - a) as f64 / (b - a) as f64;
        }
    }
    if hull.len() == 1 {
        out[0] = h[0];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silk_bends_over_centimetres() {
        let l = elastic_length_m(1.5e-8, 1.05e-4, 9.81);
        assert!(l > 0.02 && l < 0.03, "{l}");
    }

    #[test]
    fn a_thread_over_a_cylinder_spans_down_to_the_tissue_in_straight_lines() {
        // A 6 mm radius cylinder on flat tissue, crossed at right angles; samples every 0.5 mm.
        let ds = 0.0005;
        let r = 0.006;
        let x: Vec<f64> = (0..201).map(|k| (k as f64 - 100.0) * ds).collect();
        let h: Vec<f64> = x.iter().map(|x| if x.abs() < r { r + (r * r - x * x).sqrt() } else { 0.0 }).collect();
        let supported: Vec<bool> = h.iter().map(|h| *h > 0.0).collect();
        let out = span_supports(&h, &supported, ds, 0.02);
        // the top stays, nothing goes down, the far ends (beyond the span) stay on the tissue
        assert!((out[100] - h[100]).abs() < 1e-12);
        assert!(out.iter().zip(&h).all(|(o, h)| o >= &(h - 1e-12)));
        assert_eq!(out[0], 0.0);
        assert_eq!(out[200], 0.0);
        // beside the cylinder (x = 8 mm) the thread is in the air, several mm up
        assert!(out[116] > 0.004, "{}", out[116]);
        // and it comes down in a straight line (no curvature between 10 and 20 mm out)
        let (a, b, c) = (out[120], out[130], out[140]);
        assert!((a - 2.0 * b + c).abs() < 1e-9);
    }
}
