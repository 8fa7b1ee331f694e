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
pub mod compare;
pub mod data;
pub mod ensemble;
pub mod observables;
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
    /// The bootstrap spread of k_v over seeds (NaN without bootstrap, and in
    /// reports stored before it was computed).
    #[serde(default = "not_a_number")]
    pub k_v_bootstrap_err: f64,
    pub c0_mpa: f64,
    pub c0_err: f64,
    /// "power" or "logarithmic", by `criterion`.
    pub preferred: String,
    /// How `preferred` was decided: "AICc", or "AIC" with the reason when
    /// AICc is undefined (too few rates for the parameters).
    #[serde(default)]
    pub criterion: String,
    /// (ρ, p_stat in MPa).
    pub static_curve: Vec<(f64, f64)>,
    pub dynamic: Vec<DynamicPressure>,
}

/// Everything `sweep analyze` computes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AnalysisReport {
    pub campaign: String,
    /// The variant analysed ("" when the campaign has no axes).
    #[serde(default)]
    pub variant: String,
    /// The options as used: `reference` and `window` resolved (stored in
    /// `analysis_reports.options_json`).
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

/// How far below a density of [`DYNAMIC_DENSITIES`] a campaign may stop for
/// its last sampled density to stand for it.
const DYNAMIC_REACH: f64 = 0.01;
/// Rounding slack of a density compared with a bound: grid densities are
/// ρ₀ + kΔρ, so one that should equal a bound may miss it in the last bits.
const DENSITY_SLACK: f64 = 1e-12;
/// Slack of the reach of [`DYNAMIC_REACH`], for the same reason.
const REACH_SLACK: f64 = 1e-9;
/// Points in the window that a rate's Δp needs to enter stage 1 of the rate law.
const MIN_SERIES_POINTS: usize = 3;
/// Points in the window that the coordination fit needs (two parameters and
/// at least one degree of freedom for its scale).
const MIN_COORDINATION_POINTS: usize = 3;
/// The reference rate of Δp when neither the options nor the campaign name
/// one (the study's).
const DEFAULT_REFERENCE_RATE: &str = "v3";

/// Whether density `rho` lies in `window` (bounds included, up to rounding).
fn in_window(rho: f64, window: [f64; 2]) -> bool {
    rho >= window[0] - DENSITY_SLACK && rho <= window[1] + DENSITY_SLACK
}

/// Whether a standard error can weight a fit: finite and positive.
fn usable_sigma(sigma: f64) -> bool {
    sigma.is_finite() && sigma > 0.0
}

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

/// The input of stage 1 of the rate law: the rates (indices into
/// `data.rates`) whose Δp has enough points in the window, their series, and
/// whether every σ was usable (else all are 1 and the covariance is scaled).
struct Stage1Input {
    rates: Vec<usize>,
    series: Vec<Series>,
    known_sigma: bool,
}

/// Stage-1 series of the rate law: Δp of each non-reference rate in the window.
fn series(
    c: &Curves,
    reference: usize,
    rho0: f64,
    window: [f64; 2],
    usable: &[usize],
) -> Stage1Input {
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
            if !in_window(rho, window) {
                continue;
            }
            let (Some(pr), Some(er)) = (refc.mean_at(rho), refc.sem_at(rho)) else {
                continue;
            };
            let sigma = (cur.sem[i].powi(2) + er.powi(2)).sqrt();
            if !usable_sigma(sigma) {
                known = false;
            }
            s.x.push(rho - rho0);
            s.y.push(cur.mean[i] - pr);
            s.sigma.push(sigma);
        }
        if s.x.len() >= MIN_SERIES_POINTS {
            idx.push(k);
            out.push(s);
        }
    }
    if !known {
        for s in &mut out {
            s.sigma.iter_mut().for_each(|v| *v = 1.0);
        }
    }
    Stage1Input {
        rates: idx,
        series: out,
        known_sigma: known,
    }
}

/// A coordination fit k_av = a + bρ²: a, b with their 1σ, and the (ρ, k_av)
/// points fitted.
struct CoordinationFit {
    a: f64,
    a_err: f64,
    b: f64,
    b_err: f64,
    points: Vec<(f64, f64)>,
}

