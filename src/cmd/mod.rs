//! One module per subcommand.

pub mod observability;

use crate::cli::{Cli, Command};
use alignlab_scenario::Analysis;

pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Observability(args) => {
            let analysis = crate::load::analysis(&args.file, &args.set)?;
            #[expect(irrefutable_let_patterns, reason = "more analysis kinds are coming")]
            let Analysis::Observability(scenario) = analysis else {
                return Err(wrong_kind(&args.file, "observability", analysis.kind()));
            };
            let result = observability::run(&scenario)?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&result)?);
            } else {
                print!("{}", observability::text(&result));
            }
            Ok(())
        }
        Command::Report(args) => {
            let sources = crate::report::sources(args.analyses.as_deref())?;
            if args.check {
                crate::report::check(&args.out, &sources)
            } else {
                crate::report::write_report(&args.out, &sources, args.quiet)
            }
        }
        Command::Init(args) => {
            for p in crate::report::init(&args.dir, args.force)? {
                println!("{}", p.display());
            }
            Ok(())
        }
    }
}

fn wrong_kind(file: &std::path::Path, wanted: &str, found: &str) -> anyhow::Error {
    crate::load::BadInput(format!(
        "{}: analysis = {found:?}, but this command runs analysis = {wanted:?} files (try `alignlab {found} {}`)",
        file.display(),
        file.display()
    ))
    .into()
}
