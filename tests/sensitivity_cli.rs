//! End-to-end tests of `alignlab sensitivity`: the ranking table, the JSON document, the
//! figures, and bad input (exit status 2, one line naming the key).

mod common;
use common::{alignlab, temp_dir};

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

fn analysis_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("analyses/figs2-6.toml")
}

fn run(args: &[&str]) -> Output {
    let mut all = vec!["sensitivity"];
    all.extend_from_slice(args);
    alignlab(&all)
}

fn run_file(file: &Path, extra: &[&str]) -> Output {
    let mut args = vec![file.to_str().expect("UTF-8 path")];
    args.extend_from_slice(extra);
    run(&args)
}

/// The analysis file with `from` replaced by `to`, written to a temp file.
fn edited(name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(analysis_file()).expect("analysis file");
    assert!(text.contains(from), "the analysis file has no {from:?}");
    let path = temp_dir(name).join("edited.toml");
    std::fs::write(&path, text.replace(from, to)).expect("write temp file");
    path
}

#[test]
fn the_table_ranks_the_x_and_z_biases_first() {
    let out = run_file(&analysis_file(), &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).expect("UTF-8");
    // Ranking rows start with the rank; the state's ASCII name is in parentheses.
    let ranked: Vec<(usize, String)> = stdout
        .lines()
        .filter_map(|l| {
            let mut words = l.split_whitespace();
            let rank = words.next()?.parse::<usize>().ok()?;
            let _symbol = words.next()?;
            let name = words.next()?.trim_matches(['(', ')']).to_owned();
            Some((rank, name))
        })
        .collect();
    assert_eq!(ranked.len(), 15, "{stdout}");
    assert_eq!(ranked[0], (1, "kg0_x".to_owned()), "{stdout}");
    assert_eq!(ranked[1], (2, "kg0_z".to_owned()), "{stdout}");
    assert_eq!(ranked[14].1, "d_oy", "{stdout}");
    assert!(stdout.contains("step 0.5 s"), "{stdout}");
    assert!(stdout.contains("halved-step check"), "{stdout}");
}

