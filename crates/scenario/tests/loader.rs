//! Bad input gives one-line errors that name the key; no input makes the loader panic.

use alignlab_scenario::{Analysis, NoFiles, Override, ScenarioError, load};
use proptest::prelude::*;

const TABLE1: &str = include_str!("../../../analyses/table1.toml");
const TABLE2: &str = include_str!("../../../analyses/table2.toml");

fn load_with(text: &str, set: &[&str]) -> Result<Analysis, ScenarioError> {
    let overrides: Vec<Override> = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    load(text, &overrides, &NoFiles)
}

fn observability(a: Analysis) -> alignlab_scenario::ObservabilityScenario {
    match a {
        Analysis::Observability(s) => *s,
        other => panic!("expected an observability analysis, got {}", other.kind()),
    }
}

fn err(text: &str, set: &[&str]) -> String {
    let e = load_with(text, set).expect_err("expected an error");
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "error is not one line: {msg}");
    msg
}

#[test]
fn the_paper_files_load() {
    let s = observability(load_with(TABLE1, &[]).unwrap());
    assert_eq!(s.cases.len(), 2);
    assert_eq!(s.cases[0].segment_starts_s.len(), 179);
    assert!((s.cases[1].profile.end_s - 360.0).abs() < 1e-9);
    let s = observability(load_with(TABLE2, &[]).unwrap());
    assert_eq!(s.cases[0].states.len(), 13);
}

#[test]
fn overrides_change_values() {
    let s = observability(load_with(TABLE1, &["latitude_deg=30"]).unwrap());
    assert_eq!(s.latitude_deg, 30.0);
    let s = observability(
        load_with(
            TABLE1,
            &["case.1.profile.initial_rate_deg_s=1.0", "case.0.name=I"],
        )
        .unwrap(),
    );
    assert_eq!(s.cases[0].name, "I");
    assert!(s.cases[1].profile.end_s < 360.0);
    let s = observability(load_with(TABLE2, &["observability.segment_s=4"]).unwrap());
    assert_eq!(s.cases[0].segment_starts_s.len(), 89);
}

#[test]
fn the_model_is_chosen_by_name() {
    use alignlab_model::{ModelKind, State};
    let s = observability(load_with(TABLE1, &[]).unwrap());
    assert_eq!(s.model, ModelKind::Printed);
    assert_eq!(s.cases[0].states.len(), 15);
    let s = observability(load_with(TABLE1, &["model=\"printed_gauss_markov\""]).unwrap());
    assert_eq!(s.cases[0].states.len(), 18);
    assert!(s.cases[0].state_set.contains(State::BY));
    assert_eq!(s.linearization_point.as_slice().len(), 18);
    let s = observability(
        load_with(
            TABLE1,
            &[
                "model=\"printed_gauss_markov\"",
                "bias_correlation_time_s=600",
            ],
        )
        .unwrap(),
    );
    assert_eq!(
        s.model,
        ModelKind::PrintedGaussMarkov {
            bias_correlation_time_s: 600.0
        }
    );
    // A state the model does not carry is unknown to it, with the model's names listed.
    let m = err(TABLE2, &["case.0.drop=[\"b_x\"]"]);
    assert!(m.contains("case.0.drop") && m.contains("b_x"), "{m}");
    let m = err(TABLE1, &["model=\"exact\""]);
    assert!(
        m.starts_with("model") && m.contains("printed_gauss_markov"),
        "{m}"
    );
    let m = err(TABLE1, &["bias_correlation_time_s=600"]);
    assert!(m.starts_with("bias_correlation_time_s"), "{m}");
    let m = err(
        TABLE1,
        &[
            "model=\"printed_gauss_markov\"",
            "bias_correlation_time_s=-1",
        ],
    );
    assert!(m.starts_with("bias_correlation_time_s"), "{m}");
    for tiny in ["1e-300", "0.5"] {
        let set = format!("bias_correlation_time_s={tiny}");
        let m = err(TABLE1, &["model=\"printed_gauss_markov\"", &set]);
        assert!(m.starts_with("bias_correlation_time_s"), "{m}");
    }
}

