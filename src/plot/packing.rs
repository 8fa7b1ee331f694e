//! Pictures of a packing (issue 17): the disks of a [`Snapshot`] in the
//! periodic cell, coloured by a per-particle quantity with a colour bar,
//! force chains as lines between centres (width proportional to the normal
//! force), bonds marked, as PNG, SVG, or a GIF of several snapshots.
//!
//! The periodic cell is drawn as it is: a disk that crosses the boundary is
//! drawn at every image that reaches into the cell, and a contact line is
//! drawn through every image that crosses it, clipped to the cell (so a
//! chain that leaves on one side comes back on the other). Everything is
//! drawn in pixels of a [`Frame`]; the margins are painted over at the end,
//! which clips the disks to the cell. The colour scale spans the 1st to the
//! 99th percentile of the values ([`value_range`]).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::render::FONT;
use super::{ensure_font, PlotError};
use crate::snapshot::Snapshot;

/// The per-particle quantity the disks are coloured by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColourBy {
    /// The particle's contact pressure ([`Snapshot::pressure_pa`]), MPa.
    Pressure,
    /// Touching and bonded contacts ([`Snapshot::coordination`]).
    Coordination,
    /// |v|, m/s.
    Speed,
    /// One colour for every disk.
    None,
}

impl ColourBy {
    /// The colour bar's label.
    pub fn label(self) -> &'static str {
        match self {
            ColourBy::Pressure => "pressure (MPa)",
            ColourBy::Coordination => "coordination",
            ColourBy::Speed => "speed (m/s)",
            ColourBy::None => "",
        }
    }

    /// The value of every particle (empty for `None`).
    pub fn values(self, s: &Snapshot) -> Vec<f64> {
        match self {
            ColourBy::Pressure => s.pressure_pa().iter().map(|p| p * 1e-6).collect(),
            ColourBy::Coordination => s.coordination().iter().map(|&z| z as f64).collect(),
            ColourBy::Speed => s.speed_m_s(),
            ColourBy::None => Vec::new(),
        }
    }
}

/// What a picture shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PictureOptions {
    pub colour_by: ColourBy,
    /// Lines between the centres of touching pairs, width ∝ normal force.
    pub force_chains: bool,
    /// A dot at the contact point of every bonded pair.
    pub bonds: bool,
    /// Width of the picture, pixels (the height follows: [`Frame`]).
    pub size_px: u32,
}

impl Default for PictureOptions {
    fn default() -> Self {
        PictureOptions {
            colour_by: ColourBy::Pressure,
            force_chains: true,
            bonds: true,
            size_px: 1000,
        }
    }
}

/// The disks' colour without a quantity, the background, the lines.
pub const DISK_GREY: RGBColor = RGBColor(190, 190, 190);
pub const BACKGROUND: RGBColor = WHITE;
const OUTLINE: RGBColor = RGBColor(70, 70, 70);
/// Compressive chains, tensile ones (bonds pulling), bond marks.
const CHAIN: RGBColor = RGBColor(0, 0, 0);
const TENSION: RGBColor = RGBColor(30, 110, 230);
const BOND: RGBColor = RGBColor(230, 30, 30);

