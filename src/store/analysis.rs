//! Reading a campaign's finished jobs for the analysis, and storing its results.

use rusqlite::{params, OptionalExtension};

use super::{fin, JobStatus, Result, Store, StoreError};
use crate::analysis::asymptote::Asymptote;
use crate::analysis::data::{CampaignData, JobCost, JobCurves, RateData};
use crate::analysis::{AnalysisReport, RateLaw, RelaxationResult};
use crate::engine::valid::{strain_rate_per_s, time_step_s};
use crate::engine::Phase;
use crate::sweep::{SweepSpec, Variant};

/// A campaign's stored spec, expanded again: its variants and rates.
pub struct StoredCampaign {
    pub id: i64,
    pub name: String,
    pub spec: SweepSpec,
    pub variants: Vec<Variant>,
}

impl Store {
    /// The current revision of the campaign named `name`, or the campaign
    /// registered last: (id, name).
    pub fn find_campaign(&self, name: Option<&str>) -> Result<Option<(i64, String)>> {
        match name {
            None => self.latest_campaign(),
            Some(n) => self
                .conn
                .query_row(
                    "SELECT id, name FROM campaigns WHERE name = ?1 ORDER BY registered_seq DESC, id DESC LIMIT 1",
                    [n],
                    |r| Ok((r.get(0)?, r.get(1)?)),
                )
                .optional()
                .map_err(|e| self.sql(e)),
        }
    }

    /// The names of the current campaigns.
    pub fn campaign_names(&self) -> Result<Vec<String>> {
        Ok(self
            .current_campaigns()?
            .into_iter()
            .map(|c| c.name)
            .collect())
    }

