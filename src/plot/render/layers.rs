//! Each layer's plotters elements on a panel's chart, in plotting
//! coordinates and clipped to the plotting area, with its legend entry.

use plotters::element::{DashedPathElement, EmptyElement};
use plotters::prelude::*;

use super::clip::{clip_polygon, clip_polyline, contains, Rect};
use super::draw::Chart;
use super::legend::{key_element, swatch};
use super::{DrawError, Layer, Panel, Stroke, MARKER_OUTLINE_PX};

/// Width of an error bar's stem and caps, pixels.
const ERROR_BAR_WIDTH_PX: u32 = 2;
/// Half the width of an error bar's cap, pixels.
const ERROR_BAR_CAP_HALF_PX: i32 = 4;
/// Length of a dash of a dashed line, pixels.
const DASH_PX: u32 = 12;
/// Gap between two dashes of a dashed line, pixels.
const DASH_GAP_PX: u32 = 7;

/// The text at the foot of a span, to be placed once the layers are drawn:
/// the span's x range (plotting coordinates, clipped) and the text.
pub(super) type SpanText = (f64, f64, String);

/// When a layer is drawn: backgrounds first (spans, then bands, then
/// reference lines), then the rest in the order given.
fn drawing_rank(l: &Layer) -> u8 {
    match l {
        Layer::Span { .. } => 0,
        Layer::Band { .. } => 1,
        Layer::HLine { .. } | Layer::VLine { .. } => 2,
        _ => 3,
    }
}

/// Every layer of the panel onto its chart, in [`drawing_rank`] order (a
/// stable sort: within a rank the order given, which is also the legend's).
/// Returns the spans' texts to place later.
pub(super) fn draw_layers<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    rect: Rect,
) -> Result<Vec<SpanText>, DrawError> {
    let mut layers: Vec<&Layer> = p.layers.iter().collect();
    layers.sort_by_key(|l| drawing_rank(l));
    let mut span_texts = Vec::new();
    for layer in layers {
        match layer {
            Layer::Span {
                x0,
                x1,
                color,
                text,
                label,
            } => {
                let drawn = draw_span(chart, p, (*x0, *x1), *color, label.as_deref(), rect)?;
                if let (Some((a, b)), Some(t)) = (drawn, text) {
                    span_texts.push((a, b, t.clone()));
                }
            }
            Layer::Band { rows, color, label } => {
                draw_band(chart, p, rows, *color, label.as_deref(), rect)?;
            }
            Layer::HLine { y, stroke } => {
                let Some(y) = p.y.to_axis(*y) else { continue };
                if y >= rect.2 && y <= rect.3 {
                    draw_lines(chart, vec![vec![(rect.0, y), (rect.1, y)]], stroke)?;
                }
            }
            Layer::VLine { x, stroke } => {
                let Some(x) = p.x.to_axis(*x) else { continue };
                if x >= rect.0 && x <= rect.1 {
                    draw_lines(chart, vec![vec![(x, rect.2), (x, rect.3)]], stroke)?;
                }
            }
            Layer::Line {
                points,
                stroke,
                label,
                ..
            } => draw_line(chart, p, points, stroke, label.as_deref(), rect)?,
            Layer::Key {
                label,
                stroke,
                marker,
            } => {
                let anno = chart.draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?;
                anno.label(label.as_str())
                    .legend(key_element!(*stroke, *marker));
            }
            Layer::ErrorBars { bars, color } => draw_error_bars(chart, p, bars, *color, rect)?,
            Layer::Points {
                points,
                color,
                radius,
                filled,
                label,
            } => {
                let marker = (*color, *radius, *filled);
                draw_points(chart, p, points, marker, label.as_deref(), rect)?;
            }
        }
    }
    Ok(span_texts)
}

/// The layers of `p` that have a legend entry, with its label, in the order
/// the chart lists them ([`drawing_rank`] order).
pub(super) fn legend_layers(p: &Panel) -> Vec<(&Layer, &str)> {
    let mut layers: Vec<&Layer> = p.layers.iter().collect();
    layers.sort_by_key(|l| drawing_rank(l));
    layers
        .into_iter()
        .filter_map(|l| {
            let label = match l {
                Layer::Line { label, .. }
                | Layer::Points { label, .. }
                | Layer::Band { label, .. }
                | Layer::Span { label, .. } => label.as_deref(),
                Layer::Key { label, .. } => Some(label.as_str()),
                Layer::ErrorBars { .. } | Layer::HLine { .. } | Layer::VLine { .. } => None,
            };
            label.map(|t| (l, t))
        })
        .collect()
}

/// The legend entries of `entries` on `chart`, with nothing drawn: for a
/// legend away from the layers' own chart.
pub(super) fn register_keys<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    entries: &[(&Layer, &str)],
) -> Result<(), DrawError> {
    for &(layer, label) in entries {
        let anno = chart.draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?;
        let anno = anno.label(label);
        match layer {
            Layer::Line { stroke, .. } => {
                anno.legend(key_element!(Some(*stroke), None));
            }
            Layer::Points {
                color,
                radius,
                filled,
                ..
            } => {
                anno.legend(key_element!(None, Some((*color, *radius, *filled))));
            }
            Layer::Key { stroke, marker, .. } => {
                anno.legend(key_element!(*stroke, *marker));
            }
            Layer::Band { color, .. } | Layer::Span { color, .. } => {
                anno.legend(swatch(*color));
            }
            Layer::ErrorBars { .. } | Layer::HLine { .. } | Layer::VLine { .. } => {}
        }
    }
    Ok(())
}

