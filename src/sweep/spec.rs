//! The sweep spec (JSON under `sweeps/`): model, protocol, particle count, the
//! rates and the seeds of each rate. Errors name the file, the JSON path, what
//! was expected and what was found; syntax errors give line and column.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::engine::params::{JobParams, ModelParams, Protocol};
use crate::engine::units::Units;

/// A campaign as written in a spec file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Name of the campaign.
    pub name: String,
    /// Free text: what the campaign is for, and how it differs from the study.
    #[serde(default)]
    pub description: String,
    /// Number of particles N of every job.
    pub particles: usize,
    /// Material and laws; every field defaults to MODEL.md's value.
    #[serde(default)]
    pub model: ModelParams,
    /// Protocol and numerics; every field defaults to MODEL.md's value.
    #[serde(default)]
    pub protocol: Protocol,
    /// The strain rates, each with its seeds.
    pub rates: Vec<RateSpec>,
    /// Defaults of `sweep analyze` for this campaign (not part of any job's identity).
    #[serde(default, skip_serializing_if = "AnalysisDefaults::is_empty")]
    pub analysis: AnalysisDefaults,
}

/// Per-campaign defaults of the analysis; command-line options override them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisDefaults {
    /// Reference rate of the rate law (by name; default `v3`, or the slowest rate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_rate: Option<String>,
}

impl AnalysisDefaults {
    fn is_empty(&self) -> bool {
        self.reference_rate.is_none()
    }
}

/// One strain rate of a campaign.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RateSpec {
    /// Short name, e.g. `v1`.
    pub name: String,
    /// Relative shrink of the cell side per step, ε.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strain_per_step: Option<f64>,
    /// Or the strain rate v = (1/ρ) dρ/dt = 2ε/dt, in 1/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strain_rate_per_s: Option<f64>,
    /// A count n (seeds 1..=n) or an explicit list.
    pub seeds: SeedSelection,
}

/// The seeds of a rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SeedSelection {
    Count(u64),
    List(Vec<u64>),
}

impl SeedSelection {
    pub fn seeds(&self) -> Vec<u64> {
        match self {
            SeedSelection::Count(n) => (1..=*n).collect(),
            SeedSelection::List(v) => v.clone(),
        }
    }
}

/// What is wrong with a spec file.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    #[error("{file}: cannot read: {source}")]
    Read {
        file: PathBuf,
        source: std::io::Error,
    },
    #[error("{file}: line {line}, column {column}: {message}")]
    Syntax {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{file}: {path}: {message}")]
    Invalid {
        file: PathBuf,
        path: String,
        message: String,
    },
}

/// The largest seed count of one rate.
pub const MAX_SEEDS: u64 = 100_000;

impl SweepSpec {
    /// Read, parse and validate a spec file.
    pub fn load(file: &Path) -> Result<(SweepSpec, String), SpecError> {
        let text = std::fs::read_to_string(file).map_err(|source| SpecError::Read {
            file: file.to_path_buf(),
            source,
        })?;
        let spec = Self::parse(file, &text)?;
        Ok((spec, text))
    }

