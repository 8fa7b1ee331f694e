//! Small numerical tools of the analysis: summary statistics, interpolation,
//! weighted linear least squares, a bracketing 1-D minimiser, AICc, and the
//! seeded resampling of the bootstrap.

use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

/// Mean, sample standard deviation, standard error and count of `values`
/// (NaN for std and sem below two values).
pub fn summary(values: &[f64]) -> (f64, f64, f64, usize) {
    let n = values.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN, 0);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, f64::NAN, f64::NAN, n);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let std = var.sqrt();
    (mean, std, std / (n as f64).sqrt(), n)
}

/// Linear interpolation of (x, y) (x increasing) at `at`; None outside [x₀, x_last].
pub fn interpolate(x: &[f64], y: &[f64], at: f64) -> Option<f64> {
    let n = x.len();
    if n == 0 || at < x[0] || at > x[n - 1] {
        return None;
    }
    let k = x.partition_point(|&v| v < at);
    if k == 0 {
        return Some(y[0]);
    }
    if k >= n {
        return Some(y[n - 1]);
    }
    let (x0, x1) = (x[k - 1], x[k]);
    if x1 == x0 {
        return Some(y[k]);
    }
    let f = (at - x0) / (x1 - x0);
    Some(y[k - 1] + f * (y[k] - y[k - 1]))
}

/// Weighted linear least squares y ≈ X β with weights w = 1/σ². Returns the
/// coefficients, their covariance (XᵀWX)⁻¹ and χ² = Σ w r². None if singular.
pub fn weighted_lstsq(
    columns: &[Vec<f64>],
    y: &[f64],
    w: &[f64],
) -> Option<(Vec<f64>, Vec<Vec<f64>>, f64)> {
    let p = columns.len();
    let n = y.len();
    let mut a = nalgebra::DMatrix::<f64>::zeros(p, p);
    let mut b = nalgebra::DVector::<f64>::zeros(p);
    for i in 0..n {
        for r in 0..p {
            b[r] += w[i] * columns[r][i] * y[i];
            for c in 0..p {
                a[(r, c)] += w[i] * columns[r][i] * columns[c][i];
            }
        }
    }
    let inv = a.try_inverse()?;
    let beta = &inv * &b;
    if beta.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut chi2 = 0.0;
    for i in 0..n {
        let model: f64 = (0..p).map(|r| beta[r] * columns[r][i]).sum();
        chi2 += w[i] * (y[i] - model).powi(2);
    }
    let cov = (0..p)
        .map(|r| (0..p).map(|c| inv[(r, c)]).collect())
        .collect();
    Some((beta.iter().copied().collect(), cov, chi2))
}

/// Minimise `f` over [lo, hi]: a scan of `grid` points, then golden-section
/// refinement around the best. Returns (argmin, min).
pub fn minimize_1d(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, grid: usize) -> (f64, f64) {
    let step = (hi - lo) / (grid - 1) as f64;
    let mut best = (lo, f(lo));
    let mut best_k = 0;
    for k in 1..grid {
        let x = lo + k as f64 * step;
        let v = f(x);
        if v < best.1 || best.1.is_nan() {
            best = (x, v);
            best_k = k;
        }
    }
    let mut a = lo + (best_k.max(1) - 1) as f64 * step;
    let mut b = (lo + (best_k + 1) as f64 * step).min(hi);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..100 {
        if (b - a).abs() < 1e-12 * (1.0 + a.abs()) {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    let v = f(x);
    if v <= best.1 {
        (x, v)
    } else {
        best
    }
}

/// Corrected Akaike information criterion of a least-squares fit with `k`
/// parameters, `n` points and residual sum `rss` (scale unknown).
pub fn aicc(rss: f64, n: usize, k: usize) -> f64 {
    let n_f = n as f64;
    let k_f = k as f64;
    let base = n_f * (rss.max(1e-300) / n_f).ln() + 2.0 * k_f;
    if n > k + 1 {
        base + 2.0 * k_f * (k_f + 1.0) / (n_f - k_f - 1.0)
    } else {
        f64::INFINITY
    }
}

/// Seeded resampling with replacement, for the bootstrap over seeds.
pub struct Resampler {
    rng: ChaCha8Rng,
}

impl Resampler {
    pub fn new(seed: u64) -> Self {
        Resampler {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// `n` indices drawn uniformly from 0..n with replacement.
    pub fn indices(&mut self, n: usize) -> Vec<usize> {
        (0..n)
            .map(|_| (self.rng.next_u64() % n as u64) as usize)
            .collect()
    }

    /// A standard normal deviate (Box–Muller), for synthetic tests.
    pub fn normal(&mut self) -> f64 {
        let u1 = ((self.rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let u2 = ((self.rng.next_u64() >> 11) as f64) / (1u64 << 53) as f64;
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Standard deviation of the finite values of a bootstrap sample (NaN below 2).
pub fn spread(values: &[f64]) -> f64 {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    summary(&v).1
}
