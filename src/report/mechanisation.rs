//! The relabelling section of an observability page whose model is a consistent
//! mechanisation: the same physical truth described in the platform frame and in the frame of
//! the gyro input axes, simulated with every model, and the predicted currents compared; and
//! the SOM rank of each case under every model.

use super::Contribution;
use crate::fmt::sci;
use alignlab_model::mechanisation::{RelabellingCheck, relabelling_check};
use alignlab_model::units::{ARCSEC, DEG_PER_H};
use alignlab_model::{ModelKind, State};
use alignlab_observability::{ObservabilityProblem, analyze};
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
    ranks: Vec<(&'static str, usize)>,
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
    let mut index_table = Table::new([
        "Case",
        "Model",
        "max |ΔIx′ − ΔIx| (°/h)",
        "max |ΔIz′ − ΔIz| (°/h)",
        "SOM rank",
    ])
    .with_align(&[
        Align::Left,
        Align::Left,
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
            "SOM rank",
        ])
        .with_align(&[
            Align::Left,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
            Align::Right,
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
            let rank = analyze(&platform, &problem)?.rank;
            let d = &check.max_current_difference;
            let s = &check.max_current;
            let cells = [
                kind.name().to_owned(),
                sci(d[0] / DEG_PER_H),
                sci(d[1] / DEG_PER_H),
                format!("{}, {}", sci(s[0] / DEG_PER_H), sci(s[1] / DEG_PER_H)),
                sci(check.max_misalignment_drift / ARCSEC),
                rank.to_string(),
            ];
            t.push_row(cells.clone())?;
            index_table.push_row([
                case.name.clone(),
                cells[0].clone(),
                cells[1].clone(),
                cells[2].clone(),
                cells[5].clone(),
            ])?;
            ranks.push((kind.name(), rank));
            checks.push(check);
        }
        let _ = writeln!(
            md,
            "### {} ({} s)\n\n{}",
            case.name,
            duration,
            t.to_markdown()
        );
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
         exact symmetry of their equations), and the relabelling directions are exactly their \
         unobservable ones: three of the SOM's null directions are θx, θy, θz, so scheme II \
         has rank 12 and only relabelling-invariant combinations such as the X-gyro azimuth \
         φy + Δox are estimable. Results: [{stem}-relabelling.json]({stem}-relabelling.json).\n"
    );
    super::write_json(dir, &format!("{stem}-relabelling"), &all)?;
    c.summary.push(
        "The relabelling test: the same physical truth described in the platform frame and in \
         the gyro-axes frame predicts different currents under the printed equations and the \
         same currents under the consistent mechanisations (levelled, caged)."
            .to_owned(),
    );
    c.tables
        .push(("The relabelling test".to_owned(), index_table));
    Ok(md)
}
