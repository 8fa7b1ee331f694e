//! Variants against a reference (`sweep compare`): per rate and observable,
//! the difference of the ensemble means with its standard error, an
//! equivalence verdict against a tolerance, and what each variant costs.
//!
//! The statistics (`../shared/NUMERICS.md`):
//! - the difference d = m_v − m_r of the means has SE = √(s_v²/n_v + s_r²/n_r),
//!   with Welch–Satterthwaite degrees of freedom and Student's t quantiles
//!   (seeds are few); for the ensemble observables, which only the fits
//!   have (eq. 4's p₀, p₁, τ₁, p₂, τ₂ per rate; eq. 9's β, α, k_v and the
//!   asymptote's a, b over all rates, as rate "all"), the SE is the fit's
//!   bootstrap error over seeds and the quantiles are normal;
//! - *equivalent* when the 90 % confidence interval of d lies inside ±δ
//!   (two one-sided tests at 5 %, TOST);
//! - *different* when the two-sided Welch test rejects d = 0 at 5 % after
//!   Holm–Bonferroni over every comparison of the report (the count is
//!   printed);
//! - *undecided* otherwise, with the seeds per side that would decide it at
//!   the observed means and spreads;
//! - two variants whose initial structures are the same function of the seed
//!   (same N, initial density and equilibrium overlap: the time step, the
//!   skin, friction, viscosity or bond strength do not enter the tree) are a
//!   paired design: the difference is the mean of the per-seed differences
//!   over the seeds both finished, with n − 1 degrees of freedom. That is
//!   decided from the design, before looking at the data; the correlation r
//!   of the per-seed values is reported either way. Other pairs of variants
//!   use Welch's unpaired test.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

use super::data::CampaignData;
use super::observables::{FitSlot, Observable, Scope, Tolerance};
use super::stats;
use crate::engine::contact::Coefficients;

/// Confidence level of the equivalence interval (TOST at 5 % per side).
pub const CONFIDENCE: f64 = 0.90;
/// Family-wise error rate of the "different" verdicts.
pub const ALPHA: f64 = 0.05;
/// Most seeds per side that `seeds_needed` reports.
pub const MAX_SEEDS_NEEDED: u64 = 100_000;

/// Mean, spread and count of one ensemble observable.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation over seeds (NaN for ensemble observables).
    pub sd: f64,
    pub sem: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Equivalent,
    Different,
    Undecided,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Equivalent => "equivalent",
            Verdict::Different => "different",
            Verdict::Undecided => "undecided",
        }
    }
}

/// One variant against the reference, at one rate, on one observable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub variant: String,
    pub rate: String,
    pub observable: Observable,
    pub reference: Stat,
    pub value: Stat,
    /// d = variant − reference, and its standard error.
    pub difference: f64,
    pub difference_se: f64,
    /// Welch–Satterthwaite degrees of freedom (infinite for normal quantiles).
    pub dof: f64,
    pub z: f64,
    /// d / |reference mean|.
    pub relative_difference: f64,
    pub ci90: [f64; 2],
    /// δ in the observable's unit, and the rule it came from ("5%").
    pub tolerance: f64,
    pub tolerance_rule: String,
    pub p_value: f64,
    pub p_holm: f64,
    pub verdict: Verdict,
    /// The test: "paired" (per-seed differences), "welch", or "bootstrap"
    /// (the ensemble observables, from the fits' bootstrap errors).
    pub test: String,
    /// For an undecided verdict: seeds per side that would decide it.
    pub seeds_needed: Option<u64>,
    /// Correlation of the per-seed values over the seeds both ran (≥ 3),
    /// where the variants start from the same initial structures (else a
    /// seed's two values are unrelated and there is none).
    pub paired_r: Option<f64>,
    /// Spread of the per-seed differences (paired test only, else NaN).
    pub paired_sd: f64,
}

