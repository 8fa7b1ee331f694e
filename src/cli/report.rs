//! `sweep report`: one self-contained HTML page of a campaign, from a
//! read-only connection (it works while `sweep run` writes, and says the
//! page is partial); analyses and comparisons that are not stored or not
//! current are computed for the page and not stored.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use clap::Args;

use crate::analysis::compare::{self, VariantData};
use crate::analysis::data::{variant_name, CampaignData};
use crate::analysis::observables::Observable;
use crate::analysis::{self, AnalysisOptions, AnalysisReport};
use crate::engine::{JobParams, Simulation};
use crate::plot::{self, packing, PlotOptions};
use crate::report::{
    self, Applies, ComparisonPart, FiguresPart, Generator, Page, Picture, Source, VariantAnalysis,
};
use crate::snapshot::Snapshot;
use crate::store::analysis::StoredCampaign;
use crate::store::report::SnapshotRecordOf;
use crate::store::Store;
use crate::sweep::spec::tolerance_of;

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Campaign name (default: the latest campaign in the database).
    #[arg(long)]
    pub campaign: Option<String>,
    /// The HTML file to write (default: <campaign>-report.html next to the
    /// database; `-` for standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Most packing pictures on a page (one per rate of the drawn variant).
const MAX_PICTURES: usize = 6;
/// The observable of the Pareto figure (`sweep compare`'s default).
const PARETO_OBSERVABLE: Observable = Observable::P095;

pub fn run(args: &ReportArgs) -> anyhow::Result<()> {
    let db = super::resolve_db(&args.db)?;
    let store = Store::open_read_only(&db)?;
    let Some((id, name)) = store.find_campaign(args.campaign.as_deref())? else {
        anyhow::bail!(
            "{}",
            super::campaign_not_found(&store, args.campaign.as_deref())?
        )
    };
    let html = build(&store, &db, id)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| db.with_file_name(format!("{name}-report.html")));
    let mut sink = super::output(&out)?;
    std::io::Write::write_all(&mut sink, html.as_bytes())
        .and_then(|()| std::io::Write::flush(&mut sink))
        .with_context(|| format!("{}: cannot write", out.display()))?;
    if out.as_os_str() != "-" {
        outln!("{}", out.display());
    }
    Ok(())
}

/// Read everything the page shows, compute what is not stored, render.
fn build(store: &Store, db: &Path, campaign_id: i64) -> anyhow::Result<String> {
    let stored = store.stored_campaign(campaign_id)?;
    let record = store.campaign_record(campaign_id)?;
    let invocations = store.invocations_of(&record.name)?;
    let verifications = store.verifications_of(campaign_id)?;
    let jobs = store.jobs(campaign_id)?;
    let mut variants: Vec<(String, Option<CampaignData>, VariantAnalysis)> = Vec::new();
    for v in &stored.variants {
        let data = store.campaign_data(&stored, v)?;
        let analysis = variant_analysis(store, &stored, &data, &jobs)?;
        let data = (!data.rates.iter().all(|r| r.jobs.is_empty())).then_some(data);
        variants.push((v.label.clone(), data, analysis));
    }
    let mut notes = Vec::new();
    let comparison = comparison(store, &stored, &variants)?;
    let reference = reference_label(&stored);
    let figures = figures(&variants, &reference, &mut notes);
    let pictures = pictures(store, db, campaign_id, &reference, &mut notes)?;
    let page = Page {
        generator: Generator {
            at: crate::provenance::utc_now(),
            program_version: env!("CARGO_PKG_VERSION").to_string(),
            build_id: crate::provenance::build_id().to_string(),
            model_version: crate::engine::MODEL_VERSION,
            host: crate::provenance::host_name(),
        },
        campaign: &record,
        invocations: &invocations,
        verifications: &verifications,
        variant_labels: stored.variants.iter().map(|v| v.label.clone()).collect(),
        rate_names: stored.spec.rates.iter().map(|r| r.name.clone()).collect(),
        adaptive_rates: stored
            .spec
            .rates
            .iter()
            .filter(|r| r.seeds.adaptive().is_some())
            .map(|r| r.name.clone())
            .collect(),
        jobs: &jobs,
        writer: crate::store::Store::writer(db),
        analyses: variants.into_iter().map(|(_, _, a)| a).collect(),
        comparison,
        figures,
        pictures,
        notes,
    };
    Ok(report::render(&page))
}

/// The reference variant: the spec's `compare.reference`, else the first.
fn reference_label(stored: &StoredCampaign) -> String {
    stored
        .spec
        .compare
        .reference
        .clone()
        .unwrap_or_else(|| stored.variants[0].label.clone())
}

