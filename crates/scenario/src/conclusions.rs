//! `analysis = "conclusions"`: the paper's headline results re-run under each error model and
//! each gyro-noise reading, in one table.
//!
//! ```toml
//! analysis = "conclusions"
//! latitude_deg = 45.0                       # must equal the named files' latitude
//! [conclusions]
//! observability_file = "mechanisation.toml" # schemes I and II (its cases), for the SOM rank
//! filter_file = "table3-paper-noise.toml"   # Table 3's set-up, for the φy bounds
//! models = ["printed", "levelled", "caged"]
//! [[conclusions.noise]]
//! name = "(a) paper-implied density"
//! arw_deg_rt_h = 3.64e-5                    # white density, °/√h
//! # bias_instability_deg_h = 0.01           # optional: Gauss-Markov bias states, 1σ °/h
//! # bias_correlation_time_s = 600           # their τ (required with bias_instability_deg_h)
//! ```
//! Each named file is resolved as written, with `model = …` (and, for a filter file, the
//! reading's `[filter.noise]`) put in by overrides, so every other assumption is the named
//! file's; a filter file's `[filter.noise_fit]` is taken out (the reading is the density).
//! A reading with bias instability needs the model's bias states: for `printed` it
//! runs `printed_gauss_markov` (printed + b_x, b_y, b_z with the reading's τ); the other
//! models have no bias states and the combination is recorded as not available, with why.

use crate::{Analysis, FileSource, Override, ScenarioError, filter::FilterScenario};
use crate::{ObservabilityScenario, RawFile};
use serde::{Deserialize, Serialize};

/// `[conclusions]` as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConclusions {
    /// Observability analysis file whose cases are schemes I and II.
    pub observability_file: String,
    /// Filter analysis file with Table 3's schemes.
    pub filter_file: String,
    /// The error models compared (names as `alignlab models` lists them).
    pub models: Vec<String>,
    /// The noise readings.
    #[serde(default)]
    pub noise: Vec<RawReading>,
}

/// One `[[conclusions.noise]]` reading as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawReading {
    /// Name shown in the table.
    pub name: String,
    /// Angle random walk (white rate noise density), °/√h.
    pub arw_deg_rt_h: f64,
    /// Bias instability, stationary 1σ of the Gauss-Markov bias states, °/h.
    pub bias_instability_deg_h: Option<f64>,
    /// Correlation time of the bias states, s.
    pub bias_correlation_time_s: Option<f64>,
}

/// A noise reading, as written (display units).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NoiseReading {
    /// Name shown in the table.
    pub name: String,
    /// ARW, °/√h.
    pub arw_deg_rt_h: f64,
    /// Bias instability 1σ, °/h, and its correlation time, s.
    pub bias_instability: Option<(f64, f64)>,
}

/// One model × reading cell: the resolved filter analysis, or why the combination does not
/// exist.
#[derive(Clone, Debug, PartialEq)]
pub enum FilterCell {
    /// The resolved filter analysis of this model and reading.
    Run(Box<FilterScenario>),
    /// The combination is not available, and why.
    NotAvailable(String),
}

/// A resolved conclusions analysis.
#[derive(Clone, Debug, PartialEq)]
pub struct ConclusionsScenario {
    /// Title.
    pub title: String,
    /// Free text.
    pub description: Option<String>,
    /// The named files, as written.
    pub observability_file: String,
    /// As written.
    pub filter_file: String,
    /// Model names, as written, in order.
    pub models: Vec<String>,
    /// The readings, in order.
    pub readings: Vec<NoiseReading>,
    /// Per model: the observability analysis (schemes I, II) under it.
    pub observability: Vec<ObservabilityScenario>,
    /// Per model, per reading: the filter analysis.
    pub filter: Vec<Vec<FilterCell>>,
}

fn named(
    key: &str,
    path: &str,
    files: &dyn FileSource,
    sets: &[String],
) -> Result<Analysis, ScenarioError> {
    let file_err = |reason: String| ScenarioError::File {
        key: key.to_owned(),
        path: path.to_owned(),
        reason,
    };
    let text = files.read_to_string(path).map_err(&file_err)?;
    // The reading replaces the file's noise, so a fit of the file's density to the paper's
    // errors ([filter.noise_fit]) is not run: it is taken out, not ignored.
    let mut doc = crate::parse_document(&text).map_err(|e| file_err(e.to_string()))?;
    if let Some(toml::Value::Table(f)) = doc.get_mut("filter") {
        f.remove("noise_fit");
    }
    let text = toml::to_string(&doc).map_err(|e| file_err(e.to_string()))?;
    let overrides = sets
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    crate::load(&text, &overrides, files).map_err(|e| file_err(e.to_string()))
}

