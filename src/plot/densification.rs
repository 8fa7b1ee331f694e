//! Figure 2: densification curves p(ρ) with ±s.e.m. bands and the
//! high-density asymptote; a second panel zooms on the low pressures.

use plotters::style::{Color, BLACK};

use super::render::{Axis, Figure, Layer, Panel, Stroke};
use super::Context;
use crate::analysis::asymptote::{density_at, Asymptote};
use crate::analysis::ensemble::EnsembleCurve;

/// Fraction of the highest pressure shown by the zoom panel.
const ZOOM: f64 = 0.1;
/// The full-range panel ends here at the latest, however far the
/// asymptote needs to go to reach the simulated pressures.
const X_MAX: f64 = 1.0;

/// v1, v3, v5 where they have data; in place of those missing (or for
/// other names), the fastest, middle and slowest rates; fastest first.
pub(crate) fn selection<'a>(ctx: &Context<'a>) -> Vec<&'a EnsembleCurve> {
    let curves = ctx.densification();
    let mut chosen: Vec<&EnsembleCurve> = ["v1", "v3", "v5"]
        .iter()
        .filter_map(|n| curves.iter().copied().find(|c| c.rate == *n))
        .collect();
    let n = curves.len();
    for k in [0, n / 2, n.saturating_sub(1)] {
        if chosen.len() >= 3.min(n) {
            break;
        }
        if let Some(c) = curves.get(k) {
            if !chosen.iter().any(|x| x.rate == c.rate) {
                chosen.push(c);
            }
        }
    }
    chosen.sort_by(|a, b| {
        ctx.strain_rate(&b.rate)
            .total_cmp(&ctx.strain_rate(&a.rate))
    });
    chosen
}

fn band(c: &EnsembleCurve) -> Vec<(f64, f64, f64)> {
    (0..c.x.len())
        .filter(|&i| c.sem[i].is_finite() && c.count[i] > 1)
        .map(|i| (c.x[i], c.mean[i] - c.sem[i], c.mean[i] + c.sem[i]))
        .collect()
}

/// Figure 2: the full-range panel and the zoom on the low pressures.
pub(crate) fn figure(ctx: &Context) -> Figure {
    let r = ctx.report;
    let mut notes = Vec::new();
    let mut missing = Vec::new();
    let chosen = selection(ctx);
    let rho0 = r.initial_density;
    let mut x_hi = r.target_density + 0.005;

    let (mut layers, (p_min, p_max)) = curve_layers(ctx, &chosen, &mut missing);
    match &r.asymptote {
        Some(a) => {
            let reach = asymptote_layers(ctx, a, &chosen, p_max, &mut layers, &mut notes);
            x_hi = x_hi.max(reach);
        }
        None => {
            missing.push(ctx.missing("asymptote not computed", "asymptote"));
        }
    }
    for c in &chosen {
        notes.extend(
            ctx.notes_about(&[&format!("{}: ", c.rate)])
                .into_iter()
                .filter(|n| n.contains("partial")),
        );
    }

    let has_data = p_max.is_finite();
    let p_max = if has_data { p_max } else { 1.0 };
    let x_axis = || Axis::linear("density ρ").with_range(rho0, x_hi);
    let mut main = Panel::new(
        x_axis(),
        Axis::linear("pressure p (MPa)").with_range(p_min.min(0.0) - 0.02 * p_max, 1.12 * p_max),
    );
    main.caption = Some("full range".into());
    main.layers = layers.clone();
    let mut zoom = zoom_panel(&chosen, layers, (rho0, x_hi), p_max);
    if !has_data {
        main.message = Some("no densification curve in the report".into());
        zoom.message = Some("no data".into());
    }
    let mut fig = Figure::new(
        format!("Densification p(ρ) — campaign {}", r.campaign),
        vec![main, zoom],
    );
    fig.widths = vec![0.58, 0.42];
    fig.missing = missing;
    fig.notes = notes;
    fig
}

/// Each chosen rate's ±s.e.m. band and mean curve (a note in `missing` where
/// a rate has one run, so no band), and the pressures they span: (the
/// lowest, at most 0; the highest, −∞ without data).
fn curve_layers(
    ctx: &Context,
    chosen: &[&EnsembleCurve],
    missing: &mut Vec<String>,
) -> (Vec<Layer>, (f64, f64)) {
    let mut layers = Vec::new();
    let mut p_max = f64::NEG_INFINITY;
    let mut p_min: f64 = 0.0;
    for c in chosen {
        let color = ctx.color(&c.rate);
        let b = band(c);
        if b.is_empty() {
            missing.push(format!("{}: one run, so no error band", c.rate));
        }
        for &(_, lo, hi) in &b {
            p_max = p_max.max(hi);
            p_min = p_min.min(lo);
        }
        for &m in &c.mean {
            p_max = p_max.max(m);
            p_min = p_min.min(m);
        }
        layers.push(Layer::Band {
            rows: b,
            color: color.mix(0.25),
            label: None,
        });
        let runs = c.count.iter().copied().max().unwrap_or(0);
        layers.push(Layer::line(
            c.x.iter().copied().zip(c.mean.iter().copied()).collect(),
            Stroke::solid(color, 3),
            Some(format!(
                "{}, {runs} runs, ±1 s.e.m.",
                ctx.rate_label(&c.rate)
            )),
        ));
    }
    (layers, (p_min, p_max))
}

