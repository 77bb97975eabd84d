//! One module per subcommand: the arguments in, the analysis run by `alignlab_app`, its
//! document printed and its files written.

pub mod allan;
pub mod design;
pub mod estimate;
pub mod filter;
pub mod models;
pub mod observability;
pub mod plan;
pub mod profile;
pub mod report;
pub mod sensitivity;
pub mod subsets;
pub mod sweep;

use crate::cli::{Cli, Command};
pub use alignlab_app::cmd::WrittenFigure;

pub fn run(cli: Cli) -> anyhow::Result<()> {
    let limits = cli.limits.limits();
    match cli.command {
        Command::Observability(args) => observability::main(&args, limits),
        Command::Sensitivity(args) => sensitivity::main(&args, limits),
        Command::Filter(args) => filter::main(&args, limits),
        Command::Sweep(args) => sweep::main(&args, limits),
        Command::Subsets(args) => subsets::main(&args, limits),
        Command::Design(args) => design::main(&args, limits),
        Command::Report(args) => {
            let mut sources = alignlab_app::report::sources(args.analyses.as_deref())?;
            alignlab_app::report::apply_overrides(&mut sources, &args.set)?;
            if args.check {
                report::check(&args.out, &sources, limits)
            } else {
                report::write_report(&args.out, &sources, args.quiet, args.force, limits)
            }
        }
        Command::Models(args) => models::main(&args),
        Command::Allan(args) => allan::main(&args),
        Command::Estimate(args) => estimate::main(&args),
        Command::Profile(args) => profile::main(&args),
        Command::Init(args) => {
            let mut list = String::new();
            for p in report::init(&args.dir, args.force)? {
                if !args.quiet {
                    list.push_str(&format!(
                        "{}
",
                        p.display()
                    ));
                }
            }
            crate::output::stdout(&list)
        }
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut cmd = Cli::command();
            let mut buf = Vec::new();
            clap_complete::generate(shell, &mut cmd, "alignlab", &mut buf);
            crate::output::stdout(&String::from_utf8(buf)?)
        }
        Command::Schema {
            document: Some(document),
        } => crate::output::stdout(&alignlab_app::schema::text(document.0)),
        Command::Schema { document: None } => {
            let mut names = String::new();
            for d in alignlab_app::schema::Document::all() {
                names.push_str(d.name());
                names.push('\n');
            }
            crate::output::stdout(&names)
        }
        Command::Kinds { json } => {
            let infos = alignlab_app::kinds::infos();
            if json {
                return crate::output::stdout_line(&serde_json::to_string_pretty(&infos)?);
            }
            let mut text = String::new();
            for k in &infos {
                text.push_str(&format!(
                    "{:<14} {}\n",
                    k.name,
                    k.command.map_or_else(
                        || "alignlab report --analyses DIR".to_owned(),
                        |c| format!("alignlab {c} FILE")
                    )
                ));
            }
            crate::output::stdout(&text)
        }
        Command::Man => {
            use clap::CommandFactory;
            let mut buf = Vec::new();
            clap_mangen::Man::new(Cli::command()).render(&mut buf)?;
            for sub in Cli::command().get_subcommands() {
                if sub.get_name() == "help" || sub.is_hide_set() {
                    continue;
                }
                clap_mangen::Man::new(sub.clone().version(env!("CARGO_PKG_VERSION")))
                    .title(format!("alignlab-{}", sub.get_name()))
                    .render(&mut buf)?;
            }
            crate::output::stdout(&String::from_utf8(buf)?)
        }
    }
}

/// The `--out` and `--csv` folders of a command, checked and staged before any work is
/// done, written after it, and moved into place together (see [`crate::output::Outputs`]):
/// a run that fails or is interrupted leaves both folders as they were. When one folder is
/// the other, or inside it, its files go into that folder's staging.
#[derive(Debug)]
pub struct Outputs {
    out: Option<std::path::PathBuf>,
    csv: Option<std::path::PathBuf>,
    staged: crate::output::Outputs,
}

/// Check and stage the `--out` and `--csv` folders (a non-empty folder that is not
/// alignlab output needs `force`), before the analysis runs.
///
/// # Errors
/// As [`crate::output::Staged::new`]; for `--csv`, as a bad input naming it.
pub fn outputs(
    out: Option<&std::path::Path>,
    csv: Option<&std::path::Path>,
    force: bool,
) -> anyhow::Result<Outputs> {
    let staged = crate::output::Outputs::new(&[(None, out), (Some("--csv"), csv)], force)?;
    Ok(Outputs {
        out: out.map(std::path::Path::to_path_buf),
        csv: csv.map(std::path::Path::to_path_buf),
        staged,
    })
}

impl Outputs {
    /// Where the `--out` figures are written (a staging folder).
    #[must_use]
    pub fn figures_dir(&self) -> Option<&std::path::Path> {
        self.staged.dir(0)
    }

    /// Where the `--csv` files are written (a staging folder).
    #[must_use]
    pub fn csv_dir(&self) -> Option<&std::path::Path> {
        self.staged.dir(1)
    }

    /// Write `files` into the `--csv` staging folder; the paths they will have once
    /// committed (none without `--csv`).
    ///
    /// # Errors
    /// A file that cannot be written.
    pub fn write_csv(
        &self,
        files: &[alignlab_app::csv::Csv],
    ) -> anyhow::Result<Vec<std::path::PathBuf>> {
        match (self.csv_dir(), &self.csv) {
            (Some(staging), Some(dir)) => alignlab_app::csv::write_into(staging, dir, files),
            _ => Ok(Vec::new()),
        }
    }

    /// The `--csv` folder as given.
    #[must_use]
    pub fn csv(&self) -> Option<&std::path::Path> {
        self.csv.as_deref()
    }

    /// Move both folders into place, together.
    ///
    /// # Errors
    /// As [`crate::output::commit_all`].
    pub fn commit(self) -> anyhow::Result<()> {
        self.staged.commit()
    }
}

/// After the analysis: write the `--csv` files and the `--out` figures into their staging,
/// move both into place together and say what was written unless `quiet`. `csv_files` and
/// `figures` are only called when their folder was asked for.
///
/// # Errors
/// A file that cannot be written or moved into place; an interrupt.
pub fn write_outputs(
    outputs: Outputs,
    quiet: bool,
    csv_files: impl FnOnce() -> Vec<alignlab_app::csv::Csv>,
    figures: impl FnOnce(&std::path::Path) -> anyhow::Result<Vec<WrittenFigure>>,
) -> anyhow::Result<()> {
    let csv_written = match outputs.csv_dir() {
        Some(_) => outputs.write_csv(&csv_files())?,
        None => Vec::new(),
    };
    let figs = outputs.figures_dir().map(figures).transpose()?;
    let out = outputs.out.clone();
    outputs.commit()?;
    if !quiet {
        if let (Some(dir), Some(written)) = (out, figs) {
            wrote(&dir, written.into_iter().map(|f| f.stem));
        }
        for p in &csv_written {
            crate::output::note(&format!("wrote {}", p.display()));
        }
    }
    Ok(())
}

/// Print the "wrote …" lines of figures written into `dir` (after the commit).
pub fn wrote(dir: &std::path::Path, stems: impl IntoIterator<Item = String>) {
    for stem in stems {
        crate::output::note(&format!(
            "wrote {}",
            dir.join(format!("{stem}.png")).display()
        ));
    }
}
