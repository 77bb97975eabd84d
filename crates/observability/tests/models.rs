//! The SOM for models other than the printed one (the Gauss-Markov bias model), the generic
//! entry points, and problems built for the wrong model.

use alignlab_model::gauss_markov::PrintedGaussMarkov;
use alignlab_model::printed::Printed;
use alignlab_model::units::DEG;
use alignlab_model::{ModelKind, PlatformModel, RotationProfile, Site, State, StateValues};
use alignlab_observability::{
    ObservabilityError, ObservabilityProblem, SomWorkspace, analyze, analyze_model, segment_starts,
    stripped_observability,
};

fn site() -> Site {
    Site::new(45.0 * DEG).unwrap()
}

fn printed(profile: RotationProfile) -> PlatformModel {
    PlatformModel::new(site(), profile)
}

fn gauss_markov(profile: RotationProfile, tau_s: f64) -> PlatformModel {
    printed(profile).with_kind(ModelKind::printed_gauss_markov(tau_s).unwrap())
}

fn paper_starts() -> Vec<f64> {
    segment_starts(2.0, 2.0, 360.0).unwrap()
}

const BIASES: [State; 3] = [State::BX, State::BY, State::BZ];

/// 18 states: 18 columns, 2·18 rows per segment, the model's names in its order, and the
/// compressed SVD (closed-form Jacobians, six dynamic states) agrees with the SVD of the full
/// SOM (automatic Jacobians), for every state and for subsets that drop dynamic states.
#[test]
fn gauss_markov_som_has_a_column_per_state_and_both_paths_agree() {
    let m = gauss_markov(RotationProfile::scheme_ii(), 600.0);
    let problem = ObservabilityProblem::new(&m, paper_starts());
    let a = analyze(&m, &problem).unwrap();
    assert_eq!((a.rows, a.cols), (179 * 2 * 18, 18));
    let names: Vec<&str> = m.states().iter().map(|s| s.name()).collect();
    assert_eq!(a.states, names);
    assert_eq!(&a.states[15..], ["b_x", "b_y", "b_z"]);
    assert_eq!(a.singular_values.len(), 18);
    assert!(
        a.singular_values
            .windows(2)
            .all(|w| w[0] >= w[1] && w[1] >= 0.0)
    );
    let all = problem.states;
    for states in [
        all,
        all.without(&[State::PhiZ, State::BY]).unwrap(),
        all.without(&[State::PhiX, State::PhiY, State::PhiZ])
            .unwrap(),
        all.without(&BIASES).unwrap(),
    ] {
        let p = ObservabilityProblem {
            states,
            ..problem.clone()
        };
        let q = stripped_observability(&m, &p).unwrap();
        assert_eq!(
            (q.nrows(), q.ncols()),
            (179 * 2 * states.len(), states.len())
        );
        let full = q.singular_values().unwrap();
        let ours = analyze(&m, &p).unwrap().singular_values;
        assert_eq!(ours.len(), full.len());
        for (a, b) in ours.iter().zip(&full) {
            assert!(
                (a - b).abs() <= 1e-13 * full[0],
                "{:?}: compressed {a:e} full {b:e}",
                states.names()
            );
        }
    }
}

/// The X and Z bias-instability states are seen only by their own gyro's output and decay
/// with 1/τ: in every segment their SOM columns are exactly (H F^k) = ((−1/τ)^k, 0) for b_x
/// and (0, (−1/τ)^k) for b_z.
#[test]
fn bias_instability_columns_decay_with_the_correlation_time() {
    let tau = 600.0;
    let m = gauss_markov(RotationProfile::scheme_ii(), tau);
    let q = stripped_observability(&m, &ObservabilityProblem::new(&m, paper_starts())).unwrap();
    let n = 18;
    let (bx, bz) = (15, 17);
    assert_eq!((m.states()[bx], m.states()[bz]), (State::BX, State::BZ));
    for seg in [0usize, 90, 178] {
        let mut power = 1.0;
        for k in 0..n {
            let row = seg * 2 * n + 2 * k;
            assert_eq!(q[(row, bx)], power, "segment {seg}, k = {k}");
            assert_eq!(q[(row + 1, bx)], 0.0);
            assert_eq!(q[(row, bz)], 0.0);
            assert_eq!(q[(row + 1, bz)], power);
            power *= -1.0 / tau;
        }
    }
}