/// Viridis at nine evenly spaced points (matplotlib's table).
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of `t` ∈ [0, 1] (clamped): viridis, linear between its points.
pub fn colour_map(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let k = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let u = x - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    let mix = |p: u8, q: u8| (p as f64 + u * (q as f64 - p as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The colour scale of `values`: from the 1st to the 99th percentile
/// (nearest rank), so that a few extreme particles do not wash out the rest
/// (values beyond take the end colours; with fewer than 51 values these are
/// the minimum and the maximum). A constant is widened by 1.
pub fn value_range<'a>(values: impl IntoIterator<Item = &'a f64>) -> (f64, f64) {
    let mut v: Vec<f64> = values
        .into_iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    if v.is_empty() {
        return (0.0, 1.0);
    }
    v.sort_by(f64::total_cmp);
    let rank = |q: f64| v[(q * (v.len() - 1) as f64).round() as usize];
    let (lo, hi) = (rank(0.01), rank(0.99));
    if hi > lo {
        (lo, hi)
    } else {
        (lo, lo + 1.0)
    }
}

/// Where things are in the picture, in pixels: `size_px` wide, the title
/// band on top, the colour bar on the right, the cell the square left, the
/// height what that takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// The cell's top-left corner and side.
    pub cell_left: i32,
    pub cell_top: i32,
    pub cell_px: i32,
    /// Text size of the title and the colour bar.
    pub font_px: u32,
}

impl Frame {
    pub fn of(size_px: u32) -> Frame {
        let s = size_px.max(64) as i32;
        let font_px = (s / 50).max(10) as u32;
        let margin = (s / 80).max(4);
        let title = 2 * font_px as i32 + margin;
        let bar = 9 * font_px as i32 + 2 * margin;
        let cell_px = (s - margin - bar).max(8);
        Frame {
            width: s as u32,
            height: (title + cell_px + margin) as u32,
            cell_left: margin,
            cell_top: title,
            cell_px,
            font_px,
        }
    }

    /// The pixel of a point of the cell (y up), metres in a cell of side `side_m`.
    pub fn pixel(&self, x_m: f64, y_m: f64, side_m: f64) -> (i32, i32) {
        let (px, py) = self.pixel_f(x_m, y_m, side_m);
        (px.round() as i32, py.round() as i32)
    }

    fn pixel_f(&self, x_m: f64, y_m: f64, side_m: f64) -> (f64, f64) {
        let s = self.cell_px as f64;
        (
            self.cell_left as f64 + x_m / side_m * s,
            self.cell_top as f64 + (1.0 - y_m / side_m) * s,
        )
    }
}

/// The images of a disk of radius `radius` at (x, y) that reach into the
/// cell [0, L]²: shifts (a, b) in cell sides.
pub fn disk_images(x: f64, y: f64, radius: f64, side: f64) -> Vec<(i64, i64)> {
    let mut out = Vec::new();
    for a in -1..=1 {
        for b in -1..=1 {
            let (cx, cy) = (x + a as f64 * side, y + b as f64 * side);
            if cx + radius > 0.0 && cx - radius < side && cy + radius > 0.0 && cy - radius < side {
                out.push((a, b));
            }
        }
    }
    out
}

/// The part of the segment p → q inside [0, L]² (Liang–Barsky), if any.
pub fn clip_segment(p: (f64, f64), q: (f64, f64), side: f64) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (den, num) in [(-dx, p.0), (dx, side - p.0), (-dy, p.1), (dy, side - p.1)] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 < t1).then_some((
        (p.0 + t0 * dx, p.1 + t0 * dy),
        (p.0 + t1 * dx, p.1 + t1 * dy),
    ))
}

/// The error of drawing on a backend.
type DrawResult<T, DB> = Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Draw a snapshot into `area` (of `frame`'s size). The colour scale spans
/// `range` (default: the snapshot's own values), so that the frames of an
/// animation share one. Returns the number of disk images drawn.
pub fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
    s: &Snapshot,
    options: &PictureOptions,
    range: Option<(f64, f64)>,
) -> DrawResult<usize, DB> {
    area.fill(&BACKGROUND)?;
    let values = options.colour_by.values(s);
    let (lo, hi) = range.unwrap_or_else(|| value_range(&values));
    let colour = |k: usize| match values.get(k) {
        Some(v) => colour_map((v - lo) / (hi - lo)),
        None => DISK_GREY,
    };
    let images = draw_disks(area, frame, s, &colour)?;
    if options.force_chains {
        draw_force_chains(area, frame, s)?;
    }
    if options.bonds {
        draw_bonds(area, frame, s)?;
    }
    draw_cell_border(area, frame)?;
    draw_title(area, frame, s)?;
    if !values.is_empty() {
        draw_colour_bar(area, frame, &values, (lo, hi), options.colour_by)?;
    }
    Ok(images)
}

/// Every image of every disk that reaches into the cell, filled with its
/// particle's colour and outlined; returns how many were drawn.
fn draw_disks<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
    s: &Snapshot,
    colour: &dyn Fn(usize) -> RGBColor,
) -> DrawResult<usize, DB> {
    let side = s.side_m;
    let scale = frame.cell_px as f64 / side;
    let outline_px = (frame.cell_px / 600).max(1) as u32;
    let mut images = 0;
    for (k, p) in s.particles.iter().enumerate() {
        let radius_m = 0.5 * s.diameter_m;
        let r_px = (radius_m * scale).round().max(1.0) as i32;
        for (a, b) in disk_images(p.x_m, p.y_m, radius_m, side) {
            let c = frame.pixel(p.x_m + a as f64 * side, p.y_m + b as f64 * side, side);
            area.draw(&Circle::new(c, r_px, colour(k).filled()))?;
            area.draw(&Circle::new(
                c,
                r_px,
                ShapeStyle::from(&OUTLINE).stroke_width(outline_px),
            ))?;
            images += 1;
        }
    }
    Ok(images)
}

