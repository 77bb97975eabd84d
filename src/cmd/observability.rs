//! `alignlab observability`: Tables 1 and 2.

use crate::cli::AnalysisArgs;
use crate::fmt::{rel_diff, sci};
use alignlab_model::StateSet;
use alignlab_observability::{
    Direction, Gap, ObservabilityAnalysis, ObservabilityProblem, TolerancePolicy, analyze,
};
use alignlab_scenario::{Analysis, ObservabilityScenario};
use anyhow::Context as _;
use serde::Serialize;
use std::fmt::Write as _;

/// The JSON document of `alignlab observability --json`.
#[derive(Debug, Serialize)]
pub struct ObservabilityReport {
    /// Always "observability".
    pub analysis: &'static str,
    /// The resolved scenario (SI units).
    pub scenario: ObservabilityScenario,
    /// One result per case.
    pub cases: Vec<CaseResult>,
}

/// One case's result.
#[derive(Debug, Serialize)]
pub struct CaseResult {
    /// Case name.
    pub name: String,
    /// The analysis.
    #[serde(flatten)]
    pub analysis: ObservabilityAnalysis,
    /// The paper's rank, if the file gives it.
    pub paper_rank: Option<usize>,
    /// The paper's singular values, if the file gives them.
    pub paper_singular_values: Option<Vec<f64>>,
}

/// `alignlab observability FILE [--json] [--set K=V]…`
pub fn main(args: &AnalysisArgs, limits: crate::work::Limits) -> anyhow::Result<()> {
    let analysis = crate::load::analysis(&args.file, &args.set)?;
    crate::work::check(&analysis, None, limits).with_context(|| args.file.display().to_string())?;
    let Analysis::Observability(scenario) = analysis else {
        return Err(super::wrong_kind(
            &args.file,
            "observability",
            analysis.kind(),
        ));
    };
    let result = run(&scenario)?;
    if args.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&result)?)
    } else {
        crate::output::stdout(&text(&result))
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
        let analysis =
            analyze(&model, &problem).map_err(|e| anyhow::anyhow!("case {:?}: {e}", case.name))?;
        cases.push(CaseResult {
            name: case.name.clone(),
            analysis,
            paper_rank: case.paper_rank,
            paper_singular_values: case.paper_singular_values.clone(),
        });
    }
    Ok(ObservabilityReport {
        analysis: "observability",
        scenario: scenario.clone(),
        cases,
    })
}

/// "σi / σi+1 = upper / lower = ratio".
pub fn gap_text(g: &Gap) -> String {
    format!(
        "σ{} / σ{} = {} / {} = {}",
        g.after,
        g.after + 1,
        sci(g.upper),
        sci(g.lower),
        sci(g.ratio)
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
        .map(|c| format!("{:+.3}{mul}{}", c.coefficient, c.state))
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
        TolerancePolicy::Relative { ratio } => format!("σ₁·{}", sci(ratio)),
        TolerancePolicy::Absolute { value } => format!("{} (absolute)", sci(value)),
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
        s.latitude_deg,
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
            starts[0],
            starts[starts.len() - 1],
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
            sci(a.tolerance)
        );
        if let Some(g) = &a.rank_gap {
            let _ = writeln!(out, "  gap at the rank: {}", gap_text(g));
        }
        if let Some(g) = &a.largest_gap {
            let _ = writeln!(out, "  largest gap: {}", gap_text(g));
        }
        let _ = writeln!(out, "   #   σ (ours)     σ (paper)    difference   counted");
        for (i, sv) in a.singular_values.iter().enumerate() {
            let paper = res
                .paper_singular_values
                .as_ref()
                .and_then(|p| p.get(i))
                .copied();
            let (p, d) = match paper {
                // Below τ both values are round-off: a difference means nothing.
                Some(p) if *sv <= a.tolerance => (sci(p), "round-off".to_owned()),
                Some(p) => (sci(p), rel_diff(*sv, p)),
                None => ("—".into(), String::new()),
            };
            let counted = if *sv > a.tolerance { "yes" } else { "no" };
            let _ = writeln!(
                out,
                "  {:>2}   {:<11}  {:<11}  {:<11}  {counted}",
                i + 1,
                sci(*sv),
                p,
                d
            );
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
                sci(d.singular_value),
                direction_text(d, " ")
            );
        }
    }
    out
}
