//! End-to-end tests of `analysis = "conclusions"`: it runs, its numbers agree with the
//! single analyses it re-runs, and bad input is one line naming the key, exit status 2.

mod common;
use common::{alignlab, stderr, temp_dir};
use std::fs;

const ANALYSES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/analyses");

fn copy_inputs(dir: &std::path::Path) {
    for f in [
        "conclusions.toml",
        "mechanisation.toml",
        "table3-paper-noise.toml",
    ] {
        fs::copy(format!("{ANALYSES}/{f}"), dir.join(f)).unwrap();
    }
}

fn json(path: std::path::PathBuf) -> serde_json::Value {
    serde_json::from_slice(&fs::read(path).unwrap()).unwrap()
}

#[test]
fn conclusions_agree_with_the_single_analyses() {
    let dir = temp_dir("conclusions-in");
    copy_inputs(&dir);
    let out = temp_dir("conclusions-out");
    let o = alignlab(&[
        "report",
        "--quiet",
        "--force",
        "--analyses",
        dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let c = json(out.join("paper/conclusions.json"));
    let t3 = json(out.join("paper/table3-paper-noise.json"));
    // Printed × (a): the φy bound of II against table3-paper-noise's bound at its fitted
    // density N̂ = 3.637e-5 °/√h (the file states it as 3.64e-5, so the bounds differ by
    // the ratio of the densities at most).
    let cell = &c["bounds"][0];
    assert_eq!(cell["model"], "printed");
    assert_eq!(cell["reading"], "(a) paper-implied");
    let ours = cell["phi_y_bound"][0][1].as_f64().unwrap();
    assert_eq!(cell["phi_y_bound"][0][0], "II");
    let ii = t3["schemes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == "II")
        .unwrap();
    let theirs = ii["bound"]["phi_y"].as_f64().unwrap();
    assert!((ours / theirs - 1.0).abs() < 2e-3, "{ours} vs {theirs}");
    // The SOM ranks against the mechanisation page's.
    let m = json(out.join("paper/mechanisation-relabelling.json"));
    for (k, case) in m.as_array().unwrap().iter().enumerate() {
        for rank in case["ranks"].as_array().unwrap() {
            let model = rank[0].as_str().unwrap();
            let r = &c["som_rank"]
                .as_array()
                .unwrap()
                .iter()
                .find(|x| x["model"] == model)
                .unwrap()["cases"][k];
            assert_eq!(r[1], rank[1], "{model} {}", case["case"]);
        }
    }
    // Bias instability for the consistent models is reported, not skipped.
    let na: Vec<_> = c["bounds"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| !b["not_available"].is_null())
        .collect();
    assert_eq!(na.len(), 4, "levelled and caged × (c), (d)");
    assert!(
        fs::read_to_string(out.join("index.md"))
            .unwrap()
            .contains("Which conclusions survive")
    );
}

#[test]
fn a_bias_instability_without_its_correlation_time_is_refused() {
    let dir = temp_dir("conclusions-bad");
    copy_inputs(&dir);
    let text = fs::read_to_string(dir.join("conclusions.toml"))
        .unwrap()
        .replace("bias_correlation_time_s = 600.0\n", "");
    fs::write(dir.join("conclusions.toml"), text).unwrap();
    let out = temp_dir("conclusions-bad-out");
    let o = alignlab(&[
        "report",
        "--quiet",
        "--force",
        "--analyses",
        dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("conclusions.noise.2.bias_correlation_time_s"),
        "{e}"
    );
    assert_eq!(e.trim().lines().count(), 1, "{e}");
}
