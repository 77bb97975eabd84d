//! The JSON contract, machine-checked: `docs/schema/NAME.json` is what the Rust types give
//! (`alignlab schema NAME`), every command's real `--json` output on the shipped analyses
//! validates against the committed schema, so do the documents of the committed report, and
//! a broken document does not.

mod common;
use common::{alignlab, stderr, stdout, temp_dir};

use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Every document with a schema, as the binary lists them (`alignlab schema` without a
/// name: the registry's analysis kinds, then the tools').
fn documents() -> Vec<String> {
    let o = alignlab(&["schema"]);
    assert!(o.status.success(), "schema: {}", stderr(&o));
    stdout(&o).lines().map(str::to_owned).collect()
}

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn schema_path(name: &str) -> PathBuf {
    repo()
        .join("docs")
        .join("schema")
        .join(format!("{name}.json"))
}

/// The committed schema `docs/schema/NAME.json`.
fn committed(name: &str) -> Value {
    let p = schema_path(name);
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; write it with `cargo run -- schema {name} > docs/schema/{name}.json`",
            p.display()
        )
    });
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn validator(name: &str) -> jsonschema::Validator {
    jsonschema::draft202012::new(&committed(name))
        .unwrap_or_else(|e| panic!("docs/schema/{name}.json is not a valid schema: {e}"))
}

/// The first validation errors of `doc` against `name`'s schema, with where they are.
fn errors(name: &str, doc: &Value) -> Vec<String> {
    validator(name)
        .iter_errors(doc)
        .take(8)
        .map(|e| format!("{} (at {})", e, e.instance_path()))
        .collect()
}

fn assert_valid(name: &str, doc: &Value, what: &str) {
    let errs = errors(name, doc);
    assert!(
        errs.is_empty(),
        "{what} does not match docs/schema/{name}.json:\n  {}",
        errs.join("\n  ")
    );
}

/// Run `alignlab ARGS` (with `--json` among them) and parse its one document.
fn json(args: &[&str]) -> Value {
    let o = alignlab(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).unwrap_or_else(|e| panic!("{args:?}: {e}"))
}

#[test]
fn committed_schemas_are_what_the_types_give() {
    let documents = documents();
    assert!(documents.len() >= 10, "{documents:?}");
    for name in &documents {
        let name = name.as_str();
        let o = alignlab(&["schema", name]);
        assert!(o.status.success(), "schema {name}: {}", stderr(&o));
        let generated = stdout(&o);
        let on_disk = std::fs::read_to_string(schema_path(name)).unwrap_or_default();
        assert!(
            generated == on_disk,
            "docs/schema/{name}.json is stale (the types of its document changed); regenerate it with\n  cargo run -- schema {name} > docs/schema/{name}.json"
        );
    }
    // No schema of a document that no longer exists.
    let mut files: Vec<String> = std::fs::read_dir(repo().join("docs").join("schema"))
        .expect("docs/schema")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut want: Vec<String> = documents.iter().map(|n| format!("{n}.json")).collect();
    want.sort();
    assert_eq!(files, want, "docs/schema holds one file per document");
}

