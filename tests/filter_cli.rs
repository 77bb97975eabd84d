//! End-to-end tests of `alignlab filter` (Table 3, Figs. 7-11). Debug builds run the filter
//! unoptimised, so every run here uses one or two Monte Carlo runs.

mod common;
use common::{alignlab, stderr, temp_dir};

use std::path::{Path, PathBuf};
use std::process::Output;

fn table3() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("analyses/table3.toml")
}

/// A small analysis: the paper's profile, two schemes, everything else defaulted.
fn small_file(dir: &Path, filter_body: &str) -> PathBuf {
    let text = format!(
        "analysis = \"filter\"\nmodel = \"printed\"\nlatitude_deg = 45.0\n\n[profile]\nkind = \"ramp\"\ninitial_rate_deg_s = 0.5\nacceleration_deg_s2 = 0.002777777777777778\n\n[filter]\n{filter_body}\n"
    );
    let path = dir.join("small.toml");
    std::fs::write(&path, text).expect("write analysis");
    path
}

fn assert_bad_input(o: &Output, key: &str) {
    let err = stderr(o);
    assert_eq!(
        o.status.code(),
        Some(2),
        "exit status 2 for bad input; stderr: {err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "one-line error: {err}");
    assert!(err.contains(key), "the error names {key}: {err}");
}

#[test]
fn prints_the_four_schemes_and_the_gyro_axes_premise() {
    let o = alignlab(&["filter", table3().to_str().unwrap(), "--runs", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    for scheme in [
        "Scheme II ",
        "Scheme III ",
        "Scheme IV ",
        "Scheme V ",
        "Scheme III, platform truth (mismatch diagnostic)",
    ] {
        assert!(text.contains(scheme), "{scheme} missing from:\n{text}");
    }
    for col in ["single", "MC RMS", "filter σ", "bound σ", "paper", "NEES"] {
        assert!(text.contains(col), "column {col} missing");
    }
    // The paper's Table 3 value for scheme II's φy is shown beside ours.
    assert!(text.contains("25.45"), "paper value shown:\n{text}");
}

#[test]
fn json_has_the_documented_keys_in_si_and_is_deterministic() {
    let file = table3();
    let run = || alignlab(&["filter", file.to_str().unwrap(), "--json", "--runs", "2"]);
    let (a, b) = (run(), run());
    assert!(a.status.success(), "{}", stderr(&a));
    assert_eq!(a.stdout, b.stdout, "two runs give identical JSON");
    let v: serde_json::Value = serde_json::from_slice(&a.stdout).expect("one JSON document");
    assert_eq!(v["analysis"], "filter");
    let sc = &v["scenario"];
    assert_eq!(sc["latitude_deg"], 45.0);
    assert_eq!(sc["sample_interval_s"], 1.0);
    assert_eq!(sc["monte_carlo"]["runs"], 2, "--runs overrides the file");
    // 0.01 °/h in rad/s, to 1e-12 relative.
    let noise = sc["noise_sigma"].as_f64().unwrap();
    assert!(
        (noise / (0.01_f64.to_radians() / 3600.0) - 1.0).abs() < 1e-12,
        "{noise}"
    );
    // φy prior 1σ of 3600″ = 1° in rad.
    let p = sc["prior_sigma"]["phi_y"].as_f64().unwrap();
    assert!((p / 1f64.to_radians() - 1.0).abs() < 1e-12, "{p}");
    assert_eq!(sc["truth"].as_object().unwrap().len(), 15);
    assert!(sc["profile"]["end_s"].as_f64().unwrap() > 359.0);
    let schemes = v["schemes"].as_array().unwrap();
    let names: Vec<&str> = schemes
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "II",
            "III",
            "IV",
            "V",
            "III, platform truth (mismatch diagnostic)"
        ]
    );
    for s in schemes {
        for key in [
            "states",
            "single_run_error",
            "mc_rms",
            "mc_mean",
            "mc_std",
            "filter_sigma",
            "bound",
            "nees",
            "consider",
            "variance_reduction",
            "linear_prediction",
            "paper_error",
            "transport_frame",
        ] {
            assert!(s.get(key).is_some(), "scheme {} lacks {key}", s["name"]);
        }
        let n_states = s["states"].as_array().unwrap().len();
        assert_eq!(s["mc_rms"].as_object().unwrap().len(), n_states);
        // SI: a final φx error is well under a milliradian (our worst is ~80″ = 4e-4 rad).
        let e = s["mc_rms"]["phi_x"].as_f64().unwrap();
        assert!(e.is_finite() && e < 1e-3, "{e}");
    }
    assert_eq!(schemes[0]["states"].as_array().unwrap().len(), 15);
    assert_eq!(schemes[1]["states"].as_array().unwrap().len(), 12);
    assert_eq!(schemes[3]["states"].as_array().unwrap().len(), 13);
    // Table 3 of the paper, scheme II φy: 25.4548″ in rad.
    let paper = schemes[0]["paper_error"]["phi_y"].as_f64().unwrap();
    assert!((paper / (25.4548_f64 / 3600.0).to_radians() - 1.0).abs() < 1e-12);
}

#[test]
fn out_writes_figs_7_to_11() {
    let dir = temp_dir("figs");
    let o = alignlab(&[
        "filter",
        table3().to_str().unwrap(),
        "--runs",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for n in 7..=11 {
        for ext in ["png", "svg"] {
            let p = dir.join(format!("fig{n}.{ext}"));
            let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} written ({len} bytes)", p.display());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_exit_2_with_a_one_line_keyed_error() {
    let dir = temp_dir("bad");
    let cases: [(&str, &str); 6] = [
        ("noise_sigma_deg_h = 0.0", "filter.noise_sigma_deg_h"),
        ("sample_interval_s = -1.0", "filter.sample_interval_s"),
        ("prior_sigma = { phi_y = 0.0 }", "filter.prior_sigma.phi_y"),
        ("truth = { phi_w = 1.0 }", "filter.truth.phi_w"),
        ("truth = { phi_x = nan }", "filter.truth.phi_x"),
        (
            "[[filter.scheme]]\nname = \"IV\"\ndrop = [\"d_sx\", \"d_ox\", \"d_oz\"]\ncompensate = { d_sx = \"II\" }",
            "filter.scheme.0.compensate.d_sx",
        ),
    ];
    for (body, key) in cases {
        let file = small_file(&dir, body);
        let o = alignlab(&["filter", file.to_str().unwrap(), "--runs", "1"]);
        assert_bad_input(&o, key);
    }
    // --runs 0 and a --set of an unknown scheme state are bad input too.
    let file = small_file(&dir, "");
    let o = alignlab(&["filter", file.to_str().unwrap(), "--runs", "0"]);
    assert_bad_input(&o, "--runs");
    let o = alignlab(&[
        "filter",
        file.to_str().unwrap(),
        "--set",
        "filter.monte_carlo.runs=-3",
    ]);
    assert_bad_input(&o, "filter.monte_carlo.runs");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_non_filter_file_is_refused_with_exit_2() {
    let table1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("analyses/table1.toml");
    let o = alignlab(&["filter", table1.to_str().unwrap()]);
    assert_bad_input(&o, "analysis = \"observability\"");
}
