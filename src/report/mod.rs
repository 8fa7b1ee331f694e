//! `sweep report`'s page: one self-contained HTML document per campaign
//! (styles inline, figures as inline SVG, no script, no address of anything
//! outside it), built from what the command read and computed.
//!
//! Architecture invariant: no SQL, no CLI and no I/O here: the command
//! gathers a [`Page`] (the store's rows, the analyses, the figures as SVG
//! strings) and [`render`] turns it into text. All escaping is in [`html`].
//!
//! Sections, in order, each with its title ([`SECTIONS`]); one that does not
//! apply says why in one line.

mod analysis;
mod comparison;
mod figures;
mod format;
pub mod html;
mod progress;
mod provenance;

use crate::analysis::compare::CompareReport;
use crate::analysis::data::variant_name;
use crate::analysis::AnalysisReport;
use crate::store::report::{CampaignRecord, InvocationRecord};
use crate::store::JobRow;
use crate::store::JobStatus;
use html::Html;

/// (id, title) of the page's sections, in order.
pub const SECTIONS: [(&str, &str); 6] = [
    ("provenance", "1. Provenance"),
    ("progress", "2. Progress"),
    ("analysis", "3. Analysis"),
    ("comparisons", "4. Comparisons"),
    ("figures", "5. Figures"),
    ("notes", "6. Notes on missing or degenerate data"),
];

/// Who wrote the page: the running program.
#[derive(Clone, Debug)]
pub struct Generator {
    pub at: String,
    pub program_version: String,
    pub build_id: String,
    pub model_version: u32,
    pub host: String,
}

/// Where an analysis or a comparison on the page comes from.
#[derive(Clone, Debug)]
pub enum Source {
    /// Stored in the database at this time, and current (it covers every
    /// finished job).
    Stored { created_at: String },
    /// Computed for this page from the stored samples, and why.
    Computed { why: String },
}

impl Source {
    pub fn describe(&self, what: &str) -> String {
        match self {
            Source::Stored { created_at } => format!(
                "{what}: as stored in the database on {created_at}, current (it covers every finished job)"
            ),
            Source::Computed { why } => format!(
                "{what}: computed for this page from the stored samples with the library's analysis ({why}); not stored"
            ),
        }
    }
}

/// A part of the page that applies, or why it does not.
#[derive(Clone, Debug)]
pub enum Applies<T> {
    Yes(T),
    No(String),
}

/// One variant's analysis, or why it has none.
#[derive(Clone, Debug)]
pub struct VariantAnalysis {
    pub label: String,
    pub analysis: Applies<(AnalysisReport, Source)>,
}

/// The comparison of variants and its Pareto figure.
#[derive(Clone, Debug)]
pub struct ComparisonPart {
    pub report: CompareReport,
    pub source: Source,
    /// The observable of the Pareto figure, and the figure (or why not).
    pub observable: String,
    pub pareto: Result<String, String>,
}

/// The six figures of one variant.
#[derive(Clone, Debug)]
pub struct FiguresPart {
    pub variant: String,
    /// (file stem, SVG or why it failed).
    pub figures: Vec<(&'static str, Result<String, String>)>,
}

/// A packing picture of a recorded snapshot.
#[derive(Clone, Debug)]
pub struct Picture {
    pub caption: String,
    pub svg: String,
}

/// Everything the page shows.
pub struct Page<'a> {
    pub generator: Generator,
    pub campaign: &'a CampaignRecord,
    pub invocations: &'a [InvocationRecord],
    /// What `sweep verify` found for this campaign (or the whole database), newest first.
    pub verifications: &'a [crate::store::verify::Verification],
    /// The spec's variants and rates, in order (variant '' without axes).
    pub variant_labels: Vec<String>,
    pub rate_names: Vec<String>,
    /// Rates whose seeds an adaptive rule adds: more jobs may come than
    /// the database holds (the rule is evaluated by `sweep run`).
    pub adaptive_rates: Vec<String>,
    pub jobs: &'a [JobRow],
    /// The pid of a `sweep run` writing to the database now, if any.
    pub writer: Option<String>,
    pub analyses: Vec<VariantAnalysis>,
    pub comparison: Applies<ComparisonPart>,
    pub figures: Applies<FiguresPart>,
    pub pictures: Applies<Vec<Picture>>,
    /// Notes of the command itself (figures that failed, pictures not drawn).
    pub notes: Vec<String>,
}

impl Page<'_> {
    /// Jobs that have not ended (pending or running): the page is partial.
    pub fn unfinished(&self) -> usize {
        self.jobs
            .iter()
            .filter(|j| matches!(j.status, JobStatus::Pending | JobStatus::Running))
            .count()
    }
}

