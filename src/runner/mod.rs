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

pub mod adaptive;
pub mod calibrate;
pub mod estimate;
pub mod events;
pub mod log;
pub mod report;
pub mod verify;
mod worker;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use crossbeam_channel::{bounded, unbounded};

use crate::store::snapshots::SnapshotRecord;
use crate::store::{JobRow, JobStatus, JobTime, Store, StoreError};
use crate::sweep::{Campaign, Job, SpecError};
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
    /// Recorded in the `invocations` table once the campaign is registered.
    pub invocation: Option<crate::provenance::Invocation>,
    /// Evaluate adaptive rates' rules (add their batches). Off for an array
    /// task of a Slurm submission: it runs exactly its manifest's jobs, and
    /// `sweep submit` decides the next batches from the merged results.
    pub adaptive: bool,
    /// Start each job from its seed's stored prefix (its structure and
    /// preliminary relaxation) when one is there, and store the prefixes jobs
    /// compute: bit for bit the same results, the prefix paid once per seed.
    pub shared_prefixes: bool,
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
    /// (job label, message) of each job that failed in this run.
    pub failed: Vec<(String, String)>,
    /// Jobs added by adaptive rules (at the start and during the run).
    pub added: usize,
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
    Spec(#[from] SpecError),
    #[error("the run stopped: {0}")]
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
        /// The shared prefix the job starts from: Some(None) when it computes
        /// its own, None when it resumes its own checkpoint (the record stays).
        prefix: Option<Option<String>>,
    },
    /// A job's stored state did not verify: discard its samples, snapshots
    /// and checkpoint (one transaction) before it starts again.
    Discard { id: String, why: String },
    /// A shared prefix a job computed, to store unless one is there.
    Prefix(crate::store::prefixes::PrefixRecord),
    /// Register jobs an adaptive rule added.
    AddJobs { campaign_id: i64, jobs: Vec<Job> },
    Checkpoint {
        index: usize,
        id: String,
        samples: Vec<crate::engine::Sample>,
        snapshots: Vec<SnapshotRecord>,
        step: u64,
        phase: &'static str,
        bytes: Vec<u8>,
        time: JobTime,
        interrupted: bool,
    },
    Finish {
        index: usize,
        id: String,
        samples: Vec<crate::engine::Sample>,
        snapshots: Vec<SnapshotRecord>,
        step: u64,
        bytes: Vec<u8>,
        time: JobTime,
        /// Wall time of this run of the job, for the report.
        run_wall: f64,
    },
    Fail {
        index: usize,
        id: String,
        error: String,
        time: JobTime,
    },
}

pub use crate::provenance::host_name;

/// Default pool size: the cores available to this process.
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// "rate seed S" or "[variant] rate seed S" ([`crate::sweep::job_label`]).
pub fn job_label(job: &Job) -> String {
    crate::sweep::job_label(&job.variant, &job.rate, job.seed)
}

/// The tasks of `jobs` that still have to run, longest first (by estimated
/// cost; ties in campaign order): a good makespan.
fn tasks_of(
    jobs: &[Job],
    first_index: usize,
    rows: &std::collections::HashMap<String, JobRow>,
    options: &RunOptions,
    report: &mut RunReport,
) -> Vec<Task> {
    let mut tasks = Vec::new();
    for (k, job) in jobs.iter().enumerate() {
        let index = first_index + k;
        let row = rows.get(job.id.as_str());
        let (status, steps) = row.map_or((JobStatus::Pending, 0), |r| (r.status, r.steps));
        match status {
            JobStatus::Done => report.already_done += 1,
            JobStatus::Failed if !options.retry_failed => report.skipped_failed += 1,
            status => tasks.push(Task {
                index,
                job: job.clone(),
                new_attempt: status == JobStatus::Failed || steps == 0,
            }),
        }
    }
    tasks.sort_by(|a, b| {
        b.job
            .cost
            .total_cmp(&a.job.cost)
            .then(a.index.cmp(&b.index))
    });
    tasks
}

