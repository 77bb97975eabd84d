//! `alignlab`: observability, output-sensitivity and Kalman-filter analysis of platform-INS
//! self-alignment by rotation about the azimuth axis.
//!
//! The binary parses the command line, loads analysis files, calls the library crates and
//! writes what they return; all numerics live in `crates/*`.

mod cli;
mod cmd;
mod csv;
mod fmt;
mod load;
mod report;

use std::process::ExitCode;

fn main() -> ExitCode {
    match try_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            // One line: the error and its causes, joined by ": ".
            eprintln!("alignlab: {err:#}");
            ExitCode::from(load::exit_status(&err))
        }
    }
}

fn try_main() -> anyhow::Result<()> {
    use clap::Parser;
    let args = cli::Cli::parse();
    cmd::run(args)
}
