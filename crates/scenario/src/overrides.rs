//! `--set KEY=VALUE`: dotted keys into the TOML document, applied before validation.

use crate::ScenarioError;
use toml::{Table, Value};

/// One override: a dotted key path and a value.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// The path, e.g. `["profile", "initial_rate_deg_s"]` or `["case", "1", "name"]`.
    pub path: Vec<String>,
    /// The new value.
    pub value: Value,
    spec: String,
}

impl Override {
    /// Parse `KEY=VALUE`. VALUE is read as a TOML value (`30`, `1e-3`, `true`, `"text"`,
    /// `["a", "b"]`, `{ kind = "ramp" }`); anything that is not valid TOML is taken as a
    /// plain string.
    ///
    /// # Errors
    /// No `=`, an empty key or an empty key component.
    pub fn parse(spec: &str) -> Result<Self, ScenarioError> {
        let bad = |reason: &str| ScenarioError::Override {
            spec: spec.to_owned(),
            reason: reason.to_owned(),
        };
        let (key, raw) = spec
            .split_once('=')
            .ok_or_else(|| bad("expected KEY=VALUE"))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("the key is empty"));
        }
        let path: Vec<String> = key.split('.').map(|p| p.trim().to_owned()).collect();
        if path.iter().any(String::is_empty) {
            return Err(bad("a component of the dotted key is empty"));
        }
        let raw = raw.trim();
        let value = match toml::from_str::<Table>(&format!("v = {raw}")) {
            Ok(mut t) => t
                .remove("v")
                .unwrap_or_else(|| Value::String(raw.to_owned())),
            Err(_) => Value::String(raw.to_owned()),
        };
        Ok(Self {
            path,
            value,
            spec: spec.to_owned(),
        })
    }

    /// Apply to a document. Missing tables on the way are created (an unknown key is then
    /// reported by validation, with its name); numeric components index arrays.
    ///
    /// # Errors
    /// Indexing into a value that is neither a table nor an array, or an index out of range.
    pub fn apply(&self, doc: &mut Table) -> Result<(), ScenarioError> {
        let mut root = Value::Table(std::mem::take(doc));
        let result = set_path(&mut root, &self.path, &self.value);
        if let Value::Table(t) = root {
            *doc = t;
        }
        result.map_err(|reason| ScenarioError::Override {
            spec: self.spec.clone(),
            reason,
        })
    }
}

fn set_path(v: &mut Value, path: &[String], value: &Value) -> Result<(), String> {
    let Some((comp, rest)) = path.split_first() else {
        *v = value.clone();
        return Ok(());
    };
    match v {
        Value::Table(t) => {
            if rest.is_empty() {
                t.insert(comp.clone(), value.clone());
                return Ok(());
            }
            let child = t
                .entry(comp.clone())
                .or_insert_with(|| Value::Table(Table::new()));
            set_path(child, rest, value)
        }
        Value::Array(a) => {
            let len = a.len();
            let i: usize = comp
                .parse()
                .map_err(|_| format!("`{comp}` is not an index into an array"))?;
            let child = a
                .get_mut(i)
                .ok_or_else(|| format!("index {i} is out of range (the array has {len})"))?;
            set_path(child, rest, value)
        }
        other => Err(format!("a {} has no key `{comp}`", other.type_str())),
    }
}

/// Apply all overrides in order.
///
/// # Errors
/// The first override that cannot be applied.
pub fn apply_all(doc: &mut Table, overrides: &[Override]) -> Result<(), ScenarioError> {
    for o in overrides {
        o.apply(doc)?;
    }
    Ok(())
}