/// A variant's analysis: the stored one when it covers exactly the jobs
/// finished now, else computed (with the stored options, or the defaults).
fn variant_analysis(
    store: &Store,
    stored: &StoredCampaign,
    data: &CampaignData,
    jobs: &[crate::store::JobRow],
) -> anyhow::Result<VariantAnalysis> {
    let label = data.variant.clone();
    if data.rates.iter().all(|r| r.jobs.is_empty()) {
        let mine: Vec<_> = jobs.iter().filter(|j| j.variant == label).collect();
        let failed = mine
            .iter()
            .filter(|j| j.status == crate::store::JobStatus::Failed)
            .count();
        let why = if failed == mine.len() && failed > 0 {
            format!("every one of its {failed} jobs failed (section 2 says why)")
        } else {
            format!("none of its {} jobs has finished yet", mine.len())
        };
        return Ok(VariantAnalysis {
            label,
            analysis: Applies::No(why),
        });
    }
    let done: Vec<usize> = data.rates.iter().map(|r| r.jobs.len()).collect();
    let (options, why) = match store.dated_analysis(stored.id, &label) {
        Ok(Some(d)) => {
            let then: Vec<usize> = d.value.rates.iter().map(|r| r.jobs_done).collect();
            if then == done {
                let source = Source::Stored {
                    created_at: d.created_at,
                };
                return Ok(VariantAnalysis {
                    label,
                    analysis: Applies::Yes((d.value, source)),
                });
            }
            let (n_then, n_now): (usize, usize) = (then.iter().sum(), done.iter().sum());
            (
                d.value.options,
                format!("the stored analysis of {} covers {n_then} finished jobs, the database now has {n_now}; with its options", d.created_at),
            )
        }
        Ok(None) => (
            AnalysisOptions::default(),
            "none is stored; with the default options".into(),
        ),
        Err(e) => (
            AnalysisOptions::default(),
            format!("the stored one does not read ({e}); with the default options"),
        ),
    };
    let report = analysis::analyze(data, &options);
    Ok(VariantAnalysis {
        label,
        analysis: Applies::Yes((report, Source::Computed { why })),
    })
}

/// The analysis of a variant of `variants`, if it has one.
fn analysis_of<'a>(
    variants: &'a [(String, Option<CampaignData>, VariantAnalysis)],
    label: &str,
) -> Option<(&'a CampaignData, &'a AnalysisReport)> {
    variants
        .iter()
        .find(|(l, _, _)| l == label)
        .and_then(|(_, data, a)| match (data, &a.analysis) {
            (Some(d), Applies::Yes((r, _))) => Some((d, r)),
            _ => None,
        })
}

/// The comparison of the variants: the stored one when it covers exactly the
/// jobs finished now, else computed as `sweep compare` does (its defaults).
fn comparison(
    store: &Store,
    stored: &StoredCampaign,
    variants: &[(String, Option<CampaignData>, VariantAnalysis)],
) -> anyhow::Result<Applies<ComparisonPart>> {
    if stored.variants.len() < 2 {
        return Ok(Applies::No(
            "Not applicable: the campaign has one variant (its spec has no axes), so there is nothing to compare.".into(),
        ));
    }
    let finished: Vec<(&str, &CampaignData)> = variants
        .iter()
        .filter_map(|(l, d, _)| d.as_ref().map(|d| (l.as_str(), d)))
        .collect();
    let covers = |r: &compare::CompareReport| {
        let counts = finished.iter().flat_map(|(l, d)| {
            d.rates
                .iter()
                .filter(|x| !x.jobs.is_empty())
                .map(move |x| (*l, x.name.as_str(), x.jobs.len()))
        });
        let expected: Vec<(&str, &str, usize)> = counts.collect();
        expected.len() == r.costs.len()
            && expected.iter().all(|(v, rate, n)| {
                r.costs
                    .iter()
                    .any(|c| c.variant == *v && c.rate == *rate && c.jobs == *n)
            })
    };
    let (report, source) = match store.stored_comparison(stored.id)? {
        Some(d) if covers(&d.value) => (
            d.value,
            Source::Stored {
                created_at: d.created_at,
            },
        ),
        other => {
            let why = match other {
                Some(d) => format!(
                    "the comparison stored on {} does not cover the jobs finished now",
                    d.created_at
                ),
                None => "`sweep compare` has not stored one".into(),
            };
            match compute_comparison(stored, variants) {
                Ok(r) => (
                    r,
                    Source::Computed {
                        why: format!("{why}; with the spec's reference and tolerances"),
                    },
                ),
                Err(no) => return Ok(Applies::No(no)),
            }
        }
    };
    let pareto = plot::pareto_svg(&report, PARETO_OBSERVABLE).map_err(|e| e.to_string());
    Ok(Applies::Yes(ComparisonPart {
        report,
        source,
        observable: PARETO_OBSERVABLE.name().to_string(),
        pareto,
    }))
}

