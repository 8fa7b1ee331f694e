//! `sweep submit --slurm`, `sweep worker` (one array task) and `sweep merge`;
//! and the Slurm part of `sweep status`.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Args;

use super::default_db;
use crate::engine::MODEL_VERSION;
use crate::runner::report::{human_duration, Reporter};
use crate::runner::{self, adaptive, Event, RunOptions};
use crate::slurm::{self, Manifest, ManifestJob, ManifestTask, Progress, ScriptOptions, TaskState};
use crate::store::shards::{shard_path, MergeOutcome, Submission, TaskJob};
use crate::store::{JobRow, JobStatus, Store};
use crate::sweep::{Campaign, Job, SweepSpec};

#[derive(Debug, Args)]
pub struct SubmitArgs {
    /// The sweep spec (JSON), e.g. sweeps/paper.json.
    pub spec: PathBuf,
    /// Submit to Slurm (`sbatch --array`); the only scheduler supported.
    #[arg(long)]
    pub slurm: bool,
    /// Campaign database (default: results/<spec file stem>.sqlite). The
    /// submission's folder (manifest, script, shards, logs) goes beside it:
    /// <db stem>.slurm/<k>/.
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Array tasks (fewer when fewer jobs are left).
    #[arg(long, default_value_t = 4, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub tasks: usize,
    /// CPUs (worker threads) per array task.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub cpus_per_task: usize,
    /// Time limit of each task (Slurm's format, e.g. 04:00:00); the task is
    /// signalled before it, checkpoints and requeues itself.
    #[arg(long)]
    pub time: Option<String>,
    #[arg(long)]
    pub partition: Option<String>,
    #[arg(long)]
    pub account: Option<String>,
    /// Another sbatch option for the script, e.g. --sbatch-arg=--qos=long (repeatable).
    #[arg(long = "sbatch-arg", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// Seconds of wall time between checkpoints of a running job.
    #[arg(long, default_value_t = 60.0, allow_hyphen_values = true)]
    pub checkpoint_every: f64,
    /// Submit failed jobs again.
    #[arg(long)]
    pub retry_failed: bool,
    /// Write the manifest and the script and print them; submit nothing.
    #[arg(long)]
    pub dry_run: bool,
}

#[derive(Debug, Args)]
pub struct WorkerArgs {
    /// The submission's manifest.json.
    pub manifest: PathBuf,
    /// The array task (default: $SLURM_ARRAY_TASK_ID).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub task: Option<usize>,
    /// Worker threads (default: $SLURM_CPUS_PER_TASK, else the manifest's).
    #[arg(long, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub jobs: Option<usize>,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Campaign database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
}

/// `<db without extension>.slurm`: where the submissions of a database live.
fn submissions_dir(db: &Path) -> PathBuf {
    let mut name = db.file_stem().unwrap_or_default().to_os_string();
    name.push(".slurm");
    db.with_file_name(name)
}

/// The next free numbered folder under `<db>.slurm/`.
fn next_submission_dir(db: &Path) -> anyhow::Result<PathBuf> {
    let base = submissions_dir(db);
    std::fs::create_dir_all(&base).with_context(|| format!("{}: cannot create", base.display()))?;
    for k in 1.. {
        let dir = base.join(format!("{k:03}"));
        if !dir.exists() {
            std::fs::create_dir(&dir)
                .with_context(|| format!("{}: cannot create", dir.display()))?;
            return Ok(dir);
        }
    }
    unreachable!()
}

fn absolute(path: &Path) -> anyhow::Result<PathBuf> {
    std::path::absolute(path).with_context(|| format!("{}: no absolute path", path.display()))
}

/// Slurm's states of a submission's tasks; a note when Slurm cannot be asked.
fn states_of(sub: &Submission, notes: &mut Vec<String>) -> BTreeMap<usize, String> {
    let Some(id) = &sub.array_job_id else {
        return BTreeMap::new();
    };
    match slurm::task_states(id) {
        Ok(s) => s,
        Err(e) => {
            let note = format!("Slurm cannot be asked ({e}): every task is taken as stopped");
            if !notes.contains(&note) {
                notes.push(note);
            }
            BTreeMap::new()
        }
    }
}

/// A submission's jobs per task.
fn jobs_per_task(store: &Store, sub: &Submission) -> anyhow::Result<Vec<Vec<TaskJob>>> {
    let mut per = vec![Vec::new(); sub.tasks];
    for j in store.task_jobs(sub.id)? {
        if j.task < per.len() {
            let t = j.task;
            per[t].push(j);
        }
    }
    Ok(per)
}

