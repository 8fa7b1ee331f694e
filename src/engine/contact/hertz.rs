//! Elastic repulsion, modified Hertz law (MODEL.md §2.1), reduced units (d = E = 1).
//!
//! f_e(h) = K_H ĥ^{3/2} (1 + c_H ĥ), K_H = 1 / (3 (1 − ν²)); h is the overlap.

/// Coefficients of the modified Hertz law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hertz {
    /// K_H = E / (3 (1 − ν²)), units of E.
    pub stiffness: f64,
    /// Large-strain correction c_H (0: plain Hertz for two equal spheres).
    pub c_h: f64,
}

impl Hertz {
    pub fn new(poisson_ratio: f64, c_h: f64) -> Self {
        Hertz {
            stiffness: 1.0 / (3.0 * (1.0 - poisson_ratio * poisson_ratio)),
            c_h,
        }
    }

    /// Force at overlap `h` > 0, given `sqrt_h` = √h (shared with the contact radius).
    #[inline(always)]
    pub fn force(&self, h: f64, sqrt_h: f64) -> f64 {
        self.stiffness * h * sqrt_h * (1.0 + self.c_h * h)
    }

    /// df_e/dh at overlap `h`: K_H √h (3/2 + 5/2 c_H h), the stiffness of the
    /// normal viscous partner A f_e'(h) ḣ (MODEL.md §2.2).
    #[inline(always)]
    pub fn stiffness_at(&self, h: f64, sqrt_h: f64) -> f64 {
        self.stiffness * sqrt_h * (1.5 + 2.5 * self.c_h * h)
    }

    /// Elastic energy stored at overlap `h` ≥ 0: ∫₀ʰ f_e.
    pub fn energy(&self, h: f64) -> f64 {
        if h <= 0.0 {
            return 0.0;
        }
        self.stiffness * (0.4 * h.powf(2.5) + self.c_h * (2.0 / 7.0) * h.powf(3.5))
    }
}
