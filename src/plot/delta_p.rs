//! Figure 3: Δp(ρ) = p(ρ, v) − p(ρ, v_ref) of each rate over the fit window,
//! with the fits c_v (ρ − ρ₀)^β and the quasi-static line c₀ (ρ − ρ₀)^β.

use plotters::style::{Color, RGBColor, BLACK};

use super::render::{Axis, Figure, Layer, Panel, Stroke};
use super::{grid, Context};
use crate::analysis::ensemble::EnsembleCurve;
use crate::analysis::RateLaw;
use crate::uncertainty::{pm, Medium::Typeset};

/// Figure 3: Δp of every rate against the reference, with the fits.
pub(crate) fn figure(ctx: &Context) -> Figure {
    let r = ctx.report;
    let window = ctx.window();
    let mut notes = Vec::new();
    let mut missing = Vec::new();
    let reference = ctx.reference();
    let law = r.rate_law.as_ref();
    let mut panel = Panel::new(
        Axis::linear("density ρ").with_range(window[0] - 0.01, window[1] + 0.01),
        Axis::linear("Δp = p(ρ, v) − p(ρ, v_ref) (MPa)").with_zero(),
    );
    panel.headroom = 0.15;
    panel.push(Layer::HLine {
        y: 0.0,
        stroke: Stroke::solid(RGBColor(120, 120, 120), 1),
    });
    let title = title(ctx, reference, law, window);
    let dense = grid(window[0], window[1], 120, false);
    match reference {
        None => {
            panel.message = Some("no densification curve in the report: nothing to compare".into())
        }
        Some(rc) => {
            let others: Vec<_> = ctx
                .densification()
                .into_iter()
                .filter(|c| c.rate != rc.rate)
                .collect();
            if others.is_empty() {
                panel.message = Some(format!(
                    "only one rate ({}) has data: no Δp to draw",
                    rc.rate
                ));
            }
            for c in others {
                rate_difference(&mut panel, ctx, c, rc, law, &dense);
            }
            match law {
                Some(l) => quasi_static_line(&mut panel, l, r.initial_density, &dense),
                None => {
                    missing.push(ctx.missing("rate law not fitted", "rate law"));
                }
            }
        }
    }
    if law.is_some() {
        notes.extend(ctx.notes_about(&["reference"]));
    }
    let mut fig = Figure::new(title, vec![panel]);
    fig.missing = missing;
    fig.notes = notes;
    fig
}

/// The title: the difference, and the fitted law with β where there is one.
fn title(
    ctx: &Context,
    reference: Option<&EnsembleCurve>,
    law: Option<&RateLaw>,
    window: [f64; 2],
) -> String {
    let campaign = &ctx.report.campaign;
    match (reference, law) {
        (Some(rc), Some(l)) => {
            format!(
            "Δp(ρ) = p(ρ, v) − p(ρ, {}) = c_v(ρ−ρ₀)^β over [{:.3}, {:.3}], β = {} — campaign {}",
            rc.rate,
            window[0],
            window[1],
            pm(l.stage1.beta, l.stage1.beta_err, l.beta_bootstrap_err, Typeset),
            campaign
        )
        }
        (Some(rc), None) => format!(
            "Δp(ρ) = p(ρ, v) − p(ρ, {}) — campaign {}",
            rc.rate, campaign
        ),
        _ => format!("Δp(ρ) = p(ρ, v) − p(ρ, v_ref) — campaign {}", campaign),
    }
}

/// Δp as points (ρ, Δp) and error bars (ρ, Δp, low, high).
type Differences = (Vec<(f64, f64)>, Vec<(f64, f64, f64, f64)>);

/// Δp of curve `c` against the reference `rc` at `c`'s densities in the
/// window: the points, and their error bars (both curves' s.e.m. in
/// quadrature) where finite.
fn differences(c: &EnsembleCurve, rc: &EnsembleCurve, window: [f64; 2]) -> Differences {
    let mut pts = Vec::new();
    let mut bars = Vec::new();
    for i in 0..c.x.len() {
        let rho = c.x[i];
        if rho < window[0] - 1e-12 || rho > window[1] + 1e-12 {
            continue;
        }
        let (Some(pr), er) = (rc.mean_at(rho), rc.sem_at(rho)) else {
            continue;
        };
        let dp = c.mean[i] - pr;
        pts.push((rho, dp));
        let e = (c.sem[i].powi(2) + er.unwrap_or(f64::NAN).powi(2)).sqrt();
        if e.is_finite() && e > 0.0 {
            bars.push((rho, dp, dp - e, dp + e));
        }
    }
    (pts, bars)
}

/// One rate's Δp (points, every few with an error bar), its fit
/// c_v(ρ−ρ₀)^β over the `dense` densities where the rate law has it, and
/// its legend entry.
fn rate_difference(
    panel: &mut Panel,
    ctx: &Context,
    c: &EnsembleCurve,
    rc: &EnsembleCurve,
    law: Option<&RateLaw>,
    dense: &[f64],
) {
    let color = ctx.color(&c.rate);
    let (pts, bars) = differences(c, rc, ctx.window());
    // Error bars on every point would hide the curve on a fine grid.
    let every = (bars.len() / 25).max(1);
    panel.push(Layer::ErrorBars {
        bars: bars.into_iter().step_by(every).collect(),
        color: color.mix(0.45),
    });
    panel.push(Layer::points(pts, color, 3, None));
    let mut key = format!("{} data", ctx.rate_label(&c.rate));
    let mut stroke = None;
    if let Some(l) = law {
        if let Some(coef) = l.coefficients.iter().find(|k| k.rate == c.rate) {
            let beta = l.stage1.beta;
            let rho0 = ctx.report.initial_density;
            let line = dense
                .iter()
                .map(|&x| (x, coef.c_mpa * (x - rho0).powf(beta)))
                .collect();
            let s = Stroke::solid(color, 3);
            panel.push(Layer::line(line, s, None));
            stroke = Some(s);
            key = format!(
                "{}, fit c_v = {} MPa",
                ctx.rate_label(&c.rate),
                pm(coef.c_mpa, coef.c_err, coef.c_bootstrap_err, Typeset)
            );
        }
    }
    panel.push(Layer::Key {
        label: key,
        stroke,
        marker: Some((color, 3, true)),
    });
}

/// The quasi-static difference c₀(ρ−ρ₀)^β, dashed.
fn quasi_static_line(panel: &mut Panel, l: &RateLaw, rho0: f64, dense: &[f64]) {
    let beta = l.stage1.beta;
    let line = dense
        .iter()
        .map(|&x| (x, l.c0_mpa * (x - rho0).powf(beta)))
        .collect();
    panel.push(Layer::line(
        line,
        Stroke::dashed(BLACK, 3),
        Some(format!(
            "quasi-static p_stat − p_ref = c₀(ρ−ρ₀)^β, c₀ = {} MPa",
            pm(l.c0_mpa, l.c0_err, f64::NAN, Typeset)
        )),
    ));
}
