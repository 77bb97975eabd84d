//! The `[sweep]` section of an `analysis = "sweep"` file: rotation-profile sweeps.
//!
//! ```toml
//! [sweep]
//! objective = "phi_y_bound"        # what the best profile minimises (default: target_bound
//!                                  # when the file names a `target`, else phi_y_bound)
//! objectives = ["phi_y_bound"]     # what is computed for every profile (default: all; the
//!                                  # target's bound only when the file names a target)
//! refine = true                    # Nelder-Mead from the best candidates (default true)
//! refine_starts = 3                # default 3
//! refine_iterations = 150          # per start, default 150
//! curve_stride = 5                 # bound-vs-time curve every 5 samples (default 5)
//! states = [...] or drop = [...]   # the estimated states (default all 15)
//! som_first_s = 2.0                # PWCS segments for the SOM objectives (default 2 s from 2 s)
//! som_segment_s = 2.0
//!
//! [sweep.constraints]              # defaults: 1.5 °/s, 1 °/s², 600 s
//! max_rate_deg_s = 1.5
//! max_acceleration_deg_s2 = 1.0
//! max_time_s = 600.0
//!
//! [sweep.filter]                   # the [filter] pieces a bound needs (same keys and units)
//! sample_interval_s = 1.0
//! noise_sigma_deg_h = 0.01
//! filter_substeps = 1              # RK4 steps per sampling interval
//! truth = { d_oy = 60 }            # the nominal point the information is linearised about
//! prior_sigma = { phi_y = 3600 }
//!
//! [sweep.lens]                     # optional: Spearman of each objective vs Monte Carlo φy RMS
//! family = "sinusoidal"            # whose sweep is subsampled (default: the first family)
//! profiles = 8
//! runs = 20
//! seed = 20180104
//!
//! [[sweep.family]]                 # one or more families, each swept on its own
//! kind = "ramp"                    # ramp | sinusoidal | piecewise | indexing | reversing | revolutions
//! name = "ramp"                    # label (default: the kind, "indexing 4-position", ...)
//! revolutions = 1                  # ramp, sinusoidal, piecewise: turns that end the alignment
//! search = "grid"                  # grid (default) | latin_hypercube
//! points = 11                      # grid points per parameter (default 11; per range below)
//! # samples = 500, seed = 1        # latin_hypercube
//! ranges.initial_rate_deg_s = { min = 0.1, max = 1.5, points = 15 }
//! ranges.acceleration_deg_s2 = { min = -0.01, max = 0.02 }
//! ranges.phase_deg = { value = 0 }  # a fixed value
//! ```
//!
//! Gyro noise that drives the states (`[sweep.filter.noise]` with `bias_instability_deg_h`
//! under a `…_gauss_markov` model, or `rrw_deg_h_rt_h`) is accepted: every bound is then the
//! Riccati recursion's (the sweep crate's objective docs, "Under process noise"), and the
//! objectives only the Fisher information defines are refused.
//!
//! Range keys are the family's parameters in field units: `_deg_s` for rates, `_deg_s2` for
//! accelerations, `_deg` for angles, `_s` for times, and `revolutions` (a count). A
//! parameter without a range (or a range without `min` or `max`) takes the one the limits of
//! `[sweep.constraints]` imply ([`Family::limited_ranges`]): rates up to `max_rate_deg_s`,
//! ramp accelerations and sinusoid amplitudes and periods that the rate and acceleration
//! limits allow before the turns end, dwells, level lengths, swings and revolutions that fit
//! in `max_time_s`; so a family needs no range at all to be searched over what the turntable
//! can fly, and a range in the file always wins. Family settings: `levels`, `durations_s`,
//! `transition_s` (piecewise), `positions`, `transition_s` (indexing), `cycles`,
//! `transition_s` (reversing); a transition defaults to 2 s, or to the time the
//! acceleration limit needs for the family's largest rate step (`max_rate` for levels and
//! slews, twice that for a reversal) when that is longer.

use crate::common::{RawProfile, Sampling, check_rate_limit, resolve_states};
use crate::{FileSource, RawFile, ScenarioError};
use alignlab_model::units::{DEG, DEG_PER_S, DEG_PER_S2, EARTH_RATE};
use alignlab_model::{GyroNoise, ModelKind, Site};
use alignlab_sweep::{
    Constraints, Domain, EvalSettings, Family, LensConfig, ObjectiveKind, ParamRange, ParamSpec,
    RefineConfig, Search, SweepDefinition,
};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Default grid points per parameter.
pub const DEFAULT_POINTS: i64 = 11;
/// Default transition time of the level families (piecewise, indexing, reversing), s.
pub const DEFAULT_TRANSITION_S: f64 = 2.0;

