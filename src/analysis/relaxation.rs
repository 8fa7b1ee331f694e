//! The stress relaxation law (MODEL.md §5.2, eq. 4 of the study):
//! p(t) = p₀ + p₁ e^(−t/τ₁) + p₂ e^(−t/τ₂), by separable least squares
//! (varpro: p₀, p₁, p₂ linear, τ₁, τ₂ nonlinear), from several starts, with
//! guards, and a fallback to one exponential (or a constant) where the
//! information criterion says the data do not support more.

use std::panic::{catch_unwind, AssertUnwindSafe};

use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use varpro::prelude::*;
use varpro::problem::{SeparableProblemBuilder, SingleRhs};
use varpro::solvers::levmar::LevMarSolver;
use varpro::statistics::FitStatistics;

use super::stats::{aicc, summary};

/// Which law the data support.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RelaxationModel {
    TwoExponentials,
    OneExponential,
    Constant,
}

/// A fitted relaxation law; τ in ns, pressures in MPa; `*_err` are 1σ from
/// the fit (the covariance of the separable problem), NaN where not defined.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RelaxationFit {
    pub model: RelaxationModel,
    pub p0: f64,
    pub p0_err: f64,
    pub p1: f64,
    pub p1_err: f64,
    pub tau1_ns: f64,
    pub tau1_err: f64,
    pub p2: f64,
    pub p2_err: f64,
    pub tau2_ns: f64,
    pub tau2_err: f64,
    /// χ² per degree of freedom (weighted when errors were given).
    pub reduced_chi2: f64,
    /// AICc of the two-exponential, one-exponential and constant fits (∞ if it failed).
    pub aicc: [f64; 3],
    /// Points fitted.
    pub points: usize,
    pub note: String,
}

impl RelaxationFit {
    /// The law at time `t` (ns).
    pub fn eval(&self, t: f64) -> f64 {
        let mut p = self.p0;
        if self.model != RelaxationModel::Constant {
            p += self.p1 * (-t / self.tau1_ns).exp();
        }
        if self.model == RelaxationModel::TwoExponentials {
            p += self.p2 * (-t / self.tau2_ns).exp();
        }
        p
    }

    /// Nonlinear parameters, for warm starts.
    fn taus(&self) -> Vec<f64> {
        match self.model {
            RelaxationModel::TwoExponentials => vec![self.tau1_ns, self.tau2_ns],
            RelaxationModel::OneExponential => vec![self.tau1_ns],
            RelaxationModel::Constant => vec![],
        }
    }
}

// The nonlinear parameters are θ = ln τ: τ stays positive and the solver
// works on the same scale across the decades between τ₁ and τ₂.
// ln τ is clamped to ±LOG_TAU_BOUND inside the basis functions: with the
// point t = 0 in the data (the end of compression), a τ far below the first
// positive sample fits that point alone, and the solver may drive ln τ
// towards −∞, where t·rate would be 0·∞ = NaN and the SVD would never
// converge. Within the bound every value is finite (x e^{−x} ≤ 1/e); such
// degenerate fits are then refused by `fit_once` (τ unresolved).
const LOG_TAU_BOUND: f64 = 50.0;

fn decay(t: &DVector<f64>, log_tau: f64) -> DVector<f64> {
    let rate = (-log_tau.clamp(-LOG_TAU_BOUND, LOG_TAU_BOUND)).exp();
    t.map(|t| (-t * rate).exp())
}

fn decay_dlog_tau(t: &DVector<f64>, log_tau: f64) -> DVector<f64> {
    let rate = (-log_tau.clamp(-LOG_TAU_BOUND, LOG_TAU_BOUND)).exp();
    t.map(|t| (-t * rate).exp() * t * rate)
}

/// A fitted τ below (first positive sample time) / UNRESOLVED is refused.
const UNRESOLVED: f64 = 20.0;

