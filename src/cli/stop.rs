//! When a long-running command stops: Ctrl-C (SIGINT), SIGTERM, or after `--duration`.
//!
//! Owns that one future, shared by `hillsim run` and `hillsim ecu`. It must not do any of the
//! stopping itself.

use std::time::Duration;

/// Completes on SIGINT, on SIGTERM, or `duration` seconds from now when given.
pub async fn stop_signal(duration: Option<f64>) {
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
            Some(d) => tokio::time::sleep(Duration::from_secs_f64(d.max(0.0))).await,
            None => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {},
        _ = term => {},
        _ = elapsed => {},
    }
}
