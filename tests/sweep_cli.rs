//! End-to-end tests of `alignlab sweep`, `alignlab sweep merge` and `alignlab subsets`.
//! Small grids (bound only, no lens study) keep the debug test time short.

mod common;
use common::{alignlab, temp_dir};

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

/// A small ramp sweep inside scheme II's envelope (360 s, 1.5 °/s): 6 × 5 cells around
/// scheme II's (0.5 °/s, 1/360 °/s²), φy bound only, one refinement start.
fn ramp_file(dir: &Path, name: &str, extra_family: &str) -> PathBuf {
    let text = format!(
        r#"analysis = "sweep"
latitude_deg = 45.0
model = "printed"

[sweep]
objectives = ["phi_y_bound"]
refine_starts = 1
refine_iterations = 20

[sweep.constraints]
max_rate_deg_s = 1.5
max_time_s = 360.0

[[sweep.family]]
kind = "ramp"
ranges.initial_rate_deg_s = {{ min = 0.5, max = 1.5, points = 6 }}
ranges.acceleration_deg_s2 = {{ min = -0.002777777777777778, max = 0.002777777777777778, points = 5 }}
{extra_family}
"#
    );
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write analysis");
    path
}

fn stdout_json(o: &Output) -> Value {
    assert!(
        o.status.success(),
        "exit {:?}; stderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("stdout is JSON")
}

fn assert_bad_input(o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "exit status 2; stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one-line error: {err}");
    assert!(err.contains(needle), "the error names {needle}: {err}");
}

fn phi_y_bound(record: &Value) -> f64 {
    record["evaluation"]["objectives"]["phi_y_bound"]
        .as_f64()
        .expect("a φy bound")
}

