//! The one event type that every reporter (progress bars, log lines) consumes.

/// Something that happened in a campaign run. `index` is the job's position
/// in the campaign's job list.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    CampaignStarted {
        jobs: usize,
        to_run: usize,
        already_done: usize,
        skipped_failed: usize,
        workers: usize,
        /// Particle-steps of the jobs already done.
        done_cost: f64,
        /// Particle-steps of unfinished jobs' committed checkpoints.
        partial_cost: f64,
    },
    /// Jobs appended to the campaign's list (an adaptive rule's next batch);
    /// their indices follow the existing ones.
    JobsAdded {
        jobs: Vec<crate::sweep::Job>,
        reason: String,
    },
    /// A worker took the job (`resumed_at`: the step of its checkpoint, or
    /// of the shared prefix it starts from).
    JobStarted {
        index: usize,
        resumed_at: Option<u64>,
        /// It starts from its seed's shared prefix (not its own checkpoint).
        from_prefix: bool,
        /// Why a stored prefix was not used (it did not verify).
        warning: Option<String>,
    },
    /// A worker's periodic report.
    JobProgress {
        index: usize,
        step: u64,
        total_steps: u64,
        phase: &'static str,
        density: f64,
        pressure_mpa: f64,
        steps_per_second: f64,
    },
    /// A checkpoint and the samples before it are committed.
    JobCheckpointed {
        index: usize,
        step: u64,
    },
    JobFinished {
        index: usize,
        wall_seconds: f64,
        steps: u64,
    },
    JobFailed {
        index: usize,
        error: String,
    },
    /// Checkpointed and left pending after a stop request.
    JobInterrupted {
        index: usize,
        step: u64,
    },
    /// The database refused a write: the run stops.
    StoreFailed {
        message: String,
    },
    CampaignFinished,
}
