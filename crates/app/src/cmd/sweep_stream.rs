//! What `alignlab sweep` does with each evaluation as it streams by: the row of
//! `sweep_evaluations.csv` (`--csv DIR`), and the binary's own summaries of it (infeasible
//! counts, the best profile in scheme II's envelope, the points of the time-versus-bound
//! scatter). Nothing here holds more than the summaries, so a sweep of 10⁶ profiles needs
//! the memory of its summaries, not of its evaluations.

use super::sweep::{SCHEME_II_RATE_DEG_S, SCHEME_II_TIME_S, bound_arcsec, param_field, reasons};
use crate::csv::{field, number};
use crate::load::BadInput;
use alignlab_model::units::{DEG_PER_S, DEG_PER_S2};
use alignlab_sweep::{Constraints, Evaluation, Objectives, SweepDefinition};
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The file of every evaluated profile.
pub const EVALUATIONS_CSV: &str = "sweep_evaluations.csv";
/// Its data dictionary: one row per column of [`EVALUATIONS_CSV`].
pub const COLUMNS_CSV: &str = "sweep_columns.csv";

/// The parameter columns of the families (union in file order; a family leaves the others
/// empty).
pub fn parameter_columns<'a>(defs: impl IntoIterator<Item = &'a SweepDefinition>) -> Vec<String> {
    let mut cols: Vec<String> = Vec::new();
    for d in defs {
        for s in d.family.parameters() {
            let (col, _, _) = param_field(&s.name, 0.0);
            if !cols.contains(&col) {
                cols.push(col);
            }
        }
    }
    cols
}

/// `(column, unit, meaning)` of every column of [`EVALUATIONS_CSV`].
pub fn dictionary(params: &[String]) -> Vec<(String, String, String)> {
    let row = |c: &str, u: &str, m: &str| (c.to_owned(), u.to_owned(), m.to_owned());
    let mut d = vec![
        row("family", "", "the family's name in the analysis file"),
        row(
            "source",
            "",
            "candidate (grid or Latin-hypercube point) or refined (Nelder-Mead result)",
        ),
        row(
            "index",
            "",
            "candidate index (0-based; a refinement gives the candidate it started from)",
        ),
    ];
    for p in params {
        let unit = if p.ends_with("_deg_s2") {
            "deg/s^2"
        } else if p.ends_with("_deg_s") {
            "deg/s"
        } else if p.ends_with("_deg") {
            "deg"
        } else if p.ends_with("_s") {
            "s"
        } else {
            "1"
        };
        d.push(row(
            p,
            unit,
            "family parameter (empty for families without it)",
        ));
    }
    d.extend([
        row(
            "alignment_time_s",
            "s",
            "alignment time T (the profile's end)",
        ),
        row("max_rate_deg_s", "deg/s", "max |ω| on [0, T]"),
        row(
            "max_acceleration_deg_s2",
            "deg/s^2",
            "max |dω/dt| on [0, T]",
        ),
        row("feasible", "", "true if every limit holds"),
        row(
            "reason",
            "",
            "the violated limits and evaluation errors (empty when feasible)",
        ),
    ]);
    for q in &Objectives::COLUMNS {
        d.push(row(
            &q.column(),
            q.column_unit(),
            &format!("{}; empty when infeasible or not computed", q.meaning),
        ));
    }
    d
}

/// `sweep_evaluations.csv` written row by row into a staged folder as the sweep runs, or
/// its lines told to the observer ([`crate::observe::row`]).
#[derive(Debug)]
pub struct CsvStream {
    params: Vec<String>,
    /// The file (`None`: the observer hears the lines).
    out: Option<std::io::BufWriter<std::fs::File>>,
    path: PathBuf,
    line: String,
}

impl CsvStream {
    /// Create the file in `staging` and write its header.
    ///
    /// # Errors
    /// The file cannot be created or written.
    pub fn new(staging: &Path, params: Vec<String>) -> anyhow::Result<Self> {
        let path = staging.join(EVALUATIONS_CSV);
        let file = std::fs::File::create(&path)
            .map_err(|e| BadInput(format!("--csv: cannot write {}: {e}", path.display())))?;
        let s = Self {
            params,
            out: Some(std::io::BufWriter::with_capacity(1 << 16, file)),
            path,
            line: String::new(),
        };
        s.header()
    }

    /// The same lines (header first), told to the observer as the sweep runs; no file.
    ///
    /// # Errors
    /// None in practice (the observer takes every line).
    pub fn to_observer(params: Vec<String>) -> anyhow::Result<Self> {
        Self {
            params,
            out: None,
            path: PathBuf::new(),
            line: String::new(),
        }
        .header()
    }

    fn header(mut self) -> anyhow::Result<Self> {
        let s = &mut self;
        let mut h = String::from("family,source,index,");
        for p in &s.params {
            let _ = write!(h, "{p},");
        }
        h.push_str("alignment_time_s,max_rate_deg_s,max_acceleration_deg_s2,feasible,reason");
        for q in &Objectives::COLUMNS {
            let _ = write!(h, ",{}", q.column());
        }
        h.push('\n');
        s.write(&h)?;
        Ok(self)
    }

