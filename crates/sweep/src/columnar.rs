//! Sweep shards as Arrow IPC files (the Feather v2 format, record batches LZ4-frame
//! compressed as Feather v2 files are by default): one row per evaluated profile, every
//! number an `f64` (or `u64`) column, so the floats a merge reads are the bits the shard
//! computed, and pandas (`read_feather`), polars (`read_ipc`), pyarrow and the other Arrow
//! readers open the file as a table.
//!
//! | column | type | unit |
//! |---|---|---|
//! | `family` | utf8 | the family's name |
//! | `index` | uint64 | the candidate's index (0-based) |
//! | one per parameter of the families (union, in family order) | float64, null where a family lacks it | the parameter's SI unit |
//! | `alignment_time_s`, `max_rate`, `max_acceleration` | float64 | s, rad/s, rad/s² |
//! | `feasible` | bool | |
//! | `error` | utf8, null when none | |
//! | `violations` | list of {`constraint`, `limit`, `value`, `excess`, `reason`} | SI |
//! | `final_time_s` … `target_bound` | float64 / uint64 (`samples`, `som_rank`) | SI |
//!
//! `final_time_s` is null exactly when the profile has no objectives (it is infeasible).
//! Each field carries its unit in the field metadata (key `unit`). The schema's metadata
//! holds the caller's header (key [`HEADER_KEY`], opaque to this module) and the families'
//! layout (key [`FAMILIES_KEY`]): name, parameters and row count of each. The rows of a
//! family are in batches of [`BATCH_ROWS`] (its last one shorter) that hold no other
//! family's, families in order, so a reader finds one family's batches without reading
//! the others'.

use crate::constraints::Violation;
use crate::error::SweepError;
use crate::family::ParamSpec;
use crate::objective::Objectives;
use crate::search::{Evaluation, NamedValue};
use arrow_array::builder::{BooleanBuilder, Float64Builder, StringBuilder, UInt64Builder};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, ListArray, RecordBatch, StringArray, StructArray,
    UInt64Array,
};
use arrow_buffer::OffsetBuffer;
use arrow_schema::{DataType, Field, Fields, Schema, SchemaRef};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::{Read, Seek, Write};
use std::sync::Arc;

/// The first bytes of an Arrow IPC file.
pub const MAGIC: &[u8; 6] = b"ARROW1";
/// Rows per record batch.
pub const BATCH_ROWS: usize = 4096;
/// Schema-metadata key of the caller's header.
pub const HEADER_KEY: &str = "alignlab.header";
/// Schema-metadata key of the families' layout (JSON list of [`ColumnarFamily`]).
pub const FAMILIES_KEY: &str = "alignlab.families";

/// One family of a columnar shard: its name, parameters (in the order of its evaluations'
/// `parameters`) and how many rows it has.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ColumnarFamily {
    /// The family's label.
    pub name: String,
    /// Its parameters: name and SI unit.
    pub parameters: Vec<(String, String)>,
    /// Its rows (evaluations) in the file.
    pub rows: usize,
}

impl ColumnarFamily {
    /// A family of `rows` evaluations with parameters `specs`.
    #[must_use]
    pub fn new(name: &str, specs: &[ParamSpec], rows: usize) -> Self {
        Self {
            name: name.to_owned(),
            parameters: specs
                .iter()
                .map(|s| (s.name.clone(), s.unit.clone()))
                .collect(),
            rows,
        }
    }

    fn batches(&self) -> usize {
        self.rows.div_ceil(BATCH_ROWS)
    }
}

fn bad(reason: impl std::fmt::Display) -> SweepError {
    SweepError::ShardFile {
        reason: reason.to_string(),
    }
}

/// The objectives' columns: name, unit, and whether it is a count (uint64).
const OBJECTIVE_COLUMNS: [(&str, &str, bool); 15] = [
    ("final_time_s", "s", false),
    ("samples", "1", true),
    ("phi_x_bound", "rad", false),
    ("phi_y_bound", "rad", false),
    ("phi_z_bound", "rad", false),
    ("phi_y_initial_bound", "rad", false),
    ("phi_y_characteristic", "(rad/s)/rad", false),
    ("phi_y_variance_reduction", "1", false),
    ("d_optimality", "1", false),
    ("a_optimality", "1", false),
    ("e_optimality", "1", false),
    ("som_min_singular_value", "1", false),
    ("som_condition_number", "1", false),
    ("som_rank", "1", true),
    (
        "target_bound",
        "the target's SI unit (rad for the azimuth targets)",
        false,
    ),
];

