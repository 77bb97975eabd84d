//! One module per subcommand.

pub mod design;
pub mod filter;
pub mod models;
pub mod observability;
pub mod sensitivity;
pub mod subsets;
pub mod sweep;
pub mod sweep_stream;

use crate::cli::{Cli, Command};
use schemars::JsonSchema;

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
            let mut sources = crate::report::sources(args.analyses.as_deref())?;
            crate::report::apply_overrides(&mut sources, &args.set)?;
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
        Command::Schema { document } => crate::output::stdout(&crate::schema::text(document)),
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

/// Where the figures of `--out DIR` are written: a staging folder, renamed into place once
/// everything is written (see [`crate::output::Staged`]).
pub fn staged_out(
    out: Option<&std::path::Path>,
    force: bool,
) -> anyhow::Result<Option<crate::output::Staged>> {
    out.map(|dir| crate::output::Staged::new(dir, crate::output::Kind::Figures, force))
        .transpose()
}

/// After the analysis: write the `--csv` files into their staging, the `--out` figures into
/// theirs, then move both into place (the figures first) and say what was written unless
/// `quiet`. `csv_files` and `figures` are only called when their folder was asked for.
///
/// # Errors
/// A file that cannot be written or moved into place.
pub fn write_outputs(
    out: Option<&std::path::Path>,
    staged: Option<crate::output::Staged>,
    csv: Option<CsvTarget>,
    quiet: bool,
    csv_files: impl FnOnce() -> Vec<crate::csv::Csv>,
    figures: impl FnOnce(&std::path::Path) -> anyhow::Result<Vec<WrittenFigure>>,
) -> anyhow::Result<()> {
    let csv_written = match &csv {
        Some(c) => c.write(&csv_files(), staged.as_ref())?,
        None => Vec::new(),
    };
    if let (Some(dir), Some(staged)) = (out, staged) {
        let written = figures(staged.path())?;
        staged.commit()?;
        if !quiet {
            wrote(dir, written.into_iter().map(|f| f.stem));
        }
    }
    if let Some(c) = csv {
        c.commit(&csv_written, quiet)?;
    }
    Ok(())
}

/// The folder of `--csv DIR`, checked and staged before any work is done, written after it,
/// and moved into place together with the `--out` folder: a run that fails or is interrupted
/// leaves both folders as they were. When DIR is also the `--out` folder, the files go into
/// that folder's staging (one folder, moved into place once).
#[derive(Debug)]
pub struct CsvTarget {
    dir: std::path::PathBuf,
    /// The folder's own staging; `None` when DIR is the `--out` folder.
    staged: Option<crate::output::Staged>,
}

/// Check the `--csv` folder (a non-empty folder that is not alignlab output needs `force`)
/// and create its staging folder, before the analysis runs.
///
/// # Errors
/// As [`crate::output::Staged::new`], as a bad input naming `--csv`.
pub fn staged_csv(
    csv: Option<&std::path::Path>,
    out: Option<&std::path::Path>,
    force: bool,
) -> anyhow::Result<Option<CsvTarget>> {
    let Some(dir) = csv else {
        return Ok(None);
    };
    let staged = if out == Some(dir) {
        None
    } else {
        Some(
            crate::output::Staged::new(dir, crate::output::Kind::Figures, force)
                .map_err(|e| crate::load::BadInput(format!("--csv {}: {e}", dir.display())))?,
        )
    };
    Ok(Some(CsvTarget {
        dir: dir.to_path_buf(),
        staged,
    }))
}

impl CsvTarget {
    /// Write `files` into the staging folder (`out`: the `--out` folder's staging, used when
    /// DIR is that folder); returns the paths they will have once committed.
    ///
    /// # Errors
    /// A file that cannot be written.
    pub fn write(
        &self,
        files: &[crate::csv::Csv],
        out: Option<&crate::output::Staged>,
    ) -> anyhow::Result<Vec<std::path::PathBuf>> {
        let staging = match (&self.staged, out) {
            (Some(own), _) => own.path(),
            (None, Some(out)) => out.path(),
            (None, None) => {
                return Err(anyhow::anyhow!(
                    "--csv {}: the --out folder's staging is missing",
                    self.dir.display()
                ));
            }
        };
        crate::csv::write_into(staging, &self.dir, files)
    }

