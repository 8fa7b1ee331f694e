//! The legend: its entries, its corner (the one that covers the fewest drawn
//! things, the y range raised when every corner covers some) or its strip
//! under the chart (entries in columns, as few rows as fit), its symbols,
//! and its box.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::clip::{clip_polyline, contains, Rect};
use super::draw::{Chart, CHART_MARGIN_PX, CHART_MARGIN_RIGHT_PX};
use super::layers::register_keys;
use super::text::text_width;
use super::ticks::{scale_from, Scale};
use super::{DrawError, Layer, Panel, FONT, LEGEND_PX, TICK_PX};

/// Margin of the legend box from the plotting area's edges, pixels
/// (plotters' value, which it does not let us set).
const LEGEND_INSET_PX: f64 = 5.0;
/// Padding inside the legend box around its entries, pixels.
const LEGEND_PADDING_PX: u32 = 10;
/// Width plotters gives each entry's symbol and the gap after it, pixels
/// (its default `legend_area_size`).
const LEGEND_SYMBOL_AREA_PX: f64 = 30.0;
/// Estimated height of one legend entry, in font sizes.
const LEGEND_LINE_HEIGHT: f64 = 1.25;
/// Opacity of the legend box's white background (what it covers shows a
/// little).
const LEGEND_BACKGROUND_OPACITY: f64 = 0.9;
/// Colour of the legend box's border.
const LEGEND_BORDER_COLOR: RGBColor = RGBColor(140, 140, 140);
/// The least side of the plotting area assumed when the legend's size is
/// turned into fractions of it, pixels.
const MIN_PLOT_SIDE_PX: f64 = 50.0;
/// Height a span's text takes at the foot of the chart beyond its font size
/// (its lift off the axis, and air), pixels.
const SPAN_TEXT_ROOM_PX: f64 = 10.0;
/// Clearance around the legend box, a fraction of the plotting area: a
/// drawn thing this close to the box counts as covered, and raising the top
/// for the legend leaves this much more room.
const LEGEND_CLEARANCE: f64 = 0.01;
/// The top is raised to make room for the legend only while the legend takes
/// less than this fraction of the plotting area's height.
const MAX_LEGEND_ROOM: f64 = 0.6;
/// Points sampled along a drawn line per unit of its length (|dx| + |dy|,
/// in the plotting area's unit square) to find what a legend box would cover.
const LINE_SAMPLES_PER_UNIT: f64 = 100.0;
/// Points sampled up the height of a span's text at the foot of the chart.
const SPAN_TEXT_SAMPLES: usize = 20;
/// Width of a legend symbol (line, marker or swatch), pixels.
pub(super) const KEY_WIDTH_PX: i32 = 22;
/// Half the height of a band's or a span's swatch in the legend, pixels.
pub(super) const SWATCH_HALF_HEIGHT_PX: i32 = 7;
/// Length of each of the two dashes of a dashed line's symbol, pixels.
pub(super) const KEY_DASH_PX: i32 = 8;
/// A line fainter than this opacity is shown in the legend at this opacity.
pub(super) const KEY_MIN_OPACITY: f64 = 0.6;
/// The opacity taken for a line fainter still, when its symbol is brightened
/// (no division by zero).
pub(super) const KEY_OPACITY_FLOOR: f64 = 0.05;
/// The least width of a line's legend symbol, pixels.
pub(super) const KEY_MIN_LINE_WIDTH: u32 = 2;
/// The least radius of a marker's legend symbol, pixels.
pub(super) const KEY_MIN_MARKER_RADIUS: u32 = 4;

