//! The only place that speaks SQL: opening databases (pragmas, migrations),
//! registering campaigns and jobs, committing checkpoints, and the queries of
//! `status` and `query`.
//!
//! Every write that must be atomic is one transaction: the samples since the
//! last checkpoint, the checkpoint and the job's status commit together, so a
//! crash at any instant leaves a consistent database.

use std::path::{Path, PathBuf};

use rusqlite::{params, Connection, OpenFlags, OptionalExtension};
use rusqlite_migration::{Migrations, M};

pub mod analysis;
pub mod compare;
pub mod lock;
pub mod lookup;
pub mod prefixes;
pub mod query;
pub mod report;
pub mod shards;
pub mod snapshots;
pub mod verify;

/// The checksum a stored state carries: BLAKE3 of its bytes, hex.
pub(crate) fn checksum(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}

/// What a stored state's checksum says of its bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// They match the checksum written with them.
    Verified,
    /// Written before sweep kept checksums: nothing to check them against.
    Unverified,
    /// They do not match: never restored.
    Damaged,
}

impl Verdict {
    /// The verdict on `bytes` stored with `sum` (None: no checksum).
    pub fn of(bytes: &[u8], sum: Option<&str>) -> Verdict {
        match sum {
            None => Verdict::Unverified,
            Some(s) if s == checksum(bytes) => Verdict::Verified,
            Some(_) => Verdict::Damaged,
        }
    }
}

/// A job's stored checkpoint and what its checksum says.
#[derive(Clone, Debug)]
pub struct StoredCheckpoint {
    pub step: u64,
    pub bytes: Vec<u8>,
    pub verdict: Verdict,
}

/// A finite value, or SQL NULL (NaN and ±∞ are not stored as numbers).
fn fin(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

use crate::engine::{Sample, MODEL_VERSION};
use crate::sweep::{Campaign, Job};

/// The schema's migrations, applied in order at open; append-only.
const MIGRATION_SQL: [&str; 11] = [
    include_str!("../../migrations/0001_initial.sql"),
    include_str!("../../migrations/0002_analysis.sql"),
    include_str!("../../migrations/0003_variants.sql"),
    include_str!("../../migrations/0004_provenance.sql"),
    include_str!("../../migrations/0005_sliding.sql"),
    include_str!("../../migrations/0006_ledger.sql"),
    include_str!("../../migrations/0007_slurm.sql"),
    include_str!("../../migrations/0008_snapshots.sql"),
    include_str!("../../migrations/0009_prefixes.sql"),
    include_str!("../../migrations/0010_checksums.sql"),
    include_str!("../../migrations/0011_verifications.sql"),
];

/// The schema, applied in order at open; append-only.
pub fn migrations() -> Migrations<'static> {
    Migrations::new(MIGRATION_SQL.iter().map(|sql| M::up(sql)).collect())
}

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{path}: {}", sql_error_text(source))]
    Sql {
        path: PathBuf,
        source: rusqlite::Error,
    },
    #[error("{path}: migration failed: {source}")]
    Migration {
        path: PathBuf,
        source: rusqlite_migration::Error,
    },
    #[error("{path}: {message}")]
    Other { path: PathBuf, message: String },
    /// Another process holds the database's lock (or the lock file cannot be made).
    #[error(transparent)]
    Lock(#[from] lock::LockError),
}

pub type Result<T> = std::result::Result<T, StoreError>;

/// SQLite's words for an error, and what to do where the cause is the
/// machine's (a full disk): every write is a transaction, so what was stored
/// before the failing one is intact and a rerun resumes from it.
fn sql_error_text(e: &rusqlite::Error) -> String {
    match e.sqlite_error_code() {
        Some(rusqlite::ErrorCode::DiskFull) => format!(
            "{e}: the file system holding it is full. What was stored before is intact; free space and run the same command again to resume"
        ),
        _ => e.to_string(),
    }
}

/// Where a job stands; stored as text (`pending`, `running`, `done`, `failed`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JobStatus {
    Pending,
    Running,
    Done,
    Failed,
}

