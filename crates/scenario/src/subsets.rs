//! The `[subsets]` section of a `analysis = "subsets"` file. (Placeholder: filled in by the subsets integration.)

use crate::{FileSource, RawFile, ScenarioError};
use alignlab_model::Site;
use serde::{Deserialize, Serialize};

/// `[subsets]` as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSubsets {}

/// A resolved subsets analysis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SubsetsScenario {
    /// Title of the analysis.
    pub title: String,
    /// Latitude as given, degrees.
    pub latitude_deg: f64,
    /// The site.
    pub site: Site,
}

pub(crate) fn resolve(
    raw: &RawFile,
    site: Site,
    _files: &dyn FileSource,
) -> Result<SubsetsScenario, ScenarioError> {
    Ok(SubsetsScenario {
        title: raw.title.clone().unwrap_or_default(),
        latitude_deg: raw.latitude_deg,
        site,
    })
}
