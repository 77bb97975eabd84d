//! The `[filter]` section of a `analysis = "filter"` file. (Placeholder: filled in by the filter integration.)

use crate::{FileSource, RawFile, ScenarioError};
use alignlab_model::Site;
use serde::{Deserialize, Serialize};

/// `[filter]` as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawFilter {}

/// A resolved filter analysis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterScenario {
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
) -> Result<FilterScenario, ScenarioError> {
    Ok(FilterScenario {
        title: raw.title.clone().unwrap_or_default(),
        latitude_deg: raw.latitude_deg,
        site,
    })
}
