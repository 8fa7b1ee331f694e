//! What `sweep verify` checks in a database, and the hash of a job's samples
//! that a finished job records (`jobs.samples_hash`): SQLite's own checks,
//! every stored state's checksum, every finished job's samples against their
//! hash, and the summaries against the samples they are computed from.

use rusqlite::types::ValueRef;
use rusqlite::{params, Connection};

use super::{prefixes::StoredPrefix, Result, Store, Verdict, SAMPLE_COLUMNS};

/// BLAKE3 over every column of every sample of `job_id`, in step order: each
/// value as a type tag and its bytes (integers and reals by their bits, text
/// and blobs with their length), so that equal hashes mean equal samples.
pub(crate) fn samples_hash(conn: &Connection, job_id: &str) -> rusqlite::Result<String> {
    samples_hash_in(conn, "main", job_id)
}

/// [`samples_hash`] of the samples in the database attached as `schema`.
pub(crate) fn samples_hash_in(
    conn: &Connection,
    schema: &str,
    job_id: &str,
) -> rusqlite::Result<String> {
    let sql = format!(
        "SELECT {} FROM {schema}.samples WHERE job_id = ?1 ORDER BY step",
        SAMPLE_COLUMNS.join(", ")
    );
    if schema == "main" {
        hash_rows(conn.prepare_cached(&sql)?.query([job_id])?)
    } else {
        // An attached schema (a shard that merge attaches, hashes and
        // detaches) gets a statement of its own, finalized here: a cached
        // one would outlive the DETACH.
        hash_rows(conn.prepare(&sql)?.query([job_id])?)
    }
}

/// The BLAKE3 of sample rows of [`SAMPLE_COLUMNS`], by type and bits.
fn hash_rows(mut rows: rusqlite::Rows) -> rusqlite::Result<String> {
    let mut h = blake3::Hasher::new();
    while let Some(r) = rows.next()? {
        for k in 0..SAMPLE_COLUMNS.len() {
            match r.get_ref(k)? {
                ValueRef::Null => h.update(&[0]),
                ValueRef::Integer(i) => h.update(&[1]).update(&i.to_le_bytes()),
                ValueRef::Real(x) => h.update(&[2]).update(&x.to_bits().to_le_bytes()),
                ValueRef::Text(t) => h
                    .update(&[3])
                    .update(&(t.len() as u64).to_le_bytes())
                    .update(t),
                ValueRef::Blob(b) => h
                    .update(&[4])
                    .update(&(b.len() as u64).to_le_bytes())
                    .update(b),
            };
        }
    }
    Ok(h.finalize().to_hex().to_string())
}

/// One stored state that does not verify, or has nothing to verify against.
#[derive(Clone, Debug, PartialEq)]
pub struct StateFinding {
    /// `checkpoints`, `snapshots` or `prefixes`.
    pub table: &'static str,
    /// The job (for a prefix: its id).
    pub id: String,
    pub step: u64,
    pub verdict: Verdict,
}

/// What the checksums of the stored states say.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StateChecks {
    /// (table, states checked, verified) for each table.
    pub tables: Vec<(&'static str, usize, usize)>,
    /// Every state that is not verified.
    pub findings: Vec<StateFinding>,
}

/// A finished job whose samples or summary do not agree with what is recorded.
#[derive(Clone, Debug, PartialEq)]
pub struct JobFinding {
    pub job_id: String,
    pub what: String,
}

impl Store {
    /// SQLite's `integrity_check` and `foreign_key_check`: each problem they
    /// report (nothing when the file is sound).
    pub fn sqlite_checks(&self) -> Result<Vec<String>> {
        let mut out = Vec::new();
        let mut st = self
            .conn
            .prepare("PRAGMA integrity_check")
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([], |r| r.get::<_, String>(0))
            .map_err(|e| self.sql(e))?;
        for r in rows {
            let r = r.map_err(|e| self.sql(e))?;
            if r != "ok" {
                out.push(format!("integrity_check: {r}"));
            }
        }
        let mut st = self
            .conn
            .prepare("PRAGMA foreign_key_check")
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([], |r| {
                Ok(format!(
                    "foreign_key_check: {} row {} refers to a missing {} row",
                    r.get::<_, String>(0)?,
                    r.get::<_, Option<i64>>(1)?
                        .map_or("?".into(), |v| v.to_string()),
                    r.get::<_, String>(2)?
                ))
            })
            .map_err(|e| self.sql(e))?;
        for r in rows {
            out.push(r.map_err(|e| self.sql(e))?);
        }
        Ok(out)
    }