/// A bias that never decorrelates (τ → ∞) is indistinguishable from the repeatable bias
/// kg0 of the same gyro: scheme II, observable with the printed 15 states, keeps rank 15
/// with 18 states, and the unobservable subspace is spanned by (kg0_i − b_i)/√2, i = x, y, z
/// (the SVD may return any orthonormal basis of it: each direction is checked to lie in it).
#[test]
fn bias_states_with_infinite_correlation_time_pair_with_the_repeatable_biases() {
    let m = gauss_markov(RotationProfile::scheme_ii(), 1e15);
    let a = analyze(&m, &ObservabilityProblem::new(&m, paper_starts())).unwrap();
    assert_eq!(a.rank, 15);
    assert_eq!(a.unobservable_directions.len(), 3);
    let pairs = [("kg0_x", "b_x"), ("kg0_y", "b_y"), ("kg0_z", "b_z")];
    for d in &a.unobservable_directions {
        let coefficient = |name: &str| {
            d.components
                .iter()
                .find(|c| c.state == name)
                .map_or(0.0, |c| c.coefficient)
        };
        let mut in_pairs = 0.0;
        for (kg0, b) in pairs {
            // kg0 up and b down by the same amount leave every output unchanged.
            let (u, v) = (coefficient(kg0), coefficient(b));
            assert!((u + v).abs() < 1e-6, "{kg0} {u}, {b} {v}");
            in_pairs += u * u + v * v;
        }
        // Unit vectors entirely within the six bias states.
        assert!((in_pairs - 1.0).abs() < 1e-9, "{:?}", d.components);
    }
    // A clear gap separates the 15 observable directions from the three paired ones.
    assert!(
        a.singular_values[14] > 100.0 * a.tolerance,
        "σ15 {:e}, τ {:e}",
        a.singular_values[14],
        a.tolerance
    );
}

/// Without its bias-instability states the Gauss-Markov model's SOM is the printed model's,
/// entry for entry, and so is the whole analysis.
#[test]
fn dropping_the_bias_states_gives_the_printed_analysis() {
    for profile in [RotationProfile::scheme_i(), RotationProfile::scheme_ii()] {
        let p = printed(profile.clone());
        let g = gauss_markov(profile, 600.0);
        let pp = ObservabilityProblem::new(&p, paper_starts());
        let mut gp = ObservabilityProblem::new(&g, paper_starts());
        gp.states = gp.states.without(&BIASES).unwrap();
        assert_eq!(analyze(&g, &gp).unwrap(), analyze(&p, &pp).unwrap());
        let (qg, qp) = (
            stripped_observability(&g, &gp).unwrap(),
            stripped_observability(&p, &pp).unwrap(),
        );
        assert_eq!((qg.nrows(), qg.ncols()), (qp.nrows(), qp.ncols()));
        for j in 0..qp.ncols() {
            for i in 0..qp.nrows() {
                assert_eq!(qg[(i, j)], qp[(i, j)]);
            }
        }
    }
}

/// The generic entry points give the same bits as the `PlatformModel` ones, and one
/// workspace serves problems of both models in turn.
#[test]
fn generic_entry_points_and_a_shared_workspace() {
    let profile = RotationProfile::scheme_ii();
    let p = printed(profile.clone());
    let g = gauss_markov(profile.clone(), 600.0);
    let pm = Printed::new(&p.site, &p.profile);
    let gm = PrintedGaussMarkov::new(&g.site, &g.profile, 600.0);
    let pp = ObservabilityProblem::for_model(&pm, paper_starts());
    let gp = ObservabilityProblem::for_model(&gm, paper_starts());
    assert_eq!(pp, ObservabilityProblem::new(&p, paper_starts()));
    assert_eq!(gp, ObservabilityProblem::new(&g, paper_starts()));
    let want_p = analyze(&p, &pp).unwrap();
    let want_g = analyze(&g, &gp).unwrap();
    assert_eq!(analyze_model(&pm, &pp).unwrap(), want_p);
    assert_eq!(analyze_model(&gm, &gp).unwrap(), want_g);
    let mut ws = SomWorkspace::default();
    for _ in 0..2 {
        let (s, v) = ws.decompose_model(&gm, &gp).unwrap();
        assert_eq!(s, want_g.singular_values.as_slice());
        assert_eq!((v.nrows(), v.ncols()), (18, 18));
        let (s, _) = ws.decompose(&p, &pp).unwrap();
        assert_eq!(s, want_p.singular_values.as_slice());
        let (s, _) = ws.decompose_model(&pm, &pp).unwrap();
        assert_eq!(s, want_p.singular_values.as_slice());
    }
}

/// A problem built for one model is refused by another, naming the input.
#[test]
fn problems_of_another_model_are_refused() {
    let p = printed(RotationProfile::scheme_ii());
    let g = gauss_markov(RotationProfile::scheme_ii(), 600.0);
    let pp = ObservabilityProblem::new(&p, paper_starts());
    let key = |r: Result<(), ObservabilityError>| match r {
        Err(ObservabilityError::WrongModel { key, .. }) => key,
        other => panic!("{other:?}"),
    };
    assert_eq!(key(analyze(&g, &pp).map(|_| ())), "states");
    assert_eq!(key(stripped_observability(&g, &pp).map(|_| ())), "states");
    let mut mixed = ObservabilityProblem::new(&g, paper_starts());
    mixed.linearization_point = StateValues::zeros(p.states());
    assert_eq!(key(analyze(&g, &mixed).map(|_| ())), "linearization_point");
    let err = analyze(&g, &pp).unwrap_err().to_string();
    assert!(err.starts_with("states is for another model"), "{err}");
    assert!(err.contains("b_z"), "{err}");
    // A non-finite bias state is refused like any other.
    let mut nan = ObservabilityProblem::new(&g, paper_starts());
    nan.linearization_point.set(State::BY, f64::NAN).unwrap();
    assert!(matches!(
        analyze(&g, &nan),
        Err(ObservabilityError::InvalidInput {
            key: "linearization_point",
            ..
        })
    ));
}
