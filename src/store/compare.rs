//! Storing the results of `sweep compare`: one report per campaign, replaced
//! by each comparison, with its rows in `comparisons` and `variant_costs`.

use rusqlite::params;

use super::{fin, Result, Store};
use crate::analysis::compare::CompareReport;

impl Store {
    /// Replace a campaign's comparison results, in one transaction.
    pub fn save_compare(
        &mut self,
        campaign_id: i64,
        options_json: &str,
        report: &CompareReport,
    ) -> Result<()> {
        self.transaction(|tx| write(tx, campaign_id, options_json, report))
    }
}

fn write(
    tx: &rusqlite::Transaction,
    campaign_id: i64,
    options_json: &str,
    report: &CompareReport,
) -> rusqlite::Result<()> {
    for table in ["compare_reports", "comparisons", "variant_costs"] {
        tx.execute(
            &format!("DELETE FROM {table} WHERE campaign_id = ?1"),
            [campaign_id],
        )?;
    }
    tx.execute(
        "INSERT INTO compare_reports (campaign_id, created_at, reference, options_json, report_json)
         VALUES (?1, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), ?2, ?3, ?4)",
        params![
            campaign_id,
            report.reference,
            options_json,
            serde_json::to_string(report).expect("serialises")
        ],
    )?;
    let mut st = tx.prepare(
        "INSERT INTO comparisons (campaign_id, variant, rate, observable, unit, reference,
            reference_n, reference_mean, reference_sem, variant_n, variant_mean, variant_sem,
            difference, difference_se, dof, z, relative_difference, ci90_low, ci90_high,
            tolerance, tolerance_rule, p_value, p_holm, verdict, test, seeds_needed, paired_r)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18,
            ?19, ?20, ?21, ?22, ?23, ?24, ?25, ?26, ?27)",
    )?;
    for c in &report.comparisons {
        st.execute(params![
            campaign_id,
            c.variant,
            c.rate,
            c.observable.name(),
            c.observable.unit(),
            report.reference,
            c.reference.n as i64,
            fin(c.reference.mean),
            fin(c.reference.sem),
            c.value.n as i64,
            fin(c.value.mean),
            fin(c.value.sem),
            fin(c.difference),
            fin(c.difference_se),
            fin(c.dof),
            fin(c.z),
            fin(c.relative_difference),
            fin(c.ci90[0]),
            fin(c.ci90[1]),
            fin(c.tolerance),
            c.tolerance_rule,
            fin(c.p_value),
            fin(c.p_holm),
            c.verdict.name(),
            c.test,
            c.seeds_needed.map(|n| n as i64),
            c.paired_r.and_then(fin)
        ])?;
    }
    let mut st = tx.prepare(
        "INSERT INTO variant_costs (campaign_id, variant, rate, jobs, cpu_seconds_per_job, cpu_seconds_sem,
            wall_seconds_per_job, particle_steps_per_job, ns_per_particle_step, speedup)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
    )?;
    for c in &report.costs {
        st.execute(params![
            campaign_id,
            c.variant,
            c.rate,
            c.jobs as i64,
            fin(c.cpu_seconds_per_job),
            fin(c.cpu_seconds_sem),
            fin(c.wall_seconds_per_job),
            c.particle_steps_per_job,
            fin(c.ns_per_particle_step),
            fin(c.speedup)
        ])?;
    }
    Ok(())
}
