//! Pieces every analysis file shares: the site, rotation profiles, state-value maps.
//!
//! Units in analysis files are the field's: degrees, °/s, °/s², seconds; state values by
//! kind — misalignments and installation angles in arc seconds (″), scale-factor errors in
//! ppm, gyro biases in °/h (see [`alignlab_model::StateKind::display_unit`]). Everything
//! resolved is SI.

use crate::ScenarioError;
use alignlab_model::units::{DEG, DEG_PER_S, DEG_PER_S2};
use alignlab_model::{ModelKind, RateSegment, RotationProfile, Site, State, StateSet, StateValues};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Where files named in an analysis (e.g. a tabulated profile's CSV) are read from. The
/// binary implements it relative to the analysis file's folder; the library never touches
/// the file system itself.
pub trait FileSource {
    /// The contents of `path`, or a one-line reason why not.
    ///
    /// # Errors
    /// The file cannot be read.
    fn read_to_string(&self, path: &str) -> Result<String, String>;
}

/// A file source that has no files (for analyses given as text only).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoFiles;

impl FileSource for NoFiles {
    fn read_to_string(&self, path: &str) -> Result<String, String> {
        Err(format!("no file access here (asked for {path})"))
    }
}

/// A rotation profile as written in an analysis file.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawProfile {
    /// `constant`, `ramp`, `piecewise`, `indexing`, `sinusoidal` or `tabulated`.
    pub kind: String,
    pub rate_deg_s: Option<f64>,
    pub initial_rate_deg_s: Option<f64>,
    pub acceleration_deg_s2: Option<f64>,
    pub segments: Option<Vec<RawSegment>>,
    pub positions: Option<i64>,
    pub dwell_s: Option<f64>,
    pub slew_rate_deg_s: Option<f64>,
    pub mean_rate_deg_s: Option<f64>,
    pub amplitude_deg_s: Option<f64>,
    pub period_s: Option<f64>,
    pub phase_deg: Option<f64>,
    pub csv: Option<String>,
    pub times_s: Option<Vec<f64>>,
    pub rates_deg_s: Option<Vec<f64>>,
    /// Revolutions the alignment lasts (default 1).
    pub revolutions: Option<f64>,
    /// Longest time searched for those revolutions, s (default 3600).
    pub time_limit_s: Option<f64>,
}

/// One level of a piecewise profile as written.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSegment {
    pub duration_s: f64,
    pub rate_deg_s: f64,
}

/// A validated profile with its duration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResolvedProfile {
    /// The profile, SI.
    pub profile: RotationProfile,
    /// Revolutions the alignment lasts.
    pub revolutions: f64,
    /// The search limit, s.
    pub time_limit_s: f64,
    /// When the revolutions complete: the end of the alignment, s.
    pub end_s: f64,
}

/// Default number of revolutions.
pub const DEFAULT_REVOLUTIONS: f64 = 1.0;
/// Default limit for the revolution-time search, s.
pub const DEFAULT_TIME_LIMIT_S: f64 = 3600.0;

