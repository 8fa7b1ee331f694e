//! `sweep snapshot`: a job's state at its last checkpoint (its final state
//! once it is done) as a LAMMPS dump, extended XYZ or CSV.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};

use crate::engine::{JobParams, Simulation};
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
    /// Output file (default `-`: standard output).
    #[arg(long, default_value = "-", allow_hyphen_values = true)]
    pub out: PathBuf,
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
    let mut w = super::output(&args.out)?;
    match args.format {
        SnapshotFormat::Dump => snapshot.write_lammps_dump(&mut w)?,
        SnapshotFormat::Xyz => snapshot.write_extended_xyz(&mut w)?,
        SnapshotFormat::Csv => snapshot.write_csv(&mut w)?,
    }
    w.flush()?;
    errln!(
        "job {}: {} particles at step {step} ({phase}), the last checkpoint{}",
        describe(job),
        snapshot.particles.len(),
        if args.out.as_os_str() == "-" {
            String::new()
        } else {
            format!(", to {}", args.out.display())
        }
    );
    Ok(())
}