/// An image of a contact's segment: its ends (metres) and its part inside
/// the cell.
type SegmentImage = ((f64, f64), (f64, f64), ((f64, f64), (f64, f64)));

/// The images of a contact's segment (centre of `i` to centre of `j` through
/// the contact's shift) that cross the cell.
fn contact_segments(s: &Snapshot, c: &crate::snapshot::Contact) -> Vec<SegmentImage> {
    let side = s.side_m;
    let (pi, pj) = (&s.particles[c.i], &s.particles[c.j]);
    let p = (pi.x_m, pi.y_m);
    let q = (
        pj.x_m + c.shift_x as f64 * side,
        pj.y_m + c.shift_y as f64 * side,
    );
    let mut out = Vec::new();
    for a in -1..=1 {
        for b in -1..=1 {
            let (ox, oy) = (a as f64 * side, b as f64 * side);
            if let Some(seg) = clip_segment((p.0 + ox, p.1 + oy), (q.0 + ox, q.1 + oy), side) {
                out.push(((p.0 + ox, p.1 + oy), (q.0 + ox, q.1 + oy), seg));
            }
        }
    }
    out
}

/// Force chains: a line between the centres of every pair with a normal
/// force, as wide as the force (the strongest a fifth of a diameter), black
/// in compression, blue in tension, clipped to the cell.
fn draw_force_chains<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
    s: &Snapshot,
) -> DrawResult<(), DB> {
    let side = s.side_m;
    let scale = frame.cell_px as f64 / side;
    let largest = s
        .contacts
        .iter()
        .map(|c| c.normal_n.abs())
        .fold(0.0, f64::max);
    // The strongest chain is a fifth of a diameter wide.
    let widest = (s.diameter_m * scale / 5.0).max(1.0);
    for c in s.contacts.iter().filter(|c| c.normal_n != 0.0) {
        let w = widest * c.normal_n.abs() / largest;
        // Widths are whole pixels: below one, a one-pixel line as opaque as it is wide.
        let base = if c.normal_n > 0.0 { CHAIN } else { TENSION };
        let style = if w < 1.0 {
            base.mix(w).stroke_width(1)
        } else {
            base.stroke_width(w.round() as u32)
        };
        for (_, _, (u, v)) in contact_segments(s, c) {
            let (u, v) = (frame.pixel(u.0, u.1, side), frame.pixel(v.0, v.1, side));
            area.draw(&PathElement::new(vec![u, v], style))?;
        }
    }
    Ok(())
}

/// A dot at the contact point (the middle of the centres) of every bonded
/// pair, at the image of it that lies in the cell.
fn draw_bonds<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
    s: &Snapshot,
) -> DrawResult<(), DB> {
    let side = s.side_m;
    let scale = frame.cell_px as f64 / side;
    let r_px = (s.diameter_m * scale / 10.0).round().max(2.0) as i32;
    for c in s.contacts.iter().filter(|c| c.bonded) {
        for (p, q, _) in contact_segments(s, c) {
            let m = (0.5 * (p.0 + q.0), 0.5 * (p.1 + q.1));
            if (0.0..side).contains(&m.0) && (0.0..side).contains(&m.1) {
                area.draw(&Circle::new(
                    frame.pixel(m.0, m.1, side),
                    r_px,
                    BOND.filled(),
                ))?;
            }
        }
    }
    Ok(())
}

/// The margins painted over (this clips the disks), the cell outlined.
fn draw_cell_border<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
) -> DrawResult<(), DB> {
    let (l, t, c) = (frame.cell_left, frame.cell_top, frame.cell_px);
    let (w, h) = (frame.width as i32, frame.height as i32);
    for rect in [
        [(0, 0), (w, t)],
        [(0, t + c), (w, h)],
        [(0, 0), (l, h)],
        [(l + c, 0), (w, h)],
    ] {
        area.draw(&Rectangle::new(rect, BACKGROUND.filled()))?;
    }
    area.draw(&Rectangle::new(
        [(l, t), (l + c, t + c)],
        OUTLINE.stroke_width(1),
    ))?;
    Ok(())
}

