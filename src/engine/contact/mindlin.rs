//! Tangential force, linearised Cattaneo–Mindlin law with the Coulomb limit (MODEL.md §2.3).
//!
//! f_t = c_m a E (ξ + A ξ̇), c_m = 4 / ((2 − ν)(1 + ν)), a = (h d)^½ / 2 the contact
//! radius. When c_m a E |ξ| exceeds μ f_e the contact slides: ξ is cut back to
//! the limit and the viscous part is dropped.

/// Coefficients of the tangential law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mindlin {
    /// c_m = 4 / ((2 − ν)(1 + ν)).
    pub c_m: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
}

/// Result of one evaluation of the tangential law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangential {
    /// Tangential force f_t (the force on j is −f_t t).
    pub force: f64,
    /// Tangential displacement ξ after this step (possibly cut back).
    pub displacement: f64,
    /// Whether the contact slid (Coulomb limit reached).
    pub sliding: bool,
}

impl Mindlin {
    pub fn new(poisson_ratio: f64, mu: f64) -> Self {
        Mindlin {
            c_m: 4.0 / ((2.0 - poisson_ratio) * (1.0 + poisson_ratio)),
            mu,
        }
    }

    /// Tangential stiffness c_m a E at contact radius `a` (units of E d).
    #[inline(always)]
    pub fn stiffness(&self, a: f64) -> f64 {
        self.c_m * a
    }

    /// Advance ξ by ξ̇ dt and evaluate the force.
    ///
    /// `viscous_time` is A (0 when the viscous law is off); `limit` is μ f_e, or
    /// `f64::INFINITY` for a bonded pair, which does not slide.
    #[inline(always)]
    pub fn evaluate(
        &self,
        stiffness: f64,
        xi: f64,
        xi_rate: f64,
        dt: f64,
        viscous_time: f64,
        limit: f64,
    ) -> Tangential {
        let xi_new = xi + xi_rate * dt;
        let elastic = stiffness * xi_new;
        if elastic.abs() > limit {
            let cut = if stiffness > 0.0 {
                (limit / stiffness).copysign(xi_new)
            } else {
                0.0
            };
            Tangential {
                force: limit.copysign(xi_new),
                displacement: cut,
                sliding: true,
            }
        } else {
            Tangential {
                force: elastic + stiffness * viscous_time * xi_rate,
                displacement: xi_new,
                sliding: false,
            }
        }
    }
}
