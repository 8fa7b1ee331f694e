//! Texts outside the charts and their measures: the width of a text, words
//! wrapped to a width, the figure's title (shrunk, then wrapped, to fit) and
//! the notes under the charts.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{DrawError, Figure, FONT, MISSING_COLOR, NOTE_COLOR, NOTE_PX, TITLE_PX};

/// Average width of a glyph, in font sizes, where the backend cannot measure
/// a text.
const GLYPH_WIDTH_EM: f64 = 0.6;
/// The smallest title font (60 % of [`TITLE_PX`]) before the title is wrapped.
const TITLE_MIN_PX: u32 = TITLE_PX * 6 / 10;
/// The font of a title wrapped to several lines (80 % of [`TITLE_PX`]).
const TITLE_WRAPPED_PX: u32 = TITLE_PX * 8 / 10;
/// Room left free beside the title, both sides together, pixels.
const TITLE_SIDE_MARGINS_PX: u32 = 30;
/// Height of a title line in tenths of its font size.
const TITLE_LINE_HEIGHT_TENTHS: i32 = 13;
/// Height of the title's strip beyond its lines (above and below), pixels.
const TITLE_STRIP_PADDING_PX: i32 = 14;
/// Distance from the top of the figure to the first title line, pixels.
const TITLE_TOP_PX: i32 = 10;
/// Room left free beside the notes, both sides together, pixels.
const NOTE_SIDE_MARGINS_PX: u32 = 40;
/// The notes show at most this many lines (the last one ends in "…").
const MAX_NOTE_LINES: usize = 6;
/// Space between two lines of notes, pixels.
const NOTE_LINE_GAP_PX: u32 = 6;
/// Height of the notes' strip beyond its lines, pixels.
const NOTES_STRIP_PADDING_PX: u32 = 12;
/// The notes' strip takes at most one part in this of the height under the
/// title.
const NOTES_MAX_HEIGHT_PARTS: u32 = 3;
/// Indent of the notes from the figure's left edge, pixels.
const NOTE_INDENT_PX: i32 = 24;
/// Distance from the top of the notes' strip to the first line, pixels.
const NOTE_TOP_PX: i32 = 4;

/// Rough pixel width of a text (for layout decisions before drawing).
pub(super) fn text_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    px: u32,
) -> u32 {
    area.estimate_text_size(text, &TextStyle::from((FONT, px).into_font()))
        .map(|s| s.0)
        .unwrap_or((text.chars().count() as f64 * px as f64 * GLYPH_WIDTH_EM) as u32)
}

/// Split `text` into lines no wider than `width` pixels.
pub(super) fn wrap<DB: DrawingBackend>(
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
pub(super) fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, DrawError> {
    let (w, _) = area.dim_in_pixel();
    let room = w.saturating_sub(TITLE_SIDE_MARGINS_PX);
    let mut px = TITLE_PX;
    while px > TITLE_MIN_PX && text_width(area, title, px) > room {
        px -= 1;
    }
    let lines = if text_width(area, title, px) > room {
        px = TITLE_WRAPPED_PX;
        wrap(area, title, px, room)
    } else {
        vec![title.to_string()]
    };
    let line_h = px as i32 * TITLE_LINE_HEIGHT_TENTHS / 10;
    let strip = TITLE_STRIP_PADDING_PX + line_h * lines.len() as i32;
    let (top, rest) = area.split_vertically(strip);
    let style = TextStyle::from((FONT, px).into_font()).pos(Pos::new(HPos::Center, VPos::Center));
    for (k, line) in lines.iter().enumerate() {
        top.draw_text(
            line,
            &style,
            (w as i32 / 2, TITLE_TOP_PX + line_h / 2 + k as i32 * line_h),
        )?;
    }
    Ok(rest)
}

/// The figure's notes at the foot of `body`: what is missing (red) first,
/// then how to read the figure (grey), each a bullet wrapped to the width,
/// at most [`MAX_NOTE_LINES`] lines. Returns the area left for the charts.
pub(super) fn draw_notes<DB: DrawingBackend>(
    body: DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<DrawingArea<DB, Shift>, DrawError> {
    let (w, h) = body.dim_in_pixel();
    let mut lines = Vec::new();
    let tagged = (fig.missing.iter().map(|n| (n, MISSING_COLOR)))
        .chain(fig.notes.iter().map(|n| (n, NOTE_COLOR)));
    for (n, color) in tagged {
        let wrapped = wrap(
            &body,
            &format!("• {n}"),
            NOTE_PX,
            w.saturating_sub(NOTE_SIDE_MARGINS_PX),
        );
        lines.extend(wrapped.into_iter().map(|l| (l, color)));
    }
    if lines.len() > MAX_NOTE_LINES {
        lines.truncate(MAX_NOTE_LINES);
        if let Some((l, _)) = lines.last_mut() {
            l.push_str(" …");
        }
    }
    if lines.is_empty() {
        return Ok(body);
    }
    let strip = (lines.len() as u32 * (NOTE_PX + NOTE_LINE_GAP_PX) + NOTES_STRIP_PADDING_PX)
        .min(h / NOTES_MAX_HEIGHT_PARTS);
    let (charts, notes) = body.split_vertically(h - strip);
    for (k, (line, color)) in lines.iter().enumerate() {
        let style = TextStyle::from((FONT, NOTE_PX).into_font()).color(color);
        notes.draw_text(
            line,
            &style,
            (
                NOTE_INDENT_PX,
                NOTE_TOP_PX + k as i32 * (NOTE_PX + NOTE_LINE_GAP_PX) as i32,
            ),
        )?;
    }
    Ok(charts)
}