/// `sweep compare`'s report with its defaults, from the page's analyses.
fn compute_comparison(
    stored: &StoredCampaign,
    variants: &[(String, Option<CampaignData>, VariantAnalysis)],
) -> Result<compare::CompareReport, String> {
    let inputs: Vec<VariantData> = variants
        .iter()
        .filter_map(|(label, _, _)| {
            analysis_of(variants, label).map(|(data, report)| VariantData {
                label: label.clone(),
                data: data.clone(),
                fits: compare::EnsembleFits::of(report),
            })
        })
        .collect();
    let (reference, source) = match &stored.spec.compare.reference {
        Some(r) => (r.clone(), "spec"),
        None => (
            stored.variants[0].label.clone(),
            "first value of every axis",
        ),
    };
    let Some(index) = inputs.iter().position(|v| v.label == reference) else {
        return Err(format!(
            "No comparison: the reference variant {} has no finished job yet.",
            variant_name(&reference)
        ));
    };
    let tolerance = |o: Observable| tolerance_of(&stored.spec.compare, o);
    let mut r = compare::compare(
        &stored.name,
        &inputs,
        index,
        source,
        &Observable::ALL,
        &tolerance,
    );
    for (label, _, a) in variants {
        if let Applies::No(why) = &a.analysis {
            r.notes.push(format!(
                "variant {}: {why}: not compared",
                variant_name(label)
            ));
        }
    }
    Ok(r)
}

/// The six figures of the reference variant (or, without its analysis, the
/// first variant that has one).
fn figures(
    variants: &[(String, Option<CampaignData>, VariantAnalysis)],
    reference: &str,
    notes: &mut Vec<String>,
) -> Applies<FiguresPart> {
    let chosen = analysis_of(variants, reference)
        .map(|x| (reference.to_string(), x))
        .or_else(|| {
            variants
                .iter()
                .find_map(|(l, _, _)| analysis_of(variants, l).map(|x| (l.clone(), x)))
        });
    let Some((label, (data, report))) = chosen else {
        return Applies::No(
            "No figures: no variant has a finished job yet, so there is nothing to draw.".into(),
        );
    };
    if label != reference {
        notes.push(format!(
            "figures: the reference variant {} has no finished job: figures drawn for variant {}",
            variant_name(reference),
            variant_name(&label)
        ));
    }
    let options = PlotOptions::default();
    let figures = (0..plot::FIGURES.len())
        .map(|k| {
            let svg = plot::figure_svg(k, report, data, &options).map_err(|e| e.to_string());
            if let Err(e) = &svg {
                notes.push(format!("figure {}: {e}", plot::FIGURES[k]));
            }
            (plot::FIGURES[k], svg)
        })
        .collect();
    Applies::Yes(FiguresPart {
        variant: label,
        figures,
    })
}

/// The last recorded snapshot of one job per rate (its lowest seed) of the
/// reference variant, or of the first variant with snapshots.
fn pictures(
    store: &Store,
    db: &Path,
    campaign_id: i64,
    reference: &str,
    notes: &mut Vec<String>,
) -> anyhow::Result<Applies<Vec<Picture>>> {
    let all = store.campaign_snapshots(campaign_id)?;
    let Some(first) = all.iter().find(|s| s.variant == reference).or(all.first()) else {
        return Ok(Applies::No(
            "No packing pictures: no job of this campaign recorded snapshots (its spec has no \"snapshots\"; \
             `sweep snapshot` draws a job's last checkpoint)."
                .into(),
        ));
    };
    let variant = first.variant.clone();
    let mut chosen: Vec<&SnapshotRecordOf> = Vec::new();
    for s in all.iter().filter(|s| s.variant == variant) {
        match chosen.iter().position(|c| c.rate == s.rate) {
            // A later step of the same job (rows come in step order).
            Some(k) if chosen[k].job_id == s.job_id => chosen[k] = s,
            Some(_) => {}
            None if chosen.len() < MAX_PICTURES => chosen.push(s),
            None => {}
        }
    }
    let mut pictures = Vec::new();
    for s in chosen {
        match picture(store, db, s) {
            Ok(p) => pictures.push(p),
            Err(e) => notes.push(format!("packing picture of job {}: {e:#}", s.job_id)),
        }
    }
    Ok(Applies::Yes(pictures))
}

fn picture(store: &Store, db: &Path, s: &SnapshotRecordOf) -> anyhow::Result<Picture> {
    let params: JobParams = serde_json::from_str(&s.params_json)
        .with_context(|| format!("{}: job {}: params_json", db.display(), s.job_id))?;
    let (bytes, verdict) = store
        .snapshot_state(&s.job_id, s.meta.step)?
        .with_context(|| {
            format!(
                "{}: job {}: no snapshot at step {}",
                db.display(),
                s.job_id,
                s.meta.step
            )
        })?;
    anyhow::ensure!(
        verdict != crate::store::Verdict::Damaged,
        "{}: job {}: its snapshot at step {} does not match its checksum (damaged): not drawn",
        db.display(),
        s.job_id,
        s.meta.step
    );
    let sim = Simulation::restore(&params, &bytes)
        .map_err(|e| anyhow::anyhow!("{}: job {}: {e}", db.display(), s.job_id))?;
    let options = packing::PictureOptions {
        size_px: 600,
        ..Default::default()
    };
    let svg = packing::svg_string(&Snapshot::of(&sim, &s.job_id), &options)?;
    let m = &s.meta;
    Ok(Picture {
        svg,
        caption: format!(
            "variant {}, rate {}, seed {}: snapshot {:?} at step {} ({}), density {:.3}, t = {:.3} ns",
            variant_name(&s.variant),
            s.rate,
            s.seed,
            m.label,
            m.step,
            m.phase,
            m.density,
            m.time_ns
        ),
    })
}