#[test]
fn unknown_key() {
    let m = err(TABLE1, &["observability.segment_length=3"]);
    assert!(m.contains("observability.segment_length"), "{m}");
    let m = err(&format!("{TABLE1}\nlattitude_deg = 3\n"), &[]);
    assert!(m.contains("lattitude_deg"), "{m}");
}

#[test]
fn wrong_type() {
    let m = err(TABLE1, &["latitude_deg=\"north\""]);
    assert!(m.contains("latitude_deg"), "{m}");
    let m = err(TABLE1, &["observability.segment_s=[1, 2]"]);
    assert!(m.contains("observability.segment_s"), "{m}");
}

#[test]
fn latitude_out_of_range() {
    let m = err(TABLE1, &["latitude_deg=95"]);
    assert!(m.contains("latitude_deg = 95") && m.contains("±90"), "{m}");
    let m = err(TABLE1, &["latitude_deg=nan"]);
    assert!(m.contains("latitude_deg"), "{m}");
}

#[test]
fn segment_length() {
    for bad in ["0", "-2", "nan", "inf"] {
        let m = err(TABLE1, &[&format!("observability.segment_s={bad}")]);
        assert!(m.contains("observability.segment_s"), "{bad}: {m}");
    }
}

#[test]
fn no_segment_inside_the_profile() {
    let m = err(TABLE1, &["observability.first_s=400"]);
    assert!(
        m.contains("observability.first_s") && m.contains("segment"),
        "{m}"
    );
}

#[test]
fn state_subsets() {
    let m = err(TABLE2, &["case.0.drop=[\"d_sx\", \"d_qx\"]"]);
    assert!(m.contains("case.0.drop") && m.contains("d_qx"), "{m}");
    let m = err(TABLE2, &["case.0.states=[]", "case.0.drop=[]"]);
    assert!(m.contains("case.0"), "{m}");
    let text = TABLE2.replace("drop = [\"d_sx\", \"d_ox\"]", "states = []");
    let m = err(&text, &[]);
    assert!(m.contains("case.0.states"), "{m}");
}

#[test]
fn lists_are_checked_for_duplicates_and_lengths() {
    // A state dropped twice is a mistake, not a smaller list (scheme I would keep 14).
    let m = err(TABLE2, &["case.0.drop=[\"d_sx\", \"d_sx\"]"]);
    assert!(
        m.contains("case.0.drop") && m.contains("d_sx") && m.contains("twice"),
        "{m}"
    );
    // More paper values than estimated states: the extra ones would be ignored.
    let sv = "paper_singular_values = [13.38, 13.38, 0.0953, 0.0953, 0.0035, 0.0007, 0.00069, 0.000476, 0.000308, 8.35e-6, 3.03e-6, 1.70e-8, 1.32e-8]";
    assert!(TABLE2.contains(sv));
    let text = TABLE2.replace(sv, &sv.replace("1.32e-8]", "1.32e-8, 1e-9]"));
    let m = err(&text, &[]);
    assert!(
        m.contains("case.0.paper_singular_values") && m.contains("14 values"),
        "{m}"
    );
}

const DESIGN: &str = include_str!("../../../analyses/design-360.toml");

#[test]
fn design_seeds_and_substeps_are_checked_where_read() {
    for key in ["design.seed", "design.monte_carlo_seed"] {
        let m = err(DESIGN, &[&format!("{key}=-1")]);
        assert!(m.contains(key) && m.contains("-1"), "{m}");
    }
    // Checked whether or not the Monte Carlo runs.
    let m = err(
        DESIGN,
        &["design.monte_carlo_runs=0", "design.truth_substeps=0"],
    );
    assert!(m.contains("design.truth_substeps"), "{m}");
    assert!(load_with(DESIGN, &["design.seed=0", "design.monte_carlo_seed=0"]).is_ok());
}

