//! A small figure description (panels of layers in data coordinates) and its
//! rendering with plotters on any backend.
//!
//! The figure builders only describe what to draw; this module picks the
//! ranges and ticks, maps log axes, clips every element to the plotting area
//! (plotters itself clamps out-of-range coordinates onto the border, which
//! would distort lines), places the legend in the emptiest corner and writes
//! the notes under the charts.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::element::{DashedPathElement, EmptyElement};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The font family registered at start (DejaVu Sans).
pub(crate) const FONT: &str = "sans-serif";
const TITLE_PX: u32 = 30;
const CAPTION_PX: u32 = 22;
const AXIS_DESC_PX: u32 = 22;
const TICK_PX: u32 = 18;
const LEGEND_PX: u32 = 17;
const NOTE_PX: u32 = 18;
const MESSAGE_PX: u32 = 22;
/// Colour of what is missing and why (notes and messages in a chart): the
/// README reserves red for that.
const MISSING_COLOR: RGBColor = RGBColor(170, 20, 20);
/// Colour of the explanatory notes (what is drawn, and how).
const NOTE_COLOR: RGBColor = RGBColor(70, 70, 70);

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
            headroom: 0.08,
            footroom: 0.03,
            layers: Vec::new(),
            message: None,
        }
    }

    pub fn push(&mut self, layer: Layer) {
        self.layers.push(layer);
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
}

impl Figure {
    pub fn new(title: impl Into<String>, panels: Vec<Panel>) -> Self {
        Figure {
            title: title.into(),
            panels,
            widths: Vec::new(),
            missing: Vec::new(),
            notes: Vec::new(),
        }
    }
}

/// An axis in plotting coordinates (log10 of the data on log axes) with our
/// own tick positions: major ticks carry labels, minor ones the light grid.
#[derive(Clone)]
struct Ticked {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = (value - self.lo) / (self.hi - self.lo);
        let px = limit.0 as f64 + f * (limit.1 - limit.0) as f64;
        px.round().clamp(-1e6, 1e6) as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

/// Ticks of an axis and how to label them.
struct Scale {
    lo: f64,
    hi: f64,
    log: bool,
    major: Vec<f64>,
    minor: Vec<f64>,
    decimals: usize,
    /// Log axis labelled with plain decimals (0.001 … 10⁴) rather than powers.
    plain: bool,
}

impl Scale {
    fn coord(&self) -> Ticked {
        Ticked {
            lo: self.lo,
            hi: self.hi,
            major: self.major.clone(),
            minor: self.minor.clone(),
        }
    }

    fn label(&self, v: f64) -> String {
        if self.log {
            log_label(v, self.plain)
        } else {
            linear_label(v, self.decimals)
        }
    }
}

const SUPERSCRIPTS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];

