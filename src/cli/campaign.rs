//! `sweep plan`, `sweep run` and `sweep status`: campaigns from sweep specs.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Duration;

use anyhow::{bail, Context};
use clap::Args;

use super::{default_db, resolve_db, workers};
use crate::engine::PhasePlan;
use crate::runner::report::{human_duration, Reporter};
use crate::runner::{self, adaptive, calibrate, estimate, RunOptions};
use crate::store::{CampaignRow, JobStatus, RateProgress, Store};
use crate::sweep::{AdaptiveSeeds, Campaign, RateSpec, SeedSelection, Variant};

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The sweep spec (JSON), e.g. sweeps/paper.json.
    pub spec: PathBuf,
    /// Worker threads the estimate assumes (default: available cores).
    #[arg(long, visible_alias = "workers", allow_hyphen_values = true, value_parser = super::whole_number)]
    pub jobs: Option<usize>,
    /// Also give the makespan as a Slurm array (`sweep submit --slurm`).
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: array tasks.
    #[arg(long, default_value_t = 4, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub tasks: usize,
    /// With --slurm: CPUs (worker threads) per array task.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub cpus_per_task: usize,
    /// Skip the calibration run (no wall-time estimate).
    #[arg(long)]
    pub no_calibrate: bool,
    /// Also show what remains to run against this database (jobs done there,
    /// by this campaign or another that shares them, are not counted).
    #[arg(long)]
    pub db: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The sweep spec (JSON), e.g. sweeps/paper.json.
    pub spec: PathBuf,
    /// Database (default: results/<spec file stem>.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Worker threads (default: available cores).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub jobs: Option<usize>,
    /// Seconds of wall time between checkpoints of a running job.
    #[arg(long, default_value_t = 60.0, allow_hyphen_values = true)]
    pub checkpoint_every: f64,
    /// Run the failed jobs again.
    #[arg(long)]
    pub retry_failed: bool,
    /// Compute every job's structure and preliminary relaxation itself, rather
    /// than starting it from its seed's shared prefix (the same bits; for
    /// checking that, and for measuring what sharing saves).
    #[arg(long)]
    pub no_shared_prefixes: bool,
}

#[derive(Debug, Args)]
pub struct StatusArgs {
    /// Database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
}

/// Print a spec's warnings to stderr.
fn warn(campaign: &Campaign) {
    for w in &campaign.warnings {
        errln!("warning: {}: {w}", campaign.file.display());
    }
}

/// What of `campaign` remains to run against the database `db`: per
/// variant and rate, the jobs not done and their particle-steps (less what
/// their checkpoints hold), and the wall time left (`job_seconds`: the
/// calibrated estimate of each job, in campaign order, empty without one).
fn remaining(
    campaign: &Campaign,
    db: &std::path::Path,
    job_seconds: &[f64],
    workers: usize,
) -> anyhow::Result<()> {
    let store = Store::open_read_only(db)?;
    let progress = store.job_progress(campaign.jobs.iter().map(|j| j.id.as_str()))?;
    outln!("left to run against {}:", db.display());
    let mut left_seconds = Vec::new();
    let (mut jobs_left, mut cost_left) = (0usize, 0.0);
    let mut rows: Vec<(String, String, usize, usize, f64)> = Vec::new();
    for (k, job) in campaign.jobs.iter().enumerate() {
        let fraction_left = match progress.get(&job.id) {
            Some((JobStatus::Done, _)) => 0.0,
            Some((_, steps)) => 1.0 - *steps as f64 / job.total_steps.max(1) as f64,
            None => 1.0,
        };
        let at = match rows
            .iter()
            .position(|r| r.0 == job.variant && r.1 == job.rate)
        {
            Some(at) => at,
            None => {
                rows.push((job.variant.clone(), job.rate.clone(), 0, 0, 0.0));
                rows.len() - 1
            }
        };
        rows[at].3 += 1;
        if fraction_left > 0.0 {
            rows[at].2 += 1;
            rows[at].4 += job.cost * fraction_left;
            jobs_left += 1;
            cost_left += job.cost * fraction_left;
            if let Some(s) = job_seconds.get(k) {
                left_seconds.push(s * fraction_left);
            }
        }
    }
    for (variant, rate, left, all, cost) in &rows {
        let head = if variant.is_empty() {
            rate.clone()
        } else {
            format!("{variant} {rate}")
        };
        outln!("  {head}: {left} of {all} jobs, {cost:.4e} particle-steps");
    }
    let wall = if left_seconds.is_empty() {
        String::new()
    } else {
        format!(
            ", about {} on {workers} worker(s)",
            human_duration(estimate::makespan(&left_seconds, workers))
        )
    };
    outln!(
        "remaining: {jobs_left} of {} jobs, {cost_left:.4e} particle-steps{wall}",
        campaign.jobs.len()
    );
    Ok(())
}

