//! The real-time core: the physics thread ticking on absolute deadlines, `--rt-priority`, the
//! latest-value mailboxes to and from the tokio I/O side, the one periodic schedule
//! ([`Periodic`], [`TxPlan`]) and where it runs (after each tick, [`AfterTick`], or on its own
//! timer, [`TxScheduler`]), the run's [`Shutdown`], and the measurements of all of them.
//!
//! Owns scheduling (time itself is `crate::time`). It must not know of CAN, frames or DBC
//! files: the I/O side decodes frames into the [`Physics`]' input and publishes it in a
//! mailbox, reads [`Snapshot`]s of its output from the other mailbox, and gives the transmit
//! schedule a closure that encodes and sends a frame. The physics thread never blocks on the
//! I/O side.
//!
//! # Ticking
//!
//! Tick `k` has the deadline `start + k * dt` (absolute: a late tick never shifts the ones
//! after it, so there is no drift). The thread sleeps with `clock_nanosleep(TIMER_ABSTIME)`
//! until `spin` (default 100 us) before the deadline, then spins to it. At the deadline it
//! reads the input mailbox, steps the plant by `dt` and publishes the outputs. Every tick's
//! lateness (wake time minus deadline) goes into a fixed-bucket histogram; a tick later than
//! the threshold (default `dt`) is a *late tick* and is counted. Ticks the loop woke for are
//! also kept apart from overdue ones run to catch up ([`LoopReport::wake_lateness`]): that is
//! the figure comparable to cyclictest's, which skips missed cycles instead.
//!
//! # Catch-up policy
//!
//! The plant is always stepped by exactly `dt` (its integrator and event localisation are
//! validated at that step; a longer step to catch up would change the physics). When ticks are
//! overdue, the loop runs them back-to-back, without waiting, each counted late, until it is
//! back on schedule, but it keeps at most `max_catch_up` (default 10) overdue ticks: if more
//! deadlines have passed (the process was stopped or starved for longer than
//! `max_catch_up * dt`), the older ones are **skipped** and counted as skipped ticks, and the
//! loop continues on the same deadline grid. A skipped tick is a step not taken: from then on
//! the plant's time is behind wall time by `skipped_ticks * dt`, which every [`Snapshot`] and
//! the [`LoopReport`] carry. So a short hiccup (up to 10 ms at 1 kHz) costs nothing but
//! lateness; a longer stall costs at most a 10-step burst, never an unbounded one, and the
//! lost time is reported, not hidden.
//!
//! # Mailboxes
//!
//! [`mailbox`] is a single-slot latest-value box (a wait-free triple buffer): the writer
//! replaces the value, the reader takes the latest; neither ever waits. Each value carries its
//! arrival time; the tick that first reads a new input records `read time - arrival` as the
//! input-apply latency. An input that arrives while a tick is running is applied by the next
//! tick, so the latency is below `dt` plus that tick's lateness.
//!
//! # Example
//!
//! ```no_run
//! use hillsim::rt::{mailbox, LoopConfig, Physics, RealTimeLoop, Shutdown, Snapshot};
//! use hillsim::time::MonoTime;
//!
//! /// Integrates its input.
//! struct Integrator(f64);
//! impl Physics for Integrator {
//!     type Input = f64;
//!     type Output = f64;
//!     fn step(&mut self, input: &f64, _now: MonoTime, dt: f64) {
//!         self.0 += input * dt;
//!     }
//!     fn output(&self) -> f64 {
//!         self.0
//!     }
//! }
//!
//! let physics = Integrator(0.0);
//! let (mut input_tx, input_rx) = mailbox(0.0);
//! let (output_tx, mut output_rx) = mailbox::<Snapshot<_>>(Snapshot::initial(&physics));
//! let cfg = LoopConfig { rt_priority: Some(80), ..LoopConfig::default() };
//! let running = RealTimeLoop::spawn(cfg, physics, input_rx, output_tx, Shutdown::new()).unwrap();
//! if let Some(Err(e)) = running.rt_outcome() {
//!     eprintln!("warning: {e}");
//! }
//! input_tx.publish(1.0); // from the receive task
//! let latest = output_rx.poll().latest.value; // from the transmit closure
//! let report = running.stop_and_join();
//! println!("ticks {} late {} lateness {}", report.ticks, report.late_ticks,
//!          report.lateness_percentiles());
//! # let _ = latest;
//! ```

pub(crate) mod histogram;
pub(crate) mod mailbox;
pub(crate) mod periodic;
pub(crate) mod physics;
pub(crate) mod priority;
pub(crate) mod realtime;
pub(crate) mod schedule;
pub(crate) mod shutdown;
pub(crate) mod transmit;
pub(crate) mod virtual_time;

pub use histogram::{LatencyHistogram, Percentiles};
pub use mailbox::{mailbox, MailboxReader, MailboxWriter, Polled, Stamped};
pub use periodic::{Due, Periodic};
pub use physics::Physics;
pub use priority::{current_policy, request_realtime, RtError};
pub use realtime::{AfterTick, RealTimeLoop, RunningLoop};
pub use schedule::{LoopConfig, LoopReport, Snapshot, TickLoop};
pub use shutdown::Shutdown;
pub use transmit::{
    PeriodicMessage, PreciseTimer, TxError, TxMessageReport, TxPlan, TxReport, TxScheduler,
};
pub use virtual_time::VirtualLoop;