/// The title above the cell: job, step, phase, density, counts.
fn draw_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
    s: &Snapshot,
) -> DrawResult<(), DB> {
    let font = (FONT, frame.font_px).into_font();
    let job = &s.job_id[..12.min(s.job_id.len())];
    let title = format!(
        "job {job}   step {}   {}   ρ = {:.3}   {} particles, {} contacts",
        s.step,
        s.phase,
        s.density(),
        s.particles.len(),
        s.contacts.len()
    );
    area.draw_text(
        &title,
        &TextStyle::from(font).pos(Pos::new(HPos::Left, VPos::Center)),
        (frame.cell_left, frame.cell_top / 2),
    )
}

/// The colour bar right of the cell: the gradient, its label, the values at
/// its ends (marked ≥ or ≤ where values lie beyond the scale `lo`..`hi`).
fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    frame: &Frame,
    values: &[f64],
    (lo, hi): (f64, f64),
    colour_by: ColourBy,
) -> DrawResult<(), DB> {
    let (l, t, c) = (frame.cell_left, frame.cell_top, frame.cell_px);
    let font = (FONT, frame.font_px).into_font();
    let fp = frame.font_px as i32;
    let x0 = l + c + fp;
    let (x1, y0, y1) = (x0 + fp * 3 / 2, t + 2 * fp, t + c - 2 * fp);
    for y in y0..y1 {
        let u = (y1 - 1 - y) as f64 / (y1 - y0 - 1).max(1) as f64;
        area.draw(&Rectangle::new(
            [(x0, y), (x1, y + 1)],
            colour_map(u).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(x0, y0), (x1, y1)],
        OUTLINE.stroke_width(1),
    ))?;
    let tick = TextStyle::from(font.clone()).pos(Pos::new(HPos::Left, VPos::Center));
    let label = |v: f64| {
        if colour_by == ColourBy::Coordination {
            format!("{v:.0}")
        } else {
            super::render::sci(v, 3)
        }
    };
    // "≥ max" where values lie beyond the scale (see `value_range`).
    let beyond = |above: bool| {
        let out = values.iter().any(|&v| if above { v > hi } else { v < lo });
        if out {
            if above {
                "≥ "
            } else {
                "≤ "
            }
        } else {
            ""
        }
    };
    area.draw_text(
        &format!("{}{}", beyond(true), label(hi)),
        &tick,
        (x1 + fp / 3, y0),
    )?;
    area.draw_text(
        &format!("{}{}", beyond(false), label(lo)),
        &tick,
        (x1 + fp / 3, y1),
    )?;
    area.draw_text(
        colour_by.label(),
        &TextStyle::from(font).pos(Pos::new(HPos::Left, VPos::Center)),
        (x0, t + fp / 2),
    )
}

fn draw_error(path: &Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw {
        path: path.to_path_buf(),
        figure: "packing",
        message: e.to_string(),
    }
}

/// A snapshot as a PNG of `options.size_px` square.
pub fn render_png(s: &Snapshot, options: &PictureOptions, path: &Path) -> Result<(), PlotError> {
    ensure_font()?;
    let frame = Frame::of(options.size_px);
    let root = BitMapBackend::new(path, (frame.width, frame.height)).into_drawing_area();
    draw(&root, &frame, s, options, None).map_err(|e| draw_error(path, e))?;
    root.present().map_err(|e| draw_error(path, e))
}

/// A snapshot as an SVG of `options.size_px` square.
pub fn render_svg(s: &Snapshot, options: &PictureOptions, path: &Path) -> Result<(), PlotError> {
    ensure_font()?;
    let frame = Frame::of(options.size_px);
    let root = SVGBackend::new(path, (frame.width, frame.height)).into_drawing_area();
    draw(&root, &frame, s, options, None).map_err(|e| draw_error(path, e))?;
    root.present().map_err(|e| draw_error(path, e))
}

