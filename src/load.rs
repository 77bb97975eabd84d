//! Reading analysis files, and the exit-status policy.

use alignlab_scenario::{Analysis, FileSource, Override, ScenarioError};
use anyhow::Context;
use std::path::{Path, PathBuf};

/// Exit status 2 for bad input (analysis files, overrides), 1 for anything else.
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

/// Files named by an analysis are read relative to the analysis file's folder.
struct RelativeFiles {
    base: PathBuf,
}

impl FileSource for RelativeFiles {
    fn read_to_string(&self, path: &str) -> Result<String, String> {
        let p = self.base.join(path);
        std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))
    }
}

/// Read, override and resolve an analysis file.
pub fn analysis(file: &Path, set: &[String]) -> anyhow::Result<Analysis> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| BadInput(format!("cannot read {}: {e}", file.display())))?;
    analysis_from_text(&text, file, set)
}

/// Resolve analysis text that came from `origin` (used for messages and relative files).
pub fn analysis_from_text(text: &str, origin: &Path, set: &[String]) -> anyhow::Result<Analysis> {
    let overrides = set
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    let files = RelativeFiles {
        base: origin.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    alignlab_scenario::load(text, &overrides, &files).with_context(|| origin.display().to_string())
}