#[test]
fn the_key_named_is_the_one_that_is_wrong() {
    // A segment longer than the profile: segment_s is wrong (first_s defaults to it), and
    // the value is printed short.
    let m = err(TABLE1, &["observability.segment_s=1e300"]);
    assert!(
        m.contains("observability.segment_s") && m.contains("1e300"),
        "{m}"
    );
    assert!(m.len() < 300, "{m}");
    let m = err(
        TABLE1,
        &["observability.first_s=359", "observability.segment_s=2"],
    );
    assert!(
        m.contains("observability.first_s") && m.contains("358"),
        "{m}"
    );
    // A profile shorter than the default sampling interval: the profile is wrong.
    let filter = include_str!("../../../analyses/table3.toml");
    let m = err(filter, &["profile.revolutions=1e-12"]);
    assert!(
        m.starts_with("profile.revolutions = 1e-12") && m.contains("sampling interval"),
        "{m}"
    );
    let m = err(filter, &["filter.sample_interval_s=1e6"]);
    assert!(m.contains("filter.sample_interval_s"), "{m}");
}

#[test]
fn profile_that_never_turns() {
    let m = err(TABLE1, &["case.0.profile.rate_deg_s=0"]);
    assert!(
        m.contains("case.0.profile") && m.contains("revolution"),
        "{m}"
    );
    let m = err(TABLE1, &["case.0.profile.rate_deg_s=-1"]);
    assert!(m.contains("case.0.profile"), "{m}");
    let m = err(TABLE1, &["case.1.profile.acceleration_deg_s2=-0.01"]);
    assert!(m.contains("case.1.profile"), "{m}");
    let m = err(TABLE1, &["case.0.profile.revolutions=0"]);
    assert!(m.contains("case.0.profile.revolutions"), "{m}");
}

#[test]
fn profile_parameters_belong_to_their_kind() {
    let m = err(TABLE1, &["case.0.profile.period_s=10"]);
    assert!(
        m.contains("case.0.profile.period_s") && m.contains("constant"),
        "{m}"
    );
    let m = err(TABLE1, &["case.0.profile.kind=\"spiral\""]);
    assert!(m.contains("case.0.profile.kind"), "{m}");
}

#[test]
fn bad_overrides() {
    assert!(Override::parse("latitude_deg").is_err());
    assert!(Override::parse("=3").is_err());
    assert!(Override::parse("a..b=3").is_err());
    let m = err(TABLE1, &["case.7.name=x"]);
    assert!(
        m.contains("case.7.name") && m.contains("out of range"),
        "{m}"
    );
}

#[test]
fn syntax_error_names_the_line() {
    let m = err("analysis = \"observability\"\nlatitude_deg = = 3\n", &[]);
    assert!(m.contains("line 2"), "{m}");
}

