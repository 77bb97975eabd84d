//! Profiles in and out: the design's optimum and the sweep's best written as profile tables
//! that `filter`, `observability` and `sensitivity` fly unchanged; rate and azimuth tables
//! and PSINS `attrottt` rows read as profiles; a fixed alignment time for any profile; a
//! table shorter than the alignment refused, naming both times.

mod common;
use common::{alignlab, stderr, temp_dir};

use alignlab_scenario::{Analysis, FileSource};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

const TRUTH_AND_PRIOR: &str = r#"
[PREFIX.truth]
phi_x = 120.0
phi_y = 300.0
phi_z = -180.0
k_x = 50.0
k_y = 80.0
k_z = -60.0
kg0_x = 0.02
kg0_y = -0.03
kg0_z = 0.04
d_sx = 60.0
d_sy = 60.0
d_sz = -60.0
d_ox = 60.0
d_oy = 60.0
d_oz = -60.0

[PREFIX.prior_sigma]
phi_x = 600.0
phi_y = 3600.0
phi_z = 600.0
k_x = 200.0
k_y = 200.0
k_z = 200.0
kg0_x = 0.1
kg0_y = 0.1
kg0_z = 0.1
d_sx = 300.0
d_sy = 300.0
d_sz = 300.0
d_ox = 300.0
d_oy = 300.0
d_oz = 300.0
"#;

/// A design small enough for a debug build: 8 knots over 60 s, one family, few iterations.
fn design_text() -> String {
    format!(
        r#"
analysis = "design"
title = "Small design"
latitude_deg = 45.0
model = "printed"

[design]
knots = 8
random_starts = 1
seed = 1
max_iterations = 5
monte_carlo_runs = 20
truth_substeps = 2

[sweep]
objective = "phi_y_bound"
objectives = ["phi_y_bound"]
refine = false

[sweep.constraints]
max_rate_deg_s = 1.5
max_acceleration_deg_s2 = 1.0
max_time_s = 60.0

[sweep.filter]
sample_interval_s = 1.0
noise_sigma_deg_h = 0.01
filter_substeps = 1
{}
[[sweep.family]]
kind = "revolutions"
ranges.rate_deg_s = {{ min = 1.0, max = 1.5, points = 2 }}
ranges.revolutions = {{ min = 0.1, max = 0.2, points = 2 }}
"#,
        TRUTH_AND_PRIOR.replace("PREFIX", "sweep.filter")
    )
}

/// A filter analysis of scheme II (all 15 states) with the design's settings, flying `profile`.
fn filter_text(profile: &str) -> String {
    format!(
        "analysis = \"filter\"\nmodel = \"printed\"\nlatitude_deg = 45.0\n\n[profile]\n{profile}\n\n\
         [filter]\nsample_interval_s = 1.0\nnoise_sigma_deg_h = 0.01\nfilter_substeps = 1\ntruth_substeps = 2\n{}\n\
         [filter.monte_carlo]\nruns = 1\n\n[[filter.scheme]]\nname = \"II\"\n",
        TRUTH_AND_PRIOR.replace("PREFIX", "filter")
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn json(o: &Output) -> Value {
    assert!(o.status.success(), "{}", stderr(o));
    serde_json::from_slice(&o.stdout).expect("one JSON document")
}

/// The φy bound and the target's of scheme II, rad.
fn filter_bounds(file: &Path) -> (f64, f64) {
    let d = json(&alignlab(&[
        "filter",
        file.to_str().unwrap(),
        "--json",
        "-q",
    ]));
    let s = &d["schemes"][0];
    (
        s["bound"]["phi_y"].as_f64().unwrap_or_else(|| {
            panic!("no phi_y bound in {}", s["bound"]);
        }),
        s["target"]["bound"].as_f64().unwrap(),
    )
}

/// A time as the messages show it: whole seconds as they are, others to 6 decimals.
fn seconds(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v}")
    } else {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    }
}