/// The legend symbol of a line and/or a marker: a closure for
/// `SeriesAnno::legend` (a macro, so that the element's type stays concrete
/// and borrows the backend's lifetime). Its call site needs plotters'
/// prelude and [`Stroke`](super::Stroke) in scope.
macro_rules! key_element {
    ($stroke:expr, $marker:expr) => {{
        use $crate::plot::render::legend::{
            KEY_DASH_PX, KEY_MIN_LINE_WIDTH, KEY_MIN_MARKER_RADIUS, KEY_MIN_OPACITY,
            KEY_OPACITY_FLOOR, KEY_WIDTH_PX,
        };
        use $crate::plot::render::MARKER_OUTLINE_PX;
        let stroke: Option<Stroke> = $stroke;
        let marker: Option<(RGBColor, u32, bool)> = $marker;
        let line = stroke.map(|s| {
            // Faint lines get a legend symbol one can see.
            let color = if s.color.3 < KEY_MIN_OPACITY {
                s.color
                    .mix(KEY_MIN_OPACITY / s.color.3.max(KEY_OPACITY_FLOOR))
            } else {
                s.color
            };
            let style = ShapeStyle {
                color,
                filled: false,
                stroke_width: s.width.max(KEY_MIN_LINE_WIDTH),
            };
            (style, s.dashed)
        });
        move |(x, y): (i32, i32)| {
            let (style, dashed) = line.unwrap_or((TRANSPARENT.stroke_width(0), false));
            let (a, b) = if dashed {
                ((0, KEY_DASH_PX), (KEY_WIDTH_PX - KEY_DASH_PX, KEY_WIDTH_PX))
            } else {
                ((0, KEY_WIDTH_PX / 2), (KEY_WIDTH_PX / 2, KEY_WIDTH_PX))
            };
            let (mstyle, r) = match marker {
                Some((c, r, true)) => (c.filled(), r.max(KEY_MIN_MARKER_RADIUS)),
                Some((c, r, false)) => (
                    c.stroke_width(MARKER_OUTLINE_PX),
                    r.max(KEY_MIN_MARKER_RADIUS),
                ),
                None => (TRANSPARENT.filled(), 0),
            };
            EmptyElement::at((x, y))
                + PathElement::new(vec![(a.0, 0), (a.1, 0)], style)
                + PathElement::new(vec![(b.0, 0), (b.1, 0)], style)
                + Circle::new((KEY_WIDTH_PX / 2, 0), r, mstyle)
        }
    }};
}
pub(super) use key_element;

/// The legend symbol of a band or a span: a filled swatch of its colour.
pub(super) fn swatch(color: RGBAColor) -> impl Fn((i32, i32)) -> Rectangle<(i32, i32)> {
    move |(x, y)| {
        Rectangle::new(
            [
                (x, y - SWATCH_HALF_HEIGHT_PX),
                (x + KEY_WIDTH_PX, y + SWATCH_HALF_HEIGHT_PX),
            ],
            color.filled(),
        )
    }
}

/// The legend's box in `corner` of the chart, with every entry drawn so far.
pub(super) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    corner: SeriesLabelPosition,
) -> Result<(), DrawError> {
    chart
        .configure_series_labels()
        .position(corner)
        .margin(LEGEND_PADDING_PX)
        .label_font((FONT, LEGEND_PX))
        .background_style(WHITE.mix(LEGEND_BACKGROUND_OPACITY))
        .border_style(LEGEND_BORDER_COLOR)
        .draw()?;
    Ok(())
}

/// Where the drawn things are, in the plotting area's unit square (y up):
/// line vertices and points along lines, markers, error bars, span texts.
fn occupancy(p: &Panel, rect: Rect, span_text_h: f64) -> Vec<(f64, f64)> {
    let norm = |q: (f64, f64)| {
        (
            (q.0 - rect.0) / (rect.1 - rect.0),
            (q.1 - rect.2) / (rect.3 - rect.2),
        )
    };
    let mut occ = Vec::new();
    for l in &p.layers {
        match l {
            Layer::Line { points, .. } => {
                let pts: Vec<Option<(f64, f64)>> = points.iter().map(|&q| p.to_plot(q)).collect();
                for piece in clip_polyline(&pts, rect) {
                    for w in piece.windows(2) {
                        let (a, b) = (norm(w[0]), norm(w[1]));
                        let steps = (((b.0 - a.0).abs() + (b.1 - a.1).abs())
                            * LINE_SAMPLES_PER_UNIT)
                            .ceil()
                            .max(1.0) as usize;
                        for k in 0..=steps {
                            let t = k as f64 / steps as f64;
                            occ.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
                        }
                    }
                }
            }
            Layer::Points { points, .. } => {
                occ.extend(
                    points
                        .iter()
                        .filter_map(|&q| p.to_plot(q))
                        .filter(|&q| contains(rect, q))
                        .map(norm),
                );
            }
            Layer::ErrorBars { bars, .. } => {
                for &(x, _, lo, hi) in bars {
                    for y in [lo, hi] {
                        if let Some(q) = p.to_plot((x, y)) {
                            let q = (q.0, q.1.clamp(rect.2, rect.3));
                            if contains(rect, q) {
                                occ.push(norm(q));
                            }
                        }
                    }
                }
            }
            Layer::Span {
                x0,
                x1,
                text: Some(_),
                ..
            } => {
                if let (Some(a), Some(b)) = (p.x.to_axis(*x0), p.x.to_axis(*x1)) {
                    let mid = norm((0.5 * (a.max(rect.0) + b.min(rect.1)), rect.2)).0;
                    for k in 0..SPAN_TEXT_SAMPLES {
                        occ.push((mid, span_text_h * k as f64 / SPAN_TEXT_SAMPLES as f64));
                    }
                }
            }
            _ => {}
        }
    }
    occ
}

