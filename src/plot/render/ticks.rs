//! An axis's range and ticks: the range from the data (with room above and
//! below) or fixed, nice linear ticks, decades or 1-2-5 ticks on log axes,
//! and the coordinate plotters maps with them.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

use super::labels::{linear_label, log_label};
use super::{Axis, Layer, Panel};

/// How many major ticks a linear axis aims at (its step is the first nice
/// step at least the span over this).
const TARGET_MAJOR_TICKS: f64 = 7.0;
/// The nice linear steps (times a power of ten) and how many minor intervals
/// each major one is cut into.
const NICE_STEPS: [(f64, f64); 5] = [(1.0, 5.0), (2.0, 4.0), (2.5, 5.0), (5.0, 5.0), (10.0, 5.0)];
/// Relative slack when a nice step is compared with the raw one.
const NICE_STEP_SLACK: f64 = 0.999;
/// Slack, in log10 units (or in ticks), for a tick at the very end of a range.
pub(super) const TICK_SLACK: f64 = 1e-9;
/// A log axis longer than this many decades is labelled at decades only.
const DECADES_FOR_DECADE_LABELS: f64 = 3.0;
/// At most this many decades carry labels (every second, third… beyond).
const MAX_DECADE_LABELS: usize = 9;
/// A log axis with fewer 1-2-5 ticks than this gets nice linear ones.
const MIN_LOG_LABELS: usize = 3;
/// The decades (log10) whose values are labelled as plain decimals
/// (0.001 … 10⁴) rather than powers, when every major tick is in them.
const PLAIN_LOG_DECADES: (f64, f64) = (-3.0, 4.0);
/// Padding of the x range on each side, a fraction of the data's span.
pub(super) const X_PADDING: f64 = 0.02;
/// A span this small against its values (relative) counts as none.
const DEGENERATE_SPAN: f64 = 1e-12;
/// The half-width, in decades, given to a log axis whose data have no span.
const DEGENERATE_LOG_HALF_WIDTH: f64 = 0.5;
/// The half-width given to a linear axis whose data have no span: this
/// fraction of the value, and at least [`DEGENERATE_MIN_HALF_WIDTH`].
const DEGENERATE_LINEAR_FRACTION: f64 = 0.1;
/// The least half-width given to a linear axis whose data have no span.
const DEGENERATE_MIN_HALF_WIDTH: f64 = 1e-3;
/// Pixel coordinates are clamped to ± this (far outside any picture), so a
/// value off the axis cannot overflow an i32.
const PIXEL_CLAMP: f64 = 1e6;

/// An axis in plotting coordinates (log10 of the data on log axes) with our
/// own tick positions: major ticks carry labels, minor ones the light grid.
#[derive(Clone)]
pub(super) struct Ticked {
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
        px.round().clamp(-PIXEL_CLAMP, PIXEL_CLAMP) as i32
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
pub(super) struct Scale {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
    pub major: Vec<f64>,
    minor: Vec<f64>,
    decimals: usize,
    /// Log axis labelled with plain decimals (0.001 … 10⁴) rather than powers.
    plain: bool,
}

impl Scale {
    /// The coordinate plotters maps with.
    pub fn coord(&self) -> Ticked {
        Ticked {
            lo: self.lo,
            hi: self.hi,
            major: self.major.clone(),
            minor: self.minor.clone(),
        }
    }

    /// The label of a tick at `v` (plotting coordinates).
    pub fn label(&self, v: f64) -> String {
        if self.log {
            log_label(v, self.plain)
        } else {
            linear_label(v, self.decimals)
        }
    }
}

/// Nice linear ticks over [lo, hi]: (major, minor, decimals).
pub(super) fn linear_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>, usize) {
    let span = hi - lo;
    let raw = span / TARGET_MAJOR_TICKS;
    let mag = 10f64.powf(raw.log10().floor());
    let (m, sub) = NICE_STEPS
        .into_iter()
        .find(|(m, _)| m * mag >= raw * NICE_STEP_SLACK)
        .unwrap_or(NICE_STEPS[NICE_STEPS.len() - 1]);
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
pub(super) fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (a, b) = (lo.floor() as i32, hi.ceil() as i32);
    let mut minor = Vec::new();
    for k in a..=b {
        for m in 1..10 {
            let v = (m as f64).log10() + k as f64;
            if v >= lo - TICK_SLACK && v <= hi + TICK_SLACK {
                minor.push(v);
            }
        }
    }
    let decades: Vec<f64> = (a..=b)
        .map(f64::from)
        .filter(|v| *v >= lo - TICK_SLACK && *v <= hi + TICK_SLACK)
        .collect();
    let major = if hi - lo > DECADES_FOR_DECADE_LABELS && decades.len() >= 2 {
        let every = decades.len().div_ceil(MAX_DECADE_LABELS).max(1);
        decades.into_iter().step_by(every).collect()
    } else {
        // Three decades or less: label 1, 2, 5 × 10^k.
        let mut v = Vec::new();
        for k in a..=b {
            for m in [1.0f64, 2.0, 5.0] {
                let x = m.log10() + k as f64;
                if x >= lo - TICK_SLACK && x <= hi + TICK_SLACK {
                    v.push(x);
                }
            }
        }
        if v.len() < MIN_LOG_LABELS {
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

/// The scale of an axis over `values` (plotting coordinates), with `foot`
/// and `head` of the span added below and above; a fixed range as it is.
pub(super) fn scale_of(axis: &Axis, values: Vec<f64>, foot: f64, head: f64) -> Scale {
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
            if hi - lo <= DEGENERATE_SPAN * lo.abs().max(hi.abs()).max(1e-300) {
                let d = if axis.log {
                    DEGENERATE_LOG_HALF_WIDTH
                } else {
                    (lo.abs() * DEGENERATE_LINEAR_FRACTION).max(DEGENERATE_MIN_HALF_WIDTH)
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
pub(super) fn scale_from(lo: f64, hi: f64, log: bool) -> Scale {
    let (lo, hi) = if hi > lo { (lo, hi) } else { (lo, lo + 1.0) };
    if log {
        let (major, minor) = log_ticks(lo, hi);
        let plain = major.iter().all(|&v| {
            (PLAIN_LOG_DECADES.0 - TICK_SLACK..=PLAIN_LOG_DECADES.1 + TICK_SLACK).contains(&v)
        });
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
pub(super) fn values(panel: &Panel, along_x: bool) -> Vec<f64> {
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

#[cfg(test)]
mod tests {
    use super::*;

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
