//! Pieces every analysis file shares: the site, rotation profiles, state-value maps.
//!
//! Units in analysis files are the field's: degrees, °/s, °/s², seconds; state values by
//! kind — misalignments and installation angles in arc seconds (″), scale-factor errors in
//! ppm, gyro biases in °/h (see [`alignlab_model::StateKind::display_unit`]). Everything
//! resolved is SI.

use crate::ScenarioError;
use alignlab_model::units::{DEG, DEG_PER_S, DEG_PER_S2};
use alignlab_model::{ModelKind, RateSegment, RotationProfile, Site, State, StateSet, StateValues};
use schemars::JsonSchema;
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
    /// `constant`, `ramp`, `piecewise`, `indexing`, `sinusoidal`, `tabulated`, `attrottt` or
    /// `gnss-ins-sim` (a motion-definition file).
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
    /// Tabulated azimuths, ° (linear between the times: a piecewise-constant rate).
    pub azimuths_deg: Option<Vec<f64>>,
    /// PSINS `attrottt` stages written inline: `[k, ux, uy, uz, angle_deg, t_rotate_s,
    /// t_before_s, t_after_s]` each (or its first 6 or 7 numbers, with `attrottt`'s
    /// defaults: rests of 10 s, the rest after equal to the rest before).
    pub rows: Option<Vec<Vec<f64>>>,
    /// Revolutions the alignment lasts (default 1, unless `duration_s` is given).
    pub revolutions: Option<f64>,
    /// Longest time searched for those revolutions, s (default 3600).
    pub time_limit_s: Option<f64>,
    /// A fixed alignment time, s, instead of revolutions (any kind).
    pub duration_s: Option<f64>,
}

/// One level of a piecewise profile as written.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSegment {
    pub duration_s: f64,
    pub rate_deg_s: f64,
}

/// A validated profile with its duration.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct ResolvedProfile {
    /// The profile, SI.
    pub profile: RotationProfile,
    /// Revolutions the alignment lasts; `None` when the file states its duration instead.
    pub revolutions: Option<f64>,
    /// The search limit, s.
    pub time_limit_s: f64,
    /// The end of the alignment, s: when the revolutions complete, or the stated duration.
    pub end_s: f64,
    /// Where a table or a sequence of segments ends, s (`None` for a closed form): no
    /// analysis runs past it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub defined_until_s: Option<f64>,
}

