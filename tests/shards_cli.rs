//! Shards in the compact format and Monte Carlo shards, end to end: `alignlab sweep --shard
//! I/N --shard-format arrow`, `alignlab filter --shard I/N`, their merges (byte-identical to
//! the unsharded runs) and refusals (one line naming the file, exit status 2), and
//! `alignlab filter plan`.

mod common;
use common::{alignlab, stderr, stdout, temp_dir};

use std::path::{Path, PathBuf};
use std::process::Output;

fn assert_bad_input(o: &Output, key: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit status 2; stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one-line error: {err}");
    assert!(err.contains(key), "the error names {key}: {err}");
}

/// Two families (a ramp and constant-rate turns), φy bound only; a third of the candidates break
/// a limit (rates past 1.5 °/s), so violations are in the file.
fn sweep_file(dir: &Path) -> PathBuf {
    let text = r#"analysis = "sweep"
model = "printed"
latitude_deg = 45.0

[sweep]
objectives = ["phi_y_bound"]
refine_starts = 1
refine_iterations = 10

[sweep.constraints]
max_rate_deg_s = 1.5
max_time_s = 360.0

[[sweep.family]]
kind = "ramp"
ranges.initial_rate_deg_s = { min = 0.5, max = 2.0, points = 6 }
ranges.acceleration_deg_s2 = { min = -0.002777777777777778, max = 0.002777777777777778, points = 5 }

[[sweep.family]]
kind = "revolutions"
ranges.rate_deg_s = { min = 0.5, max = 2.0, points = 7 }
ranges.revolutions = { min = 0.5, max = 1.0, points = 2 }
"#;
    let path = dir.join("two.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn run_ok(args: &[&str]) -> Vec<u8> {
    let o = alignlab(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o.stdout
}

/// Arrow shards (and a JSON one among them) merge to the unsharded document byte for byte;
/// the Arrow file is at least 5× smaller per profile than the JSON shard.
#[test]
fn arrow_shards_merge_to_the_unsharded_sweep_and_are_compact() {
    let dir = temp_dir("arrow-shards");
    let file = sweep_file(&dir);
    let f = file.to_str().unwrap();
    let whole = run_ok(&["sweep", f, "--json", "--quiet"]);
    let mut arrow = Vec::new();
    let mut json = Vec::new();
    for i in 1..=3 {
        let spec = format!("{i}/3");
        let a = run_ok(&[
            "sweep",
            f,
            "--shard",
            &spec,
            "--shard-format",
            "arrow",
            "--quiet",
        ]);
        assert!(a.starts_with(b"ARROW1"), "an Arrow IPC file");
        let pa = dir.join(format!("s{i}.arrow"));
        std::fs::write(&pa, &a).unwrap();
        arrow.push(pa);
        let j = run_ok(&["sweep", f, "--shard", &spec, "--quiet"]);
        let pj = dir.join(format!("s{i}.json"));
        std::fs::write(&pj, &j).unwrap();
        json.push(pj);
    }
    let s = |p: &PathBuf| p.to_str().unwrap().to_owned();
    let merged = run_ok(&[
        "sweep",
        "merge",
        &s(&arrow[2]),
        &s(&arrow[0]),
        &s(&arrow[1]),
        "--json",
    ]);
    assert!(
        merged == whole,
        "merged Arrow shards = the unsharded run, byte for byte"
    );
    let mixed = run_ok(&[
        "sweep",
        "merge",
        &s(&arrow[0]),
        &s(&json[1]),
        &s(&arrow[2]),
        "--json",
    ]);
    assert!(mixed == whole, "Arrow and JSON shards mix");
    // The CSV of every profile is the same from either format.
    let csv_a = dir.join("csv-a");
    let csv_j = dir.join("csv-j");
    run_ok(&[
        "sweep",
        "merge",
        &s(&arrow[0]),
        &s(&arrow[1]),
        &s(&arrow[2]),
        "--csv",
        &s(&csv_a),
        "--quiet",
    ]);
    run_ok(&[
        "sweep",
        "merge",
        &s(&json[0]),
        &s(&json[1]),
        &s(&json[2]),
        "--csv",
        &s(&csv_j),
        "--quiet",
    ]);
    let rows = |d: &Path| std::fs::read(d.join("sweep_evaluations.csv")).unwrap();
    assert!(rows(&csv_a) == rows(&csv_j));

    // Bytes per profile: the whole sweep as one shard, and the marginal cost of a profile
    // (two shard sizes), in either format.
    let one_a = run_ok(&[
        "sweep",
        f,
        "--shard",
        "1/1",
        "--shard-format",
        "arrow",
        "--quiet",
    ]);
    let one_j = run_ok(&["sweep", f, "--shard", "1/1", "--quiet"]);
    let profiles = 30 + 14;
    let first = 10 + 4; // profiles of shard 1/3: candidates 0..10 of 30 and 0..4 of 14
    let a1 = std::fs::metadata(&arrow[0]).unwrap().len() as f64;
    let j1 = std::fs::metadata(&json[0]).unwrap().len() as f64;
    let marginal_a = (one_a.len() as f64 - a1) / f64::from(profiles - first);
    let marginal_j = (one_j.len() as f64 - j1) / f64::from(profiles - first);
    eprintln!(
        "bytes per profile: JSON {marginal_j:.0} (whole file {:.0}), Arrow {marginal_a:.0} (whole file {:.0})",
        one_j.len() as f64 / f64::from(profiles),
        one_a.len() as f64 / f64::from(profiles)
    );
    assert!(
        marginal_j / marginal_a >= 5.0,
        "Arrow {marginal_a:.0} B vs JSON {marginal_j:.0} B per profile"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A truncated or foreign Arrow shard is one line naming the file, exit status 2; a binary
/// shard is not written to a terminal's place by mistake, and a bad format is named.
#[test]
fn bad_arrow_shards_are_named() {
    let dir = temp_dir("arrow-bad");
    let file = sweep_file(&dir);
    let f = file.to_str().unwrap();
    let mut paths = Vec::new();
    for i in 1..=2 {
        let a = run_ok(&[
            "sweep",
            f,
            "--shard",
            &format!("{i}/2"),
            "--shard-format",
            "arrow",
            "--quiet",
        ]);
        let p = dir.join(format!("s{i}.arrow"));
        std::fs::write(&p, &a).unwrap();
        paths.push(p);
    }
    let s = |p: &PathBuf| p.to_str().unwrap().to_owned();
    let bytes = std::fs::read(&paths[1]).unwrap();
    let cut = dir.join("cut.arrow");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let o = alignlab(&["sweep", "merge", &s(&paths[0]), &s(&cut)]);
    assert_bad_input(&o, "cut.arrow");
    // A shard of another sweep (another range).
    let other = dir.join("other.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(&file)
            .unwrap()
            .replace("max = 2.0, points = 7", "max = 1.9, points = 7"),
    )
    .unwrap();
    let a = run_ok(&[
        "sweep",
        other.to_str().unwrap(),
        "--shard",
        "2/2",
        "--shard-format",
        "arrow",
        "--quiet",
    ]);
    let foreign = dir.join("foreign.arrow");
    std::fs::write(&foreign, &a).unwrap();
    let o = alignlab(&["sweep", "merge", &s(&paths[0]), &s(&foreign)]);
    assert_bad_input(&o, "foreign.arrow");
    // The first batch's rows damaged past the header: still one line naming the file.
    let mut flipped = bytes.clone();
    let k = flipped.len() / 2;
    for b in &mut flipped[k..k + 64] {
        *b ^= 0xff;
    }
    let bad = dir.join("flipped.arrow");
    std::fs::write(&bad, &flipped).unwrap();
    let o = alignlab(&["sweep", "merge", &s(&paths[0]), &s(&bad)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).trim_end().lines().count(), 1, "{}", stderr(&o));
    let o = alignlab(&["sweep", f, "--shard", "1/2", "--shard-format", "parquet"]);
    assert_bad_input(&o, "--shard-format");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A small filter study: the paper's profile, two schemes, 256 runs over 60 s (4 blocks of 64
/// runs).
fn filter_file(dir: &Path) -> PathBuf {
    let text = r#"analysis = "filter"
model = "printed"
latitude_deg = 45.0

[profile]
kind = "ramp"
initial_rate_deg_s = 0.5
acceleration_deg_s2 = 0.002777777777777778

[filter]
duration_s = 60.0
sample_interval_s = 1.0

[filter.monte_carlo]
runs = 256
seed = 7
randomize_prior = true
"#;
    let path = dir.join("mc.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Four Monte Carlo shards merge to the unsharded filter document byte for byte (any order);
/// two shards do too; bad shards and specs are refused with one line.
#[test]
fn monte_carlo_shards_merge_to_the_unsharded_study() {
    let dir = temp_dir("mc-shards");
    let file = filter_file(&dir);
    let f = file.to_str().unwrap();
    let whole = run_ok(&["filter", f, "--json", "--quiet"]);
    let mut paths = Vec::new();
    for i in 1..=4 {
        let p = dir.join(format!("mc-{i}.json"));
        std::fs::write(
            &p,
            run_ok(&["filter", f, "--shard", &format!("{i}/4"), "--quiet"]),
        )
        .unwrap();
        paths.push(p);
    }
    let s = |p: &PathBuf| p.to_str().unwrap().to_owned();
    let merged = run_ok(&[
        "filter",
        "merge",
        f,
        &s(&paths[3]),
        &s(&paths[1]),
        &s(&paths[0]),
        &s(&paths[2]),
        "--json",
    ]);
    assert!(
        merged == whole,
        "merged Monte Carlo = the unsharded study, byte for byte"
    );
    // The table too.
    let table = run_ok(&["filter", f, "--quiet"]);
    let merged_table = run_ok(&[
        "filter",
        "merge",
        f,
        &s(&paths[0]),
        &s(&paths[1]),
        &s(&paths[2]),
        &s(&paths[3]),
    ]);
    assert!(table == merged_table);
    // Two shards (two blocks each).
    let two: Vec<PathBuf> = (1..=2)
        .map(|i| {
            let p = dir.join(format!("two-{i}.json"));
            std::fs::write(
                &p,
                run_ok(&["filter", f, "--shard", &format!("{i}/2"), "--quiet"]),
            )
            .unwrap();
            p
        })
        .collect();
    let m2 = run_ok(&["filter", "merge", f, &s(&two[0]), &s(&two[1]), "--json"]);
    assert!(m2 == whole);

    // Refusals: a missing shard (named), one given twice, a truncated one, one of another
    // analysis, more shards than blocks, a shard spec out of range.
    let o = alignlab(&["filter", "merge", f, &s(&paths[0]), &s(&paths[2])]);
    assert_bad_input(&o, "shards 2,4 of 4 are missing");
    let o = alignlab(&[
        "filter",
        "merge",
        f,
        &s(&paths[0]),
        &s(&paths[0]),
        &s(&paths[1]),
        &s(&paths[2]),
    ]);
    assert_bad_input(&o, "given twice");
    let text = std::fs::read(&paths[1]).unwrap();
    let cut = dir.join("cut.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let o = alignlab(&[
        "filter",
        "merge",
        f,
        &s(&paths[0]),
        &s(&cut),
        &s(&paths[2]),
        &s(&paths[3]),
    ]);
    assert_bad_input(&o, "cut.json");
    let o = alignlab(&[
        "filter",
        "merge",
        f,
        "--set",
        "filter.monte_carlo.seed=8",
        &s(&paths[0]),
        &s(&paths[1]),
        &s(&paths[2]),
        &s(&paths[3]),
    ]);
    assert_bad_input(&o, "mc-1.json");
    let o = alignlab(&["filter", f, "--shard", "1/5"]);
    assert_bad_input(&o, "4 blocks");
    let o = alignlab(&["filter", f, "--shard", "5/4"]);
    assert_bad_input(&o, "5/4");
    let o = alignlab(&[
        "filter",
        "merge",
        f,
        "--shard-dir",
        &s(&dir),
        "--shards",
        "4",
    ]);
    assert_bad_input(&o, "--shard-dir");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `alignlab filter plan`: arrays and merge for the Monte Carlo, within its blocks; --missing
/// names absent and damaged shards.
#[test]
fn filter_plans_write_arrays_and_find_missing_shards() {
    let dir = temp_dir("mc-plan");
    let file = filter_file(&dir);
    let f = file.to_str().unwrap();
    let plan = dir.join("p");
    let p = plan.to_str().unwrap();
    let o = alignlab(&[
        "filter",
        "plan",
        f,
        "--shards",
        "4",
        "--max-array-size",
        "3",
        "--dir",
        p,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("256 Monte Carlo runs in 4 shards: 2 job arrays"),
        "{}",
        stdout(&o)
    );
    let a = std::fs::read_to_string(plan.join("array-2.sbatch")).unwrap();
    assert!(
        a.contains("filter") && a.contains("--shard \"$I/$N\"") && a.contains("shard-$I.json.part"),
        "{a}"
    );
    let m = std::fs::read_to_string(plan.join("merge.sbatch")).unwrap();
    assert!(
        m.contains("filter merge")
            && m.contains("--shard-dir shards --shards 4 --json > filter.json.part"),
        "{m}"
    );
    let o = alignlab(&["filter", "plan", f, "--shards", "5", "--dir", p]);
    assert_bad_input(&o, "at most 4 shards");
    let o = alignlab(&[
        "filter",
        "plan",
        f,
        "--shards",
        "2",
        "--shard-format",
        "arrow",
        "--dir",
        p,
    ]);
    assert_bad_input(&o, "--shard-format");
    let o = alignlab(&["filter", "plan", f, "--task-minutes", "0.0001", "--dir", p]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("in 4 shards"),
        "capped at the blocks: {}",
        stdout(&o)
    );
    let o = alignlab(&["filter", "plan", f, "--shards", "4", "--dir", p]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Shards 1 and 3 there, 2 damaged, 4 absent.
    std::fs::create_dir_all(plan.join("shards")).unwrap();
    for i in [1, 3] {
        std::fs::write(
            plan.join(format!("shards/shard-{i}.json")),
            run_ok(&["filter", f, "--shard", &format!("{i}/4"), "--quiet"]),
        )
        .unwrap();
    }
    std::fs::write(
        plan.join("shards/shard-2.json"),
        "{\"analysis\": \"filter_sh",
    )
    .unwrap();
    let o = alignlab(&["filter", "plan", f, "--dir", p, "--missing"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = stdout(&o);
    assert!(report.contains("shard 2/4: damaged"), "{report}");
    assert!(report.contains("shard 4/4: absent"), "{report}");
    assert!(report.contains("2 of 4 shards to rerun"), "{report}");
    let resume = std::fs::read_to_string(plan.join("resume.sh")).unwrap();
    assert!(resume.contains("--array=2,4 array-1.sbatch"), "{resume}");
    // A sweep plan folder is not a filter plan's.
    let o = alignlab(&["sweep", "plan", f, "--dir", p, "--missing"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
