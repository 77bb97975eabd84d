//! The `[filter]` section: defaults, units, schemes and keyed validation errors.

use alignlab_filter::{HeldValue, SchemeFrame, TransportFrame};
use alignlab_model::State;
use alignlab_model::units::{ARCSEC, DEG, DEG_PER_H, PPM};
use alignlab_scenario::{Analysis, FilterScenario, NoFiles, Override, ScenarioError, load};

const HEAD: &str = "analysis = \"filter\"\nlatitude_deg = 45.0\n[profile]\nkind = \"ramp\"\ninitial_rate_deg_s = 0.5\nacceleration_deg_s2 = 0.002777777777777778\n";

fn resolve(body: &str) -> Result<FilterScenario, ScenarioError> {
    match load(&format!("{HEAD}[filter]\n{body}\n"), &[], &NoFiles)? {
        Analysis::Filter(s) => Ok(*s),
        other => panic!("expected a filter analysis, got {}", other.kind()),
    }
}

fn key_of(e: &ScenarioError) -> &str {
    e.key().unwrap_or("")
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

#[test]
fn defaults_are_the_papers_settings_and_schemes() {
    let s = resolve("").unwrap();
    assert!(
        rel(s.duration_s, 360.0) < 1e-9,
        "one revolution: {}",
        s.duration_s
    );
    assert_eq!(s.sample_interval_s, 1.0);
    assert!(rel(s.noise_sigma, 0.01 * DEG_PER_H) < 1e-12);
    assert_eq!(s.transport_frame, TransportFrame::Platform);
    assert_eq!(s.monte_carlo.runs, 200);
    assert_eq!(s.monte_carlo.seed, 20_180_104);
    let names: Vec<&str> = s.schemes.iter().map(|x| x.scheme.name.as_str()).collect();
    assert_eq!(names, ["II", "III", "IV", "V"]);
    let iv = &s.schemes[2].scheme;
    assert_eq!(
        iv.held_value(State::DSx),
        HeldValue::FromScheme("II".into())
    );
    assert_eq!(s.schemes[1].scheme.frame, SchemeFrame::GyroAxes);
    // The paper's Table 3, scheme II φy, in rad.
    let p = s.schemes[0].paper_error.get("phi_y").unwrap();
    assert!(rel(p, 25.4548 * ARCSEC) < 1e-12);
    assert_eq!(
        s.groups(),
        vec![(TransportFrame::Platform, vec![0, 1, 2, 3])]
    );
}

#[test]
fn display_units_become_si() {
    let s = resolve(
        "noise_sigma_deg_h = 0.02\ntruth = { phi_y = 600, k_y = 100, kg0_z = 0.5, d_ox = 30 }\nprior_sigma = { phi_y = 7200 }\nprocess_noise = { kg0_x = 0.001 }",
    )
    .unwrap();
    assert!(rel(s.noise_sigma, 0.02 * DEG_PER_H) < 1e-12);
    assert!(rel(s.truth.get(State::PhiY).unwrap(), 600.0 * ARCSEC) < 1e-12);
    assert!(rel(s.truth.get(State::KY).unwrap(), 100.0 * PPM) < 1e-12);
    assert!(rel(s.truth.get(State::Kg0Z).unwrap(), 0.5 * DEG_PER_H) < 1e-12);
    assert!(rel(s.truth.get(State::DOx).unwrap(), 30.0 * ARCSEC) < 1e-12);
    assert!(rel(s.prior_sigma.get(State::PhiY).unwrap(), 2.0 * DEG) < 1e-12);
    // √PSD in °/h/√s → PSD in (rad/s)²/s.
    let q = s.process_noise_psd.get(State::Kg0X).unwrap();
    assert!(rel(q, (0.001 * DEG_PER_H).powi(2)) < 1e-12);
    // Unlisted states keep the filter crate's defaults.
    let d = alignlab_filter::FilterSetup::default();
    assert_eq!(s.truth.get(State::PhiX).unwrap(), d.truth[0]);
    let sim = s.simulation(TransportFrame::GyroAxes);
    assert_eq!(sim.transport_frame, TransportFrame::GyroAxes);
    assert_eq!(sim.truth, s.truth.as_slice());
    sim.validate().unwrap();
}

#[test]
fn schemes_from_the_file_with_premises_and_compensation() {
    let s = resolve(
        r#"
[[filter.scheme]]
name = "A"
[[filter.scheme]]
name = "B"
drop = ["d_sx", "d_ox", "d_oz"]
compensate = { d_sx = "A" }
held = { d_ox = 60 }
paper_error = { phi_y = 7.0 }
[[filter.scheme]]
name = "C"
states = ["phi_x", "phi_y", "phi_z", "kg0_x", "kg0_y", "kg0_z"]
frame = "gyro_axes"
transport_frame = "gyro_axes"
"#,
    )
    .unwrap();
    assert_eq!(s.schemes.len(), 3);
    let b = &s.schemes[1].scheme;
    assert_eq!(b.estimated.len(), 12);
    assert_eq!(b.held_value(State::DSx), HeldValue::FromScheme("A".into()));
    assert_eq!(b.held_value(State::DOx), HeldValue::Value(60.0 * ARCSEC));
    assert_eq!(b.held_value(State::DOz), HeldValue::Zero);
    assert_eq!(s.schemes[1].paper_error.0.len(), 1);
    assert_eq!(s.schemes[2].transport_frame, TransportFrame::GyroAxes);
    assert_eq!(
        s.groups(),
        vec![
            (TransportFrame::Platform, vec![0, 1]),
            (TransportFrame::GyroAxes, vec![2])
        ]
    );
}

#[test]
fn bad_values_name_their_key() {
    let cases: &[(&str, &str)] = &[
        ("noise_sigma_deg_h = 0.0", "filter.noise_sigma_deg_h"),
        ("noise_sigma_deg_h = -0.01", "filter.noise_sigma_deg_h"),
        ("sample_interval_s = 0.0", "filter.sample_interval_s"),
        ("sample_interval_s = nan", "filter.sample_interval_s"),
        ("sample_interval_s = 400.0", "filter.sample_interval_s"),
        ("duration_s = -1.0", "filter.duration_s"),
        ("prior_sigma = { phi_y = 0.0 }", "filter.prior_sigma.phi_y"),
        ("prior_sigma = { k_x = -1.0 }", "filter.prior_sigma.k_x"),
        ("prior_sigma = { k_x = nan }", "filter.prior_sigma.k_x"),
        ("truth = { phi_q = 1.0 }", "filter.truth.phi_q"),
        ("truth = { d_ox = inf }", "filter.truth.d_ox"),
        ("prior_mean = { kg0_y = nan }", "filter.prior_mean.kg0_y"),
        ("process_noise = { k_y = -1.0 }", "filter.process_noise.k_y"),
        ("truth_substeps = 0", "filter.truth_substeps"),
        ("filter_substeps = 100000", "filter.filter_substeps"),
        ("transport_frame = \"sideways\"", "filter.transport_frame"),
        ("unknown_key = 1", "filter"),
        ("[filter.monte_carlo]\nruns = 0", "filter.monte_carlo.runs"),
        ("[filter.monte_carlo]\nseed = -1", "filter.monte_carlo.seed"),
        (
            "[[filter.scheme]]\nname = \"IV\"\ndrop = [\"d_sx\"]\ncompensate = { d_sx = \"II\" }",
            "filter.scheme.0.compensate.d_sx",
        ),
        (
            "[[filter.scheme]]\nname = \"II\"\n[[filter.scheme]]\nname = \"IV\"\ndrop = [\"d_sx\"]\nframe = \"gyro_axes\"\ncompensate = { d_sx = \"II\" }",
            "filter.scheme.1.compensate.d_sx",
        ),
        (
            "[[filter.scheme]]\nname = \"II\"\n[[filter.scheme]]\nname = \"II\"",
            "filter.scheme.1.name",
        ),
        (
            "[[filter.scheme]]\nname = \"X\"\nheld = { phi_x = 1.0 }",
            "filter.scheme.0.held.phi_x",
        ),
        (
            "[[filter.scheme]]\nname = \"X\"\nstates = [\"phi_x\", \"nope\"]",
            "filter.scheme.0.states",
        ),
        (
            "[[filter.scheme]]\nname = \"X\"\ndrop = [\"d_sy\"]\nheld = { d_sy = nan }",
            "filter.scheme.0.held.d_sy",
        ),
    ];
    for (body, key) in cases {
        let e = resolve(body).expect_err(body);
        assert!(
            key_of(&e).starts_with(key),
            "{body}: expected key {key}, got {e}"
        );
        assert_eq!(e.to_string().lines().count(), 1, "one line: {e}");
    }
}

#[test]
fn set_overrides_reach_the_section() {
    let text = format!("{HEAD}[filter]\n");
    let o = Override::parse("filter.noise_sigma_deg_h=0.05").unwrap();
    let Analysis::Filter(s) = load(&text, &[o], &NoFiles).unwrap() else {
        panic!("filter analysis");
    };
    assert!(rel(s.noise_sigma, 0.05 * DEG_PER_H) < 1e-12);
}

#[test]
fn a_profile_is_required() {
    let e = load(
        "analysis = \"filter\"\nlatitude_deg = 45.0\n[filter]\n",
        &[],
        &NoFiles,
    )
    .unwrap_err();
    assert_eq!(key_of(&e), "profile");
}

/// `[filter.noise]`: a data sheet's densities, converted once to SI; the paper's σ-at-Δt form
/// is the same density; both forms at once, or a bias instability on a model without bias
/// states, are refused naming the key.
#[test]
fn the_noise_table_is_a_data_sheet() {
    use alignlab_model::noise::{DEG_PER_H_PER_RT_H, DEG_PER_RT_H};
    // 0.01 °/h at 4 s is 0.02/60 °/√h.
    let s = resolve("sample_interval_s = 4.0\nnoise_sigma_deg_h = 0.01").unwrap();
    assert!(rel(s.noise.angle_random_walk(), 0.02 / 60.0 * DEG_PER_RT_H) < 1e-12);
    assert!(rel(s.noise_sigma, 0.01 * DEG_PER_H) < 1e-15);
    let d = resolve("sample_interval_s = 4.0\n[filter.noise]\narw_deg_rt_h = 0.003").unwrap();
    assert!(rel(d.noise_sigma, 0.003 * DEG_PER_RT_H / 2.0) < 1e-12);
    assert!(!d.noise.drives_states());

    let gm = format!(
        "{}model = \"printed_gauss_markov\"\nbias_correlation_time_s = 600.0\n[filter]\n[filter.noise]\narw_deg_rt_h = 0.002\nbias_instability_deg_h = 0.01\nrrw_deg_h_rt_h = 0.001\n",
        HEAD.replace("[profile]", "").replace("kind = \"ramp\"\ninitial_rate_deg_s = 0.5\nacceleration_deg_s2 = 0.002777777777777778\n", "")
    ) + "[profile]\nkind = \"ramp\"\ninitial_rate_deg_s = 0.5\nacceleration_deg_s2 = 0.002777777777777778\n";
    let Analysis::Filter(g) = load(&gm, &[], &NoFiles).unwrap() else {
        panic!("a filter analysis")
    };
    let b = g.noise.bias_instability().unwrap();
    assert!(rel(b.sigma(), 0.01 * DEG_PER_H) < 1e-12);
    assert_eq!(b.correlation_time(), 600.0);
    assert!(
        rel(
            g.noise.rate_random_walk().unwrap(),
            0.001 * DEG_PER_H_PER_RT_H
        ) < 1e-12
    );
    // The bias states' prior is the stationary 1σ unless stated.
    assert!(rel(g.prior_sigma.get(State::BY).unwrap(), 0.01 * DEG_PER_H) < 1e-12);
    assert!(g.simulation(TransportFrame::Platform).has_process_noise());

    for (body, key) in [
        (
            "noise_sigma_deg_h = 0.01\n[filter.noise]\narw_deg_rt_h = 0.001",
            "filter.noise.arw_deg_rt_h",
        ),
        (
            "[filter.noise]\narw_deg_rt_h = -0.001",
            "filter.noise.arw_deg_rt_h",
        ),
        (
            "[filter.noise]\narw_deg_rt_h = nan",
            "filter.noise.arw_deg_rt_h",
        ),
        (
            "[filter.noise]\nbias_instability_deg_h = 0.01",
            "filter.noise.bias_instability_deg_h",
        ),
        (
            "[filter.noise]\nrrw_deg_h_rt_h = 0.0",
            "filter.noise.rrw_deg_h_rt_h",
        ),
        ("[filter.noise]\nwhite = 1", "filter.noise.white"),
    ] {
        let e = resolve(body).unwrap_err();
        assert_eq!(key_of(&e), key, "{body}: {e}");
    }
}
