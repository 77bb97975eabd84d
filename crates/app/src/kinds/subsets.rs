//! State-subset comparison.

use super::{Kind, RunOptions};
use crate::report::Contribution;
use crate::work::Estimate;
use alignlab_scenario::{Analysis, SubsetsScenario};
use std::path::Path;

/// The subsets kind.
#[derive(Debug)]
pub struct Subsets;

impl Kind for Subsets {
    const NAME: &'static str = "subsets";
    const COMMAND: Option<&'static str> = Some("subsets");
    type Scenario = SubsetsScenario;
    type Document = crate::cmd::subsets::SubsetsOutput;

    fn scenario(analysis: &Analysis) -> Option<&SubsetsScenario> {
        match analysis {
            Analysis::Subsets(s) => Some(s),
            _ => None,
        }
    }

    fn estimate(scenario: &SubsetsScenario, runs: Option<usize>) -> Estimate {
        let _ = runs;
        crate::work::subsets(scenario)
    }

    fn run(
        scenario: &SubsetsScenario,
        options: &RunOptions,
    ) -> anyhow::Result<crate::cmd::subsets::SubsetsOutput> {
        let _ = options;
        crate::cmd::subsets::run(scenario)
    }

    fn json(
        document: &crate::cmd::subsets::SubsetsOutput,
    ) -> serde_json::Result<serde_json::Value> {
        serde_json::to_value(document)
    }

    fn schema() -> Option<crate::schema::Document> {
        Some(crate::schema::Document::of::<Self::Document>(
            Self::NAME,
            "alignlab subsets FILE --json",
        ))
    }

    fn page(
        stem: &str,
        scenario: &SubsetsScenario,
        document: crate::cmd::subsets::SubsetsOutput,
        dir: &Path,
        of_paper: bool,
    ) -> anyhow::Result<Contribution> {
        crate::report::subsets::write(stem, scenario, document, dir, of_paper)
    }
}
