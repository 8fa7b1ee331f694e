//! `sweep plan`, `sweep run` and `sweep status`: campaigns from sweep specs.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context};
use clap::Args;

use crate::engine::PhasePlan;
use crate::runner::report::{human_duration, Reporter};
use crate::runner::{self, calibrate, RunOptions};
use crate::store::Store;
use crate::sweep::Campaign;

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The sweep spec (JSON), e.g. sweeps/paper.json.
    pub spec: PathBuf,
    /// Worker threads the estimate assumes (default: available cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Skip the calibration run (no wall-time estimate).
    #[arg(long)]
    pub no_calibrate: bool,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The sweep spec (JSON), e.g. sweeps/paper.json.
    pub spec: PathBuf,
    /// Database (default: results/<spec file stem>.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Worker threads (default: available cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Seconds of wall time between checkpoints of a running job.
    #[arg(long, default_value_t = 60.0)]
    pub checkpoint_every: f64,
    /// Run the failed jobs again.
    #[arg(long)]
    pub retry_failed: bool,
}

#[derive(Debug, Args)]
pub struct StatusArgs {
    /// Database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
}

/// `results/<stem>.sqlite` for a spec file.
pub fn default_db(spec: &Path) -> PathBuf {
    let stem = spec
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "campaign".into());
    PathBuf::from("results").join(format!("{stem}.sqlite"))
}

/// The database given, or the most recently modified `results/*.sqlite`.
pub fn resolve_db(db: &Option<PathBuf>) -> anyhow::Result<PathBuf> {
    if let Some(db) = db {
        return Ok(db.clone());
    }
    let mut newest: Option<(std::time::SystemTime, PathBuf)> = None;
    if let Ok(dir) = std::fs::read_dir("results") {
        for entry in dir.flatten() {
            let p = entry.path();
            if p.extension().is_some_and(|e| e == "sqlite") {
                let t = entry
                    .metadata()
                    .and_then(|m| m.modified())
                    .unwrap_or(std::time::UNIX_EPOCH);
                if newest.as_ref().is_none_or(|(n, _)| t > *n) {
                    newest = Some((t, p));
                }
            }
        }
    }
    newest
        .map(|(_, p)| p)
        .context("no database: give --db PATH (none found in results/)")
}

fn workers(jobs: Option<usize>) -> anyhow::Result<usize> {
    match jobs {
        Some(0) => bail!("--jobs: must be at least 1, got 0"),
        Some(n) => Ok(n),
        None => Ok(runner::default_workers()),
    }
}

pub fn plan(args: &PlanArgs) -> anyhow::Result<()> {
    let campaign = Campaign::load(&args.spec)?;
    let workers = workers(args.jobs)?;
    let spec = &campaign.spec;
    println!(
        "campaign {} ({}): {} jobs, N = {}",
        spec.name,
        args.spec.display(),
        campaign.jobs.len(),
        spec.particles
    );
    if !spec.description.is_empty() {
        println!("{}", spec.description);
    }
    let calibration = if args.no_calibrate {
        None
    } else {
        let first = &campaign.jobs[0].params;
        Some(calibrate::calibrate(first).map_err(|e| anyhow::anyhow!("calibration: {e}"))?)
    };
    println!(
        "{:<8} {:>10} {:>11} {:>6} {:>13} {:>15} {:>11}",
        "rate", "ε/step", "v (1/s)", "seeds", "steps/job", "particle-steps", "wall/job"
    );
    let mut job_seconds = Vec::new();
    for rate in &spec.rates {
        let jobs: Vec<_> = campaign
            .jobs
            .iter()
            .filter(|j| j.rate == rate.name)
            .collect();
        let first = jobs[0];
        let plan = PhasePlan::of(&first.params)?;
        let dt_s = first.params.protocol.dt_factor
            * crate::engine::units::Units::of(&first.params.model.material).time_s;
        let cost: f64 = jobs.iter().map(|j| j.cost).sum();
        let wall = calibration.map(|c| c.job_seconds(&first.params, &plan));
        if let Some(w) = wall {
            job_seconds.extend(std::iter::repeat_n(w, jobs.len()));
        }
        println!(
            "{:<8} {:>10.3e} {:>11.3e} {:>6} {:>13} {:>15.4e} {:>11}",
            rate.name,
            first.params.strain_per_step,
            2.0 * first.params.strain_per_step / dt_s,
            jobs.len(),
            first.total_steps,
            cost,
            wall.map_or("-".into(), human_duration)
        );
    }
    println!(
        "total: {} jobs, {:.4e} particle-steps",
        campaign.jobs.len(),
        campaign.cost()
    );
    if let Some(c) = calibration {
        let total: f64 = job_seconds.iter().sum();
        let longest = job_seconds.iter().cloned().fold(0.0, f64::max);
        let makespan = (total / workers as f64).max(longest);
        println!(
            "calibration on this machine: {:.1} ns per particle-step at density {}, {:.1} at {}",
            c.low_density_ns,
            spec.protocol.initial_density,
            c.high_density_ns,
            spec.protocol.target_density
        );
        println!(
            "estimated wall time on {workers} worker(s): {} (longest job {})",
            human_duration(makespan),
            human_duration(longest)
        );
    }
    Ok(())
}

