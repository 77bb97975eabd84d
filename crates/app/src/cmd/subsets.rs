//! `alignlab subsets`: which states should the filter carry? SOM rank and σ_min, the bound
//! of the misalignments, the consider bias of the omitted states and their total.

use crate::load::BadInput;
use alignlab_filter::information_analysis;
use alignlab_filter::nuisance::{NuisanceStudy, nuisance_study};
use alignlab_model::units::ARCSEC;
use alignlab_report::{BarChart, Figure};
use alignlab_scenario::SubsetsScenario;
use alignlab_sweep::{Candidate, SubsetRow, SubsetTable, drop_up_to, subset_table_for};
use schemars::JsonSchema;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The JSON document of `alignlab subsets --json` (SI units).
#[derive(Debug, Serialize, JsonSchema)]
pub struct SubsetsOutput {
    /// Always "subsets".
    pub analysis: &'static str,
    /// The alignlab version that wrote the document.
    pub alignlab_version: &'static str,
    /// The error model the analysis ran under (`alignlab models` lists them).
    pub model: alignlab_model::ModelKind,
    /// The quantity the table's target budget is about and the rows are sorted by
    /// (top-level `target`, default the platform azimuth φy).
    pub target: alignlab_model::Target,
    /// The analysis title.
    pub title: String,
    /// The resolved scenario (SI units).
    pub scenario: SubsetsScenario,
    /// The named candidates of the file (the paper's schemes II-V by default), in file order.
    pub named: Vec<String>,
    /// k of "every subset dropping up to k coefficients".
    pub drop_up_to: usize,
    /// Rows shown in the table and the figure.
    pub top: usize,
    /// Alignment end, s.
    pub duration_s: f64,
    /// The table's rows, sorted by the total (RSS) of the target, smallest first; the
    /// misalignment values are maps keyed by state name.
    pub rows: Vec<SubsetRowOutput>,
    /// The SI unit of each quantity and the factor to its field unit.
    pub units: super::Units,
    /// The nuisance study per profile (empty unless the file asks for it).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub nuisance: Vec<NuisanceOutput>,
    /// The table as the sweep crate returns it (the rows above, with arrays).
    #[serde(skip)]
    pub table: SubsetTable,
}

/// The nuisance study of one profile (SI).
#[derive(Debug, Serialize, JsonSchema)]
pub struct NuisanceOutput {
    /// The profile's name.
    pub profile: String,
    /// Its alignment end, s.
    pub duration_s: f64,
    /// Bounds, correlations and calibration.
    #[serde(flatten)]
    pub study: NuisanceStudy,
}

/// A map over the misalignments φx, φy, φz (`null` where a scheme does not estimate one).
fn misalignment_map(v: &[Option<f64>; 3]) -> super::Ordered<Option<f64>> {
    super::Ordered(
        ["phi_x", "phi_y", "phi_z"]
            .iter()
            .zip(v)
            .map(|(k, v)| ((*k).to_owned(), *v))
            .collect(),
    )
}

/// One row of the subset table in the JSON document (SI units).
#[derive(Debug, Serialize, JsonSchema)]
pub struct SubsetRowOutput {
    /// The candidate's name.
    pub name: String,
    /// Its frame.
    pub frame: alignlab_filter::SchemeFrame,
    /// The truth premise it is analysed against.
    pub premise: alignlab_filter::TransportFrame,
    /// Estimated states, Eq. 18 order.
    pub estimated: Vec<alignlab_model::State>,
    /// Omitted states, Eq. 18 order.
    pub omitted: Vec<alignlab_model::State>,
    /// PWCS SOM rank (the paper's test; default tolerance).
    pub som_rank: usize,
    /// PWCS SOM smallest singular value.
    pub som_min_singular_value: f64,
    /// The rank tolerance used.
    pub som_tolerance: f64,
    /// Final-time 1σ bound of φx, φy, φz, rad.
    pub bound: super::Ordered<Option<f64>>,
    /// The consider terms of the omitted states.
    pub consider: Vec<ConsiderOutput>,
    /// Final-time error of φx, φy, φz from the truth departing from the filter model, rad.
    pub model_mismatch: super::Ordered<Option<f64>>,
    /// √(bound² + Σ bias² + mismatch²) of φx, φy, φz, rad.
    pub total_rss: super::Ordered<Option<f64>>,
    /// The target's budget (`null` when the candidate holds a term of the target).
    pub target: Option<TargetBudgetOutput>,
    /// The terms of the target the candidate holds instead of estimating.
    pub target_held: Vec<alignlab_model::State>,
}

