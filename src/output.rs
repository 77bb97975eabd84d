//! Everything the binary writes, all or nothing.
//!
//! - Standard output ([`stdout`]): a closed pipe (`alignlab … | head -c1`) ends the program
//!   quietly with status 0; any other failure (a full disk) is a one-line I/O error.
//! - Standard error ([`note`]): messages that cannot be written are dropped, never a panic.
//! - Output folders ([`Staged`]): the path is resolved once ([`resolve`]: relative to the
//!   working folder, `.` and `..` taken out, symbolic links followed, so `./x`, `x` and a link
//!   to `x` are one folder). The whole new folder is built in a hidden staging folder next to
//!   the target — the new output, plus a hard link (or copy) of every file of the old folder
//!   that the new output keeps — and the commit is one rename of that complete folder into
//!   place (the old folder is moved aside first and removed after). A failure or an
//!   interrupt before the commit leaves the target as it was.
//! - What is kept: alignlab writes a manifest ([`MARKER`]) listing the files it wrote. The
//!   next run into that folder replaces or removes exactly those files and keeps every other
//!   one (the user's notes, a `.git/`). A non-empty folder without a manifest is refused
//!   without `--force`; with `--force` the files written replace their namesakes, every other
//!   file is kept, and the folder is marked as mixed ([`MIXED_MARKER`]): it needs `--force`
//!   again next time.
//! - When the folder itself cannot be replaced — it is a mount point, or its parent is not
//!   writable — the staging folder is made inside it and the commit renames each new file
//!   into place, then removes the files of the previous manifest that were not written again.
//! - Interrupts ([`install_interrupt_handler`]): SIGINT and SIGTERM only set a flag. Every
//!   commit takes the commit lock and refuses to start once the flag is set; the main thread
//!   also looks at the flag between the analyses of a report ([`check_interrupt`]). If it does
//!   not stop by itself within half a second (a long computation), the handler takes the
//!   commit lock — waiting for a commit under way to finish, so that the target is either
//!   the old or the complete new folder — removes the staging folders and exits. Either way
//!   the program says `interrupted` on one line and exits with status 130.

use alignlab_app::load::BadInput;
use anyhow::Context as _;
use std::io::Write as _;
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

pub use alignlab_app::observe::{ClosedPipe, Interrupted, escape};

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

/// Set by the interrupt handler, read by every commit.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);
/// The "interrupted" line has been said.
static SAID: AtomicBool = AtomicBool::new(false);
/// A commit has completed.
static COMMITTED: AtomicBool = AtomicBool::new(false);
/// Held by a commit from its look at [`INTERRUPTED`] to its end, and by the interrupt
/// handler from the moment it stops the program until the exit.
static COMMIT: Mutex<()> = Mutex::new(());

/// Whether SIGINT or SIGTERM has arrived: the flag long computations may check to stop.
#[must_use]
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// A point where the main thread stops by itself after an interrupt.
///
/// # Errors
/// [`Interrupted`] once SIGINT or SIGTERM has arrived.
pub fn check_interrupt() -> anyhow::Result<()> {
    if interrupted() {
        Err(Interrupted.into())
    } else {
        Ok(())
    }
}

/// The one line said after an interrupt, whoever says it first (the main thread or the
/// handler); it tells whether the output had been committed before.
pub fn say_interrupted() {
    if !SAID.swap(true, Ordering::SeqCst) {
        if COMMITTED.load(Ordering::SeqCst) {
            note("alignlab: interrupted after its output was written in full");
        } else {
            note("alignlab: interrupted; no output written");
        }
    }
}

fn commit_lock() -> std::sync::MutexGuard<'static, ()> {
    COMMIT
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Staging folders of this process, removed if the handler has to stop the program.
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
    match std::fs::symlink_metadata(p) {
        Ok(m) if m.is_dir() => {
            let _ = std::fs::remove_dir_all(p);
        }
        Ok(_) => {
            let _ = std::fs::remove_file(p);
        }
        Err(_) => {}
    }
}