pub fn plan(args: &PlanArgs) -> anyhow::Result<()> {
    let campaign = Campaign::load(&args.spec)?;
    warn(&campaign);
    let workers = workers(args.jobs)?;
    print_plan_header(args, &campaign)?;
    let mut calibrations = Calibrations {
        enabled: !args.no_calibrate,
        scenes: Vec::new(),
    };
    let table = print_rate_table(&campaign, &mut calibrations)?;
    print_plan_total(&campaign, &table.adaptive_rates)?;
    if let Some(db) = &args.db {
        remaining(&campaign, db, &table.job_seconds, workers)?;
    }
    if args.slurm && (args.tasks == 0 || args.cpus_per_task == 0) {
        bail!("--tasks and --cpus-per-task: must be at least 1");
    }
    print_calibrations(&campaign, &calibrations)?;
    print_makespans(args, &campaign, &calibrations, &table, workers)?;
    Ok(())
}

fn print_plan_header(args: &PlanArgs, campaign: &Campaign) -> anyhow::Result<()> {
    let spec = &campaign.spec;
    let variants = campaign.variants.len();
    outln!(
        "campaign {} ({}): {} jobs{}, N = {}",
        spec.name,
        args.spec.display(),
        campaign.jobs.len(),
        if variants > 1 {
            format!(" in {variants} variants")
        } else {
            String::new()
        },
        spec.particles
    );
    if !spec.description.is_empty() {
        outln!("{}", spec.description);
    }
    Ok(())
}

/// One calibration per distinct speed-relevant scene (laws, N, skin), with
/// the variants that share it.
struct Calibrations {
    /// Off with --no-calibrate: no calibration, no wall-time estimate.
    enabled: bool,
    /// (the scene as JSON, its variants, its calibration), in first-use order.
    scenes: Vec<(String, Vec<String>, calibrate::Calibration)>,
}

impl Calibrations {
    /// The calibration of the scene of `params` (run on first use), noting
    /// that `variant` shares it; None when calibration is off.
    fn of(
        &mut self,
        params: &crate::engine::JobParams,
        variant: &str,
    ) -> anyhow::Result<Option<calibrate::Calibration>> {
        if !self.enabled {
            return Ok(None);
        }
        let key =
            serde_json::to_string(&(&params.model.laws, params.particles, params.protocol.skin_d))?;
        if let Some((_, variants, c)) = self.scenes.iter_mut().find(|(k, _, _)| *k == key) {
            if !variants.iter().any(|v| v == variant) {
                variants.push(variant.to_string());
            }
            return Ok(Some(*c));
        }
        let c = calibrate::calibrate(params).map_err(|e| anyhow::anyhow!("calibration: {e}"))?;
        self.scenes.push((key, vec![variant.to_string()], c));
        Ok(Some(c))
    }
}

/// What the rate table gathers for the totals and the makespan.
#[derive(Default)]
struct PlanTable {
    /// The calibrated estimate of each job, in campaign order (empty without one).
    job_seconds: Vec<f64>,
    /// Each job's prefix (its id, and its cost in the unit of `job_seconds`
    /// where there is a calibration, else in particle-steps), in campaign order.
    prefixes: Vec<(Option<String>, f64)>,
    /// The adaptive rates and their rules (once, not per variant).
    adaptive_rates: Vec<(String, AdaptiveSeeds)>,
}

