//! Figure 5: the ensemble relaxation p(t) of every rate (log time axis) with
//! its fitted law p₀ + p₁ e^(−t/τ₁) + p₂ e^(−t/τ₂).

use super::render::{Axis, Figure, Layer, Panel, Stroke};
use super::{grid, Context};
use crate::analysis::relaxation::{RelaxationFit, RelaxationModel};

/// "two exp., τ₁ = 0.005 ns, τ₂ = 0.017 ns".
pub(crate) fn describe(f: &RelaxationFit) -> String {
    let t = |v: f64| super::render::sci(v, 2);
    match f.model {
        RelaxationModel::TwoExponentials => {
            format!(
                "two exp., τ₁ = {} ns, τ₂ = {} ns, p₀ = {:.0} MPa",
                t(f.tau1_ns),
                t(f.tau2_ns),
                f.p0
            )
        }
        RelaxationModel::OneExponential => {
            format!("one exp., τ₁ = {} ns, p₀ = {:.0} MPa", t(f.tau1_ns), f.p0)
        }
        RelaxationModel::Constant => format!("constant p₀ = {:.0} MPa", f.p0),
    }
}

pub(crate) fn figure(ctx: &Context) -> Figure {
    let r = ctx.report;
    let mut missing = Vec::new();
    let mut curves: Vec<_> = r
        .relaxation
        .iter()
        .filter(|c| c.x.iter().any(|&t| t > 0.0))
        .collect();
    curves.sort_by(|a, b| {
        ctx.strain_rate(&b.rate)
            .total_cmp(&ctx.strain_rate(&a.rate))
    });
    let mut panel = Panel::new(
        Axis::log("time since the end of compression t (ns)"),
        Axis::linear("pressure p (MPa)"),
    );
    panel.headroom = 0.12;
    panel.footroom = 0.05;
    if curves.is_empty() {
        panel.message = Some("no relaxation curve in the report".into());
    }
    for c in &curves {
        let color = ctx.color(&c.rate);
        let pts: Vec<(f64, f64)> =
            c.x.iter()
                .zip(&c.mean)
                .filter(|(t, m)| **t > 0.0 && m.is_finite())
                .map(|(&t, &m)| (t, m))
                .collect();
        let (t_lo, t_hi) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
        panel.push(Layer::hollow(pts, color, 3, None));
        match r.relaxation_fits.iter().find(|f| f.rate == c.rate) {
            Some(f) if t_lo.is_finite() && t_hi > t_lo => {
                let line = grid(t_lo, t_hi, 160, true)
                    .into_iter()
                    .map(|t| (t, f.fit.eval(t)))
                    .collect();
                panel.push(Layer::line(line, Stroke::solid(color, 2), None));
                panel.push(Layer::Key {
                    label: format!("{}: {}", ctx.rate_label(&c.rate), describe(&f.fit)),
                    stroke: Some(Stroke::solid(color, 2)),
                    marker: Some((color, 3, false)),
                });
            }
            _ => {
                panel.push(Layer::Key {
                    label: format!("{}: no fit", ctx.rate_label(&c.rate)),
                    stroke: None,
                    marker: Some((color, 3, false)),
                });
                let why = ctx.notes_about(&[&format!("{}: relaxation", c.rate)]);
                missing.push(if why.is_empty() {
                    format!("{}: relaxation law not fitted", c.rate)
                } else {
                    why.join("; ")
                });
            }
        }
    }
    let mut fig = Figure::new(
        format!(
            "Stress relaxation after compression (circles: ensemble means; lines: fits) — campaign {}",
            r.campaign
        ),
        vec![panel],
    );
    fig.missing = missing;
    fig
}
