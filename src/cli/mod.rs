//! Command-line interface: clap arguments (validation only) turned into
//! resolved settings for the library.
//!
//! Output goes through `outln!`/`out!` (stdout) and `errln!` (stderr) rather
//! than `println!`: a closed stdout (`sweep query … | head`) is an error that
//! `main` turns into a quiet exit, and a closed stderr (`sweep run … 2>&1 |
//! head -1`) loses the message and nothing else, so a campaign never dies of
//! its log (its log file keeps every line).

/// `println!` to stdout that returns a write error (a closed pipe) to the caller.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)?;
    }};
}

/// `print!` to stdout that returns a write error (a closed pipe) to the caller.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)?;
    }};
}

/// `eprintln!` that never fails: a closed stderr loses the line, nothing else.
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

pub mod analyze;
pub mod campaign;
pub mod compare;
pub mod plot;
pub mod query;
pub mod report;
pub mod simulate;
pub mod slurm;
pub mod snapshot;
pub mod structure;
pub mod verify;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context};
use clap::{Parser, Subcommand};

use crate::engine::lanes::{Backend, UnsupportedBackend};

/// Parameter sweeps of 2D granular-dynamics compaction of nanopowders.
#[derive(Debug, Parser)]
#[command(name = "sweep", version = version_line(), about, long_about = None)]
pub struct Cli {
    /// Lanes of the pair kernel and the integrator: auto (the fastest this
    /// CPU has), portable, avx2, avx512 or neon. Every backend gives the same
    /// bits; this is for measuring them side by side.
    #[arg(long, global = true, env = "SWEEP_BACKEND", value_parser = parse_backend, default_value = "auto")]
    pub backend: BackendChoice,
    #[command(subcommand)]
    pub command: Command,
}

/// `--backend`: the fastest the CPU has, or one by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    Auto,
    Named(Backend),
}

fn parse_backend(s: &str) -> Result<BackendChoice, String> {
    if s == "auto" {
        return Ok(BackendChoice::Auto);
    }
    let b = Backend::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = Backend::ALL.iter().map(|b| b.name()).collect();
        format!("expected auto, {}", names.join(", "))
    })?;
    if !b.supported() {
        return Err(UnsupportedBackend(b).to_string());
    }
    Ok(BackendChoice::Named(b))
}

/// `sweep --version`: the version, the build, and the kernel's backends on this CPU.
fn version_line() -> &'static str {
    let available: Vec<&str> = Backend::available().iter().map(|b| b.name()).collect();
    let line = format!(
        "{} ({}; kernel backend {} by default, this CPU runs {})",
        env!("CARGO_PKG_VERSION"),
        crate::provenance::build_id(),
        Backend::best(),
        available.join(", ")
    );
    Box::leak(line.into_boxed_str())
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one job (one rate, one seed) from the initial structure to the end
    /// of the post-compression relaxation.
    Simulate(simulate::SimulateArgs),
    /// Show the jobs of a sweep spec, their cost and an estimated wall time.
    Plan(campaign::PlanArgs),
    /// Run (or resume) every unfinished job of a sweep spec, results in SQLite.
    Run(campaign::RunArgs),
    /// Run a campaign on a Slurm cluster: one job array, one shard database
    /// per array task.
    Submit(slurm::SubmitArgs),
    /// Run one array task of a Slurm submission (the batch script calls it).
    Worker(slurm::WorkerArgs),
    /// Bring every Slurm task's shard into the campaign database (idempotent).
    Merge(slurm::MergeArgs),
    /// Progress of the campaigns in a database, and their failures.
    Status(campaign::StatusArgs),
    /// Run SQL on a campaign database, read-only.
    Query(query::QueryArgs),
    /// Ensemble averages, the relaxation law, the rate law and the asymptote.
    Analyze(analyze::AnalyzeArgs),
    /// Draw the study's six figures from a campaign's analysis.
    Plot(plot::PlotArgs),
    /// Compare every variant of a campaign with a reference variant: the
    /// difference of each observable, an equivalence verdict, and the cost.
    Compare(compare::CompareArgs),
    /// One self-contained HTML page of a campaign: provenance, progress,
    /// the analysis tables, comparisons, figures and notes (read-only).
    Report(report::ReportArgs),
    /// Write a job's initial structure (LAMMPS data file or CSV).
    Structure(structure::StructureArgs),
    /// Export a job's state at its last checkpoint (its final state once
    /// done): LAMMPS dump, extended XYZ or CSV.
    Snapshot(snapshot::SnapshotArgs),
    /// Check that the database holds what was computed: SQLite's checks,
    /// stored states' checksums, samples against their hashes, and (with
    /// --replay) finished jobs run again, bit for bit.
    Verify(verify::VerifyArgs),
}