    /// Every checkpoint's, snapshot's and shared prefix's checksum.
    pub fn state_checks(&self) -> Result<StateChecks> {
        let mut checks = StateChecks::default();
        for table in ["checkpoints", "snapshots"] {
            let column = if table == "checkpoints" {
                "bytes"
            } else {
                "state"
            };
            let mut st = self
                .conn
                .prepare(&format!(
                    "SELECT job_id, step, {column}, checksum FROM {table} ORDER BY job_id, step"
                ))
                .map_err(|e| self.sql(e))?;
            let rows = st
                .query_map([], |r| {
                    let bytes: Vec<u8> = r.get(2)?;
                    let sum: Option<String> = r.get(3)?;
                    Ok(StateFinding {
                        table,
                        id: r.get(0)?,
                        step: r.get::<_, i64>(1)? as u64,
                        verdict: Verdict::of(&bytes, sum.as_deref()),
                    })
                })
                .map_err(|e| self.sql(e))?;
            let (mut n, mut ok) = (0, 0);
            for r in rows {
                let f = r.map_err(|e| self.sql(e))?;
                n += 1;
                if f.verdict == Verdict::Verified {
                    ok += 1;
                } else {
                    checks.findings.push(f);
                }
            }
            checks.tables.push((table, n, ok));
        }
        let ids: Vec<(String, i64)> = self
            .conn
            .prepare("SELECT id, step FROM prefixes ORDER BY id")
            .and_then(|mut st| st.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?.collect())
            .map_err(|e| self.sql(e))?;
        let mut ok = 0;
        for (id, step) in &ids {
            match self.prefix(id)? {
                StoredPrefix::Verified(_) => ok += 1,
                _ => checks.findings.push(StateFinding {
                    table: "prefixes",
                    id: id.clone(),
                    step: *step as u64,
                    verdict: Verdict::Damaged,
                }),
            }
        }
        checks.tables.push(("prefixes", ids.len(), ok));
        Ok(checks)
    }

    /// The finished jobs among `job_ids` (all when None): those whose
    /// samples do not match their recorded hash (or have none recorded), and
    /// those whose stored summary is not the one their samples give.
    /// Returns the jobs checked and the findings.
    pub fn job_checks(
        &self,
        job_ids: Option<&std::collections::HashSet<String>>,
    ) -> Result<(usize, Vec<JobFinding>)> {
        let done: Vec<(String, Option<String>)> = self
            .conn
            .prepare("SELECT id, samples_hash FROM jobs WHERE status = 'done' ORDER BY id")
            .and_then(|mut st| st.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?.collect())
            .map_err(|e| self.sql(e))?;
        let mut findings = Vec::new();
        let mut checked = 0;
        for (id, recorded) in done {
            if job_ids.is_some_and(|ids| !ids.contains(&id)) {
                continue;
            }
            checked += 1;
            let now = samples_hash(&self.conn, &id).map_err(|e| self.sql(e))?;
            match recorded {
                None => findings.push(JobFinding {
                    job_id: id.clone(),
                    what:
                        "no samples hash recorded (finished before sweep recorded them): unverified"
                            .into(),
                }),
                Some(h) if h != now => findings.push(JobFinding {
                    job_id: id.clone(),
                    what: "its samples do not match the hash recorded when it finished".into(),
                }),
                Some(_) => {}
            }
            if let Some(what) = self.summary_differs(&id)? {
                findings.push(JobFinding { job_id: id, what });
            }
        }
        Ok((checked, findings))
    }

    /// Which of a finished job's stored summary columns differ from those
    /// its samples give now (the summary's own SQL on a scratch row).
    fn summary_differs(&self, job_id: &str) -> Result<Option<String>> {
        let columns = [
            "pressure_end_compression_mpa",
            "pressure_end_relaxation_mpa",
            "peak_pressure_mpa",
            "final_density",
            "final_coordination",
            "final_bonds",
        ];
        let select = |from: &str| {
            format!(
                "SELECT {} FROM {from} WHERE job_id = ?1",
                columns.join(", ")
            )
        };
        let read = |sql: &str| -> rusqlite::Result<Option<Vec<Option<f64>>>> {
            let mut st = self.conn.prepare(sql)?;
            let mut rows = st.query(params![job_id])?;
            Ok(match rows.next()? {
                Some(r) => Some(
                    (0..columns.len())
                        .map(|k| r.get::<_, Option<f64>>(k))
                        .collect::<rusqlite::Result<_>>()?,
                ),
                None => None,
            })
        };
        let stored = read(&select("job_summaries")).map_err(|e| self.sql(e))?;
        let fresh = read(&format!(
            "SELECT {} FROM ({}) WHERE job_id = ?1",
            columns.join(", "),
            super::SUMMARY_SELECT
        ))
        .map_err(|e| self.sql(e))?;
        let bits = |v: &Option<Vec<Option<f64>>>| {
            v.as_ref()
                .map(|v| v.iter().map(|x| x.map(f64::to_bits)).collect::<Vec<_>>())
        };
        Ok(match (bits(&stored), bits(&fresh)) {
            (None, _) => Some("no summary stored".into()),
            (Some(a), Some(b)) if a == b => None,
            (Some(a), Some(b)) => {
                let differ: Vec<&str> = columns
                    .iter()
                    .zip(a.iter().zip(&b))
                    .filter(|(_, (x, y))| x != y)
                    .map(|(c, _)| *c)
                    .collect();
                Some(format!(
                    "its stored summary differs from its samples in {}",
                    differ.join(", ")
                ))
            }
            (Some(_), None) => Some("its summary has no samples behind it".into()),
        })
    }
}

