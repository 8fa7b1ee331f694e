//! The study's six figures, drawn from a campaign's analysis
//! ([`AnalysisReport`]) and its data ([`CampaignData`]) as PNG or SVG.
//!
//! Architecture invariant: no SQL and no CLI here; the only I/O is writing
//! the figure files. Every figure is always written: where the report lacks
//! what a figure needs (no rate law, no asymptote, a single rate), the figure
//! draws what exists and says in red what is missing and why.
//!
//! Each figure is first described (a [`render::Figure`] of panels and layers
//! in data coordinates, built by one module per figure), then rendered.

mod coordination;
mod delta_p;
mod densification;
mod dynamic;
pub mod packing;
mod pareto;
mod pressure_time;
mod relaxation;
mod render;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::analysis::compare::CompareReport;
use crate::analysis::data::CampaignData;
use crate::analysis::ensemble::EnsembleCurve;
use crate::analysis::observables::Observable;
use crate::analysis::AnalysisReport;
use render::{Figure, FONT};

/// Output format of the figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Svg,
}

impl Format {
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// Choices of the figures.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotOptions {
    /// The rate of figure 1 (default: `v1`, or the fastest rate with data).
    pub pressure_time_rate: Option<String>,
    /// Size of every figure in pixels.
    pub size: (u32, u32),
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            pressure_time_rate: None,
            size: (1200, 800),
        }
    }
}

/// The figures' file stems, in order.
pub const FIGURES: [&str; 6] = [
    "fig1_pressure_time",
    "fig2_densification",
    "fig3_delta_p",
    "fig4_dynamic_vs_rate",
    "fig5_relaxation",
    "fig6_coordination",
];

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{}: cannot create the figure directory: {source}", .path.display())]
    Directory {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: drawing {figure} failed: {message}", .path.display())]
    Draw {
        path: PathBuf,
        figure: &'static str,
        message: String,
    },
    #[error("cannot register the DejaVu Sans font with plotters")]
    Font,
}

/// Register DejaVu Sans as "sans-serif" (once; there is no system font lookup).
fn ensure_font() -> Result<(), PlotError> {
    static FONT_OK: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *FONT_OK.get_or_init(|| {
        plotters::style::register_font(
            FONT,
            plotters::style::FontStyle::Normal,
            dejavu::sans::regular(),
        )
        .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// What the figure builders read.
pub(crate) struct Context<'a> {
    pub report: &'a AnalysisReport,
    pub data: &'a CampaignData,
    pub options: &'a PlotOptions,
}

/// Distinct colours: Tableau 10, then its ten light tints (Tableau 20), one
/// per rate in campaign order, or per variant.
pub(crate) const PALETTE: [RGBColor; 20] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(174, 199, 232),
    RGBColor(255, 187, 120),
    RGBColor(152, 223, 138),
    RGBColor(255, 152, 150),
    RGBColor(197, 176, 213),
    RGBColor(196, 156, 148),
    RGBColor(247, 182, 210),
    RGBColor(199, 199, 199),
    RGBColor(219, 219, 141),
    RGBColor(158, 218, 229),
];

impl<'a> Context<'a> {
    /// The colour of a rate, the same in every figure.
    pub fn color(&self, rate: &str) -> RGBColor {
        let k = self
            .report
            .rates
            .iter()
            .position(|r| r.rate == rate)
            .or_else(|| self.data.rates.iter().position(|r| r.name == rate))
            .unwrap_or(0);
        PALETTE[k % PALETTE.len()]
    }

    /// Strain rate v (1/s) of a rate.
    pub fn strain_rate(&self, rate: &str) -> f64 {
        self.report
            .rates
            .iter()
            .find(|r| r.rate == rate)
            .map(|r| r.strain_rate_per_s)
            .or_else(|| {
                self.data
                    .rates
                    .iter()
                    .find(|r| r.name == rate)
                    .map(|r| r.strain_rate_per_s)
            })
            .unwrap_or(f64::NAN)
    }

    /// "s1 (v = 6.76·10⁹ s⁻¹)".
    pub fn rate_label(&self, rate: &str) -> String {
        format!(
            "{rate} (v = {} s⁻¹)",
            render::sci(self.strain_rate(rate), 3)
        )
    }

    /// Densification curves with data, fastest first.
    pub fn densification(&self) -> Vec<&'a EnsembleCurve> {
        let mut c: Vec<&EnsembleCurve> = self
            .report
            .densification
            .iter()
            .filter(|c| !c.x.is_empty())
            .collect();
        c.sort_by(|a, b| {
            self.strain_rate(&b.rate)
                .total_cmp(&self.strain_rate(&a.rate))
        });
        c
    }

    /// The report's notes that contain any of `keys`.
    pub fn notes_about(&self, keys: &[&str]) -> Vec<String> {
        self.report
            .notes
            .iter()
            .filter(|n| keys.iter().any(|k| n.contains(k)))
            .cloned()
            .collect()
    }

    /// "`what`: <the report's notes about `topic`, without their prefix>".
    pub fn missing(&self, what: &str, topic: &str) -> String {
        let prefix = format!("{topic}: ");
        let why: Vec<&str> = self
            .report
            .notes
            .iter()
            .filter(|n| n.contains(topic))
            .map(|n| n.strip_prefix(&prefix).unwrap_or(n))
            .collect();
        if why.is_empty() {
            what.to_string()
        } else {
            format!("{what}: {}", why.join("; "))
        }
    }

    /// The reference rate of Δp: the rate law's, else the one the options or
    /// the campaign's spec name, else v3, else the slowest rate with data (as
    /// the analysis chooses it).
    pub fn reference(&self) -> Option<&'a EnsembleCurve> {
        let curves = self.densification();
        let by_name = |n: &str| curves.iter().copied().find(|c| c.rate == n);
        if let Some(l) = &self.report.rate_law {
            if let Some(c) = by_name(&l.reference) {
                return Some(c);
            }
        }
        if let Some(r) = self
            .report
            .options
            .reference
            .as_ref()
            .or(self.data.reference_rate.as_ref())
        {
            return by_name(r);
        }
        by_name("v3").or_else(|| curves.last().copied())
    }

    /// The density window of the rate law and the coordination fit.
    pub fn window(&self) -> [f64; 2] {
        if let Some(l) = &self.report.rate_law {
            return l.window;
        }
        if let Some(a) = &self.report.asymptote {
            return a.window;
        }
        self.report.options.window.unwrap_or([
            0.5 * (self.report.initial_density + self.report.target_density),
            self.report.target_density,
        ])
    }
}