/// The table of the plan: a row per variant and rate.
fn print_rate_table(
    campaign: &Campaign,
    calibrations: &mut Calibrations,
) -> anyhow::Result<PlanTable> {
    let label_width = campaign
        .variants
        .iter()
        .map(|v| v.label.chars().count())
        .max()
        .unwrap_or(0)
        .max(7);
    let head = |w: usize| {
        if campaign.variants.len() > 1 {
            format!("{:<w$} ", "variant")
        } else {
            String::new()
        }
    };
    outln!(
        "{}{:<8} {:>10} {:>11} {:>7} {:>13} {:>15} {:>11}",
        head(label_width),
        "rate",
        "ε/step",
        "v (1/s)",
        "seeds",
        "steps/job",
        "particle-steps",
        "wall/job"
    );
    let mut table = PlanTable::default();
    for variant in &campaign.variants {
        for rate in &campaign.spec.rates {
            print_plan_row(
                campaign,
                variant,
                rate,
                label_width,
                calibrations,
                &mut table,
            )?;
        }
    }
    Ok(table)
}

/// The row of one variant and rate: its first job's strain rate and steps,
/// the seeds, the particle-steps of its jobs and the calibrated wall time.
fn print_plan_row(
    campaign: &Campaign,
    variant: &Variant,
    rate: &RateSpec,
    label_width: usize,
    calibrations: &mut Calibrations,
    table: &mut PlanTable,
) -> anyhow::Result<()> {
    let variants = campaign.variants.len();
    let jobs: Vec<_> = campaign
        .jobs
        .iter()
        .filter(|j| j.rate == rate.name && j.variant == variant.label)
        .collect();
    let first = jobs[0];
    let plan = PhasePlan::of(&first.params)?;
    let cost: f64 = jobs.iter().map(|j| j.cost).sum();
    let calibration = calibrations.of(&first.params, &variant.label)?;
    let wall = calibration.map(|c| c.job_seconds(&first.params, &plan));
    let prefix = calibration.map_or(
        plan.pre_relax_steps as f64 * first.params.particles as f64,
        |c| c.prefix_seconds(&first.params, &plan),
    );
    if let Some(w) = wall {
        table.job_seconds.extend(std::iter::repeat_n(w, jobs.len()));
    }
    table.prefixes.extend(
        jobs.iter()
            .map(|j| (j.params.prefix().map(|p| p.id.clone()), prefix)),
    );
    let seeds = match &rate.seeds {
        SeedSelection::Adaptive(a) => {
            if variant.index == 0 {
                table.adaptive_rates.push((rate.name.clone(), a.clone()));
            }
            format!("{}..{}", a.min, a.max)
        }
        _ => jobs.len().to_string(),
    };
    outln!(
        "{}{:<8} {:>10.3e} {:>11.3e} {:>7} {:>13} {:>15.4e} {:>11}",
        if variants > 1 {
            format!("{:<label_width$} ", variant.label)
        } else {
            String::new()
        },
        rate.name,
        first.params.strain_per_step,
        first.params.strain_rate_per_s(),
        seeds,
        first.total_steps,
        cost,
        wall.map_or("-".into(), human_duration)
    );
    Ok(())
}

/// The campaign's totals and each adaptive rate's rule.
fn print_plan_total(
    campaign: &Campaign,
    adaptive_rates: &[(String, AdaptiveSeeds)],
) -> anyhow::Result<()> {
    outln!(
        "total: {} jobs, {:.4e} particle-steps{}",
        campaign.jobs.len(),
        campaign.cost(),
        if adaptive_rates.is_empty() {
            String::new()
        } else {
            " (adaptive rates at their minimum)".into()
        }
    );
    for (rate, a) in adaptive_rates {
        outln!(
            "{rate}: adaptive seeds: {} to {} in batches of {}, until the standard error of {} is at most {}",
            a.min,
            a.max,
            a.batch(),
            a.observable,
            a.until_sem_mpa
        );
    }
    Ok(())
}

fn print_calibrations(campaign: &Campaign, calibrations: &Calibrations) -> anyhow::Result<()> {
    let spec = &campaign.spec;
    let scenes = &calibrations.scenes;
    for (_, variants, c) in scenes {
        let label = if scenes.len() > 1 {
            format!(" ({})", variants.join(", "))
        } else {
            String::new()
        };
        outln!(
            "calibration on this machine{label}: {:.1} ns per particle-step at density {}, {:.1} at {} ({} backend)",
            c.low_density_ns,
            spec.protocol.initial_density,
            c.high_density_ns,
            spec.protocol.target_density,
            c.backend
        );
    }
    Ok(())
}