/// One shard's merge, for the report.
struct Merged {
    array_job_id: String,
    task: usize,
    outcome: MergeOutcome,
}

/// Merge every shard of every submission of a campaign, oldest first (later
/// submissions' states win). The caller holds the database's lock.
fn merge_campaign(
    store: &mut Store,
    campaign_id: i64,
    notes: &mut Vec<String>,
) -> anyhow::Result<Vec<Merged>> {
    let mut out = Vec::new();
    for sub in store.submissions(campaign_id)? {
        let states = states_of(&sub, notes);
        for (task, jobs) in jobs_per_task(store, &sub)?.into_iter().enumerate() {
            let ids: HashSet<String> = jobs.into_iter().map(|j| j.job_id).collect();
            let live = states.get(&task).is_some_and(|s| slurm::is_live(s));
            let outcome = store.merge_shard(&sub, task, &ids, live)?;
            out.push(Merged {
                array_job_id: sub.array_job_id.clone().unwrap_or_default(),
                task,
                outcome,
            });
        }
    }
    Ok(out)
}

/// Print what merges did; the refusals, for the caller to report.
fn report_merges(merged: &[Merged], verbose: bool) -> anyhow::Result<Vec<String>> {
    let mut refused = Vec::new();
    let (mut samples, mut snapshots, mut checkpoints, mut shards) = (0, 0, 0, 0);
    for m in merged {
        match &m.outcome {
            MergeOutcome::Missing => {
                if verbose {
                    outln!(
                        "  array job {} task {}: no shard yet (not started)",
                        m.array_job_id,
                        m.task
                    );
                }
            }
            MergeOutcome::Refused(why) => {
                let text = format!(
                    "array job {} task {}: refused: {why}",
                    m.array_job_id, m.task
                );
                errln!("  {text}");
                refused.push(text);
            }
            MergeOutcome::Merged(c) => {
                shards += 1;
                samples += c.samples;
                snapshots += c.snapshots;
                checkpoints += c.checkpoints;
                if verbose {
                    outln!(
                        "  array job {} task {}: {} job(s), {} done, {} failed; {} new sample(s), {} newer checkpoint(s)",
                        m.array_job_id,
                        m.task,
                        c.jobs,
                        c.done,
                        c.failed,
                        c.samples,
                        c.checkpoints
                    );
                }
            }
        }
    }
    if shards > 0 || verbose {
        let snapshots = if snapshots > 0 {
            format!(", {snapshots} new snapshot(s)")
        } else {
            String::new()
        };
        outln!(
            "merged {shards} shard(s): {samples} new sample(s){snapshots}, {checkpoints} newer checkpoint(s)"
        );
    }
    Ok(refused)
}

pub fn merge(args: &MergeArgs) -> anyhow::Result<()> {
    let db = super::resolve_db(&args.db)?;
    Store::open_read_only(&db)?;
    let mut store = Store::open_locked(&db)?;
    let mut notes = Vec::new();
    let mut refused = Vec::new();
    let mut any = false;
    for c in store.current_campaigns()? {
        if store.submissions(c.id)?.is_empty() {
            continue;
        }
        any = true;
        outln!("campaign {} ({}):", c.name, db.display());
        let merged = merge_campaign(&mut store, c.id, &mut notes)?;
        refused.extend(report_merges(&merged, true)?);
        let inv = crate::provenance::Invocation::current(0);
        store.record_invocation(Some(c.id), "merge", &inv)?;
    }
    for n in &notes {
        errln!("note: {n}");
    }
    if !any {
        outln!(
            "{}: no Slurm submission to merge (`sweep submit SPEC --slurm` makes one)",
            db.display()
        );
    }
    if !refused.is_empty() {
        bail!(
            "{} shard(s) refused, nothing taken from them (the others are merged): {}",
            refused.len(),
            refused.join("; ")
        );
    }
    Ok(())
}

pub fn submit(args: &SubmitArgs) -> anyhow::Result<std::process::ExitCode> {
    let limit = check_submit_args(args)?;
    let campaign = Campaign::load(&args.spec)?;
    for w in &campaign.warnings {
        errln!("warning: {}: {w}", campaign.file.display());
    }
    let db = submission_db(args)?;
    let mut notes = Vec::new();
    let mut state = open_campaign_state(args, &db, &campaign, &mut notes)?;
    let known = known_jobs(&mut state, &campaign, args.dry_run, &mut notes)?;
    let plan = jobs_to_submit(&known, args.retry_failed);
    for n in &notes {
        errln!("note: {n}");
    }
    print_submit_summary(&campaign, &known, &plan, args.retry_failed)?;
    if plan.todo.is_empty() {
        outln!("nothing to submit");
        return Ok(std::process::ExitCode::SUCCESS);
    }
    let files = write_submission_files(args, &campaign, &db, &plan.todo, limit)?;
    print_balance(args, &files, plan.todo.len())?;
    if args.dry_run {
        print_dry_run(&files)?;
        return Ok(std::process::ExitCode::SUCCESS);
    }
    let store = state
        .store
        .as_mut()
        .expect("a real submission opens the store");
    let campaign_id = state.campaign_id.expect("registered");
    crate::slurm::seed::seed_shards(store, &campaign, &known.jobs, &files.manifest)?;
    submit_array(store, campaign_id, &db, args, &files)?;
    Ok(std::process::ExitCode::SUCCESS)
}

