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
            crate::output::note(&default_model_note(file));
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
    alignlab_scenario::load(text, &overrides, files).with_context(|| origin.display().to_string())
}
