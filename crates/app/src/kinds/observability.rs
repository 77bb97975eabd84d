//! PWCS observability (Tables 1, 2): the SOM rank test beside the time-varying system's.

use super::{Kind, RunOptions};
use crate::report::Contribution;
use crate::work::Estimate;
use alignlab_scenario::{Analysis, ObservabilityScenario};
use std::path::Path;

/// The observability kind.
#[derive(Debug)]
pub struct Observability;

impl Kind for Observability {
    const NAME: &'static str = "observability";
    const COMMAND: Option<&'static str> = Some("observability");
    type Scenario = ObservabilityScenario;
    type Document = crate::cmd::observability::ObservabilityReport;

    fn scenario(analysis: &Analysis) -> Option<&ObservabilityScenario> {
        match analysis {
            Analysis::Observability(s) => Some(s),
            _ => None,
        }
    }

    fn adjust(analysis: &mut Analysis, overrides: &[String]) {
        if let Analysis::Observability(s) = analysis {
            crate::cmd::observability::forget_paper_values(s, overrides);
        }
    }

    fn estimate(scenario: &ObservabilityScenario, runs: Option<usize>) -> Estimate {
        let _ = runs;
        crate::work::observability(scenario)
    }

    fn run(
        scenario: &ObservabilityScenario,
        options: &RunOptions,
    ) -> anyhow::Result<crate::cmd::observability::ObservabilityReport> {
        let _ = options;
        crate::cmd::observability::run(scenario)
    }

    fn json(
        document: &crate::cmd::observability::ObservabilityReport,
    ) -> serde_json::Result<serde_json::Value> {
        serde_json::to_value(document)
    }

    fn schema() -> Option<crate::schema::Document> {
        Some(crate::schema::Document::of::<Self::Document>(
            Self::NAME,
            "alignlab observability FILE --json",
        ))
    }

    fn page(
        stem: &str,
        scenario: &ObservabilityScenario,
        document: crate::cmd::observability::ObservabilityReport,
        dir: &Path,
        of_paper: bool,
    ) -> anyhow::Result<Contribution> {
        crate::report::observability::write(stem, scenario, document, dir, of_paper)
    }
}