/// SIGINT and SIGTERM set the flag the commits look at; see the module docs.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        INTERRUPTED.store(true, Ordering::SeqCst);
        // The main thread stops by itself at its next commit or check point.
        std::thread::sleep(std::time::Duration::from_millis(500));
        // It is inside a long computation: stop the program here, but never in the middle
        // of a commit (the lock waits for one under way, and no commit starts after it).
        let _guard = commit_lock();
        // The main thread may still be writing into a staging folder and re-create it
        // after it was removed: remove them in passes, the last one just before the exit.
        for _ in 0..5 {
            if let Ok(list) = STAGING.lock() {
                for p in list.iter() {
                    remove_any(p);
                }
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        if let Ok(list) = STAGING.lock() {
            for p in list.iter() {
                remove_any(p);
            }
        }
        say_interrupted();
        std::process::exit(130);
    });
}

/// `path` made absolute (relative to the working folder), with `.` and `..` taken out and
/// every symbolic link followed, including a final link whose target does not exist yet.
/// The part of the path that does not exist is kept as written.
///
/// # Errors
/// A component that cannot be read (not a folder, no permission), a loop of links.
pub fn resolve(path: &Path) -> std::io::Result<PathBuf> {
    enum Part {
        Up,
        Name(std::ffi::OsString),
    }
    fn push(pending: &mut Vec<Part>, p: &Path) {
        let parts: Vec<Part> = p
            .components()
            .filter_map(|c| match c {
                Component::Normal(n) => Some(Part::Name(n.to_owned())),
                Component::ParentDir => Some(Part::Up),
                _ => None,
            })
            .collect();
        pending.extend(parts.into_iter().rev());
    }
    let abs = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()?.join(path)
    };
    let mut pending = Vec::new();
    push(&mut pending, &abs);
    let mut cur = PathBuf::from("/");
    let mut links = 0;
    let mut existing = true;
    while let Some(part) = pending.pop() {
        let name = match part {
            Part::Up => {
                cur.pop();
                existing = std::fs::symlink_metadata(&cur).is_ok();
                continue;
            }
            Part::Name(n) => n,
        };
        let next = cur.join(&name);
        if existing {
            match std::fs::symlink_metadata(&next) {
                Ok(m) if m.file_type().is_symlink() => {
                    links += 1;
                    if links > 40 {
                        return Err(std::io::Error::other("too many levels of symbolic links"));
                    }
                    let to = std::fs::read_link(&next)?;
                    if to.is_absolute() {
                        cur = PathBuf::from("/");
                    }
                    push(&mut pending, &to);
                    continue;
                }
                Ok(_) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => existing = false,
                Err(e) => return Err(e),
            }
        }
        cur = next;
    }
    Ok(cur)
}

