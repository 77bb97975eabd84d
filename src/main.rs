//! `alignlab`: observability, output-sensitivity and Kalman-filter analysis of platform-INS
//! self-alignment by rotation about the azimuth axis.
//!
//! The binary parses the command line, loads analysis files, calls the library crates and
//! writes what they return; the analyses run in `alignlab_app` (crates/app) and all numerics
//! live in `crates/*`. Everything it writes goes
//! through [`output`] (standard output, standard error, files and folders), so that a closed
//! pipe, a full disk or Ctrl-C can never panic or leave half-written output.
#![deny(clippy::print_stdout, clippy::print_stderr)]

mod cli;
mod commands;
mod output;
mod terminal;

use alignlab_app::{load, work};

use std::process::ExitCode;

fn main() -> ExitCode {
    output::install_interrupt_handler();
    alignlab_app::observe::install(std::sync::Arc::new(terminal::Terminal::new()));
    let result = try_main();
    work::write_usage_file();
    // After SIGINT or SIGTERM: one line and status 130, whatever the main thread was doing
    // (nothing is committed once the signal has arrived; see `output`).
    if output::interrupted() {
        output::say_interrupted();
        return ExitCode::from(130);
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of our output has gone (`alignlab … | head`): stop quietly.
        Err(err) if err.chain().any(|e| e.is::<output::ClosedPipe>()) => ExitCode::SUCCESS,
        // Ctrl-C: the interrupt handler has said so and removes the staging folders.
        Err(err) if err.chain().any(|e| e.is::<output::Interrupted>()) => ExitCode::from(130),
        Err(err) => {
            // One line: the error and its causes, joined by ": ", control characters
            // escaped.
            output::note(&format!("alignlab: {err:#}"));
            ExitCode::from(load::exit_status(&err))
        }
    }
}

fn try_main() -> anyhow::Result<()> {
    use clap::Parser;
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) => return clap_error(&e),
    };
    commands::run(args)
}

/// Help and version go to standard output; a usage error becomes one line, status 2.
fn clap_error(e: &clap::Error) -> anyhow::Result<()> {
    use clap::error::ErrorKind;
    let text = e.render().to_string();
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => output::stdout(&text),
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => Err(load::BadInput(
            "a command or argument is missing (see `alignlab --help`)".into(),
        )
        .into()),
        _ => {
            // The error, what it lists (the missing arguments) and clap's hints ("a similar
            // subcommand exists"), up to the usage: one line.
            let mut line = String::new();
            for l in text
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty())
            {
                let l = l.strip_prefix("error: ").unwrap_or(l);
                if !line.is_empty() {
                    line.push_str(if line.ends_with(':') { " " } else { "; " });
                }
                line.push_str(l);
            }
            if line.is_empty() {
                line.push_str("invalid arguments");
            }
            Err(load::BadInput(format!("{line} (see `alignlab --help`)")).into())
        }
    }
}
