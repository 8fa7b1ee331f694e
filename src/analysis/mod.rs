//! Ensemble analysis of a campaign (MODEL.md §5): averages with uncertainties,
//! the relaxation law, the rate law and the high-density asymptote.
//!
//! Architecture invariant: no I/O and no SQL here. The input is
//! [`data::CampaignData`] (the store builds it), the output an
//! [`AnalysisReport`] that the CLI prints, the store saves and `plot` draws.
//! Uncertainties are 1σ. Each fit reports its formal error (from its
//! covariance, assuming independent errors) and, where a rate has several
//! seeds, a bootstrap error over seeds (seeded, reproducible), which also
//! captures the correlation between neighbouring points of a curve: prefer it.

pub mod asymptote;
pub mod data;
pub mod ensemble;
pub mod ratelaw;
pub mod relaxation;
pub mod stats;

use serde::{Deserialize, Serialize};

use crate::engine::contact::Coefficients;
use crate::engine::units::Units;
use asymptote::{Asymptote, DensityError};
use data::CampaignData;
use ensemble::EnsembleCurve;
use ratelaw::{CoefficientLaw, PowerFit, Series};
use relaxation::RelaxationFit;
use stats::{spread, Resampler};

/// Choices of the analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnalysisOptions {
    /// Reference rate of Δp; default the campaign spec's
    /// `analysis.reference_rate`, else `v3`, else the slowest rate.
    pub reference: Option<String>,
    /// Density window of the rate law and of the coordination fit; default the
    /// upper half of the compression, [(ρ₀ + ρ_target)/2, ρ_target].
    pub window: Option<[f64; 2]>,
    /// Fix α of the rate law instead of fitting it.
    pub alpha: Option<f64>,
    /// Bootstrap resamples over seeds (0: none).
    pub bootstrap: usize,
    pub seed: u64,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            reference: None,
            window: None,
            alpha: None,
            bootstrap: 200,
            seed: 1,
        }
    }
}

/// What was found per rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RateSummary {
    pub rate: String,
    pub strain_per_step: f64,
    pub strain_rate_per_s: f64,
    pub jobs_done: usize,
    pub jobs_expected: usize,
}

/// A relaxation fit with its bootstrap errors (NaN without bootstrap).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RelaxationResult {
    pub rate: String,
    pub fit: RelaxationFit,
    /// Bootstrap 1σ of p₀, p₁, τ₁, p₂, τ₂.
    pub bootstrap_err: [f64; 5],
    pub bootstrap_samples: usize,
}

/// c_v of one rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RateCoefficient {
    pub rate: String,
    pub strain_rate_per_s: f64,
    pub c_mpa: f64,
    pub c_err: f64,
    pub c_bootstrap_err: f64,
}

/// Dynamic minus static pressure at one density and rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DynamicPressure {
    pub rate: String,
    pub strain_rate_per_s: f64,
    pub density: f64,
    /// p(ρ, v) − p_stat(ρ) from the ensemble means, MPa, and its 1σ.
    pub data_mpa: f64,
    pub data_err: f64,
    /// k_v v^α (ρ − ρ₀)^β, MPa.
    pub model_mpa: f64,
}

/// The rate law and what follows from it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RateLaw {
    pub reference: String,
    pub reference_strain_rate_per_s: f64,
    pub window: [f64; 2],
    pub stage1: PowerFit,
    pub beta_bootstrap_err: f64,
    pub coefficients: Vec<RateCoefficient>,
    pub law: CoefficientLaw,
    pub alpha_bootstrap_err: f64,
    /// k_v (MPa s^α) and c₀ = −k_v v_ref^α (MPa), with 1σ.
    pub k_v: f64,
    pub k_v_err: f64,
    pub c0_mpa: f64,
    pub c0_err: f64,
    /// "power" or "logarithmic", by AICc.
    pub preferred: String,
    /// (ρ, p_stat in MPa).
    pub static_curve: Vec<(f64, f64)>,
    pub dynamic: Vec<DynamicPressure>,
}