/// `sweep submit`'s options checked; the time limit in seconds, if given.
fn check_submit_args(args: &SubmitArgs) -> anyhow::Result<Option<u64>> {
    if !args.slurm {
        bail!("sweep submit needs a scheduler: give --slurm (Slurm is the only one supported; `sweep run` runs on this machine)");
    }
    if args.tasks == 0 {
        bail!("--tasks: must be at least 1, got 0");
    }
    if args.cpus_per_task == 0 {
        bail!("--cpus-per-task: must be at least 1, got 0");
    }
    if !(args.checkpoint_every > 0.0 && args.checkpoint_every.is_finite()) {
        bail!(
            "--checkpoint-every: must be a positive number of seconds, got {}",
            args.checkpoint_every
        );
    }
    args.time
        .as_deref()
        .map(slurm::parse_time_limit)
        .transpose()
        .map_err(|e| anyhow::anyhow!("--time: {e}"))
}

/// The campaign database of a submission, absolute, with its folder made.
fn submission_db(args: &SubmitArgs) -> anyhow::Result<PathBuf> {
    let db = absolute(&args.db.clone().unwrap_or_else(|| default_db(&args.spec)))?;
    if let Some(dir) = db.parent() {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create its folder", db.display()))?;
    }
    Ok(db)
}

/// The campaign database as a submission sees it.
struct CampaignState {
    /// None for a dry run of a database that does not exist yet.
    store: Option<Store>,
    /// None when a dry run finds the campaign not registered. A real
    /// submission's store holds the database's lock until it returns.
    campaign_id: Option<i64>,
}

/// The campaign's state: for a real submission, registered (under the lock)
/// and with every earlier submission's shards merged; a dry run reads only.
fn open_campaign_state(
    args: &SubmitArgs,
    db: &Path,
    campaign: &Campaign,
    notes: &mut Vec<String>,
) -> anyhow::Result<CampaignState> {
    if args.dry_run {
        if !db.exists() {
            return Ok(CampaignState {
                store: None,
                campaign_id: None,
            });
        }
        let store = Store::open_read_only(db)?;
        let id = store.campaign_by_hash(&campaign.hash)?;
        return Ok(CampaignState {
            store: Some(store),
            campaign_id: id,
        });
    }
    let mut store = Store::open_locked(db)?;
    let id = store.register(campaign)?;
    let inv = crate::provenance::Invocation::current(0);
    store.record_invocation(Some(id), "submit", &inv)?;
    let merged = merge_campaign(&mut store, id, notes)?;
    for r in report_merges(&merged, false)? {
        notes.push(format!("not merged: {r}"));
    }
    Ok(CampaignState {
        store: Some(store),
        campaign_id: Some(id),
    })
}

/// What the database knows of the campaign's jobs.
struct KnownJobs {
    /// The campaign's jobs, with the adaptive batches earlier runs decided
    /// (a real submission only).
    jobs: Vec<Job>,
    rows: HashMap<String, JobRow>,
    /// Jobs that a live task of an earlier submission holds.
    busy: HashSet<String>,
}

fn known_jobs(
    state: &mut CampaignState,
    campaign: &Campaign,
    dry_run: bool,
    notes: &mut Vec<String>,
) -> anyhow::Result<KnownJobs> {
    let mut known = KnownJobs {
        jobs: campaign.jobs.clone(),
        rows: HashMap::new(),
        busy: HashSet::new(),
    };
    let (Some(store), Some(id)) = (state.store.as_mut(), state.campaign_id) else {
        return Ok(known);
    };
    if !dry_run {
        adaptive::catch_up(store, id, campaign, &mut known.jobs)?;
    }
    known.rows = store
        .jobs(id)?
        .into_iter()
        .map(|r| (r.id.clone(), r))
        .collect();
    for sub in store.submissions(id)? {
        let states = states_of(&sub, notes);
        for (task, tj) in jobs_per_task(store, &sub)?.into_iter().enumerate() {
            if states.get(&task).is_some_and(|s| slurm::is_live(s)) {
                known.busy.extend(tj.into_iter().map(|j| j.job_id));
            }
        }
    }
    Ok(known)
}