    /// A campaign's resolved spec, parsed and expanded into its variants.
    pub fn stored_campaign(&self, campaign_id: i64) -> Result<StoredCampaign> {
        let (name, resolved): (String, String) = self
            .conn
            .query_row(
                "SELECT name, resolved_json FROM campaigns WHERE id = ?1",
                [campaign_id],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .map_err(|e| self.sql(e))?;
        let other = |message: String| StoreError::Other {
            path: self.path.clone(),
            message,
        };
        let spec: SweepSpec = serde_json::from_str(&resolved)
            .map_err(|e| other(format!("campaign {name}: stored spec does not parse: {e}")))?;
        let variants = spec.variants().map_err(|e| {
            other(format!(
                "campaign {name}: stored spec: {}: {}",
                e.path, e.message
            ))
        })?;
        Ok(StoredCampaign {
            id: campaign_id,
            name,
            spec,
            variants,
        })
    }

    /// The finished jobs of one variant of a campaign, rate by rate in spec order.
    pub fn campaign_data(
        &self,
        campaign: &StoredCampaign,
        variant: &Variant,
    ) -> Result<CampaignData> {
        let spec = &campaign.spec;
        let scene = &variant.scene;
        let dt_s = time_step_s(&scene.protocol, &scene.model.material);
        let mut rates = Vec::new();
        let mut jobs_of = self
            .conn
            .prepare_cached(
                // A job started from a shared prefix is charged what the
                // prefix cost its source job: the cost of the job computed whole.
                "SELECT j.id, j.seed, j.status, j.wall_seconds + COALESCE(p.wall_seconds, 0),
                    j.cpu_seconds + COALESCE(p.cpu_seconds, 0), j.steps * j.particles,
                    COALESCE(j.error, '')
                 FROM campaign_jobs cj JOIN jobs j ON j.id = cj.job_id
                 LEFT JOIN prefixes p ON p.id = j.prefix_id
                 WHERE cj.campaign_id = ?1 AND cj.variant = ?2 AND cj.rate = ?3 ORDER BY j.seed",
            )
            .map_err(|e| self.sql(e))?;
        type JobRowData = (String, i64, String, f64, f64, f64, String);
        for rate in &spec.rates {
            let strain = spec.strain_of(rate, scene);
            let jobs: Vec<JobRowData> = jobs_of
                .query_map(params![campaign.id, variant.label, rate.name], |r| {
                    Ok((
                        r.get(0)?,
                        r.get(1)?,
                        r.get(2)?,
                        r.get(3)?,
                        r.get(4)?,
                        r.get(5)?,
                        r.get(6)?,
                    ))
                })
                .map_err(|e| self.sql(e))?
                .collect::<std::result::Result<_, _>>()
                .map_err(|e| self.sql(e))?;
            let mut done = Vec::new();
            let mut failed = Vec::new();
            for (id, seed, status, wall, cpu, particle_steps, error) in &jobs {
                match JobStatus::parse(status) {
                    Some(JobStatus::Done) => {}
                    Some(JobStatus::Failed) => {
                        failed.push((*seed as u64, error.clone()));
                        continue;
                    }
                    _ => continue,
                }
                let mut curves = self.job_curves(id, *seed as u64)?;
                curves.cost = JobCost {
                    wall_seconds: *wall,
                    cpu_seconds: *cpu,
                    particle_steps: *particle_steps,
                };
                done.push(curves);
            }
            rates.push(RateData {
                name: rate.name.clone(),
                strain_per_step: strain,
                strain_rate_per_s: strain_rate_per_s(strain, dt_s),
                jobs_expected: jobs.len(),
                failed,
                jobs: done,
            });
        }
        Ok(CampaignData {
            campaign: campaign.name.clone(),
            variant: variant.label.clone(),
            particles: scene.particles,
            initial_density: scene.protocol.initial_density,
            target_density: scene.protocol.target_density,
            density_step: scene.protocol.sampling.density_step,
            model: scene.model.clone(),
            rates,
            reference_rate: spec.analysis.reference_rate.clone(),
        })
    }

    /// One job's curves from its stored samples (cost left at zero).
    pub fn job_curves(&self, job_id: &str, seed: u64) -> Result<JobCurves> {
        let mut samples_of = self
            .conn
            .prepare_cached(
                "SELECT phase, time_ns, phase_time_ns, density, pressure_mpa, coordination, block_steps
                 FROM samples WHERE job_id = ?1 ORDER BY step",
            )
            .map_err(|e| self.sql(e))?;
        let mut curves = JobCurves {
            seed,
            ..Default::default()
        };
        let rows = samples_of
            .query_map([job_id], |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, f64>(1)?,
                    r.get::<_, f64>(2)?,
                    r.get::<_, f64>(3)?,
                    r.get::<_, f64>(4)?,
                    r.get::<_, f64>(5)?,
                    r.get::<_, i64>(6)?,
                ))
            })
            .map_err(|e| self.sql(e))?;
        // The pressure at the end of compression: the last compression sample
        // when it is a block of one step (MODEL_VERSION ≥ 4).
        let mut end_of_compression = None;
        for row in rows {
            let (phase, t, tp, rho, p, k, block) = row.map_err(|e| self.sql(e))?;
            let phase = Phase::from_name(&phase).ok_or_else(|| StoreError::Other {
                path: self.path.clone(),
                message: format!("job {job_id}: a sample of unknown phase {phase:?}"),
            })?;
            match phase {
                Phase::Compression => {
                    curves.compression.push((rho, p, k));
                    end_of_compression = (block == 1).then_some(p);
                }
                Phase::PostRelax => curves.relaxation.push((tp, p)),
                _ => {}
            }
            curves.timeline.push((t, phase, p));
        }
        // The relaxation starts from it, at t = 0, not from its first block mean.
        if let Some(p) = end_of_compression.filter(|_| !curves.relaxation.is_empty()) {
            curves.relaxation.insert(0, (0.0, p));
        }
        Ok(curves)
    }

    /// The stored report of a campaign's last analysis (read back exactly,
    /// NaN included, from its binary copy).
    pub fn analysis_report(
        &self,
        campaign_id: i64,
        variant: &str,
    ) -> Result<Option<AnalysisReport>> {
        let bytes: Option<Vec<u8>> = self
            .conn
            .query_row(
                "SELECT report_bytes FROM analysis_reports WHERE campaign_id = ?1 AND variant = ?2",
                params![campaign_id, variant],
                |r| r.get(0),
            )
            .optional()
            .map_err(|e| self.sql(e))?;
        bytes
            .map(|b| {
                bincode::serde::decode_from_slice(&b, bincode::config::standard())
                    .map(|(report, _)| report)
                    .map_err(|e| StoreError::Other {
                        path: self.path.clone(),
                        message: format!("stored analysis report does not decode: {e}"),
                    })
            })
            .transpose()
    }

    /// Replace the analysis results of one variant of a campaign, in one transaction.
    pub fn save_analysis(
        &mut self,
        campaign_id: i64,
        variant: &str,
        report: &AnalysisReport,
    ) -> Result<()> {
        self.transaction(|tx| save_analysis_rows(tx, campaign_id, variant, report))
    }
}

