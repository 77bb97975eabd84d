//! Everything the binary writes, all or nothing.
//!
//! - Standard output ([`stdout`]): a closed pipe (`alignlab … | head -c1`) ends the program
//!   quietly with status 0; any other failure (a full disk) is a one-line I/O error.
//! - Standard error ([`note`]): messages that cannot be written are dropped, never a panic.
//! - Folders ([`Staged`]): the whole output is built in a hidden staging folder next to the
//!   target and renamed into place only once it is complete, so a failure or Ctrl-C leaves
//!   the target as it was. A non-empty folder that is not alignlab output is refused without
//!   `--force`; with `--force` the files written replace their namesakes and every other file
//!   is kept.
//! - Ctrl-C ([`install_interrupt_handler`]): every staging folder still open is removed and
//!   the program exits with status 130.

use crate::load::BadInput;
use anyhow::Context as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Standard output was closed by the reader: stop quietly.
#[derive(Debug, thiserror::Error)]
#[error("standard output closed")]
pub struct ClosedPipe;

/// Write `text` to standard output and flush.
///
/// # Errors
/// [`ClosedPipe`] when the reader has gone; a one-line I/O error otherwise.
pub fn stdout(text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ClosedPipe.into()),
        Err(e) => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
    }
}

/// `text` and a newline on standard output.
///
/// # Errors
/// As [`stdout`].
pub fn stdout_line(text: &str) -> anyhow::Result<()> {
    stdout(&format!("{text}\n"))
}

/// One line on standard error; dropped if standard error cannot be written.
pub fn note(line: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{}", escape(line));
}

/// `s` with newlines, tabs and every other control character escaped (`\n`, `\t`,
/// `\u{1b}`), so that what a user typed can never break a one-line message or drive the
/// terminal.
#[must_use]
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_control()
                || matches!(c, '\u{2028}' | '\u{2029}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}') =>
            {
                out.push_str(&format!("\\u{{{:x}}}", u32::from(c)));
            }
            c => out.push(c),
        }
    }
    out
}

/// Staging folders and files of this process, removed on Ctrl-C.
static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn register(p: &Path) {
    if let Ok(mut list) = STAGING.lock() {
        list.push(p.to_path_buf());
    }
}

fn unregister(p: &Path) {
    if let Ok(mut list) = STAGING.lock() {
        list.retain(|q| q != p);
    }
}

fn remove_any(p: &Path) {
    if p.is_dir() {
        let _ = std::fs::remove_dir_all(p);
    } else {
        let _ = std::fs::remove_file(p);
    }
}

/// On Ctrl-C (SIGINT, SIGTERM): remove every staging folder and file, say so, exit 130.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        note("alignlab: interrupted; no output written");
        // The main thread keeps writing until the process ends and may re-create a staging
        // folder (a page's `create_dir_all`) after it was removed: remove them in several
        // passes spread over 0.2 s, the last one immediately before the exit.
        let remove_all = || {
            if let Ok(list) = STAGING.lock() {
                for p in list.iter() {
                    remove_any(p);
                }
            }
        };
        for _ in 0..10 {
            remove_all();
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        remove_all();
        std::process::exit(130);
    });
}