/// What a submission takes: the jobs neither done nor running, each with
/// what is left of its cost; and the jobs it leaves.
struct SubmitPlan<'a> {
    todo: Vec<(&'a Job, f64)>,
    done: usize,
    failed: usize,
}

fn jobs_to_submit(known: &KnownJobs, retry_failed: bool) -> SubmitPlan<'_> {
    let mut plan = SubmitPlan {
        todo: Vec::new(),
        done: 0,
        failed: 0,
    };
    for j in &known.jobs {
        let row = known.rows.get(&j.id);
        match row.map(|r| r.status) {
            Some(JobStatus::Done) => plan.done += 1,
            Some(JobStatus::Failed) if !retry_failed => plan.failed += 1,
            _ if known.busy.contains(&j.id) => {}
            _ => {
                let steps = row.map_or(0, |r| r.steps);
                let left = 1.0 - steps as f64 / j.total_steps.max(1) as f64;
                plan.todo.push((j, j.cost * left.max(0.0)));
            }
        }
    }
    plan
}

fn print_submit_summary(
    campaign: &Campaign,
    known: &KnownJobs,
    plan: &SubmitPlan,
    retry_failed: bool,
) -> anyhow::Result<()> {
    let (done, failed) = (plan.done, plan.failed);
    let summary = format!(
        "{}: {} jobs: {done} done, {} running in Slurm, {failed} failed{}, {} to submit",
        campaign.spec.name,
        known.jobs.len(),
        known.busy.len(),
        if failed > 0 && !retry_failed {
            " (--retry-failed submits them)"
        } else {
            ""
        },
        plan.todo.len()
    );
    outln!("{summary}");
    Ok(())
}

/// A submission's folder and the files written into it.
struct SubmissionFiles {
    dir: PathBuf,
    tasks: usize,
    manifest: Manifest,
    manifest_path: PathBuf,
    manifest_json: String,
    script: String,
    script_path: PathBuf,
}

/// Balance the jobs over the array tasks (by the cost left) and write the
/// manifest and the batch script into the submission's folder (`dry-run`
/// for a dry run, else the next numbered one).
fn write_submission_files(
    args: &SubmitArgs,
    campaign: &Campaign,
    db: &Path,
    todo: &[(&Job, f64)],
    limit: Option<u64>,
) -> anyhow::Result<SubmissionFiles> {
    let tasks = args.tasks.min(todo.len());
    let costs: Vec<f64> = todo.iter().map(|t| t.1).collect();
    let groups = crate::runner::estimate::assign(&costs, tasks);

    let dir = if args.dry_run {
        let d = submissions_dir(db).join("dry-run");
        std::fs::create_dir_all(&d).with_context(|| format!("{}: cannot create", d.display()))?;
        d
    } else {
        next_submission_dir(db)?
    };
    let manifest_path = dir.join("manifest.json");
    let manifest = manifest(args, campaign, &dir, todo, &groups)?;
    let manifest_json = serde_json::to_string_pretty(&manifest).expect("manifest serialises");
    std::fs::write(&manifest_path, &manifest_json)
        .with_context(|| format!("{}: cannot write", manifest_path.display()))?;
    let script = slurm::script(&ScriptOptions {
        job_name: format!("sweep-{}", campaign.spec.name),
        tasks,
        cpus_per_task: args.cpus_per_task,
        time: args.time.clone(),
        partition: args.partition.clone(),
        account: args.account.clone(),
        sbatch_args: args.sbatch_args.clone(),
        signal_grace_s: slurm::signal_grace(limit),
        dir: dir.clone(),
        workdir: std::env::current_dir().context("no working directory")?,
        sweep_binary: std::env::current_exe().context("cannot find the sweep binary")?,
        manifest: manifest_path.clone(),
    });
    let script_path = dir.join("job.sh");
    std::fs::write(&script_path, &script)
        .with_context(|| format!("{}: cannot write", script_path.display()))?;
    Ok(SubmissionFiles {
        dir,
        tasks,
        manifest,
        manifest_path,
        manifest_json,
        script,
        script_path,
    })
}