/// Snapshots as the frames of a GIF (plotters' GIF backend), `frame_delay_ms`
/// apart, one colour scale over all of them.
pub fn render_gif(
    frames: &[Snapshot],
    options: &PictureOptions,
    frame_delay_ms: u32,
    path: &Path,
) -> Result<(), PlotError> {
    ensure_font()?;
    let frame = Frame::of(options.size_px);
    let values: Vec<f64> = frames
        .iter()
        .flat_map(|s| options.colour_by.values(s))
        .collect();
    let range = value_range(&values);
    let root = BitMapBackend::gif(path, (frame.width, frame.height), frame_delay_ms)
        .map_err(|e| draw_error(path, e))?
        .into_drawing_area();
    for s in frames {
        draw(&root, &frame, s, options, Some(range)).map_err(|e| draw_error(path, e))?;
        root.present().map_err(|e| draw_error(path, e))?;
    }
    Ok(())
}

// ---- In memory (issue 19, `sweep report`): a picture as an SVG string.

/// A snapshot as an SVG document in memory: what [`render_svg`] writes.
pub fn svg_string(s: &Snapshot, options: &PictureOptions) -> Result<String, PlotError> {
    ensure_font()?;
    let frame = Frame::of(options.size_px);
    let in_memory = Path::new("packing.svg (in memory)");
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (frame.width, frame.height)).into_drawing_area();
        draw(&root, &frame, s, options, None).map_err(|e| draw_error(in_memory, e))?;
        root.present().map_err(|e| draw_error(in_memory, e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::snapshot::{Contact, Particle};

    const NM: f64 = 1e-9;

    /// Five disks of 10 nm in a cell of 100 nm, moving at 1 … 5 m/s: A, B,
    /// C inside, D at x = 2 nm across the left edge, E at x = 92.5 nm
    /// touching D through the boundary (a bonded contact, 0.5 nm overlap).
    fn hand_made() -> Snapshot {
        let at = |x: f64, y: f64, speed: f64| Particle {
            x_m: x * NM,
            y_m: y * NM,
            image_x: 0,
            image_y: 0,
            vx_m_s: speed,
            vy_m_s: 0.0,
            omega_rad_s: 0.0,
            fx_n: 0.0,
            fy_n: 0.0,
        };
        Snapshot {
            job_id: "0123456789abcdef".into(),
            step: 42,
            phase: "post_relax".into(),
            time_s: 0.0,
            side_m: 100.0 * NM,
            diameter_m: 10.0 * NM,
            mass_kg: 1e-21,
            particles: vec![
                at(20.0, 50.0, 1.0),
                at(50.0, 50.0, 2.0),
                at(80.0, 30.0, 3.0),
                at(2.0, 80.0, 4.0),
                at(92.5, 80.0, 5.0),
            ],
            contacts: vec![Contact {
                i: 3,
                j: 4,
                shift_x: -1,
                shift_y: 0,
                normal_n: 1e-9,
                tangential_n: 0.0,
                overlap_m: 0.5 * NM,
                bonded: true,
            }],
        }
    }

    /// Draw into an RGB buffer; the buffer and the disk images drawn.
    fn pixels(s: &Snapshot, options: &PictureOptions) -> (Vec<u8>, Frame, usize) {
        ensure_font().unwrap();
        let frame = Frame::of(options.size_px);
        let mut buf = vec![0u8; (frame.width * frame.height * 3) as usize];
        let images = {
            let root = BitMapBackend::with_buffer(&mut buf, (frame.width, frame.height))
                .into_drawing_area();
            let n = draw(&root, &frame, s, options, None).unwrap();
            root.present().unwrap();
            n
        };
        (buf, frame, images)
    }

    fn colour_at(buf: &[u8], frame: &Frame, s: &Snapshot, x_nm: f64, y_nm: f64) -> RGBColor {
        let (px, py) = frame.pixel(x_nm * NM, y_nm * NM, s.side_m);
        let k = 3 * (py as usize * frame.width as usize + px as usize);
        RGBColor(buf[k], buf[k + 1], buf[k + 2])
    }

    fn options(colour_by: ColourBy, chains: bool, bonds: bool) -> PictureOptions {
        PictureOptions {
            colour_by,
            force_chains: chains,
            bonds,
            size_px: 400,
        }
    }

    #[test]
    fn each_disk_has_the_colour_of_its_value_and_the_background_shows_between() {
        let s = hand_made();
        let (buf, frame, images) = pixels(&s, &options(ColourBy::Speed, false, false));
        // D straddles the left edge: two images; the others one each.
        assert_eq!(images, 6);
        for (k, p) in s.particles.iter().enumerate() {
            let want = colour_map((p.vx_m_s - 1.0) / 4.0);
            let (x, y) = (p.x_m / NM, p.y_m / NM);
            assert_eq!(colour_at(&buf, &frame, &s, x, y), want, "disk {k}");
        }
        // D on both sides of the boundary: inside its disk left of x = 7 nm
        // and right of x = 97 nm.
        let d = colour_map(0.75);
        assert_eq!(colour_at(&buf, &frame, &s, 0.8, 80.0), d);
        assert_eq!(colour_at(&buf, &frame, &s, 99.0, 80.0), d);
        // Background between the disks and where no image reaches.
        for (x, y) in [(35.0, 50.0), (50.0, 10.0), (99.0, 50.0), (50.0, 80.0)] {
            assert_eq!(
                colour_at(&buf, &frame, &s, x, y),
                BACKGROUND,
                "({x}, {y}) nm"
            );
        }
        // Nothing is drawn outside the cell: the margin left of the cell at
        // D's height, where its image without the boundary would reach.
        let (px, py) = frame.pixel(-NM, 80.0 * NM, s.side_m);
        let k = 3 * (py as usize * frame.width as usize + px as usize);
        assert_eq!(RGBColor(buf[k], buf[k + 1], buf[k + 2]), BACKGROUND);
    }

    #[test]
    fn a_chain_across_the_boundary_is_drawn_on_both_sides_and_not_across_the_cell() {
        let s = hand_made();
        let (buf, frame, _) = pixels(&s, &options(ColourBy::None, true, false));
        // The contact D–E runs from D (2 nm) left to E's image (−7.5 nm),
        // and from D's image (102 nm) to E (92.5 nm).
        assert_eq!(colour_at(&buf, &frame, &s, 1.0, 80.0), CHAIN);
        assert_eq!(colour_at(&buf, &frame, &s, 95.0, 80.0), CHAIN);
        // No line drawn the long way through the cell.
        assert_eq!(colour_at(&buf, &frame, &s, 50.0, 80.0), BACKGROUND);
        // Disks without a quantity are grey.
        assert_eq!(colour_at(&buf, &frame, &s, 50.0, 46.0), DISK_GREY);
    }

    #[test]
    fn the_svg_has_one_filled_circle_per_disk_image_and_per_bond_mark() {
        let s = hand_made();
        let dir = tempfile::tempdir().unwrap();
        let count = |o: &PictureOptions| {
            let path = dir.path().join("p.svg");
            render_svg(&s, o, &path).unwrap();
            let svg = std::fs::read_to_string(&path).unwrap();
            svg.match_indices("<circle")
                .filter(|(k, _)| {
                    let tag = &svg[*k..k + svg[*k..].find("/>").unwrap()];
                    !tag.contains("fill=\"none\"")
                })
                .count()
        };
        assert_eq!(count(&options(ColourBy::Speed, true, false)), 6);
        // One bond mark: the contact point of D–E inside the cell is at 97.25 nm.
        assert_eq!(count(&options(ColourBy::Speed, true, true)), 7);
    }

    #[test]
    fn segments_clip_to_the_cell() {
        assert_eq!(
            clip_segment((2.0, 8.0), (-7.5, 8.0), 10.0),
            Some(((2.0, 8.0), (0.0, 8.0)))
        );
        assert_eq!(clip_segment((12.0, 8.0), (10.5, 8.0), 10.0), None);
        assert_eq!(disk_images(0.2, 5.0, 0.5, 10.0), vec![(0, 0), (1, 0)]);
        assert_eq!(disk_images(0.2, 0.2, 0.5, 10.0).len(), 4);
    }

    #[test]
    fn a_gif_has_one_frame_per_snapshot() {
        let mut second = hand_made();
        second.step = 43;
        second.particles[1].x_m += 5.0 * NM;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.gif");
        render_gif(
            &[hand_made(), second],
            &options(ColourBy::Speed, true, true),
            200,
            &path,
        )
        .unwrap();
        let file = std::fs::File::open(&path).unwrap();
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::RGBA);
        let mut decoder = options.read_info(file).unwrap();
        let frame = Frame::of(400);
        assert_eq!(
            (decoder.width() as u32, decoder.height() as u32),
            (frame.width, frame.height)
        );
        let mut frames = 0;
        while let Some(f) = decoder.read_next_frame().unwrap() {
            assert_eq!(f.delay, 20, "centiseconds");
            frames += 1;
        }
        assert_eq!(frames, 2);
    }
}
