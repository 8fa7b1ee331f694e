//! Section 3: the analysis tables of every variant (relaxation law, rate law
//! with the log-law comparison, asymptote), with the uncertainty convention
//! and where each analysis comes from.

use super::format::num;
use super::html::{Cell, Html};
use super::{Applies, Page, SECTIONS};
use crate::analysis::data::variant_name;
use crate::analysis::relaxation::RelaxationModel;
use crate::analysis::{AnalysisReport, RateLaw};
use crate::uncertainty::{pm, Medium::Typeset};

/// The convention, as `sweep analyze` and docs/analysis.md state it.
pub const CONVENTION: &str = "Uncertainties are 1σ, written value ± fit [bootstrap]: the fit's own \
     (from its covariance, exact for independent errors) and, in brackets, the bootstrap over seeds \
     (resamples of the jobs of each rate, seeded and reproducible), which also captures the correlation \
     between neighbouring points of a curve and is the one to quote. Rates with one seed have no standard \
     error and no bootstrap spread (the notes say so). Pressures in MPa, times in ns, strain rates in 1/s.";

pub fn section(h: &mut Html, page: &Page) {
    let (id, title) = SECTIONS[2];
    h.section(id, title, |h| {
        h.element("p", "class=\"convention\" id=\"convention\"", CONVENTION);
        let several = page.analyses.len() > 1;
        for v in &page.analyses {
            if several {
                h.element("h3", "", &format!("Variant {}", variant_name(&v.label)));
            }
            match &v.analysis {
                Applies::No(why) => h.not_applicable(&format!("Not analysed: {why}.")),
                Applies::Yes((report, source)) => {
                    h.element("p", "class=\"source\"", &source.describe("Analysis"));
                    tables(h, report);
                }
            }
        }
    });
}

fn tables(h: &mut Html, r: &AnalysisReport) {
    let rates = r
        .rates
        .iter()
        .map(|x| {
            vec![
                Cell::text(&x.rate),
                Cell::number(format!("{:.3e}", x.strain_per_step), x.strain_per_step),
                Cell::number(format!("{:.3e}", x.strain_rate_per_s), x.strain_rate_per_s),
                Cell::number(x.jobs_done.to_string(), x.jobs_done as f64),
                Cell::number(x.jobs_expected.to_string(), x.jobs_expected as f64),
            ]
        })
        .collect();
    h.table(
        "rates",
        "Rates",
        &["rate", "ε per step", "v (1/s)", "jobs analysed", "jobs"],
        rates,
    );
    relaxation(h, r);
    match &r.rate_law {
        Some(l) => rate_law(h, l),
        None => h.not_applicable("Rate law: not fitted (the notes say why)."),
    }
    asymptote(h, r);
}

fn relaxation(h: &mut Html, r: &AnalysisReport) {
    if r.relaxation_fits.is_empty() {
        h.not_applicable("Relaxation law: no rate has a relaxation to fit.");
        return;
    }
    let rows = r
        .relaxation_fits
        .iter()
        .map(|f| {
            let (x, b) = (&f.fit, f.bootstrap_err);
            let model = match x.model {
                RelaxationModel::TwoExponentials => "two exponentials",
                RelaxationModel::OneExponential => "one exponential",
                RelaxationModel::Constant => "constant",
            };
            let cell = |v: f64, e: f64, boot: f64| Cell::number(pm(v, e, boot, Typeset), v);
            vec![
                Cell::text(&f.rate),
                Cell::text(model),
                cell(x.p0, x.p0_err, b[0]),
                cell(x.p1, x.p1_err, b[1]),
                cell(x.tau1_ns, x.tau1_err, b[2]),
                cell(x.p2, x.p2_err, b[3]),
                cell(x.tau2_ns, x.tau2_err, b[4]),
                Cell::number(num(x.reduced_chi2), x.reduced_chi2),
            ]
        })
        .collect();
    h.table(
        "relaxation-fits",
        "Relaxation law p(t) = p₀ + p₁ e^(−t/τ₁) + p₂ e^(−t/τ₂) (MPa, ns; the model chosen by AICc)",
        &["rate", "model", "p₀", "p₁", "τ₁", "p₂", "τ₂", "χ²/dof"],
        rows,
    );
}

fn rate_law(h: &mut Html, l: &RateLaw) {
    let law = &l.law;
    let alpha_note = if law.alpha_fixed {
        " (fixed)"
    } else if law.alpha_at_bound {
        " (at the bound of its range: the power law degenerates)"
    } else {
        ""
    };
    let rows = vec![
        vec![
            Cell::text("β"),
            Cell::number(
                pm(
                    l.stage1.beta,
                    l.stage1.beta_err,
                    l.beta_bootstrap_err,
                    Typeset,
                ),
                l.stage1.beta,
            ),
        ],
        vec![
            Cell::text(format!("α{alpha_note}")),
            Cell::number(
                pm(law.alpha, law.alpha_err, l.alpha_bootstrap_err, Typeset),
                law.alpha,
            ),
        ],
        vec![
            Cell::text("α, profile-likelihood 1σ interval"),
            Cell::text(format!(
                "[{}, {}]",
                num(law.alpha_interval[0]),
                num(law.alpha_interval[1])
            )),
        ],
        vec![
            Cell::text("k_v (MPa s^α)"),
            Cell::number(pm(l.k_v, l.k_v_err, f64::NAN, Typeset), l.k_v),
        ],
        vec![
            Cell::text("c₀ = −k_v v_ref^α (MPa)"),
            Cell::number(pm(l.c0_mpa, l.c0_err, f64::NAN, Typeset), l.c0_mpa),
        ],
        vec![
            Cell::text("stage 1 χ² (dof)"),
            Cell::text(format!("{} ({})", num(l.stage1.chi2), l.stage1.dof)),
        ],
    ];
    h.table(
        "rate-law",
        &format!(
            "Rate law Δp(ρ, v) = p(ρ, v) − p(ρ, {}) = c_v (ρ − ρ₀)^β over ρ in [{:.3}, {:.3}], c_v = c₀ + k_v v^α",
            l.reference, l.window[0], l.window[1]
        ),
        &["parameter", "value"],
        rows,
    );
    coefficients(h, l);
    log_law(h, l);
    dynamic(h, l);
}