impl RawProfile {
    /// Validate and convert to SI. `key` is the dotted path of this table, for messages.
    ///
    /// # Errors
    /// A missing or foreign parameter, a value out of range, a profile that never completes
    /// its revolutions within the limit.
    pub fn resolve(
        &self,
        key: &str,
        files: &dyn FileSource,
    ) -> Result<ResolvedProfile, ScenarioError> {
        let used: &[&str] = match self.kind.as_str() {
            "constant" => &["rate_deg_s"],
            "ramp" => &["initial_rate_deg_s", "acceleration_deg_s2"],
            "piecewise" => &["segments"],
            "indexing" => &["positions", "dwell_s", "slew_rate_deg_s"],
            "sinusoidal" => &[
                "mean_rate_deg_s",
                "amplitude_deg_s",
                "period_s",
                "phase_deg",
            ],
            "tabulated" => &["csv", "times_s", "rates_deg_s"],
            other => {
                return Err(ScenarioError::invalid(
                    format!("{key}.kind"),
                    "one of constant, ramp, piecewise, indexing, sinusoidal, tabulated",
                    format!("{other:?}"),
                ));
            }
        };
        for (name, present) in self.present() {
            if present && !used.contains(&name) {
                return Err(ScenarioError::Schema {
                    key: format!("{key}.{name}"),
                    message: format!(
                        "not a parameter of kind = {:?} (its parameters: {})",
                        self.kind,
                        used.join(", ")
                    ),
                });
            }
        }
        let need = |name: &str, v: Option<f64>| {
            v.ok_or_else(|| ScenarioError::Schema {
                key: format!("{key}.{name}"),
                message: format!("missing; kind = {:?} needs {}", self.kind, used.join(", ")),
            })
        };
        let model_err = |e: alignlab_model::ModelError| {
            let field = match &e {
                alignlab_model::ModelError::InvalidParameter { name, .. } => (*name).to_owned(),
                _ => String::new(),
            };
            ScenarioError::Invalid {
                key: if field.is_empty() {
                    key.to_owned()
                } else {
                    format!("{key}.{field}")
                },
                expected: "a valid profile".into(),
                found: e.to_string(),
            }
        };
        let profile = match self.kind.as_str() {
            "constant" => RotationProfile::constant(need("rate_deg_s", self.rate_deg_s)? * DEG_PER_S),
            "ramp" => RotationProfile::ramp(
                need("initial_rate_deg_s", self.initial_rate_deg_s)? * DEG_PER_S,
                need("acceleration_deg_s2", self.acceleration_deg_s2)? * DEG_PER_S2,
            ),
            "piecewise" => {
                let segs = self.segments.as_ref().ok_or_else(|| ScenarioError::Schema {
                    key: format!("{key}.segments"),
                    message: "missing; kind = \"piecewise\" needs segments = [{ duration_s, rate_deg_s }, ...]".into(),
                })?;
                RotationProfile::piecewise(
                    segs.iter()
                        .map(|s| RateSegment { duration_s: s.duration_s, rate: s.rate_deg_s * DEG_PER_S })
                        .collect(),
                )
            }
            "indexing" => {
                let positions = self.positions.ok_or_else(|| ScenarioError::Schema {
                    key: format!("{key}.positions"),
                    message: "missing; kind = \"indexing\" needs positions, dwell_s, slew_rate_deg_s".into(),
                })?;
                let positions = u32::try_from(positions).map_err(|_| {
                    ScenarioError::invalid(format!("{key}.positions"), "a count of at least 2", positions)
                })?;
                RotationProfile::indexing(
                    positions,
                    need("dwell_s", self.dwell_s)?,
                    need("slew_rate_deg_s", self.slew_rate_deg_s)? * DEG_PER_S,
                )
            }
            "sinusoidal" => RotationProfile::sinusoidal(
                need("mean_rate_deg_s", self.mean_rate_deg_s)? * DEG_PER_S,
                need("amplitude_deg_s", self.amplitude_deg_s)? * DEG_PER_S,
                need("period_s", self.period_s)?,
                self.phase_deg.unwrap_or(0.0) * DEG,
            ),
            _ => {
                let (times, rates) = self.tabulated_samples(key, files)?;
                RotationProfile::tabulated(times, rates.into_iter().map(|r| r * DEG_PER_S).collect())
            }
        }
        .map_err(model_err)?;
        let revolutions = self.revolutions.unwrap_or(DEFAULT_REVOLUTIONS);
        if !(revolutions.is_finite() && revolutions > 0.0) {
            return Err(ScenarioError::invalid(
                format!("{key}.revolutions"),
                "a number of revolutions > 0",
                revolutions,
            ));
        }
        let time_limit_s = self.time_limit_s.unwrap_or(DEFAULT_TIME_LIMIT_S);
        if !(time_limit_s.is_finite() && time_limit_s > 0.0) {
            return Err(ScenarioError::invalid(
                format!("{key}.time_limit_s"),
                "a time limit > 0 s",
                time_limit_s,
            ));
        }
        let end_s = profile
            .time_to_revolutions(revolutions, time_limit_s)
            .map_err(|e| ScenarioError::Invalid {
                key: key.to_owned(),
                expected: format!("a profile that completes {revolutions} revolution(s) within time_limit_s = {time_limit_s}"),
                found: e.to_string(),
            })?;
        if end_s.is_nan() || end_s <= 0.0 {
            return Err(ScenarioError::invalid(
                key,
                "a profile with a positive revolution time",
                end_s,
            ));
        }
        Ok(ResolvedProfile {
            profile,
            revolutions,
            time_limit_s,
            end_s,
        })
    }