/// `[sweep]` as written (field units).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {
    /// The objective minimised (default `phi_y_bound`).
    pub objective: Option<ObjectiveKind>,
    /// The objectives computed for every profile (default all; the φy bound always).
    pub objectives: Option<Vec<ObjectiveKind>>,
    /// Nelder-Mead refinement on/off (default on).
    pub refine: Option<bool>,
    /// Refinement starts (default 3).
    pub refine_starts: Option<i64>,
    /// Iterations per start (default 150).
    pub refine_iterations: Option<i64>,
    /// Samples between the points of the bound-versus-time curves (default 5).
    pub curve_stride: Option<i64>,
    /// Estimated states (default all 15).
    pub states: Option<Vec<String>>,
    /// States left out (alternative to `states`).
    pub drop: Option<Vec<String>>,
    /// First PWCS segment start, s (default 2).
    pub som_first_s: Option<f64>,
    /// PWCS segment length, s (default 2).
    pub som_segment_s: Option<f64>,
    /// The limits.
    pub constraints: Option<RawConstraints>,
    /// Sampling, noise, linearisation point and priors, as in `[filter]`.
    pub filter: Option<crate::filter::RawFilter>,
    /// The lens study (optional).
    pub lens: Option<RawLens>,
    /// The families swept.
    #[serde(default)]
    pub family: Vec<RawFamily>,
}

/// `[sweep.constraints]` as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawConstraints {
    /// Largest |ω|, °/s (default 1.5).
    pub max_rate_deg_s: Option<f64>,
    /// Largest |dω/dt|, °/s² (default 1).
    pub max_acceleration_deg_s2: Option<f64>,
    /// Longest alignment, s (default 600).
    pub max_time_s: Option<f64>,
}

/// `[sweep.lens]` as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawLens {
    /// Profiles in the subsample (default 12).
    pub profiles: Option<i64>,
    /// Monte Carlo runs per profile (default 50).
    pub runs: Option<i64>,
    /// Seed (default 20180104).
    pub seed: Option<i64>,
    /// The family whose sweep is subsampled, by name (default: the first).
    pub family: Option<String>,
}

/// A resolved lens study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LensSpec {
    /// Index of the family (into [`SweepScenario::families`]) whose sweep is subsampled.
    pub family: usize,
    /// Subsample size, Monte Carlo runs and seed.
    pub config: LensConfig,
}

/// One `[[sweep.family]]` as written.
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawFamily {
    /// The family.
    pub kind: String,
    /// A label (default from the kind).
    pub name: Option<String>,
    /// Turns that end the alignment (ramp, sinusoidal, piecewise; default 1).
    pub revolutions: Option<f64>,
    /// Rate levels (piecewise).
    pub levels: Option<i64>,
    /// Fixed hold durations, s (piecewise; default: one searched `level_s`).
    pub durations_s: Option<Vec<f64>>,
    /// Transition time, s (piecewise, indexing, reversing; default 2).
    pub transition_s: Option<f64>,
    /// Positions (indexing).
    pub positions: Option<i64>,
    /// Forward-and-back cycles (reversing).
    pub cycles: Option<i64>,
    /// `grid` (default) or `latin_hypercube`.
    pub search: Option<String>,
    /// Grid points per parameter (default 11).
    pub points: Option<i64>,
    /// Latin-hypercube samples.
    pub samples: Option<i64>,
    /// Latin-hypercube seed (default 1).
    pub seed: Option<i64>,
    /// One range per family parameter, by its field-unit key.
    #[serde(default)]
    pub ranges: BTreeMap<String, RawRange>,
}

/// One parameter range as written (field units).
#[derive(Clone, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawRange {
    /// Lower end.
    pub min: Option<f64>,
    /// Upper end.
    pub max: Option<f64>,
    /// Grid points (default: the family's `points`).
    pub points: Option<i64>,
    /// A fixed value (instead of min and max).
    pub value: Option<f64>,
}

/// One resolved family sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SweepFamily {
    /// Label.
    pub name: String,
    /// The sweep (SI).
    pub definition: SweepDefinition,
}

/// A resolved sweep analysis. Everything SI.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct SweepScenario {
    /// Title of the analysis.
    pub title: String,
    /// Free text shown in reports.
    pub description: Option<String>,
    /// Latitude as given, degrees.
    pub latitude_deg: f64,
    /// The site.
    pub site: Site,
    /// The families, in file order.
    pub families: Vec<SweepFamily>,
    /// The lens study, if requested.
    pub lens: Option<LensSpec>,
}

/// The field-unit key suffix and the factor to SI of a family parameter's SI unit.
#[must_use]
pub fn field_unit(spec: &ParamSpec) -> (String, &'static str, f64) {
    match spec.unit.as_str() {
        "rad/s" => (format!("{}_deg_s", spec.name), "°/s", DEG_PER_S),
        "rad/s^2" => (format!("{}_deg_s2", spec.name), "°/s²", DEG_PER_S2),
        "rad" => (format!("{}_deg", spec.name), "°", DEG),
        "s" => (spec.name.clone(), "s", 1.0),
        _ => (spec.name.clone(), "", 1.0),
    }
}