#[test]
fn json_has_the_documented_keys_in_si() {
    let out = run_file(&analysis_file(), &["--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).expect("one JSON document");
    assert_eq!(v["analysis"], "sensitivity");
    let times = v["times_s"].as_array().expect("times_s");
    assert_eq!(times.len(), 361);
    assert_eq!(times[360].as_f64(), Some(360.0));
    for key in [
        "output_sensitivity",
        "characteristic",
        "nominal",
        "prior_sigma",
    ] {
        let m = v[key]
            .as_object()
            .unwrap_or_else(|| panic!("{key} is a map"));
        assert_eq!(m.len(), 15, "{key}");
    }
    for key in ["nominal", "prior_sigma"] {
        assert_eq!(v["scenario"][key].as_object().map(|m| m.len()), Some(15));
    }
    for curves in v["output_sensitivity"].as_object().unwrap().values() {
        assert_eq!(curves["dIx"].as_array().map(Vec::len), Some(361));
        assert_eq!(curves["dIz"].as_array().map(Vec::len), Some(361));
    }
    for key in ["raw", "scaled"] {
        assert_eq!(v["ranking"][key].as_array().map(Vec::len), Some(15));
    }
    assert_eq!(v["ranking"]["raw"][0], "kg0_x");
    let s = &v["scenario"];
    assert_eq!(s["latitude_deg"].as_f64(), Some(45.0));
    assert_eq!(s["sample_interval_s"].as_f64(), Some(1.0));
    assert_eq!(s["window_start_s"].as_f64(), Some(0.0));
    assert!((s["window_end_s"].as_f64().unwrap() - 360.0).abs() < 1e-9);
    // SI: the file's priors are 1° and 0.1 °/h; the JSON has rad and rad/s (to 1e-15 rel.).
    let deg = std::f64::consts::PI / 180.0;
    let phi_y = s["prior_sigma"]["phi_y"].as_f64().unwrap();
    assert!((phi_y / deg - 1.0).abs() < 1e-15, "{phi_y}");
    let kg0 = v["prior_sigma"]["kg0_x"].as_f64().unwrap();
    assert!((kg0 / (0.1 * deg / 3600.0) - 1.0).abs() < 1e-15, "{kg0}");
    // ∂ΔIx/∂kg0x = 1 at every sample (Eq. 14 at X₀ = 0), so C = √361 = 19 exactly (to
    // round-off of 361 squares).
    let c = v["characteristic"]["kg0_x"]["raw"].as_f64().unwrap();
    assert!((c - 19.0).abs() < 1e-12, "{c}");
    // ∂ΔIx/∂Δsx = V = ω(t) + Ω sin L at X₀ = 0 (Eq. 14), in rad/s per rad: at t = 360 s,
    // ω = 1.5 °/s. RK4 is not involved (Δsx enters ΔIx directly), so 1e-12 relative.
    let d_sx = v["output_sensitivity"]["d_sx"]["dIx"][360]
        .as_f64()
        .unwrap();
    let expected = 1.5 * deg + 7.292115e-5 * (45.0 * deg).sin();
    assert!(
        (d_sx / expected - 1.0).abs() < 1e-12,
        "{d_sx} vs {expected}"
    );
}

#[test]
fn out_writes_the_five_figures_and_the_ranking() {
    let dir = temp_dir("figures");
    let out = run_file(&analysis_file(), &["--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for stem in [
        "fig2",
        "fig3",
        "fig4",
        "fig5",
        "fig6",
        "sensitivity_ranking",
    ] {
        let png = std::fs::read(dir.join(format!("{stem}.png"))).expect("PNG written");
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{stem}.png is a PNG");
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).expect("SVG written");
        assert!(svg.contains("<svg"), "{stem}.svg is an SVG");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Exit status 2 and one line on stderr that names `key`.
fn assert_bad_input(out: &Output, key: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains(key), "{stderr} does not name {key}");
    assert!(out.stdout.is_empty());
}

#[test]
fn a_zero_sampling_interval_is_bad_input() {
    let out = run_file(
        &analysis_file(),
        &["--set", "sensitivity.sample_interval_s=0"],
    );
    assert_bad_input(&out, "sensitivity.sample_interval_s");
}

#[test]
fn an_unknown_state_in_the_nominal_point_is_bad_input() {
    let file = edited("unknown", "nominal = {}", "nominal = { phi_q = 3.0 }");
    assert_bad_input(&run_file(&file, &[]), "sensitivity.nominal.phi_q");
    let out = run_file(&analysis_file(), &["--set", "sensitivity.nominal.k_w=1"]);
    assert_bad_input(&out, "sensitivity.nominal.k_w");
}

#[test]
fn an_inverted_window_is_bad_input() {
    let file = edited(
        "inverted",
        "window_start_s = 0.0\nwindow_revolutions = 1.0",
        "window_start_s = 200.0\nwindow_end_s = 100.0",
    );
    assert_bad_input(&run_file(&file, &[]), "sensitivity.window_end_s");
    // Both ends given is ambiguous, not silently resolved.
    let out = run_file(&analysis_file(), &["--set", "sensitivity.window_end_s=100"]);
    assert_bad_input(&out, "sensitivity.window_revolutions");
}

#[test]
fn other_bad_values_name_their_key() {
    for (set, key) in [
        ("sensitivity.substeps=0", "sensitivity.substeps"),
        ("sensitivity.nominal.phi_y=nan", "sensitivity.nominal.phi_y"),
        (
            "sensitivity.prior_sigma.k_x=-1",
            "sensitivity.prior_sigma.k_x",
        ),
        (
            "sensitivity.sample_interval_s=inf",
            "sensitivity.sample_interval_s",
        ),
        (
            "sensitivity.window_revolutions=0",
            "sensitivity.window_revolutions",
        ),
    ] {
        assert_bad_input(&run_file(&analysis_file(), &["--set", set]), key);
    }
}

#[test]
fn a_wrong_kind_of_file_is_bad_input() {
    let table1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("analyses/table1.toml");
    let out = run_file(&table1, &[]);
    assert_eq!(out.status.code(), Some(2));
}
