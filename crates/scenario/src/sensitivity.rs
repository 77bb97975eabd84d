//! The `[sensitivity]` section of a `analysis = "sensitivity"` file. (Placeholder: filled in by the sensitivity integration.)

use crate::{FileSource, RawFile, ScenarioError};
use alignlab_model::Site;
use serde::{Deserialize, Serialize};

/// `[sensitivity]` as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSensitivity {}

/// A resolved sensitivity analysis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensitivityScenario {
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
) -> Result<SensitivityScenario, ScenarioError> {
    Ok(SensitivityScenario {
        title: raw.title.clone().unwrap_or_default(),
        latitude_deg: raw.latitude_deg,
        site,
    })
}