    fn present(&self) -> [(&'static str, bool); 14] {
        [
            ("rate_deg_s", self.rate_deg_s.is_some()),
            ("initial_rate_deg_s", self.initial_rate_deg_s.is_some()),
            ("acceleration_deg_s2", self.acceleration_deg_s2.is_some()),
            ("segments", self.segments.is_some()),
            ("positions", self.positions.is_some()),
            ("dwell_s", self.dwell_s.is_some()),
            ("slew_rate_deg_s", self.slew_rate_deg_s.is_some()),
            ("mean_rate_deg_s", self.mean_rate_deg_s.is_some()),
            ("amplitude_deg_s", self.amplitude_deg_s.is_some()),
            ("period_s", self.period_s.is_some()),
            ("phase_deg", self.phase_deg.is_some()),
            ("csv", self.csv.is_some()),
            ("times_s", self.times_s.is_some()),
            ("rates_deg_s", self.rates_deg_s.is_some()),
        ]
    }

    fn tabulated_samples(
        &self,
        key: &str,
        files: &dyn FileSource,
    ) -> Result<(Vec<f64>, Vec<f64>), ScenarioError> {
        match (&self.csv, &self.times_s, &self.rates_deg_s) {
            (Some(path), None, None) => {
                let text = files.read_to_string(path).map_err(|reason| ScenarioError::File {
                    key: format!("{key}.csv"),
                    path: path.clone(),
                    reason,
                })?;
                parse_rate_csv(&text).map_err(|reason| ScenarioError::File {
                    key: format!("{key}.csv"),
                    path: path.clone(),
                    reason,
                })
            }
            (None, Some(t), Some(r)) => Ok((t.clone(), r.clone())),
            _ => Err(ScenarioError::Schema {
                key: key.to_owned(),
                message: "kind = \"tabulated\" needs either csv = \"FILE\" or both times_s and rates_deg_s".into(),
            }),
        }
    }
}

/// Parse a CSV of `t_s, rate_deg_s` rows. A first line that does not parse as numbers is a
/// header; blank lines and lines starting with `#` are skipped.
///
/// # Errors
/// A row without exactly two numeric fields.
pub fn parse_rate_csv(text: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut times = Vec::new();
    let mut rates = Vec::new();
    for (lineno, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed: Option<Vec<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        match parsed {
            Some(v) if v.len() == 2 => {
                times.push(v[0]);
                rates.push(v[1]);
            }
            None if times.is_empty() && lineno == 0 => {} // header
            _ => {
                return Err(format!(
                    "line {}: expected two numbers `t_s, rate_deg_s`, found {line:?}",
                    lineno + 1
                ));
            }
        }
    }
    Ok((times, rates))
}

/// A latitude in degrees, checked, as a site.
///
/// # Errors
/// Outside ±90°, not finite, or a bad earth rate.
pub fn resolve_site(latitude_deg: f64, earth_rate: Option<f64>) -> Result<Site, ScenarioError> {
    if !(latitude_deg.is_finite() && latitude_deg.abs() <= 90.0) {
        return Err(ScenarioError::invalid(
            "latitude_deg",
            "a latitude within ±90°",
            latitude_deg,
        ));
    }
    let rate = earth_rate.unwrap_or(alignlab_model::units::EARTH_RATE);
    Site::with_earth_rate(latitude_deg * DEG, rate)
        .map_err(|e| ScenarioError::invalid("earth_rate_rad_s", "a finite rate ≥ 0", e))
}

/// A map from state name to a value in the state's display unit (″, ppm, °/h), as SI.
///
/// # Errors
/// An unknown state name or a non-finite value.
pub fn resolve_state_values(
    key: &str,
    map: Option<&BTreeMap<String, f64>>,
    defaults: StateValues,
) -> Result<StateValues, ScenarioError> {
    let mut out = defaults;
    if let Some(map) = map {
        for (name, v) in map {
            let s = State::from_name_in(name, out.states()).map_err(|e| ScenarioError::Schema {
                key: format!("{key}.{name}"),
                message: e.to_string(),
            })?;
            if !v.is_finite() {
                return Err(ScenarioError::invalid(
                    format!("{key}.{name}"),
                    "a finite number",
                    v,
                ));
            }
            out.set(s, v * s.kind().display_unit().to_si())
                .map_err(|e| ScenarioError::Schema {
                    key: format!("{key}.{name}"),
                    message: e.to_string(),
                })?;
        }
    }
    Ok(out)
}

/// A subset of the model's states `model_states` from an explicit list or from the states
/// to drop.
///
/// # Errors
/// Both given, an unknown name, an empty result.
pub fn resolve_states(
    key: &str,
    model_states: &'static [State],
    states: Option<&Vec<String>>,
    drop: Option<&Vec<String>>,
) -> Result<StateSet, ScenarioError> {
    let err = |field: &str, e: alignlab_model::ModelError| ScenarioError::Invalid {
        key: format!("{key}.{field}"),
        expected: "a non-empty list of distinct state names".into(),
        found: e.to_string(),
    };
    match (states, drop) {
        (Some(_), Some(_)) => Err(ScenarioError::Schema {
            key: format!("{key}.drop"),
            message: "give either `states` or `drop`, not both".into(),
        }),
        (Some(list), None) => {
            StateSet::from_names(model_states, list).map_err(|e| err("states", e))
        }
        (None, Some(list)) => {
            let dropped = list
                .iter()
                .map(|n| State::from_name_in(n, model_states))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| err("drop", e))?;
            StateSet::all(model_states)
                .without(&dropped)
                .map_err(|e| err("drop", e))
        }
        (None, None) => Ok(StateSet::all(model_states)),
    }
}