#[test]
fn the_schema_command_refuses_an_unknown_document() {
    let o = alignlab(&["schema", "nonsense"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
}

#[test]
fn observability_output_matches_its_schema() {
    for file in ["analyses/table1.toml", "analyses/table2.toml"] {
        let doc = json(&["observability", file, "--json"]);
        assert_valid("observability", &doc, file);
    }
    // A case that is no longer the paper's: its paper values are null, and a
    // rank-deficient SOM's condition number (∞) is null too.
    let doc = json(&[
        "observability",
        "analyses/table1.toml",
        "--set",
        "latitude_deg=30",
        "--json",
    ]);
    assert!(doc["cases"][0]["paper_rank"].is_null());
    assert!(
        doc["cases"][0]["condition_number"].is_null(),
        "rank 12 of 15"
    );
    assert_valid("observability", &doc, "table1 at 30°");
}

#[test]
fn sensitivity_output_matches_its_schema() {
    let doc = json(&["sensitivity", "analyses/figs2-6.toml", "--json"]);
    assert_valid("sensitivity", &doc, "figs2-6");
}

#[test]
fn filter_output_matches_its_schema() {
    // Table 3 with its noise-density fit (the `noise_fit` member) and without.
    for file in ["analyses/table3.toml", "analyses/table3-paper-noise.toml"] {
        let doc = json(&["filter", file, "--runs", "2", "--json", "-q"]);
        assert_valid("filter", &doc, file);
    }
}

#[test]
fn subsets_output_matches_its_schema() {
    let doc = json(&[
        "subsets",
        "analyses/subsets.toml",
        "--set",
        "subsets.drop_up_to=1",
        "--json",
    ]);
    assert!(
        doc["nuisance"].is_array(),
        "the nuisance study is in the file"
    );
    assert_valid("subsets", &doc, "subsets");
}

/// The ramp sweep on a 4 × 3 grid, with a short refinement.
const SMALL_RAMP: [&str; 8] = [
    "--set",
    "sweep.family.0.ranges.initial_rate_deg_s.points=4",
    "--set",
    "sweep.family.0.ranges.acceleration_deg_s2.points=3",
    "--set",
    "sweep.refine_starts=1",
    "--set",
    "sweep.refine_iterations=5",
];

#[test]
fn sweep_shard_and_merge_outputs_match_their_schemas() {
    let mut args = vec!["sweep", "analyses/sweep-ramp.toml", "--json", "-q"];
    args.extend(SMALL_RAMP);
    let whole = json(&args);
    assert_valid("sweep", &whole, "sweep-ramp");

    let dir = temp_dir("schema-shards");
    let mut shards = Vec::new();
    for i in 1..=2 {
        let spec = format!("{i}/2");
        let mut a = args.clone();
        a.extend(["--shard", spec.as_str()]);
        let shard = json(&a);
        assert_valid("sweep_shard", &shard, &format!("shard {spec}"));
        let p = dir.join(format!("s{i}.json"));
        std::fs::write(&p, serde_json::to_string(&shard).unwrap()).unwrap();
        shards.push(p);
    }
    let paths: Vec<&str> = shards.iter().map(|p| p.to_str().unwrap()).collect();
    let mut merge = vec!["sweep", "merge", "--json"];
    merge.extend(paths);
    let merged = json(&merge);
    assert_valid("sweep", &merged, "sweep merge");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn filter_shards_and_their_merge_match_their_schemas() {
    let dir = temp_dir("schema-mc-shards");
    let file = dir.join("mc.toml");
    std::fs::write(
        &file,
        "analysis = \"filter\"\nmodel = \"printed\"\nlatitude_deg = 45.0\n[profile]\nkind = \"ramp\"\n\
         initial_rate_deg_s = 0.5\nacceleration_deg_s2 = 0.002777777777777778\n[filter]\nduration_s = 30.0\n\
         [filter.monte_carlo]\nruns = 128\nseed = 2\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let mut shards = Vec::new();
    for i in 1..=2 {
        let spec = format!("{i}/2");
        let shard = json(&["filter", f, "--shard", spec.as_str(), "-q"]);
        assert_valid("filter_shard", &shard, &format!("filter shard {spec}"));
        let p = dir.join(format!("mc{i}.json"));
        std::fs::write(&p, serde_json::to_string(&shard).unwrap()).unwrap();
        shards.push(p);
    }
    let merged = json(&[
        "filter",
        "merge",
        f,
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--json",
    ]);
    assert_valid("filter", &merged, "filter merge");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_with_every_family_and_the_lens_study_matches_its_schema() {
    let mut args = vec!["sweep", "analyses/sweep-families.toml", "--json", "-q"];
    let sets = [
        "sweep.refine_starts=1",
        "sweep.refine_iterations=3",
        "sweep.lens.profiles=4",
        "sweep.lens.runs=2",
        "sweep.family.0.ranges.initial_rate_deg_s.points=3",
        "sweep.family.0.ranges.acceleration_deg_s2.points=2",
        "sweep.family.1.samples=6",
        "sweep.family.2.samples=4",
        "sweep.family.3.ranges.dwell_s.points=2",
        "sweep.family.3.ranges.slew_rate_deg_s.points=2",
        "sweep.family.4.ranges.dwell_s.points=2",
        "sweep.family.4.ranges.slew_rate_deg_s.points=2",
        "sweep.family.5.ranges.rate_deg_s.points=2",
        "sweep.family.5.ranges.swing_deg.points=2",
        "sweep.family.6.ranges.rate_deg_s.points=2",
        "sweep.family.6.ranges.revolutions.points=2",
    ];
    for s in &sets {
        args.extend(["--set", s]);
    }
    let doc = json(&args);
    assert!(
        doc["lens"].is_object() || doc["lens_not_run"].is_string(),
        "the lens study is in the file"
    );
    assert_valid("sweep", &doc, "sweep-families");
}

#[test]
fn design_output_matches_its_schema() {
    let doc = json(&[
        "design",
        "analyses/design-360.toml",
        "--set",
        "design.knots=8",
        "--set",
        "design.random_starts=1",
        "--set",
        "design.max_iterations=3",
        "--set",
        // The smallest verifying Monte Carlo; the NEES study is left out here (the report's
        // design documents, validated below, carry it).
        "design.monte_carlo_runs=500",
        "--set",
        "design.consistency_runs=0",
        "--set",
        "sweep.refine_starts=1",
        "--set",
        "sweep.refine_iterations=3",
        "--set",
        "sweep.family.0.ranges.initial_rate_deg_s.points=2",
        "--set",
        "sweep.family.0.ranges.acceleration_deg_s2.points=2",
        "--set",
        "sweep.family.1.samples=2",
        "--set",
        "sweep.family.2.samples=2",
        "--set",
        "sweep.family.3.ranges.dwell_s.points=2",
        "--set",
        "sweep.family.3.ranges.slew_rate_deg_s.points=2",
        "--set",
        "sweep.family.4.ranges.dwell_s.points=2",
        "--set",
        "sweep.family.4.ranges.slew_rate_deg_s.points=2",
        "--set",
        "sweep.family.5.ranges.rate_deg_s.points=2",
        "--set",
        "sweep.family.5.ranges.swing_deg.points=2",
        "--set",
        "sweep.family.6.ranges.rate_deg_s.points=2",
        "--set",
        "sweep.family.6.ranges.revolutions.points=2",
        "--json",
    ]);
    assert_valid("design", &doc, "design-360");
}

#[test]
fn models_output_matches_its_schema() {
    let doc = json(&["models", "--json"]);
    assert_valid("models", &doc, "models");
    let doc = json(&[
        "allan",
        "docs/examples/gyro-static.csv",
        "--json",
        "--replicas",
        "4",
    ]);
    assert_valid("allan", &doc, "allan");
}

#[test]
fn the_committed_report_documents_match_their_schemas() {
    // The report's JSON files are the commands' documents at full size (200 Monte Carlo
    // runs, whole sweeps, 32-knot designs).
    let mut checked = 0;
    let documents = documents();
    for entry in std::fs::read_dir(repo().join("reports").join("paper")).expect("reports/paper") {
        let p = entry.expect("entry").path();
        if p.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let Some(kind) = doc.get("analysis").and_then(Value::as_str) else {
            continue;
        };
        if documents.iter().any(|d| d == kind) {
            assert_valid(kind, &doc, &p.display().to_string());
            checked += 1;
        }
    }
    assert!(checked >= 10, "only {checked} report documents checked");
}

/// A change that breaks a document.
type Mutation = Box<dyn Fn(&mut Value)>;

/// The Table 1 document, for the mutation tests below.
fn table1() -> Value {
    json(&["observability", "analyses/table1.toml", "--json"])
}

#[test]
fn the_schemas_reject_a_broken_document() {
    let good = table1();
    assert_valid("observability", &good, "table1");
    let broken: Vec<(&str, Mutation)> = vec![
        (
            "a number written as a string",
            Box::new(|d| d["cases"][0]["rank"] = json!("12")),
        ),
        (
            "a required key missing",
            Box::new(|d| {
                d["cases"][0]
                    .as_object_mut()
                    .unwrap()
                    .remove("singular_values");
            }),
        ),
        (
            "an unknown key (drift)",
            Box::new(|d| d["cases"][0]["rank_estimate"] = json!(12)),
        ),
        (
            "another document's kind",
            Box::new(|d| d["analysis"] = json!("filter")),
        ),
        (
            "a state map keyed by a name that is no state",
            Box::new(|d| d["scenario"]["linearization_point"]["phi_q"] = json!(0.0)),
        ),
        (
            "a unit entry without its factor",
            Box::new(|d| {
                d["units"]["phi_y"]
                    .as_object_mut()
                    .unwrap()
                    .remove("per_si");
            }),
        ),
        (
            "a profile of an unknown kind",
            Box::new(|d| d["scenario"]["cases"][0]["profile"]["profile"]["kind"] = json!("spin")),
        ),
        (
            "a negative count",
            Box::new(|d| d["cases"][0]["rows"] = json!(-1)),
        ),
    ];
    for (what, f) in &broken {
        let mut doc = good.clone();
        f(&mut doc);
        assert_ne!(doc, good, "{what}: the mutation changed nothing");
        assert!(
            !errors("observability", &doc).is_empty(),
            "the schema accepts {what}"
        );
    }
    // A non-finite number (written as null) is part of the contract.
    let mut doc = good.clone();
    doc["cases"][0]["singular_values"][0] = Value::Null;
    assert_valid("observability", &doc, "a NaN singular value");
}

#[test]
fn filter_state_maps_reject_keys_that_are_not_states() {
    let mut doc = serde_json::from_str::<Value>(
        &std::fs::read_to_string(repo().join("reports/paper/table3.json")).unwrap(),
    )
    .unwrap();
    assert_valid("filter", &doc, "table3");
    doc["schemes"][0]["bound"]["phi_q"] = json!(1e-5);
    assert!(!errors("filter", &doc).is_empty(), "phi_q accepted");
    // The consider budget has one key besides the states.
    let mut ok = doc.clone();
    ok["schemes"][0]["bound"]
        .as_object_mut()
        .unwrap()
        .remove("phi_q");
    assert!(ok["schemes"][0]["consider"]["model_mismatch"].is_object());
    assert_valid("filter", &ok, "table3 again");
    // A filter document is not an observability one.
    assert!(!errors("observability", &ok).is_empty());
}