/// The table's target for one candidate (SI, the target's unit).
#[derive(Debug, Serialize, JsonSchema)]
pub struct TargetBudgetOutput {
    /// Final-time 1σ bound of the target.
    pub bound: f64,
    /// Its error caused by the model mismatch.
    pub model_mismatch: f64,
    /// √(bound² + Σ bias² + mismatch²).
    pub total_rss: f64,
    /// Whether the target is estimable from the outputs for the candidate's states, model
    /// and profile.
    pub estimable: bool,
    /// Whether the bound is set by the prior (the target is not estimable): then it
    /// measures the prior, not the alignment.
    pub prior_limited: bool,
    /// The relative component of the target (carried back to X(0)) along the null space of
    /// the prior-free information.
    pub null_component: f64,
}

/// The error one omitted state causes.
#[derive(Debug, Serialize, JsonSchema)]
pub struct ConsiderOutput {
    /// The omitted state.
    pub state: alignlab_model::State,
    /// δc = true − assumed (SI).
    pub delta: f64,
    /// Final-time error of φx, φy, φz it causes, rad.
    pub bias: super::Ordered<Option<f64>>,
    /// Final-time error of the target it causes (`null` when the candidate holds a term of
    /// the target).
    pub target: Option<f64>,
}

impl SubsetRowOutput {
    fn new(r: &SubsetRow) -> Self {
        Self {
            name: r.name.clone(),
            frame: r.frame,
            premise: r.premise,
            estimated: r.estimated.clone(),
            omitted: r.omitted.clone(),
            som_rank: r.som_rank,
            som_min_singular_value: r.som_min_singular_value,
            som_tolerance: r.som_tolerance,
            bound: misalignment_map(&r.bound),
            consider: r
                .consider
                .iter()
                .map(|c| ConsiderOutput {
                    state: c.state,
                    delta: c.delta,
                    bias: misalignment_map(&c.bias),
                    target: c.target,
                })
                .collect(),
            model_mismatch: misalignment_map(&r.model_mismatch),
            total_rss: misalignment_map(&r.total_rss),
            target: r.target.as_ref().map(|t| TargetBudgetOutput {
                bound: t.bound,
                model_mismatch: t.model_mismatch,
                total_rss: t.total_rss,
                estimable: t.estimable,
                prior_limited: t.prior_limited,
                null_component: t.null_component,
            }),
            target_held: r.target_held.clone(),
        }
    }
}

impl SubsetsOutput {
    /// The 1-based rank and row of the named candidate `name`.
    #[must_use]
    pub fn find(&self, name: &str) -> Option<(usize, &SubsetRow)> {
        self.table
            .rows
            .iter()
            .enumerate()
            .find(|(_, r)| r.name == name)
            .map(|(i, r)| (i + 1, r))
    }
}

