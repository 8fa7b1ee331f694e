//! Slurm submissions and their shards: one database file per array task
//! (one writer per file), merged into the campaign's database by
//! `sweep merge`.
//!
//! A merge reads a shard through `ATTACH … mode=ro` inside one write
//! transaction of the campaign database, so it sees one consistent state of
//! the shard (its samples and the checkpoint they were committed with) even
//! while the task is still writing, and the campaign database changes all
//! at once or not at all. Samples are keyed by (job, step) and copied only
//! past the last step the campaign database holds; counters (wall and CPU
//! time, attempts) are added as the growth since the previous merge of the
//! same shard (`shard_merges`). Merging twice therefore adds nothing, and a
//! growing shard adds exactly what it grew by.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use rusqlite::{params, OptionalExtension, TransactionBehavior};

use super::{now_sql, write_summary, JobStatus, Result, Store, StoreError, SAMPLE_COLUMNS};
use crate::engine::MODEL_VERSION;

/// One `sweep submit --slurm` of a campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct Submission {
    pub id: i64,
    pub campaign_id: i64,
    /// Slurm's id of the array job (None while sbatch has not answered).
    pub array_job_id: Option<String>,
    /// Absolute folder of the manifest, the script, the shards and the logs.
    pub dir: PathBuf,
    pub tasks: usize,
    pub cpus_per_task: usize,
    pub submitted_at: String,
}

/// The shard database of array task `task` of a submission in `dir`.
pub fn shard_path(dir: &Path, task: usize) -> PathBuf {
    dir.join(format!("task-{task}.sqlite"))
}

/// One job of an array task, as submitted.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskJob {
    pub task: usize,
    pub job_id: String,
    /// Particle-steps still to run when it was submitted.
    pub planned_cost: f64,
}

/// What a merge of one shard did.
#[derive(Clone, Debug, PartialEq)]
pub enum MergeOutcome {
    /// The shard file does not exist (yet): the task has not started.
    Missing,
    /// The shard does not belong to this submission: nothing was taken from it.
    Refused(String),
    Merged(MergeCounts),
}

/// Counts of one shard's merge.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MergeCounts {
    /// Jobs the shard holds.
    pub jobs: usize,
    /// Samples new to the campaign database.
    pub samples: usize,
    /// Snapshots new to the campaign database.
    pub snapshots: usize,
    /// Checkpoints newer than the campaign database's.
    pub checkpoints: usize,
    pub done: usize,
    pub failed: usize,
}

/// `file:<path>?mode=ro` with the characters a URI reserves escaped.
fn read_only_uri(path: &Path) -> String {
    let mut uri = String::from("file:");
    for c in path.to_string_lossy().chars() {
        match c {
            '%' => uri.push_str("%25"),
            '?' => uri.push_str("%3f"),
            '#' => uri.push_str("%23"),
            c => uri.push(c),
        }
    }
    uri.push_str("?mode=ro");
    uri
}