/// `n` values from `a` to `b`, evenly spaced (in log if `log`).
pub(crate) fn grid(a: f64, b: f64, n: usize, log: bool) -> Vec<f64> {
    let n = n.max(2);
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            if log {
                (a.ln() + t * (b.ln() - a.ln())).exp()
            } else {
                a + t * (b - a)
            }
        })
        .collect()
}

fn write_figure(
    path: &Path,
    format: Format,
    size: (u32, u32),
    fig: &Figure,
) -> Result<(), render::DrawError> {
    match format {
        Format::Png => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            render::draw_figure(&root, fig)?;
            root.present()?;
        }
        Format::Svg => {
            let root = SVGBackend::new(path, size).into_drawing_area();
            render::draw_figure(&root, fig)?;
            root.present()?;
        }
    }
    Ok(())
}

/// Create `out_dir`, build a figure and write it to `out_dir/<name>.<ext>`;
/// a panic while drawing is an error naming the figure.
fn write_guarded(
    out_dir: &Path,
    name: &'static str,
    format: Format,
    size: (u32, u32),
    build: impl FnOnce() -> Figure,
) -> Result<PathBuf, PlotError> {
    ensure_font()?;
    if out_dir.exists() && !out_dir.is_dir() {
        return Err(PlotError::Directory {
            path: out_dir.to_path_buf(),
            source: std::io::Error::other("exists and is not a directory (--out names a folder)"),
        });
    }
    std::fs::create_dir_all(out_dir).map_err(|source| PlotError::Directory {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let path = out_dir.join(format!("{name}.{}", format.extension()));
    let result = catch_unwind(AssertUnwindSafe(|| {
        write_figure(&path, format, size, &build())
    }));
    let message = match result {
        Ok(Ok(())) => return Ok(path),
        Ok(Err(e)) => e.0,
        Err(panic) => format!("panic: {}", crate::panic_message(&*panic)),
    };
    Err(PlotError::Draw {
        path,
        figure: name,
        message,
    })
}

/// Describe figure `index` (0-based, of [`FIGURES`]) and write it to `out_dir`.
pub fn figure_file(
    index: usize,
    report: &AnalysisReport,
    data: &CampaignData,
    out_dir: &Path,
    format: Format,
    options: &PlotOptions,
) -> Result<PathBuf, PlotError> {
    let ctx = Context {
        report,
        data,
        options,
    };
    write_guarded(out_dir, FIGURES[index], format, options.size, || {
        describe(index, &ctx)
    })
}

/// The model of figure `index` (0-based, of [`FIGURES`]): what it shows,
/// before any backend draws it.
fn describe(index: usize, ctx: &Context) -> Figure {
    match index {
        0 => pressure_time::figure(ctx),
        1 => densification::figure(ctx),
        2 => delta_p::figure(ctx),
        3 => dynamic::figure(ctx),
        4 => relaxation::figure(ctx),
        _ => coordination::figure(ctx),
    }
}

/// The cost/error figure of a comparison on one observable, with its Pareto
/// front: `out_dir/pareto_<observable>.<ext>`.
pub fn pareto(
    report: &CompareReport,
    observable: Observable,
    out_dir: &Path,
    format: Format,
) -> Result<PathBuf, PlotError> {
    let name: &'static str = match observable {
        Observable::P080 => "pareto_p_0.80",
        Observable::P085 => "pareto_p_0.85",
        Observable::P090 => "pareto_p_0.90",
        Observable::P095 => "pareto_p_0.95",
        Observable::PRelaxed => "pareto_p_relaxed",
        Observable::DropPct => "pareto_drop_pct",
        Observable::K095 => "pareto_k_0.95",
        Observable::P0 => "pareto_p0_mpa",
        Observable::P1 => "pareto_p1_mpa",
        Observable::Tau1 => "pareto_tau1_ns",
        Observable::P2 => "pareto_p2_mpa",
        Observable::Tau2 => "pareto_tau2_ns",
        Observable::Beta => "pareto_beta",
        Observable::Alpha => "pareto_alpha",
        Observable::Kv => "pareto_k_v",
        Observable::AsymptoteA => "pareto_asymptote_a",
        Observable::AsymptoteB => "pareto_asymptote_b",
    };
    write_guarded(out_dir, name, format, PlotOptions::default().size, || {
        pareto::figure(report, observable)
    })
}

/// Draw the six figures into `out_dir` (created if missing) with the default
/// options; returns the paths written, in order.
pub fn draw_all(
    report: &AnalysisReport,
    data: &CampaignData,
    out_dir: &Path,
    format: Format,
) -> Result<Vec<PathBuf>, PlotError> {
    draw_all_with(report, data, out_dir, format, &PlotOptions::default())
}

/// [`draw_all`] with options.
pub fn draw_all_with(
    report: &AnalysisReport,
    data: &CampaignData,
    out_dir: &Path,
    format: Format,
    options: &PlotOptions,
) -> Result<Vec<PathBuf>, PlotError> {
    // Draw every figure even if one fails, then report the first failure.
    let results: Vec<Result<PathBuf, PlotError>> = (0..FIGURES.len())
        .map(|k| figure_file(k, report, data, out_dir, format, options))
        .collect();
    results.into_iter().collect()
}

// ---- In memory (issue 19, `sweep report`): the same figures as SVG strings,
// ---- for pages that inline them. Nothing above depends on this block.

/// Build a figure and render it as an SVG document in memory; a panic while
/// drawing is an error naming the figure.
fn svg_guarded(
    name: &'static str,
    size: (u32, u32),
    build: impl FnOnce() -> Figure,
) -> Result<String, PlotError> {
    ensure_font()?;
    let result = catch_unwind(AssertUnwindSafe(|| {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
            render::draw_figure(&root, &build())?;
            root.present()?;
        }
        Ok::<String, render::DrawError>(svg)
    }));
    let message = match result {
        Ok(Ok(svg)) => return Ok(svg),
        Ok(Err(e)) => e.0,
        Err(panic) => format!("panic: {}", crate::panic_message(&*panic)),
    };
    Err(PlotError::Draw {
        path: PathBuf::from(format!("{name}.svg (in memory)")),
        figure: name,
        message,
    })
}

/// Figure `index` (0-based, of [`FIGURES`]) as an SVG document in memory:
/// what [`figure_file`] writes as `<name>.svg`.
pub fn figure_svg(
    index: usize,
    report: &AnalysisReport,
    data: &CampaignData,
    options: &PlotOptions,
) -> Result<String, PlotError> {
    let ctx = Context {
        report,
        data,
        options,
    };
    svg_guarded(FIGURES[index], options.size, || describe(index, &ctx))
}

/// The cost/error figure of [`pareto`] as an SVG document in memory.
pub fn pareto_svg(report: &CompareReport, observable: Observable) -> Result<String, PlotError> {
    svg_guarded("pareto", PlotOptions::default().size, || {
        pareto::figure(report, observable)
    })
}