/// An objectives' values in [`OBJECTIVE_COLUMNS`] order (counts as `u64` bit patterns
/// widened losslessly: usize ≤ u64).
enum Cell {
    F(Option<f64>),
    U(Option<u64>),
}

fn objective_cells(o: Option<&Objectives>) -> [Cell; 15] {
    let Some(o) = o else {
        return std::array::from_fn(|k| {
            if OBJECTIVE_COLUMNS[k].2 {
                Cell::U(None)
            } else {
                Cell::F(None)
            }
        });
    };
    // Every field by name: a new field of Objectives fails to compile here until it has a
    // column.
    let Objectives {
        final_time_s,
        samples,
        phi_x_bound,
        phi_y_bound,
        phi_z_bound,
        phi_y_initial_bound,
        phi_y_characteristic,
        phi_y_variance_reduction,
        d_optimality,
        a_optimality,
        e_optimality,
        som_min_singular_value,
        som_condition_number,
        som_rank,
        target_bound,
    } = o;
    [
        Cell::F(Some(*final_time_s)),
        Cell::U(Some(*samples as u64)),
        Cell::F(*phi_x_bound),
        Cell::F(*phi_y_bound),
        Cell::F(*phi_z_bound),
        Cell::F(*phi_y_initial_bound),
        Cell::F(*phi_y_characteristic),
        Cell::F(*phi_y_variance_reduction),
        Cell::F(*d_optimality),
        Cell::F(*a_optimality),
        Cell::F(*e_optimality),
        Cell::F(*som_min_singular_value),
        Cell::F(*som_condition_number),
        Cell::U(som_rank.map(|r| r as u64)),
        Cell::F(*target_bound),
    ]
}

fn field(name: &str, ty: DataType, nullable: bool, unit: &str) -> Field {
    let f = Field::new(name, ty, nullable);
    if unit.is_empty() {
        f
    } else {
        f.with_metadata(HashMap::from([("unit".to_owned(), unit.to_owned())]))
    }
}

fn violation_fields() -> Fields {
    Fields::from(vec![
        Field::new("constraint", DataType::Utf8, false),
        field("limit", DataType::Float64, true, "SI"),
        field("value", DataType::Float64, true, "SI"),
        field("excess", DataType::Float64, true, "SI"),
        Field::new("reason", DataType::Utf8, false),
    ])
}

fn violations_type() -> DataType {
    DataType::List(Arc::new(Field::new(
        "item",
        DataType::Struct(violation_fields()),
        false,
    )))
}

/// The union of the families' parameter columns (name, unit), in family order.
fn parameter_columns(families: &[ColumnarFamily]) -> Result<Vec<(String, String)>, SweepError> {
    let mut cols: Vec<(String, String)> = Vec::new();
    for f in families {
        for (name, unit) in &f.parameters {
            match cols.iter().find(|(n, _)| n == name) {
                Some((_, u)) if u != unit => {
                    return Err(bad(format!(
                        "parameter `{name}` is in {u} in one family and {unit} in {}",
                        f.name
                    )));
                }
                Some(_) => {}
                None => cols.push((name.clone(), unit.clone())),
            }
        }
    }
    Ok(cols)
}

const FIXED_BEFORE: [&str; 2] = ["family", "index"];
const FIXED_AFTER: [&str; 6] = [
    "alignment_time_s",
    "max_rate",
    "max_acceleration",
    "feasible",
    "error",
    "violations",
];

