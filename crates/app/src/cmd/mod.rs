//! One module per subcommand.

pub mod allan;
pub mod design;
pub mod estimate;
pub mod filter;
pub mod observability;
pub mod plan;
pub mod profile;
pub mod sensitivity;
pub mod subsets;
pub mod sweep;
pub mod sweep_stream;

use schemars::JsonSchema;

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
        crate::observe::check_interrupt()?;
        match alignlab_report::render(&fig, dir, &stem) {
            Ok(_) => written.push(WrittenFigure { stem, caption }),
            Err(alignlab_report::ReportError::Empty { .. }) => {}
            Err(e) => return Err(e.into()),
        }
    }
    Ok(written)
}

pub fn wrong_kind(file: &std::path::Path, wanted: &str, found: &str) -> anyhow::Error {
    if crate::kinds::by_name(found).is_some_and(|k| k.command().is_none()) {
        // No command of its own: its analysis is a report page.
        return crate::load::BadInput(format!(
            "{}: analysis = {found:?}, but this command runs analysis = {wanted:?} files ({found} files are run by `alignlab report --analyses DIR`, with DIR the folder that holds it)",
            file.display()
        ))
        .into();
    }
    crate::load::BadInput(format!(
        "{}: analysis = {found:?}, but this command runs analysis = {wanted:?} files (try `alignlab {found} {}`)",
        file.display(),
        file.display()
    ))
    .into()
}

/// The alignlab version, in every JSON document (`alignlab_version`).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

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
