//! Parameters that passed validation, and the quantities that follow from them.
//!
//! A job's parameters are checked once, where they enter the program (a spec's
//! expansion, `simulate`'s arguments, a database row, a library caller), by
//! [`ValidParams::new`]: the only way to make one. The engine's constructors
//! take a `ValidParams` and check nothing again; what every layer derives
//! from the parameters (the time step in seconds, the strain rate v = 2ε/dt,
//! the job's identity) is computed here, once, so that the CLI, the store and
//! the engine cannot disagree about it.

use std::borrow::Cow;
use std::ops::Deref;

use super::params::{JobParams, Material, ParamError, Protocol};
use super::units::Units;
use super::MODEL_VERSION;

/// A [`JobParams`] that passed [`JobParams::validate`], with its derived
/// quantities. It cannot be built otherwise, nor changed: it reads as the
/// parameters it holds (`Deref`), and a changed set is a new `ValidParams::new`.
#[derive(Clone, Debug, PartialEq)]
pub struct ValidParams {
    params: JobParams,
    units: Units,
    /// The job's id: 128 bits of BLAKE3 over the model version and the identity bytes, hex.
    job_id: String,
    /// The checkpoint's guard: BLAKE3 of the identity bytes alone.
    checkpoint_guard: blake3::Hash,
    /// The shared prefix's id and guard (None without a preliminary relaxation).
    prefix: Option<Prefix>,
}

/// What names a job's shared prefix (its structure and preliminary
/// relaxation, the same for every rate of a seed and scene) in a database,
/// and the guard its stored state carries.
#[derive(Clone, Debug, PartialEq)]
pub struct Prefix {
    /// 128 bits of BLAKE3 over the model version and [`JobParams::prefix_identity_bytes`], hex.
    pub id: String,
    /// BLAKE3 of the prefix's own tag and identity bytes: never a job's guard.
    pub guard: blake3::Hash,
}

impl ValidParams {
    /// Validate `params` (the first bad field is reported with its path) and
    /// derive what follows from them.
    pub fn new(params: JobParams) -> Result<Self, ParamError> {
        params.validate()?;
        let units = Units::of(&params.model.material);
        // One serialisation of the identity, two digests of it: the id names
        // the job in every database (it includes the model version, so a new
        // engine makes new jobs); the guard ties a checkpoint to the parameters
        // it was made with. Both are stored, so neither may change.
        let identity = params.identity_bytes();
        let mut h = blake3::Hasher::new();
        h.update(format!("sweep-job/model-version={MODEL_VERSION}/").as_bytes());
        h.update(&identity);
        let job_id = h.finalize().to_hex()[..32].to_string();
        let checkpoint_guard = blake3::hash(&identity);
        let mut valid = ValidParams {
            params,
            units,
            job_id,
            checkpoint_guard,
            prefix: None,
        };
        valid.prefix = valid.prefix_of();
        Ok(valid)
    }

    pub fn params(&self) -> &JobParams {
        &self.params
    }

    pub fn into_params(self) -> JobParams {
        self.params
    }

    /// Reduced units of the material (d, m, T, E) in SI.
    pub fn units(&self) -> &Units {
        &self.units
    }

    /// The time step in seconds: `protocol.dt_factor` T.
    pub fn dt_s(&self) -> f64 {
        time_step_s(&self.params.protocol, &self.params.model.material)
    }

    /// The time step in ns: `protocol.dt_factor` T (the product the phase
    /// plan and the sampled times are made of).
    pub fn dt_ns(&self) -> f64 {
        self.params.protocol.dt_factor * self.units.time_ns()
    }

    /// The strain rate v = 2ε/dt of the compression, 1/s.
    pub fn strain_rate_per_s(&self) -> f64 {
        strain_rate_per_s(self.params.strain_per_step, self.dt_s())
    }

    /// The job's identity in every database: hex, 32 digits. It hashes the
    /// model version and the canonical parameters ([`JobParams::identity_bytes`]).
    pub fn job_id(&self) -> &str {
        &self.job_id
    }

