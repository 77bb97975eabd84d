//! The relabelling section of an observability page whose model is a consistent
//! mechanisation: the same physical truth described in the platform frame and in the frame of
//! the gyro input axes, simulated with every model, and the predicted currents compared; and
//! the SOM rank of each case under every model.

use super::Contribution;
use crate::cmd::observability::sparse_text;
use crate::cmd::observability::time_varying_problem;
use crate::fmt::sci;
use alignlab_model::mechanisation::{RelabellingCheck, relabelling_check};
use alignlab_model::units::{ARCSEC, DEG_PER_H};
use alignlab_model::{ModelKind, State};
use alignlab_observability::{
    ObservabilityProblem, analyze, analyze_time_varying, compare_with_pwcs,
};
use alignlab_report::{Align, Table, format_sig};
use alignlab_scenario::ObservabilityScenario;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The models compared: the printed one and the consistent mechanisations.
const MODELS: [ModelKind; 3] = [ModelKind::Printed, ModelKind::Levelled, ModelKind::Caged];

/// RK4 step of the relabelling simulations, s (ω·Δt ≤ 3e-3 rad: far below the differences
/// shown).
const STEP_S: f64 = 0.1;

#[derive(Serialize)]
struct CaseChecks {
    case: String,
    duration_s: f64,
    checks: Vec<RelabellingCheck>,
    /// (model, PWCS SOM rank, time-varying rank, φy + Δox at t = 0 estimable).
    ranks: Vec<(&'static str, usize, usize, bool)>,
}

/// Markdown of the section, and `<stem>-relabelling.json` beside the page.
pub fn relabelling_section(
    stem: &str,
    scenario: &ObservabilityScenario,
    dir: &Path,
    c: &mut Contribution,
) -> anyhow::Result<String> {
    let truth = &scenario.linearization_point;
    let g = |s: State| truth.get(s).unwrap_or(0.0);
    // Scheme III's frame: X' on the X-gyro input axis, Z' in the X-Z gyro plane.
    let theta = [g(State::DOz), g(State::DOx), g(State::DSx)];
    let mut md = String::from("## The relabelling test\n\n");
    let _ = writeln!(
        md,
        "One physical platform, two descriptions: in the platform frame p (the truth X₀ = the \
         linearisation point of this file) and in the frame p′ of the gyro input axes, turned \
         from p by θ = (Δoz, Δox, Δsx) = ({}, {}, {})″, with the states mapped by the \
         relabelling (M9 of the model crate's `mechanisation` module: φ′ = φ + θ and the six \
         installation angles). Both descriptions are simulated with each model (RK4, {STEP_S} s) \
         and their predicted gyro currents compared at every step. A model of a rigid platform \
         must predict the same currents for both; the printed equations do not, because \
         Eqs. 9-12 change form in p′ (first-order difference (Δsx V + Δox sW, 2Δsx cW, \
         Δox cW − Δoz V)).\n",
        format_sig(theta[0] / ARCSEC, 4),
        format_sig(theta[1] / ARCSEC, 4),
        format_sig(theta[2] / ARCSEC, 4),
    );
    let mut all = Vec::new();
    let mut t_coning = Vec::new();
    let mut missed: Vec<[String; 4]> = Vec::new();
    let mut index_table = Table::new([
        "Case",
        "Model",
        "max |ΔIx′ − ΔIx| (°/h)",
        "max |ΔIz′ − ΔIz| (°/h)",
        "SOM rank (PWCS)",
        "Rank (time-varying)",
    ])
    .with_align(&[
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    for case in &scenario.cases {
        let duration = case.profile.end_s;
        let mut t = Table::new([
            "Model",
            "max |ΔIx′ − ΔIx| (°/h)",
            "max |ΔIz′ − ΔIz| (°/h)",
            "peak |ΔIx|, |ΔIz| (°/h)",
            "max |φ′ − θ − φ| (″)",
            "SOM rank (PWCS)",
            "Rank (time-varying)",
            "φy + Δox(0) estimable",
        ])
        .with_align(&[
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Left,
        ]);
        let mut checks = Vec::new();
        let mut ranks = Vec::new();
        for kind in MODELS {
            let platform = scenario.platform(case).with_kind(kind);
            let x0 = truth.as_slice();
            let check = relabelling_check(&platform, x0, theta, duration, STEP_S)?;
            let problem = ObservabilityProblem {
                tolerance: scenario.tolerance,
                ..ObservabilityProblem::new(&platform, case.segment_starts_s.clone())
            };
            let pwcs = analyze(&platform, &problem)?;
            let rank = pwcs.rank;
            let tv = analyze_time_varying(&platform, &time_varying_problem(&problem))?;
            let cmp = compare_with_pwcs(&pwcs, &tv)?;
            for d in &cmp.missed_by_pwcs {
                missed.push([
                    case.name.clone(),
                    kind.name().to_owned(),
                    sparse_text(d, "·"),
                    sci(d.relative_residual),
                ]);
            }
            let mut gyro_azimuth = vec![0.0; tv.cols];
            for s in [State::PhiY, State::DOx] {
                if let Some(i) = tv.states.iter().position(|n| n == s.name()) {
                    gyro_azimuth[i] = 1.0;
                }
            }
            let estimable = tv.estimability(&gyro_azimuth).estimable;
            let d = &check.max_current_difference;
            let s = &check.max_current;
            let cells = [
                kind.name().to_owned(),
                sci(d[0] / DEG_PER_H),
                sci(d[1] / DEG_PER_H),
                format!("{}, {}", sci(s[0] / DEG_PER_H), sci(s[1] / DEG_PER_H)),
                sci(check.max_misalignment_drift / ARCSEC),
                rank.to_string(),
                tv.rank.to_string(),
                if estimable { "yes" } else { "no" }.to_owned(),
            ];
            t.push_row(cells.clone())?;
            index_table.push_row([
                case.name.clone(),
                cells[0].clone(),
                cells[1].clone(),
                cells[2].clone(),
                cells[5].clone(),
                cells[6].clone(),
            ])?;
            ranks.push((kind.name(), rank, tv.rank, estimable));
            checks.push(check);
        }
        let _ = writeln!(
            md,
            "### {} ({} s)\n\n{}",
            case.name,
            duration,
            t.to_markdown()
        );
        let coning = coning_check(scenario, case, theta, &mut t_coning)?;
        let _ = writeln!(md, "{coning}");
        all.push(CaseChecks {
            case: case.name.clone(),
            duration_s: duration,
            checks,
            ranks,
        });
    }
    let noise = 0.01;
    let _ = writeln!(
        md,
        "For scale: the paper's measurement noise is {noise} °/h (1σ). The consistent models' \
         differences are round-off (they are linear in the states and the relabelling is an \
         exact symmetry of their equations), and the relabelling directions are unobservable \
         for both: three of the null directions of the SOM and of the time-varying system are \
         θx, θy, θz, and only relabelling-invariant combinations such as the X-gyro azimuth \
         φy + Δox can be estimable. {} The last column says whether φy + Δox at t = 0 is \
         orthogonal to the time-varying null space. Results: \
         [{stem}-relabelling.json]({stem}-relabelling.json).\n",
        rank_comparison_text(&all)
    );
    if !missed.is_empty() {
        let _ = writeln!(
            md,
            "The directions the PWCS test misses (unobservable in the time-varying system, \
             seen by every frozen segment; sparse basis in SI units at t = 0, reduced modulo \
             the null directions both tests share):\n"
        );
        let mut t = Table::new(["Case", "Model", "Direction", "‖S·v‖/(σ̂₁‖v‖)"]).with_align(&[
            Align::Left,
            Align::Left,
            Align::Left,
            Align::Right,
        ]);
        for row in missed {
            t.push_row(row)?;
        }
        md.push_str(&t.to_markdown());
        md.push('\n');
    }
    #[derive(Serialize)]
    struct Relabelling<'a> {
        cases: &'a [CaseChecks],
        /// Per case, the caged currents at the file's truth and with Δoy reflected.
        coning: &'a [ConingCheck],
    }
    super::write_json(
        dir,
        &format!("{stem}-relabelling"),
        &Relabelling {
            cases: &all,
            coning: &t_coning,
        },
    )?;
    c.summary.push(format!(
        "The relabelling test: the same physical truth described in the platform frame and in \
         the gyro-axes frame predicts different currents under the printed equations and the \
         same currents under the consistent mechanisations (levelled, caged). {}",
        rank_comparison_text(&all)
    ));
    c.tables
        .push(("The relabelling test".to_owned(), index_table));
    Ok(md)
}

/// The caged currents of one case at the file's truth and at the same truth with Δoy
/// reflected (−Δoy), SI.
#[derive(Serialize)]
struct ConingCheck {
    case: String,
    /// Δsx, Δoy of the file's truth, rad.
    d_sx: f64,
    d_oy: f64,
    /// Peak |ΔIx|, |ΔIz| under caged at the file's truth, rad/s.
    peak: Vec<f64>,
    /// The same with Δoy → −Δoy.
    peak_reflected: Vec<f64>,
}

/// Under `caged`, (C3) carries Δsx·V − ω·Δoy = Δsx·Ω sin L + ω(Δsx − Δoy): the size of the
/// X current depends on whether the truth has Δsx = Δoy. The caged currents at the file's
/// truth and with Δoy reflected, as a paragraph.
fn coning_check(
    scenario: &ObservabilityScenario,
    case: &alignlab_scenario::observability::ObservabilityCase,
    theta: [f64; 3],
    out: &mut Vec<ConingCheck>,
) -> anyhow::Result<String> {
    let truth = &scenario.linearization_point;
    let platform = scenario.platform(case).with_kind(ModelKind::Caged);
    let duration = case.profile.end_s;
    let at = relabelling_check(&platform, truth.as_slice(), theta, duration, STEP_S)?;
    let mut reflected = truth.clone();
    let d_oy = truth.get(State::DOy).unwrap_or(0.0);
    let d_sx = truth.get(State::DSx).unwrap_or(0.0);
    reflected.set(State::DOy, -d_oy)?;
    let other = relabelling_check(&platform, reflected.as_slice(), theta, duration, STEP_S)?;
    let text = format!(
        "Under caged the X current carries Δsx·V − ω·Δoy = Δsx·Ω sin L + ω(Δsx − Δoy) (C3): \
         this file's truth has Δsx = {}″, Δoy = {}″, {}, and peak |ΔIx| = {} °/h (|ΔIz| {} \
         °/h). With Δoy reflected to {}″ (so that Δsx − Δoy = {}″) the same case gives peak \
         |ΔIx| = {} °/h (|ΔIz| {} °/h){}.\n",
        format_sig(d_sx / ARCSEC, 4),
        format_sig(d_oy / ARCSEC, 4),
        if (d_sx - d_oy).abs() <= 1e-12 {
            "equal, so the turntable-rate part cancels"
        } else {
            "different"
        },
        sci(at.max_current[0] / DEG_PER_H),
        sci(at.max_current[1] / DEG_PER_H),
        format_sig(-d_oy / ARCSEC, 4),
        format_sig((d_sx + d_oy) / ARCSEC, 4),
        sci(other.max_current[0] / DEG_PER_H),
        sci(other.max_current[1] / DEG_PER_H),
        if (d_sx - d_oy).abs() <= 1e-12 {
            ": the small caged X current in the table is a property of this truth, not of \
             the caged mechanisation"
        } else {
            ""
        },
    );
    out.push(ConingCheck {
        case: case.name.clone(),
        d_sx,
        d_oy,
        peak: at.max_current,
        peak_reflected: other.max_current,
    });
    Ok(text)
}

/// Per model, whether the PWCS and the time-varying ranks agree over the cases, from the
/// computed ranks.
fn rank_comparison_text(all: &[CaseChecks]) -> String {
    let mut parts = Vec::new();
    for kind in MODELS {
        let name = kind.name();
        let pairs: Vec<(usize, usize)> = all
            .iter()
            .flat_map(|c| c.ranks.iter())
            .filter(|r| r.0 == name)
            .map(|r| (r.1, r.2))
            .collect();
        if pairs.iter().all(|(p, t)| p == t) {
            parts.push(format!("Under `{name}` the two tests agree on every case."));
        } else {
            let list: Vec<String> = all
                .iter()
                .filter_map(|c| {
                    let r = c.ranks.iter().find(|r| r.0 == name)?;
                    Some(format!("{}: time-varying {}, PWCS {}", c.case, r.2, r.1))
                })
                .collect();
            parts.push(format!(
                "Under `{name}` the two tests differ ({}): the directions the PWCS test \
                 misses are named below.",
                list.join(", ")
            ));
        }
    }
    parts.join(" ")
}