/// What a variant costs at one rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariantCost {
    pub variant: String,
    pub rate: String,
    pub jobs: usize,
    /// Mean CPU seconds per job (the worker thread's; wall time for jobs run
    /// before CPU time was recorded) and its standard error.
    pub cpu_seconds_per_job: f64,
    pub cpu_seconds_sem: f64,
    pub wall_seconds_per_job: f64,
    pub particle_steps_per_job: f64,
    /// CPU ns per particle-step.
    pub ns_per_particle_step: f64,
    /// Reference CPU seconds per job / this variant's.
    pub speedup: f64,
}

/// The rate of the comparisons of a campaign's fits over all its rates
/// (eq. 9's β, α, k_v; the asymptote's a, b).
pub const ALL_RATES: &str = "all";

/// A value of an ensemble fit and its standard error: the bootstrap's
/// spread over seeds where there is one, else the fit's own 1σ.
pub type Estimate = (f64, f64);

/// The ensemble observables of one variant, read off its analysis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EnsembleFits {
    /// Per rate: p₀, p₁, τ₁, p₂, τ₂ of its relaxation fit (eq. 4), in MPa
    /// and ns. p₀ wherever a relaxation was fitted; the two stages' values
    /// only from a two-exponential fit whose amplitudes are both above
    /// twice their error (a flat relaxation fitted with two exponentials
    /// of negligible amplitude has no stages to compare).
    pub rates: Vec<(String, [Option<Estimate>; 5])>,
    /// β, α, k_v of the rate law and a, b of the asymptote (None where the
    /// campaign has no such fit, or α was held fixed).
    pub campaign: [Option<Estimate>; 5],
}

impl EnsembleFits {
    /// The fits of one analysis, with their bootstrap errors.
    pub fn of(report: &super::AnalysisReport) -> Self {
        let se = |boot: f64, fit: f64| if boot.is_finite() { boot } else { fit };
        let estimate =
            |x: f64, e: f64| (x.is_finite() && e.is_finite() && e > 0.0).then_some((x, e));
        let rates = report
            .relaxation_fits
            .iter()
            .map(|f| {
                let (b, x) = (f.bootstrap_err, &f.fit);
                let stages = x.model == super::relaxation::RelaxationModel::TwoExponentials
                    && x.p1.abs() > 2.0 * se(b[1], x.p1_err)
                    && x.p2.abs() > 2.0 * se(b[3], x.p2_err);
                let stage = |v: f64, e: f64| if stages { estimate(v, e) } else { None };
                (
                    f.rate.clone(),
                    [
                        estimate(x.p0, se(b[0], x.p0_err)),
                        stage(x.p1, se(b[1], x.p1_err)),
                        stage(x.tau1_ns, se(b[2], x.tau1_err)),
                        stage(x.p2, se(b[3], x.p2_err)),
                        stage(x.tau2_ns, se(b[4], x.tau2_err)),
                    ],
                )
            })
            .collect();
        let law = report.rate_law.as_ref();
        let asymptote = report.asymptote.as_ref();
        let boot = report.asymptote_bootstrap_err;
        let campaign = [
            law.and_then(|l| estimate(l.stage1.beta, se(l.beta_bootstrap_err, l.stage1.beta_err))),
            law.filter(|l| !l.law.alpha_fixed)
                .and_then(|l| estimate(l.law.alpha, se(l.alpha_bootstrap_err, l.law.alpha_err))),
            law.and_then(|l| estimate(l.k_v, se(l.k_v_bootstrap_err, l.k_v_err))),
            asymptote.and_then(|a| estimate(a.a, se(boot[0], a.a_err))),
            asymptote.and_then(|a| estimate(a.b, se(boot[1], a.b_err))),
        ];
        EnsembleFits { rates, campaign }
    }

    /// The value of an ensemble observable at `rate` (ignored for the
    /// campaign's fits), None for a per-job observable.
    pub fn get(&self, rate: &str, o: Observable) -> Option<Estimate> {
        match o.fit_slot()? {
            FitSlot::Rate(q) => self
                .rates
                .iter()
                .find(|(r, _)| r == rate)
                .and_then(|(_, v)| v[q]),
            FitSlot::Campaign(q) => self.campaign[q],
        }
    }

