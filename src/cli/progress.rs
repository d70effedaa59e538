//! The command line's progress display: [`Bar`] implements the study's and the search's
//! [`Progress`] hook with indicatif on stderr. It draws only when stderr is a terminal and
//! `--quiet` is not given, and only once the run has lasted a second (short runs never
//! flash a bar); a stage with a total is a bar with the count and an ETA, one without is a
//! spinner with the count. The bar is cleared when it is dropped, so the run's own output
//! follows on a clean line.

use crate::progress::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long a run goes before its bar appears.
pub const SHOW_AFTER: Duration = Duration::from_secs(1);

/// A progress bar on stderr (see the module docs).
#[derive(Debug)]
pub struct Bar {
    bar: ProgressBar,
    enabled: bool,
    start: Instant,
    shown: AtomicBool,
}

impl Bar {
    /// A bar that draws unless `quiet` or stderr is not a terminal.
    pub fn new(quiet: bool) -> Bar {
        Bar::with(!quiet && std::io::stderr().is_terminal())
    }

    /// A bar that draws (after [`SHOW_AFTER`]) exactly when `enabled`.
    pub fn with(enabled: bool) -> Bar {
        Bar {
            bar: ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden()),
            enabled,
            start: Instant::now(),
            shown: AtomicBool::new(false),
        }
    }

    /// Whether the bar draws at all.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    fn show_if_due(&self) {
        if self.enabled
            && !self.shown.load(Ordering::Relaxed)
            && self.start.elapsed() >= SHOW_AFTER
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }
}

impl Progress for Bar {
    fn start(&self, what: &str, total: u64) {
        let template = if total > 0 {
            "{prefix} {bar:40} {pos}/{len}  {elapsed} elapsed, ETA {eta}  {msg}"
        } else {
            "{spinner} {prefix} {pos} evaluations ({elapsed})  {msg}"
        };
        if let Ok(style) = ProgressStyle::with_template(template) {
            self.bar.set_style(style);
        }
        self.bar.set_length(total);
        self.bar.set_position(0);
        self.bar.set_prefix(what.to_string());
        self.bar.set_message("");
        self.show_if_due();
    }

    fn update(&self, done: u64) {
        self.show_if_due();
        self.bar.set_position(done);
    }

    fn note(&self, note: &str) {
        self.bar.set_message(note.to_string());
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
