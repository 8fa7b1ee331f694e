//! `sweep compare`: every variant of a campaign against a reference variant,
//! per rate and observable, with equivalence verdicts and costs; printed,
//! stored and drawn as a cost/error figure with its Pareto front.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;

use super::analyze::{select, Format, Selection};
use crate::analysis::compare::{self, CompareReport, Comparison, VariantData, Verdict};
use crate::analysis::data::variant_name;
use crate::analysis::observables::Observable;
use crate::analysis::{self, AnalysisOptions};
use crate::plot;
use crate::sweep::spec::tolerance_of;
use crate::uncertainty::{number, pm, Medium::Plain};

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Campaign name (default: the latest campaign in the database).
    #[arg(long)]
    pub campaign: Option<String>,
    /// The reference variant, by label (default: the spec's
    /// `compare.reference`, else the first value of every axis).
    #[arg(long)]
    pub reference: Option<String>,
    /// Tolerance δ of an observable, NAME=VALUE (repeatable): a fraction of the
    /// reference for p_*, k_0.95, tau*_ns (e.g. p_0.95=0.01), percentage
    /// points for drop_pct; NAME may be "pressure" for every p_* at once.
    #[arg(long = "tolerance", value_name = "NAME=VALUE")]
    pub tolerances: Vec<String>,
    /// The observable of the cost/error figure.
    #[arg(long, default_value = "p_0.95")]
    pub observable: String,
    /// Directory of the cost/error figure (created if missing).
    #[arg(long, default_value = "figures")]
    pub out: PathBuf,
    /// Image format of the figure.
    #[arg(long, value_enum, default_value_t = super::plot::PlotFormat::Png)]
    pub plot_format: super::plot::PlotFormat,
    /// Bootstrap resamples of the relaxation fits (for the SE of τ₁, τ₂).
    #[arg(long, default_value_t = 200, allow_hyphen_values = true, value_parser = super::whole_number)]
    pub bootstrap: usize,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// Parse `--tolerance NAME=VALUE` into (observables, value).
fn parse_tolerance(text: &str) -> anyhow::Result<(Vec<Observable>, f64)> {
    let (name, value) = text.split_once('=').ok_or_else(|| {
        anyhow::anyhow!("--tolerance: expected NAME=VALUE (e.g. p_0.95=0.01), got {text:?}")
    })?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| anyhow::anyhow!("--tolerance {name}: expected a number, got {value:?}"))?;
    if !(value > 0.0 && value.is_finite()) {
        anyhow::bail!("--tolerance {name}: must be > 0, got {value}");
    }
    let name = name.trim();
    let observables = if name == "pressure" {
        vec![
            Observable::P080,
            Observable::P085,
            Observable::P090,
            Observable::P095,
            Observable::PRelaxed,
            Observable::P0,
        ]
    } else {
        vec![Observable::parse(name).ok_or_else(|| {
            anyhow::anyhow!(
                "--tolerance: unknown observable {name:?} (observables: pressure, {})",
                Observable::names().join(", ")
            )
        })?]
    };
    Ok((observables, value))
}

pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let figure_observable = Observable::parse(&args.observable).ok_or_else(|| {
        anyhow::anyhow!(
            "--observable: unknown observable {:?} (observables: {})",
            args.observable,
            Observable::names().join(", ")
        )
    })?;
    let mut overrides = Vec::new();
    for t in &args.tolerances {
        overrides.push(parse_tolerance(t)?);
    }
    let db = super::resolve_db(&args.db)?;
    let mut results = super::ResultsStore::open(&db)?;
    let selection = select(results.store(), args.campaign.as_deref(), None, "compare")?;
    let stored = &selection.campaign;
    if stored.variants.len() < 2 {
        anyhow::bail!(
            "{}: campaign {} has one variant (no axes): nothing to compare (add \"axes\" to its spec)",
            db.display(),
            stored.name
        );
    }
    let (reference_index, source) = reference(args, &selection)?;
    let options = AnalysisOptions {
        bootstrap: args.bootstrap,
        ..AnalysisOptions::default()
    };
    let inputs: Vec<VariantData> = selection
        .variants
        .iter()
        .map(|(v, data)| VariantData {
            label: v.label.clone(),
            data: data.clone(),
            fits: analysis::compare::EnsembleFits::of(&analysis::analyze(data, &options)),
        })
        .collect();
    let spec_defaults = &stored.spec.compare;
    let tolerance = |o: Observable| {
        overrides
            .iter()
            .rev()
            .find(|(os, _)| os.contains(&o))
            .map(|(_, v)| o.default_tolerance().with_value(*v))
            .unwrap_or_else(|| tolerance_of(spec_defaults, o))
    };
    let mut report = compare::compare(
        &stored.name,
        &inputs,
        reference_index,
        source,
        &Observable::ALL,
        &tolerance,
    );
    add_notes(&mut report, &selection.empty, &inputs);
    let options_json = serde_json::json!({
        "reference": report.reference,
        "reference_source": source,
        "tolerances": Observable::ALL.iter().map(|&o| (o.name().to_string(), tolerance(o).describe(o.unit()))).collect::<std::collections::BTreeMap<_, _>>(),
        "bootstrap": args.bootstrap,
    })
    .to_string();
    results.save("compare", stored.id, "the comparison", |store| {
        store.save_compare(stored.id, &options_json, &report)
    })?;
    let figure = plot::pareto(
        &report,
        figure_observable,
        &args.out,
        args.plot_format.into(),
    )?;
    match args.format {
        // Standard output is the JSON alone (for jq and friends); the
        // figure's path goes to standard error.
        Format::Json => {
            outln!("{}", serde_json::to_string_pretty(&report)?);
            errln!("figure: {}", figure.display());
        }
        Format::Table => {
            out!("{}", render(&report));
            outln!("figure: {}", figure.display());
        }
    }
    Ok(())
}

/// The reference variant (`--reference`, else the spec's, else the first
/// value of every axis) as an index into the selection's variants, and
/// where it came from.
fn reference(args: &CompareArgs, selection: &Selection) -> anyhow::Result<(usize, &'static str)> {
    let stored = &selection.campaign;
    let (reference, source) = match (&args.reference, &stored.spec.compare.reference) {
        (Some(r), _) => (r.clone(), "command line"),
        (None, Some(r)) => (r.clone(), "spec"),
        (None, None) => (
            stored.variants[0].label.clone(),
            "first value of every axis",
        ),
    };
    if let Some(index) = selection
        .variants
        .iter()
        .position(|(v, _)| v.label == reference)
    {
        return Ok((index, source));
    }
    if stored.variants.iter().any(|v| v.label == reference) {
        anyhow::bail!(
            "--reference: variant {reference:?} has no finished job yet: nothing to compare with"
        );
    }
    let labels: Vec<String> = stored
        .variants
        .iter()
        .map(|v| variant_name(&v.label))
        .collect();
    anyhow::bail!(
        "--reference: campaign {} has no variant {reference:?} (variants: {})",
        stored.name,
        labels.join(", ")
    );
}

/// The report's notes on what is not compared: variants without a finished
/// job, and rates without relaxation times.
fn add_notes(report: &mut CompareReport, empty: &[(String, String)], inputs: &[VariantData]) {
    for (label, why) in empty {
        report.notes.push(format!(
            "variant {}: {why}: not compared",
            variant_name(label)
        ));
    }
    let without_times: Vec<String> = inputs
        .iter()
        .flat_map(|v| {
            v.data
                .rates
                .iter()
                .filter(|r| !r.jobs.is_empty())
                .filter(|r| !v.fits.has_stages(&r.name))
                .map(|r| format!("{} {}", variant_name(&v.label), r.name))
                .collect::<Vec<_>>()
        })
        .collect();
    if !without_times.is_empty() {
        report.notes.push(format!(
            "p₁, τ₁, p₂, τ₂ not compared where a relaxation has no two-exponential fit with both amplitudes above twice their error: {}",
            without_times.join(", ")
        ));
    }
}

/// The report as tables: one per rate, then the costs.
pub fn render(r: &CompareReport) -> String {
    let mut o = String::new();
    render_header(&mut o, r);
    let width = r
        .costs
        .iter()
        .map(|c| c.variant.chars().count())
        .chain(r.comparisons.iter().map(|c| c.variant.chars().count()))
        .max()
        .unwrap_or(7)
        .max(7);
    let mut rates: Vec<&str> = Vec::new();
    for c in &r.comparisons {
        if !rates.contains(&c.rate.as_str()) {
            rates.push(&c.rate);
        }
    }
    for rate in rates {
        if rate == analysis::compare::ALL_RATES {
            let _ = writeln!(
                o,
                "\nover all rates (the rate law, eq. 9, and the asymptote)"
            );
        } else {
            let _ = writeln!(o, "\nrate {rate}");
        }
        let _ = writeln!(
            o,
            "{:<width$} {:<10} {:>20} {:>20} {:>1} {:>22} {:>8} {:>24} {:>14} {:<10} {:>6}",
            "variant",
            "observable",
            "reference",
            "variant",
            "",
            "difference",
            "rel.",
            "90% CI",
            "δ",
            "verdict",
            "r"
        );
        for c in r.comparisons.iter().filter(|c| c.rate == rate) {
            render_comparison(&mut o, c, width);
        }
    }
    render_costs(&mut o, r, width);
    o
}

