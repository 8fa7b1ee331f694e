//! The plotters calls of a figure: its title and notes, its panels side by
//! side, and each panel's chart (its axes, grid and tick labels, its layers,
//! the texts at the foot of its spans, its legend and its message).

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::clip::Rect;
use super::layers::{draw_layers, legend_layers, SpanText};
use super::legend::{draw_legend, draw_legend_strip, legend_labels, legend_strip, place_legend};
use super::text::{draw_notes, draw_title, text_width, wrap};
use super::ticks::{scale_of, values, Scale, Ticked, X_PADDING};
use super::{
    DrawError, Figure, Layer, LegendPlace, Panel, AXIS_DESC_PX, CAPTION_PX, FONT, MESSAGE_PX,
    MISSING_COLOR, NOTE_COLOR, TICK_PX,
};

/// A panel's chart: plotters' chart context on our ticked axes.
pub(super) type Chart<'a, DB> =
    ChartContext<'a, DB, plotters::coord::cartesian::Cartesian2d<Ticked, Ticked>>;

/// Margin around each chart (its labels included) on the top, left and
/// bottom, pixels.
pub(super) const CHART_MARGIN_PX: u32 = 12;
/// Margin on the right of each chart, wider: room for the last x tick
/// label, which is centred on the plotting area's edge, pixels.
pub(super) const CHART_MARGIN_RIGHT_PX: u32 = 28;
/// Height under the plotting area beyond the tick labels and the axis
/// description: the ticks and the gaps between them, pixels.
const X_LABEL_AREA_GAPS_PX: u32 = 28;
/// Height under the plotting area: the tick labels, the axis description
/// and the gaps, pixels.
const X_LABEL_AREA_PX: u32 = TICK_PX + AXIS_DESC_PX + X_LABEL_AREA_GAPS_PX;
/// Width left of the plotting area beyond the widest tick label and the
/// axis description: the ticks and the gaps between them, pixels.
const Y_LABEL_AREA_GAPS_PX: u32 = 30;
/// The width taken for the tick labels of an axis without major ticks, pixels.
const NO_TICK_LABELS_WIDTH_PX: u32 = 30;
/// Space between a panel's caption and its chart, pixels.
const CAPTION_GAP_PX: u32 = 10;
/// Colour of the grid at major ticks.
const MAJOR_GRID_COLOR: RGBColor = RGBColor(218, 218, 218);
/// Colour of the grid at minor ticks.
const MINOR_GRID_COLOR: RGBColor = RGBColor(242, 242, 242);
/// Colour of the axes and their ticks.
const AXIS_COLOR: RGBColor = RGBColor(90, 90, 90);
/// Colour of the texts at the foot of spans: the notes' grey.
const SPAN_TEXT_COLOR: RGBColor = NOTE_COLOR;
/// A span's text is drawn only if its strip is this much wider, pixels.
const SPAN_TEXT_PADDING_PX: u32 = 8;
/// Height of a span's text's foot above the x axis, pixels.
const SPAN_TEXT_LIFT_PX: i32 = 6;
/// Room left free beside a message in a chart, both sides together, pixels.
const MESSAGE_SIDE_MARGINS_PX: u32 = 60;
/// The least width a message in a chart is wrapped to, pixels.
const MESSAGE_MIN_WIDTH_PX: u32 = 100;
/// Space between two lines of a message in a chart, pixels.
const MESSAGE_LINE_GAP_PX: i32 = 8;

/// Draw a figure on a root area: the title on top, the notes at the foot,
/// the panels side by side in between (in proportion to the figure's
/// widths), each with its legend inside, or for a legend
/// [`LegendPlace::Below`] one legend of every panel's entries in a strip
/// under them all.
pub(crate) fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<(), DrawError> {
    let (areas, strip) = figure_areas(root, fig)?;
    for (area, panel) in areas.iter().zip(&fig.panels) {
        draw_chart(area, panel, strip.is_none())?;
    }
    if let Some(strip) = strip {
        draw_legend_strip(&strip, &figure_legend(fig))?;
    }
    Ok(())
}

