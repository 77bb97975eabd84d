//! Output sensitivity (Eqs. 22-26, Figs. 2-6).

use super::{Kind, RunOptions};
use crate::report::Contribution;
use crate::work::Estimate;
use alignlab_scenario::{Analysis, SensitivityScenario};
use std::path::Path;

/// The sensitivity kind.
#[derive(Debug)]
pub struct Sensitivity;

impl Kind for Sensitivity {
    const NAME: &'static str = "sensitivity";
    const COMMAND: Option<&'static str> = Some("sensitivity");
    type Scenario = SensitivityScenario;
    type Document = crate::cmd::sensitivity::SensitivityReport;

    fn scenario(analysis: &Analysis) -> Option<&SensitivityScenario> {
        match analysis {
            Analysis::Sensitivity(s) => Some(s),
            _ => None,
        }
    }

    fn estimate(scenario: &SensitivityScenario, runs: Option<usize>) -> Estimate {
        let _ = runs;
        crate::work::sensitivity(scenario)
    }

    fn run(
        scenario: &SensitivityScenario,
        options: &RunOptions,
    ) -> anyhow::Result<crate::cmd::sensitivity::SensitivityReport> {
        let _ = options;
        crate::cmd::sensitivity::run(scenario)
    }

    fn json(
        document: &crate::cmd::sensitivity::SensitivityReport,
    ) -> serde_json::Result<serde_json::Value> {
        serde_json::to_value(document)
    }

    fn schema() -> Option<crate::schema::Document> {
        Some(crate::schema::Document::of::<Self::Document>(
            Self::NAME,
            "alignlab sensitivity FILE --json",
        ))
    }

    fn page(
        stem: &str,
        scenario: &SensitivityScenario,
        document: crate::cmd::sensitivity::SensitivityReport,
        dir: &Path,
        of_paper: bool,
    ) -> anyhow::Result<Contribution> {
        crate::report::sensitivity::write(stem, scenario, document, dir, of_paper)
    }
}
