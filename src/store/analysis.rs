//! Reading a campaign's finished jobs for the analysis, and storing its results.

use rusqlite::{params, OptionalExtension};

use super::{Result, Store, StoreError};
use crate::analysis::data::{CampaignData, JobCurves, RateData};
use crate::analysis::AnalysisReport;
use crate::engine::units::Units;
use crate::sweep::SweepSpec;

impl Store {
    /// The campaign named `name`, or the latest one: (id, name).
    pub fn find_campaign(&self, name: Option<&str>) -> Result<Option<(i64, String)>> {
        match name {
            None => self.latest_campaign(),
            Some(n) => self
                .conn
                .query_row(
                    "SELECT id, name FROM campaigns WHERE name = ?1 ORDER BY id DESC LIMIT 1",
                    [n],
                    |r| Ok((r.get(0)?, r.get(1)?)),
                )
                .optional()
                .map_err(|e| self.sql(e)),
        }
    }

    /// The finished jobs of a campaign, rate by rate in spec order.
    pub fn campaign_data(&self, campaign_id: i64) -> Result<CampaignData> {
        let (name, resolved): (String, String) = self
            .conn
            .query_row(
                "SELECT name, resolved_json FROM campaigns WHERE id = ?1",
                [campaign_id],
                |r| Ok((r.get(0)?, r.get(1)?)),
            )
            .map_err(|e| self.sql(e))?;
        let spec: SweepSpec = serde_json::from_str(&resolved).map_err(|e| StoreError::Other {
            path: self.path.clone(),
            message: format!("campaign {name}: stored spec does not parse: {e}"),
        })?;
        let dt_s = spec.protocol.dt_factor * Units::of(&spec.model.material).time_s;
        let mut rates = Vec::new();
        let mut jobs_of = self
            .conn
            .prepare(
                "SELECT j.id, j.seed, j.status FROM campaign_jobs cj JOIN jobs j ON j.id = cj.job_id
                 WHERE cj.campaign_id = ?1 AND cj.rate = ?2 ORDER BY j.seed",
            )
            .map_err(|e| self.sql(e))?;
        let mut samples_of = self
            .conn
            .prepare(
                "SELECT phase, time_ns, phase_time_ns, density, pressure_mpa, coordination
                 FROM samples WHERE job_id = ?1 ORDER BY step",
            )
            .map_err(|e| self.sql(e))?;
        for rate in &spec.rates {
            let strain = spec.strain_of(rate);
            let jobs: Vec<(String, i64, String)> = jobs_of
                .query_map(params![campaign_id, rate.name], |r| {
                    Ok((r.get(0)?, r.get(1)?, r.get(2)?))
                })
                .map_err(|e| self.sql(e))?
                .collect::<std::result::Result<_, _>>()
                .map_err(|e| self.sql(e))?;
            let mut done = Vec::new();
            for (id, seed, status) in &jobs {
                if status != "done" {
                    continue;
                }
                let mut curves = JobCurves {
                    seed: *seed as u64,
                    ..Default::default()
                };
                let rows = samples_of
                    .query_map([id], |r| {
                        Ok((
                            r.get::<_, String>(0)?,
                            r.get::<_, f64>(1)?,
                            r.get::<_, f64>(2)?,
                            r.get::<_, f64>(3)?,
                            r.get::<_, f64>(4)?,
                            r.get::<_, f64>(5)?,
                        ))
                    })
                    .map_err(|e| self.sql(e))?;
                for row in rows {
                    let (phase, t, tp, rho, p, k) = row.map_err(|e| self.sql(e))?;
                    match phase.as_str() {
                        "compression" => curves.compression.push((rho, p, k)),
                        "post_relax" => curves.relaxation.push((tp, p)),
                        _ => {}
                    }
                    curves.timeline.push((t, phase, p));
                }
                done.push(curves);
            }
            rates.push(RateData {
                name: rate.name.clone(),
                strain_per_step: strain,
                strain_rate_per_s: 2.0 * strain / dt_s,
                jobs_expected: jobs.len(),
                jobs: done,
            });
        }
        Ok(CampaignData {
            campaign: name,
            initial_density: spec.protocol.initial_density,
            target_density: spec.protocol.target_density,
            density_step: spec.protocol.sampling.density_step,
            model: spec.model.clone(),
            rates,
            reference_rate: spec.analysis.reference_rate.clone(),
        })
    }

