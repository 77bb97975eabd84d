//! Output folders as a user lays them out: `--csv` inside or aliased to `--out`, links, the
//! working folder, the user's files beside alignlab's; limits and input sizes refused with
//! one line naming the flag or the file.

mod common;
use common::{files, leftovers, stderr, temp_dir};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run `alignlab` with `args` from `cwd`.
fn alignlab_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_alignlab"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the alignlab binary runs")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn table1() -> String {
    root().join("analyses/table1.toml").display().to_string()
}

fn one_line(o: &Output, code: i32, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(needle), "{needle:?} in {err}");
}

/// A sweep of six ramps: fast in a debug build, with figures and CSV files.
fn small_sweep(dir: &Path) -> String {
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
    p.display().to_string()
}

const EVALUATIONS: &str = "sweep_evaluations.csv";

#[test]
fn a_csv_folder_inside_or_aliased_to_the_out_folder_is_written_with_it() {
    let dir = temp_dir("nested");
    let file = small_sweep(&dir);
    // --csv inside --out.
    let o = alignlab_in(
        &dir,
        &["sweep", &file, "--out", "figs", "--csv", "figs/csv"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let written = files(&dir.join("figs"));
    assert!(
        written.contains(&format!("csv/{EVALUATIONS}")),
        "{written:?}"
    );
    assert!(written.iter().any(|f| f.ends_with(".png")), "{written:?}");
    // Every "wrote" line names a file that is there.
    for line in stderr(&o).lines() {
        if let Some(p) = line.strip_prefix("wrote ") {
            let p = p.split(" (").next().unwrap();
            assert!(dir.join(p).exists() || Path::new(p).exists(), "{line}");
        }
    }
    assert!(leftovers(&dir.join("figs")).is_empty());
    // The same folder spelt two ways.
    let o = alignlab_in(
        &dir,
        &["sweep", &file, "-q", "--csv", "./out", "--out", "out"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let written = files(&dir.join("out"));
    assert!(written.contains(&EVALUATIONS.to_owned()), "{written:?}");
    assert!(written.iter().any(|f| f.ends_with(".png")), "{written:?}");
    // --out inside --csv: the same, the other way round.
    let o = alignlab_in(
        &dir,
        &["sweep", &file, "-q", "--csv", "c", "--out", "c/../c/figs"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let written = files(&dir.join("c"));
    assert!(written.contains(&EVALUATIONS.to_owned()), "{written:?}");
    assert!(
        written.iter().any(|f| f.starts_with("figs/")),
        "{written:?}"
    );
    assert!(leftovers(&dir.join("c")).is_empty());
}

#[test]
fn a_folder_of_the_users_inside_the_out_folder_is_not_overwritten() {
    let dir = temp_dir("nested-user");
    let file = small_sweep(&dir);
    let o = alignlab_in(&dir, &["sweep", &file, "-q", "--out", "figs"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::create_dir_all(dir.join("figs/mine")).unwrap();
    std::fs::write(dir.join("figs/mine").join(EVALUATIONS), "my own data").unwrap();
    let o = alignlab_in(
        &dir,
        &["sweep", &file, "-q", "--out", "figs", "--csv", "figs/mine"],
    );
    one_line(&o, 2, "--force");
    assert_eq!(
        std::fs::read_to_string(dir.join("figs/mine").join(EVALUATIONS)).unwrap(),
        "my own data"
    );
    assert!(leftovers(&dir.join("figs")).is_empty());
    let o = alignlab_in(
        &dir,
        &[
            "sweep",
            &file,
            "-q",
            "--force",
            "--out",
            "figs",
            "--csv",
            "figs/mine",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(dir.join("figs/mine").join(EVALUATIONS)).unwrap();
    assert!(text.starts_with("family,"), "{text:.80}");
}

#[test]
fn the_users_files_and_git_folder_beside_a_report_are_kept() {
    let dir = temp_dir("report-keeps");
    let analyses = dir.join("analyses");
    std::fs::create_dir_all(&analyses).unwrap();
    std::fs::copy(
        root().join("analyses/table1.toml"),
        analyses.join("table1.toml"),
    )
    .unwrap();
    let out = dir.join("report");
    let (o_s, a_s) = (out.display().to_string(), analyses.display().to_string());
    let report = |extra: &[&str]| {
        let mut a = vec!["report", "-q", "--out", &o_s, "--analyses", &a_s];
        a.extend_from_slice(extra);
        alignlab_in(&dir, &a)
    };
    let o = report(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let first = files(&out);
    assert!(first.contains(&".alignlab-output".to_owned()), "{first:?}");
    // The user publishes the report as its own repository and adds notes.
    std::fs::create_dir_all(out.join(".git/objects")).unwrap();
    std::fs::write(out.join(".git/HEAD"), "ref: refs/heads/main\n").unwrap();
    std::fs::write(out.join("NOTES.md"), "my notes").unwrap();
    let o = report(&["--set", "latitude_deg=30"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("NOTES.md")).unwrap(),
        "my notes"
    );
    assert!(
        out.join(".git/objects").is_dir(),
        "an empty folder is kept too"
    );
    assert_eq!(
        std::fs::read_to_string(out.join(".git/HEAD")).unwrap(),
        "ref: refs/heads/main\n"
    );
    // Exactly the report's files and the user's.
    let mut expected = first.clone();
    expected.extend([".git/HEAD".to_owned(), "NOTES.md".to_owned()]);
    expected.sort();
    assert_eq!(files(&out), expected);
    // `--check` compares the report's files only: the user's are not "stale".
    let o = alignlab_in(
        &dir,
        &[
            "report",
            "--check",
            "--out",
            &o_s,
            "--analyses",
            &a_s,
            "--set",
            "latitude_deg=30",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(leftovers(&out).is_empty(), "{:?}", leftovers(&out));
}

#[test]
fn a_file_the_previous_run_wrote_and_this_one_does_not_is_removed() {
    let dir = temp_dir("manifest-removes");
    let out = dir.join("csv");
    let o_s = out.display().to_string();
    let o = alignlab_in(&dir, &["observability", &table1(), "-q", "--csv", &o_s]);
    assert!(o.status.success(), "{}", stderr(&o));
    let first = files(&out);
    // Pretend the previous run also wrote `old.csv` (it is listed in the manifest).
    let manifest = out.join(".alignlab-output");
    let mut text = std::fs::read_to_string(&manifest).unwrap();
    text.push_str("old.csv\n");
    std::fs::write(&manifest, text).unwrap();
    std::fs::write(out.join("old.csv"), "from a previous run").unwrap();
    std::fs::write(out.join("mine.csv"), "the user's").unwrap();
    let o = alignlab_in(&dir, &["observability", &table1(), "-q", "--csv", &o_s]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("old.csv").exists());
    let mut expected = first;
    expected.push("mine.csv".to_owned());
    expected.sort();
    assert_eq!(files(&out), expected);
}

#[test]
fn out_link_writes_into_the_folder_it_points_to() {
    let dir = temp_dir("link");
    std::fs::create_dir_all(dir.join("real")).unwrap();
    std::os::unix::fs::symlink("real", dir.join("link")).unwrap();
    // A link to a folder that does not exist yet.
    std::os::unix::fs::symlink("later", dir.join("dangling")).unwrap();
    for (link, target) in [("link", "real"), ("dangling", "later")] {
        for _ in 0..2 {
            let o = alignlab_in(&dir, &["observability", &table1(), "-q", "--csv", link]);
            assert!(o.status.success(), "{link}: {}", stderr(&o));
            let meta = std::fs::symlink_metadata(dir.join(link)).unwrap();
            assert!(meta.file_type().is_symlink(), "{link} is still a link");
            let written = files(&dir.join(target));
            assert!(
                written.contains(&"observability_singular_values.csv".to_owned()),
                "{link}: {written:?}"
            );
            assert!(leftovers(&dir.join(target)).is_empty());
        }
    }
}

#[test]
fn the_working_folder_is_a_valid_output_folder() {
    let dir = temp_dir("dot");
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    // A folder of the user's: refused without --force, as any other.
    let o = alignlab_in(&dir, &["observability", &table1(), "-q", "--csv", "."]);
    one_line(&o, 2, "--force");
    // An empty working folder: written; then again (our own output, updated in place).
    let work = dir.join("work");
    std::fs::create_dir_all(&work).unwrap();
    for spelling in [".", "./", "../work"] {
        let o = alignlab_in(
            &work,
            &["observability", &table1(), "-q", "--csv", spelling],
        );
        assert!(o.status.success(), "{spelling}: {}", stderr(&o));
        assert!(work.join("observability_singular_values.csv").is_file());
        assert!(
            std::fs::read_dir(&work)
                .unwrap()
                .flatten()
                .all(|e| !e.file_name().to_string_lossy().starts_with(".alignlab-tmp")),
            "{spelling}: no staging folder left"
        );
    }
    // `init .` adds its files beside the user's.
    let o = alignlab_in(&dir, &["init", "."]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.join("table1.toml").is_file());
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
    let o = alignlab_in(&dir, &["init", "./"]);
    one_line(&o, 2, "--force");
}

#[test]
fn limits_must_be_finite_and_positive() {
    let dir = temp_dir("limits");
    for (flag, value) in [
        ("--max-memory-mb", "nan"),
        ("--max-memory-mb", "-1"),
        ("--max-memory-mb", "0"),
        ("--max-work", "NaN"),
        ("--max-work", "inf"),
        ("--max-work", "-1e9"),
    ] {
        let o = alignlab_in(&dir, &["observability", &table1(), flag, value]);
        one_line(&o, 2, flag);
        assert!(stderr(&o).contains("finite number > 0"), "{}", stderr(&o));
    }
}

#[test]
fn an_endless_input_file_is_refused_without_filling_the_memory() {
    let dir = temp_dir("dev-zero");
    let o = alignlab_in(&dir, &["observability", "/dev/zero"]);
    one_line(&o, 2, "/dev/zero");
    assert!(stderr(&o).contains("larger than"), "{}", stderr(&o));
}

#[test]
fn a_missing_argument_is_named() {
    let dir = temp_dir("missing-arg");
    let o = alignlab_in(&dir, &["observability"]);
    one_line(&o, 2, "<FILE>");
}

/// Where a folder given as `spelling` (from `cwd`) really is.
fn real(cwd: &Path, spelling: &str) -> PathBuf {
    let mut p = cwd.to_path_buf();
    for part in spelling.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                p.pop();
            }
            "L" => p.push("a"),
            other => p.push(other),
        }
    }
    p
}

#[test]
fn random_out_and_csv_layouts_write_every_file_and_keep_the_users() {
    let dir = temp_dir("layouts");
    let file = small_sweep(&dir);
    // `a` is our output with a file of the user's in it; `L` a link to it.
    let o = alignlab_in(&dir, &["sweep", &file, "-q", "--out", "a"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(dir.join("a/NOTES.md"), "the user's").unwrap();
    std::os::unix::fs::symlink("a", dir.join("L")).unwrap();
    let outs = [
        None,
        Some("a"),
        Some("./a"),
        Some("L"),
        Some("b"),
        Some("a/../a"),
    ];
    let csvs = [
        None,
        Some("a"),
        Some("./a/"),
        Some("a/csv"),
        Some("L/csv"),
        Some("b"),
        Some("c"),
        Some("a/figs/.."),
    ];
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = |n: usize| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % n as u64) as usize
    };
    for round in 0..12 {
        let (out, csv) = (outs[next(outs.len())], csvs[next(csvs.len())]);
        let mut args = vec!["sweep", file.as_str(), "-q"];
        if let Some(o) = out {
            args.extend(["--out", o]);
        }
        if let Some(c) = csv {
            args.extend(["--csv", c]);
        }
        let o = alignlab_in(&dir, &args);
        let what = format!("round {round}: {args:?}: {}", stderr(&o));
        assert!(o.status.success(), "{what}");
        if let Some(out) = out {
            let pngs = files(&real(&dir, out));
            assert!(pngs.iter().any(|f| f.ends_with(".png")), "{what}: {pngs:?}");
        }
        if let Some(csv) = csv {
            let d = real(&dir, csv);
            assert!(d.join(EVALUATIONS).is_file(), "{what}: {:?}", files(&d));
        }
        assert_eq!(
            std::fs::read_to_string(dir.join("a/NOTES.md")).unwrap(),
            "the user's",
            "{what}"
        );
        assert!(
            std::fs::symlink_metadata(dir.join("L"))
                .unwrap()
                .file_type()
                .is_symlink(),
            "{what}"
        );
        for d in ["a", "b", "c"] {
            assert!(leftovers(&dir.join(d)).is_empty(), "{what}: {d}");
        }
    }
}