/// The schema of a shard of `families`, with `header` in its metadata.
///
/// # Errors
/// [`SweepError::ShardFile`] when a parameter is named like another column or has two
/// units.
pub fn shard_schema(families: &[ColumnarFamily], header: &str) -> Result<Schema, SweepError> {
    let params = parameter_columns(families)?;
    for (p, _) in &params {
        if FIXED_BEFORE
            .iter()
            .chain(&FIXED_AFTER)
            .chain(OBJECTIVE_COLUMNS.iter().map(|(n, _, _)| n))
            .any(|c| c == p)
        {
            return Err(bad(format!(
                "parameter `{p}` has the name of another column"
            )));
        }
    }
    let mut fields = vec![
        Field::new("family", DataType::Utf8, false),
        Field::new("index", DataType::UInt64, true),
    ];
    for (p, unit) in &params {
        fields.push(field(p, DataType::Float64, true, unit));
    }
    fields.extend([
        field("alignment_time_s", DataType::Float64, true, "s"),
        field("max_rate", DataType::Float64, true, "rad/s"),
        field("max_acceleration", DataType::Float64, true, "rad/s^2"),
        Field::new("feasible", DataType::Boolean, false),
        Field::new("error", DataType::Utf8, true),
        Field::new("violations", violations_type(), false),
    ]);
    for (name, unit, count) in OBJECTIVE_COLUMNS {
        let ty = if count {
            DataType::UInt64
        } else {
            DataType::Float64
        };
        fields.push(field(name, ty, true, unit));
    }
    let layout = serde_json::to_string(families).map_err(bad)?;
    Ok(Schema::new_with_metadata(
        fields,
        HashMap::from([
            (HEADER_KEY.to_owned(), header.to_owned()),
            (FAMILIES_KEY.to_owned(), layout),
        ]),
    ))
}

/// Writes the evaluations of a shard, family by family, as an Arrow IPC file.
pub struct ColumnarWriter<W: Write> {
    out: arrow_ipc::writer::FileWriter<W>,
    schema: SchemaRef,
    families: Vec<ColumnarFamily>,
    params: Vec<(String, String)>,
    family: usize,
    written: usize,
    rows: Vec<Evaluation>,
}

impl<W: Write> std::fmt::Debug for ColumnarWriter<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ColumnarWriter")
            .field("families", &self.families)
            .field("family", &self.family)
            .field("written", &self.written)
            .finish_non_exhaustive()
    }
}

fn arrow(e: arrow_schema::ArrowError) -> SweepError {
    bad(e)
}

impl<W: Write> ColumnarWriter<W> {
    /// A shard of `families` (each with the number of rows it will get) into `out`, with
    /// the caller's `header`.
    ///
    /// # Errors
    /// As [`shard_schema`]; `out` cannot be written.
    pub fn new(out: W, families: Vec<ColumnarFamily>, header: &str) -> Result<Self, SweepError> {
        let schema = Arc::new(shard_schema(&families, header)?);
        let params = parameter_columns(&families)?;
        let options = arrow_ipc::writer::IpcWriteOptions::default()
            .try_with_compression(Some(arrow_ipc::CompressionType::LZ4_FRAME))
            .map_err(arrow)?;
        let out = arrow_ipc::writer::FileWriter::try_new_with_options(out, &schema, options)
            .map_err(arrow)?;
        Ok(Self {
            out,
            schema,
            families,
            params,
            family: 0,
            written: 0,
            rows: Vec::with_capacity(BATCH_ROWS),
        })
    }

