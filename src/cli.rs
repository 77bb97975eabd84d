//! The command line (clap derive).

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Observability and output-sensitivity workbench for platform-INS self-alignment by
/// rotation about the azimuth axis (after Cao, Tang & Wang 2018).
#[derive(Debug, Parser)]
#[command(
    name = "alignlab",
    version,
    about,
    after_help = "Examples:\n  alignlab observability analyses/table1.toml\n  alignlab observability analyses/table1.toml --set latitude_deg=30 --json\n  alignlab report"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    #[command(flatten)]
    pub limits: LimitArgs,
}

/// The work and memory limits (see the README, "Work limits").
#[derive(Clone, Copy, Debug, Args)]
pub struct LimitArgs {
    /// Refuse analyses estimated to need more memory than this, MB.
    #[arg(long, value_name = "MB", default_value_t = alignlab_app::work::DEFAULT_MAX_MEMORY_MB, global = true, value_parser = limit, allow_negative_numbers = true)]
    pub max_memory_mb: f64,
    /// Refuse analyses estimated to need more work than this, in work units (3·10⁹ ≈ 1 s
    /// of one core).
    #[arg(long, value_name = "UNITS", default_value_t = alignlab_app::work::DEFAULT_MAX_WORK, global = true, value_parser = limit, allow_negative_numbers = true)]
    pub max_work: f64,
}

/// A limit: a finite number > 0 (NaN would switch the limit off, a negative one refuse
/// everything).
fn limit(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a finite number > 0, found {text:?}")),
    }
}

