//! Figure 1: pressure against time over the whole job, for one rate.

use plotters::style::{Color, RGBColor, BLACK};

use super::render::{Axis, Figure, Layer, Panel, Stroke};
use super::Context;
use crate::analysis::data::{JobCurves, Phase, RateData};

const PHASES: [(Phase, &str, RGBColor, f64); 3] = [
    (
        Phase::PreRelax,
        "pre-relaxation",
        RGBColor(120, 160, 230),
        0.16,
    ),
    (
        Phase::Compression,
        "compression",
        RGBColor(250, 160, 60),
        0.22,
    ),
    (
        Phase::PostRelax,
        "post-relaxation",
        RGBColor(90, 190, 110),
        0.16,
    ),
];

/// The rate of the figure: the one asked for, else v1, else the fastest with data.
fn choose<'a>(ctx: &Context<'a>, missing: &mut Vec<String>) -> Option<&'a RateData> {
    let with_jobs: Vec<&RateData> = ctx
        .data
        .rates
        .iter()
        .filter(|r| !r.jobs.is_empty())
        .collect();
    if let Some(name) = &ctx.options.pressure_time_rate {
        match with_jobs.iter().find(|r| &r.name == name) {
            Some(r) => return Some(r),
            None => missing.push(format!(
                "rate {name} has no finished job: showing the default rate instead"
            )),
        }
    }
    with_jobs
        .iter()
        .find(|r| r.name == "v1")
        .or_else(|| {
            with_jobs
                .iter()
                .max_by(|a, b| a.strain_rate_per_s.total_cmp(&b.strain_rate_per_s))
        })
        .copied()
}

/// Mean pressure by sample index over the runs whose sample there has the
/// same time and phase as the longest run's; and the fewest runs averaged.
pub(crate) fn mean_by_index(jobs: &[JobCurves]) -> (Vec<(f64, f64)>, usize) {
    // The first of the longest runs.
    let Some(reference) = jobs.iter().rev().max_by_key(|j| j.timeline.len()) else {
        return (Vec::new(), 0);
    };
    let mut out = Vec::with_capacity(reference.timeline.len());
    let mut fewest = usize::MAX;
    for (i, (t, phase, _)) in reference.timeline.iter().enumerate() {
        let tol = 1e-6 * t.abs().max(1e-6);
        let values: Vec<f64> = jobs
            .iter()
            .filter_map(|j| j.timeline.get(i))
            .filter(|s| (s.0 - t).abs() <= tol && &s.1 == phase && s.2.is_finite())
            .map(|s| s.2)
            .collect();
        if values.is_empty() {
            continue;
        }
        fewest = fewest.min(values.len());
        out.push((*t, values.iter().sum::<f64>() / values.len() as f64));
    }
    (out, if fewest == usize::MAX { 0 } else { fewest })
}

/// Where each phase starts and ends in a timeline: (phase, start, end), with
/// boundaries midway between the last sample of a phase and the first of the next.
fn phase_spans(timeline: &[(f64, Phase, f64)]) -> Vec<(Phase, f64, f64)> {
    let mut spans: Vec<(Phase, f64, f64)> = Vec::new();
    for &(t, phase, _) in timeline {
        match spans.last_mut() {
            Some(last) if last.0 == phase => last.2 = t,
            _ => spans.push((phase, t, t)),
        }
    }
    for k in 1..spans.len() {
        let mid = 0.5 * (spans[k - 1].2 + spans[k].1);
        spans[k - 1].2 = mid;
        spans[k].1 = mid;
    }
    if let Some(first) = spans.first_mut() {
        first.1 = first.1.min(0.0);
    }
    spans
}