const STYLE: &str = "
body { font-family: 'DejaVu Sans', Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 80em; padding: 0 1em; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { border-bottom: 2px solid #1f77b4; padding-bottom: 0.1em; margin-top: 2em; }
h3 { margin-top: 1.4em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
.table-title { font-weight: bold; margin: 1em 0 0.2em; break-after: avoid; page-break-after: avoid; }
table { margin-top: 0; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; vertical-align: top; }
th { background: #eef3f8; text-align: left; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.failed { color: #b00; }
pre { background: #f6f6f6; border: 1px solid #ddd; padding: 0.6em; overflow: auto; max-height: 30em; font-size: 0.85em; white-space: pre-wrap; }
.banner { padding: 0.8em 1em; border-radius: 4px; font-weight: bold; font-size: 1.1em; }
.partial { background: #fff3cd; border: 2px solid #d9a400; color: #6b4e00; }
.complete { background: #e3f4e3; border: 2px solid #2ca02c; color: #1b5e1b; }
.na { color: #666; font-style: italic; }
.convention { background: #eef3f8; padding: 0.5em 0.8em; border-left: 4px solid #1f77b4; }
figure { margin: 1em 0; break-inside: avoid; page-break-inside: avoid; }
figure svg { width: 100%; height: auto; max-width: 60em; display: block; }
figcaption { font-size: 0.9em; color: #444; }
.pictures { display: flex; flex-wrap: wrap; gap: 1em; }
.pictures figure { width: 30em; }
@media print {
  body { margin: 0; max-width: none; font-size: 10pt; }
  pre { max-height: none; overflow: visible; }
  h2 { break-after: avoid; page-break-after: avoid; }
  table { break-inside: auto; }
  tr { break-inside: avoid; }
  .pictures figure { width: 45%; }
}
";

/// The page as one HTML document.
pub fn render(page: &Page) -> String {
    let mut h = Html::default();
    let title = format!("sweep report: campaign {}", page.campaign.name);
    h.raw("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">");
    h.raw("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">");
    h.element("title", "", &title);
    // The style sheet is the page's own constant text (no data in it).
    h.raw(&format!("<style>{STYLE}</style></head><body>"));
    h.element("h1", "", &title);
    h.paragraph(&format!(
        "Written {} by sweep {} (build {}) on {}, from the database alone (read-only).",
        page.generator.at,
        page.generator.program_version,
        page.generator.build_id,
        page.generator.host
    ));
    banner(&mut h, page);
    contents(&mut h);
    provenance::section(&mut h, page);
    progress::section(&mut h, page);
    analysis::section(&mut h, page);
    comparison::section(&mut h, page);
    figures::section(&mut h, page);
    notes_section(&mut h, page);
    h.raw("</body></html>\n");
    h.finish()
}

/// Partial or complete, prominently.
fn banner(h: &mut Html, page: &Page) {
    let total = page.jobs.len();
    let count = |s: JobStatus| page.jobs.iter().filter(|j| j.status == s).count();
    let (done, failed) = (count(JobStatus::Done), count(JobStatus::Failed));
    let (running, pending) = (count(JobStatus::Running), count(JobStatus::Pending));
    if page.unfinished() > 0 || page.writer.is_some() {
        let writer = match &page.writer {
            Some(pid) => format!(" A `sweep run` (pid {pid}) is writing to the database now."),
            None => String::new(),
        };
        h.element(
            "p",
            "id=\"status\" class=\"banner partial\"",
            &format!(
                "PARTIAL REPORT: {} of {total} jobs have ended ({done} done, {failed} failed); \
                 {running} running, {pending} pending.{writer} Everything below covers the jobs finished so far.",
                done + failed
            ),
        );
    } else {
        // An adaptive rule may still ask for seeds that are not jobs yet.
        let adaptive = if page.adaptive_rates.is_empty() {
            String::new()
        } else {
            format!(
                " Rate(s) {} add seeds by an adaptive rule: if the rule has not stopped, \
                 running the spec again adds jobs (`sweep status` shows each rule's state).",
                page.adaptive_rates.join(", ")
            )
        };
        h.element(
            "p",
            "id=\"status\" class=\"banner complete\"",
            &format!(
                "Complete: every one of its {total} jobs has ended ({done} done, {failed} failed).{adaptive}"
            ),
        );
    }
}

fn contents(h: &mut Html) {
    h.open("nav", "");
    h.open("ol", "");
    for (id, title) in SECTIONS {
        let text = title.split_once(". ").map_or(title, |(_, t)| t);
        h.raw(&format!(
            "<li><a href=\"#{id}\">{}</a></li>",
            html::escape(text)
        ));
    }
    h.close("ol");
    h.close("nav");
}

/// Every note the analyses and the comparison made, and the page's own.
fn notes_section(h: &mut Html, page: &Page) {
    let (id, title) = SECTIONS[5];
    h.section(id, title, |h| {
        let mut notes: Vec<String> = Vec::new();
        for v in &page.analyses {
            let who = format!("variant {}", variant_name(&v.label));
            match &v.analysis {
                Applies::Yes((r, _)) => {
                    notes.extend(r.notes.iter().map(|n| format!("{who}: {n}")));
                    for f in r.relaxation_fits.iter().filter(|f| !f.fit.note.is_empty()) {
                        notes.push(format!(
                            "{who}: relaxation fit of {}: {}",
                            f.rate, f.fit.note
                        ));
                    }
                }
                Applies::No(why) => notes.push(format!("{who}: not analysed: {why}")),
            }
        }
        if let Applies::Yes(c) = &page.comparison {
            notes.extend(c.report.notes.iter().map(|n| format!("comparison: {n}")));
        }
        notes.extend(page.notes.iter().cloned());
        if notes.is_empty() {
            h.not_applicable("No notes: the analysis found no missing or degenerate data.");
            return;
        }
        h.open("ul", "id=\"note-list\"");
        for n in &notes {
            h.element("li", "", n);
        }
        h.close("ul");
    });
}
