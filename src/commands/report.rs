//! `alignlab report` and `alignlab init`: the report built by `alignlab_app::report` into a
//! staging folder, committed or compared here.

use crate::output::{Kind, ScratchDir, Staged, list_files};
use alignlab_app::report::{EMBEDDED_ANALYSES, Source, build_report};
use alignlab_app::work::Limits;
use anyhow::Context as _;
use std::path::{Path, PathBuf};

/// Write `alignlab init DIR`: the embedded analysis files, for editing. Every target is
/// checked before any is written: without `force`, nothing is written if one exists.
pub fn init(dir: &Path, force: bool) -> anyhow::Result<Vec<PathBuf>> {
    let staged = Staged::new(dir, Kind::Files, force)?;
    let mut written = Vec::new();
    for (name, text) in EMBEDDED_ANALYSES {
        let path = staged.path().join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        written.push(dir.join(name));
    }
    staged.commit()?;
    Ok(written)
}

/// Run every analysis and write the report into `out`: built in a staging folder next to
/// it and renamed into place only once every analysis has succeeded.
pub fn write_report(
    out: &Path,
    sources: &[Source],
    quiet: bool,
    force: bool,
    limits: Limits,
) -> anyhow::Result<()> {
    let staged = Staged::new(out, Kind::Report, force)?;
    build_report(staged.path(), sources, quiet, limits)?;
    staged.commit()?;
    if !quiet {
        crate::output::note(&format!("report written to {}", out.display()));
    }
    Ok(())
}

/// `--check`: regenerate into a temporary folder and compare with the files the report in
/// `out` lists in its manifest (every file of a report written before manifests). The
/// temporary folder is removed on every path (error, success, interrupt).
pub fn check(out: &Path, sources: &[Source], limits: Limits) -> anyhow::Result<()> {
    let scratch = ScratchDir::new("check")?;
    let tmp = scratch.path();
    build_report(tmp, sources, true, limits)?;
    // An interrupted build is no verdict.
    crate::output::check_interrupt()?;
    let fresh = list_files(tmp)?;
    // What the last report wrote (its manifest): the files of the user's beside it are not
    // the report's.
    let committed = crate::output::previous_output(out)?;
    let mut differ = Vec::new();
    for f in &fresh {
        let a = std::fs::read(tmp.join(f))?;
        match std::fs::read(out.join(f)) {
            Ok(b) if a == b => {}
            Ok(_) => differ.push(format!("{} (differs)", f.display())),
            Err(_) => differ.push(format!("{} (missing)", f.display())),
        }
    }
    for f in &committed {
        if !fresh.contains(f) {
            differ.push(format!("{} (not produced any more)", f.display()));
        }
    }
    drop(scratch);
    if differ.is_empty() {
        Ok(())
    } else {
        anyhow::bail!(
            "{} is stale; regenerate it with `alignlab report`: {}",
            out.display(),
            differ.join(", ")
        )
    }
}
