//! Time for the real-time core: instants on `CLOCK_MONOTONIC` in nanoseconds, the absolute
//! wait (sleep, then spin) that the physics thread uses, and a virtual clock for lock-step runs.
//!
//! Owns [`MonoTime`], the [`Clock`] trait and its two implementations. It must not know of the
//! plant, of mailboxes or of CAN. [`MonoTime`] is a plain `u64` (not `std::time::Instant`)
//! because it must travel through the mailboxes as `Copy` data and be handed to
//! `clock_nanosleep`/`timerfd` as an absolute `timespec`, which `Instant` does not expose.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use nix::sys::time::TimeSpec;
use nix::time::{clock_gettime, clock_nanosleep, ClockId, ClockNanosleepFlags};

/// An instant on `CLOCK_MONOTONIC` (or on a [`VirtualClock`]), in nanoseconds since the
/// clock's origin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct MonoTime(pub u64);

impl MonoTime {
    /// Now on `CLOCK_MONOTONIC`.
    pub fn now() -> MonoTime {
        // CLOCK_MONOTONIC cannot fail on Linux with a valid pointer; nix reports errors anyway.
        let ts = clock_gettime(ClockId::CLOCK_MONOTONIC).expect("clock_gettime(CLOCK_MONOTONIC)");
        MonoTime::from_timespec(&ts)
    }

    /// Nanoseconds since the clock's origin.
    pub fn as_nanos(self) -> u64 {
        self.0
    }

    /// From a `timespec` on `CLOCK_MONOTONIC` (negative values clamp to 0).
    pub fn from_timespec(ts: &TimeSpec) -> MonoTime {
        let ns = i128::from(ts.tv_sec()) * 1_000_000_000 + i128::from(ts.tv_nsec());
        MonoTime(ns.clamp(0, i128::from(u64::MAX)) as u64)
    }

    /// As a `timespec`, for absolute sleeps and timers.
    pub fn to_timespec(self) -> TimeSpec {
        TimeSpec::new(
            (self.0 / 1_000_000_000) as libc::time_t,
            (self.0 % 1_000_000_000) as libc::c_long,
        )
    }

    /// `self + d`, saturating.
    pub fn plus(self, d: Duration) -> MonoTime {
        MonoTime(self.0.saturating_add(duration_ns(d)))
    }

    /// `self + ns`, saturating.
    pub fn plus_ns(self, ns: u64) -> MonoTime {
        MonoTime(self.0.saturating_add(ns))
    }

    /// `self - earlier` in nanoseconds, signed (negative when `earlier` is later).
    pub fn signed_since(self, earlier: MonoTime) -> i64 {
        (i128::from(self.0) - i128::from(earlier.0)).clamp(i64::MIN as i128, i64::MAX as i128)
            as i64
    }

    /// `self - earlier` in nanoseconds, 0 when `earlier` is later.
    pub fn saturating_since(self, earlier: MonoTime) -> u64 {
        self.0.saturating_sub(earlier.0)
    }
}

/// A duration in whole nanoseconds, saturating at `u64::MAX`.
pub fn duration_ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

/// What the tick loop needs of a clock: the time, and a wait until an absolute deadline.
pub trait Clock {
    /// Now.
    fn now(&self) -> MonoTime;

    /// Waits until `deadline` (returns at once when it has passed) and returns the time of
    /// waking, which is never before `deadline`. `spin` is how long before the deadline a
    /// sleeping clock stops sleeping and starts spinning.
    fn wait_until(&self, deadline: MonoTime, spin: Duration) -> MonoTime;
}

/// `CLOCK_MONOTONIC`: sleeps with `clock_nanosleep(TIMER_ABSTIME)` until `deadline - spin`,
/// then spins on `clock_gettime` until the deadline. The absolute sleep means a late wake
/// never shifts the next deadline; the spin hides the kernel's wake-up latency (timer slack,
/// scheduling) as long as it is shorter than `spin`.
#[derive(Debug, Clone, Copy, Default)]
pub struct MonotonicClock;

impl Clock for MonotonicClock {
    fn now(&self) -> MonoTime {
        MonoTime::now()
    }

    fn wait_until(&self, deadline: MonoTime, spin: Duration) -> MonoTime {
        let wake_at = MonoTime(deadline.0.saturating_sub(duration_ns(spin)));
        let mut now = MonoTime::now();
        if now < wake_at {
            sleep_until(wake_at);
            now = MonoTime::now();
        }
        while now < deadline {
            std::hint::spin_loop();
            now = MonoTime::now();
        }
        now
    }
}

/// Sleeps until `t` on `CLOCK_MONOTONIC` (absolute, so a signal or a late wake does not add
/// up); returns early only if the clock cannot be slept on, which Linux does not do.
pub fn sleep_until(t: MonoTime) {
    let ts = t.to_timespec();
    loop {
        match clock_nanosleep(
            ClockId::CLOCK_MONOTONIC,
            ClockNanosleepFlags::TIMER_ABSTIME,
            &ts,
        ) {
            Err(nix::errno::Errno::EINTR) => continue,
            _ => return,
        }
    }
}

/// A clock that moves only when told: [`Clock::wait_until`] jumps it to the deadline (no
/// sleeping), and [`VirtualClock::advance`] moves it as if work took time. Clones share the
/// same time, so a test's slow step can advance the clock the loop reads.
#[derive(Debug, Clone, Default)]
pub struct VirtualClock {
    ns: Arc<AtomicU64>,
}

impl VirtualClock {
    /// A virtual clock at `t`.
    pub fn starting_at(t: MonoTime) -> VirtualClock {
        VirtualClock {
            ns: Arc::new(AtomicU64::new(t.0)),
        }
    }

    /// Moves the clock forward by `d`.
    pub fn advance(&self, d: Duration) {
        self.ns.fetch_add(duration_ns(d), Ordering::SeqCst);
    }
}

impl Clock for VirtualClock {
    fn now(&self) -> MonoTime {
        MonoTime(self.ns.load(Ordering::SeqCst))
    }

    fn wait_until(&self, deadline: MonoTime, _spin: Duration) -> MonoTime {
        let before = self.ns.fetch_max(deadline.0, Ordering::SeqCst);
        MonoTime(before.max(deadline.0))
    }
}
