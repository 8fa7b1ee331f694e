//! The cost/error figure of `sweep compare`: per rate, each variant's CPU
//! seconds per job (log axis) against its error on one observable relative to
//! the reference, |d|/|reference| in percent (log axis, as errors span
//! decades) with ±1 SE bars (a bar that reaches zero is drawn to the foot of
//! the axis), the Pareto front of (cost, |error|) ringed and joined by a
//! dashed line, the tolerance δ as a horizontal line, and the reference (zero
//! error by definition) as a larger marker at the foot of the axis.

use plotters::style::{Color, RGBColor, BLACK};

use super::render::{Axis, Figure, Layer, Panel, Stroke};
use crate::analysis::compare::{pareto_front, CompareReport};
use crate::analysis::observables::Observable;

pub(crate) fn figure(report: &CompareReport, observable: Observable) -> Figure {
    let mut rates: Vec<&str> = Vec::new();
    for c in &report.costs {
        if !rates.contains(&c.rate.as_str()) {
            rates.push(&c.rate);
        }
    }
    let mut variants: Vec<&str> = Vec::new();
    for c in &report.costs {
        if !variants.contains(&c.variant.as_str()) {
            variants.push(&c.variant);
        }
    }
    let color = |v: &str| {
        let k = variants.iter().position(|x| *x == v).unwrap_or(0);
        super::PALETTE[k % super::PALETTE.len()]
    };
    let mut panels = Vec::new();
    let mut missing = Vec::new();
    for rate in &rates {
        let mut panel = Panel::new(
            Axis::log("CPU seconds per job"),
            Axis::log(format!(
                "|error| of {} against the reference, %",
                observable.name()
            )),
        );
        panel.caption = Some(format!("rate {rate}"));
        // (cost, |error| %, SE %) per variant; the reference at zero error.
        let mut points: Vec<(String, f64, f64, f64)> = Vec::new();
        let mut tolerance = f64::NAN;
        for cost in report.costs.iter().filter(|c| c.rate == *rate) {
            if cost.variant == report.reference {
                points.push((cost.variant.clone(), cost.cpu_seconds_per_job, 0.0, 0.0));
                continue;
            }
            let Some(c) = report.comparisons.iter().find(|c| {
                c.rate == *rate && c.variant == cost.variant && c.observable == observable
            }) else {
                continue;
            };
            let scale = 100.0 / c.reference.mean.abs();
            tolerance = c.tolerance * scale;
            points.push((
                cost.variant.clone(),
                cost.cpu_seconds_per_job,
                c.difference.abs() * scale,
                c.difference_se * scale,
            ));
        }
        if points.len() < 2 {
            panel.message = Some(format!(
                "no comparison of {} at this rate",
                observable.name()
            ));
            panels.push(panel);
            continue;
        }
        // The foot of the error axis: a decade below the smallest error.
        let floor = points
            .iter()
            .map(|p| p.2)
            .filter(|y| *y > 0.0 && y.is_finite())
            .fold(f64::INFINITY, f64::min)
            / 10.0;
        for (label, x, y, e) in &points {
            let c = color(label);
            if *label == report.reference {
                panel.push(Layer::points(
                    vec![(*x, floor)],
                    c,
                    7,
                    Some(format!(
                        "{label} (reference: zero error, drawn at the foot)"
                    )),
                ));
                continue;
            }
            if e.is_finite() && *e > 0.0 {
                panel.push(Layer::ErrorBars {
                    bars: vec![(*x, *y, (y - e).max(floor), y + e)],
                    color: c.to_rgba(),
                });
            }
            panel.push(Layer::points(
                vec![(*x, y.max(floor))],
                c,
                5,
                Some(label.clone()),
            ));
        }
        let xy: Vec<(f64, f64)> = points.iter().map(|p| (p.1, p.2.max(floor))).collect();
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
        panels.push(panel);
    }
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
    fig
}
