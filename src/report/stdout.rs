//! Standard output that may be closed under it: `hillsim test ... | head -1`.
//!
//! Owns the one way the program writes to standard output. Writing never panics: when the
//! reader has gone (a closed pipe, `EPIPE`) or the write fails otherwise, console output stops
//! quietly for the rest of the run, and the program goes on to write every file the user asked
//! for (reports, traces, logs). It must not write anything but what it is given, nor touch
//! standard error.

use std::fmt;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `args` to standard output and flushes; after the first failed write, does nothing.
pub fn print_out(args: fmt::Arguments<'_>) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if out.write_fmt(args).and_then(|()| out.flush()).is_err() {
        CLOSED.store(true, Ordering::Relaxed);
    }
}