/// Exit status of a `sweep run` that finished with some jobs failed (the
/// others are done). Errors that stop a command exit with 1, usage errors
/// with 2 (clap), an interrupted run with 130.
pub const EXIT_JOBS_FAILED: u8 = 3;
/// Exit status of an interrupted run (Ctrl-C, SIGTERM), after checkpointing.
pub const EXIT_INTERRUPTED: u8 = 130;

/// Run the parsed command and decide the exit code.
pub fn run(cli: Cli) -> anyhow::Result<std::process::ExitCode> {
    let preferred = match cli.backend {
        BackendChoice::Auto => None,
        BackendChoice::Named(b) => Some(b),
    };
    Backend::prefer(preferred)?;
    let ok = |r: anyhow::Result<()>| r.map(|()| std::process::ExitCode::SUCCESS);
    match cli.command {
        Command::Simulate(args) => ok(simulate::run(&args)),
        Command::Plan(args) => ok(campaign::plan(&args)),
        Command::Run(args) => campaign::run(&args),
        Command::Submit(args) => slurm::submit(&args),
        Command::Worker(args) => slurm::worker(&args),
        Command::Merge(args) => ok(slurm::merge(&args)),
        Command::Status(args) => ok(campaign::status(&args)),
        Command::Query(args) => ok(query::run(&args)),
        Command::Analyze(args) => ok(analyze::run(&args)),
        Command::Plot(args) => ok(plot::run(&args)),
        Command::Compare(args) => ok(compare::run(&args)),
        Command::Report(args) => ok(report::run(&args)),
        Command::Structure(args) => ok(structure::run(&args)),
        Command::Snapshot(args) => ok(snapshot::run(&args)),
        Command::Verify(args) => verify::run(&args),
    }
}

/// The stop flag of a command that runs jobs: the first Ctrl-C or SIGTERM
/// raises it (running jobs checkpoint, then the command exits with 130), the
/// second exits at once. `first` is said at the first.
pub fn stop_on_signal(first: &'static str) -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            errln!("\nsecond signal: exiting now (work since the last checkpoints is lost)");
            std::process::exit(i32::from(EXIT_INTERRUPTED));
        }
        errln!("\n{first}");
    })
    .context("cannot install the interrupt handler")?;
    Ok(stop)
}

/// A buffered writer to the file `out`, or to standard output for `-`.
pub fn output(out: &Path) -> anyhow::Result<std::io::BufWriter<Box<dyn std::io::Write>>> {
    let sink: Box<dyn std::io::Write> = if out.as_os_str() == "-" {
        Box::new(std::io::stdout().lock())
    } else {
        Box::new(
            std::fs::File::create(out)
                .with_context(|| format!("{}: cannot create", out.display()))?,
        )
    };
    Ok(std::io::BufWriter::new(sink))
}

/// `results/<stem>.sqlite` for a spec file.
pub fn default_db(spec: &Path) -> PathBuf {
    let stem = spec
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "campaign".into());
    PathBuf::from("results").join(format!("{stem}.sqlite"))
}

/// The database given, or the most recently modified `results/*.sqlite`.
pub fn resolve_db(db: &Option<PathBuf>) -> anyhow::Result<PathBuf> {
    if let Some(db) = db {
        return Ok(db.clone());
    }
    let mut newest: Option<(std::time::SystemTime, PathBuf)> = None;
    if let Ok(dir) = std::fs::read_dir("results") {
        for entry in dir.flatten() {
            let p = entry.path();
            if p.extension().is_some_and(|e| e == "sqlite") {
                let t = entry
                    .metadata()
                    .and_then(|m| m.modified())
                    .unwrap_or(std::time::UNIX_EPOCH);
                if newest.as_ref().is_none_or(|(n, _)| t > *n) {
                    newest = Some((t, p));
                }
            }
        }
    }
    newest
        .map(|(_, p)| p)
        .context("no database: give --db PATH (none found in results/)")
}

