//! Which conclusions survive: the headline results under every model and noise reading (a report page; no command of its own, no schema yet).

use super::{Kind, RunOptions};
use crate::report::Contribution;
use crate::work::Estimate;
use alignlab_scenario::{Analysis, ConclusionsScenario};
use std::path::Path;

/// The conclusions kind.
#[derive(Debug)]
pub struct Conclusions;

impl Kind for Conclusions {
    const NAME: &'static str = "conclusions";
    const COMMAND: Option<&'static str> = None;
    type Scenario = ConclusionsScenario;
    type Document = crate::report::conclusions::ConclusionsOutput;

    fn scenario(analysis: &Analysis) -> Option<&ConclusionsScenario> {
        match analysis {
            Analysis::Conclusions(s) => Some(s),
            _ => None,
        }
    }

    fn estimate(scenario: &ConclusionsScenario, runs: Option<usize>) -> Estimate {
        let _ = runs;
        crate::work::conclusions(scenario)
    }

    fn run(
        scenario: &ConclusionsScenario,
        options: &RunOptions,
    ) -> anyhow::Result<crate::report::conclusions::ConclusionsOutput> {
        let _ = options;
        crate::report::conclusions::run(scenario)
    }

    fn json(
        document: &crate::report::conclusions::ConclusionsOutput,
    ) -> serde_json::Result<serde_json::Value> {
        serde_json::to_value(document)
    }

    fn schema() -> Option<crate::schema::Document> {
        None
    }

    fn page(
        stem: &str,
        scenario: &ConclusionsScenario,
        document: crate::report::conclusions::ConclusionsOutput,
        dir: &Path,
        of_paper: bool,
    ) -> anyhow::Result<Contribution> {
        let _ = of_paper;
        crate::report::conclusions::write(stem, scenario, document, dir)
    }
}