    fn write(&mut self, text: &str) -> anyhow::Result<()> {
        match &mut self.out {
            Some(out) => out
                .write_all(text.as_bytes())
                .map_err(|e| anyhow::anyhow!("--csv: cannot write {}: {e}", self.path.display())),
            None => {
                crate::observe::row(text.strip_suffix('\n').unwrap_or(text));
                Ok(())
            }
        }
    }

    /// One row.
    ///
    /// # Errors
    /// The file cannot be written (a full disk).
    pub fn row(&mut self, family: &str, source: &str, e: &Evaluation) -> anyhow::Result<()> {
        let mut s = std::mem::take(&mut self.line);
        s.clear();
        let opt = |s: &mut String, v: Option<f64>| {
            if let Some(v) = v.filter(|v| v.is_finite()) {
                number(s, v);
            }
        };
        let _ = write!(s, "{},{source},", field(family));
        if let Some(i) = e.index {
            let _ = write!(s, "{i}");
        }
        s.push(',');
        for col in &self.params {
            let v = e.parameters.iter().find_map(|p| {
                let (c, v, _) = param_field(&p.name, p.value);
                (&c == col).then_some(v)
            });
            opt(&mut s, v);
            s.push(',');
        }
        opt(&mut s, e.alignment_time_s);
        s.push(',');
        opt(&mut s, e.max_rate.map(|v| v / DEG_PER_S));
        s.push(',');
        opt(&mut s, e.max_acceleration.map(|v| v / DEG_PER_S2));
        let _ = write!(s, ",{},{}", e.feasible, field(&reasons(e)));
        for q in &Objectives::COLUMNS {
            s.push(',');
            opt(&mut s, e.objectives.as_ref().and_then(|o| q.field_value(o)));
        }
        s.push('\n');
        let r = self.write(&s);
        self.line = s;
        r
    }

    /// Flush the file and write the data dictionary beside it.
    ///
    /// # Errors
    /// A file cannot be written.
    pub fn finish(mut self) -> anyhow::Result<()> {
        let Some(out) = &mut self.out else {
            return Ok(());
        };
        out.flush()
            .map_err(|e| anyhow::anyhow!("--csv: cannot write {}: {e}", self.path.display()))?;
        let dir = self.path.parent().unwrap_or(Path::new("."));
        let mut d = crate::csv::Csv::new(COLUMNS_CSV, &["column", "unit", "meaning"]);
        for (c, u, m) in dictionary(&self.params) {
            use crate::csv::Cell::Text;
            d.row(&[Text(&c), Text(&u), Text(&m)]);
        }
        crate::csv::write_into(dir, dir, std::slice::from_ref(&d))?;
        Ok(())
    }
}

/// Feasible points kept for the time-versus-bound scatter of one family before it is
/// thinned to one point per cell of [`SCATTER_CELLS`] × [`SCATTER_CELLS`] (time × log
/// bound): a figure cannot show more, and the SVG stays readable.
pub const SCATTER_KEEP: usize = 20_000;
/// Cells per axis of the thinned scatter (finer than the figure's pixels).
pub const SCATTER_CELLS: f64 = 2000.0;

/// The binary's summaries of one family's evaluations, built as they stream by.
#[derive(Debug, Default, Clone)]
pub struct FamilyStats {
    /// Infeasible candidates per violated limit (and `error`).
    pub infeasible: BTreeMap<String, usize>,
    /// The best evaluated profile (candidates, then refinements) in the like-for-like
    /// envelope ([`like_for_like`]).
    pub within: Option<Evaluation>,
    /// (T in s, φy bound in ″) of the feasible candidates, thinned past [`SCATTER_KEEP`].
    pub scatter: Vec<(f64, f64)>,
    /// Whether `scatter` was thinned, and how many feasible points it stands for.
    pub scatter_thinned: Option<usize>,
    cells: HashSet<(i64, i64)>,
    max_time_s: f64,
    /// The like-for-like envelope: (time, s; rate, rad/s).
    envelope: (f64, f64),
}

/// The like-for-like envelope under `c`: scheme II's own (one alignment of at most 360 s at
/// up to 1.5 °/s), within the sweep's limits where they are tighter — (time s, rate °/s).
#[must_use]
pub fn like_for_like(c: &Constraints) -> (f64, f64) {
    (
        SCHEME_II_TIME_S.min(c.max_time_s),
        SCHEME_II_RATE_DEG_S.min(c.max_rate / DEG_PER_S),
    )
}

impl FamilyStats {
    /// Empty summaries for a family swept under `c`.
    pub fn new(c: &Constraints) -> Self {
        let (t, w) = like_for_like(c);
        Self {
            max_time_s: c.max_time_s,
            envelope: (t, w * DEG_PER_S),
            ..Self::default()
        }
    }

    /// Whether `e` is in the like-for-like envelope (time and rate limits, with slack).
    fn within_envelope(&self, e: &Evaluation) -> bool {
        const SLACK: f64 = 1e-6;
        let (t_max, w_max) = self.envelope;
        e.feasible
            && e.alignment_time_s
                .is_some_and(|t| t <= t_max * (1.0 + SLACK))
            && e.max_rate.is_some_and(|w| w <= w_max * (1.0 + SLACK))
    }

