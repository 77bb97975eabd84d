//! `alignlab sensitivity`: its arguments in, its document and files out (see `alignlab_app::cmd::sensitivity`).

use crate::cli::FigureArgs;
use alignlab_app::cmd::sensitivity::*;
use alignlab_app::kinds::{self, Kind as _, RunOptions, Sensitivity};
use std::path::PathBuf;

/// `alignlab sensitivity FILE [--json] [--out DIR] [--set K=V]…`
pub fn main(args: &FigureArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    let a = &args.analysis;
    let analysis = kinds::open(&a.file, &a.set, a.quiet, limits, None)?;
    let scenario = kinds::scenario_as::<Sensitivity>(&analysis, &a.file)?;
    let outputs = super::outputs(args.out.as_deref(), a.csv.as_deref(), a.force)?;
    let report = Sensitivity::run(scenario, &RunOptions::default())?;
    let csv_written = match outputs.csv_dir() {
        Some(_) => outputs.write_csv(&csv_files(&report))?,
        None => Vec::new(),
    };
    let figures = outputs
        .figures_dir()
        .map(|dir| write_figures(&report, dir))
        .transpose()?;
    outputs.commit()?;
    if let (Some(dir), Some(written), false) = (&args.out, figures, a.json || a.quiet) {
        for p in written {
            let name = p.file_name().map(PathBuf::from).unwrap_or_default();
            crate::output::note(&format!("wrote {}", dir.join(name).display()));
        }
    }
    if !a.quiet {
        for p in &csv_written {
            crate::output::note(&format!("wrote {}", p.display()));
        }
    }
    if a.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&report)?)
    } else {
        crate::output::stdout(&text(&report))
    }
}
