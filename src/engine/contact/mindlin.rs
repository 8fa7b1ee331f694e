//! Tangential force, linearised Cattaneo–Mindlin law with the Coulomb limit (MODEL.md §2.3).
//!
//! f_t = c_m a E (ξ + A ξ̇), c_m = 4 / ((2 − ν)(1 + ν)), a = (h d)^½ / 2 the contact
//! radius. When c_m a E |ξ| exceeds μ f_e the contact slides: ξ is cut back to
//! the limit and the viscous part is dropped.

use super::viscous::Viscous;

/// Coefficients of the tangential law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mindlin {
    /// c_m = 4 / ((2 − ν)(1 + ν)).
    pub c_m: f64,
    /// Coulomb friction coefficient μ.
    pub mu: f64,
}

/// Result of one evaluation of the tangential law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tangential {
    /// Tangential force f_t (the force on j is −f_t t).
    pub force: f64,
    /// Tangential displacement ξ after this step (possibly cut back).
    pub displacement: f64,
    /// Whether the contact slid (Coulomb limit reached).
    pub sliding: bool,
    /// What the slip took: the limit force times the slip |ξ_trial| − |ξ_cut|
    /// (0 while sticking; units of E d³).
    pub slip: f64,
    /// The dashpot's power A k_t ξ̇² (0 while sliding or without the viscous law).
    pub viscous_power: f64,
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

    /// Advance ξ by ξ̇ dt and evaluate the force of a pair in contact.
    ///
    /// `viscous` is the viscous law (`None` when it is off); `limit` is μ f_e,
    /// or `f64::INFINITY` for a bonded pair, which does not slide. The spring
    /// alone is compared with the limit; a sliding contact is cut back to
    /// |k_t ξ| = limit and carries the limit force, without its dashpot.
    #[inline(always)]
    pub fn evaluate(
        &self,
        stiffness: f64,
        xi: f64,
        xi_rate: f64,
        dt: f64,
        viscous: Option<&Viscous>,
        limit: f64,
    ) -> Tangential {
        let xi_trial = xi + xi_rate * dt;
        let spring = stiffness * xi_trial;
        if spring.abs() > limit {
            let cut = if stiffness > 0.0 {
                limit / stiffness
            } else {
                0.0
            };
            Tangential {
                force: limit.copysign(xi_trial),
                displacement: cut.copysign(xi_trial),
                sliding: true,
                slip: limit * (xi_trial.abs() - cut),
                viscous_power: 0.0,
            }
        } else {
            let dashpot = viscous.map_or(0.0, |v| v.partner(stiffness, xi_rate));
            Tangential {
                force: spring + dashpot,
                displacement: xi_trial,
                sliding: false,
                slip: 0.0,
                viscous_power: dashpot * xi_rate,
            }
        }
    }
}
