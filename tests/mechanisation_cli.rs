//! End-to-end tests of the consistent mechanisations (`levelled`, `caged`): listed by
//! `alignlab models`, and run through every analysis with `--set model=NAME`.

mod common;
use common::{alignlab, stderr, stdout};

const MODELS: [&str; 2] = ["levelled", "caged"];

#[test]
fn models_lists_the_consistent_mechanisations() {
    let o = alignlab(&["models", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    for m in MODELS {
        assert!(names.contains(&m), "{names:?}");
    }
    let levelled = v
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "levelled")
        .unwrap();
    assert_eq!(levelled["dynamic_states"], serde_json::json!(["phi_y"]));
    assert_eq!(levelled["states"].as_array().unwrap().len(), 15);
}

/// Scheme II's SOM has rank 12 under both (the three relabelling directions), scheme I 9.
/// The time-varying system agrees under `levelled` and has rank 7 and 10 under `caged`: the
/// two directions that turn with the turntable, named in the text and the JSON.
#[test]
fn observability_ranks_under_the_consistent_models() {
    for (m, tv) in [("levelled", [9usize, 12]), ("caged", [7, 10])] {
        let set = format!("model={m}");
        let o = alignlab(&[
            "observability",
            "analyses/table1.toml",
            "--set",
            &set,
            "--json",
        ]);
        assert!(o.status.success(), "{m}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let ranks: Vec<u64> = v["cases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["rank"].as_u64().unwrap())
            .collect();
        assert_eq!(ranks, [9, 12], "{m}");
        let expected = [9usize, 12].into_iter().zip(tv);
        for (c, (pwcs, tv)) in v["cases"].as_array().unwrap().iter().zip(expected) {
            assert_eq!(c["model"], m);
            assert_eq!(c["time_varying"]["rank"], tv, "{m}");
            let cmp = &c["comparison"];
            assert_eq!(cmp["pwcs_rank"], pwcs);
            assert_eq!(cmp["time_varying_rank"], tv);
            assert_eq!(cmp["agree"], pwcs == tv, "{m}");
            let missed = cmp["missed_by_pwcs"].as_array().unwrap();
            assert_eq!(missed.len(), pwcs - tv, "{m}: {missed:?}");
        }
        let o = alignlab(&["observability", "analyses/table1.toml", "--set", &set]);
        assert!(o.status.success(), "{m}: {}", stderr(&o));
        let out = stdout(&o);
        if m == "caged" {
            assert!(
                out.contains("PWCS rank 9, time-varying rank 7: the two tests DIFFER")
                    && out.contains("PWCS rank 12, time-varying rank 10: the two tests DIFFER")
                    && out.contains("directions the PWCS test misses"),
                "{out}"
            );
        } else {
            assert!(
                out.contains("PWCS rank 9, time-varying rank 9: the two tests agree")
                    && out.contains("PWCS rank 12, time-varying rank 12: the two tests agree"),
                "{out}"
            );
        }
    }
}

#[test]
fn sensitivity_filter_subsets_and_sweep_run_under_the_consistent_models() {
    for m in MODELS {
        let set = format!("model={m}");
        for args in [
            ["sensitivity", "analyses/figs2-6.toml"],
            ["subsets", "analyses/subsets.toml"],
            ["sweep", "analyses/sweep-ramp.toml"],
        ] {
            let o = alignlab(&[args[0], args[1], "--set", &set, "--json"]);
            if args[0] == "sweep" && m != "printed" {
                // φy is not estimable under the consistent models: the sweep refuses to
                // optimise its prior, in one line naming the direction.
                assert_eq!(o.status.code(), Some(2), "{m} {args:?}: {}", stderr(&o));
                let e = stderr(&o);
                assert!(e.contains("not estimable"), "{m}: {e}");
                continue;
            }
            assert!(o.status.success(), "{m} {args:?}: {}", stderr(&o));
            let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            assert!(v.is_object(), "{m} {args:?}");
        }
        // The filter with a short Monte Carlo: the accelerometer-frame azimuth of scheme II
        // is held by the installation-angle priors (≈ 300″/√2), scheme III's gyro-frame
        // azimuth is estimated well inside its prior.
        let o = alignlab(&[
            "filter",
            "analyses/table3.toml",
            "--set",
            &set,
            "--set",
            "filter.monte_carlo.runs=5",
        ]);
        assert!(o.status.success(), "{m} filter: {}", stderr(&o));
        let out = stdout(&o);
        assert!(
            out.contains("Scheme II —") && out.contains("Scheme III —"),
            "{out}"
        );
    }
}

#[test]
fn a_consistent_model_takes_no_bias_correlation_time() {
    let o = alignlab(&[
        "observability",
        "analyses/table1.toml",
        "--set",
        "model=levelled",
        "--set",
        "bias_correlation_time_s=600",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let e = stderr(&o);
    assert!(
        e.contains("bias_correlation_time_s") && e.lines().count() == 1,
        "{e}"
    );
}
