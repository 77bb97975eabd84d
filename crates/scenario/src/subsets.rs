//! The `[subsets]` section of an `analysis = "subsets"` file: which states should the filter
//! carry (issue 5)?
//!
//! ```toml
//! [profile]                        # the profile of every subset (the paper's: scheme II)
//! kind = "ramp"
//! initial_rate_deg_s = 0.5
//! acceleration_deg_s2 = 0.002777777777777778
//!
//! [subsets]
//! drop_up_to = 2                   # also every subset dropping up to k of the 12 coefficients
//! som_first_s = 2.0                # PWCS segments (default 2 s from 2 s, as Table 1)
//! som_segment_s = 2.0
//! top = 20                         # rows shown in tables and the figure (default 20)
//!
//! [subsets.filter]                 # the [filter] section's keys: truth, priors, noise, sampling,
//! sample_interval_s = 1.0          # and [[subsets.filter.scheme]] candidates (default: the
//! noise_sigma_deg_h = 0.01         # paper's schemes II-V)
//! truth = { d_oy = 60 }
//! ```
//!
//! The bound and the consider bias use the stated truth and priors exactly as `[filter]` does
//! (the omitted states' δc = true − held value), so a file can share them with Table 3.

use crate::common::RawProfile;
use crate::sweep::embedded_filter;
use crate::{FileSource, FilterScenario, RawFile, ScenarioError};
use alignlab_model::{ModelKind, Site};
use serde::{Deserialize, Serialize};

/// `[subsets]` as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSubsets {
    /// Add every subset that drops up to k of the 12 coefficients (default 0: none).
    pub drop_up_to: Option<i64>,
    /// First PWCS segment start, s (default 2).
    pub som_first_s: Option<f64>,
    /// PWCS segment length, s (default 2).
    pub som_segment_s: Option<f64>,
    /// Rows shown in tables and the figure (default 20).
    pub top: Option<i64>,
    /// Truth, priors, noise, sampling and the named candidates, as in `[filter]`.
    pub filter: Option<crate::filter::RawFilter>,
}

/// A resolved subsets analysis. Everything SI.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SubsetsScenario {
    /// Title of the analysis.
    pub title: String,
    /// Free text shown in reports.
    pub description: Option<String>,
    /// Latitude as given, degrees.
    pub latitude_deg: f64,
    /// The site.
    pub site: Site,
    /// Profile, duration, sampling, noise, truth, priors and the named candidates (schemes).
    pub filter: FilterScenario,
    /// k of "drop up to k coefficients" (0: only the named candidates).
    pub drop_up_to: usize,
    /// First PWCS segment start, s.
    pub som_first_s: f64,
    /// PWCS segment length, s.
    pub som_segment_s: f64,
    /// Rows shown.
    pub top: usize,
}

impl SubsetsScenario {
    /// The filter crate's scenario the table is computed on (the section's truth premise).
    #[must_use]
    pub fn simulation(&self) -> alignlab_filter::FilterSetup {
        self.filter.simulation(self.filter.transport_frame)
    }
}

pub(crate) fn resolve(
    raw: &RawFile,
    site: Site,
    model: ModelKind,
    files: &dyn FileSource,
) -> Result<SubsetsScenario, ScenarioError> {
    let section = raw.subsets.clone().unwrap_or_default();
    let filter_raw = section.filter.clone().unwrap_or_default();
    let unused = |name: &str, present: bool| {
        if present {
            Err(ScenarioError::Schema {
                key: format!("subsets.filter.{name}"),
                message:
                    "not used by a subsets analysis (bounds and consider biases need no simulation)"
                        .into(),
            })
        } else {
            Ok(())
        }
    };
    unused("truth_substeps", filter_raw.truth_substeps.is_some())?;
    unused("prior_mean", filter_raw.prior_mean.is_some())?;
    unused("process_noise", filter_raw.process_noise.is_some())?;
    unused("monte_carlo", filter_raw.monte_carlo.is_some())?;
    let profile: Option<RawProfile> = raw.profile.clone();
    if profile.is_none() {
        return Err(ScenarioError::Schema {
            key: "profile".into(),
            message: "missing: a subsets analysis needs a [profile] (the paper's is kind = \"ramp\", 0.5 °/s + t/360 °/s²)".into(),
        });
    }
    let filter = embedded_filter(raw, &filter_raw, profile, site, model, files, "subsets")?;
    if let Some(i) = filter
        .schemes
        .iter()
        .position(|s| s.transport_frame != filter.transport_frame)
    {
        return Err(ScenarioError::Schema {
            key: format!("subsets.filter.scheme.{i}.transport_frame"),
            message: "the subset table uses one truth premise (set subsets.filter.transport_frame instead)".into(),
        });
    }
    let k = section.drop_up_to.unwrap_or(0);
    let drop_up_to = usize::try_from(k)
        .ok()
        .filter(|k| *k <= 12)
        .ok_or_else(|| ScenarioError::invalid("subsets.drop_up_to", "0 to 12 coefficients", k))?;
    let pos = |key: &str, v: Option<f64>| {
        let v = v.unwrap_or(2.0);
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(ScenarioError::invalid(key, "a finite time > 0 s", v))
        }
    };
    let som_first_s = pos("subsets.som_first_s", section.som_first_s)?;
    let som_segment_s = pos("subsets.som_segment_s", section.som_segment_s)?;
    if som_first_s >= filter.duration_s {
        return Err(ScenarioError::invalid(
            "subsets.som_first_s",
            format!(
                "a start before the end of the alignment ({} s)",
                filter.duration_s
            ),
            som_first_s,
        ));
    }
    // The same segment rule as every other PWCS analysis.
    crate::common::resolve_segments(
        "subsets.som_first_s",
        "subsets.som_segment_s",
        som_first_s,
        som_segment_s,
        filter.duration_s,
    )?;
    let t = section.top.unwrap_or(20);
    let top = usize::try_from(t)
        .ok()
        .filter(|t| (1..=10_000).contains(t))
        .ok_or_else(|| ScenarioError::invalid("subsets.top", "1 to 10000 rows", t))?;
    Ok(SubsetsScenario {
        title: raw
            .title
            .clone()
            .unwrap_or_else(|| "State-subset comparison".into()),
        description: raw.description.clone(),
        latitude_deg: raw.latitude_deg,
        site,
        filter,
        drop_up_to,
        som_first_s,
        som_segment_s,
        top,
    })
}
