//! `alignlab observability`: Tables 1 and 2.

use crate::fmt::{g, rel_diff};
use alignlab_model::StateSet;
use alignlab_observability::{
    Direction, Gap, ObservabilityAnalysis, ObservabilityProblem, PwcsComparison, SparseDirection,
    TimeVaryingObservability, TimeVaryingProblem, TolerancePolicy, analyze, analyze_time_varying,
    compare_with_pwcs,
};
use alignlab_scenario::ObservabilityScenario;
use schemars::JsonSchema;
use serde::Serialize;
use std::fmt::Write as _;

/// The JSON document of `alignlab observability --json`.
#[derive(Debug, Serialize, JsonSchema)]
pub struct ObservabilityReport {
    /// Always "observability".
    pub analysis: &'static str,
    /// The alignlab version that wrote the document.
    pub alignlab_version: &'static str,
    /// The error model the analysis ran under (`alignlab models` lists them).
    pub model: alignlab_model::ModelKind,
    /// The quantity the analysis is about: always `null` here (the rank test is about every state, not one target).
    pub target: Option<alignlab_model::Target>,
    /// The resolved scenario (SI units).
    pub scenario: ObservabilityScenario,
    /// One result per case.
    pub cases: Vec<CaseResult>,
    /// The SI unit of each quantity and the factor to its field unit.
    pub units: super::Units,
}

/// One case's result.
#[derive(Debug, Serialize, JsonSchema)]
pub struct CaseResult {
    /// Case name.
    pub name: String,
    /// The model the case is about (its mechanisation).
    pub model: String,
    /// The PWCS analysis (the paper's test, Eqs. 20-21): its `rank` is the SOM's.
    #[serde(flatten)]
    pub analysis: ObservabilityAnalysis,
    /// The time-varying system over the run on the same states: the stacked output
    /// sensitivity sampled at the segment starts.
    pub time_varying: TimeVaryingObservability,
    /// The two tests compared: both ranks, whether they agree, and the directions the PWCS
    /// test misses.
    pub comparison: PwcsComparison,
    /// The paper's rank, if the file gives it.
    pub paper_rank: Option<usize>,
    /// The paper's singular values, if the file gives them.
    pub paper_singular_values: Option<Vec<f64>>,
}

/// Whether the override `KEY=VALUE` changes the computation (not only a name or a title).
fn changes_numbers(spec: &str) -> bool {
    let key = spec.split_once('=').map_or(spec, |(k, _)| k).trim();
    let last = key.rsplit('.').next().unwrap_or(key);
    !matches!(last, "name" | "title" | "description")
        && !key.ends_with("paper_rank")
        && !key.contains("paper_singular_values")
}

/// After `--set` overrides that change a case (its profile, states, segments, or a key of
/// every case such as the latitude), the paper's numbers no longer describe it: drop them, so
/// that neither the table nor the JSON compares against them.
pub fn forget_paper_values(scenario: &mut ObservabilityScenario, set: &[String]) {
    for spec in set.iter().filter(|s| changes_numbers(s)) {
        let key = spec
            .split_once('=')
            .map_or(spec.as_str(), |(k, _)| k)
            .trim();
        let one_case = key
            .strip_prefix("case.")
            .and_then(|rest| rest.split('.').next())
            .and_then(|i| i.parse::<usize>().ok());
        for (i, case) in scenario.cases.iter_mut().enumerate() {
            if one_case.is_none_or(|c| c == i) {
                case.paper_rank = None;
                case.paper_singular_values = None;
            }
        }
    }
}

