//! Ensemble averages per rate (MODEL.md §5.1): p(ρ) on a common density grid
//! and p(t) of the relaxation on a common time grid, with mean, standard
//! deviation, standard error and count, from finished jobs only.

use serde::{Deserialize, Serialize};

use super::data::{CampaignData, JobCurves, RateData};
use super::stats::{interpolate, summary};

/// An ensemble curve: at each x, the statistics over the jobs that reach x.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnsembleCurve {
    pub rate: String,
    pub x: Vec<f64>,
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
    pub sem: Vec<f64>,
    pub count: Vec<usize>,
    /// Mean coordination number at each x (densification curves only).
    #[serde(default)]
    pub coordination: Vec<f64>,
}

impl EnsembleCurve {
    /// Value of the mean at `x` by linear interpolation.
    pub fn mean_at(&self, x: f64) -> Option<f64> {
        interpolate(&self.x, &self.mean, x)
    }

    pub fn sem_at(&self, x: f64) -> Option<f64> {
        interpolate(&self.x, &self.sem, x)
    }
}

/// The common density grid: ρ₀ + kΔρ up to the target.
pub fn density_grid(data: &CampaignData) -> Vec<f64> {
    let step = data.density_step;
    let n = ((data.target_density - data.initial_density) / step + 1e-9).floor() as usize;
    (1..=n)
        .map(|k| data.initial_density + k as f64 * step)
        .collect()
}

/// Densification curve of `jobs` on `grid`.
pub fn densification(rate: &str, jobs: &[&JobCurves], grid: &[f64]) -> EnsembleCurve {
    let per_job: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = jobs
        .iter()
        .map(|j| {
            (
                j.compression.iter().map(|s| s.0).collect(),
                j.compression.iter().map(|s| s.1).collect(),
                j.compression.iter().map(|s| s.2).collect(),
            )
        })
        .collect();
    let mut curve = EnsembleCurve {
        rate: rate.to_string(),
        ..Default::default()
    };
    for &rho in grid {
        let p: Vec<f64> = per_job
            .iter()
            .filter_map(|(x, y, _)| interpolate(x, y, rho))
            .collect();
        if p.is_empty() {
            continue;
        }
        let k: Vec<f64> = per_job
            .iter()
            .filter_map(|(x, _, c)| interpolate(x, c, rho))
            .collect();
        let (mean, std, sem, count) = summary(&p);
        curve.x.push(rho);
        curve.mean.push(mean);
        curve.std.push(std);
        curve.sem.push(sem);
        curve.count.push(count);
        curve.coordination.push(summary(&k).0);
    }
    curve
}

/// Relaxation curve of `jobs` on the time grid of the first job
/// (interpolated linearly in ln t for the others; the grids of one spec
/// agree), starting at t = 0 with the pressure at the end of compression
/// when every job has it.
pub fn relaxation(rate: &str, jobs: &[&JobCurves]) -> EnsembleCurve {
    let mut curve = EnsembleCurve {
        rate: rate.to_string(),
        ..Default::default()
    };
    let Some(first) = jobs.iter().find(|j| !j.relaxation.is_empty()) else {
        return curve;
    };
    let start: Vec<f64> = jobs
        .iter()
        .filter_map(|j| j.relaxation.first().filter(|s| s.0 == 0.0).map(|s| s.1))
        .collect();
    if start.len() == jobs.len() {
        let (mean, std, sem, count) = summary(&start);
        curve.x.push(0.0);
        curve.mean.push(mean);
        curve.std.push(std);
        curve.sem.push(sem);
        curve.count.push(count);
    }
    let grid: Vec<f64> = first
        .relaxation
        .iter()
        .map(|s| s.0)
        .filter(|t| *t > 0.0)
        .collect();
    let per_job: Vec<(Vec<f64>, Vec<f64>)> = jobs
        .iter()
        .map(|j| {
            let pts: Vec<&(f64, f64)> = j.relaxation.iter().filter(|s| s.0 > 0.0).collect();
            (
                pts.iter().map(|s| s.0.ln()).collect(),
                pts.iter().map(|s| s.1).collect(),
            )
        })
        .collect();
    for &t in &grid {
        let p: Vec<f64> = per_job
            .iter()
            .filter_map(|(x, y)| interpolate(x, y, t.ln()))
            .collect();
        if p.is_empty() {
            continue;
        }
        let (mean, std, sem, count) = summary(&p);
        curve.x.push(t);
        curve.mean.push(mean);
        curve.std.push(std);
        curve.sem.push(sem);
        curve.count.push(count);
    }
    curve
}

/// Both curves of a rate from a subset of its jobs (indices into `rate.jobs`).
pub fn curves_of(rate: &RateData, picks: &[usize], grid: &[f64]) -> (EnsembleCurve, EnsembleCurve) {
    let jobs: Vec<&JobCurves> = picks.iter().map(|&k| &rate.jobs[k]).collect();
    (
        densification(&rate.name, &jobs, grid),
        relaxation(&rate.name, &jobs),
    )
}
