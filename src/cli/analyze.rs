//! `sweep analyze`: ensemble averages and the fits of the study, printed and stored.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::analysis::data::{variant_name, CampaignData};
use crate::analysis::{self, AnalysisOptions, AnalysisReport};
use crate::store::analysis::StoredCampaign;
use crate::store::Store;
use crate::sweep::Variant;
use crate::uncertainty::{pm, Medium::Plain};

/// Output of `analyze` and `compare`: a table for people, JSON for programs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Table,
    Json,
}

#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// Database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Campaign name (default: the latest campaign in the database).
    #[arg(long)]
    pub campaign: Option<String>,
    /// Analyse only this variant (its label, e.g. "dt_factor=0.02"; default: every variant).
    #[arg(long)]
    pub variant: Option<String>,
    /// Reference rate of Δp (default: v3, or the slowest rate without v3).
    #[arg(long)]
    pub reference: Option<String>,
    /// Density window of the rate law and the coordination fit, e.g. 0.75,0.95
    /// (default: the upper half of the compression).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub window: Option<Vec<f64>>,
    /// Fix the exponent α of c_v = c₀ + k_v v^α instead of fitting it.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Bootstrap resamples over seeds (0: none).
    #[arg(long, default_value_t = 200, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

impl AnalyzeArgs {
    pub fn options(&self) -> anyhow::Result<AnalysisOptions> {
        let window = match &self.window {
            Some(w) if w.len() == 2 && w[0] < w[1] => Some([w[0], w[1]]),
            Some(w) => anyhow::bail!(
                "--window: expected two increasing densities separated by a comma (e.g. 0.75,0.95), got {}",
                w.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(",")
            ),
            None => None,
        };
        if let Some(a) = self.alpha {
            if !(a > 0.0 && a.is_finite()) {
                anyhow::bail!("--alpha: must be > 0, got {a}");
            }
        }
        Ok(AnalysisOptions {
            reference: self.reference.clone(),
            window,
            alpha: self.alpha,
            bootstrap: self.bootstrap,
            seed: self.seed,
        })
    }
}

/// A campaign of an open database and the finished jobs of its selected variants.
pub struct Selection {
    pub campaign: StoredCampaign,
    /// (variant, its data), in the spec's order; only variants with finished jobs.
    pub variants: Vec<(Variant, CampaignData)>,
    /// Variants left out because none of their jobs has finished: (label,
    /// why: "every one of its 16 jobs failed", "none of its 8 jobs has
    /// finished yet").
    pub empty: Vec<(String, String)>,
}

/// The campaign `campaign` (default: the latest) and its variant `variant`
/// (default: all of them) with their finished jobs; an error naming the
/// database, and the valid names, when there is nothing to `verb`.
pub fn select(
    store: &Store,
    campaign: Option<&str>,
    variant: Option<&str>,
    verb: &str,
) -> anyhow::Result<Selection> {
    let db = store.path();
    let Some((id, name)) = store.find_campaign(campaign)? else {
        anyhow::bail!("{}", super::campaign_not_found(store, campaign)?)
    };
    let stored = store.stored_campaign(id)?;
    let chosen: Vec<&Variant> = match variant {
        None => stored.variants.iter().collect(),
        Some(label) => match stored.variants.iter().find(|v| v.label == label) {
            Some(v) => vec![v],
            None => anyhow::bail!(
                "--variant: campaign {name} has no variant {label:?} (variants: {})",
                stored
                    .variants
                    .iter()
                    .map(|v| variant_name(&v.label))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        },
    };
    let mut variants = Vec::new();
    let mut empty = Vec::new();
    let progress = store.progress(id)?;
    for v in chosen {
        let data = store.campaign_data(&stored, v)?;
        if data.rates.iter().all(|r| r.jobs.is_empty()) {
            let mine = progress.iter().filter(|p| p.variant == v.label);
            let (jobs, failed) = mine.fold((0, 0), |(j, f), p| (j + p.jobs, f + p.failed));
            let why = if failed == jobs && jobs > 0 {
                format!("every one of its {jobs} jobs failed (`sweep status` says why)")
            } else {
                format!("none of its {jobs} jobs has finished yet")
            };
            empty.push((v.label.clone(), why));
        } else {
            variants.push((v.clone(), data));
        }
    }
    if variants.is_empty() {
        let what = match variant {
            Some(v) => format!("variant {} of campaign {name}", variant_name(v)),
            None => format!("campaign {name}"),
        };
        anyhow::bail!(
            "{}: {what} has no finished job yet: nothing to {verb}",
            db.display()
        );
    }
    Ok(Selection {
        campaign: stored,
        variants,
        empty,
    })
}

/// Run the analysis of the selected variants of a campaign in `db` and store
/// it (under the database's lock, so it never races a running `sweep run`'s
/// writer); returns (variant label, report) in the spec's order.
pub fn analyze_db(
    db: &std::path::Path,
    campaign: Option<&str>,
    variant: Option<&str>,
    options: &AnalysisOptions,
) -> anyhow::Result<Vec<(String, AnalysisReport)>> {
    let mut results = super::ResultsStore::open(db)?;
    let selection = select(results.store(), campaign, variant, "analyse")?;
    if let Some(r) = &options.reference {
        let rates: Vec<&str> = selection
            .campaign
            .spec
            .rates
            .iter()
            .map(|x| x.name.as_str())
            .collect();
        if !rates.contains(&r.as_str()) {
            anyhow::bail!(
                "--reference: campaign {} has no rate {r:?} (rates: {})",
                selection.campaign.name,
                rates.join(", ")
            );
        }
    }
    let mut out = Vec::new();
    for (v, data) in &selection.variants {
        out.push((v.label.clone(), analysis::analyze(data, options)));
    }
    results.save("analyze", selection.campaign.id, "the analysis", |store| {
        for (label, report) in &out {
            store.save_analysis(selection.campaign.id, label, report)?;
        }
        Ok(())
    })?;
    for (label, why) in &selection.empty {
        errln!("note: variant {}: {why}: not analysed", variant_name(label));
    }
    Ok(out)
}

pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    let db = super::resolve_db(&args.db)?;
    let reports = analyze_db(
        &db,
        args.campaign.as_deref(),
        args.variant.as_deref(),
        &args.options()?,
    )?;
    match args.format {
        Format::Json
            if reports.len() == 1 && (args.variant.is_some() || reports[0].0.is_empty()) =>
        {
            outln!("{}", serde_json::to_string_pretty(&reports[0].1)?)
        }
        Format::Json => {
            let all: Vec<&AnalysisReport> = reports.iter().map(|(_, r)| r).collect();
            outln!("{}", serde_json::to_string_pretty(&all)?)
        }
        Format::Table => {
            for (k, (label, report)) in reports.iter().enumerate() {
                if !label.is_empty() {
                    if k > 0 {
                        outln!();
                    }
                    outln!("=== variant {label}");
                }
                out!("{}", render(report));
            }
        }
    }
    Ok(())
}