/// The legend corner covering the fewest drawn things, and how many it
/// covers. `size` and `inset` are fractions of the plotting area.
fn legend_corner(
    occ: &[(f64, f64)],
    size: (f64, f64),
    inset: (f64, f64),
    upper_only: bool,
) -> (SeriesLabelPosition, usize) {
    let (w, h) = size;
    let (mx, my) = inset;
    let boxes = [
        (SeriesLabelPosition::UpperRight, 1.0 - mx - w, 1.0 - my - h),
        (SeriesLabelPosition::UpperLeft, mx, 1.0 - my - h),
        (SeriesLabelPosition::LowerRight, 1.0 - mx - w, my),
        (SeriesLabelPosition::LowerLeft, mx, my),
    ];
    let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
    for (k, (pos, x, y)) in boxes.into_iter().enumerate() {
        if upper_only && k >= 2 {
            break;
        }
        let count = occ
            .iter()
            .filter(|q| {
                q.0 >= x - LEGEND_CLEARANCE
                    && q.0 <= x + w + LEGEND_CLEARANCE
                    && q.1 >= y - LEGEND_CLEARANCE
                    && q.1 <= y + h + LEGEND_CLEARANCE
            })
            .count();
        if count < best.1 {
            best = (pos, count);
        }
    }
    best
}

/// The legend entries of a panel.
pub(super) fn legend_labels(p: &Panel) -> Vec<&str> {
    p.layers
        .iter()
        .filter_map(|l| match l {
            Layer::Line { label, .. }
            | Layer::Points { label, .. }
            | Layer::Band { label, .. }
            | Layer::Span { label, .. } => label.as_deref(),
            Layer::Key { label, .. } => Some(label.as_str()),
            _ => None,
        })
        .collect()
}
/// Where the legend goes, and the y scale raised so that everything drawn
/// lies below it when every corner is taken.
pub(super) fn place_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    xs: &Scale,
    mut ys: Scale,
    labels: &[&str],
    (x_area, y_area, caption_h): (u32, u32, u32),
) -> (SeriesLabelPosition, Scale) {
    let (aw, ah) = area.dim_in_pixel();
    let plot_w =
        (aw as f64 - CHART_MARGIN_PX as f64 - CHART_MARGIN_RIGHT_PX as f64 - y_area as f64)
            .max(MIN_PLOT_SIDE_PX);
    let plot_h = (ah as f64 - 2.0 * CHART_MARGIN_PX as f64 - x_area as f64 - caption_h as f64)
        .max(MIN_PLOT_SIDE_PX);
    let label_w = labels
        .iter()
        .map(|l| text_width(area, l, LEGEND_PX))
        .max()
        .unwrap_or(0) as f64;
    let legend_px = (
        label_w + LEGEND_SYMBOL_AREA_PX + 2.0 * LEGEND_PADDING_PX as f64,
        labels.len() as f64 * LEGEND_PX as f64 * LEGEND_LINE_HEIGHT
            + 2.0 * LEGEND_PADDING_PX as f64,
    );
    let size = (legend_px.0 / plot_w, legend_px.1 / plot_h);
    let inset = (LEGEND_INSET_PX / plot_w, LEGEND_INSET_PX / plot_h);
    let span_text_h = (TICK_PX as f64 + SPAN_TEXT_ROOM_PX) / plot_h;
    let mut corner = SeriesLabelPosition::UpperRight;
    if !labels.is_empty() {
        let occ = occupancy(p, (xs.lo, xs.hi, ys.lo, ys.hi), span_text_h);
        let (best, count) = legend_corner(&occ, size, inset, false);
        corner = best;
        let room = size.1 + 2.0 * inset.1 + LEGEND_CLEARANCE;
        if count > 0 && p.y.range.is_none() && room < MAX_LEGEND_ROOM {
            // Raise the top so that everything drawn lies below the legend.
            let top = occ.iter().map(|q| q.1).fold(0.0f64, f64::max).min(1.0);
            let data_top = ys.lo + top * (ys.hi - ys.lo);
            let hi = ys.lo + (data_top - ys.lo) / (1.0 - room);
            if hi > ys.hi {
                ys = scale_from(ys.lo, hi, ys.log);
                let occ = occupancy(p, (xs.lo, xs.hi, ys.lo, ys.hi), span_text_h);
                corner = legend_corner(&occ, size, inset, true).0;
            }
        }
    }
    (corner, ys)
}

