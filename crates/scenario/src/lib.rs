//! # alignlab-scenario
//!
//! Analysis files (TOML) → resolved scenarios: validated, every default filled, SI units.
//!
//! The data flow is one way: analysis file → [`load`] (this crate) → model → analysis crate →
//! result → report. This crate never touches the file system: files an analysis names (a
//! tabulated profile's CSV) come through a [`FileSource`] the caller provides.
//!
//! Every error is one line that names the offending key ([`ScenarioError`]).
//!
//! ## The file
//! ```toml
//! analysis = "observability"      # which analysis this file is
//! title = "Table 1"
//! latitude_deg = 45.0             # required: the paper does not state it
//! # earth_rate_rad_s = 7.292115e-5
//! model = "printed"               # the error model (`alignlab models` lists them; a file
//!                                 # that names none runs under `levelled`)
//! # target = "gyro_azimuth"       # filter, subsets: the quantity the bounds are about
//!
//! [profile]                       # the default profile of every case
//! kind = "ramp"                   # constant | ramp | piecewise | indexing | sinusoidal |
//!                                 # tabulated (csv = "FILE": t_s, rate_deg_s or azimuth_deg) |
//!                                 # attrottt (PSINS rows, csv = "FILE" or rows = [[...]])
//! initial_rate_deg_s = 0.5
//! acceleration_deg_s2 = 0.002777777777777778   # 1/360 °/s²
//! revolutions = 1                 # default 1
//! time_limit_s = 3600             # default 3600
//! # duration_s = 600              # or: a fixed alignment time instead of revolutions
//!
//! [observability]
//! first_s = 2.0
//! segment_s = 2.0
//!
//! [[case]]
//! name = "Scheme II"
//! ```
//! State values (linearisation points, nominal points, truths, priors) are maps from the
//! state name to a value in the state's display unit: ″ for misalignments and installation
//! angles, ppm for scale-factor errors, °/h for biases.

mod common;
pub mod conclusions;
pub mod design;
mod error;
pub mod filter;
pub mod observability;
mod overrides;
pub mod profile_table;
pub mod sensitivity;
pub mod subsets;
pub mod sweep;

pub use common::{
    DEFAULT_MODEL, FileSource, NoFiles, RawProfile, RawSegment, ResolvedProfile, parse_rate_csv,
    resolve_model, resolve_site, resolve_state_values, resolve_states, resolve_target,
};
pub use conclusions::ConclusionsScenario;
pub use design::DesignScenario;
pub use error::ScenarioError;
pub use filter::FilterScenario;
pub use observability::{ObservabilityCase, ObservabilityScenario};
pub use overrides::{Override, apply_all};
pub use sensitivity::SensitivityScenario;
pub use subsets::SubsetsScenario;
pub use sweep::SweepScenario;

use serde::Deserialize;

/// The analysis kinds, by the value of the top-level `analysis` key.
pub const ANALYSIS_KINDS: &[&str] = &[
    "observability",
    "sensitivity",
    "filter",
    "sweep",
    "subsets",
    "design",
    "conclusions",
];

/// The analysis kinds that take a `target` (the others refuse the key).
pub const TARGET_KINDS: &[&str] = &["filter", "subsets", "sweep", "design"];

/// An analysis file as written (after overrides), before validation.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFile {
    /// Which analysis: one of [`ANALYSIS_KINDS`].
    pub analysis: String,
    /// Title.
    pub title: Option<String>,
    /// Free text shown in reports.
    pub description: Option<String>,
    /// Latitude, degrees (required).
    pub latitude_deg: f64,
    /// Earth rate, rad/s (default 7.292115e-5).
    pub earth_rate_rad_s: Option<f64>,
    /// The error model (default [`DEFAULT_MODEL`], `levelled`).
    pub model: Option<String>,
    /// Correlation time of the bias-instability states, s (models that have them).
    pub bias_correlation_time_s: Option<f64>,
    /// Time constant T = 1/K of the levelling loops, s (model `level_loop`).
    pub loop_time_constant_s: Option<f64>,
    /// The quantity the analysis is about: a state, a combination of states of one unit, or
    /// a named target (default: the platform azimuth φy). See [`resolve_target`].
    pub target: Option<String>,
    /// The default rotation profile.
    pub profile: Option<RawProfile>,
    /// Observability settings.
    pub observability: Option<observability::RawObservability>,
    /// Cases (observability).
    #[serde(default)]
    pub case: Vec<observability::RawCase>,
    /// Output-sensitivity settings.
    pub sensitivity: Option<sensitivity::RawSensitivity>,
    /// Kalman-filter settings.
    pub filter: Option<filter::RawFilter>,
    /// Profile-sweep settings.
    pub sweep: Option<sweep::RawSweep>,
    /// State-subset comparison settings.
    pub subsets: Option<subsets::RawSubsets>,
    /// Free-form profile design settings.
    pub design: Option<design::RawDesign>,
    /// "Which conclusions survive" settings.
    pub conclusions: Option<conclusions::RawConclusions>,
}