/// The manifest of a submission: the campaign's spec and identity, and each
/// task's jobs (`groups`: indices into `todo`) with their costs.
fn manifest(
    args: &SubmitArgs,
    campaign: &Campaign,
    dir: &Path,
    todo: &[(&Job, f64)],
    groups: &[Vec<usize>],
) -> anyhow::Result<Manifest> {
    Ok(Manifest {
        format: slurm::MANIFEST_FORMAT,
        campaign: campaign.spec.name.clone(),
        spec_file: absolute(&args.spec)?.display().to_string(),
        spec_text: campaign.text.clone(),
        spec_hash: campaign.hash.clone(),
        model_version: MODEL_VERSION,
        program_version: env!("CARGO_PKG_VERSION").into(),
        build_id: crate::provenance::build_id().into(),
        created_at: crate::provenance::utc_now(),
        checkpoint_every_s: args.checkpoint_every,
        cpus_per_task: args.cpus_per_task,
        tasks: groups
            .iter()
            .enumerate()
            .map(|(t, g)| ManifestTask {
                task: t,
                shard: shard_path(dir, t),
                progress: dir.join(format!("task-{t}.progress.json")),
                planned_cost: g.iter().map(|&k| todo[k].1).sum(),
                jobs: g
                    .iter()
                    .map(|&k| {
                        let (j, cost) = todo[k];
                        ManifestJob {
                            id: j.id.clone(),
                            variant: j.variant.clone(),
                            rate: j.rate.clone(),
                            seed: j.seed,
                            cost,
                        }
                    })
                    .collect(),
            })
            .collect(),
    })
}

fn print_balance(args: &SubmitArgs, files: &SubmissionFiles, jobs: usize) -> anyhow::Result<()> {
    outln!(
        "{jobs} job(s) in {} array task(s) of {} CPU(s), balanced by the particle-steps left:",
        files.tasks,
        args.cpus_per_task
    );
    for t in &files.manifest.tasks {
        outln!(
            "  task {}: {} job(s), {:.4e} particle-steps",
            t.task,
            t.jobs.len(),
            t.planned_cost
        );
    }
    Ok(())
}

fn print_dry_run(files: &SubmissionFiles) -> anyhow::Result<()> {
    outln!("manifest: {}", files.manifest_path.display());
    outln!("script: {}", files.script_path.display());
    outln!("---");
    out!("{}", files.script);
    outln!("---");
    outln!("dry run: nothing submitted");
    Ok(())
}

/// Record the submission, sbatch its script (a refusal leaves no record and
/// no folder), and say how to follow it.
fn submit_array(
    store: &mut Store,
    campaign_id: i64,
    db: &Path,
    args: &SubmitArgs,
    files: &SubmissionFiles,
) -> anyhow::Result<()> {
    let (dir, tasks) = (&files.dir, files.tasks);
    let task_jobs: Vec<TaskJob> = files
        .manifest
        .tasks
        .iter()
        .flat_map(|t| {
            t.jobs.iter().map(move |j| TaskJob {
                task: t.task,
                job_id: j.id.clone(),
                planned_cost: j.cost,
            })
        })
        .collect();
    let inv = crate::provenance::Invocation::current(0);
    let submission = store.record_submission(
        campaign_id,
        dir,
        tasks,
        args.cpus_per_task,
        &inv.command_line,
        &files.manifest_json,
        &files.script,
        &task_jobs,
    )?;
    let array_job_id = match slurm::sbatch(&files.script_path) {
        Ok(id) => id,
        Err(e) => {
            // Nothing was submitted: no record, no folder.
            store.delete_submission(submission)?;
            let _ = std::fs::remove_dir_all(dir);
            bail!("{e}");
        }
    };
    store.set_array_job_id(submission, &array_job_id)?;
    if let Some(log) = runner::log::CampaignLog::open(db) {
        log.line(&format!(
            "{} (Slurm array job {array_job_id}, {tasks} task(s), {})",
            inv.describe(),
            dir.display()
        ));
    }
    outln!(
        "submitted Slurm array job {array_job_id}: {tasks} task(s), folder {}",
        dir.display()
    );
    outln!(
        "follow it with `sweep status --db {}`; bring the results home with `sweep merge --db {}`",
        db.display(),
        db.display()
    );
    Ok(())
}

/// Keeps a task's progress file up to date from the run's events.
struct ProgressFile {
    path: PathBuf,
    progress: Progress,
    jobs: Vec<Job>,
    /// Committed step of each job (index).
    committed: Vec<u64>,
    running: HashSet<usize>,
    last_write: Instant,
}

