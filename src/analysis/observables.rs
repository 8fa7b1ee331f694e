//! The observables that variants are compared on and that adaptive ensembles
//! target: per-job scalars read off a finished job's curves, and the two
//! relaxation times of the ensemble fit.
//!
//! Per job (from its samples):
//! - `p_0.80` … `p_0.95`: the pressure on compression at that density (MPa),
//!   interpolated linearly between the block means that bracket it. Since
//!   MODEL_VERSION 4 the last sample is a block of one step at the target
//!   density, so p at the target is the state's; in older trajectories the
//!   last block (whose mean density lies half a density step below the
//!   target) is extrapolated linearly from its neighbour, by at most two
//!   density steps;
//! - `p_relaxed`: the pressure of the last sample of the relaxation (MPa);
//! - `drop_pct`: the relaxation drop, 100 (p_c − p_relaxed)/p_c in percent,
//!   from the pressure p_c at the end of compression (at the target density,
//!   as above: not the block mean, which lags it);
//! - `k_0.95`: the coordination number at ρ = 0.95.
//!
//! Per ensemble (from the relaxation fit): `tau1_ns`, `tau2_ns`.

use serde::{Deserialize, Serialize};

use super::data::JobCurves;

/// Something a variant is compared on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Observable {
    P080,
    P085,
    P090,
    P095,
    PRelaxed,
    DropPct,
    K095,
    Tau1,
    Tau2,
}

/// A relaxation time of the two-exponential fit p₀ + p₁e^(−t/τ₁) + p₂e^(−t/τ₂).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FitTime {
    Tau1,
    Tau2,
}

/// How a tolerance δ is meant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Tolerance {
    /// A fraction of the reference's value: |Δ| ≤ δ |reference|.
    Relative(f64),
    /// In the observable's unit: |Δ| ≤ δ.
    Absolute(f64),
}

impl Tolerance {
    /// δ in the observable's unit, for a reference value.
    pub fn absolute(self, reference: f64) -> f64 {
        match self {
            Tolerance::Relative(f) => f * reference.abs(),
            Tolerance::Absolute(a) => a,
        }
    }

    /// The same kind of tolerance with another value.
    pub fn with_value(self, v: f64) -> Tolerance {
        match self {
            Tolerance::Relative(_) => Tolerance::Relative(v),
            Tolerance::Absolute(_) => Tolerance::Absolute(v),
        }
    }

    pub fn describe(self, unit: &str) -> String {
        match self {
            Tolerance::Relative(f) => format!("{}%", fmt_pct(100.0 * f)),
            Tolerance::Absolute(a) if unit.is_empty() => format!("{a}"),
            Tolerance::Absolute(a) if unit == "%" => format!("{a} points"),
            Tolerance::Absolute(a) => format!("{a} {unit}"),
        }
    }
}