    /// Whether the two relaxation stages of `rate` have values to compare.
    pub fn has_stages(&self, rate: &str) -> bool {
        self.get(rate, Observable::Tau1).is_some()
    }
}

/// One variant's input: its finished jobs, and its ensemble fits.
#[derive(Clone, Debug, PartialEq)]
pub struct VariantData {
    pub label: String,
    pub data: CampaignData,
    pub fits: EnsembleFits,
}

/// Everything `sweep compare` computes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareReport {
    pub campaign: String,
    pub reference: String,
    /// Why this reference: "command line", "spec" or "first value of every axis".
    pub reference_source: String,
    pub comparisons: Vec<Comparison>,
    pub costs: Vec<VariantCost>,
    /// Comparisons in the Holm–Bonferroni family.
    pub tests: usize,
    pub notes: Vec<String>,
}

/// Per-seed values of a per-job observable over one rate's finished jobs.
fn values(data: &CampaignData, rate: usize, o: Observable) -> Vec<(u64, f64)> {
    data.rates[rate]
        .jobs
        .iter()
        .filter_map(|j| o.of_job(j, data.target_density).map(|v| (j.seed, v)))
        .collect()
}

fn stat_of(v: &[(u64, f64)]) -> Stat {
    let xs: Vec<f64> = v.iter().map(|x| x.1).collect();
    let (mean, sd, sem, n) = stats::summary(&xs);
    Stat { n, mean, sd, sem }
}

/// Pearson correlation of the values of the seeds both lists hold (≥ 3 of them).
fn paired_r(a: &[(u64, f64)], b: &[(u64, f64)]) -> Option<f64> {
    let pairs: Vec<(f64, f64)> = a
        .iter()
        .filter_map(|(s, x)| b.iter().find(|(t, _)| t == s).map(|(_, y)| (*x, *y)))
        .collect();
    if pairs.len() < 3 {
        return None;
    }
    let n = pairs.len() as f64;
    let mx = pairs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pairs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pairs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pairs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let syy: f64 = pairs.iter().map(|p| (p.1 - my).powi(2)).sum();
    let r = sxy / (sxx * syy).sqrt();
    r.is_finite().then_some(r)
}

/// Whether the two campaigns' jobs of the same seed start from the same
/// initial structure: the tree depends on N, the initial density and the
/// contact distance 1 − h_eq of the model (and the seed).
pub fn same_initial_structures(a: &CampaignData, b: &CampaignData) -> bool {
    a.particles == b.particles
        && a.particles > 0
        && a.initial_density == b.initial_density
        && Coefficients::new(&a.model).equilibrium_overlap()
            == Coefficients::new(&b.model).equilibrium_overlap()
}

/// The per-seed differences b − a over the seeds both hold.
fn paired_differences(a: &[(u64, f64)], b: &[(u64, f64)]) -> Vec<f64> {
    b.iter()
        .filter_map(|(s, y)| a.iter().find(|(t, _)| t == s).map(|(_, x)| y - x))
        .collect()
}

/// Welch–Satterthwaite degrees of freedom.
fn welch_dof(a: &Stat, b: &Stat) -> f64 {
    let (va, vb) = (a.sem * a.sem, b.sem * b.sem);
    let den = va * va / (a.n as f64 - 1.0) + vb * vb / (b.n as f64 - 1.0);
    if den > 0.0 {
        (va + vb).powi(2) / den
    } else {
        f64::INFINITY
    }
}

/// The upper quantile of Student's t (normal for infinite or huge dof).
fn t_quantile(p: f64, dof: f64) -> f64 {
    if !dof.is_finite() || dof > 1e6 {
        return Normal::standard().inverse_cdf(p);
    }
    StudentsT::new(0.0, 1.0, dof.max(1.0))
        .map(|t| t.inverse_cdf(p))
        .unwrap_or(f64::NAN)
}

