//! One module per subcommand.

pub mod filter;
pub mod models;
pub mod observability;
pub mod sensitivity;
pub mod subsets;
pub mod sweep;

use crate::cli::{Cli, Command};

pub fn run(cli: Cli) -> anyhow::Result<()> {
    let limits = cli.limits.limits();
    match cli.command {
        Command::Observability(args) => observability::main(&args, limits),
        Command::Sensitivity(args) => sensitivity::main(&args, limits),
        Command::Filter(args) => filter::main(&args, limits),
        Command::Sweep(args) => sweep::main(&args, limits),
        Command::Subsets(args) => subsets::main(&args, limits),
        Command::Report(args) => {
            let sources = crate::report::sources(args.analyses.as_deref())?;
            if args.check {
                crate::report::check(&args.out, &sources, limits)
            } else {
                crate::report::write_report(&args.out, &sources, args.quiet, args.force, limits)
            }
        }
        Command::Models(args) => models::main(&args),
        Command::Init(args) => {
            let mut list = String::new();
            for p in crate::report::init(&args.dir, args.force)? {
                list.push_str(&format!("{}\n", p.display()));
            }
            crate::output::stdout(&list)
        }
    }
}

/// Where the figures of `--out DIR` are written: a staging folder, renamed into place once
/// everything is written (see [`crate::output::Staged`]).
pub fn staged_out(
    out: Option<&std::path::Path>,
    force: bool,
) -> anyhow::Result<Option<crate::output::Staged>> {
    out.map(|dir| crate::output::Staged::new(dir, crate::output::Kind::Figures, force))
        .transpose()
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

/// A figure written by a command: its file stem (PNG and SVG) and caption.
#[derive(Debug, Clone)]
pub struct WrittenFigure {
    /// File stem of the PNG and SVG.
    pub stem: String,
    /// Caption.
    pub caption: String,
}

/// Render `(stem, caption, figure)` into `dir`. A figure with no finite data (a sweep where
/// no profile is feasible) is a result, not an error: it is left out, and so is its caption.
pub fn render_figures(
    figs: Vec<(String, String, alignlab_report::Figure)>,
    dir: &std::path::Path,
) -> anyhow::Result<Vec<WrittenFigure>> {
    std::fs::create_dir_all(dir)
        .map_err(|e| crate::load::BadInput(format!("cannot create {}: {e}", dir.display())))?;
    let mut written = Vec::new();
    for (stem, caption, fig) in figs {
        match alignlab_report::render(&fig, dir, &stem) {
            Ok(_) => written.push(WrittenFigure { stem, caption }),
            Err(alignlab_report::ReportError::Empty { .. }) => {}
            Err(e) => return Err(e.into()),
        }
    }
    Ok(written)
}

pub fn wrong_kind(file: &std::path::Path, wanted: &str, found: &str) -> anyhow::Error {
    crate::load::BadInput(format!(
        "{}: analysis = {found:?}, but this command runs analysis = {wanted:?} files (try `alignlab {found} {}`)",
        file.display(),
        file.display()
    ))
    .into()
}