/// An integer as superscript characters.
pub(crate) fn superscript(k: i32) -> String {
    let mut s = String::new();
    if k < 0 {
        s.push('⁻');
    }
    for c in k.unsigned_abs().to_string().chars() {
        s.push(SUPERSCRIPTS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// A value in scientific notation with `sig` significant digits, e.g. 6.76·10⁸.
pub(crate) fn sci(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if (-3..=3).contains(&e) {
        return trim(&format!("{:.*}", (sig as i32 - 1 - e).max(0) as usize, v));
    }
    let mut m = v / 10f64.powi(e);
    let mut e = e;
    let digits = sig.saturating_sub(1);
    let mut ms = format!("{m:.digits$}");
    if ms.trim_start_matches('-').starts_with("10") {
        m /= 10.0;
        e += 1;
        ms = format!("{m:.digits$}");
    }
    let ms = trim(&ms);
    if ms == "1" {
        format!("10{}", superscript(e))
    } else if ms == "-1" {
        format!("−10{}", superscript(e))
    } else {
        format!("{ms}·10{}", superscript(e))
    }
}

fn trim(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

fn log_label(v: f64, plain: bool) -> String {
    // Three significant digits, trailing zeros dropped (ticks are 1, 2, 5 ×
    // 10^k, or nice linear steps such as 15 or 2.5 on a short log axis).
    let sig3 = |x: f64| {
        let decimals = (2.0 - (x.log10() + 1e-9).floor()).max(0.0) as usize;
        trim(&format!("{x:.decimals$}"))
    };
    if plain {
        return sig3(10f64.powf(v));
    }
    let k = v.round();
    if (v - k).abs() < 1e-6 {
        return format!("10{}", superscript(k as i32));
    }
    let e = (v + 1e-9).floor();
    format!("{}·10{}", sig3(10f64.powf(v - e)), superscript(e as i32))
}

fn linear_label(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    // No "-0".
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return format!("{:.decimals$}", 0.0);
    }
    s.replace('-', "−")
}

/// Nice linear ticks over [lo, hi]: (major, minor, decimals).
fn linear_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>, usize) {
    let span = hi - lo;
    let raw = span / 7.0;
    let mag = 10f64.powf(raw.log10().floor());
    let (m, sub) = [(1.0, 5.0), (2.0, 4.0), (2.5, 5.0), (5.0, 5.0), (10.0, 5.0)]
        .into_iter()
        .find(|(m, _)| m * mag >= raw * 0.999)
        .unwrap_or((10.0, 5.0));
    let step = m * mag;
    let decimals = (-(step.log10().floor()) as i32 + i32::from(m == 2.5)).max(0) as usize;
    let ticks = |step: f64| -> Vec<f64> {
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        (first..=last).map(|k| k as f64 * step).collect()
    };
    (ticks(step), ticks(step / sub), decimals)
}

/// Log ticks over [lo, hi] (in log10): (major, minor).
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (a, b) = (lo.floor() as i32, hi.ceil() as i32);
    let mut minor = Vec::new();
    for k in a..=b {
        for m in 1..10 {
            let v = (m as f64).log10() + k as f64;
            if v >= lo - 1e-9 && v <= hi + 1e-9 {
                minor.push(v);
            }
        }
    }
    let decades: Vec<f64> = (a..=b)
        .map(f64::from)
        .filter(|v| *v >= lo - 1e-9 && *v <= hi + 1e-9)
        .collect();
    let major = if hi - lo > 3.0 && decades.len() >= 2 {
        let every = decades.len().div_ceil(9).max(1);
        decades.into_iter().step_by(every).collect()
    } else {
        // Three decades or less: label 1, 2, 5 × 10^k.
        let mut v = Vec::new();
        for k in a..=b {
            for m in [1.0f64, 2.0, 5.0] {
                let x = m.log10() + k as f64;
                if x >= lo - 1e-9 && x <= hi + 1e-9 {
                    v.push(x);
                }
            }
        }
        if v.len() < 3 {
            // Less than a decade or so: nice linear ticks of the data
            // (12, 14, … or 15, 20, 25), placed on the log scale.
            let (major, fine, _) = linear_ticks(10f64.powf(lo), 10f64.powf(hi));
            let to_log = |t: Vec<f64>| t.into_iter().filter(|x| *x > 0.0).map(f64::log10).collect();
            return (to_log(major), to_log(fine));
        }
        v
    };
    (major, minor)
}

fn scale_of(axis: &Axis, values: Vec<f64>, foot: f64, head: f64) -> Scale {
    let (lo, hi) = match axis.range {
        Some((lo, hi)) => (
            axis.to_axis(lo).unwrap_or(0.0),
            axis.to_axis(hi).unwrap_or(1.0),
        ),
        None => {
            let mut lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let mut hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if !(lo.is_finite() && hi.is_finite()) {
                // Nothing to show: [0, 1] (1 to 10 on a log axis).
                (lo, hi) = (0.0, 1.0);
            }
            if axis.include_zero && !axis.log {
                lo = lo.min(0.0);
                hi = hi.max(0.0);
            }
            if hi - lo <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
                let d = if axis.log {
                    0.5
                } else {
                    (lo.abs() * 0.1).max(1e-3)
                };
                (lo, hi) = (lo - d, hi + d);
            }
            let span = hi - lo;
            let below = if axis.include_zero && !axis.log && lo == 0.0 {
                0.0
            } else {
                foot
            };
            (lo - below * span, hi + head * span)
        }
    };
    scale_from(lo, hi, axis.log)
}

