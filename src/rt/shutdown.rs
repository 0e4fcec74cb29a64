//! The stop of a run, shared by everything that runs in it: one [`Shutdown`], cloned into every
//! task and thread. Any holder may trigger it; a tokio task awaits it ([`Shutdown::wait`]), the
//! physics thread polls it between ticks ([`Shutdown::is_triggered`], one atomic load).
//!
//! Owns that signal only. It must not decide when to stop (Ctrl-C, a duration, the end of a
//! scenario: the caller does) nor do any of the stopping.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use tokio::sync::watch;

/// A stop signal: triggered once, seen by every clone.
#[derive(Clone, Debug)]
pub struct Shutdown {
    flag: Arc<AtomicBool>,
    tx: Arc<watch::Sender<bool>>,
    rx: watch::Receiver<bool>,
}

impl Default for Shutdown {
    fn default() -> Self {
        Self::new()
    }
}

impl Shutdown {
    /// A signal not yet triggered.
    pub fn new() -> Self {
        let (tx, rx) = watch::channel(false);
        Shutdown {
            flag: Arc::new(AtomicBool::new(false)),
            tx: Arc::new(tx),
            rx,
        }
    }

    /// Triggers the stop for every clone (again: nothing more happens).
    pub fn trigger(&self) {
        self.flag.store(true, Ordering::Release);
        self.tx.send_replace(true);
    }

    /// True once triggered; never blocks.
    pub fn is_triggered(&self) -> bool {
        self.flag.load(Ordering::Acquire)
    }

    /// Completes once triggered (at once if it already was). Cancel-safe.
    pub async fn wait(&self) {
        let mut rx = self.rx.clone();
        let _ = rx.wait_for(|stopped| *stopped).await;
    }

    /// [`Shutdown::wait`] as an owned future, for a task that takes it along.
    pub async fn wait_owned(self) {
        self.wait().await
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_clone_sees_the_trigger() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        let a = Shutdown::new();
        let b = a.clone();
        assert!(!b.is_triggered());
        let waiter = rt.spawn(b.clone().wait_owned());
        rt.block_on(async {
            tokio::task::yield_now().await;
            assert!(!waiter.is_finished());
            a.trigger();
            waiter.await.unwrap();
        });
        assert!(b.is_triggered());
        // Already triggered: completes at once.
        rt.block_on(b.wait());
    }
}
