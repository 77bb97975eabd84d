//! One module per subcommand.

pub mod filter;
pub mod observability;
pub mod sensitivity;
pub mod subsets;
pub mod sweep;

use crate::cli::{Cli, Command};

pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Observability(args) => observability::main(&args),
        Command::Sensitivity(args) => sensitivity::main(&args),
        Command::Filter(args) => filter::main(&args),
        Command::Sweep(args) => sweep::main(&args),
        Command::Subsets(args) => subsets::main(&args),
        Command::Report(args) => {
            let mut sources = crate::report::sources(args.analyses.as_deref())?;
            crate::report::apply_overrides(&mut sources, &args.set)?;
            if args.check {
                crate::report::check(&args.out, &sources)
            } else {
                crate::report::write_report(&args.out, &sources, args.quiet)
            }
        }
        Command::Init(args) => {
            for p in crate::report::init(&args.dir, args.force)? {
                if !args.quiet {
                    println!("{}", p.display());
                }
            }
            Ok(())
        }
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut cmd = Cli::command();
            let mut buf = Vec::new();
            clap_complete::generate(shell, &mut cmd, "alignlab", &mut buf);
            use std::io::Write as _;
            std::io::stdout().write_all(&buf)?;
            Ok(())
        }
        Command::Man => {
            use clap::CommandFactory;
            let mut buf = Vec::new();
            clap_mangen::Man::new(Cli::command()).render(&mut buf)?;
            for sub in Cli::command().get_subcommands() {
                if sub.get_name() == "help" {
                    continue;
                }
                clap_mangen::Man::new(sub.clone().version(env!("CARGO_PKG_VERSION")))
                    .title(format!("alignlab-{}", sub.get_name()))
                    .render(&mut buf)?;
            }
            use std::io::Write as _;
            std::io::stdout().write_all(&buf)?;
            Ok(())
        }
    }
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
#[derive(Debug, Clone, Copy, Default)]
pub struct Units;

/// One entry of [`Units`].
#[derive(Debug, serde::Serialize)]
pub struct UnitEntry {
    /// The unit of the values in the document.
    pub si: &'static str,
    /// The unit of tables, figures, analysis files and CSV files.
    pub field: &'static str,
    /// Field value = SI value × per_si.
    pub per_si: f64,
}

impl Units {
    /// The entries, states in Eq. 18 order, then `time` and `output` (ΔIx, ΔIz).
    pub fn entries() -> Vec<(&'static str, UnitEntry)> {
        let mut v: Vec<(&'static str, UnitEntry)> = alignlab_model::ALL_STATES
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
        let entries = Self::entries();
        let mut m = s.serialize_map(Some(entries.len()))?;
        for (k, v) in &entries {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// A JSON object whose keys keep the given order (state maps in Eq. 18 order).
#[derive(Debug, Clone)]
pub struct Ordered<V>(pub Vec<(String, V)>);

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
