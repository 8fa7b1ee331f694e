//! A small figure description (panels of layers in data coordinates) and its
//! rendering with plotters on any backend.
//!
//! The figure builders only describe what to draw (this file: [`Figure`],
//! [`Panel`], [`Axis`], [`Layer`], [`Stroke`]); the rest of the module picks
//! the ranges and ticks and maps log axes ([`ticks`], with the numbers'
//! labels in [`labels`]), clips every element to the plotting area ([`clip`]:
//! plotters itself clamps out-of-range coordinates onto the border, which
//! would distort lines), places the legend in the emptiest corner
//! ([`legend`]), measures and wraps texts and writes the title and the notes
//! under the charts ([`text`]), and makes the plotters calls: the figure's
//! panels and their charts ([`draw`]), each layer's elements ([`layers`]).
//!
//! The entry point is [`draw_figure`]. The look shared by every part (the
//! font, its sizes, the colours of notes) is defined here; each part's own
//! geometry is named where it is used.

mod clip;
mod draw;
mod labels;
mod layers;
mod legend;
mod text;
mod ticks;

use plotters::prelude::*;

pub(crate) use draw::draw_figure;
#[cfg(test)]
pub(crate) use draw::drawn_y_ranges;
pub(crate) use labels::sci;

/// The font family registered at start (DejaVu Sans).
pub(crate) const FONT: &str = "sans-serif";
/// Font size of the figure's title, pixels (it shrinks to fit: [`text`]).
const TITLE_PX: u32 = 30;
/// Font size of a panel's caption above its chart, pixels.
const CAPTION_PX: u32 = 22;
/// Font size of the axes' descriptions (the quantity and its unit), pixels.
const AXIS_DESC_PX: u32 = 22;
/// Font size of the tick labels, and of the texts at the foot of spans, pixels.
const TICK_PX: u32 = 18;
/// Font size of the legend's entries, pixels.
const LEGEND_PX: u32 = 17;
/// Font size of the notes under the charts, pixels.
const NOTE_PX: u32 = 18;
/// Font size of a message in the middle of a chart (why it is empty), pixels.
const MESSAGE_PX: u32 = 22;
/// Colour of what is missing and why (notes and messages in a chart): the
/// figures reserve red for that.
const MISSING_COLOR: RGBColor = RGBColor(170, 20, 20);
/// Colour of the explanatory notes (what is drawn, and how).
const NOTE_COLOR: RGBColor = RGBColor(70, 70, 70);
/// Width of the outline of a hollow marker (in a chart and in the legend),
/// pixels.
const MARKER_OUTLINE_PX: u32 = 2;
/// Fraction of the y span a panel adds above its data unless its figure says
/// otherwise (room for the legend).
const DEFAULT_HEADROOM: f64 = 0.08;
/// Fraction of the y span a panel adds below its data unless its figure says
/// otherwise.
const DEFAULT_FOOTROOM: f64 = 0.03;

/// A drawing failure, as text (the caller names the file).
#[derive(Debug)]
pub(crate) struct DrawError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

/// How a line is stroked.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Stroke {
    pub color: RGBAColor,
    pub width: u32,
    pub dashed: bool,
}

impl Stroke {
    pub fn solid(color: RGBColor, width: u32) -> Self {
        Stroke {
            color: color.to_rgba(),
            width,
            dashed: false,
        }
    }

    pub fn dashed(color: RGBColor, width: u32) -> Self {
        Stroke {
            dashed: true,
            ..Stroke::solid(color, width)
        }
    }

    pub fn faint(color: RGBColor, alpha: f64, width: u32) -> Self {
        Stroke {
            color: color.mix(alpha),
            width,
            dashed: false,
        }
    }

    /// The plotters style of the stroke (dashes are drawn as separate elements).
    fn style(&self) -> ShapeStyle {
        ShapeStyle {
            color: self.color,
            filled: false,
            stroke_width: self.width,
        }
    }
}

/// One thing drawn in a panel, in data coordinates.
#[derive(Clone, Debug)]
pub(crate) enum Layer {
    /// A polyline; non-finite points (or non-positive on a log axis) break it.
    Line {
        points: Vec<(f64, f64)>,
        stroke: Stroke,
        label: Option<String>,
        /// Whether the line takes part in the automatic axis ranges.
        ranged: bool,
    },
    /// Markers (filled circles, or hollow ones).
    Points {
        points: Vec<(f64, f64)>,
        color: RGBColor,
        radius: u32,
        filled: bool,
        label: Option<String>,
    },
    /// Vertical error bars: (x, y, y_low, y_high).
    ErrorBars {
        bars: Vec<(f64, f64, f64, f64)>,
        color: RGBAColor,
    },
    /// A filled band between two curves: (x, low, high).
    Band {
        rows: Vec<(f64, f64, f64)>,
        color: RGBAColor,
        label: Option<String>,
    },
    /// A shaded vertical strip over the whole height, with an optional text
    /// at its foot (drawn only where it fits) and a legend entry.
    Span {
        x0: f64,
        x1: f64,
        color: RGBAColor,
        text: Option<String>,
        label: Option<String>,
    },
    /// A vertical line over the whole height.
    VLine { x: f64, stroke: Stroke },
    /// A horizontal line over the whole width.
    HLine { y: f64, stroke: Stroke },
    /// A legend entry only: a line, a marker or both.
    Key {
        label: String,
        stroke: Option<Stroke>,
        /// Colour, radius, filled.
        marker: Option<(RGBColor, u32, bool)>,
    },
}