/// The zoom panel: the same layers without legend entries, from ρ₀ over the
/// densities where some curve is still below [`ZOOM`] × `p_max` (and a
/// little beyond, up to the full panel's end `x_hi` at most).
fn zoom_panel(
    chosen: &[&EnsembleCurve],
    layers: Vec<Layer>,
    (rho0, x_hi): (f64, f64),
    p_max: f64,
) -> Panel {
    let limit = ZOOM * p_max;
    let rho_z = chosen
        .iter()
        .filter_map(|c| {
            c.x.iter()
                .zip(&c.mean)
                .filter(|(_, &m)| m <= limit)
                .map(|(&x, _)| x)
                .fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| a.max(x))))
        })
        .fold(rho0 + 0.05, f64::max);
    let rho_z = (rho_z + 0.02).min(x_hi);
    let zoom_lo = chosen
        .iter()
        .flat_map(|c| {
            c.x.iter()
                .zip(&c.mean)
                .filter(|(&x, _)| x <= rho_z)
                .map(|(_, &m)| m)
        })
        .fold(0.0f64, f64::min);
    let mut zoom = Panel::new(
        Axis::linear("density ρ").with_range(rho0, rho_z),
        Axis::linear("pressure p (MPa)").with_range(zoom_lo - 0.05 * limit, limit),
    );
    zoom.caption = Some(format!(
        "zoom: p < {:.0} % of the maximum ({:.0} MPa)",
        ZOOM * 100.0,
        limit
    ));
    zoom.layers = layers
        .into_iter()
        .map(|mut l| {
            if let Layer::Line { label, .. } | Layer::Band { label, .. } = &mut l {
                *label = None;
            }
            l
        })
        .collect();
    zoom
}

/// The asymptote, each chosen rate's density error at its highest pressure
/// (a horizontal gap to the asymptote, listed in the notes) and the notes on
/// where its branch starts or why it stays below the data. The asymptote
/// runs on past the target density until it reaches the highest simulated
/// pressure, so that the gap can be seen: returns the density the panel must
/// reach for that (at most `X_MAX`).
fn asymptote_layers(
    ctx: &Context,
    a: &Asymptote,
    chosen: &[&EnsembleCurve],
    p_max: f64,
    layers: &mut Vec<Layer>,
    notes: &mut Vec<String>,
) -> f64 {
    let top = 1.05 * p_max;
    let reach = density_at(&a.curve, top).or_else(|| a.curve.last().map(|&(rho, _)| rho));
    layers.push(Layer::guide(
        a.curve.clone(),
        Stroke::dashed(BLACK, 2),
        Some(format!(
            "asymptote: regular packing, k_av = {:.2} + {:.2}ρ²",
            a.a, a.b
        )),
    ));
    let gaps: Vec<_> = a
        .density_errors
        .iter()
        .filter(|e| e.asymptote_density.is_finite())
        .filter(|e| chosen.iter().any(|c| c.rate == e.rate))
        .collect();
    for e in &gaps {
        layers.push(Layer::guide(
            vec![
                (e.density, e.pressure_mpa),
                (e.asymptote_density, e.pressure_mpa),
            ],
            Stroke::dashed(ctx.color(&e.rate), 1),
            None,
        ));
    }
    if !gaps.is_empty() {
        layers.push(Layer::hollow(
            gaps.iter()
                .map(|e| (e.asymptote_density, e.pressure_mpa))
                .collect(),
            BLACK,
            4,
            Some("asymptote at each rate's highest pressure".into()),
        ));
        notes.push(format!(
            "density error at the highest pressure, ρ − ρ_asymptote: {}",
            gaps.iter()
                .map(|e| format!("{} {:+.3}", e.rate, e.difference))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let short: Vec<_> = a
        .density_errors
        .iter()
        .filter(|e| !e.asymptote_density.is_finite())
        .filter(|e| chosen.iter().any(|c| c.rate == e.rate))
        .map(|e| format!("{} ({:.0} MPa)", e.rate, e.pressure_mpa))
        .collect();
    if let (false, Some(&(rho_end, _))) = (short.is_empty(), a.curve.last()) {
        notes.push(format!(
            "the asymptote stays below the highest pressure of {} up to the end of its curve, ρ = {rho_end:.3}, where k_av = {:.2} (6 is the hexagonal packing)",
            short.join(", "),
            a.coordination(rho_end)
        ));
    }
    notes.extend(ctx.notes_about(&["asymptote: its high-pressure branch"]));
    reach.map_or(0.0, |rho| (rho + 0.005).min(X_MAX))
}