    /// A candidate.
    pub fn candidate(&mut self, e: &Evaluation) {
        for v in &e.violations {
            *self.infeasible.entry(v.constraint.clone()).or_default() += 1;
        }
        if e.error.is_some() {
            *self.infeasible.entry("error".into()).or_default() += 1;
        }
        self.envelope(e);
        if e.feasible
            && let Some(t) = e.alignment_time_s
        {
            self.scatter_point(t, bound_arcsec(e));
        }
    }

    /// A refinement's result (after the candidates).
    pub fn refined(&mut self, e: &Evaluation) {
        self.envelope(e);
    }

    fn envelope(&mut self, e: &Evaluation) {
        let b = bound_arcsec(e);
        if self.within_envelope(e)
            && b.is_finite()
            && self.within.as_ref().is_none_or(|x| b < bound_arcsec(x))
        {
            self.within = Some(e.clone());
        }
    }

    fn cell(&self, t: f64, b: f64) -> (i64, i64) {
        // Time over [0, max time], log₁₀ bound over 10 decades per SCATTER_CELLS cells.
        let ct = (t / self.max_time_s.max(1.0) * SCATTER_CELLS).floor() as i64;
        let cb = (b.log10() * SCATTER_CELLS / 10.0).floor() as i64;
        (ct, cb)
    }

    fn scatter_point(&mut self, t: f64, b: f64) {
        match &mut self.scatter_thinned {
            None if self.scatter.len() < SCATTER_KEEP => self.scatter.push((t, b)),
            None => {
                // Every point so far, then this one, counted by thinned_point.
                let all = std::mem::take(&mut self.scatter);
                self.scatter_thinned = Some(0);
                for (t, b) in all {
                    self.thinned_point(t, b);
                }
                self.thinned_point(t, b);
            }
            Some(_) => self.thinned_point(t, b),
        }
    }