    /// The next evaluation, of family `family` (families in order, each its declared
    /// number of rows).
    ///
    /// # Errors
    /// Families out of order or with more rows than declared, an evaluation whose
    /// parameters are not its family's, `out` cannot be written.
    pub fn push(&mut self, family: usize, e: Evaluation) -> Result<(), SweepError> {
        while family > self.family {
            self.end_family()?;
        }
        let f = self
            .families
            .get(family)
            .filter(|_| family == self.family)
            .ok_or_else(|| bad(format!("family {family} written out of order")))?;
        if self.written + self.rows.len() >= f.rows {
            return Err(bad(format!(
                "family {} has more than its {} rows",
                f.name, f.rows
            )));
        }
        if e.parameters.len() != f.parameters.len()
            || e.parameters
                .iter()
                .zip(&f.parameters)
                .any(|(p, (n, _))| p.name != *n)
        {
            return Err(bad(format!(
                "an evaluation of family {} has parameters {:?}, expected {:?}",
                f.name,
                e.parameters.iter().map(|p| &p.name).collect::<Vec<_>>(),
                f.parameters.iter().map(|(n, _)| n).collect::<Vec<_>>()
            )));
        }
        self.rows.push(e);
        if self.rows.len() == BATCH_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    fn end_family(&mut self) -> Result<(), SweepError> {
        self.flush()?;
        let f = &self.families[self.family];
        if self.written != f.rows {
            return Err(bad(format!(
                "family {} has {} of its {} rows",
                f.name, self.written, f.rows
            )));
        }
        self.family += 1;
        self.written = 0;
        Ok(())
    }

    fn flush(&mut self) -> Result<(), SweepError> {
        if self.rows.is_empty() {
            return Ok(());
        }
        let batch = encode(
            &self.schema,
            &self.params,
            &self.families[self.family].name,
            &self.rows,
        )?;
        self.out.write(&batch).map_err(arrow)?;
        self.written += self.rows.len();
        self.rows.clear();
        Ok(())
    }

    /// Write the rest and the file's footer; returns `out`.
    ///
    /// # Errors
    /// A family with fewer rows than declared; `out` cannot be written.
    pub fn finish(mut self) -> Result<W, SweepError> {
        while self.family < self.families.len() {
            self.end_family()?;
        }
        self.out.finish().map_err(arrow)?;
        self.out.into_inner().map_err(arrow)
    }
}

/// One record batch of `rows` (all of family `family`).
fn encode(
    schema: &SchemaRef,
    params: &[(String, String)],
    family: &str,
    rows: &[Evaluation],
) -> Result<RecordBatch, SweepError> {
    let n = rows.len();
    let f64s = |get: &dyn Fn(&Evaluation) -> Option<f64>| -> ArrayRef {
        let mut b = Float64Builder::with_capacity(n);
        for e in rows {
            b.append_option(get(e));
        }
        Arc::new(b.finish())
    };
    let mut columns: Vec<ArrayRef> = Vec::with_capacity(schema.fields().len());
    let mut fam = StringBuilder::with_capacity(n, n * family.len());
    for _ in rows {
        fam.append_value(family);
    }
    columns.push(Arc::new(fam.finish()));
    let mut index = UInt64Builder::with_capacity(n);
    for e in rows {
        index.append_option(e.index.map(|i| i as u64));
    }
    columns.push(Arc::new(index.finish()));
    for (p, _) in params {
        columns.push(f64s(&|e| {
            e.parameters.iter().find(|v| v.name == *p).map(|v| v.value)
        }));
    }
    columns.push(f64s(&|e| e.alignment_time_s));
    columns.push(f64s(&|e| e.max_rate));
    columns.push(f64s(&|e| e.max_acceleration));
    let mut feasible = BooleanBuilder::with_capacity(n);
    let mut error = StringBuilder::new();
    for e in rows {
        feasible.append_value(e.feasible);
        error.append_option(e.error.as_deref());
    }
    columns.push(Arc::new(feasible.finish()));
    columns.push(Arc::new(error.finish()));
    // Violations: one struct per violation, a list per row.
    let all: Vec<&Violation> = rows.iter().flat_map(|e| &e.violations).collect();
    let (mut constraint, mut reason) = (StringBuilder::new(), StringBuilder::new());
    let (mut limit, mut value, mut excess) = (
        Float64Builder::with_capacity(all.len()),
        Float64Builder::with_capacity(all.len()),
        Float64Builder::with_capacity(all.len()),
    );
    for v in &all {
        let Violation {
            constraint: c,
            limit: l,
            value: x,
            excess: d,
            reason: r,
        } = v;
        constraint.append_value(c);
        limit.append_option(*l);
        value.append_option(*x);
        excess.append_option(*d);
        reason.append_value(r);
    }
    let structs = StructArray::new(
        violation_fields(),
        vec![
            Arc::new(constraint.finish()),
            Arc::new(limit.finish()),
            Arc::new(value.finish()),
            Arc::new(excess.finish()),
            Arc::new(reason.finish()),
        ],
        None,
    );
    let DataType::List(item) = violations_type() else {
        unreachable!("a list type");
    };
    columns.push(Arc::new(ListArray::new(
        item,
        OffsetBuffer::from_lengths(rows.iter().map(|e| e.violations.len())),
        Arc::new(structs),
        None,
    )));
    let cells: Vec<[Cell; 15]> = rows
        .iter()
        .map(|e| objective_cells(e.objectives.as_ref()))
        .collect();
    for (k, (_, _, count)) in OBJECTIVE_COLUMNS.iter().enumerate() {
        if *count {
            let mut b = UInt64Builder::with_capacity(n);
            for c in &cells {
                let Cell::U(v) = c[k] else {
                    unreachable!("a count column")
                };
                b.append_option(v);
            }
            columns.push(Arc::new(b.finish()));
        } else {
            let mut b = Float64Builder::with_capacity(n);
            for c in &cells {
                let Cell::F(v) = c[k] else {
                    unreachable!("a float column")
                };
                b.append_option(v);
            }
            columns.push(Arc::new(b.finish()));
        }
    }
    RecordBatch::try_new(schema.clone(), columns).map_err(arrow)
}

/// Reads a columnar shard: its header, its families, and one family's evaluations at a
/// time.
pub struct ColumnarReader<R: Read + Seek> {
    file: arrow_ipc::reader::FileReader<R>,
    header: String,
    families: Vec<ColumnarFamily>,
}

impl<R: Read + Seek> std::fmt::Debug for ColumnarReader<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ColumnarReader")
            .field("families", &self.families)
            .finish_non_exhaustive()
    }
}