/// What is compared with what, and how the verdicts are reached; the notes.
fn render_header(o: &mut String, r: &CompareReport) {
    let _ = writeln!(
        o,
        "campaign {}: variants against the reference {} ({})",
        r.campaign,
        variant_name(&r.reference),
        r.reference_source
    );
    let _ = writeln!(
        o,
        "difference = variant − reference ± its standard error: paired over common seeds where both variants \
         start from the same initial structures (test P), else Welch (W); bootstrap over seeds for the fits' parameters (B). \
         equivalent: the 90% CI lies inside ±δ; different: p < 0.05 after Holm–Bonferroni over {} comparisons; \
         otherwise undecided, with the seeds per side that would decide it; r: correlation of the per-seed values",
        r.tests
    );
    for n in &r.notes {
        let _ = writeln!(o, "note: {n}");
    }
}

/// One row of a rate's table: an observable of a variant against the reference.
fn render_comparison(o: &mut String, c: &Comparison, width: usize) {
    let e = c.difference_se;
    let unit = c.observable.unit();
    let verdict = match (c.verdict, c.seeds_needed) {
        (Verdict::Undecided, Some(n)) => format!("undecided ({n} seeds)"),
        (Verdict::Undecided, None) if c.observable.per_job() && c.value.n >= 2 => {
            "undecided (> 1e5 seeds)".into()
        }
        (v, _) => v.name().to_string(),
    };
    let _ = writeln!(
        o,
        "{:<width$} {:<10} {:>20} {:>20} {:>1} {:>22} {:>8} {:>24} {:>14} {:<10} {:>6}",
        c.variant,
        c.observable.name(),
        format!(
            "{} ({})",
            pm(c.reference.mean, c.reference.sem, f64::NAN, Plain),
            c.reference.n
        ),
        format!(
            "{} ({})",
            pm(c.value.mean, c.value.sem, f64::NAN, Plain),
            c.value.n
        ),
        match c.test.as_str() {
            "paired" => "P",
            "welch" => "W",
            _ => "B",
        },
        format!("{} {unit}", pm(c.difference, e, f64::NAN, Plain)),
        if c.tolerance_rule.ends_with("points") {
            // An absolute tolerance: a percentage of a percentage
            // says nothing.
            "-".to_string()
        } else {
            format!(
                "{}%",
                number(
                    100.0 * c.relative_difference,
                    100.0 * e / c.reference.mean.abs(),
                    Plain,
                )
            )
        },
        format!(
            "[{}, {}]",
            number(c.ci90[0], e, Plain),
            number(c.ci90[1], e, Plain)
        ),
        format!(
            "±{} ({})",
            number(c.tolerance, c.tolerance, Plain),
            c.tolerance_rule
        ),
        verdict,
        c.paired_r.map_or("-".into(), |x| format!("{x:.2}"))
    );
}

/// The costs' table: CPU and wall time per job, speed-up against the reference.
fn render_costs(o: &mut String, r: &CompareReport, width: usize) {
    let _ = writeln!(
        o,
        "\ncost (CPU time of the worker thread per job; speed-up against the reference)"
    );
    let _ = writeln!(
        o,
        "{:<width$} {:<8} {:>5} {:>18} {:>14} {:>16} {:>9}",
        "variant", "rate", "jobs", "CPU s/job", "wall s/job", "ns/particle-step", "speed-up"
    );
    for c in &r.costs {
        let _ = writeln!(
            o,
            "{:<width$} {:<8} {:>5} {:>18} {:>14.1} {:>16.2} {:>8.2}×",
            c.variant,
            c.rate,
            c.jobs,
            pm(c.cpu_seconds_per_job, c.cpu_seconds_sem, f64::NAN, Plain),
            c.wall_seconds_per_job,
            c.ns_per_particle_step,
            c.speedup
        );
    }
}