    fn thinned_point(&mut self, t: f64, b: f64) {
        if let Some(n) = self.scatter_thinned.as_mut() {
            *n += 1;
        }
        let c = self.cell(t, b);
        if self.cells.insert(c) {
            self.scatter.push((t, b));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scatter_is_thinned_past_its_limit_and_counts_every_point() {
        let mut s = FamilyStats::new(&Constraints::default());
        for i in 0..(SCATTER_KEEP + 5000) {
            // Many points on few cells: 100 times, 10 bounds.
            let t = 100.0 + (i % 100) as f64;
            let b = 1.0 + (i % 10) as f64 * 0.5;
            s.scatter_point(t, b);
        }
        assert_eq!(s.scatter_thinned, Some(SCATTER_KEEP + 5000));
        assert!(s.scatter.len() <= 1000, "{}", s.scatter.len());
        let mut small = FamilyStats::new(&Constraints::default());
        for i in 0..100 {
            small.scatter_point(f64::from(i), 1.0);
        }
        assert_eq!((small.scatter.len(), small.scatter_thinned), (100, None));
    }

    #[test]
    fn dictionary_names_every_column_of_the_header() {
        let params = vec!["initial_rate_deg_s".to_owned(), "dwell_s".to_owned()];
        let dir = std::env::temp_dir().join(format!("alignlab-dict-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let s = CsvStream::new(&dir, params.clone()).unwrap();
        s.finish().unwrap();
        let text = std::fs::read_to_string(dir.join(EVALUATIONS_CSV)).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let d = dictionary(&params);
        assert_eq!(
            header,
            d.iter().map(|(c, _, _)| c.as_str()).collect::<Vec<_>>()
        );
        let dict = std::fs::read_to_string(dir.join(COLUMNS_CSV)).unwrap();
        assert_eq!(dict.lines().count(), header.len() + 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

// ---------------------------------------------------------------------------------------
// Shard files: written and read one evaluation at a time.

use super::sweep::Bar;
use alignlab_scenario::SweepScenario;
use alignlab_scenario::sweep::LensSpec;
use alignlab_sweep::{EvaluationStream, Retention, ShardSpec, SweepAccumulator};
use serde::de::{DeserializeSeed, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeSeq, SerializeStruct};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::cell::RefCell;

/// What the writer of a shard file shares between its parts.
struct ShardWriter<'a, 'c> {
    bar: &'a Bar,
    csv: RefCell<Option<&'c mut CsvStream>>,
    error: RefCell<Option<anyhow::Error>>,
    before: std::cell::Cell<usize>,
}

struct ShardOut<'a, 'c> {
    scenario: &'a SweepScenario,
    scenario_json: serde_json::Value,
    shard: ShardSpec,
    w: &'a ShardWriter<'a, 'c>,
}

struct FamiliesOut<'a, 'c>(&'a ShardOut<'a, 'c>);
struct FamilyOut<'a, 'c>(&'a ShardOut<'a, 'c>, usize);
struct ShardResultOut<'a, 'c>(&'a ShardOut<'a, 'c>, usize);
struct EvaluationsOut<'a, 'c, 's>(
    &'a ShardOut<'a, 'c>,
    usize,
    RefCell<Option<EvaluationStream<'s>>>,
);

impl Serialize for ShardOut<'_, '_> {
    // The fields of `ShardFile`, in its order.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("ShardFile", 7)?;
        st.serialize_field("analysis", "sweep_shard")?;
        st.serialize_field("alignlab_version", super::VERSION)?;
        st.serialize_field("title", &self.scenario.title)?;
        st.serialize_field("scenario", &self.scenario_json)?;
        st.serialize_field("shard", &self.shard)?;
        st.serialize_field("lens", &self.scenario.lens)?;
        st.serialize_field("families", &FamiliesOut(self))?;
        st.end()
    }
}

impl Serialize for FamiliesOut<'_, '_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let n = self.0.scenario.families.len();
        let mut seq = s.serialize_seq(Some(n))?;
        for k in 0..n {
            seq.serialize_element(&FamilyOut(self.0, k))?;
        }
        seq.end()
    }
}

impl Serialize for FamilyOut<'_, '_> {
    // The fields of `ShardFamily`.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let f = &self.0.scenario.families[self.1];
        let mut st = s.serialize_struct("ShardFamily", 3)?;
        st.serialize_field("name", &f.name)?;
        st.serialize_field("definition", &f.definition)?;
        st.serialize_field("shard", &ShardResultOut(self.0, self.1))?;
        st.end()
    }
}

impl Serialize for ShardResultOut<'_, '_> {
    // The fields of `ShardResult`, the evaluations computed as they are written.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::Error as _;
        let out = self.0;
        let f = &out.scenario.families[self.1];
        let w = out.w;
        w.bar.candidates(&f.name, w.before.get());
        let cb = |done: usize, _: usize| w.bar.candidate_done(done);
        let stream = EvaluationStream::new(&f.definition, out.shard, Some(&cb)).map_err(|e| {
            let msg = format!("sweep family {:?}: {e}", f.name);
            *w.error.borrow_mut() = Some(BadInput(msg.clone()).into());
            S::Error::custom(msg)
        })?;
        let (total, start) = (stream.total_candidates(), stream.range().start);
        w.before.set(w.before.get() + total);
        let mut st = s.serialize_struct("ShardResult", 5)?;
        st.serialize_field("fingerprint", &f.definition.fingerprint())?;
        st.serialize_field("shard", &out.shard)?;
        st.serialize_field("total_candidates", &total)?;
        st.serialize_field("start", &start)?;
        st.serialize_field(
            "evaluations",
            &EvaluationsOut(out, self.1, RefCell::new(Some(stream))),
        )?;
        st.end()
    }
}

impl Serialize for EvaluationsOut<'_, '_, '_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::Error as _;
        let Some(stream) = self.2.borrow_mut().take() else {
            return Err(S::Error::custom("a shard's evaluations written twice"));
        };
        let w = self.0.w;
        let name = &self.0.scenario.families[self.1].name;
        let mut seq = s.serialize_seq(Some(stream.len()))?;
        for e in stream {
            if let Some(c) = w.csv.borrow_mut().as_deref_mut()
                && let Err(err) = c.row(name, "candidate", &e)
            {
                let msg = err.to_string();
                *w.error.borrow_mut() = Some(err);
                return Err(S::Error::custom(msg));
            }
            seq.serialize_element(&e)?;
        }
        seq.end()
    }
}

/// `alignlab sweep FILE --shard I/N`: the shard file on standard output, each evaluation
/// written (and its CSV row) as it is computed, so memory is one batch of evaluations
/// whatever the shard's size. The bytes are those of `ShardFile` serialised whole.
///
/// # Errors
/// Sweep errors, a CSV or standard output that cannot be written ([`crate::observe::ClosedPipe`]
/// when the reader has gone).
pub fn write_shard(
    scenario: &SweepScenario,
    shard: ShardSpec,
    bar: &Bar,
    csv: Option<&mut CsvStream>,
) -> anyhow::Result<()> {
    let w = ShardWriter {
        bar,
        csv: RefCell::new(csv),
        error: RefCell::new(None),
        before: std::cell::Cell::new(0),
    };
    let out = ShardOut {
        scenario,
        scenario_json: serde_json::to_value(scenario)?,
        shard,
        w: &w,
    };
    let stdout = std::io::stdout();
    let r = write_shard_to(stdout.lock(), &out);
    if let Some(e) = w.error.borrow_mut().take() {
        return Err(e);
    }
    match r {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            Err(crate::observe::ClosedPipe.into())
        }
        Err(e) => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
    }
}

/// Records the kind of the last error of the writer it wraps (the Arrow writer's errors
/// are text).
struct Watched<W> {
    inner: W,
    kind: std::rc::Rc<std::cell::Cell<Option<std::io::ErrorKind>>>,
}

impl<W: std::io::Write> std::io::Write for Watched<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner
            .write(buf)
            .inspect_err(|e| self.kind.set(Some(e.kind())))
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner
            .flush()
            .inspect_err(|e| self.kind.set(Some(e.kind())))
    }
}

