//! The shared prefixes (table `prefixes`, migration 0009): the state at the
//! end of a job's preliminary relaxation and the samples up to it, stored once
//! per prefix id by the first job that reaches it, with a BLAKE3 checksum
//! that is checked before every use.

use rusqlite::{params, OptionalExtension};

use super::{now_sql, Result, Store};
use crate::engine::Sample;

/// A prefix as a worker hands it to the store.
#[derive(Clone, Debug)]
pub struct PrefixRecord {
    pub id: String,
    /// The step its state stands at (the last of the preliminary relaxation).
    pub step: u64,
    pub particles: usize,
    /// The engine's prefix checkpoint ([`crate::engine::Simulation::prefix_checkpoint`]).
    pub state: Vec<u8>,
    /// The samples of the steps up to `step`.
    pub samples: Vec<Sample>,
    /// The job that computed it.
    pub source_job: String,
    /// What computing it cost that job.
    pub time: super::JobTime,
}

/// What the store holds under a prefix id.
#[derive(Debug)]
pub enum StoredPrefix {
    /// Nothing yet.
    Missing,
    /// A prefix whose checksum verifies.
    Verified(PrefixRecord),
    /// A prefix that does not verify (why): never started from.
    Damaged(String),
}

/// BLAKE3 over the state, then the samples' bytes.
fn checksum(state: &[u8], samples: &[u8]) -> String {
    let mut h = blake3::Hasher::new();
    h.update(state);
    h.update(samples);
    h.finalize().to_hex().to_string()
}

fn encode_samples(samples: &[Sample]) -> Vec<u8> {
    bincode::serde::encode_to_vec(samples, bincode::config::standard()).expect("samples serialise")
}

impl Store {
    /// Store a prefix unless one that verifies is there already (a damaged
    /// one is replaced). Returns whether it was written.
    pub fn insert_prefix(&self, prefix: &PrefixRecord) -> Result<bool> {
        if matches!(self.prefix(&prefix.id)?, StoredPrefix::Verified { .. }) {
            return Ok(false);
        }
        let samples = encode_samples(&prefix.samples);
        let sum = checksum(&prefix.state, &samples);
        self.conn
            .execute(
                &format!(
                    "INSERT INTO prefixes (id, step, particles, state, samples, checksum, source_job,
                        wall_seconds, cpu_seconds, created_at)
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, {now})
                     ON CONFLICT (id) DO UPDATE SET step = excluded.step, particles = excluded.particles,
                        state = excluded.state, samples = excluded.samples, checksum = excluded.checksum,
                        source_job = excluded.source_job, wall_seconds = excluded.wall_seconds,
                        cpu_seconds = excluded.cpu_seconds, created_at = excluded.created_at",
                    now = now_sql()
                ),
                params![
                    prefix.id,
                    prefix.step as i64,
                    prefix.particles as i64,
                    prefix.state,
                    samples,
                    sum,
                    prefix.source_job,
                    prefix.time.wall_seconds,
                    prefix.time.cpu_seconds
                ],
            )
            .map_err(|e| self.sql(e))?;
        Ok(true)
    }

    /// The prefix stored under `id`, verified against its checksum.
    pub fn prefix(&self, id: &str) -> Result<StoredPrefix> {
        let row = self
            .conn
            .query_row(
                "SELECT step, particles, state, samples, checksum, source_job, wall_seconds, cpu_seconds
                 FROM prefixes WHERE id = ?1",
                [id],
                |r| {
                    Ok((
                        (r.get::<_, i64>(0)?, r.get::<_, i64>(1)?),
                        (r.get::<_, Vec<u8>>(2)?, r.get::<_, Vec<u8>>(3)?),
                        r.get::<_, String>(4)?,
                        r.get::<_, String>(5)?,
                        super::JobTime {
                            wall_seconds: r.get(6)?,
                            cpu_seconds: r.get(7)?,
                        },
                    ))
                },
            )
            .optional()
            .map_err(|e| self.sql(e))?;
        let Some(((step, particles), (state, samples), sum, source_job, time)) = row else {
            return Ok(StoredPrefix::Missing);
        };
        if checksum(&state, &samples) != sum {
            return Ok(StoredPrefix::Damaged(format!(
                "prefix {id}: its checksum does not match its bytes"
            )));
        }
        let decoded = bincode::serde::decode_from_slice::<Vec<Sample>, _>(
            &samples,
            bincode::config::standard(),
        );
        Ok(match decoded {
            Ok((decoded, used)) if used == samples.len() => StoredPrefix::Verified(PrefixRecord {
                id: id.to_string(),
                step: step as u64,
                particles: particles as usize,
                state,
                samples: decoded,
                source_job,
                time,
            }),
            _ => StoredPrefix::Damaged(format!("prefix {id}: its samples do not decode")),
        })
    }

    /// Record which prefix a job started from (None: it computes its own).
    pub fn set_job_prefix(&self, job_id: &str, prefix: Option<&str>) -> Result<()> {
        self.conn
            .execute(
                "UPDATE jobs SET prefix_id = ?2 WHERE id = ?1",
                params![job_id, prefix],
            )
            .map_err(|e| self.sql(e))?;
        Ok(())
    }
}