impl JobStatus {
    pub fn as_sql(self) -> &'static str {
        match self {
            JobStatus::Pending => "pending",
            JobStatus::Running => "running",
            JobStatus::Done => "done",
            JobStatus::Failed => "failed",
        }
    }

    pub fn parse(text: &str) -> Option<JobStatus> {
        [
            JobStatus::Pending,
            JobStatus::Running,
            JobStatus::Done,
            JobStatus::Failed,
        ]
        .into_iter()
        .find(|s| s.as_sql() == text)
    }
}

impl rusqlite::types::FromSql for JobStatus {
    fn column_result(v: rusqlite::types::ValueRef<'_>) -> rusqlite::types::FromSqlResult<Self> {
        let text = v.as_str()?;
        JobStatus::parse(text).ok_or_else(|| {
            rusqlite::types::FromSqlError::Other(format!("unknown job status {text:?}").into())
        })
    }
}

/// A job as the store sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct JobRow {
    pub id: String,
    pub variant: String,
    pub rate: String,
    pub seed: u64,
    pub status: JobStatus,
    pub attempts: u32,
    pub error: Option<String>,
    pub steps: u64,
    pub total_steps: u64,
    pub cost: f64,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    /// N, the particles of the job.
    pub particles: usize,
    /// What was found wrong with its stored state, and done (`jobs.integrity`).
    pub integrity: Option<String>,
}

impl JobRow {
    /// "rate seed S" or "[variant] rate seed S".
    pub fn label(&self) -> String {
        crate::sweep::job_label(&self.variant, &self.rate, self.seed)
    }

    /// Steps done (at the last checkpoint) times N.
    pub fn particle_steps_done(&self) -> f64 {
        self.steps as f64 * self.particles as f64
    }

    /// The whole job's steps times N.
    pub fn particle_steps_total(&self) -> f64 {
        self.total_steps as f64 * self.particles as f64
    }
}

/// A current campaign: id, name, spec path.
#[derive(Clone, Debug, PartialEq)]
pub struct CampaignRow {
    pub id: i64,
    pub name: String,
    pub spec_path: String,
    /// The spec as resolved when it was registered.
    pub resolved_json: String,
    /// Earlier revisions of the same campaign (same name, another spec).
    pub older_revisions: u64,
}

/// Per-variant and per-rate counts of one campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct RateProgress {
    pub variant: String,
    pub rate: String,
    pub jobs: u64,
    pub done: u64,
    pub running: u64,
    pub pending: u64,
    pub failed: u64,
    pub cost: f64,
    pub cost_done: f64,
    pub wall_seconds: f64,
}

/// A connection to a campaign database.
pub struct Store {
    conn: Connection,
    path: PathBuf,
    /// The database's lock, for a store that writes ([`Store::open_locked`]);
    /// after the connection, so that it is released after the connection closes.
    _lock: Option<lock::CampaignLock>,
}

pub(super) fn now_sql() -> &'static str {
    "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')"
}

impl Store {
    /// Open (creating it and its folder if needed) for reading and writing:
    /// WAL, synchronous = NORMAL, foreign keys, migrations to the latest.
    /// Open (or create) the database at `path` to write, under its lock
    /// (`<db>.lock`, held as long as the store lives): the one way to a
    /// read-write connection of a database that others may open too, so that
    /// it has one writer. Fails with [`StoreError::Lock`] while another
    /// process holds it.
    pub fn open_locked(path: &Path) -> Result<Store> {
        let held = lock::CampaignLock::acquire(path)?;
        let mut store = Store::open(path)?;
        store._lock = Some(held);
        Ok(store)
    }

    /// The pid of the process writing to the database at `path`, if any (see
    /// [`lock::holder`]): takes nothing, writes nothing.
    pub fn writer(path: &Path) -> Option<String> {
        lock::holder(path)
    }

