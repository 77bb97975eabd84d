//! The `[sweep]` section of a `analysis = "sweep"` file. (Placeholder: filled in by the sweep integration.)

use crate::{FileSource, RawFile, ScenarioError};
use alignlab_model::Site;
use serde::{Deserialize, Serialize};

/// `[sweep]` as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {}

/// A resolved sweep analysis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepScenario {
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
) -> Result<SweepScenario, ScenarioError> {
    Ok(SweepScenario {
        title: raw.title.clone().unwrap_or_default(),
        latitude_deg: raw.latitude_deg,
        site,
    })
}