/// Fit k_av = a + bρ² to the pooled ensemble coordination in the window.
fn coordination_fit(c: &Curves, usable: &[usize], window: [f64; 2]) -> Option<CoordinationFit> {
    let mut pts = Vec::new();
    for &k in usable {
        let cur = &c.densification[k];
        for (i, &rho) in cur.x.iter().enumerate() {
            if in_window(rho, window) && cur.coordination[i].is_finite() {
                pts.push((rho, cur.coordination[i]));
            }
        }
    }
    if pts.len() < MIN_COORDINATION_POINTS {
        return None;
    }
    let ones = vec![1.0; pts.len()];
    let sq: Vec<f64> = pts.iter().map(|p| p.0 * p.0).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let (beta, cov, chi2) = stats::weighted_lstsq(&[ones.clone(), sq], &y, &ones)?;
    let s2 = chi2 / (pts.len() - 2) as f64;
    Some(CoordinationFit {
        a: beta[0],
        a_err: (cov[0][0] * s2).sqrt(),
        b: beta[1],
        b_err: (cov[1][1] * s2).sqrt(),
        points: pts,
    })
}

/// The standard errors of a curve as fit weights, when every one is usable.
fn weights(curve: &EnsembleCurve) -> Option<&[f64]> {
    curve
        .sem
        .iter()
        .all(|&s| usable_sigma(s))
        .then_some(curve.sem.as_slice())
}

/// What is fixed for one analysis: the campaign, the options, the grid and
/// the window, and which rates have finished jobs.
struct Setup<'a> {
    data: &'a CampaignData,
    options: &'a AnalysisOptions,
    grid: Vec<f64>,
    rho0: f64,
    window: [f64; 2],
    /// Rates (indices into `data.rates`) with at least one finished job.
    usable: Vec<usize>,
}

/// Per-rate job counts, and notes on partial or single-seed ensembles.
/// The words of the engine's message for a job stopped by its energy
/// ledger (sim::check_ledger), by which analyses tell it from instabilities.
pub const LEDGER_FAILURE: &str = "energy ledger imbalance";

fn rate_summaries(data: &CampaignData, notes: &mut Vec<String>) -> Vec<RateSummary> {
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
    for r in &data.rates {
        if r.failed.is_empty() {
            continue;
        }
        let books = r
            .failed
            .iter()
            .filter(|(_, why)| why.contains(LEDGER_FAILURE))
            .count();
        let books = if books > 0 {
            format!(", {books} of them because their energy books did not close")
        } else {
            String::new()
        };
        let seeds: Vec<String> = r.failed.iter().map(|(s, _)| s.to_string()).collect();
        notes.push(format!(
            "{}: {} job(s) failed (seed(s) {}){books}: left out of every average and fit (`sweep status` lists why)",
            r.name,
            r.failed.len(),
            seeds.join(", ")
        ));
    }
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
    rates
}

/// The relaxation law of every usable rate: (rate index, fit).
fn relaxation_fits(
    s: &Setup,
    curves: &Curves,
    notes: &mut Vec<String>,
) -> Vec<(usize, RelaxationFit)> {
    let mut fits = Vec::new();
    for &k in &s.usable {
        let cur = &curves.relaxation[k];
        match relaxation::fit(&cur.x, &cur.mean, weights(cur), None, None) {
            Ok(fit) => fits.push((k, fit)),
            Err(e) => notes.push(format!("{}: relaxation fit: {e}", s.data.rates[k].name)),
        }
    }
    fits
}

/// The reference rate of Δp: the option, else the campaign's own, else v3,
/// else the slowest rate with finished jobs.
fn reference_rate(s: &Setup, notes: &mut Vec<String>) -> Option<usize> {
    let data = s.data;
    match s.options.reference.as_ref().or(data.reference_rate.as_ref()) {
        Some(name) => match s.usable.iter().find(|&&k| &data.rates[k].name == name) {
            Some(&k) => Some(k),
            None => {
                notes.push(format!("rate law: reference rate {name} has no finished job"));
                None
            }
        },
        None => s
            .usable
            .iter()
            .find(|&&k| data.rates[k].name == DEFAULT_REFERENCE_RATE)
            .copied()
            .or_else(|| {
                let slowest = s.usable.iter().copied().min_by(|&a, &b| {
                    data.rates[a]
                        .strain_rate_per_s
                        .total_cmp(&data.rates[b].strain_rate_per_s)
                });
                if let Some(k) = slowest {
                    notes.push(format!(
                        "rate law: no rate {DEFAULT_REFERENCE_RATE} with finished jobs; reference is the slowest rate, {}",
                        data.rates[k].name
                    ));
                }
                slowest
            }),
    }
}