    /// The hash a checkpoint carries to prove it was made with these parameters.
    pub fn checkpoint_guard(&self) -> &blake3::Hash {
        &self.checkpoint_guard
    }

    /// The prefix's id and guard, when the preliminary relaxation has steps.
    fn prefix_of(&self) -> Option<Prefix> {
        let steps = super::schedule::steps_for(self.params.protocol.pre_relax_ns, self.dt_ns());
        (steps > 0).then(|| {
            let identity = self.params.prefix_identity_bytes();
            let mut h = blake3::Hasher::new();
            h.update(format!("sweep-prefix/model-version={MODEL_VERSION}/").as_bytes());
            h.update(&identity);
            let mut g = blake3::Hasher::new();
            g.update(b"sweep-prefix/");
            g.update(&identity);
            Prefix {
                id: h.finalize().to_hex()[..32].to_string(),
                guard: g.finalize(),
            }
        })
    }

    /// The job's shared prefix, if it has a preliminary relaxation.
    pub fn prefix(&self) -> Option<&Prefix> {
        self.prefix.as_ref()
    }
}

impl Deref for ValidParams {
    type Target = JobParams;

    fn deref(&self) -> &JobParams {
        &self.params
    }
}

impl serde::Serialize for ValidParams {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.params.serialize(s)
    }
}

/// Parameters an engine constructor accepts: a [`ValidParams`] as it is (no
/// check is repeated), or a `&JobParams`, validated on the way in (the
/// library's boundary, for callers without a spec).
pub trait IntoValid<'a> {
    fn into_valid(self) -> Result<Cow<'a, ValidParams>, ParamError>;
}

impl<'a> IntoValid<'a> for &'a ValidParams {
    fn into_valid(self) -> Result<Cow<'a, ValidParams>, ParamError> {
        Ok(Cow::Borrowed(self))
    }
}

impl<'a> IntoValid<'a> for &'a JobParams {
    fn into_valid(self) -> Result<Cow<'a, ValidParams>, ParamError> {
        ValidParams::new(self.clone()).map(Cow::Owned)
    }
}

/// The time step in seconds of a protocol (`dt_factor`, in units of T) for a
/// material (which sets T).
pub fn time_step_s(protocol: &Protocol, material: &Material) -> f64 {
    protocol.dt_factor * Units::of(material).time_s
}

/// The strain rate v = 2ε/dt (1/s) of a strain ε per step of `dt_s` seconds:
/// the area shrinks by (1 − ε)² per step (MODEL.md §3.3).
pub fn strain_rate_per_s(strain_per_step: f64, dt_s: f64) -> f64 {
    2.0 * strain_per_step / dt_s
}

/// The strain per step ε of a strain rate v (1/s) at a time step of `dt_s`
/// seconds: the inverse of [`strain_rate_per_s`].
pub fn strain_per_step_for(rate_per_s: f64, dt_s: f64) -> f64 {
    0.5 * rate_per_s * dt_s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_invalid_set_is_refused_with_its_path() {
        let mut p = JobParams::study(1e-5, 1);
        p.particles = 1;
        let e = ValidParams::new(p).unwrap_err();
        assert_eq!(e.path, "particles");
    }

    #[test]
    fn derived_quantities_follow_the_parameters() {
        let v = ValidParams::new(JobParams::study(1e-5, 1)).unwrap();
        let dt_s = v.protocol.dt_factor * Units::of(&v.model.material).time_s;
        assert_eq!(v.dt_s(), dt_s);
        assert_eq!(v.strain_rate_per_s(), 2.0 * 1e-5 / dt_s);
        assert_eq!(strain_per_step_for(v.strain_rate_per_s(), dt_s), 1e-5);
        // The id and the guard are digests of the same identity bytes.
        assert_eq!(v.job_id().len(), 32);
        assert_eq!(
            *v.checkpoint_guard(),
            blake3::hash(&v.params().identity_bytes())
        );
        let other = ValidParams::new(JobParams::study(1e-5, 2)).unwrap();
        assert_ne!(v.job_id(), other.job_id());
    }
}