fn describe(d: &Domain, unit: &str, to_si: f64) -> String {
    format!(
        "a value in {}{}, {}{}{}{unit}",
        if d.min_inclusive { "[" } else { "(" },
        d.min / to_si,
        d.max / to_si,
        if d.max_inclusive { "]" } else { ")" },
        if unit.is_empty() { "" } else { " " }
    )
}

fn count(
    key: &str,
    v: Option<i64>,
    default: i64,
    lo: i64,
    hi: i64,
) -> Result<usize, ScenarioError> {
    let n = v.unwrap_or(default);
    if (lo..=hi).contains(&n) {
        usize::try_from(n).map_err(|_| ScenarioError::invalid(key, format!("{lo} to {hi}"), n))
    } else {
        Err(ScenarioError::invalid(key, format!("{lo} to {hi}"), n))
    }
}

fn positive(key: &str, v: f64, unit: &str) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ScenarioError::invalid(
            key,
            format!("a finite value > 0 {unit}"),
            v,
        ))
    }
}

fn unused(key: String, what: &str) -> ScenarioError {
    ScenarioError::Schema {
        key,
        message: format!("not used by {what}"),
    }
}

/// `filter.` keys named in a message, as `prefix.filter.` (a `filter.` that starts a word).
fn prefix_text(text: &str, prefix: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("filter.") {
        let before = rest[..i].chars().next_back();
        out.push_str(&rest[..i]);
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '.') {
            out.push_str("filter.");
        } else {
            out.push_str(prefix);
            out.push_str(".filter.");
        }
        rest = &rest[i + "filter.".len()..];
    }
    out.push_str(rest);
    out
}

/// Move a `filter.` key of an error to `prefix.filter.`, and the `filter.` keys its message
/// names.
pub(crate) fn prefix_key(e: ScenarioError, prefix: &str) -> ScenarioError {
    let fix = |k: String| {
        if k.starts_with("filter") {
            format!("{prefix}.{k}")
        } else {
            k
        }
    };
    match e {
        ScenarioError::Schema { key, message } => ScenarioError::Schema {
            key: fix(key),
            message: prefix_text(&message, prefix),
        },
        ScenarioError::Invalid {
            key,
            expected,
            found,
        } => ScenarioError::Invalid {
            key: fix(key),
            expected: prefix_text(&expected, prefix),
            found,
        },
        ScenarioError::File { key, path, reason } => ScenarioError::File {
            key: fix(key),
            path,
            reason,
        },
        other => other,
    }
}

/// Scheme II's profile: what the embedded `[filter]` pieces are resolved against when the
/// analysis has no `[profile]` of its own (a sweep's profiles come from its families).
pub(crate) fn scheme_ii_profile() -> RawProfile {
    RawProfile {
        kind: "ramp".into(),
        initial_rate_deg_s: Some(0.5),
        acceleration_deg_s2: Some(1.0 / 360.0),
        ..RawProfile::default()
    }
}

/// Resolve embedded `[<prefix>.filter]` pieces with the `[filter]` section's own rules.
pub(crate) fn embedded_filter(
    raw: &RawFile,
    section: &crate::filter::RawFilter,
    profile: Option<RawProfile>,
    site: Site,
    model: ModelKind,
    files: &dyn FileSource,
    prefix: &str,
) -> Result<crate::FilterScenario, ScenarioError> {
    let as_filter = RawFile {
        analysis: "filter".into(),
        title: raw.title.clone(),
        description: None,
        latitude_deg: raw.latitude_deg,
        earth_rate_rad_s: raw.earth_rate_rad_s,
        profile: Some(profile.unwrap_or_else(scheme_ii_profile)),
        filter: Some(section.clone()),
        target: raw.target.clone(),
        ..RawFile::default()
    };
    crate::filter::resolve(&as_filter, site, model, files).map_err(|e| prefix_key(e, prefix))
}

/// The `kind` of a `[[sweep.family]]`: a closed list, so that every match on it is checked
/// by the compiler (no fallback family).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum FamilyKind {
    Ramp,
    Sinusoidal,
    Piecewise,
    Indexing,
    Reversing,
    Revolutions,
}

impl FamilyKind {
    /// Every kind, by its name in the file.
    const ALL: [(&'static str, Self); 6] = [
        ("ramp", Self::Ramp),
        ("sinusoidal", Self::Sinusoidal),
        ("piecewise", Self::Piecewise),
        ("indexing", Self::Indexing),
        ("reversing", Self::Reversing),
        ("revolutions", Self::Revolutions),
    ];

    fn parse(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, k)| *k)
    }

    /// The keys a family of this kind takes (beyond kind, ranges and search).
    fn keys(self) -> &'static [&'static str] {
        match self {
            Self::Ramp | Self::Sinusoidal => &["revolutions"],
            Self::Piecewise => &["levels", "durations_s", "transition_s", "revolutions"],
            Self::Indexing => &["positions", "transition_s"],
            Self::Reversing => &["cycles", "transition_s"],
            Self::Revolutions => &[],
        }
    }
}

