//! The `sweep` binary: parse, run, exit code.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = sweep::cli::Cli::parse();
    match sweep::cli::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