/// The pool size: `--jobs N`, or the available cores.
/// The one message for a campaign that `store` does not hold: the one a
/// `--campaign NAME` names (with the names it holds), or, without a name,
/// any campaign at all.
pub fn campaign_not_found(
    store: &crate::store::Store,
    name: Option<&str>,
) -> anyhow::Result<String> {
    let Some(name) = name else {
        return Ok(format!(
            "{}: no campaign yet (run `sweep run SPEC` first)",
            store.path().display()
        ));
    };
    let names = store.campaign_names()?;
    Ok(format!(
        "{}: --campaign: no campaign named {name:?} (campaigns: {})",
        store.path().display(),
        if names.is_empty() {
            "none yet".into()
        } else {
            names.join(", ")
        }
    ))
}

pub fn workers(jobs: Option<usize>) -> anyhow::Result<usize> {
    match jobs {
        Some(0) => bail!("--jobs: must be at least 1, got 0"),
        Some(n) => Ok(n),
        None => Ok(crate::runner::default_workers()),
    }
}

/// A database opened to store derived results (analyses, comparisons).
pub enum ResultsStore {
    /// Under the database's lock: read and store.
    Write(crate::store::Store),
    /// A `sweep run` (this pid) holds the lock: read only, store nothing.
    ReadOnly(crate::store::Store, String),
}

impl ResultsStore {
    /// Take the database's lock to store results (so that they never race
    /// a running `sweep run`'s writer), or open it read-only while a run
    /// holds it.
    pub fn open(db: &Path) -> anyhow::Result<ResultsStore> {
        use crate::store::{lock::LockError, Store, StoreError};
        if !db.exists() {
            // Say so (open would create an empty database).
            Store::open_read_only(db)?;
        }
        match Store::open_locked(db) {
            Ok(store) => Ok(ResultsStore::Write(store)),
            Err(StoreError::Lock(LockError::Busy { pid, .. })) => {
                Ok(ResultsStore::ReadOnly(Store::open_read_only(db)?, pid))
            }
            Err(e) => Err(e.into()),
        }
    }

    pub fn store(&self) -> &crate::store::Store {
        match self {
            ResultsStore::Write(s) | ResultsStore::ReadOnly(s, _) => s,
        }
    }

    /// Store with `save` (recording the invocation of `command` for the
    /// campaign, in the table and the log), or say why nothing was stored.
    pub fn save(
        &mut self,
        command: &str,
        campaign_id: i64,
        what: &str,
        save: impl FnOnce(&mut crate::store::Store) -> Result<(), crate::store::StoreError>,
    ) -> anyhow::Result<()> {
        match self {
            ResultsStore::Write(s) => {
                save(s)?;
                let inv = crate::provenance::Invocation::current(0);
                s.record_invocation(Some(campaign_id), command, &inv)?;
                if let Some(log) = crate::runner::log::CampaignLog::open(s.path()) {
                    log.line(&format!("{} (stored {what})", inv.describe()));
                }
                Ok(())
            }
            ResultsStore::ReadOnly(s, pid) => {
                errln!(
                    "note: {what} not stored: `sweep run` (pid {pid}) is writing to {}; run this again once it has finished to store it",
                    s.path().display()
                );
                Ok(())
            }
        }
    }
}

/// `--initial-structure`: the generator of the initial structure (the
/// engine's `InitialStructure`, which does not depend on clap).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Generator {
    /// The study's random tree, every contact bonded (MODEL.md §3.1).
    #[default]
    Tree,
    /// Random sequential addition of non-overlapping disks (no contacts).
    Rsa,
}

impl From<Generator> for crate::engine::params::InitialStructure {
    fn from(g: Generator) -> Self {
        match g {
            Generator::Tree => Self::Tree,
            Generator::Rsa => Self::Rsa,
        }
    }
}

/// clap's parser of a whole number, in the user's terms ("-5" is a value to
/// reject with a reason, not an unknown option).
pub fn whole_number(text: &str) -> Result<usize, String> {
    text.trim()
        .parse::<usize>()
        .map_err(|_| format!("must be a whole number >= 0, got {text:?}"))
}

/// clap's parser of a seed: a whole number >= 0.
pub fn seed_number(text: &str) -> Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .map_err(|_| format!("must be a seed, a whole number >= 0, got {text:?}"))
}