fn family(
    raw: &RawFamily,
    key: &str,
    constraints: &Constraints,
) -> Result<(Family, String), ScenarioError> {
    let Some(kind) = FamilyKind::parse(&raw.kind) else {
        let names: Vec<&str> = FamilyKind::ALL.iter().map(|(n, _)| *n).collect();
        return Err(ScenarioError::invalid(
            format!("{key}.kind"),
            format!("one of {}", names.join(", ")),
            format!("{:?}", raw.kind),
        ));
    };
    let allowed = kind.keys();
    let present = [
        ("revolutions", raw.revolutions.is_some()),
        ("levels", raw.levels.is_some()),
        ("durations_s", raw.durations_s.is_some()),
        ("transition_s", raw.transition_s.is_some()),
        ("positions", raw.positions.is_some()),
        ("cycles", raw.cycles.is_some()),
    ];
    for (name, here) in present {
        if here && !allowed.contains(&name) {
            return Err(ScenarioError::Schema {
                key: format!("{key}.{name}"),
                message: format!(
                    "not a setting of kind = {:?} (its settings: {})",
                    raw.kind,
                    if allowed.is_empty() {
                        "none".to_owned()
                    } else {
                        allowed.join(", ")
                    }
                ),
            });
        }
    }
    let revolutions = raw.revolutions.unwrap_or(1.0);
    if !(revolutions.is_finite() && revolutions > 0.0 && revolutions <= 1000.0) {
        return Err(ScenarioError::invalid(
            format!("{key}.revolutions"),
            "a number of turns in (0, 1000]",
            revolutions,
        ));
    }
    // Unless the file says, a transition is long enough for the largest rate step of the
    // family's default ranges under the acceleration limit.
    let transition_s = raw.transition_s.unwrap_or_else(|| {
        let positions = raw.positions.and_then(|n| u32::try_from(n).ok());
        alignlab_sweep::family::limited_transition_s(
            &raw.kind,
            positions,
            constraints,
            DEFAULT_TRANSITION_S,
        )
    });
    if !(transition_s.is_finite() && transition_s > 0.0 && transition_s <= 3600.0) {
        return Err(ScenarioError::invalid(
            format!("{key}.transition_s"),
            "a transition time in (0, 3600] s",
            transition_s,
        ));
    }
    let need = |name: &str, v: Option<i64>| {
        v.ok_or_else(|| ScenarioError::Schema {
            key: format!("{key}.{name}"),
            message: format!("missing; kind = {:?} needs {name}", raw.kind),
        })
    };
    Ok(match kind {
        FamilyKind::Ramp => (Family::Ramp { revolutions }, "ramp".into()),
        FamilyKind::Sinusoidal => (Family::Sinusoidal { revolutions }, "sinusoidal".into()),
        FamilyKind::Piecewise => {
            let levels = count(
                &format!("{key}.levels"),
                Some(need("levels", raw.levels)?),
                1,
                1,
                32,
            )?;
            if let Some(d) = &raw.durations_s {
                if d.len() != levels {
                    return Err(ScenarioError::invalid(
                        format!("{key}.durations_s"),
                        format!("one duration per level ({levels})"),
                        format!("{} values", d.len()),
                    ));
                }
                for (i, v) in d.iter().enumerate() {
                    positive(&format!("{key}.durations_s[{i}]"), *v, "s")?;
                }
            }
            (
                Family::Piecewise {
                    levels,
                    durations_s: raw.durations_s.clone(),
                    transition_s,
                    revolutions,
                },
                format!("piecewise {levels}-level"),
            )
        }
        FamilyKind::Indexing => {
            let n = need("positions", raw.positions)?;
            let positions = u32::try_from(count(&format!("{key}.positions"), Some(n), 2, 2, 64)?)
                .map_err(|_| {
                ScenarioError::invalid(format!("{key}.positions"), "2 to 64", n)
            })?;
            (
                Family::StopAndGo {
                    positions,
                    transition_s,
                },
                format!("indexing {positions}-position"),
            )
        }
        FamilyKind::Reversing => {
            let c = raw.cycles.unwrap_or(1);
            let cycles = u32::try_from(count(&format!("{key}.cycles"), Some(c), 1, 1, 100)?)
                .map_err(|_| ScenarioError::invalid(format!("{key}.cycles"), "1 to 100", c))?;
            (
                Family::Reversing {
                    cycles,
                    transition_s,
                },
                format!("reversing ×{cycles}"),
            )
        }
        FamilyKind::Revolutions => (Family::Revolutions, "revolutions".into()),
    })
}