pub(crate) fn figure(ctx: &Context) -> Figure {
    let mut notes = Vec::new();
    let mut missing = Vec::new();
    let rate = choose(ctx, &mut missing);
    let mut panel = Panel::new(
        Axis::linear("time since the start of the job t (ns)").with_zero(),
        Axis::linear("pressure p (MPa)").with_zero(),
    );
    panel.headroom = 0.1;
    panel.footroom = 0.08;
    let title = match rate {
        Some(r) => format!(
            "Pressure against time, rate {} — campaign {}",
            ctx.rate_label(&r.name),
            ctx.data.campaign
        ),
        None => format!("Pressure against time — campaign {}", ctx.data.campaign),
    };
    let Some(rate) = rate else {
        panel.message = Some("no finished job in the campaign: nothing to draw".into());
        let mut fig = Figure::new(title, vec![panel]);
        fig.missing = missing;
        fig.notes = notes;
        return fig;
    };
    let n = rate.jobs.len();
    let color = ctx.color(&rate.name);
    // Fewer runs: each more visible.
    let alpha = (1.0 / (n as f64).sqrt()).clamp(0.15, 0.6);
    let width = if n <= 10 { 2 } else { 1 };
    for (k, job) in rate.jobs.iter().enumerate() {
        let points = job.timeline.iter().map(|s| (s.0, s.2)).collect();
        let label = (k == 0).then(|| format!("individual runs ({n})"));
        panel.push(Layer::line(
            points,
            Stroke::faint(color, alpha, width),
            label,
        ));
    }
    let t_end = rate
        .jobs
        .iter()
        .filter_map(|j| j.timeline.last().map(|s| s.0))
        .fold(0.0f64, f64::max);
    if t_end > 0.0 {
        panel.x = panel.x.clone().with_range(0.0, t_end);
    }
    let (mean, fewest) = mean_by_index(&rate.jobs);
    if n > 1 {
        panel.push(Layer::line(
            mean,
            Stroke::solid(BLACK, 2),
            Some(format!("ensemble mean of {n} runs")),
        ));
        if fewest < n {
            notes.push(format!(
                "the runs' sample times differ in places: the mean there averages as few as {fewest} of {n} runs"
            ));
        }
    } else {
        missing.push(format!("{}: a single run, so no ensemble mean", rate.name));
    }
    phase_layers(&mut panel, rate);
    notes.extend(ctx.notes_about(&[&format!("{}:", rate.name)]));
    let mut fig = Figure::new(title, vec![panel]);
    fig.missing = missing;
    fig.notes = notes;
    fig
}

/// The phases of the rate's longest run as shaded strips with their names,
/// a dashed line where each after the first begins.
fn phase_layers(panel: &mut Panel, rate: &RateData) {
    let reference = rate.jobs.iter().rev().max_by_key(|j| j.timeline.len());
    let Some(j) = reference else {
        return;
    };
    for (phase, a, b) in phase_spans(&j.timeline) {
        let Some(&(_, name, c, alpha)) = PHASES.iter().find(|p| p.0 == phase) else {
            continue;
        };
        panel.push(Layer::Span {
            x0: a,
            x1: b,
            color: c.mix(alpha),
            text: Some(name.to_string()),
            label: Some(name.to_string()),
        });
        if a > 0.0 {
            panel.push(Layer::VLine {
                x: a,
                stroke: Stroke::dashed(RGBColor(110, 110, 110), 1),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(times: &[f64], p: f64) -> JobCurves {
        JobCurves {
            timeline: times.iter().map(|&t| (t, Phase::PreRelax, p)).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn mean_by_sample_index() {
        let jobs = vec![
            job(&[0.1, 0.2, 0.3], 1.0),
            job(&[0.1, 0.2], 3.0),
            job(&[0.1, 0.25, 0.3], 5.0),
        ];
        let (mean, fewest) = mean_by_index(&jobs);
        assert_eq!(mean, vec![(0.1, 3.0), (0.2, 2.0), (0.3, 3.0)]);
        assert_eq!(fewest, 2);
    }

    #[test]
    fn spans_meet_midway() {
        let tl: Vec<(f64, Phase, f64)> = [
            (0.5, Phase::PreRelax),
            (1.5, Phase::PreRelax),
            (2.5, Phase::Compression),
            (3.5, Phase::PostRelax),
        ]
        .iter()
        .map(|&(t, p)| (t, p, 0.0))
        .collect();
        let s = phase_spans(&tl);
        assert_eq!(s[0], (Phase::PreRelax, 0.0, 2.0));
        assert_eq!(s[1], (Phase::Compression, 2.0, 3.0));
        assert_eq!(s[2], (Phase::PostRelax, 3.0, 3.5));
    }
}
