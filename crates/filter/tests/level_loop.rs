//! The level-loop model against its limits in the filter's terms: the gyro-azimuth bound
//! (Table 3's set-up: scheme II, Table-3 priors, the paper-implied noise density) reaches
//! `levelled`'s as the loop time constant T → 0 and `caged`'s as T → ∞, and the
//! time-varying observability rank reaches theirs.

use alignlab_filter::{FilterConfig, FilterSetup, Scheme, bounds};
use alignlab_model::units::{ARCMIN, ARCSEC, DEG, DEG_PER_H};
use alignlab_model::{
    ModelKind, NamedTarget, PlatformModel, RotationProfile, Site, StateSet, StateValues, Target,
};
use alignlab_observability::{
    TimeVaryingProblem, TolerancePolicy, analyze_time_varying, segment_starts,
};

/// The paper-implied white-noise density, °/√h (the density fit of table3-paper-noise.toml),
/// sampled at 1 s.
const PAPER_DENSITY_DEG_RT_H: f64 = 3.637e-5;

fn setup(kind: ModelKind, loop_prior: f64) -> FilterSetup {
    let platform = PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii())
        .with_kind(kind);
    let mut c = FilterConfig::for_model(platform);
    c.noise = alignlab_model::GyroNoise::from_sigma_at_interval(
        PAPER_DENSITY_DEG_RT_H * 60.0 * DEG_PER_H,
        1.0,
    )
    .unwrap();
    for s in [alignlab_model::State::DPhiX, alignlab_model::State::DPhiZ] {
        if let Some(i) = c.position(s) {
            c.prior_sigma[i] = loop_prior;
        }
    }
    c.build().unwrap()
}

/// The scheme II bound of the gyro azimuth, ″.
fn gyro_azimuth_bound(s: &FilterSetup) -> f64 {
    let states = s.model.states();
    let b = &bounds(s, &[Scheme::ii(states)]).unwrap()[0];
    let c = Target::named(NamedTarget::GyroAzimuth)
        .weights(states)
        .unwrap();
    let idx = b.estimated.indices();
    let ce: Vec<f64> = idx.iter().map(|&i| c[i]).collect();
    alignlab_filter::target::quadratic(&b.final_covariance, &ce).sqrt() / ARCSEC
}

/// The time-varying observability rank over the run (the stacked output sensitivity at 2 s
/// intervals, the observability crate's default tolerance), whether the gyro azimuth at
/// t = 0 is estimable and its relative component along the null space.
fn rank(s: &FilterSetup) -> (usize, bool, f64, Vec<f64>) {
    let states = s.model.states();
    let problem = TimeVaryingProblem {
        states: StateSet::all(states),
        sample_times: segment_starts(2.0, 2.0, 360.0).unwrap(),
        substeps: 20,
        linearization_point: StateValues::zeros(states),
        tolerance: TolerancePolicy::Default,
    };
    let t = analyze_time_varying(&s.model, &problem).unwrap();
    let c = Target::named(NamedTarget::GyroAzimuth)
        .weights(states)
        .unwrap();
    let e = t.estimability(&c);
    (
        t.rank,
        e.estimable,
        e.null_component,
        t.singular_values.clone(),
    )
}

#[test]
fn the_bound_and_rank_reach_caged_and_levelled_at_the_limits() {
    let levelled = setup(ModelKind::Levelled, ARCMIN);
    let caged = setup(ModelKind::Caged, ARCMIN);
    let (bl, bc) = (gyro_azimuth_bound(&levelled), gyro_azimuth_bound(&caged));
    let (rl, rc) = (rank(&levelled), rank(&caged));
    assert_eq!((rl.0, rl.1), (12, true), "levelled: 15 − 3");
    assert_eq!((rc.0, rc.1), (10, false), "caged: 15 − 5");

    // T → 0: levelled. The loop error's prior is forgotten within T.
    let fast = setup(ModelKind::level_loop(1e-3).unwrap(), ARCMIN);
    let bf = gyro_azimuth_bound(&fast);
    assert!(
        (bf / bl - 1.0).abs() < 1e-3,
        "T = 1 ms: {bf}″ against levelled {bl}″"
    );
    // δ(0) adds two unobservable directions (it has decayed before the first sample).
    let r_fast = rank(&fast);
    assert_eq!(r_fast.0, rl.0, "{r_fast:?}");
    eprintln!("T = 1 ms: gyro azimuth null component {:e}", r_fast.2);

    // T → ∞: caged, with the prior of the physical tilt φ = e + δ, √(σe² + σδ²).
    let open = setup(ModelKind::level_loop(1e12).unwrap(), ARCMIN);
    let bo = gyro_azimuth_bound(&open);
    let caged_same_prior = {
        let c = caged.with(|c| {
            for s in [alignlab_model::State::PhiX, alignlab_model::State::PhiZ] {
                let i = c.position(s).unwrap();
                c.prior_sigma[i] = (10.0f64.powi(2) + 1.0).sqrt() * ARCMIN;
            }
        });
        gyro_azimuth_bound(&c.unwrap())
    };
    assert!(
        (bo / caged_same_prior - 1.0).abs() < 1e-6,
        "T = 1e12 s: {bo}″ against caged {caged_same_prior}″ (same tilt prior)"
    );
    // The loop's information about e apart from δ(0) is of order K·t: the singular values
    // beyond caged's rank fall in proportion to K (a hundredfold from T = 1e8 s to 1e10 s)
    // and are below 1e-6 of the largest there.
    let s8 = rank(&setup(ModelKind::level_loop(1e8).unwrap(), ARCMIN)).3;
    let s10 = rank(&setup(ModelKind::level_loop(1e10).unwrap(), ARCMIN)).3;
    let extra = |sv: &[f64]| sv[rc.0] / sv[0];
    assert!(extra(&s10) < 1e-6, "{s10:?}");
    let ratio = extra(&s8) / extra(&s10);
    assert!((ratio / 100.0 - 1.0).abs() < 0.2, "σ11 ratio {ratio}");
    // Between the limits the loop ties the tilt to e: more is observable than either end.
    let mid = setup(ModelKind::level_loop(10.0).unwrap(), ARCMIN);
    let (rm, em, _, _) = rank(&mid);
    assert!(rm > rl.0 && em, "T = 10 s: rank {rm}");
    eprintln!("levelled {bl:.2}″ caged {bc:.2}″ T→0 {bf:.2}″ T→∞ {bo:.2}″");
}

/// The bound against the loop time constant, printed for the record (run with
/// `--nocapture`): every bound lies above levelled's and below the azimuth prior, and a
/// looser prior on φ(0) − e never lowers it.
#[test]
fn bound_against_the_loop_time_constant() {
    let bl = gyro_azimuth_bound(&setup(ModelKind::Levelled, ARCMIN));
    for t in [0.1, 1.0, 10.0, 100.0, 1000.0] {
        let mut previous = 0.0;
        for prior in [ARCSEC, ARCMIN] {
            let b = gyro_azimuth_bound(&setup(ModelKind::level_loop(t).unwrap(), prior));
            eprintln!("T = {t} s, σδ = {:.0}″: {b:.2}″", prior / ARCSEC);
            assert!(b.is_finite() && b >= 0.99 * bl && b < 3600.0);
            assert!(b >= previous * (1.0 - 1e-9), "T = {t} s: {b} < {previous}");
            previous = b;
        }
    }
}
