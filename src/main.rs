//! The `sweep` binary: parse, run, exit code.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = sweep::cli::Cli::parse();
    match sweep::cli::run(cli) {
        Ok(code) => code,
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
            eprintln!("error: {message}");
            std::process::ExitCode::FAILURE
        }
    }
}