/// The [`samples_hash`] that `samples`, stored as a job's, would have: they
/// go through the store's own insert into a scratch database in memory, so
/// a replayed job is compared by exactly the bits a database holds.
pub fn hash_of_samples(job_id: &str, samples: &[crate::engine::Sample]) -> Result<String> {
    let path = std::path::PathBuf::from(":memory:");
    let sql = |source| super::StoreError::Sql {
        path: path.clone(),
        source,
    };
    let mut conn = Connection::open_in_memory().map_err(sql)?;
    super::migrations()
        .to_latest(&mut conn)
        .map_err(|source| super::StoreError::Migration {
            path: path.clone(),
            source,
        })?;
    // The samples alone: no job row for them to refer to.
    conn.pragma_update(None, "foreign_keys", "OFF")
        .map_err(sql)?;
    let tx = conn.transaction().map_err(sql)?;
    super::insert_samples(&tx, job_id, samples).map_err(sql)?;
    let hash = samples_hash(&tx, job_id).map_err(sql)?;
    tx.commit().map_err(sql)?;
    Ok(hash)
}

impl Store {
    /// The finished jobs of the database, by id, with their parameters as stored.
    pub fn finished_jobs(&self) -> Result<Vec<(String, String)>> {
        self.conn
            .prepare("SELECT id, params_json FROM jobs WHERE status = 'done' ORDER BY id")
            .and_then(|mut st| st.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?.collect())
            .map_err(|e| self.sql(e))
    }

    /// The hash of a job's samples as they are stored now.
    pub fn stored_samples_hash(&self, job_id: &str) -> Result<String> {
        samples_hash(&self.conn, job_id).map_err(|e| self.sql(e))
    }
}

/// Two databases' finished jobs, compared by the hashes of their samples as
/// stored now (see [`Store::against`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Against {
    /// Jobs finished in both with the same samples, bit for bit.
    pub agree: Vec<String>,
    /// Jobs finished in both whose samples differ.
    pub disagree: Vec<String>,
    /// Jobs finished only here, and only in the other database.
    pub only_here: Vec<String>,
    pub only_there: Vec<String>,
}

impl Store {
    /// This database's finished jobs against `other`'s, by job id (the id is
    /// the parameters' hash, so the same id is the same job anywhere).
    pub fn against(&self, other: &Store) -> Result<Against> {
        let here: std::collections::BTreeSet<String> = self
            .finished_jobs()?
            .into_iter()
            .map(|(id, _)| id)
            .collect();
        let there: std::collections::BTreeSet<String> = other
            .finished_jobs()?
            .into_iter()
            .map(|(id, _)| id)
            .collect();
        let mut out = Against {
            only_here: here.difference(&there).cloned().collect(),
            only_there: there.difference(&here).cloned().collect(),
            ..Against::default()
        };
        for id in here.intersection(&there) {
            if self.stored_samples_hash(id)? == other.stored_samples_hash(id)? {
                out.agree.push(id.clone());
            } else {
                out.disagree.push(id.clone());
            }
        }
        Ok(out)
    }
}

/// A stored `sweep verify` result.
#[derive(Clone, Debug, PartialEq)]
pub struct Verification {
    pub at: String,
    /// The campaign it was limited to (None: the whole database).
    pub campaign_id: Option<i64>,
    pub checked: String,
    pub problems: usize,
    pub verdict: String,
    pub program_version: String,
    pub build_id: String,
    pub host: String,
}

impl Store {
    /// Record what `sweep verify` found (its `at` is the store's clock).
    pub fn record_verification(&self, v: &Verification) -> Result<()> {
        self.conn
            .execute(
                &format!(
                    "INSERT INTO verifications (at, campaign_id, checked, problems, verdict, program_version, build_id, host)
                     VALUES ({}, ?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                    super::now_sql()
                ),
                params![
                    v.campaign_id,
                    v.checked,
                    v.problems as i64,
                    v.verdict,
                    v.program_version,
                    v.build_id,
                    v.host
                ],
            )
            .map_err(|e| self.sql(e))?;
        Ok(())
    }

    /// The verifications that covered `campaign_id` (its own and the whole
    /// database's), newest first.
    pub fn verifications_of(&self, campaign_id: i64) -> Result<Vec<Verification>> {
        self.conn
            .prepare(
                "SELECT at, campaign_id, checked, problems, verdict, program_version, build_id, host
                 FROM verifications WHERE campaign_id IS NULL OR campaign_id = ?1 ORDER BY id DESC",
            )
            .and_then(|mut st| {
                st.query_map([campaign_id], |r| {
                    Ok(Verification {
                        at: r.get(0)?,
                        campaign_id: r.get(1)?,
                        checked: r.get(2)?,
                        problems: r.get::<_, i64>(3)? as usize,
                        verdict: r.get(4)?,
                        program_version: r.get(5)?,
                        build_id: r.get(6)?,
                        host: r.get(7)?,
                    })
                })?
                .collect()
            })
            .map_err(|e| self.sql(e))
    }
}
