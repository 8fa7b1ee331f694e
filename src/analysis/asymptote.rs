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
use crate::engine::units::Units;

/// The densities at which the asymptote is evaluated: from `CURVE_START` in
/// steps of `CURVE_STEP` up to `CURVE_END` (well past close packing, so that
/// the curve reaches any pressure a campaign can produce).
const CURVE_START: f64 = 0.5;
const CURVE_STEP: f64 = 0.00025;
const CURVE_END: f64 = 1.2;
/// The regular packings span k = 3 (honeycomb) to 6 (hexagonal): the
/// asymptote is drawn where the fitted k_av lies in that range.
const K_RANGE: std::ops::RangeInclusive<f64> = 3.0..=6.0;

/// The asymptote (ρ, p in MPa) for k_av(ρ) = a + bρ², from the start of the
/// fit window, on its high-pressure branch: from the last minimum of the
/// pressure on (where k_av still rises steeply the regular density outruns
/// ρ and the formula falls before it rises). Notes say where the branch
/// starts, or why the curve is empty.
pub fn curve(
    c: &Coefficients,
    units: &Units,
    a: f64,
    b: f64,
    window: [f64; 2],
    notes: &mut Vec<String>,
) -> Vec<(f64, f64)> {
    let steps = ((CURVE_END - CURVE_START) / CURVE_STEP).round() as usize;
    let mut curve = Vec::new();
    for step in 0..=steps {
        let rho = CURVE_START + step as f64 * CURVE_STEP;
        let k = a + b * rho * rho;
        if rho >= window[0] && K_RANGE.contains(&k) {
            curve.push((rho, units.stress_to_mpa(pressure(c, rho, k))));
        }
    }
    if let Some(k_min) = (0..curve.len())
        .rev()
        .find(|&k| k == 0 || curve[k - 1].1 > curve[k].1)
    {
        if k_min > 0 {
            notes.push(format!(
                "asymptote: its high-pressure branch starts at ρ = {:.3} (below, k_av(ρ) rises faster than the regular packing allows)",
                curve[k_min].0
            ));
        }
        curve.drain(..k_min);
    }
    if curve.is_empty() {
        notes.push(format!(
            "asymptote: the fitted k_av = {a:.3} + {b:.3} ρ² never lies between 3 and 6 for ρ in [{CURVE_START}, {CURVE_END}]"
        ));
    }
    curve
}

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