impl ProgressFile {
    fn new(
        path: PathBuf,
        task: usize,
        jobs: &[Job],
        known: &HashMap<String, (JobStatus, u64)>,
    ) -> Self {
        let now = crate::provenance::utc_now();
        let mut committed = Vec::new();
        let (mut done, mut failed) = (0, 0);
        for j in jobs {
            let (status, steps) = known.get(&j.id).copied().unwrap_or((JobStatus::Pending, 0));
            committed.push(if status == JobStatus::Done {
                j.total_steps
            } else {
                steps
            });
            done += usize::from(status == JobStatus::Done);
            failed += usize::from(status == JobStatus::Failed);
        }
        let env = |k: &str| std::env::var(k).ok();
        let mut me = ProgressFile {
            path,
            progress: Progress {
                task,
                slurm_job_id: env("SLURM_JOB_ID"),
                restarts: env("SLURM_RESTART_COUNT")
                    .and_then(|r| r.parse().ok())
                    .unwrap_or(0),
                host: crate::provenance::host_name(),
                pid: std::process::id(),
                state: TaskState::Running,
                started_at: now.clone(),
                updated_at: now,
                started_unix: slurm::unix_now(),
                updated_unix: slurm::unix_now(),
                jobs: jobs.len(),
                done,
                failed,
                running: 0,
                cost: jobs.iter().map(|j| j.cost).sum(),
                ..Default::default()
            },
            jobs: jobs.to_vec(),
            committed,
            running: HashSet::new(),
            last_write: Instant::now(),
        };
        me.progress.cost_done = me.cost_done();
        me.progress.cost_done_at_start = me.progress.cost_done;
        me
    }

    fn cost_done(&self) -> f64 {
        self.jobs
            .iter()
            .zip(&self.committed)
            .map(|(j, &s)| j.cost * s as f64 / j.total_steps.max(1) as f64)
            .sum()
    }

    fn handle(&mut self, ev: &Event) {
        let mut now = true;
        match ev {
            Event::JobStarted { index, .. } => {
                self.running.insert(*index);
            }
            Event::JobCheckpointed { index, step } | Event::JobInterrupted { index, step } => {
                self.committed[*index] = *step;
                if matches!(ev, Event::JobInterrupted { .. }) {
                    self.running.remove(index);
                }
            }
            Event::JobFinished { index, steps, .. } => {
                self.committed[*index] = *steps;
                self.running.remove(index);
                self.progress.done += 1;
            }
            Event::JobFailed { index, error } => {
                self.running.remove(index);
                self.progress.failed += 1;
                self.progress
                    .failures
                    .push((runner::job_label(&self.jobs[*index]), error.clone()));
            }
            Event::StoreFailed { .. } => self.progress.state = TaskState::Stopped,
            Event::CampaignFinished => {
                if self.progress.state == TaskState::Running {
                    let ended = self.progress.done + self.progress.failed;
                    self.progress.state = if ended == self.progress.jobs {
                        TaskState::Finished
                    } else {
                        TaskState::Interrupted
                    };
                }
            }
            _ => now = self.last_write.elapsed() >= Duration::from_secs(10),
        }
        if now {
            self.write();
        }
    }

    fn write(&mut self) {
        self.progress.running = self.running.len();
        self.progress.cost_done = self.cost_done();
        self.progress.updated_at = crate::provenance::utc_now();
        self.progress.updated_unix = slurm::unix_now();
        if let Err(e) = self.progress.write(&self.path) {
            errln!(
                "warning: {}: cannot write progress: {e}",
                self.path.display()
            );
        }
        self.last_write = Instant::now();
    }
}

/// The jobs of a manifest's task, expanded again from the spec text and
/// checked against the ids the manifest gives.
fn task_jobs(
    manifest: &Manifest,
    path: &Path,
    task: &ManifestTask,
) -> anyhow::Result<(Campaign, Vec<Job>)> {
    let file = PathBuf::from(&manifest.spec_file);
    let spec = SweepSpec::parse(&file, &manifest.spec_text)?;
    let campaign = Campaign::from_spec(&file, manifest.spec_text.clone(), spec)?;
    if manifest.model_version != MODEL_VERSION || campaign.hash != manifest.spec_hash {
        bail!(
            "{}: this sweep ({} {}, model version {MODEL_VERSION}) does not expand the manifest's spec into the same campaign \
             (written by {} {}, model version {}): run the sweep that submitted it",
            path.display(),
            env!("CARGO_PKG_VERSION"),
            crate::provenance::build_id(),
            manifest.program_version,
            manifest.build_id,
            manifest.model_version
        );
    }
    let mut jobs = Vec::new();
    for (k, mj) in task.jobs.iter().enumerate() {
        let v = campaign.variant_index(&mj.variant);
        let r = campaign.spec.rates.iter().position(|r| r.name == mj.rate);
        let (Some(v), Some(r)) = (v, r) else {
            bail!(
                "{}: tasks[{}].jobs[{k}]: no variant {:?} and rate {:?} in the spec",
                path.display(),
                task.task,
                mj.variant,
                mj.rate
            );
        };
        let job = campaign
            .jobs_for(v, r, &[mj.seed])?
            .pop()
            .expect("one job per seed");
        if job.id != mj.id {
            bail!(
                "{}: tasks[{}].jobs[{k}]: the spec gives job {} for {} seed {}, the manifest says {}",
                path.display(),
                task.task,
                job.id,
                mj.rate,
                mj.seed,
                mj.id
            );
        }
        jobs.push(job);
    }
    Ok((campaign, jobs))
}