impl Layer {
    /// A line that takes part in the automatic ranges.
    pub fn line(points: Vec<(f64, f64)>, stroke: Stroke, label: Option<String>) -> Self {
        Layer::Line {
            points,
            stroke,
            label,
            ranged: true,
        }
    }

    /// A line drawn within the ranges the other layers set (a model curve
    /// that runs far beyond the data, say).
    pub fn guide(points: Vec<(f64, f64)>, stroke: Stroke, label: Option<String>) -> Self {
        Layer::Line {
            points,
            stroke,
            label,
            ranged: false,
        }
    }

    /// Filled markers.
    pub fn points(
        points: Vec<(f64, f64)>,
        color: RGBColor,
        radius: u32,
        label: Option<String>,
    ) -> Self {
        Layer::Points {
            points,
            color,
            radius,
            filled: true,
            label,
        }
    }

    /// Hollow markers.
    pub fn hollow(
        points: Vec<(f64, f64)>,
        color: RGBColor,
        radius: u32,
        label: Option<String>,
    ) -> Self {
        Layer::Points {
            points,
            color,
            radius,
            filled: false,
            label,
        }
    }
}

/// An axis: its label (with units), log or linear, and optionally a fixed range.
#[derive(Clone, Debug, Default)]
pub(crate) struct Axis {
    pub label: String,
    pub log: bool,
    /// Fixed range in data units; otherwise from the data.
    pub range: Option<(f64, f64)>,
    /// Extend the automatic range to include zero (linear axes).
    pub include_zero: bool,
}

impl Axis {
    pub fn linear(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            ..Default::default()
        }
    }

    pub fn log(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            log: true,
            ..Default::default()
        }
    }

    pub fn with_zero(mut self) -> Self {
        self.include_zero = true;
        self
    }

    pub fn with_range(mut self, lo: f64, hi: f64) -> Self {
        if lo.is_finite() && hi.is_finite() && hi > lo && (!self.log || lo > 0.0) {
            self.range = Some((lo, hi));
        }
        self
    }

    /// A data value in plotting coordinates (log10 on a log axis); `None`
    /// where it cannot be drawn (not finite, or not positive on a log axis).
    fn to_axis(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        if self.log {
            (v > 0.0).then(|| v.log10())
        } else {
            Some(v)
        }
    }
}

/// Where a figure's legends go.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum LegendPlace {
    /// Each panel's inside its chart, in the corner that covers the fewest
    /// drawn things; the top of an automatic y range is raised when every
    /// corner covers some (for short legends).
    Corner,
    /// One legend of every panel's entries (each label once) in a strip
    /// under the charts, in as few rows as fit: the y ranges span the data
    /// alone (for long legends, which a raised top would squash the data
    /// under).
    Below,
}

/// One chart.
#[derive(Clone, Debug)]
pub(crate) struct Panel {
    pub caption: Option<String>,
    pub x: Axis,
    pub y: Axis,
    /// Fraction of the y span added above the data (room for the legend).
    pub headroom: f64,
    /// Fraction of the y span added below the data.
    pub footroom: f64,
    pub layers: Vec<Layer>,
    /// A message in the middle of the chart (e.g. why it is empty).
    pub message: Option<String>,
}

impl Panel {
    pub fn new(x: Axis, y: Axis) -> Self {
        Panel {
            caption: None,
            x,
            y,
            headroom: DEFAULT_HEADROOM,
            footroom: DEFAULT_FOOTROOM,
            layers: Vec::new(),
            message: None,
        }
    }

    pub fn push(&mut self, layer: Layer) {
        self.layers.push(layer);
    }

    /// A point in data coordinates in plotting coordinates, if it can be drawn.
    fn to_plot(&self, (x, y): (f64, f64)) -> Option<(f64, f64)> {
        Some((self.x.to_axis(x)?, self.y.to_axis(y)?))
    }

    /// Whether anything with data is drawn.
    pub fn has_data(&self) -> bool {
        self.layers.iter().any(|l| match l {
            Layer::Line { points, .. } | Layer::Points { points, .. } => {
                points.iter().any(|p| p.0.is_finite() && p.1.is_finite())
            }
            Layer::ErrorBars { bars, .. } => !bars.is_empty(),
            Layer::Band { rows, .. } => !rows.is_empty(),
            _ => false,
        })
    }
}

/// A whole figure: a title, panels side by side, notes underneath.
#[derive(Clone, Debug)]
pub(crate) struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
    /// Relative widths of the panels (equal when empty).
    pub widths: Vec<f64>,
    /// Shown in red under the charts: what is missing and why.
    pub missing: Vec<String>,
    /// Shown in grey under them: how to read what is drawn.
    pub notes: Vec<String>,
    /// Where the legends go.
    pub legend: LegendPlace,
}

impl Figure {
    pub fn new(title: impl Into<String>, panels: Vec<Panel>) -> Self {
        Figure {
            title: title.into(),
            panels,
            widths: Vec::new(),
            missing: Vec::new(),
            notes: Vec::new(),
            legend: LegendPlace::Corner,
        }
    }
}
