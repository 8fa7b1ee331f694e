//! The sweep spec (JSON under `sweeps/`): model, protocol, particle count, the
//! axes swept over them, the rates and the seeds of each rate. Errors name the
//! file, the JSON path, what was expected and what was found; syntax errors
//! give line and column.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::axes::{self, Axes, Scene, Variant};
use crate::analysis::observables::{Observable, Tolerance};
use crate::engine::params::{JobParams, ModelParams, Protocol};
use crate::engine::sim::SnapshotRequest;
use crate::engine::valid::{strain_per_step_for, time_step_s};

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
    /// Parameters swept over lists of values: each point of their product is
    /// a variant that runs every rate and seed (see [`axes`]).
    #[serde(default, skip_serializing_if = "Axes::is_empty")]
    pub axes: Axes,
    /// The strain rates, each with its seeds.
    pub rates: Vec<RateSpec>,
    /// Defaults of `sweep analyze` for this campaign (not part of any job's identity).
    #[serde(default, skip_serializing_if = "AnalysisDefaults::is_empty")]
    pub analysis: AnalysisDefaults,
    /// Defaults of `sweep compare` (not part of any job's identity).
    #[serde(default, skip_serializing_if = "CompareDefaults::is_empty")]
    pub compare: CompareDefaults,
    /// Particle-level snapshots every job records (an output, not part of any
    /// job's identity): `{"phase_ends": true, "densities": [0.8, 0.9],
    /// "relaxation": {"first_ns": 0.01, "per_decade": 2}}`.
    #[serde(default, skip_serializing_if = "SnapshotRequest::is_empty")]
    pub snapshots: SnapshotRequest,
}

/// Per-campaign defaults of `sweep compare`; command-line options override them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareDefaults {
    /// The reference variant, by label (default: the first value of every axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<String>,
    /// Tolerance δ per observable name (`p_0.95`, `drop_pct`, …), in the
    /// observable's own convention: a fraction of the reference's value for
    /// relative observables, the observable's unit for absolute ones.
    #[serde(default, skip_serializing_if = "Vec::is_empty", with = "ordered_map")]
    pub tolerances: Vec<(String, f64)>,
}

impl CompareDefaults {
    fn is_empty(&self) -> bool {
        self.reference.is_none() && self.tolerances.is_empty()
    }
}

/// A JSON object kept as an ordered list of entries.
mod ordered_map {
    use serde::de::{MapAccess, Visitor};
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &[(String, f64)], s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(v.len()))?;
        for (k, x) in v {
            m.serialize_entry(k, x)?;
        }
        m.end()
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<(String, f64)>, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Vec<(String, f64)>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object mapping observable names to numbers")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some(e) = map.next_entry::<String, f64>()? {
                    out.push(e);
                }
                Ok(out)
            }
        }
        d.deserialize_map(V)
    }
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

/// The seeds of a rate: a count n (seeds 1..=n), an explicit list, or an
/// adaptive rule that adds seeds until a standard error is reached.
#[derive(Clone, Debug, PartialEq)]
pub enum SeedSelection {
    Count(u64),
    List(Vec<u64>),
    Adaptive(AdaptiveSeeds),
}

/// Seeds 1, 2, 3, … added in batches until the standard error of one
/// observable over the finished seeds falls under a target, or `max` seeds.
///
/// The rule is evaluated only when a whole batch has ended (done or failed),
/// so the seeds a campaign ends with depend on its results alone, not on the
/// order in which workers finished or on interruptions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveSeeds {
    /// Target standard error of the mean, in the observable's unit (MPa for pressures).
    #[serde(alias = "until_sem")]
    pub until_sem_mpa: f64,
    /// The per-job observable, e.g. `p_0.95` (see `sweep compare --help`).
    pub observable: String,
    /// Seeds run before the rule is first evaluated (at least 2).
    pub min: u64,
    /// The most seeds the rule may reach.
    pub max: u64,
    /// Seeds added each time the target is missed (default: `min`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub batch: Option<u64>,
}

impl AdaptiveSeeds {
    pub fn batch(&self) -> u64 {
        self.batch.unwrap_or(self.min).max(1)
    }

    /// The seed counts at which the rule is evaluated: min, min + batch, …, max.
    pub fn next_count(&self, n: u64) -> u64 {
        (n + self.batch()).min(self.max)
    }
}

impl SeedSelection {
    /// The seeds to run now: all of them, or the first batch of an adaptive rule.
    pub fn seeds(&self) -> Vec<u64> {
        match self {
            SeedSelection::Count(n) => (1..=*n).collect(),
            SeedSelection::List(v) => v.clone(),
            SeedSelection::Adaptive(a) => (1..=a.min).collect(),
        }
    }

