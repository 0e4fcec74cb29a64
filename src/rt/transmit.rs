//! Periodic transmission on the tokio side: every message on its own absolute schedule
//! (`ideal_k = start + offset + k * period`), with the period error of every transmission.
//!
//! Owns [`PreciseTimer`], [`TxPlan`], [`TxScheduler`], [`PeriodicMessage`] and [`TxReport`]. It must not
//! build or send frames itself: it calls the closure it is given (the codec and the bus plug in
//! there), and it must not touch the physics thread.
//!
//! Why not `tokio::time::interval`: tokio's timer wheel has a resolution of one millisecond
//! (deadlines are rounded up to the next millisecond and the reactor sleeps in whole
//! milliseconds), so a 10 ms message would be sent up to about 1 ms late, twenty times the
//! 50 us period-error goal. [`PreciseTimer`] instead arms a Linux `timerfd` at the absolute
//! instant on `CLOCK_MONOTONIC` (`TFD_TIMER_ABSTIME`, the kernel's high-resolution timer) and
//! awaits it through tokio's `AsyncFd`, so the reactor wakes at the instant itself.
//!
//! Missed periods: when a transmission is more than one period late (the runtime was stalled),
//! the missed periods are skipped and counted and one frame is sent for the latest period, as
//! `MissedTickBehavior::Skip` would: a burst of stale frames tells a receiver nothing and
//! breaks its cycle-time monitoring, and the schedule stays on its absolute grid.

use std::future::Future;
use std::io;
use std::time::Duration;

use nix::sys::timerfd::{ClockId, Expiration, TimerFd, TimerFlags, TimerSetTimeFlags};
use std::os::fd::{AsFd, AsRawFd, RawFd};

use tokio::io::unix::AsyncFd;
use tokio::io::Interest;

use super::histogram::LatencyHistogram;
use super::periodic::Periodic;
use crate::time::{Clock, MonoTime, MonotonicClock};

/// A one-shot absolute timer on `CLOCK_MONOTONIC` for tokio, with nanosecond resolution.
pub struct PreciseTimer {
    fd: AsyncFd<OwnedTimer>,
}

/// The timerfd, owned for as long as tokio has it registered.
struct OwnedTimer(TimerFd);

impl AsRawFd for OwnedTimer {
    fn as_raw_fd(&self) -> RawFd {
        self.0.as_fd().as_raw_fd()
    }
}

impl PreciseTimer {
    /// A new timer; must be called inside a tokio runtime with I/O enabled.
    pub fn new() -> io::Result<Self> {
        let tfd = TimerFd::new(
            ClockId::CLOCK_MONOTONIC,
            TimerFlags::TFD_NONBLOCK | TimerFlags::TFD_CLOEXEC,
        )
        .map_err(io::Error::from)?;
        // SAFETY: `OwnedTimer` owns the descriptor and always returns the same one; it is
        // closed only when the `AsyncFd` (and with it the `TimerFd`) is dropped. (tokio's safe
        // `with_interest` is deprecated as unsound; nix has nothing to register it with.)
        let fd = unsafe { AsyncFd::register_with_interest(OwnedTimer(tfd), Interest::READABLE) }?;
        Ok(PreciseTimer { fd })
    }

    /// Sleeps until `t` on `CLOCK_MONOTONIC` (returns at once when it has passed).
    pub async fn sleep_until(&mut self, t: MonoTime) -> io::Result<()> {
        if MonoTime::now() >= t {
            return Ok(());
        }
        // A zero `it_value` would disarm the timer; `t` is past the origin here.
        self.fd
            .get_ref()
            .0
            .set(
                Expiration::OneShot(t.to_timespec()),
                TimerSetTimeFlags::TFD_TIMER_ABSTIME,
            )
            .map_err(io::Error::from)?;
        loop {
            let mut guard = self.fd.readable().await?;
            let mut buf = [0u8; 8];
            match guard
                .try_io(|fd| nix::unistd::read(&fd.get_ref().0, &mut buf).map_err(io::Error::from))
            {
                Ok(Ok(_)) => return Ok(()),
                Ok(Err(e)) if e.kind() == io::ErrorKind::WouldBlock => continue,
                Ok(Err(e)) => return Err(e),
                Err(_would_block) => continue,
            }
        }
    }
}

/// A message sent periodically.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicMessage {
    /// Name, for the report (the DBC message name).
    pub name: String,
    /// Cycle time (`GenMsgCycleTime`).
    pub period: Duration,
    /// Offset of its schedule from the scheduler's start, to spread messages of equal period.
    pub offset: Duration,
}

