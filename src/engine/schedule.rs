//! Step bookkeeping of the protocol (MODEL.md §3): phase lengths, the cell side
//! during the affine compression, and the sampling grids of each phase.
//!
//! The cell side after n compression steps is computed from n, not by repeated
//! multiplication: L_n = L₀ exp(n ln(1 − ε)) is within a few ulps of
//! L₀ (1 − ε)ⁿ for any n, where a product of 3.2e8 rounded factors (1 − ε)
//! would drift by ~1e−8. The last step is shortened so that the target
//! density is reached exactly.

use serde::{Deserialize, Serialize};

/// The phases of a job, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Phase {
    PreRelax,
    Compression,
    PostRelax,
    Done,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::PreRelax => "pre_relax",
            Phase::Compression => "compression",
            Phase::PostRelax => "post_relax",
            Phase::Done => "done",
        }
    }

    pub fn from_name(name: &str) -> Option<Phase> {
        [
            Phase::PreRelax,
            Phase::Compression,
            Phase::PostRelax,
            Phase::Done,
        ]
        .into_iter()
        .find(|p| p.name() == name)
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How the compression's steps meet the target density.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompressionSteps {
    /// The whole number of steps n nearest to ln(L/L₀)/ln(1 − ε), every one
    /// of the same strain ε' (|ε'/ε − 1| < 1/(2n): 1.6e-5 at v1), so the last
    /// step runs at the full rate like the others (model version 5 on).
    #[default]
    Uniform,
    /// Steps of ε, the last one shortened to land on the target density
    /// (model versions up to 4). Its strain rate is a fraction of the
    /// others', and the viscous stress of that step with it: the pressure
    /// at the target density then holds only that fraction of the
    /// compression's viscous overstress (issue 32: at 1 Pa s the
    /// relaxation drop read 0.24 % at dt = 0.01 T, where the fraction is
    /// 0.09, against 3.4 % in the dt → 0 limit).
    Shortened,
}

/// The cell side during the affine isotropic compression (reduced units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompressionSchedule {
    pub initial_side: f64,
    pub final_side: f64,
    /// ln(1 − ε') of every step, ε' the applied strain per step.
    log_factor: f64,
    /// Number of compression steps.
    pub steps: u64,
}

impl CompressionSchedule {
    /// Side L₀ shrinking at the strain per step ε until it reaches
    /// `final_side`, in steps of the kind `kind` (see [`CompressionSteps`]).
    pub fn new(
        initial_side: f64,
        final_side: f64,
        strain_per_step: f64,
        kind: CompressionSteps,
    ) -> Self {
        assert!(final_side < initial_side && strain_per_step > 0.0);
        let total = (final_side / initial_side).ln();
        if kind == CompressionSteps::Uniform {
            // The whole number of steps nearest to ln(L/L₀)/ln(1 − ε), each
            // of the same strain: the last step at the full rate.
            let steps = (total / (-strain_per_step).ln_1p()).round().max(1.0) as u64;
            return CompressionSchedule {
                initial_side,
                final_side,
                log_factor: total / steps as f64,
                steps,
            };
        }
        let log_factor = (-strain_per_step).ln_1p();
        let mut s = CompressionSchedule {
            initial_side,
            final_side,
            log_factor,
            steps: 0,
        };
        // Smallest n with the unshortened side at or below the target.
        let mut n = ((final_side / initial_side).ln() / log_factor)
            .ceil()
            .max(1.0) as u64;
        while n > 1 && s.unclamped_side(n - 1) <= final_side {
            n -= 1;
        }
        while s.unclamped_side(n) > final_side {
            n += 1;
        }
        s.steps = n;
        s
    }

    /// Schedule between two densities of `particles` unit disks.
    pub fn between_densities(
        particles: usize,
        from: f64,
        to: f64,
        strain_per_step: f64,
        kind: CompressionSteps,
    ) -> Self {
        Self::new(
            side_for_density(particles, from),
            side_for_density(particles, to),
            strain_per_step,
            kind,
        )
    }

    /// The strain ε' = 1 − L_{n+1}/L_n of every full step: ε itself for
    /// shortened steps, within 1/(2n) of it relative for uniform ones.
    pub fn applied_strain_per_step(&self) -> f64 {
        -self.log_factor.exp_m1()
    }

    fn unclamped_side(&self, n: u64) -> f64 {
        self.initial_side * (n as f64 * self.log_factor).exp()
    }

