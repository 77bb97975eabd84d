//! What a run tells its caller while it works — messages, progress, and whether to stop —
//! without printing: the front end installs an [`Observer`] (the CLI's draws progress bars
//! and writes messages on standard error; a library caller may collect them or ignore them).

use std::sync::{Arc, RwLock};

/// One step of a long task: `done` of `total` steps of `unit` (e.g. "runs") in `task`.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// What is running (e.g. "Monte Carlo" or a sweep family's name).
    pub task: &'a str,
    /// What the steps are (e.g. "runs", "profiles").
    pub unit: &'a str,
    /// Steps done.
    pub done: u64,
    /// Steps in all (an upper bound where a task may stop early).
    pub total: u64,
}

/// The caller's side of a run. Every method has a silent default.
pub trait Observer: Send + Sync {
    /// A line for the user: a progress line, a note or a warning (no trailing newline).
    fn message(&self, _line: &str) {}
    /// A step of a long task (called from worker threads, often).
    fn progress(&self, _p: Progress<'_>) {}
    /// The long task is over (a progress display is cleared).
    fn progress_done(&self) {}
    /// A streamed row of a table, as a CSV line without its newline (the sweep's
    /// evaluations, header first, when the run was asked for them; see
    /// [`crate::kinds::RunOptions::rows`]).
    fn row(&self, _line: &str) {}
    /// Whether the caller asks the run to stop (checked between steps).
    fn cancelled(&self) -> bool {
        false
    }
}

/// The observer that says nothing and never cancels.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Observer for Silent {}

static OBSERVER: RwLock<Option<Arc<dyn Observer>>> = RwLock::new(None);

/// Make `observer` the one the runs of this process report to (the CLI installs its own at
/// start).
pub fn install(observer: Arc<dyn Observer>) {
    if let Ok(mut o) = OBSERVER.write() {
        *o = Some(observer);
    }
}

/// Held by [`scoped`] for its run.
static RUN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Run `f` with `observer` as the process's observer, then give the previous one back (on
/// every path). One run at a time: a concurrent call waits until the run before it is over
/// (`f` must not call `scoped` itself).
pub fn scoped<R>(observer: Arc<dyn Observer>, f: impl FnOnce() -> R) -> R {
    let _one_at_a_time = RUN
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    struct Restore(Option<Arc<dyn Observer>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            if let Ok(mut o) = OBSERVER.write() {
                *o = self.0.take();
            }
        }
    }
    let previous = OBSERVER.write().ok().and_then(|mut o| o.replace(observer));
    let _restore = Restore(previous);
    f()
}

fn with<R>(f: impl FnOnce(&dyn Observer) -> R) -> R {
    match OBSERVER.read().ok().as_deref().and_then(Option::as_ref) {
        Some(o) => f(o.as_ref()),
        None => f(&Silent),
    }
}

/// Tell the observer a line.
pub fn note(line: &str) {
    with(|o| o.message(line));
}

/// Tell the observer a step of a long task.
pub fn progress(p: Progress<'_>) {
    with(|o| o.progress(p));
}

/// Tell the observer a streamed row.
pub fn row(line: &str) {
    with(|o| o.row(line));
}

/// Tell the observer the long task is over.
pub fn progress_done() {
    with(|o| o.progress_done());
}

/// Whether the observer asks the run to stop.
pub fn interrupted() -> bool {
    with(|o| o.cancelled())
}

/// The run was stopped by its observer (in the CLI: SIGINT or SIGTERM) before its output was
/// committed.
#[derive(Debug, thiserror::Error)]
#[error("interrupted; no output written")]
pub struct Interrupted;

/// Standard output (or the stream a document is written to) was closed by its reader: stop
/// quietly.
#[derive(Debug, thiserror::Error)]
#[error("standard output closed")]
pub struct ClosedPipe;

/// [`Interrupted`] if the observer asks the run to stop.
///
/// # Errors
/// [`Interrupted`].
pub fn check_interrupt() -> anyhow::Result<()> {
    if interrupted() {
        Err(Interrupted.into())
    } else {
        Ok(())
    }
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
