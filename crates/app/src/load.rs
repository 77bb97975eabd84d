//! Reading analysis files, and the exit-status policy.

use alignlab_scenario::{Analysis, FileSource, Override, ScenarioError};
use anyhow::Context;
use std::path::{Path, PathBuf};

/// Exit status 2 for bad input (analysis files, overrides, arguments), 1 for anything else.
pub fn exit_status(err: &anyhow::Error) -> u8 {
    if err
        .chain()
        .any(|e| e.is::<ScenarioError>() || e.is::<BadInput>())
    {
        2
    } else {
        1
    }
}

/// A user-input error that is not a scenario error (e.g. a file that cannot be read).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// The largest input file read (an analysis file, a CSV it names), bytes: a file named
/// `/dev/zero` or a huge file given by mistake is refused instead of filling the memory.
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// The text of the input file `path`, at most [`MAX_INPUT_BYTES`] long.
///
/// # Errors
/// One line naming the file: it cannot be read, is larger than the limit, is not UTF-8.
pub fn read_input(path: &Path) -> Result<String, String> {
    use std::io::Read as _;
    let cannot = |e: &dyn std::fmt::Display| format!("cannot read {}: {e}", path.display());
    let file = std::fs::File::open(path).map_err(|e| cannot(&e))?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| cannot(&e))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(cannot(&format!(
            "larger than {} MB, the largest input file read",
            MAX_INPUT_BYTES >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|_| cannot(&"stream did not contain valid UTF-8"))
}

/// Files named by an analysis are read relative to the analysis file's folder.
#[derive(Debug)]
pub struct RelativeFiles {
    /// The analysis file's folder.
    pub base: PathBuf,
}

impl FileSource for RelativeFiles {
    fn read_to_string(&self, path: &str) -> Result<String, String> {
        read_input(&self.base.join(path))
    }
}

/// A file source that remembers every file it was asked for (path as the analysis names
/// it, and contents), so that a report can copy the files an analysis reads beside it.
pub struct Recording<'a> {
    /// Where the files are read.
    pub inner: &'a dyn FileSource,
    /// (path as named, contents), in the order read.
    pub read: std::cell::RefCell<Vec<(String, String)>>,
}

impl std::fmt::Debug for Recording<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recording")
            .field("read", &self.read)
            .finish_non_exhaustive()
    }
}

impl<'a> Recording<'a> {
    pub fn new(inner: &'a dyn FileSource) -> Self {
        Self {
            inner,
            read: std::cell::RefCell::new(Vec::new()),
        }
    }
}

impl FileSource for Recording<'_> {
    fn read_to_string(&self, path: &str) -> Result<String, String> {
        let text = self.inner.read_to_string(path)?;
        let mut read = self.read.borrow_mut();
        if !read.iter().any(|(p, _)| p == path) {
            read.push((path.to_owned(), text.clone()));
        }
        Ok(text)
    }
}

/// Files embedded in the binary (the default analyses and what they refer to).
#[derive(Debug, Clone, Copy)]
pub struct EmbeddedFiles;

impl FileSource for EmbeddedFiles {
    fn read_to_string(&self, path: &str) -> Result<String, String> {
        crate::report::embedded(path)
            .map(str::to_owned)
            .ok_or_else(|| format!("no embedded analysis file {path:?}"))
    }
}

/// Read, override and resolve an analysis file; unless `quiet`, write one line on stderr when the file (after the
/// overrides) names no model: which model it runs under and how to choose one.
pub fn analysis_noting_model(file: &Path, set: &[String], quiet: bool) -> anyhow::Result<Analysis> {
    let text = read_input(file).map_err(BadInput)?;
    let files = RelativeFiles {
        base: file.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    let a = analysis_from_text(&text, file, set, &files)?;
    if !quiet && a.kind() != "conclusions" {
        let overrides = set
            .iter()
            .map(|s| Override::parse(s))
            .collect::<Result<Vec<_>, _>>()?;
        // The file resolved, so it parses and the overrides apply.
        if !alignlab_scenario::names_model(&text, &overrides).unwrap_or(true) {
            crate::observe::note(&default_model_note(file));
        }
    }
    Ok(a)
}

/// The note that `file` names no model: the model it runs under, what that model is, and
/// how to choose one.
pub fn default_model_note(file: &Path) -> String {
    format!(
        "note: {} names no model, so it runs under model = \"{}\" (a torque-to-level \
         platform's steady-state currents); choose one with model = \"printed\" (the paper's \
         equations), \"levelled\" or \"caged\" in the file, or --set model=NAME \
         (`alignlab models` lists them)",
        file.display(),
        alignlab_scenario::DEFAULT_MODEL
    )
}

/// Resolve analysis text that came from `origin` (named in messages).
pub fn analysis_from_text(
    text: &str,
    origin: &Path,
    set: &[String],
    files: &dyn FileSource,
) -> anyhow::Result<Analysis> {
    let overrides = set
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    let mut analysis = alignlab_scenario::load(text, &overrides, files)
        .with_context(|| origin.display().to_string())?;
    if crate::report::paper_file(text).is_none() {
        strip_paper_values(&mut analysis).with_context(|| origin.display().to_string())?;
    }
    Ok(analysis)
}

/// Take the paper's printed values (Table 1-3 numbers, the Sec. 3.2 sensitivity lists) out
/// of the scenario of a file that is not one of the paper's: they describe the paper's
/// scenarios, and a copy of them in an edited file would be compared with another scenario.
///
/// # Errors
/// A noise fit to the paper's errors in such a file (the fit needs the paper's scenario).
fn strip_paper_values(analysis: &mut Analysis) -> Result<(), BadInput> {
    match analysis {
        Analysis::Observability(s) => {
            for c in &mut s.cases {
                c.paper_rank = None;
                c.paper_singular_values = None;
            }
        }
        Analysis::Sensitivity(s) => {
            s.paper_high.clear();
            s.paper_low.clear();
        }
        Analysis::Filter(s) => {
            if s.noise_fit.is_some() {
                return Err(BadInput(
                    "filter.noise_fit: fits the noise density to the paper's Table 3 errors, \
                     which hold for the paper's own scenario only, and this file is not one of \
                     the paper's (`alignlab init` writes them); remove [filter.noise_fit]"
                        .into(),
                ));
            }
            for sc in &mut s.schemes {
                sc.paper_error = alignlab_filter::StateMap::default();
            }
        }
        Analysis::Sweep(_)
        | Analysis::Subsets(_)
        | Analysis::Design(_)
        | Analysis::Conclusions(_) => {}
    }
    Ok(())
}
