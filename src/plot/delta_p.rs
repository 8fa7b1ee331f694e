//! Figure 3: Δp(ρ) = p(ρ, v) − p(ρ, v_ref) of each rate over the fit window,
//! with the fits c_v (ρ − ρ₀)^β and the quasi-static line c₀ (ρ − ρ₀)^β.

use plotters::style::{Color, RGBColor, BLACK};

use super::render::{Axis, Figure, Layer, Panel, Stroke};
use super::{grid, pm, with_bootstrap, Context};

pub(crate) fn figure(ctx: &Context) -> Figure {
    let r = ctx.report;
    let rho0 = r.initial_density;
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
    let title = match (reference, law) {
        (Some(rc), Some(l)) => format!(
            "Δp(ρ) = p(ρ, v) − p(ρ, {}) = c_v(ρ−ρ₀)^β over [{:.3}, {:.3}], β = {} — campaign {}",
            rc.rate,
            window[0],
            window[1],
            with_bootstrap(l.stage1.beta, l.stage1.beta_err, l.beta_bootstrap_err),
            r.campaign
        ),
        (Some(rc), None) => format!(
            "Δp(ρ) = p(ρ, v) − p(ρ, {}) — campaign {}",
            rc.rate, r.campaign
        ),
        _ => format!("Δp(ρ) = p(ρ, v) − p(ρ, v_ref) — campaign {}", r.campaign),
    };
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
                let color = ctx.color(&c.rate);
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
                            with_bootstrap(coef.c_mpa, coef.c_err, coef.c_bootstrap_err)
                        );
                    }
                }
                panel.push(Layer::Key {
                    label: key,
                    stroke,
                    marker: Some((color, 3, true)),
                });
            }
            match law {
                Some(l) => {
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
                            pm(l.c0_mpa, l.c0_err)
                        )),
                    ));
                }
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