/// `alignlab sweep FILE --shard I/N --shard-format arrow`: the shard as an Arrow IPC file
/// ([`alignlab_sweep::columnar`]) into `to`, one record batch of evaluations at a time as
/// they are computed (and their CSV rows); the header (title, scenario, each family's
/// definition, fingerprint and place) is the JSON shard's without its evaluations.
///
/// # Errors
/// As [`write_shard`].
pub fn write_shard_arrow(
    scenario: &SweepScenario,
    shard: ShardSpec,
    bar: &Bar,
    mut csv: Option<&mut CsvStream>,
    to: impl std::io::Write,
) -> anyhow::Result<()> {
    use alignlab_sweep::columnar::{ColumnarFamily, ColumnarWriter};
    let cb = |done: usize, _: usize| bar.candidate_done(done);
    let mut streams = Vec::with_capacity(scenario.families.len());
    let mut layout = Vec::with_capacity(scenario.families.len());
    let mut header = Vec::with_capacity(scenario.families.len());
    for f in &scenario.families {
        let stream = EvaluationStream::new(&f.definition, shard, Some(&cb))
            .map_err(|e| BadInput(format!("sweep family {:?}: {e}", f.name)))?;
        layout.push(ColumnarFamily::new(
            &f.name,
            &f.definition.family.parameters(),
            stream.len(),
        ));
        header.push(ShardFamily {
            name: f.name.clone(),
            definition: f.definition.clone(),
            shard: alignlab_sweep::ShardResult {
                fingerprint: f.definition.fingerprint(),
                shard,
                total_candidates: stream.total_candidates(),
                start: stream.range().start,
                evaluations: Vec::new(),
            },
        });
        streams.push(stream);
    }
    let header = serde_json::to_string(&ShardFile {
        analysis: "sweep_shard".into(),
        alignlab_version: super::VERSION.into(),
        title: scenario.title.clone(),
        scenario: serde_json::to_value(scenario)?,
        shard,
        lens: scenario.lens.clone(),
        families: header,
    })?;
    let kind = std::rc::Rc::new(std::cell::Cell::new(None));
    let sink = std::io::BufWriter::with_capacity(
        1 << 16,
        Watched {
            inner: to,
            kind: kind.clone(),
        },
    );
    let written = (|| -> anyhow::Result<()> {
        let mut w = ColumnarWriter::new(sink, layout, &header)?;
        let mut before = 0;
        for (k, (stream, f)) in streams.into_iter().zip(&scenario.families).enumerate() {
            bar.candidates(&f.name, before);
            before += stream.total_candidates();
            for e in stream {
                if let Some(c) = csv.as_deref_mut() {
                    c.row(&f.name, "candidate", &e)?;
                }
                w.push(k, e)?;
            }
        }
        let mut sink = w.finish()?;
        std::io::Write::flush(&mut sink)?;
        Ok(())
    })();
    match (written, kind.get()) {
        (Ok(()), _) => Ok(()),
        (Err(_), Some(std::io::ErrorKind::BrokenPipe)) => Err(crate::observe::ClosedPipe.into()),
        (Err(e), Some(_)) => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
        (Err(e), None) => Err(e),
    }
}

/// The shard file `out` into `to`, pretty-printed as `serde_json::to_string_pretty` would,
/// and a newline.
fn write_shard_to(to: impl std::io::Write, out: &ShardOut<'_, '_>) -> std::io::Result<()> {
    let mut sink = std::io::BufWriter::with_capacity(1 << 16, to);
    serde_json::to_writer_pretty(&mut sink, out)
        .map_err(|e| match e.io_error_kind() {
            Some(kind) => std::io::Error::from(kind),
            None => std::io::Error::other(e),
        })
        .and_then(|()| sink.write_all(b"\n"))
        .and_then(|()| sink.flush())
}

/// A shard file without its evaluations (counted, not kept): what the merge checks first.
#[derive(Debug, Deserialize)]
pub struct ShardHeader {
    /// Always "sweep_shard".
    pub analysis: String,
    /// The analysis title.
    pub title: String,
    /// The resolved scenario.
    #[serde(default)]
    pub scenario: serde_json::Value,
    /// The lens study to run after the merge.
    pub lens: Option<LensSpec>,
    /// Each family's definition and shard header.
    pub families: Vec<FamilyHeader>,
    /// The file's format.
    #[serde(skip)]
    pub format: ShardFormat,
}

/// One family of a [`ShardHeader`].
#[derive(Debug, Deserialize)]
pub struct FamilyHeader {
    /// The family's label.
    pub name: String,
    /// The whole sweep's definition.
    pub definition: SweepDefinition,
    /// The shard's numbers.
    pub shard: ShardResultHeader,
}

/// A `ShardResult` without its evaluations.
#[derive(Debug, Deserialize)]
pub struct ShardResultHeader {
    /// The definition's fingerprint.
    pub fingerprint: String,
    /// Which shard.
    pub shard: ShardSpec,
    /// Candidates of the whole sweep.
    pub total_candidates: usize,
    /// Index of the shard's first candidate.
    pub start: usize,
    /// How many evaluations the shard holds.
    #[serde(rename = "evaluations", deserialize_with = "count")]
    pub count: usize,
}

fn count<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
    struct Count;
    impl<'de> Visitor<'de> for Count {
        type Value = usize;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a list of evaluations")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<usize, A::Error> {
            let mut n = 0;
            while seq.next_element::<IgnoredAny>()?.is_some() {
                n += 1;
            }
            Ok(n)
        }
    }
    d.deserialize_seq(Count)
}