    /// Move the folder into place (nothing to do when it is the `--out` folder, which its
    /// own commit moves); then the "wrote …" lines of `written` unless `quiet`.
    ///
    /// # Errors
    /// As [`crate::output::Staged::commit`].
    pub fn commit(self, written: &[std::path::PathBuf], quiet: bool) -> anyhow::Result<()> {
        if let Some(staged) = self.staged {
            staged.commit()?;
        }
        if !quiet {
            for p in written {
                crate::output::note(&format!("wrote {}", p.display()));
            }
        }
        Ok(())
    }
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

/// The `units` map of every JSON document: for each state, its SI unit (the unit of every
/// value in the document) and its field unit with the factor from SI (multiply an SI value
/// by `per_si` to get the field unit), plus the units of times and outputs.
#[derive(Debug, Clone, Copy)]
pub struct Units(pub &'static [alignlab_model::State]);

/// One entry of [`Units`].
#[derive(Debug, serde::Serialize, JsonSchema)]
pub struct UnitEntry {
    /// The unit of the values in the document.
    pub si: &'static str,
    /// The unit of tables, figures, analysis files and CSV files.
    pub field: &'static str,
    /// Field value = SI value × per_si.
    pub per_si: f64,
}

impl Units {
    /// The units of `model`'s states.
    pub fn of(model: &alignlab_model::ModelKind) -> Self {
        Self(model.states())
    }

    /// The entries, states in the model's order (Eq. 18 for the printed model), then `time`
    /// and `output` (ΔIx, ΔIz).
    pub fn entries(&self) -> Vec<(&'static str, UnitEntry)> {
        let mut v: Vec<(&'static str, UnitEntry)> = self
            .0
            .iter()
            .map(|&s| {
                (
                    s.name(),
                    UnitEntry {
                        si: s.kind().si_unit(),
                        field: s.kind().display_unit().symbol(),
                        per_si: crate::csv::to_field(s),
                    },
                )
            })
            .collect();
        v.push((
            "time",
            UnitEntry {
                si: "s",
                field: "s",
                per_si: 1.0,
            },
        ));
        v.push((
            "output",
            UnitEntry {
                si: "rad/s",
                field: "°/h",
                per_si: 1.0 / alignlab_model::units::DEG_PER_H,
            },
        ));
        v.push((
            "rate",
            UnitEntry {
                si: "rad/s",
                field: "°/s",
                per_si: 1.0 / alignlab_model::units::DEG_PER_S,
            },
        ));
        v
    }
}

impl serde::Serialize for Units {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let entries = self.entries();
        let mut m = s.serialize_map(Some(entries.len()))?;
        for (k, v) in &entries {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// Every state of every model, and `time`, `output` and `rate` (always present).
impl schemars::JsonSchema for Units {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Units".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let entry = generator.subschema_for::<UnitEntry>();
        let state = generator.subschema_for::<alignlab_model::State>();
        schemars::json_schema!({
            "description": "For each state of the model and for `time`, `output` (ΔIx, ΔIz) and `rate`: the SI unit of the values in the document, the field unit of tables and CSV files, and the factor between them (field value = SI value × per_si).",
            "type": "object",
            "properties": { "time": entry, "output": entry, "rate": entry },
            "required": ["time", "output", "rate"],
            "propertyNames": { "anyOf": [state, { "enum": ["time", "output", "rate"] }] },
            "additionalProperties": entry,
        })
    }
}

/// A JSON object whose keys keep the given order (state maps in Eq. 18 order).
#[derive(Debug, Clone)]
pub struct Ordered<V>(pub Vec<(String, V)>);

/// Every [`Ordered`] of a document is keyed by state names.
impl<V: schemars::JsonSchema> schemars::JsonSchema for Ordered<V> {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> std::borrow::Cow<'static, str> {
        format!("StateMap_of_{}", V::schema_name()).into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        alignlab_model::schema::state_map_of::<V>(generator)
    }
}

impl<V: serde::Serialize> serde::Serialize for Ordered<V> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}