/// Run every case of a resolved observability analysis.
pub fn run(scenario: &ObservabilityScenario) -> anyhow::Result<ObservabilityReport> {
    let mut cases = Vec::new();
    for case in &scenario.cases {
        let model = scenario.platform(case);
        let problem = ObservabilityProblem {
            states: case.state_set,
            segment_starts: case.segment_starts_s.clone(),
            linearization_point: scenario.linearization_point.clone(),
            tolerance: scenario.tolerance,
        };
        let mut analysis =
            analyze(&model, &problem).map_err(|e| anyhow::anyhow!("case {:?}: {e}", case.name))?;
        // A rank-deficient SOM has σₙ at round-off: σ₁/σₙ is then a number like 1e16 that
        // means "infinite", and is reported as such (`null` in JSON, "∞" in tables).
        if analysis.rank < analysis.cols {
            analysis.condition_number = f64::INFINITY;
        }
        let tv_problem = time_varying_problem(&problem);
        let time_varying = analyze_time_varying(&model, &tv_problem)
            .map_err(|e| anyhow::anyhow!("case {:?}: {e}", case.name))?;
        let comparison = compare_with_pwcs(&analysis, &time_varying)
            .map_err(|e| anyhow::anyhow!("case {:?}: {e}", case.name))?;
        cases.push(CaseResult {
            name: case.name.clone(),
            model: scenario.model.name().to_owned(),
            analysis,
            time_varying,
            comparison,
            paper_rank: case.paper_rank,
            paper_singular_values: case.paper_singular_values.clone(),
        });
    }
    Ok(ObservabilityReport {
        analysis: "observability",
        alignlab_version: super::VERSION,
        model: scenario.model,
        target: None,
        scenario: scenario.clone(),
        cases,
        units: super::Units::of(&scenario.model),
    })
}

/// The longest RK4 step of the time-varying check integration, s (the analysed one takes
/// half of it; module docs of `alignlab_observability::time_varying`).
pub const TIME_VARYING_STEP_S: f64 = 0.1;

/// The time-varying question beside a PWCS one: the same states, linearisation point and
/// tolerance policy, the outputs sampled at the segment starts (sorted), propagated in RK4
/// steps of at most [`TIME_VARYING_STEP_S`].
pub fn time_varying_problem(problem: &ObservabilityProblem) -> TimeVaryingProblem {
    let mut times = problem.segment_starts.clone();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let mut longest = times.first().copied().unwrap_or(0.0);
    for w in times.windows(2) {
        longest = longest.max(w[1] - w[0]);
    }
    // At least one step; the ratio of finite times ≥ 0 is finite.
    let substeps = ((longest / TIME_VARYING_STEP_S).ceil() as usize).max(1);
    TimeVaryingProblem {
        states: problem.states,
        sample_times: times,
        substeps,
        linearization_point: problem.linearization_point.clone(),
        tolerance: problem.tolerance,
    }
}

/// A sparse direction as "1·phi_z +7.3e-05·kg0_y −1·k_x …" (`mul` the multiplication sign).
pub fn sparse_text(d: &SparseDirection, mul: &str) -> String {
    let terms: Vec<String> = d
        .components
        .iter()
        .map(|c| {
            if c.state == d.pivot {
                format!("1{mul}{}", c.state)
            } else {
                let sign = if c.coefficient >= 0.0 { "+" } else { "" };
                format!("{sign}{}{mul}{}", g(c.coefficient), c.state)
            }
        })
        .collect();
    terms.join(" ")
}

/// One line on the two tests: "PWCS rank 9, time-varying rank 7: they differ; the PWCS test
/// misses 2 directions" or "… they agree".
pub fn comparison_text(c: &PwcsComparison) -> String {
    if c.agree {
        format!(
            "PWCS rank {}, time-varying rank {}: the two tests agree (same null space)",
            c.pwcs_rank, c.time_varying_rank
        )
    } else {
        let mut s = format!(
            "PWCS rank {}, time-varying rank {}: the two tests DIFFER",
            c.pwcs_rank, c.time_varying_rank
        );
        if !c.missed_by_pwcs.is_empty() {
            let _ = write!(
                s,
                "; the PWCS test counts {} unobservable direction{} as observable",
                c.missed_by_pwcs.len(),
                if c.missed_by_pwcs.len() == 1 { "" } else { "s" }
            );
        }
        if c.missed_by_time_varying > 0 {
            let _ = write!(
                s,
                "; {} PWCS null direction{} observable in the time-varying system",
                c.missed_by_time_varying,
                if c.missed_by_time_varying == 1 {
                    " is"
                } else {
                    "s are"
                }
            );
        }
        s
    }
}

/// "σi / σi+1 = upper / lower = ratio".
pub fn gap_text(gap: &Gap) -> String {
    format!(
        "σ{} / σ{} = {} / {} = {}",
        gap.after,
        gap.after + 1,
        g(gap.upper),
        g(gap.lower),
        g(gap.ratio)
    )
}

/// The states a subset leaves out, comma-separated, or None for the full set.
pub fn dropped_states(set: StateSet) -> Option<String> {
    (set != StateSet::all(set.model_states())).then(|| {
        let names: Vec<&str> = set.complement().iter().map(|s| s.name()).collect();
        names.join(", ")
    })
}