fn reader(path: &Path) -> anyhow::Result<std::io::BufReader<std::fs::File>> {
    let f = std::fs::File::open(path)
        .map_err(|e| BadInput(format!("cannot read {}: {e}", path.display())))?;
    Ok(std::io::BufReader::with_capacity(1 << 16, f))
}

/// The format of a shard file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShardFormat {
    /// The shard document, pretty-printed JSON.
    #[default]
    Json,
    /// An Arrow IPC file ([`alignlab_sweep::columnar`]).
    Arrow,
}

impl ShardFormat {
    /// `json` or `arrow`, as `--shard-format` takes it.
    ///
    /// # Errors
    /// Anything else, naming `--shard-format`.
    pub fn parse(s: &str) -> anyhow::Result<Self> {
        match s {
            "json" => Ok(Self::Json),
            "arrow" => Ok(Self::Arrow),
            _ => Err(BadInput(format!(
                "--shard-format = {s:?}: expected arrow (compact, columnar) or json"
            ))
            .into()),
        }
    }

    /// The shard file's extension (and the format's name).
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            Self::Json => "json",
            Self::Arrow => "arrow",
        }
    }
}

/// Whether the file at `path` starts as an Arrow IPC file.
fn is_arrow(path: &Path) -> anyhow::Result<bool> {
    use std::io::Read as _;
    let mut f = std::fs::File::open(path)
        .map_err(|e| BadInput(format!("cannot read {}: {e}", path.display())))?;
    let mut start = [0u8; 6];
    let mut n = 0;
    while n < start.len() {
        match f.read(&mut start[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(BadInput(format!("cannot read {}: {e}", path.display())).into()),
        }
    }
    Ok(alignlab_sweep::columnar::is_columnar(&start[..n]))
}

fn columnar_reader(
    path: &Path,
) -> anyhow::Result<alignlab_sweep::columnar::ColumnarReader<std::io::BufReader<std::fs::File>>> {
    alignlab_sweep::columnar::ColumnarReader::open(reader(path)?).map_err(|e| {
        BadInput(format!(
            "{}: not a shard of `alignlab sweep --shard I/N` ({e})",
            path.display()
        ))
        .into()
    })
}

/// The header of the shard file at `path`, JSON or Arrow.
fn read_header(path: &Path) -> anyhow::Result<ShardHeader> {
    if !is_arrow(path)? {
        let mut de = serde_json::Deserializer::from_reader(reader(path)?);
        return ShardHeader::deserialize(&mut de)
            .and_then(|f| de.end().map(|()| f))
            .map_err(|e| not_a_shard(path, &e));
    }
    let rd = columnar_reader(path)?;
    let mut h: ShardHeader =
        serde_json::from_str(rd.header()).map_err(|e| not_a_shard(path, &e))?;
    let layout = rd.families();
    if layout.len() != h.families.len()
        || layout
            .iter()
            .zip(&h.families)
            .any(|(l, f)| l.name != f.name)
    {
        return Err(BadInput(format!(
            "{}: not a shard of `alignlab sweep --shard I/N` (its columns hold other families than its header names)",
            path.display()
        ))
        .into());
    }
    for (f, l) in h.families.iter_mut().zip(layout) {
        f.shard.count = l.rows;
    }
    h.format = ShardFormat::Arrow;
    Ok(h)
}

fn not_a_shard(path: &Path, e: &serde_json::Error) -> anyhow::Error {
    BadInput(format!(
        "{}: not a shard of `alignlab sweep --shard I/N` ({e})",
        path.display()
    ))
    .into()
}

/// Read every shard file's header (one pass, evaluations counted, not kept) and check that
/// they are shards of one sweep.
///
/// # Errors
/// Unreadable or foreign files, shards of different sweeps, no files.
pub fn shard_headers(paths: &[PathBuf]) -> anyhow::Result<Vec<(PathBuf, ShardHeader)>> {
    let mut files: Vec<(PathBuf, ShardHeader)> = Vec::with_capacity(paths.len());
    for p in paths {
        let f = read_header(p)?;
        if f.analysis != "sweep_shard" {
            return Err(BadInput(format!(
                "{}: analysis = {:?}, expected \"sweep_shard\"",
                p.display(),
                f.analysis
            ))
            .into());
        }
        if f.families.is_empty() {
            return Err(BadInput(format!(
                "{}: families = []: a shard holds at least one family",
                p.display()
            ))
            .into());
        }
        files.push((p.clone(), f));
    }
    let Some((first_path, first)) = files.first() else {
        return Err(BadInput("sweep merge: no shard files given".into()).into());
    };
    for (path, f) in &files[1..] {
        if let Some(difference) = header_difference(first, f) {
            return Err(BadInput(format!(
                "cannot merge shards of different sweeps: {} is not a shard of the sweep of {}: {difference}",
                path.display(),
                first_path.display(),
            ))
            .into());
        }
    }
    Ok(files)
}

/// What differs between the sweeps of two shard headers, `None` when they are shards of one
/// sweep.
fn header_difference(a: &ShardHeader, b: &ShardHeader) -> Option<String> {
    if a.title != b.title {
        return Some(format!("title {:?} ≠ {:?}", b.title, a.title));
    }
    if a.lens != b.lens {
        return Some("the lens study differs (sweep.lens)".into());
    }
    if a.families.len() != b.families.len() {
        return Some(format!(
            "{} families ≠ {}",
            b.families.len(),
            a.families.len()
        ));
    }
    a.families
        .iter()
        .zip(&b.families)
        .enumerate()
        .find_map(|(i, (fa, fb))| {
            if fa.name != fb.name {
                Some(format!("family {i} is {:?} ≠ {:?}", fb.name, fa.name))
            } else if fa.definition != fb.definition {
                Some(format!(
                    "family {i} ({}) has another definition (fingerprint {} ≠ {})",
                    fa.name, fb.shard.fingerprint, fa.shard.fingerprint
                ))
            } else {
                None
            }
        })
}

/// Where the evaluations of one family of one shard file go.
struct Sink<'a> {
    family: usize,
    name: &'a str,
    shard: ShardSpec,
    acc: &'a mut SweepAccumulator,
    stats: &'a mut FamilyStats,
    csv: Option<&'a mut CsvStream>,
    error: Option<anyhow::Error>,
}

