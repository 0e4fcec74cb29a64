//! Progress of long work on standard error, for a person at a terminal.
//!
//! Owns the progress bar (over `indicatif`, which draws nothing when standard error is not a
//! terminal, so logs and CI stay quiet) and the rule for when it appears: only once the work
//! has taken more than [`SHOW_AFTER`] of wall time, so short runs print nothing extra. It must
//! not print results: those go to standard output.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How long work runs before its progress is shown.
pub const SHOW_AFTER: Duration = Duration::from_secs(2);

/// Overrides [`SHOW_AFTER`], in seconds (for tests of the display itself).
pub const SHOW_AFTER_ENV: &str = "HILLSIM_PROGRESS_AFTER_S";

fn show_after() -> Duration {
    std::env::var(SHOW_AFTER_ENV)
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map_or(SHOW_AFTER, Duration::from_secs_f64)
}

/// Progress through `total` units (simulated milliseconds, scenarios, ...).
pub struct Progress {
    started: Instant,
    show_after: Duration,
    total: u64,
    what: &'static str,
    bar: Option<ProgressBar>,
}

impl Progress {
    /// Progress of `what` through `total` units, not shown yet.
    pub fn new(what: &'static str, total: u64) -> Self {
        Progress {
            started: Instant::now(),
            show_after: show_after(),
            total,
            what,
            bar: None,
        }
    }

    /// The work has reached `done` units; shows the bar once the work has run long enough.
    pub fn set(&mut self, done: u64) {
        if self.bar.is_none() && self.started.elapsed() >= self.show_after {
            let bar = ProgressBar::with_draw_target(
                Some(self.total),
                ProgressDrawTarget::stderr_with_hz(4),
            );
            bar.set_style(
                ProgressStyle::with_template(
                    "{msg} [{bar:30}] {percent:>3}% ({elapsed}, about {eta} left)",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar.set_message(self.what);
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_position(done.min(self.total));
        }
    }

    /// Runs `f` (which prints) with the bar out of the way, so that lines and bar do not mix.
    pub fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        match &self.bar {
            Some(bar) => bar.suspend(f),
            None => f(),
        }
    }

    /// The work is over: the bar (if shown) is cleared.
    pub fn finish(self) {
        if let Some(bar) = self.bar {
            bar.finish_and_clear();
        }
    }
}