thread_local! {
    static IN_GUARDED_FIT: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Install (once) a panic hook that stays silent for panics inside a guarded
/// fit (caught by `catch_unwind` and treated as a failed start) and defers
/// to the previous hook for every other panic.
fn install_quiet_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !IN_GUARDED_FIT.with(|f| f.get()) {
                previous(info);
            }
        }));
    });
}

/// One separable fit from one start: the linear coefficients [p₀, p₁, (p₂)],
/// the τ's and the 1σ errors of both, and χ².
#[derive(Clone, Debug)]
struct RawFit {
    coefficients: Vec<f64>,
    coefficient_errors: Vec<f64>,
    taus: Vec<f64>,
    tau_errors: Vec<f64>,
    chi2: f64,
}

/// Run `solve` with panics silenced and caught: a panic is a failed start.
fn guarded<T>(solve: impl FnOnce() -> Option<T>) -> Option<T> {
    install_quiet_hook();
    IN_GUARDED_FIT.with(|f| f.set(true));
    let result = catch_unwind(AssertUnwindSafe(solve)).ok().flatten();
    IN_GUARDED_FIT.with(|f| f.set(false));
    result
}

/// The separable problem from one start, solved by Levenberg–Marquardt:
/// coefficients in builder order (p₀ first), τ's in the start's order.
fn solve(tv: DVector<f64>, yv: DVector<f64>, w: Option<&[f64]>, start: &[f64]) -> Option<RawFit> {
    let names: Vec<String> = (1..=start.len()).map(|k| format!("log_tau{k}")).collect();
    let name_refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let log_start: Vec<f64> = start.iter().map(|t| t.ln()).collect();
    // The constant term first: coefficients come back in builder order.
    let mut builder = SeparableModelBuilder::<f64>::new(&name_refs)
        .invariant_function(|v: &DVector<f64>| DVector::from_element(v.len(), 1.0));
    for name in &name_refs {
        builder = builder
            .function(&[*name], decay)
            .partial_deriv(*name, decay_dlog_tau);
    }
    let model = builder
        .independent_variable(tv)
        .initial_parameters(log_start)
        .build()
        .ok()?;
    let mut problem = SeparableProblemBuilder::<_, SingleRhs>::new(model).observations(yv);
    if let Some(w) = w {
        problem = problem.weights(DVector::from_column_slice(w));
    }
    let problem = problem.build().ok()?;
    let fit = LevMarSolver::default().solve(problem).ok()?;
    let stats = FitStatistics::try_from(&fit).ok()?;
    let taus: Vec<f64> = fit.nonlinear_parameters().iter().map(|l| l.exp()).collect();
    let coefficients: Vec<f64> = fit
        .linear_coefficients()?
        .iter()
        .copied()
        .collect::<Vec<f64>>();
    // Covariance is scaled by the reduced χ²; with known errors it should not be.
    let red = stats.reduced_chi2();
    let scale = if w.is_some() && red > 0.0 {
        1.0 / red
    } else {
        1.0
    };
    let cov = stats.covariance_matrix();
    let nl = coefficients.len();
    let coefficient_errors: Vec<f64> = (0..nl).map(|k| (cov[(k, k)] * scale).sqrt()).collect();
    // σ_τ = τ σ_θ (first order).
    let tau_errors: Vec<f64> = (0..taus.len())
        .map(|k| taus[k] * (cov[(nl + k, nl + k)] * scale).sqrt())
        .collect();
    let chi2 = stats.weighted_residuals().norm_squared();
    Some(RawFit {
        coefficients,
        coefficient_errors,
        taus,
        tau_errors,
        chi2,
    })
}

/// Whether a solved fit is finite with every τ positive and resolved: a τ
/// far below the first positive sample of `t` (or beyond the bound) only
/// fits the point t = 0.
fn resolved(f: &RawFit, t: &[f64]) -> bool {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    if !finite(&f.coefficients)
        || !finite(&f.taus)
        || !f.chi2.is_finite()
        || f.taus.iter().any(|&x| x <= 0.0)
    {
        return false;
    }
    let first = first_positive(t);
    !f.taus
        .iter()
        .any(|&x| x < first / UNRESOLVED || x.ln().abs() >= LOG_TAU_BOUND)
}