impl LimitArgs {
    /// The limits.
    #[must_use]
    pub fn limits(&self) -> alignlab_app::work::Limits {
        alignlab_app::work::Limits {
            max_memory_mb: self.max_memory_mb,
            max_work: self.max_work,
        }
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// PWCS observability: stripped observability matrix, rank and singular values
    /// (Tables 1, 2).
    #[command(
        after_help = "Example:\n  alignlab observability analyses/table2.toml --set observability.segment_s=1"
    )]
    Observability(AnalysisArgs),
    /// Output sensitivity (Eqs. 22-26): ranking of the parameters by the Frobenius norm of
    /// their output sensitivity, and Figs. 2-6.
    #[command(
        after_help = "Example:\n  alignlab sensitivity analyses/figs2-6.toml --out /tmp/figs"
    )]
    Sensitivity(FigureArgs),
    /// Kalman-filter alignment: schemes II-V, Monte Carlo, Cramér-Rao bound, consider
    /// budget (Table 3, Figs. 7-11).
    #[command(
        args_conflicts_with_subcommands = true,
        subcommand_negates_reqs = true,
        after_help = "Examples:\n  alignlab filter analyses/table3.toml --runs 200 --json\n  alignlab filter analyses/table3.toml --shard 1/4 > mc-1.json\n  alignlab filter merge analyses/table3.toml mc-1.json mc-2.json mc-3.json mc-4.json\n  alignlab filter plan analyses/table3.toml --shards 4 --dir mc-slurm"
    )]
    Filter(FilterArgs),
    /// Sweep rotation profiles to maximise the observability of the azimuth misalignment φy.
    #[command(
        args_conflicts_with_subcommands = true,
        after_help = "Examples:\n  alignlab sweep analyses/sweep-ramp.toml --csv ramp/\n  alignlab sweep analyses/sweep-ramp.toml --shard 1/3 --json > s1.json\n  alignlab sweep merge s1.json s2.json s3.json\n  alignlab sweep plan analyses/sweep-ramp.toml --shards 64 --dir ramp-slurm"
    )]
    Sweep(SweepArgs),
    /// Compare candidate state subsets: rank, bound, consider bias of the omitted states.
    #[command(after_help = "Example:\n  alignlab subsets analyses/subsets.toml")]
    Subsets(FigureArgs),
    /// Design the free-form optimal rotation profile (N knots, exact gradient) under the
    /// turntable's limits, and fly it in the EKF Monte Carlo.
    #[command(after_help = "Example:\n  alignlab design analyses/design-360.toml --json")]
    Design(DesignArgs),
    /// Reproduce the paper: run every analysis and write reports/ (index.md, index.html,
    /// paper/*: tables, figures, JSON).
    #[command(
        after_help = "Examples:\n  alignlab report\n  alignlab report --out /tmp/r --analyses my-analyses/\n  alignlab report --check"
    )]
    Report(ReportArgs),
    /// Gyro noise from a static recording: the overlapping Allan deviation with 95 %
    /// intervals, the fit of angle random walk, a Gauss-Markov bias and rate random walk, the
    /// Allan plot, and a ready `[filter.noise]` block; or a data sheet's values (--preset).
    #[command(
        after_help = "Examples:\n  alignlab allan docs/examples/gyro-static.csv --out allan/\n  alignlab allan gyro.csv --column gz_deg_h --csv allan/ --noise noise.toml\n  alignlab allan --list-presets\n  alignlab allan --preset stim300 --correlation-time-s 300"
    )]
    Allan(AllanArgs),
    /// Run a filter analysis's first scheme on a recording of the torque-current errors
    /// under each candidate model: estimates with σ, NIS against its χ² interval, the
    /// innovations' whiteness, and the log-likelihood that names the most likely model.
    #[command(
        after_help = "Example:\n  alignlab estimate my-filter.toml --record currents.csv --models printed,levelled,caged"
    )]
    Estimate(EstimateArgs),
    /// Write the rotation profile an analysis flies as a profile table and, for a sequence
    /// of constant-rate turns, as PSINS attrottt rows (the formats `[profile]` reads).
    #[command(
        after_help = "Example:\n  alignlab profile analyses/table3.toml --table scheme-ii.csv\n  alignlab profile my-indexing.toml --attrottt stages.csv"
    )]
    Profile(ProfileArgs),
    /// List the error models an analysis file can name with `model = "NAME"`.
    #[command(after_help = "Example:\n  alignlab models --json")]
    Models(ModelsArgs),
    /// Write the embedded analysis files (the paper's) into DIR for editing.
    #[command(
        after_help = "Example:\n  alignlab init my-analyses && alignlab report --analyses my-analyses --out my-report"
    )]
    Init(InitArgs),
    /// Print a shell completion script on stdout (bash, zsh, fish, elvish, powershell).
    #[command(
        after_help = "Examples:\n  alignlab completions bash > ~/.local/share/bash-completion/completions/alignlab\n  alignlab completions zsh > ~/.zfunc/_alignlab"
    )]
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the man page (roff) on stdout.
    #[command(after_help = "Example:\n  alignlab man > alignlab.1 && man ./alignlab.1")]
    Man,
    /// Print the JSON Schema of a command's --json document (committed as
    /// docs/schema/DOCUMENT.json; see docs/json.md). For developers: hidden from the help.
    #[command(
        hide = true,
        after_help = "Example:\n  alignlab schema filter > docs/schema/filter.json"
    )]
    Schema {
        /// The document (without one: the names of every document, one a line).
        document: Option<DocumentArg>,
    },
    /// List the analysis kinds (the `analysis` values of analysis files), the command that
    /// runs each and the schema of its document. For developers and front ends: hidden from
    /// the help.
    #[command(hide = true, after_help = "Example:\n  alignlab kinds --json")]
    Kinds {
        /// The list as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// `alignlab models`.
/// `alignlab profile`.
#[derive(Debug, Args)]
pub struct ProfileArgs {
    /// The analysis file (filter, sensitivity, observability or subsets).
    pub file: PathBuf,
    /// The case or profile, where the file has several.
    #[arg(long, value_name = "NAME")]
    pub case: Option<String>,
    /// Write the profile table (`t_s, rate_deg_s` or `t_s, azimuth_deg`) here.
    #[arg(long, value_name = "FILE")]
    pub table: Option<PathBuf>,
    /// Write PSINS attrottt rows here (a sequence of constant-rate turns only).
    #[arg(long, value_name = "FILE")]
    pub attrottt: Option<PathBuf>,
    /// Override a key of the analysis file (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Replace a file that exists at --table or --attrottt.
    #[arg(long)]
    pub force: bool,
}

/// `alignlab estimate`.
#[derive(Debug, Args)]
pub struct EstimateArgs {
    /// The filter analysis (profile, sampling, noise, prior; its first scheme is flown).
    pub file: PathBuf,
    /// The recording: CSV `t_s, dix_deg_h, diz_deg_h` (the X and Z torque-current errors as
    /// the rates they command, °/h), optionally with the azimuth or rate flown as a fourth
    /// column (`azimuth_deg`, `rate_deg_s`, …; docs/data.md).
    #[arg(long, value_name = "CSV")]
    pub record: PathBuf,
    /// The candidate models, comma-separated.
    #[arg(long, default_value = "printed,levelled,caged")]
    pub models: String,
    /// Lags of the whiteness test.
    #[arg(long, default_value_t = 20)]
    pub lags: usize,
    /// Override a key of the analysis file (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Write the figures (estimate_innovations, estimate_states; PNG and SVG) into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write estimate_history.csv and estimate_innovations.csv into DIR.
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Write into a non-empty folder that is not alignlab output (only our files are replaced).
    #[arg(long)]
    pub force: bool,
    /// One JSON document on stdout (SI units).
    #[arg(long)]
    pub json: bool,
    /// Nothing on stderr but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `alignlab allan`.
#[derive(Debug, Args)]
pub struct AllanArgs {
    /// The static gyro record: CSV with a header naming each column with its unit (`t_s`,
    /// `NAME_deg_h`, `NAME_deg_s`, `NAME_rad_s` for rates, `NAME_arcsec`, `NAME_deg`,
    /// `NAME_rad` for angle increments per sample; docs/data.md).
    pub file: Option<PathBuf>,
    /// The gyro column to analyse (needed when the record has several).
    #[arg(long, value_name = "NAME")]
    pub column: Option<String>,
    /// The sampling interval, s, for a record without a `t_s` column.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub interval_s: Option<f64>,
    /// Points of the Allan deviation per octave of τ (the fit uses the octaves).
    #[arg(long, default_value_t = 4, value_name = "N")]
    pub per_octave: usize,
    /// Records simulated from the fitted noise for the 95 % intervals of the fit (0: the
    /// least-squares covariance, which understates them).
    #[arg(long, default_value_t = 40, value_name = "R")]
    pub replicas: usize,
    /// Seed of the simulated records.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the `[filter.noise]` block into this file too.
    #[arg(long, value_name = "FILE")]
    pub noise: Option<PathBuf>,
    /// Write the Allan plot (allan.png, allan.svg) into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write allan_deviation.csv and allan_fit.csv into DIR.
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Write into a non-empty folder that is not alignlab output (only our files are
    /// replaced), and replace a file that exists at --noise.
    #[arg(long)]
    pub force: bool,
    /// One JSON document on stdout (SI units).
    #[arg(long)]
    pub json: bool,
    /// Nothing on stderr but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Print the [filter.noise] block of a data-sheet preset (see --list-presets).
    #[arg(long, value_name = "NAME", conflicts_with = "file")]
    pub preset: Option<String>,
    /// List the data-sheet presets with their sources.
    #[arg(long, conflicts_with = "file")]
    pub list_presets: bool,
    /// A preset file of one's own (TOML, `[[preset]]` with name, class, source, values).
    #[arg(long, value_name = "FILE")]
    pub presets: Option<PathBuf>,
    /// The correlation time a preset's bias instability is given (data sheets do not state it), s.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub correlation_time_s: Option<f64>,
}

#[derive(Debug, Args)]
pub struct ModelsArgs {
    /// Print one JSON document instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// An analysis command that can also write figures.
#[derive(Debug, Args)]
pub struct FigureArgs {
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    /// Write figures (PNG and SVG) and tables into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `alignlab design`: an analysis with figures, and its progress lines.
#[derive(Debug, Args)]
pub struct DesignArgs {
    #[command(flatten)]
    pub figure: FigureArgs,
    /// Progress lines on stderr (the families searched, each start of the optimiser as it
    /// ends, the Monte Carlo flights) even when stderr is not a terminal, e.g. a log file;
    /// on a terminal they appear without it.
    #[arg(long, conflicts_with = "quiet")]
    pub progress: bool,
}

#[derive(Debug, Args)]
pub struct FilterArgs {
    #[command(subcommand)]
    pub command: Option<FilterCommand>,
    /// The analysis and its output options (absent with a subcommand).
    #[command(flatten)]
    pub analysis: Option<AnalysisArgs>,
    /// Monte Carlo runs (overrides the file's filter.monte_carlo.runs).
    #[arg(long)]
    pub runs: Option<usize>,
    /// Write figures (PNG and SVG) and tables into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard I of N (1-based) of the Monte Carlo's runs and print it (JSON), for
    /// array jobs; merge with `alignlab filter merge FILE SHARD…`.
    #[arg(long, value_name = "I/N", conflicts_with_all = ["out", "csv", "json"])]
    pub shard: Option<String>,
}

#[derive(Debug, Subcommand)]
pub enum FilterCommand {
    /// Finish the study from the Monte Carlo shards of `alignlab filter FILE --shard I/N`:
    /// exactly the unsharded result (give the same FILE, --set and --runs).
    Merge(FilterMergeArgs),
    /// Write a Slurm job array (auto-split at MaxArraySize) of the Monte Carlo in shards and
    /// its dependent merge, with the work, time and output to expect; --missing resumes it.
    Plan(PlanArgs),
}

/// `alignlab filter merge FILE SHARD…`.
#[derive(Debug, Args)]
pub struct FilterMergeArgs {
    #[command(flatten)]
    pub analysis: AnalysisArgs,
    /// The shard files.
    #[arg(required_unless_present = "shard_dir")]
    pub shards: Vec<PathBuf>,
    /// Read the shards shard-1.json … shard-N.json of this folder (as a plan's tasks write
    /// them) instead of a list of files; needs --shards N.
    #[arg(
        long,
        value_name = "DIR",
        requires = "count",
        conflicts_with = "shards"
    )]
    pub shard_dir: Option<PathBuf>,
    /// N, the number of shards in --shard-dir.
    #[arg(long = "shards", id = "count", value_name = "N")]
    pub count: Option<usize>,
    /// Monte Carlo runs, as the shards were run with.
    #[arg(long)]
    pub runs: Option<usize>,
    /// Write figures (PNG and SVG) and tables into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub merge: Option<SweepCommand>,
    /// The analysis file (TOML).
    pub file: Option<PathBuf>,
    /// Print one JSON document (SI units) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write every evaluated profile, as it is computed, to DIR/sweep_evaluations.csv (field
    /// units, one header row), with its data dictionary DIR/sweep_columns.csv; docs/data.md
    /// describes the columns.
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Write figures (PNG and SVG) into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write into a non-empty folder that is not alignlab output (files of the same name are
    /// replaced, others kept), or over a file alignlab did not write.
    #[arg(long)]
    pub force: bool,
    /// Evaluate only shard I of N (1-based), for array jobs; merge with `alignlab sweep merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// The shard file's format: json (the shard document, about 1.2 kB per profile) or
    /// arrow (an Arrow IPC file, one row per profile, for large sweeps; pandas, polars and
    /// DuckDB read it). The merge reads either.
    #[arg(
        long,
        value_name = "FORMAT",
        default_value = "json",
        requires = "shard"
    )]
    pub shard_format: String,
    /// No progress bar.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Override a key of the file (see `alignlab observability --help`). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Combine shard outputs (JSON or Arrow files of --shard runs) into exactly the
    /// unsharded result.
    Merge {
        /// The shard files (JSON or Arrow; each file's first bytes tell which).
        #[arg(required_unless_present = "shard_dir")]
        shards: Vec<PathBuf>,
        /// Read the shards shard-1 … shard-N (.arrow or .json) of this folder (as a plan's
        /// tasks write them) instead of a list of files; needs --shards N.
        #[arg(
            long,
            value_name = "DIR",
            requires = "count",
            conflicts_with = "shards"
        )]
        shard_dir: Option<PathBuf>,
        /// N, the number of shards in --shard-dir.
        #[arg(long = "shards", id = "count", value_name = "N")]
        count: Option<usize>,
        /// Print the merged JSON instead of the table.
        #[arg(long)]
        json: bool,
        /// Write every evaluated profile, as it is read, to DIR/sweep_evaluations.csv, with
        /// its data dictionary DIR/sweep_columns.csv (as `alignlab sweep --csv DIR`).
        #[arg(long, value_name = "DIR")]
        csv: Option<PathBuf>,
        /// Write into a non-empty --csv folder that is not alignlab output.
        #[arg(long)]
        force: bool,
    },
    /// Write a Slurm job array (auto-split at MaxArraySize) and its dependent merge for the
    /// sweep in shards, with the work, time and output to expect; --missing resumes it.
    Plan(PlanArgs),
}