/// The hidden sibling `.<name>.alignlab-<what>-<pid>` of `target` (a resolved path).
fn sibling(target: &Path, what: &str) -> anyhow::Result<PathBuf> {
    let (Some(name), Some(parent)) = (target.file_name(), target.parent()) else {
        return Err(BadInput(format!("{}: not a file or folder name", target.display())).into());
    };
    Ok(parent.join(format!(
        ".{}.alignlab-{what}-{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// The staging folder inside a target that cannot be replaced as a whole.
const INSIDE_PREFIX: &str = ".alignlab-tmp-";

fn inside_staging(target: &Path) -> PathBuf {
    target.join(format!("{INSIDE_PREFIX}{}", std::process::id()))
}

/// Whether `pid` names a process that no longer runs (only where `/proc` tells).
fn dead(pid: &str) -> bool {
    pid.parse::<u32>().is_ok()
        && Path::new("/proc/self").exists()
        && !Path::new("/proc").join(pid).exists()
}

/// Remove the staging leftovers of earlier alignlab processes that no longer run (a process
/// killed outright cannot clean up after itself): beside `target` and inside it.
fn remove_stale(target: &Path) {
    if let (Some(name), Some(parent)) = (target.file_name(), target.parent()) {
        let prefix = format!(".{}.alignlab-", name.to_string_lossy());
        if let Ok(rd) = std::fs::read_dir(parent) {
            for e in rd.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                if let Some((_, pid)) = n.strip_prefix(&prefix).and_then(|r| r.rsplit_once('-'))
                    && dead(pid)
                {
                    remove_any(&e.path());
                }
            }
        }
    }
    if let Ok(rd) = std::fs::read_dir(target) {
        for e in rd.flatten() {
            let n = e.file_name().to_string_lossy().into_owned();
            if let Some(pid) = n.strip_prefix(INSIDE_PREFIX)
                && dead(pid)
            {
                remove_any(&e.path());
            }
        }
    }
}

/// What an output folder holds, for recognising our own earlier output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `alignlab report`: recognised by its manifest (or, written before manifests, by its
    /// `index.md`).
    Report,
    /// Figures and tables of one command (`--out`, `--csv`): recognised by its manifest.
    Figures,
    /// Files added to a folder (`init`): existing files are never replaced without
    /// `--force`, every other file is kept; no manifest.
    Files,
}

/// The manifest: marks a folder as alignlab output and lists the files alignlab wrote.
pub const MARKER: &str = ".alignlab-output";

const MANIFEST_HEAD: &str = "This folder was written by alignlab. Below, one a line, the files it wrote: the next run into this folder replaces or removes exactly these and keeps every other file.\n\n";

/// The file that marks a folder alignlab wrote into with `--force` beside files it did not
/// write: such a folder is never taken for alignlab's own, and later runs need `--force`.
pub const MIXED_MARKER: &str = ".alignlab-mixed";

const MIXED_TEXT: &str = "alignlab wrote into this folder with --force beside files it did not write; later runs need --force again, and replace only files of the same name.\n";

/// What a folder's manifest says alignlab wrote there: `Some(files)`, or `None` for a
/// folder of ours written before manifests listed files (then no file is taken for ours).
type Previous = Option<Vec<PathBuf>>;

/// `Some(previous)` when `dir` is our own output of `kind`, `None` when it is not.
fn ours(dir: &Path, kind: Kind) -> Option<Previous> {
    if kind == Kind::Files || dir.join(MIXED_MARKER).exists() {
        return None;
    }
    if let Ok(text) = std::fs::read_to_string(dir.join(MARKER)) {
        if !text.starts_with("This folder was written by alignlab") {
            return None;
        }
        return Some(text.split_once("\n\n").map(|(_, list)| {
            list.lines()
                .map(PathBuf::from)
                // Only plain relative paths below the folder: a manifest can never name a
                // file outside it.
                .filter(|p| {
                    !p.as_os_str().is_empty()
                        && p.components().all(|c| matches!(c, Component::Normal(_)))
                })
                .collect()
        }));
    }
    let legacy_report = kind == Kind::Report
        && std::fs::read_to_string(dir.join("index.md")).is_ok_and(|t| t.starts_with("# alignlab"));
    legacy_report.then_some(None)
}

/// The files alignlab wrote into `dir` last time: its manifest's list; every file of a
/// folder without one (except the markers).
///
/// # Errors
/// The folder cannot be read.
pub fn previous_output(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    if let Some(Some(list)) = ours(dir, Kind::Figures) {
        return Ok(list);
    }
    Ok(list_files(dir)?
        .into_iter()
        .filter(|f| f != Path::new(MARKER) && f != Path::new(MIXED_MARKER))
        .collect())
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// The target is absent, empty or ours: its previous output is replaced.
    Replace,
    /// Namesakes are replaced, every other file kept (`--force`).
    Overwrite,
    /// Refused (before anything is moved) if a namesake exists.
    AddOnly,
}

/// An output folder under construction: write into [`Staged::path`], then [`Staged::commit`]
/// (or [`commit_all`]). Dropped without a commit, it removes what was staged and leaves the
/// target untouched.
#[derive(Debug)]
pub struct Staged {
    /// The resolved target.
    target: PathBuf,
    tmp: PathBuf,
    /// The staging folder is inside the target (which cannot be replaced as a whole).
    inside: bool,
    existed: bool,
    mode: Mode,
    kind: Kind,
    previous: Previous,
    /// `--force`: a file of the user's beside our previous output may be replaced by a new
    /// file of the same name.
    force: bool,
    /// The files of the new output, relative, known once prepared.
    written: Vec<PathBuf>,
    done: bool,
}

/// Whether a directory `dir` must be updated in place rather than replaced: it is the root,
/// a mount point, holds a mount point, or holds the working folder (renaming it would move
/// the shell of the user out from under them).
fn update_inside(dir: &Path) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    let Some(parent) = dir.parent() else {
        return true;
    };
    let (Ok(m), Ok(p)) = (std::fs::metadata(dir), std::fs::metadata(parent)) else {
        return true;
    };
    if m.dev() != p.dev() {
        return true;
    }
    if std::env::current_dir()
        .ok()
        .and_then(|c| c.canonicalize().ok())
        .is_some_and(|c| c.starts_with(dir))
    {
        return true;
    }
    // A mount point anywhere below: its files could be neither linked nor safely removed.
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            if let Ok(em) = e.metadata()
                && em.is_dir()
            {
                if em.dev() != m.dev() {
                    return true;
                }
                stack.push(e.path());
            }
        }
    }
    false
}

