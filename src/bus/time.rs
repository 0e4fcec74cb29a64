//! Bus time: the timestamps carried by received frames and returned by sends.
//!
//! `BusTime` is a point on a monotonic nanosecond clock. On a real bus (and on the virtual bus in
//! real time) that clock is the kernel's `CLOCK_MONOTONIC`, the clock `std::time::Instant`,
//! cyclictest and the kernel's timers use, so timestamps compare across processes and never jump
//! with wall-clock adjustments. In virtual-time runs the clock is a [`VirtualClock`] that the
//! stepping code advances, so a run is deterministic.
//!
//! This module owns only the clock; it must not know frames or transports.

use std::fmt;
use std::ops::{Add, Sub};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, SystemTime};

/// Nanoseconds on a monotonic clock (see the module doc for which one).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BusTime(u64);

impl BusTime {
    /// The clock's origin.
    pub const ZERO: BusTime = BusTime(0);

    /// A time `ns` nanoseconds after the clock's origin.
    pub const fn from_nanos(ns: u64) -> Self {
        Self(ns)
    }

    /// Nanoseconds since the clock's origin.
    pub const fn as_nanos(self) -> u64 {
        self.0
    }

    /// The time as a duration since the clock's origin.
    pub const fn as_duration(self) -> Duration {
        Duration::from_nanos(self.0)
    }

    /// Now on `CLOCK_MONOTONIC`.
    pub fn monotonic_now() -> Self {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
        debug_assert_eq!(rc, 0, "clock_gettime(CLOCK_MONOTONIC) failed");
        Self(ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64)
    }

    /// Maps a wall-clock instant (as the kernel stamps received frames, `SO_TIMESTAMPNS`) onto
    /// `CLOCK_MONOTONIC`, by its age relative to now. A wall time in the future counts as now.
    pub fn from_wall_clock(wall: SystemTime) -> Self {
        let mono_now = Self::monotonic_now();
        let age = SystemTime::now().duration_since(wall).unwrap_or_default();
        mono_now.saturating_sub_duration(age)
    }

    /// Time elapsed since `earlier`, zero if `earlier` is later.
    pub const fn saturating_since(self, earlier: BusTime) -> Duration {
        Duration::from_nanos(self.0.saturating_sub(earlier.0))
    }

    fn saturating_sub_duration(self, d: Duration) -> Self {
        Self(self.0.saturating_sub(duration_ns(d)))
    }
}

fn duration_ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

impl Add<Duration> for BusTime {
    type Output = BusTime;
    fn add(self, d: Duration) -> BusTime {
        BusTime(self.0.saturating_add(duration_ns(d)))
    }
}

impl Sub for BusTime {
    type Output = Duration;
    /// Saturating: a negative difference is zero.
    fn sub(self, earlier: BusTime) -> Duration {
        self.saturating_since(earlier)
    }
}

impl fmt::Display for BusTime {
    /// Seconds with microsecond resolution, like candump's timestamps.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}.{:06}",
            self.0 / 1_000_000_000,
            (self.0 % 1_000_000_000) / 1000
        )
    }
}

/// A clock that moves only when told to: for deterministic virtual-time runs.
/// Clones share the same time. It never goes backwards.
#[derive(Clone, Debug, Default)]
pub struct VirtualClock(Arc<AtomicU64>);

impl VirtualClock {
    /// A clock standing at [`BusTime::ZERO`].
    pub fn new() -> Self {
        Self::default()
    }

    /// The current virtual time.
    pub fn now(&self) -> BusTime {
        BusTime(self.0.load(Ordering::Acquire))
    }

    /// Moves the clock forward by `d`.
    pub fn advance(&self, d: Duration) -> BusTime {
        let ns = duration_ns(d);
        let prev = self.0.fetch_add(ns, Ordering::AcqRel);
        BusTime(prev.saturating_add(ns))
    }

    /// Moves the clock to `t`; a `t` in the past leaves the clock where it is.
    pub fn advance_to(&self, t: BusTime) -> BusTime {
        let prev = self.0.fetch_max(t.0, Ordering::AcqRel);
        BusTime(prev.max(t.0))
    }
}

/// Where a transport takes its timestamps from.
#[derive(Clone, Debug, Default)]
pub enum BusClock {
    /// `CLOCK_MONOTONIC` (real time).
    #[default]
    Monotonic,
    /// A virtual clock advanced by the caller.
    Virtual(VirtualClock),
}

impl BusClock {
    /// The current time on this clock.
    pub fn now(&self) -> BusTime {
        match self {
            BusClock::Monotonic => BusTime::monotonic_now(),
            BusClock::Virtual(clock) => clock.now(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monotonic_clock_advances_like_instant() {
        let t0 = BusTime::monotonic_now();
        let i0 = std::time::Instant::now();
        std::thread::sleep(Duration::from_millis(20));
        let dt = BusTime::monotonic_now() - t0;
        let di = i0.elapsed();
        assert!(dt >= Duration::from_millis(20), "{dt:?}");
        let diff = dt.abs_diff(di);
        assert!(
            diff < Duration::from_millis(5),
            "bus clock {dt:?} vs Instant {di:?}"
        );
    }

    #[test]
    fn wall_clock_maps_to_the_past_on_the_monotonic_clock() {
        let now = BusTime::monotonic_now();
        let t = BusTime::from_wall_clock(SystemTime::now() - Duration::from_millis(100));
        let age = now - t;
        assert!(
            age >= Duration::from_millis(99) && age < Duration::from_millis(150),
            "{age:?}"
        );
        let future = BusTime::from_wall_clock(SystemTime::now() + Duration::from_secs(5));
        assert!(future >= now);
    }

    #[test]
    fn virtual_clock_never_goes_back() {
        let c = VirtualClock::new();
        let shared = c.clone();
        assert_eq!(
            c.advance(Duration::from_millis(5)),
            BusTime::from_nanos(5_000_000)
        );
        assert_eq!(shared.now(), BusTime::from_nanos(5_000_000));
        assert_eq!(
            c.advance_to(BusTime::from_nanos(1)),
            BusTime::from_nanos(5_000_000)
        );
        assert_eq!(
            c.advance_to(BusTime::from_nanos(7_000_000)),
            BusTime::from_nanos(7_000_000)
        );
        assert_eq!(
            BusClock::Virtual(shared).now(),
            BusTime::from_nanos(7_000_000)
        );
    }

    #[test]
    fn arithmetic_saturates() {
        let a = BusTime::from_nanos(10);
        let b = BusTime::from_nanos(30);
        assert_eq!(a - b, Duration::ZERO);
        assert_eq!(b - a, Duration::from_nanos(20));
        assert_eq!(a + Duration::from_nanos(5), BusTime::from_nanos(15));
        assert_eq!(BusTime::from_nanos(1_500_000_000).to_string(), "1.500000");
    }
}
