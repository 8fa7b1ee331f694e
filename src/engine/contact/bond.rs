//! Strong interparticle bonds, "system II" (MODEL.md §2.5; reconstruction), reduced units.
//!
//! A bond forms when an unbonded pair comes into contact. It resists relative
//! rotation (M = −k_r θ_r on j, +k_r θ_r on i, k_r = (2/3) E a_e³ / (1 − ν²),
//! a_e = max(a, a_b)), does not slide, holds tension k_b h for h < 0
//! (k_b = E a_b / (1 − ν²)) and breaks when the largest neck stress
//! max(T/(π a_e²) + 4|M|/(π a_e³), 2|f_t|/(π a_e²)) exceeds σ_b.

/// Bond state of a pair, stored with its contact history.
pub mod state {
    /// Not bonded; a bond forms at the next contact.
    pub const FREE: u8 = 0;
    /// Bonded.
    pub const BONDED: u8 = 1;
    /// The bond broke while in contact: an ordinary frictional contact that
    /// forms a new bond only after it separates and touches again.
    pub const BROKEN: u8 = 2;
}

/// Coefficients of the bond law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bond {
    /// Neck radius a_b / d.
    pub neck_radius: f64,
    /// Tension stiffness k_b = E a_b / (1 − ν²), units of E d.
    pub tension_stiffness: f64,
    /// (2/3) / (1 − ν²): k_r = flexure_coefficient · a_e³.
    pub flexure_coefficient: f64,
    /// σ_b / E.
    pub strength: f64,
}

impl Bond {
    /// From reduced values: a_b/d, σ_b/E.
    pub fn new(poisson_ratio: f64, neck_radius: f64, strength: f64) -> Self {
        let c = 1.0 - poisson_ratio * poisson_ratio;
        Bond {
            neck_radius,
            tension_stiffness: neck_radius / c,
            flexure_coefficient: 2.0 / (3.0 * c),
            strength,
        }
    }

    /// Effective neck radius a_e = max(a, a_b).
    #[inline(always)]
    pub fn effective_radius(&self, contact_radius: f64) -> f64 {
        contact_radius.max(self.neck_radius)
    }

    /// The tension −k_b h of a bond at overlap `h`: positive where it is
    /// stretched (h < 0), 0 in compression, where Hertz acts.
    #[inline(always)]
    pub fn tension(&self, h: f64) -> f64 {
        if h < 0.0 {
            -self.tension_stiffness * h
        } else {
            0.0
        }
    }

    /// Flexural stiffness k_r at effective radius `a_e`.
    #[inline(always)]
    pub fn flexure_stiffness(&self, a_e: f64) -> f64 {
        self.flexure_coefficient * a_e * a_e * a_e
    }

    /// The largest neck stress of a bond carrying `tension` (≥ 0), moment `moment`
    /// and tangential force `tangential`, at effective radius `a_e`: the bond
    /// breaks where it exceeds [`Bond::strength`].
    #[inline(always)]
    pub fn neck_stress(&self, tension: f64, moment: f64, tangential: f64, a_e: f64) -> f64 {
        let area = std::f64::consts::PI * a_e * a_e;
        let normal = tension / area + 4.0 * moment.abs() / (area * a_e);
        let shear = 2.0 * tangential.abs() / area;
        normal.max(shear)
    }

    /// Stretch −h at which tension alone breaks the bond: beyond it no bond survives.
    pub fn breaking_stretch(&self) -> f64 {
        self.strength * std::f64::consts::PI * self.neck_radius * self.neck_radius
            / self.tension_stiffness
    }
}