/// Whether `start` (a file's first bytes) is an Arrow IPC file's.
#[must_use]
pub fn is_columnar(start: &[u8]) -> bool {
    start.starts_with(MAGIC)
}

impl<R: Read + Seek> ColumnarReader<R> {
    /// Open a shard file: its footer, schema and layout (no evaluations are read).
    ///
    /// # Errors
    /// [`SweepError::ShardFile`]: not an Arrow IPC file, truncated, or not of this layout
    /// (another schema, batches that do not match the families' rows).
    pub fn open(r: R) -> Result<Self, SweepError> {
        let file = arrow_ipc::reader::FileReader::try_new(r, None).map_err(arrow)?;
        let schema = file.schema();
        let meta = schema.metadata();
        let header = meta
            .get(HEADER_KEY)
            .ok_or_else(|| bad(format!("no `{HEADER_KEY}` in the schema's metadata")))?
            .clone();
        let families: Vec<ColumnarFamily> = serde_json::from_str(
            meta.get(FAMILIES_KEY)
                .ok_or_else(|| bad(format!("no `{FAMILIES_KEY}` in the schema's metadata")))?,
        )
        .map_err(|e| bad(format!("`{FAMILIES_KEY}`: {e}")))?;
        let expected = shard_schema(&families, &header)?;
        if expected.fields() != schema.fields() {
            return Err(bad("its columns are not those of a sweep shard"));
        }
        let batches: usize = families.iter().map(ColumnarFamily::batches).sum();
        if batches != file.num_batches() {
            return Err(bad(format!(
                "{} record batches, expected {batches} for its families' rows",
                file.num_batches()
            )));
        }
        Ok(Self {
            file,
            header,
            families,
        })
    }

    /// The caller's header.
    #[must_use]
    pub fn header(&self) -> &str {
        &self.header
    }

    /// The families' layout.
    #[must_use]
    pub fn families(&self) -> &[ColumnarFamily] {
        &self.families
    }

    /// The evaluations of family `family`, in row order, one batch in memory at a time.
    ///
    /// # Errors
    /// (Of each item) a batch that cannot be read or is not of the family.
    pub fn evaluations(
        &mut self,
        family: usize,
    ) -> Result<impl Iterator<Item = Result<Evaluation, SweepError>> + '_, SweepError> {
        let f = self
            .families
            .get(family)
            .ok_or_else(|| bad(format!("no family {family}")))?
            .clone();
        let first: usize = self.families[..family]
            .iter()
            .map(ColumnarFamily::batches)
            .sum();
        let count = f.batches();
        if count > 0 {
            self.file.set_index(first).map_err(arrow)?;
        }
        let mut left = f.rows;
        let file = &mut self.file;
        let mut batch = Vec::new().into_iter();
        let mut read = 0;
        Ok(std::iter::from_fn(move || {
            loop {
                if let Some(e) = batch.next() {
                    return Some(Ok(e));
                }
                if read == count {
                    return None;
                }
                read += 1;
                let b = match file.next() {
                    Some(Ok(b)) => b,
                    Some(Err(e)) => return Some(Err(arrow(e))),
                    None => return Some(Err(bad("the file ends before its last batch"))),
                };
                let want = left.min(BATCH_ROWS);
                if b.num_rows() != want {
                    return Some(Err(bad(format!(
                        "a batch of family {} has {} rows, expected {want}",
                        f.name,
                        b.num_rows()
                    ))));
                }
                left -= want;
                match decode(&b, &f) {
                    Ok(rows) => batch = rows.into_iter(),
                    Err(e) => return Some(Err(e)),
                }
            }
        }))
    }
}

