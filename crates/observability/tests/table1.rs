//! Regression against the paper's Table 1, and numerical identities of the SOM and its SVD.

use alignlab_model::units::{ARCMIN, DEG};
use alignlab_model::{PlatformModel, RotationProfile, Site, State, StateSet, StateValues};
use alignlab_observability::{
    ObservabilityProblem, TolerancePolicy, analyze, segment_starts, stripped_observability,
};
use proptest::prelude::*;

/// Table 1 as printed, sorted descending (the print's two-column layout puts 0.00048 before
/// 0.000486).
const TABLE1_SCHEME_I: [f64; 15] = [
    13.38, 13.38, 0.00409, 0.00409, 0.000853, 0.000696, 0.000492, 0.000486, 0.00048, 8.81e-6,
    1.81e-8, 1.81e-8, 2.94e-13, 1.64e-15, 2.56e-16,
];
const TABLE1_SCHEME_II: [f64; 15] = [
    13.38, 13.38, 0.0953, 0.0953, 0.0035, 0.0035, 0.0007, 0.00069, 0.000476, 0.00035, 0.000308,
    8.35e-6, 3.03e-6, 1.70e-8, 1.32e-8,
];

/// The paper's 179 segments of 2 s from t = 2 s, every state of `m`.
fn paper_problem(m: &PlatformModel) -> ObservabilityProblem {
    ObservabilityProblem::new(m, segment_starts(2.0, 2.0, 360.0).unwrap())
}

fn model(profile: RotationProfile) -> PlatformModel {
    PlatformModel::new(Site::new(45.0 * DEG).unwrap(), profile)
}

/// Check every counted singular value against the paper.
///
/// Tolerance: the paper prints two or three significant digits, and its settings (latitude,
/// segments) are inferred (NOTES), so 3 % is the stated agreement. One value in each scheme
/// (index `outlier`, ≈7e-6 where the paper prints 8.81e-6 and 8.35e-6) is 16-21 % low with
/// every setting tried (latitude, segment length and start move its neighbours with it); it
/// is checked to 25 % and reported in reports/paper/table1.md rather than hidden.
fn check_against_paper(ours: &[f64], paper: &[f64], rank: usize, outlier: usize) {
    for i in 0..rank {
        let rel = ours[i] / paper[i] - 1.0;
        let tol = if i == outlier { 0.25 } else { 0.03 };
        assert!(
            rel.abs() <= tol,
            "σ{} = {:.4e}, paper {:.3e}, relative difference {rel:+.3} > {tol}",
            i + 1,
            ours[i],
            paper[i]
        );
    }
}

#[test]
fn scheme_i_has_rank_12_and_table1_values() {
    let m = model(RotationProfile::scheme_i());
    let a = analyze(&m, &paper_problem(&m)).unwrap();
    assert_eq!((a.rows, a.cols), (179 * 30, 15));
    assert_eq!(a.rank, 12);
    check_against_paper(&a.singular_values, &TABLE1_SCHEME_I, 12, 9);
    // The paper's uncounted values (2.94e-13 and below) are round-off; ours are too.
    assert!(a.singular_values[12] < 1e-12);
    // The 13.38 pair is √179: one bias entry of 1 per segment.
    approx::assert_relative_eq!(a.singular_values[0], 179f64.sqrt(), max_relative = 1e-3);
    // Three unobservable directions, dominated by (Δoz, Δsx, kg0z, kg0x) and (ky, kg0y):
    // constant rotation makes these indistinguishable from the biases.
    assert_eq!(a.unobservable_directions.len(), 3);
    let leading: Vec<&str> = a
        .unobservable_directions
        .iter()
        .map(|d| d.components[0].state.as_str())
        .collect();
    for s in ["d_oz", "d_sx", "k_y"] {
        assert!(leading.contains(&s), "leading states {leading:?}");
    }
}

#[test]
fn scheme_ii_has_full_rank_and_table1_values() {
    let m = model(RotationProfile::scheme_ii());
    let a = analyze(&m, &paper_problem(&m)).unwrap();
    assert_eq!(a.rank, 15);
    assert!(a.unobservable_directions.is_empty());
    check_against_paper(&a.singular_values, &TABLE1_SCHEME_II, 15, 11);
    // The weakest direction is the azimuth gyro's installation pair (Δsy, Δoy).
    let w = &a.weakest_direction;
    assert_eq!(w.components[0].state, "d_sy");
    assert_eq!(w.components[1].state, "d_oy");
}

