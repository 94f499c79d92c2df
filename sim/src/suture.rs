//! Suture presets by USP size and material: the mechanical properties the thread simulation
//! needs, from the material's density and modulus and the size's diameter.
//!
//! | preset | construction | diameter | EI (N·m²) | EA (N) | on tissue μ |
//! |---|---|---|---|---|---|
//! | `2-0 silk` | braided | 0.32 mm | 1.5e-8 | 250 | 0.5 |
//! | `3-0 silk` | braided | 0.22 mm | 3.4e-9 | 115 | 0.5 |
//! | `2-0 nylon` | monofilament | 0.32 mm | 1.3e-6 | 200 | 0.3 |
//! | `3-0 nylon` | monofilament | 0.22 mm | 2.9e-7 | 95 | 0.3 |
//!
//! Diameters are the middle of the USP ranges (2-0: 0.300–0.339 mm, 3-0: 0.200–0.249 mm).
//! Monofilament nylon: E ≈ 2.5 GPa, density 1140 kg/m³, EI = E·πd⁴/64. Braided silk is far
//! floppier than a solid fibre of its diameter (the fibres slide on each other): EI of the order
//! of 1e-8 N·m² at 2-0, scaled by d⁴ at 3-0; density 1300 kg/m³ with the braid's voids, axial
//! stiffness from an effective modulus of about 3 GPa. Friction on wet tissue: a braid grips
//! more than a smooth monofilament.

use serde::{Deserialize, Serialize};

/// The mechanical description of one suture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SutureProperties {
    /// Diameter (m).
    pub diameter_m: f64,
    /// Mass per metre (kg/m).
    pub linear_density_kg_m: f64,
    /// Bending stiffness EI (N·m²).
    pub bending_stiffness_n_m2: f64,
    /// Axial stiffness EA (N): the strain under a pull F is F / EA.
    pub axial_stiffness_n: f64,
    /// Coulomb friction on tissue.
    pub tissue_friction: f64,
    /// Coulomb friction thread on thread.
    pub self_friction: f64,
    /// Coulomb friction between the jaws and the thread.
    pub jaw_friction: f64,
}

/// The names of the presets, for errors and docs.
pub const PRESETS: [&str; 4] = ["2-0 silk", "3-0 silk", "2-0 nylon", "3-0 nylon"];

/// The default suture.
pub const DEFAULT_PRESET: &str = "2-0 silk";

fn monofilament(diameter_m: f64) -> SutureProperties {
    let (e, rho) = (2.5e9, 1140.0);
    let r = diameter_m / 2.0;
    let area = std::f64::consts::PI * r * r;
    SutureProperties {
        diameter_m,
        linear_density_kg_m: rho * area,
        bending_stiffness_n_m2: e * std::f64::consts::PI * r.powi(4) / 4.0,
        axial_stiffness_n: e * area,
        tissue_friction: 0.3,
        self_friction: 0.2,
        jaw_friction: 0.3,
    }
}

fn braided(diameter_m: f64) -> SutureProperties {
    let r = diameter_m / 2.0;
    let area = std::f64::consts::PI * r * r;
    SutureProperties {
        diameter_m,
        linear_density_kg_m: 1300.0 * area,
        bending_stiffness_n_m2: 1.5e-8 * (diameter_m / 0.32e-3).powi(4),
        axial_stiffness_n: 3.0e9 * area,
        tissue_friction: 0.5,
        self_friction: 0.4,
        jaw_friction: 0.4,
    }
}

/// The properties of a preset by name (`"3-0 nylon"`), or `None` for an unknown name.
pub fn preset(name: &str) -> Option<SutureProperties> {
    match name.trim().to_ascii_lowercase().as_str() {
        "2-0 silk" => Some(braided(0.32e-3)),
        "3-0 silk" => Some(braided(0.22e-3)),
        "2-0 nylon" => Some(monofilament(0.32e-3)),
        "3-0 nylon" => Some(monofilament(0.22e-3)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_match_the_table_of_the_module_doc() {
        // (name, EI, EA) rounded as the table gives them
        for (name, ei, ea) in [("2-0 silk", 1.5e-8, 250.0), ("3-0 silk", 3.4e-9, 115.0), ("2-0 nylon", 1.3e-6, 200.0), ("3-0 nylon", 2.9e-7, 95.0)] {
            let p = preset(name).unwrap();
            assert!((p.bending_stiffness_n_m2 / ei - 1.0).abs() < 0.12, "{name}: EI {}", p.bending_stiffness_n_m2);
            assert!((p.axial_stiffness_n / ea - 1.0).abs() < 0.12, "{name}: EA {}", p.axial_stiffness_n);
            assert!(p.axial_stiffness_n >= 50.0, "{name}: ≤ 1 % strain under 0.5 N");
        }
        assert!(preset("5-0 catgut").is_none());
        assert!(preset(" 3-0 Nylon ").is_some());
        for name in PRESETS {
            assert!(preset(name).is_some());
        }
    }
}
