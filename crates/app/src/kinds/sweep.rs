//! Rotation-profile sweep (the CLI streams its rows into the CSV itself; see `alignlab_app::cmd::sweep`).

use super::{Kind, RunOptions};
use crate::report::Contribution;
use crate::work::Estimate;
use alignlab_scenario::{Analysis, SweepScenario};
use std::path::Path;

/// The sweep kind.
#[derive(Debug)]
pub struct Sweep;

impl Kind for Sweep {
    const NAME: &'static str = "sweep";
    const COMMAND: Option<&'static str> = Some("sweep");
    type Scenario = SweepScenario;
    type Document = crate::cmd::sweep::SweepOutput;

    fn scenario(analysis: &Analysis) -> Option<&SweepScenario> {
        match analysis {
            Analysis::Sweep(s) => Some(s),
            _ => None,
        }
    }

    fn estimate(scenario: &SweepScenario, runs: Option<usize>) -> Estimate {
        let _ = runs;
        crate::work::sweep(scenario)
    }

    fn run(
        scenario: &SweepScenario,
        options: &RunOptions,
    ) -> anyhow::Result<crate::cmd::sweep::SweepOutput> {
        use crate::cmd::sweep_stream::{CsvStream, parameter_columns};
        if options.quiet && !options.rows {
            return crate::cmd::sweep::run(scenario);
        }
        let mut rows = options
            .rows
            .then(|| {
                CsvStream::to_observer(parameter_columns(
                    scenario.families.iter().map(|f| &f.definition),
                ))
            })
            .transpose()?;
        let bar = crate::cmd::sweep::Bar::new(
            crate::cmd::sweep::total_candidates(&scenario.families)?,
            options.quiet,
        );
        let out = crate::cmd::sweep::run_with(scenario, Some(&bar), rows.as_mut());
        bar.finish();
        if let Some(r) = rows {
            r.finish()?;
        }
        out
    }

    fn json(document: &crate::cmd::sweep::SweepOutput) -> serde_json::Result<serde_json::Value> {
        serde_json::to_value(document)
    }

    fn schema() -> Option<crate::schema::Document> {
        Some(crate::schema::Document::of::<Self::Document>(
            Self::NAME,
            "alignlab sweep FILE --json, alignlab sweep merge SHARDS --json",
        ))
    }

    fn page(
        stem: &str,
        scenario: &SweepScenario,
        document: crate::cmd::sweep::SweepOutput,
        dir: &Path,
        of_paper: bool,
    ) -> anyhow::Result<Contribution> {
        crate::report::sweep::write(stem, scenario, document, dir, of_paper)
    }
}