impl Store {
    /// Record a submission before it is submitted (array_job_id NULL) with
    /// the jobs of each of its tasks; returns its id.
    #[allow(clippy::too_many_arguments)]
    pub fn record_submission(
        &mut self,
        campaign_id: i64,
        dir: &Path,
        tasks: usize,
        cpus_per_task: usize,
        command_line: &str,
        manifest_json: &str,
        script: &str,
        jobs: &[TaskJob],
    ) -> Result<i64> {
        self.transaction(|tx| {
            tx.execute(
                &format!(
                    "INSERT INTO slurm_submissions (campaign_id, dir, tasks, cpus_per_task, submitted_at,
                        command_line, manifest_json, script)
                     VALUES (?1, ?2, ?3, ?4, {}, ?5, ?6, ?7)",
                    now_sql()
                ),
                params![
                    campaign_id,
                    dir.display().to_string(),
                    tasks as i64,
                    cpus_per_task as i64,
                    command_line,
                    manifest_json,
                    script
                ],
            )?;
            let id = tx.last_insert_rowid();
            let mut st = tx.prepare_cached(
                "INSERT INTO slurm_task_jobs (submission_id, task, job_id, planned_cost) VALUES (?1, ?2, ?3, ?4)",
            )?;
            for j in jobs {
                st.execute(params![id, j.task as i64, j.job_id, j.planned_cost])?;
            }
            Ok(id)
        })
    }

    /// Slurm accepted the submission: its array job id.
    pub fn set_array_job_id(&self, submission_id: i64, array_job_id: &str) -> Result<()> {
        self.conn
            .execute(
                "UPDATE slurm_submissions SET array_job_id = ?2 WHERE id = ?1",
                params![submission_id, array_job_id],
            )
            .map_err(|e| self.sql(e))?;
        Ok(())
    }

    /// sbatch refused the submission: forget it.
    pub fn delete_submission(&mut self, submission_id: i64) -> Result<()> {
        self.transaction(|tx| {
            tx.execute(
                "DELETE FROM slurm_task_jobs WHERE submission_id = ?1",
                [submission_id],
            )?;
            tx.execute(
                "DELETE FROM slurm_submissions WHERE id = ?1",
                [submission_id],
            )?;
            Ok(())
        })
    }

    /// The submissions of a campaign that Slurm accepted, oldest first.
    pub fn submissions(&self, campaign_id: i64) -> Result<Vec<Submission>> {
        // Older databases have no such table: no submissions.
        if !self.has_table("slurm_submissions")? {
            return Ok(Vec::new());
        }
        let mut st = self
            .conn
            .prepare_cached(
                "SELECT id, campaign_id, array_job_id, dir, tasks, cpus_per_task, submitted_at
                 FROM slurm_submissions WHERE campaign_id = ?1 AND array_job_id IS NOT NULL ORDER BY id",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([campaign_id], |r| {
                Ok(Submission {
                    id: r.get(0)?,
                    campaign_id: r.get(1)?,
                    array_job_id: r.get(2)?,
                    dir: PathBuf::from(r.get::<_, String>(3)?),
                    tasks: r.get::<_, i64>(4)? as usize,
                    cpus_per_task: r.get::<_, i64>(5)? as usize,
                    submitted_at: r.get(6)?,
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }

    /// The jobs of each task of a submission, by task then planned cost.
    pub fn task_jobs(&self, submission_id: i64) -> Result<Vec<TaskJob>> {
        let mut st = self
            .conn
            .prepare_cached(
                "SELECT task, job_id, planned_cost FROM slurm_task_jobs WHERE submission_id = ?1
                 ORDER BY task, planned_cost DESC, job_id",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([submission_id], |r| {
                Ok(TaskJob {
                    task: r.get::<_, i64>(0)? as usize,
                    job_id: r.get(1)?,
                    planned_cost: r.get(2)?,
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }

    /// The id of the campaign revision with this spec hash, if registered.
    pub fn campaign_by_hash(&self, hash: &str) -> Result<Option<i64>> {
        self.conn
            .query_row(
                "SELECT id FROM campaigns WHERE spec_hash = ?1",
                [hash],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| self.sql(e))
    }

    fn has_table(&self, name: &str) -> Result<bool> {
        self.conn
            .query_row(
                "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = ?1",
                [name],
                |r| r.get::<_, i64>(0),
            )
            .map(|n| n > 0)
            .map_err(|e| self.sql(e))
    }

    /// The latest checkpoint of a job with its phase: (step, phase, bytes).
    pub fn checkpoint_with_phase(
        &self,
        job_id: &str,
    ) -> Result<Option<(String, super::StoredCheckpoint)>> {
        self.conn
            .query_row(
                "SELECT step, phase, bytes, checksum FROM checkpoints WHERE job_id = ?1",
                [job_id],
                |r| {
                    let bytes: Vec<u8> = r.get(2)?;
                    let sum: Option<String> = r.get(3)?;
                    let checkpoint = super::StoredCheckpoint {
                        step: r.get::<_, i64>(0)? as u64,
                        verdict: super::Verdict::of(&bytes, sum.as_deref()),
                        bytes,
                    };
                    Ok((r.get(1)?, checkpoint))
                },
            )
            .optional()
            .map_err(|e| self.sql(e))
    }

    /// Into a new shard: a job's checkpoint from the campaign database (the
    /// samples before it stay there), so that its task resumes from it. Its
    /// checksum is written with it; one stored before sweep kept checksums
    /// stays without one (unverified), never blessed by the copy.
    pub fn seed_checkpoint(
        &mut self,
        job_id: &str,
        phase: &str,
        checkpoint: &super::StoredCheckpoint,
    ) -> Result<()> {
        let progress = super::JobProgress {
            samples: &[],
            snapshots: &[],
            step: checkpoint.step,
            state: &checkpoint.bytes,
        };
        self.commit_checkpoint(job_id, progress, phase, super::JobTime::default())?;
        if checkpoint.verdict == super::Verdict::Unverified {
            self.conn
                .execute(
                    "UPDATE checkpoints SET checksum = NULL WHERE job_id = ?1",
                    [job_id],
                )
                .map_err(|e| self.sql(e))?;
        }
        Ok(())
    }

    /// Merge the shard of array task `task` of `submission`, whose jobs are
    /// `job_ids`. `live`: Slurm still runs (or will run) the task, so its
    /// running jobs are running; else they are pending (resumable).
    pub fn merge_shard(
        &mut self,
        submission: &Submission,
        task: usize,
        job_ids: &HashSet<String>,
        live: bool,
    ) -> Result<MergeOutcome> {
        let path = shard_path(&submission.dir, task);
        if !path.exists() {
            return Ok(MergeOutcome::Missing);
        }
        self.conn
            .execute("ATTACH DATABASE ?1 AS shard", [read_only_uri(&path)])
            .map_err(|source| StoreError::Sql {
                path: path.clone(),
                source,
            })?;
        let outcome = self.merge_attached(submission, task, job_ids, live, &path);
        let detached = self.conn.execute("DETACH DATABASE shard", []);
        let outcome = outcome?;
        detached.map_err(|e| self.sql(e))?;
        Ok(outcome)
    }

    fn merge_attached(
        &mut self,
        submission: &Submission,
        task: usize,
        job_ids: &HashSet<String>,
        live: bool,
        path: &Path,
    ) -> Result<MergeOutcome> {
        let main_path = self.path.clone();
        let sides = Sides {
            main: &main_path,
            shard: path,
        };
        // One write transaction: the checks read the shard's snapshot, and a
        // refusal returns before the commit (nothing changes).
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(|e| sides.main(e))?;
        // Does the shard belong here? Same schema, same campaign, same model,
        // and only jobs of this task.
        if let Some(why) = schema_refusal(&tx, sides)? {
            return Ok(MergeOutcome::Refused(why));
        }
        if let Some(why) = campaign_refusal(&tx, submission, sides)? {
            return Ok(MergeOutcome::Refused(why));
        }
        let shard_jobs = read_shard_jobs(&tx).map_err(|e| sides.shard(e))?;
        if let Some(why) = jobs_refusal(&shard_jobs, job_ids, task) {
            return Ok(MergeOutcome::Refused(why));
        }
        let mut counts = MergeCounts {
            jobs: shard_jobs.len(),
            ..Default::default()
        };
        // The shard's shared prefixes, for the jobs that started from them
        // and for later runs (a copy's checksum is checked where it is used).
        tx.execute(
            "INSERT OR IGNORE INTO main.prefixes SELECT * FROM shard.prefixes",
            [],
        )
        .map_err(|e| sides.main(e))?;
        for j in &shard_jobs {
            if let Some(why) = damage_refusal(&tx, j).map_err(|e| sides.shard(e))? {
                return Ok(MergeOutcome::Refused(why));
            }
        }
        for j in &shard_jobs {
            merge_job(&tx, submission, task, j, live, &mut counts).map_err(|e| sides.main(e))?;
        }
        tx.commit().map_err(|e| sides.main(e))?;
        Ok(MergeOutcome::Merged(counts))
    }
}

/// The two databases of a merge, to name the one an SQL error comes from.
#[derive(Clone, Copy)]
struct Sides<'a> {
    main: &'a Path,
    shard: &'a Path,
}

impl Sides<'_> {
    fn main(&self, source: rusqlite::Error) -> StoreError {
        StoreError::Sql {
            path: self.main.to_path_buf(),
            source,
        }
    }

    fn shard(&self, source: rusqlite::Error) -> StoreError {
        StoreError::Sql {
            path: self.shard.to_path_buf(),
            source,
        }
    }
}

/// Why the attached shard is not a sweep database of this schema version, if it is not.
fn schema_refusal(tx: &rusqlite::Transaction, sides: Sides) -> Result<Option<String>> {
    let is_sweep: i64 = tx
        .query_row(
            "SELECT COUNT(*) FROM shard.sqlite_master WHERE type = 'table' AND name IN ('campaigns', 'jobs', 'samples', 'checkpoints')",
            [],
            |r| r.get(0),
        )
        .map_err(|e| sides.shard(e))?;
    if is_sweep != 4 {
        return Ok(Some(
            "not a sweep database (no campaigns, jobs, samples and checkpoints tables)".into(),
        ));
    }
    let version = |schema: &str| {
        tx.query_row(&format!("PRAGMA {schema}.user_version"), [], |r| {
            r.get::<_, i64>(0)
        })
    };
    let schema = (
        version("main").map_err(|e| sides.main(e))?,
        version("shard").map_err(|e| sides.shard(e))?,
    );
    if schema.0 != schema.1 {
        return Ok(Some(format!(
            "its schema is version {} and this database's is {}: it was written by another sweep program",
            schema.1, schema.0
        )));
    }
    Ok(None)
}

/// Why the shard's campaigns are not the submission's (another spec, or
/// another model version), if they are not.
fn campaign_refusal(
    tx: &rusqlite::Transaction,
    submission: &Submission,
    sides: Sides,
) -> Result<Option<String>> {
    let hash: String = tx
        .query_row(
            "SELECT spec_hash FROM main.campaigns WHERE id = ?1",
            [submission.campaign_id],
            |r| r.get(0),
        )
        .map_err(|e| sides.main(e))?;
    let campaigns: Vec<(String, i64)> = {
        let shard_err = |e| sides.shard(e);
        let mut st = tx
            .prepare("SELECT spec_hash, model_version FROM shard.campaigns")
            .map_err(shard_err)?;
        let rows = st
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
            .map_err(shard_err)?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(shard_err)?
    };
    for (h, m) in &campaigns {
        if *m != i64::from(MODEL_VERSION) {
            return Ok(Some(format!(
                "it was run with model version {m}, this program's is {MODEL_VERSION}"
            )));
        }
        if *h != hash {
            return Ok(Some(format!(
                "it holds another campaign (spec hash {}…, this submission's is {}…)",
                &h[..h.len().min(12)],
                &hash[..hash.len().min(12)]
            )));
        }
    }
    Ok(None)
}

/// The attached shard's jobs, by id, with the step of each one's checkpoint.
fn read_shard_jobs(tx: &rusqlite::Transaction) -> rusqlite::Result<Vec<ShardJob>> {
    let mut st = tx.prepare(
        "SELECT id, model_version, status, steps, attempts, error, wall_seconds, cpu_seconds, host,
                started_at, finished_at,
                (SELECT step FROM shard.checkpoints c WHERE c.job_id = j.id)
         FROM shard.jobs j ORDER BY id",
    )?;
    let rows = st.query_map([], |r| {
        Ok(ShardJob {
            id: r.get(0)?,
            model_version: r.get(1)?,
            status: r.get(2)?,
            steps: r.get(3)?,
            attempts: r.get(4)?,
            error: r.get(5)?,
            wall_seconds: r.get(6)?,
            cpu_seconds: r.get(7)?,
            host: r.get(8)?,
            started_at: r.get(9)?,
            finished_at: r.get(10)?,
            checkpoint_step: r.get(11)?,
        })
    })?;
    rows.collect()
}

/// Why a job's rows in the shard cannot be trusted, if they cannot: its
/// checkpoint does not match its checksum, or it is done and its samples do
/// not match the hash it recorded when it finished.
fn damage_refusal(tx: &rusqlite::Transaction, j: &ShardJob) -> rusqlite::Result<Option<String>> {
    let checkpoint: Option<(Vec<u8>, Option<String>)> = tx
        .query_row(
            "SELECT bytes, checksum FROM shard.checkpoints WHERE job_id = ?1",
            [&j.id],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .optional()?;
    if let Some((bytes, sum)) = checkpoint {
        if super::Verdict::of(&bytes, sum.as_deref()) == super::Verdict::Damaged {
            return Ok(Some(format!(
                "job {}: its checkpoint does not match its checksum (the shard is damaged)",
                j.id
            )));
        }
    }
    let recorded: Option<String> = tx.query_row(
        "SELECT samples_hash FROM shard.jobs WHERE id = ?1",
        [&j.id],
        |r| r.get(0),
    )?;
    if let (JobStatus::Done, Some(h)) = (j.status, recorded) {
        if super::verify::samples_hash_in(tx, "shard", &j.id)? != h {
            return Ok(Some(format!(
                "job {}: its samples do not match the hash it recorded when it finished (the shard is damaged)",
                j.id
            )));
        }
    }
    Ok(None)
}

/// Why the shard's jobs are not this task's (a job the manifest gives to no
/// task of it, or run with another model version), if they are not.
fn jobs_refusal(shard_jobs: &[ShardJob], job_ids: &HashSet<String>, task: usize) -> Option<String> {
    for j in shard_jobs {
        if !job_ids.contains(&j.id) {
            return Some(format!(
                "it holds job {} which the manifest does not give to task {task}",
                j.id
            ));
        }
        if j.model_version != i64::from(MODEL_VERSION) {
            return Some(format!(
                "its job {} was run with model version {}, this program's is {MODEL_VERSION}",
                j.id, j.model_version
            ));
        }
    }
    None
}

/// Merge one job of the attached shard into the main database: its new
/// samples, snapshots and newer checkpoint, then its row.
fn merge_job(
    tx: &rusqlite::Transaction,
    submission: &Submission,
    task: usize,
    j: &ShardJob,
    live: bool,
    counts: &mut MergeCounts,
) -> rusqlite::Result<()> {
    let main_status: JobStatus =
        tx.query_row("SELECT status FROM main.jobs WHERE id = ?1", [&j.id], |r| {
            r.get(0)
        })?;
    let added = copy_samples(tx, j)?;
    counts.samples += added;
    counts.snapshots += super::snapshots::copy_from_shard(tx, &j.id)?;
    if copy_newer_checkpoint(tx, j)? {
        counts.checkpoints += 1;
    }
    let status = merge_job_row(tx, submission, task, j, live, main_status, added)?;
    match status {
        JobStatus::Done => counts.done += 1,
        JobStatus::Failed => counts.failed += 1,
        _ => {}
    }
    Ok(())
}

/// Copy the shard's samples of a job past the last step the main database
/// holds; how many.
fn copy_samples(tx: &rusqlite::Transaction, j: &ShardJob) -> rusqlite::Result<usize> {
    let columns = SAMPLE_COLUMNS.join(", ");
    let last_sample: i64 = tx.query_row(
        "SELECT COALESCE(MAX(step), -1) FROM main.samples WHERE job_id = ?1",
        [&j.id],
        |r| r.get(0),
    )?;
    tx.execute(
        &format!(
            "INSERT OR IGNORE INTO main.samples ({columns}) SELECT {columns} FROM shard.samples
             WHERE job_id = ?1 AND step > ?2"
        ),
        params![j.id, last_sample],
    )
}

/// Copy the shard's checkpoint of a job when it is newer than the main
/// database's; whether it was.
fn copy_newer_checkpoint(tx: &rusqlite::Transaction, j: &ShardJob) -> rusqlite::Result<bool> {
    let main_checkpoint: Option<i64> = tx
        .query_row(
            "SELECT step FROM main.checkpoints WHERE job_id = ?1",
            [&j.id],
            |r| r.get(0),
        )
        .optional()?;
    let Some(step) = j.checkpoint_step else {
        return Ok(false);
    };
    if main_checkpoint.is_some_and(|m| step <= m) {
        return Ok(false);
    }
    tx.execute(
        "INSERT OR REPLACE INTO main.checkpoints (job_id, step, phase, bytes, checksum, created_at)
         SELECT job_id, step, phase, bytes, checksum, created_at FROM shard.checkpoints WHERE job_id = ?1",
        [&j.id],
    )?;
    Ok(true)
}

/// A job's row in the main database after a merge: counters added as their
/// growth since this shard's last merge (`shard_merges`), the shard's status
/// unless the job is already done (a running job of a task Slurm no longer
/// runs is pending), the summary of a done job that changed; and what was
/// merged, for the next merge. Returns the job's status.
fn merge_job_row(
    tx: &rusqlite::Transaction,
    submission: &Submission,
    task: usize,
    j: &ShardJob,
    live: bool,
    main_status: JobStatus,
    samples_added: usize,
) -> rusqlite::Result<JobStatus> {
    let before: (i64, i64, f64, f64) = tx
        .query_row(
            "SELECT steps, attempts, wall_seconds, cpu_seconds FROM main.shard_merges
             WHERE submission_id = ?1 AND task = ?2 AND job_id = ?3",
            params![submission.id, task as i64, j.id],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?)),
        )
        .optional()?
        .unwrap_or((0, 0, 0.0, 0.0));
    // What the shard did since its last merge.
    let (attempts, wall, cpu) = (
        (j.attempts - before.1).max(0),
        (j.wall_seconds - before.2).max(0.0),
        (j.cpu_seconds - before.3).max(0.0),
    );
    let status = match (main_status, j.status) {
        (JobStatus::Done, _) => JobStatus::Done,
        (_, JobStatus::Running) if !live => JobStatus::Pending,
        (_, s) => s,
    };
    tx.execute(
        "UPDATE main.jobs SET steps = MAX(steps, ?2), attempts = attempts + ?3,
            wall_seconds = wall_seconds + ?4, cpu_seconds = cpu_seconds + ?5,
            host = COALESCE(?6, host), started_at = COALESCE(started_at, ?7)
         WHERE id = ?1",
        params![j.id, j.steps, attempts, wall, cpu, j.host, j.started_at],
    )?;
    if main_status != JobStatus::Done {
        let terminal = matches!(status, JobStatus::Done | JobStatus::Failed);
        tx.execute(
            "UPDATE main.jobs SET status = ?2,
                error = CASE WHEN ?2 = 'failed' THEN ?3 WHEN ?2 = 'done' THEN NULL ELSE error END,
                finished_at = CASE WHEN ?4 THEN ?5 ELSE finished_at END
             WHERE id = ?1",
            params![j.id, status.as_sql(), j.error, terminal, j.finished_at],
        )?;
    }
    // Which shared prefix the job started from (the prefixes came first), so
    // that its summary charges it.
    tx.execute(
        "UPDATE main.jobs SET prefix_id = COALESCE((SELECT prefix_id FROM shard.jobs WHERE id = ?1), prefix_id)
         WHERE id = ?1",
        [&j.id],
    )?;
    // A done job's summary reads all its samples and its time: again
    // when it has just become done, or either grew.
    let changed = main_status != JobStatus::Done || samples_added > 0 || wall > 0.0 || cpu > 0.0;
    if status == JobStatus::Done && changed {
        write_summary(tx, &j.id)?;
        tx.execute(
            "UPDATE main.jobs SET samples_hash = ?2 WHERE id = ?1",
            params![j.id, super::verify::samples_hash(tx, &j.id)?],
        )?;
    }
    tx.execute(
        &format!(
            "INSERT INTO main.shard_merges (submission_id, task, job_id, status, steps, attempts, wall_seconds,
                cpu_seconds, merged_at)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, {})
             ON CONFLICT (submission_id, task, job_id) DO UPDATE SET status = excluded.status,
                steps = excluded.steps, attempts = excluded.attempts, wall_seconds = excluded.wall_seconds,
                cpu_seconds = excluded.cpu_seconds, merged_at = excluded.merged_at",
            now_sql()
        ),
        params![
            submission.id,
            task as i64,
            j.id,
            j.status.as_sql(),
            j.steps.max(before.0),
            j.attempts.max(before.1),
            j.wall_seconds.max(before.2),
            j.cpu_seconds.max(before.3)
        ],
    )?;
    Ok(status)
}

/// A job row of a shard.
struct ShardJob {
    id: String,
    model_version: i64,
    status: JobStatus,
    steps: i64,
    attempts: i64,
    error: Option<String>,
    wall_seconds: f64,
    cpu_seconds: f64,
    host: Option<String>,
    started_at: Option<String>,
    finished_at: Option<String>,
    checkpoint_step: Option<i64>,
}