/// What happened to one message.
#[derive(Debug, Clone)]
pub struct TxMessageReport {
    /// Name.
    pub name: String,
    /// Cycle time.
    pub period: Duration,
    /// Transmissions for which the closure reported success.
    pub sent: u64,
    /// Transmissions for which the closure reported failure (not sent: queue full, bus down).
    pub failed: u64,
    /// Periods skipped because the scheduler was more than a period late.
    pub skipped: u64,
    /// Time of calling the closure minus the ideal instant, for every transmission.
    pub period_error: LatencyHistogram,
}

/// The scheduler's account of a run.
#[derive(Debug, Clone)]
pub struct TxReport {
    /// Per message, in the order given.
    pub messages: Vec<TxMessageReport>,
}

/// A refused schedule.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TxError {
    /// A zero cycle time.
    #[error("message {name}: cycle time must be above 0")]
    ZeroPeriod {
        /// The message.
        name: String,
    },
}

/// The plant's transmit schedule, without a clock of its own: one [`Periodic`] per message
/// and the accounting. [`TxScheduler`] drives it on `CLOCK_MONOTONIC` from a tokio task of its
/// own (`--transmit thread`); the tick loop drives it right after each tick
/// (`--transmit tick`, and lock-step in virtual time) with [`TxPlan::fire_due`].
pub struct TxPlan {
    slots: Vec<(Periodic, TxMessageReport)>,
}

impl TxPlan {
    /// Message `i`'s `k`-th transmission is due at `start + offset_i + k * period_i`. Refuses
    /// a zero cycle time, naming the message.
    pub fn new(messages: Vec<PeriodicMessage>, start: MonoTime) -> Result<Self, TxError> {
        let slots = messages
            .into_iter()
            .map(|m| {
                if m.period.is_zero() {
                    return Err(TxError::ZeroPeriod { name: m.name });
                }
                Ok((
                    Periodic::starting_at(m.period, m.offset, start),
                    TxMessageReport {
                        name: m.name,
                        period: m.period,
                        sent: 0,
                        failed: 0,
                        skipped: 0,
                        period_error: LatencyHistogram::new(),
                    },
                ))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(TxPlan { slots })
    }

    /// The earliest instant at which a message is due; `None` without messages.
    pub fn next_due(&self) -> Option<MonoTime> {
        self.slots.iter().filter_map(|(p, _)| p.next_due()).min()
    }

    /// Sends every message due at `clock.now()`: `send(i, ideal)` returns whether the frame
    /// went out. A message more than a period late skips the missed periods (counted) and is
    /// sent once, for the latest. The period error is `clock.now()` at the call minus `ideal`.
    pub fn fire_due<C: Clock + ?Sized>(
        &mut self,
        clock: &C,
        mut send: impl FnMut(usize, MonoTime) -> bool,
    ) {
        for (i, (periodic, report)) in self.slots.iter_mut().enumerate() {
            let Some(due) = periodic.poll(clock.now()) else {
                continue;
            };
            report.skipped += due.skipped;
            report
                .period_error
                .record_signed(clock.now().signed_since(due.ideal));
            if send(i, due.ideal) {
                report.sent += 1;
            } else {
                report.failed += 1;
            }
        }
    }

    /// The account so far.
    pub fn report(&self) -> TxReport {
        TxReport {
            messages: self.slots.iter().map(|(_, r)| r.clone()).collect(),
        }
    }

    /// Ends the plan and hands back its account.
    pub fn into_report(self) -> TxReport {
        TxReport {
            messages: self.slots.into_iter().map(|(_, r)| r).collect(),
        }
    }
}

/// Sends each of its messages on its own absolute schedule from one tokio task.
pub struct TxScheduler {
    messages: Vec<PeriodicMessage>,
}

impl TxScheduler {
    /// A scheduler for `messages`; refuses a zero cycle time, naming the message.
    pub fn new(messages: Vec<PeriodicMessage>) -> Result<Self, TxError> {
        TxPlan::new(messages.clone(), MonoTime::ZERO)?;
        Ok(TxScheduler { messages })
    }

    /// Runs until `stop` completes: message `i`'s `k`-th transmission is due at
    /// `start + offset_i + k * period_i`, and `send(i, ideal)` is called then; it returns
    /// whether the frame went out. Must run inside a tokio runtime with I/O and time enabled.
    pub async fn run<F, S>(self, start: MonoTime, stop: S, mut send: F) -> io::Result<TxReport>
    where
        F: FnMut(usize, MonoTime) -> bool,
        S: Future<Output = ()>,
    {
        let mut plan = TxPlan::new(self.messages, start).expect("validated in new");
        let mut timer = PreciseTimer::new()?;
        tokio::pin!(stop);
        let Some(mut due) = plan.next_due() else {
            stop.await;
            return Ok(plan.into_report());
        };
        loop {
            tokio::select! {
                biased;
                _ = &mut stop => break,
                r = timer.sleep_until(due) => r?,
            }
            plan.fire_due(&MonotonicClock, &mut send);
            due = plan.next_due().expect("messages do not go away");
        }
        Ok(plan.into_report())
    }
}