fn fmt_pct(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

impl Observable {
    pub const ALL: [Observable; 9] = [
        Observable::P080,
        Observable::P085,
        Observable::P090,
        Observable::P095,
        Observable::PRelaxed,
        Observable::DropPct,
        Observable::K095,
        Observable::Tau1,
        Observable::Tau2,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Observable::P080 => "p_0.80",
            Observable::P085 => "p_0.85",
            Observable::P090 => "p_0.90",
            Observable::P095 => "p_0.95",
            Observable::PRelaxed => "p_relaxed",
            Observable::DropPct => "drop_pct",
            Observable::K095 => "k_0.95",
            Observable::Tau1 => "tau1_ns",
            Observable::Tau2 => "tau2_ns",
        }
    }

    pub fn parse(name: &str) -> Option<Observable> {
        Self::ALL.iter().copied().find(|o| o.name() == name)
    }

    pub fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|o| o.name()).collect()
    }

    pub fn per_job_names() -> Vec<&'static str> {
        Self::ALL
            .iter()
            .filter(|o| o.per_job())
            .map(|o| o.name())
            .collect()
    }

    /// Which time of the ensemble's two-exponential fit the observable is;
    /// None for one that each job has a value of. Every observable is named,
    /// so that a new one must say which it is.
    pub fn fit_time(self) -> Option<FitTime> {
        match self {
            Observable::Tau1 => Some(FitTime::Tau1),
            Observable::Tau2 => Some(FitTime::Tau2),
            Observable::P080
            | Observable::P085
            | Observable::P090
            | Observable::P095
            | Observable::PRelaxed
            | Observable::DropPct
            | Observable::K095 => None,
        }
    }

    /// Whether each job has a value (else only the ensemble fit has one).
    pub fn per_job(self) -> bool {
        self.fit_time().is_none()
    }

    pub fn unit(self) -> &'static str {
        match self {
            Observable::DropPct => "%",
            Observable::K095 => "",
            Observable::Tau1 | Observable::Tau2 => "ns",
            _ => "MPa",
        }
    }

    /// What it is, in words.
    pub fn describe(self) -> &'static str {
        match self {
            Observable::P080 => "pressure on compression at ρ = 0.80",
            Observable::P085 => "pressure on compression at ρ = 0.85",
            Observable::P090 => "pressure on compression at ρ = 0.90",
            Observable::P095 => "pressure on compression at ρ = 0.95",
            Observable::PRelaxed => "pressure at the end of the relaxation",
            Observable::DropPct => "relaxation drop, % of the pressure at the end of compression",
            Observable::K095 => "coordination number at ρ = 0.95",
            Observable::Tau1 => "rapid relaxation time τ₁ of the two-exponential fit",
            Observable::Tau2 => "slow relaxation time τ₂ of the two-exponential fit",
        }
    }

    /// The default tolerance δ of `sweep compare`: 5 % of the reference for
    /// pressures, 2 % for the coordination number, 2 percentage points for
    /// the drop (a relative tolerance on a drop near zero means nothing),
    /// 25 % for the relaxation times (which a 30 ns window resolves poorly).
    pub fn default_tolerance(self) -> Tolerance {
        match self {
            Observable::DropPct => Tolerance::Absolute(2.0),
            Observable::K095 => Tolerance::Relative(0.02),
            Observable::Tau1 | Observable::Tau2 => Tolerance::Relative(0.25),
            _ => Tolerance::Relative(0.05),
        }
    }

    /// Its value for one finished job (None for ensemble observables, or
    /// when the job's curves do not reach it).
    pub fn of_job(self, job: &JobCurves, target_density: f64) -> Option<f64> {
        let pressure = |rho: f64| at_density(&job.compression, rho, |s| s.1);
        match self {
            Observable::P080 => pressure(0.80),
            Observable::P085 => pressure(0.85),
            Observable::P090 => pressure(0.90),
            Observable::P095 => pressure(0.95),
            Observable::PRelaxed => job.relaxation.last().map(|r| r.1),
            Observable::DropPct => {
                let pc = pressure(target_density)?;
                let pr = job.relaxation.last()?.1;
                (pc != 0.0).then(|| 100.0 * (pc - pr) / pc)
            }
            Observable::K095 => at_density(&job.compression, 0.95, |s| s.2),
            Observable::Tau1 | Observable::Tau2 => None,
        }
    }
}

/// A column of the compression samples (density increasing) at density `rho`:
/// linear between the samples that bracket it; beyond the last sample,
/// extrapolated from the last two by at most two of their spacings.
pub fn at_density(
    samples: &[(f64, f64, f64)],
    rho: f64,
    column: impl Fn(&(f64, f64, f64)) -> f64,
) -> Option<f64> {
    if samples.len() < 2 {
        return None;
    }
    let lerp = |a: &(f64, f64, f64), b: &(f64, f64, f64)| {
        let t = (rho - a.0) / (b.0 - a.0);
        column(a) + t * (column(b) - column(a))
    };
    let k = samples.partition_point(|s| s.0 < rho);
    let value = if k == 0 {
        let (a, b) = (&samples[0], &samples[1]);
        (a.0 - rho <= 2.0 * (b.0 - a.0)).then(|| lerp(a, b))?
    } else if k == samples.len() {
        let (a, b) = (&samples[k - 2], &samples[k - 1]);
        (rho - b.0 <= 2.0 * (b.0 - a.0)).then(|| lerp(a, b))?
    } else {
        lerp(&samples[k - 1], &samples[k])
    };
    value.is_finite().then_some(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_extrapolates_one_block() {
        // p = 1000 ρ on a grid of 0.001 whose last block mean lies at 0.9495.
        let s: Vec<(f64, f64, f64)> = (0..10)
            .map(|k| {
                let rho = 0.9405 + 0.001 * k as f64;
                (rho, 1000.0 * rho, 4.0)
            })
            .collect();
        let p = at_density(&s, 0.95, |x| x.1).unwrap();
        assert!((p - 950.0).abs() < 1e-9, "{p}");
        let p = at_density(&s, 0.945, |x| x.1).unwrap();
        assert!((p - 945.0).abs() < 1e-9, "{p}");
        assert!(at_density(&s, 0.96, |x| x.1).is_none());
    }

    #[test]
    fn names_round_trip() {
        for o in Observable::ALL {
            assert_eq!(Observable::parse(o.name()), Some(o));
        }
    }
}
