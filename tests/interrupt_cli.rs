//! Interrupts at random moments: every writing command, interrupted by SIGINT or SIGTERM at
//! a random moment of its run (from its start to past its usual end), leaves its output
//! folder holding either the previous output (with the user's file beside it) or the complete
//! new one — never a part — and never exits with status 0 after saying "interrupted".

mod common;
use common::{alignlab, leftovers, stderr, temp_dir};

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Every file below `dir` with its bytes (links are not followed).
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    common::files(dir)
        .into_iter()
        .map(|f| {
            let b = std::fs::read(dir.join(&f)).unwrap_or_default();
            (f, b)
        })
        .collect()
}

/// Put `files` back as the whole content of `dir`.
fn restore(dir: &Path, files: &[(String, Vec<u8>)]) {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    for (f, b) in files {
        let p = dir.join(f);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, b).unwrap();
    }
}

/// A small, seeded generator (xorshift64*) of the moments: the same on every run of the test
/// (another seed with `ALIGNLAB_INTERRUPT_SEED`); the seed is printed on failure.
struct Moments(u64);

impl Moments {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn run(args: &[String]) -> std::process::Output {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    alignlab(&a)
}

/// Interrupt `new` (writing into `target`) `tries` times at random moments; before each try
/// the folder holds `old`. Returns how many tries were interrupted before the commit and how
/// many finished the new output.
fn interrupt_at_random(
    name: &str,
    target: &Path,
    old_args: &[String],
    new_args: &[String],
    tries: usize,
) -> (usize, usize) {
    // The previous output, with a file of the user's beside it.
    let _ = std::fs::remove_dir_all(target);
    let o = run(old_args);
    assert!(o.status.success(), "{name}: old run: {}", stderr(&o));
    std::fs::write(target.join("NOTES.md"), "the user's notes").unwrap();
    let old = snapshot(target);
    // The complete new output: a run that is not interrupted, over the old one.
    let start = Instant::now();
    let o = run(new_args);
    let took = start.elapsed().as_secs_f64();
    assert!(o.status.success(), "{name}: new run: {}", stderr(&o));
    let new = snapshot(target);
    assert_ne!(new, old, "{name}: the new output differs from the old one");
    assert!(
        new.iter()
            .any(|(f, b)| f == "NOTES.md" && b == b"the user's notes"),
        "{name}: the user's file is kept"
    );
    let seed = std::env::var("ALIGNLAB_INTERRUPT_SEED")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .unwrap_or(0x9e37_79b9_7f4a_7c15)
        | 1;
    let mut moments = Moments(seed);
    let (mut before, mut after) = (0, 0);
    for i in 0..tries {
        restore(target, &old);
        let delay = moments.next() * took * 1.2;
        let signal = if i % 2 == 0 { "-INT" } else { "-TERM" };
        let a: Vec<&str> = new_args.iter().map(String::as_str).collect();
        let child = Command::new(env!("CARGO_BIN_EXE_alignlab"))
            .args(&a)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        std::thread::sleep(Duration::from_secs_f64(delay));
        let _ = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status();
        let o = child.wait_with_output().expect("wait");
        let err = stderr(&o);
        let now = snapshot(target);
        let what = format!(
            "{name}, try {i} (seed {seed}), {signal} after {delay:.3} s of {took:.3} s: status {:?}, stderr {err:?}",
            o.status.code()
        );
        assert!(!err.contains("panicked"), "{what}");
        if err.contains("interrupted") {
            assert_eq!(o.status.code(), Some(130), "{what}");
            assert_eq!(err.trim_end().lines().count(), 1, "{what}");
        }
        match o.status.code() {
            // Finished before the signal (or died of it before the handler was installed):
            // the new output whole, or nothing touched.
            Some(0) => assert!(now == new, "{what}: the complete new output"),
            None => assert!(now == old, "{what}: killed before any work"),
            Some(130) => {
                assert!(err.contains("interrupted"), "{what}");
                if now == old {
                    before += 1;
                } else {
                    assert!(now == new, "{what}: the old output or the complete new one");
                    assert!(err.contains("written in full"), "{what}");
                    after += 1;
                }
            }
            Some(_) => panic!("{what}"),
        }
        assert!(
            leftovers(target).is_empty(),
            "{what}: {:?}",
            leftovers(target)
        );
    }
    (before, after)
}

fn args(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| (*s).to_owned()).collect()
}

const TRIES: usize = 50;

fn check(name: &str, target: &Path, old: &[String], new: &[String]) {
    let (before, _after) = interrupt_at_random(name, target, old, new, TRIES);
    assert!(
        before > 0,
        "{name}: some of {TRIES} interrupts arrive before the commit"
    );
}

