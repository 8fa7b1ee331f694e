//! Command-line interface: clap arguments (validation only) turned into
//! resolved settings for the library.

pub mod simulate;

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
}

/// Run the parsed command; the exit code is decided by `main`.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Simulate(args) => simulate::run(&args),
    }
}
