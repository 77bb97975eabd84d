//! The report page of an observability analysis (Tables 1 and 2).

use super::{Assumption, Claim, Contribution, Verdict};
use crate::cmd::observability::{
    CaseResult, TIME_VARYING_STEP_S, comparison_text, direction_text, dropped_states, gap_text,
    shown_directions, sparse_text, tolerance_text,
};
use crate::fmt::sci;
use alignlab_model::{RotationProfile, StateSet};
use alignlab_observability::{ObservabilityProblem, analyze};
use alignlab_report::{Align, Table, format_rel_diff, format_sig};
use alignlab_scenario::ObservabilityScenario;
use std::fmt::Write as _;
use std::path::Path;

/// Agreement the report calls "within a few per cent" (the paper prints 2-3 digits).
const AGREEMENT: f64 = 0.03;
/// Tolerance for matching the paper's reduced lists against our full-state list: our
/// full-state scheme II values agree with Table 1 to 3 % except σ12 (−15.9 %), so 20 %.
const SUBSEQUENCE_MATCH: f64 = 0.20;

pub fn write(
    stem: &str,
    scenario: &ObservabilityScenario,
    report: crate::cmd::observability::ObservabilityReport,
    dir: &Path,
    paper: bool,
) -> anyhow::Result<Contribution> {
    super::write_json(dir, stem, &report)?;
    let page = format!("paper/{stem}.md");
    let mut c = Contribution::new(scenario.title.clone(), page.clone())
        .with_model(super::model_label(&scenario.model, None))
        .with_paper_file(paper);
    let mut md = format!(
        "# {}\n\n{}",
        scenario.title,
        super::model_line(&scenario.model, None)
    );
    let first = &scenario.cases[0];
    let starts = &first.segment_starts_s;
    let settings = format!(
        "Settings: latitude {}°, {} segments of {} s starting at t = {} … {} s, F and H frozen at \
         each segment start and evaluated at {}, rank tolerance τ = {}. The SOM of each case is \
         the {}-row stack of Qᵢ = [H; HF; …; HFⁿ⁻¹] (Eqs. 20-21); its singular values are \
         computed from its R factor (an exact orthogonal reduction) with faer's SVD.",
        scenario.latitude_deg,
        starts.len(),
        scenario
            .segment_s
            .map_or("varying".into(), |v| v.to_string()),
        starts[0],
        starts[starts.len() - 1],
        if scenario
            .linearization_point
            .as_slice()
            .iter()
            .all(|v| *v == 0.0)
        {
            "X = 0"
        } else {
            "the linearisation point in the JSON"
        },
        tolerance_text(scenario.tolerance),
        report.cases[0].analysis.rows,
    );
    let _ = writeln!(md, "{settings}\n");
    c.summary.push(settings.clone());
    let tv_settings = format!(
        "Model: `{}`. Beside the paper's PWCS test, every case is also tested as the \
         time-varying system it is: the output sensitivity S_k = ∂y(t_k)/∂X(0) at every \
         segment start (RK4 steps of at most {TIME_VARYING_STEP_S} s along the nominal \
         trajectory), stacked over the run, its columns scaled to unit norm (so the decision \
         does not depend on the states' units), and its rank decided by the same tolerance \
         policy on the scaled matrix's singular values; the rank is counted three ways (faer's \
         SVD, faer's column-pivoted QR, and nalgebra's eigenvalues of the information \
         Ĝ = ŜᵀŜ, the Fisher information without priors). A frozen segment sees a direction \
         that is invisible only because it turns with the turntable; the time-varying rank \
         does not.",
        scenario.model.name()
    );
    let _ = writeln!(md, "{tv_settings}\n");
    let mut summary_table = Table::new([
        "Case",
        "Model",
        "States",
        "Rank (PWCS)",
        "Rank (time-varying)",
        "Rank (paper)",
        "Worst |Δ| of counted σ",
        "Smallest σ",
    ])
    .with_align(&[
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    for (case, res) in scenario.cases.iter().zip(&report.cases) {
        let a = &res.analysis;
        let _ = writeln!(md, "## {}\n", case.name);
        if let Some(dropped) = dropped_states(case.state_set) {
            let _ = writeln!(md, "States: {} (without {dropped}).\n", a.cols);
        }
        let _ = writeln!(
            md,
            "PWCS (SOM) rank **{}**{}; τ = {}; SOM {} × {}.\n",
            a.rank,
            res.paper_rank
                .map_or_else(String::new, |r| format!(" (paper: {r})")),
            sci(a.tolerance),
            a.rows,
            a.cols
        );
        if let Some(g) = &a.rank_gap {
            let _ = writeln!(
                md,
                "Gap at the rank decision: {}.
",
                gap_text(g)
            );
        }
        if let Some(g) = &a.largest_gap {
            let _ = writeln!(
                md,
                "Largest gap between consecutive singular values: {}.
",
                gap_text(g)
            );
        }
        let (table, worst) = singular_value_table(res);
        md.push_str(&table.to_markdown());
        md.push('\n');
        if let Some((i, rel)) = worst {
            let _ = writeln!(
                md,
                "Worst relative difference among the counted singular values: σ{} {} %.\n",
                i + 1,
                crate::fmt::signed(100.0 * rel, 1)
            );
        }
        let (dirs, weakest) = shown_directions(a);
        if weakest {
            let _ = writeln!(
                md,
                "Full rank. The least observable direction (right singular vector of σ{}):\n",
                a.singular_values.len()
            );
            for d in dirs {
                let _ = writeln!(
                    md,
                    "- σ = {}: {}",
                    sci(d.singular_value),
                    direction_text(d, "·")
                );
            }
            md.push('\n');
        } else {
            let note = null_space_section(&mut md, scenario, case, res)?;
            c.summary.push(format!("{}: {note}", case.name));
        }
        let tv_note = time_varying_section(&mut md, res)?;
        c.summary.push(format!("{}: {tv_note}", case.name));
        if let Some(note) = table2_note(scenario, case, res)? {
            let _ = writeln!(md, "**Difference from the paper.** {note}\n");
            c.summary.push(format!("{}: {note}", case.name));
        }
        summary_table.push_row([
            case.name.clone(),
            res.model.clone(),
            a.cols.to_string(),
            a.rank.to_string(),
            res.time_varying.rank.to_string(),
            res.paper_rank.map_or("—".into(), |r| r.to_string()),
            worst.map_or("—".into(), |(i, r)| {
                format!("σ{}: {} %", i + 1, crate::fmt::signed(100.0 * r, 1))
            }),
            sci(*a.singular_values.last().unwrap_or(&0.0)),
        ])?;
        if let Some(pr) = res.paper_rank {
            c.claims.push(Claim {
                claim: format!("{}: SOM rank {pr} ({})", case.name, res.model),
                verdict: if pr == a.rank {
                    Verdict::Holds
                } else {
                    Verdict::DoesNotHold
                },
                evidence: format!("rank {} with τ = {}", a.rank, sci(a.tolerance)),
                decided_by: page.clone(),
            });
        }
    }
    // A file that is not the paper's has no paper values: no column for them.
    let summary_table = if paper {
        summary_table
    } else {
        summary_table.without_columns(&["Rank (paper)", "Worst |Δ| of counted σ"])
    };
    c.tables.push((scenario.title.clone(), summary_table));
    if !scenario.model.is_printed() {
        md.push_str(&super::mechanisation::relabelling_section(
            stem, scenario, dir, &mut c,
        )?);
    }
    let _ = writeln!(
        md,
        "Source: {}. Machine-readable results: [{stem}.json]({stem}.json).",
        super::source_link(stem)
    );
    c.assumptions.push(Assumption {
        what: format!(
            "{}: latitude, segments, linearisation point, rank tolerance",
            scenario.title
        ),
        value: format!(
            "{}°, {} × {} s from t = {} s, {}, {}",
            scenario.latitude_deg,
            starts.len(),
            scenario
                .segment_s
                .map_or("varying".into(), |v| v.to_string()),
            starts[0],
            if scenario
                .linearization_point
                .as_slice()
                .iter()
                .all(|v| *v == 0.0)
            {
                "X = 0"
            } else {
                "X at the file's linearisation point"
            },
            tolerance_text(scenario.tolerance)
        ),
        source: format!("analyses/{stem}.toml"),
    });
    super::write_page(dir, stem, &md)?;
    Ok(c)
}

/// The time-varying test of one case: its ranks, the comparison with the PWCS test, the
/// directions the PWCS test misses and the time-varying null space. Returns a one-line
/// summary.
fn time_varying_section(md: &mut String, res: &CaseResult) -> anyhow::Result<String> {
    let t = &res.time_varying;
    let cmp = &res.comparison;
    let _ = writeln!(
        md,
        "**Time-varying system** (`{}`): stacked output sensitivity {} × {} ({} samples); rank \
         **{}** by the SVD, {} by the pivoted QR, {} by the information's eigenvalues \
         (τ = {} on the scaled singular values, {} on the eigenvalues){}.\n",
        res.model,
        t.rows,
        t.cols,
        t.samples,
        t.rank,
        t.qr_rank,
        t.information_rank,
        sci(t.tolerance),
        sci(t.information_tolerance),
        t.rank_gap.as_ref().map_or(String::new(), |g| format!(
            "; gap at the rank {}",
            gap_text(g)
        )),
    );
    if !t.ranks_agree() {
        let _ = writeln!(
            md,
            "The three rank methods do not agree: the SVD's count is used; the information's \
             eigenvalues square the singular values and cannot resolve a scaled σ̂ below about \
             {}.\n",
            sci(t.information_tolerance.sqrt())
        );
    }
    let _ = writeln!(md, "{}.\n", comparison_text(cmp));
    let mut summary = comparison_text(cmp);
    if !cmp.missed_by_pwcs.is_empty() {
        let _ = writeln!(
            md,
            "Directions the PWCS test misses: unobservable in the time-varying system, counted \
             as observable by the SOM (each frozen segment sees them, because F is frozen while \
             the direction turns with the turntable). Sparse basis, SI units, at t = 0, \
             reduced modulo the directions both tests share:\n"
        );
        let mut table =
            Table::new(["Direction", "‖S·v‖/(σ̂₁‖v‖)"]).with_align(&[Align::Left, Align::Right]);
        for d in &cmp.missed_by_pwcs {
            table.push_row([sparse_text(d, "·"), sci(d.relative_residual)])?;
        }
        md.push_str(&table.to_markdown());
        md.push('\n');
        let _ = write!(
            summary,
            "; missed by PWCS: {}",
            cmp.missed_by_pwcs
                .iter()
                .map(|d| sparse_text(d, "·"))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    if t.rank < t.cols {
        let _ = writeln!(
            md,
            "Null space of the time-varying system ({} directions; sparse basis, SI, at t = 0):\n",
            t.cols - t.rank
        );
        let mut table =
            Table::new(["Direction", "‖S·v‖/(σ̂₁‖v‖)"]).with_align(&[Align::Left, Align::Right]);
        for d in &t.unobservable_basis {
            table.push_row([sparse_text(d, "·"), sci(d.relative_residual)])?;
        }
        md.push_str(&table.to_markdown());
        md.push('\n');
    }
    Ok(summary)
}

/// Ours beside the paper's, with the worst relative difference among counted values.
fn singular_value_table(res: &CaseResult) -> (Table, Option<(usize, f64)>) {
    let a = &res.analysis;
    let mut t = Table::new(["#", "σ (ours)", "σ (paper)", "Difference", "Counted (ours)"])
        .with_align(&[
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Center,
        ]);
    let mut worst: Option<(usize, f64)> = None;
    for (i, sv) in a.singular_values.iter().enumerate() {
        let paper = res
            .paper_singular_values
            .as_ref()
            .and_then(|p| p.get(i))
            .copied();
        let counted = *sv > a.tolerance;
        let diff = match paper {
            Some(p) if counted => {
                let rel = sv / p - 1.0;
                if worst.is_none_or(|(_, w)| rel.abs() > w.abs()) {
                    worst = Some((i, rel));
                }
                format_rel_diff(*sv, p, 1)
            }
            Some(_) => "round-off".into(),
            None => "—".into(),
        };
        let _ = t.push_row([
            (i + 1).to_string(),
            sci(*sv),
            paper.map_or("—".into(), sci),
            diff,
            if counted {
                "yes".into()
            } else {
                "no".to_owned()
            },
        ]);
    }
    let t = if res.paper_singular_values.is_some() {
        t
    } else {
        t.without_columns(&["σ (paper)", "Difference"])
    };
    (t, worst)
}

/// Where a reduced-state case disagrees with the paper, test one explanation: is the
/// paper's list the full-state list with values deleted, rather than a recomputation?
fn table2_note(
    scenario: &ObservabilityScenario,
    case: &alignlab_scenario::ObservabilityCase,
    res: &CaseResult,
) -> anyhow::Result<Option<String>> {
    let Some(paper) = &res.paper_singular_values else {
        return Ok(None);
    };
    if case.state_set == StateSet::all(case.state_set.model_states()) {
        return Ok(None);
    }
    let ours = &res.analysis.singular_values;
    let off: Vec<usize> = (0..paper.len().min(ours.len()))
        .filter(|&i| (ours[i] / paper[i] - 1.0).abs() > AGREEMENT)
        .collect();
    if off.is_empty() {
        return Ok(None);
    }
    // Our full-state SOM for the same profile and segments.
    let model = scenario.platform(case);
    let full = analyze(
        &model,
        &ObservabilityProblem {
            states: StateSet::all(model.states()),
            segment_starts: case.segment_starts_s.clone(),
            linearization_point: scenario.linearization_point.clone(),
            tolerance: scenario.tolerance,
        },
    )?
    .singular_values;
    // Greedy match of the paper's list as a subsequence of the full list.
    let mut j = 0;
    let mut deleted = Vec::new();
    let mut matched = true;
    for p in paper {
        while j < full.len() && (full[j] / p - 1.0).abs() > SUBSEQUENCE_MATCH {
            deleted.push(j);
            j += 1;
        }
        if j == full.len() {
            matched = false;
            break;
        }
        j += 1;
    }
    deleted.extend(j..full.len());
    let listed: Vec<String> = off
        .iter()
        .map(|&i| {
            format!(
                "σ{} = {} vs the paper's {}",
                i + 1,
                sci(ours[i]),
                sci(paper[i])
            )
        })
        .collect();
    let mut note = format!(
        "Our recomputation of the reduced SOM differs from the paper in {}.",
        listed.join(", ")
    );
    if matched {
        let del: Vec<String> = deleted
            .iter()
            .map(|i| format!("σ{} = {}", i + 1, sci(full[*i])))
            .collect();
        let kept: Vec<f64> = (0..full.len())
            .filter(|i| !deleted.contains(i))
            .map(|i| full[i])
            .collect();
        let same_as_deleting = kept.len() == ours.len()
            && kept
                .iter()
                .zip(ours)
                .all(|(k, o)| (k / o - 1.0).abs() <= AGREEMENT);
        let _ = write!(
            note,
            " The paper's column matches our full-state (15-state) list for the same profile to within {:.0} % with {} deleted.",
            100.0 * SUBSEQUENCE_MATCH,
            del.join(" and ")
        );
        if same_as_deleting {
            let _ = write!(
                note,
                " Here deleting those values and recomputing the reduced SOM agree (to {:.0} %): the removed states carry exactly the deleted singular values, so the remaining difference is the one our full-state list already has against Table 1.",
                100.0 * AGREEMENT
            );
        } else {
            let _ = write!(
                note,
                " Recomputing the SOM without the removed columns does not give that list: removing columns changes the remaining singular values (interlacing only bounds them). The paper appears to have struck values from Table 1 instead of recomputing."
            );
        }
    }
    Ok(Some(note))
}

/// The pairs that the printed model's equations make indistinguishable at a constant rate:
/// (pivot, partner, sign of V in the partner's coefficient). Eq. 12 has k_y·V + kg0y in φ̇y,
/// Eq. 14 Δsx·V + kg0x in ΔIx, Eq. 16 −Δoz·V + kg0z in ΔIz, so with v = 1 on the pivot the
/// data are unchanged by partner = −V (k_y, Δsx) or +V (Δoz).
const CONSTANT_RATE_PAIRS: [(&str, &str, f64); 3] = [
    ("d_sx", "kg0_x", -1.0),
    ("d_oz", "kg0_z", 1.0),
    ("k_y", "kg0_y", -1.0),
];

/// The unobservable subspace of a rank-deficient case: its sparse (row echelon) basis, and
/// at a constant rate the analytic pairs with their coefficients ∓V, each checked against the
/// explicitly built SOM. Returns a one-line summary.
fn null_space_section(
    md: &mut String,
    scenario: &ObservabilityScenario,
    case: &alignlab_scenario::observability::ObservabilityCase,
    res: &CaseResult,
) -> anyhow::Result<String> {
    let a = &res.analysis;
    let _ = writeln!(
        md,
        "Unobservable subspace: {} directions (singular values ≤ τ). Their right singular \
         vectors (in the JSON) are one orthonormal basis of it, but with round-off singular \
         values any rotation of them is as valid, so they mix unrelated states. The basis below \
         is the sparse one: the row echelon form of those vectors (largest-entry pivots), with \
         coefficient 1 on its pivot state and 0 on the other pivots, in SI units (rad, rad/s). \
         ‖SOM·v‖/(σ₁‖v‖) checks each vector against the SOM.\n",
        a.unobservable_directions.len()
    );
    let mut t = Table::new(["Pivot", "Components of v", "‖SOM·v‖/(σ₁‖v‖)"]).with_align(&[
        Align::Left,
        Align::Left,
        Align::Right,
    ]);
    for d in &a.unobservable_basis {
        let comps: Vec<String> = d
            .components
            .iter()
            .map(|c| {
                if c.state == d.pivot {
                    format!("1·{}", c.state)
                } else {
                    format!("{}·{}", signed(c.coefficient), c.state)
                }
            })
            .collect();
        t.push_row([d.pivot.clone(), comps.join(" "), sci(d.relative_residual)])?;
    }
    md.push_str(&t.to_markdown());
    md.push('\n');
    let mut summary = format!(
        "rank {}; sparse basis of the unobservable subspace: {}",
        a.rank,
        a.unobservable_basis
            .iter()
            .map(|d| {
                d.components
                    .iter()
                    .map(|c| c.state.as_str())
                    .collect::<Vec<_>>()
                    .join("/")
            })
            .collect::<Vec<_>>()
            .join(", ")
    );
    let RotationProfile::Constant { rate } = &case.profile.profile else {
        return Ok(summary);
    };
    let v = rate + scenario.site.vertical_earth_rate();
    // The analytic pairs, when the model carries their states.
    let names = &a.states;
    let pos = |n: &str| names.iter().position(|s| s == n);
    let pairs: Vec<(usize, usize, &str, &str, f64)> = CONSTANT_RATE_PAIRS
        .iter()
        .filter_map(|&(p, q, sign)| Some((pos(p)?, pos(q)?, p, q, sign)))
        .collect();
    if pairs.is_empty() {
        return Ok(summary);
    }
    let model = scenario.platform(case);
    let problem = ObservabilityProblem {
        states: case.state_set,
        segment_starts: case.segment_starts_s.clone(),
        linearization_point: scenario.linearization_point.clone(),
        tolerance: scenario.tolerance,
    };
    let som = alignlab_observability::stripped_observability(&model, &problem)?;
    let sigma1 = a.singular_values.first().copied().unwrap_or(0.0);
    let residual = |vec: &[f64]| -> f64 {
        let mut q2 = 0.0;
        for i in 0..som.nrows() {
            let r: f64 = (0..som.ncols()).map(|j| som[(i, j)] * vec[j]).sum();
            q2 += r * r;
        }
        let norm = vec.iter().map(|x| x * x).sum::<f64>().sqrt();
        q2.sqrt() / (sigma1 * norm)
    };
    let _ = writeln!(
        md,
        "Why: at a constant rate V = ω + Ω sin L = {} rad/s is constant, so Δsx·V in ΔIx \
         (Eq. 14), Δoz·V in ΔIz (Eq. 16) and k_y·V in φ̇y (Eq. 12) act exactly like the biases \
         kg0x, kg0z and kg0y: each pair enters the linearised data only through the combination \
         ±V·(Δsx, Δoz or k_y) + its bias. The analytic null vectors are therefore v = 1 on the \
         pivot and ∓V on its bias (−V for Δsx and k_y, +V for Δoz, which enters Eq. 16 as \
         −Δoz·V), one per pair. Against the sparse basis and against the SOM built row by row \
         (not its R factor):\n",
        format_sig(v, 5)
    );
    let mut check = Table::new([
        "Pair",
        "Analytic partner coefficient",
        "Sparse basis",
        "Relative difference (sparse − analytic)",
        "‖SOM·v‖/(σ₁‖v‖), analytic v",
    ])
    .with_align(&[
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    let mut found = Vec::new();
    for &(ip, iq, p, q, sign) in &pairs {
        let want = sign * v;
        let mut vec = vec![0.0; names.len()];
        vec[ip] = 1.0;
        vec[iq] = want;
        let ours = a
            .unobservable_basis
            .iter()
            .find(|d| d.pivot == p)
            .and_then(|d| d.components.iter().find(|c| c.state == q))
            .map(|c| c.coefficient);
        check.push_row([
            format!("({p}, {q})"),
            signed(want),
            ours.map_or("— (not a basis vector)".into(), signed),
            ours.map_or("—".into(), |o| sci((o - want) / want)),
            sci(residual(&vec)),
        ])?;
        if ours.is_some() {
            found.push(format!("({p}, {q}) with {q} = {}·{p}", signed(want)));
        }
    }
    md.push_str(&check.to_markdown());
    md.push('\n');
    let _ = writeln!(
        md,
        "The data see each pair only through V·pivot + bias; along v they are blind. So a \
         constant-rate revolution cannot calibrate k_y, Δsx or Δoz (nor tell kg0y, kg0x, kg0z \
         from them): what a filter knows of each pair comes from the priors (of Δsx, for \
         instance, about σ(kg0x)/V through the bias's prior; the subsets page shows these σ \
         growing with the priors). A time-varying rate (scheme II) makes V vary and separates \
         each pair.\n"
    );
    if !found.is_empty() {
        let _ = write!(summary, "; the analytic pairs {}", found.join(", "));
    }
    Ok(summary)
}

/// Six significant digits with an explicit sign (a true minus).
fn signed(x: f64) -> String {
    let s = alignlab_report::format_pretty(x, 6);
    if x >= 0.0 { format!("+{s}") } else { s }
}