/// A direction's components of magnitude ≥ 1e-3, as "+0.822·d_sy +0.570·d_oy …" (`mul` is
/// the multiplication sign to use: "·" or " ").
pub fn direction_text(d: &Direction, mul: &str) -> String {
    let terms: Vec<String> = d
        .components
        .iter()
        .filter(|c| c.coefficient.abs() >= 1e-3)
        .map(|c| format!("{}{mul}{}", crate::fmt::signed(c.coefficient, 3), c.state))
        .collect();
    terms.join(" ")
}

/// The directions worth showing: the unobservable ones, or the weakest one at full rank
/// (`true` in the second field).
pub fn shown_directions(a: &ObservabilityAnalysis) -> (Vec<&Direction>, bool) {
    if a.unobservable_directions.is_empty() {
        (vec![&a.weakest_direction], true)
    } else {
        (a.unobservable_directions.iter().collect(), false)
    }
}

/// A readable description of the tolerance policy.
pub fn tolerance_text(p: TolerancePolicy) -> String {
    match p {
        TolerancePolicy::Default => "σ₁·max(m, n)·ε".into(),
        TolerancePolicy::Relative { ratio } => format!("σ₁·{}", g(ratio)),
        TolerancePolicy::Absolute { value } => format!("{} (absolute)", g(value)),
    }
}

/// The table printed on stdout.
pub fn text(r: &ObservabilityReport) -> String {
    let s = &r.scenario;
    let mut out = String::new();
    let _ = writeln!(out, "{}", s.title);
    let _ = writeln!(
        out,
        "latitude {}°, linearised at {}, rank tolerance {}",
        g(s.latitude_deg),
        if s.linearization_point.as_slice().iter().all(|v| *v == 0.0) {
            "X = 0".to_owned()
        } else {
            "the given point".to_owned()
        },
        tolerance_text(s.tolerance)
    );
    for (case, res) in s.cases.iter().zip(&r.cases) {
        let a = &res.analysis;
        let starts = &case.segment_starts_s;
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "{} — {} states, {} segments ({} … {} s), SOM {} × {}",
            case.name,
            a.cols,
            starts.len(),
            g(starts[0]),
            g(starts[starts.len() - 1]),
            a.rows,
            a.cols
        );
        if let Some(dropped) = dropped_states(case.state_set) {
            let _ = writeln!(out, "  without {dropped}");
        }
        let paper_rank = res
            .paper_rank
            .map(|p| format!(" (paper: {p})"))
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "  rank {}{paper_rank}, tolerance τ = {}",
            a.rank,
            g(a.tolerance)
        );
        let _ = writeln!(
            out,
            "  condition number σ₁/σₙ: {}",
            if a.rank < a.cols || !a.condition_number.is_finite() {
                "∞ (rank-deficient)".to_owned()
            } else {
                g(a.condition_number)
            }
        );
        if let Some(g) = &a.rank_gap {
            let _ = writeln!(out, "  gap at the rank: {}", gap_text(g));
        }
        if let Some(g) = &a.largest_gap {
            let _ = writeln!(out, "  largest gap: {}", gap_text(g));
        }
        let has_paper = res.paper_singular_values.is_some();
        if has_paper {
            let _ = writeln!(out, "   #   σ (ours)     σ (paper)    difference   counted");
        } else {
            let _ = writeln!(out, "   #   σ            counted");
        }
        for (i, sv) in a.singular_values.iter().enumerate() {
            let paper = res
                .paper_singular_values
                .as_ref()
                .and_then(|p| p.get(i))
                .copied();
            let (p, d) = match paper {
                // Below τ both values are round-off: a difference means nothing.
                Some(p) if *sv <= a.tolerance => (g(p), "round-off".to_owned()),
                Some(p) => (g(p), rel_diff(*sv, p)),
                None => ("—".into(), String::new()),
            };
            let counted = if *sv > a.tolerance { "yes" } else { "no" };
            if has_paper {
                let _ = writeln!(
                    out,
                    "  {:>2}   {:<11}  {:<11}  {:<11}  {counted}",
                    i + 1,
                    g(*sv),
                    p,
                    d
                );
            } else {
                let _ = writeln!(out, "  {:>2}   {:<11}  {counted}", i + 1, g(*sv));
            }
        }
        let (dirs, weakest) = shown_directions(a);
        if weakest {
            let _ = writeln!(out, "  weakest direction:");
        } else {
            let _ = writeln!(
                out,
                "  unobservable directions (right singular vectors of σ ≤ τ):"
            );
        }
        for d in dirs {
            let _ = writeln!(
                out,
                "    σ = {}: {}",
                g(d.singular_value),
                direction_text(d, " ")
            );
        }
        time_varying_text(&mut out, res);
    }
    out
}

