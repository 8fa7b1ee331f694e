//! Expansion of a spec into jobs, and job identity.
//!
//! A job's id hashes its canonical resolved parameters (model, protocol, N,
//! rate as strain per step, seed) with [`MODEL_VERSION`]; nothing else (pool
//! size, progress, paths) enters it. The same spec always yields the same ids;
//! a changed parameter yields new jobs and leaves stored results alone.

use std::path::{Path, PathBuf};

use super::spec::{SpecError, SweepSpec};
use crate::engine::{JobParams, PhasePlan, MODEL_VERSION};

/// One job of a campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    pub id: String,
    /// Name of its rate in the campaign.
    pub rate: String,
    pub seed: u64,
    pub params: JobParams,
    /// Steps of the whole protocol.
    pub total_steps: u64,
    /// Estimated cost: particle-steps.
    pub cost: f64,
}

/// A loaded campaign: the spec as given, resolved, and its jobs.
#[derive(Clone, Debug)]
pub struct Campaign {
    pub file: PathBuf,
    /// The spec text as given.
    pub text: String,
    pub spec: SweepSpec,
    /// Canonical JSON of the resolved spec.
    pub resolved_json: String,
    /// BLAKE3 of `resolved_json` and the model version.
    pub hash: String,
    pub jobs: Vec<Job>,
}

/// The identity of a job: hex BLAKE3 of the model version and the canonical
/// JSON of its parameters (struct field order is fixed; floats print in
/// shortest round-trip form), truncated to 128 bits.
pub fn job_id(params: &JobParams) -> String {
    let mut h = blake3::Hasher::new();
    h.update(format!("sweep-job/model-version={MODEL_VERSION}/").as_bytes());
    h.update(&serde_json::to_vec(params).expect("params serialise"));
    h.finalize().to_hex()[..32].to_string()
}

impl Campaign {
    /// Load, validate and expand a spec file.
    pub fn load(file: &Path) -> Result<Campaign, SpecError> {
        let (spec, text) = SweepSpec::load(file)?;
        Self::from_spec(file, text, spec)
    }

    pub fn from_spec(file: &Path, text: String, spec: SweepSpec) -> Result<Campaign, SpecError> {
        let resolved = spec.resolved();
        let resolved_json = serde_json::to_string_pretty(&resolved).expect("spec serialises");
        let mut h = blake3::Hasher::new();
        h.update(format!("sweep-campaign/model-version={MODEL_VERSION}/").as_bytes());
        h.update(resolved_json.as_bytes());
        let hash = h.finalize().to_hex().to_string();
        let mut jobs = Vec::new();
        for (k, rate) in resolved.rates.iter().enumerate() {
            let strain = rate.strain_per_step.expect("resolved");
            for seed in rate.seeds.seeds() {
                let params = JobParams {
                    model: resolved.model.clone(),
                    protocol: resolved.protocol.clone(),
                    particles: resolved.particles,
                    strain_per_step: strain,
                    seed,
                };
                let plan = PhasePlan::of(&params).map_err(|e| SpecError::Invalid {
                    file: file.to_path_buf(),
                    path: format!("rates[{k}]"),
                    message: e.to_string(),
                })?;
                let total_steps = plan.total_steps();
                jobs.push(Job {
                    id: job_id(&params),
                    rate: rate.name.clone(),
                    seed,
                    total_steps,
                    cost: total_steps as f64 * params.particles as f64,
                    params,
                });
            }
        }
        Ok(Campaign {
            file: file.to_path_buf(),
            text,
            spec,
            resolved_json,
            hash,
            jobs,
        })
    }

    /// Total estimated cost in particle-steps.
    pub fn cost(&self) -> f64 {
        self.jobs.iter().map(|j| j.cost).sum()
    }
}