/// Entries of `dir` other than this or an earlier process's staging folder.
fn has_entries(dir: &Path) -> std::io::Result<bool> {
    Ok(std::fs::read_dir(dir)?
        .flatten()
        .any(|e| !e.file_name().to_string_lossy().starts_with(INSIDE_PREFIX)))
}

impl Staged {
    /// Check `target` (before any work is done) and create the staging folder.
    ///
    /// # Errors
    /// A target that is a file, a non-empty foreign folder without `force`, a staging
    /// folder that cannot be created (read-only parent of a new folder).
    pub fn new(target: &Path, kind: Kind, force: bool) -> anyhow::Result<Self> {
        let shown = target;
        let target = resolve(shown).map_err(|e| BadInput(format!("{}: {e}", shown.display())))?;
        let (existed, mode, previous) = match std::fs::metadata(&target) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => (false, Mode::Replace, None),
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", shown.display())),
            Ok(m) if !m.is_dir() => {
                return Err(
                    BadInput(format!("{} exists and is not a folder", shown.display())).into(),
                );
            }
            Ok(_) => {
                let full = has_entries(&target)
                    .with_context(|| format!("cannot read {}", shown.display()))?;
                if !full {
                    (true, Mode::Replace, None)
                } else if kind == Kind::Files {
                    (
                        true,
                        if force {
                            Mode::Overwrite
                        } else {
                            Mode::AddOnly
                        },
                        None,
                    )
                } else if let Some(previous) = ours(&target, kind) {
                    (true, Mode::Replace, previous)
                } else if force {
                    (true, Mode::Overwrite, None)
                } else {
                    return Err(BadInput(format!(
                        "{} is not empty and is not alignlab output; use --force to write into it (files of the same name are replaced, others kept)",
                        shown.display()
                    ))
                    .into());
                }
            }
        };
        remove_stale(&target);
        let inside = existed && update_inside(&target);
        let tmp = if inside {
            inside_staging(&target)
        } else {
            sibling(&target, "tmp")?
        };
        let _ = std::fs::remove_dir_all(&tmp);
        register(&tmp);
        let mut staged = Self {
            target,
            tmp,
            inside,
            existed,
            mode,
            kind,
            previous,
            force,
            written: Vec::new(),
            done: false,
        };
        match std::fs::create_dir_all(&staged.tmp) {
            Ok(()) => {}
            // A writable folder under a parent that is not: stage inside it.
            Err(e)
                if existed
                    && !inside
                    && matches!(
                        e.kind(),
                        std::io::ErrorKind::PermissionDenied
                            | std::io::ErrorKind::ReadOnlyFilesystem
                    ) =>
            {
                unregister(&staged.tmp);
                staged.tmp = inside_staging(&staged.target);
                staged.inside = true;
                register(&staged.tmp);
                std::fs::create_dir_all(&staged.tmp)
                    .with_context(|| format!("cannot create {}", staged.tmp.display()))?;
            }
            Err(e) => {
                return Err(e).with_context(|| format!("cannot create {}", staged.tmp.display()));
            }
        }
        Ok(staged)
    }

    /// The staging folder: write everything here.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Move the staged output into place (see [`commit_all`]).
    ///
    /// # Errors
    /// As [`commit_all`].
    pub fn commit(self) -> anyhow::Result<()> {
        commit_all(vec![self])
    }

    /// Everything short of moving into place: the refusal of existing files (`init`), the
    /// manifest or the mixed marker, the files of the old folder that are kept.
    fn prepare(&mut self) -> anyhow::Result<()> {
        let written = list_files(&self.tmp)?;
        if self.mode == Mode::AddOnly {
            let existing: Vec<String> = written
                .iter()
                .map(|f| self.target.join(f))
                .filter(|p| std::fs::symlink_metadata(p).is_ok())
                .map(|p| p.display().to_string())
                .collect();
            if !existing.is_empty() {
                return Err(BadInput(format!(
                    "{} exist(s); use --force to overwrite (nothing written)",
                    existing.join(", ")
                ))
                .into());
            }
        }
        let mut written: Vec<PathBuf> = written
            .into_iter()
            .filter(|f| f != Path::new(MARKER) && f != Path::new(MIXED_MARKER))
            .collect();
        // In our own folder, a file the previous run did not write is the user's: a new file
        // of the same name (a `--csv` folder inside `--out` that holds the user's files)
        // replaces it only with --force.
        if let (Mode::Replace, Some(previous), false) = (self.mode, &self.previous, self.force) {
            let theirs: Vec<String> = written
                .iter()
                .filter(|f| !previous.contains(f) && !self.in_nested_manifest(f))
                .map(|f| self.target.join(f))
                .filter(|p| std::fs::symlink_metadata(p).is_ok())
                .map(|p| p.display().to_string())
                .collect();
            if !theirs.is_empty() {
                return Err(BadInput(format!(
                    "{} exist(s) and {} not written by alignlab; use --force to replace {} (nothing written)",
                    theirs.join(", "),
                    if theirs.len() == 1 { "was" } else { "were" },
                    if theirs.len() == 1 { "it" } else { "them" },
                ))
                .into());
            }
        }
        match (self.kind, self.mode) {
            (Kind::Files, _) => {}
            // Written into a folder that is not ours, the output must not make the folder
            // look like ours: no manifest, and the folder is marked as mixed.
            (_, Mode::Overwrite | Mode::AddOnly) => {
                let p = self.tmp.join(MIXED_MARKER);
                std::fs::write(&p, MIXED_TEXT)
                    .with_context(|| format!("cannot write {}", p.display()))?;
                written.push(PathBuf::from(MIXED_MARKER));
            }
            (_, Mode::Replace) => {
                let mut text = String::from(MANIFEST_HEAD);
                for f in &written {
                    text.push_str(&f.to_string_lossy());
                    text.push('\n');
                }
                let p = self.tmp.join(MARKER);
                std::fs::write(&p, text)
                    .with_context(|| format!("cannot write {}", p.display()))?;
                written.push(PathBuf::from(MARKER));
            }
        }
        self.written = written;
        if self.existed && !self.inside {
            self.keep_old_files()?;
        }
        Ok(())
    }

    /// Whether `rel` is listed by the manifest of a folder inside the target (one written
    /// by an earlier `--csv DIR/csv` of its own): alignlab's, not the user's.
    fn in_nested_manifest(&self, rel: &Path) -> bool {
        rel.ancestors()
            .skip(1)
            .filter(|d| !d.as_os_str().is_empty())
            .any(|d| {
                matches!(ours(&self.target.join(d), Kind::Figures), Some(Some(list))
                    if rel.strip_prefix(d).is_ok_and(|r| list.iter().any(|w| w == r)))
            })
    }

    /// Whether the old folder's file `rel` is replaced or removed by the new output.
    fn is_replaced(&self, rel: &Path) -> bool {
        rel == Path::new(MARKER)
            || rel == Path::new(MIXED_MARKER)
            || self.written.iter().any(|w| w == rel)
            || self
                .previous
                .as_ref()
                .is_some_and(|p| p.iter().any(|w| w == rel))
    }

    /// Link (or copy) every file of the old folder that the new output keeps into the
    /// staging folder, at the same place; empty folders are made again.
    fn keep_old_files(&self) -> anyhow::Result<()> {
        let mut stack = vec![PathBuf::new()];
        while let Some(rel) = stack.pop() {
            let dir = self.target.join(&rel);
            let entries: Vec<_> = std::fs::read_dir(&dir)
                .with_context(|| format!("cannot read {}", dir.display()))?
                .collect::<Result<_, _>>()
                .with_context(|| format!("cannot read {}", dir.display()))?;
            if entries.is_empty() && !rel.as_os_str().is_empty() {
                std::fs::create_dir_all(self.tmp.join(&rel))
                    .with_context(|| format!("cannot keep {}", dir.display()))?;
            }
            for e in entries {
                let r = rel.join(e.file_name());
                if rel.as_os_str().is_empty()
                    && e.file_name().to_string_lossy().starts_with(INSIDE_PREFIX)
                {
                    continue;
                }
                let ft = e
                    .file_type()
                    .with_context(|| format!("cannot read {}", dir.display()))?;
                if ft.is_dir() {
                    stack.push(r);
                    continue;
                }
                if self.is_replaced(&r) {
                    continue;
                }
                let from = self.target.join(&r);
                let to = self.tmp.join(&r);
                let cannot = |e: &dyn std::fmt::Display| {
                    anyhow::anyhow!(
                        "cannot keep {} beside the new output: {e} (nothing written)",
                        from.display()
                    )
                };
                if let Some(parent) = to.parent() {
                    std::fs::create_dir_all(parent).map_err(|e| cannot(&e))?;
                }
                if std::fs::symlink_metadata(&to).is_ok() {
                    return Err(cannot(&"the new output has a file or folder of that name"));
                }
                if ft.is_symlink() {
                    let link = std::fs::read_link(&from).map_err(|e| cannot(&e))?;
                    std::os::unix::fs::symlink(link, &to).map_err(|e| cannot(&e))?;
                } else if std::fs::hard_link(&from, &to).is_err() {
                    std::fs::copy(&from, &to).map_err(|e| cannot(&e))?;
                }
            }
        }
        if let Ok(m) = std::fs::metadata(&self.target) {
            let _ = std::fs::set_permissions(&self.tmp, m.permissions());
        }
        Ok(())
    }

    /// The commit proper: one rename of the complete staging folder (the old folder moved
    /// aside first), or, inside a folder that cannot be replaced, a rename of each file.
    fn move_into_place(&mut self) -> anyhow::Result<()> {
        if self.inside {
            let mut order: Vec<&PathBuf> = self.written.iter().collect();
            // The manifest last: until it is in place, the folder still says what the
            // previous run wrote.
            order.sort_by_key(|f| f.as_path() == Path::new(MARKER));
            for f in order {
                let to = self.target.join(f);
                if let Some(parent) = to.parent() {
                    std::fs::create_dir_all(parent)
                        .with_context(|| format!("cannot create {}", parent.display()))?;
                }
                std::fs::rename(self.tmp.join(f), &to)
                    .with_context(|| format!("cannot write {}", to.display()))?;
            }
            if let Some(previous) = &self.previous {
                for f in previous.iter().filter(|f| !self.written.contains(f)) {
                    let _ = std::fs::remove_file(self.target.join(f));
                }
            }
            let _ = std::fs::remove_dir_all(&self.tmp);
            return Ok(());
        }
        let had_old = std::fs::symlink_metadata(&self.target).is_ok();
        if !had_old {
            return std::fs::rename(&self.tmp, &self.target)
                .with_context(|| format!("cannot write {}", self.target.display()));
        }
        let old = sibling(&self.target, "old")?;
        let _ = std::fs::remove_dir_all(&old);
        std::fs::rename(&self.target, &old)
            .with_context(|| format!("cannot replace {}", self.target.display()))?;
        if let Err(e) = std::fs::rename(&self.tmp, &self.target) {
            let _ = std::fs::rename(&old, &self.target);
            return Err(e).with_context(|| format!("cannot write {}", self.target.display()));
        }
        let _ = std::fs::remove_dir_all(&old);
        Ok(())
    }
}