fn coefficients(h: &mut Html, l: &RateLaw) {
    let coefficients = l
        .coefficients
        .iter()
        .map(|c| {
            vec![
                Cell::text(&c.rate),
                Cell::number(format!("{:.3e}", c.strain_rate_per_s), c.strain_rate_per_s),
                Cell::number(pm(c.c_mpa, c.c_err, c.c_bootstrap_err, Typeset), c.c_mpa),
            ]
        })
        .collect();
    h.table(
        "rate-coefficients",
        "Coefficients c_v per rate",
        &["rate", "v (1/s)", "c_v (MPa)"],
        coefficients,
    );
}

/// The power law against the logarithmic law.
fn log_law(h: &mut Html, l: &RateLaw) {
    let law = &l.law;
    let criterion = if l.criterion.is_empty() {
        "AICc"
    } else {
        &l.criterion
    };
    let goodness = |g: &crate::analysis::ratelaw::Goodness| {
        if g.aicc.is_finite() {
            Cell::number(format!("AICc = {:.2}", g.aicc), g.aicc)
        } else {
            Cell::number(format!("AIC = {:.2} (AICc undefined)", g.aic), g.aic)
        }
    };
    let comparison = vec![
        vec![
            Cell::text("power c_v = c₀ + k_v v^α"),
            Cell::number(num(law.goodness.chi2), law.goodness.chi2),
            goodness(&law.goodness),
            Cell::text(""),
        ],
        vec![
            Cell::text("logarithmic c_v = K ln(v/v_ref)"),
            Cell::number(num(law.log_goodness.chi2), law.log_goodness.chi2),
            goodness(&law.log_goodness),
            Cell::number(pm(law.log_k, law.log_k_err, f64::NAN, Typeset), law.log_k),
        ],
    ];
    h.table(
        "log-law",
        &format!(
            "The power law against the logarithmic law: preferred {} (by {criterion})",
            l.preferred
        ),
        &["law", "χ²", "criterion", "K (MPa)"],
        comparison,
    );
}

fn dynamic(h: &mut Html, l: &RateLaw) {
    if l.dynamic.is_empty() {
        return;
    }
    let rows = l
        .dynamic
        .iter()
        .map(|d| {
            vec![
                Cell::number(format!("{:.3}", d.density), d.density),
                Cell::text(&d.rate),
                Cell::number(format!("{:.3e}", d.strain_rate_per_s), d.strain_rate_per_s),
                Cell::number(pm(d.data_mpa, d.data_err, f64::NAN, Typeset), d.data_mpa),
                Cell::number(num(d.model_mpa), d.model_mpa),
            ]
        })
        .collect();
    h.table(
        "dynamic",
        "Dynamic minus static pressure p(ρ, v) − p_stat(ρ) (MPa)",
        &["ρ", "rate", "v (1/s)", "data", "model"],
        rows,
    );
}

fn asymptote(h: &mut Html, r: &AnalysisReport) {
    let Some(a) = &r.asymptote else {
        h.not_applicable("Asymptote: not computed (the notes say why).");
        return;
    };
    let [ab, bb] = r.asymptote_bootstrap_err;
    let rows = vec![
        vec![
            Cell::text("a"),
            Cell::number(pm(a.a, a.a_err, ab, Typeset), a.a),
        ],
        vec![
            Cell::text("b"),
            Cell::number(pm(a.b, a.b_err, bb, Typeset), a.b),
        ],
    ];
    h.table(
        "asymptote",
        &format!(
            "High-density asymptote: k_av(ρ) = a + bρ² over [{:.3}, {:.3}]",
            a.window[0], a.window[1]
        ),
        &["parameter", "value"],
        rows,
    );
    let errors = a
        .density_errors
        .iter()
        .map(|e| {
            vec![
                Cell::text(&e.rate),
                Cell::number(num(e.pressure_mpa), e.pressure_mpa),
                Cell::number(format!("{:.4}", e.density), e.density),
                Cell::number(format!("{:.4}", e.asymptote_density), e.asymptote_density),
                Cell::number(format!("{:.4}", e.difference), e.difference),
                Cell::number(num(e.asymptote_pressure_mpa), e.asymptote_pressure_mpa),
            ]
        })
        .collect();
    h.table(
        "asymptote-errors",
        "At the highest pressure of each rate (ρ_a: the asymptote's density at that pressure; p_a: its pressure at ρ_sim)",
        &["rate", "p (MPa)", "ρ_sim", "ρ_a", "ρ_sim − ρ_a", "p_a (MPa)"],
        errors,
    );
}
