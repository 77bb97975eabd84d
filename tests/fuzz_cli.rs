//! A property harness over the binary: every analysis kind (observability, sensitivity,
//! filter, sweep, subsets, and the report that runs them), with mutated files, random text
//! and `--set` overrides of random keys to hostile values. Whatever the input:
//!
//! - no panic;
//! - exit status 0, or 2 with exactly one line on stderr (`alignlab: …`);
//! - a bounded run time: the work limit is lowered so that anything allowed is quick, and a
//!   run that outlives [`DEADLINE`] fails the test (it would mean the estimate missed work).
//!
//! The case counts are small (each case is a process); the in-process loader fuzzing of the
//! scenario crate covers many more inputs per second.

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// The longest any case may run.
const DEADLINE: Duration = Duration::from_secs(90);

/// Limits low enough that whatever is allowed runs in a few seconds of a debug build.
const LIMITS: [&str; 4] = ["--max-work", "2e10", "--max-memory-mb", "256"];

const FILES: [&str; 7] = [
    "table1.toml",
    "table2.toml",
    "figs2-6.toml",
    "table3.toml",
    "subsets.toml",
    "sweep-ramp.toml",
    "sweep-families.toml",
];

const VALUES: &[&str] = &[
    "0",
    "-1",
    "1e-9",
    "1e-300",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "-inf",
    "100000000",
    "-9223372036854775808",
    "true",
    "\"\"",
    "\"x\\ny\\u001b[2J\"",
    "[]",
    "[nan, inf, -1]",
    "{}",
    "{ kind = \"default\", ratio = 1 }",
    "{ kind = \"sinusoidal\", mean_rate_deg_s = 1, amplitude_deg_s = 0.5, period_s = 1e-9 }",
    "{ kind = \"indexing\", positions = 100000000, dwell_s = 1, slew_rate_deg_s = 1 }",
    "\"phi_y\"",
    "[\"phi_y\", \"phi_y\"]",
    "0.5",
    "2",
];

/// Every leaf key of a TOML document, dotted as `--set` takes them (`case.0.name`).
fn leaf_keys(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_owned()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                leaf_keys(&join(k), v, out);
            }
        }
        toml::Value::Array(a) if a.iter().all(toml::Value::is_table) && !a.is_empty() => {
            for (i, v) in a.iter().enumerate() {
                leaf_keys(&join(&i.to_string()), v, out);
            }
        }
        _ => out.push(prefix.to_owned()),
    }
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn text_of(name: &str) -> String {
    std::fs::read_to_string(root().join("analyses").join(name)).expect("analysis file")
}

fn keys_of(name: &str) -> Vec<String> {
    let doc: toml::Value = toml::from_str(&text_of(name)).expect("valid TOML");
    let mut keys = Vec::new();
    leaf_keys("", &doc, &mut keys);
    keys
}

/// The analysis kinds as the binary's registry lists them (`alignlab kinds --json`).
fn kinds() -> &'static [serde_json::Value] {
    static KINDS: OnceLock<Vec<serde_json::Value>> = OnceLock::new();
    KINDS.get_or_init(|| {
        let o = Command::new(env!("CARGO_BIN_EXE_alignlab"))
            .args(["kinds", "--json"])
            .output()
            .expect("spawn");
        assert!(o.status.success(), "alignlab kinds --json failed");
        serde_json::from_slice(&o.stdout).expect("a JSON list")
    })
}

/// The command that runs files of `name`'s kind: its `analysis` value, looked up in the
/// registry.
fn command_of(name: &str) -> String {
    let doc: toml::Table = toml::from_str(&text_of(name)).expect("valid TOML");
    let kind = doc["analysis"].as_str().expect("an analysis kind");
    kinds()
        .iter()
        .find(|k| k["name"] == kind)
        .and_then(|k| k["command"].as_str())
        .unwrap_or_else(|| panic!("{name}: no command runs analysis = {kind:?}"))
        .to_owned()
}

#[test]
fn the_fuzzed_files_have_commands_and_the_registry_lists_every_kind_once() {
    for name in FILES {
        assert!(!command_of(name).is_empty());
    }
    let mut names: Vec<&str> = kinds().iter().filter_map(|k| k["name"].as_str()).collect();
    let n = names.len();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), n, "{names:?}");
    assert!(names.contains(&"observability") && names.contains(&"conclusions"));
}

/// Run alignlab with `args` under the deadline; check the properties.
fn run_checked(args: &[String]) -> Result<(), TestCaseError> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_alignlab"))
        .args(args)
        .args(LIMITS)
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if start.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            return Err(TestCaseError::fail(format!(
                "{args:?} ran longer than {DEADLINE:?}"
            )));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read as _;
        let _ = e.read_to_string(&mut err);
    }
    prop_assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    match status.code() {
        Some(0) => prop_assert!(
            err.trim().is_empty(),
            "{args:?}: success with stderr {err:?}"
        ),
        Some(2) => {
            prop_assert_eq!(err.trim_end().lines().count(), 1, "{:?}: {:?}", args, err);
            prop_assert!(err.starts_with("alignlab: "), "{args:?}: {err:?}");
            prop_assert!(
                !err.trim_end().chars().any(char::is_control),
                "{args:?}: control characters in {err:?}"
            );
        }
        other => prop_assert!(false, "{args:?}: exit {other:?}, stderr {err:?}"),
    }
    Ok(())
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "alignlab-fuzz-{}-{tag}-{}",
        std::process::id(),
        rand_suffix()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch");
    d
}

