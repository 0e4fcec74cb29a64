//! The physics thread: a [`TickLoop`] on `CLOCK_MONOTONIC`, on a thread of its own, with
//! `--rt-priority` asked for on that thread.
//!
//! Owns [`RealTimeLoop`] and [`RunningLoop`]. It must not touch the bus, decode frames or
//! block on anything the I/O side holds: it talks to the rest only through the two mailboxes
//! and a stop flag.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread::JoinHandle;

use super::mailbox::{MailboxReader, MailboxWriter};
use super::physics::Physics;
use super::priority::{request_realtime, RtError};
use super::schedule::{LoopConfig, LoopReport, Snapshot, TickLoop};
use crate::time::MonotonicClock;

/// Starts the physics thread.
pub struct RealTimeLoop;

/// A running physics thread.
pub struct RunningLoop {
    handle: JoinHandle<LoopReport>,
    stop: Arc<AtomicBool>,
    rt: Option<Result<(), RtError>>,
}

impl RealTimeLoop {
    /// Spawns the physics thread "hillsim-physics" ticking `physics` at `config.dt` until
    /// `stop` is set (or `config.max_ticks` have passed). When `config.rt_priority` is set the
    /// thread asks for SCHED_FIFO and locked memory first, and this returns only once it knows
    /// the outcome: see [`RunningLoop::rt_outcome`]; a refusal does not stop the loop.
    pub fn spawn<P: Physics + 'static>(
        config: LoopConfig,
        physics: P,
        inputs: MailboxReader<P::Input>,
        outputs: MailboxWriter<Snapshot<P::Output>>,
        stop: Arc<AtomicBool>,
    ) -> std::io::Result<RunningLoop> {
        let (tx, rx) = mpsc::channel();
        let flag = Arc::clone(&stop);
        let handle = std::thread::Builder::new()
            .name("hillsim-physics".into())
            .spawn(move || {
                let rt = config.rt_priority.map(request_realtime);
                let _ = tx.send(rt.clone());
                let mut tl = TickLoop::new(config, MonotonicClock, physics, inputs, outputs);
                tl.set_rt_outcome(rt);
                while !flag.load(Ordering::Relaxed) && !tl.finished() {
                    tl.tick();
                }
                tl.into_report()
            })?;
        let rt = rx.recv().map_err(|_| {
            std::io::Error::other("the physics thread ended before reporting its priority")
        })?;
        Ok(RunningLoop { handle, stop, rt })
    }
}

impl RunningLoop {
    /// The outcome of `--rt-priority`: `None` when not asked for, `Some(Err(..))` with the
    /// reason when refused (print it: the loop runs on at normal priority).
    pub fn rt_outcome(&self) -> Option<&Result<(), RtError>> {
        self.rt.as_ref()
    }

    /// Asks the loop to stop after the current tick.
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }

    /// True once the thread has ended.
    pub fn is_finished(&self) -> bool {
        self.handle.is_finished()
    }

    /// Stops the loop after the current tick and waits for its report.
    pub fn stop_and_join(self) -> LoopReport {
        self.stop();
        self.join()
    }

    /// Waits for the loop to end (the stop flag set, or `max_ticks` passed) and returns its
    /// report.
    pub fn join(self) -> LoopReport {
        match self.handle.join() {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    }
}