/// Two-sided p-value of |z| on `dof` degrees of freedom.
fn two_sided_p(z: f64, dof: f64) -> f64 {
    let tail = if !dof.is_finite() || dof > 1e6 {
        1.0 - Normal::standard().cdf(z.abs())
    } else {
        StudentsT::new(0.0, 1.0, dof.max(1.0))
            .map(|t| 1.0 - t.cdf(z.abs()))
            .unwrap_or(f64::NAN)
    };
    (2.0 * tail).min(1.0)
}

/// Holm–Bonferroni adjusted p-values, in the input's order (NaN stays NaN).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&k| p[k].is_finite()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running: f64 = 0.0;
    for (rank, &k) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[k]).min(1.0));
        out[k] = running;
    }
    out
}

/// Seeds per side (both sides alike, at the observed spreads) that would
/// decide an undecided comparison: equivalence when |d| < δ, a difference
/// significant at `alpha` otherwise. None when no count up to the cap does.
fn seeds_needed(
    d: f64,
    sd_v: f64,
    sd_r: f64,
    delta: f64,
    alpha: f64,
    per_job: bool,
) -> Option<u64> {
    if !(per_job && sd_v.is_finite() && sd_r.is_finite()) {
        return None;
    }
    let s2 = sd_v * sd_v + sd_r * sd_r;
    let decided = |n: u64| {
        let nf = n as f64;
        let se = (s2 / nf).sqrt();
        let dof = if s2 > 0.0 {
            (nf - 1.0) * s2 * s2 / (sd_v.powi(4) + sd_r.powi(4))
        } else {
            f64::INFINITY
        };
        if d.abs() < delta {
            d.abs() + t_quantile(CONFIDENCE / 2.0 + 0.5, dof) * se <= delta
        } else {
            d.abs() / se >= t_quantile(1.0 - alpha / 2.0, dof)
        }
    };
    // Bisection over n in [2, cap] (the criterion is monotone in n).
    if !decided(MAX_SEEDS_NEEDED) {
        return None;
    }
    let (mut lo, mut hi) = (2u64, MAX_SEEDS_NEEDED);
    if decided(lo) {
        return Some(lo);
    }
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if decided(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// The two sides of one comparison before the test: each side's statistics,
/// the per-seed differences of a paired design (three or more), and the
/// correlation of the per-seed values.
struct Sides {
    reference: Stat,
    value: Stat,
    paired_differences: Option<Vec<f64>>,
    paired_r: Option<f64>,
}

/// Both sides of a per-job observable from the seeds' values (`paired`:
/// the variants start from the same initial structures).
fn per_job_sides(
    reference: &CampaignData,
    reference_rate: usize,
    variant: &CampaignData,
    variant_rate: usize,
    o: Observable,
    paired: bool,
) -> Sides {
    let a = values(reference, reference_rate, o);
    let b = values(variant, variant_rate, o);
    let d = paired_differences(&a, &b);
    let paired_differences = (paired && d.len() >= 3).then_some(d);
    Sides {
        reference: stat_of(&a),
        value: stat_of(&b),
        paired_differences,
        paired_r: paired.then(|| paired_r(&b, &a)).flatten(),
    }
}

/// Both sides of an ensemble observable (at `rate`, or over all rates)
/// from the fits and their bootstrap errors; None when either side has no
/// value.
fn ensemble_sides(
    reference: &VariantData,
    reference_jobs: usize,
    variant: &VariantData,
    variant_jobs: usize,
    rate: &str,
    o: Observable,
) -> Option<Sides> {
    let (mr, er) = reference.fits.get(rate, o)?;
    let (mv, ev) = variant.fits.get(rate, o)?;
    let stat = |n: usize, mean: f64, sem: f64| Stat {
        n,
        mean,
        sd: f64::NAN,
        sem,
    };
    Some(Sides {
        reference: stat(reference_jobs, mr, er),
        value: stat(variant_jobs, mv, ev),
        paired_differences: None,
        paired_r: None,
    })
}

/// The difference d of one comparison, its standard error, degrees of
/// freedom, the spread of the per-seed differences and the test's name.
struct Difference {
    d: f64,
    se: f64,
    dof: f64,
    paired_sd: f64,
    test: &'static str,
}

fn difference(sides: &Sides, per_job: bool) -> Difference {
    let (rs, vs) = (&sides.reference, &sides.value);
    match &sides.paired_differences {
        Some(diffs) => {
            let (m, sd, sem, n) = stats::summary(diffs);
            Difference {
                d: m,
                se: sem,
                dof: n as f64 - 1.0,
                paired_sd: sd,
                test: "paired",
            }
        }
        None if per_job => Difference {
            d: vs.mean - rs.mean,
            se: (vs.sem.powi(2) + rs.sem.powi(2)).sqrt(),
            dof: welch_dof(vs, rs),
            paired_sd: f64::NAN,
            test: "welch",
        },
        None => Difference {
            d: vs.mean - rs.mean,
            se: (vs.sem.powi(2) + rs.sem.powi(2)).sqrt(),
            dof: f64::INFINITY,
            paired_sd: f64::NAN,
            test: "bootstrap",
        },
    }
}

/// The 90 % interval of d and the two-sided p-value (NaN where the standard
/// error or the degrees of freedom are unknown).
fn interval_and_p(diff: &Difference, per_job: bool) -> ([f64; 2], f64) {
    let Difference { d, se, dof, .. } = *diff;
    let known = se.is_finite() && dof.is_finite() || !per_job && se.is_finite();
    if known && se > 0.0 {
        let t = t_quantile(CONFIDENCE / 2.0 + 0.5, dof);
        ([d - t * se, d + t * se], two_sided_p(d / se, dof))
    } else if known && se == 0.0 {
        ([d, d], if d == 0.0 { 1.0 } else { 0.0 })
    } else {
        ([f64::NAN; 2], f64::NAN)
    }
}

/// One variant against the reference at one rate (index `k` of the
/// reference's rates, `kv` of the variant's) on observable `o`, before
/// Holm's adjustment and the verdict; None when a side has no data.
fn comparison(
    r: &VariantData,
    k: usize,
    v: &VariantData,
    kv: usize,
    o: Observable,
    rule: Tolerance,
) -> Option<Comparison> {
    let rate = &r.data.rates[k];
    let sides = if o.per_job() {
        let paired = same_initial_structures(&r.data, &v.data);
        per_job_sides(&r.data, k, &v.data, kv, o, paired)
    } else {
        let variant_jobs = v.data.rates[kv].jobs.len();
        ensemble_sides(r, rate.jobs.len(), v, variant_jobs, &rate.name, o)?
    };
    tested(&v.label, &rate.name, o, sides, rule)
}

/// One variant against the reference on a fit over all rates.
fn campaign_comparison(
    r: &VariantData,
    v: &VariantData,
    o: Observable,
    rule: Tolerance,
) -> Option<Comparison> {
    let jobs = |d: &VariantData| d.data.rates.iter().map(|x| x.jobs.len()).sum::<usize>();
    let sides = ensemble_sides(r, jobs(r), v, jobs(v), ALL_RATES, o)?;
    tested(&v.label, ALL_RATES, o, sides, rule)
}

/// The comparison of two sides, before Holm's adjustment and the verdict.
fn tested(
    variant: &str,
    rate: &str,
    o: Observable,
    sides: Sides,
    rule: Tolerance,
) -> Option<Comparison> {
    let (rs, vs) = (sides.reference, sides.value);
    if rs.n == 0 || vs.n == 0 {
        return None;
    }
    let diff = difference(&sides, o.per_job());
    let (ci, p) = interval_and_p(&diff, o.per_job());
    let Difference {
        d,
        se,
        dof,
        paired_sd,
        test,
    } = diff;
    Some(Comparison {
        variant: variant.to_string(),
        rate: rate.to_string(),
        observable: o,
        reference: rs,
        value: vs,
        difference: d,
        difference_se: se,
        dof,
        z: d / se,
        relative_difference: d / rs.mean.abs(),
        ci90: ci,
        tolerance: rule.absolute(rs.mean),
        tolerance_rule: rule.describe(o.unit()),
        p_value: p,
        p_holm: f64::NAN,
        verdict: Verdict::Undecided,
        test: test.into(),
        seeds_needed: None,
        paired_r: sides.paired_r,
        paired_sd,
    })
}

/// Every comparison, rate by rate of the reference, variant by variant, in
/// the order of `observables`; then the fits over all rates, variant by
/// variant.
fn comparisons(
    variants: &[VariantData],
    reference: usize,
    observables: &[Observable],
    tolerance: &dyn Fn(Observable) -> Tolerance,
) -> Vec<Comparison> {
    let r = &variants[reference];
    let mut out = Vec::new();
    for (k, rate) in r.data.rates.iter().enumerate() {
        for v in variants.iter().filter(|v| v.label != r.label) {
            let Some(kv) = v.data.rates.iter().position(|x| x.name == rate.name) else {
                continue;
            };
            for &o in observables.iter().filter(|o| o.scope() != Scope::Campaign) {
                out.extend(comparison(r, k, v, kv, o, tolerance(o)));
            }
        }
    }
    for v in variants.iter().filter(|v| v.label != r.label) {
        for &o in observables.iter().filter(|o| o.scope() == Scope::Campaign) {
            out.extend(campaign_comparison(r, v, o, tolerance(o)));
        }
    }
    out
}

/// Holm's adjusted p-values, the verdicts, and for undecided comparisons
/// the seeds that would decide them. Returns the size of Holm's family.
fn decide(comparisons: &mut [Comparison]) -> usize {
    let p: Vec<f64> = comparisons.iter().map(|c| c.p_value).collect();
    let adjusted = holm(&p);
    let tests = p.iter().filter(|x| x.is_finite()).count();
    for (c, ph) in comparisons.iter_mut().zip(adjusted) {
        c.p_holm = ph;
        let inside = c.ci90[0] >= -c.tolerance && c.ci90[1] <= c.tolerance;
        c.verdict = if c.ci90[0].is_finite() && inside {
            Verdict::Equivalent
        } else if ph < ALPHA {
            Verdict::Different
        } else {
            Verdict::Undecided
        };
        if c.verdict == Verdict::Undecided {
            // A paired design behaves as one sample of spread sd_d: the same
            // formula with sd_v = sd_d and sd_r = 0.
            let (sv, sr) = if c.test == "paired" {
                (c.paired_sd, 0.0)
            } else {
                (c.value.sd, c.reference.sd)
            };
            c.seeds_needed = seeds_needed(
                c.difference,
                sv,
                sr,
                c.tolerance,
                ALPHA / tests.max(1) as f64,
                c.observable.per_job(),
            );
        }
    }
    tests
}

/// The note naming the (variant, rate) pairs with fewer than two seeds on a
/// side, if any.
fn few_seeds_note(comparisons: &[Comparison]) -> Option<String> {
    let few: Vec<String> = comparisons
        .iter()
        .filter(|c| c.reference.n < 2 || c.value.n < 2)
        .map(|c| format!("{} {}", c.variant, c.rate))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    (!few.is_empty()).then(|| {
        format!(
            "fewer than two seeds, so no standard error and no verdict: {}",
            few.join(", ")
        )
    })
}

/// Compare every variant with the reference (index `reference` of
/// `variants`), rate by rate, on `observables`, with the tolerance of each.
pub fn compare(
    campaign: &str,
    variants: &[VariantData],
    reference: usize,
    reference_source: &str,
    observables: &[Observable],
    tolerance: &dyn Fn(Observable) -> Tolerance,
) -> CompareReport {
    let mut comparisons = comparisons(variants, reference, observables, tolerance);
    let tests = decide(&mut comparisons);
    let mut notes: Vec<String> = few_seeds_note(&comparisons).into_iter().collect();
    notes.extend(failed_jobs_rule(variants, reference, &mut comparisons));
    let costs = costs(variants, reference, &mut notes);
    CompareReport {
        campaign: campaign.to_string(),
        reference: variants[reference].label.clone(),
        reference_source: reference_source.to_string(),
        comparisons,
        costs,
        tests,
        notes,
    }
}

/// A variant (or the reference) with failed jobs at a rate is compared on
/// its finished jobs only, and never called equivalent there: a job whose
/// books did not close, or that blew up, says the setting does not hold for
/// that scene, whatever its other seeds show. The notes name them.
fn failed_jobs_rule(
    variants: &[VariantData],
    reference: usize,
    comparisons: &mut [Comparison],
) -> Vec<String> {
    let failed_at = |label: &str, rate: &str| -> Option<(usize, usize, usize)> {
        let v = variants.iter().find(|v| v.label == label)?;
        // A fit over all rates holds every rate's failures.
        let rates: Vec<_> = v
            .data
            .rates
            .iter()
            .filter(|r| rate == ALL_RATES || r.name == rate)
            .collect();
        let failed: Vec<_> = rates.iter().flat_map(|r| &r.failed).collect();
        let books = failed
            .iter()
            .filter(|(_, why)| why.contains(super::LEDGER_FAILURE))
            .count();
        let of = rates.iter().map(|r| r.jobs_expected).sum();
        (!failed.is_empty()).then_some((failed.len(), of, books))
    };
    let mut notes = std::collections::BTreeSet::new();
    let reference_label = variants[reference].label.clone();
    for c in comparisons.iter_mut() {
        for label in [&c.variant, &reference_label] {
            let Some((failed, of, books)) = failed_at(label, &c.rate) else {
                continue;
            };
            if c.verdict == Verdict::Equivalent {
                c.verdict = Verdict::Undecided;
            }
            let books = if books > 0 {
                format!(", {books} because its energy books did not close")
            } else {
                String::new()
            };
            notes.insert(format!(
                "{} {}: {failed} of {of} job(s) failed{books}: compared on its finished jobs only, and never called equivalent",
                super::data::variant_name(label),
                c.rate
            ));
        }
    }
    notes.into_iter().collect()
}

fn costs(variants: &[VariantData], reference: usize, notes: &mut Vec<String>) -> Vec<VariantCost> {
    let mut out: Vec<VariantCost> = Vec::new();
    let mut wall_only = false;
    for v in variants {
        for rate in &v.data.rates {
            if rate.jobs.is_empty() {
                continue;
            }
            let cpu: Vec<f64> = rate
                .jobs
                .iter()
                .map(|j| {
                    if j.cost.cpu_seconds > 0.0 {
                        j.cost.cpu_seconds
                    } else {
                        wall_only = true;
                        j.cost.wall_seconds
                    }
                })
                .collect();
            let wall: Vec<f64> = rate.jobs.iter().map(|j| j.cost.wall_seconds).collect();
            let steps: Vec<f64> = rate.jobs.iter().map(|j| j.cost.particle_steps).collect();
            let (c, _, c_sem, n) = stats::summary(&cpu);
            let (w, _, _, _) = stats::summary(&wall);
            let (ps, _, _, _) = stats::summary(&steps);
            out.push(VariantCost {
                variant: v.label.clone(),
                rate: rate.name.clone(),
                jobs: n,
                cpu_seconds_per_job: c,
                cpu_seconds_sem: c_sem,
                wall_seconds_per_job: w,
                particle_steps_per_job: ps,
                ns_per_particle_step: c * 1e9 / ps.max(1.0),
                speedup: f64::NAN,
            });
        }
    }
    let reference = &variants[reference].label;
    for k in 0..out.len() {
        let base = out
            .iter()
            .find(|c| &c.variant == reference && c.rate == out[k].rate)
            .map(|c| c.cpu_seconds_per_job);
        if let Some(b) = base {
            out[k].speedup = b / out[k].cpu_seconds_per_job;
        }
    }
    if wall_only {
        notes.push(
            "some jobs ran before CPU time was recorded: their cost is their wall time".into(),
        );
    }
    out
}

/// The variants on the Pareto front of (cost, |error|): no other variant is
/// at most as costly and at most as wrong, and strictly better in one.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| {
            let (ci, ei) = points[i];
            ci.is_finite()
                && ei.is_finite()
                && !points
                    .iter()
                    .enumerate()
                    .any(|(j, &(cj, ej))| j != i && cj <= ci && ej <= ei && (cj < ci || ej < ei))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holm_matches_the_step_down_rule() {
        // p sorted: 0.01, 0.02, 0.04 with m = 3: 0.03, 0.04, 0.04.
        let a = holm(&[0.04, 0.01, f64::NAN, 0.02]);
        assert!((a[1] - 0.03).abs() < 1e-12);
        assert!((a[3] - 0.04).abs() < 1e-12);
        assert!((a[0] - 0.04).abs() < 1e-12);
        assert!(a[2].is_nan());
    }

    #[test]
    fn t_quantile_is_students() {
        // t_{0.95, 10} = 1.812461; the normal's is 1.644854.
        assert!((t_quantile(0.95, 10.0) - 1.812461).abs() < 1e-5);
        assert!((t_quantile(0.95, f64::INFINITY) - 1.644854).abs() < 1e-5);
        assert!((two_sided_p(2.228139, 10.0) - 0.05).abs() < 1e-5);
    }

    #[test]
    fn seeds_needed_grows_as_the_margin_shrinks() {
        let a = seeds_needed(0.0, 1.0, 1.0, 1.0, 0.05, true).unwrap();
        let b = seeds_needed(0.5, 1.0, 1.0, 1.0, 0.05, true).unwrap();
        assert!(b > a, "{a} {b}");
        // |d| = 0: t · √(2/n) ≤ 1 needs n ≥ 2 t², about 6–7 seeds.
        assert!((5..=8).contains(&a), "{a}");
    }

    #[test]
    fn each_ensemble_observable_reads_its_own_fit_value() {
        // Distinct values in every slot: 10 + q at rate "r", 20 + q over all
        // rates. No per-job observable reads a fit (τ₂'s value was once
        // read for every observable that was not τ₁).
        let slot = |v: f64| Some((v, 0.5));
        let fits = EnsembleFits {
            rates: vec![(
                "r".into(),
                [slot(10.0), slot(11.0), slot(12.0), slot(13.0), slot(14.0)],
            )],
            campaign: [slot(20.0), slot(21.0), slot(22.0), slot(23.0), slot(24.0)],
        };
        let expect = [
            (Observable::P0, 10.0),
            (Observable::P1, 11.0),
            (Observable::Tau1, 12.0),
            (Observable::P2, 13.0),
            (Observable::Tau2, 14.0),
            (Observable::Beta, 20.0),
            (Observable::Alpha, 21.0),
            (Observable::Kv, 22.0),
            (Observable::AsymptoteA, 23.0),
            (Observable::AsymptoteB, 24.0),
        ];
        for o in Observable::ALL {
            let want = expect.iter().find(|(e, _)| *e == o).map(|(_, v)| (*v, 0.5));
            assert_eq!(fits.get("r", o), want, "{}", o.name());
            assert_eq!(o.per_job(), want.is_none(), "{}", o.name());
        }
        // A rate without a fit has none of the per-rate values, and the
        // campaign's do not depend on the rate asked.
        assert_eq!(fits.get("other", Observable::P0), None);
        assert_eq!(fits.get("other", Observable::Beta), slot(20.0));
    }

    #[test]
    fn pareto_front_drops_dominated_points() {
        let f = pareto_front(&[(1.0, 5.0), (2.0, 1.0), (3.0, 2.0), (0.5, 9.0)]);
        assert_eq!(f, [0, 1, 3]);
    }
}
