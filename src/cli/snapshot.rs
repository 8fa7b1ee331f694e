//! `sweep snapshot`: a job's state as a LAMMPS dump, extended XYZ or CSV, its
//! contacts as CSV, and pictures of the packing (PNG, SVG; a GIF of several
//! frames): at its last checkpoint (its final state once it is done), or at
//! the snapshots it recorded (`--list`, `--point`).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};

use crate::engine::{JobParams, Simulation};
use crate::plot::packing::{self, ColourBy, PictureOptions};
use crate::snapshot::Snapshot;
use crate::store::lookup::JobRef;
use crate::store::snapshots::SnapshotInfo;
use crate::store::{Store, StoredCheckpoint, Verdict};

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

impl SnapshotFormat {
    /// Write one frame in this format.
    pub fn write(self, snapshot: &Snapshot, w: &mut dyn Write) -> std::io::Result<()> {
        match self {
            SnapshotFormat::Dump => snapshot.write_lammps_dump(w),
            SnapshotFormat::Xyz => snapshot.write_extended_xyz(w),
            SnapshotFormat::Csv => snapshot.write_csv(w),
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
    /// An animation of the job's recorded snapshots (those --point chooses;
    /// all of them by default), one frame each.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<PathBuf>,
    /// Time each frame of the GIF is shown, ms.
    #[arg(long, value_name = "MS", default_value_t = 500, requires = "gif")]
    pub frame_ms: u32,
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

/// The frames `point` names: (snapshot, what it is).
fn collect_frames(
    store: &Store,
    db: &Path,
    job: &JobRef,
    params: &JobParams,
    recorded: &[SnapshotInfo],
    point: &str,
) -> anyhow::Result<Vec<(Snapshot, String)>> {
    let restore = |bytes: &[u8]| {
        Simulation::restore(params, bytes)
            .map_err(|e| anyhow::anyhow!("{}: job {}: {e}", db.display(), job.id))
    };
    let mut frames = Vec::new();
    if point == "last" {
        let Some((
            phase,
            StoredCheckpoint {
                step,
                bytes,
                verdict,
            },
        )) = store.checkpoint_with_phase(&job.id)?
        else {
            bail!(
                "{}: job {} has no checkpoint yet (it has not run): nothing to export",
                db.display(),
                describe(job)
            );
        };
        if verdict == Verdict::Damaged {
            bail!(
                "{}: job {}: its checkpoint at step {step} does not match its checksum (the stored bytes are damaged): not exported; `sweep run` restarts the job",
                db.display(),
                describe(job)
            );
        }
        let sim = restore(&bytes)?;
        frames.push((
            Snapshot::of(&sim, &job.id),
            format!("step {step} ({phase}), the last checkpoint"),
        ));
    } else {
        for SnapshotInfo { meta: info, .. } in select_points(db, job, recorded, point)? {
            let (bytes, verdict) =
                store.snapshot_state(&job.id, info.step)?.with_context(|| {
                    format!(
                        "{}: job {}: snapshot at step {}",
                        db.display(),
                        job.id,
                        info.step
                    )
                })?;
            if verdict == Verdict::Damaged {
                bail!(
                    "{}: job {}: its snapshot at step {} does not match its checksum (the stored bytes are damaged): not drawn",
                    db.display(),
                    describe(job),
                    info.step
                );
            }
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
    Ok(frames)
}

/// Refuse what several frames cannot give.
fn check_frames(args: &SnapshotArgs, point: &str, frames: usize) -> anyhow::Result<()> {
    let several = frames > 1;
    if several && args.format == SnapshotFormat::Csv && args.gif.is_none() {
        bail!(
            "--point {point}: {} frames do not fit one CSV table; use --format xyz or dump (one file, a frame each), or one --point at a time",
            frames
        );
    }
    for (option, given) in [
        ("--contacts", &args.contacts),
        ("--png", &args.png),
        ("--svg", &args.svg),
    ] {
        if several && given.is_some() {
            bail!(
                "{option} draws one state, --point {point} gives {} frames: choose one --point (or --gif for all)",
                frames
            );
        }
    }
    Ok(())
}

/// Write what the arguments ask for; returns what was written, for the summary.
fn write_outputs(
    args: &SnapshotArgs,
    frames: &[(Snapshot, String)],
) -> anyhow::Result<Vec<String>> {
    let mut written = Vec::new();
    let extras =
        args.png.is_some() || args.svg.is_some() || args.contacts.is_some() || args.gif.is_some();
    let out = match (&args.out, extras) {
        (Some(out), _) => Some(out.clone()),
        (None, false) => Some(PathBuf::from("-")),
        (None, true) => None,
    };
    if let Some(out) = &out {
        let mut w = super::output(out)?;
        for (snapshot, _) in frames {
            args.format.write(snapshot, &mut w)?;
        }
        w.flush()?;
        if out.as_os_str() != "-" {
            written.push(out.display().to_string());
        }
    }
    let (first, _) = &frames[0];
    if let Some(path) = &args.contacts {
        let mut w = super::output(path)?;
        first.write_contacts_csv(&mut w)?;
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
        packing::render_png(first, &options, path)?;
        written.push(path.display().to_string());
    }
    if let Some(path) = &args.svg {
        packing::render_svg(first, &options, path)?;
        written.push(path.display().to_string());
    }
    if let Some(path) = &args.gif {
        let snapshots: Vec<Snapshot> = frames.iter().map(|(s, _)| s.clone()).collect();
        packing::render_gif(&snapshots, &options, args.frame_ms, path)?;
        written.push(format!(
            "{} frame(s) to {}",
            snapshots.len(),
            path.display()
        ));
    }
    Ok(written)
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
    // A GIF animates the recorded snapshots: all of them unless --point
    // says which.
    let point = match (&args.gif, args.point.as_str()) {
        (Some(_), "last") => "all",
        (_, p) => p,
    };
    let frames = collect_frames(&store, &db, &job, &params, &recorded, point)?;
    check_frames(args, point, frames.len())?;
    let written = write_outputs(args, &frames)?;
    let to = if written.is_empty() {
        String::new()
    } else {
        format!(", to {}", written.join(", "))
    };
    match frames.as_slice() {
        [(snapshot, what)] => errln!(
            "job {}: {} particles, {} contacts at {what}{to}",
            describe(&job),
            snapshot.particles.len(),
            snapshot.contacts.len()
        ),
        _ => errln!("job {}: {} frames{to}", describe(&job), frames.len()),
    }
    Ok(())
}
