//! The static surroundings the thread, the needle and the tools touch: the tissue height
//! field, rigid props ("phantoms", capsules lying on the tissue) and gauze sheets.
//!
//! Gauze is a thin sheet `lift_m` above the tissue. Thread and needle rest on it or lie under
//! it — whichever side they were on at the start of the step they stay on — with the gauze's
//! high friction, so a thread pulled from under a gauze catches on it.

use nalgebra::Vector3;

use crate::scene::{GauzeConfig, PropConfig};
use crate::tissue::HeightField;

type V3 = Vector3<f64>;

/// Friction coefficient of gauze (woven cotton on suture or steel).
pub const GAUZE_FRICTION: f64 = 1.0;

/// Half-thickness of a gauze sheet (m).
pub const GAUZE_HALF_THICKNESS_M: f64 = 0.0002;

/// What a point touches, and how deep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// Penetration depth (m, > 0 when touching).
    pub depth_m: f64,
    /// Direction to push the point out along.
    pub normal: V3,
    /// Coulomb friction coefficient of the surface for the touching body.
    pub friction: f64,
    pub surface: Surface,
}

/// Which surface a point touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    Tissue,
    Prop(usize),
    Gauze(usize),
}

/// A gauze sheet with its frame precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct Gauze {
    pub config: GauzeConfig,
    cos: f64,
    sin: f64,
}

impl Gauze {
    pub fn new(config: GauzeConfig) -> Self {
        Gauze { cos: config.yaw_rad.cos(), sin: config.yaw_rad.sin(), config }
    }
    /// Whether (x, y) lies under the sheet.
    pub fn covers(&self, x: f64, y: f64) -> bool {
        let (dx, dy) = (x - self.config.center_m[0], y - self.config.center_m[1]);
        let (u, v) = (dx * self.cos + dy * self.sin, -dx * self.sin + dy * self.cos);
        u.abs() <= self.config.size_m[0] / 2.0 && v.abs() <= self.config.size_m[1] / 2.0
    }
}

/// The tissue, props and gauze.
#[derive(Debug, Clone)]
pub struct Environment {
    pub tissue: HeightField,
    pub props: Vec<PropConfig>,
    pub gauze: Vec<Gauze>,
}

impl Environment {
    pub fn new(tissue: HeightField, props: Vec<PropConfig>, gauze: &[GauzeConfig]) -> Self {
        Environment { tissue, props, gauze: gauze.iter().copied().map(Gauze::new).collect() }
    }

    /// Signed distance of `p` from the tissue and props (negative inside), the outward
    /// normal there, and which surface is nearest.
    pub fn distance(&self, p: &V3) -> (f64, V3, Surface) {
        let h = self.tissue.height(p.x, p.y);
        let mut best = if p.z - h > 0.002 {
            // Far above the surface: the vertical gap is distance enough, no normal needed.
            (p.z - h, V3::z(), Surface::Tissue)
        } else {
            let (_, n) = self.tissue.height_normal(p.x, p.y);
            ((p.z - h) * n.z, n, Surface::Tissue)
        };
        for (k, pr) in self.props.iter().enumerate() {
            let a = V3::from(pr.from_m);
            let b = V3::from(pr.to_m);
            let ab = b - a;
            let t = ((p - a).dot(&ab) / ab.norm_squared().max(1e-18)).clamp(0.0, 1.0);
            let d = p - (a + ab * t);
            let dn = d.norm();
            let dist = dn - pr.radius_m;
            if dist < best.0 {
                let n = if dn > 1e-12 { d / dn } else { V3::z() };
                best = (dist, n, Surface::Prop(k));
            }
        }
        best
    }

    /// How a sphere of `radius` at `p` touches the surroundings (the deepest touch), given where
    /// its centre was at the start of the step (`start`, which decides the side of a gauze sheet),
    /// with `friction` the coefficient on tissue and props.
    pub fn touch(&self, p: &V3, start: &V3, radius: f64, friction: f64) -> Option<Touch> {
        let (d, n, s) = self.distance(p);
        let mut best = (d < radius).then_some(Touch { depth_m: radius - d, normal: n, friction, surface: s });
        for (k, g) in self.gauze.iter().enumerate() {
            if !g.covers(p.x, p.y) {
                continue;
            }
            let sheet = self.tissue.height(p.x, p.y) + g.config.lift_m;
            let reach = radius + GAUZE_HALF_THICKNESS_M;
            let above = start.z >= self.tissue.height(start.x, start.y) + g.config.lift_m;
            let depth = if above { sheet + reach - p.z } else { p.z - (sheet - reach) };
            if depth > 0.0 && best.is_none_or(|b| depth > b.depth_m) {
                let normal = if above { V3::z() } else { -V3::z() };
                best = Some(Touch { depth_m: depth, normal, friction: GAUZE_FRICTION, surface: Surface::Gauze(k) });
            }
        }
        best
    }

    /// Height of `p` above the tissue surface below it (m).
    pub fn height_above_tissue(&self, p: &V3) -> f64 {
        p.z - self.tissue.height(p.x, p.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tissue::TissueConfig;

    fn env() -> Environment {
        let tissue = HeightField::from_config(&TissueConfig::default());
        let prop = PropConfig { from_m: [-0.01, 0.02, 0.005], to_m: [0.01, 0.02, 0.005], radius_m: 0.005, color_rgb: [0; 3] };
        let gauze = GauzeConfig { center_m: [0.0, -0.02], size_m: [0.02, 0.02], yaw_rad: 0.3, lift_m: 0.002 };
        Environment::new(tissue, vec![prop], &[gauze])
    }

    #[test]
    fn touch_table() {
        let e = env();
        let r = 0.0001;
        // (point, start, expected surface or None)
        let cases = [
            (V3::new(0.05, 0.0, 0.00005), V3::new(0.05, 0.0, 0.001), Some(Surface::Tissue)),
            (V3::new(0.05, 0.0, 0.001), V3::new(0.05, 0.0, 0.001), None),
            (V3::new(0.0, 0.02, 0.0099), V3::new(0.0, 0.02, 0.011), Some(Surface::Prop(0))),
            (V3::new(0.0, -0.02, 0.0021), V3::new(0.0, -0.02, 0.003), Some(Surface::Gauze(0))),
            (V3::new(0.0, -0.02, 0.0019), V3::new(0.0, -0.02, 0.001), Some(Surface::Gauze(0))),
            (V3::new(0.0, -0.02, 0.001), V3::new(0.0, -0.02, 0.001), None),
        ];
        for (p, start, want) in cases {
            let got = e.touch(&p, &start, r, 0.3).map(|t| t.surface);
            assert_eq!(got, want, "{p:?} from {start:?}");
        }
        // Under the gauze the push is downwards, on it upwards.
        assert!(e.touch(&V3::new(0.0, -0.02, 0.0019), &V3::new(0.0, -0.02, 0.001), r, 0.3).unwrap().normal.z < 0.0);
        assert!(e.touch(&V3::new(0.0, -0.02, 0.0021), &V3::new(0.0, -0.02, 0.003), r, 0.3).unwrap().normal.z > 0.0);
    }
}
