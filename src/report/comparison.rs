//! Section 4: every variant against the reference (the tables of `sweep
//! compare`) and the Pareto figure of cost against error.

use super::format::num;
use super::html::{Cell, Html};
use super::{Applies, ComparisonPart, Page, SECTIONS};
use crate::analysis::compare::Verdict;
use crate::analysis::data::variant_name;
use crate::uncertainty::{pm, Medium::Typeset};

/// How to read the tables, as `sweep compare` states it.
const READING: &str = "difference = variant − reference ± its standard error: paired over common seeds where \
    both variants start from the same initial structures (test paired), else Welch's unpaired test (welch); \
    the fits' bootstrap over seeds for the ensemble observables (bootstrap): eq. 4's p₀, p₁, τ₁, p₂, τ₂ per \
    rate, and over all rates (rate \"all\") eq. 9's β, α, k_v and the asymptote's a, b. equivalent: the 90 % confidence interval lies inside ±δ \
    (two one-sided tests); different: p < 0.05 after Holm–Bonferroni over every comparison of the report; \
    otherwise undecided, with the seeds per side that would decide it.";

pub fn section(h: &mut Html, page: &Page) {
    let (id, title) = SECTIONS[3];
    h.section(id, title, |h| match &page.comparison {
        Applies::No(why) => h.not_applicable(why),
        Applies::Yes(c) => part(h, c),
    });
}

fn part(h: &mut Html, c: &ComparisonPart) {
    let r = &c.report;
    h.element("p", "class=\"source\"", &c.source.describe("Comparison"));
    h.paragraph(&format!(
        "Variants against the reference {} ({}); {} comparisons in the Holm–Bonferroni family. {READING}",
        variant_name(&r.reference),
        r.reference_source,
        r.tests
    ));
    let rows = r
        .comparisons
        .iter()
        .map(|x| {
            let verdict = match (x.verdict, x.seeds_needed) {
                (Verdict::Undecided, Some(n)) => format!("undecided ({n} seeds)"),
                (v, _) => v.name().to_string(),
            };
            let e = x.difference_se;
            vec![
                Cell::text(variant_name(&x.variant)),
                Cell::text(&x.rate),
                Cell::text(x.observable.name()),
                Cell::number(
                    format!(
                        "{} ({})",
                        pm(x.reference.mean, x.reference.sem, f64::NAN, Typeset),
                        x.reference.n
                    ),
                    x.reference.mean,
                ),
                Cell::number(
                    format!(
                        "{} ({})",
                        pm(x.value.mean, x.value.sem, f64::NAN, Typeset),
                        x.value.n
                    ),
                    x.value.mean,
                ),
                Cell::text(&x.test),
                Cell::number(
                    format!(
                        "{} {}",
                        pm(x.difference, e, f64::NAN, Typeset),
                        x.observable.unit()
                    ),
                    x.difference,
                ),
                Cell::text(format!("[{}, {}]", num(x.ci90[0]), num(x.ci90[1]))),
                Cell::text(format!("±{} ({})", num(x.tolerance), x.tolerance_rule)),
                Cell::text(verdict).with_class(x.verdict.name()),
            ]
        })
        .collect();
    h.table(
        "comparisons",
        "Differences and verdicts",
        &[
            "variant",
            "rate",
            "observable",
            "reference (n)",
            "variant (n)",
            "test",
            "difference",
            "90% CI",
            "δ",
            "verdict",
        ],
        rows,
    );
    costs(h, c);
    pareto(h, c);
}

fn costs(h: &mut Html, c: &ComparisonPart) {
    let costs = c
        .report
        .costs
        .iter()
        .map(|x| {
            vec![
                Cell::text(variant_name(&x.variant)),
                Cell::text(&x.rate),
                Cell::number(x.jobs.to_string(), x.jobs as f64),
                Cell::number(
                    pm(x.cpu_seconds_per_job, x.cpu_seconds_sem, f64::NAN, Typeset),
                    x.cpu_seconds_per_job,
                ),
                Cell::number(num(x.wall_seconds_per_job), x.wall_seconds_per_job),
                Cell::number(num(x.ns_per_particle_step), x.ns_per_particle_step),
                Cell::number(format!("{:.2}×", x.speedup), x.speedup),
            ]
        })
        .collect();
    h.table(
        "costs",
        "Cost (CPU time of the worker thread per job; speed-up against the reference)",
        &[
            "variant",
            "rate",
            "jobs",
            "CPU s/job",
            "wall s/job",
            "ns/particle-step",
            "speed-up",
        ],
        costs,
    );
}

fn pareto(h: &mut Html, c: &ComparisonPart) {
    match &c.pareto {
        Ok(svg) => h.svg_figure(
            "pareto",
            svg,
            &format!(
                "Cost against error on {}: per rate, CPU seconds per job against |difference| in % of the reference, \
                 ±1 SE, the Pareto front ringed and joined, δ marked.",
                c.observable
            ),
        ),
        Err(e) => h.not_applicable(&format!("The Pareto figure could not be drawn: {e}")),
    }
}
