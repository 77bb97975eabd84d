//! One module per subcommand.

pub mod filter;
pub mod models;
pub mod observability;
pub mod sensitivity;
pub mod subsets;
pub mod sweep;

use crate::cli::{Cli, Command};

pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Observability(args) => observability::main(&args),
        Command::Sensitivity(args) => sensitivity::main(&args),
        Command::Filter(args) => filter::main(&args),
        Command::Sweep(args) => sweep::main(&args),
        Command::Subsets(args) => subsets::main(&args),
        Command::Report(args) => {
            let sources = crate::report::sources(args.analyses.as_deref())?;
            if args.check {
                crate::report::check(&args.out, &sources)
            } else {
                crate::report::write_report(&args.out, &sources, args.quiet)
            }
        }
        Command::Models(args) => models::main(&args),
        Command::Init(args) => {
            for p in crate::report::init(&args.dir, args.force)? {
                println!("{}", p.display());
            }
            Ok(())
        }
    }
}

pub fn wrong_kind(file: &std::path::Path, wanted: &str, found: &str) -> anyhow::Error {
    crate::load::BadInput(format!(
        "{}: analysis = {found:?}, but this command runs analysis = {wanted:?} files (try `alignlab {found} {}`)",
        file.display(),
        file.display()
    ))
    .into()
}