/// Move every staged folder of one command into place, together: nothing is moved once
/// an interrupt has arrived, and an interrupt that arrives during the commit waits for it.
///
/// # Errors
/// [`Interrupted`]; files that already exist (`init` without `--force`; nothing is moved
/// then); an old file that cannot be kept; a failing rename.
pub fn commit_all(mut staged: Vec<Staged>) -> anyhow::Result<()> {
    let _guard = commit_lock();
    check_interrupt()?;
    for s in &mut staged {
        s.prepare()?;
    }
    for s in &mut staged {
        s.move_into_place()?;
        s.done = true;
        unregister(&s.tmp);
    }
    COMMITTED.store(true, Ordering::SeqCst);
    Ok(())
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
            unregister(&self.tmp);
        }
    }
}

/// The output folders of one command (`--out`, `--csv`), resolved once and staged
/// together: a folder equal to another (`./x` and `x`, a link and its target) or inside
/// another (`--out figs --csv figs/csv`) is written into the outer one's staging folder.
#[derive(Debug)]
pub struct Outputs {
    roots: Vec<Staged>,
    /// For each requested folder, in the order given: its staging folder (`None` when
    /// that folder was not requested).
    dirs: Vec<Option<PathBuf>>,
}

impl Outputs {
    /// Check and stage `targets` (`(flag, folder)`; a flag named in messages when given).
    ///
    /// # Errors
    /// As [`Staged::new`].
    pub fn new(targets: &[(Option<&str>, Option<&Path>)], force: bool) -> anyhow::Result<Self> {
        let named = |flag: Option<&str>, dir: &Path, e: anyhow::Error| match flag {
            Some(flag) => BadInput(format!("{flag} {}: {e:#}", dir.display())).into(),
            None => e,
        };
        let mut resolved = Vec::new();
        for (flag, dir) in targets {
            resolved.push(match dir {
                Some(d) => Some(resolve(d).map_err(|e| named(*flag, d, e.into()))?),
                None => None,
            });
        }
        // Outer folders first: each folder is a root unless it is inside one.
        let mut order: Vec<usize> = (0..targets.len())
            .filter(|&i| resolved[i].is_some())
            .collect();
        order.sort_by_key(|&i| resolved[i].as_ref().map_or(0, |p| p.components().count()));
        let mut roots: Vec<Staged> = Vec::new();
        let mut dirs = vec![None; targets.len()];
        for i in order {
            let (flag, Some(dir)) = targets[i] else {
                continue;
            };
            let Some(r) = &resolved[i] else {
                continue;
            };
            if let Some(root) = roots.iter().find(|s| r.starts_with(&s.target)) {
                let rel = r.strip_prefix(&root.target).unwrap_or(Path::new(""));
                let d = root.tmp.join(rel);
                std::fs::create_dir_all(&d)
                    .with_context(|| format!("cannot create {}", d.display()))?;
                dirs[i] = Some(d);
                continue;
            }
            let s = Staged::new(dir, Kind::Figures, force).map_err(|e| named(flag, dir, e))?;
            dirs[i] = Some(s.tmp.clone());
            roots.push(s);
        }
        Ok(Self { roots, dirs })
    }

