//! JSON Schema pieces for the maps every JSON document shares (the binary generates one
//! schema per command from the types, with `schemars`).
//!
//! A *state map* is a JSON object keyed by state names (`phi_y`, `kg0_x`, …; the
//! [`State`] enum's names), in the model's order; an *output map* is keyed by output
//! names (`dIx`, `dIz`). Serde writes them with hand-written `Serialize` impls (keys in the
//! model's order, not sorted), so their schemas are written here by hand too:
//!
//! $$ \{\ \texttt{"type"}: \texttt{"object"},\ \texttt{"propertyNames"}: \text{State},\
//!    \texttt{"additionalProperties"}: V\ \} $$
//!
//! A key that is not a state name, or a value that is not a `V`, fails validation.

use crate::state::{Output, State, StateValues};
use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use std::borrow::Cow;

/// An object keyed by state names whose values are `value`.
pub fn state_map(generator: &mut SchemaGenerator, value: Schema) -> Schema {
    let key = generator.subschema_for::<State>();
    json_schema!({
        "type": "object",
        "propertyNames": key,
        "additionalProperties": value,
    })
}

/// A state map of `V`.
pub fn state_map_of<V: JsonSchema>(generator: &mut SchemaGenerator) -> Schema {
    let value = generator.subschema_for::<V>();
    state_map(generator, value)
}

/// An object keyed by output names (`dIx`, `dIz`) whose values are `V`.
pub fn output_map_of<V: JsonSchema>(generator: &mut SchemaGenerator) -> Schema {
    let key = generator.subschema_for::<Output>();
    let value = generator.subschema_for::<V>();
    json_schema!({
        "type": "object",
        "propertyNames": key,
        "additionalProperties": value,
    })
}

impl JsonSchema for StateValues {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> Cow<'static, str> {
        "StateValues".into()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        state_map_of::<f64>(generator)
    }
}