/// The hidden sibling `.<name>.alignlab-<what>-<pid>` of `target`.
fn sibling(target: &Path, what: &str) -> anyhow::Result<PathBuf> {
    let name = target
        .file_name()
        .ok_or_else(|| BadInput(format!("{}: not a file or folder name", target.display())))?;
    let parent = parent_of(target);
    Ok(parent.join(format!(
        ".{}.alignlab-{what}-{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

fn parent_of(target: &Path) -> PathBuf {
    target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Remove the staging leftovers of earlier alignlab processes that no longer run (a process
/// killed outright cannot clean up after itself). Only where `/proc` tells which run.
fn remove_stale_siblings(target: &Path) {
    let (Some(name), true) = (target.file_name(), Path::new("/proc/self").exists()) else {
        return;
    };
    let prefix = format!(".{}.alignlab-", name.to_string_lossy());
    let Ok(rd) = std::fs::read_dir(parent_of(target)) else {
        return;
    };
    for e in rd.flatten() {
        let n = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = n.strip_prefix(&prefix) else {
            continue;
        };
        let Some((_, pid)) = rest.rsplit_once('-') else {
            continue;
        };
        if pid.parse::<u32>().is_ok() && !Path::new("/proc").join(pid).exists() {
            remove_any(&e.path());
        }
    }
}

/// What an output folder holds, for recognising our own earlier output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `alignlab report`: recognised by its `index.md`; replaced as a whole.
    Report,
    /// Figures and tables of one command (`--out`): recognised by the [`MARKER`] file;
    /// replaced as a whole.
    Figures,
    /// Files added to a folder (`init`): existing files are never replaced without
    /// `--force`, others are kept.
    Files,
}

/// The file that marks a folder as alignlab figure output.
pub const MARKER: &str = ".alignlab-output";

const MARKER_TEXT: &str = "This folder was written by alignlab; the next run with the same --out replaces it as a whole.\n";

/// The file that marks a folder alignlab wrote into with `--force` beside files it did not
/// write: such a folder is never again taken for alignlab's own (and replaced as a whole).
pub const MIXED_MARKER: &str = ".alignlab-mixed";

const MIXED_TEXT: &str = "alignlab wrote into this folder with --force beside files it did not write; it is never replaced as a whole, and later runs need --force again.\n";

fn is_ours(dir: &Path, kind: Kind) -> bool {
    if dir.join(MIXED_MARKER).exists() {
        return false;
    }
    match kind {
        Kind::Report => {
            std::fs::read_to_string(dir.join("index.md")).is_ok_and(|t| t.starts_with("# alignlab"))
        }
        Kind::Figures => dir.join(MARKER).is_file(),
        Kind::Files => false,
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// The target is absent, empty or ours: swap the whole folder.
    Replace,
    /// Move each file in, replacing namesakes (`--force`).
    Overwrite,
    /// Move each file in; refuse (before moving any) if a namesake exists.
    AddOnly,
}

/// An output folder under construction: write into [`Staged::path`], then [`Staged::commit`].
/// Dropped without a commit, it removes what was staged and leaves the target untouched.
#[derive(Debug)]
pub struct Staged {
    target: PathBuf,
    tmp: PathBuf,
    mode: Mode,
    kind: Kind,
    done: bool,
}

impl Staged {
    /// Check `target` (before any work is done) and create the staging folder.
    ///
    /// # Errors
    /// A target that is a file, a non-empty foreign folder without `force`, a staging
    /// folder that cannot be created (read-only parent).
    pub fn new(target: &Path, kind: Kind, force: bool) -> anyhow::Result<Self> {
        let listing = std::fs::read_dir(target).map(|mut rd| rd.next().is_none());
        let mode = match listing {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Mode::Replace,
            Err(_) if target.exists() && !target.is_dir() => {
                return Err(
                    BadInput(format!("{} exists and is not a folder", target.display())).into(),
                );
            }
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", target.display())),
            Ok(true) => Mode::Replace,
            Ok(_) if kind == Kind::Files => {
                if force {
                    Mode::Overwrite
                } else {
                    Mode::AddOnly
                }
            }
            Ok(_) if is_ours(target, kind) => Mode::Replace,
            Ok(_) if force => Mode::Overwrite,
            Ok(_) => {
                return Err(BadInput(format!(
                    "{} is not empty and is not alignlab output; use --force to write into it (files of the same name are replaced, others kept)",
                    target.display()
                ))
                .into());
            }
        };
        remove_stale_siblings(target);
        let tmp = sibling(target, "tmp")?;
        let _ = std::fs::remove_dir_all(&tmp);
        register(&tmp);
        let staged = Self {
            target: target.to_path_buf(),
            tmp,
            mode,
            kind,
            done: false,
        };
        std::fs::create_dir_all(&staged.tmp)
            .with_context(|| format!("cannot create {}", staged.tmp.display()))?;
        if kind == Kind::Figures {
            std::fs::write(staged.tmp.join(MARKER), MARKER_TEXT)
                .with_context(|| format!("cannot write {}", staged.tmp.display()))?;
        }
        Ok(staged)
    }

    /// The staging folder: write everything here.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Move the staged output into place.
    ///
    /// # Errors
    /// Files that already exist (`init` without `--force`; nothing is moved then), a
    /// failing rename.
    pub fn commit(mut self) -> anyhow::Result<()> {
        match self.mode {
            Mode::Replace => self.swap()?,
            Mode::Overwrite | Mode::AddOnly => self.merge()?,
        }
        self.done = true;
        unregister(&self.tmp);
        Ok(())
    }

    fn swap(&self) -> anyhow::Result<()> {
        let old = sibling(&self.target, "old")?;
        let had_old = self.target.exists();
        if had_old {
            let _ = std::fs::remove_dir_all(&old);
            std::fs::rename(&self.target, &old)
                .with_context(|| format!("cannot replace {}", self.target.display()))?;
        }
        if let Err(e) = std::fs::rename(&self.tmp, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(e).with_context(|| format!("cannot write {}", self.target.display()));
        }
        if had_old {
            let _ = std::fs::remove_dir_all(&old);
        }
        Ok(())
    }

    fn merge(&self) -> anyhow::Result<()> {
        let files = list_files(&self.tmp)?;
        if self.mode == Mode::AddOnly {
            let existing: Vec<String> = files
                .iter()
                .filter(|f| self.target.join(f).exists())
                .map(|f| self.target.join(f).display().to_string())
                .collect();
            if !existing.is_empty() {
                return Err(BadInput(format!(
                    "{} exist(s); use --force to overwrite (nothing written)",
                    existing.join(", ")
                ))
                .into());
            }
        }
        // Written into a folder that is not ours, the output must not make the folder look
        // like ours (the next run without --force would replace it whole, the user's files
        // with it): the marker stays out, and the folder is marked as mixed.
        let into_foreign = self.mode == Mode::Overwrite && self.kind != Kind::Files;
        if into_foreign {
            std::fs::write(self.target.join(MIXED_MARKER), MIXED_TEXT)
                .with_context(|| format!("cannot write {}", self.target.display()))?;
        }
        for f in &files {
            if into_foreign && f == Path::new(MARKER) {
                continue;
            }
            let to = self.target.join(f);
            if let Some(parent) = to.parent() {
                std::fs::create_dir_all(parent)
                    .with_context(|| format!("cannot create {}", parent.display()))?;
            }
            std::fs::rename(self.tmp.join(f), &to)
                .with_context(|| format!("cannot write {}", to.display()))?;
        }
        let _ = std::fs::remove_dir_all(&self.tmp);
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
            unregister(&self.tmp);
        }
    }
}

/// A scratch folder (e.g. `report --check`'s), removed when dropped and on Ctrl-C.
#[derive(Debug)]
pub struct ScratchDir(PathBuf);

impl ScratchDir {
    /// A fresh folder in the system's temporary folder.
    ///
    /// # Errors
    /// It cannot be created.
    pub fn new(what: &str) -> anyhow::Result<Self> {
        let p = std::env::temp_dir().join(format!("alignlab-{what}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        register(&p);
        let d = Self(p);
        std::fs::create_dir_all(&d.0)
            .with_context(|| format!("cannot create {}", d.0.display()))?;
        Ok(d)
    }

    /// The folder.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
        unregister(&self.0);
    }
}

/// Every file below `root`, relative to it.
pub fn list_files(root: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        let dir = root.join(&rel);
        let rd = match std::fs::read_dir(&dir) {
            Ok(rd) => rd,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && rel.as_os_str().is_empty() => {
                return Ok(out);
            }
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", dir.display())),
        };
        for e in rd {
            let e = e.with_context(|| format!("cannot read {}", dir.display()))?;
            let p = rel.join(e.file_name());
            if e.file_type()
                .with_context(|| format!("cannot read {}", dir.display()))?
                .is_dir()
            {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::{Kind, MARKER, MIXED_MARKER, Staged, escape};

    #[test]
    fn forcing_into_a_users_folder_never_makes_it_ours() {
        for kind in [Kind::Figures, Kind::Report] {
            let root = std::env::temp_dir().join(format!(
                "alignlab-output-test-{}-{kind:?}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&root);
            let target = root.join("out");
            std::fs::create_dir_all(&target).unwrap();
            std::fs::write(target.join("mine.txt"), "the user's").unwrap();
            assert!(
                Staged::new(&target, kind, false).is_err(),
                "{kind:?}: refused"
            );
            let staged = Staged::new(&target, kind, true).unwrap();
            std::fs::write(staged.path().join("index.md"), "# alignlab report\n").unwrap();
            staged.commit().unwrap();
            assert!(
                target.join("mine.txt").is_file(),
                "{kind:?}: user file kept"
            );
            assert!(
                !target.join(MARKER).exists(),
                "{kind:?}: no ownership marker"
            );
            assert!(
                target.join(MIXED_MARKER).is_file(),
                "{kind:?}: marked as mixed"
            );
            // The next run without --force is refused again; with --force it keeps the file.
            assert!(
                Staged::new(&target, kind, false).is_err(),
                "{kind:?}: still foreign"
            );
            let staged = Staged::new(&target, kind, true).unwrap();
            staged.commit().unwrap();
            assert!(target.join("mine.txt").is_file(), "{kind:?}: kept again");
            let _ = std::fs::remove_dir_all(&root);
        }
    }

    #[test]
    fn control_characters_are_escaped() {
        assert_eq!(escape("a\nb\tc\u{1b}[31m"), "a\\nb\\tc\\u{1b}[31m");
        assert_eq!(escape("φy ″ °/h"), "φy ″ °/h");
        assert_eq!(escape("x\u{202e}y"), "x\\u{202e}y");
    }
}