/// Inside a transaction: delete a variant's analysis rows and write the report's.
fn save_analysis_rows(
    tx: &rusqlite::Transaction,
    campaign_id: i64,
    variant: &str,
    report: &AnalysisReport,
) -> rusqlite::Result<()> {
    for table in [
        "analysis_reports",
        "ensemble_densification",
        "ensemble_relaxation",
        "relaxation_fits",
        "rate_law",
        "rate_coefficients",
        "dynamic_pressure",
        "asymptote",
        "asymptote_curve",
        "asymptote_density_errors",
    ] {
        tx.execute(
            &format!("DELETE FROM {table} WHERE campaign_id = ?1 AND variant = ?2"),
            params![campaign_id, variant],
        )?;
    }
    tx.execute(
        "INSERT INTO analysis_reports (campaign_id, variant, created_at, options_json, report_json, report_bytes)
         VALUES (?1, ?2, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), ?3, ?4, ?5)",
        params![
            campaign_id,
            variant,
            serde_json::to_string(&report.options).expect("serialises"),
            serde_json::to_string(report).expect("serialises"),
            bincode::serde::encode_to_vec(report, bincode::config::standard())
                .expect("serialises")
        ],
    )?;
    save_curves(tx, campaign_id, variant, report)?;
    save_relaxation_fits(tx, campaign_id, variant, &report.relaxation_fits)?;
    if let Some(l) = &report.rate_law {
        save_rate_law(tx, campaign_id, variant, l)?;
    }
    if let Some(a) = &report.asymptote {
        save_asymptote(tx, campaign_id, variant, a, report.asymptote_bootstrap_err)?;
    }
    Ok(())
}

/// The ensemble curves of a report, one row per point.
fn save_curves(
    tx: &rusqlite::Transaction,
    campaign_id: i64,
    variant: &str,
    report: &AnalysisReport,
) -> rusqlite::Result<()> {
    // One row per point of each ensemble curve; the densification
    // curves also carry the mean coordination.
    for (table, x, curves) in [
        ("ensemble_densification", "density", &report.densification),
        ("ensemble_relaxation", "t_ns", &report.relaxation),
    ] {
        let with_coordination = table == "ensemble_densification";
        let mut st = tx.prepare(&format!(
            "INSERT INTO {table} (campaign_id, variant, rate, {x}, mean_mpa, std_mpa, sem_mpa, count{})
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8{})",
            if with_coordination { ", coordination" } else { "" },
            if with_coordination { ", ?9" } else { "" }
        ))?;
        for c in curves {
            for i in 0..c.x.len() {
                let coordination = c.coordination.get(i).copied().and_then(fin);
                let count = c.count[i] as i64;
                let (std, sem) = (fin(c.std[i]), fin(c.sem[i]));
                let mut values: Vec<&dyn rusqlite::ToSql> = vec![
                    &campaign_id,
                    &variant,
                    &c.rate,
                    &c.x[i],
                    &c.mean[i],
                    &std,
                    &sem,
                    &count,
                ];
                if with_coordination {
                    values.push(&coordination);
                }
                st.execute(values.as_slice())?;
            }
        }
    }
    Ok(())
}

/// One row per relaxation fit.
fn save_relaxation_fits(
    tx: &rusqlite::Transaction,
    campaign_id: i64,
    variant: &str,
    fits: &[RelaxationResult],
) -> rusqlite::Result<()> {
    let mut st = tx.prepare(
        "INSERT INTO relaxation_fits (campaign_id, variant, rate, model, p0_mpa, p0_err, p0_boot,
            p1_mpa, p1_err, p1_boot, tau1_ns, tau1_err, tau1_boot, p2_mpa, p2_err, p2_boot,
            tau2_ns, tau2_err, tau2_boot, reduced_chi2, note)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21)",
    )?;
    for r in fits {
        let f = &r.fit;
        let b = r.bootstrap_err;
        let model = serde_json::to_value(f.model).expect("serialises");
        st.execute(params![
            campaign_id,
            variant,
            r.rate,
            model.as_str().unwrap_or(""),
            fin(f.p0),
            fin(f.p0_err),
            fin(b[0]),
            fin(f.p1),
            fin(f.p1_err),
            fin(b[1]),
            fin(f.tau1_ns),
            fin(f.tau1_err),
            fin(b[2]),
            fin(f.p2),
            fin(f.p2_err),
            fin(b[3]),
            fin(f.tau2_ns),
            fin(f.tau2_err),
            fin(b[4]),
            fin(f.reduced_chi2),
            f.note
        ])?;
    }
    Ok(())
}

