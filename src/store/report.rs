//! What `sweep report` reads, as typed rows: a campaign revision's
//! provenance, its invocations, its jobs with their cost and failures, the
//! stored analysis and comparison with their dates, and the snapshots its
//! jobs recorded. Reads only (the report opens the database read-only).

use rusqlite::{params, OptionalExtension};

use super::snapshots::SnapshotMeta;
use super::{Result, Store, StoreError};
use crate::analysis::compare::{CompareReport, Comparison, Stat, VariantCost, Verdict};
use crate::analysis::observables::Observable;
use crate::analysis::AnalysisReport;

/// A campaign revision as registered.
#[derive(Clone, Debug, PartialEq)]
pub struct CampaignRecord {
    pub id: i64,
    pub name: String,
    pub spec_path: String,
    /// The spec as given, and as resolved (every default filled in).
    pub spec_text: String,
    pub resolved_json: String,
    pub spec_hash: String,
    pub created_at: String,
    pub program_version: String,
    pub model_version: i64,
    /// git commit (and `-dirty`) of the build that registered it (NULL before migration 4).
    pub build_id: Option<String>,
    /// Revisions of the same campaign (same name), this one included.
    pub revisions: u64,
}

/// One invocation that wrote to the database for the campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct InvocationRecord {
    pub at: String,
    pub command: String,
    pub command_line: String,
    pub program_version: String,
    pub build_id: String,
    pub host: String,
    pub pool: i64,
    pub pid: i64,
}

/// A recorded snapshot of one of the campaign's jobs.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotRecordOf {
    pub job_id: String,
    pub variant: String,
    pub rate: String,
    pub seed: u64,
    pub params_json: String,
    pub meta: SnapshotMeta,
}

/// A stored result with the UTC time it was stored.
#[derive(Clone, Debug, PartialEq)]
pub struct Dated<T> {
    pub created_at: String,
    pub value: T,
}

impl Store {
    /// A campaign revision's provenance.
    pub fn campaign_record(&self, campaign_id: i64) -> Result<CampaignRecord> {
        self.conn
            .query_row(
                "SELECT c.id, c.name, c.spec_path, c.spec_text, c.resolved_json, c.spec_hash, c.created_at,
                        c.program_version, c.model_version, c.build_id,
                        (SELECT COUNT(*) FROM campaigns o WHERE o.name = c.name)
                 FROM campaigns c WHERE c.id = ?1",
                [campaign_id],
                |r| {
                    Ok(CampaignRecord {
                        id: r.get(0)?,
                        name: r.get(1)?,
                        spec_path: r.get(2)?,
                        spec_text: r.get(3)?,
                        resolved_json: r.get(4)?,
                        spec_hash: r.get(5)?,
                        created_at: r.get(6)?,
                        program_version: r.get(7)?,
                        model_version: r.get(8)?,
                        build_id: r.get(9)?,
                        revisions: r.get::<_, i64>(10)? as u64,
                    })
                },
            )
            .map_err(|e| self.sql(e))
    }