/// The makespan on the pool (and as a Slurm array with --slurm) and the
/// critical path, from the planned costs: calibrated seconds where there is
/// a calibration, else particle-steps.
fn print_makespans(
    args: &PlanArgs,
    campaign: &Campaign,
    calibrations: &Calibrations,
    table: &PlanTable,
    workers: usize,
) -> anyhow::Result<()> {
    let (durations, unit): (Vec<f64>, &dyn Fn(f64) -> String) = if calibrations.scenes.is_empty() {
        (campaign.jobs.iter().map(|j| j.cost).collect(), &|c: f64| {
            format!("{c:.4e} particle-steps")
        })
    } else {
        (table.job_seconds.clone(), &|s: f64| human_duration(s))
    };
    let prefixes: Vec<(Option<&str>, f64)> = table
        .prefixes
        .iter()
        .map(|(id, d)| (id.as_deref(), *d))
        .collect();
    let shared = estimate::with_shared_prefixes(&durations, &prefixes);
    let array = args.slurm.then_some((args.tasks, args.cpus_per_task));
    let (Some(m), Some(whole)) = (
        estimate::Makespans::of(&shared, workers, None),
        estimate::Makespans::of(&durations, workers, array),
    ) else {
        return Ok(());
    };
    outln!(
        "estimated wall time on {workers} worker(s) (the makespan, longest job first): {} ({} of computing; the shared prefixes save {}, every job computing its own would take {})",
        unit(m.pool),
        unit(m.total),
        unit(whole.total - m.total),
        unit(whole.pool)
    );
    let m = estimate::Makespans {
        array: whole.array,
        ..m
    };
    if let Some(array) = m.array {
        outln!(
            "makespan as a Slurm array of {} task(s) x {} CPU(s) (each job computing its own prefix), all running at once: {}",
            args.tasks,
            args.cpus_per_task,
            unit(array)
        );
    }
    let (k, longest) = m.critical;
    outln!(
        "critical path: the longest single job, {}, needs {}: no pool or array finishes the campaign sooner",
        runner::job_label(&campaign.jobs[k]),
        unit(longest)
    );
    Ok(())
}

pub fn run(args: &RunArgs) -> anyhow::Result<std::process::ExitCode> {
    let campaign = Campaign::load(&args.spec)?;
    warn(&campaign);
    let db = args.db.clone().unwrap_or_else(|| default_db(&args.spec));
    if !(args.checkpoint_every > 0.0 && args.checkpoint_every.is_finite()) {
        bail!(
            "--checkpoint-every: must be a positive number of seconds, got {}",
            args.checkpoint_every
        );
    }
    let pool = workers(args.jobs)?;
    let invocation = crate::provenance::Invocation::current(pool);
    if let Some(dir) = db.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create its folder", db.display()))?;
    }
    let log = runner::log::CampaignLog::open(&db);
    if let Some(log) = &log {
        log.line(&invocation.describe());
    }
    let options = RunOptions {
        workers: pool,
        checkpoint_every: Duration::from_secs_f64(args.checkpoint_every),
        retry_failed: args.retry_failed,
        invocation: Some(invocation),
        adaptive: true,
        shared_prefixes: !args.no_shared_prefixes,
    };
    let stop = super::stop_on_signal(
        "interrupt: checkpointing running jobs (Ctrl-C again to exit at once)",
    )?;
    let mut reporter = Reporter::new(
        &campaign,
        std::io::stderr().is_terminal(),
        runner::log::CampaignLog::open(&db),
    );
    let report = runner::run_campaign(&db, &campaign, &options, stop.clone(), &mut |ev| {
        reporter.handle(ev)
    })?;
    Ok(close_run(
        args,
        &campaign,
        &db,
        &report,
        log.as_ref(),
        &stop,
    ))
}

