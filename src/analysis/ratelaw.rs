//! Rate dependence of the densification curve (MODEL.md §5.3, eq. 9):
//! Δp(ρ, v) = p(ρ, v) − p(ρ, v_ref) ≈ c_v (ρ − ρ₀)^β with β common to all
//! rates (stage 1), then c_v = c₀ + k_v v^α (stage 2), the quasi-static curve
//! p_stat(ρ) = p(ρ, v_ref) + c₀ (ρ − ρ₀)^β, and the comparison of the power
//! law with a logarithmic law c_v ∝ ln(v/v_ref).
//!
//! c₀ is not a free parameter: Δp vanishes at the reference rate by
//! construction, so c_{v_ref} = 0 and c₀ = −k_v v_ref^α. Stage 2 therefore
//! fits c_v = K ((v/v_ref)^α − 1) with K = k_v v_ref^α.

use serde::{Deserialize, Serialize};

use super::stats::{aicc, minimize_1d};

/// One rate's Δp(ρ) in the fit window: x = ρ − ρ₀, Δp (MPa), 1σ (MPa).
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub sigma: Vec<f64>,
}

/// Result of stage 1: β and one c_v per series, 1σ errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PowerFit {
    pub beta: f64,
    pub beta_err: f64,
    pub c: Vec<f64>,
    pub c_err: Vec<f64>,
    pub chi2: f64,
    pub dof: usize,
}

const BETA_RANGE: (f64, f64) = (0.05, 20.0);
const ALPHA_RANGE: (f64, f64) = (0.002, 3.0);

fn c_for_beta(s: &Series, beta: f64) -> (f64, f64) {
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..s.x.len() {
        let w = 1.0 / (s.sigma[i] * s.sigma[i]);
        let g = s.x[i].powf(beta);
        num += w * s.y[i] * g;
        den += w * g * g;
    }
    let c = num / den;
    let chi2 = (0..s.x.len())
        .map(|i| (s.y[i] - c * s.x[i].powf(beta)).powi(2) / (s.sigma[i] * s.sigma[i]))
        .sum();
    (c, chi2)
}

/// Invert a small symmetric matrix (row-major), None if singular.
fn invert(m: Vec<Vec<f64>>) -> Option<Vec<Vec<f64>>> {
    let n = m.len();
    let mat = nalgebra::DMatrix::from_fn(n, n, |r, c| m[r][c]);
    let inv = mat.try_inverse()?;
    Some(
        (0..n)
            .map(|r| (0..n).map(|c| inv[(r, c)]).collect())
            .collect(),
    )
}

/// Stage 1: β common to all series, c_v per series. `known_sigma`: the σ are
/// the true errors (covariance unscaled); otherwise it is scaled by χ²/dof.
pub fn fit_power(series: &[Series], known_sigma: bool) -> Result<PowerFit, String> {
    let n: usize = series.iter().map(|s| s.x.len()).sum();
    let p = series.len() + 1;
    if series.is_empty() || n <= p {
        return Err(format!("{n} points for {p} parameters"));
    }
    if series.iter().any(|s| s.x.iter().any(|&x| x <= 0.0)) {
        return Err("densities must lie above ρ₀".into());
    }
    let chi2 = |beta: f64| series.iter().map(|s| c_for_beta(s, beta).1).sum::<f64>();
    let (beta, chi2_min) = minimize_1d(&chi2, BETA_RANGE.0, BETA_RANGE.1, 400);
    if !beta.is_finite() || beta <= BETA_RANGE.0 * 1.001 || beta >= BETA_RANGE.1 * 0.999 {
        return Err(format!("β ran to the edge of its range ({beta:.3})"));
    }
    let c: Vec<f64> = series.iter().map(|s| c_for_beta(s, beta).0).collect();
    // Gauss–Newton covariance of (β, c_1 … c_m).
    let mut jtj = vec![vec![0.0; p]; p];
    for (k, s) in series.iter().enumerate() {
        for i in 0..s.x.len() {
            let w = 1.0 / (s.sigma[i] * s.sigma[i]);
            let g = s.x[i].powf(beta);
            let mut row = vec![0.0; p];
            row[0] = c[k] * g * s.x[i].ln();
            row[1 + k] = g;
            for r in 0..p {
                for q in 0..p {
                    jtj[r][q] += w * row[r] * row[q];
                }
            }
        }
    }
    let cov = invert(jtj).ok_or("singular normal equations")?;
    let dof = n - p;
    let scale = if known_sigma {
        1.0
    } else {
        chi2_min / dof as f64
    };
    Ok(PowerFit {
        beta,
        beta_err: (cov[0][0] * scale).sqrt(),
        c_err: (0..series.len())
            .map(|k| (cov[1 + k][1 + k] * scale).sqrt())
            .collect(),
        c,
        chi2: chi2_min,
        dof,
    })
}