    /// The invocations recorded for any revision of the campaign named
    /// `name`, oldest first.
    pub fn invocations_of(&self, name: &str) -> Result<Vec<InvocationRecord>> {
        let mut st = self
            .conn
            .prepare(
                "SELECT i.at, i.command, i.command_line, i.program_version, i.build_id, i.host, i.pool, i.pid
                 FROM invocations i JOIN campaigns c ON c.id = i.campaign_id
                 WHERE c.name = ?1 ORDER BY i.id",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([name], |r| {
                Ok(InvocationRecord {
                    at: r.get(0)?,
                    command: r.get(1)?,
                    command_line: r.get(2)?,
                    program_version: r.get(3)?,
                    build_id: r.get(4)?,
                    host: r.get(5)?,
                    pool: r.get(6)?,
                    pid: r.get(7)?,
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }

    /// The stored analysis of one variant, with the time it was stored.
    pub fn dated_analysis(
        &self,
        campaign_id: i64,
        variant: &str,
    ) -> Result<Option<Dated<AnalysisReport>>> {
        let created_at: Option<String> = self
            .conn
            .query_row(
                "SELECT created_at FROM analysis_reports WHERE campaign_id = ?1 AND variant = ?2",
                params![campaign_id, variant],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| self.sql(e))?;
        let Some(created_at) = created_at else {
            return Ok(None);
        };
        Ok(self
            .analysis_report(campaign_id, variant)?
            .map(|value| Dated { created_at, value }))
    }

    /// The campaign's stored comparison (`sweep compare`), from its tables.
    pub fn stored_comparison(&self, campaign_id: i64) -> Result<Option<Dated<CompareReport>>> {
        let head: Option<(String, String, String)> = self
            .conn
            .query_row(
                "SELECT created_at, reference, report_json FROM compare_reports WHERE campaign_id = ?1",
                [campaign_id],
                |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
            )
            .optional()
            .map_err(|e| self.sql(e))?;
        let Some((created_at, reference, json)) = head else {
            return Ok(None);
        };
        // The JSON copy writes NaN as null, so it does not read back into
        // the report's floats: the rows are read from the tables, and only
        // what the tables lack (notes, the test count, why this reference)
        // from the JSON.
        let json: serde_json::Value =
            serde_json::from_str(&json).map_err(|e| StoreError::Other {
                path: self.path.clone(),
                message: format!("stored comparison does not parse: {e}"),
            })?;
        let notes = json["notes"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|n| n.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default();
        let value = CompareReport {
            campaign: json["campaign"].as_str().unwrap_or_default().to_string(),
            reference,
            reference_source: json["reference_source"]
                .as_str()
                .unwrap_or_default()
                .to_string(),
            comparisons: self.comparison_rows(campaign_id)?,
            costs: self.cost_rows(campaign_id)?,
            tests: json["tests"].as_u64().unwrap_or(0) as usize,
            notes,
        };
        Ok(Some(Dated { created_at, value }))
    }

    /// The comparisons, rate by rate (fastest first), variant by variant
    /// (spec order), observable by name (the table keeps no order of its own).
    fn comparison_rows(&self, campaign_id: i64) -> Result<Vec<Comparison>> {
        let mut st = self
            .conn
            .prepare(
                "SELECT variant, rate, observable, reference_n, reference_mean, reference_sem, variant_n,
                        variant_mean, variant_sem, difference, difference_se, dof, z, relative_difference,
                        ci90_low, ci90_high, tolerance, tolerance_rule, p_value, p_holm, verdict, test,
                        seeds_needed, paired_r
                 FROM comparisons c WHERE campaign_id = ?1
                 ORDER BY (SELECT MIN(strain_per_step) FROM jobs j JOIN campaign_jobs cj ON cj.job_id = j.id
                           WHERE cj.campaign_id = c.campaign_id AND cj.rate = c.rate) DESC,
                          (SELECT position FROM variants v WHERE v.campaign_id = c.campaign_id AND v.variant = c.variant),
                          observable",
            )
            .map_err(|e| self.sql(e))?;
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        let rows = st
            .query_map([campaign_id], |r| {
                let observable: String = r.get(2)?;
                let verdict: String = r.get(20)?;
                let stat = |n: usize, mean: usize, sem: usize| -> rusqlite::Result<Stat> {
                    Ok(Stat {
                        n: r.get::<_, i64>(n)? as usize,
                        mean: nan(r.get(mean)?),
                        sd: f64::NAN,
                        sem: nan(r.get(sem)?),
                    })
                };
                Ok((
                    observable,
                    verdict,
                    Comparison {
                        variant: r.get(0)?,
                        rate: r.get(1)?,
                        observable: Observable::P095,
                        reference: stat(3, 4, 5)?,
                        value: stat(6, 7, 8)?,
                        difference: nan(r.get(9)?),
                        difference_se: nan(r.get(10)?),
                        dof: nan(r.get(11)?),
                        z: nan(r.get(12)?),
                        relative_difference: nan(r.get(13)?),
                        ci90: [nan(r.get(14)?), nan(r.get(15)?)],
                        tolerance: nan(r.get(16)?),
                        tolerance_rule: r.get(17)?,
                        p_value: nan(r.get(18)?),
                        p_holm: nan(r.get(19)?),
                        verdict: Verdict::Undecided,
                        test: r.get(21)?,
                        seeds_needed: r.get::<_, Option<i64>>(22)?.map(|n| n as u64),
                        paired_r: r.get(23)?,
                        paired_sd: f64::NAN,
                    },
                ))
            })
            .map_err(|e| self.sql(e))?;
        let mut out = Vec::new();
        for row in rows {
            let (observable, verdict, mut c) = row.map_err(|e| self.sql(e))?;
            let unknown = |what: &str, name: &str| StoreError::Other {
                path: self.path.clone(),
                message: format!("stored comparison: unknown {what} {name:?}"),
            };
            c.observable =
                Observable::parse(&observable).ok_or_else(|| unknown("observable", &observable))?;
            c.verdict = [Verdict::Equivalent, Verdict::Different, Verdict::Undecided]
                .into_iter()
                .find(|v| v.name() == verdict)
                .ok_or_else(|| unknown("verdict", &verdict))?;
            out.push(c);
        }
        Ok(out)
    }

    fn cost_rows(&self, campaign_id: i64) -> Result<Vec<VariantCost>> {
        let mut st = self
            .conn
            .prepare(
                "SELECT variant, rate, jobs, cpu_seconds_per_job, cpu_seconds_sem, wall_seconds_per_job,
                        particle_steps_per_job, ns_per_particle_step, speedup
                 FROM variant_costs c WHERE campaign_id = ?1
                 ORDER BY (SELECT position FROM variants v WHERE v.campaign_id = c.campaign_id AND v.variant = c.variant),
                          (SELECT MIN(strain_per_step) FROM jobs j JOIN campaign_jobs cj ON cj.job_id = j.id
                           WHERE cj.campaign_id = c.campaign_id AND cj.rate = c.rate) DESC",
            )
            .map_err(|e| self.sql(e))?;
        let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
        let rows = st
            .query_map([campaign_id], |r| {
                Ok(VariantCost {
                    variant: r.get(0)?,
                    rate: r.get(1)?,
                    jobs: r.get::<_, i64>(2)? as usize,
                    cpu_seconds_per_job: nan(r.get(3)?),
                    cpu_seconds_sem: nan(r.get(4)?),
                    wall_seconds_per_job: nan(r.get(5)?),
                    particle_steps_per_job: r.get(6)?,
                    ns_per_particle_step: nan(r.get(7)?),
                    speedup: nan(r.get(8)?),
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }

    /// The snapshots recorded by the campaign's jobs (without their states),
    /// by variant position, rate, seed and step.
    pub fn campaign_snapshots(&self, campaign_id: i64) -> Result<Vec<SnapshotRecordOf>> {
        let mut st = self
            .conn
            .prepare(
                "SELECT s.job_id, cj.variant, cj.rate, j.seed, j.params_json, s.step, s.phase, s.label,
                        s.density, s.time_ns, s.particles
                 FROM snapshots s JOIN jobs j ON j.id = s.job_id
                 JOIN campaign_jobs cj ON cj.job_id = s.job_id AND cj.campaign_id = ?1
                 LEFT JOIN variants v ON v.campaign_id = cj.campaign_id AND v.variant = cj.variant
                 ORDER BY v.position, cj.rate, j.seed, s.step",
            )
            .map_err(|e| self.sql(e))?;
        let rows = st
            .query_map([campaign_id], |r| {
                Ok(SnapshotRecordOf {
                    job_id: r.get(0)?,
                    variant: r.get(1)?,
                    rate: r.get(2)?,
                    seed: r.get::<_, i64>(3)? as u64,
                    params_json: r.get(4)?,
                    meta: SnapshotMeta {
                        step: r.get::<_, i64>(5)? as u64,
                        phase: r.get(6)?,
                        label: r.get(7)?,
                        density: r.get(8)?,
                        time_ns: r.get(9)?,
                        particles: r.get::<_, i64>(10)? as usize,
                    },
                })
            })
            .map_err(|e| self.sql(e))?;
        rows.collect::<std::result::Result<_, _>>()
            .map_err(|e| self.sql(e))
    }
}