fn assert_bad(o: &Output, wants: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit status 2: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    for w in wants {
        assert!(err.contains(w), "names {w:?}: {err}");
    }
}

struct Dir(PathBuf);

impl FileSource for Dir {
    fn read_to_string(&self, path: &str) -> Result<String, String> {
        std::fs::read_to_string(self.0.join(path)).map_err(|e| e.to_string())
    }
}

/// The design's optimum, written by `design --csv`, flown by `filter` from the file: the
/// same profile (the design's evaluator on the profile the filter analysis resolves from the
/// file gives the design's bound to 1e-9), and the filter's own information bound is the
/// design's to 1e-9 too (measured: 6e-15).
#[test]
fn the_design_optimum_flies_from_its_file_with_the_same_bound() {
    let dir = temp_dir("profile-roundtrip");
    let design = write(&dir, "design.toml", &design_text());
    let csv = dir.join("out");
    let doc = json(&alignlab(&[
        "design",
        design.to_str().unwrap(),
        "--json",
        "-q",
        "--csv",
        csv.to_str().unwrap(),
    ]));
    let design_bound = doc["optimal_target_bound"].as_f64().unwrap();
    let table = std::fs::read_to_string(csv.join("design_optimal_profile.csv")).unwrap();
    assert!(table.starts_with("t_s,rate_deg_s\n"), "{table}");
    let last_t: f64 = table
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(last_t, 60.0, "the table ends at the design's T");
    assert_eq!(table.lines().count(), 1 + 8, "one row per knot");

    let profile = "kind = \"tabulated\"\ncsv = \"out/design_optimal_profile.csv\"\nduration_s = 60";
    let filter = write(&dir, "fly.toml", &filter_text(profile));

    // The same evaluator on the profile as the filter analysis reads it from the file.
    let Analysis::Design(ds) =
        alignlab_scenario::load(&design_text(), &[], &alignlab_scenario::NoFiles).unwrap()
    else {
        panic!("a design")
    };
    let Analysis::Filter(fs) = alignlab_scenario::load(
        &std::fs::read_to_string(&filter).unwrap(),
        &[],
        &Dir(dir.clone()),
    )
    .unwrap() else {
        panic!("a filter")
    };
    assert_eq!(fs.duration_s, 60.0);
    let again = ds
        .definition
        .design_objective()
        .unwrap()
        .bound_of(&fs.profile.profile, fs.duration_s)
        .unwrap();
    let rel = (again - design_bound).abs() / design_bound;
    assert!(rel <= 1e-9, "{again} vs {design_bound}: {rel:e}");

    // The filter command flies it for 60 s (the optimum never completes a revolution).
    let (phi_y, target) = filter_bounds(&filter);
    assert_eq!(phi_y, target, "the default target is φy");
    let rel = (phi_y - design_bound).abs() / design_bound;
    assert!(
        rel <= 1e-9,
        "filter {phi_y} vs design {design_bound}: {rel:e}"
    );

    // observability and sensitivity fly the same file unchanged.
    let obs = write(
        &dir,
        "obs.toml",
        &format!(
            "analysis = \"observability\"\nmodel = \"printed\"\nlatitude_deg = 45.0\n[profile]\n{profile}\n\
             [observability]\nfirst_s = 2.0\nsegment_s = 2.0\n[[case]]\nname = \"optimum\"\n"
        ),
    );
    let o = json(&alignlab(&[
        "observability",
        obs.to_str().unwrap(),
        "--json",
        "-q",
    ]));
    assert_eq!(o["scenario"]["cases"][0]["profile"]["end_s"], 60.0);
    let sens = write(
        &dir,
        "sens.toml",
        &format!(
            "analysis = \"sensitivity\"\nmodel = \"printed\"\nlatitude_deg = 45.0\n[profile]\n{profile}\n\
             [sensitivity]\nsample_interval_s = 1.0\n"
        ),
    );
    let s = json(&alignlab(&[
        "sensitivity",
        sens.to_str().unwrap(),
        "--json",
        "-q",
    ]));
    assert_eq!(s["scenario"]["window_end_s"], 60.0);

    // Without the stated duration the one revolution is past the table's end: refused,
    // naming both times.
    let short = write(
        &dir,
        "short.toml",
        &filter_text("kind = \"tabulated\"\ncsv = \"out/design_optimal_profile.csv\""),
    );
    let o = alignlab(&["filter", short.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("profile"), "{err}");
    // A filter run longer than the table: refused, naming both times.
    let o = alignlab(&[
        "filter",
        filter.to_str().unwrap(),
        "--set",
        "filter.duration_s=90",
    ]);
    assert_bad(&o, &["filter.duration_s", "60 s", "90 s"]);
    let o = alignlab(&[
        "filter",
        filter.to_str().unwrap(),
        "--set",
        "profile.duration_s=61",
    ]);
    assert_bad(&o, &["profile.duration_s", "60 s", "61 s"]);
    let o = alignlab(&[
        "filter",
        filter.to_str().unwrap(),
        "--set",
        "profile.revolutions=1",
    ]);
    assert_bad(&o, &["profile.revolutions", "not both"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// PSINS `attrottt` tables of a 2- and a 4-position indexing scheme give the bounds of the
/// built-in indexing profile they describe (the same piecewise-constant rate), and so does
/// the same scheme as an azimuth table; the same rows inline; rows about another axis are
/// refused.
#[test]
fn attrottt_indexing_tables_give_the_built_in_bounds() {
    let dir = temp_dir("profile-attrottt");
    for (positions, dwell, slew_deg_s) in [(2u32, 40.0, 7.0), (4, 30.0, 7.0)] {
        let step = 360.0 / f64::from(positions);
        let slew_s = step / slew_deg_s;
        let mut rows =
            String::from("k, ux, uy, uz, angle_deg, t_rotate_s, t_before_s, t_after_s\n");
        let mut inline = Vec::new();
        let mut az = String::from("t_s, azimuth_deg\n");
        let mut t = 0.0;
        for k in 1..=positions {
            let after = if k == positions { dwell } else { 0.0 };
            // About −z: a positive angle turns the azimuth north towards east (A grows).
            rows.push_str(&format!(
                "{k}, 0, 0, -1, {step}, {slew_s}, {dwell}, {after}\n"
            ));
            inline.push(format!(
                "[{k}, 0, 0, -1, {step}, {slew_s}, {dwell}, {after}]"
            ));
            let a0 = step * f64::from(k - 1);
            az.push_str(&format!("{t}, {a0}\n"));
            t += dwell;
            az.push_str(&format!("{t}, {a0}\n"));
            t += slew_s;
        }
        az.push_str(&format!("{t}, 360\n{}, 360\n", t + dwell));
        // The alignment: one revolution, which ends after the last slew.
        let (table, azt) = (format!("idx{positions}.csv"), format!("az{positions}.csv"));
        write(&dir, &table, &rows);
        write(&dir, &azt, &az);
        let built_in = write(
            &dir,
            "built-in.toml",
            &filter_text(&format!(
                "kind = \"indexing\"\npositions = {positions}\ndwell_s = {dwell}\nslew_rate_deg_s = {slew_deg_s}"
            )),
        );
        let from_rows = write(
            &dir,
            "rows.toml",
            &filter_text(&format!("kind = \"attrottt\"\ncsv = \"{table}\"")),
        );
        let from_inline = write(
            &dir,
            "inline.toml",
            &filter_text(&format!(
                "kind = \"attrottt\"\nrows = [{}]",
                inline.join(", ")
            )),
        );
        let from_az = write(
            &dir,
            "az.toml",
            &filter_text(&format!("kind = \"tabulated\"\ncsv = \"{azt}\"")),
        );
        let want = filter_bounds(&built_in);
        for f in [&from_rows, &from_inline, &from_az] {
            let got = filter_bounds(f);
            for (g, w) in [(got.0, want.0), (got.1, want.1)] {
                let rel = (g - w).abs() / w;
                assert!(
                    rel <= 1e-9,
                    "{positions} positions, {}: {g} vs {w}",
                    f.display()
                );
            }
        }
        // Stated durations: the whole table, final dwell included, flies too.
        let total = f64::from(positions) * (dwell + slew_s) + dwell;
        let o = alignlab(&[
            "filter",
            from_rows.to_str().unwrap(),
            "--set",
            &format!("profile.duration_s={total}"),
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // A turn about the x axis cannot be flown by a platform turned about its vertical.
    write(
        &dir,
        "tilt.csv",
        "k,ux,uy,uz,angle_deg,t_rotate_s,t_before_s,t_after_s\n1,0,0,-1,90,9,30,0\n2,1,0,0,90,9,30,0\n",
    );
    let tilt = write(
        &dir,
        "tilt.toml",
        &filter_text("kind = \"attrottt\"\ncsv = \"tilt.csv\""),
    );
    let o = alignlab(&["filter", tilt.to_str().unwrap()]);
    assert_bad(
        &o,
        &[
            "profile.csv",
            "tilt.csv",
            "line 3",
            "not about the azimuth axis",
        ],
    );
    let o = alignlab(&[
        "filter",
        tilt.to_str().unwrap(),
        "--set",
        "profile.csv=idx4.csv",
        "--set",
        "profile.duration_s=1000",
    ]);
    let total = 4.0 * (30.0 + 90.0 / 7.0) + 30.0;
    assert_bad(
        &o,
        &[
            "profile.duration_s",
            &format!("{} s", seconds(total)),
            "1000 s",
        ],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The sweep's best profile is written as a table that the filter flies, over the best's
/// own alignment time, with the sweep's φy bound (to 1e-9; measured 6e-15).
#[test]
fn the_sweep_best_flies_from_its_file() {
    let dir = temp_dir("profile-sweep-best");
    let sweep = format!(
        r#"
analysis = "sweep"
model = "printed"
latitude_deg = 45.0

[sweep]
objective = "phi_y_bound"
objectives = ["phi_y_bound"]
refine = false

[sweep.constraints]
max_rate_deg_s = 1.5
max_acceleration_deg_s2 = 1.0
max_time_s = 400.0

[sweep.filter]
sample_interval_s = 1.0
noise_sigma_deg_h = 0.01
filter_substeps = 1
{}
[[sweep.family]]
kind = "ramp"
revolutions = 1
ranges.initial_rate_deg_s = {{ min = 0.9, max = 1.5, points = 3 }}
ranges.acceleration_deg_s2 = {{ min = 0.0, max = 0.002, points = 2 }}
"#,
        TRUTH_AND_PRIOR.replace("PREFIX", "sweep.filter")
    );
    let file = write(&dir, "sweep.toml", &sweep);
    let out = dir.join("out");
    let doc = json(&alignlab(&[
        "sweep",
        file.to_str().unwrap(),
        "--json",
        "-q",
        "--csv",
        out.to_str().unwrap(),
    ]));
    let best = &doc["best"];
    let t = best["evaluation"]["alignment_time_s"].as_f64().unwrap();
    let bound = best["evaluation"]["objectives"]["phi_y_bound"]
        .as_f64()
        .unwrap();
    let table = std::fs::read_to_string(out.join("sweep_best_profile.csv")).unwrap();
    assert!(table.starts_with("t_s,rate_deg_s\n"), "{table}");
    let fly = write(
        &dir,
        "fly.toml",
        &filter_text(&format!(
            "kind = \"tabulated\"\ncsv = \"out/sweep_best_profile.csv\"\nduration_s = {t}"
        )),
    );
    let (phi_y, _) = filter_bounds(&fly);
    let rel = (phi_y - bound).abs() / bound;
    assert!(rel <= 1e-9, "filter {phi_y} vs sweep {bound}: {rel:e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The example files of docs/data.md run, and the attrottt example gives the bound of the
/// built-in indexing profile the page says it is.
#[test]
fn the_documented_example_files_run() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/examples");
    let o = alignlab(&[
        "observability",
        examples
            .join("observability-azimuth.toml")
            .to_str()
            .unwrap(),
        "--json",
        "-q",
    ]);
    let d = json(&o);
    assert_eq!(d["scenario"]["cases"][0]["profile"]["end_s"], 180.0);
    let file = examples.join("filter-attrottt.toml");
    let rows = filter_bounds(&file);
    let o = alignlab(&[
        "filter",
        file.to_str().unwrap(),
        "--json",
        "-q",
        "--set",
        "profile={ kind = \"indexing\", positions = 4, dwell_s = 30, slew_rate_deg_s = 7.5, duration_s = 198 }",
    ]);
    let d = json(&o);
    let built_in = d["schemes"][0]["bound"]["phi_y"].as_f64().unwrap();
    assert!(
        (rows.0 - built_in).abs() <= 1e-9 * built_in,
        "{} vs {built_in}",
        rows.0
    );
    let o = alignlab(&[
        "filter",
        file.to_str().unwrap(),
        "--set",
        "profile.duration_s=1000",
    ]);
    assert_bad(
        &o,
        &[
            "profile.duration_s = the alignment ends at 1000 s: expected a time within the profile's table, which ends at 198 s",
        ],
    );
    // The rate table of scheme II is scheme II.
    let o = alignlab(&[
        "filter",
        file.to_str().unwrap(),
        "--json",
        "-q",
        "--set",
        "profile={ kind = \"tabulated\", csv = \"scheme-ii.rate.csv\" }",
    ]);
    let tab = json(&o)["schemes"][0]["bound"]["phi_y"].as_f64().unwrap();
    let o = alignlab(&[
        "filter",
        file.to_str().unwrap(),
        "--json",
        "-q",
        "--set",
        "profile={ kind = \"ramp\", initial_rate_deg_s = 0.5, acceleration_deg_s2 = 0.002777777777777778 }",
    ]);
    let ramp = json(&o)["schemes"][0]["bound"]["phi_y"].as_f64().unwrap();
    assert!((tab - ramp).abs() <= 1e-6 * ramp, "{tab} vs {ramp}");
}

/// `alignlab profile` writes an analysis's profile as attrottt rows and as a table, and
/// both fly with the bound of the profile they were written from; a ramp has no attrottt
/// rows and says why.
#[test]
fn profiles_are_written_as_attrottt_rows_and_tables_that_fly_the_same() {
    let dir = temp_dir("profile-write");
    let built_in = write(
        &dir,
        "built-in.toml",
        &filter_text("kind = \"indexing\"\npositions = 4\ndwell_s = 25\nslew_rate_deg_s = 6"),
    );
    let (rows, table) = (dir.join("rows.csv"), dir.join("table.csv"));
    let o = alignlab(&[
        "profile",
        built_in.to_str().unwrap(),
        "--attrottt",
        rows.to_str().unwrap(),
        "--table",
        table.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&rows).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "k,ux,uy,uz,angle_deg,t_rotate_s,t_before_s,t_after_s"
    );
    assert_eq!(lines.len(), 5, "{text}");
    // Stage 1: rest 25 s, 90° about −z in 15 s (exact digits: 90.00000000000001 is the
    // written slew's round-off); the sequence is written whole, the final rest after the
    // last turn included.
    let first: Vec<f64> = lines[1].split(',').map(|v| v.parse().unwrap()).collect();
    for (got, want) in first
        .iter()
        .zip([1.0, 0.0, 0.0, -1.0, 90.0, 15.0, 25.0, 0.0])
    {
        assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0), "{text}");
    }
    assert!(lines[4].ends_with(",25,25"), "{text}");
    let want = filter_bounds(&built_in);
    for profile in [
        "kind = \"attrottt\"\ncsv = \"rows.csv\"".to_owned(),
        "kind = \"tabulated\"\ncsv = \"table.csv\"".to_owned(),
    ] {
        let f = write(&dir, "again.toml", &filter_text(&profile));
        let got = filter_bounds(&f);
        assert!(
            (got.0 - want.0).abs() <= 1e-9 * want.0,
            "{profile}: {} vs {}",
            got.0,
            want.0
        );
    }
    let ramp = write(
        &dir,
        "ramp.toml",
        &filter_text(
            "kind = \"ramp\"\ninitial_rate_deg_s = 0.5\nacceleration_deg_s2 = 0.002777777777777778",
        ),
    );
    let o = alignlab(&[
        "profile",
        ramp.to_str().unwrap(),
        "--attrottt",
        rows.to_str().unwrap(),
    ]);
    assert_bad(
        &o,
        &[
            "--attrottt",
            "a ramp is not a sequence of constant-rate turns",
        ],
    );
    // A file that exists is the user's until --force: refused, and left as it was; with
    // --force it is replaced whole, and no hidden temporary file is left beside it.
    std::fs::write(&table, "the user's own table\n").unwrap();
    let again = |force: bool| {
        let mut a = vec![
            "profile",
            built_in.to_str().unwrap(),
            "--table",
            table.to_str().unwrap(),
        ];
        if force {
            a.push("--force");
        }
        alignlab(&a)
    };
    assert_bad(&again(false), &["--table", "table.csv exists", "--force"]);
    assert_eq!(
        std::fs::read_to_string(&table).unwrap(),
        "the user's own table\n"
    );
    let o = again(true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&table)
            .unwrap()
            .starts_with("t_s,azimuth_deg\n")
    );
    let hidden: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "{hidden:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A gnss-ins-sim motion definition of the 4-position indexing scheme (type-1 yaw-rate
/// commands, docs/examples) and PSINS `attrottt` rows in their 6- and 7-column shorthand
/// (rests of 10 s; the rest after equal to the rest before) give the bounds of the built-in
/// profiles they describe. A moving, tilted or turned start, a type-2 command, a pitch rate
/// and a latitude other than the analysis's are refused, naming the line and column.
#[test]
fn gnss_ins_sim_motions_and_short_attrottt_rows_give_the_built_in_bounds() {
    let dir = temp_dir("profile-motion");
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/examples");
    let motion = std::fs::read_to_string(examples.join("indexing-4.gnss-ins-sim.csv")).unwrap();
    write(&dir, "motion.csv", &motion);
    let built_in = write(
        &dir,
        "built-in.toml",
        &filter_text(
            "kind = \"indexing\"\npositions = 4\ndwell_s = 30\nslew_rate_deg_s = 7.5\nduration_s = 198",
        ),
    );
    let from_motion = write(
        &dir,
        "motion.toml",
        &filter_text("kind = \"gnss-ins-sim\"\ncsv = \"motion.csv\"\nduration_s = 198"),
    );
    // 6 columns: rests of 10 s before and after each turn; 7: after = before.
    let six = write(
        &dir,
        "six.toml",
        &filter_text(
            "kind = \"attrottt\"\nrows = [[1, 0, 0, -1, 90, 12], [2, 0, 0, -1, 90, 12]]\nduration_s = 88",
        ),
    );
    let six_built_in = write(
        &dir,
        "six-built-in.toml",
        &filter_text(
            "kind = \"piecewise\"\nsegments = [{ duration_s = 10, rate_deg_s = 0 }, { duration_s = 12, rate_deg_s = 7.5 }, { duration_s = 20, rate_deg_s = 0 }, { duration_s = 12, rate_deg_s = 7.5 }, { duration_s = 10, rate_deg_s = 0 }]\nduration_s = 64",
        ),
    );
    write(
        &dir,
        "seven.csv",
        "k, ux, uy, uz, angle_deg, t_rotate_s, t_before_s\n1, 0, 0, -1, 90, 12, 5\n2, 0, 0, -1, 90, 12, 5\n",
    );
    let seven = write(
        &dir,
        "seven.toml",
        &filter_text("kind = \"attrottt\"\ncsv = \"seven.csv\"\nduration_s = 44"),
    );
    let seven_built_in = write(
        &dir,
        "seven-built-in.toml",
        &filter_text(
            "kind = \"piecewise\"\nsegments = [{ duration_s = 5, rate_deg_s = 0 }, { duration_s = 12, rate_deg_s = 7.5 }, { duration_s = 10, rate_deg_s = 0 }, { duration_s = 12, rate_deg_s = 7.5 }, { duration_s = 5, rate_deg_s = 0 }]\nduration_s = 44",
        ),
    );
    // The six-column rows end at 2 × (10 + 12 + 10) = 64 s: flying 88 s is refused.
    let o = alignlab(&["filter", six.to_str().unwrap()]);
    assert_bad(&o, &["profile.duration_s", "64 s", "88 s"]);
    let o = alignlab(&[
        "filter",
        six.to_str().unwrap(),
        "--set",
        "profile.duration_s=64",
        "--json",
        "-q",
    ]);
    let six_bound = json(&o)["schemes"][0]["bound"]["phi_y"].as_f64().unwrap();
    for (got, want) in [
        (filter_bounds(&from_motion), filter_bounds(&built_in)),
        ((six_bound, 0.0), (filter_bounds(&six_built_in).0, 0.0)),
        (filter_bounds(&seven), filter_bounds(&seven_built_in)),
    ] {
        for (g, w) in [(got.0, want.0), (got.1, want.1)] {
            assert!((g - w).abs() <= 1e-9 * w.abs(), "{g} vs {w}");
        }
    }
    // Bad motion definitions: one line naming the file, the line and the column.
    let lines: Vec<&str> = motion.lines().collect();
    let with = |line: usize, text: &str| {
        let mut l = lines.clone();
        l[line] = text;
        l.join("\n")
    };
    for (name, text, wants) in [
        (
            "moving.csv",
            with(1, "45,0,0,10,0,0,0,0,0"),
            vec!["line 2, column ini vx_body (m/s)", "stationary"],
        ),
        (
            "turned.csv",
            with(1, "45,0,0,0,0,0,90,0,0"),
            vec!["line 2, column ini yaw (deg)", "starts at 0"],
        ),
        (
            "tilted.csv",
            with(1, "45,0,0,0,0,0,0,2,0"),
            vec!["line 2, column ini pitch (deg)", "level"],
        ),
        (
            "type2.csv",
            with(4, "2,90,0,0,0,0,0,12,0"),
            vec!["line 5, column command type", "type 1"],
        ),
        (
            "pitch.csv",
            with(4, "1,7.5,1,0,0,0,0,12,0"),
            vec!["line 5, column pitch (deg)", "must be 0"],
        ),
        (
            "short.csv",
            with(4, "1,7.5,0,0,0,0,0,12"),
            vec!["line 5: 8 fields"],
        ),
        (
            "nan.csv",
            with(4, "1,NaN,0,0,0,0,0,12,0"),
            vec!["line 5, column yaw (deg)"],
        ),
        (
            "elsewhere.csv",
            with(1, "30,0,0,0,0,0,0,0,0"),
            vec!["latitude_deg = 45", "ini lat (deg) = 30"],
        ),
    ] {
        write(&dir, name, &text);
        let o = alignlab(&[
            "filter",
            from_motion.to_str().unwrap(),
            "--set",
            &format!("profile.csv={name}"),
        ]);
        let mut w = vec!["profile.csv", name];
        w.extend(wants);
        assert_bad(&o, &w);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