impl ResolvedProfile {
    /// Refuse a time past the end of a table-defined profile (the model would hold its last
    /// rate there): the error names `key`, both times and `what` the time is.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] on `key`.
    pub fn check_within(&self, key: &str, what: &str, t: f64) -> Result<(), ScenarioError> {
        match self.defined_until_s {
            Some(end) if t > end + 1e-9 * end.max(1.0) => Err(ScenarioError::Invalid {
                key: key.to_owned(),
                expected: format!(
                    "a time within the profile's table, which ends at {} s (nothing is extended past its last row)",
                    seconds(end)
                ),
                found: format!("{what} at {} s", seconds(t)),
            }),
            _ => Ok(()),
        }
    }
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
            "tabulated" => &["csv", "times_s", "rates_deg_s", "azimuths_deg"],
            "attrottt" => &["csv", "rows"],
            "gnss-ins-sim" => &["csv"],
            other => {
                return Err(ScenarioError::invalid(
                    format!("{key}.kind"),
                    "one of constant, ramp, piecewise, indexing, sinusoidal, tabulated, attrottt, gnss-ins-sim",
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
        // The model names its parameters in SI; name them as the file does, with the value
        // as written.
        let model_err = |e: alignlab_model::ModelError| match &e {
            alignlab_model::ModelError::InvalidParameter {
                name,
                value,
                expected,
            } => {
                let (field, written) = self.file_field(name, *value);
                ScenarioError::Invalid {
                    key: format!("{key}.{field}"),
                    expected: (*expected).to_owned(),
                    found: written,
                }
            }
            alignlab_model::ModelError::InvalidTable { name, reason } if *name == "segments" => {
                ScenarioError::invalid(
                    format!("{key}.segments"),
                    "a valid list of segments",
                    reason,
                )
            }
            _ => ScenarioError::Invalid {
                key: key.to_owned(),
                expected: "a valid profile".into(),
                found: e.to_string(),
            },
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
            "attrottt" => Ok(self.attrottt_profile(key, files)?),
            "gnss-ins-sim" => Ok(self.motion_profile(key, files)?),
            _ => Ok(self.tabulated_profile(key, files)?),
        }
        .map_err(model_err)?;
        let defined_until_s = crate::profile_table::defined_until(&profile);
        if let Some(d) = self.duration_s {
            if self.revolutions.is_some() || self.time_limit_s.is_some() {
                let other = if self.revolutions.is_some() {
                    "revolutions"
                } else {
                    "time_limit_s"
                };
                return Err(ScenarioError::Schema {
                    key: format!("{key}.{other}"),
                    message: "give either duration_s (a fixed alignment time) or revolutions (with time_limit_s), not both".into(),
                });
            }
            if !(d.is_finite() && d > 0.0) {
                return Err(ScenarioError::invalid(
                    format!("{key}.duration_s"),
                    "a finite alignment time > 0 s",
                    d,
                ));
            }
            let resolved = ResolvedProfile {
                profile,
                revolutions: None,
                time_limit_s: DEFAULT_TIME_LIMIT_S.max(d),
                end_s: d,
                defined_until_s,
            };
            resolved.check_within(&format!("{key}.duration_s"), "the alignment ends", d)?;
            return Ok(resolved);
        }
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
            .map_err(|e| match e {
                alignlab_model::ModelError::InvalidParameter { .. } => model_err(e),
                e => ScenarioError::Invalid {
                    key: key.to_owned(),
                    expected: format!("a profile that completes {revolutions} revolution(s) within time_limit_s = {time_limit_s}"),
                    found: e.to_string(),
                },
            })?;
        if end_s.is_nan() || end_s <= 0.0 {
            return Err(ScenarioError::invalid(
                key,
                "a profile with a positive revolution time",
                end_s,
            ));
        }
        let resolved = ResolvedProfile {
            profile,
            revolutions: Some(revolutions),
            time_limit_s,
            end_s,
            defined_until_s,
        };
        resolved.check_within(
            &format!("{key}.revolutions"),
            &format!("{revolutions} revolution(s) complete"),
            end_s,
        )?;
        Ok(resolved)
    }

    /// The key a peak rate of this profile is refused under: the rate of a constant profile,
    /// the profile otherwise.
    pub(crate) fn rate_key(&self, key: &str) -> String {
        match self.kind.as_str() {
            "constant" => format!("{key}.rate_deg_s"),
            "indexing" => format!("{key}.slew_rate_deg_s"),
            _ => key.to_owned(),
        }
    }

    /// A sinusoid faster than every sampling in `sampling` can follow is refused before its
    /// revolution time is searched (a period below two intervals aliases at the samples:
    /// scheme I's rank came out 15, 14 or 12 depending only on such a period).
    ///
    /// # Errors
    /// `{key}.period_s` at most twice an interval, naming the interval's key.
    pub(crate) fn check_period(
        &self,
        key: &str,
        sampling: &[Sampling],
    ) -> Result<(), ScenarioError> {
        let (Some(period), Some(amplitude)) = (self.period_s, self.amplitude_deg_s) else {
            return Ok(());
        };
        if self.kind != "sinusoidal" || amplitude == 0.0 || !(period.is_finite() && period > 0.0) {
            return Ok(());
        }
        // An interval beyond the time searched is wrong itself (its own check says so).
        let limit = self.time_limit_s.unwrap_or(DEFAULT_TIME_LIMIT_S);
        for s in sampling.iter().filter(|s| s.interval_s <= limit) {
            if period <= 2.0 * s.interval_s {
                return Err(ScenarioError::invalid(
                    format!("{key}.period_s"),
                    format!(
                        "a period longer than two sampling intervals (2 × {} = {} s): a faster oscillation aliases at the samples (Nyquist)",
                        s.interval_key,
                        short(2.0 * s.interval_s)
                    ),
                    period,
                ));
            }
        }
        Ok(())
    }

    /// The file's key and value for the model's parameter `name` (SI `value`).
    fn file_field(&self, name: &str, value: f64) -> (&'static str, String) {
        let or = |v: Option<f64>| v.map_or_else(|| value.to_string(), |v| v.to_string());
        match name {
            "rate" => ("rate_deg_s", or(self.rate_deg_s)),
            "initial_rate" => ("initial_rate_deg_s", or(self.initial_rate_deg_s)),
            "acceleration" => ("acceleration_deg_s2", or(self.acceleration_deg_s2)),
            "positions" => ("positions", or(self.positions.map(|p| p as f64))),
            "dwell_s" => ("dwell_s", or(self.dwell_s)),
            "slew_rate" => ("slew_rate_deg_s", or(self.slew_rate_deg_s)),
            "mean_rate" => ("mean_rate_deg_s", or(self.mean_rate_deg_s)),
            "amplitude" => ("amplitude_deg_s", or(self.amplitude_deg_s)),
            "period_s" => ("period_s", or(self.period_s)),
            "phase" => ("phase_deg", or(self.phase_deg)),
            "duration_s" => ("segments", format!("a segment with duration_s = {value}")),
            "revolutions" => ("revolutions", or(self.revolutions)),
            "time_limit_s" => ("time_limit_s", or(self.time_limit_s)),
            _ => ("kind", value.to_string()),
        }
    }

    fn present(&self) -> [(&'static str, bool); 16] {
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
            ("azimuths_deg", self.azimuths_deg.is_some()),
            ("rows", self.rows.is_some()),
        ]
    }

    /// The file a table kind names, read.
    fn table_text(
        &self,
        key: &str,
        path: &str,
        files: &dyn FileSource,
    ) -> Result<String, ScenarioError> {
        files
            .read_to_string(path)
            .map_err(|reason| ScenarioError::File {
                key: format!("{key}.csv"),
                path: path.to_owned(),
                reason,
            })
    }

    fn tabulated_profile(
        &self,
        key: &str,
        files: &dyn FileSource,
    ) -> Result<RotationProfile, ScenarioError> {
        use crate::profile_table::{ProfileTable, TableColumn};
        let file_err = |path: &str, reason: String| ScenarioError::File {
            key: format!("{key}.csv"),
            path: path.to_owned(),
            reason,
        };
        let (table, path) = match (
            &self.csv,
            &self.times_s,
            &self.rates_deg_s,
            &self.azimuths_deg,
        ) {
            (Some(path), None, None, None) => {
                let text = self.table_text(key, path, files)?;
                (
                    crate::profile_table::parse_profile_csv(&text)
                        .map_err(|r| file_err(path, r))?,
                    Some(path),
                )
            }
            (None, Some(t), Some(r), None) => (
                ProfileTable {
                    column: TableColumn::RateDegS,
                    times_s: t.clone(),
                    values: r.clone(),
                },
                None,
            ),
            (None, Some(t), None, Some(a)) => (
                ProfileTable {
                    column: TableColumn::AzimuthDeg,
                    times_s: t.clone(),
                    values: a.clone(),
                },
                None,
            ),
            _ => {
                return Err(ScenarioError::Schema {
                    key: key.to_owned(),
                    message: "kind = \"tabulated\" needs either csv = \"FILE\" or times_s with one of rates_deg_s, azimuths_deg".into(),
                });
            }
        };
        table.profile().map_err(|reason| match path {
            Some(p) => file_err(p, reason),
            None => ScenarioError::invalid(key.to_owned(), "a valid table", reason),
        })
    }

    fn motion_profile(
        &self,
        key: &str,
        files: &dyn FileSource,
    ) -> Result<RotationProfile, ScenarioError> {
        let Some(path) = &self.csv else {
            return Err(ScenarioError::Schema {
                key: format!("{key}.csv"),
                message: "missing; kind = \"gnss-ins-sim\" needs csv = \"FILE\" (a gnss-ins-sim motion definition)".into(),
            });
        };
        let file_err = |reason: String| ScenarioError::File {
            key: format!("{key}.csv"),
            path: path.clone(),
            reason,
        };
        let text = self.table_text(key, path, files)?;
        let def = crate::profile_table::parse_motion_definition(&text).map_err(file_err)?;
        def.profile().map(|(p, _)| p).map_err(file_err)
    }

    fn attrottt_profile(
        &self,
        key: &str,
        files: &dyn FileSource,
    ) -> Result<RotationProfile, ScenarioError> {
        use crate::profile_table::{
            AttrotttRow, attrottt_profile, check_attrottt_row, parse_attrottt_csv,
        };
        let rows = match (&self.csv, &self.rows) {
            (Some(path), None) => {
                let text = self.table_text(key, path, files)?;
                parse_attrottt_csv(&text).map_err(|reason| ScenarioError::File {
                    key: format!("{key}.csv"),
                    path: path.clone(),
                    reason,
                })?
            }
            (None, Some(raw)) => {
                let mut rows: Vec<AttrotttRow> = Vec::with_capacity(raw.len());
                for (i, r) in raw.iter().enumerate() {
                    let at = format!("{key}.rows.{i}");
                    let bad = |m: String| {
                        ScenarioError::invalid(
                            at.clone(),
                            "[k, ux, uy, uz, angle_deg, t_rotate_s, t_before_s, t_after_s]",
                            m,
                        )
                    };
                    if !(6..=8).contains(&r.len()) {
                        return Err(bad(format!(
                            "{} numbers (6, 7 or 8: attrottt's rests default to 10 s, and t_after_s to t_before_s)",
                            r.len()
                        )));
                    }
                    if let Some(v) = r.iter().find(|v| !v.is_finite()) {
                        return Err(bad(format!("{v}")));
                    }
                    if r[0].fract() != 0.0 || r[0].abs() > 1e15 {
                        return Err(bad(format!("k = {}", r[0])));
                    }
                    let mut v = r.clone();
                    v[4] *= DEG;
                    let row = crate::profile_table::attrottt_row_from(&v).expect("6 to 8 numbers");
                    check_attrottt_row(&at, &row, rows.last().map(|r| r.k)).map_err(|m| {
                        ScenarioError::Schema {
                            key: at.clone(),
                            message: m,
                        }
                    })?;
                    rows.push(row);
                }
                if rows.is_empty() {
                    return Err(ScenarioError::invalid(
                        format!("{key}.rows"),
                        "at least one stage",
                        "[]",
                    ));
                }
                rows
            }
            _ => {
                return Err(ScenarioError::Schema {
                    key: key.to_owned(),
                    message: "kind = \"attrottt\" needs either csv = \"FILE\" or rows = [[k, ux, uy, uz, angle_deg, t_rotate_s, t_before_s, t_after_s], ...]".into(),
                });
            }
        };
        attrottt_profile(&rows).map(|(p, _)| p).map_err(|reason| {
            ScenarioError::invalid(key.to_owned(), "a valid attrottt table", reason)
        })
    }
}

/// Parse a CSV of `t_s, rate_deg_s` rows (a profile table whose second column is the rate
/// in °/s; see [`crate::profile_table::parse_profile_csv`] for every table).
///
/// # Errors
/// As [`crate::profile_table::parse_profile_csv`], or a table of another column.
pub fn parse_rate_csv(text: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let t = crate::profile_table::parse_profile_csv(text)?;
    if t.column != crate::profile_table::TableColumn::RateDegS {
        return Err(format!("a table of {}, not of rate_deg_s", t.column.name()));
    }
    Ok((t.times_s, t.values))
}

/// The PWCS segment starts of a window ending at `end_s`, by the observability crate's one
/// rule (finite length > 0, start ≥ 0, at least one and at most 10⁷ segments), with errors
/// naming the file's keys.
///
/// # Errors
/// The rule does not hold.
pub fn resolve_segments(
    first_key: &str,
    segment_key: &str,
    first_s: f64,
    segment_s: f64,
    end_s: f64,
) -> Result<Vec<f64>, ScenarioError> {
    use alignlab_observability::ObservabilityError as E;
    // Counted before any is generated: the rule's 10⁷ limit, without building 10⁷ starts.
    let count = (end_s - first_s) / segment_s;
    if segment_s.is_finite() && segment_s > 0.0 && count > 1e7 {
        return Err(ScenarioError::invalid(
            segment_key,
            format!("a segment length giving at most 1e7 segments before {end_s} s"),
            segment_s,
        ));
    }
    alignlab_observability::segment_starts(first_s, segment_s, end_s).map_err(|e| match e {
        E::InvalidInput {
            key: "segment_s",
            expected,
            found,
        } => ScenarioError::invalid(segment_key, expected, found),
        E::InvalidInput {
            key: "first_s",
            expected,
            found,
        } => ScenarioError::invalid(first_key, expected, found),
        // A segment longer than the whole window: its length is what is wrong (the first
        // start defaults to one segment length, so it is out of the window too).
        E::NoSegments { .. } if segment_s > end_s => ScenarioError::invalid(
            segment_key,
            format!("a segment length no longer than the window ({} s)", short(end_s)),
            segment_s,
        ),
        E::NoSegments { .. } => ScenarioError::invalid(
            first_key,
            format!(
                "a first segment start at most {} s, so that one segment of {} s fits before the window ends at {} s (it defaults to the segment length)",
                short(end_s - segment_s),
                short(segment_s),
                short(end_s)
            ),
            first_s,
        ),
        other => ScenarioError::Invalid {
            key: first_key.to_owned(),
            expected: format!("at least one segment inside the window (it ends at {} s)", short(end_s)),
            found: other.to_string(),
        },
    })
}

/// A time as the messages show it: whole seconds as they are, others to 6 decimals.
fn seconds(v: f64) -> String {
    if v.fract() == 0.0 || !v.is_finite() {
        format!("{v}")
    } else {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    }
}

/// `v` as a message shows it: exponent form when it would print long.
fn short(v: f64) -> String {
    crate::error::short_number(format!("{v}"))
}

/// Every gnss-ins-sim motion definition a document names (a table with `kind =
/// "gnss-ins-sim"` and a `csv`, at any depth) must start at the analysis's latitude: the
/// file states one, and flying it elsewhere would silently change the site. Files that
/// cannot be read or parsed are left to the profile's own resolution, which says why.
///
/// # Errors
/// [`ScenarioError::Invalid`] on the table's `csv` key, naming both latitudes.
pub fn check_motion_latitudes(
    doc: &toml::Table,
    latitude_deg: f64,
    files: &dyn FileSource,
) -> Result<(), ScenarioError> {
    fn walk(
        v: &toml::Value,
        path: &str,
        latitude_deg: f64,
        files: &dyn FileSource,
    ) -> Result<(), ScenarioError> {
        match v {
            toml::Value::Table(t) => {
                if t.get("kind").and_then(toml::Value::as_str) == Some("gnss-ins-sim")
                    && let Some(csv) = t.get("csv").and_then(toml::Value::as_str)
                    && let Ok(text) = files.read_to_string(csv)
                    && let Ok(def) = crate::profile_table::parse_motion_definition(&text)
                    && (def.latitude_deg - latitude_deg).abs() > 1e-9
                {
                    return Err(ScenarioError::invalid(
                        format!("{path}.csv"),
                        format!(
                            "a motion definition at the analysis's latitude_deg = {latitude_deg}"
                        ),
                        format!("{csv} starts at ini lat (deg) = {}", def.latitude_deg),
                    ));
                }
                for (k, x) in t {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(x, &p, latitude_deg, files)?;
                }
                Ok(())
            }
            toml::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    walk(x, &format!("{path}.{i}"), latitude_deg, files)?;
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
    for (k, v) in doc {
        walk(v, k, latitude_deg, files)?;
    }
    Ok(())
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
    Site::with_earth_rate(latitude_deg * DEG, rate).map_err(|e| match e {
        alignlab_model::ModelError::InvalidParameter { expected, .. } => {
            ScenarioError::invalid("earth_rate_rad_s", expected, rate)
        }
        e => ScenarioError::invalid("earth_rate_rad_s", "a rate in [0, 1] rad/s", e),
    })
}

/// How an analysis sees a profile: at samples `interval_s` apart (set by `interval_key`) and,
/// where it integrates the model over an interval by RK4, in `substeps` steps (set by their
/// key).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Sampling {
    pub interval_key: String,
    pub interval_s: f64,
    pub substeps: Option<(String, usize)>,
}

impl Sampling {
    pub(crate) fn new(interval_key: impl Into<String>, interval_s: f64) -> Self {
        Self {
            interval_key: interval_key.into(),
            interval_s,
            substeps: None,
        }
    }

    pub(crate) fn with_substeps(mut self, key: impl Into<String>, substeps: usize) -> Self {
        self.substeps = Some((key.into(), substeps));
        self
    }
}

/// The largest rotation of the platform over one RK4 step, rad: within the method's
/// stability on a rotation (|ω h| ≤ 2.8) with room for accuracy (the local error is of order
/// (ω h)⁵/120, 3·10⁻⁴ at this step).
pub const MAX_RK4_ROTATION_RAD: f64 = 0.5;

/// A peak rate `peak_rad_s` (of the profile at `key`, or the limit named by `key`) that a
/// sampling cannot follow is refused: the platform must turn by less than half a turn per
/// interval (beyond, the samples see a slower or reversed rotation: Nyquist), and by at most
/// [`MAX_RK4_ROTATION_RAD`] per RK4 sub-step (beyond, the integration is inaccurate and then
/// unstable).
///
/// # Errors
/// `key` for a rate at or above the Nyquist rate of a sampling; the sub-steps' key for too
/// few sub-steps.
pub(crate) fn check_rate(
    key: &str,
    peak_rad_s: f64,
    sampling: &[Sampling],
) -> Result<(), ScenarioError> {
    check_rate_as(key, peak_rad_s, false, sampling)
}

/// [`check_rate`] for a rate limit (`key` names the limit, whose value is the peak any
/// profile the analysis searches may reach).
pub(crate) fn check_rate_limit(
    key: &str,
    limit_rad_s: f64,
    sampling: &[Sampling],
) -> Result<(), ScenarioError> {
    check_rate_as(key, limit_rad_s, true, sampling)
}

fn check_rate_as(
    key: &str,
    peak_rad_s: f64,
    limit: bool,
    sampling: &[Sampling],
) -> Result<(), ScenarioError> {
    let peak_deg_s = peak_rad_s / DEG_PER_S;
    let (found, of) = if limit {
        (
            sig(peak_deg_s),
            format!("the rate limit {key} = {} °/s", sig(peak_deg_s)),
        )
    } else {
        (
            format!("a peak rate of {} °/s", sig(peak_deg_s)),
            format!("the peak rate of {} °/s of {key}", sig(peak_deg_s)),
        )
    };
    for s in sampling {
        let turn = peak_rad_s * s.interval_s;
        if turn.is_nan() || turn >= std::f64::consts::PI {
            return Err(ScenarioError::invalid(
                key,
                format!(
                    "a rate below {} °/s, half a turn per sampling interval ({} = {} s; a faster rotation aliases at the samples: Nyquist)",
                    short(180.0 / s.interval_s),
                    s.interval_key,
                    short(s.interval_s)
                ),
                found,
            ));
        }
        if let Some((sub_key, n)) = &s.substeps {
            let needed = (turn / MAX_RK4_ROTATION_RAD).ceil();
            if needed > *n as f64 {
                return Err(ScenarioError::invalid(
                    sub_key,
                    format!(
                        "at least {needed} RK4 sub-steps per {} s interval for {of} (each step turns the platform by at most {MAX_RK4_ROTATION_RAD} rad)",
                        short(s.interval_s),
                    ),
                    n,
                ));
            }
        }
    }
    Ok(())
}

/// `v` to four significant digits, as a message shows a computed number.
fn sig(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-3) {
        format!("{v:.3e}")
    } else {
        let s = format!(
            "{:.*}",
            (3 - v.abs().log10().floor().clamp(-3.0, 3.0) as i32).max(0) as usize,
            v
        );
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            s
        }
    }
}

/// The largest |ω| of `profile` over [0, `until_s`], rad/s.
pub(crate) fn peak_rate(profile: &RotationProfile, until_s: f64) -> f64 {
    alignlab_sweep::family::envelope(profile, until_s).0
}

/// The largest magnitude of a state value in a file, in its display unit (″, ppm, °/h):
/// beyond any physical meaning, and small enough that squares stay finite.
pub const MAX_STATE_VALUE: f64 = 1e12;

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
            if !(v.is_finite() && v.abs() <= MAX_STATE_VALUE) {
                return Err(ScenarioError::invalid(
                    format!("{key}.{name}"),
                    format!(
                        "a finite value within ±1e12 {}",
                        s.kind().display_unit().symbol()
                    ),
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
            if let Some(j) = (1..dropped.len()).find(|&j| dropped[..j].contains(&dropped[j])) {
                return Err(ScenarioError::Invalid {
                    key: format!("{key}.drop"),
                    expected: "a list of distinct state names".into(),
                    found: format!("`{}` is listed twice", dropped[j].name()),
                });
            }
            StateSet::all(model_states)
                .without(&dropped)
                .map_err(|e| err("drop", e))
        }
        (None, None) => Ok(StateSet::all(model_states)),
    }
}

/// The model a file that names none runs under: `levelled`. A conventional platform levels
/// itself by torquing its gyros from its accelerometers, and in steady state its currents
/// are exactly those of the levelled mechanisation; the paper's printed equations are a
/// model a file chooses on purpose (`model = "printed"`).
pub const DEFAULT_MODEL: &str = "levelled";

/// The model an analysis file names (`model`, default [`DEFAULT_MODEL`], `levelled`) with
/// its parameters.
///
/// # Errors
/// An unknown model name; `bias_correlation_time_s` not finite and positive, or given for a
/// model that has no bias states; `loop_time_constant_s` outside its range (1e-3 s to
/// 1e12 s), or given for a model other than `level_loop`.
pub fn resolve_model(
    model: Option<&str>,
    bias_correlation_time_s: Option<f64>,
    loop_time_constant_s: Option<f64>,
) -> Result<ModelKind, ScenarioError> {
    let mut kind = ModelKind::from_name(model.unwrap_or(DEFAULT_MODEL)).map_err(|e| {
        ScenarioError::Schema {
            key: "model".into(),
            message: e.to_string(),
        }
    })?;
    match (kind.loop_time_constant_s(), loop_time_constant_s) {
        (_, None) => {}
        (Some(_), Some(t)) => {
            kind = ModelKind::level_loop(t).map_err(|_| {
                ScenarioError::invalid(
                    "loop_time_constant_s",
                    "a loop time constant from 1e-3 s to 1e12 s",
                    t,
                )
            })?;
        }
        (None, Some(_)) => {
            return Err(ScenarioError::Schema {
                key: "loop_time_constant_s".into(),
                message: format!(
                    "not used by model = {:?} (only level_loop has a levelling loop)",
                    kind.name()
                ),
            });
        }
    }
    match (kind.bias_correlation_time_s(), bias_correlation_time_s) {
        (_, None) => Ok(kind),
        (Some(_), Some(tau)) => kind.with_bias_states(tau).map_err(|_| {
            ScenarioError::invalid(
                "bias_correlation_time_s",
                "a correlation time from 1 s to 1e16 s",
                tau,
            )
        }),
        (None, Some(_)) => Err(ScenarioError::Schema {
            key: "bias_correlation_time_s".into(),
            message: format!(
                "not used by model = {:?} (it has no bias-instability states)",
                kind.name()
            ),
        }),
    }
}

/// The target an analysis file names (`target`, default the platform azimuth φy) among
/// the states of its model ([`alignlab_model::Target::parse`]).
///
/// # Errors
/// [`ScenarioError::Schema`] on the key `target` for a target that is not a state of the
/// model, a named target, or a combination of states of one unit.
pub fn resolve_target(
    target: Option<&str>,
    model_states: &[State],
) -> Result<alignlab_model::Target, ScenarioError> {
    target.map_or_else(
        || Ok(alignlab_model::Target::default()),
        |text| {
            alignlab_model::Target::parse(text, model_states).map_err(|e| ScenarioError::Schema {
                key: "target".into(),
                message: e.to_string(),
            })
        },
    )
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
