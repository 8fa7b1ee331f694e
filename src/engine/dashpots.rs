//! How stiff the explicit dashpots are against the time step (issue 32),
//! computed from the parameters before anything runs.
//!
//! Every viscous partner is A times the stiffness k of its spring (MODEL.md
//! §2.2), so on the pair's own coordinate, of effective mass m*, it damps the
//! relative motion at the rate γ = A k / m* = A ω² (ω² = k / m*). In reduced
//! units (m = 1, d = 1, J = 0.1):
//!
//! | dashpot | coordinate | k | 1/m* |
//! |---|---|---|---|
//! | normal | overlap h | K_H √h (3/2 + 5/2 c_H h) | 2 (two masses) |
//! | tangential | ξ | c_m a, a = √h / 2 | 7 (2 from the masses, 5 from the rotations: (d/2)²/J per particle) |
//! | rolling (bonds) | θ_r | k_r = (2/3) a_e³ / (1 − ν²) | 20 (2 / J) |
//! | bond tension | −h | k_b = a_b / (1 − ν²) | 2 |
//!
//! The velocity-Verlet step evaluates a dashpot with the half-step velocity,
//! so on one damped spring it is the map (x, v) → (x + dt v, v(1 − γ dt −
//! ω² dt²) − ω² dt x), stable only while γ dt < 2 and ω² dt (dt + 2A) < 4,
//! and first-order accurate in γ dt (the exact update damps by e^{−γ dt}).
//! In a packing a particle has several contacts, and the damping matrix's
//! largest rate is up to the coordination times a pair's (Gershgorin), so
//! the figure of merit here is the pair's **dashpot number** γ dt at the
//! stiffest contact a job may hold (the overlap limit
//! `protocol.limits.max_overlap_d`), and its thresholds are measured, not
//! derived (docs/stability.md, "Stiff dashpots"):
//!
//! - beyond [`REFUSED_DASHPOT_NUMBER`] the books of a study job do not close
//!   (the dashpots "dissipate" many times the work done): validation refuses;
//! - up to [`ACCURATE_DASHPOT_NUMBER`] the relaxation drop and the books
//!   were measured at their dt → 0 values; between the two, `plan`, `run`
//!   and `simulate` warn.

use super::contact::Coefficients;
use super::params::{ModelParams, Protocol};

/// The dashpot number γ dt above which validation refuses a job. Beyond 1
/// the explicit update v(1 − γ dt) reverses the motion it damps instead of
/// stopping it; measured, the books of v1 jobs (N = 500) do not close at
/// γ dt = 1.13 (1 Pa s, 0.04 T: imbalance −99.98 %), 1.70 and 3.4 (3 Pa s,
/// 0.02 and 0.04 T), and close to 0.4 % at 0.85 and 0.57.
pub const REFUSED_DASHPOT_NUMBER: f64 = 1.0;

/// The dashpot number γ dt above which `plan`, `run` and `simulate` warn:
/// the largest at which the relaxation drop was measured equal to its
/// dt → 0 limit (v1, N = 500, 4 seeds: 10.59 ± 0.06 % at 3 Pa s and
/// 0.01 T, γ dt = 0.85, against 10.40 ± 0.15 % at 0.0025 T; 3.77 ± 0.04 %
/// at 1 Pa s and 0.02 T, γ dt = 0.57, against 3.83 ± 0.04 %). Between it
/// and the refusal nothing was measured.
pub const ACCURATE_DASHPOT_NUMBER: f64 = 0.85;

/// One explicit dashpot of a model.
#[derive(Clone, Debug, PartialEq)]
pub struct Dashpot {
    /// "normal", "tangential", "rolling" or "bond tension".
    pub name: &'static str,
    /// ω² = k / m* of its spring at the reference overlap, 1/T².
    pub omega2: f64,
    /// γ = A ω², its damping rate, 1/T.
    pub rate: f64,
}

impl Dashpot {
    /// γ dt at the step `dt` (T).
    pub fn number(&self, dt: f64) -> f64 {
        self.rate * dt
    }

    /// Its time constant 1/γ over `dt`, and over its spring's period 2π/ω.
    pub fn time_constant_ratios(&self, dt: f64) -> (f64, f64) {
        let tau = 1.0 / self.rate;
        (tau / dt, tau * self.omega2.sqrt() / std::f64::consts::TAU)
    }

    /// Whether one damped spring of it is stable under the explicit step:
    /// γ dt < 2 and ω² dt (dt + 2A) < 4.
    pub fn stable_alone(&self, dt: f64) -> bool {
        let a = self.rate / self.omega2;
        self.number(dt) < 2.0 && self.omega2 * dt * (dt + 2.0 * a) < 4.0
    }
}

/// The dashpots a model has (those whose spring and the viscous law are on),
/// at overlap `overlap` (units of d). Empty without the viscous law.
pub fn dashpots(model: &ModelParams, overlap: f64) -> Vec<Dashpot> {
    let c = Coefficients::new(model);
    let a_time = c.viscous.time;
    if !c.laws.viscous || a_time <= 0.0 {
        return Vec::new();
    }
    let h = overlap;
    let sqrt_h = h.sqrt();
    let mut out = Vec::new();
    let mut add = |name, k: f64, inverse_mass: f64| {
        let omega2 = k * inverse_mass;
        out.push(Dashpot {
            name,
            omega2,
            rate: a_time * omega2,
        });
    };
    if c.laws.elastic {
        add("normal", c.hertz.stiffness_at(h, sqrt_h), 2.0);
    }
    let a = sqrt_h / 2.0;
    if c.laws.friction || c.laws.bonds {
        add("tangential", c.mindlin.stiffness(a), 7.0);
    }
    if c.laws.bonds {
        let a_e = a.max(c.bond.neck_radius);
        add("rolling", c.bond.flexure_coefficient * a_e.powi(3), 20.0);
        add("bond tension", c.bond.tension_stiffness, 2.0);
    }
    out
}