/// Compute the subset table of a resolved subsets analysis.
pub fn run(scenario: &SubsetsScenario) -> anyhow::Result<SubsetsOutput> {
    let mut candidates: Vec<Candidate> = scenario
        .filter
        .schemes
        .iter()
        .map(|s| Candidate {
            scheme: s.scheme.clone(),
            premise: s.transport_frame,
        })
        .collect();
    let named: Vec<String> = candidates.iter().map(|s| s.scheme.name.clone()).collect();
    let generated = drop_up_to(scenario.filter.model.states(), scenario.drop_up_to)
        .map_err(|e| BadInput(format!("subsets.drop_up_to: {e}")))?;
    if let Some(g) = generated.iter().find(|g| named.contains(&g.name)) {
        return Err(BadInput(format!(
            "subsets.filter.scheme: the name {:?} is also a generated subset's; rename the scheme",
            g.name
        ))
        .into());
    }
    candidates.extend(Candidate::each(generated, scenario.filter.transport_frame));
    let table = subset_table_for(
        &scenario.simulation(),
        &candidates,
        scenario.som_first_s,
        scenario.som_segment_s,
        &scenario.filter.target,
    )
    .map_err(|e| BadInput(format!("subsets: {e}")))?;
    let nuisance = match &scenario.nuisance {
        None => Vec::new(),
        Some(n) => n
            .profiles
            .iter()
            .map(|(name, profile)| -> anyhow::Result<NuisanceOutput> {
                let sim = scenario
                    .simulation_on(profile)
                    .map_err(|e| BadInput(format!("subsets.nuisance ({name}): {e}")))?;
                let info = information_analysis(
                    &sim.model,
                    &sim.truth,
                    &sim.sample_times(),
                    sim.noise_sigma(),
                    sim.filter_substeps,
                )
                .map_err(|e| BadInput(format!("subsets.nuisance ({name}): {e}")))?;
                let study = nuisance_study(
                    &info,
                    &sim.prior_sigma,
                    n.target,
                    &n.known,
                    &n.inflate,
                    n.inflate_factor,
                )
                .map_err(|e| BadInput(format!("subsets.nuisance ({name}): {e}")))?;
                Ok(NuisanceOutput {
                    profile: name.clone(),
                    duration_s: info.final_time,
                    study,
                })
            })
            .collect::<anyhow::Result<_>>()?,
    };
    Ok(SubsetsOutput {
        analysis: "subsets",
        alignlab_version: super::VERSION,
        model: scenario.filter.model,
        target: scenario.filter.target.clone(),
        title: scenario.title.clone(),
        named,
        drop_up_to: scenario.drop_up_to,
        top: scenario.top,
        duration_s: table.duration_s,
        rows: table.rows.iter().map(SubsetRowOutput::new).collect(),
        units: super::Units::of(&scenario.filter.model),
        scenario: scenario.clone(),
        nuisance,
        table,
    })
}

/// `x` (rad) in ″, `%g` style to four significant digits, "—" when absent.
pub fn arcsec(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| crate::fmt::g(v / ARCSEC))
}

/// The root-sum-square of the consider biases of misalignment `m` (0 φx, 1 φy, 2 φz) and of
/// the model-mismatch term, rad.
#[must_use]
pub fn consider_rss(r: &SubsetRow, m: usize) -> Option<f64> {
    r.bound[m]?;
    Some(
        (r.consider
            .iter()
            .filter_map(|t| t.bias[m])
            .map(|v| v * v)
            .sum::<f64>()
            + r.model_mismatch[m].map_or(0.0, |v| v * v))
        .sqrt(),
    )
}

/// A sentence for captions when a shown row's target is prior-limited, "" otherwise.
#[must_use]
pub fn prior_limited_note(out: &SubsetsOutput) -> String {
    let limited: Vec<String> = shown_rows(out)
        .iter()
        .filter(|(_, r)| r.target.as_ref().is_some_and(|t| t.prior_limited))
        .map(|(k, _)| format!("#{k}"))
        .collect();
    if limited.is_empty() {
        String::new()
    } else {
        format!(
            " Prior-limited (the target {} is not estimable for the subset under model {}; its bound is the prior's): {}.",
            out.target.symbol(),
            out.model.name(),
            limited.join(", ")
        )
    }
}

/// The root-sum-square of the consider biases of the target and of its model-mismatch term
/// (`None` when the row holds a term of the target).
#[must_use]
pub fn target_consider_rss(r: &SubsetRow) -> Option<f64> {
    let t = r.target.as_ref()?;
    Some(
        (r.consider
            .iter()
            .filter_map(|c| c.target)
            .map(|v| v * v)
            .sum::<f64>()
            + t.model_mismatch * t.model_mismatch)
            .sqrt(),
    )
}

/// The rows shown: the top `top`, then every named candidate below it (by rank).
#[must_use]
pub fn shown_rows(out: &SubsetsOutput) -> Vec<(usize, &SubsetRow)> {
    out.table
        .rows
        .iter()
        .enumerate()
        .filter(|(i, r)| *i < out.top || out.named.contains(&r.name))
        .map(|(i, r)| (i + 1, r))
        .collect()
}

/// A row's name with "scheme" in front of the named candidates.
#[must_use]
pub fn label(out: &SubsetsOutput, r: &SubsetRow) -> String {
    if out.named.contains(&r.name) {
        format!("scheme {}", r.name)
    } else {
        r.name.clone()
    }
}

/// The target in its display unit, "—" when absent.
pub fn target_value(out: &SubsetsOutput, x: Option<f64>) -> String {
    x.map_or("—".into(), |v| {
        crate::fmt::g(out.target.display_unit().from_si(v))
    })
}