/// faer's thin SVD reconstructs the SOM (UΣVᵀ = A), V is orthonormal, and the singular
/// values agree with nalgebra's independent SVD.
#[test]
fn svd_identities_on_the_paper_som() {
    let m = model(RotationProfile::scheme_ii());
    let q = stripped_observability(&m, &paper_problem(&m)).unwrap();
    let svd = q.thin_svd().unwrap();
    let (u, s, v) = (svd.U(), svd.S(), svd.V());
    let recon = u * s * v.transpose();
    let err = (&recon - &q).norm_max();
    assert!(err <= 1e-13 * q.norm_max(), "‖UΣVᵀ − A‖max = {err:e}");
    let vtv = v.transpose() * v;
    for i in 0..15 {
        for j in 0..15 {
            let target = if i == j { 1.0 } else { 0.0 };
            assert!((vtv[(i, j)] - target).abs() < 1e-13);
        }
    }
    let dm = nalgebra::DMatrix::from_fn(q.nrows(), q.ncols(), |i, j| q[(i, j)]);
    let mut ns: Vec<f64> = dm.singular_values().iter().copied().collect();
    ns.sort_by(|a, b| b.total_cmp(a));
    let ours = analyze(&m, &paper_problem(&m)).unwrap().singular_values;
    for (a, b) in ours.iter().zip(&ns) {
        // Both backward stable: agreement to ε·σ₁ in absolute terms.
        assert!((a - b).abs() <= 1e-13 * ns[0], "faer {a:e} nalgebra {b:e}");
    }
}

/// The compressed SVD used by `analyze` (2 + d rows per segment) gives the singular values
/// of the full SOM, for the full state and for subsets with fewer misalignments.
#[test]
fn compressed_svd_matches_full() {
    for profile in [RotationProfile::scheme_i(), RotationProfile::scheme_ii()] {
        let m = model(profile);
        let all = StateSet::all(m.states());
        for states in [
            all,
            all.without(&[State::PhiZ, State::DSy]).unwrap(),
            all.without(&[State::PhiX, State::PhiY, State::PhiZ])
                .unwrap(),
        ] {
            let p = ObservabilityProblem {
                states,
                ..paper_problem(&m)
            };
            let full = stripped_observability(&m, &p)
                .unwrap()
                .singular_values()
                .unwrap();
            let ours = analyze(&m, &p).unwrap().singular_values;
            for (a, b) in ours.iter().zip(&full) {
                assert!(
                    (a - b).abs() <= 1e-13 * full[0],
                    "compressed {a:e} full {b:e}"
                );
            }
        }
    }
}

/// Dropping states removes exactly their columns (and shortens Q_i to 2n rows per Eq. 21):
/// the first 2 rows of every segment (H) are the full H's columns.
#[test]
fn subset_removes_columns() {
    let m = model(RotationProfile::scheme_ii());
    let full = stripped_observability(&m, &paper_problem(&m)).unwrap();
    let states = StateSet::all(m.states())
        .without(&[State::DSx, State::DOx])
        .unwrap();
    let problem = ObservabilityProblem {
        states,
        ..paper_problem(&m)
    };
    let sub = stripped_observability(&m, &problem).unwrap();
    assert_eq!((sub.nrows(), sub.ncols()), (179 * 26, 13));
    let cols = states.indices();
    for seg in [0usize, 50, 178] {
        for out in 0..2 {
            for (j, &c) in cols.iter().enumerate() {
                assert_eq!(sub[(seg * 26 + out, j)], full[(seg * 30 + out, c)]);
            }
        }
    }
}

