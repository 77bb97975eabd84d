//! The JSON Schema of every command's `--json` document, generated from the Rust types that
//! serialise it (`schemars`, the serialisation contract, JSON Schema draft 2020-12), and
//! committed as `docs/schema/NAME.json` (`alignlab schema NAME` prints one; a test fails
//! when a committed file differs from what the types give).
//!
//! The derived schema is then tightened where the types cannot say it themselves:
//!
//! - **`analysis`** is a constant per document (`"filter"`, `"sweep"`, …), so a document
//!   validated against the wrong schema fails at once.
//! - **Non-finite numbers.** JSON has no NaN or ±∞; `serde_json` writes a non-finite `f64`
//!   as `null`. So every number of a document is `{"type": ["number", "null"]}`, `null`
//!   meaning NaN or ±∞ (the condition number of a rank-deficient SOM, the gap to a zero
//!   singular value). Optional numbers were `number | null` already (`null`: absent).
//!   Integers (counts, indices, seeds) are never `null`.
//! - **Closed objects.** Every object whose keys the type lists (a struct, a variant of a
//!   tagged enum) gets `"additionalProperties": false`: a renamed or added key is drift and
//!   fails validation, as does a missing required key. Maps keyed by state names (state
//!   maps) are open to any state name and closed to every other key.
//! - **`alignlab_version`** (the version that wrote the document) is described but not
//!   required: a document written before versions were recorded has none and is still
//!   valid.

use serde_json::Value;

/// A document with a schema: the `--json` output of a command (`sweep merge` writes the
/// `sweep` document; `sweep --shard I/N` writes `sweep_shard`). The analysis kinds' come from
/// the registry ([`crate::kinds::KINDS`]); the tools' (`sweep_shard`, `filter_shard`, `models`, `allan`,
/// `estimate`) are listed in [`TOOL_DOCUMENTS`].
#[derive(Clone, Copy)]
pub struct Document {
    name: &'static str,
    command: &'static str,
    root: fn(schemars::SchemaGenerator) -> schemars::Schema,
    has_analysis: bool,
}

impl std::fmt::Debug for Document {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("Document").field(&self.name).finish()
    }
}

fn root_for<T: schemars::JsonSchema>(g: schemars::SchemaGenerator) -> schemars::Schema {
    g.into_root_schema_for::<T>()
}

/// The `sweep --shard I/N --json` document.
pub const SWEEP_SHARD: Document = Document::of::<crate::cmd::sweep_stream::ShardFile>(
    "sweep_shard",
    "alignlab sweep FILE --shard I/N --json",
);

/// The `filter --shard I/N` document.
pub const FILTER_SHARD: Document = Document::of::<crate::cmd::filter::FilterShard>(
    "filter_shard",
    "alignlab filter FILE --shard I/N",
);

/// The documents of the commands that run no analysis kind, after the kinds' in
/// [`Document::all`].
pub const TOOL_DOCUMENTS: [Document; 5] = [
    SWEEP_SHARD,
    FILTER_SHARD,
    Document {
        has_analysis: false,
        ..Document::of::<Vec<alignlab_model::ModelInfo>>("models", "alignlab models --json")
    },
    Document::of::<crate::cmd::allan::AllanOutput>("allan", "alignlab allan FILE --json"),
    Document::of::<crate::cmd::estimate::EstimateOutput>(
        "estimate",
        "alignlab estimate FILE --record CSV --json",
    ),
];

impl Document {
    /// The document of type `T`, called `name` (its `analysis` value), written by `command`.
    #[must_use]
    pub const fn of<T: schemars::JsonSchema>(name: &'static str, command: &'static str) -> Self {
        Self {
            name,
            command,
            root: root_for::<T>,
            has_analysis: true,
        }
    }

    /// Every document: the analysis kinds' (registry order), then the tools'.
    #[must_use]
    pub fn all() -> Vec<Document> {
        crate::kinds::KINDS
            .iter()
            .filter_map(|k| k.schema())
            .chain(TOOL_DOCUMENTS)
            .collect()
    }

    /// The document called `name`.
    #[must_use]
    pub fn named(name: &str) -> Option<Document> {
        Self::all().into_iter().find(|d| d.name == name)
    }

    /// The name: the document's `analysis` value and the stem of `docs/schema/NAME.json`.
    #[must_use]
    pub fn name(self) -> &'static str {
        self.name
    }

    /// The command that writes the document.
    #[must_use]
    pub fn command(self) -> &'static str {
        self.command
    }

    /// Whether the document carries `"analysis": NAME` (every one but the models list).
    fn has_analysis(self) -> bool {
        self.has_analysis
    }
}