#[test]
fn best_beats_or_matches_scheme_ii_and_csv_has_every_profile() {
    let dir = temp_dir("best");
    let file = ramp_file(&dir, "ramp.toml", "");
    let csv_dir = dir.join("csv");
    let o = alignlab(&[
        "sweep",
        file.to_str().unwrap(),
        "--json",
        "--quiet",
        "--csv",
        csv_dir.to_str().unwrap(),
    ]);
    let csv = csv_dir.join("sweep_evaluations.csv");
    let v = stdout_json(&o);
    let refs = v["reference_profiles"].as_array().expect("references");
    let ii = refs
        .iter()
        .find(|r| r["source"] == "scheme_ii")
        .expect("scheme II among the references");
    assert_eq!(
        ii["evaluation"]["feasible"], true,
        "scheme II is in its own envelope"
    );
    let best = phi_y_bound(&v["best"]);
    let ii_bound = phi_y_bound(ii);
    // Scheme II's cell is on the grid (0.5 °/s, 1/360 °/s²), so the best can at most tie it;
    // the library found constant-rate turns 3-4× better inside this envelope.
    assert!(
        best <= ii_bound * (1.0 + 1e-9),
        "best {best} rad vs scheme II {ii_bound} rad"
    );
    assert!(
        best < 0.5 * ii_bound,
        "best {best} rad, scheme II {ii_bound} rad"
    );
    // The best has T ≤ 360 s and |ω| ≤ 1.5 °/s.
    let e = &v["best"]["evaluation"];
    assert!(e["alignment_time_s"].as_f64().unwrap() <= 360.0 + 1e-9);
    assert!(e["max_rate"].as_f64().unwrap() <= 1.5_f64.to_radians() * (1.0 + 1e-12));

    let family = &v["families"][0];
    let candidates = family["evaluations"].as_array().unwrap().len();
    let refined = family["refinements"].as_array().unwrap().len();
    assert_eq!(candidates, 30);
    assert_eq!(refined, 1);
    let text = std::fs::read_to_string(&csv).expect("csv written");
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    assert!(header.contains("initial_rate_deg_s") && header.contains("phi_y_bound_arcsec"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(
        rows.len(),
        candidates + refined,
        "one row per evaluated profile"
    );
    let feasible_rows = rows.iter().filter(|r| r.contains(",true,")).count();
    let feasible = family["feasible"].as_u64().unwrap() as usize;
    assert!(feasible_rows >= feasible && feasible < candidates);
    // Infeasible rows carry their reason.
    assert!(
        rows.iter()
            .any(|r| r.contains(",false,") && r.contains("exceeds the limit"))
    );
    // The data dictionary names every column, in order.
    let dict = std::fs::read_to_string(csv_dir.join("sweep_columns.csv")).expect("dictionary");
    let names: Vec<&str> = dict
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(names, header.split(',').collect::<Vec<_>>());
    // A file where the folder should be is refused before any work, naming it.
    let o = alignlab(&[
        "sweep",
        file.to_str().unwrap(),
        "-q",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_bad_input(&o, "is not a folder");
}

/// A sweep too large to keep its evaluations streams them: the CSV has every row, the JSON
/// the summaries (best, heat map, Pareto front by index) and `evaluations_kept: false`, and
/// the best, front and text equal those of the same sweep with its evaluations kept.
#[test]
fn a_streamed_sweep_keeps_its_summaries() {
    let dir = temp_dir("streamed");
    let file = ramp_file(&dir, "ramp.toml", "");
    let small = stdout_json(&alignlab(&[
        "sweep",
        file.to_str().unwrap(),
        "--json",
        "-q",
    ]));
    assert!(
        small.get("families").unwrap()[0]
            .get("evaluations_kept")
            .is_none()
    );
    // 320 × 320 = 102 400 candidates, just past the 10⁵ kept; most exceed the limits.
    let big_file = dir.join("big.toml");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("points = 6", "points = 320")
        .replace("points = 5", "points = 320");
    std::fs::write(&big_file, text).unwrap();
    let csv_dir = dir.join("big-csv");
    let o = alignlab(&[
        "sweep",
        big_file.to_str().unwrap(),
        "--json",
        "-q",
        "--max-work",
        "1e16",
        "--csv",
        csv_dir.to_str().unwrap(),
    ]);
    let v = stdout_json(&o);
    let f = &v["families"][0];
    assert_eq!(f["evaluations_kept"], false);
    assert_eq!(f["evaluations"].as_array().unwrap().len(), 0);
    assert_eq!(f["candidates"], 102_400);
    let text = std::fs::read_to_string(csv_dir.join("sweep_evaluations.csv")).unwrap();
    let refined = f["refinements"].as_array().unwrap().len();
    assert_eq!(text.lines().count(), 1 + 102_400 + refined);
    // The front's indices are feasible rows of the CSV with the JSON's front order.
    let front: Vec<u64> = f["pareto_front"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i.as_u64().unwrap())
        .collect();
    assert!(!front.is_empty());
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let (ti, bi, ii) = (
        col("alignment_time_s"),
        col("phi_y_bound_arcsec"),
        col("index"),
    );
    let mut pts: Vec<(f64, f64, u64)> = text
        .lines()
        .skip(1)
        .filter(|l| l.contains(",candidate,"))
        .filter_map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            Some((
                c[ti].parse().ok()?,
                c[bi].parse().ok()?,
                c[ii].parse().ok()?,
            ))
        })
        .collect();
    pts.sort_by(|a, b| {
        a.0.total_cmp(&b.0)
            .then(a.1.total_cmp(&b.1))
            .then(a.2.cmp(&b.2))
    });
    let mut best = f64::INFINITY;
    let mut expected = Vec::new();
    for (_, b, i) in pts {
        if b < best {
            best = b;
            expected.push(i);
        }
    }
    assert_eq!(
        front, expected,
        "the streamed front is the front of every row"
    );
    assert!(v["best"]["evaluation"]["feasible"].as_bool().unwrap());
}

#[test]
fn three_shards_merged_equal_the_unsharded_run() {
    let dir = temp_dir("shards");
    let file = ramp_file(&dir, "ramp.toml", "");
    let whole = alignlab(&["sweep", file.to_str().unwrap(), "--json", "--quiet"]);
    let whole = stdout_json(&whole);
    let mut paths = Vec::new();
    for i in 1..=3 {
        let o = alignlab(&[
            "sweep",
            file.to_str().unwrap(),
            "--shard",
            &format!("{i}/3"),
            "--json",
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let p = dir.join(format!("shard-{i}.json"));
        std::fs::write(&p, &o.stdout).unwrap();
        paths.push(p);
    }
    // Out of order on purpose: the merge sorts by candidate index.
    let merged = alignlab(&[
        "sweep",
        "merge",
        paths[2].to_str().unwrap(),
        paths[0].to_str().unwrap(),
        paths[1].to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(stdout_json(&merged), whole, "merged = unsharded, exactly");
}

#[test]
fn shards_of_different_sweeps_do_not_merge() {
    let dir = temp_dir("mismatch");
    let a = ramp_file(&dir, "a.toml", "");
    let b = dir.join("b.toml");
    std::fs::write(
        &b,
        std::fs::read_to_string(&a)
            .unwrap()
            .replace("max = 1.5, points = 6", "max = 1.4, points = 6"),
    )
    .unwrap();
    let mut paths = Vec::new();
    for (f, i) in [(&a, 1), (&b, 2)] {
        let o = alignlab(&[
            "sweep",
            f.to_str().unwrap(),
            "--shard",
            &format!("{i}/2"),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let p = dir.join(format!("s{i}.json"));
        std::fs::write(&p, &o.stdout).unwrap();
        paths.push(p);
    }
    let o = alignlab(&[
        "sweep",
        "merge",
        paths[0].to_str().unwrap(),
        paths[1].to_str().unwrap(),
    ]);
    assert_bad_input(&o, "different sweeps");
    // A missing shard is refused too.
    let o = alignlab(&["sweep", "merge", paths[0].to_str().unwrap()]);
    assert_bad_input(&o, "missing");
}

#[test]
fn bad_shard_specs_and_empty_ranges_exit_2() {
    let dir = temp_dir("bad");
    let file = ramp_file(&dir, "ramp.toml", "");
    let f = file.to_str().unwrap();
    for spec in ["4/3", "0/0", "1", "a/b"] {
        let o = alignlab(&["sweep", f, "--shard", spec, "--quiet"]);
        assert_bad_input(&o, spec);
    }
    let o = alignlab(&[
        "sweep",
        f,
        "--set",
        "sweep.family.0.ranges.initial_rate_deg_s.min=1.5",
    ]);
    assert_bad_input(&o, "sweep.family.0.ranges.initial_rate_deg_s.max");
    let o = alignlab(&[
        "sweep",
        f,
        "--set",
        "sweep.family.0.ranges.acceleration_deg_s2.points=0",
    ]);
    assert_bad_input(&o, "sweep.family.0.ranges.acceleration_deg_s2.points");
    // Outside the family's domain (rates are limited to 1 rad/s ≈ 57 °/s).
    let o = alignlab(&[
        "sweep",
        f,
        "--set",
        "sweep.family.0.ranges.initial_rate_deg_s.max=100",
    ]);
    assert_bad_input(&o, "sweep.family.0.ranges.initial_rate_deg_s.max");
}

#[test]
fn subsets_lists_schemes_ii_to_v() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("analyses/subsets.toml");
    let o = alignlab(&[
        "subsets",
        file.to_str().unwrap(),
        "--json",
        "--set",
        "subsets.drop_up_to=1",
    ]);
    let v = stdout_json(&o);
    let rows = v["rows"].as_array().expect("rows");
    assert_eq!(
        rows.len(),
        4 + 1 + 12,
        "II-V, all states, and the 12 single drops"
    );
    for name in ["II", "III", "IV", "V"] {
        assert!(
            rows.iter().any(|r| r["name"] == name),
            "scheme {name} is a row"
        );
    }
    // Sorted by the φy total; II estimates all 15 states (rank 15) and has no consider bias.
    let totals: Vec<f64> = rows
        .iter()
        .map(|r| r["total_rss"]["phi_y"].as_f64().unwrap())
        .collect();
    assert!(totals.windows(2).all(|w| w[0] <= w[1]));
    let ii = rows.iter().find(|r| r["name"] == "II").unwrap();
    assert_eq!(ii["som_rank"], 15);
    let all = rows.iter().find(|r| r["name"] == "all").unwrap();
    let rel = (ii["total_rss"]["phi_y"].as_f64().unwrap()
        / all["total_rss"]["phi_y"].as_f64().unwrap()
        - 1.0)
        .abs();
    assert!(rel < 1e-12, "II is the all-states subset: {rel}");
    let text = alignlab(&[
        "subsets",
        file.to_str().unwrap(),
        "--set",
        "subsets.drop_up_to=0",
    ]);
    let t = String::from_utf8_lossy(&text.stdout);
    for name in ["scheme II", "scheme III", "scheme IV", "scheme V"] {
        assert!(t.contains(name), "table lists {name}:\n{t}");
    }
}

/// Under `levelled` φy is not estimable: a sweep for it is refused with one line naming the
/// unobservable direction; a sweep of the gyro-axes azimuth runs and names model and target.
#[test]
fn a_sweep_refuses_a_non_estimable_target_and_sweeps_the_estimable_one() {
    let dir = temp_dir("sweep-target");
    let file = ramp_file(&dir, "ramp.toml", "");
    let f = file.to_str().unwrap();
    let o = alignlab(&["sweep", f, "--set", "model=\"levelled\""]);
    assert_bad_input(&o, "not estimable under model levelled");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("phi_y") && e.contains("d_ox"), "{e}");
    let o = alignlab(&[
        "sweep",
        f,
        "--json",
        "--set",
        "model=\"levelled\"",
        "--set",
        "target=\"phi_y + d_ox\"",
        "--set",
        "sweep.objectives=[\"target_bound\"]",
    ]);
    let doc = stdout_json(&o);
    assert_eq!(doc["model"]["name"], "levelled");
    assert_eq!(doc["quantity"]["name"], doc["target"]["name"]);
    let best = &doc["best"]["evaluation"]["objectives"];
    let b = best["target_bound"].as_f64().unwrap();
    assert!(
        b > 0.0 && b < 300.0 * std::f64::consts::PI / 180.0 / 3600.0,
        "{best}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