/// Mutations of a valid file: replace a line's value, delete a line, duplicate a line.
fn mutate(text: &str, which: usize, kind: u8, junk: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let i = which % lines.len();
    match kind % 4 {
        0 => {
            if let Some((k, _)) = lines[i].split_once('=') {
                lines[i] = format!("{k}= {junk}");
            }
        }
        1 => {
            lines.remove(i);
        }
        2 => {
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        _ => lines[i] = junk.to_owned(),
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Any mutated paper file gives an error or a valid scenario, never a panic.
    #[test]
    fn mutated_files_never_panic(which in 0usize..200, kind in 0u8..4,
                                 junk in prop_oneof![
                                     Just("0".to_owned()), Just("-1".to_owned()), Just("nan".to_owned()),
                                     Just("1e308".to_owned()), Just("\"x\"".to_owned()), Just("[]".to_owned()),
                                     Just("{}".to_owned()), Just("inf".to_owned()), Just("-inf".to_owned()),
                                     Just("[[case]]".to_owned()), Just("[profile]".to_owned()),
                                     "[a-z_]{1,8} = [0-9.e-]{1,6}",
                                 ],
                                 file in 0usize..2) {
        let base = if file == 0 { TABLE1 } else { TABLE2 };
        let text = mutate(base, which, kind, &junk);
        match load(&text, &[], &NoFiles) {
            Ok(Analysis::Observability(s)) => {
                prop_assert!(!s.cases.is_empty());
                for c in &s.cases {
                    prop_assert!(c.profile.end_s > 0.0 && c.profile.end_s.is_finite());
                    prop_assert!(!c.segment_starts_s.is_empty());
                    prop_assert!(!c.states.is_empty());
                }
            }
            Ok(other) => prop_assert!(false, "a mutated observability file became {}", other.kind()),
            Err(e) => prop_assert!(!e.to_string().contains('\n')),
        }
    }

    /// Random text never panics the loader.
    #[test]
    fn random_text_never_panics(text in "\\PC{0,200}") {
        let _ = load(&text, &[], &NoFiles);
    }

    /// Random overrides never panic.
    #[test]
    fn random_overrides_never_panic(key in "[a-z_.0-9]{1,30}", value in "\\PC{0,20}") {
        if let Ok(o) = Override::parse(&format!("{key}={value}")) {
            let _ = load(TABLE1, &[o], &NoFiles);
        }
    }
}

/// The paper's file without its `model` line.
fn without_model(text: &str) -> String {
    text.lines()
        .filter(|l| !l.starts_with("model ="))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_file_that_names_no_model_runs_under_levelled() {
    use alignlab_model::ModelKind;
    use alignlab_scenario::{DEFAULT_MODEL, names_model};
    assert_eq!(DEFAULT_MODEL, "levelled");
    let bare = without_model(TABLE1);
    assert!(!names_model(&bare, &[]).unwrap());
    assert_eq!(
        observability(load_with(&bare, &[]).unwrap()).model,
        ModelKind::Levelled
    );
    // The paper's file names its model; an override names one too.
    assert!(names_model(TABLE1, &[]).unwrap());
    let set = [Override::parse("model=caged").unwrap()];
    assert!(names_model(&bare, &set).unwrap());
    assert_eq!(
        observability(load_with(&bare, &["model=caged"]).unwrap()).model,
        ModelKind::Caged
    );
}

#[test]
fn filter_and_subsets_take_a_target_and_the_others_refuse_it() {
    use alignlab_model::{NamedTarget, Target};
    const TABLE3: &str = include_str!("../../../analyses/table3.toml");
    const SUBSETS: &str = include_str!("../../../analyses/subsets.toml");
    match load_with(TABLE3, &["target=gyro_azimuth"]).unwrap() {
        Analysis::Filter(s) => assert_eq!(s.target, Target::named(NamedTarget::GyroAzimuth)),
        other => panic!("expected a filter analysis, got {}", other.kind()),
    }
    match load_with(TABLE3, &[]).unwrap() {
        Analysis::Filter(s) => assert_eq!(s.target, Target::default()),
        other => panic!("expected a filter analysis, got {}", other.kind()),
    }
    match load_with(SUBSETS, &["target=phi_y + d_ox"]).unwrap() {
        Analysis::Subsets(s) => {
            assert_eq!(s.filter.target.name, "phi_y + d_ox");
            assert_eq!(s.filter.target.terms.len(), 2);
        }
        other => panic!("expected a subsets analysis, got {}", other.kind()),
    }
    let msg = err(TABLE1, &["target=gyro_azimuth"]);
    assert!(msg.contains("target"), "{msg}");
    let msg = err(TABLE3, &["target=phi_y + k_x"]);
    assert!(msg.contains("target"), "{msg}");
}

/// The level loop's time constant: taken by `level_loop` only, in its documented range, and
/// a bad value refused naming the key.
#[test]
fn the_loop_time_constant_is_checked() {
    use alignlab_model::ModelKind;
    let s = observability(
        load_with(
            TABLE1,
            &["model=\"level_loop\"", "loop_time_constant_s=2.5"],
        )
        .unwrap(),
    );
    assert_eq!(s.model, ModelKind::level_loop(2.5).unwrap());
    assert_eq!(s.cases[0].states.len(), 17);
    for bad in ["0", "-1", "1e-4", "1e13", "nan", "inf"] {
        let set = format!("loop_time_constant_s={bad}");
        let m = err(TABLE1, &["model=\"level_loop\"", &set]);
        assert!(m.starts_with("loop_time_constant_s"), "{bad}: {m}");
    }
    let m = err(TABLE1, &["model=\"caged\"", "loop_time_constant_s=10"]);
    assert!(
        m.starts_with("loop_time_constant_s") && m.contains("level_loop"),
        "{m}"
    );
    let m = err(
        TABLE1,
        &["model=\"level_loop\"", "bias_correlation_time_s=600"],
    );
    assert!(m.starts_with("bias_correlation_time_s"), "{m}");
}