/// The schema of `doc`, tightened (module docs).
pub fn schema(doc: Document) -> Value {
    let settings = schemars::generate::SchemaSettings::draft2020_12().for_serialize();
    let generator = settings.into_generator();
    let root = (doc.root)(generator);
    let mut v = root.to_value();
    nullable_numbers(&mut v);
    close_objects(&mut v);
    if let Value::Object(m) = &mut v {
        m.insert("title".into(), Value::String(doc.command().into()));
        if let Some(Value::Array(required)) = m.get_mut("required") {
            required.retain(|k| k != "alignlab_version");
        }
        if doc.has_analysis()
            && let Some(Value::Object(props)) = m.get_mut("properties")
        {
            props.insert(
                "analysis".into(),
                serde_json::json!({ "description": "The kind of document.", "const": doc.name() }),
            );
        }
    }
    v
}

/// The text of `docs/schema/NAME.json`: the schema pretty-printed, and a newline.
pub fn text(doc: Document) -> String {
    let mut s = serde_json::to_string_pretty(&schema(doc))
        .unwrap_or_else(|e| unreachable!("a JSON value always serialises: {e}"));
    s.push('\n');
    s
}

/// Apply `f` to the schema `v` and to every schema inside it (the members of `properties`
/// and `$defs`, `items`, `anyOf`, …), never to values that are not schemas (`required`,
/// `enum`, `const`, a `properties` map itself).
fn walk(v: &mut Value, f: &dyn Fn(&mut serde_json::Map<String, Value>)) {
    let Value::Object(m) = v else { return };
    f(m);
    for (k, x) in m.iter_mut() {
        match k.as_str() {
            "properties" | "$defs" | "patternProperties" | "dependentSchemas" => {
                if let Value::Object(map) = x {
                    map.values_mut().for_each(|s| walk(s, f));
                }
            }
            "anyOf" | "allOf" | "oneOf" | "prefixItems" => {
                if let Value::Array(list) = x {
                    list.iter_mut().for_each(|s| walk(s, f));
                }
            }
            "items"
            | "additionalProperties"
            | "propertyNames"
            | "not"
            | "contains"
            | "if"
            | "then"
            | "else"
            | "unevaluatedProperties"
            | "unevaluatedItems" => walk(x, f),
            _ => {}
        }
    }
}

/// `"type": "number"` becomes `"type": ["number", "null"]` everywhere: serde_json writes
/// NaN and ±∞ as `null`.
fn nullable_numbers(v: &mut Value) {
    walk(v, &|m| {
        if m.get("type").and_then(Value::as_str) == Some("number") {
            m.insert("type".into(), serde_json::json!(["number", "null"]));
        }
    });
}

/// Every object schema that lists its properties and says nothing of others gets
/// `"additionalProperties": false` (a struct or a variant serialises exactly its fields).
fn close_objects(v: &mut Value) {
    walk(v, &|m| {
        let open = m.contains_key("additionalProperties")
            || m.contains_key("unevaluatedProperties")
            || m.contains_key("patternProperties");
        if m.contains_key("properties") && !open {
            m.insert("additionalProperties".into(), Value::Bool(false));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_become_nullable_and_listed_objects_closed() {
        let mut v = serde_json::json!({
            "type": "object",
            "properties": {
                "x": { "type": "number", "format": "double" },
                "n": { "type": "integer" },
                "m": { "type": "object", "additionalProperties": { "type": "number" } },
                "properties": { "type": "string" },
            },
            "required": ["x"],
        });
        nullable_numbers(&mut v);
        close_objects(&mut v);
        assert_eq!(
            v["properties"]["x"]["type"],
            serde_json::json!(["number", "null"])
        );
        assert_eq!(v["properties"]["n"]["type"], "integer");
        assert_eq!(v["additionalProperties"], false);
        // A map stays open to its keys; its values are nullable numbers too.
        assert_eq!(
            v["properties"]["m"]["additionalProperties"]["type"],
            serde_json::json!(["number", "null"])
        );
        // A property that happens to be called "properties" is not an object schema.
        assert!(
            v["properties"]["properties"]
                .get("additionalProperties")
                .is_none()
        );
    }

    #[test]
    fn every_document_names_its_analysis() {
        for doc in Document::all() {
            let s = schema(doc);
            assert_eq!(s["$schema"], "https://json-schema.org/draft/2020-12/schema");
            if doc.has_analysis() {
                assert_eq!(s["properties"]["analysis"]["const"], doc.name(), "{doc:?}");
                assert_eq!(s["additionalProperties"], false, "{doc:?}");
            }
        }
    }
}