fn rand_suffix() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

/// The file with one line deleted, duplicated or replaced.
fn mutate_text(text: &str, line: usize, how: u8, junk: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let i = line % lines.len().max(1);
    match how % 3 {
        0 => {
            lines.remove(i);
        }
        1 => {
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        _ => lines[i] = junk.to_owned(),
    }
    lines.join("\n")
}

fn overrides(name: &str, picks: &[(usize, usize)]) -> Vec<String> {
    let keys = keys_of(name);
    let mut args = Vec::new();
    for (k, v) in picks {
        args.push("--set".to_owned());
        args.push(format!(
            "{}={}",
            keys[k % keys.len()],
            VALUES[v % VALUES.len()]
        ));
    }
    args
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10, failure_persistence: None, ..ProptestConfig::default() })]

    /// Every analysis file with `--set` overrides of its own keys to hostile values, run by
    /// its command (and sometimes by another).
    #[test]
    fn overrides_of_every_kind(file in 0usize..FILES.len(),
                               picks in prop::collection::vec((0usize..500, 0usize..100), 1..3),
                               wrong_command in 0u8..8) {
        let name = FILES[file];
        let mut args = vec![
            if wrong_command == 0 { "observability".to_owned() } else { command_of(name) },
            format!("analyses/{name}"),
        ];
        args.extend(overrides(name, &picks));
        run_checked(&args)?;
    }

    /// Every analysis file with a line deleted, duplicated or replaced by junk.
    #[test]
    fn mutated_files_of_every_kind(file in 0usize..FILES.len(), line in 0usize..200, how in 0u8..3,
                                   junk in prop_oneof![
                                       Just("[[case]]".to_owned()), Just("[profile]".to_owned()),
                                       Just("kind = \"tabulated\"".to_owned()),
                                       Just("points = 100000".to_owned()),
                                       Just("runs = 1000000000".to_owned()),
                                       "[a-z_]{1,12} = [0-9.e-]{1,8}",
                                       "\\PC{0,30}",
                                   ]) {
        let name = FILES[file];
        let dir = scratch("mut");
        let p = write(&dir, name, &mutate_text(&text_of(name), line, how, &junk));
        run_checked(&[command_of(name), p.display().to_string()])?;
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// `alignlab report --analyses DIR` over one mutated file of any kind: the report either
    /// is written or refused; a refused report leaves no output folder.
    #[test]
    fn reports_of_mutated_files(file in 0usize..FILES.len(),
                                picks in prop::collection::vec((0usize..500, 0usize..100), 1..2)) {
        let name = FILES[file];
        let dir = scratch("report");
        let analyses = dir.join("analyses");
        std::fs::create_dir_all(&analyses).expect("dir");
        // The override applied in the file itself: `report` takes no --set.
        let mut doc: toml::Table = toml::from_str(&text_of(name)).expect("toml");
        let keys = keys_of(name);
        for (k, v) in &picks {
            let key = &keys[k % keys.len()];
            let value: Option<toml::Value> = toml::from_str::<toml::Table>(&format!("v = {}", VALUES[v % VALUES.len()]))
                .ok()
                .and_then(|t| t.get("v").cloned());
            if let Some(value) = value {
                set_path(&mut doc, key, value);
            }
        }
        write(&analyses, name, &toml::to_string(&doc).unwrap_or_default());
        let out = dir.join("report");
        run_checked(&[
            "report".to_owned(), "--quiet".to_owned(),
            "--analyses".to_owned(), analyses.display().to_string(),
            "--out".to_owned(), out.display().to_string(),
        ])?;
        // Written whole or not at all.
        prop_assert!(!out.exists() || out.join("index.md").is_file());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Random `--set` keys and values (not only the file's) never break the one-line rule.
    #[test]
    fn random_overrides(file in 0usize..FILES.len(), key in "[a-z_.0-9]{1,24}", value in "\\PC{0,16}") {
        let name = FILES[file];
        run_checked(&[
            command_of(name), format!("analyses/{name}"),
            "--set".to_owned(), format!("{key}={value}"),
        ])?;
    }
}

/// Set the dotted `key` (table keys and array indices) of `doc` to `value`, if it exists.
fn set_path(doc: &mut toml::Table, key: &str, value: toml::Value) {
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur: &mut toml::Value = match doc.get_mut(parts[0]) {
        Some(v) => v,
        None => return,
    };
    for p in &parts[1..] {
        let next = match cur {
            toml::Value::Table(t) => t.get_mut(*p),
            toml::Value::Array(a) => p.parse::<usize>().ok().and_then(|i| a.get_mut(i)),
            _ => None,
        };
        match next {
            Some(n) => cur = n,
            None => return,
        }
    }
    *cur = value;
}