/// Both stages of the rate law on one set of curves.
struct RateLawFit {
    /// The rates fitted (indices into `data.rates`), in the order of `stage1.c`.
    rates: Vec<usize>,
    /// β and the c_v.
    stage1: PowerFit,
    /// c_v = c₀ + k_v v^α, and the logarithmic law.
    law: CoefficientLaw,
}

fn fit_rate_law(s: &Setup, curves: &Curves, reference: usize) -> Result<RateLawFit, String> {
    let Stage1Input {
        rates: idx,
        series,
        known_sigma: known,
    } = series(curves, reference, s.rho0, s.window, &s.usable);
    if idx.is_empty() {
        return Err("no rate besides the reference has data in the window".into());
    }
    let stage1 = ratelaw::fit_power(&series, known)?;
    let v_ref = s.data.rates[reference].strain_rate_per_s;
    let u: Vec<f64> = idx
        .iter()
        .map(|&k| s.data.rates[k].strain_rate_per_s / v_ref)
        .collect();
    let law = ratelaw::fit_coefficients(&u, &stage1.c, &stage1.c_err, s.options.alpha, known)?;
    Ok(RateLawFit {
        rates: idx,
        stage1,
        law,
    })
}

/// Dynamic minus static pressure p(ρ, v) − p_stat(ρ) of every usable rate at
/// the densities of [`DYNAMIC_DENSITIES`] (the last sampled density when the
/// campaign stops within 0.01 below one).
fn dynamic_pressures(
    s: &Setup,
    curves: &Curves,
    reference: usize,
    stage1: &PowerFit,
    law: &CoefficientLaw,
) -> Vec<DynamicPressure> {
    let refc = &curves.densification[reference];
    let v_ref = s.data.rates[reference].strain_rate_per_s;
    let c0 = -law.big_k;
    let mut dynamic = Vec::new();
    for &target in &DYNAMIC_DENSITIES {
        for &k in &s.usable {
            let cur = &curves.densification[k];
            let Some(&last) = cur.x.last() else { continue };
            let rho = if target > last { last } else { target };
            if target - rho > DYNAMIC_REACH + REACH_SLACK {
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
            let x = rho - s.rho0;
            let u = s.data.rates[k].strain_rate_per_s / v_ref;
            dynamic.push(DynamicPressure {
                rate: s.data.rates[k].name.clone(),
                strain_rate_per_s: s.data.rates[k].strain_rate_per_s,
                density: rho,
                data_mpa: p - pr - c0 * x.powf(stage1.beta),
                data_err: (e.powi(2) + er.powi(2)).sqrt(),
                model_mpa: law.big_k * u.powf(law.alpha) * x.powf(stage1.beta),
            });
        }
    }
    dynamic
}

/// The law of c_v that the information criterion prefers, "power" or
/// "logarithmic", and the criterion: AICc where it is defined for both laws,
/// else plain AIC (few rates) with the reason.
fn preferred_law(law: &CoefficientLaw) -> (&'static str, String) {
    let (pa, la, criterion) = if law.goodness.aicc.is_finite() && law.log_goodness.aicc.is_finite()
    {
        (law.goodness.aicc, law.log_goodness.aicc, "AICc".to_string())
    } else {
        (
            law.goodness.aic,
            law.log_goodness.aic,
            format!(
                "AIC, because AICc is undefined with {} coefficients c_v for {} parameters (it needs more than parameters + 1)",
                law.goodness.points, law.goodness.parameters
            ),
        )
    };
    let preferred = if pa <= la { "power" } else { "logarithmic" };
    (preferred, criterion)
}

/// The rate law against `reference` and what follows from it (bootstrap
/// errors left NaN for [`apply_bootstrap`]).
fn rate_law(s: &Setup, curves: &Curves, reference: usize) -> Result<RateLaw, String> {
    let RateLawFit {
        rates: idx,
        stage1,
        law,
    } = fit_rate_law(s, curves, reference)?;
    let data = s.data;
    let v_ref = data.rates[reference].strain_rate_per_s;
    let k_v = law.big_k / v_ref.powf(law.alpha);
    let k_v_err = law.big_k_err / v_ref.powf(law.alpha);
    let c0 = -law.big_k;
    let refc = &curves.densification[reference];
    let static_curve: Vec<(f64, f64)> = refc
        .x
        .iter()
        .zip(&refc.mean)
        .map(|(&rho, &p)| (rho, p + c0 * (rho - s.rho0).powf(stage1.beta)))
        .collect();
    let dynamic = dynamic_pressures(s, curves, reference, &stage1, &law);
    let (preferred, criterion) = preferred_law(&law);
    Ok(RateLaw {
        reference: data.rates[reference].name.clone(),
        reference_strain_rate_per_s: v_ref,
        window: s.window,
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
        k_v_bootstrap_err: f64::NAN,
        k_v_err,
        c0_mpa: c0,
        c0_err: law.big_k_err,
        preferred: preferred.into(),
        criterion,
        law,
        static_curve,
        dynamic,
    })
}

/// The coordination fit, the asymptote's curve and each rate's distance from
/// it at its highest pressure.
fn asymptote(s: &Setup, curves: &Curves, notes: &mut Vec<String>) -> Option<Asymptote> {
    let Some(CoordinationFit {
        a,
        a_err,
        b,
        b_err,
        points,
    }) = coordination_fit(curves, &s.usable, s.window)
    else {
        notes.push(format!(
            "asymptote: fewer than {MIN_COORDINATION_POINTS} coordination points in the window"
        ));
        return None;
    };
    let coefficients = Coefficients::new(&s.data.model);
    let units = Units::of(&s.data.model.material);
    let curve = asymptote::curve(&coefficients, &units, a, b, s.window, notes);
    let mut density_errors = Vec::new();
    for &k in &s.usable {
        let cur = &curves.densification[k];
        let (Some(&rho), Some(&p)) = (cur.x.last(), cur.mean.last()) else {
            continue;
        };
        let ra = asymptote::density_at(&curve, p).unwrap_or(f64::NAN);
        density_errors.push(DensityError {
            rate: s.data.rates[k].name.clone(),
            pressure_mpa: p,
            density: rho,
            asymptote_density: ra,
            difference: rho - ra,
            asymptote_pressure_mpa: asymptote::pressure_at(&curve, rho).unwrap_or(f64::NAN),
        });
    }
    Some(Asymptote {
        window: s.window,
        a,
        a_err,
        b,
        b_err,
        points,
        curve,
        density_errors,
    })
}

/// The bootstrap over seeds: each fit again on resampled ensembles.
#[derive(Default)]
struct Bootstrap {
    /// Per relaxation fit: (p₀, p₁, τ₁, p₂, τ₂) of each resample.
    relaxation: Vec<Vec<[f64; 5]>>,
    beta: Vec<f64>,
    alpha: Vec<f64>,
    k_v: Vec<f64>,
    /// Per rate-law coefficient: c_v of each resample.
    c: Vec<Vec<f64>>,
    a: Vec<f64>,
    b: Vec<f64>,
}

fn bootstrap(
    s: &Setup,
    relaxation_fits: &[(usize, RelaxationFit)],
    rate_law: Option<&RateLaw>,
    reference: Option<usize>,
) -> Bootstrap {
    let data = s.data;
    let mut out = Bootstrap {
        relaxation: vec![Vec::new(); relaxation_fits.len()],
        c: vec![Vec::new(); rate_law.map_or(0, |l| l.coefficients.len())],
        ..Default::default()
    };
    let multi_seed = s.usable.iter().any(|&k| data.rates[k].jobs.len() > 1);
    if s.options.bootstrap == 0 || !multi_seed {
        return out;
    }
    let mut rs = Resampler::new(s.options.seed);
    for _ in 0..s.options.bootstrap {
        let picks: Vec<Vec<usize>> = data
            .rates
            .iter()
            .map(|r| rs.indices(r.jobs.len()))
            .collect();
        let c = curves(data, &s.grid, &picks);
        for (m, (k, fit)) in relaxation_fits.iter().enumerate() {
            if data.rates[*k].jobs.len() < 2 {
                continue;
            }
            let cur = &c.relaxation[*k];
            if let Ok(f) =
                relaxation::fit(&cur.x, &cur.mean, weights(cur), Some(fit), Some(fit.model))
            {
                out.relaxation[m].push([f.p0, f.p1, f.tau1_ns, f.p2, f.tau2_ns]);
            }
        }
        if let (Some(law), Some(r)) = (rate_law, reference) {
            if let Ok(fit) = fit_rate_law(s, &c, r) {
                out.beta.push(fit.stage1.beta);
                out.alpha.push(fit.law.alpha);
                let v_ref = data.rates[r].strain_rate_per_s;
                out.k_v.push(fit.law.big_k / v_ref.powf(fit.law.alpha));
                for (m, coef) in law.coefficients.iter().enumerate() {
                    let fitted = |&k: &usize| data.rates[k].name == coef.rate;
                    if let Some(pos) = fit.rates.iter().position(fitted) {
                        out.c[m].push(fit.stage1.c[pos]);
                    }
                }
            }
        }
        if let Some(fit) = coordination_fit(&c, &s.usable, s.window) {
            out.a.push(fit.a);
            out.b.push(fit.b);
        }
    }
    out
}

/// The bootstrap spreads written into the rate law; the relaxation results.
fn apply_bootstrap(
    data: &CampaignData,
    boot: &Bootstrap,
    relaxation_fits: Vec<(usize, RelaxationFit)>,
    rate_law: &mut Option<RateLaw>,
) -> Vec<RelaxationResult> {
    if let Some(law) = rate_law {
        law.beta_bootstrap_err = spread(&boot.beta);
        law.k_v_bootstrap_err = spread(&boot.k_v);
        law.alpha_bootstrap_err = if law.law.alpha_fixed {
            0.0
        } else {
            spread(&boot.alpha)
        };
        for (m, coef) in law.coefficients.iter_mut().enumerate() {
            coef.c_bootstrap_err = spread(&boot.c[m]);
        }
    }
    relaxation_fits
        .into_iter()
        .enumerate()
        .map(|(m, (k, fit))| {
            let col =
                |q: usize| spread(&boot.relaxation[m].iter().map(|v| v[q]).collect::<Vec<_>>());
            RelaxationResult {
                rate: data.rates[k].name.clone(),
                fit,
                bootstrap_err: [col(0), col(1), col(2), col(3), col(4)],
                bootstrap_samples: boot.relaxation[m].len(),
            }
        })
        .collect()
}

/// Analyse a campaign's finished jobs: ensemble curves, relaxation law, rate
/// law and asymptote, each with its bootstrap over seeds.
pub fn analyze(data: &CampaignData, options: &AnalysisOptions) -> AnalysisReport {
    let mut notes = Vec::new();
    let rho0 = data.initial_density;
    let setup = Setup {
        data,
        options,
        grid: ensemble::density_grid(data),
        rho0,
        window: options
            .window
            .unwrap_or([0.5 * (rho0 + data.target_density), data.target_density]),
        usable: (0..data.rates.len())
            .filter(|&k| !data.rates[k].jobs.is_empty())
            .collect(),
    };
    let rates = rate_summaries(data, &mut notes);
    let all: Vec<Vec<usize>> = data
        .rates
        .iter()
        .map(|r| (0..r.jobs.len()).collect())
        .collect();
    let main = curves(data, &setup.grid, &all);
    let fits = relaxation_fits(&setup, &main, &mut notes);
    let reference = reference_rate(&setup, &mut notes);
    let mut rate_law = match reference.map(|r| rate_law(&setup, &main, r)) {
        Some(Ok(law)) => Some(law),
        Some(Err(e)) => {
            notes.push(format!("rate law: {e}"));
            None
        }
        None => None,
    };
    let asymptote = asymptote(&setup, &main, &mut notes);
    let boot = bootstrap(&setup, &fits, rate_law.as_ref(), reference);
    let relaxation_fits = apply_bootstrap(data, &boot, fits, &mut rate_law);
    AnalysisReport {
        campaign: data.campaign.clone(),
        variant: data.variant.clone(),
        // The options actually used: the reference and the window resolved
        // (the reference stays unset when no rate could be one).
        options: AnalysisOptions {
            reference: reference.map(|k| data.rates[k].name.clone()),
            window: Some(setup.window),
            ..options.clone()
        },
        initial_density: rho0,
        target_density: data.target_density,
        rates,
        notes,
        densification: setup
            .usable
            .iter()
            .map(|&k| main.densification[k].clone())
            .collect(),
        relaxation: setup
            .usable
            .iter()
            .map(|&k| main.relaxation[k].clone())
            .collect(),
        relaxation_fits,
        rate_law,
        asymptote,
        asymptote_bootstrap_err: [spread(&boot.a), spread(&boot.b)],
    }
}

fn not_a_number() -> f64 {
    f64::NAN
}