/// The time-varying block of one case in the text output.
fn time_varying_text(out: &mut String, res: &CaseResult) {
    let t = &res.time_varying;
    let c = &res.comparison;
    let _ = writeln!(
        out,
        "  time-varying system ({} model; stacked output sensitivity dy/dX(0) at the {} segment starts, {} × {}, columns equilibrated):",
        res.model, t.samples, t.rows, t.cols
    );
    let _ = writeln!(
        out,
        "    rank {} (SVD), {} (pivoted QR), {} (eigenvalues of the information); τ = {} on σ̂, {} on λ̂",
        t.rank,
        t.qr_rank,
        t.information_rank,
        g(t.tolerance),
        g(t.information_tolerance)
    );
    if !t.ranks_agree() {
        let _ = writeln!(
            out,
            "    the rank methods disagree: the SVD's count is the one used (the information's eigenvalues square the singular values and cannot resolve σ̂ below about {})",
            g(t.information_tolerance.sqrt())
        );
    }
    if let Some(gap) = &t.rank_gap {
        let _ = writeln!(out, "    gap at the rank: {}", gap_text(gap));
    }
    let _ = writeln!(out, "  {}", comparison_text(c));
    if !c.missed_by_pwcs.is_empty() {
        let _ = writeln!(
            out,
            "  directions the PWCS test misses (unobservable in the time-varying system; SI, at t = 0):"
        );
        for d in &c.missed_by_pwcs {
            let _ = writeln!(
                out,
                "    {}   (‖S·v‖/(σ̂₁‖v‖) = {})",
                sparse_text(d, "·"),
                g(d.relative_residual)
            );
        }
    }
    if t.rank < t.cols {
        let _ = writeln!(
            out,
            "  unobservable directions of the time-varying system (sparse basis, SI, at t = 0):"
        );
        for d in &t.unobservable_basis {
            let _ = writeln!(out, "    {}", sparse_text(d, "·"));
        }
    }
}

/// The CSV files of `alignlab observability --csv DIR` (see docs/data.md).
pub fn csv_files(r: &ObservabilityReport) -> Vec<crate::csv::Csv> {
    use crate::csv::{Cell, Csv};
    let mut sv = Csv::new(
        "observability_singular_values.csv",
        &[
            "case",
            "index",
            "singular_value",
            "above_tolerance",
            "paper",
            "model",
        ],
    );
    let mut cases = Csv::new(
        "observability_cases.csv",
        &[
            "case",
            "states",
            "rows",
            "cols",
            "rank",
            "tolerance",
            "condition_number",
            "paper_rank",
            "model",
            "time_varying_rank",
            "tests_agree",
            "missed_by_pwcs",
        ],
    );
    for c in &r.cases {
        let a = &c.analysis;
        for (i, &s) in a.singular_values.iter().enumerate() {
            let paper = c
                .paper_singular_values
                .as_ref()
                .and_then(|p| p.get(i).copied());
            sv.row(&[
                Cell::Text(&c.name),
                Cell::Int(i + 1),
                Cell::Num(s),
                Cell::Bool(s > a.tolerance),
                Cell::opt(paper),
                Cell::Text(&c.model),
            ]);
        }
        let states = a.states.join(" ");
        let missed = c
            .comparison
            .missed_by_pwcs
            .iter()
            .map(|d| {
                d.components
                    .iter()
                    .map(|c| format!("{:+e}*{}", c.coefficient, c.state))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect::<Vec<_>>()
            .join("; ");
        cases.row(&[
            Cell::Text(&c.name),
            Cell::Text(&states),
            Cell::Int(a.rows),
            Cell::Int(a.cols),
            Cell::Int(a.rank),
            Cell::Num(a.tolerance),
            if a.rank < a.cols {
                Cell::Empty
            } else {
                Cell::Num(a.condition_number)
            },
            c.paper_rank.map_or(Cell::Empty, Cell::Int),
            Cell::Text(&c.model),
            Cell::Int(c.time_varying.rank),
            Cell::Bool(c.comparison.agree),
            Cell::Text(&missed),
        ]);
    }
    vec![sv, cases]
}