/// The model an analysis file names (`model`, default `printed`) with its parameters.
///
/// # Errors
/// An unknown model name; `bias_correlation_time_s` not finite and positive, or given for a
/// model that has no bias states.
pub fn resolve_model(
    model: Option<&str>,
    bias_correlation_time_s: Option<f64>,
) -> Result<ModelKind, ScenarioError> {
    let kind =
        ModelKind::from_name(model.unwrap_or("printed")).map_err(|e| ScenarioError::Schema {
            key: "model".into(),
            message: e.to_string(),
        })?;
    match (kind, bias_correlation_time_s) {
        (_, None) => Ok(kind),
        (ModelKind::PrintedGaussMarkov { .. }, Some(tau)) => ModelKind::printed_gauss_markov(tau)
            .map_err(|_| {
                ScenarioError::invalid(
                    "bias_correlation_time_s",
                    "a finite correlation time > 0 s",
                    tau,
                )
            }),
        (ModelKind::Printed, Some(_)) => Err(ScenarioError::Schema {
            key: "bias_correlation_time_s".into(),
            message: format!(
                "not used by model = {:?} (it has no bias-instability states)",
                kind.name()
            ),
        }),
    }
}

/// Convert serde-with-path errors to one-line schema errors naming the key.
pub(crate) fn schema_error<E: std::fmt::Display>(
    e: serde_path_to_error::Error<E>,
) -> ScenarioError {
    let key = e.path().to_string();
    ScenarioError::Schema {
        key: if key == "." {
            "(top level)".into()
        } else {
            key
        },
        message: crate::error::one_line(&e.inner().to_string()),
    }
}