    /// Side after `n` compression steps: L₀ (1 − ε)ⁿ, and exactly the final side
    /// from the last (shortened) step on.
    pub fn side_after(&self, n: u64) -> f64 {
        if n >= self.steps {
            self.final_side
        } else {
            self.unclamped_side(n)
        }
    }

    /// Linear strain rate of step n → n+1 per unit time: −ln(L_{n+1}/L_n)/dt.
    pub fn strain_rate(&self, n: u64, dt: f64) -> f64 {
        -(self.side_after(n + 1) / self.side_after(n)).ln() / dt
    }
}

/// Cell side of `particles` unit disks at area fraction `density`.
pub fn side_for_density(particles: usize, density: f64) -> f64 {
    (particles as f64 * std::f64::consts::FRAC_PI_4 / density).sqrt()
}

/// Area fraction of `particles` unit disks in a cell of side `side`.
pub fn density_of(particles: usize, side: f64) -> f64 {
    particles as f64 * std::f64::consts::FRAC_PI_4 / (side * side)
}

/// Steps of a phase of `duration_ns` at a step of `dt_ns`.
pub fn steps_for(duration_ns: f64, dt_ns: f64) -> u64 {
    (duration_ns / dt_ns).round() as u64
}

/// Sample points of a fixed-cell phase on a linear grid: every `interval`
/// steps and at the end (phase-step indices, 1-based, strictly increasing).
pub fn linear_grid(phase_steps: u64, interval_steps: u64) -> Vec<u64> {
    let interval = interval_steps.max(1);
    let mut grid: Vec<u64> = (1..)
        .map(|k| k * interval)
        .take_while(|&s| s < phase_steps)
        .collect();
    if phase_steps > 0 {
        grid.push(phase_steps);
    }
    grid
}

/// Sample points on a logarithmic time grid: `first_steps` · 10^(k/per_decade),
/// rounded to whole steps, duplicates removed, and the end of the phase.
pub fn log_grid(phase_steps: u64, first_steps: f64, per_decade: u32) -> Vec<u64> {
    let mut grid = Vec::new();
    if phase_steps == 0 {
        return grid;
    }
    let mut k = 0u32;
    loop {
        let s = (first_steps * 10f64.powf(k as f64 / per_decade as f64))
            .round()
            .max(1.0) as u64;
        if s >= phase_steps {
            break;
        }
        if grid.last() != Some(&s) {
            grid.push(s);
        }
        k += 1;
    }
    grid.push(phase_steps);
    grid
}

/// The first compression step (at least 1) after which the density is at
/// least `level`, or the last step when the compression never reaches it.
pub fn first_step_at_density(schedule: &CompressionSchedule, particles: usize, level: f64) -> u64 {
    let from = density_of(particles, schedule.initial_side);
    let density = |n: u64| density_of(particles, schedule.side_after(n));
    // Estimate, then correct (the density is monotone in n).
    let est = (0.5 * (from / level).ln() / schedule.log_factor)
        .ceil()
        .max(1.0) as u64;
    let mut n = est.min(schedule.steps);
    while n > 1 && density(n - 1) >= level {
        n -= 1;
    }
    while n < schedule.steps && density(n) < level {
        n += 1;
    }
    n
}

/// Sample points of the compression: the first step at which the density
/// reaches each multiple ρ₀ + kΔρ, then the last step (the target) as a
/// block of that step alone, so that the trajectory holds the state at the
/// end of compression itself and not only a block mean that lags it.
pub fn density_grid(
    schedule: &CompressionSchedule,
    particles: usize,
    density_step: f64,
) -> Vec<u64> {
    let from = density_of(particles, schedule.initial_side);
    let to = density_of(particles, schedule.final_side);
    let mut grid = Vec::new();
    let mut k = 1u64;
    loop {
        let level = from + k as f64 * density_step;
        if level >= to {
            break;
        }
        let n = first_step_at_density(schedule, particles, level);
        if grid.last() != Some(&n) && n < schedule.steps {
            grid.push(n);
        }
        k += 1;
    }
    // The one-step block at the end: the pressure the relaxation starts from.
    if schedule.steps > 1 && grid.last() != Some(&(schedule.steps - 1)) {
        grid.push(schedule.steps - 1);
    }
    grid.push(schedule.steps);
    grid
}