/// The scale of an axis over [lo, hi] (log10 units on a log axis).
fn scale_from(lo: f64, hi: f64, log: bool) -> Scale {
    let (lo, hi) = if hi > lo { (lo, hi) } else { (lo, lo + 1.0) };
    if log {
        let (major, minor) = log_ticks(lo, hi);
        let plain = major
            .iter()
            .all(|&v| (-3.0 - 1e-9..=4.0 + 1e-9).contains(&v));
        Scale {
            lo,
            hi,
            log: true,
            major,
            minor,
            decimals: 0,
            plain,
        }
    } else {
        let (major, minor, decimals) = linear_ticks(lo, hi);
        Scale {
            lo,
            hi,
            log: false,
            major,
            minor,
            decimals,
            plain: false,
        }
    }
}

/// Data values of a panel along x (`true`) or y, in axis coordinates.
fn values(panel: &Panel, along_x: bool) -> Vec<f64> {
    let axis = if along_x { &panel.x } else { &panel.y };
    let mut v = Vec::new();
    let mut push = |x: f64| {
        if let Some(a) = axis.to_axis(x) {
            v.push(a);
        }
    };
    for l in &panel.layers {
        match l {
            Layer::Line { ranged: false, .. } => {}
            Layer::Line { points, .. } | Layer::Points { points, .. } => {
                for &(x, y) in points {
                    if x.is_finite() && y.is_finite() {
                        push(if along_x { x } else { y });
                    }
                }
            }
            Layer::ErrorBars { bars, .. } => {
                for &(x, y, lo, hi) in bars {
                    if along_x {
                        push(x);
                    } else {
                        push(y);
                        push(lo);
                        push(hi);
                    }
                }
            }
            Layer::Band { rows, .. } => {
                for &(x, lo, hi) in rows {
                    if along_x {
                        push(x);
                    } else {
                        push(lo);
                        push(hi);
                    }
                }
            }
            Layer::HLine { y, .. } if !along_x => push(*y),
            _ => {}
        }
    }
    v
}

type Rect = (f64, f64, f64, f64);

/// Clip a polyline (axis coordinates, None breaks it) to a rectangle
/// (Liang–Barsky per segment); returns the visible pieces.
fn clip_polyline(points: &[Option<(f64, f64)>], r: Rect) -> Vec<Vec<(f64, f64)>> {
    let (x0, x1, y0, y1) = r;
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let inside = |p: (f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let flush = |cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    if points.len() == 1 {
        return Vec::new();
    }
    for w in points.windows(2) {
        let (Some(a), Some(b)) = (w[0], w[1]) else {
            flush(&mut cur, &mut out);
            continue;
        };
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - x0),
            (dx, x1 - a.0),
            (-dy, a.1 - y0),
            (dy, y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                    break;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !visible || t0 > t1 {
            flush(&mut cur, &mut out);
            continue;
        }
        let pa = (a.0 + t0 * dx, a.1 + t0 * dy);
        let pb = (a.0 + t1 * dx, a.1 + t1 * dy);
        if cur.is_empty() || t0 > 0.0 || !inside(a) {
            flush(&mut cur, &mut out);
            cur.push(pa);
        }
        cur.push(pb);
        if t1 < 1.0 {
            flush(&mut cur, &mut out);
        }
    }
    flush(&mut cur, &mut out);
    out
}

/// Clip a polygon to a rectangle (Sutherland–Hodgman).
fn clip_polygon(poly: &[(f64, f64)], r: Rect) -> Vec<(f64, f64)> {
    let (x0, x1, y0, y1) = r;
    let mut pts = poly.to_vec();
    type Edge = (
        fn((f64, f64), f64) -> bool,
        fn((f64, f64), (f64, f64), f64) -> (f64, f64),
        f64,
    );
    let ix = |a: (f64, f64), b: (f64, f64), x: f64| {
        let t = (x - a.0) / (b.0 - a.0);
        (x, a.1 + t * (b.1 - a.1))
    };
    let iy = |a: (f64, f64), b: (f64, f64), y: f64| {
        let t = (y - a.1) / (b.1 - a.1);
        (a.0 + t * (b.0 - a.0), y)
    };
    let edges: [Edge; 4] = [
        (|p, v| p.0 >= v, ix, x0),
        (|p, v| p.0 <= v, ix, x1),
        (|p, v| p.1 >= v, iy, y0),
        (|p, v| p.1 <= v, iy, y1),
    ];
    for (inside, cut, v) in edges {
        if pts.is_empty() {
            break;
        }
        let input = std::mem::take(&mut pts);
        let mut prev = *input.last().unwrap_or(&(0.0, 0.0));
        for &p in &input {
            if inside(p, v) {
                if !inside(prev, v) {
                    pts.push(cut(prev, p, v));
                }
                pts.push(p);
            } else if inside(prev, v) {
                pts.push(cut(prev, p, v));
            }
            prev = p;
        }
    }
    pts
}

/// Rough pixel width of a text (for layout decisions before drawing).
fn text_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, px: u32) -> u32 {
    area.estimate_text_size(text, &TextStyle::from((FONT, px).into_font()))
        .map(|s| s.0)
        .unwrap_or((text.chars().count() as f64 * px as f64 * 0.6) as u32)
}

