//! The input of the analysis: the finished jobs of a campaign, rate by rate
//! (read from the store by `store::analysis`, or built by hand in tests).

/// The phase of a sample (the engine's; stored as its name only in SQL).
pub use crate::engine::Phase;
use serde::{Deserialize, Serialize};

use crate::engine::params::ModelParams;

/// How every output names a variant: its label (`dt_factor=0.02 bonds=false`,
/// `base`), or "(no axes)" for the single variant of a spec without axes.
pub fn variant_name(label: &str) -> String {
    if label.is_empty() {
        "(no axes)".into()
    } else {
        label.to_string()
    }
}

/// What a finished job cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JobCost {
    /// Wall time, summed over attempts and resumes.
    pub wall_seconds: f64,
    /// CPU time of the worker thread (0 for jobs run before it was recorded).
    pub cpu_seconds: f64,
    /// Steps × particles.
    pub particle_steps: f64,
}

/// One finished job's curves.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JobCurves {
    pub seed: u64,
    #[serde(default)]
    pub cost: JobCost,
    /// Compression samples: density, pressure (MPa), coordination; density increasing.
    pub compression: Vec<(f64, f64, f64)>,
    /// Post-relaxation samples: time since the end of compression (ns), pressure (MPa);
    /// the first is (0, p at the end of compression) where the trajectory
    /// holds that state (a one-step block, MODEL_VERSION ≥ 4).
    pub relaxation: Vec<(f64, f64)>,
    /// Every sample: time since the start (ns), phase, pressure (MPa).
    pub timeline: Vec<(f64, Phase, f64)>,
}

/// The finished jobs of one rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RateData {
    pub name: String,
    pub strain_per_step: f64,
    /// v = 2ε/dt, 1/s.
    pub strain_rate_per_s: f64,
    /// Jobs of this rate in the campaign (finished or not).
    pub jobs_expected: usize,
    /// Of those, the failed ones (left out of everything), with the seed
    /// and the message of each: an instability, or books that did not close.
    #[serde(default)]
    pub failed: Vec<(u64, String)>,
    pub jobs: Vec<JobCurves>,
}

/// A campaign's data for the analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CampaignData {
    pub campaign: String,
    /// The variant's label ("" when the campaign has no axes).
    #[serde(default)]
    pub variant: String,
    /// Number of particles of every job (0 when not known).
    #[serde(default)]
    pub particles: usize,
    pub initial_density: f64,
    pub target_density: f64,
    /// Density step of the compression sampling (the common grid's spacing).
    pub density_step: f64,
    /// The model of the jobs (the asymptote uses its normal force law).
    pub model: ModelParams,
    /// Rates, fastest first.
    pub rates: Vec<RateData>,
    /// The campaign's own reference rate for the rate law, if its spec names one.
    #[serde(default)]
    pub reference_rate: Option<String>,
}
