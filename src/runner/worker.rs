//! The worker loop (one job at a time, checkpointing as it goes) and the
//! writer loop (the only owner of the read-write SQLite connection).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};

use super::{host_name, Counters, DbMsg, Event, Task};
use crate::engine::sim::SnapshotCursor;
use crate::engine::Sample;
use crate::engine::{EngineError, Simulation};
use crate::store::prefixes::{PrefixRecord, StoredPrefix};
use crate::store::snapshots::{SnapshotMeta, SnapshotRecord};
use crate::store::{JobProgress, JobTime, Store, Verdict};
use crate::sweep::Job;

/// CPU time of the calling thread, in seconds (0 where the OS does not say).
pub(crate) fn thread_cpu_seconds() -> f64 {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec through a valid pointer.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        if rc == 0 {
            return ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9;
        }
    }
    0.0
}

/// Wall and thread CPU time since the last call to `take` (or since `start`).
struct Stopwatch {
    wall: Instant,
    cpu: f64,
}

impl Stopwatch {
    fn start() -> Self {
        Stopwatch {
            wall: Instant::now(),
            cpu: thread_cpu_seconds(),
        }
    }

    fn take(&mut self) -> JobTime {
        let now = Stopwatch::start();
        let time = JobTime {
            wall_seconds: now.wall.duration_since(self.wall).as_secs_f64(),
            cpu_seconds: (now.cpu - self.cpu).max(0.0),
        };
        *self = now;
        time
    }
}

pub(crate) fn worker_loop(
    db: &Path,
    queue: Receiver<Task>,
    db_tx: Sender<DbMsg>,
    ev_tx: Sender<Event>,
    stop: Arc<AtomicBool>,
    (every, shared_prefixes): (Duration, bool),
    counters: &Counters,
) {
    let reader = match Store::open_read_only(db) {
        Ok(r) => r,
        Err(e) => {
            let _ = ev_tx.send(Event::StoreFailed {
                message: e.to_string(),
            });
            return;
        }
    };
    while !stop.load(Ordering::SeqCst) {
        let Ok(task) = queue.recv() else { break };
        let index = task.index;
        let id = task.job.id.clone();
        let started = Instant::now();
        let mut clock = Stopwatch::start();
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            run_job(
                &reader,
                &task,
                &db_tx,
                &ev_tx,
                &stop,
                (every, shared_prefixes),
                counters,
                &mut clock,
            )
        }));
        Counters::add(&counters.worker_ns, started);
        let error = match outcome {
            Ok(Ok(())) => None,
            Ok(Err(e)) => Some(e),
            Err(panic) => Some(format!("panic: {}", crate::panic_message(&*panic))),
        };
        if let Some(error) = error {
            let _ = db_tx.send(DbMsg::Fail {
                index,
                id,
                error,
                time: clock.take(),
            });
        }
    }
}

