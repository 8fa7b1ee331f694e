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
use crate::engine::{EngineError, Simulation};
use crate::store::snapshots::{SnapshotMeta, SnapshotRecord};
use crate::store::{JobProgress, JobTime, Store};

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
    every: Duration,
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
                &reader, &task, &db_tx, &ev_tx, &stop, every, counters, &mut clock,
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
    every: Duration,
    counters: &Counters,
    clock: &mut Stopwatch,
) -> Result<(), String> {
    let job = &task.job;
    let job_started = Instant::now();
    let checkpoint = reader.checkpoint(&job.id).map_err(|e| e.to_string())?;
    let (mut sim, resumed_at) = match checkpoint {
        Some((step, bytes)) => (
            Simulation::restore(&job.params, &bytes).map_err(|e| e.to_string())?,
            Some(step),
        ),
        None => (
            Simulation::new(&job.params).map_err(|e| e.to_string())?,
            None,
        ),
    };
    let _ = db_tx.send(DbMsg::Start {
        id: job.id.clone(),
        new_attempt: task.new_attempt,
    });
    let _ = ev_tx.send(Event::JobStarted {
        index: task.index,
        resumed_at,
    });
    let chunk = sim.chunk_steps(50);
    let total = sim.plan().total_steps();
    let mut samples = Vec::new();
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
        let status = sim
            .run(chunk.min(to_point), &mut samples)
            .map_err(|e: EngineError| e.to_string())?;
        let dt = t0.elapsed().as_secs_f64();
        let t = Instant::now();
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
            DbMsg::Start { id, new_attempt } => (store.mark_running(&id, &host, new_attempt), None),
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
