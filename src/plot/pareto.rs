//! The cost/error figure of `sweep compare`: per rate, each variant's CPU
//! seconds per job (log axis) against its error on one observable relative to
//! the reference, |d|/|reference| in percent (log axis, as errors span
//! decades) with ±1 SE bars (a bar that reaches zero is drawn to the foot of
//! the axis), the Pareto front of (cost, |error|) ringed and joined by a
//! dashed line, the tolerance δ as a horizontal line, and the reference (zero
//! error by definition) as a larger marker at the foot of the axis. The
//! legend, an entry per variant, goes under the panels, so that the error
//! axis spans the data (inside, a long one raised the top of the log axis
//! by decades).

use plotters::style::{Color, RGBColor, BLACK};

use super::render::{Axis, Figure, Layer, LegendPlace, Panel, Stroke};
use crate::analysis::compare::{pareto_front, CompareReport};
use crate::analysis::observables::Observable;

/// A variant's point at one rate: its name, CPU seconds per job, |error| %
/// and its standard error % (the reference at zero error).
struct VariantPoint {
    variant: String,
    cost: f64,
    error: f64,
    se: f64,
}

/// The figure: one panel per rate, in the order of the report's costs.
pub(crate) fn figure(report: &CompareReport, observable: Observable) -> Figure {
    let rates = distinct(report.costs.iter().map(|c| c.rate.as_str()));
    let variants = distinct(report.costs.iter().map(|c| c.variant.as_str()));
    let color = |v: &str| {
        let k = variants.iter().position(|x| *x == v).unwrap_or(0);
        super::PALETTE[k % super::PALETTE.len()]
    };
    let mut panels: Vec<Panel> = rates
        .iter()
        .map(|rate| rate_panel(report, observable, rate, &color))
        .collect();
    let mut missing = Vec::new();
    if panels.is_empty() {
        missing.push("no variant has finished jobs".into());
        panels.push(Panel::new(
            Axis::log("CPU seconds per job"),
            Axis::linear("|error| %"),
        ));
    }
    let mut fig = Figure::new(
        format!(
            "Cost against error of {} ({}) — campaign {}, reference {}",
            observable.name(),
            observable.describe(),
            report.campaign,
            report.reference
        ),
        panels,
    );
    fig.missing = missing;
    fig.legend = LegendPlace::Below;
    fig
}

/// The distinct names, in the order they first appear.
fn distinct<'a>(names: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for name in names {
        if !out.contains(&name) {
            out.push(name);
        }
    }
    out
}

/// Each variant's point at `rate` (those with a comparison on `observable`,
/// and the reference), and the tolerance δ in percent (NaN without any
/// comparison).
fn rate_points(
    report: &CompareReport,
    observable: Observable,
    rate: &str,
) -> (Vec<VariantPoint>, f64) {
    let mut points = Vec::new();
    let mut tolerance = f64::NAN;
    for cost in report.costs.iter().filter(|c| c.rate == rate) {
        if cost.variant == report.reference {
            points.push(VariantPoint {
                variant: cost.variant.clone(),
                cost: cost.cpu_seconds_per_job,
                error: 0.0,
                se: 0.0,
            });
            continue;
        }
        let Some(c) = report
            .comparisons
            .iter()
            .find(|c| c.rate == rate && c.variant == cost.variant && c.observable == observable)
        else {
            continue;
        };
        let scale = 100.0 / c.reference.mean.abs();
        tolerance = c.tolerance * scale;
        points.push(VariantPoint {
            variant: cost.variant.clone(),
            cost: cost.cpu_seconds_per_job,
            error: c.difference.abs() * scale,
            se: c.difference_se * scale,
        });
    }
    (points, tolerance)
}

/// The panel of one rate: every variant's point (with its error bar), the
/// Pareto front, the tolerance; a message where fewer than two variants
/// have a point.
fn rate_panel(
    report: &CompareReport,
    observable: Observable,
    rate: &str,
    color: &dyn Fn(&str) -> RGBColor,
) -> Panel {
    let mut panel = Panel::new(
        Axis::log("CPU seconds per job"),
        Axis::log(format!(
            "|error| of {} against the reference, %",
            observable.name()
        )),
    );
    panel.caption = Some(format!("rate {rate}"));
    let (points, tolerance) = rate_points(report, observable, rate);
    if points.len() < 2 {
        panel.message = Some(format!(
            "no comparison of {} at this rate",
            observable.name()
        ));
        return panel;
    }
    // The foot of the error axis: a decade below the smallest error.
    let floor = points
        .iter()
        .map(|p| p.error)
        .filter(|y| *y > 0.0 && y.is_finite())
        .fold(f64::INFINITY, f64::min)
        / 10.0;
    for p in &points {
        variant_layers(&mut panel, p, color(&p.variant), &report.reference, floor);
    }
    front_layers(&mut panel, &points, floor);
    if tolerance.is_finite() {
        panel.push(Layer::HLine {
            y: tolerance,
            stroke: Stroke::dashed(RGBColor(120, 120, 120), 1),
        });
        panel.push(Layer::Key {
            label: format!("tolerance δ = {tolerance:.2}%"),
            stroke: Some(Stroke::dashed(RGBColor(120, 120, 120), 1)),
            marker: None,
        });
    }
    panel
}