/// Run one job to its end, or until a stop request; Err is the job's failure.
/// `clock` is taken at every commit, so what it holds on return (or on a
/// failure) is the time not yet committed.
#[allow(clippy::too_many_arguments)]
fn run_job(
    reader: &Store,
    task: &Task,
    db_tx: &Sender<DbMsg>,
    ev_tx: &Sender<Event>,
    stop: &AtomicBool,
    (every, shared_prefixes): (Duration, bool),
    counters: &Counters,
    clock: &mut Stopwatch,
) -> Result<(), String> {
    let job = &task.job;
    let job_started = Instant::now();
    // What computing a shared prefix costs counts from here: the structure too.
    let since_start = Stopwatch::start();
    let (mut sim, resumed_at, mut samples) = begin(reader, task, db_tx, ev_tx, shared_prefixes)?;
    let chunk = sim.chunk_steps(50);
    let total = sim.plan().total_steps();
    // The prefix this job computes itself, to share: its samples so far (a
    // job that resumed from its own checkpoint or started from a stored
    // prefix shares nothing).
    let mut sharing = (shared_prefixes
        && resumed_at.is_none()
        && sim.params().prefix().is_some()
        && !sim.at_prefix_end())
    .then(|| Sharing {
        samples: Vec::new(),
        started: since_start,
    });
    // Snapshot points at or before the checkpoint resumed from were committed
    // with it.
    let mut points = SnapshotCursor::new(sim.snapshot_points(&job.snapshots), resumed_at);
    let mut snapshots = Vec::new();
    take_due_snapshots(&sim, &mut points, &mut snapshots);
    let mut last_checkpoint = Instant::now();
    loop {
        if stop.load(Ordering::SeqCst) {
            let t = Instant::now();
            let step = sim.state().step;
            let _ = db_tx.send(DbMsg::Checkpoint {
                index: task.index,
                id: job.id.clone(),
                samples: std::mem::take(&mut samples),
                snapshots: std::mem::take(&mut snapshots),
                step,
                phase: sim.phase().name(),
                bytes: sim.checkpoint(),
                time: clock.take(),
                interrupted: true,
            });
            Counters::add(&counters.worker_overhead_ns, t);
            return Ok(());
        }
        // Stop at the next snapshot point (the chunking never changes the
        // trajectory).
        let to_point = points.steps_to_next(sim.state().step);
        let t0 = Instant::now();
        let before = samples.len();
        let status = sim
            .run(chunk.min(to_point), &mut samples)
            .map_err(|e: EngineError| e.to_string())?;
        let dt = t0.elapsed().as_secs_f64();
        let t = Instant::now();
        if let Some(share) = sharing.take() {
            sharing = share.after_run(&sim, &samples[before..], db_tx);
        }
        take_due_snapshots(&sim, &mut points, &mut snapshots);
        let obs = sim.last_observables();
        let _ = ev_tx.send(Event::JobProgress {
            index: task.index,
            step: sim.state().step,
            total_steps: total,
            phase: sim.phase().name(),
            density: obs.density,
            pressure_mpa: sim.units().stress_to_mpa(obs.pressure()),
            steps_per_second: status.steps as f64 / dt.max(1e-9),
        });
        if sim.is_done() {
            let _ = db_tx.send(DbMsg::Finish {
                index: task.index,
                id: job.id.clone(),
                samples: std::mem::take(&mut samples),
                snapshots: std::mem::take(&mut snapshots),
                step: sim.state().step,
                bytes: sim.checkpoint(),
                time: clock.take(),
                run_wall: job_started.elapsed().as_secs_f64(),
            });
            Counters::add(&counters.worker_overhead_ns, t);
            return Ok(());
        }
        if status.phase_ended || last_checkpoint.elapsed() >= every {
            let _ = db_tx.send(DbMsg::Checkpoint {
                index: task.index,
                id: job.id.clone(),
                samples: std::mem::take(&mut samples),
                snapshots: std::mem::take(&mut snapshots),
                step: sim.state().step,
                phase: sim.phase().name(),
                bytes: sim.checkpoint(),
                time: clock.take(),
                interrupted: false,
            });
            last_checkpoint = Instant::now();
        }
        Counters::add(&counters.worker_overhead_ns, t);
    }
}

/// A job computing its shared prefix itself: the samples so far, and when it started.
struct Sharing {
    samples: Vec<Sample>,
    started: Stopwatch,
}

impl Sharing {
    /// After a run that added `new` samples: at the end of the prefix, hand
    /// it to the writer (None); before it, keep gathering.
    fn after_run(
        mut self,
        sim: &Simulation,
        new: &[Sample],
        db_tx: &Sender<DbMsg>,
    ) -> Option<Self> {
        self.samples.extend_from_slice(new);
        let (Some(state), Some(prefix)) = (sim.prefix_checkpoint(), sim.params().prefix()) else {
            return Some(self);
        };
        let _ = db_tx.send(DbMsg::Prefix(PrefixRecord {
            id: prefix.id.clone(),
            step: sim.state().step,
            particles: sim.state().x.len(),
            state,
            samples: self.samples,
            source_job: sim.params().job_id().to_string(),
            time: self.started.take(),
        }));
        None
    }
}

