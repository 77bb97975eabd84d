//! Kalman-filter alignment (Table 3, Figs. 7-11): its document is the run's `output`; the histories feed the figures.

use super::{Kind, RunOptions};
use crate::report::Contribution;
use crate::work::Estimate;
use alignlab_scenario::{Analysis, FilterScenario};
use std::path::Path;

/// The filter kind.
#[derive(Debug)]
pub struct Filter;

impl Kind for Filter {
    const NAME: &'static str = "filter";
    const COMMAND: Option<&'static str> = Some("filter");
    type Scenario = FilterScenario;
    type Document = crate::cmd::filter::FilterRun;

    fn scenario(analysis: &Analysis) -> Option<&FilterScenario> {
        match analysis {
            Analysis::Filter(s) => Some(s),
            _ => None,
        }
    }

    fn estimate(scenario: &FilterScenario, runs: Option<usize>) -> Estimate {
        crate::work::filter(scenario, runs)
    }

    fn run(
        scenario: &FilterScenario,
        options: &RunOptions,
    ) -> anyhow::Result<crate::cmd::filter::FilterRun> {
        crate::cmd::filter::run_with_progress(scenario, options.runs, options.quiet)
    }

    fn json(document: &crate::cmd::filter::FilterRun) -> serde_json::Result<serde_json::Value> {
        serde_json::to_value(&document.output)
    }

    fn schema() -> Option<crate::schema::Document> {
        Some(crate::schema::Document::of::<
            crate::cmd::filter::FilterOutput,
        >(Self::NAME, "alignlab filter FILE --json"))
    }

    fn page(
        stem: &str,
        scenario: &FilterScenario,
        document: crate::cmd::filter::FilterRun,
        dir: &Path,
        of_paper: bool,
    ) -> anyhow::Result<Contribution> {
        crate::report::filter::write(stem, scenario, document, dir, of_paper)
    }
}
