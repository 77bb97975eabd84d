//! The `[sensitivity]` section: defaults, field units → SI, and keyed one-line errors.

use alignlab_model::printed::STATES;
use alignlab_model::units::{ARCSEC, DEG, DEG_PER_H, PPM};
use alignlab_model::{State, StateValues};
use alignlab_scenario::{Analysis, NoFiles, Override, ScenarioError, SensitivityScenario, load};
use alignlab_sensitivity::{CharacteristicNorm, DEFAULT_SUBSTEPS, WindowEnd, default_prior_sigma};

const FIGS: &str = include_str!("../../../analyses/figs2-6.toml");

/// Scheme II with an empty `[sensitivity]`: every value defaulted.
const MINIMAL: &str = r#"
analysis = "sensitivity"
latitude_deg = 45.0
[profile]
kind = "ramp"
initial_rate_deg_s = 0.5
acceleration_deg_s2 = 0.002777777777777778
[sensitivity]
"#;

fn load_with(text: &str, set: &[&str]) -> Result<Analysis, ScenarioError> {
    let overrides: Vec<Override> = set.iter().map(|s| Override::parse(s).unwrap()).collect();
    load(text, &overrides, &NoFiles)
}

fn sensitivity(text: &str, set: &[&str]) -> SensitivityScenario {
    match load_with(text, set).expect("loads") {
        Analysis::Sensitivity(s) => *s,
        other => panic!("expected a sensitivity analysis, got {}", other.kind()),
    }
}

/// The error message, checked to be one line that names `key`.
fn err(text: &str, set: &[&str], key: &str) -> String {
    let msg = load_with(text, set)
        .expect_err("expected an error")
        .to_string();
    assert!(!msg.contains('\n'), "not one line: {msg}");
    assert!(msg.contains(key), "{msg} does not name {key}");
    msg
}

#[test]
fn defaults_are_the_libraries() {
    let s = sensitivity(MINIMAL, &[]);
    assert_eq!(s.sample_interval_s, 1.0);
    assert_eq!(s.window_start_s, 0.0);
    // One revolution of scheme II ends at 360 s (the revolution search is exact to 1e-9 s).
    assert!((s.window_end_s - 360.0).abs() < 1e-9, "{}", s.window_end_s);
    assert_eq!(s.window_revolutions, Some(1.0));
    assert_eq!(s.substeps, DEFAULT_SUBSTEPS);
    assert_eq!(s.norm, CharacteristicNorm::SampleSum);
    assert_eq!(s.nominal, StateValues::zeros(&STATES));
    assert_eq!(
        s.prior_sigma,
        StateValues::new(&STATES, default_prior_sigma(&STATES)).unwrap()
    );
    assert!(s.paper_high.is_empty() && s.paper_low.is_empty());
    let c = s.config();
    assert_eq!(c.window.end, WindowEnd::AtTime(s.window_end_s));
}

#[test]
fn the_paper_file_loads_with_its_statements() {
    let s = sensitivity(FIGS, &[]);
    assert_eq!(
        s.paper_high_states(),
        [State::Kg0X, State::DSx, State::KY, State::Kg0Z, State::DOz]
    );
    assert_eq!(s.paper_low_states(), [State::DOx, State::DSz]);
    // The file states every prior in display units: φy 1°, the other angles 1′, scale
    // factors 100 ppm, biases 0.1 °/h (a coarse-levelled navigation-grade platform).
    for (st, ours) in s.prior_sigma.iter() {
        let stated = match st {
            State::PhiY => DEG,
            _ => match st.kind() {
                alignlab_model::StateKind::ScaleFactor => 100.0 * PPM,
                alignlab_model::StateKind::Bias => 0.1 * DEG_PER_H,
                _ => 60.0 * ARCSEC,
            },
        };
        assert!(
            (ours / stated - 1.0).abs() < 1e-12,
            "{}: {ours} vs {stated}",
            st.name()
        );
    }
}