#[test]
fn an_interrupted_report_is_the_old_or_the_complete_new_one() {
    let dir = temp_dir("interrupt-report");
    let analyses = dir.join("analyses");
    std::fs::create_dir_all(&analyses).unwrap();
    std::fs::copy("analyses/table1.toml", analyses.join("table1.toml")).unwrap();
    let out = dir.join("report");
    let (o, a) = (out.display().to_string(), analyses.display().to_string());
    let base = ["report", "-q", "--out", &o, "--analyses", &a];
    let mut old = args(&base);
    old.extend(args(&["--set", "latitude_deg=30"]));
    check("report", &out, &old, &args(&base));
    // The report is current: a check that is not interrupted passes; an interrupted one
    // gives no verdict and leaves no temporary folder.
    let current = run(&args(&base));
    assert!(current.status.success(), "{}", stderr(&current));
    for i in 0..10 {
        let child = Command::new(env!("CARGO_BIN_EXE_alignlab"))
            .args(["report", "--check", "--out", &o, "--analyses", &a])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        let pid = child.id();
        std::thread::sleep(Duration::from_millis(10 * i));
        let _ = Command::new("kill")
            .args(["-INT", &pid.to_string()])
            .status();
        let o = child.wait_with_output().expect("wait");
        let err = stderr(&o);
        match o.status.code() {
            Some(130) => {
                assert!(!err.contains("stale"), "{err}");
                assert_eq!(err.trim_end().lines().count(), 1, "{err}");
            }
            Some(0) | None => {}
            Some(c) => panic!("status {c}: {err}"),
        }
        let tmp = std::env::temp_dir().join(format!("alignlab-check-{pid}"));
        assert!(!tmp.exists(), "{} left behind", tmp.display());
    }
}

#[test]
fn interrupted_sensitivity_figures_are_the_old_or_the_complete_new_ones() {
    let dir = temp_dir("interrupt-sensitivity");
    let out = dir.join("figs");
    let o = out.display().to_string();
    let base = ["sensitivity", "analyses/figs2-6.toml", "-q", "--out", &o];
    let mut old = args(&base);
    old.extend(args(&["--set", "latitude_deg=30"]));
    check("sensitivity", &out, &old, &args(&base));
}

/// A design small enough for a debug build (8 knots over 60 s, one family, one random
/// start, five iterations), without the Monte Carlo.
const SMALL: &str = r#"
analysis = "design"
model = "printed"
title = "Small design"
latitude_deg = 45.0

[design]
knots = 8
random_starts = 1
seed = 1
max_iterations = 5
monte_carlo_runs = 0
truth_substeps = 2
consistency_runs = 0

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

[sweep.filter.truth]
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

[sweep.filter.prior_sigma]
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

[[sweep.family]]
kind = "revolutions"
ranges.rate_deg_s = { min = 1.0, max = 1.5, points = 2 }
ranges.revolutions = { min = 0.1, max = 0.2, points = 2 }
"#;

fn tiny_design(dir: &Path) -> PathBuf {
    let p = dir.join("tiny-design.toml");
    std::fs::write(&p, SMALL).unwrap();
    p
}

#[test]
fn an_interrupted_design_is_the_old_or_the_complete_new_one() {
    let dir = temp_dir("interrupt-design");
    let file = tiny_design(&dir).display().to_string();
    let out = dir.join("design");
    let o = out.display().to_string();
    let base = ["design", &file, "-q", "--out", &o, "--csv", &o];
    let mut old = args(&base);
    old.extend(args(&["--set", "latitude_deg=30"]));
    check("design", &out, &old, &args(&base));
}

fn small_sweep(dir: &Path) -> PathBuf {
    let p = dir.join("small.toml");
    std::fs::write(
        &p,
        r#"analysis = "sweep"
model = "printed"
latitude_deg = 45.0
[sweep]
objectives = ["phi_y_bound"]
refine = false
[sweep.constraints]
max_rate_deg_s = 1.5
max_time_s = 360.0
[[sweep.family]]
kind = "ramp"
ranges.initial_rate_deg_s = { min = 0.5, max = 1.5, points = 3 }
ranges.acceleration_deg_s2 = { min = 0.0, max = 0.002777777777777778, points = 2 }
"#,
    )
    .unwrap();
    p
}

#[test]
fn an_interrupted_sweep_is_the_old_or_the_complete_new_one() {
    let dir = temp_dir("interrupt-sweep");
    let file = small_sweep(&dir).display().to_string();
    let out = dir.join("sweep");
    let o = out.display().to_string();
    // --csv inside --out: one folder, staged together.
    let csv = out.join("csv").display().to_string();
    let base = ["sweep", &file, "-q", "--out", &o, "--csv", &csv];
    let mut old = args(&base);
    old.extend(args(&["--set", "latitude_deg=30"]));
    check("sweep", &out, &old, &args(&base));
}
