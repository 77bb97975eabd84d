//! In-process fuzzing of the loader over every analysis kind: the paper's files with
//! `--set` overrides of their own keys to hostile values, and with lines mutated. The loader
//! never panics; what it accepts is valid (finite, positive durations; segments within
//! their window); what it rejects names a key.

use alignlab_scenario::{Analysis, NoFiles, Override, load};
use proptest::prelude::*;

const FILES: [&str; 10] = [
    include_str!("../../../analyses/table1.toml"),
    include_str!("../../../analyses/table2.toml"),
    include_str!("../../../analyses/figs2-6.toml"),
    include_str!("../../../analyses/table3.toml"),
    include_str!("../../../analyses/subsets.toml"),
    include_str!("../../../analyses/sweep-ramp.toml"),
    include_str!("../../../analyses/sweep-families.toml"),
    include_str!("../../../analyses/design-360.toml"),
    include_str!("../../../analyses/design-360-bias.toml"),
    include_str!("../../../analyses/design-600.toml"),
];

const VALUES: &[&str] = &[
    "0",
    "-1",
    "1e-9",
    "1e-300",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "100000000",
    "true",
    "\"\"",
    "[]",
    "[nan, inf, -1]",
    "{}",
    "{ kind = \"default\", ratio = 1 }",
    "{ kind = \"sinusoidal\", mean_rate_deg_s = 1, amplitude_deg_s = 0.5, period_s = 1e-9 }",
    "{ kind = \"indexing\", positions = 100000000, dwell_s = 1, slew_rate_deg_s = 1 }",
    "{ kind = \"piecewise\", segments = [{ duration_s = 0, rate_deg_s = 1 }] }",
    "0.5",
    "2",
];

fn leaf_keys(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_owned()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                leaf_keys(&join(k), v, out);
            }
        }
        toml::Value::Array(a) if !a.is_empty() && a.iter().all(toml::Value::is_table) => {
            for (i, v) in a.iter().enumerate() {
                leaf_keys(&join(&i.to_string()), v, out);
            }
        }
        _ => out.push(prefix.to_owned()),
    }
}

fn keys(text: &str) -> Vec<String> {
    let doc: toml::Value = toml::from_str(text).expect("valid TOML");
    let mut out = Vec::new();
    leaf_keys("", &doc, &mut out);
    out
}