/// A sinusoidal family's shortest period must be longer than two sampling intervals (a
/// faster oscillation aliases at the samples: Nyquist).
fn check_period_range(
    raw: &RawFamily,
    key: &str,
    sampling: &[Sampling],
) -> Result<(), ScenarioError> {
    let Some(range) = raw.ranges.get("period_s") else {
        return Ok(());
    };
    let (field, lo) = match (range.value, range.min) {
        (Some(v), _) => ("value", v),
        (None, Some(m)) => ("min", m),
        (None, None) => return Ok(()),
    };
    if raw.kind != "sinusoidal" || !lo.is_finite() {
        return Ok(());
    }
    for s in sampling {
        if lo <= 2.0 * s.interval_s {
            return Err(ScenarioError::invalid(
                format!("{key}.ranges.period_s.{field}"),
                format!(
                    "periods longer than two sampling intervals (2 × {} = {} s): a faster oscillation aliases at the samples (Nyquist)",
                    s.interval_key,
                    crate::error::short_number((2.0 * s.interval_s).to_string())
                ),
                lo,
            ));
        }
    }
    Ok(())
}

fn search(
    raw: &RawFamily,
    key: &str,
    family: &Family,
    constraints: &Constraints,
    min_period_s: f64,
) -> Result<Search, ScenarioError> {
    let lhs = match raw.search.as_deref() {
        None | Some("grid") => false,
        Some("latin_hypercube") => true,
        Some(other) => {
            return Err(ScenarioError::invalid(
                format!("{key}.search"),
                "grid or latin_hypercube",
                format!("{other:?}"),
            ));
        }
    };
    if lhs && raw.points.is_some() {
        return Err(unused(
            format!("{key}.points"),
            "search = \"latin_hypercube\" (use samples)",
        ));
    }
    if !lhs && (raw.samples.is_some() || raw.seed.is_some()) {
        let k = if raw.samples.is_some() {
            "samples"
        } else {
            "seed"
        };
        return Err(unused(
            format!("{key}.{k}"),
            "search = \"grid\" (use points)",
        ));
    }
    let default_points = raw.points.unwrap_or(DEFAULT_POINTS);
    count(
        &format!("{key}.points"),
        Some(default_points),
        DEFAULT_POINTS,
        1,
        10_000,
    )?;
    let specs = family.parameters();
    let keys: Vec<String> = specs.iter().map(|s| field_unit(s).0).collect();
    for name in raw.ranges.keys() {
        if !keys.contains(name) {
            return Err(ScenarioError::Schema {
                key: format!("{key}.ranges.{name}"),
                message: format!(
                    "not a parameter of kind = {:?} (its parameters: {})",
                    raw.kind,
                    keys.join(", ")
                ),
            });
        }
    }
    // The ranges the limits imply, for every parameter (or end) the file leaves out.
    let limited = || {
        family.limited_ranges(constraints).map_err(|why| {
            ScenarioError::invalid(
                format!("{key}.ranges"),
                "ranges, as the limits of [sweep.constraints] admit no member of the family to derive them from",
                why,
            )
        })
    };
    let mut ranges = Vec::with_capacity(specs.len());
    for (j, spec) in specs.iter().enumerate() {
        let (name, unit, to_si) = field_unit(spec);
        let rkey = format!("{key}.ranges.{name}");
        let given = raw.ranges.get(&name).cloned().unwrap_or_default();
        let r = &given;
        let derive = r.value.is_none() && (r.min.is_none() || r.max.is_none());
        let (lo_si, hi_si) = if derive {
            let b = limited()?[j];
            let d = &spec.domain;
            let lo = b.min.clamp(d.min, d.max);
            // A derived shortest period is one the sampling can follow (Nyquist).
            let lo = if name == "period_s" {
                lo.max(min_period_s)
            } else {
                lo
            };
            (lo, b.max.clamp(d.min, d.max).max(lo))
        } else {
            (0.0, 0.0)
        };
        let fill = |v: Option<f64>, si: f64| v.or(derive.then_some(si / to_si));
        let (min, max, points) = match (r.value, fill(r.min, lo_si), fill(r.max, hi_si)) {
            (Some(v), None, None) => {
                if r.points.is_some() {
                    return Err(unused(format!("{rkey}.points"), "a fixed value"));
                }
                (v, v, 1)
            }
            (Some(_), _, _) => {
                return Err(ScenarioError::Schema {
                    key: format!("{rkey}.value"),
                    message: "give either value or min and max, not both".into(),
                });
            }
            (None, Some(lo), Some(hi)) => {
                if lhs && r.points.is_some() {
                    return Err(unused(
                        format!("{rkey}.points"),
                        "search = \"latin_hypercube\"",
                    ));
                }
                let p = count(
                    &format!("{rkey}.points"),
                    r.points.or(Some(default_points)),
                    DEFAULT_POINTS,
                    1,
                    10_000,
                )?;
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(ScenarioError::invalid(
                        format!("{rkey}.max"),
                        format!(
                            "finite ends with min < max (min = {lo} {unit}; for a fixed value write value = …)"
                        ),
                        hi,
                    ));
                }
                if p < 2 {
                    return Err(ScenarioError::invalid(
                        format!("{rkey}.points"),
                        "at least 2 points for a range (or value = … for a fixed value)",
                        p,
                    ));
                }
                (lo, hi, p)
            }
            (None, lo, _) => {
                let missing = if lo.is_none() { "min" } else { "max" };
                return Err(ScenarioError::Schema {
                    key: format!("{rkey}.{missing}"),
                    message: "missing; a range needs min and max (or value = … for a fixed value)"
                        .into(),
                });
            }
        };
        for (end, v) in [("min", min), ("max", max)] {
            if !spec.domain.contains(v * to_si) {
                let k = if r.value.is_some() { "value" } else { end };
                return Err(ScenarioError::invalid(
                    format!("{rkey}.{k}"),
                    describe(&spec.domain, unit, to_si),
                    v,
                ));
            }
        }
        ranges.push(ParamRange::new(
            &spec.name,
            min * to_si,
            max * to_si,
            if lhs { 0 } else { points },
        ));
    }
    if lhs {
        let samples = count(&format!("{key}.samples"), raw.samples, 100, 1, 10_000_000)?;
        let seed = raw.seed.unwrap_or(1);
        let seed = u64::try_from(seed)
            .map_err(|_| ScenarioError::invalid(format!("{key}.seed"), "a seed ≥ 0", seed))?;
        // A fixed parameter stays fixed: the hypercube's strata of an empty interval are one point.
        Ok(Search::LatinHypercube {
            ranges,
            samples,
            seed,
        })
    } else {
        let total = ranges
            .iter()
            .try_fold(1usize, |acc, r| acc.checked_mul(r.steps))
            .filter(|t| *t <= 10_000_000);
        if total.is_none() {
            return Err(ScenarioError::invalid(
                format!("{key}.points"),
                "at most 10⁷ grid points in all",
                "more",
            ));
        }
        Ok(Search::Grid { ranges })
    }
}