/// Everything `sweep analyze` computes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnalysisReport {
    pub campaign: String,
    pub options: AnalysisOptions,
    pub initial_density: f64,
    pub target_density: f64,
    pub rates: Vec<RateSummary>,
    /// What is missing or could not be done, and why.
    pub notes: Vec<String>,
    pub densification: Vec<EnsembleCurve>,
    pub relaxation: Vec<EnsembleCurve>,
    pub relaxation_fits: Vec<RelaxationResult>,
    pub rate_law: Option<RateLaw>,
    pub asymptote: Option<Asymptote>,
    pub asymptote_bootstrap_err: [f64; 2],
}

/// The densities at which dynamic minus static pressure is reported.
pub const DYNAMIC_DENSITIES: [f64; 4] = [0.80, 0.85, 0.90, 0.95];

struct Curves {
    densification: Vec<EnsembleCurve>,
    relaxation: Vec<EnsembleCurve>,
}

fn curves(data: &CampaignData, grid: &[f64], picks: &[Vec<usize>]) -> Curves {
    let mut densification = Vec::new();
    let mut relaxation = Vec::new();
    for (rate, pick) in data.rates.iter().zip(picks) {
        let (d, r) = ensemble::curves_of(rate, pick, grid);
        densification.push(d);
        relaxation.push(r);
    }
    Curves {
        densification,
        relaxation,
    }
}

/// Stage-1 series of the rate law: Δp of each non-reference rate in the window.
fn series(
    c: &Curves,
    reference: usize,
    rho0: f64,
    window: [f64; 2],
    usable: &[usize],
) -> (Vec<usize>, Vec<Series>, bool) {
    let refc = &c.densification[reference];
    let mut known = true;
    let mut idx = Vec::new();
    let mut out = Vec::new();
    for &k in usable {
        if k == reference {
            continue;
        }
        let cur = &c.densification[k];
        let mut s = Series {
            x: vec![],
            y: vec![],
            sigma: vec![],
        };
        for (i, &rho) in cur.x.iter().enumerate() {
            if rho < window[0] - 1e-12 || rho > window[1] + 1e-12 {
                continue;
            }
            let (Some(pr), Some(er)) = (refc.mean_at(rho), refc.sem_at(rho)) else {
                continue;
            };
            let sigma = (cur.sem[i].powi(2) + er.powi(2)).sqrt();
            if !(sigma.is_finite() && sigma > 0.0) {
                known = false;
            }
            s.x.push(rho - rho0);
            s.y.push(cur.mean[i] - pr);
            s.sigma.push(sigma);
        }
        if s.x.len() >= 3 {
            idx.push(k);
            out.push(s);
        }
    }
    if !known {
        for s in &mut out {
            s.sigma.iter_mut().for_each(|v| *v = 1.0);
        }
    }
    (idx, out, known)
}

/// a, σ_a, b, σ_b and the (ρ, k_av) points of a coordination fit.
type CoordinationFit = (f64, f64, f64, f64, Vec<(f64, f64)>);

/// Fit k_av = a + bρ² to the pooled ensemble coordination in the window.
fn coordination_fit(c: &Curves, usable: &[usize], window: [f64; 2]) -> Option<CoordinationFit> {
    let mut pts = Vec::new();
    for &k in usable {
        let cur = &c.densification[k];
        for (i, &rho) in cur.x.iter().enumerate() {
            if rho >= window[0] - 1e-12
                && rho <= window[1] + 1e-12
                && cur.coordination[i].is_finite()
            {
                pts.push((rho, cur.coordination[i]));
            }
        }
    }
    if pts.len() < 3 {
        return None;
    }
    let ones = vec![1.0; pts.len()];
    let sq: Vec<f64> = pts.iter().map(|p| p.0 * p.0).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let (beta, cov, chi2) = stats::weighted_lstsq(&[ones.clone(), sq], &y, &ones)?;
    let s2 = chi2 / (pts.len() - 2) as f64;
    Some((
        beta[0],
        (cov[0][0] * s2).sqrt(),
        beta[1],
        (cov[1][1] * s2).sqrt(),
        pts,
    ))
}