/// The stiffest dashpot of `model` at `overlap`, if it has any.
pub fn stiffest(model: &ModelParams, overlap: f64) -> Option<Dashpot> {
    dashpots(model, overlap)
        .into_iter()
        .max_by(|a, b| a.rate.total_cmp(&b.rate))
}

/// What the stiffest dashpot of `model` at `overlap` and step `dt` (T) asks
/// for, if its dashpot number passes `threshold`: the sentence says which
/// dashpot, its number, its time constant against dt and its spring's
/// period, and the largest dt and the largest viscosity (γ ∝ A ∝ η) that
/// meet the threshold.
pub fn too_stiff(model: &ModelParams, overlap: f64, dt: f64, threshold: f64) -> Option<String> {
    let d = stiffest(model, overlap)?;
    let number = d.number(dt);
    if number <= threshold {
        return None;
    }
    let (per_dt, per_period) = d.time_constant_ratios(dt);
    let eta = model.material.shear_viscosity_pa_s;
    Some(format!(
        "the {} dashpot at the overlap limit {overlap} d damps at γ = {:.3} /T, so γ dt = {number:.3} at dt = {dt} T \
         (its time constant is {per_dt:.2} steps and {per_period:.3} of its spring's period), above {threshold}: \
         the explicit step does not resolve it. Take dt ≤ {:.3e} T (protocol.dt_factor), or a shear viscosity \
         ≤ {:.3e} Pa s at this dt",
        d.name,
        d.rate,
        threshold / d.rate,
        eta * threshold / number,
    ))
}

/// The refusal of validation: a dashpot of `model` beyond
/// [`REFUSED_DASHPOT_NUMBER`] at the protocol's step and overlap limit.
pub fn refusal(model: &ModelParams, protocol: &Protocol) -> Option<String> {
    too_stiff(
        model,
        protocol.limits.max_overlap_d,
        protocol.dt_factor,
        REFUSED_DASHPOT_NUMBER,
    )
}

/// The warning of `plan`, `run` and `simulate`: a dashpot beyond
/// [`ACCURATE_DASHPOT_NUMBER`] (and within the refusal's bound).
pub fn warning(model: &ModelParams, protocol: &Protocol) -> Option<String> {
    too_stiff(
        model,
        protocol.limits.max_overlap_d,
        protocol.dt_factor,
        ACCURATE_DASHPOT_NUMBER,
    )
    .map(|why| format!("{why}; no step this close to the refusal was measured accurate (docs/stability.md, \"Stiff dashpots\")"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dashpot_is_its_viscous_time_times_its_spring() {
        let mut model = ModelParams::default();
        let base = dashpots(&model, 0.1);
        assert_eq!(
            base.iter().map(|d| d.name).collect::<Vec<_>>(),
            ["normal", "tangential", "rolling", "bond tension"]
        );
        let c = Coefficients::new(&model);
        for d in &base {
            assert!((d.rate - c.viscous.time * d.omega2).abs() <= 1e-15 * d.rate);
        }
        // The rate is proportional to the viscosity; the springs do not move.
        model.material.shear_viscosity_pa_s *= 1000.0;
        for (a, b) in base.iter().zip(dashpots(&model, 0.1)) {
            assert_eq!(a.omega2, b.omega2);
            assert!((b.rate / a.rate - 1000.0).abs() < 1e-9);
        }
        model.laws.viscous.enabled = false;
        assert!(dashpots(&model, 0.1).is_empty());
    }

    #[test]
    fn the_stability_bound_is_that_of_the_damped_spring_map() {
        // The map's spectral radius, computed apart: (x, v) → (x + dt v,
        // −ω² dt x + (1 − γ dt − ω² dt²) v).
        let radius = |omega2: f64, gamma: f64, dt: f64| {
            let (a, b) = (gamma * dt, omega2 * dt * dt);
            let (tr, det) = (2.0 - a - b, 1.0 - a);
            let disc = tr * tr - 4.0 * det;
            if disc >= 0.0 {
                ((tr.abs() + disc.sqrt()) / 2.0).max((tr.abs() - disc.sqrt()).abs() / 2.0)
            } else {
                det.sqrt()
            }
        };
        for &(omega2, a_time) in &[(0.5, 0.01), (0.5, 8.8), (3.0, 0.3), (20.0, 1e-3)] {
            let d = Dashpot {
                name: "test",
                omega2,
                rate: a_time * omega2,
            };
            for k in 1..400 {
                let dt = k as f64 * 0.01;
                let r = radius(omega2, d.rate, dt);
                if (r - 1.0).abs() > 1e-9 {
                    assert_eq!(
                        d.stable_alone(dt),
                        r < 1.0,
                        "ω² {omega2} A {a_time} dt {dt}: ρ {r}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_study_default_is_far_from_stiff_and_a_viscous_glass_is_refused() {
        let model = ModelParams::default();
        assert!(too_stiff(&model, 0.25, 0.04, ACCURATE_DASHPOT_NUMBER).is_none());
        let mut glassy = model.clone();
        glassy.material.shear_viscosity_pa_s = 1.0;
        let why = too_stiff(&glassy, 0.25, 0.04, REFUSED_DASHPOT_NUMBER).unwrap();
        assert!(why.starts_with("the tangential dashpot"), "{why}");
        // What it proposes meets the threshold.
        let d = stiffest(&glassy, 0.25).unwrap();
        let dt: f64 = why
            .split("Take dt ≤ ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(d.number(dt) <= REFUSED_DASHPOT_NUMBER * (1.0 + 1e-3));
    }
}