/// A legend laid out in a strip: its columns (the indices of each one's
/// entries, and its width), and the strip's height, pixels.
pub(super) struct LegendStrip {
    pub columns: Vec<(Vec<usize>, u32)>,
    pub height: u32,
}

/// The fewest rows of legend `entries` whose columns fit in `width` pixels
/// side by side (one column when even one entry is wider).
pub(super) fn legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(&Layer, &str)],
    width: u32,
) -> LegendStrip {
    let entry_w: Vec<u32> = entries
        .iter()
        .map(|(_, label)| {
            text_width(area, label, LEGEND_PX) + LEGEND_SYMBOL_AREA_PX as u32 + LEGEND_PADDING_PX
        })
        .collect();
    let n = entry_w.len().max(1);
    let columns_of = |rows: usize| -> Vec<(Vec<usize>, u32)> {
        (0..entry_w.len())
            .collect::<Vec<_>>()
            .chunks(rows)
            .map(|c| {
                let w = c.iter().map(|&k| entry_w[k]).max().unwrap_or(0);
                (c.to_vec(), w + LEGEND_PADDING_PX)
            })
            .collect()
    };
    let rows = (1..=n)
        .find(|&rows| columns_of(rows).iter().map(|c| c.1).sum::<u32>() <= width)
        .unwrap_or(n);
    let height = rows as f64 * LEGEND_PX as f64 * LEGEND_LINE_HEIGHT
        + 2.0 * (LEGEND_PADDING_PX as f64 + LEGEND_INSET_PX);
    LegendStrip {
        columns: columns_of(rows),
        height: height.ceil() as u32,
    }
}

/// The legend `entries` in the strip `area` under the charts: a borderless
/// box per column, left to right from the charts' left margin.
pub(super) fn draw_legend_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(&Layer, &str)],
) -> Result<(), DrawError> {
    let (w, _) = area.dim_in_pixel();
    let width = w.saturating_sub(CHART_MARGIN_PX + CHART_MARGIN_RIGHT_PX);
    let strip = legend_strip(area, entries, width);
    let (_, mut rest) = area.split_horizontally(CHART_MARGIN_PX);
    for (columns, width) in &strip.columns {
        let (room, _) = rest.dim_in_pixel();
        let (column, right) = rest.split_horizontally((*width).min(room));
        let unit = scale_from(0.0, 1.0, false);
        let mut chart = ChartBuilder::on(&column).build_cartesian_2d(unit.coord(), unit.coord())?;
        let mine: Vec<_> = columns.iter().map(|&k| entries[k]).collect();
        register_keys(&mut chart, &mine)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .margin(LEGEND_PADDING_PX)
            .label_font((FONT, LEGEND_PX))
            .background_style(WHITE)
            .border_style(TRANSPARENT)
            .draw()?;
        rest = right;
    }
    Ok(())
}
