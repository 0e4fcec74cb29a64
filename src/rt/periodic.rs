//! The one periodic schedule: the `k`-th slot of a period is due at
//! `origin + offset + k * period`, on absolute times, and a slot more than a period late skips
//! the missed ones (counted) instead of sending a burst.
//!
//! Owns the slot arithmetic only. It must not send, sleep or read a clock: the transmit side
//! ([`super::TxPlan`]), the ECUs and lock-step all hand it the time and act on what is due.

use std::time::Duration;

use crate::time::{duration_ns, MonoTime};

/// A periodic schedule on absolute times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Periodic {
    period_ns: u64,
    offset_ns: u64,
    origin: Option<MonoTime>,
    next: u64,
}

/// A slot that is due.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Due {
    /// The slot's ideal instant.
    pub ideal: MonoTime,
    /// Earlier slots that were missed (more than a period late) and are never sent.
    pub skipped: u64,
}

impl Periodic {
    /// A schedule of `period` whose origin is the time of its first [`Periodic::poll`] (an
    /// ECU's messages start when it is first polled). A zero period counts as 1 ns.
    pub fn from_first_poll(period: Duration) -> Self {
        Periodic {
            period_ns: duration_ns(period).max(1),
            offset_ns: 0,
            origin: None,
            next: 0,
        }
    }

    /// A schedule of `period` whose first slot is due at `origin + offset`.
    pub fn starting_at(period: Duration, offset: Duration, origin: MonoTime) -> Self {
        Periodic {
            period_ns: duration_ns(period).max(1),
            offset_ns: duration_ns(offset),
            origin: Some(origin),
            next: 0,
        }
    }

    fn ideal(&self, origin: MonoTime, k: u64) -> MonoTime {
        origin
            .plus_ns(self.offset_ns)
            .plus_ns(k.saturating_mul(self.period_ns))
    }

    /// When the next slot is due; `None` before the first poll of a schedule that starts then.
    pub fn next_due(&self) -> Option<MonoTime> {
        self.origin.map(|o| self.ideal(o, self.next))
    }

    /// The slot due at `now`, if one is (then the schedule moves past it). At most one slot
    /// is reported per call: when several have passed, the latest is due and the others are
    /// counted in [`Due::skipped`].
    pub fn poll(&mut self, now: MonoTime) -> Option<Due> {
        let origin = *self.origin.get_or_insert(now);
        if now < self.ideal(origin, self.next) {
            return None;
        }
        let latest = now.saturating_since(self.ideal(origin, 0)) / self.period_ns;
        let skipped = latest.saturating_sub(self.next);
        self.next = self.next.max(latest);
        let ideal = self.ideal(origin, self.next);
        self.next += 1;
        Some(Due { ideal, skipped })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: u64 = 1_000_000;

    fn at(ms: u64) -> MonoTime {
        MonoTime::from_nanos(ms * MS)
    }

    #[test]
    fn first_poll_starts_the_schedule_and_missed_slots_are_skipped() {
        let mut p = Periodic::from_first_poll(Duration::from_millis(10));
        assert_eq!(p.next_due(), None);
        assert_eq!(
            p.poll(at(3)),
            Some(Due {
                ideal: at(3),
                skipped: 0
            })
        );
        assert_eq!(p.poll(at(12)), None);
        assert_eq!(p.next_due(), Some(at(13)));
        assert_eq!(p.poll(at(13)).map(|d| d.ideal), Some(at(13)));
        // 35 ms late for the slot at 23: the slots at 23, 33, 43 passed, 53 is due.
        assert_eq!(
            p.poll(at(58)),
            Some(Due {
                ideal: at(53),
                skipped: 3
            })
        );
        assert_eq!(p.poll(at(60)), None);
    }

    #[test]
    fn an_offset_shifts_every_slot() {
        let mut p =
            Periodic::starting_at(Duration::from_millis(10), Duration::from_millis(2), at(100));
        assert_eq!(p.next_due(), Some(at(102)));
        assert_eq!(p.poll(at(101)), None);
        assert_eq!(p.poll(at(102)).map(|d| d.ideal), Some(at(102)));
        assert_eq!(p.next_due(), Some(at(112)));
    }
}
