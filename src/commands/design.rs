//! `alignlab design`: its arguments in, its document and files out (see `alignlab_app::cmd::design`).

use crate::cli::DesignArgs;
use alignlab_app::cmd::design::*;
use alignlab_app::kinds::{self, Design};
use anyhow::Context as _;

/// `alignlab design FILE [--json] [--set K=V]…`
pub fn main(design: &DesignArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    use std::io::IsTerminal as _;
    let args = &design.figure;
    let file = &args.analysis.file;
    let analysis = kinds::open(file, &args.analysis.set, args.analysis.quiet, limits, None)?;
    let scenario = kinds::scenario_as::<Design>(&analysis, file)?;
    let outputs = super::outputs(
        args.out.as_deref(),
        args.analysis.csv.as_deref(),
        args.analysis.force,
    )?;
    let quiet = args.analysis.quiet;
    let observer = Progress::new(
        design.progress || (!quiet && std::io::stderr().is_terminal()),
        !quiet,
        scenario.definition.objective,
    );
    let out = run(scenario, &observer).with_context(|| file.display().to_string())?;
    super::write_outputs(
        outputs,
        quiet,
        || csv_files(&out),
        |dir| write_figures(&out, dir, "design"),
    )?;
    if args.analysis.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
    } else {
        crate::output::stdout(&text(&out))
    }
}
