//! Viscous stresses in the contact region (MODEL.md §2.2), reduced units.
//!
//! Every elastic force f(ζ) gets a partner A (df/dζ) (dζ/dt) with
//! A = (η/3) (1 − ν²)(1 − 2ν) / (E ν²), a time (here in units of T).

/// The viscous time constant of the material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viscous {
    /// A in units of T.
    pub time: f64,
}

impl Viscous {
    /// From SI material values: η in Pa·s, E in Pa, T in s.
    pub fn new(
        shear_viscosity_pa_s: f64,
        poisson_ratio: f64,
        young_pa: f64,
        time_unit_s: f64,
    ) -> Self {
        let nu = poisson_ratio;
        let a_s =
            shear_viscosity_pa_s / 3.0 * (1.0 - nu * nu) * (1.0 - 2.0 * nu) / (young_pa * nu * nu);
        Viscous {
            time: a_s / time_unit_s,
        }
    }

    /// The partner A (df/dζ) ζ̇ of a force with stiffness `df_dzeta` at rate `zeta_rate`.
    #[inline(always)]
    pub fn partner(&self, df_dzeta: f64, zeta_rate: f64) -> f64 {
        self.time * df_dzeta * zeta_rate
    }
}
