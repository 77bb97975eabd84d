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
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// PWCS observability: stripped observability matrix, rank and singular values
    /// (Tables 1, 2).
    #[command(
        after_help = "Example:\n  alignlab observability analyses/table2.toml --set observability.segment_s=1"
    )]
    Observability(AnalysisArgs),
    /// Reproduce the paper: run every analysis and write reports/ (index.md, index.html,
    /// paper/*: tables, figures, JSON).
    #[command(
        after_help = "Examples:\n  alignlab report\n  alignlab report --out /tmp/r --analyses my-analyses/\n  alignlab report --check"
    )]
    Report(ReportArgs),
    /// Write the embedded analysis files (the paper's) into DIR for editing.
    #[command(
        after_help = "Example:\n  alignlab init my-analyses && alignlab report --analyses my-analyses --out my-report"
    )]
    Init(InitArgs),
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
}

#[derive(Debug, Args)]
pub struct InitArgs {
    /// Folder to write the analysis files into.
    pub dir: PathBuf,
    /// Overwrite existing files.
    #[arg(long)]
    pub force: bool,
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
    /// --set case.1.name='"II'"', --set profile.initial_rate_deg_s=0.6. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}