/// The exponentials sorted by τ (τ₁ the fast one), amplitudes carried along.
fn sorted_by_tau(f: RawFit) -> RawFit {
    let mut order: Vec<usize> = (0..f.taus.len()).collect();
    order.sort_by(|&a, &b| f.taus[a].total_cmp(&f.taus[b]));
    let mut c = vec![f.coefficients[0]];
    let mut ce = vec![f.coefficient_errors[0]];
    let mut ts = Vec::new();
    let mut te = Vec::new();
    for &k in &order {
        c.push(f.coefficients[1 + k]);
        ce.push(f.coefficient_errors[1 + k]);
        ts.push(f.taus[k]);
        te.push(f.tau_errors[k]);
    }
    RawFit {
        coefficients: c,
        coefficient_errors: ce,
        taus: ts,
        tau_errors: te,
        chi2: f.chi2,
    }
}

/// One separable fit from one start, τ's sorted; None on any failure.
fn fit_once(t: &[f64], y: &[f64], w: Option<&[f64]>, start: &[f64]) -> Option<RawFit> {
    let tv = DVector::from_column_slice(t);
    let yv = DVector::from_column_slice(y);
    let f = guarded(|| solve(tv, yv, w, start))?;
    resolved(&f, t).then(|| sorted_by_tau(f))
}

/// The earliest sample after t = 0 (∞ when there is none).
fn first_positive(t: &[f64]) -> f64 {
    t.iter()
        .copied()
        .filter(|&v| v > 0.0)
        .fold(f64::INFINITY, f64::min)
}

/// Starting values of τ spread over the sampled time range (log spacing).
fn starts(t: &[f64], exponentials: usize) -> Vec<Vec<f64>> {
    let lo = first_positive(t).max(1e-6);
    let hi = t.iter().copied().fold(0.0, f64::max);
    let (a, b) = ((lo * 2.0).ln(), (hi / 2.0).max(lo * 4.0).ln());
    let grid: Vec<f64> = (0..5)
        .map(|k| (a + (b - a) * k as f64 / 4.0).exp())
        .collect();
    match exponentials {
        1 => grid.iter().map(|&g| vec![g]).collect(),
        _ => {
            let mut s = Vec::new();
            for i in 0..grid.len() {
                for j in i + 1..grid.len() {
                    s.push(vec![grid[i], grid[j]]);
                }
            }
            s
        }
    }
}

// Guards of `best_fit` against a wrong minimum: amplitudes beyond
// AMPLITUDE_LIMIT times the data's span (cancelling exponentials), a τ
// beyond TAU_LIMIT times the last sample time, τ₂ within TAU_SEPARATION of τ₁.
const AMPLITUDE_LIMIT: f64 = 20.0;
const TAU_LIMIT: f64 = 100.0;
const TAU_SEPARATION: f64 = 1.05;

/// Best of several starts (smallest χ²) that passes the guards.
fn best_fit(
    t: &[f64],
    y: &[f64],
    w: Option<&[f64]>,
    exponentials: usize,
    warm: Option<&[f64]>,
) -> Option<RawFit> {
    let span = y.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - y.iter().copied().fold(f64::INFINITY, f64::min);
    let t_max = t.iter().copied().fold(0.0, f64::max);
    let mut candidates = Vec::new();
    if let Some(w) = warm {
        candidates.push(w.to_vec());
    }
    candidates.extend(starts(t, exponentials));
    let mut best: Option<RawFit> = None;
    for (k, s) in candidates.iter().enumerate() {
        let Some(f) = fit_once(t, y, w, s) else {
            continue;
        };
        let amplitudes_sane = f.coefficients[1..]
            .iter()
            .all(|a| a.abs() <= AMPLITUDE_LIMIT * span.max(1e-12));
        let taus_sane = f.taus.iter().all(|&tau| tau < TAU_LIMIT * t_max)
            && (f.taus.len() < 2 || f.taus[1] > TAU_SEPARATION * f.taus[0]);
        if !(amplitudes_sane && taus_sane) {
            continue;
        }
        if best.as_ref().is_none_or(|b| f.chi2 < b.chi2) {
            best = Some(f);
        }
        // A warm start that succeeds is good enough (bootstrap resamples).
        if k == 0 && warm.is_some() && best.is_some() {
            break;
        }
    }
    best
}

