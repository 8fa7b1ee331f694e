//! `sweep snapshot`: a job's state at its last checkpoint (its final state
//! once it is done) as a LAMMPS dump, extended XYZ or CSV, its contacts as
//! CSV, and pictures of the packing (PNG, SVG).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};

use crate::engine::{JobParams, Simulation};
use crate::plot::packing::{self, ColourBy, PictureOptions};
use crate::snapshot::Snapshot;
use crate::store::lookup::JobRef;
use crate::store::Store;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SnapshotFormat {
    /// LAMMPS dump (custom, columns named), SI units.
    Dump,
    /// Extended XYZ with the cell (OVITO), nm, m/s, rad/s, nN.
    Xyz,
    /// CSV, units in the column names.
    Csv,
}

/// What the disks of a picture are coloured by.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ColourArg {
    /// Each particle's contact pressure (its share of the contacts' virial), MPa.
    Pressure,
    /// Touching and bonded contacts per particle.
    Coordination,
    /// |v|, m/s.
    Speed,
    /// One grey.
    None,
}

impl From<ColourArg> for ColourBy {
    fn from(c: ColourArg) -> Self {
        match c {
            ColourArg::Pressure => ColourBy::Pressure,
            ColourArg::Coordination => ColourBy::Coordination,
            ColourArg::Speed => ColourBy::Speed,
            ColourArg::None => ColourBy::None,
        }
    }
}

#[derive(Debug, Args)]
pub struct SnapshotArgs {
    /// Database (default: the most recently written results/*.sqlite).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// The job: its id or a prefix of it (as `sweep status` prints it).
    #[arg(long, conflicts_with_all = ["rate", "seed"])]
    pub job: Option<String>,
    /// Or by rate and seed (and campaign and variant where they are needed).
    #[arg(long, requires = "seed")]
    pub rate: Option<String>,
    #[arg(long, requires = "rate", allow_hyphen_values = true, value_parser = super::seed_number)]
    pub seed: Option<u64>,
    #[arg(long)]
    pub campaign: Option<String>,
    #[arg(long)]
    pub variant: Option<String>,
    #[arg(long, value_enum, default_value_t = SnapshotFormat::Xyz)]
    pub format: SnapshotFormat,
    /// Output file of the particles (`-`: standard output, the default
    /// unless only pictures or contacts are asked for).
    #[arg(long, allow_hyphen_values = true)]
    pub out: Option<PathBuf>,
    /// The contacts as CSV (touching and bonded pairs: forces, overlap, bond).
    #[arg(long, value_name = "FILE")]
    pub contacts: Option<PathBuf>,
    /// A picture of the packing in the periodic cell, PNG.
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// The same picture as SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// An animation of the job's snapshots (not yet: see the error).
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// What the disks are coloured by.
    #[arg(long, visible_alias = "color-by", value_enum, default_value_t = ColourArg::Pressure)]
    pub colour_by: ColourArg,
    /// No force chains (lines between the centres of touching pairs).
    #[arg(long)]
    pub no_chains: bool,
    /// No marks on bonded pairs.
    #[arg(long)]
    pub no_bonds: bool,
    /// Width of a picture, pixels (the height follows from the layout).
    #[arg(long, value_name = "PX", default_value_t = 1000, value_parser = clap::value_parser!(u32).range(64..=20000))]
    pub size: u32,
}

fn describe(j: &JobRef) -> String {
    let head = if j.variant.is_empty() {
        String::new()
    } else {
        format!("[{}] ", j.variant)
    };
    format!(
        "{} ({head}{} seed {} of {}, {})",
        &j.id[..12.min(j.id.len())],
        j.rate,
        j.seed,
        if j.campaign.is_empty() {
            "no current campaign"
        } else {
            &j.campaign
        },
        j.status.as_sql()
    )
}

pub fn run(args: &SnapshotArgs) -> anyhow::Result<()> {
    if let Some(gif) = &args.gif {
        bail!(
            "--gif {}: an animation needs the job's stored snapshots (protocol.snapshots), which \
             sweep snapshot cannot read yet; the library draws one (plot::packing::render_gif)",
            gif.display()
        );
    }
    let db = super::resolve_db(&args.db)?;
    let store = Store::open_read_only(&db)?;
    let (found, asked) = match (&args.job, &args.rate, args.seed) {
        (Some(prefix), _, _) => (store.jobs_by_prefix(prefix)?, format!("--job {prefix}")),
        (None, Some(rate), Some(seed)) => (
            store.jobs_at(
                args.campaign.as_deref(),
                args.variant.as_deref(),
                rate,
                seed,
            )?,
            format!("--rate {rate} --seed {seed}"),
        ),
        _ => bail!("give the job: --job ID (or a prefix of it), or --rate NAME --seed N"),
    };
    let job = match found.as_slice() {
        [] => bail!("{}: no job matches {asked}", db.display()),
        [one] => one,
        many => bail!(
            "{}: {asked} matches {} jobs; say which (--job ID, --campaign, --variant): {}",
            db.display(),
            many.len(),
            many.iter().map(describe).collect::<Vec<_>>().join("; ")
        ),
    };
    let Some((step, phase, bytes)) = store.checkpoint_with_phase(&job.id)? else {
        bail!(
            "{}: job {} has no checkpoint yet (it has not run): nothing to export",
            db.display(),
            describe(job)
        );
    };
    let params: JobParams = serde_json::from_str(&job.params_json)
        .with_context(|| format!("{}: job {}: params_json", db.display(), job.id))?;
    let sim = Simulation::restore(&params, &bytes)
        .map_err(|e| anyhow::anyhow!("{}: job {}: {e}", db.display(), job.id))?;
    let snapshot = Snapshot::of(&sim, &job.id);
    let mut written = Vec::new();
    let only_extras = args.png.is_some() || args.svg.is_some() || args.contacts.is_some();
    let out = match (&args.out, only_extras) {
        (Some(out), _) => Some(out.clone()),
        (None, false) => Some(PathBuf::from("-")),
        (None, true) => None,
    };
    if let Some(out) = &out {
        let mut w = super::output(out)?;
        match args.format {
            SnapshotFormat::Dump => snapshot.write_lammps_dump(&mut w)?,
            SnapshotFormat::Xyz => snapshot.write_extended_xyz(&mut w)?,
            SnapshotFormat::Csv => snapshot.write_csv(&mut w)?,
        }
        w.flush()?;
        if out.as_os_str() != "-" {
            written.push(out.display().to_string());
        }
    }
    if let Some(path) = &args.contacts {
        let mut w = super::output(path)?;
        snapshot.write_contacts_csv(&mut w)?;
        w.flush()?;
        written.push(format!("contacts to {}", path.display()));
    }
    let options = PictureOptions {
        colour_by: args.colour_by.into(),
        force_chains: !args.no_chains,
        bonds: !args.no_bonds,
        size_px: args.size,
    };
    if let Some(path) = &args.png {
        packing::render_png(&snapshot, &options, path)?;
        written.push(path.display().to_string());
    }
    if let Some(path) = &args.svg {
        packing::render_svg(&snapshot, &options, path)?;
        written.push(path.display().to_string());
    }
    errln!(
        "job {}: {} particles, {} contacts at step {step} ({phase}), the last checkpoint{}",
        describe(job),
        snapshot.particles.len(),
        snapshot.contacts.len(),
        if written.is_empty() {
            String::new()
        } else {
            format!(", to {}", written.join(", "))
        }
    );
    Ok(())
}