/// The figure's title and notes drawn; the areas of its panels, and that of
/// the strip under them for a legend [`LegendPlace::Below`] (none for
/// legends inside the panels, or no legend entry at all).
#[allow(clippy::type_complexity)]
fn figure_areas<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<(Vec<DrawingArea<DB, Shift>>, Option<DrawingArea<DB, Shift>>), DrawError> {
    root.fill(&WHITE)?;
    let body = draw_title(root, &fig.title)?;
    let mut charts = draw_notes(body, fig)?;
    let mut strip = None;
    let entries = figure_legend(fig);
    if fig.legend == LegendPlace::Below && !entries.is_empty() {
        let (w, h) = charts.dim_in_pixel();
        let width = w.saturating_sub(CHART_MARGIN_PX + CHART_MARGIN_RIGHT_PX);
        let strip_h = legend_strip(&charts, &entries, width).height.min(h / 2);
        let (upper, lower) = charts.split_vertically(h - strip_h);
        charts = upper;
        strip = Some(lower);
    }
    let n = fig.panels.len().max(1);
    let widths: Vec<f64> = if fig.widths.len() == n {
        fig.widths.clone()
    } else {
        vec![1.0; n]
    };
    let total: f64 = widths.iter().sum();
    let (cw, _) = charts.dim_in_pixel();
    let mut areas = Vec::new();
    let mut rest = charts;
    for (k, width) in widths.iter().enumerate().take(fig.panels.len()) {
        if k + 1 == fig.panels.len() {
            areas.push(rest);
            break;
        }
        let px = (cw as f64 * width / total).round() as i32;
        let (left, right) = rest.split_horizontally(px);
        areas.push(left);
        rest = right;
    }
    Ok((areas, strip))
}

/// Every panel's legend entries, each label once (its first), in the order
/// of the panels and of each panel's chart.
fn figure_legend(fig: &Figure) -> Vec<(&Layer, &str)> {
    let mut entries: Vec<(&Layer, &str)> = Vec::new();
    for p in &fig.panels {
        for (layer, label) in legend_layers(p) {
            if !entries.iter().any(|(_, l)| *l == label) {
                entries.push((layer, label));
            }
        }
    }
    entries
}

/// The y range (data units) of each panel of `fig` drawn in `size` pixels.
#[cfg(test)]
pub(crate) fn drawn_y_ranges(fig: &Figure, size: (u32, u32)) -> Vec<(f64, f64)> {
    let mut svg = String::new();
    let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
    let (areas, strip) = figure_areas(&root, fig).expect("layout");
    areas
        .iter()
        .zip(&fig.panels)
        .map(|(area, p)| {
            let (_, ys, _) = panel_scales(area, p, strip.is_none()).expect("scales");
            let data = |v: f64| if ys.log { 10f64.powf(v) } else { v };
            (data(ys.lo), data(ys.hi))
        })
        .collect()
}

/// Width of the labels left of the plotting area: the widest tick label,
/// the axis description, and the gaps.
fn y_label_area<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, ys: &Scale) -> u32 {
    ys.major
        .iter()
        .map(|&v| text_width(area, &ys.label(v), TICK_PX))
        .max()
        .unwrap_or(NO_TICK_LABELS_WIDTH_PX)
        + AXIS_DESC_PX
        + Y_LABEL_AREA_GAPS_PX
}

/// A panel's x and y scales and its legend's corner in `area` (the corner
/// may raise the y scale; without `legend_inside` nothing does).
fn panel_scales<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    legend_inside: bool,
) -> Result<(Scale, Scale, SeriesLabelPosition), DrawError> {
    let xs = scale_of(&p.x, values(p, true), X_PADDING, X_PADDING);
    let ys = scale_of(&p.y, values(p, false), p.footroom, p.headroom);
    if !legend_inside {
        return Ok((xs, ys, SeriesLabelPosition::UpperRight));
    }
    let caption_h = caption_height(area, p)?;
    let labels = legend_labels(p);
    let y_area_before = y_label_area(area, &ys);
    let (corner, ys) = place_legend(
        area,
        p,
        &xs,
        ys,
        &labels,
        (X_LABEL_AREA_PX, y_area_before, caption_h),
    );
    Ok((xs, ys, corner))
}

/// The height of a panel's caption with the gap under it (0 without one).
fn caption_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> Result<u32, DrawError> {
    Ok(match &p.caption {
        Some(c) => {
            area.estimate_text_size(c, &TextStyle::from((FONT, CAPTION_PX).into_font()))?
                .1
                + CAPTION_GAP_PX
        }
        None => 0,
    })
}

