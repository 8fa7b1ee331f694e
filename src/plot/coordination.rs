//! Figure 6: the coordination number k_av(ρ) of every rate with the fit
//! k_av = a + bρ² over its window (the input of the asymptote).

use plotters::style::{Color, RGBColor, BLACK};

use super::render::{Axis, Figure, Layer, Panel, Stroke};
use super::{grid, Context};
use crate::uncertainty::{pm, Medium::Typeset};

pub(crate) fn figure(ctx: &Context) -> Figure {
    let r = ctx.report;
    let mut missing = Vec::new();
    let rho0 = r.initial_density;
    let mut panel = Panel::new(
        Axis::linear("density ρ").with_range(rho0, r.target_density + 0.005),
        Axis::linear("coordination number k_av"),
    );
    panel.headroom = 0.1;
    let curves = ctx.densification();
    let mut any = false;
    for c in &curves {
        let pts: Vec<(f64, f64)> =
            c.x.iter()
                .zip(&c.coordination)
                .filter(|(_, k)| k.is_finite())
                .map(|(&x, &k)| (x, k))
                .collect();
        any |= !pts.is_empty();
        let color = ctx.color(&c.rate);
        panel.push(Layer::points(pts, color, 3, Some(ctx.rate_label(&c.rate))));
    }
    if !any {
        panel.message = Some("no coordination data in the report".into());
    }
    let title = match &r.asymptote {
        Some(a) => {
            let [ab, bb] = r.asymptote_bootstrap_err;
            panel.push(Layer::Span {
                x0: a.window[0],
                x1: a.window[1],
                color: RGBColor(120, 120, 120).mix(0.12),
                text: Some("fit window".into()),
                label: None,
            });
            let inside = grid(a.window[0], a.window[1], 100, false);
            panel.push(Layer::line(
                inside.iter().map(|&x| (x, a.coordination(x))).collect(),
                Stroke::solid(BLACK, 3),
                Some(format!(
                    "fit k_av = a + bρ²: a = {}, b = {}",
                    pm(a.a, a.a_err, ab, Typeset),
                    pm(a.b, a.b_err, bb, Typeset)
                )),
            ));
            let outside = grid(rho0, a.window[0], 60, false);
            panel.push(Layer::guide(
                outside.iter().map(|&x| (x, a.coordination(x))).collect(),
                Stroke::dashed(RGBColor(80, 80, 80), 2),
                Some("fit, extrapolated outside its window".into()),
            ));
            format!(
                "Coordination number against density, fit over [{:.3}, {:.3}] — campaign {}",
                a.window[0], a.window[1], r.campaign
            )
        }
        None => {
            missing.push(ctx.missing("coordination fit not done", "asymptote"));
            format!(
                "Coordination number against density — campaign {}",
                r.campaign
            )
        }
    };
    let mut fig = Figure::new(title, vec![panel]);
    fig.missing = missing;
    fig
}