/// A variant's marker (and error bar), raised to the axis's foot `floor`;
/// the reference as a larger marker at the foot.
fn variant_layers(panel: &mut Panel, p: &VariantPoint, c: RGBColor, reference: &str, floor: f64) {
    let (label, x, y, e) = (&p.variant, p.cost, p.error, p.se);
    if label == reference {
        panel.push(Layer::points(
            vec![(x, floor)],
            c,
            7,
            Some(format!(
                "{label} (reference: zero error, drawn at the foot)"
            )),
        ));
        return;
    }
    if e.is_finite() && e > 0.0 {
        panel.push(Layer::ErrorBars {
            bars: vec![(x, y, (y - e).max(floor), y + e)],
            color: c.to_rgba(),
        });
    }
    panel.push(Layer::points(
        vec![(x, y.max(floor))],
        c,
        5,
        Some(label.clone()),
    ));
}

/// The Pareto front of (cost, |error|): its points ringed and joined by a
/// dashed line, in order of cost.
fn front_layers(panel: &mut Panel, points: &[VariantPoint], floor: f64) {
    let xy: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (p.cost, p.error.max(floor)))
        .collect();
    let mut front: Vec<(f64, f64)> = pareto_front(&xy).into_iter().map(|k| xy[k]).collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    // The reference is on the front at zero error: draw the front from
    // the foot of the axis at its cost.
    for p in front.iter_mut() {
        p.1 = p.1.max(floor);
    }
    panel.push(Layer::hollow(
        front.clone(),
        BLACK,
        9,
        Some("Pareto front (no variant is both cheaper and closer)".into()),
    ));
    panel.push(Layer::guide(
        front,
        Stroke::dashed(RGBColor(60, 60, 60), 2),
        None,
    ));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::compare::{Comparison, Stat, VariantCost, Verdict};
    use crate::plot::render::drawn_y_ranges;

    /// A comparison of `variant` on p_0.95 at v1: |error| `error_pct` % of a
    /// 10 MPa reference, ± `se_pct` %.
    fn comparison(variant: &str, error_pct: f64, se_pct: f64) -> Comparison {
        let stat = |mean: f64| Stat {
            n: 12,
            mean,
            sd: 1.0,
            sem: 0.3,
        };
        Comparison {
            variant: variant.into(),
            rate: "v1".into(),
            observable: Observable::P095,
            reference: stat(10.0),
            value: stat(10.0 + error_pct / 10.0),
            difference: error_pct / 10.0,
            difference_se: se_pct / 10.0,
            dof: 22.0,
            z: 1.0,
            relative_difference: error_pct / 100.0,
            ci90: [0.0, 0.0],
            tolerance: 0.5,
            tolerance_rule: "5%".into(),
            p_value: 0.5,
            p_holm: 0.5,
            verdict: Verdict::Undecided,
            test: "paired".into(),
            seeds_needed: None,
            paired_r: None,
            paired_sd: f64::NAN,
        }
    }

    fn cost(variant: &str, seconds: f64) -> VariantCost {
        VariantCost {
            variant: variant.into(),
            rate: "v1".into(),
            jobs: 12,
            cpu_seconds_per_job: seconds,
            cpu_seconds_sem: 0.1 * seconds,
            wall_seconds_per_job: seconds,
            particle_steps_per_job: 1e8,
            ns_per_particle_step: 80.0,
            speedup: 1.0,
        }
    }

    /// A reference and eight variants with long labels, cost and error
    /// spread into every corner of the panel (so that a legend inside covers
    /// some wherever it goes), errors from 0.5 % to 40 % ± 30 %.
    fn report() -> CompareReport {
        let reference = "dt_factor=0.005 skin_d=0.05";
        let points = [
            (10.0, 40.0),
            (120.0, 35.0),
            (10.5, 0.5),
            (60.0, 5.0),
            (30.0, 12.0),
            (20.0, 2.0),
            (80.0, 1.0),
            (15.0, 20.0),
        ];
        let mut costs = vec![cost(reference, 130.0)];
        let mut comparisons = Vec::new();
        for (k, (seconds, error)) in points.into_iter().enumerate() {
            let label = format!("dt_factor=0.0{k} skin_d=0.05 bonds=true (variant {k})");
            costs.push(cost(&label, seconds));
            comparisons.push(comparison(&label, error, 0.3 * error));
        }
        CompareReport {
            campaign: "trade-numerics".into(),
            reference: reference.into(),
            reference_source: "spec".into(),
            comparisons,
            costs,
            tests: 8,
            notes: Vec::new(),
        }
    }

    #[test]
    fn the_error_axis_spans_the_data_not_the_legend() {
        let fig = figure(&report(), Observable::P095);
        assert_eq!(fig.legend, LegendPlace::Below);
        // The data: errors 0.5 % to 40 % with bars of 30 %, the reference a
        // decade below the smallest (0.05 %).
        let (lo, hi) = drawn_y_ranges(&fig, (1200, 800))[0];
        let top: f64 = 40.0 * 1.3;
        assert!(lo <= 0.05 && lo > 0.05 / 2.0, "foot {lo}");
        // Within the default headroom (8 % of the span, in decades) of the top.
        let span = (top / 0.05).log10();
        assert!(
            hi >= top && hi <= top * 10f64.powf(0.1 * span),
            "top {hi} for data up to {top}"
        );
        // The same panel with its legend inside: the top goes up by decades,
        // as it did (docs/figures/trade-numerics-pareto.png reached 10⁶ %).
        let mut inside = fig.clone();
        inside.legend = LegendPlace::Corner;
        let (_, raised) = drawn_y_ranges(&inside, (1200, 800))[0];
        assert!(
            raised > 10.0 * hi,
            "inside, the top is {raised}, below {hi}"
        );
    }
}
