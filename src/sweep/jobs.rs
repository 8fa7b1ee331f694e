//! Expansion of a spec into jobs (variant × rate × seed), and job identity.
//!
//! A job's id hashes its canonical resolved parameters (model, protocol, N,
//! rate as strain per step, seed) with [`MODEL_VERSION`] ([`ValidParams::job_id`]); nothing else (pool
//! size, progress, paths, the variant's label or the campaign) enters it. The
//! same spec always yields the same ids; a changed parameter yields new jobs
//! and leaves stored results alone; a job that two variants or two campaigns
//! share is one job, run once.

use std::path::{Path, PathBuf};

use super::axes::Variant;
use super::spec::{SpecError, SweepSpec};
use crate::engine::sim::SnapshotRequest;
use crate::engine::{EngineError, JobParams, PhasePlan, ValidParams, MODEL_VERSION};

/// One job of a campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct Job {
    pub id: String,
    /// Label of its variant ("" when the spec has no axes).
    pub variant: String,
    /// Name of its rate in the campaign.
    pub rate: String,
    pub seed: u64,
    /// Its parameters, validated once (when the spec was expanded).
    pub params: ValidParams,
    /// Steps of the whole protocol.
    pub total_steps: u64,
    /// Estimated cost: particle-steps.
    pub cost: f64,
    /// The snapshots it records (an output: not part of its identity).
    pub snapshots: SnapshotRequest,
}

