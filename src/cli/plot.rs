//! `sweep plot`: the study's six figures from a campaign's analysis.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::analysis::data::variant_name;
use crate::analysis::{self, AnalysisOptions, AnalysisReport};
use crate::plot::{self, Format, PlotOptions};
use crate::store::Store;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PlotFormat {
    Png,
    Svg,
}

/// The command line's image format, for the figures (which know no clap).
impl From<PlotFormat> for Format {
    fn from(f: PlotFormat) -> Format {
        match f {
            PlotFormat::Png => Format::Png,
            PlotFormat::Svg => Format::Svg,
        }
    }
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Campaign name (default: the latest campaign in the database).
    #[arg(long)]
    pub campaign: Option<String>,
    /// The variant to draw (its label; default: the campaign's reference
    /// variant, the first value of every axis).
    #[arg(long)]
    pub variant: Option<String>,
    /// Directory for the figures (created if missing).
    #[arg(long, default_value = "figures")]
    pub out: PathBuf,
    /// Image format (1200×800 PNG, or SVG).
    #[arg(long, value_enum, default_value_t = PlotFormat::Png)]
    pub format: PlotFormat,
    /// Rate of figure 1, pressure against time (default: v1, or the fastest
    /// rate with finished jobs).
    #[arg(long)]
    pub rate: Option<String>,
    /// Run the analysis again (with the stored report's options, or the
    /// defaults) instead of drawing the stored report.
    #[arg(long)]
    pub reanalyze: bool,
}

pub fn run(args: &PlotArgs) -> anyhow::Result<()> {
    let db = super::resolve_db(&args.db)?;
    let (label, data, stored) = {
        let store = Store::open_read_only(&db)?;
        let variant = match &args.variant {
            Some(v) => Some(v.clone()),
            None => {
                // The reference variant: the spec's, else the first.
                let Some((id, _)) = store.find_campaign(args.campaign.as_deref())? else {
                    anyhow::bail!(
                        "{}",
                        super::campaign_not_found(&store, args.campaign.as_deref())?
                    )
                };
                let c = store.stored_campaign(id)?;
                let reference = c
                    .spec
                    .compare
                    .reference
                    .clone()
                    .unwrap_or_else(|| c.variants[0].label.clone());
                if c.variants.len() > 1 {
                    errln!(
                        "drawing variant {}, the reference of {} variants (--variant draws another)",
                        variant_name(&reference),
                        c.variants.len()
                    );
                }
                Some(reference)
            }
        };
        let mut selection =
            super::analyze::select(&store, args.campaign.as_deref(), variant.as_deref(), "plot")?;
        let (v, data) = selection.variants.remove(0);
        let stored = store.analysis_report(selection.campaign.id, &v.label);
        (v.label, data, stored)
    };
    if let Some(rate) = &args.rate {
        match data.rates.iter().find(|r| &r.name == rate) {
            None => {
                let names: Vec<&str> = data.rates.iter().map(|r| r.name.as_str()).collect();
                anyhow::bail!(
                    "--rate: campaign {} has no rate {rate:?} (rates: {})",
                    data.campaign,
                    names.join(", ")
                );
            }
            Some(r) if r.jobs.is_empty() => {
                anyhow::bail!("--rate: rate {rate} has no finished job yet");
            }
            Some(_) => {}
        }
    }
    let analyze_again = |options: &AnalysisOptions| -> anyhow::Result<AnalysisReport> {
        let mut reports =
            super::analyze::analyze_db(&db, Some(data.campaign.as_str()), Some(&label), options)?;
        Ok(reports.remove(0).1)
    };
    let report = match stored {
        Ok(Some(report)) if !args.reanalyze => {
            let done_now: usize = data.rates.iter().map(|r| r.jobs.len()).sum();
            let done_then: usize = report.rates.iter().map(|r| r.jobs_done).sum();
            if done_now != done_then {
                errln!(
                    "warning: the stored analysis covers {done_then} finished jobs, the database now has {done_now}: \
                     figure 1 shows them all, the others the stored analysis (run `sweep analyze` or pass --reanalyze)"
                );
            }
            report
        }
        Ok(stored) => analyze_again(&stored.map(|r| r.options).unwrap_or_default())?,
        Err(e) if args.reanalyze => {
            errln!("warning: {e}; analysing again with the default options");
            analyze_again(&AnalysisOptions::default())?
        }
        Err(e) => {
            // Not fatal, and the stored analysis is left as it is.
            errln!(
                "warning: {e}; drawing from a fresh analysis with the default options (not stored; \
                 --reanalyze stores it)"
            );
            analysis::analyze(&data, &AnalysisOptions::default())
        }
    };
    let format = Format::from(args.format);
    let options = PlotOptions {
        pressure_time_rate: args.rate.clone(),
        ..PlotOptions::default()
    };
    for path in plot::draw_all_with(&report, &data, &args.out, format, &options)? {
        outln!("{}", path.display());
    }
    Ok(())
}
