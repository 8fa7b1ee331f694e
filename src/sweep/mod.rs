//! Sweep specs: parsing and validation (`spec`), expansion into jobs and job
//! identity (`jobs`).

pub mod jobs;
pub mod spec;

pub use jobs::{job_id, Campaign, Job};
pub use spec::{RateSpec, SeedSelection, SpecError, SweepSpec};