/// The chart of a panel in `area`: its scales, the legend's corner (which
/// may raise the y scale) if `legend_inside`, the chart with its mesh, then
/// the layers and the texts on it.
fn draw_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    legend_inside: bool,
) -> Result<(), DrawError> {
    let (xs, ys, corner) = panel_scales(area, p, legend_inside)?;
    let x_area = X_LABEL_AREA_PX;
    let labels = legend_labels(p);

    let mut builder = ChartBuilder::on(area);
    builder
        .margin(CHART_MARGIN_PX)
        .margin_right(CHART_MARGIN_RIGHT_PX)
        .x_label_area_size(x_area)
        .y_label_area_size(y_label_area(area, &ys));
    if let Some(c) = &p.caption {
        builder.caption(c, (FONT, CAPTION_PX));
    }
    let mut chart = builder.build_cartesian_2d(xs.coord(), ys.coord())?;
    let fx = |v: &f64| xs.label(*v);
    let fy = |v: &f64| ys.label(*v);
    chart
        .configure_mesh()
        .x_desc(p.x.label.as_str())
        .y_desc(p.y.label.as_str())
        .axis_desc_style((FONT, AXIS_DESC_PX))
        .label_style((FONT, TICK_PX))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .bold_line_style(MAJOR_GRID_COLOR)
        .light_line_style(MINOR_GRID_COLOR)
        .axis_style(AXIS_COLOR)
        .draw()?;

    let rect: Rect = (xs.lo, xs.hi, ys.lo, ys.hi);
    let span_texts = draw_layers(&mut chart, p, rect)?;
    let legend = (legend_inside && !labels.is_empty()).then_some(corner);
    draw_texts(area, &mut chart, p, rect, span_texts, legend)
}

/// The spans' texts at the foot of their strip, where they fit; the legend;
/// the panel's message (or "no data").
fn draw_texts<'a, DB: DrawingBackend + 'a>(
    area: &DrawingArea<DB, Shift>,
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    rect: Rect,
    span_texts: Vec<SpanText>,
    legend: Option<SeriesLabelPosition>,
) -> Result<(), DrawError> {
    let plot_area = chart.plotting_area();
    let text_style = TextStyle::from((FONT, TICK_PX).into_font())
        .color(&SPAN_TEXT_COLOR)
        .pos(Pos::new(HPos::Center, VPos::Bottom));
    for (a, b, t) in span_texts {
        let pa = plot_area.map_coordinate(&(a, rect.2));
        let pb = plot_area.map_coordinate(&(b, rect.2));
        let width = (pb.0 - pa.0).unsigned_abs();
        if text_width(area, &t, TICK_PX) + SPAN_TEXT_PADDING_PX <= width {
            let mid = (pa.0 + pb.0) / 2;
            let (bx, by) = plot_area.get_base_pixel();
            plot_area.strip_coord_spec().draw_text(
                &t,
                &text_style,
                (mid - bx, pa.1 - by - SPAN_TEXT_LIFT_PX),
            )?;
        }
    }

    if let Some(corner) = legend {
        draw_legend(chart, corner)?;
    }

    let message = p
        .message
        .clone()
        .or_else(|| (!p.has_data()).then(|| "no data".to_string()));
    if let Some(msg) = message {
        let plot_area = chart.plotting_area().strip_coord_spec();
        let (w, h) = plot_area.dim_in_pixel();
        let width = w
            .saturating_sub(MESSAGE_SIDE_MARGINS_PX)
            .max(MESSAGE_MIN_WIDTH_PX);
        let lines = wrap(&plot_area, &msg, MESSAGE_PX, width);
        let style = TextStyle::from((FONT, MESSAGE_PX).into_font())
            .color(&MISSING_COLOR)
            .pos(Pos::new(HPos::Center, VPos::Center));
        let n = lines.len() as i32;
        for (k, line) in lines.iter().enumerate() {
            let y =
                h as i32 / 2 + (k as i32 - (n - 1) / 2) * (MESSAGE_PX as i32 + MESSAGE_LINE_GAP_PX);
            plot_area.draw_text(line, &style, (w as i32 / 2, y))?;
        }
    }
    Ok(())
}