/// The closing lines of a run (to stderr and to the campaign's log): what it
/// did, where the time went, how to resume or retry; and its exit code.
fn close_run(
    args: &RunArgs,
    campaign: &Campaign,
    db: &std::path::Path,
    report: &runner::RunReport,
    log: Option<&runner::log::CampaignLog>,
    stop: &std::sync::atomic::AtomicBool,
) -> std::process::ExitCode {
    let say = |text: String| {
        if let Some(log) = log {
            log.line(&text);
        }
        errln!("{text}");
    };
    let command = format!(
        "sweep run {}{}",
        args.spec.display(),
        args.db
            .as_ref()
            .map(|d| format!(" --db {}", d.display()))
            .unwrap_or_default()
    );
    say(format!(
        "{}: {} finished, {} failed, {} interrupted in this run; {} of {} jobs were already done{} ({})",
        campaign.spec.name,
        report.finished,
        report.failed.len(),
        report.interrupted,
        report.already_done,
        report.jobs,
        if report.added > 0 {
            format!("; {} added by adaptive seeds", report.added)
        } else {
            String::new()
        },
        db.display()
    ));
    let o = &report.overhead;
    if o.worker_seconds > 0.0 {
        say(format!(
            "time: {} wall; workers {} in jobs, of which {:.2}% checkpoints and events; writer {:.2}% of wall in SQLite",
            human_duration(o.wall_seconds),
            human_duration(o.worker_seconds),
            100.0 * o.worker_overhead_seconds / o.worker_seconds,
            100.0 * o.writer_seconds / o.wall_seconds.max(1e-9)
        ));
    }
    if stop.load(Ordering::SeqCst) {
        say(format!("stopped: run `{command}` again to resume"));
        return std::process::ExitCode::from(super::EXIT_INTERRUPTED);
    }
    if !report.failed.is_empty() || report.skipped_failed > 0 {
        for (job, error) in &report.failed {
            say(format!("  failed: {job}: {error}"));
        }
        say(format!(
            "{} job(s) failed: `sweep status --db {}` lists them, `{command} --retry-failed` runs them again",
            report.failed.len() + report.skipped_failed,
            db.display()
        ));
        return std::process::ExitCode::from(super::EXIT_JOBS_FAILED);
    }
    std::process::ExitCode::SUCCESS
}

pub fn status(args: &StatusArgs) -> anyhow::Result<()> {
    let db = resolve_db(&args.db)?;
    let store = Store::open_read_only(&db)?;
    let campaigns = store.current_campaigns()?;
    if campaigns.is_empty() {
        outln!("{}: no campaign yet", db.display());
        return Ok(());
    }
    let cores = runner::default_workers() as f64;
    for c in campaigns {
        print_campaign_status(&store, &db, &c, cores)?;
    }
    Ok(())
}

/// One campaign's part of `sweep status`: its progress per variant and rate,
/// whether it runs, its ETA, its adaptive rules, its Slurm submissions and
/// its failures.
fn print_campaign_status(
    store: &Store,
    db: &std::path::Path,
    c: &CampaignRow,
    cores: f64,
) -> anyhow::Result<()> {
    let progress = store.progress(c.id)?;
    let jobs: u64 = progress.iter().map(|p| p.jobs).sum();
    let variants = store.variants(c.id)?;
    outln!(
        "campaign {} ({}), {jobs} jobs{}, {}{}",
        c.name,
        c.spec_path,
        if variants.len() > 1 {
            format!(" in {} variants", variants.len())
        } else {
            String::new()
        },
        db.display(),
        if c.older_revisions > 0 {
            format!(
                " (current spec; {} earlier revision(s) of it are not counted)",
                c.older_revisions
            )
        } else {
            String::new()
        }
    );
    let work = print_progress_table(&progress)?;
    let rows = store.jobs(c.id)?;
    print_run_state(db, c, &rows, &work, cores)?;
    print_adaptive_rules(store, c, &rows)?;
    super::slurm::status(store, c.id, db)?;
    print_failures(rows)?;
    Ok(())
}

/// A campaign's work in particle-steps, and its computing time (s).
struct Work {
    cost: f64,
    cost_done: f64,
    wall_seconds: f64,
}

