//! End-to-end tests of `alignlab observability`, `report` and `init`: the paper's claims for
//! Tables 1-2 and the bad-input contract (one-line error naming the key, exit status 2).

mod common;
use common::{alignlab, stderr, stdout, temp_dir};
use std::path::Path;

#[test]
fn table1_ranks_12_and_15() {
    let o = alignlab(&["observability", "analyses/table1.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("Scheme I —") && out.contains("rank 12 (paper: 12)"),
        "{out}"
    );
    assert!(
        out.contains("Scheme II —") && out.contains("rank 15 (paper: 15)"),
        "{out}"
    );
}

#[test]
fn json_has_the_documented_fields() {
    let o = alignlab(&["observability", "analyses/table1.toml", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["analysis"], "observability");
    let s = &v["scenario"];
    assert_eq!(s["latitude_deg"], 45.0);
    assert!(s["tolerance"]["kind"] == "default");
    assert_eq!(s["linearization_point"].as_object().unwrap().len(), 15);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for (c, rank) in cases.iter().zip([12, 15]) {
        for key in [
            "name",
            "states",
            "rank",
            "tolerance",
            "singular_values",
            "unobservable_directions",
        ] {
            assert!(!c[key].is_null(), "missing {key}");
        }
        assert_eq!(c["rank"], rank);
        assert_eq!(c["states"].as_array().unwrap().len(), 15);
        assert_eq!(c["singular_values"].as_array().unwrap().len(), 15);
    }
    let starts = s["cases"][0]["segment_starts_s"].as_array().unwrap();
    assert_eq!(starts.len(), 179);
    // SI: the scheme I rate is 1 °/s = 0.01745 rad/s.
    let rate = s["cases"][0]["profile"]["profile"]["rate"]
        .as_f64()
        .unwrap();
    assert!((rate - 1f64.to_radians()).abs() < 1e-15);
    assert_eq!(
        cases[0]["unobservable_directions"]
            .as_array()
            .unwrap()
            .len(),
        3
    );
}

#[test]
fn set_overrides_a_key() {
    let o = alignlab(&[
        "observability",
        "analyses/table1.toml",
        "--json",
        "--set",
        "latitude_deg=30",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scenario"]["latitude_deg"], 30.0);
}

/// Each bad input: exit status 2, one line on stderr that names the key.
#[test]
fn bad_input_is_one_line_with_status_2() {
    let cases: &[(&[&str], &str)] = &[
        (&["--set", "latitude_deg=91"], "latitude_deg"),
        (&["--set", "latitude_deg=\"x\""], "latitude_deg"),
        (
            &["--set", "observability.segment_s=0"],
            "observability.segment_s",
        ),
        (
            &["--set", "observability.segment_s=nan"],
            "observability.segment_s",
        ),
        (
            &["--set", "observability.first_s=1000"],
            "observability.first_s",
        ),
        (&["--set", "observability.bogus=1"], "observability.bogus"),
        (&["--set", "case.0.states=[]"], "case.0.states"),
        (&["--set", "case.0.drop=[\"d_zz\"]"], "case.0.drop"),
        (&["--set", "case.0.profile.rate_deg_s=0"], "case.0.profile"),
        (&["--set", "latitude_deg"], "--set latitude_deg"),
    ];
    for (extra, key) in cases {
        let mut args = vec!["observability", "analyses/table1.toml"];
        args.extend_from_slice(extra);
        let o = alignlab(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{extra:?}: not one line: {err}"
        );
        assert!(err.contains(key), "{extra:?}: {err} does not name {key}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let o = alignlab(&["observability", "no/such/file.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no/such/file.toml"));
}

#[test]
fn report_is_deterministic_and_check_detects_staleness() {
    // Two of the paper's analyses, not the whole report: the full report runs in the release
    // build (`report --check` in CI); in a debug build three of them would take minutes.
    let dir = temp_dir("report");
    let input = dir.join("analyses");
    std::fs::create_dir_all(&input).unwrap();
    for f in ["table1.toml", "table2.toml"] {
        std::fs::copy(Path::new("analyses").join(f), input.join(f)).unwrap();
    }
    let a = dir.join("a");
    let b = dir.join("b");
    let report = |out: &Path, check: bool| {
        let mut args = vec!["report", "--quiet", "--analyses", input.to_str().unwrap()];
        args.extend(["--out", out.to_str().unwrap()]);
        if check {
            args.push("--check");
        }
        alignlab(&args)
    };
    for d in [&a, &b] {
        let o = report(d, false);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for f in [
        "index.md",
        "index.html",
        "paper/table1.md",
        "paper/table1.json",
        "paper/table2.md",
    ] {
        let x = std::fs::read(a.join(f)).unwrap_or_else(|_| panic!("{f} written"));
        let y = std::fs::read(b.join(f)).unwrap();
        assert_eq!(x, y, "{f} differs between two runs");
    }
    let o = report(&a, true);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(a.join("paper/table1.md"), "stale").unwrap();
    let o = report(&a, true);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("paper/table1.md"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn init_writes_the_paper_files() {
    let dir = temp_dir("init");
    let o = alignlab(&["init", dir.to_str().unwrap(), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.join("table1.toml")).unwrap();
    assert!(text.contains("analysis = \"observability\""));
    let o = alignlab(&["init", dir.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "refuses to overwrite without --force"
    );
    let o = alignlab(&["observability", dir.join("table2.toml").to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A tabulated profile read from a CSV beside the analysis file reproduces the ramp's result.
#[test]
fn tabulated_profile_from_csv() {
    let dir = temp_dir("csv");
    let mut csv = String::from("t_s, rate_deg_s\n");
    for i in 0..=40 {
        let t = f64::from(i) * 10.0;
        csv.push_str(&format!("{t}, {}\n", 0.5 + t / 360.0));
    }
    std::fs::write(dir.join("ramp.csv"), csv).unwrap();
    let toml = "analysis = \"observability\"\nmodel = \"printed\"\nlatitude_deg = 45.0\n\
                [profile]\nkind = \"tabulated\"\ncsv = \"ramp.csv\"\n\
                [observability]\nfirst_s = 2.0\nsegment_s = 2.0\n\
                [[case]]\nname = \"tabulated ramp\"\n";
    std::fs::write(dir.join("tab.toml"), toml).unwrap();
    let o = alignlab(&[
        "observability",
        dir.join("tab.toml").to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let tab: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = alignlab(&["observability", "analyses/table1.toml", "--json"]);
    let paper: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let a = tab["cases"][0]["singular_values"].as_array().unwrap();
    let b = paper["cases"][1]["singular_values"].as_array().unwrap();
    assert_eq!(tab["cases"][0]["rank"], 15);
    // Linear interpolation of a linear rate is exact, so only round-off differs: 1e-9
    // relative on the values above the tolerance.
    for (x, y) in a.iter().zip(b).take(15) {
        let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
        assert!((x - y).abs() <= 1e-9 * y.abs(), "{x} vs {y}");
    }
    std::fs::write(dir.join("ramp.csv"), "t_s, rate_deg_s\n0, 1\n5, x\n").unwrap();
    let o = alignlab(&["observability", dir.join("tab.toml").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("profile.csv") && stderr(&o).contains("line 3"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