/// `alignlab sweep plan FILE`.
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  alignlab sweep plan analyses/sweep-ramp.toml --shards 64 --dir ramp-slurm\n  alignlab sweep plan big.toml --task-minutes 30 --cpus-per-task 8 --dir big\n  alignlab sweep plan big.toml --dir big --missing"
)]
pub struct PlanArgs {
    /// The analysis file (TOML: a sweep, or a filter study for `filter plan`); the tasks
    /// read it at its absolute path.
    pub file: PathBuf,
    /// Split into N shards (one array task each).
    #[arg(long, value_name = "N")]
    pub shards: Option<usize>,
    /// Or: as many shards as it takes for each task to need at most this long, by the work
    /// estimate's upper end (minutes).
    #[arg(long, value_name = "MINUTES", allow_negative_numbers = true)]
    pub task_minutes: Option<f64>,
    /// The cluster's MaxArraySize (scontrol show config | grep MaxArraySize): array task ids
    /// must be below it; larger plans are split into several arrays.
    #[arg(long, default_value_t = alignlab_app::cmd::plan::DEFAULT_MAX_ARRAY_SIZE, value_name = "SIZE")]
    pub max_array_size: usize,
    /// CPUs per task (sbatch --cpus-per-task; the task's threads).
    #[arg(long, default_value_t = 1, value_name = "CPUS")]
    pub cpus_per_task: usize,
    /// The plan folder: scripts, shards/, logs/, and the merged sweep.json or filter.json.
    #[arg(long, default_value = "slurm", value_name = "DIR")]
    pub dir: PathBuf,
    /// The alignlab command on the cluster's nodes.
    #[arg(long, default_value = "alignlab", value_name = "COMMAND")]
    pub alignlab: String,
    /// The tasks' shard files: arrow (an Arrow IPC file; the default of a sweep) or json (a
    /// Monte Carlo's, and a sweep's if asked).
    #[arg(long, value_name = "FORMAT")]
    pub shard_format: Option<String>,
    /// Find the shards in DIR/shards that are absent or damaged and write DIR/resume.sh,
    /// which reruns only those tasks and the merge (the plan's N, arrays and overrides are
    /// read from DIR/plan.json).
    #[arg(long, conflicts_with_all = ["shards", "task_minutes"])]
    pub missing: bool,
    /// Override a key of the file in every task (see `alignlab observability --help`).
    /// Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Output folder.
    #[arg(long, default_value = "reports")]
    pub out: PathBuf,
    /// Folder of analysis files to run instead of the embedded defaults.
    #[arg(long)]
    pub analyses: Option<PathBuf>,
    /// Regenerate into a temporary folder and fail, listing the files, if OUT is stale.
    #[arg(long)]
    pub check: bool,
    /// No progress lines on stderr.
    #[arg(long, short)]
    pub quiet: bool,
    /// Write into a non-empty folder that is not an alignlab report (files of the same name
    /// are replaced, others kept).
    #[arg(long)]
    pub force: bool,
    /// Override a key in every analysis file that has it (e.g. --set latitude_deg=30 reruns
    /// the whole report at 30°); a key no file has is an error. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

#[derive(Debug, Args)]
pub struct InitArgs {
    /// Folder to write the analysis files into.
    pub dir: PathBuf,
    /// Overwrite existing files (without it, nothing is written if any of the files exists).
    #[arg(long)]
    pub force: bool,
    /// Do not list the files written.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Arguments shared by every analysis command.
#[derive(Debug, Args)]
pub struct AnalysisArgs {
    /// The analysis file (TOML).
    pub file: PathBuf,
    /// Print one JSON document (SI units) instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Override a key of the file, with a dotted name: --set latitude_deg=30,
    /// --set case.1.name=II, --set profile.initial_rate_deg_s=0.6. A value that is not valid
    /// TOML is taken as a string. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Write the results as tidy CSV files (field units, one header row) into this folder;
    /// docs/data.md lists the files and their columns.
    #[arg(long, value_name = "DIR")]
    pub csv: Option<PathBuf>,
    /// Write into a non-empty folder (--out, --csv) that is not alignlab output (files of the
    /// same name are replaced, others kept).
    #[arg(long)]
    pub force: bool,
    /// Nothing on stderr but errors: no progress bar, no "wrote FILE" lines.
    #[arg(long, short)]
    pub quiet: bool,
}

/// A document of `alignlab schema DOCUMENT`, by its name.
#[derive(Clone, Copy, Debug)]
pub struct DocumentArg(pub alignlab_app::schema::Document);

impl clap::ValueEnum for DocumentArg {
    fn value_variants<'a>() -> &'a [Self] {
        use std::sync::OnceLock;
        static ALL: OnceLock<Vec<DocumentArg>> = OnceLock::new();
        ALL.get_or_init(|| {
            alignlab_app::schema::Document::all()
                .into_iter()
                .map(DocumentArg)
                .collect()
        })
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(
            clap::builder::PossibleValue::new(self.0.name())
                .help(format!("`{}`", self.0.command())),
        )
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory as _;

    /// Every analysis kind with a command has that subcommand, and every subcommand that
    /// runs an analysis file of a kind is the registry's.
    #[test]
    fn the_commands_of_the_analysis_kinds_are_the_registrys() {
        let cli = super::Cli::command();
        for k in alignlab_app::KINDS {
            if let Some(c) = k.command() {
                assert!(
                    cli.find_subcommand(c).is_some(),
                    "no `alignlab {c}` for analysis kind {}",
                    k.name()
                );
            }
        }
    }
}