    /// The most seeds this selection can run.
    pub fn max_seeds(&self) -> u64 {
        match self {
            SeedSelection::Count(n) => *n,
            SeedSelection::List(v) => v.len() as u64,
            SeedSelection::Adaptive(a) => a.max,
        }
    }

    pub fn adaptive(&self) -> Option<&AdaptiveSeeds> {
        match self {
            SeedSelection::Adaptive(a) => Some(a),
            _ => None,
        }
    }
}

impl Serialize for SeedSelection {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            SeedSelection::Count(n) => s.serialize_u64(*n),
            SeedSelection::List(v) => v.serialize(s),
            SeedSelection::Adaptive(a) => a.serialize(s),
        }
    }
}

const SEEDS_EXPECTED: &str = "a count of seeds (a whole number from 1), a list of distinct seeds (whole numbers >= 0), or an adaptive rule {\"until_sem_mpa\": 10, \"observable\": \"p_0.95\", \"min\": 4, \"max\": 100}";

impl<'de> Deserialize<'de> for SeedSelection {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let v = serde_json::Value::deserialize(d)?;
        let bad =
            |v: &serde_json::Value| D::Error::custom(format!("must be {SEEDS_EXPECTED}, got {v}"));
        match &v {
            serde_json::Value::Number(n) => {
                n.as_u64().map(SeedSelection::Count).ok_or_else(|| bad(&v))
            }
            serde_json::Value::Array(items) => items
                .iter()
                .map(|x| x.as_u64().ok_or_else(|| bad(x)))
                .collect::<Result<Vec<u64>, _>>()
                .map(SeedSelection::List),
            serde_json::Value::Object(_) => AdaptiveSeeds::deserialize(v.clone())
                .map(SeedSelection::Adaptive)
                .map_err(|e| {
                    D::Error::custom(format!(
                        "adaptive seeds: {}",
                        axes::plain_type_message(&e.to_string())
                    ))
                }),
            _ => Err(bad(&v)),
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
                            axes::plain_type_message(&strip_position(&inner.to_string())),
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

    /// Check the whole spec; the first bad field is reported with its JSON
    /// path. The scene goes through the engine's own checks (one probe job;
    /// each variant's scene is checked where the axes expand); each job is
    /// validated once more, with its rate and seed, when it is made.
    fn validate(&self, file: &Path) -> Result<(), SpecError> {
        let invalid = |(path, message): (String, String)| SpecError::Invalid {
            file: file.to_path_buf(),
            path,
            message,
        };
        self.validate_scene().map_err(invalid)?;
        let variants = self.variants().map_err(|e| invalid((e.path, e.message)))?;
        self.validate_references(&variants).map_err(invalid)?;
        self.validate_tolerances().map_err(invalid)?;
        let mut names = std::collections::BTreeSet::new();
        for (k, rate) in self.rates.iter().enumerate() {
            if !rate.name.trim().is_empty() && !names.insert(rate.name.as_str()) {
                return Err(invalid((
                    format!("rates[{k}].name"),
                    format!("must be unique, got {:?} twice", rate.name),
                )));
            }
            validate_rate(k, rate, &variants).map_err(invalid)?;
        }
        Ok(())
    }

    /// The name, the presence of rates, and model, protocol and N through the
    /// engine's checks.
    fn validate_scene(&self) -> Result<(), Invalid> {
        if self.name.trim().is_empty() {
            return Err(("name".into(), "must be a non-empty name, got \"\"".into()));
        }
        if self.rates.is_empty() {
            return Err(("rates".into(), "must list at least one rate, got []".into()));
        }
        let probe = JobParams {
            model: self.model.clone(),
            protocol: self.protocol.clone(),
            particles: self.particles,
            strain_per_step: 1e-6,
            seed: 1,
        };
        probe
            .validate()
            .map_err(|e| (e.path, format!("must be {}, got {}", e.expected, e.found)))
    }

    /// `analysis.reference_rate` names a rate, `compare.reference` a variant.
    fn validate_references(&self, variants: &[Variant]) -> Result<(), Invalid> {
        if let Some(r) = &self.analysis.reference_rate {
            if !self.rates.iter().any(|x| &x.name == r) {
                let names: Vec<&str> = self.rates.iter().map(|x| x.name.as_str()).collect();
                return Err((
                    "analysis.reference_rate".into(),
                    format!(
                        "must name one of the rates ({}), got {r:?}",
                        names.join(", ")
                    ),
                ));
            }
        }
        if let Some(r) = &self.compare.reference {
            if !variants.iter().any(|v| &v.label == r) {
                let labels: Vec<String> =
                    variants.iter().map(|v| format!("{:?}", v.label)).collect();
                return Err((
                    "compare.reference".into(),
                    format!(
                        "must name one of the variants ({}), got {r:?}",
                        labels.join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Each of `compare.tolerances` names an observable and is positive.
    fn validate_tolerances(&self) -> Result<(), Invalid> {
        for (name, value) in &self.compare.tolerances {
            let at = format!("compare.tolerances[{name:?}]");
            if Observable::parse(name).is_none() {
                return Err((
                    at,
                    format!(
                        "must be one of the observables ({}), got {name:?}",
                        Observable::names().join(", ")
                    ),
                ));
            }
            if !(*value > 0.0 && value.is_finite()) {
                return Err((at, format!("must be a tolerance > 0, got {value}")));
            }
        }
        Ok(())
    }

    /// The scene the spec writes out, before any axis is applied.
    pub fn base_scene(&self) -> Scene {
        Scene {
            model: self.model.clone(),
            protocol: self.protocol.clone(),
            particles: self.particles,
        }
    }

    /// The spec's variants (one, with an empty label, without axes).
    pub fn variants(&self) -> Result<Vec<Variant>, axes::AxisError> {
        axes::variants(&self.axes, &self.base_scene())
    }

    /// Strain per step of a rate in a variant's scene (valid spec): a rate in
    /// 1/s keeps v fixed, so its strain per step follows the variant's dt.
    pub fn strain_of(&self, rate: &RateSpec, scene: &Scene) -> f64 {
        match (rate.strain_per_step, rate.strain_rate_per_s) {
            (Some(e), _) => e,
            (None, Some(v)) => strain_for_rate(v, scene),
            (None, None) => unreachable!("validated"),
        }
    }

    /// What a user should know before running the spec (valid spec).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let per_step: Vec<&str> = self
            .rates
            .iter()
            .filter(|r| r.strain_per_step.is_some())
            .map(|r| r.name.as_str())
            .collect();
        if per_step.is_empty() {
            return out;
        }
        let Ok(groups) = axes::groups(&self.axes, &self.base_scene()) else {
            return out;
        };
        for axis in groups.iter().flat_map(|g| &g.axes) {
            if axes::TIME_STEP_PATHS.contains(&axis.path.as_str()) {
                out.push(format!(
                    "{} changes the time step, but rate(s) {} are given as strain per step: their strain rate v = 2ε/dt changes with it (give strain_rate_per_s to keep v fixed)",
                    axis.spec_path,
                    per_step.join(", ")
                ));
            }
        }
        out
    }

    /// The spec with every default filled in and seeds as explicit lists (an
    /// adaptive rule stays a rule): what the campaign actually runs. Without
    /// axes, rates are resolved to strain per step; with axes, a rate in 1/s
    /// stays one (its strain per step depends on the variant).
    pub fn resolved(&self) -> SweepSpec {
        let mut r = self.clone();
        let base = self.base_scene();
        for rate in &mut r.rates {
            if self.axes.is_empty() {
                rate.strain_per_step = Some(self.strain_of(rate, &base));
                rate.strain_rate_per_s = None;
            }
            if rate.seeds.adaptive().is_none() {
                rate.seeds = SeedSelection::List(rate.seeds.seeds());
            }
        }
        r
    }
}

/// A spec error before it is given its file: the JSON path and the message.
type Invalid = (String, String);

/// One rate: its name, its strain (per step, or per second in every
/// variant's time step) and its seeds.
fn validate_rate(k: usize, rate: &RateSpec, variants: &[Variant]) -> Result<(), Invalid> {
    let at = |field: &str| format!("rates[{k}].{field}");
    if rate.name.trim().is_empty() {
        return Err((at("name"), "must be a non-empty name, got \"\"".into()));
    }
    match (rate.strain_per_step, rate.strain_rate_per_s) {
        (Some(e), None) => check_strain(e).map_err(|m| (at("strain_per_step"), m))?,
        (None, Some(v)) => {
            if !(v > 0.0 && v.is_finite()) {
                return Err((
                    at("strain_rate_per_s"),
                    format!("must be > 0 (1/s), got {v}"),
                ));
            }
            for variant in variants {
                check_strain(strain_for_rate(v, &variant.scene)).map_err(|m| {
                    let of = if variant.label.is_empty() {
                        String::new()
                    } else {
                        format!(" in variant {:?}", variant.label)
                    };
                    (
                        at("strain_rate_per_s"),
                        format!("{m} (as strain per step{of})"),
                    )
                })?;
            }
        }
        (Some(_), Some(_)) => {
            return Err((
                at("strain_per_step"),
                "must be given alone: found both strain_per_step and strain_rate_per_s".into(),
            ))
        }
        (None, None) => {
            return Err((
                format!("rates[{k}]"),
                "must give strain_per_step or strain_rate_per_s, got neither".into(),
            ))
        }
    }
    validate_seeds(k, &rate.seeds)
}

/// A rate's seeds: a count, a list without repeats, or an adaptive rule.
fn validate_seeds(k: usize, seeds: &SeedSelection) -> Result<(), Invalid> {
    let at = |field: &str| format!("rates[{k}].{field}");
    match seeds {
        SeedSelection::Count(n) => {
            if *n == 0 || *n > MAX_SEEDS {
                return Err((
                    at("seeds"),
                    format!("must be a count in [1, {MAX_SEEDS}] or a list of seeds, got {n}"),
                ));
            }
        }
        SeedSelection::List(list) => {
            if list.is_empty() || list.len() as u64 > MAX_SEEDS {
                return Err((
                    at("seeds"),
                    format!("must list 1 to {MAX_SEEDS} seeds, got {}", list.len()),
                ));
            }
            let mut seen = std::collections::BTreeSet::new();
            for (m, s) in list.iter().enumerate() {
                if !seen.insert(s) {
                    return Err((
                        format!("rates[{k}].seeds[{m}]"),
                        format!("must be unique, got {s} twice"),
                    ));
                }
            }
        }
        SeedSelection::Adaptive(a) => validate_adaptive(k, a)?,
    }
    Ok(())
}

/// An adaptive rule: a per-job observable, a positive target, 2 ≤ min ≤ max.
fn validate_adaptive(k: usize, a: &AdaptiveSeeds) -> Result<(), Invalid> {
    let at = |field: &str| format!("rates[{k}].seeds.{field}");
    let observable = Observable::parse(&a.observable);
    if !observable.is_some_and(|o| o.per_job()) {
        return Err((
            at("observable"),
            format!(
                "must be a per-job observable ({}), got {:?}",
                Observable::per_job_names().join(", "),
                a.observable
            ),
        ));
    }
    if !(a.until_sem_mpa > 0.0 && a.until_sem_mpa.is_finite()) {
        return Err((
            at("until_sem_mpa"),
            format!(
                "must be a standard error > 0 (in {}), got {}",
                observable.map_or("", |o| o.unit()),
                a.until_sem_mpa
            ),
        ));
    }
    if a.min < 2 || a.min > MAX_SEEDS {
        return Err((
            at("min"),
            format!(
                "must be in [2, {MAX_SEEDS}] (a standard error needs two seeds), got {}",
                a.min
            ),
        ));
    }
    if a.max < a.min || a.max > MAX_SEEDS {
        return Err((
            at("max"),
            format!("must be in [min = {}, {MAX_SEEDS}], got {}", a.min, a.max),
        ));
    }
    if a.batch == Some(0) {
        return Err((at("batch"), "must be at least 1, got 0".into()));
    }
    Ok(())
}

/// Strain per step ε of a strain rate v (1/s) in a scene: v = 2ε/dt.
pub fn strain_for_rate(rate_per_s: f64, scene: &Scene) -> f64 {
    strain_per_step_for(
        rate_per_s,
        time_step_s(&scene.protocol, &scene.model.material),
    )
}

/// The tolerance of an observable: the spec's, else the observable's default.
pub fn tolerance_of(spec: &CompareDefaults, observable: Observable) -> Tolerance {
    spec.tolerances
        .iter()
        .rev()
        .find(|(n, _)| Observable::parse(n) == Some(observable))
        .map(|(_, v)| observable.default_tolerance().with_value(*v))
        .unwrap_or_else(|| observable.default_tolerance())
}

/// A strain per step checked by the engine's own bound, as a spec's message.
fn check_strain(e: f64) -> Result<(), String> {
    crate::engine::params::check_strain_per_step(e)
        .map_err(|e| format!("must be {}, got {}", e.expected, e.found))
}

/// serde_json appends " at line L column C"; the spec errors say it their own way.
fn strip_position(message: &str) -> String {
    match message.rfind(" at line ") {
        Some(k) => message[..k].to_string(),
        None => message.to_string(),
    }
}
