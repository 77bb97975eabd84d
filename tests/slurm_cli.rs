//! `alignlab sweep plan` and `alignlab filter plan` on a real Slurm: a one-node cluster
//! (Debian's slurmctld, slurmd, slurm-client and munge) is started on loopback from a
//! generated slurm.conf (`tests/slurm/cluster.sh`), the planned arrays and their merge are
//! submitted, and the merged documents are compared byte for byte with the unsharded runs.
//! One sweep task is made to fail; `plan --missing` finds it and its resume script reruns
//! only it. The sweep's shards are Arrow files (a plan's default), the Monte Carlo's JSON.
//!
//! The cluster's MaxArraySize is set to 3, so the sweep plan's 5 shards must be split into
//! three arrays (2 + 2 + 1 tasks) and the Monte Carlo's 4 into two; an unsplit array is
//! refused by this Slurm, as on a real cluster.
//!
//! This test does not skip: where Slurm is not installed or does not start, it fails and says
//! why (`.ci/run` installs the packages).

mod common;
use common::{alignlab, stderr, stdout, temp_dir};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// The test cluster; stopped when dropped, whatever the test's outcome.
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn start(dir: &Path) -> Self {
        let o = Command::new("bash")
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/cluster.sh"))
            .args(["start", dir.to_str().unwrap()])
            .env("ALIGNLAB_TEST_MAX_ARRAY_SIZE", "3")
            .output()
            .expect("bash runs");
        assert!(
            o.status.success(),
            "the Slurm test cluster did not start (install Debian's slurmctld slurmd slurm-client munge):\n{}",
            stderr(&o)
        );
        Self {
            dir: dir.to_path_buf(),
        }
    }

    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }

    /// Run a Slurm client or a plan script with this cluster's configuration.
    fn run(&self, program: &str, args: &[&str], cwd: &Path) -> Output {
        Command::new(program)
            .args(args)
            .current_dir(cwd)
            .env("SLURM_CONF", self.conf())
            .env(
                "PATH",
                format!("{}:/usr/sbin", std::env::var("PATH").unwrap_or_default()),
            )
            .output()
            .unwrap_or_else(|e| panic!("{program} runs: {e}"))
    }

    /// Wait until no job of this cluster is pending or running, or `limit` passes.
    fn wait_idle(&self, limit: Duration, what: &str) {
        let t0 = Instant::now();
        loop {
            let q = self.run("squeue", &["-h", "-o", "%i %T %r"], &self.dir);
            let text = stdout(&q);
            if q.status.success() && text.trim().is_empty() {
                return;
            }
            assert!(
                t0.elapsed() < limit,
                "{what}: jobs still queued after {limit:?}:\n{text}{}",
                self.logs()
            );
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    fn logs(&self) -> String {
        let mut s = String::new();
        for f in ["slurmctld.log", "slurmd.log"] {
            if let Ok(t) = std::fs::read_to_string(self.dir.join(f)) {
                let tail: Vec<&str> = t.lines().rev().take(15).collect();
                s.push_str(&format!("\n== {f}\n"));
                for l in tail.into_iter().rev() {
                    s.push_str(l);
                    s.push('\n');
                }
            }
        }
        s
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/cluster.sh"))
            .args(["stop", self.dir.to_str().unwrap()])
            .output();
    }
}

/// A small ramp sweep (4 × 3 cells, φy bound, one refinement start) under the printed model.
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
ranges.initial_rate_deg_s = { min = 0.5, max = 1.5, points = 4 }
ranges.acceleration_deg_s2 = { min = -0.002777777777777778, max = 0.002777777777777778, points = 3 }
"#;
    let path = dir.join("ramp.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// A small filter study: the paper's profile over 60 s, 256 runs (4 blocks of 64).
fn monte_carlo_file(dir: &Path) -> PathBuf {
    let text = r#"analysis = "filter"
model = "printed"
latitude_deg = 45.0

[profile]
kind = "ramp"
initial_rate_deg_s = 0.5
acceleration_deg_s2 = 0.002777777777777778

[filter]
duration_s = 60.0

[filter.monte_carlo]
runs = 256
seed = 11
randomize_prior = true
"#;
    let path = dir.join("mc.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_planned_slurm_array_merges_to_the_unsharded_sweep_and_resumes_a_failed_task() {
    let dir = temp_dir("slurm");
    let cluster = Cluster::start(&dir.join("cluster"));
    let file = sweep_file(&dir);
    let whole = alignlab(&["sweep", file.to_str().unwrap(), "--json", "--quiet"]);
    assert!(whole.status.success(), "{}", stderr(&whole));

    let plan = dir.join("plan");
    let bin = env!("CARGO_BIN_EXE_alignlab");
    let o = alignlab(&[
        "sweep",
        "plan",
        file.to_str().unwrap(),
        "--shards",
        "5",
        "--max-array-size",
        "3",
        "--dir",
        plan.to_str().unwrap(),
        "--alignlab",
        bin,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("3 job arrays"), "{}", stdout(&o));
    for f in [
        "array-1.sbatch",
        "array-2.sbatch",
        "array-3.sbatch",
        "merge.sbatch",
        "submit.sh",
    ] {
        assert!(plan.join(f).is_file(), "{f} written");
    }
    // This cluster refuses what the split avoids: an array with a task id ≥ MaxArraySize.
    let o = cluster.run("sbatch", &["--array=1-5", "--wrap", "true"], &plan);
    assert!(
        !o.status.success(),
        "an array of 5 under MaxArraySize = 3 is refused"
    );
    assert!(
        stderr(&o).contains("Invalid job array specification"),
        "{}",
        stderr(&o)
    );

    // Shard 4 fails on purpose: a folder where its output file goes.
    std::fs::create_dir_all(plan.join("shards/shard-4.arrow.part/x")).unwrap();
    let o = cluster.run("bash", &["submit.sh"], &plan);
    assert!(
        o.status.success(),
        "submit.sh: {}{}",
        stdout(&o),
        stderr(&o)
    );
    // Everything but the merge finishes; the merge can never start.
    let t0 = Instant::now();
    loop {
        let q = cluster.run("squeue", &["-h", "-o", "%j %T %r"], &plan);
        let text = stdout(&q);
        let lines: Vec<&str> = text.lines().collect();
        if lines.len() == 1 && lines[0].contains("DependencyNeverSatisfied") {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "waiting for the failed shard to block the merge:\n{text}{}",
            cluster.logs()
        );
        std::thread::sleep(Duration::from_millis(250));
    }
    let o = cluster.run("scancel", &["--name", "alignlab-ramp-merge"], &plan);
    assert!(o.status.success(), "{}", stderr(&o));
    cluster.wait_idle(Duration::from_secs(60), "scancel");
    assert!(!plan.join("sweep.json").exists());

    // merge names the missing shard.
    let o = alignlab(&[
        "sweep",
        "merge",
        "--shard-dir",
        plan.join("shards").to_str().unwrap(),
        "--shards",
        "5",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("shard 4 of 5 is absent"),
        "{}",
        stderr(&o)
    );

    // Damage another shard: plan --missing finds both, and resume.sh reruns only them.
    let s2 = plan.join("shards/shard-2.arrow");
    let bytes = std::fs::read(&s2).unwrap();
    std::fs::write(&s2, &bytes[..bytes.len() / 2]).unwrap();
    std::fs::remove_dir_all(plan.join("shards/shard-4.arrow.part")).unwrap();
    let o = alignlab(&[
        "sweep",
        "plan",
        file.to_str().unwrap(),
        "--dir",
        plan.to_str().unwrap(),
        "--missing",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = stdout(&o);
    assert!(report.contains("shard 2/5: damaged"), "{report}");
    assert!(report.contains("shard 4/5: absent"), "{report}");
    assert!(report.contains("2 of 5 shards to rerun"), "{report}");
    let resume = std::fs::read_to_string(plan.join("resume.sh")).unwrap();
    assert!(resume.contains("--array=2 array-1.sbatch"), "{resume}");
    assert!(resume.contains("--array=2 array-2.sbatch"), "{resume}");
    assert!(!resume.contains("array-3.sbatch"), "{resume}");
    let before = std::fs::metadata(plan.join("shards/shard-1.arrow"))
        .unwrap()
        .modified()
        .unwrap();
    let o = cluster.run("bash", &["resume.sh"], &plan);
    assert!(
        o.status.success(),
        "resume.sh: {}{}",
        stdout(&o),
        stderr(&o)
    );
    cluster.wait_idle(Duration::from_secs(300), "resume");
    let after = std::fs::metadata(plan.join("shards/shard-1.arrow"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(before, after, "only the missing shards are rerun");

    let merged = std::fs::read(plan.join("sweep.json")).unwrap_or_else(|e| {
        panic!(
            "the merge job wrote no sweep.json ({e}):\n{}",
            std::fs::read_dir(plan.join("logs"))
                .into_iter()
                .flatten()
                .flatten()
                .map(|f| std::fs::read_to_string(f.path()).unwrap_or_default())
                .collect::<String>()
        )
    });
    assert!(
        merged == whole.stdout,
        "the merged sweep differs from the unsharded run"
    );
    assert!(plan.join("sweep/sweep_evaluations.csv").is_file());

    // The Monte Carlo: 256 runs (4 blocks of 64) in 4 shards, two arrays under
    // MaxArraySize = 3, merged by the dependent job into the unsharded filter document.
    let mc_file = monte_carlo_file(&dir);
    let mc = mc_file.to_str().unwrap();
    let whole = alignlab(&["filter", mc, "--json", "--quiet"]);
    assert!(whole.status.success(), "{}", stderr(&whole));
    let mc_plan = dir.join("mc-plan");
    let o = alignlab(&[
        "filter",
        "plan",
        mc,
        "--shards",
        "4",
        "--max-array-size",
        "3",
        "--dir",
        mc_plan.to_str().unwrap(),
        "--alignlab",
        bin,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("in 4 shards: 2 job arrays"),
        "{}",
        stdout(&o)
    );
    let o = cluster.run("bash", &["submit.sh"], &mc_plan);
    assert!(
        o.status.success(),
        "submit.sh: {}{}",
        stdout(&o),
        stderr(&o)
    );
    cluster.wait_idle(Duration::from_secs(300), "the Monte Carlo");
    let merged = std::fs::read(mc_plan.join("filter.json")).unwrap_or_else(|e| {
        panic!(
            "the Monte Carlo's merge job wrote no filter.json ({e}):\n{}",
            std::fs::read_dir(mc_plan.join("logs"))
                .into_iter()
                .flatten()
                .flatten()
                .map(|f| std::fs::read_to_string(f.path()).unwrap_or_default())
                .collect::<String>()
        )
    });
    assert!(
        merged == whole.stdout,
        "the merged Monte Carlo differs from the unsharded run"
    );
    for i in 1..=4 {
        assert!(mc_plan.join(format!("shards/shard-{i}.json")).is_file());
    }
    drop(cluster);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Plans of sweeps too large for one array are split; bad limits are one line, status 2.
#[test]
fn plans_split_at_max_array_size_and_refuse_bad_limits() {
    let dir = temp_dir("plan");
    let file = sweep_file(&dir);
    let f = file.to_str().unwrap();
    let plan = dir.join("p");
    let p = plan.to_str().unwrap();
    let o = alignlab(&["sweep", "plan", f, "--shards", "12", "--dir", p]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plan.join("plan.json")).unwrap()).unwrap();
    assert_eq!(json["shards"], 12);
    assert_eq!(json["arrays"].as_array().unwrap().len(), 1);
    let a = std::fs::read_to_string(plan.join("array-1.sbatch")).unwrap();
    assert!(a.contains("#SBATCH --array=1-12"), "{a}");
    assert!(a.contains("--shard \"$I/$N\" --shard-format arrow"), "{a}");
    assert!(a.contains("shards/shard-$I.arrow.part"), "{a}");

    let o = alignlab(&["sweep", "plan", f, "--shards", "2500", "--dir", p]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plan.join("plan.json")).unwrap()).unwrap();
    let arrays = json["arrays"].as_array().unwrap();
    assert_eq!(
        arrays.len(),
        3,
        "2500 tasks at MaxArraySize 1001: 1000 + 1000 + 500"
    );
    assert_eq!(arrays[2]["offset"], 2000);
    assert_eq!(arrays[2]["size"], 500);
    let a3 = std::fs::read_to_string(plan.join("array-3.sbatch")).unwrap();
    assert!(
        a3.contains("#SBATCH --array=1-500") && a3.contains("I=$((2000 + SLURM_ARRAY_TASK_ID))")
    );

    for (args, key) in [
        (vec!["--shards", "0"], "--shards"),
        (
            vec!["--shards", "4", "--max-array-size", "1"],
            "--max-array-size",
        ),
        (vec!["--task-minutes", "-3"], "--task-minutes"),
        (vec!["--task-minutes", "NaN"], "--task-minutes"),
        (
            vec!["--shards", "4", "--cpus-per-task", "0"],
            "--cpus-per-task",
        ),
        (vec![], "--shards"),
    ] {
        let mut a = vec!["sweep", "plan", f, "--dir", p];
        a.extend(args.iter());
        let o = alignlab(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert_eq!(e.trim().lines().count(), 1, "{args:?}: one line: {e}");
        assert!(e.contains(key), "{args:?}: names {key}: {e}");
    }
    // --missing into a folder that holds no plan.
    let o = alignlab(&[
        "sweep",
        "plan",
        f,
        "--dir",
        dir.join("none").to_str().unwrap(),
        "--missing",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("not a plan folder"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