/// "AICc = 12.34", or "AIC = 5.67 (AICc undefined)".
fn criterion_value(g: &analysis::ratelaw::Goodness) -> String {
    if g.aicc.is_finite() {
        format!("AICc = {:.2}", g.aicc)
    } else {
        format!("AIC = {:.2} (AICc undefined)", g.aic)
    }
}

/// The tables of a report, as text.
pub fn render(r: &AnalysisReport) -> String {
    let mut o = String::new();
    render_rates(&mut o, r);
    render_relaxation(&mut o, r);
    match &r.rate_law {
        None => {
            let _ = writeln!(o, "\nRate law: not fitted (see notes)");
        }
        Some(l) => render_rate_law(&mut o, l),
    }
    render_asymptote(&mut o, r);
    o
}

/// The campaign's rates and jobs, and the analysis's notes.
fn render_rates(o: &mut String, r: &AnalysisReport) {
    let done: usize = r.rates.iter().map(|x| x.jobs_done).sum();
    let expected: usize = r.rates.iter().map(|x| x.jobs_expected).sum();
    let _ = writeln!(
        o,
        "campaign {}: {} rates, {done} of {expected} jobs finished",
        r.campaign,
        r.rates.len()
    );
    let _ = writeln!(
        o,
        "{:<6} {:>12} {:>12} {:>6}",
        "rate", "ε/step", "v (1/s)", "done"
    );
    for x in &r.rates {
        let _ = writeln!(
            o,
            "{:<6} {:>12.3e} {:>12.3e} {:>3}/{}",
            x.rate, x.strain_per_step, x.strain_rate_per_s, x.jobs_done, x.jobs_expected
        );
    }
    if !r.notes.is_empty() {
        let _ = writeln!(o, "\nnotes:");
        for n in &r.notes {
            let _ = writeln!(o, "  - {n}");
        }
    }
}

/// The relaxation fits, one row per rate.
fn render_relaxation(o: &mut String, r: &AnalysisReport) {
    let _ = writeln!(o, "\nRelaxation p(t) = p₀ + p₁ e^(−t/τ₁) + p₂ e^(−t/τ₂)   (value ± fit 1σ [bootstrap 1σ]; MPa, ns)");
    let _ = writeln!(
        o,
        "{:<6} {:<9} {:>26} {:>26} {:>26} {:>26} {:>26} {:>8}",
        "rate", "model", "p₀", "p₁", "τ₁", "p₂", "τ₂", "χ²/dof"
    );
    for f in &r.relaxation_fits {
        let (x, b) = (&f.fit, f.bootstrap_err);
        let model = match x.model {
            analysis::relaxation::RelaxationModel::TwoExponentials => "two-exp",
            analysis::relaxation::RelaxationModel::OneExponential => "one-exp",
            analysis::relaxation::RelaxationModel::Constant => "constant",
        };
        let _ = writeln!(
            o,
            "{:<6} {:<9} {:>26} {:>26} {:>26} {:>26} {:>26} {:>8.3}",
            f.rate,
            model,
            pm(x.p0, x.p0_err, b[0], Plain),
            pm(x.p1, x.p1_err, b[1], Plain),
            pm(x.tau1_ns, x.tau1_err, b[2], Plain),
            pm(x.p2, x.p2_err, b[3], Plain),
            pm(x.tau2_ns, x.tau2_err, b[4], Plain),
            x.reduced_chi2
        );
        if !x.note.is_empty() {
            let _ = writeln!(o, "       {}", x.note);
        }
    }
}