/// A shaded strip from `x0` to `x1` (data) over the whole height; returns
/// its x range in plotting coordinates, clipped, if any of it is visible.
fn draw_span<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    (x0, x1): (f64, f64),
    color: RGBAColor,
    label: Option<&str>,
    rect: Rect,
) -> Result<Option<(f64, f64)>, DrawError> {
    let (Some(a), Some(b)) = (p.x.to_axis(x0), p.x.to_axis(x1)) else {
        return Ok(None);
    };
    let (a, b) = (a.max(rect.0), b.min(rect.1));
    if b <= a {
        return Ok(None);
    }
    let anno = chart.draw_series(std::iter::once(Rectangle::new(
        [(a, rect.2), (b, rect.3)],
        color.filled(),
    )))?;
    if let Some(l) = label {
        anno.label(l).legend(swatch(color));
    }
    Ok(Some((a, b)))
}

/// A polyline, broken where a point cannot be drawn, clipped.
fn draw_line<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    points: &[(f64, f64)],
    stroke: &Stroke,
    label: Option<&str>,
    rect: Rect,
) -> Result<(), DrawError> {
    let pts: Vec<Option<(f64, f64)>> = points.iter().map(|&q| p.to_plot(q)).collect();
    let pieces = clip_polyline(&pts, rect);
    let anno = draw_lines(chart, pieces, stroke)?;
    if let Some(l) = label {
        let key = key_element!(Some(*stroke), None);
        anno.label(l).legend(key);
    }
    Ok(())
}

/// Markers (colour, radius, filled) at the points inside the plotting area.
fn draw_points<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    points: &[(f64, f64)],
    (c, r, filled): (RGBColor, u32, bool),
    label: Option<&str>,
    rect: Rect,
) -> Result<(), DrawError> {
    let style = if filled {
        c.filled()
    } else {
        c.stroke_width(MARKER_OUTLINE_PX)
    };
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter_map(|&q| p.to_plot(q))
        .filter(|&q| contains(rect, q))
        .collect();
    let anno = chart.draw_series(pts.into_iter().map(|q| Circle::new(q, r, style)))?;
    if let Some(l) = label {
        anno.label(l)
            .legend(key_element!(None, Some((c, r, filled))));
    }
    Ok(())
}

/// A band between two curves, cut where a point is off the axes, clipped.
fn draw_band<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    rows: &[(f64, f64, f64)],
    color: RGBAColor,
    label: Option<&str>,
    rect: Rect,
) -> Result<(), DrawError> {
    let mut runs: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new()];
    for &(x, lo, hi) in rows {
        match (p.x.to_axis(x), p.y.to_axis(lo), p.y.to_axis(hi)) {
            (Some(x), Some(lo), Some(hi)) => runs.last_mut().expect("non-empty").push((x, lo, hi)),
            _ => runs.push(Vec::new()),
        }
    }
    let c = color;
    let mut polys = Vec::new();
    for run in runs.iter().filter(|r| r.len() >= 2) {
        let mut poly: Vec<(f64, f64)> = run.iter().map(|r| (r.0, r.2)).collect();
        poly.extend(run.iter().rev().map(|r| (r.0, r.1)));
        let clipped = clip_polygon(&poly, rect);
        if clipped.len() >= 3 {
            polys.push(clipped);
        }
    }
    let anno = chart.draw_series(polys.into_iter().map(|q| Polygon::new(q, c.filled())))?;
    if let Some(l) = label {
        anno.label(l).legend(swatch(c));
    }
    Ok(())
}

/// Vertical error bars with caps, drawn by hand (plotters' ErrorBar needs a
/// feature we do not build).
fn draw_error_bars<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    bars: &[(f64, f64, f64, f64)],
    color: RGBAColor,
    rect: Rect,
) -> Result<(), DrawError> {
    let style = color.stroke_width(ERROR_BAR_WIDTH_PX);
    let mut stems = Vec::new();
    let mut caps = Vec::new();
    for &(x, y, lo, hi) in bars {
        let (Some(x), Some(y)) = (p.x.to_axis(x), p.y.to_axis(y)) else {
            continue;
        };
        if x < rect.0 || x > rect.1 {
            continue;
        }
        let lo = p.y.to_axis(lo).unwrap_or(y).clamp(rect.2, rect.3);
        let hi = p.y.to_axis(hi).unwrap_or(y).clamp(rect.2, rect.3);
        if hi <= lo {
            continue;
        }
        stems.push(PathElement::new(vec![(x, lo), (x, hi)], style));
        for end in [lo, hi] {
            if end > rect.2 && end < rect.3 {
                let cap = vec![(-ERROR_BAR_CAP_HALF_PX, 0), (ERROR_BAR_CAP_HALF_PX, 0)];
                caps.push(EmptyElement::at((x, end)) + PathElement::new(cap, style));
            }
        }
    }
    chart.draw_series(stems)?;
    chart.draw_series(caps)?;
    Ok(())
}

/// Polylines (already clipped) with a stroke, solid or dashed; returns the
/// series, for its legend entry.
fn draw_lines<'a, 'c, DB: DrawingBackend>(
    chart: &'c mut Chart<'a, DB>,
    pieces: Vec<Vec<(f64, f64)>>,
    stroke: &Stroke,
) -> Result<&'c mut plotters::chart::SeriesAnno<'a, DB>, DrawError> {
    let style = stroke.style();
    if stroke.dashed {
        Ok(chart.draw_series(
            pieces
                .into_iter()
                .map(|q| DashedPathElement::new(q, DASH_PX, DASH_GAP_PX, style)),
        )?)
    } else {
        Ok(chart.draw_series(pieces.into_iter().map(|q| PathElement::new(q, style)))?)
    }
}