pub fn run(args: &RunArgs) -> anyhow::Result<std::process::ExitCode> {
    let campaign = Campaign::load(&args.spec)?;
    let db = args.db.clone().unwrap_or_else(|| default_db(&args.spec));
    if !(args.checkpoint_every > 0.0 && args.checkpoint_every.is_finite()) {
        bail!(
            "--checkpoint-every: must be a positive number of seconds, got {}",
            args.checkpoint_every
        );
    }
    let options = RunOptions {
        workers: workers(args.jobs)?,
        checkpoint_every: Duration::from_secs_f64(args.checkpoint_every),
        retry_failed: args.retry_failed,
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // First Ctrl-C or SIGTERM: checkpoint and stop; the second: exit at once.
        ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                eprintln!(
                    "\nsecond interrupt: exiting now (work since the last checkpoints is lost)"
                );
                std::process::exit(130);
            }
            eprintln!("\ninterrupt: checkpointing running jobs (Ctrl-C again to exit at once)");
        })
        .context("cannot install the interrupt handler")?;
    }
    let mut reporter = Reporter::new(&campaign, std::io::stderr().is_terminal());
    let report = runner::run_campaign(&db, &campaign, &options, stop.clone(), &mut |ev| {
        reporter.handle(ev)
    })?;
    let command = format!(
        "sweep run {}{}",
        args.spec.display(),
        args.db
            .as_ref()
            .map(|d| format!(" --db {}", d.display()))
            .unwrap_or_default()
    );
    eprintln!(
        "{}: {} finished, {} failed, {} interrupted in this run; {} of {} jobs were already done ({})",
        campaign.spec.name,
        report.finished,
        report.failed.len(),
        report.interrupted,
        report.already_done,
        report.jobs,
        db.display()
    );
    let o = &report.overhead;
    if o.worker_seconds > 0.0 {
        eprintln!(
            "time: {} wall; workers {} in jobs, of which {:.2}% checkpoints and events; writer {:.2}% of wall in SQLite",
            human_duration(o.wall_seconds),
            human_duration(o.worker_seconds),
            100.0 * o.worker_overhead_seconds / o.worker_seconds,
            100.0 * o.writer_seconds / o.wall_seconds.max(1e-9)
        );
    }
    if stop.load(Ordering::SeqCst) {
        eprintln!("stopped: run `{command}` again to resume");
        return Ok(std::process::ExitCode::from(130));
    }
    if !report.failed.is_empty() || report.skipped_failed > 0 {
        for (rate, seed, error) in &report.failed {
            eprintln!("  failed: {rate} seed {seed}: {error}");
        }
        eprintln!(
            "{} job(s) failed: `sweep status --db {}` lists them, `{command} --retry-failed` runs them again",
            report.failed.len() + report.skipped_failed,
            db.display()
        );
        return Ok(std::process::ExitCode::FAILURE);
    }
    Ok(std::process::ExitCode::SUCCESS)
}

pub fn status(args: &StatusArgs) -> anyhow::Result<()> {
    let db = resolve_db(&args.db)?;
    let store = Store::open_read_only(&db)?;
    let campaigns: Vec<(i64, String, String)> = {
        let mut st = store
            .connection()
            .prepare("SELECT id, name, spec_path FROM campaigns ORDER BY id")?;
        let rows = st.query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))?;
        rows.collect::<Result<_, _>>()?
    };
    if campaigns.is_empty() {
        println!("{}: no campaign yet", db.display());
        return Ok(());
    }
    let cores = runner::default_workers() as f64;
    for (id, name, spec_path) in campaigns {
        let progress = store.progress(id)?;
        let jobs: u64 = progress.iter().map(|p| p.jobs).sum();
        println!(
            "campaign {name} ({spec_path}), {jobs} jobs, {}",
            db.display()
        );
        println!(
            "{:<8} {:>6} {:>6} {:>8} {:>8} {:>7} {:>10}",
            "rate", "jobs", "done", "running", "pending", "failed", "work done"
        );
        let (mut cost, mut cost_done) = (0.0, 0.0);
        for p in &progress {
            println!(
                "{:<8} {:>6} {:>6} {:>8} {:>8} {:>7} {:>9.1}%",
                p.rate,
                p.jobs,
                p.done,
                p.running,
                p.pending,
                p.failed,
                100.0 * p.cost_done / p.cost.max(1.0)
            );
            cost += p.cost;
            cost_done += p.cost_done;
        }
        let wall: f64 = progress.iter().map(|p| p.wall_seconds).sum();
        let eta = if cost_done > 0.0 && wall > 0.0 {
            human_duration((cost - cost_done) * wall / cost_done / cores)
        } else {
            "unknown (nothing measured yet)".into()
        };
        println!(
            "work done {:.1}% ({:.3e} of {:.3e} particle-steps), {} of computing so far, ETA {} on {} cores",
            100.0 * cost_done / cost.max(1.0),
            cost_done,
            cost,
            human_duration(wall),
            eta,
            cores
        );
        let failures: Vec<_> = store
            .jobs(id)?
            .into_iter()
            .filter(|j| j.status == "failed")
            .collect();
        if !failures.is_empty() {
            println!("failures:");
            for j in failures {
                println!(
                    "  {} seed {} (job {}, {} attempt(s)): {}",
                    j.rate,
                    j.seed,
                    &j.id[..12],
                    j.attempts,
                    j.error.unwrap_or_default()
                );
            }
        }
    }
    Ok(())
}
