//! `sweep snapshot`: a job's state as a LAMMPS dump, extended XYZ or CSV: at
//! its last checkpoint (its final state once it is done), or at the
//! snapshots it recorded (`--list`, `--point`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};

use crate::engine::{JobParams, Simulation};
use crate::snapshot::Snapshot;
use crate::store::lookup::JobRef;
use crate::store::snapshots::SnapshotInfo;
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
    /// List the snapshots the job recorded (the spec's `snapshots`) and stop.
    #[arg(long)]
    pub list: bool,
    /// Which state: `last` (the last checkpoint: the final state once the job
    /// is done), a recorded snapshot by its index in `--list` or by a label
    /// (`start`, `end of compression`, `rho=0.8`, `t=1 ns`), or `all` (every
    /// recorded snapshot, one frame each, in one file).
    #[arg(long, default_value = "last")]
    pub point: String,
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

/// The one job the arguments name.
fn select_job(store: &Store, db: &Path, args: &SnapshotArgs) -> anyhow::Result<JobRef> {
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
    match <[JobRef; 1]>::try_from(found) {
        Ok([one]) => Ok(one),
        Err(found) if found.is_empty() => bail!("{}: no job matches {asked}", db.display()),
        Err(many) => bail!(
            "{}: {asked} matches {} jobs; say which (--job ID, --campaign, --variant): {}",
            db.display(),
            many.len(),
            many.iter().map(describe).collect::<Vec<_>>().join("; ")
        ),
    }
}

/// The recorded snapshots `point` names (an index or a label; `all`).
fn select_points<'a>(
    db: &Path,
    job: &JobRef,
    recorded: &'a [SnapshotInfo],
    point: &str,
) -> anyhow::Result<Vec<&'a SnapshotInfo>> {
    let chosen: Vec<&SnapshotInfo> = if point == "all" {
        recorded.iter().collect()
    } else if let Ok(k) = point.parse::<usize>() {
        recorded.get(k).into_iter().collect()
    } else {
        recorded
            .iter()
            .filter(|s| s.meta.label.split("; ").any(|l| l == point))
            .collect()
    };
    if chosen.is_empty() {
        let have = if recorded.is_empty() {
            "it recorded none (ask for them with the spec's \"snapshots\"; its last checkpoint is --point last)".to_string()
        } else {
            format!(
                "it has {}: {}",
                recorded.len(),
                recorded
                    .iter()
                    .map(|s| format!("{} {:?}", s.index, s.meta.label))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        bail!(
            "{}: job {}: no snapshot {point:?}; {have}",
            db.display(),
            describe(job)
        );
    }
    Ok(chosen)
}

fn print_list(job: &JobRef, recorded: &[SnapshotInfo]) -> anyhow::Result<()> {
    outln!("job {}: {} snapshot(s)", describe(job), recorded.len());
    if recorded.is_empty() {
        return Ok(());
    }
    outln!(
        "{:>5} {:>12} {:<12} {:>8} {:>12} {:>9}  label",
        "index",
        "step",
        "phase",
        "density",
        "time_ns",
        "KiB"
    );
    for SnapshotInfo {
        index,
        meta: s,
        bytes,
    } in recorded
    {
        outln!(
            "{:>5} {:>12} {:<12} {:>8.4} {:>12.6} {:>9.1}  {}",
            index,
            s.step,
            s.phase,
            s.density,
            s.time_ns,
            *bytes as f64 / 1024.0,
            s.label
        );
    }
    Ok(())
}

pub fn run(args: &SnapshotArgs) -> anyhow::Result<()> {
    let db = super::resolve_db(&args.db)?;
    let store = Store::open_read_only(&db)?;
    let job = select_job(&store, &db, args)?;
    let recorded = store.snapshots(&job.id)?;
    if args.list {
        return print_list(&job, &recorded);
    }
    let params: JobParams = serde_json::from_str(&job.params_json)
        .with_context(|| format!("{}: job {}: params_json", db.display(), job.id))?;
    let restore = |bytes: &[u8]| {
        Simulation::restore(&params, bytes)
            .map_err(|e| anyhow::anyhow!("{}: job {}: {e}", db.display(), job.id))
    };
    // (snapshot, what it is) per frame.
    let mut frames = Vec::new();
    if args.point == "last" {
        let Some((step, phase, bytes)) = store.checkpoint_with_phase(&job.id)? else {
            bail!(
                "{}: job {} has no checkpoint yet (it has not run): nothing to export",
                db.display(),
                describe(&job)
            );
        };
        let sim = restore(&bytes)?;
        frames.push((
            Snapshot::of(&sim, &job.id),
            format!("step {step} ({phase}), the last checkpoint"),
        ));
    } else {
        for SnapshotInfo { meta: info, .. } in select_points(&db, &job, &recorded, &args.point)? {
            let bytes = store.snapshot_state(&job.id, info.step)?.with_context(|| {
                format!(
                    "{}: job {}: snapshot at step {}",
                    db.display(),
                    job.id,
                    info.step
                )
            })?;
            let sim = restore(&bytes)?;
            frames.push((
                Snapshot::of(&sim, &job.id),
                format!(
                    "step {} ({}), snapshot {:?}",
                    info.step, info.phase, info.label
                ),
            ));
        }
    }
    if frames.len() > 1 && args.format == SnapshotFormat::Csv {
        bail!(
            "--point {}: {} frames do not fit one CSV table; use --format xyz or dump (one file, a frame each), or one --point at a time",
            args.point,
            frames.len()
        );
    }
    let mut w = super::output(&args.out)?;
    for (snapshot, _) in &frames {
        match args.format {
            SnapshotFormat::Dump => snapshot.write_lammps_dump(&mut w)?,
            SnapshotFormat::Xyz => snapshot.write_extended_xyz(&mut w)?,
            SnapshotFormat::Csv => snapshot.write_csv(&mut w)?,
        }
    }
    w.flush()?;
    let to = if args.out.as_os_str() == "-" {
        String::new()
    } else {
        format!(", to {}", args.out.display())
    };
    match frames.as_slice() {
        [(snapshot, what)] => errln!(
            "job {}: {} particles at {what}{to}",
            describe(&job),
            snapshot.particles.len()
        ),
        _ => errln!("job {}: {} frames{to}", describe(&job), frames.len()),
    }
    Ok(())
}