impl Sink<'_> {
    fn take(&mut self, e: Evaluation) -> anyhow::Result<()> {
        // Checked before it counts anywhere.
        let (stats, csv) = (&mut *self.stats, self.csv.as_deref_mut());
        let name = self.name;
        let row = e.clone();
        self.acc
            .push_checked(e, self.shard)
            .map_err(|err| BadInput(format!("sweep family {name:?}: {err}")))?;
        stats.candidate(&row);
        if let Some(c) = csv {
            c.row(name, "candidate", &row)?;
        }
        Ok(())
    }
}

/// Walks a shard file to `families[family].shard.evaluations`, skipping everything else.
struct FileSeed<'s, 'a>(&'s mut Sink<'a>);

impl<'de> DeserializeSeed<'de> for FileSeed<'_, '_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(Fields(self.0, Level::File))
    }
}

#[derive(Clone, Copy)]
enum Level {
    File,
    Family,
    Shard,
}

struct Fields<'s, 'a>(&'s mut Sink<'a>, Level);

impl<'de> Visitor<'de> for Fields<'_, '_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a shard file")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let sink = self.0;
        while let Some(key) = map.next_key::<String>()? {
            match (self.1, key.as_str()) {
                (Level::File, "families") => map.next_value_seed(FamiliesSeed(sink))?,
                (Level::Family, "shard") => map.next_value_seed(NestedSeed(sink, Level::Shard))?,
                (Level::Shard, "evaluations") => map.next_value_seed(EvaluationsSeed(sink))?,
                (Level::File | Level::Family | Level::Shard, _) => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        Ok(())
    }
}

struct NestedSeed<'s, 'a>(&'s mut Sink<'a>, Level);

impl<'de> DeserializeSeed<'de> for NestedSeed<'_, '_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(Fields(self.0, self.1))
    }
}

struct FamiliesSeed<'s, 'a>(&'s mut Sink<'a>);

impl<'de> DeserializeSeed<'de> for FamiliesSeed<'_, '_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for FamiliesSeed<'_, '_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a list of families")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let sink = self.0;
        let mut k = 0;
        loop {
            if k == sink.family {
                if seq
                    .next_element_seed(NestedSeed(sink, Level::Family))?
                    .is_none()
                {
                    break;
                }
            } else if seq.next_element::<IgnoredAny>()?.is_none() {
                break;
            }
            k += 1;
        }
        Ok(())
    }
}

struct EvaluationsSeed<'s, 'a>(&'s mut Sink<'a>);

impl<'de> DeserializeSeed<'de> for EvaluationsSeed<'_, '_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for EvaluationsSeed<'_, '_> {
    type Value = ();
    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a list of evaluations")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        use serde::de::Error as _;
        let sink = self.0;
        while let Some(e) = seq.next_element::<Evaluation>()? {
            if let Err(err) = sink.take(e) {
                let msg = err.to_string();
                sink.error = Some(err);
                return Err(A::Error::custom(msg));
            }
        }
        Ok(())
    }
}

