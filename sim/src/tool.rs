//! The shape of a PSM tool at its current pose and jaw angle: two jaw blades, the wrist and
//! the shaft, as the bodies the thread, the needle, the tissue and the other tool touch.
//!
//! Gripper frame (docs/method.md §4): origin where the blade tips meet, +y the approach
//! direction (from the wrist to the tips), the blades open symmetrically about the x = 0 plane
//! and close along ±x, a grasped thread runs along z. The pivot is `jaw.length_m` behind the
//! tips (−y). Each blade is a plate `jaw.depth_m` wide along z whose inner face runs from the
//! pivot to its tip at half the jaw angle from the midplane; the plate is
//! `2·blade_half_thickness_m` thick, outwards of that face. Behind the pivot a wrist and then
//! the shaft are capsules along −y.

use nalgebra::{Isometry3, Point3, Vector3};

use crate::scene::JawConfig;

type V3 = Vector3<f64>;

/// Dimensions of the instrument behind the jaw (an 8 mm EndoWrist-like needle driver).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstrumentShape {
    pub wrist_length_m: f64,
    pub wrist_radius_m: f64,
    pub shaft_length_m: f64,
    pub shaft_radius_m: f64,
}

impl Default for InstrumentShape {
    fn default() -> Self {
        InstrumentShape { wrist_length_m: 0.010, wrist_radius_m: 0.0025, shaft_length_m: 0.08, shaft_radius_m: 0.004 }
    }
}

/// Which part of a tool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ToolPart {
    Blade,
    Wrist,
    Shaft,
}

/// A flat plate with rounded edges: the rectangle `origin + s·u + t·w`, s ∈ [0, length],
/// t ∈ [−half_width, half_width], swept by a sphere of `radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plate {
    pub origin: V3,
    pub u: V3,
    pub w: V3,
    pub length: f64,
    pub half_width: f64,
    pub radius: f64,
}

impl Plate {
    /// The closest point of the plate's mid-rectangle to `p`.
    pub fn closest(&self, p: &V3) -> V3 {
        let d = p - self.origin;
        let s = d.dot(&self.u).clamp(0.0, self.length);
        let t = d.dot(&self.w).clamp(-self.half_width, self.half_width);
        self.origin + self.u * s + self.w * t
    }
    /// Whether `p` projects inside the rectangle (not past an edge).
    pub fn over(&self, p: &V3) -> bool {
        let d = p - self.origin;
        let s = d.dot(&self.u);
        let t = d.dot(&self.w);
        (0.0..=self.length).contains(&s) && t.abs() <= self.half_width
    }
    /// The plate normal.
    pub fn normal(&self) -> V3 {
        self.u.cross(&self.w)
    }
}

/// A capsule: segment a–b swept by a sphere of `radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: V3,
    pub b: V3,
    pub radius: f64,
}

impl Capsule {
    /// The closest point of the axis to `p`.
    pub fn closest(&self, p: &V3) -> V3 {
        let ab = self.b - self.a;
        let t = ((p - self.a).dot(&ab) / ab.norm_squared().max(1e-18)).clamp(0.0, 1.0);
        self.a + ab * t
    }
}

/// One tool, posed: what the world's contact code asks of it.
#[derive(Debug, Clone, PartialEq)]
pub struct ToolShape {
    /// world_T_gripper.
    pub tip: Isometry3<f64>,
    /// Jaw angle used for the blades (≥ 0: negative commanded angles squeeze closed blades).
    pub opening_rad: f64,
    pub jaw_length_m: f64,
    pub jaw_depth_m: f64,
    pub blade_half_thickness_m: f64,
    pub blades: [Plate; 2],
    pub wrist: Capsule,
    pub shaft: Capsule,
}

impl ToolShape {
    pub fn new(tip: Isometry3<f64>, jaw_rad: f64, jaw: &JawConfig, instrument: &InstrumentShape) -> Self {
        let opening_rad = jaw_rad.max(0.0);
        let (l, half) = (jaw.length_m, opening_rad / 2.0);
        let rb = jaw.blade_half_thickness_m;
        let r = tip.rotation;
        let pivot = tip * Point3::new(0.0, -l, 0.0);
        let w = r * V3::z();
        let blade = |side: f64| {
            let u_local = V3::new(side * half.sin(), half.cos(), 0.0);
            let out_local = V3::new(side * half.cos(), -half.sin(), 0.0);
            Plate { origin: pivot.coords + r * (out_local * rb), u: r * u_local, w, length: l, half_width: jaw.depth_m / 2.0, radius: rb }
        };
        let back = r * V3::y();
        let wrist_end = pivot.coords - back * instrument.wrist_length_m;
        ToolShape {
            tip,
            opening_rad,
            jaw_length_m: l,
            jaw_depth_m: jaw.depth_m,
            blade_half_thickness_m: rb,
            blades: [blade(1.0), blade(-1.0)],
            wrist: Capsule { a: pivot.coords, b: wrist_end, radius: instrument.wrist_radius_m },
            shaft: Capsule { a: wrist_end, b: wrist_end - back * instrument.shaft_length_m, radius: instrument.shaft_radius_m },
        }
    }