/// Goodness of fit of a stage-2 law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Goodness {
    pub chi2: f64,
    pub parameters: usize,
    pub points: usize,
    /// Corrected AIC (∞ when points ≤ parameters + 1).
    pub aicc: f64,
    /// Plain AIC, n ln(χ²/n) + 2k.
    pub aic: f64,
}

fn goodness(chi2: f64, points: usize, parameters: usize) -> Goodness {
    Goodness {
        chi2,
        parameters,
        points,
        aicc: aicc(chi2, points, parameters),
        aic: points as f64 * (chi2.max(1e-300) / points as f64).ln() + 2.0 * parameters as f64,
    }
}

/// Stage 2: c_v = K ((v/v_ref)^α − 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoefficientLaw {
    pub alpha: f64,
    pub alpha_err: f64,
    /// 1σ interval of α from the profile of χ² (Δχ² = 1, scaled like the errors).
    pub alpha_interval: [f64; 2],
    pub alpha_fixed: bool,
    /// α ran to a bound of its search range [0.002, 3].
    pub alpha_at_bound: bool,
    /// K = k_v v_ref^α, MPa.
    pub big_k: f64,
    pub big_k_err: f64,
    pub goodness: Goodness,
    /// Logarithmic law c_v = K' ln(v/v_ref): K' (MPa) and its fit.
    pub log_k: f64,
    pub log_k_err: f64,
    pub log_goodness: Goodness,
}

fn k_for_alpha(u: &[f64], c: &[f64], w: &[f64], alpha: f64) -> (f64, f64, f64) {
    let g: Vec<f64> = u.iter().map(|u| u.powf(alpha) - 1.0).collect();
    let num: f64 = (0..u.len()).map(|i| w[i] * c[i] * g[i]).sum();
    let den: f64 = (0..u.len()).map(|i| w[i] * g[i] * g[i]).sum();
    let k = num / den;
    let chi2 = (0..u.len()).map(|i| w[i] * (c[i] - k * g[i]).powi(2)).sum();
    (k, chi2, den)
}

/// 1σ of α and K, and the profile interval of α.
struct PowerLawErrors {
    alpha_err: f64,
    k_err: f64,
    interval: [f64; 2],
}