    /// The stored report of a campaign's last analysis (read back exactly,
    /// NaN included, from its binary copy).
    pub fn analysis_report(&self, campaign_id: i64) -> Result<Option<AnalysisReport>> {
        let bytes: Option<Vec<u8>> = self
            .conn
            .query_row(
                "SELECT report_bytes FROM analysis_reports WHERE campaign_id = ?1",
                [campaign_id],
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

    /// Replace a campaign's analysis results, in one transaction.
    pub fn save_analysis(&mut self, campaign_id: i64, report: &AnalysisReport) -> Result<()> {
        let path = self.path.clone();
        let sql = |source| StoreError::Sql {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(sql)?;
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
                &format!("DELETE FROM {table} WHERE campaign_id = ?1"),
                [campaign_id],
            )
            .map_err(sql)?;
        }
        tx.execute(
            "INSERT INTO analysis_reports (campaign_id, created_at, options_json, report_json, report_bytes)
             VALUES (?1, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), ?2, ?3, ?4)",
            params![
                campaign_id,
                serde_json::to_string(&report.options).expect("serialises"),
                serde_json::to_string(report).expect("serialises"),
                bincode::serde::encode_to_vec(report, bincode::config::standard())
                    .expect("serialises")
            ],
        )
        .map_err(sql)?;
        let fin = |v: f64| v.is_finite().then_some(v);
        {
            // One row per point of each ensemble curve; the densification
            // curves also carry the mean coordination.
            for (table, curves) in [
                ("ensemble_densification", &report.densification),
                ("ensemble_relaxation", &report.relaxation),
            ] {
                let with_coordination = table == "ensemble_densification";
                let mut st = tx
                    .prepare(&format!(
                        "INSERT INTO {table} VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7{})",
                        if with_coordination { ", ?8" } else { "" }
                    ))
                    .map_err(sql)?;
                for c in curves {
                    for i in 0..c.x.len() {
                        let common = params![
                            campaign_id,
                            c.rate,
                            c.x[i],
                            c.mean[i],
                            fin(c.std[i]),
                            fin(c.sem[i]),
                            c.count[i] as i64
                        ];
                        let coordination = c.coordination.get(i).copied().and_then(fin);
                        let mut values: Vec<&dyn rusqlite::ToSql> = common.to_vec();
                        if with_coordination {
                            values.push(&coordination);
                        }
                        st.execute(values.as_slice()).map_err(sql)?;
                    }
                }
            }
            let mut st = tx
                .prepare(
                    "INSERT INTO relaxation_fits VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12,
                     ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20)",
                )
                .map_err(sql)?;
            for r in &report.relaxation_fits {
                let f = &r.fit;
                let b = r.bootstrap_err;
                let model = serde_json::to_value(f.model).expect("serialises");
                st.execute(params![
                    campaign_id,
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
                ])
                .map_err(sql)?;
            }
        }
        if let Some(l) = &report.rate_law {
            tx.execute(
                "INSERT INTO rate_law VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13,
                 ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24)",
                params![
                    campaign_id,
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
            )
            .map_err(sql)?;
            for c in &l.coefficients {
                tx.execute(
                    "INSERT INTO rate_coefficients VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                    params![
                        campaign_id,
                        c.rate,
                        c.strain_rate_per_s,
                        fin(c.c_mpa),
                        fin(c.c_err),
                        fin(c.c_bootstrap_err)
                    ],
                )
                .map_err(sql)?;
            }
            for d in &l.dynamic {
                tx.execute(
                    "INSERT OR REPLACE INTO dynamic_pressure VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                    params![
                        campaign_id,
                        d.rate,
                        d.density,
                        d.strain_rate_per_s,
                        fin(d.data_mpa),
                        fin(d.data_err),
                        fin(d.model_mpa)
                    ],
                )
                .map_err(sql)?;
            }
        }
        if let Some(a) = &report.asymptote {
            let [ab, bb] = report.asymptote_bootstrap_err;
            tx.execute(
                "INSERT INTO asymptote VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
                params![
                    campaign_id,
                    a.window[0],
                    a.window[1],
                    a.a,
                    fin(a.a_err),
                    fin(ab),
                    a.b,
                    fin(a.b_err),
                    fin(bb)
                ],
            )
            .map_err(sql)?;
            for &(rho, p) in &a.curve {
                tx.execute(
                    "INSERT OR REPLACE INTO asymptote_curve VALUES (?1, ?2, ?3)",
                    params![campaign_id, rho, p],
                )
                .map_err(sql)?;
            }
            for e in &a.density_errors {
                tx.execute(
                    "INSERT INTO asymptote_density_errors VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                    params![
                        campaign_id,
                        e.rate,
                        e.pressure_mpa,
                        e.density,
                        fin(e.asymptote_density),
                        fin(e.difference)
                    ],
                )
                .map_err(sql)?;
            }
        }
        tx.commit().map_err(sql)
    }
}
