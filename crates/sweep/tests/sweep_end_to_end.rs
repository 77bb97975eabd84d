//! End-to-end: shards through JSON, the best profile against scheme II within scheme II's
//! own envelope, and the lens study on a small sweep.

use alignlab_model::units::DEG_PER_S;
use alignlab_sweep::{
    Constraints, Family, LensConfig, ObjectiveKind, ParamRange, Search, ShardResult, ShardSpec,
    SweepDefinition, evaluate_shard, lens_study, merge_shards, run_sweep,
};

fn revolutions_sweep() -> SweepDefinition {
    let mut def = SweepDefinition::new(
        Family::Revolutions,
        Search::Grid {
            ranges: vec![
                ParamRange::new("rate", 0.5 * DEG_PER_S, 1.5 * DEG_PER_S, 5),
                ParamRange::new("revolutions", 0.5, 1.5, 5),
            ],
        },
    );
    def.constraints = Constraints::scheme_ii_envelope();
    def.settings.compute = vec![
        ObjectiveKind::PhiYBound,
        ObjectiveKind::PhiYCharacteristic,
        ObjectiveKind::DOptimality,
        ObjectiveKind::AOptimality,
        ObjectiveKind::EOptimality,
        ObjectiveKind::PhiYVarianceReduction,
    ];
    def.refine.starts = 1;
    def.refine.max_iterations = 20;
    def.curve_stride = 30;
    def
}

#[test]
fn shards_survive_json_and_merge_into_the_unsharded_result() {
    let def = revolutions_sweep();
    let whole = run_sweep(&def, None).unwrap();
    let shards: Vec<ShardResult> = (1..=3)
        .map(|i| {
            let s =
                evaluate_shard(&def, ShardSpec::parse(&format!("{i}/3")).unwrap(), None).unwrap();
            serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap()
        })
        .collect();
    let merged = merge_shards(&def, shards).unwrap();
    // Parameters and feasibility survive exactly; the objective values to the JSON float
    // round trip (≤ 1 ulp, so 1e-15 relative).
    assert_eq!(merged.evaluations.len(), whole.evaluations.len());
    for (a, b) in merged.evaluations.iter().zip(&whole.evaluations) {
        assert_eq!(a.feasible, b.feasible);
        assert_eq!(a.parameters.len(), b.parameters.len());
        let (x, y) = (
            a.internal(ObjectiveKind::PhiYBound),
            b.internal(ObjectiveKind::PhiYBound),
        );
        assert!(x == y || (x - y).abs() <= 1e-15 * y.abs(), "{x} vs {y}");
    }
    let back: alignlab_sweep::SweepResult =
        serde_json::from_str(&serde_json::to_string(&whole).unwrap()).unwrap();
    assert_eq!(back.candidates, whole.candidates);
}

#[test]
fn a_profile_beats_scheme_ii_within_its_envelope() {
    let r = run_sweep(&revolutions_sweep(), None).unwrap();
    let best = r.best.as_ref().unwrap();
    let b = best
        .evaluation
        .objectives
        .as_ref()
        .unwrap()
        .phi_y_bound
        .unwrap();
    let ii = r
        .reference_profiles
        .iter()
        .find(|p| p.source == "scheme_ii")
        .unwrap();
    assert!(ii.evaluation.feasible);
    let b2 = ii
        .evaluation
        .objectives
        .as_ref()
        .unwrap()
        .phi_y_bound
        .unwrap();
    assert!(best.evaluation.feasible);
    assert!(best.evaluation.alignment_time_s.unwrap() <= 360.0);
    assert!(best.evaluation.max_rate.unwrap() <= 1.5 * DEG_PER_S * (1.0 + 1e-12));
    assert!(b < b2, "best {b} vs scheme II {b2}");
}

#[test]
fn lens_study_ranks_objectives_against_monte_carlo() {
    let r = run_sweep(&revolutions_sweep(), None).unwrap();
    let cfg = LensConfig {
        profiles: 4,
        runs: 3,
        seed: 1,
    };
    let lens = lens_study(&r, &cfg).unwrap();
    assert_eq!(lens.profiles.len(), 4);
    assert!(
        lens.profiles
            .iter()
            .all(|p| p.rms_phi_y.is_finite() && p.rms_phi_y > 0.0)
    );
    let bound = lens
        .correlations
        .iter()
        .find(|c| c.objective == ObjectiveKind::PhiYBound)
        .unwrap();
    assert!(bound.spearman.is_some_and(|r| (-1.0..=1.0).contains(&r)));
    // SOM objectives were not computed: no correlation rather than a made-up one.
    let som = lens
        .correlations
        .iter()
        .find(|c| c.objective == ObjectiveKind::SomMinSingularValue)
        .unwrap();
    assert!(som.spearman.is_none());
    assert_eq!(lens, lens_study(&r, &cfg).unwrap());
}

/// The whole sweep, its shards and the lens study run for the Gauss-Markov model: the
/// definition names the model (so its shards do not merge with the printed model's), every
/// feasible profile has a finite φy bound, and the lens simulates the same model.
#[test]
fn gauss_markov_model_runs_through_sweep_shards_and_lens() {
    use alignlab_model::ModelKind;
    use alignlab_sweep::EvalSettings;
    let printed = revolutions_sweep();
    let mut def = printed.clone();
    def.settings = EvalSettings {
        compute: printed.settings.compute.clone(),
        ..EvalSettings::for_model(ModelKind::printed_gauss_markov(600.0).unwrap())
    };
    let json = serde_json::to_value(&def).unwrap();
    assert_eq!(
        json["settings"]["model"]["name"],
        serde_json::json!("printed_gauss_markov")
    );
    assert_eq!(json["settings"]["nominal"].as_array().unwrap().len(), 18);
    assert_ne!(def.fingerprint(), printed.fingerprint());
    let whole = run_sweep(&def, None).unwrap();
    assert!(whole.feasible > 0);
    for e in whole.evaluations.iter().filter(|e| e.feasible) {
        let b = e.internal(ObjectiveKind::PhiYBound);
        assert!(b.is_finite() && b > 0.0, "{e:?}");
    }
    let shards: Vec<ShardResult> = (1..=2)
        .map(|i| evaluate_shard(&def, ShardSpec::new(i, 2).unwrap(), None).unwrap())
        .collect();
    assert_eq!(merge_shards(&def, shards.clone()).unwrap(), whole);
    assert!(merge_shards(&printed, shards).is_err());
    let lens = lens_study(
        &whole,
        &LensConfig {
            profiles: 3,
            runs: 2,
            seed: 3,
        },
    )
    .unwrap();
    assert_eq!(lens.profiles.len(), 3);
    assert!(
        lens.profiles
            .iter()
            .all(|p| p.rms_phi_y.is_finite() && p.rms_phi_y > 0.0)
    );
}
