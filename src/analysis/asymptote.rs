//! The high-density asymptote (MODEL.md §5.4, eqs. 5–8 of the study):
//! compression of a regular packing of coordination k without rearrangement.
//!
//! ρ_reg(k) = (π/k) / tan(π/k); ρ(h) = ρ_reg / (1 − h/d)²;
//! p = ρ k_av ⟨f_n (d − h)⟩ / (π d³), with f_n the engine's normal contact
//! force without its viscous part (Hertz, minus the Hamaker attraction at
//! contact when that law is on), and k_av(ρ) = a + bρ² fitted to the
//! simulation.

use serde::{Deserialize, Serialize};

use crate::engine::contact::Coefficients;

/// Density of a regular disk packing of coordination `k`.
pub fn regular_density(k: f64) -> f64 {
    let a = std::f64::consts::PI / k;
    a / a.tan()
}

/// The asymptote's pressure (in units of E) at density `rho` with coordination
/// `k`, for the engine's force law: 0 below the density of the regular packing.
pub fn pressure(c: &Coefficients, rho: f64, k: f64) -> f64 {
    // Below two contacts per particle no regular packing carries load.
    if k <= 2.0 || !k.is_finite() {
        return 0.0;
    }
    let rho_reg = regular_density(k);
    if rho <= rho_reg {
        return 0.0;
    }
    let h = 1.0 - (rho_reg / rho).sqrt();
    let elastic = if c.laws.elastic {
        c.hertz.force(h, h.sqrt())
    } else {
        0.0
    };
    let f_n = elastic - c.contact_attraction();
    rho * k * f_n * (1.0 - h) / std::f64::consts::PI
}

/// One rate's distance from the asymptote at its highest pressure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DensityError {
    pub rate: String,
    pub pressure_mpa: f64,
    pub density: f64,
    /// Density of the asymptote's high-density branch at the same pressure
    /// (NaN when it does not reach that pressure).
    pub asymptote_density: f64,
    /// ρ_sim − ρ_asymptote at the same pressure.
    pub difference: f64,
    /// The asymptote's pressure at the simulated density, MPa (NaN outside its range).
    pub asymptote_pressure_mpa: f64,
}

/// Fit of k_av(ρ) = a + bρ² and the asymptote curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Asymptote {
    pub window: [f64; 2],
    pub a: f64,
    pub a_err: f64,
    pub b: f64,
    pub b_err: f64,
    /// (ρ, k_av) points fitted, pooled over rates.
    pub points: Vec<(f64, f64)>,
    /// (ρ, p in MPa) of the asymptote.
    pub curve: Vec<(f64, f64)>,
    pub density_errors: Vec<DensityError>,
}

impl Asymptote {
    pub fn coordination(&self, rho: f64) -> f64 {
        self.a + self.b * rho * rho
    }
}

/// Density at which the asymptote reaches `pressure_mpa`, on its
/// high-density branch: the last segment of the curve, searched from the top,
/// that rises through that pressure. None when no rising segment brackets it.
pub fn density_at(curve: &[(f64, f64)], pressure_mpa: f64) -> Option<f64> {
    (1..curve.len()).rev().find_map(|k| {
        let ((r0, p0), (r1, p1)) = (curve[k - 1], curve[k]);
        (p1 > p0 && p0 <= pressure_mpa && pressure_mpa <= p1)
            .then(|| r0 + (r1 - r0) * (pressure_mpa - p0) / (p1 - p0))
    })
}

/// The asymptote's pressure at density `rho` (linear interpolation), if in range.
pub fn pressure_at(curve: &[(f64, f64)], rho: f64) -> Option<f64> {
    let x: Vec<f64> = curve.iter().map(|c| c.0).collect();
    let y: Vec<f64> = curve.iter().map(|c| c.1).collect();
    super::stats::interpolate(&x, &y, rho)
}