/// Merge family `family` of the shard files: the files in candidate order, each read again
/// one evaluation at a time (checked, streamed to the CSV, summarised), so the merge holds
/// one evaluation and the summaries, not the shards. Reading family by family keeps the
/// CSV's rows in the unsharded order (each file is read once per family).
///
/// # Errors
/// Shards that do not tile the candidates, implausible evaluations, unreadable files.
pub fn merge_family(
    files: &[(PathBuf, ShardHeader)],
    family: usize,
    csv: Option<&mut CsvStream>,
) -> anyhow::Result<(SweepAccumulator, FamilyStats)> {
    let (_, first) = &files[0];
    let fam = &first.families[family];
    let wrap = |e: alignlab_sweep::SweepError| -> anyhow::Error {
        BadInput(format!("sweep family {:?}: {e}", fam.name)).into()
    };
    let ranking = Retention {
        ranking: first.lens.as_ref().is_some_and(|l| l.family == family),
        ..Retention::default()
    };
    let mut acc = SweepAccumulator::new(&fam.definition, ranking).map_err(wrap)?;
    for (_, f) in files {
        let h = &f.families[family].shard;
        acc.check_shard(&h.fingerprint, h.total_candidates, h.shard)
            .map_err(wrap)?;
    }
    let mut order: Vec<&(PathBuf, ShardHeader)> = files.iter().collect();
    order.sort_by_key(|(_, f)| {
        let h = &f.families[family].shard;
        (h.start, h.count)
    });
    let mut stats = FamilyStats::new(&fam.definition.constraints);
    let mut csv = csv;
    for (path, f) in order {
        let h = &f.families[family].shard;
        if h.count == 0 {
            continue;
        }
        acc.begin_shard(h.start, h.shard).map_err(wrap)?;
        let mut sink = Sink {
            family,
            name: &fam.name,
            shard: h.shard,
            acc: &mut acc,
            stats: &mut stats,
            csv: csv.as_deref_mut(),
            error: None,
        };
        if f.format == ShardFormat::Arrow {
            let mut rd = columnar_reader(path)?;
            let rows = rd.evaluations(family).map_err(|e| {
                BadInput(format!(
                    "{}: not a shard of `alignlab sweep --shard I/N` ({e})",
                    path.display()
                ))
            })?;
            for e in rows {
                let e = e.map_err(|e| {
                    BadInput(format!(
                        "{}: not a shard of `alignlab sweep --shard I/N` ({e})",
                        path.display()
                    ))
                })?;
                sink.take(e)?;
            }
            continue;
        }
        let mut de = serde_json::Deserializer::from_reader(reader(path)?);
        let r = FileSeed(&mut sink).deserialize(&mut de);
        if let Some(e) = sink.error.take() {
            return Err(e);
        }
        r.map_err(|e| not_a_shard(path, &e))?;
    }
    Ok((acc, stats))
}

/// The JSON document of `alignlab sweep --shard I/N` (SI units): what `merge` needs to
/// finish the sweep exactly as one unsharded run does.
#[derive(Debug, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ShardFile {
    /// Always "sweep_shard".
    pub analysis: String,
    /// The alignlab version that wrote the shard (empty in shards written before versions
    /// were recorded).
    #[serde(default)]
    pub alignlab_version: String,
    /// The analysis title.
    pub title: String,
    /// The resolved scenario (SI units), echoed by the merged result.
    #[serde(default)]
    #[schemars(with = "SweepScenario")]
    pub scenario: serde_json::Value,
    /// Which shard.
    pub shard: ShardSpec,
    /// The lens study to run after the merge.
    pub lens: Option<LensSpec>,
    /// Each family's definition and this shard's evaluations.
    pub families: Vec<ShardFamily>,
}

/// One family of a shard file.
#[derive(Debug, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ShardFamily {
    /// The family's label.
    pub name: String,
    /// The whole sweep's definition.
    pub definition: SweepDefinition,
    /// This shard's evaluations.
    pub shard: alignlab_sweep::ShardResult,
}

#[cfg(test)]
mod shard_tests {
    use super::*;
    use alignlab_sweep::ShardResult;

    fn scenario() -> SweepScenario {
        let text = crate::report::embedded("sweep-ramp.toml").expect("embedded");
        let set = vec![
            "sweep.family.0.ranges.initial_rate_deg_s.points=4".to_owned(),
            "sweep.family.0.ranges.acceleration_deg_s2.points=3".to_owned(),
        ];
        let a = crate::load::analysis_from_text(
            text,
            Path::new("t.toml"),
            &set,
            &crate::load::EmbeddedFiles,
        )
        .expect("loads");
        match a {
            alignlab_scenario::Analysis::Sweep(s) => *s,
            _ => panic!("a sweep"),
        }
    }

    #[test]
    fn a_streamed_shard_is_the_shard_file_serialised_whole() {
        let sc = scenario();
        let shard = ShardSpec::new(2, 3).unwrap();
        let bar = Bar::new(12, true);
        let w = ShardWriter {
            bar: &bar,
            csv: RefCell::new(None),
            error: RefCell::new(None),
            before: std::cell::Cell::new(0),
        };
        let out = ShardOut {
            scenario: &sc,
            scenario_json: serde_json::to_value(&sc).unwrap(),
            shard,
            w: &w,
        };
        let mut streamed = Vec::new();
        write_shard_to(&mut streamed, &out).unwrap();
        let whole = ShardFile {
            analysis: "sweep_shard".into(),
            alignlab_version: crate::cmd::VERSION.into(),
            title: sc.title.clone(),
            scenario: serde_json::to_value(&sc).unwrap(),
            shard,
            lens: sc.lens.clone(),
            families: sc
                .families
                .iter()
                .map(|f| ShardFamily {
                    name: f.name.clone(),
                    definition: f.definition.clone(),
                    shard: alignlab_sweep::evaluate_shard(&f.definition, shard, None).unwrap(),
                })
                .collect(),
        };
        let expected = format!("{}\n", serde_json::to_string_pretty(&whole).unwrap());
        assert_eq!(String::from_utf8(streamed).unwrap(), expected);
        // And it reads back as a shard file.
        let back: ShardFile = serde_json::from_str(&expected).unwrap();
        let r: &ShardResult = &back.families[0].shard;
        assert_eq!(r.evaluations.len(), 4);
    }
}
