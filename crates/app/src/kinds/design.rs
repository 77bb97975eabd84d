//! Free-form optimal rotation profile, flown in the EKF Monte Carlo.

use super::{Kind, RunOptions};
use crate::report::Contribution;
use crate::work::Estimate;
use alignlab_scenario::{Analysis, DesignScenario};
use std::path::Path;

/// The design kind.
#[derive(Debug)]
pub struct Design;

impl Kind for Design {
    const NAME: &'static str = "design";
    const COMMAND: Option<&'static str> = Some("design");
    type Scenario = DesignScenario;
    type Document = crate::cmd::design::DesignOutput;

    fn scenario(analysis: &Analysis) -> Option<&DesignScenario> {
        match analysis {
            Analysis::Design(s) => Some(s),
            _ => None,
        }
    }

    fn estimate(scenario: &DesignScenario, runs: Option<usize>) -> Estimate {
        let _ = runs;
        crate::work::design(scenario)
    }

    fn run(
        scenario: &DesignScenario,
        options: &RunOptions,
    ) -> anyhow::Result<crate::cmd::design::DesignOutput> {
        let show = !options.quiet;
        let observer = crate::cmd::design::Progress::new(show, show, scenario.definition.objective);
        crate::cmd::design::run(scenario, &observer)
    }

    fn json(document: &crate::cmd::design::DesignOutput) -> serde_json::Result<serde_json::Value> {
        serde_json::to_value(document)
    }

    fn schema() -> Option<crate::schema::Document> {
        Some(crate::schema::Document::of::<Self::Document>(
            Self::NAME,
            "alignlab design FILE --json",
        ))
    }

    fn page(
        stem: &str,
        scenario: &DesignScenario,
        document: crate::cmd::design::DesignOutput,
        dir: &Path,
        of_paper: bool,
    ) -> anyhow::Result<Contribution> {
        crate::report::design::write(stem, scenario, document, dir, of_paper)
    }
}