/// Run every unfinished job of `campaign` in the database at `db`.
///
/// `stop` is raised by the caller (Ctrl-C, SIGTERM): running jobs checkpoint
/// and stop, queued jobs are not started. `reporter` sees every event. An
/// adaptive rate's rule is replayed from the database first, then evaluated
/// each time one of its jobs ends; the batches it adds are registered and run.
pub fn run_campaign(
    db: &Path,
    campaign: &Campaign,
    options: &RunOptions,
    stop: Arc<AtomicBool>,
    reporter: &mut dyn FnMut(&Event),
) -> Result<RunReport, RunError> {
    let started = std::time::Instant::now();
    let Opened {
        store,
        campaign_id,
        mut jobs,
        caught_up,
        groups,
        rows,
    } = open_campaign(db, campaign, options)?;

    let mut report = RunReport {
        added: caught_up.len(),
        ..Default::default()
    };
    if !caught_up.is_empty() {
        reporter(&Event::JobsAdded {
            jobs: caught_up,
            reason: "adaptive seeds decided by earlier runs".into(),
        });
    }
    let tasks = tasks_of(&jobs, 0, &rows, options, &mut report);
    report.jobs = jobs.len();
    report.started = tasks.len();
    reporter(&campaign_started(&rows, &tasks, &report, options));
    if tasks.is_empty() && !any_group_open(&groups, &store, campaign, &jobs)? {
        reporter(&Event::CampaignFinished);
        return Ok(report);
    }
    // The main thread reads finished jobs' results for the adaptive rules.
    let reader = if groups.is_empty() {
        None
    } else {
        Some(Store::open_read_only(db)?)
    };

    let (threads, feed) = start_threads(db, store, tasks, options, &stop, !groups.is_empty());

    // Reporter: every event until the writer and the workers are gone.
    let mut rules = AdaptiveFeed {
        campaign,
        campaign_id,
        groups,
        reader,
        feed,
    };
    for ev in threads.events.iter() {
        let ended = tally(&ev, &mut report, &jobs, &stop);
        reporter(&ev);
        if stop.load(Ordering::SeqCst) {
            rules.feed = None;
            continue;
        }
        if let Some(index) = ended {
            rules.job_ended(index, &mut jobs, options, &mut report, &stop, reporter);
        }
    }
    threads.dispatcher.join().expect("dispatcher");
    let writer_result = threads.writer.join().expect("writer");
    writer_result.map_err(RunError::Writer)?;
    report.overhead = overhead(started, &threads.counters);
    reporter(&Event::CampaignFinished);
    Ok(report)
}

/// The threads of a run: the writer, the dispatcher of the worker pool, and
/// the events of both for the reporter.
struct Threads {
    writer: std::thread::JoinHandle<Result<(), String>>,
    dispatcher: std::thread::JoinHandle<()>,
    counters: Arc<Counters>,
    events: crossbeam_channel::Receiver<Event>,
}

/// The queue and the writer's channel, for an adaptive rule's new jobs.
type Feed = (
    crossbeam_channel::Sender<Task>,
    crossbeam_channel::Sender<DbMsg>,
);

/// Queue `tasks` and start the writer (which owns `store` from now on) and
/// the workers; with `keep_feed` (adaptive rules), also the senders new jobs
/// go through, which keep the workers and then the writer running while held.
fn start_threads(
    db: &Path,
    store: Store,
    tasks: Vec<Task>,
    options: &RunOptions,
    stop: &Arc<AtomicBool>,
    keep_feed: bool,
) -> (Threads, Option<Feed>) {
    let (queue_tx, queue_rx) = unbounded::<Task>();
    for t in tasks {
        queue_tx.send(t).expect("queue open");
    }
    let (db_tx, db_rx) = bounded::<DbMsg>(4 * options.workers.max(1));
    let (ev_tx, ev_rx) = unbounded::<Event>();
    let feed = keep_feed.then(|| (queue_tx.clone(), db_tx.clone()));
    drop(queue_tx);

    let counters = Arc::new(Counters::default());
    let writer_events = ev_tx.clone();
    let writer_counters = counters.clone();
    let writer = std::thread::Builder::new()
        .name("sweep-writer".into())
        .spawn(move || worker::writer_loop(store, db_rx, writer_events, &writer_counters))
        .expect("spawn writer");

    let dispatcher = spawn_workers(
        db.to_path_buf(),
        options,
        stop.clone(),
        counters.clone(),
        queue_rx,
        db_tx,
        ev_tx,
    );
    let threads = Threads {
        writer,
        dispatcher,
        counters,
        events: ev_rx,
    };
    (threads, feed)
}

/// A campaign's database opened for a run.
struct Opened {
    store: Store,
    campaign_id: i64,
    /// The campaign's jobs, with the batches adaptive rules decided before.
    jobs: Vec<Job>,
    /// Of them, the jobs those batches added.
    caught_up: Vec<Job>,
    groups: Vec<adaptive::Group>,
    rows: std::collections::HashMap<String, JobRow>,
}

