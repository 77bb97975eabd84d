//! `alignlab observability`: its arguments in, its document and files out (see `alignlab_app::cmd::observability`).

use crate::cli::AnalysisArgs;
use alignlab_app::cmd::observability::*;
use alignlab_app::kinds::{self, Kind as _, Observability, RunOptions};

/// `alignlab observability FILE [--json] [--set K=V]…`
pub fn main(args: &AnalysisArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    let analysis = kinds::open(&args.file, &args.set, args.quiet, limits, None)?;
    let scenario = kinds::scenario_as::<Observability>(&analysis, &args.file)?;
    let outputs = super::outputs(None, args.csv.as_deref(), args.force)?;
    let result = Observability::run(scenario, &RunOptions::default())?;
    if outputs.csv_dir().is_some() {
        let written = outputs.write_csv(&csv_files(&result))?;
        outputs.commit()?;
        if !args.quiet {
            for p in &written {
                crate::output::note(&format!("wrote {}", p.display()));
            }
        }
    }
    if args.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&result)?)
    } else {
        crate::output::stdout(&text(&result))
    }
}