/// "prior-limited" for a target budget whose target is not estimable, "held" for a
/// candidate that holds a term of the target, "" otherwise.
#[must_use]
pub fn target_flag(r: &SubsetRow) -> &'static str {
    match &r.target {
        None => "held",
        Some(t) if t.prior_limited => "prior-limited",
        Some(_) => "",
    }
}

/// The table printed on stdout.
pub fn text(out: &SubsetsOutput) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", out.title);
    let _ = writeln!(
        s,
        "model {}, target {}; {} candidates ({} named, every subset dropping up to {} of the {} constant coefficients{}), alignment {} s; sorted by the target's total; top {} and the named schemes shown",
        out.model.name(),
        out.target.label(),
        out.table.rows.len(),
        out.named.len(),
        out.drop_up_to,
        alignlab_sweep::constant_coefficients(out.model.states()).len(),
        if out
            .model
            .states()
            .iter()
            .any(|s| alignlab_model::gauss_markov::BIAS_STATES.contains(s))
        {
            "; the bias-instability states are carried by every subset"
        } else {
            ""
        },
        crate::fmt::g(out.table.duration_s),
        out.top
    );
    let _ = writeln!(
        s,
        "rank and σ_min are the PWCS SOM's (the paper's test, Eqs. 20-21), not the rank of the time-varying system"
    );
    let _ = writeln!(
        s,
        "  {:>4}  {:<28} {:>6} {:>4} {:>10} | {:>9} {:>9} {:>9} | {:>10} | {:>9} {:>9} {:>9} | {:>10} {:>10} τ",
        "#",
        "subset",
        "states",
        "rank",
        "σ_min",
        "bound φx",
        "φy",
        "φz",
        "consider φy",
        "total φx",
        "φy",
        "φz",
        "τ bound",
        "τ total",
    );
    for (k, r) in shown_rows(out) {
        let _ = writeln!(
            s,
            "  {:>4}  {:<28} {:>6} {:>4} {:>10} | {:>9} {:>9} {:>9} | {:>11} | {:>9} {:>9} {:>9} | {:>10} {:>10} {}",
            k,
            label(out, r),
            r.estimated.len(),
            r.som_rank,
            crate::fmt::g(r.som_min_singular_value),
            arcsec(r.bound[0]),
            arcsec(r.bound[1]),
            arcsec(r.bound[2]),
            arcsec(consider_rss(r, 1)),
            arcsec(r.total_rss[0]),
            arcsec(r.total_rss[1]),
            arcsec(r.total_rss[2]),
            target_value(out, r.target.as_ref().map(|t| t.bound)),
            target_value(out, r.target.as_ref().map(|t| t.total_rss)),
            target_flag(r),
        );
    }
    let _ = writeln!(
        s,
        "(″, τ = {} in {}; bound = Cramér-Rao 1σ at the end; consider = RSS of the omitted states' biases at their assumed magnitudes; total = √(bound² + Σ bias²); prior-limited: τ is not estimable from the outputs for the subset under model {}, its bound is the prior's; held: the subset holds a term of τ)",
        out.target.symbol(),
        out.target.display_unit().symbol(),
        out.model.name()
    );
    s
}

pub use super::WrittenFigure;

/// The bar chart of the φy bound and total per subset (top rows and the named schemes) as
/// `<prefix>-phi-y`.
pub fn write_figures(
    out: &SubsetsOutput,
    dir: &Path,
    prefix: &str,
) -> anyhow::Result<Vec<WrittenFigure>> {
    let rows = shown_rows(out);
    let categories: Vec<String> = rows
        .iter()
        .map(|(k, r)| format!("#{k} {}", label(out, r)))
        .collect();
    let unit = out.target.display_unit();
    let v = |f: &dyn Fn(&SubsetRow) -> Option<f64>| -> Vec<f64> {
        rows.iter()
            .map(|(_, r)| f(r).map_or(f64::NAN, |x| unit.from_si(x)))
            .collect()
    };
    let chart = BarChart::new(
        categories,
        "",
        format!("{} ({}, log scale)", out.target.symbol(), unit.symbol()),
    )
    .with_group("bound (1σ)", v(&|r| r.target.as_ref().map(|t| t.bound)))
    .with_group("consider bias (RSS)", v(&|r| target_consider_rss(r)))
    .with_group(
        "total (RSS)",
        v(&|r| r.target.as_ref().map(|t| t.total_rss)),
    )
    .log_y();
    let caption = format!(
        "Model {}. The target {} at the end of the alignment per state subset, sorted by its total: the Cramér-Rao bound of the estimated states, the bias of the omitted states at their assumed magnitudes, and their root-sum-square. The top {} of {} subsets, then the paper's schemes ranked lower (\"scheme …\", with their rank); a subset that holds a term of the target has no bar.{}",
        out.model.name(),
        out.target.label(),
        out.top.min(out.table.rows.len()),
        out.table.rows.len(),
        prior_limited_note(out)
    );
    let fig = Figure::bar(
        format!(
            "{} per state subset: bound, consider bias, total (model {})",
            out.target.symbol(),
            out.model.name()
        ),
        chart,
    )
    .with_size(1400, 720);
    super::render_figures(vec![(format!("{prefix}-phi-y"), caption, fig)], dir)
}

