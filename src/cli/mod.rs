//! Command-line interface: clap arguments (validation only) turned into
//! resolved settings for the library.

pub mod analyze;
pub mod campaign;
pub mod plot;
pub mod query;
pub mod simulate;
pub mod structure;

use clap::{Parser, Subcommand};

/// Parameter sweeps of 2D granular-dynamics compaction of nanopowders.
#[derive(Debug, Parser)]
#[command(name = "sweep", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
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
    /// Progress of the campaigns in a database, and their failures.
    Status(campaign::StatusArgs),
    /// Run SQL on a campaign database, read-only.
    Query(query::QueryArgs),
    /// Ensemble averages, the relaxation law, the rate law and the asymptote.
    Analyze(analyze::AnalyzeArgs),
    /// Draw the study's six figures from a campaign's analysis.
    Plot(plot::PlotArgs),
    /// Write a job's initial structure (LAMMPS data file or CSV).
    Structure(structure::StructureArgs),
}

/// Run the parsed command and decide the exit code.
pub fn run(cli: Cli) -> anyhow::Result<std::process::ExitCode> {
    let ok = |r: anyhow::Result<()>| r.map(|()| std::process::ExitCode::SUCCESS);
    match cli.command {
        Command::Simulate(args) => ok(simulate::run(&args)),
        Command::Plan(args) => ok(campaign::plan(&args)),
        Command::Run(args) => campaign::run(&args),
        Command::Status(args) => ok(campaign::status(&args)),
        Command::Query(args) => ok(query::run(&args)),
        Command::Analyze(args) => ok(analyze::run(&args)),
        Command::Plot(args) => ok(plot::run(&args)),
        Command::Structure(args) => ok(structure::run(&args)),
    }
}