/// The rate law: β, c_v per rate, the law of c_v and the dynamic pressure.
fn render_rate_law(o: &mut String, l: &analysis::RateLaw) {
    let _ = writeln!(
        o,
        "\nRate law Δp(ρ, v) = p(ρ, v) − p(ρ, {}) = c_v (ρ − ρ₀)^β over ρ in [{:.3}, {:.3}]",
        l.reference, l.window[0], l.window[1]
    );
    let _ = writeln!(
        o,
        "  β = {}   (χ² = {:.3e}, {} dof)",
        pm(
            l.stage1.beta,
            l.stage1.beta_err,
            l.beta_bootstrap_err,
            Plain
        ),
        l.stage1.chi2,
        l.stage1.dof
    );
    let _ = writeln!(o, "  {:<6} {:>12} {:>30}", "rate", "v (1/s)", "c_v (MPa)");
    for c in &l.coefficients {
        let _ = writeln!(
            o,
            "  {:<6} {:>12.3e} {:>30}",
            c.rate,
            c.strain_rate_per_s,
            pm(c.c_mpa, c.c_err, c.c_bootstrap_err, Plain)
        );
    }
    let law = &l.law;
    let _ = writeln!(
        o,
        "  c_v = c₀ + k_v v^α: α = {}{}, profile 1σ [{:.4}, {:.4}]",
        pm(law.alpha, law.alpha_err, l.alpha_bootstrap_err, Plain),
        if law.alpha_fixed {
            " (fixed)"
        } else if law.alpha_at_bound {
            " (at the bound of its range: the power law degenerates)"
        } else {
            ""
        },
        law.alpha_interval[0],
        law.alpha_interval[1]
    );
    let _ = writeln!(
        o,
        "  k_v = {} MPa s^α, c₀ = −k_v v_ref^α = {}",
        pm(l.k_v, l.k_v_err, f64::NAN, Plain),
        pm(l.c0_mpa, l.c0_err, f64::NAN, Plain)
    );
    let _ = writeln!(
        o,
        "  power law: χ² = {:.4e}, {}; logarithmic c_v = K ln(v/v_ref): K = {}, χ² = {:.4e}, {}; preferred: {} (by {})",
        law.goodness.chi2,
        criterion_value(&law.goodness),
        pm(law.log_k, law.log_k_err, f64::NAN, Plain),
        law.log_goodness.chi2,
        criterion_value(&law.log_goodness),
        l.preferred,
        if l.criterion.is_empty() { "AICc" } else { &l.criterion }
    );
    let _ = writeln!(o, "  dynamic − static pressure p(ρ, v) − p_stat(ρ), MPa:");
    let _ = writeln!(
        o,
        "  {:<8} {:<6} {:>12} {:>22} {:>12}",
        "density", "rate", "v (1/s)", "data", "model"
    );
    for d in &l.dynamic {
        let _ = writeln!(
            o,
            "  {:<8.3} {:<6} {:>12.3e} {:>22} {:>12.2}",
            d.density,
            d.rate,
            d.strain_rate_per_s,
            pm(d.data_mpa, d.data_err, f64::NAN, Plain),
            d.model_mpa
        );
    }
}

/// The high-density asymptote and the density errors against it.
fn render_asymptote(o: &mut String, r: &AnalysisReport) {
    match &r.asymptote {
        None => {
            let _ = writeln!(o, "\nAsymptote: not computed (see notes)");
        }
        Some(a) => {
            let [ab, bb] = r.asymptote_bootstrap_err;
            let _ = writeln!(
                o,
                "\nHigh-density asymptote: k_av(ρ) = a + bρ² over [{:.3}, {:.3}]: a = {}, b = {}",
                a.window[0],
                a.window[1],
                pm(a.a, a.a_err, ab, Plain),
                pm(a.b, a.b_err, bb, Plain)
            );
            let _ = writeln!(o, "  at the highest pressure of each rate (ρ_a: the asymptote's density at that pressure; p_a: its pressure at ρ_sim)");
            let _ = writeln!(
                o,
                "  {:<6} {:>12} {:>10} {:>12} {:>12} {:>12}",
                "rate", "p (MPa)", "ρ_sim", "ρ_a", "ρ_sim − ρ_a", "p_a (MPa)"
            );
            for e in &a.density_errors {
                let _ = writeln!(
                    o,
                    "  {:<6} {:>12.1} {:>10.4} {:>12.4} {:>12.4} {:>12.1}",
                    e.rate,
                    e.pressure_mpa,
                    e.density,
                    e.asymptote_density,
                    e.difference,
                    e.asymptote_pressure_mpa
                );
            }
        }
    }
}
