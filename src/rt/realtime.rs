//! The physics thread: a [`TickLoop`] on `CLOCK_MONOTONIC`, on a thread of its own, with
//! `--rt-priority` asked for on that thread, and what runs right after each tick on it
//! ([`AfterTick`]: nothing, or the transmit schedule in `--transmit tick`).
//!
//! Owns [`RealTimeLoop`] and [`RunningLoop`]. It must not touch the bus, decode frames or
//! block on anything the I/O side holds: it talks to the rest only through the two mailboxes,
//! its after-tick hook (which must not block either) and the [`Shutdown`].

use std::sync::mpsc;
use std::thread::JoinHandle;

use super::mailbox::{MailboxReader, MailboxWriter};
use super::physics::Physics;
use super::priority::{request_realtime, RtError};
use super::schedule::{LoopConfig, LoopReport, Snapshot, TickLoop};
use super::shutdown::Shutdown;
use crate::time::{Clock, MonotonicClock};

/// What the physics thread does right after each tick, with the snapshot just published. It
/// runs on the physics thread: it must not block (a frame handed to a transport does not).
pub trait AfterTick<O>: Send + 'static {
    /// Called after every tick, with that tick's snapshot and the loop's clock.
    fn after_tick(&mut self, snapshot: &Snapshot<O>, clock: &dyn Clock);
}

/// Nothing after the tick.
impl<O> AfterTick<O> for () {
    fn after_tick(&mut self, _: &Snapshot<O>, _: &dyn Clock) {}
}

/// Starts the physics thread.
pub struct RealTimeLoop;

/// A running physics thread; `A` is its after-tick hook, handed back by [`RunningLoop::join`].
pub struct RunningLoop<A = ()> {
    handle: JoinHandle<(LoopReport, A)>,
    shutdown: Shutdown,
    rt: Option<Result<(), RtError>>,
}

impl RealTimeLoop {
    /// Spawns the physics thread "hillsim-physics" ticking `physics` at `config.dt` until
    /// `shutdown` is triggered (or `config.max_ticks` have passed). When `config.rt_priority`
    /// is set the thread asks for SCHED_FIFO and locked memory first, and this returns only
    /// once it knows the outcome: see [`RunningLoop::rt_outcome`]; a refusal does not stop
    /// the loop.
    pub fn spawn<P: Physics + 'static>(
        config: LoopConfig,
        physics: P,
        inputs: MailboxReader<P::Input>,
        outputs: MailboxWriter<Snapshot<P::Output>>,
        shutdown: Shutdown,
    ) -> std::io::Result<RunningLoop> {
        Self::spawn_with(config, physics, inputs, outputs, shutdown, ())
    }

    /// [`RealTimeLoop::spawn`] with `after` called on the physics thread after every tick.
    pub fn spawn_with<P: Physics + 'static, A: AfterTick<P::Output>>(
        config: LoopConfig,
        physics: P,
        inputs: MailboxReader<P::Input>,
        outputs: MailboxWriter<Snapshot<P::Output>>,
        shutdown: Shutdown,
        mut after: A,
    ) -> std::io::Result<RunningLoop<A>> {
        let (tx, rx) = mpsc::channel();
        let stop = shutdown.clone();
        let handle = std::thread::Builder::new()
            .name("hillsim-physics".into())
            .spawn(move || {
                let rt = config.rt_priority.map(request_realtime);
                let _ = tx.send(rt.clone());
                let mut tl = TickLoop::new(config, MonotonicClock, physics, inputs, outputs);
                tl.set_rt_outcome(rt);
                while !stop.is_triggered() && !tl.finished() {
                    let snapshot = tl.tick();
                    after.after_tick(&snapshot, &MonotonicClock);
                }
                (tl.into_report(), after)
            })?;
        let rt = rx.recv().map_err(|_| {
            std::io::Error::other("the physics thread ended before reporting its priority")
        })?;
        Ok(RunningLoop {
            handle,
            shutdown,
            rt,
        })
    }
}

impl<A> RunningLoop<A> {
    /// The outcome of `--rt-priority`: `None` when not asked for, `Some(Err(..))` with the
    /// reason when refused (print it: the loop runs on at normal priority).
    pub fn rt_outcome(&self) -> Option<&Result<(), RtError>> {
        self.rt.as_ref()
    }

    /// Triggers the shutdown; the loop stops after the current tick.
    pub fn stop(&self) {
        self.shutdown.trigger();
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

    /// Waits for the loop to end (the shutdown triggered, or `max_ticks` passed) and returns
    /// its report.
    pub fn join(self) -> LoopReport {
        self.join_with_hook().0
    }

    /// [`RunningLoop::join`], handing back the after-tick hook too.
    pub fn join_with_hook(self) -> (LoopReport, A) {
        match self.handle.join() {
            Ok(r) => r,
            Err(panic) => std::panic::resume_unwind(panic),
        }
    }
}