pub(crate) fn resolve(
    raw: &RawFile,
    site: Site,
    model: ModelKind,
    files: &dyn FileSource,
) -> Result<SweepScenario, ScenarioError> {
    let (mut scenario, driving) = resolve_with_driving_noise(raw, site, model, files)?;
    if let Some(noise) = driving {
        // Under noise that drives the states every profile's bound is the Riccati
        // recursion's; what only the Fisher information defines has no meaning there.
        let section = raw.sweep.clone().unwrap_or_default();
        let info_only = |k: ObjectiveKind| {
            matches!(
                k,
                ObjectiveKind::PhiYVarianceReduction
                    | ObjectiveKind::DOptimality
                    | ObjectiveKind::AOptimality
                    | ObjectiveKind::EOptimality
            )
        };
        if let Some(k) = section.objective.filter(|k| info_only(*k)) {
            return Err(ScenarioError::invalid(
                "sweep.objective",
                "a bound or a SOM objective (under noise that drives the states the Fisher information's objectives are not the filter's)",
                format!("{:?}", k.name()),
            ));
        }
        if let Some(k) = section
            .objectives
            .iter()
            .flatten()
            .copied()
            .find(|k| info_only(*k))
        {
            return Err(ScenarioError::invalid(
                "sweep.objectives",
                "bounds and SOM objectives (under noise that drives the states the Fisher information's objectives are not the filter's)",
                format!("{:?}", k.name()),
            ));
        }
        if section.lens.is_some() {
            return Err(unused(
                "sweep.lens".into(),
                "a sweep under noise that drives the states (its Monte Carlo flies white noise)",
            ));
        }
        for f in &mut scenario.families {
            let set = &mut f.definition.settings;
            set.process_noise = Some(noise);
            if section.objectives.is_none() {
                set.compute.retain(|k| !info_only(*k));
            }
        }
    }
    Ok(scenario)
}