/// Register the campaign (and the invocation), take back the jobs an
/// interrupted run left running, and replay the adaptive rules (if on).
fn open_campaign(db: &Path, campaign: &Campaign, options: &RunOptions) -> Result<Opened, RunError> {
    let mut store = Store::open_locked(db)?;
    let campaign_id = store.register(campaign)?;
    if let Some(inv) = &options.invocation {
        store.record_invocation(Some(campaign_id), "run", inv)?;
    }
    store.reset_running()?;
    let mut jobs = campaign.jobs.clone();
    let (caught_up, groups) = if options.adaptive {
        (
            adaptive::catch_up(&mut store, campaign_id, campaign, &mut jobs)?,
            adaptive::groups(campaign),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    let rows: std::collections::HashMap<String, JobRow> = store
        .jobs(campaign_id)?
        .into_iter()
        .map(|r| (r.id.clone(), r))
        .collect();
    Ok(Opened {
        store,
        campaign_id,
        jobs,
        caught_up,
        groups,
        rows,
    })
}

/// The run's first event: what there is, what runs, and the work already done.
fn campaign_started(
    rows: &std::collections::HashMap<String, JobRow>,
    tasks: &[Task],
    report: &RunReport,
    options: &RunOptions,
) -> Event {
    let cost_of = |status: JobStatus| {
        rows.values()
            .filter(|r| (r.status == JobStatus::Done) == (status == JobStatus::Done))
            .map(|r| {
                if r.status == JobStatus::Done {
                    r.cost
                } else {
                    r.cost * r.steps as f64 / r.total_steps.max(1) as f64
                }
            })
            .sum::<f64>()
    };
    Event::CampaignStarted {
        jobs: report.jobs,
        to_run: tasks.len(),
        already_done: report.already_done,
        skipped_failed: report.skipped_failed,
        workers: options.workers,
        done_cost: cost_of(JobStatus::Done),
        partial_cost: cost_of(JobStatus::Pending),
    }
}

/// Whether an adaptive rule may still add jobs (it waits for results, or asks for more).
fn any_group_open(
    groups: &[adaptive::Group],
    store: &Store,
    campaign: &Campaign,
    jobs: &[Job],
) -> Result<bool, StoreError> {
    for g in groups {
        let e = g.evaluate(store, campaign, jobs)?;
        if matches!(
            e.decision,
            adaptive::Decision::Waiting | adaptive::Decision::More(_)
        ) {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Count an event into the report (a database failure raises `stop`); the
/// index of the job it ended, if it ended one.
fn tally(ev: &Event, report: &mut RunReport, jobs: &[Job], stop: &AtomicBool) -> Option<usize> {
    match ev {
        Event::JobFinished { index, .. } => {
            report.finished += 1;
            Some(*index)
        }
        Event::JobFailed { index, error } => {
            report
                .failed
                .push((job_label(&jobs[*index]), error.clone()));
            Some(*index)
        }
        Event::JobInterrupted { .. } => {
            report.interrupted += 1;
            None
        }
        Event::StoreFailed { .. } => {
            stop.store(true, Ordering::SeqCst);
            None
        }
        _ => None,
    }
}

/// The adaptive rules during a run: batches are added as jobs end, while
/// `feed` is held.
struct AdaptiveFeed<'a> {
    campaign: &'a Campaign,
    campaign_id: i64,
    groups: Vec<adaptive::Group>,
    /// Reads finished jobs' results (None without adaptive rules).
    reader: Option<Store>,
    /// The queue and the writer's channel, held while an adaptive rule may
    /// still add jobs; dropping them lets the workers and then the writer finish.
    feed: Option<Feed>,
}

impl AdaptiveFeed<'_> {
    /// After job `index` ended: its group's rule adds what it asks for; the
    /// feed is dropped when no rule can add more. A failure here stops the
    /// run cleanly (running jobs checkpoint).
    fn job_ended(
        &mut self,
        index: usize,
        jobs: &mut Vec<Job>,
        options: &RunOptions,
        report: &mut RunReport,
        stop: &AtomicBool,
        reporter: &mut dyn FnMut(&Event),
    ) {
        let (Some(reader), Some((queue, db))) = (&self.reader, &self.feed) else {
            return;
        };
        let Some(group) = self
            .groups
            .iter()
            .find(|g| g.holds(self.campaign, &jobs[index]))
        else {
            return;
        };
        let open = add_batches(
            group,
            reader,
            self.campaign,
            self.campaign_id,
            jobs,
            options,
            report,
            (queue, db),
            reporter,
        )
        .and_then(|()| {
            any_group_open(&self.groups, reader, self.campaign, jobs).map_err(|e| e.to_string())
        });
        match open {
            Ok(true) => {}
            Ok(false) => self.feed = None,
            Err(message) => {
                stop.store(true, Ordering::SeqCst);
                reporter(&Event::StoreFailed {
                    message: format!("adaptive seeds: {message}"),
                });
                self.feed = None;
            }
        }
    }
}

/// Where the time of a run went, from its counters.
fn overhead(started: std::time::Instant, counters: &Counters) -> Overhead {
    let secs = |c: &std::sync::atomic::AtomicU64| c.load(Ordering::Relaxed) as f64 * 1e-9;
    Overhead {
        wall_seconds: started.elapsed().as_secs_f64(),
        worker_seconds: secs(&counters.worker_ns),
        worker_overhead_seconds: secs(&counters.worker_overhead_ns),
        writer_seconds: secs(&counters.writer_ns),
    }
}

/// The worker pool, driven from a dispatcher thread: `options.workers`
/// workers take tasks from `queue` until it is empty and closed, or `stop`.
fn spawn_workers(
    db_path: PathBuf,
    options: &RunOptions,
    stop: Arc<AtomicBool>,
    counters: Arc<Counters>,
    queue: crossbeam_channel::Receiver<Task>,
    db_tx: crossbeam_channel::Sender<DbMsg>,
    ev_tx: crossbeam_channel::Sender<Event>,
) -> std::thread::JoinHandle<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.workers.max(1))
        .thread_name(|k| format!("sweep-worker-{k}"))
        .build()
        .expect("worker pool");
    let workers = options.workers.max(1);
    let settings = (options.checkpoint_every, options.shared_prefixes);
    std::thread::Builder::new()
        .name("sweep-dispatcher".into())
        .spawn(move || {
            pool.scope(|s| {
                for _ in 0..workers {
                    let queue = queue.clone();
                    let db_tx = db_tx.clone();
                    let ev_tx = ev_tx.clone();
                    let stop = stop.clone();
                    let db_path = db_path.clone();
                    let counters = counters.clone();
                    s.spawn(move |_| {
                        worker::worker_loop(
                            &db_path, queue, db_tx, ev_tx, stop, settings, &counters,
                        )
                    });
                }
            });
        })
        .expect("spawn dispatcher")
}

/// After a job of an adaptive `group` ended: add batches of seeds while its
/// rule asks for more and nothing of them is left to run (jobs another
/// campaign already finished count as ended). New jobs are registered with
/// the writer before they are queued. An error stops the adaptive rule.
#[allow(clippy::too_many_arguments)]
fn add_batches(
    group: &adaptive::Group,
    reader: &Store,
    campaign: &Campaign,
    campaign_id: i64,
    jobs: &mut Vec<Job>,
    options: &RunOptions,
    report: &mut RunReport,
    (queue, db): (
        &crossbeam_channel::Sender<Task>,
        &crossbeam_channel::Sender<DbMsg>,
    ),
    reporter: &mut dyn FnMut(&Event),
) -> Result<(), String> {
    loop {
        let evaluation = group
            .evaluate(reader, campaign, jobs)
            .map_err(|e| e.to_string())?;
        let adaptive::Decision::More(n) = evaluation.decision else {
            return Ok(());
        };
        let more = group
            .jobs(campaign, evaluation.seeds + 1, n)
            .map_err(|e| e.to_string())?;
        let known = known_rows(reader, &more).map_err(|e| e.to_string())?;
        let first = jobs.len();
        jobs.extend(more.iter().cloned());
        report.jobs = jobs.len();
        report.added += more.len();
        // Registered before any worker can take them: the writer reads
        // its channel in order, and a worker's Start comes after.
        let _ = db.send(DbMsg::AddJobs {
            campaign_id,
            jobs: more.clone(),
        });
        let added = tasks_of(&more, first, &known, options, report);
        report.started += added.len();
        reporter(&Event::JobsAdded {
            jobs: more,
            reason: group.describe(campaign, &evaluation),
        });
        let queued = !added.is_empty();
        for t in added {
            let _ = queue.send(t);
        }
        if queued {
            return Ok(());
        }
    }
}

/// The rows of those of `jobs` the database already knows (another campaign
/// may have run them), for `tasks_of`.
fn known_rows(
    reader: &Store,
    jobs: &[Job],
) -> Result<std::collections::HashMap<String, JobRow>, StoreError> {
    let mut known = std::collections::HashMap::new();
    for j in jobs {
        if let Some(status) = reader.job_status(&j.id)? {
            known.insert(
                j.id.clone(),
                JobRow {
                    id: j.id.clone(),
                    variant: j.variant.clone(),
                    rate: j.rate.clone(),
                    seed: j.seed,
                    status,
                    attempts: 0,
                    error: None,
                    steps: 1,
                    total_steps: j.total_steps,
                    cost: j.cost,
                    wall_seconds: 0.0,
                    cpu_seconds: 0.0,
                    particles: j.params.particles,
                    integrity: None,
                },
            );
        }
    }
    Ok(known)
}
