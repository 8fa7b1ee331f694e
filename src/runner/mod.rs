//! The campaign runner: a dispatcher feeding jobs (longest first) to a pool of
//! worker threads, one writer thread that owns the SQLite connection, and one
//! reporter (the caller's thread) that consumes every event.
//!
//! ```text
//!  queue ──► workers (rayon pool) ──DbMsg──► writer (SQLite) ──Event──┐
//!                 └───────────────────────Event (progress)────────────┴─► reporter
//! ```
//! A worker sends a checkpoint at phase boundaries and every
//! `checkpoint_every` of wall time; the writer commits the samples since the
//! previous checkpoint, the checkpoint and the job's status in one transaction
//! and only then reports it.

pub mod calibrate;
pub mod events;
pub mod lock;
pub mod report;
mod worker;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::{bounded, unbounded};

use crate::store::{JobRow, Store, StoreError};
use crate::sweep::{Campaign, Job};
pub use events::Event;

/// How a campaign runs.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Worker threads (default: available cores).
    pub workers: usize,
    /// Wall time between checkpoints of a running job.
    pub checkpoint_every: Duration,
    /// Run failed jobs again.
    pub retry_failed: bool,
}

/// What a run did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunReport {
    /// Jobs of the campaign.
    pub jobs: usize,
    /// Jobs already done before this run.
    pub already_done: usize,
    /// Failed jobs skipped (no --retry-failed).
    pub skipped_failed: usize,
    /// Jobs started or resumed by this run.
    pub started: usize,
    pub finished: usize,
    /// (rate, seed, message) of each job that failed in this run.
    pub failed: Vec<(String, u64, String)>,
    /// Jobs checkpointed and left pending by an interruption.
    pub interrupted: usize,
    /// Where the time went (wall seconds).
    pub overhead: Overhead,
}

/// Time spent outside the engine's steps, to check that the orchestration is cheap.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overhead {
    /// Wall time of the whole run.
    pub wall_seconds: f64,
    /// Summed over workers: time inside jobs (engine and overhead).
    pub worker_seconds: f64,
    /// Summed over workers: serialising checkpoints and sending events.
    pub worker_overhead_seconds: f64,
    /// The writer thread's time inside SQLite transactions.
    pub writer_seconds: f64,
}

/// Nanosecond counters shared by the threads of a run.
#[derive(Debug, Default)]
pub(crate) struct Counters {
    pub worker_ns: std::sync::atomic::AtomicU64,
    pub worker_overhead_ns: std::sync::atomic::AtomicU64,
    pub writer_ns: std::sync::atomic::AtomicU64,
}

impl Counters {
    pub fn add(counter: &std::sync::atomic::AtomicU64, since: std::time::Instant) {
        counter.fetch_add(since.elapsed().as_nanos() as u64, Ordering::Relaxed);
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error(transparent)]
    Lock(#[from] lock::LockError),
    #[error("writer thread: {0}")]
    Writer(String),
}

/// One job to run, with what the store knows of it.
#[derive(Clone, Debug)]
pub(crate) struct Task {
    pub index: usize,
    pub job: Job,
    pub new_attempt: bool,
}

/// Messages from the workers to the writer.
pub(crate) enum DbMsg {
    Start {
        id: String,
        new_attempt: bool,
    },
    Checkpoint {
        index: usize,
        id: String,
        samples: Vec<crate::engine::Sample>,
        step: u64,
        phase: &'static str,
        bytes: Vec<u8>,
        wall: f64,
        interrupted: bool,
    },
    Finish {
        index: usize,
        id: String,
        samples: Vec<crate::engine::Sample>,
        step: u64,
        bytes: Vec<u8>,
        wall: f64,
        /// Wall time of this run of the job, for the report.
        run_wall: f64,
    },
    Fail {
        index: usize,
        id: String,
        error: String,
        wall: f64,
    },
}

/// The name of this machine, for the jobs table.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".into())
}