/// The sweep of `raw` and, when its `[sweep.filter.noise]` drives the states (bias
/// instability, rate random walk), that gyro noise: a design takes it for its bound, a sweep
/// refuses it ([`resolve`]).
pub(crate) fn resolve_with_driving_noise(
    raw: &RawFile,
    site: Site,
    model: ModelKind,
    files: &dyn FileSource,
) -> Result<(SweepScenario, Option<GyroNoise>), ScenarioError> {
    let section = raw.sweep.clone().unwrap_or_default();
    if raw.profile.is_some() {
        return Err(unused(
            "profile".into(),
            "analysis = \"sweep\" (its profiles come from [[sweep.family]])",
        ));
    }
    if let Some(rate) = raw.earth_rate_rad_s
        && rate != EARTH_RATE
    {
        // The sweep crate's evaluator builds its site from the latitude alone.
        return Err(ScenarioError::invalid(
            "earth_rate_rad_s",
            format!("the standard {EARTH_RATE} rad/s (a sweep cannot change it)"),
            rate,
        ));
    }
    let filter_raw = section.filter.clone().unwrap_or_default();
    let not_here = |name: &str, present: bool| {
        if present {
            Err(unused(
                format!("sweep.filter.{name}"),
                "a sweep (bounds need sampling, noise, truth and priors only)",
            ))
        } else {
            Ok(())
        }
    };
    not_here("duration_s", filter_raw.duration_s.is_some())?;
    not_here("transport_frame", filter_raw.transport_frame.is_some())?;
    not_here("truth_substeps", filter_raw.truth_substeps.is_some())?;
    not_here("prior_mean", filter_raw.prior_mean.is_some())?;
    not_here("process_noise", filter_raw.process_noise.is_some())?;
    not_here("monte_carlo", filter_raw.monte_carlo.is_some())?;
    not_here("scheme", filter_raw.scheme.is_some())?;
    let fs = embedded_filter(raw, &filter_raw, None, site, model, files, "sweep")?;

    let estimated = resolve_states(
        "sweep",
        model.states(),
        section.states.as_ref(),
        section.drop.as_ref(),
    )?;
    if !estimated.contains(alignlab_model::State::PhiY) {
        return Err(ScenarioError::invalid(
            "sweep.states",
            "a state set that includes phi_y (every objective is about φy)",
            "a set without phi_y",
        ));
    }
    let som_first_s = positive("sweep.som_first_s", section.som_first_s.unwrap_or(2.0), "s")?;
    let som_segment_s = positive(
        "sweep.som_segment_s",
        section.som_segment_s.unwrap_or(2.0),
        "s",
    )?;
    // The target (φy unless the file names one): a file that names it is about it, so its
    // bound is then the default objective; without one, φy's bound is (the same number).
    let target = raw
        .target
        .as_deref()
        .map(|t| crate::resolve_target(Some(t), model.states()).map(|t| t.name))
        .transpose()?;
    let objective = section.objective.unwrap_or(if target.is_some() {
        ObjectiveKind::TargetBound
    } else {
        ObjectiveKind::PhiYBound
    });
    let mut compute = section.objectives.clone().unwrap_or_else(|| {
        ObjectiveKind::ALL
            .into_iter()
            .filter(|k| target.is_some() || *k != ObjectiveKind::TargetBound)
            .collect()
    });
    if compute.is_empty() {
        return Err(ScenarioError::invalid(
            "sweep.objectives",
            "a non-empty list of objectives",
            "[]",
        ));
    }
    if !compute.contains(&objective) {
        compute.push(objective);
    }
    compute.sort();
    compute.dedup();
    let settings = EvalSettings {
        model,
        latitude: site.latitude(),
        estimated: estimated.iter().collect(),
        nominal: fs.truth.as_slice().to_vec(),
        prior_sigma: fs.prior_sigma.as_slice().to_vec(),
        noise_sigma: fs.noise_sigma,
        sample_interval_s: fs.sample_interval_s,
        substeps: fs.filter_substeps,
        som_first_s,
        som_segment_s,
        compute,
        target,
        process_noise: None,
    };

    let c = section.constraints.clone().unwrap_or_default();
    let d = Constraints::default();
    let constraints = Constraints {
        max_rate: positive(
            "sweep.constraints.max_rate_deg_s",
            c.max_rate_deg_s.unwrap_or(d.max_rate / DEG_PER_S),
            "°/s",
        )? * DEG_PER_S,
        max_acceleration: positive(
            "sweep.constraints.max_acceleration_deg_s2",
            c.max_acceleration_deg_s2
                .unwrap_or(d.max_acceleration / DEG_PER_S2),
            "°/s²",
        )? * DEG_PER_S2,
        max_time_s: positive(
            "sweep.constraints.max_time_s",
            c.max_time_s.unwrap_or(d.max_time_s),
            "s",
        )?,
    };
    if constraints.max_time_s > alignlab_sweep::family::TIME_DOMAIN {
        return Err(ScenarioError::invalid(
            "sweep.constraints.max_time_s",
            format!("at most {} s", alignlab_sweep::family::TIME_DOMAIN),
            constraints.max_time_s,
        ));
    }
    if fs.sample_interval_s > constraints.max_time_s {
        return Err(ScenarioError::invalid(
            "sweep.filter.sample_interval_s",
            format!(
                "an interval no longer than max_time_s = {} s",
                constraints.max_time_s
            ),
            fs.sample_interval_s,
        ));
    }
    // The same segment rule as every other PWCS analysis, over the longest allowed alignment.
    crate::common::resolve_segments(
        "sweep.som_first_s",
        "sweep.som_segment_s",
        som_first_s,
        som_segment_s,
        constraints.max_time_s,
    )?;
    // Every candidate within the limits must be one the sampling can follow: the rate limit
    // below the Nyquist rate of the filter's samples (and of the SOM's segments when a SOM
    // objective is computed), within the RK4 sub-steps.
    let mut sampling = vec![
        Sampling::new("sweep.filter.sample_interval_s", fs.sample_interval_s)
            .with_substeps("sweep.filter.filter_substeps", fs.filter_substeps),
    ];
    if settings.compute.iter().any(|k| k.is_som()) {
        sampling.push(Sampling::new("sweep.som_segment_s", som_segment_s));
    }
    check_rate_limit(
        "sweep.constraints.max_rate_deg_s",
        constraints.max_rate,
        &sampling,
    )?;
    // The shortest period a sinusoidal family derives from the limits: just over two of the
    // longest sampling intervals.
    let min_period_s = sampling
        .iter()
        .map(|s| 2.0 * s.interval_s * (1.0 + 1e-9))
        .fold(0.0, f64::max);
    let refine_on = section.refine.unwrap_or(true);
    let rd = RefineConfig::default();
    if !refine_on && (section.refine_starts.is_some() || section.refine_iterations.is_some()) {
        let k = if section.refine_starts.is_some() {
            "refine_starts"
        } else {
            "refine_iterations"
        };
        return Err(unused(format!("sweep.{k}"), "refine = false"));
    }
    let refine = RefineConfig {
        starts: if refine_on {
            count(
                "sweep.refine_starts",
                section.refine_starts,
                rd.starts as i64,
                1,
                1000,
            )?
        } else {
            0
        },
        max_iterations: count(
            "sweep.refine_iterations",
            section.refine_iterations,
            rd.max_iterations as i64,
            1,
            100_000,
        )?,
        ..rd
    };
    let curve_stride = count("sweep.curve_stride", section.curve_stride, 5, 1, 1_000_000)?;

    if section.family.is_empty() {
        return Err(ScenarioError::Schema {
            key: "sweep.family".into(),
            message: "missing; give at least one [[sweep.family]] with kind and ranges".into(),
        });
    }
    let mut families: Vec<SweepFamily> = Vec::with_capacity(section.family.len());
    for (i, rf) in section.family.iter().enumerate() {
        let key = format!("sweep.family.{i}");
        let (fam, default_name) = family(rf, &key, &constraints)?;
        check_period_range(rf, &key, &sampling)?;
        let search = search(rf, &key, &fam, &constraints, min_period_s)?;
        let name = rf.name.clone().unwrap_or(default_name);
        if name.trim().is_empty() || families.iter().any(|f| f.name == name) {
            return Err(ScenarioError::invalid(
                format!("{key}.name"),
                "a non-empty name not used by an earlier family (set name = …)",
                format!("{name:?}"),
            ));
        }
        let definition = SweepDefinition {
            family: fam,
            search,
            constraints,
            settings: settings.clone(),
            objective,
            refine,
            curve_stride,
        };
        // The sweep crate's own checks, as a backstop (everything above should catch it).
        definition
            .validate()
            .map_err(|e| ScenarioError::invalid(key.clone(), "a valid sweep", e))?;
        families.push(SweepFamily { name, definition });
    }

    let lens = match &section.lens {
        None => None,
        Some(l) => {
            let dl = LensConfig::default();
            let seed = l.seed.unwrap_or(dl.seed as i64);
            let family = match &l.family {
                None => 0,
                Some(n) => families.iter().position(|f| &f.name == n).ok_or_else(|| {
                    ScenarioError::invalid(
                        "sweep.lens.family",
                        format!(
                            "the name of a [[sweep.family]] ({})",
                            families
                                .iter()
                                .map(|f| f.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                        format!("{n:?}"),
                    )
                })?,
            };
            Some(LensSpec {
                family,
                config: LensConfig {
                    profiles: count(
                        "sweep.lens.profiles",
                        l.profiles,
                        dl.profiles as i64,
                        3,
                        10_000,
                    )?,
                    runs: count("sweep.lens.runs", l.runs, dl.runs as i64, 1, 1_000_000)?,
                    seed: u64::try_from(seed).map_err(|_| {
                        ScenarioError::invalid("sweep.lens.seed", "a seed ≥ 0", seed)
                    })?,
                },
            })
        }
    };
    let driving = fs.noise.drives_states().then_some(fs.noise);
    Ok((
        SweepScenario {
            title: raw
                .title
                .clone()
                .unwrap_or_else(|| "Rotation-profile sweep".into()),
            description: raw.description.clone(),
            latitude_deg: raw.latitude_deg,
            site,
            families,
            lens,
        },
        driving,
    ))
}