    /// The staging folder of the `i`-th requested folder.
    #[must_use]
    pub fn dir(&self, i: usize) -> Option<&Path> {
        self.dirs.get(i).and_then(Option::as_deref)
    }

    /// Move every folder into place, together (see [`commit_all`]).
    ///
    /// # Errors
    /// As [`commit_all`].
    pub fn commit(self) -> anyhow::Result<()> {
        commit_all(self.roots)
    }
}

/// A scratch folder (e.g. `report --check`'s), removed when dropped and on an interrupt.
#[derive(Debug)]
pub struct ScratchDir(PathBuf);

impl ScratchDir {
    /// A fresh folder in the system's temporary folder (the leftovers of alignlab
    /// processes that no longer run are removed first).
    ///
    /// # Errors
    /// It cannot be created.
    pub fn new(what: &str) -> anyhow::Result<Self> {
        let prefix = format!("alignlab-{what}-");
        if let Ok(rd) = std::fs::read_dir(std::env::temp_dir()) {
            for e in rd.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                if let Some(pid) = n.strip_prefix(&prefix)
                    && dead(pid)
                {
                    remove_any(&e.path());
                }
            }
        }
        let p = std::env::temp_dir().join(format!("{prefix}{}", std::process::id()));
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

/// Write one file the user named (`--table FILE`, `--noise FILE`, …) in full or not at all:
/// the bytes go to a hidden file beside it, synced, then renamed over it, so an interrupt or
/// a full disk leaves the old file or the complete new one (the hidden file is removed on
/// Ctrl-C). An existing file is replaced only with `force`: it may be the user's own.
///
/// # Errors
/// [`BadInput`] naming `flag` and the path: the file exists (without `force`), or cannot be
/// written.
pub fn write_file(path: &Path, bytes: &[u8], flag: &str, force: bool) -> anyhow::Result<()> {
    let bad = |why: String| -> anyhow::Error { BadInput(format!("{flag}: {why}")).into() };
    if !force && std::fs::symlink_metadata(path).is_ok() {
        return Err(bad(format!(
            "{} exists (give --force to replace it)",
            path.display()
        )));
    }
    let name = path
        .file_name()
        .ok_or_else(|| bad(format!("{} is not a file name", path.display())))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let tmp = dir.join(format!(
        ".{}.alignlab-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    register(&tmp);
    let written = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    unregister(&tmp);
    written.map_err(|e| bad(format!("cannot write {}: {e}", path.display())))
}

/// Every file below `root`, relative to it (links are not followed).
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
