//! `analysis = "conclusions"`: the paper's headline results re-run under each error model and
//! each gyro-noise reading, in one table.
//!
//! ```toml
//! analysis = "conclusions"
//! latitude_deg = 45.0                       # must equal the named files' latitude
//! [conclusions]
//! observability_file = "mechanisation.toml" # schemes I and II (its cases), for the SOM rank
//! filter_file = "table3-paper-noise.toml"   # Table 3's set-up, for the φy bounds
//! sensitivity_file = "figs2-6.toml"         # optional: the sensitivity ranking (Figs. 2-6)
//! sweep_file = "sweep-families.toml"        # optional: the best profile of each family
//! sweep_grid_points = 6                     # at most this many grid values per parameter
//! sweep_samples = 40                        # at most this many Latin-hypercube samples
//! sweep_refine_starts = 1                   # Nelder-Mead starts (0: none)
//! sweep_refine_iterations = 60              # Nelder-Mead iterations per start
//! joint_check_reading = "(c) …"            # optional: a Monte Carlo of the schemes that
//! joint_check_runs = 100                    # take values from another, under the first model
//! arw_curve_deg_rt_h = [1e-4, 1e-3]         # optional: the full-state bound against the density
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
//! A reading with bias instability needs the model's bias states: each model runs as its
//! Gauss-Markov instance (`printed_gauss_markov`, `levelled_gauss_markov`,
//! `caged_gauss_markov`: the model + b_x, b_y, b_z with the reading's τ).
//!
//! The sensitivity ranking and the sweep do not depend on the noise reading (the sensitivity
//! is noise-free; the sweep scores profiles at its own file's noise), so they run once per
//! model. The sweep runs the named file's families on a coarser grid: each grid range keeps
//! its ends with at most `sweep_grid_points` values, a Latin hypercube at most
//! `sweep_samples` samples, and the refinement the stated starts and iterations, so that the
//! page costs seconds, not the minutes of the full sweep (a coarser search can only miss a
//! better profile, never report a better bound than the profile it names has).

use crate::{Analysis, FileSource, Override, ScenarioError, filter::FilterScenario};
use crate::{ObservabilityScenario, RawFile, SensitivityScenario, SweepScenario};
use alignlab_model::ModelKind;
use alignlab_sweep::{Search, SweepDefinition};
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
    /// Sensitivity analysis file (the ranking of Figs. 2-6), optional.
    pub sensitivity_file: Option<String>,
    /// Sweep analysis file (the best profile per family), optional.
    pub sweep_file: Option<String>,
    /// At most this many grid values per swept parameter (default 6).
    pub sweep_grid_points: Option<i64>,
    /// At most this many Latin-hypercube samples per family (default 40).
    pub sweep_samples: Option<i64>,
    /// Nelder-Mead starts per family (default 1; 0: no refinement).
    pub sweep_refine_starts: Option<i64>,
    /// Nelder-Mead iterations per start (default 60).
    pub sweep_refine_iterations: Option<i64>,
    /// The reading (by name) under which the joint error prediction of the compensating
    /// schemes is checked against a Monte Carlo (first model), optional.
    pub joint_check_reading: Option<String>,
    /// Monte Carlo runs of that check (default 100).
    pub joint_check_runs: Option<i64>,
    /// White-noise densities (angle random walk, °/√h) at which the full-state scheme's
    /// bound is shown against the density, optional.
    pub arw_curve_deg_rt_h: Option<Vec<f64>>,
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

/// How much of the named sweep file's search the page runs (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SweepBudget {
    /// At most this many grid values per swept parameter.
    pub grid_points: usize,
    /// At most this many Latin-hypercube samples per family.
    pub samples: usize,
    /// Nelder-Mead starts per family (0: none).
    pub refine_starts: usize,
    /// Nelder-Mead iterations per start.
    pub refine_iterations: usize,
}