/// Split `text` into lines no wider than `width` pixels.
fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    px: u32,
    width: u32,
) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for word in text.split_whitespace() {
        let candidate = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if !cur.is_empty() && text_width(area, &candidate, px) > width {
            lines.push(std::mem::replace(&mut cur, word.to_string()));
        } else {
            cur = candidate;
        }
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// Draw a title centred in a strip at the top of `area`, shrinking the font
/// (down to 60 %) and then wrapping it to two lines to fit; returns the rest.
fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, DrawError> {
    let (w, _) = area.dim_in_pixel();
    let room = w.saturating_sub(30);
    let mut px = TITLE_PX;
    while px > TITLE_PX * 6 / 10 && text_width(area, title, px) > room {
        px -= 1;
    }
    let lines = if text_width(area, title, px) > room {
        px = TITLE_PX * 8 / 10;
        wrap(area, title, px, room)
    } else {
        vec![title.to_string()]
    };
    let line_h = px as i32 * 13 / 10;
    let strip = 14 + line_h * lines.len() as i32;
    let (top, rest) = area.split_vertically(strip);
    let style = TextStyle::from((FONT, px).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    for (k, line) in lines.iter().enumerate() {
        top.draw_text(
            line,
            &style,
            (w as i32 / 2, 10 + line_h / 2 + k as i32 * line_h),
        )?;
    }
    Ok(rest)
}

/// Draw a figure on a root area.
pub(crate) fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<(), DrawError> {
    root.fill(&WHITE)?;
    let body = draw_title(root, &fig.title)?;
    let (w, h) = body.dim_in_pixel();
    let mut lines = Vec::new();
    let tagged = (fig.missing.iter().map(|n| (n, MISSING_COLOR)))
        .chain(fig.notes.iter().map(|n| (n, NOTE_COLOR)));
    for (n, color) in tagged {
        let wrapped = wrap(&body, &format!("• {n}"), NOTE_PX, w.saturating_sub(40));
        lines.extend(wrapped.into_iter().map(|l| (l, color)));
    }
    let max_lines = 6;
    if lines.len() > max_lines {
        lines.truncate(max_lines);
        if let Some((l, _)) = lines.last_mut() {
            l.push_str(" …");
        }
    }
    let charts = if lines.is_empty() {
        body
    } else {
        let strip = (lines.len() as u32 * (NOTE_PX + 6) + 12).min(h / 3);
        let (charts, notes) = body.split_vertically(h - strip);
        for (k, (line, color)) in lines.iter().enumerate() {
            let style = TextStyle::from((FONT, NOTE_PX).into_font()).color(color);
            notes.draw_text(line, &style, (24, 4 + k as i32 * (NOTE_PX as i32 + 6)))?;
        }
        charts
    };
    let n = fig.panels.len().max(1);
    let widths: Vec<f64> = if fig.widths.len() == n {
        fig.widths.clone()
    } else {
        vec![1.0; n]
    };
    let total: f64 = widths.iter().sum();
    let (cw, _) = charts.dim_in_pixel();
    let mut rest = charts;
    for (k, panel) in fig.panels.iter().enumerate() {
        if k + 1 == fig.panels.len() {
            draw_panel(&rest, panel)?;
            break;
        }
        let px = (cw as f64 * widths[k] / total).round() as i32;
        let (left, right) = rest.split_horizontally(px);
        draw_panel(&left, panel)?;
        rest = right;
    }
    Ok(())
}

/// The legend symbol of a line and/or a marker: a closure for
/// `SeriesAnno::legend` (a macro, so that the element's type stays concrete
/// and borrows the backend's lifetime).
macro_rules! key_element {
    ($stroke:expr, $marker:expr) => {{
        let stroke: Option<Stroke> = $stroke;
        let marker: Option<(RGBColor, u32, bool)> = $marker;
        let line = stroke.map(|s| {
            // Faint lines get a legend symbol one can see.
            let color = if s.color.3 < 0.6 {
                s.color.mix(0.6 / s.color.3.max(0.05))
            } else {
                s.color
            };
            let style = ShapeStyle {
                color,
                filled: false,
                stroke_width: s.width.max(2),
            };
            (style, s.dashed)
        });
        move |(x, y): (i32, i32)| {
            let (style, dashed) = line.unwrap_or((TRANSPARENT.stroke_width(0), false));
            let (a, b) = if dashed {
                ((0, 8), (14, 22))
            } else {
                ((0, 11), (11, 22))
            };
            let (mstyle, r) = match marker {
                Some((c, r, true)) => (c.filled(), r.max(4)),
                Some((c, r, false)) => (c.stroke_width(2), r.max(4)),
                None => (TRANSPARENT.filled(), 0),
            };
            EmptyElement::at((x, y))
                + PathElement::new(vec![(a.0, 0), (a.1, 0)], style)
                + PathElement::new(vec![(b.0, 0), (b.1, 0)], style)
                + Circle::new((11, 0), r, mstyle)
        }
    }};
}

/// Margin of the legend box from the plotting area's edges (plotters' value).
const LEGEND_INSET: f64 = 5.0;
const LEGEND_MARGIN: u32 = 10;

/// Where the drawn things are, in the plotting area's unit square (y up):
/// line vertices and points along lines, markers, error bars, span texts.
fn occupancy(p: &Panel, rect: Rect, span_text_h: f64) -> Vec<(f64, f64)> {
    let to =
        |pt: (f64, f64)| -> Option<(f64, f64)> { Some((p.x.to_axis(pt.0)?, p.y.to_axis(pt.1)?)) };
    let norm = |q: (f64, f64)| {
        (
            (q.0 - rect.0) / (rect.1 - rect.0),
            (q.1 - rect.2) / (rect.3 - rect.2),
        )
    };
    let inside = |q: (f64, f64)| q.0 >= rect.0 && q.0 <= rect.1 && q.1 >= rect.2 && q.1 <= rect.3;
    let mut occ = Vec::new();
    for l in &p.layers {
        match l {
            Layer::Line { points, .. } => {
                let pts: Vec<Option<(f64, f64)>> = points.iter().map(|&q| to(q)).collect();
                for piece in clip_polyline(&pts, rect) {
                    for w in piece.windows(2) {
                        let (a, b) = (norm(w[0]), norm(w[1]));
                        let steps = (((b.0 - a.0).abs() + (b.1 - a.1).abs()) * 100.0)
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
                        .filter_map(|&q| to(q))
                        .filter(|&q| inside(q))
                        .map(norm),
                );
            }
            Layer::ErrorBars { bars, .. } => {
                for &(x, _, lo, hi) in bars {
                    for y in [lo, hi] {
                        if let Some(q) = to((x, y)) {
                            let q = (q.0, q.1.clamp(rect.2, rect.3));
                            if inside(q) {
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
                    for k in 0..20 {
                        occ.push((mid, span_text_h * k as f64 / 20.0));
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
    let pad = 0.01;
    let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
    for (k, (pos, x, y)) in boxes.into_iter().enumerate() {
        if upper_only && k >= 2 {
            break;
        }
        let count = occ
            .iter()
            .filter(|q| {
                q.0 >= x - pad && q.0 <= x + w + pad && q.1 >= y - pad && q.1 <= y + h + pad
            })
            .count();
        if count < best.1 {
            best = (pos, count);
        }
    }
    best
}

/// The legend entries of a panel.
fn legend_labels(p: &Panel) -> Vec<&str> {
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

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
) -> Result<(), DrawError> {
    let xs = scale_of(&p.x, values(p, true), 0.02, 0.02);
    let ys = scale_of(&p.y, values(p, false), p.footroom, p.headroom);
    let y_area = |ys: &Scale| {
        ys.major
            .iter()
            .map(|&v| text_width(area, &ys.label(v), TICK_PX))
            .max()
            .unwrap_or(30)
            + AXIS_DESC_PX
            + 30
    };
    let x_area = TICK_PX + AXIS_DESC_PX + 28;
    let caption_h = match &p.caption {
        Some(c) => {
            area.estimate_text_size(c, &TextStyle::from((FONT, CAPTION_PX).into_font()))?
                .1
                + 10
        }
        None => 0,
    };

    let labels = legend_labels(p);
    let y_area_before = y_area(&ys);
    let (corner, ys) = place_legend(
        area,
        p,
        &xs,
        ys,
        &labels,
        (x_area, y_area_before, caption_h),
    );

    let mut builder = ChartBuilder::on(area);
    builder
        .margin(12)
        .margin_right(28)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area(&ys));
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
        .bold_line_style(RGBColor(218, 218, 218))
        .light_line_style(RGBColor(242, 242, 242))
        .axis_style(RGBColor(90, 90, 90))
        .draw()?;

    let rect: Rect = (xs.lo, xs.hi, ys.lo, ys.hi);
    let span_texts = draw_layers(&mut chart, p, rect)?;
    let legend = (!labels.is_empty()).then_some(corner);
    draw_texts(area, &mut chart, p, rect, span_texts, legend)
}

/// Where the legend goes, and the y scale raised so that everything drawn
/// lies below it when every corner is taken.
fn place_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    xs: &Scale,
    mut ys: Scale,
    labels: &[&str],
    (x_area, y_area, caption_h): (u32, u32, u32),
) -> (SeriesLabelPosition, Scale) {
    let (aw, ah) = area.dim_in_pixel();
    let plot_w = (aw as f64 - 12.0 - 28.0 - y_area as f64).max(50.0);
    let plot_h = (ah as f64 - 24.0 - x_area as f64 - caption_h as f64).max(50.0);
    let label_w = labels
        .iter()
        .map(|l| text_width(area, l, LEGEND_PX))
        .max()
        .unwrap_or(0) as f64;
    let legend_px = (
        label_w + 30.0 + 2.0 * LEGEND_MARGIN as f64,
        labels.len() as f64 * LEGEND_PX as f64 * 1.25 + 2.0 * LEGEND_MARGIN as f64,
    );
    let size = (legend_px.0 / plot_w, legend_px.1 / plot_h);
    let inset = (LEGEND_INSET / plot_w, LEGEND_INSET / plot_h);
    let span_text_h = (TICK_PX as f64 + 10.0) / plot_h;
    let mut corner = SeriesLabelPosition::UpperRight;
    if !labels.is_empty() {
        let occ = occupancy(p, (xs.lo, xs.hi, ys.lo, ys.hi), span_text_h);
        let (best, count) = legend_corner(&occ, size, inset, false);
        corner = best;
        let room = size.1 + 2.0 * inset.1 + 0.01;
        if count > 0 && p.y.range.is_none() && room < 0.6 {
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

/// Every layer of the panel onto its chart: backgrounds first (spans,
/// bands, reference lines), then the rest in the order given, which is also
/// the legend's. Returns the spans' texts (x range and text) to place later.
fn draw_layers<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    rect: Rect,
) -> Result<Vec<(f64, f64, String)>, DrawError> {
    let to =
        |pt: (f64, f64)| -> Option<(f64, f64)> { Some((p.x.to_axis(pt.0)?, p.y.to_axis(pt.1)?)) };
    let inside = |q: (f64, f64)| q.0 >= rect.0 && q.0 <= rect.1 && q.1 >= rect.2 && q.1 <= rect.3;
    let order = |l: &Layer| match l {
        Layer::Span { .. } => 0,
        Layer::Band { .. } => 1,
        Layer::HLine { .. } | Layer::VLine { .. } => 2,
        _ => 3,
    };
    let mut layers: Vec<&Layer> = p.layers.iter().collect();
    layers.sort_by_key(|l| order(l));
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
                let (Some(a), Some(b)) = (p.x.to_axis(*x0), p.x.to_axis(*x1)) else {
                    continue;
                };
                let (a, b) = (a.max(rect.0), b.min(rect.1));
                if b <= a {
                    continue;
                }
                let c = *color;
                let anno = chart.draw_series(std::iter::once(Rectangle::new(
                    [(a, rect.2), (b, rect.3)],
                    c.filled(),
                )))?;
                if let Some(l) = label {
                    anno.label(l.as_str()).legend(move |(x, y)| {
                        Rectangle::new([(x, y - 7), (x + 22, y + 7)], c.filled())
                    });
                }
                if let Some(t) = text {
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
            } => {
                let pts: Vec<Option<(f64, f64)>> = points.iter().map(|&q| to(q)).collect();
                let pieces = clip_polyline(&pts, rect);
                let anno = draw_lines(chart, pieces, stroke)?;
                if let Some(l) = label {
                    let key = key_element!(Some(*stroke), None);
                    anno.label(l.as_str()).legend(key);
                }
            }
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
                let c = *color;
                let (r, filled) = (*radius, *filled);
                let style = if filled {
                    c.filled()
                } else {
                    c.stroke_width(2)
                };
                let pts: Vec<(f64, f64)> = points
                    .iter()
                    .filter_map(|&q| to(q))
                    .filter(|&q| inside(q))
                    .collect();
                let anno = chart.draw_series(pts.into_iter().map(|q| Circle::new(q, r, style)))?;
                if let Some(l) = label {
                    anno.label(l.as_str())
                        .legend(key_element!(None, Some((c, r, filled))));
                }
            }
        }
    }
    Ok(span_texts)
}

/// The spans' texts at the foot of their strip, where they fit; the legend;
/// the panel's message (or "no data").
fn draw_texts<'a, DB: DrawingBackend + 'a>(
    area: &DrawingArea<DB, Shift>,
    chart: &mut Chart<'a, DB>,
    p: &Panel,
    rect: Rect,
    span_texts: Vec<(f64, f64, String)>,
    legend: Option<SeriesLabelPosition>,
) -> Result<(), DrawError> {
    let plot_area = chart.plotting_area();
    let text_style = TextStyle::from((FONT, TICK_PX).into_font())
        .color(&RGBColor(70, 70, 70))
        .pos(Pos::new(HPos::Center, VPos::Bottom));
    for (a, b, t) in span_texts {
        let pa = plot_area.map_coordinate(&(a, rect.2));
        let pb = plot_area.map_coordinate(&(b, rect.2));
        let width = (pb.0 - pa.0).unsigned_abs();
        if text_width(area, &t, TICK_PX) + 8 <= width {
            let mid = (pa.0 + pb.0) / 2;
            let (bx, by) = plot_area.get_base_pixel();
            plot_area
                .strip_coord_spec()
                .draw_text(&t, &text_style, (mid - bx, pa.1 - by - 6))?;
        }
    }

    if let Some(corner) = legend {
        chart
            .configure_series_labels()
            .position(corner)
            .margin(LEGEND_MARGIN)
            .label_font((FONT, LEGEND_PX))
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(140, 140, 140))
            .draw()?;
    }

    let message = p
        .message
        .clone()
        .or_else(|| (!p.has_data()).then(|| "no data".to_string()));
    if let Some(msg) = message {
        let plot_area = chart.plotting_area().strip_coord_spec();
        let (w, h) = plot_area.dim_in_pixel();
        let lines = wrap(&plot_area, &msg, MESSAGE_PX, w.saturating_sub(60).max(100));
        let style = TextStyle::from((FONT, MESSAGE_PX).into_font())
            .color(&MISSING_COLOR)
            .pos(Pos::new(HPos::Center, VPos::Center));
        let n = lines.len() as i32;
        for (k, line) in lines.iter().enumerate() {
            let y = h as i32 / 2 + (k as i32 - (n - 1) / 2) * (MESSAGE_PX as i32 + 8);
            plot_area.draw_text(line, &style, (w as i32 / 2, y))?;
        }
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
        anno.label(l)
            .legend(move |(x, y)| Rectangle::new([(x, y - 7), (x + 22, y + 7)], c.filled()));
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
    let style = color.stroke_width(2);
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
                caps.push(
                    EmptyElement::at((x, end)) + PathElement::new(vec![(-4, 0), (4, 0)], style),
                );
            }
        }
    }
    chart.draw_series(stems)?;
    chart.draw_series(caps)?;
    Ok(())
}

type Chart<'a, DB> = ChartContext<'a, DB, plotters::coord::cartesian::Cartesian2d<Ticked, Ticked>>;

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
                .map(|q| DashedPathElement::new(q, 12, 7, style)),
        )?)
    } else {
        Ok(chart.draw_series(pieces.into_iter().map(|q| PathElement::new(q, style)))?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside() {
        let r = (0.0, 1.0, 0.0, 1.0);
        let line = [Some((-1.0, 0.5)), Some((0.5, 0.5)), Some((2.0, 0.5))];
        let pieces = clip_polyline(&line, r);
        assert_eq!(pieces, vec![vec![(0.0, 0.5), (0.5, 0.5), (1.0, 0.5)]]);
        let out = [Some((0.5, 0.5)), Some((0.5, 3.0)), Some((0.6, 0.5))];
        let pieces = clip_polyline(&out, r);
        assert_eq!(pieces.len(), 2);
        let poly = clip_polygon(&[(-1.0, -1.0), (2.0, -1.0), (2.0, 2.0), (-1.0, 2.0)], r);
        assert_eq!(poly.len(), 4);
    }

    #[test]
    fn labels() {
        assert_eq!(sci(6.761e8, 3), "6.76·10⁸");
        assert_eq!(sci(1e-9, 2), "10⁻⁹");
        assert_eq!(log_label(3.0, false), "10³");
        assert_eq!(log_label(2f64.log10() + 8.0, false), "2·10⁸");
        assert_eq!(log_label(-3.0, true), "0.001");
        assert_eq!(log_label(5f64.log10() - 2.0, true), "0.05");
        assert_eq!(log_label(2.0, true), "100");
        assert_eq!(linear_label(-0.0001, 2), "0.00");
        let (major, minor, d) = linear_ticks(0.5, 0.95);
        assert_eq!((major.len(), minor.len(), d), (5, 23, 1));
        assert_eq!(linear_label(major[4], d), "0.9");
        let (_, _, d) = linear_ticks(0.0, 17.0);
        assert_eq!(d, 1, "2.5 steps need a decimal");
    }

    #[test]
    fn short_log_axes_get_linear_steps_with_their_own_labels() {
        // 12.6 to 27 CPU seconds: 1-2-5 would label 20 alone.
        let (major, _) = log_ticks(12.6f64.log10(), 27f64.log10());
        let labels: Vec<String> = major.iter().map(|&v| log_label(v, true)).collect();
        assert_eq!(labels, ["15", "17.5", "20", "22.5", "25"]);
        assert_eq!(log_label(1.5f64.log10() + 9.0, false), "1.5·10⁹");
        assert_eq!(log_label(2f64.log10() + 9.0, false), "2·10⁹");
        assert_eq!(log_label(-3.0, true), "0.001");
        // Wide axes keep 1, 2, 5 × 10^k.
        let (major, _) = log_ticks(0.0, 2.0);
        assert_eq!(major.len(), 7);
    }
}