    /// Open (or create) a database without its lock: only for a file no
    /// other process can know of yet (a shard being seeded), and inside
    /// [`Store::open_locked`].
    pub(crate) fn open(path: &Path) -> Result<Store> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| StoreError::Other {
                path: path.to_path_buf(),
                message: format!("cannot create folder {}: {e}", dir.display()),
            })?;
        }
        let sql = |source| StoreError::Sql {
            path: path.to_path_buf(),
            source,
        };
        let mut conn = Connection::open(path).map_err(sql)?;
        let mode: String = conn
            .pragma_update_and_check(None, "journal_mode", "WAL", |r| r.get(0))
            .map_err(sql)?;
        if !mode.eq_ignore_ascii_case("wal") {
            return Err(StoreError::Other {
                path: path.to_path_buf(),
                message: format!("cannot switch to WAL journal mode (got {mode})"),
            });
        }
        conn.pragma_update(None, "synchronous", "NORMAL")
            .map_err(sql)?;
        conn.pragma_update(None, "foreign_keys", "ON")
            .map_err(sql)?;
        conn.busy_timeout(std::time::Duration::from_secs(10))
            .map_err(sql)?;
        migrations()
            .to_latest(&mut conn)
            .map_err(|source| StoreError::Migration {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Store {
            conn,
            path: path.to_path_buf(),
            _lock: None,
        })
    }

    /// Open an existing database read-only: SQLite itself refuses every write.
    pub fn open_read_only(path: &Path) -> Result<Store> {
        if !path.exists() {
            return Err(StoreError::Other {
                path: path.to_path_buf(),
                message: "no such database (run `sweep run SPEC` first, or give --db)".into(),
            });
        }
        let sql = |source| StoreError::Sql {
            path: path.to_path_buf(),
            source,
        };
        let open = || {
            Connection::open_with_flags(
                path,
                OpenFlags::SQLITE_OPEN_READ_ONLY
                    | OpenFlags::SQLITE_OPEN_URI
                    | OpenFlags::SQLITE_OPEN_NO_MUTEX,
            )
            .map_err(sql)
        };
        let mut conn = open()?;
        // A database of an older schema (an earlier sweep wrote it) is
        // brought up to date first, under its lock (the migrations only add),
        // so that every read-only command reads the schema it knows.
        let version: i64 = conn
            .pragma_query_value(None, "user_version", |r| r.get(0))
            .map_err(sql)?;
        if version < MIGRATION_SQL.len() as i64 {
            drop(conn);
            drop(Store::open_locked(path)?);
            conn = open()?;
        }
        conn.pragma_update(None, "query_only", "ON").map_err(sql)?;
        conn.busy_timeout(std::time::Duration::from_secs(10))
            .map_err(sql)?;
        Ok(Store {
            conn,
            path: path.to_path_buf(),
            _lock: None,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Run `f` in one transaction, committed if it succeeds.
    fn transaction<T>(
        &mut self,
        f: impl FnOnce(&rusqlite::Transaction) -> rusqlite::Result<T>,
    ) -> Result<T> {
        let path = self.path.clone();
        let sql = |source| StoreError::Sql {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(sql)?;
        let out = f(&tx).map_err(sql)?;
        tx.commit().map_err(sql)?;
        Ok(out)
    }

    fn sql(&self, source: rusqlite::Error) -> StoreError {
        StoreError::Sql {
            path: self.path.clone(),
            source,
        }
    }

    /// Record a campaign revision, its variants and its jobs (idempotent),
    /// and make it the campaign's current revision; returns its id. Jobs
    /// already stored (same id) keep their status and results.
    pub fn register(&mut self, campaign: &Campaign) -> Result<i64> {
        self.transaction(|tx| {
            tx.execute(
                &format!(
                    "INSERT OR IGNORE INTO campaigns (name, spec_path, spec_text, resolved_json, spec_hash, created_at, program_version, model_version, build_id)
                     VALUES (?1, ?2, ?3, ?4, ?5, {}, ?6, ?7, ?8)",
                    now_sql()
                ),
                params![
                    campaign.spec.name,
                    campaign.file.display().to_string(),
                    campaign.text,
                    campaign.resolved_json,
                    campaign.hash,
                    env!("CARGO_PKG_VERSION"),
                    MODEL_VERSION,
                    crate::provenance::build_id()
                ],
            )?;
            let id: i64 = tx.query_row(
                "SELECT id FROM campaigns WHERE spec_hash = ?1",
                [&campaign.hash],
                |r| r.get(0),
            )?;
            tx.execute(
                "UPDATE campaigns SET registered_seq = (SELECT MAX(registered_seq) + 1 FROM campaigns) WHERE id = ?1",
                [id],
            )?;
            let mut variant = tx.prepare_cached(
                "INSERT OR IGNORE INTO variants (campaign_id, variant, position, assignments_json) VALUES (?1, ?2, ?3, ?4)",
            )?;
            for v in &campaign.variants {
                let assignments: serde_json::Map<String, serde_json::Value> =
                    v.assignments.iter().cloned().collect();
                variant.execute(params![
                    id,
                    v.label,
                    v.index as i64,
                    serde_json::Value::Object(assignments).to_string()
                ])?;
            }
            insert_jobs(tx, id, &campaign.jobs)?;
            Ok(id)
        })
    }

    /// Record an invocation that writes to this database (`command`: run,
    /// analyze, compare, plot), for the campaign it concerns.
    pub fn record_invocation(
        &self,
        campaign_id: Option<i64>,
        command: &str,
        inv: &crate::provenance::Invocation,
    ) -> Result<()> {
        self.conn
            .execute(
                &format!(
                    "INSERT INTO invocations (at, campaign_id, command, command_line, program_version, build_id, host, pool, pid)
                     VALUES ({}, ?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                    now_sql()
                ),
                params![
                    campaign_id,
                    command,
                    inv.command_line,
                    inv.program_version,
                    inv.build_id,
                    inv.host,
                    inv.pool as i64,
                    inv.pid as i64
                ],
            )
            .map_err(|e| self.sql(e))?;
        Ok(())
    }

    /// Add jobs to a registered campaign (the later batches of an adaptive rate).
    pub fn add_jobs(&mut self, campaign_id: i64, jobs: &[Job]) -> Result<()> {
        self.transaction(|tx| insert_jobs(tx, campaign_id, jobs))
    }

    /// Jobs left `running` by a process that died are pending again (the
    /// caller holds the campaign lock, so no live process runs them).
    pub fn reset_running(&self) -> Result<usize> {
        self.conn
            .execute(
                "UPDATE jobs SET status = 'pending' WHERE status = 'running'",
                [],
            )
            .map_err(|e| self.sql(e))
    }

    /// The jobs of a campaign.
    pub fn jobs(&self, campaign_id: i64) -> Result<Vec<JobRow>> {
        let mut st = self
            .conn
            .prepare_cached(
                "SELECT j.id, cj.variant, cj.rate, j.seed, j.status, j.attempts, j.error, j.steps, j.total_steps, j.cost,
                        j.wall_seconds, j.cpu_seconds, j.particles, j.integrity
                 FROM campaign_jobs cj JOIN jobs j ON j.id = cj.job_id
                 LEFT JOIN variants v ON v.campaign_id = cj.campaign_id AND v.variant = cj.variant
                 WHERE cj.campaign_id = ?1 ORDER BY v.position, cj.rate, j.seed",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([campaign_id], |r| {
                Ok(JobRow {
                    id: r.get(0)?,
                    variant: r.get(1)?,
                    rate: r.get(2)?,
                    seed: r.get::<_, i64>(3)? as u64,
                    status: r.get(4)?,
                    attempts: r.get(5)?,
                    error: r.get(6)?,
                    steps: r.get::<_, i64>(7)? as u64,
                    total_steps: r.get::<_, i64>(8)? as u64,
                    cost: r.get(9)?,
                    wall_seconds: r.get(10)?,
                    cpu_seconds: r.get(11)?,
                    particles: r.get::<_, i64>(12)? as usize,
                    integrity: r.get(13)?,
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }

    /// The campaign registered last (its current revision), if any.
    pub fn latest_campaign(&self) -> Result<Option<(i64, String)>> {
        self.conn
            .query_row(
                "SELECT id, name FROM campaigns ORDER BY registered_seq DESC, id DESC LIMIT 1",
                [],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .optional()
            .map_err(|e| self.sql(e))
    }

    /// Status and steps done of each of these jobs that the database holds.
    pub fn job_progress<'a>(
        &self,
        ids: impl IntoIterator<Item = &'a str>,
    ) -> Result<std::collections::HashMap<String, (JobStatus, u64)>> {
        let mut st = self
            .conn
            .prepare_cached("SELECT status, steps FROM jobs WHERE id = ?1")
            .map_err(|e| self.sql(e))?;
        let mut out = std::collections::HashMap::new();
        for id in ids {
            let row = st
                .query_row([id], |r| Ok((r.get(0)?, r.get::<_, i64>(1)? as u64)))
                .optional()
                .map_err(|e| self.sql(e))?;
            if let Some(row) = row {
                out.insert(id.to_string(), row);
            }
        }
        Ok(out)
    }

    /// A job's status, if the job is stored.
    pub fn job_status(&self, job_id: &str) -> Result<Option<JobStatus>> {
        self.conn
            .query_row("SELECT status FROM jobs WHERE id = ?1", [job_id], |r| {
                r.get(0)
            })
            .optional()
            .map_err(|e| self.sql(e))
    }

    /// The latest checkpoint of a job, with what its checksum says.
    pub fn checkpoint(&self, job_id: &str) -> Result<Option<StoredCheckpoint>> {
        Ok(self.checkpoint_with_phase(job_id)?.map(|(_, c)| c))
    }

    /// One transaction: a job whose stored state did not verify starts
    /// again. Its samples, snapshots and checkpoint go, its steps return to
    /// zero, and its row says why (`jobs.integrity`).
    pub fn discard_progress(&mut self, job_id: &str, why: &str) -> Result<()> {
        self.transaction(|tx| {
            for table in ["samples", "snapshots", "checkpoints"] {
                tx.execute(&format!("DELETE FROM {table} WHERE job_id = ?1"), [job_id])?;
            }
            tx.execute(
                &format!(
                    "UPDATE jobs SET steps = 0, wall_seconds = 0, cpu_seconds = 0, prefix_id = NULL,
                        integrity = {} || ' ' || ?2 WHERE id = ?1",
                    now_sql()
                ),
                params![job_id, why],
            )?;
            Ok(())
        })
    }

    /// Mark a job running on `host` (one more attempt when it starts afresh or
    /// was failed).
    pub fn mark_running(&self, job_id: &str, host: &str, new_attempt: bool) -> Result<()> {
        self.conn
            .execute(
                &format!(
                    "UPDATE jobs SET status = 'running', host = ?2, error = NULL,
                        attempts = attempts + ?3, started_at = COALESCE(started_at, {})
                     WHERE id = ?1",
                    now_sql()
                ),
                params![job_id, host, new_attempt as i64],
            )
            .map_err(|e| self.sql(e))?;
        Ok(())
    }

    /// One transaction: the samples since the last checkpoint, the checkpoint,
    /// the steps done and the wall time spent.
    pub fn commit_checkpoint(
        &mut self,
        job_id: &str,
        progress: JobProgress,
        phase: &str,
        time: JobTime,
    ) -> Result<()> {
        self.transaction(|tx| {
            write_progress(tx, job_id, &progress, phase)?;
            tx.execute(
                "UPDATE jobs SET steps = ?2, wall_seconds = wall_seconds + ?3, cpu_seconds = cpu_seconds + ?4 WHERE id = ?1",
                params![job_id, progress.step as i64, time.wall_seconds, time.cpu_seconds],
            )?;
            Ok(())
        })
    }

    /// One transaction: the last samples and snapshots, the final state,
    /// status done, and the job's summary computed from all its samples.
    pub fn finish_job(&mut self, job_id: &str, progress: JobProgress, time: JobTime) -> Result<()> {
        self.transaction(|tx| {
            write_progress(tx, job_id, &progress, "done")?;
            tx.execute(
                &format!(
                    "UPDATE jobs SET status = 'done', steps = ?2, wall_seconds = wall_seconds + ?3,
                    cpu_seconds = cpu_seconds + ?4, finished_at = {}, error = NULL WHERE id = ?1",
                    now_sql()
                ),
                params![
                    job_id,
                    progress.step as i64,
                    time.wall_seconds,
                    time.cpu_seconds
                ],
            )?;
            write_summary(tx, job_id)?;
            tx.execute(
                "UPDATE jobs SET samples_hash = ?2 WHERE id = ?1",
                params![job_id, verify::samples_hash(tx, job_id)?],
            )?;
            Ok(())
        })
    }

    /// Mark a job failed with its message; its last checkpoint stays, so a
    /// retry resumes from there.
    pub fn fail_job(&self, job_id: &str, error: &str, time: JobTime) -> Result<()> {
        self.conn
            .execute(
                &format!(
                    "UPDATE jobs SET status = 'failed', error = ?2, wall_seconds = wall_seconds + ?3,
                        cpu_seconds = cpu_seconds + ?4, finished_at = {} WHERE id = ?1",
                    now_sql()
                ),
                params![job_id, error, time.wall_seconds, time.cpu_seconds],
            )
            .map_err(|e| self.sql(e))?;
        Ok(())
    }

    /// Put an interrupted job back to pending (its checkpoint is committed).
    pub fn mark_pending(&self, job_id: &str) -> Result<()> {
        self.conn
            .execute(
                "UPDATE jobs SET status = 'pending' WHERE id = ?1 AND status = 'running'",
                [job_id],
            )
            .map_err(|e| self.sql(e))?;
        Ok(())
    }

    /// The current revision of every campaign, in the order first registered.
    pub fn current_campaigns(&self) -> Result<Vec<CampaignRow>> {
        let mut st = self
            .conn
            .prepare(
                "SELECT c.id, c.name, c.spec_path, c.resolved_json,
                        (SELECT COUNT(*) FROM campaigns o WHERE o.name = c.name AND o.id <> c.id)
                 FROM current_campaigns c
                 ORDER BY (SELECT MIN(f.id) FROM campaigns f WHERE f.name = c.name)",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([], |r| {
                Ok(CampaignRow {
                    id: r.get(0)?,
                    name: r.get(1)?,
                    spec_path: r.get(2)?,
                    resolved_json: r.get(3)?,
                    older_revisions: r.get::<_, i64>(4)? as u64,
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }

    /// The labels of a campaign's variants, in the spec's order.
    pub fn variants(&self, campaign_id: i64) -> Result<Vec<String>> {
        let mut st = self
            .conn
            .prepare_cached("SELECT variant FROM variants WHERE campaign_id = ?1 ORDER BY position")
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([campaign_id], |r| r.get(0))
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }

    /// Progress of a campaign per variant (spec order) and rate (fastest first).
    pub fn progress(&self, campaign_id: i64) -> Result<Vec<RateProgress>> {
        let mut st = self
            .conn
            .prepare_cached(
                "SELECT cj.variant, cj.rate, COUNT(*),
                    SUM(j.status = 'done'), SUM(j.status = 'running'), SUM(j.status = 'pending'), SUM(j.status = 'failed'),
                    SUM(j.cost),
                    SUM(CASE WHEN j.status = 'done' THEN j.cost ELSE j.cost * j.steps / MAX(j.total_steps, 1) END),
                    SUM(j.wall_seconds)
                 FROM campaign_jobs cj JOIN jobs j ON j.id = cj.job_id
                 LEFT JOIN variants v ON v.campaign_id = cj.campaign_id AND v.variant = cj.variant
                 WHERE cj.campaign_id = ?1 GROUP BY cj.variant, cj.rate
                 ORDER BY MIN(v.position), MIN(j.strain_per_step) DESC",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([campaign_id], |r| {
                Ok(RateProgress {
                    variant: r.get(0)?,
                    rate: r.get(1)?,
                    jobs: r.get::<_, i64>(2)? as u64,
                    done: r.get::<_, i64>(3)? as u64,
                    running: r.get::<_, i64>(4)? as u64,
                    pending: r.get::<_, i64>(5)? as u64,
                    failed: r.get::<_, i64>(6)? as u64,
                    cost: r.get(7)?,
                    cost_done: r.get(8)?,
                    wall_seconds: r.get(9)?,
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }
}

/// What a job commits at a checkpoint: the samples and snapshots since the
/// previous one, and its state at `step` to resume from.
#[derive(Clone, Copy, Debug)]
pub struct JobProgress<'a> {
    pub samples: &'a [Sample],
    pub snapshots: &'a [snapshots::SnapshotRecord],
    pub step: u64,
    /// The engine's checkpoint bytes.
    pub state: &'a [u8],
}

/// Time a job spent since its last commit: wall clock, and the CPU time of
/// the worker thread that ran it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JobTime {
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
}

/// Inside a transaction: the jobs (kept if already stored) and their links to
/// the campaign under their variant and rate.
fn insert_jobs(tx: &rusqlite::Transaction, campaign_id: i64, jobs: &[Job]) -> rusqlite::Result<()> {
    let mut job = tx.prepare_cached(
        "INSERT OR IGNORE INTO jobs (id, strain_per_step, seed, particles, params_json, model_version, total_steps, cost)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
    )?;
    let mut link = tx.prepare_cached(
        "INSERT INTO campaign_jobs (campaign_id, job_id, rate, variant) VALUES (?1, ?2, ?3, ?4)
         ON CONFLICT (campaign_id, job_id) DO UPDATE SET rate = excluded.rate, variant = excluded.variant",
    )?;
    for j in jobs {
        job.execute(params![
            j.id,
            j.params.strain_per_step,
            j.seed as i64,
            j.params.particles as i64,
            serde_json::to_string(&j.params).expect("params serialise"),
            MODEL_VERSION,
            j.total_steps as i64,
            j.cost
        ])?;
        link.execute(params![campaign_id, j.id, j.rate, j.variant])?;
    }
    Ok(())
}

/// A job's summary row as computed from its samples, for every job (filter
/// by `job_id`). Its times are those of the job computed whole: a job
/// started from a shared prefix is charged what the prefix cost its source job.
pub(super) const SUMMARY_SELECT: &str = "SELECT j.id AS job_id,
    (SELECT pressure_mpa FROM samples WHERE job_id = j.id AND phase = 'compression' ORDER BY step DESC LIMIT 1)
        AS pressure_end_compression_mpa,
    (SELECT pressure_mpa FROM samples WHERE job_id = j.id AND phase = 'post_relax' ORDER BY step DESC LIMIT 1)
        AS pressure_end_relaxation_mpa,
    (SELECT MAX(pressure_mpa) FROM samples WHERE job_id = j.id) AS peak_pressure_mpa,
    (SELECT density FROM samples WHERE job_id = j.id ORDER BY step DESC LIMIT 1) AS final_density,
    (SELECT coordination FROM samples WHERE job_id = j.id ORDER BY step DESC LIMIT 1) AS final_coordination,
    (SELECT bonds FROM samples WHERE job_id = j.id ORDER BY step DESC LIMIT 1) AS final_bonds,
    j.wall_seconds + COALESCE(p.wall_seconds, 0) AS wall_seconds,
    (j.wall_seconds + COALESCE(p.wall_seconds, 0)) * 1e9 / MAX(j.steps * j.particles, 1) AS ns_per_particle_step,
    j.cpu_seconds + COALESCE(p.cpu_seconds, 0) AS cpu_seconds,
    (j.cpu_seconds + COALESCE(p.cpu_seconds, 0)) * 1e9 / MAX(j.steps * j.particles, 1) AS cpu_ns_per_particle_step
 FROM jobs j LEFT JOIN prefixes p ON p.id = j.prefix_id";

/// Inside a transaction: a finished job's summary, from all its samples
/// ([`SUMMARY_SELECT`]).
fn write_summary(tx: &rusqlite::Transaction, job_id: &str) -> rusqlite::Result<()> {
    tx.execute(
        &format!(
            "INSERT OR REPLACE INTO job_summaries (job_id, pressure_end_compression_mpa, pressure_end_relaxation_mpa,
                peak_pressure_mpa, final_density, final_coordination, final_bonds, wall_seconds, ns_per_particle_step,
                cpu_seconds, cpu_ns_per_particle_step)
             SELECT * FROM ({SUMMARY_SELECT}) WHERE job_id = ?1"
        ),
        [job_id],
    )?;
    Ok(())
}

/// Inside a transaction: the samples since the last checkpoint and the new
/// checkpoint (replacing the previous one).
fn write_progress(
    tx: &rusqlite::Transaction,
    job_id: &str,
    progress: &JobProgress,
    phase: &str,
) -> rusqlite::Result<()> {
    insert_samples(tx, job_id, progress.samples)?;
    snapshots::insert_snapshots(tx, job_id, progress.snapshots)?;
    tx.execute(
        &format!(
            "INSERT INTO checkpoints (job_id, step, phase, bytes, checksum, created_at) VALUES (?1, ?2, ?3, ?4, ?5, {})
             ON CONFLICT (job_id) DO UPDATE SET step = excluded.step, phase = excluded.phase,
                bytes = excluded.bytes, checksum = excluded.checksum, created_at = excluded.created_at",
            now_sql()
        ),
        params![job_id, progress.step as i64, phase, progress.state, checksum(progress.state)],
    )?;
    Ok(())
}

/// The columns of a sample row, in the order `insert_samples` binds them
/// (and `sweep merge` copies them between databases).
pub(crate) const SAMPLE_COLUMNS: [&str; 29] = [
    "job_id",
    "step",
    "phase",
    "time_ns",
    "phase_time_ns",
    "density",
    "side_nm",
    "pressure_mpa",
    "stress_xx_mpa",
    "stress_yy_mpa",
    "stress_xy_mpa",
    "kinetic_pressure_mpa",
    "coordination",
    "bonds",
    "kinetic_energy_zj",
    "rotational_energy_zj",
    "max_overlap",
    "block_steps",
    "sliding",
    "work_zj",
    "viscous_zj",
    "slip_zj",
    "breakage_zj",
    "held_kinetic_zj",
    "held_normal_zj",
    "held_tangential_zj",
    "held_bond_zj",
    "held_hamaker_zj",
    "imbalance_zj",
];

pub(super) fn insert_samples(
    tx: &rusqlite::Transaction,
    job_id: &str,
    samples: &[Sample],
) -> rusqlite::Result<()> {
    let placeholders: Vec<String> = (1..=SAMPLE_COLUMNS.len())
        .map(|k| format!("?{k}"))
        .collect();
    let mut st = tx.prepare_cached(&format!(
        "INSERT INTO samples ({}) VALUES ({})",
        SAMPLE_COLUMNS.join(", "),
        placeholders.join(", ")
    ))?;
    for s in samples {
        let l = &s.ledger;
        st.execute(params![
            job_id,
            s.step as i64,
            s.phase.name(),
            s.time_ns,
            s.phase_time_ns,
            s.density,
            s.side_nm,
            s.pressure_mpa,
            s.stress_xx_mpa,
            s.stress_yy_mpa,
            s.stress_xy_mpa,
            s.kinetic_pressure_mpa,
            s.coordination,
            s.bonds,
            s.kinetic_energy_zj,
            s.rotational_energy_zj,
            s.max_overlap,
            s.block_steps as i64,
            s.sliding,
            l.work_zj,
            l.viscous_zj,
            l.slip_zj,
            l.breakage_zj,
            l.held_kinetic_zj,
            l.held_normal_zj,
            l.held_tangential_zj,
            l.held_bond_zj,
            l.held_hamaker_zj,
            l.imbalance_zj
        ])?;
    }
    Ok(())
}