/// What an accepted analysis must satisfy.
fn check_valid(a: &Analysis) -> Result<(), TestCaseError> {
    match a {
        Analysis::Observability(s) => {
            for c in &s.cases {
                prop_assert!(c.profile.end_s.is_finite() && c.profile.end_s > 0.0);
                prop_assert!(!c.segment_starts_s.is_empty());
                prop_assert!(c.segment_starts_s.len() <= 10_000_000);
                if let Some(p) = &c.paper_singular_values {
                    prop_assert!(p.iter().all(|v| v.is_finite() && *v >= 0.0));
                }
            }
        }
        Analysis::Sensitivity(s) => {
            prop_assert!(s.sample_interval_s.is_finite() && s.sample_interval_s > 0.0);
            prop_assert!(s.window_end_s.is_finite() && s.window_end_s > s.window_start_s);
        }
        Analysis::Filter(s) => {
            prop_assert!(s.duration_s.is_finite() && s.duration_s > 0.0);
            prop_assert!(s.noise_sigma.is_finite() && s.noise_sigma > 0.0);
            prop_assert!(s.monte_carlo.runs >= 1);
        }
        Analysis::Sweep(s) => {
            for f in &s.families {
                let set = &f.definition.settings;
                let windows = f.definition.constraints.max_time_s / set.som_segment_s;
                prop_assert!(windows <= 1e7, "som_segment_s passes the segment rule");
            }
        }
        Analysis::Subsets(s) => {
            prop_assert!(s.som_segment_s > 0.0 && s.filter.duration_s / s.som_segment_s <= 1e7);
        }
        Analysis::Design(s) => {
            let d = &s.definition;
            prop_assert!((8..=128).contains(&d.grid.knots));
            prop_assert!(d.grid.duration_s.is_finite() && d.grid.duration_s > 0.0);
            prop_assert!(d.monte_carlo.is_none_or(|m| m.runs >= 500));
        }
        Analysis::Conclusions(s) => {
            prop_assert_eq!(s.observability.len(), s.models.len());
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn overrides_of_every_kind_never_panic(file in 0usize..FILES.len(),
                                           picks in prop::collection::vec((0usize..1000, 0usize..100), 1..4)) {
        let text = FILES[file];
        let ks = keys(text);
        let mut overrides = Vec::new();
        for (k, v) in &picks {
            let spec = format!("{}={}", ks[k % ks.len()], VALUES[v % VALUES.len()]);
            if let Ok(o) = Override::parse(&spec) {
                overrides.push(o);
            }
        }
        match load(text, &overrides, &NoFiles) {
            Ok(a) => check_valid(&a)?,
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    #[test]
    fn mutated_files_of_every_kind_never_panic(file in 0usize..FILES.len(), line in 0usize..300,
                                               how in 0u8..3, junk in "\\PC{0,40}") {
        let mut lines: Vec<&str> = FILES[file].lines().collect();
        let i = line % lines.len();
        match how {
            0 => { lines.remove(i); }
            1 => { let l = lines[i]; lines.insert(i, l); }
            _ => lines[i] = &junk,
        }
        if let Ok(a) = load(&lines.join("\n"), &[], &NoFiles) {
            check_valid(&a)?;
        }
    }
}

#[test]
fn unknown_keys_in_inline_tables_are_refused() {
    let e = load(
        FILES[0],
        &[Override::parse("observability.tolerance={ kind = \"default\", ratio = 1 }").unwrap()],
        &NoFiles,
    )
    .unwrap_err();
    assert_eq!(e.key(), Some("observability.tolerance.ratio"), "{e}");
    let e = load(
        FILES[0],
        &[
            Override::parse("observability.tolerance={ kind = \"relative\", ratio = 1, x = 2 }")
                .unwrap(),
        ],
        &NoFiles,
    )
    .unwrap_err();
    assert!(e.to_string().contains('x'), "{e}");
}

#[test]
fn the_same_segment_rule_holds_in_every_analysis() {
    for (file, key) in [
        (FILES[1], "observability.segment_s"),
        (FILES[4], "subsets.som_segment_s"),
        (FILES[5], "sweep.som_segment_s"),
    ] {
        let e = load(
            file,
            &[Override::parse(&format!("{key}=1e-9")).unwrap()],
            &NoFiles,
        )
        .unwrap_err();
        assert_eq!(e.key(), Some(key), "{e}");
    }
}

#[test]
fn keys_are_named_as_written_with_values_in_file_units() {
    let e = load(
        FILES[1],
        &[Override::parse(
            "profile={ kind = \"indexing\", positions = 4, dwell_s = 0, slew_rate_deg_s = 1 }",
        )
        .unwrap()],
        &NoFiles,
    )
    .unwrap_err();
    assert_eq!(e.key(), Some("profile.dwell_s"), "{e}");
    let e = load(
        FILES[1],
        &[Override::parse(
            "profile={ kind = \"indexing\", positions = 4, dwell_s = 1, slew_rate_deg_s = -2.5 }",
        )
        .unwrap()],
        &NoFiles,
    )
    .unwrap_err();
    assert_eq!(e.key(), Some("profile.slew_rate_deg_s"), "{e}");
    assert!(
        e.to_string().contains("-2.5"),
        "the file's value, in °/s: {e}"
    );
    // Absurd but finite values are refused at load time, with their key.
    for (k, v) in [
        ("earth_rate_rad_s", "1e300"),
        ("filter.noise_sigma_deg_h", "1e300"),
        ("filter.noise_sigma_deg_h", "1e-300"),
        ("filter.truth.phi_y", "1e300"),
        ("filter.prior_sigma.k_x", "1e300"),
    ] {
        let e = load(
            FILES[3],
            &[Override::parse(&format!("{k}={v}")).unwrap()],
            &NoFiles,
        )
        .unwrap_err();
        assert_eq!(e.key(), Some(k), "{e}");
        assert!(e.to_string().contains(v), "{e}");
    }
}