pub fn worker(args: &WorkerArgs) -> anyhow::Result<std::process::ExitCode> {
    let manifest = Manifest::read(&args.manifest).map_err(|e| anyhow::anyhow!(e))?;
    let task = match args.task {
        Some(t) => t,
        None => std::env::var("SLURM_ARRAY_TASK_ID")
            .ok()
            .and_then(|t| t.trim().parse().ok())
            .context("--task: not given, and SLURM_ARRAY_TASK_ID is not set")?,
    };
    let Some(mt) = manifest.tasks.iter().find(|t| t.task == task) else {
        bail!(
            "{}: tasks: no task {task} (the manifest has {})",
            args.manifest.display(),
            manifest.tasks.len()
        );
    };
    let (campaign, jobs) = task_jobs(&manifest, &args.manifest, mt)?;
    let mut part = campaign;
    part.jobs = jobs;
    let pool = match args.jobs {
        Some(0) => bail!("--jobs: must be at least 1, got 0"),
        Some(n) => n,
        None => std::env::var("SLURM_CPUS_PER_TASK")
            .ok()
            .and_then(|c| c.trim().parse().ok())
            .unwrap_or(manifest.cpus_per_task)
            .max(1),
    };
    let known = if mt.shard.exists() {
        Store::open_read_only(&mt.shard)?.job_progress(part.jobs.iter().map(|j| j.id.as_str()))?
    } else {
        HashMap::new()
    };
    let mut progress = ProgressFile::new(mt.progress.clone(), task, &part.jobs, &known);
    progress.write();
    let stop = super::stop_on_signal("signal: checkpointing running jobs")?;
    let options = RunOptions {
        workers: pool,
        checkpoint_every: Duration::from_secs_f64(manifest.checkpoint_every_s),
        retry_failed: false,
        invocation: Some(crate::provenance::Invocation::current(pool)),
        adaptive: false,
        shared_prefixes: true,
    };
    let mut reporter = Reporter::new(&part, false, None);
    let report = runner::run_campaign(&mt.shard, &part, &options, stop.clone(), &mut |ev| {
        reporter.handle(ev);
        progress.handle(ev);
    })?;
    errln!(
        "task {task}: {} finished, {} failed, {} interrupted in this run; {} of {} jobs were already done ({})",
        report.finished,
        report.failed.len(),
        report.interrupted,
        report.already_done,
        report.jobs,
        mt.shard.display()
    );
    if stop.load(Ordering::SeqCst) {
        return Ok(std::process::ExitCode::from(super::EXIT_INTERRUPTED));
    }
    if !report.failed.is_empty() || report.skipped_failed > 0 {
        return Ok(std::process::ExitCode::from(super::EXIT_JOBS_FAILED));
    }
    Ok(std::process::ExitCode::SUCCESS)
}

/// A submission's tasks summed for `status`.
#[derive(Default)]
struct ArrayTotals {
    jobs: usize,
    done: usize,
    failed: usize,
    cost: f64,
    cost_done: f64,
    /// Tasks Slurm has queued or running, and of them those not started.
    live: usize,
    not_started: usize,
    running: usize,
    /// The slowest running task's time left (None: not measured yet).
    eta: Option<f64>,
}

impl ArrayTotals {
    fn add(&mut self, p: &Progress) {
        self.jobs += p.jobs;
        self.done += p.done;
        self.failed += p.failed;
        self.cost += p.cost;
        self.cost_done += p.cost_done;
    }

    fn describe(&self) -> String {
        let mut text = format!(
            "all tasks: {} of {} jobs done, {} failed, work done {:.1}%; {} task(s) queued or running",
            self.done,
            self.jobs,
            self.failed,
            100.0 * self.cost_done / self.cost.max(1.0),
            self.live
        );
        if self.live > 0 && self.running == 0 {
            text.push_str("; none running yet");
        } else if self.live > 0 {
            match self.eta {
                Some(s) if self.not_started == 0 => text.push_str(&format!(
                    "; ETA {} (the slowest task at its speed)",
                    human_duration(s)
                )),
                Some(s) => text.push_str(&format!(
                    "; the running tasks need {}, then {} task(s) not started yet",
                    human_duration(s),
                    self.not_started
                )),
                None => text.push_str("; ETA not measured yet"),
            }
        }
        text
    }
}