    /// Parse and validate spec text; `file` is only used in messages.
    pub fn parse(file: &Path, text: &str) -> Result<SweepSpec, SpecError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let spec: SweepSpec = match serde_path_to_error::deserialize(&mut de) {
            Ok(spec) => spec,
            Err(e) => {
                let path = e.path().to_string();
                let inner = e.into_inner();
                return Err(if inner.is_syntax() || inner.is_eof() || path == "." {
                    SpecError::Syntax {
                        file: file.to_path_buf(),
                        line: inner.line(),
                        column: inner.column(),
                        message: strip_position(&inner.to_string()),
                    }
                } else {
                    SpecError::Invalid {
                        file: file.to_path_buf(),
                        path,
                        message: format!(
                            "{} (line {}, column {})",
                            strip_position(&inner.to_string()),
                            inner.line(),
                            inner.column()
                        ),
                    }
                });
            }
        };
        de.end().map_err(|e| SpecError::Syntax {
            file: file.to_path_buf(),
            line: e.line(),
            column: e.column(),
            message: strip_position(&e.to_string()),
        })?;
        spec.validate(file)?;
        Ok(spec)
    }

    fn validate(&self, file: &Path) -> Result<(), SpecError> {
        let invalid = |path: &str, message: String| SpecError::Invalid {
            file: file.to_path_buf(),
            path: path.to_string(),
            message,
        };
        if self.name.trim().is_empty() {
            return Err(invalid("name", "must be a non-empty name, got \"\"".into()));
        }
        if self.rates.is_empty() {
            return Err(invalid(
                "rates",
                "must list at least one rate, got []".into(),
            ));
        }
        // Model, protocol and N: validated once through the engine's own checks.
        let probe = JobParams {
            model: self.model.clone(),
            protocol: self.protocol.clone(),
            particles: self.particles,
            strain_per_step: 1e-6,
            seed: 1,
        };
        probe
            .validate()
            .map_err(|e| invalid(&e.path, format!("must be {}, got {}", e.expected, e.found)))?;
        if let Some(r) = &self.analysis.reference_rate {
            if !self.rates.iter().any(|x| &x.name == r) {
                let names: Vec<&str> = self.rates.iter().map(|x| x.name.as_str()).collect();
                return Err(invalid(
                    "analysis.reference_rate",
                    format!(
                        "must name one of the rates ({}), got {r:?}",
                        names.join(", ")
                    ),
                ));
            }
        }
        let mut names = std::collections::BTreeSet::new();
        for (k, rate) in self.rates.iter().enumerate() {
            let at = |field: &str| format!("rates[{k}].{field}");
            if rate.name.trim().is_empty() {
                return Err(invalid(
                    &at("name"),
                    "must be a non-empty name, got \"\"".into(),
                ));
            }
            if !names.insert(rate.name.as_str()) {
                return Err(invalid(
                    &at("name"),
                    format!("must be unique, got {:?} twice", rate.name),
                ));
            }
            match (rate.strain_per_step, rate.strain_rate_per_s) {
                (Some(e), None) => {
                    check_strain(e).map_err(|m| invalid(&at("strain_per_step"), m))?;
                }
                (None, Some(v)) => {
                    if !(v > 0.0 && v.is_finite()) {
                        return Err(invalid(
                            &at("strain_rate_per_s"),
                            format!("must be > 0 (1/s), got {v}"),
                        ));
                    }
                    let e = self.strain_for_rate(v);
                    check_strain(e).map_err(|m| {
                        invalid(
                            &at("strain_rate_per_s"),
                            format!("{m} (as strain per step)"),
                        )
                    })?;
                }
                (Some(_), Some(_)) => {
                    return Err(invalid(
                        &at("strain_per_step"),
                        "must be given alone: found both strain_per_step and strain_rate_per_s"
                            .into(),
                    ))
                }
                (None, None) => {
                    return Err(invalid(
                        &format!("rates[{k}]"),
                        "must give strain_per_step or strain_rate_per_s, got neither".into(),
                    ))
                }
            }
            match &rate.seeds {
                SeedSelection::Count(n) => {
                    if *n == 0 || *n > MAX_SEEDS {
                        return Err(invalid(
                            &at("seeds"),
                            format!(
                                "must be a count in [1, {MAX_SEEDS}] or a list of seeds, got {n}"
                            ),
                        ));
                    }
                }
                SeedSelection::List(list) => {
                    if list.is_empty() || list.len() as u64 > MAX_SEEDS {
                        return Err(invalid(
                            &at("seeds"),
                            format!("must list 1 to {MAX_SEEDS} seeds, got {}", list.len()),
                        ));
                    }
                    let mut seen = std::collections::BTreeSet::new();
                    for (m, s) in list.iter().enumerate() {
                        if !seen.insert(s) {
                            return Err(invalid(
                                &format!("rates[{k}].seeds[{m}]"),
                                format!("must be unique, got {s} twice"),
                            ));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Strain per step ε of a strain rate v (1/s): v = 2ε/dt.
    pub fn strain_for_rate(&self, rate_per_s: f64) -> f64 {
        let dt_s = self.protocol.dt_factor * Units::of(&self.model.material).time_s;
        0.5 * rate_per_s * dt_s
    }

    /// Strain per step of rate `k` (valid spec).
    pub fn strain_of(&self, rate: &RateSpec) -> f64 {
        match (rate.strain_per_step, rate.strain_rate_per_s) {
            (Some(e), _) => e,
            (None, Some(v)) => self.strain_for_rate(v),
            (None, None) => unreachable!("validated"),
        }
    }

    /// The spec with every default filled in, rates as strain per step and
    /// seeds as explicit lists: what the campaign actually runs.
    pub fn resolved(&self) -> SweepSpec {
        let mut r = self.clone();
        for rate in &mut r.rates {
            rate.strain_per_step = Some(self.strain_of(rate));
            rate.strain_rate_per_s = None;
            rate.seeds = SeedSelection::List(rate.seeds.seeds());
        }
        r
    }
}

fn check_strain(e: f64) -> Result<(), String> {
    if e > 0.0 && e < 1e-2 && e.is_finite() {
        Ok(())
    } else {
        Err(format!("must be in (0, 1e-2), got {e}"))
    }
}

/// serde_json appends " at line L column C"; the spec errors say it their own way.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(k) => message[..k].to_string(),
        None => message.to_string(),
    }
}