/// The table of jobs per variant and rate by status; the work it sums to.
fn print_progress_table(progress: &[RateProgress]) -> anyhow::Result<Work> {
    let with_variants = progress.iter().any(|p| !p.variant.is_empty());
    let width = progress
        .iter()
        .map(|p| p.variant.chars().count())
        .max()
        .unwrap_or(0)
        .max(7);
    let variant_cell = |v: &str| {
        if with_variants {
            format!("{v:<width$} ")
        } else {
            String::new()
        }
    };
    outln!(
        "{}{:<8} {:>6} {:>6} {:>8} {:>8} {:>7} {:>10}",
        variant_cell("variant"),
        "rate",
        "jobs",
        "done",
        "running",
        "pending",
        "failed",
        "work done"
    );
    let (mut cost, mut cost_done) = (0.0, 0.0);
    for p in progress {
        outln!(
            "{}{:<8} {:>6} {:>6} {:>8} {:>8} {:>7} {:>9.1}%",
            variant_cell(&p.variant),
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
    Ok(Work {
        cost,
        cost_done,
        wall_seconds: progress.iter().map(|p| p.wall_seconds).sum(),
    })
}

/// The work done, whether a `sweep run` is writing (or the campaign was
/// interrupted), and the ETA.
fn print_run_state(
    db: &std::path::Path,
    c: &CampaignRow,
    rows: &[crate::store::JobRow],
    work: &Work,
    cores: f64,
) -> anyhow::Result<()> {
    let (cost, cost_done) = (work.cost, work.cost_done);
    let running: Vec<&crate::store::JobRow> = rows
        .iter()
        .filter(|r| r.status == JobStatus::Running)
        .collect();
    let holder = crate::store::Store::writer(db);
    let eta = estimate::time_left(rows, cores as usize);
    outln!(
        "work done {:.1}% ({:.3e} of {:.3e} particle-steps), {} of computing so far",
        100.0 * cost_done / cost.max(1.0),
        cost_done,
        cost,
        human_duration(work.wall_seconds)
    );
    match (&holder, running.is_empty()) {
        (None, false) => {
            outln!(
                "interrupted: {} job(s) were running when the campaign stopped, and no `sweep run` holds {} now; \
                 run `sweep run {} --db {}` to resume them from their last checkpoints",
                running.len(),
                db.display(),
                c.spec_path,
                db.display()
            );
        }
        (Some(pid), _) => {
            outln!("running: `sweep run` (pid {pid}) is writing to this database")
        }
        (None, true) => {}
    }
    match eta {
        Some(left) if cost_done < cost => outln!(
            "ETA {} on {cores} worker(s), longest job first{}; the longest remaining job ({}) needs {}",
            human_duration(left.makespan),
            if holder.is_none() { ", once resumed" } else { "" },
            left.longest_job,
            human_duration(left.longest)
        ),
        None if cost_done < cost => outln!("ETA unknown (nothing measured yet)"),
        _ => {}
    }
    Ok(())
}

/// Each adaptive rule's state, evaluated on the stored results (nothing
/// when the stored spec no longer expands).
fn print_adaptive_rules(
    store: &Store,
    c: &CampaignRow,
    rows: &[crate::store::JobRow],
) -> anyhow::Result<()> {
    let Ok(spec) = serde_json::from_str::<crate::sweep::SweepSpec>(&c.resolved_json) else {
        return Ok(());
    };
    let Ok(campaign) = Campaign::from_spec(
        std::path::Path::new(&c.spec_path),
        c.resolved_json.clone(),
        spec,
    ) else {
        return Ok(());
    };
    for g in adaptive::groups(&campaign) {
        let members: Vec<(String, u64)> = rows
            .iter()
            .filter(|r| g.holds_job(&campaign, &r.variant, &r.rate))
            .map(|r| (r.id.clone(), r.seed))
            .collect();
        let e = g.evaluate_members(store, &campaign, &members)?;
        outln!("{}", g.describe(&campaign, &e));
    }
    Ok(())
}

fn print_failures(rows: Vec<crate::store::JobRow>) -> anyhow::Result<()> {
    let repaired: Vec<_> = rows.iter().filter(|j| j.integrity.is_some()).collect();
    if !repaired.is_empty() {
        outln!("stored states that did not verify:");
        for j in repaired {
            outln!(
                "  {} (job {}): {}",
                j.label(),
                &j.id[..12],
                j.integrity.as_deref().unwrap_or_default()
            );
        }
    }
    let failures: Vec<_> = rows
        .into_iter()
        .filter(|j| j.status == JobStatus::Failed)
        .collect();
    if failures.is_empty() {
        return Ok(());
    }
    outln!("failures:");
    for j in failures {
        outln!(
            "  {} (job {}, {} attempt(s)): {}",
            j.label(),
            &j.id[..12],
            j.attempts,
            j.error.unwrap_or_default()
        );
    }
    Ok(())
}