/// Default pool size: the cores available to this process.
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Run every unfinished job of `campaign` in the database at `db`.
///
/// `stop` is raised by the caller (Ctrl-C, SIGTERM): running jobs checkpoint
/// and stop, queued jobs are not started. `reporter` sees every event.
pub fn run_campaign(
    db: &Path,
    campaign: &Campaign,
    options: &RunOptions,
    stop: Arc<AtomicBool>,
    reporter: &mut dyn FnMut(&Event),
) -> Result<RunReport, RunError> {
    let started = std::time::Instant::now();
    let _lock = lock::CampaignLock::acquire(db)?;
    let mut store = Store::open(db)?;
    let campaign_id = store.register(campaign)?;
    store.reset_running()?;
    let rows = store.jobs(campaign_id)?;
    let by_id: std::collections::HashMap<&str, &JobRow> =
        rows.iter().map(|r| (r.id.as_str(), r)).collect();

    let mut report = RunReport {
        jobs: campaign.jobs.len(),
        ..Default::default()
    };
    let mut tasks = Vec::new();
    for (index, job) in campaign.jobs.iter().enumerate() {
        let row = by_id.get(job.id.as_str()).expect("registered");
        match row.status.as_str() {
            "done" => report.already_done += 1,
            "failed" if !options.retry_failed => report.skipped_failed += 1,
            status => tasks.push(Task {
                index,
                job: job.clone(),
                new_attempt: status == "failed" || row.steps == 0,
            }),
        }
    }
    // Longest first (by estimated cost), ties in spec order: a good makespan.
    tasks.sort_by(|a, b| {
        b.job
            .cost
            .total_cmp(&a.job.cost)
            .then(a.index.cmp(&b.index))
    });
    report.started = tasks.len();
    reporter(&Event::CampaignStarted {
        jobs: campaign.jobs.len(),
        to_run: tasks.len(),
        already_done: report.already_done,
        skipped_failed: report.skipped_failed,
        workers: options.workers,
        done_cost: rows
            .iter()
            .filter(|r| r.status == "done")
            .map(|r| r.cost)
            .sum::<f64>(),
        partial_cost: rows
            .iter()
            .filter(|r| r.status != "done")
            .map(|r| r.cost * r.steps as f64 / r.total_steps.max(1) as f64)
            .sum::<f64>(),
    });
    if tasks.is_empty() {
        reporter(&Event::CampaignFinished);
        return Ok(report);
    }

    let (queue_tx, queue_rx) = unbounded::<Task>();
    for t in tasks {
        queue_tx.send(t).expect("queue open");
    }
    drop(queue_tx);
    let (db_tx, db_rx) = bounded::<DbMsg>(4 * options.workers.max(1));
    let (ev_tx, ev_rx) = unbounded::<Event>();

    let counters = Arc::new(Counters::default());
    let writer_events = ev_tx.clone();
    let writer_counters = counters.clone();
    let writer = std::thread::Builder::new()
        .name("sweep-writer".into())
        .spawn(move || worker::writer_loop(store, db_rx, writer_events, &writer_counters))
        .expect("spawn writer");

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.workers.max(1))
        .thread_name(|k| format!("sweep-worker-{k}"))
        .build()
        .expect("worker pool");
    let db_path: PathBuf = db.to_path_buf();
    let workers = options.workers.max(1);
    let every = options.checkpoint_every;
    let dispatcher_stop = stop.clone();
    let dispatcher_counters = counters.clone();
    let dispatcher = std::thread::Builder::new()
        .name("sweep-dispatcher".into())
        .spawn(move || {
            pool.scope(|s| {
                for _ in 0..workers {
                    let queue = queue_rx.clone();
                    let db_tx = db_tx.clone();
                    let ev_tx = ev_tx.clone();
                    let stop = dispatcher_stop.clone();
                    let db_path = db_path.clone();
                    let counters = dispatcher_counters.clone();
                    s.spawn(move |_| {
                        worker::worker_loop(&db_path, queue, db_tx, ev_tx, stop, every, &counters)
                    });
                }
            });
        })
        .expect("spawn dispatcher");

    // Reporter: every event until the writer and the workers are gone.
    for ev in ev_rx.iter() {
        match &ev {
            Event::JobFinished { .. } => report.finished += 1,
            Event::JobFailed { index, error } => {
                let j = &campaign.jobs[*index];
                report.failed.push((j.rate.clone(), j.seed, error.clone()));
            }
            Event::JobInterrupted { .. } => report.interrupted += 1,
            Event::StoreFailed { .. } => stop.store(true, Ordering::SeqCst),
            _ => {}
        }
        reporter(&ev);
    }
    dispatcher.join().expect("dispatcher");
    let writer_result = writer.join().expect("writer");
    writer_result.map_err(RunError::Writer)?;
    let secs = |c: &std::sync::atomic::AtomicU64| c.load(Ordering::Relaxed) as f64 * 1e-9;
    report.overhead = Overhead {
        wall_seconds: started.elapsed().as_secs_f64(),
        worker_seconds: secs(&counters.worker_ns),
        worker_overhead_seconds: secs(&counters.worker_overhead_ns),
        writer_seconds: secs(&counters.writer_ns),
    };
    reporter(&Event::CampaignFinished);
    Ok(report)
}
