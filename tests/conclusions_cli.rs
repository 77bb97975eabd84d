//! End-to-end tests of `analysis = "conclusions"`: it runs, its numbers agree with the
//! single analyses it re-runs, and bad input is one line naming the key, exit status 2.

mod common;
use common::{alignlab, stderr, temp_dir};
use std::fs;

const ANALYSES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/analyses");

/// The conclusions file and what it names. The sensitivity and sweep files go to a
/// sub-folder (the report runs only the folder's own files), and the sweep's search is cut to
/// two grid values per parameter, four samples and no refinement, and the joint check to 20
/// Monte Carlo runs, to keep the debug test fast.
fn copy_inputs(dir: &std::path::Path) {
    for f in ["mechanisation.toml", "table3-paper-noise.toml"] {
        fs::copy(format!("{ANALYSES}/{f}"), dir.join(f)).unwrap();
    }
    fs::create_dir_all(dir.join("named")).unwrap();
    for f in ["figs2-6.toml", "sweep-families.toml"] {
        fs::copy(format!("{ANALYSES}/{f}"), dir.join("named").join(f)).unwrap();
    }
    let text = fs::read_to_string(format!("{ANALYSES}/conclusions.toml"))
        .unwrap()
        .replace("\"figs2-6.toml\"", "\"named/figs2-6.toml\"")
        .replace("\"sweep-families.toml\"", "\"named/sweep-families.toml\"")
        .replace("sweep_grid_points = 6", "sweep_grid_points = 2")
        .replace("sweep_samples = 40", "sweep_samples = 4")
        .replace("sweep_refine_starts = 1", "sweep_refine_starts = 0")
        .replace("joint_check_runs = 1000", "joint_check_runs = 20");
    fs::write(dir.join("conclusions.toml"), text).unwrap();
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
    for (k, case) in m["cases"].as_array().unwrap().iter().enumerate() {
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
    // Bias instability runs every model as its Gauss-Markov instance.
    let bounds = c["bounds"].as_array().unwrap();
    assert_eq!(bounds.len(), 18, "3 models × 6 readings");
    for b in bounds {
        let model = b["model"].as_str().unwrap();
        let expected = if b["reading"].as_str().unwrap().contains("BI") {
            format!("{model}_gauss_markov")
        } else {
            model.to_owned()
        };
        assert_eq!(b["filter_model"], expected.as_str());
        assert_eq!(b["phi_y_bound"].as_array().unwrap().len(), 5, "{model}");
    }
    // The sensitivity ranking and the best profile of each of the 7 families, per model.
    let sens = c["sensitivity"].as_array().unwrap();
    assert_eq!(sens.len(), 3);
    assert_eq!(sens[0]["coefficient_ranking"].as_array().unwrap().len(), 12);
    let best = c["best_profiles"].as_array().unwrap();
    assert_eq!(best.len(), 21);
    // The ramp family (scheme II's) has feasible profiles on any grid of its ranges; under the
    // consistent models φy is not estimable, and the sweep refuses to optimise it.
    for b in best.iter().filter(|b| b["family"] == best[0]["family"]) {
        if b["model"] == "printed" {
            assert!(!b["best"].is_null(), "{}", b["model"]);
            assert!(b["not_estimable"].is_null(), "{}", b["model"]);
        } else {
            assert!(b["best"].is_null(), "{}", b["model"]);
            let why = b["not_estimable"].as_str().unwrap();
            assert!(
                why.contains("not estimable") && why.contains("phi_y"),
                "{why}"
            );
        }
    }
    assert_eq!(c["sweep_budget"]["grid_points"], 2);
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
