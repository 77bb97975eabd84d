//! Under the consistent mechanisations the relabelling directions (M9) are unobservable, so
//! scheme II's SOM has rank 12 and the accelerometer-frame azimuth φy is not estimable. The
//! SOM's rank is the PWCS test's, not the system's: under `levelled` the time-varying system
//! has the same rank 12 and the azimuth of the X-gyro input axis, φy + Δox, is estimable;
//! under `caged` it has rank 10 (two more directions that turn with the turntable, which
//! every frozen segment sees) and not even φy + Δox is estimable.

use alignlab_model::units::DEG;
use alignlab_model::{ModelKind, PlatformModel, RotationProfile, Site, State};
use alignlab_model::{StateSet, StateValues};
use alignlab_observability::{
    ObservabilityProblem, TimeVaryingProblem, TolerancePolicy, analyze, analyze_time_varying,
    segment_starts, stripped_observability,
};

fn platform(kind: ModelKind, profile: RotationProfile) -> PlatformModel {
    PlatformModel::new(Site::new(45.0 * DEG).unwrap(), profile).with_kind(kind)
}

/// The relabelling direction of θ along `axis` (M9), in the order of Eq. 18, unit length.
fn relabelling_direction(states: &[State], axis: usize) -> Vec<f64> {
    let mut theta = [0.0; 3];
    theta[axis] = 1.0;
    let zero = vec![0.0; states.len()];
    let v = alignlab_model::mechanisation::relabel(states, &zero, theta).unwrap();
    let n = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    v.iter().map(|a| a / n).collect()
}

/// |Q v| / (σ_max |v|): how much of v the SOM sees.
fn seen(q: &faer::Mat<f64>, v: &[f64], sigma_max: f64) -> f64 {
    let mut s = 0.0;
    for i in 0..q.nrows() {
        let r: f64 = (0..q.ncols()).map(|j| q[(i, j)] * v[j]).sum();
        s += r * r;
    }
    s.sqrt() / sigma_max / v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

#[test]
fn consistent_models_have_pwcs_rank_12_and_the_time_varying_rank_decides_the_gyro_azimuth() {
    for (kind, tv_rank, gyro_estimable) in [
        (ModelKind::Levelled, 12, true),
        (ModelKind::Caged, 10, false),
    ] {
        for (scheme, profile) in [
            ("I", RotationProfile::scheme_i()),
            ("II", RotationProfile::scheme_ii()),
        ] {
            let m = platform(kind, profile);
            let problem = ObservabilityProblem::new(&m, segment_starts(2.0, 2.0, 360.0).unwrap());
            let a = analyze(&m, &problem).unwrap();
            let q = stripped_observability(&m, &problem).unwrap();

            let smax = a.singular_values[0];
            let states = m.states();
            // The three relabelling directions are in the null space (to round-off) ...
            for axis in 0..3 {
                let n = relabelling_direction(states, axis);
                assert!(
                    seen(&q, &n, smax) < 1e-14,
                    "{} {scheme}: θ{axis} seen",
                    kind.name()
                );
            }
            let e = |s: State| {
                let mut v = vec![0.0; states.len()];
                v[alignlab_model::state::position(states, s).unwrap()] = 1.0;
                v
            };
            if scheme == "II" {
                // ... and they are all of the SOM's null space: PWCS rank 12, with a gap of
                // many decades.
                assert_eq!(a.rank, 12, "{}: {:?}", kind.name(), a.singular_values);
                let gap = a.rank_gap.unwrap();
                assert!(gap.ratio > 1e8, "{}: {gap:?}", kind.name());
                // φy alone has a component 1/√3 along the θy direction: not estimable.
                let phi_y = e(State::PhiY);
                let ny = relabelling_direction(states, 1);
                let along: f64 = phi_y.iter().zip(&ny).map(|(a, b)| a * b).sum();
                assert!((along.abs() - 1.0 / 3f64.sqrt()).abs() < 1e-12);
                // φy + Δox is orthogonal to every relabelling direction, so with rank 12 it
                // is in the row space: estimable.
                let gyro_azimuth: Vec<f64> = phi_y
                    .iter()
                    .zip(e(State::DOx))
                    .map(|(a, b)| a + b)
                    .collect();
                for axis in 0..3 {
                    let n = relabelling_direction(states, axis);
                    let d: f64 = gyro_azimuth.iter().zip(&n).map(|(a, b)| a * b).sum();
                    assert!(d.abs() < 1e-15);
                }
                // The time-varying system: rank 12 under levelled, 10 under caged; φy is
                // never estimable, φy + Δox only under levelled.
                let tv = analyze_time_varying(
                    &m,
                    &TimeVaryingProblem {
                        states: StateSet::all(states),
                        sample_times: problem.segment_starts.clone(),
                        substeps: 20,
                        linearization_point: StateValues::zeros(states),
                        tolerance: TolerancePolicy::Default,
                    },
                )
                .unwrap();
                assert_eq!(
                    tv.rank,
                    tv_rank,
                    "{}: {:?}",
                    kind.name(),
                    tv.singular_values
                );
                assert!(!tv.estimability(&phi_y).estimable, "{}", kind.name());
                let e = tv.estimability(&gyro_azimuth);
                assert_eq!(e.estimable, gyro_estimable, "{}: {e:?}", kind.name());
            }
        }
    }
}

/// The printed model, for contrast: scheme II is of full rank 15 (Table 1), so the
/// relabelling directions are seen — the printed equations distinguish descriptions of one
/// platform.
#[test]
fn printed_model_sees_the_relabelling_directions() {
    let m = platform(ModelKind::Printed, RotationProfile::scheme_ii());
    let problem = ObservabilityProblem::new(&m, segment_starts(2.0, 2.0, 360.0).unwrap());
    let a = analyze(&m, &problem).unwrap();
    assert_eq!(a.rank, 15);
    let q = stripped_observability(&m, &problem).unwrap();
    for axis in 0..3 {
        let n = relabelling_direction(m.states(), axis);
        let smax = a.singular_values[0];
        let v = seen(&q, &n, smax) * smax;
        // |Q n| ≈ 2.9e-3, 7.3e-6, 2.9e-3 against a rank tolerance of 1.6e-11.
        assert!(v > 1e3 * a.tolerance, "θ{axis}");
    }
}
