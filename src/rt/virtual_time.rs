//! Lock-step virtual time (`--fast`, tests): the same [`TickLoop`] as the physics thread, on a
//! [`VirtualClock`] that jumps to each deadline instead of sleeping.
//!
//! Owns [`VirtualLoop`]. It must not sleep, spawn or read the wall clock: the caller drives it
//! tick by tick on its own thread, writing inputs (stamped with [`VirtualLoop::now`]) and
//! reading outputs between ticks, so a run is a pure function of its inputs and repeats bit
//! for bit.

use std::time::Duration;

use super::mailbox::{MailboxReader, MailboxWriter};
use super::physics::Physics;
use super::schedule::{LoopConfig, LoopReport, Snapshot, TickLoop};
use crate::time::{MonoTime, VirtualClock};

/// A tick loop in virtual time.
pub struct VirtualLoop<P: Physics> {
    inner: TickLoop<VirtualClock, P>,
}

impl<P: Physics> VirtualLoop<P> {
    /// A loop starting at virtual time 0 (first deadline at `dt`).
    pub fn new(
        config: LoopConfig,
        physics: P,
        inputs: MailboxReader<P::Input>,
        outputs: MailboxWriter<Snapshot<P::Output>>,
    ) -> Self {
        Self::with_clock(config, VirtualClock::default(), physics, inputs, outputs)
    }

    /// A loop on `clock`, which the caller (or a slow physics in a test) may also advance.
    pub fn with_clock(
        config: LoopConfig,
        clock: VirtualClock,
        physics: P,
        inputs: MailboxReader<P::Input>,
        outputs: MailboxWriter<Snapshot<P::Output>>,
    ) -> Self {
        VirtualLoop {
            inner: TickLoop::new(config, clock, physics, inputs, outputs),
        }
    }

    /// Runs the next tick at once (the clock jumps to its deadline).
    pub fn tick(&mut self) -> Snapshot<P::Output> {
        self.inner.tick()
    }

    /// Runs `n` ticks (fewer if `max_ticks` comes first), calling `between` before each with
    /// the virtual time of the previous tick, for the caller to publish inputs.
    pub fn run_ticks(&mut self, n: u64, mut between: impl FnMut(MonoTime)) {
        for _ in 0..n {
            if self.inner.finished() {
                break;
            }
            between(self.now());
            self.inner.tick();
        }
    }

    /// Virtual time now.
    pub fn now(&self) -> MonoTime {
        self.inner.clock().now()
    }

    /// Virtual time elapsed since the start of the clock.
    pub fn elapsed(&self) -> Duration {
        Duration::from_nanos(self.now().as_nanos())
    }

    /// True when `max_ticks` have passed.
    pub fn finished(&self) -> bool {
        self.inner.finished()
    }

    /// The physics.
    pub fn physics(&self) -> &P {
        self.inner.physics()
    }

    /// The report so far.
    pub fn report(&self) -> &LoopReport {
        self.inner.report()
    }

    /// Ends the loop and hands back its report.
    pub fn into_report(self) -> LoopReport {
        self.inner.into_report()
    }
}