/// A resolved analysis of any kind (boxed: the scenarios differ much in size).
#[derive(Clone, Debug, PartialEq)]
pub enum Analysis {
    /// PWCS observability (Tables 1, 2).
    Observability(Box<ObservabilityScenario>),
    /// Output sensitivity (Eqs. 22-26, Figs. 2-6).
    Sensitivity(Box<SensitivityScenario>),
    /// Kalman-filter alignment (Table 3, Figs. 7-11).
    Filter(Box<FilterScenario>),
    /// Rotation-profile sweep.
    Sweep(Box<SweepScenario>),
    /// State-subset comparison.
    Subsets(Box<SubsetsScenario>),
    /// Free-form optimal rotation profile.
    Design(Box<DesignScenario>),
    /// The headline results under every model and noise reading.
    Conclusions(Box<ConclusionsScenario>),
}

impl Analysis {
    /// The analysis kind's name, as in the file.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Observability(_) => "observability",
            Self::Sensitivity(_) => "sensitivity",
            Self::Filter(_) => "filter",
            Self::Sweep(_) => "sweep",
            Self::Subsets(_) => "subsets",
            Self::Design(_) => "design",
            Self::Conclusions(_) => "conclusions",
        }
    }
}

/// Parse TOML text into a table, with one-line syntax errors.
///
/// # Errors
/// [`ScenarioError::Syntax`].
pub fn parse_document(text: &str) -> Result<toml::Table, ScenarioError> {
    text.parse::<toml::Table>().map_err(|e| {
        let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
        ScenarioError::Syntax {
            message: format!(
                "line {line}, column {col}: {}",
                error::one_line(e.message())
            ),
        }
    })
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Whether the analysis text, after the overrides, names its model (the top-level `model`).
/// A file that does not runs under [`DEFAULT_MODEL`]; the command says so.
///
/// # Errors
/// As [`load`] for the syntax and the overrides.
pub fn names_model(text: &str, overrides: &[Override]) -> Result<bool, ScenarioError> {
    let mut doc = parse_document(text)?;
    apply_all(&mut doc, overrides)?;
    Ok(doc.contains_key("model"))
}

/// Load an analysis: parse, apply `--set` overrides, validate, resolve.
///
/// # Errors
/// Any [`ScenarioError`]; never panics on any input.
pub fn load(
    text: &str,
    overrides: &[Override],
    files: &dyn FileSource,
) -> Result<Analysis, ScenarioError> {
    let mut doc = parse_document(text)?;
    apply_all(&mut doc, overrides)?;
    let raw: RawFile = serde_path_to_error::deserialize(toml::Value::Table(doc.clone()))
        .map_err(common::schema_error)?;
    let site = resolve_site(raw.latitude_deg, raw.earth_rate_rad_s)?;
    common::check_motion_latitudes(&doc, raw.latitude_deg, files)?;
    let model = resolve_model(
        raw.model.as_deref(),
        raw.bias_correlation_time_s,
        raw.loop_time_constant_s,
    )?;
    if raw.target.is_some() {
        resolve_target(raw.target.as_deref(), model.states())?;
        if !TARGET_KINDS.contains(&raw.analysis.as_str()) {
            return Err(ScenarioError::Schema {
                key: "target".into(),
                message: format!("not used by analysis = {:?}", raw.analysis),
            });
        }
    }
    let sections = [
        (
            "observability",
            raw.observability.is_some() || !raw.case.is_empty(),
        ),
        ("sensitivity", raw.sensitivity.is_some()),
        ("filter", raw.filter.is_some()),
        ("sweep", raw.sweep.is_some()),
        ("subsets", raw.subsets.is_some()),
        ("design", raw.design.is_some()),
        ("conclusions", raw.conclusions.is_some()),
    ];
    for (section, present) in sections {
        // A design takes its limits, settings and families from a [sweep] section.
        let shared = raw.analysis == "design" && section == "sweep";
        if present
            && !shared
            && section != raw.analysis
            && ANALYSIS_KINDS.contains(&raw.analysis.as_str())
        {
            let key = if section == "observability" && raw.observability.is_none() {
                "case"
            } else {
                section
            };
            return Err(ScenarioError::Schema {
                key: key.to_owned(),
                message: format!("not used by analysis = {:?}", raw.analysis),
            });
        }
    }
    match raw.analysis.as_str() {
        "observability" => Ok(Analysis::Observability(Box::new(observability::resolve(
            &raw, site, model, files,
        )?))),
        "sensitivity" => Ok(Analysis::Sensitivity(Box::new(sensitivity::resolve(
            &raw, site, model, files,
        )?))),
        "filter" => {
            let scenario = filter::resolve(&raw, site, model, files)?;
            filter::check_covariance_range(&raw, &scenario)?;
            Ok(Analysis::Filter(Box::new(scenario)))
        }
        "sweep" => Ok(Analysis::Sweep(Box::new(sweep::resolve(
            &raw, site, model, files,
        )?))),
        "subsets" => Ok(Analysis::Subsets(Box::new(subsets::resolve(
            &raw, site, model, files,
        )?))),
        "design" => Ok(Analysis::Design(Box::new(design::resolve(
            &raw, site, model, files,
        )?))),
        "conclusions" => Ok(Analysis::Conclusions(Box::new(conclusions::resolve(
            &raw, files,
        )?))),
        other => Err(ScenarioError::invalid(
            "analysis",
            format!("one of {}", ANALYSIS_KINDS.join(", ")),
            format!("{other:?}"),
        )),
    }
}