impl RelaxationModel {
    fn exponentials(self) -> usize {
        match self {
            RelaxationModel::TwoExponentials => 2,
            RelaxationModel::OneExponential => 1,
            RelaxationModel::Constant => 0,
        }
    }

    /// Free parameters: p₀, and pᵢ and τᵢ per exponential.
    fn parameters(self) -> usize {
        1 + 2 * self.exponentials()
    }

    /// The fewest points this law is fitted to: those for which its AICc is
    /// defined (n > k + 1), so that the laws can be compared.
    fn min_points(self) -> usize {
        self.parameters() + 2
    }
}

/// The points of a fit: t ≥ 0 with a finite y, and their weights 1/σ when
/// σ is given and every weight is finite and positive.
struct FitPoints {
    t: Vec<f64>,
    y: Vec<f64>,
    weights: Option<Vec<f64>>,
}

fn fit_points(t: &[f64], y: &[f64], sigma: Option<&[f64]>) -> Result<FitPoints, String> {
    let pts: Vec<usize> = (0..t.len())
        .filter(|&k| t[k] >= 0.0 && y[k].is_finite())
        .collect();
    let n = pts.len();
    let fewest = RelaxationModel::Constant.min_points();
    if n < fewest {
        return Err(format!(
            "relaxation fit: {n} points, need at least {fewest}"
        ));
    }
    let weights: Option<Vec<f64>> = sigma.and_then(|s| {
        let w: Vec<f64> = pts.iter().map(|&k| 1.0 / s[k]).collect();
        w.iter().all(|x| x.is_finite() && *x > 0.0).then_some(w)
    });
    Ok(FitPoints {
        t: pts.iter().map(|&k| t[k]).collect(),
        y: pts.iter().map(|&k| y[k]).collect(),
        weights,
    })
}

/// The constant law: the weighted mean, its 1σ, and χ².
struct ConstantFit {
    mean: f64,
    mean_err: f64,
    chi2: f64,
}

fn constant_fit(p: &FitPoints) -> ConstantFit {
    let w = p.weights.as_deref();
    let wsq: Vec<f64> = match w {
        Some(w) => w.iter().map(|x| x * x).collect(),
        None => vec![1.0; p.y.len()],
    };
    let wsum: f64 = wsq.iter().sum();
    let mean = p.y.iter().zip(&wsq).map(|(y, w)| y * w).sum::<f64>() / wsum;
    let chi2: f64 =
        p.y.iter()
            .zip(&wsq)
            .map(|(y, w)| w * (y - mean).powi(2))
            .sum();
    let mean_err = if w.is_some() {
        (1.0 / wsum).sqrt()
    } else {
        summary(&p.y).2
    };
    ConstantFit {
        mean,
        mean_err,
        chi2,
    }
}

/// The law with the lowest AICc of `scores` (two, one exponential, constant).
fn lowest_aicc(scores: &[f64; 3]) -> RelaxationModel {
    if scores[0] < scores[1] && scores[0] < scores[2] {
        RelaxationModel::TwoExponentials
    } else if scores[1] < scores[2] {
        RelaxationModel::OneExponential
    } else {
        RelaxationModel::Constant
    }
}

