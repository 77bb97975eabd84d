//! The CLI's observer of a run: messages on standard error, progress as a bar on standard
//! error (only on a terminal, and only once a task has taken a second: short runs stay
//! silent), and Ctrl-C as the cancellation.

use alignlab_app::observe::{Observer, Progress};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal as _;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The terminal observer.
#[derive(Debug)]
pub struct Terminal {
    /// Whether standard error is a terminal (no bar otherwise).
    enabled: bool,
    bar: Mutex<Option<Bar>>,
}

#[derive(Debug)]
struct Bar {
    bar: ProgressBar,
    task: String,
    unit: String,
    total: u64,
    start: Instant,
    shown: bool,
}

impl Terminal {
    /// The observer of this process.
    #[must_use]
    pub fn new() -> Self {
        Self {
            enabled: std::io::stderr().is_terminal(),
            bar: Mutex::new(None),
        }
    }
}

impl Observer for Terminal {
    fn message(&self, line: &str) {
        crate::output::note(line);
    }

    fn progress(&self, p: Progress<'_>) {
        let Ok(mut slot) = self.bar.lock() else {
            return;
        };
        let b = slot.get_or_insert_with(|| {
            let bar = ProgressBar::with_draw_target(Some(p.total), ProgressDrawTarget::hidden());
            if let Ok(style) =
                ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} {msg}, {eta} left")
            {
                bar.set_style(style.progress_chars("=> "));
            }
            Bar {
                bar,
                task: String::new(),
                unit: String::new(),
                total: p.total,
                start: Instant::now(),
                shown: false,
            }
        });
        if b.task != p.task || b.unit != p.unit || b.total != p.total {
            p.task.clone_into(&mut b.task);
            p.unit.clone_into(&mut b.unit);
            b.total = p.total;
            b.bar.set_prefix(p.task.to_owned());
            b.bar.set_message(p.unit.to_owned());
            b.bar.set_length(p.total);
            b.bar.set_position(p.done);
            b.bar.reset_eta();
        } else {
            b.bar.set_position(p.done);
        }
        if self.enabled && !b.shown && b.start.elapsed() > Duration::from_secs(1) {
            b.shown = true;
            b.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }

    fn progress_done(&self) {
        if let Ok(mut slot) = self.bar.lock()
            && let Some(b) = slot.take()
        {
            b.bar.finish_and_clear();
        }
    }

    fn cancelled(&self) -> bool {
        crate::output::interrupted()
    }
}