/// Where χ²(α) (K re-fitted) rises to `level` on each side of its minimum
/// at `a`, by bisection within the search range of α.
fn profile_interval(chi2_of: &dyn Fn(f64) -> f64, a: f64, level: f64) -> [f64; 2] {
    let edge = |mut inside: f64, mut outside: f64| {
        if chi2_of(outside) <= level {
            return outside;
        }
        for _ in 0..200 {
            let mid = 0.5 * (inside + outside);
            if chi2_of(mid) <= level {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        0.5 * (inside + outside)
    };
    let lo = edge(a, ALPHA_RANGE.0);
    let hi = edge(a, ALPHA_RANGE.1);
    [lo, hi]
}

/// The errors of a fit with α free at (α, K) = (`a`, `k`): the Gauss–Newton
/// covariance of (K, α) and the profile interval (Δχ² = `scale`), both
/// scaled by `scale`.
fn free_alpha_errors(
    u: &[f64],
    w: &[f64],
    a: f64,
    k: f64,
    chi2_of: &dyn Fn(f64) -> f64,
    chi2_min: f64,
    scale: f64,
) -> Result<PowerLawErrors, String> {
    let mut jtj = [[0.0; 2]; 2];
    for i in 0..u.len() {
        let ua = u[i].powf(a);
        let row = [ua - 1.0, k * ua * u[i].ln()];
        for r in 0..2 {
            for q in 0..2 {
                jtj[r][q] += w[i] * row[r] * row[q];
            }
        }
    }
    let cov = invert(jtj.iter().map(|r| r.to_vec()).collect()).ok_or("singular")?;
    let interval = profile_interval(chi2_of, a, chi2_min + scale);
    Ok(PowerLawErrors {
        alpha_err: (cov[1][1] * scale).sqrt(),
        k_err: (cov[0][0] * scale).sqrt(),
        interval,
    })
}

/// The logarithmic law c_v = K' ln u, one linear parameter: K', its 1σ and
/// the fit's goodness.
struct LogLaw {
    k: f64,
    k_err: f64,
    goodness: Goodness,
}

fn log_law(u: &[f64], c: &[f64], w: &[f64], known_sigma: bool) -> LogLaw {
    let n = u.len();
    let lnu: Vec<f64> = u.iter().map(|u| u.ln()).collect();
    let num: f64 = (0..n).map(|i| w[i] * c[i] * lnu[i]).sum();
    let lden: f64 = (0..n).map(|i| w[i] * lnu[i] * lnu[i]).sum();
    let lk = num / lden;
    let lchi2: f64 = (0..n).map(|i| w[i] * (c[i] - lk * lnu[i]).powi(2)).sum();
    let lscale = if known_sigma || n <= 1 {
        1.0
    } else {
        lchi2 / (n - 1) as f64
    };
    LogLaw {
        k: lk,
        k_err: (lscale / lden).sqrt(),
        goodness: goodness(lchi2, n, 1),
    }
}

/// Fit c_v against u = v/v_ref (≠ 1). `alpha`: fix α instead of fitting it.
pub fn fit_coefficients(
    u: &[f64],
    c: &[f64],
    sigma: &[f64],
    alpha: Option<f64>,
    known_sigma: bool,
) -> Result<CoefficientLaw, String> {
    let n = u.len();
    let w: Vec<f64> = sigma.iter().map(|s| 1.0 / (s * s)).collect();
    if w.iter().any(|x| !x.is_finite()) {
        return Err("coefficient errors must be finite and non-zero".into());
    }
    let free = alpha.is_none();
    let params = if free { 2 } else { 1 };
    if n < params + usize::from(free) {
        return Err(format!(
            "{n} rates besides the reference, need at least {}",
            params + usize::from(free)
        ));
    }
    let chi2_of = |a: f64| k_for_alpha(u, c, &w, a).1;
    let (a, chi2_min) = match alpha {
        Some(a) => (a, chi2_of(a)),
        None => minimize_1d(&chi2_of, ALPHA_RANGE.0, ALPHA_RANGE.1, 600),
    };
    // At the lower bound the power law has become the logarithmic one
    // (K(u^α − 1) → Kα ln u as α → 0): kept, flagged, and the comparison of
    // the two laws then favours the logarithm for its fewer parameters.
    let at_bound = free && (a <= ALPHA_RANGE.0 * 1.001 || a >= ALPHA_RANGE.1 * 0.999);
    let (k, _, den) = k_for_alpha(u, c, &w, a);
    let dof = n - params;
    let scale = if known_sigma || dof == 0 {
        1.0
    } else {
        chi2_min / dof as f64
    };
    let errors = if free {
        free_alpha_errors(u, &w, a, k, &chi2_of, chi2_min, scale)?
    } else {
        PowerLawErrors {
            alpha_err: 0.0,
            k_err: (scale / den).sqrt(),
            interval: [a, a],
        }
    };
    let log = log_law(u, c, &w, known_sigma);
    Ok(CoefficientLaw {
        alpha: a,
        alpha_err: errors.alpha_err,
        alpha_interval: errors.interval,
        alpha_fixed: !free,
        alpha_at_bound: at_bound,
        big_k: k,
        big_k_err: errors.k_err,
        goodness: goodness(chi2_min, n, params),
        log_k: log.k,
        log_k_err: log.k_err,
        log_goodness: log.goodness,
    })
}
