//! The snapshots a job records (table `snapshots`, migration 0008): written
//! with the samples and the checkpoint that follow them, in one transaction;
//! listed and read back for `sweep snapshot`.

use rusqlite::{params, OptionalExtension};

use super::{Result, Store, Verdict};

/// What a stored snapshot is: its step and what it marks.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotMeta {
    pub step: u64,
    /// The phase the job is in after this step (`done` at the end).
    pub phase: String,
    pub label: String,
    pub density: f64,
    pub time_ns: f64,
    pub particles: usize,
}

/// One snapshot as the runner hands it to the store.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotRecord {
    pub meta: SnapshotMeta,
    /// The engine's checkpoint bytes at this step.
    pub state: Vec<u8>,
}

/// A stored snapshot without its state.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotInfo {
    /// Its place in the job's list, from 0 in step order.
    pub index: usize,
    pub meta: SnapshotMeta,
    /// Size of the stored state.
    pub bytes: usize,
}

/// Inside a transaction: the job's new snapshots.
pub(super) fn insert_snapshots(
    tx: &rusqlite::Transaction,
    job_id: &str,
    snapshots: &[SnapshotRecord],
) -> rusqlite::Result<()> {
    let mut insert = tx.prepare_cached(
        "INSERT INTO snapshots (job_id, step, phase, label, density, time_ns, particles, state, checksum)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
    )?;
    for s in snapshots {
        let m = &s.meta;
        insert.execute(params![
            job_id,
            m.step as i64,
            m.phase,
            m.label,
            m.density,
            m.time_ns,
            m.particles as i64,
            s.state,
            super::checksum(&s.state),
        ])?;
    }
    Ok(())
}

/// Inside `sweep merge`'s transaction: the snapshots of an attached shard
/// (schema `shard`) past the last one the campaign holds for the job.
pub(super) fn copy_from_shard(tx: &rusqlite::Transaction, job_id: &str) -> rusqlite::Result<usize> {
    tx.execute(
        "INSERT INTO main.snapshots (job_id, step, phase, label, density, time_ns, particles, state, checksum)
         SELECT job_id, step, phase, label, density, time_ns, particles, state, checksum FROM shard.snapshots
         WHERE job_id = ?1
           AND step > (SELECT COALESCE(MAX(step), -1) FROM main.snapshots WHERE job_id = ?1)
         ORDER BY step",
        params![job_id],
    )
}

impl Store {
    /// The job's snapshots in step order (without their states).
    pub fn snapshots(&self, job_id: &str) -> Result<Vec<SnapshotInfo>> {
        let mut stmt = self
            .conn
            .prepare(
                "SELECT step, phase, label, density, time_ns, particles, length(state)
                 FROM snapshots WHERE job_id = ?1 ORDER BY step",
            )
            .map_err(|e| self.sql(e))?;
        let rows = stmt
            .query_map(params![job_id], |r| {
                Ok(SnapshotInfo {
                    index: 0,
                    meta: SnapshotMeta {
                        step: r.get::<_, i64>(0)? as u64,
                        phase: r.get(1)?,
                        label: r.get(2)?,
                        density: r.get(3)?,
                        time_ns: r.get(4)?,
                        particles: r.get::<_, i64>(5)? as usize,
                    },
                    bytes: r.get::<_, i64>(6)? as usize,
                })
            })
            .map_err(|e| self.sql(e))?;
        let mut out: Vec<SnapshotInfo> = rows
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))?;
        for (k, s) in out.iter_mut().enumerate() {
            s.index = k;
        }
        Ok(out)
    }

    /// The stored state of the job's snapshot at `step`.
    /// A snapshot's state, and what its checksum says of it.
    pub fn snapshot_state(&self, job_id: &str, step: u64) -> Result<Option<(Vec<u8>, Verdict)>> {
        self.conn
            .query_row(
                "SELECT state, checksum FROM snapshots WHERE job_id = ?1 AND step = ?2",
                params![job_id, step as i64],
                |r| {
                    let state: Vec<u8> = r.get(0)?;
                    let sum: Option<String> = r.get(1)?;
                    let verdict = Verdict::of(&state, sum.as_deref());
                    Ok((state, verdict))
                },
            )
            .optional()
            .map_err(|e| self.sql(e))
    }
}