/// The constant law as a result; `model` and the AICc `scores` as chosen.
fn constant_result(
    model: RelaxationModel,
    c: &ConstantFit,
    scores: [f64; 3],
    n: usize,
) -> RelaxationFit {
    let nan = f64::NAN;
    RelaxationFit {
        model,
        p0: c.mean,
        p0_err: c.mean_err,
        p1: nan,
        p1_err: nan,
        tau1_ns: nan,
        tau1_err: nan,
        p2: nan,
        p2_err: nan,
        tau2_ns: nan,
        tau2_err: nan,
        reduced_chi2: c.chi2 / (n - 1).max(1) as f64,
        aicc: scores,
        points: n,
        note: String::new(),
    }
}

/// `out` with the exponentials of `raw` (one or two) fitted to `n` points.
fn with_exponentials(mut out: RelaxationFit, raw: RawFit, n: usize) -> RelaxationFit {
    let RawFit {
        coefficients: c,
        coefficient_errors: ce,
        taus: ts,
        tau_errors: te,
        chi2,
    } = raw;
    let k = c.len() + ts.len();
    out.p0 = c[0];
    out.p0_err = ce[0];
    out.p1 = c[1];
    out.p1_err = ce[1];
    out.tau1_ns = ts[0];
    out.tau1_err = te[0];
    if ts.len() == 2 {
        out.p2 = c[2];
        out.p2_err = ce[2];
        out.tau2_ns = ts[1];
        out.tau2_err = te[1];
    }
    out.reduced_chi2 = chi2 / (n - k).max(1) as f64;
    out
}

/// Fit the relaxation law to (t, y) with optional 1σ errors `sigma`.
///
/// `warm`: nonlinear parameters of a previous fit of the same model (for the
/// bootstrap); `force`: fit this model only.
pub fn fit(
    t: &[f64],
    y: &[f64],
    sigma: Option<&[f64]>,
    warm: Option<&RelaxationFit>,
    force: Option<RelaxationModel>,
) -> Result<RelaxationFit, String> {
    let points = fit_points(t, y, sigma)?;
    let n = points.t.len();
    let constant = constant_fit(&points);
    let exponential = |m: RelaxationModel| {
        let warm_taus = warm.filter(|f| f.model == m).map(|f| f.taus());
        let tried = force.is_none_or(|f| f == m) && n >= m.min_points();
        tried
            .then(|| {
                let w = points.weights.as_deref();
                best_fit(
                    &points.t,
                    &points.y,
                    w,
                    m.exponentials(),
                    warm_taus.as_deref(),
                )
            })
            .flatten()
    };
    let two = exponential(RelaxationModel::TwoExponentials);
    let one = exponential(RelaxationModel::OneExponential);
    let aicc_of = |f: &Option<RawFit>, m: RelaxationModel| {
        f.as_ref()
            .map_or(f64::INFINITY, |f| aicc(f.chi2, n, m.parameters()))
    };
    let scores = [
        aicc_of(&two, RelaxationModel::TwoExponentials),
        aicc_of(&one, RelaxationModel::OneExponential),
        aicc(constant.chi2, n, RelaxationModel::Constant.parameters()),
    ];
    let choice = force.unwrap_or_else(|| lowest_aicc(&scores));
    let mut out = constant_result(choice, &constant, scores, n);
    let two_fitted = two.is_some();
    let raw = match choice {
        RelaxationModel::TwoExponentials => {
            two.ok_or("two-exponential fit failed from every start")?
        }
        RelaxationModel::OneExponential => {
            one.ok_or("one-exponential fit failed from every start")?
        }
        RelaxationModel::Constant => {
            out.note = "the data support no decay (information criterion): constant".into();
            return Ok(out);
        }
    };
    if raw.taus.len() == 1 && force.is_none() {
        out.note = if two_fitted {
            "one exponential: the second term is not supported by the data (information criterion)"
                .into()
        } else {
            "one exponential: no acceptable two-exponential fit".into()
        };
    }
    Ok(with_exponentials(out, raw, n))
}
