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

use crate::engine::{Sample, MODEL_VERSION};
use crate::sweep::Campaign;

/// The schema, applied in order at open; append-only.
pub fn migrations() -> Migrations<'static> {
    Migrations::new(vec![
        M::up(include_str!("../../migrations/0001_initial.sql")),
        M::up(include_str!("../../migrations/0002_analysis.sql")),
    ])
}

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{path}: {source}")]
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
}

pub type Result<T> = std::result::Result<T, StoreError>;

/// A job as the store sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct JobRow {
    pub id: String,
    pub rate: String,
    pub seed: u64,
    pub status: String,
    pub attempts: u32,
    pub error: Option<String>,
    pub steps: u64,
    pub total_steps: u64,
    pub cost: f64,
    pub wall_seconds: f64,
}

/// Per-rate counts of one campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct RateProgress {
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
}

fn now_sql() -> &'static str {
    "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')"
}

impl Store {
    /// Open (creating it and its folder if needed) for reading and writing:
    /// WAL, synchronous = NORMAL, foreign keys, migrations to the latest.
    pub fn open(path: &Path) -> Result<Store> {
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
        let conn = Connection::open_with_flags(
            path,
            OpenFlags::SQLITE_OPEN_READ_ONLY
                | OpenFlags::SQLITE_OPEN_URI
                | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(sql)?;
        conn.pragma_update(None, "query_only", "ON").map_err(sql)?;
        conn.busy_timeout(std::time::Duration::from_secs(10))
            .map_err(sql)?;
        Ok(Store {
            conn,
            path: path.to_path_buf(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn connection(&self) -> &Connection {
        &self.conn
    }

    fn sql(&self, source: rusqlite::Error) -> StoreError {
        StoreError::Sql {
            path: self.path.clone(),
            source,
        }
    }

    /// Record a campaign and its jobs (idempotent); returns the campaign's id.
    /// Jobs already stored (same id) keep their status and results.
    pub fn register(&mut self, campaign: &Campaign) -> Result<i64> {
        let path = self.path.clone();
        let sql = |source| StoreError::Sql {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(sql)?;
        tx.execute(
            &format!(
                "INSERT OR IGNORE INTO campaigns (name, spec_path, spec_text, resolved_json, spec_hash, created_at, program_version, model_version)
                 VALUES (?1, ?2, ?3, ?4, ?5, {}, ?6, ?7)",
                now_sql()
            ),
            params![
                campaign.spec.name,
                campaign.file.display().to_string(),
                campaign.text,
                campaign.resolved_json,
                campaign.hash,
                env!("CARGO_PKG_VERSION"),
                MODEL_VERSION
            ],
        )
        .map_err(sql)?;
        let id: i64 = tx
            .query_row(
                "SELECT id FROM campaigns WHERE spec_hash = ?1",
                [&campaign.hash],
                |r| r.get(0),
            )
            .map_err(sql)?;
        {
            let mut job = tx
                .prepare_cached(
                    "INSERT OR IGNORE INTO jobs (id, strain_per_step, seed, particles, params_json, model_version, total_steps, cost)
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
                )
                .map_err(sql)?;
            let mut link = tx
                .prepare_cached(
                    "INSERT OR IGNORE INTO campaign_jobs (campaign_id, job_id, rate) VALUES (?1, ?2, ?3)",
                )
                .map_err(sql)?;
            for j in &campaign.jobs {
                job.execute(params![
                    j.id,
                    j.params.strain_per_step,
                    j.seed as i64,
                    j.params.particles as i64,
                    serde_json::to_string(&j.params).expect("params serialise"),
                    MODEL_VERSION,
                    j.total_steps as i64,
                    j.cost
                ])
                .map_err(sql)?;
                link.execute(params![id, j.id, j.rate]).map_err(sql)?;
            }
        }
        tx.commit().map_err(sql)?;
        Ok(id)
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
                "SELECT j.id, cj.rate, j.seed, j.status, j.attempts, j.error, j.steps, j.total_steps, j.cost, j.wall_seconds
                 FROM campaign_jobs cj JOIN jobs j ON j.id = cj.job_id
                 WHERE cj.campaign_id = ?1 ORDER BY cj.rate, j.seed",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([campaign_id], |r| {
                Ok(JobRow {
                    id: r.get(0)?,
                    rate: r.get(1)?,
                    seed: r.get::<_, i64>(2)? as u64,
                    status: r.get(3)?,
                    attempts: r.get(4)?,
                    error: r.get(5)?,
                    steps: r.get::<_, i64>(6)? as u64,
                    total_steps: r.get::<_, i64>(7)? as u64,
                    cost: r.get(8)?,
                    wall_seconds: r.get(9)?,
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }

    /// The latest campaign in the database (by id), if any.
    pub fn latest_campaign(&self) -> Result<Option<(i64, String)>> {
        self.conn
            .query_row(
                "SELECT id, name FROM campaigns ORDER BY id DESC LIMIT 1",
                [],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .optional()
            .map_err(|e| self.sql(e))
    }

    /// The latest checkpoint of a job: (step, bytes).
    pub fn checkpoint(&self, job_id: &str) -> Result<Option<(u64, Vec<u8>)>> {
        self.conn
            .query_row(
                "SELECT step, bytes FROM checkpoints WHERE job_id = ?1",
                [job_id],
                |r| Ok((r.get::<_, i64>(0)? as u64, r.get(1)?)),
            )
            .optional()
            .map_err(|e| self.sql(e))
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
        samples: &[Sample],
        step: u64,
        phase: &str,
        bytes: &[u8],
        wall_seconds: f64,
    ) -> Result<()> {
        let path = self.path.clone();
        let sql = |source| StoreError::Sql {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(sql)?;
        write_progress(&tx, job_id, samples, step, phase, bytes).map_err(sql)?;
        tx.execute(
            "UPDATE jobs SET steps = ?2, wall_seconds = wall_seconds + ?3 WHERE id = ?1",
            params![job_id, step as i64, wall_seconds],
        )
        .map_err(sql)?;
        tx.commit().map_err(sql)
    }

    /// One transaction: the last samples, the final state, status done, and the
    /// job's summary computed from all its samples.
    pub fn finish_job(
        &mut self,
        job_id: &str,
        samples: &[Sample],
        step: u64,
        bytes: &[u8],
        wall_seconds: f64,
    ) -> Result<()> {
        let path = self.path.clone();
        let sql = |source| StoreError::Sql {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(sql)?;
        write_progress(&tx, job_id, samples, step, "done", bytes).map_err(sql)?;
        tx.execute(
            &format!(
                "UPDATE jobs SET status = 'done', steps = ?2, wall_seconds = wall_seconds + ?3,
                    finished_at = {}, error = NULL WHERE id = ?1",
                now_sql()
            ),
            params![job_id, step as i64, wall_seconds],
        )
        .map_err(sql)?;
        tx.execute(
            "INSERT OR REPLACE INTO job_summaries
             SELECT j.id,
                (SELECT pressure_mpa FROM samples WHERE job_id = j.id AND phase = 'compression' ORDER BY step DESC LIMIT 1),
                (SELECT pressure_mpa FROM samples WHERE job_id = j.id AND phase = 'post_relax' ORDER BY step DESC LIMIT 1),
                (SELECT MAX(pressure_mpa) FROM samples WHERE job_id = j.id),
                (SELECT density FROM samples WHERE job_id = j.id ORDER BY step DESC LIMIT 1),
                (SELECT coordination FROM samples WHERE job_id = j.id ORDER BY step DESC LIMIT 1),
                (SELECT bonds FROM samples WHERE job_id = j.id ORDER BY step DESC LIMIT 1),
                j.wall_seconds,
                j.wall_seconds * 1e9 / MAX(j.steps * j.particles, 1)
             FROM jobs j WHERE j.id = ?1",
            [job_id],
        )
        .map_err(sql)?;
        tx.commit().map_err(sql)
    }

    /// Mark a job failed with its message; its last checkpoint stays, so a
    /// retry resumes from there.
    pub fn fail_job(&self, job_id: &str, error: &str, wall_seconds: f64) -> Result<()> {
        self.conn
            .execute(
                &format!(
                    "UPDATE jobs SET status = 'failed', error = ?2, wall_seconds = wall_seconds + ?3,
                        finished_at = {} WHERE id = ?1",
                    now_sql()
                ),
                params![job_id, error, wall_seconds],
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

    /// Per-rate progress of a campaign.
    pub fn progress(&self, campaign_id: i64) -> Result<Vec<RateProgress>> {
        let mut st = self
            .conn
            .prepare_cached(
                "SELECT cj.rate, COUNT(*),
                    SUM(j.status = 'done'), SUM(j.status = 'running'), SUM(j.status = 'pending'), SUM(j.status = 'failed'),
                    SUM(j.cost),
                    SUM(CASE WHEN j.status = 'done' THEN j.cost ELSE j.cost * j.steps / MAX(j.total_steps, 1) END),
                    SUM(j.wall_seconds)
                 FROM campaign_jobs cj JOIN jobs j ON j.id = cj.job_id
                 WHERE cj.campaign_id = ?1 GROUP BY cj.rate ORDER BY MIN(j.strain_per_step) DESC",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([campaign_id], |r| {
                Ok(RateProgress {
                    rate: r.get(0)?,
                    jobs: r.get::<_, i64>(1)? as u64,
                    done: r.get::<_, i64>(2)? as u64,
                    running: r.get::<_, i64>(3)? as u64,
                    pending: r.get::<_, i64>(4)? as u64,
                    failed: r.get::<_, i64>(5)? as u64,
                    cost: r.get(6)?,
                    cost_done: r.get(7)?,
                    wall_seconds: r.get(8)?,
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }
}

/// Inside a transaction: the samples since the last checkpoint and the new
/// checkpoint (replacing the previous one).
fn write_progress(
    tx: &rusqlite::Transaction,
    job_id: &str,
    samples: &[Sample],
    step: u64,
    phase: &str,
    bytes: &[u8],
) -> rusqlite::Result<()> {
    insert_samples(tx, job_id, samples)?;
    tx.execute(
        &format!(
            "INSERT INTO checkpoints (job_id, step, phase, bytes, created_at) VALUES (?1, ?2, ?3, ?4, {})
             ON CONFLICT (job_id) DO UPDATE SET step = excluded.step, phase = excluded.phase,
                bytes = excluded.bytes, created_at = excluded.created_at",
            now_sql()
        ),
        params![job_id, step as i64, phase, bytes],
    )?;
    Ok(())
}

fn insert_samples(
    tx: &rusqlite::Transaction,
    job_id: &str,
    samples: &[Sample],
) -> rusqlite::Result<()> {
    let mut st = tx.prepare_cached(
        "INSERT INTO samples (job_id, step, phase, time_ns, phase_time_ns, density, side_nm, pressure_mpa,
            stress_xx_mpa, stress_yy_mpa, stress_xy_mpa, kinetic_pressure_mpa, coordination, bonds,
            kinetic_energy_zj, rotational_energy_zj, max_overlap, block_steps)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18)",
    )?;
    for s in samples {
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
            s.block_steps as i64
        ])?;
    }
    Ok(())
}