fn column<'a, T: 'static>(b: &'a RecordBatch, name: &str) -> Result<&'a T, SweepError> {
    b.column_by_name(name)
        .and_then(|c| c.as_any().downcast_ref::<T>())
        .ok_or_else(|| bad(format!("column `{name}` is missing or of another type")))
}

fn opt_f64(a: &Float64Array, i: usize) -> Option<f64> {
    a.is_valid(i).then(|| a.value(i))
}

fn opt_u64(a: &UInt64Array, i: usize) -> Option<u64> {
    a.is_valid(i).then(|| a.value(i))
}

fn opt_str(a: &StringArray, i: usize) -> Option<String> {
    a.is_valid(i).then(|| a.value(i).to_owned())
}

fn usize_of(v: u64, what: &str) -> Result<usize, SweepError> {
    usize::try_from(v).map_err(|_| bad(format!("{what} = {v} does not fit this machine")))
}

/// The evaluations of one batch of family `f`.
fn decode(b: &RecordBatch, f: &ColumnarFamily) -> Result<Vec<Evaluation>, SweepError> {
    let n = b.num_rows();
    let fam: &StringArray = column(b, "family")?;
    let index: &UInt64Array = column(b, "index")?;
    let params: Vec<(&String, &Float64Array)> = f
        .parameters
        .iter()
        .map(|(p, _)| column(b, p).map(|c| (p, c)))
        .collect::<Result<_, _>>()?;
    let t: &Float64Array = column(b, "alignment_time_s")?;
    let rate: &Float64Array = column(b, "max_rate")?;
    let acc: &Float64Array = column(b, "max_acceleration")?;
    let feasible: &BooleanArray = column(b, "feasible")?;
    let error: &StringArray = column(b, "error")?;
    let violations: &ListArray = column(b, "violations")?;
    let structs = violations
        .values()
        .as_any()
        .downcast_ref::<StructArray>()
        .ok_or_else(|| bad("column `violations` is not a list of structs"))?;
    let sub = |name: &str| {
        structs
            .column_by_name(name)
            .ok_or_else(|| bad(format!("violations have no `{name}`")))
    };
    let v_constraint = sub("constraint")?
        .as_any()
        .downcast_ref::<StringArray>()
        .ok_or_else(|| bad("violations' `constraint` is not text"))?;
    let v_reason = sub("reason")?
        .as_any()
        .downcast_ref::<StringArray>()
        .ok_or_else(|| bad("violations' `reason` is not text"))?;
    let v_f = |name: &str| -> Result<&Float64Array, SweepError> {
        sub(name)?
            .as_any()
            .downcast_ref::<Float64Array>()
            .ok_or_else(|| bad(format!("violations' `{name}` is not float64")))
    };
    let (v_limit, v_value, v_excess) = (v_f("limit")?, v_f("value")?, v_f("excess")?);
    enum Col<'a> {
        F(&'a Float64Array),
        U(&'a UInt64Array),
    }
    let objectives: Vec<Col<'_>> = OBJECTIVE_COLUMNS
        .iter()
        .map(|(name, _, count)| {
            Ok(if *count {
                Col::U(column(b, name)?)
            } else {
                Col::F(column(b, name)?)
            })
        })
        .collect::<Result<_, SweepError>>()?;
    let fo = |k: usize, i: usize| match objectives[k] {
        Col::F(a) => opt_f64(a, i),
        Col::U(_) => None,
    };
    let uo = |k: usize, i: usize| match objectives[k] {
        Col::U(a) => opt_u64(a, i),
        Col::F(_) => None,
    };
    let offsets = violations.value_offsets();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        if fam.value(i) != f.name {
            return Err(bad(format!(
                "a row of family {:?} among the rows of family {:?}",
                fam.value(i),
                f.name
            )));
        }
        let parameters = params
            .iter()
            .map(|(p, c)| {
                opt_f64(c, i)
                    .map(|value| NamedValue {
                        name: (*p).clone(),
                        value,
                    })
                    .ok_or_else(|| bad(format!("parameter `{p}` is null in family {}", f.name)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let (a, z) = (offsets[i] as usize, offsets[i + 1] as usize);
        let violations = (a..z)
            .map(|k| Violation {
                constraint: v_constraint.value(k).to_owned(),
                limit: opt_f64(v_limit, k),
                value: opt_f64(v_value, k),
                excess: opt_f64(v_excess, k),
                reason: v_reason.value(k).to_owned(),
            })
            .collect();
        let objectives = match fo(0, i) {
            None => None,
            Some(final_time_s) => Some(Objectives {
                final_time_s,
                samples: usize_of(
                    uo(1, i).ok_or_else(|| bad("`samples` is null beside a final time"))?,
                    "samples",
                )?,
                phi_x_bound: fo(2, i),
                phi_y_bound: fo(3, i),
                phi_z_bound: fo(4, i),
                phi_y_initial_bound: fo(5, i),
                phi_y_characteristic: fo(6, i),
                phi_y_variance_reduction: fo(7, i),
                d_optimality: fo(8, i),
                a_optimality: fo(9, i),
                e_optimality: fo(10, i),
                som_min_singular_value: fo(11, i),
                som_condition_number: fo(12, i),
                som_rank: uo(13, i).map(|r| usize_of(r, "som_rank")).transpose()?,
                target_bound: fo(14, i),
            }),
        };
        out.push(Evaluation {
            index: opt_u64(index, i)
                .map(|v| usize_of(v, "index"))
                .transpose()?,
            parameters,
            alignment_time_s: opt_f64(t, i),
            max_rate: opt_f64(rate, i),
            max_acceleration: opt_f64(acc, i),
            feasible: feasible.value(i),
            violations,
            error: opt_str(error, i),
            objectives,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::{SweepDefinition, evaluate_shard};

    fn definition() -> SweepDefinition {
        use crate::{Family, ObjectiveKind, ParamRange, Search};
        use alignlab_model::units::{DEG_PER_S, DEG_PER_S2};
        // Rates past the 1.5 °/s limit: feasible and infeasible profiles.
        let mut def = SweepDefinition::new(
            Family::ramp(),
            Search::Grid {
                ranges: vec![
                    ParamRange::new("initial_rate", 0.3 * DEG_PER_S, 2.0 * DEG_PER_S, 4),
                    ParamRange::new("acceleration", 0.0, 0.006 * DEG_PER_S2, 3),
                ],
            },
        );
        def.settings.compute = vec![ObjectiveKind::PhiYBound, ObjectiveKind::DOptimality];
        def
    }

    /// More than a batch of evaluations: the sweep's, repeated with new indices, and one
    /// with every objective set (a NaN with a payload among them) and an error.
    fn evaluations(def: &SweepDefinition) -> Vec<Evaluation> {
        let r = evaluate_shard(def, crate::ShardSpec::whole(), None).unwrap();
        let mut all: Vec<Evaluation> = (0..BATCH_ROWS + 100)
            .map(|k| {
                let mut e = r.evaluations[k % r.evaluations.len()].clone();
                e.index = Some(k);
                e
            })
            .collect();
        let full = &mut all[7];
        full.error = Some("an error, \"quoted\"".into());
        full.objectives = Some(Objectives {
            final_time_s: 360.0,
            samples: 361,
            phi_x_bound: Some(1e-6),
            phi_y_bound: Some(f64::from_bits(0x7ff8_0000_0000_1234)),
            phi_z_bound: Some(-0.0),
            phi_y_initial_bound: Some(f64::INFINITY),
            phi_y_characteristic: Some(0.1 + 0.2),
            phi_y_variance_reduction: Some(0.5),
            d_optimality: Some(-3.0),
            a_optimality: Some(f64::MIN_POSITIVE / 2.0),
            e_optimality: Some(1e300),
            som_min_singular_value: Some(2.0),
            som_condition_number: None,
            som_rank: Some(11),
            target_bound: Some(7.0),
        });
        all
    }

    /// Every float of an evaluation, as bits (NaN payloads and signed zeros included).
    fn bits(e: &Evaluation) -> Vec<Option<u64>> {
        let mut v: Vec<Option<u64>> = e
            .parameters
            .iter()
            .map(|p| Some(p.value.to_bits()))
            .collect();
        for x in [e.alignment_time_s, e.max_rate, e.max_acceleration] {
            v.push(x.map(f64::to_bits));
        }
        for w in &e.violations {
            for x in [w.limit, w.value, w.excess] {
                v.push(x.map(f64::to_bits));
            }
        }
        if let Some(o) = &e.objectives {
            for c in objective_cells(Some(o)) {
                v.push(match c {
                    Cell::F(x) => x.map(f64::to_bits),
                    Cell::U(x) => x,
                });
            }
        }
        v
    }

    #[test]
    fn round_trip_is_bit_identical_and_the_schema_names_units() {
        let def = definition();
        let r = evaluations(&def);
        assert!(r.iter().any(|e| e.feasible));
        assert!(r.iter().any(|e| !e.violations.is_empty()));
        let specs = def.family.parameters();
        let fams = vec![
            ColumnarFamily::new("a", &specs, r.len()),
            ColumnarFamily::new("b", &specs[..0], 0),
            ColumnarFamily::new("c", &specs, 3),
        ];
        let mut w = ColumnarWriter::new(Vec::new(), fams.clone(), "{\"h\":1}").unwrap();
        for e in &r {
            w.push(0, e.clone()).unwrap();
        }
        for e in &r[..3] {
            w.push(2, e.clone()).unwrap();
        }
        let bytes = w.finish().unwrap();
        assert!(is_columnar(&bytes));
        let mut rd = ColumnarReader::open(std::io::Cursor::new(bytes.clone())).unwrap();
        assert_eq!(rd.header(), "{\"h\":1}");
        assert_eq!(rd.families(), &fams[..]);
        let back: Vec<Evaluation> = rd
            .evaluations(0)
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(back.len(), r.len());
        for (a, b) in back.iter().zip(&r) {
            // Bit for bit: every float's bits, and the rest.
            assert_eq!(bits(a), bits(b));
            assert_eq!(
                serde_json::to_string(a).unwrap(),
                serde_json::to_string(b).unwrap()
            );
        }
        assert_eq!(rd.evaluations(1).unwrap().count(), 0);
        let c: Vec<Evaluation> = rd
            .evaluations(2)
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(c, r[..3]);
        // The schema: column names and units.
        let file =
            arrow_ipc::reader::FileReader::try_new(std::io::Cursor::new(bytes.clone()), None)
                .unwrap();
        let schema = file.schema();
        let unit = |c: &str| {
            schema
                .field_with_name(c)
                .unwrap()
                .metadata()
                .get("unit")
                .cloned()
        };
        assert_eq!(unit("alignment_time_s").as_deref(), Some("s"));
        assert_eq!(unit("max_rate").as_deref(), Some("rad/s"));
        assert_eq!(unit("phi_y_bound").as_deref(), Some("rad"));
        for s in &specs {
            assert_eq!(unit(&s.name).as_deref(), Some(s.unit.as_str()));
        }
        assert_eq!(
            schema.field_with_name("final_time_s").unwrap().data_type(),
            &DataType::Float64
        );
        // A truncated file is refused at open.
        let cut = &bytes[..bytes.len() - 20];
        assert!(ColumnarReader::open(std::io::Cursor::new(cut.to_vec())).is_err());
    }

    #[test]
    fn writer_refuses_rows_out_of_layout() {
        let def = definition();
        let r = evaluate_shard(&def, crate::ShardSpec::new(1, 6).unwrap(), None).unwrap();
        let specs = def.family.parameters();
        let mut w =
            ColumnarWriter::new(Vec::new(), vec![ColumnarFamily::new("a", &specs, 1)], "").unwrap();
        w.push(0, r.evaluations[0].clone()).unwrap();
        assert!(w.push(0, r.evaluations[0].clone()).is_err());
        let w =
            ColumnarWriter::new(Vec::new(), vec![ColumnarFamily::new("a", &specs, 2)], "").unwrap();
        assert!(w.finish().is_err(), "a family short of its rows");
        let mut w = ColumnarWriter::new(
            Vec::new(),
            vec![ColumnarFamily::new("a", &specs[..1], 1)],
            "",
        )
        .unwrap();
        assert!(
            w.push(0, r.evaluations[0].clone()).is_err(),
            "other parameters"
        );
    }
}