/// The CSV files of `alignlab subsets --csv DIR` (″; see docs/data.md).
pub fn csv_files(out: &SubsetsOutput) -> Vec<crate::csv::Csv> {
    use crate::csv::{Cell, Csv};
    let mut t = Csv::new(
        "subsets.csv",
        &[
            "rank",
            "subset",
            "frame",
            "n_estimated",
            "omitted",
            "som_rank",
            "som_min_singular_value",
            "phi_x_bound_arcsec",
            "phi_y_bound_arcsec",
            "phi_z_bound_arcsec",
            "phi_x_total_arcsec",
            "phi_y_total_arcsec",
            "phi_z_total_arcsec",
            "model",
            "target",
            "target_unit",
            "target_bound",
            "target_total",
            "target_estimable",
            "target_prior_limited",
        ],
    );
    let mut c = Csv::new(
        "subsets_consider.csv",
        &[
            "subset",
            "omitted_state",
            "unit",
            "delta",
            "phi_x_bias_arcsec",
            "phi_y_bias_arcsec",
            "phi_z_bias_arcsec",
            "model",
            "target",
            "target_bias",
        ],
    );
    let model = out.model.name();
    let unit = out.target.display_unit();
    let tv = |v: Option<f64>| Cell::opt(v.map(|v| unit.from_si(v)));
    let arc = |v: Option<f64>| Cell::opt(v.map(|v| v / ARCSEC));
    for (i, r) in out.table.rows.iter().enumerate() {
        let omitted: Vec<&str> = r.omitted.iter().map(|s| s.name()).collect();
        let omitted = omitted.join(" ");
        let frame = match r.frame {
            alignlab_filter::SchemeFrame::Platform => "platform",
            alignlab_filter::SchemeFrame::GyroAxes => "gyro_axes",
        };
        t.row(&[
            Cell::Int(i + 1),
            Cell::Text(&r.name),
            Cell::Text(frame),
            Cell::Int(r.estimated.len()),
            Cell::Text(&omitted),
            Cell::Int(r.som_rank),
            Cell::Num(r.som_min_singular_value),
            arc(r.bound[0]),
            arc(r.bound[1]),
            arc(r.bound[2]),
            arc(r.total_rss[0]),
            arc(r.total_rss[1]),
            arc(r.total_rss[2]),
            Cell::Text(model),
            Cell::Text(&out.target.name),
            Cell::Text(unit.ascii()),
            tv(r.target.as_ref().map(|t| t.bound)),
            tv(r.target.as_ref().map(|t| t.total_rss)),
            Cell::Text(match &r.target {
                None => "",
                Some(t) if t.estimable => "true",
                Some(_) => "false",
            }),
            Cell::Text(match &r.target {
                None => "",
                Some(t) if t.prior_limited => "true",
                Some(_) => "false",
            }),
        ]);
        for term in &r.consider {
            c.row(&[
                Cell::Text(&r.name),
                Cell::Text(term.state.name()),
                Cell::Text(crate::csv::unit_name(term.state)),
                Cell::Num(term.delta * crate::csv::to_field(term.state)),
                arc(term.bias[0]),
                arc(term.bias[1]),
                arc(term.bias[2]),
                Cell::Text(model),
                Cell::Text(&out.target.name),
                tv(term.target),
            ]);
        }
    }
    vec![t, c]
}
