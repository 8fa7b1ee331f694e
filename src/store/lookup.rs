//! Finding one job: by a prefix of its id, or by campaign, variant, rate and
//! seed (`sweep snapshot`).

use super::{JobStatus, Result, Store};

/// A job found by a lookup.
#[derive(Clone, Debug, PartialEq)]
pub struct JobRef {
    pub id: String,
    pub params_json: String,
    pub status: JobStatus,
    /// Where the current campaigns hold it: (campaign, variant, rate, seed).
    pub campaign: String,
    pub variant: String,
    pub rate: String,
    pub seed: u64,
}

const SELECT: &str =
    "SELECT DISTINCT j.id, j.params_json, j.status, COALESCE(c.name, ''), COALESCE(cj.variant, ''),
        COALESCE(cj.rate, ''), j.seed
     FROM jobs j
     LEFT JOIN campaign_jobs cj ON cj.job_id = j.id
     LEFT JOIN current_campaigns c ON c.id = cj.campaign_id";

impl Store {
    fn job_refs(&self, sql: &str, params: impl rusqlite::Params) -> Result<Vec<JobRef>> {
        let mut st = self.conn.prepare(sql).map_err(|e| self.sql(e))?;
        let rows = st
            .query_map(params, |r| {
                Ok(JobRef {
                    id: r.get(0)?,
                    params_json: r.get(1)?,
                    status: r.get(2)?,
                    campaign: r.get(3)?,
                    variant: r.get(4)?,
                    rate: r.get(5)?,
                    seed: r.get::<_, i64>(6)? as u64,
                })
            })
            .map_err(|e| self.sql(e))?;
        let mut out: Vec<JobRef> = rows
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))?;
        // One row per job (the first campaign that holds it).
        out.dedup_by(|a, b| a.id == b.id);
        Ok(out)
    }

    /// The jobs whose id starts with `prefix`.
    pub fn jobs_by_prefix(&self, prefix: &str) -> Result<Vec<JobRef>> {
        self.job_refs(
            &format!("{SELECT} WHERE substr(j.id, 1, length(?1)) = ?1 ORDER BY j.id, c.name"),
            [prefix],
        )
    }

    /// The jobs of a rate and seed in the current campaigns (of the one named,
    /// and of the variant given, if any).
    pub fn jobs_at(
        &self,
        campaign: Option<&str>,
        variant: Option<&str>,
        rate: &str,
        seed: u64,
    ) -> Result<Vec<JobRef>> {
        self.job_refs(
            &format!(
                "{SELECT} WHERE c.id IS NOT NULL AND cj.rate = ?1 AND j.seed = ?2
                   AND (?3 IS NULL OR c.name = ?3) AND (?4 IS NULL OR cj.variant = ?4)
                 ORDER BY j.id, c.name"
            ),
            rusqlite::params![rate, seed as i64, campaign, variant],
        )
    }
}
