//! Dispersive attraction, Hamaker's formula for two equal spheres (MODEL.md §2.4), reduced units.
//!
//! f_a(r) = A_H d⁶ / (6 r³ (r² − d²)²) evaluated at r = d + max(s, δ₀), shifted so
//! that it vanishes at the cutoff gap s_c (continuous force), zero beyond.

/// Coefficients of the Hamaker attraction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hamaker {
    /// A_H / (E d³).
    pub constant: f64,
    /// Centre distance below which the force is held constant: d + δ₀.
    pub min_distance: f64,
    /// Centre distance of the cutoff: d + s_c.
    pub cutoff: f64,
    /// f_a at the cutoff, subtracted everywhere inside it.
    pub shift: f64,
    /// The unshifted energy at the cutoff, which [`Hamaker::energy`] subtracts
    /// (computed once: a logarithm per pair and sample otherwise).
    pub cutoff_energy: f64,
}

/// Unshifted Hamaker force magnitude between two unit spheres at centre distance r > 1.
#[inline(always)]
pub fn sphere_force(constant: f64, r: f64) -> f64 {
    let r2 = r * r;
    let g = r2 - 1.0;
    constant / (6.0 * r2 * r * g * g)
}

/// Hamaker's sphere–sphere interaction energy (negative) at centre distance r > 1, unit spheres.
pub fn sphere_energy(constant: f64, r: f64) -> f64 {
    let r2 = r * r;
    -constant / 6.0 * (0.5 / (r2 - 1.0) + 0.5 / r2 + (1.0 - 1.0 / r2).ln())
}

impl Hamaker {
    /// From reduced values: A_H/(E d³), δ₀/d, s_c/d.
    pub fn new(constant: f64, min_gap: f64, cutoff_gap: f64) -> Self {
        let cutoff = 1.0 + cutoff_gap;
        Hamaker {
            constant,
            min_distance: 1.0 + min_gap,
            cutoff,
            shift: sphere_force(constant, cutoff),
            cutoff_energy: sphere_energy(constant, cutoff),
        }
    }

    /// Attractive force magnitude at centre distance `r`: capped at d + δ₀,
    /// shifted, zero at and beyond the cutoff.
    #[inline(always)]
    pub fn force(&self, r: f64) -> f64 {
        if r < self.cutoff {
            sphere_force(self.constant, r.max(self.min_distance)) - self.shift
        } else {
            0.0
        }
    }

    /// Force at contact, f_a(d + δ₀) with the shift: the value the initial structure balances.
    pub fn contact_force(&self) -> f64 {
        self.force(self.min_distance)
    }

    /// Potential energy of the shifted, capped force: −∫_r^{r_c} f dr' (zero beyond the cutoff).
    pub fn energy(&self, r: f64) -> f64 {
        if r >= self.cutoff {
            return 0.0;
        }
        let outer = |r: f64| {
            sphere_energy(self.constant, r) - self.cutoff_energy + self.shift * (self.cutoff - r)
        };
        if r >= self.min_distance {
            outer(r)
        } else {
            outer(self.min_distance) - self.contact_force() * (self.min_distance - r)
        }
    }
}