/// Resolve `[conclusions]`.
///
/// # Errors
/// A missing section, no models or readings, a bad reading, a named file that does not
/// load (its error, under the key that names it), or a file of the wrong kind.
pub(crate) fn resolve(
    raw: &RawFile,
    files: &dyn FileSource,
) -> Result<ConclusionsScenario, ScenarioError> {
    let c = raw
        .conclusions
        .as_ref()
        .ok_or_else(|| ScenarioError::Schema {
            key: "conclusions".into(),
            message: "missing section (required by analysis = \"conclusions\")".into(),
        })?;
    // The named files carry the site, profile and model: the same keys here would be unused.
    let unused = [
        ("model", raw.model.is_some()),
        ("profile", raw.profile.is_some()),
        (
            "bias_correlation_time_s",
            raw.bias_correlation_time_s.is_some(),
        ),
        ("earth_rate_rad_s", raw.earth_rate_rad_s.is_some()),
    ];
    if let Some((key, _)) = unused.iter().find(|(_, present)| *present) {
        return Err(ScenarioError::Schema {
            key: (*key).to_owned(),
            message: "not used by analysis = \"conclusions\" (the named files set it; the \
                      models are conclusions.models)"
                .into(),
        });
    }
    if c.models.is_empty() {
        return Err(ScenarioError::invalid(
            "conclusions.models",
            "at least one model name",
            "[]",
        ));
    }
    if c.noise.is_empty() {
        return Err(ScenarioError::invalid(
            "conclusions.noise",
            "at least one [[conclusions.noise]] reading",
            "none",
        ));
    }
    let mut readings = Vec::new();
    for (i, r) in c.noise.iter().enumerate() {
        let key = |k: &str| format!("conclusions.noise.{i}.{k}");
        if !(r.arw_deg_rt_h.is_finite() && r.arw_deg_rt_h > 0.0) {
            return Err(ScenarioError::invalid(
                key("arw_deg_rt_h"),
                "a density > 0 (°/√h)",
                r.arw_deg_rt_h.to_string(),
            ));
        }
        let bias = match (r.bias_instability_deg_h, r.bias_correlation_time_s) {
            (None, None) => None,
            (Some(b), Some(t)) => Some((b, t)),
            (Some(_), None) => {
                return Err(ScenarioError::Schema {
                    key: key("bias_correlation_time_s"),
                    message: "required with bias_instability_deg_h".into(),
                });
            }
            (None, Some(_)) => {
                return Err(ScenarioError::Schema {
                    key: key("bias_correlation_time_s"),
                    message: "given without bias_instability_deg_h".into(),
                });
            }
        };
        readings.push(NoiseReading {
            name: r.name.clone(),
            arw_deg_rt_h: r.arw_deg_rt_h,
            bias_instability: bias,
        });
    }
    let obs_key = "conclusions.observability_file";
    let fil_key = "conclusions.filter_file";
    let mut observability = Vec::new();
    let mut filter = Vec::new();
    for model in &c.models {
        let set_model = format!("model = {model:?}");
        match named(
            obs_key,
            &c.observability_file,
            files,
            std::slice::from_ref(&set_model),
        )? {
            Analysis::Observability(s) => observability.push(*s),
            other => {
                return Err(ScenarioError::invalid(
                    obs_key,
                    "an analysis = \"observability\" file",
                    format!("analysis = {:?}", other.kind()),
                ));
            }
        }
        let mut row = Vec::new();
        for r in &readings {
            let mut sets = vec![format!("filter.noise.arw_deg_rt_h = {:e}", r.arw_deg_rt_h)];
            match r.bias_instability {
                None => sets.push(set_model.clone()),
                Some((b, tau)) => {
                    if model != "printed" {
                        row.push(FilterCell::NotAvailable(format!(
                            "not available: the model {model} has no bias states"
                        )));
                        continue;
                    }
                    sets.push("model = \"printed_gauss_markov\"".to_owned());
                    sets.push(format!("bias_correlation_time_s = {tau:e}"));
                    sets.push(format!("filter.noise.bias_instability_deg_h = {b:e}"));
                }
            }
            match named(fil_key, &c.filter_file, files, &sets)? {
                Analysis::Filter(s) => row.push(FilterCell::Run(s)),
                other => {
                    return Err(ScenarioError::invalid(
                        fil_key,
                        "an analysis = \"filter\" file",
                        format!("analysis = {:?}", other.kind()),
                    ));
                }
            }
        }
        filter.push(row);
    }
    if let Some(o) = observability.first() {
        let lat = o.site.latitude().to_degrees();
        if (lat - raw.latitude_deg).abs() > 1e-9 {
            return Err(ScenarioError::invalid(
                "latitude_deg",
                format!("the named files' latitude {lat}°"),
                raw.latitude_deg.to_string(),
            ));
        }
    }
    Ok(ConclusionsScenario {
        title: raw
            .title
            .clone()
            .unwrap_or_else(|| "Which conclusions survive".into()),
        description: raw.description.clone(),
        observability_file: c.observability_file.clone(),
        filter_file: c.filter_file.clone(),
        models: c.models.clone(),
        readings,
        observability,
        filter,
    })
}
