//! `alignlab observability`: its arguments in, its document and files out (see `alignlab_app::cmd::observability`).

use crate::cli::AnalysisArgs;
use alignlab_app::cmd::observability::*;
use alignlab_scenario::Analysis;
use anyhow::Context as _;

/// `alignlab observability FILE [--json] [--set K=V]…`
pub fn main(args: &AnalysisArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    let analysis = alignlab_app::load::analysis_noting_model(&args.file, &args.set, args.quiet)?;
    alignlab_app::work::check(&analysis, None, limits)
        .with_context(|| args.file.display().to_string())?;
    let Analysis::Observability(mut scenario) = analysis else {
        return Err(alignlab_app::cmd::wrong_kind(
            &args.file,
            "observability",
            analysis.kind(),
        ));
    };
    forget_paper_values(&mut scenario, &args.set);
    let outputs = super::outputs(None, args.csv.as_deref(), args.force)?;
    let result = run(&scenario)?;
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