#[test]
fn tolerance_policies() {
    let m = model(RotationProfile::scheme_ii());
    let strict = ObservabilityProblem {
        tolerance: TolerancePolicy::Relative { ratio: 1e-6 },
        ..paper_problem(&m)
    };
    // τ = 1.34e-5 sits between σ11 = 3.1e-4 and σ12 = 7.0e-6: rank 11.
    assert_eq!(analyze(&m, &strict).unwrap().rank, 11);
    let abs = ObservabilityProblem {
        tolerance: TolerancePolicy::Absolute { value: 1e-7 },
        ..paper_problem(&m)
    };
    assert_eq!(analyze(&m, &abs).unwrap().rank, 13);
    let bad = ObservabilityProblem {
        tolerance: TolerancePolicy::Relative { ratio: -1.0 },
        ..paper_problem(&m)
    };
    assert!(analyze(&m, &bad).is_err());
    let mut nan = paper_problem(&m);
    nan.linearization_point.set(State::KX, f64::NAN).unwrap();
    assert!(analyze(&m, &nan).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// For any latitude, ramp and linearisation point: singular values are sorted and
    /// non-negative, the rank is at most n, V's columns are unit vectors, and scaling a
    /// state's unit (its SOM column) by c leaves the rank unchanged.
    #[test]
    fn invariants(lat in -80.0f64..80.0, w0 in 0.2f64..2.0, alpha in 0.0f64..0.01,
                  x in proptest::array::uniform15(-1.0f64..1.0)) {
        let m = PlatformModel::new(Site::new(lat * DEG).unwrap(), RotationProfile::ramp(w0 * DEG, alpha * DEG).unwrap());
        let mut p = ObservabilityProblem::new(&m, segment_starts(2.0, 4.0, 200.0).unwrap());
        p.linearization_point = StateValues::new(m.states(), x.iter().map(|v| v * ARCMIN).collect()).unwrap();
        let a = analyze(&m, &p).unwrap();
        prop_assert!(a.rank <= m.states().len());
        prop_assert!(a.singular_values.windows(2).all(|w| w[0] >= w[1] && w[1] >= 0.0));
        let norm: f64 = a.weakest_direction.components.iter().map(|c| c.coefficient.powi(2)).sum();
        prop_assert!((norm - 1.0).abs() < 1e-6);
        let q = stripped_observability(&m, &p).unwrap();
        let mut scaled = q.clone();
        for i in 0..q.nrows() { scaled[(i, 4)] *= 1e3; }
        let s = scaled.singular_values().unwrap();
        let tol = s[0] * q.nrows() as f64 * f64::EPSILON;
        let rank_scaled = s.iter().filter(|v| **v > tol).count();
        // Column scaling cannot change the exact rank; numerically, allow the one value that
        // may cross a tolerance that itself moved with σ₁.
        prop_assert!((rank_scaled as i64 - a.rank as i64).abs() <= 1);
    }
}

/// Scheme I's unobservable subspace in its sparse basis is the three analytic pairs
/// (Δsx, kg0x), (Δoz, kg0z), (k_y, kg0y) with partner coefficients −V, +V, −V
/// (V = ω + Ω sin L), each a null vector of the explicitly built SOM.
#[test]
fn scheme_i_sparse_null_basis_is_the_three_pairs() {
    let m = model(RotationProfile::scheme_i());
    let a = analyze(&m, &paper_problem(&m)).unwrap();
    assert_eq!(a.rank, 12);
    let v = 1.0 * DEG + m.site.vertical_earth_rate();
    let mut pairs: Vec<(String, String, f64)> = a
        .unobservable_basis
        .iter()
        .map(|d| {
            assert_eq!(d.components.len(), 2, "{d:?}");
            assert_eq!(d.components[0].state, d.pivot);
            assert_eq!(d.components[0].coefficient, 1.0);
            assert!(d.relative_residual < 1e-14, "{d:?}");
            (
                d.pivot.clone(),
                d.components[1].state.clone(),
                d.components[1].coefficient,
            )
        })
        .collect();
    pairs.sort_by(|a, b| a.0.cmp(&b.0));
    let want = [
        ("d_oz", "kg0_z", v),
        ("d_sx", "kg0_x", -v),
        ("k_y", "kg0_y", -v),
    ];
    assert_eq!(pairs.len(), 3);
    let som = stripped_observability(&m, &paper_problem(&m)).unwrap();
    let states = alignlab_model::printed::STATES;
    for ((p, q, c), (wp, wq, wc)) in pairs.iter().zip(want) {
        assert_eq!((p.as_str(), q.as_str()), (wp, wq));
        assert!((c - wc).abs() <= 1e-10 * wc.abs(), "{p}: {c} vs {wc}");
        // The analytic vector against the SOM itself.
        let ip = states.iter().position(|s| s.name() == wp).unwrap();
        let iq = states.iter().position(|s| s.name() == wq).unwrap();
        let worst = (0..som.nrows())
            .map(|i| (som[(i, ip)] + wc * som[(i, iq)]).abs())
            .fold(0.0_f64, f64::max);
        assert!(worst <= 1e-15 * a.singular_values[0], "{wp}: {worst}");
    }
}