/// The Slurm part of `sweep status` for one campaign: per submission, each
/// task's state in Slurm and what its progress file says.
pub fn status(store: &Store, campaign_id: i64, db: &Path) -> anyhow::Result<()> {
    let subs = store.submissions(campaign_id)?;
    if subs.is_empty() {
        return Ok(());
    }
    let mut notes = Vec::new();
    let mut any_progress = false;
    for sub in &subs {
        let states = states_of(sub, &mut notes);
        any_progress |= print_submission(store, sub, &states)?;
    }
    if any_progress {
        outln!(
            "the table above counts what is merged; `sweep merge --db {}` brings in what the tasks have done since",
            db.display()
        );
    }
    for n in notes {
        outln!("note: {n}");
    }
    Ok(())
}

/// One submission's table: a row per task, the totals, the failures;
/// whether any task has written its progress file.
fn print_submission(
    store: &Store,
    sub: &Submission,
    states: &BTreeMap<usize, String>,
) -> anyhow::Result<bool> {
    let per = jobs_per_task(store, sub)?;
    let id = sub.array_job_id.clone().unwrap_or_default();
    outln!(
        "Slurm array job {id}: {} task(s) of {} CPU(s), submitted {} ({})",
        sub.tasks,
        sub.cpus_per_task,
        sub.submitted_at,
        sub.dir.display()
    );
    outln!(
        "  {:<5} {:<11} {:>5} {:>5} {:>7} {:>8} {:>10} {:>10}  host",
        "task",
        "slurm",
        "jobs",
        "done",
        "failed",
        "running",
        "work done",
        "ETA"
    );
    let mut failures = Vec::new();
    let mut any_progress = false;
    let mut total = ArrayTotals {
        eta: Some(0.0),
        ..Default::default()
    };
    for (task, jobs) in per.iter().enumerate() {
        let state = states.get(&task).cloned().unwrap_or_else(|| "ended".into());
        let p = Progress::read(&sub.dir.join(format!("task-{task}.progress.json")));
        let live = slurm::is_live(&state);
        total.live += usize::from(live);
        match &p {
            Some(p) => {
                print_task_progress(task, &state, live, p, &mut total)?;
                failures.extend(p.failures.iter().map(|f| (task, f.clone())));
                any_progress = true;
            }
            None => print_task_not_started(task, &state, live, jobs, &mut total)?,
        }
    }
    outln!("  {}", total.describe());
    for (task, (job, error)) in failures {
        outln!("  failed in task {task}: {job}: {error}");
    }
    Ok(any_progress)
}

/// The row of a task that has written its progress file, added to the totals.
fn print_task_progress(
    task: usize,
    state: &str,
    live: bool,
    p: &Progress,
    total: &mut ArrayTotals,
) -> anyhow::Result<()> {
    total.add(p);
    let running = p.state == TaskState::Running && live;
    if running {
        total.running += 1;
        total.eta = match (total.eta, p.eta_seconds()) {
            (Some(a), Some(b)) => Some(a.max(b)),
            _ => None,
        };
    }
    let eta = if running {
        p.eta_seconds().map_or("?".into(), human_duration)
    } else {
        "-".into()
    };
    outln!(
        "  {:<5} {:<11} {:>5} {:>5} {:>7} {:>8} {:>9.1}% {:>10}  {} ({}, {})",
        task,
        state,
        p.jobs,
        p.done,
        p.failed,
        p.running,
        100.0 * p.cost_done / p.cost.max(1.0),
        eta,
        p.host,
        p.state,
        p.updated_at
    );
    Ok(())
}

/// The row of a task without a progress file (its planned jobs), added to the totals.
fn print_task_not_started(
    task: usize,
    state: &str,
    live: bool,
    jobs: &[TaskJob],
    total: &mut ArrayTotals,
) -> anyhow::Result<()> {
    total.jobs += jobs.len();
    total.cost += jobs.iter().map(|j| j.planned_cost).sum::<f64>();
    total.not_started += usize::from(live);
    outln!(
        "  {:<5} {:<11} {:>5} {:>5} {:>7} {:>8} {:>10} {:>10}  (not started)",
        task,
        state,
        jobs.len(),
        "-",
        "-",
        "-",
        "-",
        "-"
    );
    Ok(())
}
