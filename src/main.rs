//! The `sweep` binary: parse, run, exit code.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = sweep::cli::Cli::parse();
    match sweep::cli::run(cli) {
        Ok(code) => code,
        // The reader of stdout has gone (`sweep query … | head`): stop quietly.
        Err(e)
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            // The error and its causes, each once (typed errors already quote
            // their source in their own message).
            let mut message = e.to_string();
            for cause in e.chain().skip(1) {
                let text = cause.to_string();
                if !message.contains(&text) {
                    message.push_str(": ");
                    message.push_str(&text);
                }
            }
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), "error: {message}");
            std::process::ExitCode::FAILURE
        }
    }
}