/// The rate law, its coefficients per rate and the dynamic pressures.
fn save_rate_law(
    tx: &rusqlite::Transaction,
    campaign_id: i64,
    variant: &str,
    l: &RateLaw,
) -> rusqlite::Result<()> {
    tx.execute(
        "INSERT INTO rate_law (campaign_id, variant, reference, density_min, density_max,
            beta, beta_err, beta_boot, alpha, alpha_err, alpha_boot, alpha_low, alpha_high, alpha_fixed,
            k_v, k_v_err, c0_mpa, c0_err, power_chi2, power_aicc, log_chi2, log_aicc, log_k_mpa, log_k_err,
            preferred)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19,
            ?20, ?21, ?22, ?23, ?24, ?25)",
        params![
            campaign_id,
            variant,
            l.reference,
            l.window[0],
            l.window[1],
            fin(l.stage1.beta),
            fin(l.stage1.beta_err),
            fin(l.beta_bootstrap_err),
            fin(l.law.alpha),
            fin(l.law.alpha_err),
            fin(l.alpha_bootstrap_err),
            fin(l.law.alpha_interval[0]),
            fin(l.law.alpha_interval[1]),
            l.law.alpha_fixed as i64,
            fin(l.k_v),
            fin(l.k_v_err),
            fin(l.c0_mpa),
            fin(l.c0_err),
            fin(l.law.goodness.chi2),
            fin(l.law.goodness.aicc),
            fin(l.law.log_goodness.chi2),
            fin(l.law.log_goodness.aicc),
            fin(l.law.log_k),
            fin(l.law.log_k_err),
            l.preferred
        ],
    )?;
    for c in &l.coefficients {
        tx.execute(
            "INSERT INTO rate_coefficients (campaign_id, variant, rate, strain_rate_per_s, c_mpa, c_err, c_boot)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
            params![
                campaign_id,
                variant,
                c.rate,
                c.strain_rate_per_s,
                fin(c.c_mpa),
                fin(c.c_err),
                fin(c.c_bootstrap_err)
            ],
        )?;
    }
    for d in &l.dynamic {
        tx.execute(
            "INSERT OR REPLACE INTO dynamic_pressure (campaign_id, variant, rate, density, strain_rate_per_s,
                data_mpa, data_err, model_mpa)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)",
            params![
                campaign_id,
                variant,
                d.rate,
                d.density,
                d.strain_rate_per_s,
                fin(d.data_mpa),
                fin(d.data_err),
                fin(d.model_mpa)
            ],
        )?;
    }
    Ok(())
}

/// The asymptote's coefficients, curve and density errors.
fn save_asymptote(
    tx: &rusqlite::Transaction,
    campaign_id: i64,
    variant: &str,
    a: &Asymptote,
    bootstrap_err: [f64; 2],
) -> rusqlite::Result<()> {
    let [ab, bb] = bootstrap_err;
    tx.execute(
        "INSERT INTO asymptote (campaign_id, variant, density_min, density_max, a, a_err, a_boot, b, b_err, b_boot)
         VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
        params![
            campaign_id,
            variant,
            a.window[0],
            a.window[1],
            a.a,
            fin(a.a_err),
            fin(ab),
            a.b,
            fin(a.b_err),
            fin(bb)
        ],
    )?;
    for &(rho, p) in &a.curve {
        tx.execute(
            "INSERT OR REPLACE INTO asymptote_curve (campaign_id, variant, density, pressure_mpa)
             VALUES (?1, ?2, ?3, ?4)",
            params![campaign_id, variant, rho, p],
        )?;
    }
    for e in &a.density_errors {
        tx.execute(
            "INSERT INTO asymptote_density_errors (campaign_id, variant, rate, pressure_mpa, density,
                asymptote_density, difference)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
            params![
                campaign_id,
                variant,
                e.rate,
                e.pressure_mpa,
                e.density,
                fin(e.asymptote_density),
                fin(e.difference)
            ],
        )?;
    }
    Ok(())
}
