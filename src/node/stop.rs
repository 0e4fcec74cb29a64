//! When a run on a bus stops: Ctrl-C (SIGINT), SIGTERM, or after its duration; and whether it
//! was interrupted.
//!
//! Owns that one future, shared by `hillsim run`, `hillsim ecu`, the real-time demo and the
//! bus runner of `hillsim test`, and the process-wide record that a signal stopped a run (so
//! that a batch stops after the scenario it interrupted and still writes its reports). It must
//! not do any of the stopping itself: the session's shutdown does, and then everything up to
//! that moment is written.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Completes on SIGINT, on SIGTERM, or `duration` from now when given; a signal is remembered
/// ([`interrupted`]).
pub async fn stop_signal(duration: Option<Duration>) {
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
    let term = async {
        match term.as_mut() {
            Some(t) => {
                t.recv().await;
            }
            None => std::future::pending::<()>().await,
        }
    };
    let elapsed = async {
        match duration {
            Some(d) => tokio::time::sleep(d).await,
            None => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => INTERRUPTED.store(true, Ordering::Relaxed),
        _ = term => INTERRUPTED.store(true, Ordering::Relaxed),
        _ = elapsed => {},
    }
}

/// The duration of `--duration SECONDS` (negative counts as 0).
pub fn seconds(s: f64) -> Duration {
    Duration::from_secs_f64(s.max(0.0))
}

/// Whether SIGINT or SIGTERM stopped a run of this process.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}
