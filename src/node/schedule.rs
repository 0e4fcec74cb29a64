//! Periodic schedules on absolute bus times, for virtual-time runs and ECUs.
//!
//! Owns the slot arithmetic of a period (due at `start + k * period`, missed slots skipped and
//! not sent twice). It must not send anything.

use crate::time::MonoTime;

/// A periodic schedule on absolute times: due at `start + k * period`.
#[derive(Debug, Clone, Copy)]
pub struct Schedule {
    next: Option<MonoTime>,
    period_ns: u64,
}

impl Schedule {
    /// A schedule with `period_ns`, first due at the first poll.
    pub fn new(period_ns: u64) -> Self {
        Schedule {
            next: None,
            period_ns: period_ns.max(1),
        }
    }

    /// True (and advanced to the next slot) when a slot is due at `now`; missed slots are
    /// skipped, so at most one is reported per call.
    pub fn due(&mut self, now: MonoTime) -> bool {
        let next = *self.next.get_or_insert(now);
        if now < next {
            return false;
        }
        let behind = (now.as_nanos() - next.as_nanos()) / self.period_ns;
        self.next = Some(MonoTime::from_nanos(
            next.as_nanos() + (behind + 1) * self.period_ns,
        ));
        true
    }
}
