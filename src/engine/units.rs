//! Reduced units of the engine (MODEL.md §1) and their conversion to SI at the boundaries.
//!
//! Inside the engine: length d (particle diameter), mass m (particle mass),
//! time T = (m/(E d))^½, force E d², stress E, energy E d³. Every quantity that
//! leaves the engine is converted here: ns, nm, MPa, zJ.

use super::params::Material;

/// Conversion factors between reduced units and SI for one material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// Particle diameter d, m.
    pub length_m: f64,
    /// Particle mass m = (π/6) ρ_m d³, kg.
    pub mass_kg: f64,
    /// Time unit T = (m/(E d))^½, s.
    pub time_s: f64,
    /// Stress unit E, Pa.
    pub stress_pa: f64,
}

impl Units {
    /// Units of a material (MODEL.md §1 and §6).
    pub fn of(material: &Material) -> Self {
        let length_m = material.diameter_nm * 1e-9;
        let stress_pa = material.young_modulus_gpa * 1e9;
        let mass_kg = std::f64::consts::PI / 6.0 * material.density_kg_m3 * length_m.powi(3);
        let time_s = (mass_kg / (stress_pa * length_m)).sqrt();
        Units {
            length_m,
            mass_kg,
            time_s,
            stress_pa,
        }
    }

    /// Force unit E d², N.
    pub fn force_n(&self) -> f64 {
        self.stress_pa * self.length_m * self.length_m
    }

    /// Energy unit E d³, J.
    pub fn energy_j(&self) -> f64 {
        self.force_n() * self.length_m
    }

    /// Time unit in ns.
    pub fn time_ns(&self) -> f64 {
        self.time_s * 1e9
    }

    /// Reduced stress → MPa.
    pub fn stress_to_mpa(&self, reduced: f64) -> f64 {
        reduced * self.stress_pa * 1e-6
    }

    /// Reduced energy → zJ (1e-21 J; kT at 300 K is 4.14 zJ).
    pub fn energy_to_zj(&self, reduced: f64) -> f64 {
        reduced * self.energy_j() * 1e21
    }

    /// Reduced length → nm.
    pub fn length_to_nm(&self, reduced: f64) -> f64 {
        reduced * self.length_m * 1e9
    }
}