/// How a job is named to users: "rate seed S", or "[variant] rate seed S"
/// in a campaign with axes.
pub fn job_label(variant: &str, rate: &str, seed: u64) -> String {
    if variant.is_empty() {
        format!("{rate} seed {seed}")
    } else {
        format!("[{variant}] {rate} seed {seed}")
    }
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
    /// The points of the spec's axes (one, labelled "", without axes).
    pub variants: Vec<Variant>,
    /// Every job to run now: variant-major, then rate, then seed. An adaptive
    /// rate has only its first batch here (the runner adds the others).
    pub jobs: Vec<Job>,
    /// What the user should know before running (see [`SweepSpec::warnings`]).
    pub warnings: Vec<String>,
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
        let variants = spec.variants().map_err(|e| SpecError::Invalid {
            file: file.to_path_buf(),
            path: e.path,
            message: e.message,
        })?;
        let mut campaign = Campaign {
            file: file.to_path_buf(),
            text,
            warnings: spec.warnings(),
            spec,
            resolved_json,
            hash,
            variants,
            jobs: Vec::new(),
        };
        let mut jobs = Vec::new();
        let mut notes = Vec::new();
        for v in 0..campaign.variants.len() {
            for k in 0..campaign.spec.rates.len() {
                let seeds = campaign.spec.rates[k].seeds.seeds();
                jobs.extend(campaign.jobs_with_notes(v, k, &seeds, &mut notes)?);
            }
        }
        notes.dedup();
        campaign.warnings.extend(notes);
        for v in &campaign.variants {
            if let Some(why) = crate::engine::dashpots::warning(&v.scene.model, &v.scene.protocol) {
                let of = if v.label.is_empty() {
                    "its scene".to_string()
                } else {
                    format!("variant {:?}", v.label)
                };
                campaign.warnings.push(format!("{of}: {why}"));
            }
        }
        // A campaign from files is another campaign when a file's content
        // changes (its path alone is in the spec).
        let files: Vec<&str> = jobs
            .iter()
            .filter_map(|j| match &j.params.protocol.initial_structure {
                crate::engine::params::InitialStructure::File(f) => Some(f.blake3.as_str()),
                _ => None,
            })
            .collect();
        if !files.is_empty() {
            let mut h = blake3::Hasher::new();
            h.update(campaign.hash.as_bytes());
            for f in files {
                h.update(b"/structure-file=");
                h.update(f.as_bytes());
            }
            campaign.hash = h.finalize().to_hex().to_string();
        }
        campaign.jobs = jobs;
        Ok(campaign)
    }

    /// The jobs of variant `v` and rate `k` (indices) for the given seeds.
    pub fn jobs_for(&self, v: usize, k: usize, seeds: &[u64]) -> Result<Vec<Job>, SpecError> {
        self.jobs_with_notes(v, k, seeds, &mut Vec::new())
    }

    /// [`Campaign::jobs_for`], with a note per initial structure file that
    /// has overlapping particles.
    fn jobs_with_notes(
        &self,
        v: usize,
        k: usize,
        seeds: &[u64],
        notes: &mut Vec<String>,
    ) -> Result<Vec<Job>, SpecError> {
        let variant = &self.variants[v];
        let rate = &self.spec.rates[k];
        let scene = &variant.scene;
        let strain = self.spec.strain_of(rate, scene);
        let mut jobs = Vec::with_capacity(seeds.len());
        for &seed in seeds {
            let mut params = JobParams {
                model: scene.model.clone(),
                protocol: scene.protocol.clone(),
                particles: scene.particles,
                strain_per_step: strain,
                seed,
            };
            let given_density = params.protocol.initial_density;
            match crate::structure_io::load(&mut params) {
                Ok(None) => {}
                Ok(Some(loaded)) => {
                    let file = match &params.protocol.initial_structure {
                        crate::engine::params::InitialStructure::File(f) => f.path.clone(),
                        _ => unreachable!("load reads files only"),
                    };
                    if loaded.overlapping_pairs > 0 {
                        notes.push(format!(
                            "{file}: {} overlapping pair(s), the deepest by {:.2e} d (the limit is {} d)",
                            loaded.overlapping_pairs,
                            loaded.max_overlap_d,
                            crate::structure_io::MAX_INITIAL_OVERLAP_D
                        ));
                    }
                    let rho = params.protocol.initial_density;
                    if (rho - given_density).abs() > 1e-6 * given_density {
                        notes.push(format!(
                            "{file}: its cell gives the initial density {rho:.6}; protocol.initial_density ({given_density}) is not used"
                        ));
                    }
                }
                Err(e) => {
                    return Err(SpecError::Invalid {
                        file: self.file.clone(),
                        path: "protocol.initial_structure.file".into(),
                        message: e.to_string(),
                    })
                }
            }
            // Per job: a structure file sets its own initial density.
            let p = &params.protocol;
            self.spec
                .snapshots
                .validate("snapshots", p.initial_density, p.target_density)
                .map_err(|e| SpecError::Invalid {
                    file: self.file.clone(),
                    path: e.path.clone(),
                    message: format!("must be {}, got {}", e.expected, e.found),
                })?;
            let in_rate = |e: EngineError| SpecError::Invalid {
                file: self.file.clone(),
                path: format!("rates[{k}]"),
                message: if variant.label.is_empty() {
                    e.to_string()
                } else {
                    format!("variant {:?}: {e}", variant.label)
                },
            };
            // The job's one validation: from here on its parameters are a ValidParams.
            let params = ValidParams::new(params).map_err(|e| in_rate(e.into()))?;
            let total_steps = PhasePlan::of(&params).map_err(in_rate)?.total_steps();
            jobs.push(Job {
                id: params.job_id().to_string(),
                variant: variant.label.clone(),
                rate: rate.name.clone(),
                seed,
                total_steps,
                cost: total_steps as f64 * params.particles as f64,
                params,
                snapshots: self.spec.snapshots.clone(),
            });
        }
        Ok(jobs)
    }

    /// Index of the variant with this label.
    pub fn variant_index(&self, label: &str) -> Option<usize> {
        self.variants.iter().position(|v| v.label == label)
    }

    /// Whether the spec has axes (more than the base variant).
    pub fn has_axes(&self) -> bool {
        !self.spec.axes.is_empty()
    }

    /// Total estimated cost in particle-steps.
    pub fn cost(&self) -> f64 {
        self.jobs.iter().map(|j| j.cost).sum()
    }
}