#[test]
fn display_units_become_si() {
    let s = sensitivity(
        MINIMAL,
        &[
            "sensitivity.nominal.phi_y=36",
            "sensitivity.nominal.k_y=50",
            "sensitivity.nominal.kg0_x=0.01",
            "sensitivity.prior_sigma.d_ox=10",
        ],
    );
    assert_eq!(s.nominal.get(State::PhiY).unwrap(), 36.0 * ARCSEC);
    assert_eq!(s.nominal.get(State::KY).unwrap(), 50.0 * PPM);
    assert_eq!(s.nominal.get(State::Kg0X).unwrap(), 0.01 * DEG_PER_H);
    assert_eq!(s.prior_sigma.get(State::DOx).unwrap(), 10.0 * ARCSEC);
    // Unnamed priors keep their defaults.
    assert_eq!(s.prior_sigma.get(State::PhiY).unwrap(), DEG);
}

#[test]
fn the_window_can_end_at_a_time_or_after_revolutions() {
    let s = sensitivity(MINIMAL, &["sensitivity.window_end_s=100.5"]);
    assert_eq!(s.window_end_s, 100.5);
    assert_eq!(s.window_revolutions, None);
    // Half a revolution of scheme II: 0.5 t + t²/720 = 180° → t = 180(√5 − 1) s.
    let s = sensitivity(MINIMAL, &["sensitivity.window_revolutions=0.5"]);
    let t = 180.0 * (5.0_f64.sqrt() - 1.0);
    assert!(
        (s.window_end_s - t).abs() < 1e-6,
        "{} vs {t}",
        s.window_end_s
    );
    let s = sensitivity(MINIMAL, &["sensitivity.norm=\"time_weighted\""]);
    assert_eq!(s.norm, CharacteristicNorm::TimeWeighted);
}

#[test]
fn bad_values_name_their_key() {
    for (set, key) in [
        (
            "sensitivity.sample_interval_s=0",
            "sensitivity.sample_interval_s",
        ),
        (
            "sensitivity.sample_interval_s=-1",
            "sensitivity.sample_interval_s",
        ),
        (
            "sensitivity.sample_interval_s=nan",
            "sensitivity.sample_interval_s",
        ),
        (
            "sensitivity.sample_interval_s=1000",
            "sensitivity.sample_interval_s",
        ),
        (
            "sensitivity.window_start_s=-1",
            "sensitivity.window_start_s",
        ),
        (
            "sensitivity.window_start_s=400",
            "sensitivity.window_start_s",
        ),
        ("sensitivity.window_end_s=inf", "sensitivity.window_end_s"),
        (
            "sensitivity.window_revolutions=0",
            "sensitivity.window_revolutions",
        ),
        (
            "sensitivity.window_revolutions=1000",
            "sensitivity.window_revolutions",
        ),
        ("sensitivity.substeps=0", "sensitivity.substeps"),
        ("sensitivity.substeps=-3", "sensitivity.substeps"),
        ("sensitivity.norm=\"l2\"", "sensitivity.norm"),
        ("sensitivity.nominal.phi_q=1", "sensitivity.nominal.phi_q"),
        ("sensitivity.nominal.k_x=inf", "sensitivity.nominal.k_x"),
        (
            "sensitivity.prior_sigma.k_x=-1",
            "sensitivity.prior_sigma.k_x",
        ),
        (
            "sensitivity.paper_high=[\"k_y\", \"k_y\"]",
            "sensitivity.paper_high.1",
        ),
        (
            "sensitivity.paper_low=[\"d_qq\"]",
            "sensitivity.paper_low.0",
        ),
        ("sensitivity.window_length=3", "sensitivity.window_length"),
    ] {
        err(MINIMAL, &[set], key);
    }
    // The former spelling of the interval key is refused with the new one.
    let msg = err(
        MINIMAL,
        &["sensitivity.sampling_interval_s=1"],
        "sensitivity.sampling_interval_s",
    );
    assert!(msg.contains("sensitivity.sample_interval_s"), "{msg}");
    // An inverted window names the end that was given.
    err(
        MINIMAL,
        &[
            "sensitivity.window_start_s=200",
            "sensitivity.window_end_s=100",
        ],
        "sensitivity.window_end_s",
    );
    // Both ends at once is ambiguous.
    err(
        FIGS,
        &["sensitivity.window_end_s=100"],
        "window_revolutions",
    );
}

#[test]
fn a_profile_is_required() {
    let text = "analysis = \"sensitivity\"\nlatitude_deg = 45.0\n[sensitivity]\n";
    err(text, &[], "profile");
}
