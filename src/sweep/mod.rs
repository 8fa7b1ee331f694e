//! Sweep specs: parsing and validation (`spec`), axes and their variants
//! (`axes`), expansion into jobs and job identity (`jobs`).

pub mod axes;
pub mod jobs;
pub mod spec;

pub use axes::{Scene, Variant};
pub use jobs::{job_label, Campaign, Job};
pub use spec::{AdaptiveSeeds, RateSpec, SeedSelection, SpecError, SweepSpec};