/// Analyse a campaign's finished jobs.
pub fn analyze(data: &CampaignData, options: &AnalysisOptions) -> AnalysisReport {
    let mut notes = Vec::new();
    let grid = ensemble::density_grid(data);
    let rho0 = data.initial_density;
    let window = options
        .window
        .unwrap_or([0.5 * (rho0 + data.target_density), data.target_density]);
    let rates: Vec<RateSummary> = data
        .rates
        .iter()
        .map(|r| RateSummary {
            rate: r.name.clone(),
            strain_per_step: r.strain_per_step,
            strain_rate_per_s: r.strain_rate_per_s,
            jobs_done: r.jobs.len(),
            jobs_expected: r.jobs_expected,
        })
        .collect();
    for r in &rates {
        if r.jobs_done == 0 {
            notes.push(format!(
                "{}: no finished job of {} (missing from every fit)",
                r.rate, r.jobs_expected
            ));
        } else if r.jobs_done < r.jobs_expected {
            notes.push(format!(
                "{}: {} of {} jobs finished (partial ensemble)",
                r.rate, r.jobs_done, r.jobs_expected
            ));
        }
        if r.jobs_done == 1 {
            notes.push(format!(
                "{}: one seed, so no standard error and no bootstrap spread",
                r.rate
            ));
        }
    }
    let usable: Vec<usize> = (0..data.rates.len())
        .filter(|&k| !data.rates[k].jobs.is_empty())
        .collect();
    let all: Vec<Vec<usize>> = data
        .rates
        .iter()
        .map(|r| (0..r.jobs.len()).collect())
        .collect();
    let main = curves(data, &grid, &all);

    // Relaxation fits.
    let mut relaxation_fits = Vec::new();
    for &k in &usable {
        let cur = &main.relaxation[k];
        let sigma = cur
            .sem
            .iter()
            .all(|s| s.is_finite() && *s > 0.0)
            .then_some(cur.sem.as_slice());
        match relaxation::fit(&cur.x, &cur.mean, sigma, None, None) {
            Ok(fit) => relaxation_fits.push((k, fit)),
            Err(e) => notes.push(format!("{}: relaxation fit: {e}", data.rates[k].name)),
        }
    }

    // Reference rate: the option, else the campaign's own, else v3, else the slowest.
    let reference = match options.reference.as_ref().or(data.reference_rate.as_ref()) {
        Some(name) => match usable.iter().find(|&&k| &data.rates[k].name == name) {
            Some(&k) => Some(k),
            None => {
                notes.push(format!("rate law: reference rate {name} has no finished job"));
                None
            }
        },
        None => usable
            .iter()
            .find(|&&k| data.rates[k].name == "v3")
            .copied()
            .or_else(|| {
                let slowest = usable.iter().copied().min_by(|&a, &b| {
                    data.rates[a].strain_rate_per_s.total_cmp(&data.rates[b].strain_rate_per_s)
                });
                if let Some(k) = slowest {
                    notes.push(format!(
                        "rate law: no rate v3 with finished jobs; reference is the slowest rate, {}",
                        data.rates[k].name
                    ));
                }
                slowest
            }),
    };

    let rate_law_of = |c: &Curves,
                       reference: usize|
     -> Result<(Vec<usize>, PowerFit, CoefficientLaw), String> {
        let (idx, s, known) = series(c, reference, rho0, window, &usable);
        if idx.is_empty() {
            return Err("no rate besides the reference has data in the window".into());
        }
        let stage1 = fit_power(&s, known)?;
        let v_ref = data.rates[reference].strain_rate_per_s;
        let u: Vec<f64> = idx
            .iter()
            .map(|&k| data.rates[k].strain_rate_per_s / v_ref)
            .collect();
        let law = ratelaw::fit_coefficients(&u, &stage1.c, &stage1.c_err, options.alpha, known)?;
        Ok((idx, stage1, law))
    };
    use ratelaw::fit_power;

    let mut rate_law = None;
    if let Some(r) = reference {
        match rate_law_of(&main, r) {
            Ok((idx, stage1, law)) => {
                let v_ref = data.rates[r].strain_rate_per_s;
                let k_v = law.big_k / v_ref.powf(law.alpha);
                let k_v_err = law.big_k_err / v_ref.powf(law.alpha);
                let c0 = -law.big_k;
                let refc = &main.densification[r];
                let static_curve: Vec<(f64, f64)> = refc
                    .x
                    .iter()
                    .zip(&refc.mean)
                    .map(|(&rho, &p)| (rho, p + c0 * (rho - rho0).powf(stage1.beta)))
                    .collect();
                let mut dynamic = Vec::new();
                for &target in &DYNAMIC_DENSITIES {
                    for &k in &usable {
                        let cur = &main.densification[k];
                        let Some(&last) = cur.x.last() else { continue };
                        let rho = if target > last { last } else { target };
                        if target - rho > 0.01 + 1e-9 {
                            continue;
                        }
                        let (Some(p), Some(e), Some(pr), Some(er)) = (
                            cur.mean_at(rho),
                            cur.sem_at(rho),
                            refc.mean_at(rho),
                            refc.sem_at(rho),
                        ) else {
                            continue;
                        };
                        let x = rho - rho0;
                        let u = data.rates[k].strain_rate_per_s / v_ref;
                        dynamic.push(DynamicPressure {
                            rate: data.rates[k].name.clone(),
                            strain_rate_per_s: data.rates[k].strain_rate_per_s,
                            density: rho,
                            data_mpa: p - pr - c0 * x.powf(stage1.beta),
                            data_err: (e.powi(2) + er.powi(2)).sqrt(),
                            model_mpa: law.big_k * u.powf(law.alpha) * x.powf(stage1.beta),
                        });
                    }
                }
                // AICc where it is defined for both laws, else plain AIC (few rates).
                let (pa, la) = if law.goodness.aicc.is_finite() && law.log_goodness.aicc.is_finite()
                {
                    (law.goodness.aicc, law.log_goodness.aicc)
                } else {
                    (law.goodness.aic, law.log_goodness.aic)
                };
                let preferred = if pa <= la { "power" } else { "logarithmic" };
                rate_law = Some(RateLaw {
                    reference: data.rates[r].name.clone(),
                    reference_strain_rate_per_s: v_ref,
                    window,
                    coefficients: idx
                        .iter()
                        .enumerate()
                        .map(|(m, &k)| RateCoefficient {
                            rate: data.rates[k].name.clone(),
                            strain_rate_per_s: data.rates[k].strain_rate_per_s,
                            c_mpa: stage1.c[m],
                            c_err: stage1.c_err[m],
                            c_bootstrap_err: f64::NAN,
                        })
                        .collect(),
                    beta_bootstrap_err: f64::NAN,
                    stage1,
                    alpha_bootstrap_err: f64::NAN,
                    k_v,
                    k_v_err,
                    c0_mpa: c0,
                    c0_err: law.big_k_err,
                    preferred: preferred.into(),
                    law,
                    static_curve,
                    dynamic,
                });
            }
            Err(e) => notes.push(format!("rate law: {e}")),
        }
    }

    // Asymptote.
    let coefficients = Coefficients::new(&data.model);
    let units = Units::of(&data.model.material);
    let mut asymptote = None;
    match coordination_fit(&main, &usable, window) {
        Some((a, a_err, b, b_err, points)) => {
            // The regular packings span k = 3 (honeycomb) to 6 (hexagonal):
            // the asymptote is drawn where the fitted k_av lies in that range.
            let mut curve = Vec::new();
            for step in 0..=2800 {
                let rho = 0.5 + step as f64 * 0.00025;
                let k = a + b * rho * rho;
                if rho >= window[0] && (3.0..=6.0).contains(&k) {
                    curve.push((
                        rho,
                        units.stress_to_mpa(asymptote::pressure(&coefficients, rho, k)),
                    ));
                }
            }
            // Keep the high-pressure branch: from the last minimum of the
            // pressure on (where k_av still rises steeply the regular density
            // outruns ρ and the formula falls before it rises).
            if let Some(k_min) = (0..curve.len())
                .rev()
                .find(|&k| k == 0 || curve[k - 1].1 > curve[k].1)
            {
                if k_min > 0 {
                    notes.push(format!(
                        "asymptote: its high-pressure branch starts at ρ = {:.3} (below, k_av(ρ) rises faster than the regular packing allows)",
                        curve[k_min].0
                    ));
                }
                curve.drain(..k_min);
            }
            if curve.is_empty() {
                notes.push(format!(
                    "asymptote: the fitted k_av = {a:.3} + {b:.3} ρ² never lies between 3 and 6 for ρ in [0.5, 1.2]"
                ));
            }
            let mut density_errors = Vec::new();
            for &k in &usable {
                let cur = &main.densification[k];
                let (Some(&rho), Some(&p)) = (cur.x.last(), cur.mean.last()) else {
                    continue;
                };
                let ra = asymptote::density_at(&curve, p).unwrap_or(f64::NAN);
                density_errors.push(DensityError {
                    rate: data.rates[k].name.clone(),
                    pressure_mpa: p,
                    density: rho,
                    asymptote_density: ra,
                    difference: rho - ra,
                    asymptote_pressure_mpa: asymptote::pressure_at(&curve, rho).unwrap_or(f64::NAN),
                });
            }
            asymptote = Some(Asymptote {
                window,
                a,
                a_err,
                b,
                b_err,
                points,
                curve,
                density_errors,
            });
        }
        None => notes.push("asymptote: fewer than 3 coordination points in the window".into()),
    }

    // Bootstrap over seeds.
    let mut boot_relax: Vec<Vec<[f64; 5]>> = vec![Vec::new(); relaxation_fits.len()];
    let mut boot_beta = Vec::new();
    let mut boot_alpha = Vec::new();
    let mut boot_c: Vec<Vec<f64>> =
        vec![Vec::new(); rate_law.as_ref().map_or(0, |l| l.coefficients.len())];
    let mut boot_ab = (Vec::new(), Vec::new());
    let multi_seed = usable.iter().any(|&k| data.rates[k].jobs.len() > 1);
    if options.bootstrap > 0 && multi_seed {
        let mut rs = Resampler::new(options.seed);
        for _ in 0..options.bootstrap {
            let picks: Vec<Vec<usize>> = data
                .rates
                .iter()
                .map(|r| rs.indices(r.jobs.len()))
                .collect();
            let c = curves(data, &grid, &picks);
            for (m, (k, fit)) in relaxation_fits.iter().enumerate() {
                if data.rates[*k].jobs.len() < 2 {
                    continue;
                }
                let cur = &c.relaxation[*k];
                let sigma = cur
                    .sem
                    .iter()
                    .all(|s| s.is_finite() && *s > 0.0)
                    .then_some(cur.sem.as_slice());
                if let Ok(f) = relaxation::fit(&cur.x, &cur.mean, sigma, Some(fit), Some(fit.model))
                {
                    boot_relax[m].push([f.p0, f.p1, f.tau1_ns, f.p2, f.tau2_ns]);
                }
            }
            if let (Some(law), Some(r)) = (&rate_law, reference) {
                if let Ok((idx, s1, l)) = rate_law_of(&c, r) {
                    boot_beta.push(s1.beta);
                    boot_alpha.push(l.alpha);
                    for (m, coef) in law.coefficients.iter().enumerate() {
                        if let Some(pos) = idx.iter().position(|&k| data.rates[k].name == coef.rate)
                        {
                            boot_c[m].push(s1.c[pos]);
                        }
                    }
                }
            }
            if let Some((a, _, b, _, _)) = coordination_fit(&c, &usable, window) {
                boot_ab.0.push(a);
                boot_ab.1.push(b);
            }
        }
    }
    let relaxation_fits = relaxation_fits
        .into_iter()
        .enumerate()
        .map(|(m, (k, fit))| {
            let col = |q: usize| spread(&boot_relax[m].iter().map(|v| v[q]).collect::<Vec<_>>());
            RelaxationResult {
                rate: data.rates[k].name.clone(),
                fit,
                bootstrap_err: [col(0), col(1), col(2), col(3), col(4)],
                bootstrap_samples: boot_relax[m].len(),
            }
        })
        .collect();
    if let Some(law) = &mut rate_law {
        law.beta_bootstrap_err = spread(&boot_beta);
        law.alpha_bootstrap_err = if law.law.alpha_fixed {
            0.0
        } else {
            spread(&boot_alpha)
        };
        for (m, coef) in law.coefficients.iter_mut().enumerate() {
            coef.c_bootstrap_err = spread(&boot_c[m]);
        }
    }
    AnalysisReport {
        campaign: data.campaign.clone(),
        options: options.clone(),
        initial_density: rho0,
        target_density: data.target_density,
        rates,
        notes,
        densification: usable
            .iter()
            .map(|&k| main.densification[k].clone())
            .collect(),
        relaxation: usable.iter().map(|&k| main.relaxation[k].clone()).collect(),
        relaxation_fits,
        rate_law,
        asymptote,
        asymptote_bootstrap_err: [spread(&boot_ab.0), spread(&boot_ab.1)],
    }
}
