//! Figure 4: dynamic minus static pressure p(ρ, v) − p_stat(ρ) against the
//! strain rate (log axis), one series per density, data and model.

use plotters::style::{Color, RGBColor, BLACK};

use super::render::{sci, Axis, Figure, Layer, Panel, Stroke};
use super::{grid, Context};
use crate::analysis::{AnalysisReport, DynamicPressure, RateLaw, DYNAMIC_DENSITIES};
use crate::uncertainty::{pm, Medium::Typeset};

/// One colour per density, light to dark.
const DENSITY_COLORS: [RGBColor; 4] = [
    RGBColor(94, 201, 98),
    RGBColor(33, 145, 140),
    RGBColor(59, 82, 139),
    RGBColor(68, 1, 84),
];

/// The entries of `dynamic` nearest each density of [`DYNAMIC_DENSITIES`].
pub(crate) fn groups(dynamic: &[DynamicPressure]) -> Vec<(f64, Vec<&DynamicPressure>)> {
    let mut out: Vec<(f64, Vec<&DynamicPressure>)> =
        DYNAMIC_DENSITIES.iter().map(|&d| (d, Vec::new())).collect();
    for d in dynamic {
        let nearest = DYNAMIC_DENSITIES
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - d.density).abs().total_cmp(&(b.1 - d.density).abs()))
            .map(|(k, _)| k);
        if let Some(k) = nearest {
            if (DYNAMIC_DENSITIES[k] - d.density).abs() <= 0.02 {
                out[k].1.push(d);
            }
        }
    }
    out
}

/// Figure 4: the data and the model at each density against the strain rate.
pub(crate) fn figure(ctx: &Context) -> Figure {
    let r = ctx.report;
    let mut notes = Vec::new();
    let mut missing = Vec::new();
    let (v_lo, v_hi) = strain_rate_range(r);
    let mut panel = Panel::new(
        Axis::log("strain rate v (s⁻¹)").with_range(v_lo, v_hi),
        Axis::linear("p(ρ, v) − p_stat(ρ) (MPa)").with_zero(),
    );
    panel.headroom = 0.2;
    panel.push(Layer::HLine {
        y: 0.0,
        stroke: Stroke::solid(RGBColor(120, 120, 120), 1),
    });
    let mut title = format!(
        "Dynamic minus static pressure against strain rate — campaign {}",
        r.campaign
    );
    match &r.rate_law {
        Some(l) if !l.dynamic.is_empty() => {
            title = format!(
                "p − p_stat = k_v v^α (ρ−ρ₀)^β against strain rate: α = {}{} — campaign {}",
                pm(l.law.alpha, l.law.alpha_err, l.alpha_bootstrap_err, Typeset),
                if l.law.alpha_fixed { " (fixed)" } else { "" },
                r.campaign
            );
            let vs = grid(v_lo, v_hi, 80, true);
            for (k, (target, entries)) in groups(&l.dynamic).into_iter().enumerate() {
                if entries.is_empty() {
                    missing.push(format!("no rate reaches density {target:.2}"));
                    continue;
                }
                density_series(&mut panel, l, r.initial_density, &vs, k, target, &entries);
            }
            model_key_and_reference(&mut panel, l, &mut notes);
        }
        Some(_) => {
            panel.message = Some("the rate law has no dynamic-pressure points".into());
        }
        None => {
            let msg = ctx.missing("rate law not fitted", "rate law");
            panel.message = Some(msg.clone());
            missing.push(msg);
        }
    }
    let mut fig = Figure::new(title, vec![panel]);
    fig.missing = missing;
    fig.notes = notes;
    fig
}

/// The x range: the strain rates with finished jobs, a factor 2 beyond each
/// end (10⁴ to 10⁹ s⁻¹ without any).
fn strain_rate_range(r: &AnalysisReport) -> (f64, f64) {
    let rates: Vec<f64> = r
        .rates
        .iter()
        .filter(|x| x.jobs_done > 0 && x.strain_rate_per_s > 0.0)
        .map(|x| x.strain_rate_per_s)
        .collect();
    let (v_lo, v_hi) = rates
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if v_lo.is_finite() {
        (v_lo / 2.0, v_hi * 2.0)
    } else {
        (1e4, 1e9)
    }
}

/// The `k`th density's series (near `target`): its data with error bars,
/// set a little apart in v from the other densities', and the model over
/// the strain rates `vs`.
fn density_series(
    panel: &mut Panel,
    l: &RateLaw,
    rho0: f64,
    vs: &[f64],
    k: usize,
    target: f64,
    entries: &[&DynamicPressure],
) {
    let color = DENSITY_COLORS[k % DENSITY_COLORS.len()];
    // Densities side by side at each rate (up to ±4 % in v), so their error bars do not overlap.
    let shift = 10f64.powf(0.012 * (k as f64 - 1.5));
    let rho = entries.iter().map(|d| d.density).sum::<f64>() / entries.len() as f64;
    let label = if (rho - target).abs() > 1e-6 {
        format!("ρ = {rho:.3} (for {target:.2}; the curves end there)")
    } else {
        format!("ρ = {rho:.2}")
    };
    panel.push(Layer::ErrorBars {
        bars: entries
            .iter()
            .filter(|d| d.data_err.is_finite())
            .map(|d| {
                (
                    d.strain_rate_per_s * shift,
                    d.data_mpa,
                    d.data_mpa - d.data_err,
                    d.data_mpa + d.data_err,
                )
            })
            .collect(),
        color: color.mix(0.8),
    });
    panel.push(Layer::points(
        entries
            .iter()
            .map(|d| (d.strain_rate_per_s * shift, d.data_mpa))
            .collect(),
        color,
        6,
        Some(label),
    ));
    let x = (rho - rho0).powf(l.stage1.beta);
    let v_ref = l.reference_strain_rate_per_s;
    let model = vs
        .iter()
        .map(|&v| (v, l.law.big_k * (v / v_ref).powf(l.law.alpha) * x))
        .collect();
    panel.push(Layer::guide(model, Stroke::solid(color, 2), None));
}

/// The legend entry of the model lines, the reference rate as a dashed
/// vertical line, and the note that says how to read them.
fn model_key_and_reference(panel: &mut Panel, l: &RateLaw, notes: &mut Vec<String>) {
    let v_ref = l.reference_strain_rate_per_s;
    panel.push(Layer::guide(
        Vec::new(),
        Stroke::solid(BLACK, 2),
        Some(format!(
            "lines: model, k_v = {} MPa s^α, β = {:.3}",
            sci(l.k_v, 3),
            l.stage1.beta
        )),
    ));
    panel.push(Layer::VLine {
        x: v_ref,
        stroke: Stroke::dashed(RGBColor(120, 120, 120), 1),
    });
    notes.push(format!(
        "static curve p_stat(ρ) = p(ρ, {}) + c₀(ρ−ρ₀)^β; dashed vertical line: the reference rate {} (v = {} s⁻¹); \
         the densities' points are set up to ±4 % apart in v so that their error bars do not overlap",
        l.reference,
        l.reference,
        sci(v_ref, 3)
    ));
}
