//! Sweep specs: parsing and validation (`spec`), axes and their variants
//! (`axes`), parameters by their dotted path (`path`), expansion into jobs
//! and job identity (`jobs`).

pub mod axes;
pub mod jobs;
pub mod path;
pub mod spec;

pub use axes::{Scene, Variant};
pub use jobs::{job_label, Campaign, Job};
pub use spec::{AdaptiveSeeds, RateSpec, SeedSelection, SpecError, SweepSpec};