impl SweepBudget {
    /// `def` searched within this budget: grid ranges thinned to at most `grid_points`
    /// values (ends kept), Latin hypercubes to at most `samples`, the refinement's starts and
    /// iterations set.
    #[must_use]
    pub fn apply(&self, def: &SweepDefinition) -> SweepDefinition {
        let mut d = def.clone();
        match &mut d.search {
            Search::Grid { ranges } => {
                for r in ranges {
                    r.steps = r.steps.min(self.grid_points);
                }
            }
            Search::LatinHypercube { samples, .. } => *samples = (*samples).min(self.samples),
        }
        d.refine.starts = self.refine_starts;
        d.refine.max_iterations = self.refine_iterations;
        d
    }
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
    /// Per model, per reading: the filter analysis (the model's Gauss-Markov instance for a
    /// reading with bias instability).
    pub filter: Vec<Vec<FilterScenario>>,
    /// As written.
    pub sensitivity_file: Option<String>,
    /// Per model: the sensitivity analysis under it (when a file is named).
    pub sensitivity: Vec<SensitivityScenario>,
    /// As written.
    pub sweep_file: Option<String>,
    /// Per model: the sweep under it, each family within [`Self::sweep_budget`] (when a file
    /// is named).
    pub sweep: Vec<SweepScenario>,
    /// The search budget of the sweep.
    pub sweep_budget: SweepBudget,
    /// (reading index, Monte Carlo runs) of the joint-prediction check, if asked for.
    pub joint_check: Option<(usize, usize)>,
    /// The densities (ARW, °/√h, increasing) of the bound against the density; empty when
    /// not asked for.
    pub arw_curve_deg_rt_h: Vec<f64>,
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
        let kind = ModelKind::from_name(model).map_err(|e| ScenarioError::Schema {
            key: "conclusions.models".into(),
            message: e.to_string(),
        })?;
        let mut row = Vec::new();
        for r in &readings {
            let mut sets = vec![format!("filter.noise.arw_deg_rt_h = {:e}", r.arw_deg_rt_h)];
            match r.bias_instability {
                None => sets.push(set_model.clone()),
                Some((b, tau)) => {
                    // The model's Gauss-Markov instance; τ is checked when the file loads.
                    sets.push(format!("model = \"{}_gauss_markov\"", kind.base().name()));
                    sets.push(format!("bias_correlation_time_s = {tau:e}"));
                    sets.push(format!("filter.noise.bias_instability_deg_h = {b:e}"));
                }
            }
            match named(fil_key, &c.filter_file, files, &sets)? {
                Analysis::Filter(s) => row.push(*s),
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
    let mut sensitivity = Vec::new();
    if let Some(path) = &c.sensitivity_file {
        let key = "conclusions.sensitivity_file";
        for model in &c.models {
            match named(key, path, files, &[format!("model = {model:?}")])? {
                Analysis::Sensitivity(s) => sensitivity.push(*s),
                other => {
                    return Err(ScenarioError::invalid(
                        key,
                        "an analysis = \"sensitivity\" file",
                        format!("analysis = {:?}", other.kind()),
                    ));
                }
            }
        }
    }
    let count = |key: &str, v: Option<i64>, default: usize, min: i64| {
        let Some(n) = v else { return Ok(default) };
        usize::try_from(n)
            .ok()
            .filter(|_| (min..=100_000).contains(&n))
            .ok_or_else(|| {
                ScenarioError::invalid(
                    format!("conclusions.{key}"),
                    format!("a whole number from {min} to 100000"),
                    n,
                )
            })
    };
    let sweep_budget = SweepBudget {
        grid_points: count("sweep_grid_points", c.sweep_grid_points, 6, 1)?,
        samples: count("sweep_samples", c.sweep_samples, 40, 1)?,
        refine_starts: count("sweep_refine_starts", c.sweep_refine_starts, 1, 0)?,
        refine_iterations: count("sweep_refine_iterations", c.sweep_refine_iterations, 60, 1)?,
    };
    let joint_check = match &c.joint_check_reading {
        None => {
            if c.joint_check_runs.is_some() {
                return Err(ScenarioError::Schema {
                    key: "conclusions.joint_check_runs".into(),
                    message: "given without conclusions.joint_check_reading".into(),
                });
            }
            None
        }
        Some(name) => {
            let i = readings
                .iter()
                .position(|r| &r.name == name)
                .ok_or_else(|| {
                    ScenarioError::invalid(
                        "conclusions.joint_check_reading",
                        format!(
                            "the name of a reading ({})",
                            readings
                                .iter()
                                .map(|r| format!("{:?}", r.name))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                        format!("{name:?}"),
                    )
                })?;
            Some((i, count("joint_check_runs", c.joint_check_runs, 100, 2)?))
        }
    };
    let mut arw_curve_deg_rt_h = c.arw_curve_deg_rt_h.clone().unwrap_or_default();
    if let Some((i, v)) = arw_curve_deg_rt_h
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && **v > 0.0 && **v <= 1e6))
    {
        return Err(ScenarioError::invalid(
            format!("conclusions.arw_curve_deg_rt_h.{i}"),
            "a density > 0 (°/√h), at most 1e6",
            v.to_string(),
        ));
    }
    arw_curve_deg_rt_h.sort_by(f64::total_cmp);
    arw_curve_deg_rt_h.dedup();
    let mut sweep = Vec::new();
    if let Some(path) = &c.sweep_file {
        let key = "conclusions.sweep_file";
        for model in &c.models {
            match named(key, path, files, &[format!("model = {model:?}")])? {
                Analysis::Sweep(mut s) => {
                    for f in &mut s.families {
                        f.definition = sweep_budget.apply(&f.definition);
                    }
                    sweep.push(*s);
                }
                other => {
                    return Err(ScenarioError::invalid(
                        key,
                        "an analysis = \"sweep\" file",
                        format!("analysis = {:?}", other.kind()),
                    ));
                }
            }
        }
    } else {
        for (key, given) in [
            ("sweep_grid_points", c.sweep_grid_points.is_some()),
            ("sweep_samples", c.sweep_samples.is_some()),
            ("sweep_refine_starts", c.sweep_refine_starts.is_some()),
            (
                "sweep_refine_iterations",
                c.sweep_refine_iterations.is_some(),
            ),
        ] {
            if given {
                return Err(ScenarioError::Schema {
                    key: format!("conclusions.{key}"),
                    message: "given without conclusions.sweep_file".into(),
                });
            }
        }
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
        sensitivity_file: c.sensitivity_file.clone(),
        sensitivity,
        sweep_file: c.sweep_file.clone(),
        sweep,
        sweep_budget,
        joint_check,
        arw_curve_deg_rt_h,
    })
}