    /// A point in the gripper frame.
    pub fn local(&self, p: &V3) -> V3 {
        (self.tip.inverse() * Point3::from(*p)).coords
    }

    /// Half the gap between the inner faces at `r` from the pivot (m).
    pub fn half_gap_at(&self, r: f64) -> f64 {
        r.clamp(0.0, self.jaw_length_m) * (self.opening_rad / 2.0).sin()
    }

    /// Whether a gripper-frame point lies between the blades (inside the wedge, within the
    /// jaw's length and depth), inflated by `margin`.
    pub fn in_wedge(&self, local: &V3, margin: f64) -> bool {
        let r = local.y + self.jaw_length_m;
        if r < -margin || r > self.jaw_length_m + margin || local.z.abs() > self.jaw_depth_m / 2.0 + margin {
            return false;
        }
        local.x.abs() <= self.half_gap_at(r) + margin
    }

    /// Bounding sphere (centre, radius) of the whole tool.
    pub fn bounds(&self) -> (V3, f64) {
        let c = (self.blades[0].origin + self.shaft.b) * 0.5;
        let r = (self.shaft.b - self.tip.translation.vector).norm() / 2.0 + self.shaft.radius + self.jaw_length_m;
        (c, r)
    }

    /// Sample points on the tool's outer surface facing −n (the side that meets a surface with
    /// outward normal n), per part, for contact with the tissue and props: the blade tips and
    /// corners, points along the wrist and the shaft.
    pub fn probe_points(&self, down: &V3) -> Vec<(ToolPart, V3)> {
        let mut out = Vec::with_capacity(24);
        for b in &self.blades {
            for s in [0.5, 1.0] {
                for t in [-1.0, 0.0, 1.0] {
                    out.push((ToolPart::Blade, b.origin + b.u * (s * b.length) + b.w * (t * b.half_width) + down * b.radius));
                }
            }
        }
        for (part, c, k) in [(ToolPart::Wrist, &self.wrist, 3), (ToolPart::Shaft, &self.shaft, 6)] {
            for i in 0..=k {
                let p = c.a + (c.b - c.a) * (i as f64 / k as f64);
                out.push((part, p + down * c.radius));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Translation3, UnitQuaternion};

    fn shape(jaw_rad: f64) -> ToolShape {
        ToolShape::new(Isometry3::identity(), jaw_rad, &JawConfig::default(), &InstrumentShape::default())
    }

    #[test]
    fn blades_meet_at_the_tips_and_open_by_the_jaw_angle() {
        let s = shape(0.8);
        let j = JawConfig::default();
        let half: f64 = 0.4;
        for (b, side) in s.blades.iter().zip([1.0, -1.0]) {
            // The inner face (the plate's mid-rectangle less its radius, outwards) runs from the
            // pivot (x = 0) to l·sin(a/2) off the midplane at the tip.
            let out = V3::new(side * half.cos(), -half.sin(), 0.0);
            let pivot_face = b.origin - out * b.radius;
            let tip_face = b.origin + b.u * b.length - out * b.radius;
            assert!(pivot_face.x.abs() < 1e-15 && (pivot_face.y + j.length_m).abs() < 1e-15, "{pivot_face}");
            assert!((tip_face.x - side * j.length_m * half.sin()).abs() < 1e-12, "{tip_face}");
        }
        assert!((s.half_gap_at(j.length_m) - j.length_m * (0.4f64).sin()).abs() < 1e-15);
    }

    #[test]
    fn wedge_table() {
        let s = shape(0.8);
        // (gripper-frame point, inside?)
        for (p, want) in [
            (V3::new(0.0, -0.001, 0.0), true),
            (V3::new(0.003, -0.0005, 0.0), true),
            (V3::new(0.003, -0.008, 0.0), false),
            (V3::new(0.0, 0.002, 0.0), false),
            (V3::new(0.0, -0.001, 0.003), false),
        ] {
            assert_eq!(s.in_wedge(&p, 0.0), want, "{p}");
        }
    }

    #[test]
    fn posed_tool_puts_the_shaft_behind_the_tips() {
        let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_axis_angle(&V3::x_axis(), std::f64::consts::FRAC_PI_2));
        let tip = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.05), rot);
        let s = ToolShape::new(tip, 0.0, &JawConfig::default(), &InstrumentShape::default());
        // The approach axis y maps to world +z here: the shaft lies below the tips.
        assert!(s.shaft.b.z < s.wrist.a.z && s.wrist.a.z < 0.05);
        let local = s.local(&V3::new(0.0, 0.0, 0.05));
        assert!(local.norm() < 1e-12);
    }
}