/// Start the job (see [`start`]) and tell the writer and the reporters how:
/// the simulation, the step it resumed at, the samples it holds unstored.
fn begin(
    reader: &Store,
    task: &Task,
    db_tx: &Sender<DbMsg>,
    ev_tx: &Sender<Event>,
    shared_prefixes: bool,
) -> Result<(Simulation, Option<u64>, Vec<Sample>), String> {
    let Start {
        sim,
        resumed_at,
        prefix,
        samples,
        warning,
        discard,
    } = start(reader, task, shared_prefixes)?;
    if let Some(why) = discard {
        let _ = db_tx.send(DbMsg::Discard {
            id: task.job.id.clone(),
            why,
        });
    }
    let _ = db_tx.send(DbMsg::Start {
        id: task.job.id.clone(),
        new_attempt: task.new_attempt,
        prefix: match (resumed_at, &prefix) {
            (Some(_), None) => None,
            (_, p) => Some(p.clone()),
        },
    });
    let _ = ev_tx.send(Event::JobStarted {
        index: task.index,
        resumed_at,
        from_prefix: prefix.is_some(),
        warning,
    });
    Ok((sim, resumed_at, samples))
}

/// How a job begins: the simulation, where it stands, and the samples it
/// holds but has not stored (a shared prefix's).
struct Start {
    sim: Simulation,
    /// The step of its own checkpoint, or of the shared prefix.
    resumed_at: Option<u64>,
    /// The shared prefix it starts from.
    prefix: Option<String>,
    samples: Vec<Sample>,
    /// What the reporters should hear of the start (a stored state that was
    /// not used, or not verified).
    warning: Option<String>,
    /// Why the job's stored progress must go first (its checkpoint did not verify).
    discard: Option<String>,
}

/// Restore the job from its last checkpoint; else, when `shared_prefixes`,
/// from the stored end of its seed's prefix, if one verifies and the job
/// records no snapshot inside it; else a fresh start.
fn start(reader: &Store, task: &Task, shared_prefixes: bool) -> Result<Start, String> {
    let job = &task.job;
    let mut discard = None;
    if let Some(c) = reader.checkpoint(&job.id).map_err(|e| e.to_string())? {
        if c.verdict == Verdict::Damaged {
            // Never resumed from: the job starts again (from its prefix if
            // one verifies), its stored samples discarded with the state.
            discard = Some(format!(
                "its checkpoint at step {} did not match its checksum: its stored samples were discarded and it restarted",
                c.step
            ));
        } else {
            return Ok(Start {
                sim: Simulation::restore(&job.params, &c.bytes).map_err(|e| e.to_string())?,
                resumed_at: Some(c.step),
                prefix: None,
                samples: Vec::new(),
                warning: (c.verdict == Verdict::Unverified).then(|| {
                    format!("its checkpoint at step {} has no checksum (it was stored before sweep kept them): resumed unverified", c.step)
                }),
                discard: None,
            });
        }
    }
    let mut start = start_afresh(reader, job, shared_prefixes)?;
    if let Some(why) = discard {
        start.warning = Some(match start.warning {
            Some(w) => format!("{why}; {w}"),
            None => why.clone(),
        });
        start.discard = Some(why);
    }
    Ok(start)
}

/// A job's start without a checkpoint of its own: from its seed's stored
/// prefix when `shared_prefixes`, one verifies and the job records no
/// snapshot inside it; else fresh.
fn start_afresh(reader: &Store, job: &Job, shared_prefixes: bool) -> Result<Start, String> {
    let fresh = |warning| {
        Ok(Start {
            sim: Simulation::new(&job.params).map_err(|e| e.to_string())?,
            resumed_at: None,
            prefix: None,
            samples: Vec::new(),
            warning,
            discard: None,
        })
    };
    let Some(prefix) = job.params.prefix().filter(|_| shared_prefixes) else {
        return fresh(None);
    };
    let PrefixRecord {
        step,
        state,
        samples,
        ..
    } = match reader.prefix(&prefix.id).map_err(|e| e.to_string())? {
        StoredPrefix::Missing => return fresh(None),
        StoredPrefix::Damaged(why) => {
            return fresh(Some(format!("{why}; the job computes its own prefix")))
        }
        StoredPrefix::Verified(record) => record,
    };
    let sim = match Simulation::restore_prefix(&job.params, &state) {
        Ok(sim) if sim.state().step == step => sim,
        Ok(_) => {
            return fresh(Some(format!(
                "prefix {}: its step is not its state's; the job computes its own prefix",
                prefix.id
            )))
        }
        Err(e) => {
            return fresh(Some(format!(
                "prefix {}: {e}; the job computes its own prefix",
                prefix.id
            )))
        }
    };
    // A snapshot inside the prefix is only taken by running it.
    if sim
        .snapshot_points(&job.snapshots)
        .iter()
        .any(|p| p.step <= step)
    {
        return fresh(None);
    }
    Ok(Start {
        sim,
        resumed_at: Some(step),
        prefix: Some(prefix.id.clone()),
        samples,
        warning: None,
        discard: None,
    })
}

