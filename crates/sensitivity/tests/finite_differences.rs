//! Σ against central finite differences of the simulated nonlinear output h(x(t), a, t).

mod common;

use alignlab_model::{AlignmentModel, PlatformModel, State, StateKind, rk4_step, with_model};
use alignlab_sensitivity::{OutputWindow, SensitivityConfig, SensitivityProblem, WindowEnd};
use proptest::prelude::*;

/// The nonlinear simulation with the model crate's own f64 RK4 step and h, on the same
/// step times as the sensitivity integration (lead-in of ⌈start/h⌉ equal steps, then
/// `substeps` per interval), returning h at every output time.
fn simulate(
    model: &PlatformModel,
    x0: &[f64],
    start: f64,
    interval: f64,
    samples: usize,
    substeps: usize,
) -> Vec<Vec<f64>> {
    with_model!(model, |m| simulate_of(
        &m, x0, start, interval, samples, substeps
    ))
}

fn simulate_of<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    x0: &[f64],
    start: f64,
    interval: f64,
    samples: usize,
    substeps: usize,
) -> Vec<Vec<f64>>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let mut x: [f64; NX] = std::array::from_fn(|i| x0[i]);
    let y = |x: &[f64; NX], t: f64| model.outputs(x, &model.kinematics(t)).to_vec();
    let h = interval / substeps as f64;
    if start > 0.0 {
        let lead = (start / h).ceil().max(1.0) as usize;
        for m in 0..lead {
            let t0 = start * m as f64 / lead as f64;
            let t1 = start * (m + 1) as f64 / lead as f64;
            rk4_step(model, &mut x, t0, t1 - t0);
        }
    }
    let mut out = vec![y(&x, start)];
    for k in 1..samples {
        let t_prev = start + (k - 1) as f64 * interval;
        for m in 0..substeps {
            rk4_step(model, &mut x, t_prev + m as f64 * h, h);
        }
        out.push(y(&x, start + k as f64 * interval));
    }
    out
}

/// Finite-difference step per state. Only Δsy and Δoy enter the dynamics multiplied by a
/// state (Eq. 12: Δsy φy cW, Δoy φy sW), so x(t) and h are affine in every other parameter
/// and their central differences are exact up to round-off; the steps are chosen large
/// for round-off (ε·max|h|/δ ≤ 2e-16·1e-3/1e-8 = 2e-11 rad/s for biases, 2e-14 for the
/// others, against columns ≥ 1e-5 typically). For Δsy and Δoy the relative non-linearity
/// per radian is about W·t ≤ 7.3e-5·360 ≈ 0.03, so the central-difference truncation
/// δ²·(W t)²/6 ≈ 1e-10 relative at δ = 1e-3 rad.
fn fd_step(s: State) -> f64 {
    match s.kind() {
        StateKind::Misalignment | StateKind::ScaleFactor => 1e-5,
        StateKind::Bias => 1e-8,
        StateKind::InstallationAngle => 1e-3,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Every column of Σ, at every output time, on random models (printed and
    /// Gauss-Markov), profiles, latitudes and nominal points: relative error ≤ 1e-6 where the entry is not tiny
    /// (≥ 1e-3 of its column's largest entry), otherwise ≤ 1e-9 of the column's largest
    /// entry, plus the finite differences' own round-off 16·ε·max|h|/δ.
    #[test]
    fn output_sensitivity_matches_central_differences(
        (model, x0) in common::any_model()
            .prop_flat_map(|m| { let n = common::nominal_for(&m); (Just(m), n) }),
        start in prop_oneof![Just(0.0), 0.0..60.0f64],
        interval in 0.5..3.0f64,
        samples in 20usize..120,
        substeps in 1usize..4,
    ) {
        let config = SensitivityConfig {
            nominal: x0.clone(),
            sample_interval_s: interval,
            window: OutputWindow {
                start_s: start,
                end: WindowEnd::AtTime(start + (samples - 1) as f64 * interval),
            },
            substeps,
            ..SensitivityConfig::new(model.states())
        };
        let problem = SensitivityProblem::new(model.clone(), &config).unwrap();
        let series = problem.evaluate().unwrap();
        let n = series.len();
        prop_assert_eq!(n, samples);
        let nominal = simulate(&model, &x0, start, interval, n, substeps);
        let y_max = nominal.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        for (k, y) in series.outputs().enumerate() {
            for i in 0..y.len() {
                prop_assert!((y[i] - nominal[k][i]).abs() <= 1e-13 * y_max.max(1e-12));
            }
        }
        for (j, &s) in model.states().iter().enumerate() {
            let d = fd_step(s);
            let run = |delta: f64| {
                let mut x = x0.clone();
                x[j] += delta;
                simulate(&model, &x, start, interval, n, substeps)
            };
            let (plus, minus) = (run(d), run(-d));
            let col_max = series
                .sigmas()
                .map(|m| m.column(j).amax())
                .fold(0.0f64, f64::max);
            let round_off = 16.0 * f64::EPSILON * y_max / d;
            for k in 0..n {
                for (i, output) in model.outputs().iter().enumerate() {
                    let fd = (plus[k][i] - minus[k][i]) / (2.0 * d);
                    let ad = series.sigma(k)[(i, j)];
                    let tol = 1e-6 * ad.abs().max(1e-3 * col_max) + round_off;
                    prop_assert!(
                        (fd - ad).abs() <= tol,
                        "∂{}/∂{} at t = {} s: integrated {ad:e}, finite difference {fd:e} \
                         (tolerance {tol:e}, column max {col_max:e})",
                        output, s.name(), series.times_s()[k]
                    );
                }
            }
        }
    }
}