/// Take the snapshots due at the simulation's current step.
fn take_due_snapshots(
    sim: &Simulation,
    points: &mut SnapshotCursor,
    out: &mut Vec<SnapshotRecord>,
) {
    for p in points.take_due(sim.state().step) {
        out.push(snapshot_record(sim, &p.label));
    }
}

/// The simulation's current state as a snapshot to store.
fn snapshot_record(sim: &Simulation, label: &str) -> SnapshotRecord {
    let step = sim.state().step;
    SnapshotRecord {
        meta: SnapshotMeta {
            step,
            phase: sim.phase().name().into(),
            label: label.to_string(),
            density: sim.density(),
            time_ns: step as f64 * sim.dt() * sim.units().time_ns(),
            particles: sim.state().x.len(),
        },
        state: sim.checkpoint(),
    }
}

/// Commit every message in order; report each after it is durable in the
/// database. Stops at the first database error (reported as StoreFailed).
pub(crate) fn writer_loop(
    mut store: Store,
    rx: Receiver<DbMsg>,
    ev_tx: Sender<Event>,
    counters: &Counters,
) -> Result<(), String> {
    let host = host_name();
    for msg in rx.iter() {
        let t = Instant::now();
        let (result, event) = match msg {
            DbMsg::Start {
                id,
                new_attempt,
                prefix,
            } => (
                store
                    .mark_running(&id, &host, new_attempt)
                    .and_then(|()| match prefix {
                        Some(p) => store.set_job_prefix(&id, p.as_deref()),
                        None => Ok(()),
                    }),
                None,
            ),
            DbMsg::Prefix(prefix) => (store.insert_prefix(&prefix).map(|_| ()), None),
            DbMsg::Discard { id, why } => (store.discard_progress(&id, &why), None),
            DbMsg::AddJobs { campaign_id, jobs } => (store.add_jobs(campaign_id, &jobs), None),
            DbMsg::Checkpoint {
                index,
                id,
                samples,
                snapshots,
                step,
                phase,
                bytes,
                time,
                interrupted,
            } => {
                let progress = JobProgress {
                    samples: &samples,
                    snapshots: &snapshots,
                    step,
                    state: &bytes,
                };
                let r = store
                    .commit_checkpoint(&id, progress, phase, time)
                    .and_then(|()| {
                        if interrupted {
                            store.mark_pending(&id)
                        } else {
                            Ok(())
                        }
                    });
                let ev = if interrupted {
                    Event::JobInterrupted { index, step }
                } else {
                    Event::JobCheckpointed { index, step }
                };
                (r, Some(ev))
            }
            DbMsg::Finish {
                index,
                id,
                samples,
                snapshots,
                step,
                bytes,
                time,
                run_wall,
            } => (
                store.finish_job(
                    &id,
                    JobProgress {
                        samples: &samples,
                        snapshots: &snapshots,
                        step,
                        state: &bytes,
                    },
                    time,
                ),
                Some(Event::JobFinished {
                    index,
                    wall_seconds: run_wall,
                    steps: step,
                }),
            ),
            DbMsg::Fail {
                index,
                id,
                error,
                time,
            } => (
                store.fail_job(&id, &error, time),
                Some(Event::JobFailed { index, error }),
            ),
        };
        Counters::add(&counters.writer_ns, t);
        if let Err(e) = result {
            let message = e.to_string();
            let _ = ev_tx.send(Event::StoreFailed {
                message: message.clone(),
            });
            return Err(message);
        }
        if let Some(ev) = event {
            let _ = ev_tx.send(ev);
        }
    }
    Ok(())
}
