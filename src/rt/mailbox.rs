//! Latest-value mailboxes between the tokio I/O side and the physics thread.
//!
//! Owns [`mailbox`], its [`MailboxWriter`] and [`MailboxReader`] halves, and the [`Stamped`]
//! slot they carry. It must not interpret the values: inputs and outputs are defined by
//! `rt::physics` and whoever binds the bus.
//!
//! A mailbox holds one value, the latest: a writer never waits for the reader and the reader
//! never waits for the writer, and an older value that was not read is simply replaced. It is
//! the `triple_buffer` crate (a well-kept wait-free single-producer single-consumer triple
//! buffer: three slots, ownership exchanged by one atomic swap), so neither side can tear a
//! value or block the other; no lock exists that the I/O side could hold while the physics
//! thread waits. The halves are not `Clone`, which keeps one writer and one reader.
//!
//! Every value carries the time it arrived (for an input: when its frame was received) and a
//! sequence number, so the physics thread can measure "frame arrived -> tick that applies it"
//! and see how many values it never saw.

use crate::time::MonoTime;

/// A value with the time it arrived and its sequence number (1 for the first published).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stamped<T> {
    /// The value.
    pub value: T,
    /// When it arrived (the frame's receive time, or the time of publishing).
    pub arrival: MonoTime,
    /// Number of values published so far, this one included; 0 for the initial value.
    pub seq: u64,
}

/// Creates a mailbox holding `initial` (sequence 0, not reported as new).
pub fn mailbox<T: Copy + Send>(initial: T) -> (MailboxWriter<T>, MailboxReader<T>) {
    let (input, output) = triple_buffer::triple_buffer(&Stamped {
        value: initial,
        arrival: MonoTime::ZERO,
        seq: 0,
    });
    (
        MailboxWriter { input, seq: 0 },
        MailboxReader {
            output,
            last_seq: 0,
        },
    )
}

/// The writing half: replaces the value, never waits.
pub struct MailboxWriter<T: Copy + Send> {
    input: triple_buffer::Input<Stamped<T>>,
    seq: u64,
}

impl<T: Copy + Send> MailboxWriter<T> {
    /// Publishes `value`, stamped with the time now on `CLOCK_MONOTONIC`.
    pub fn publish(&mut self, value: T) {
        self.publish_at(value, MonoTime::now());
    }

    /// Publishes `value` stamped with `arrival` (a receive timestamp, or virtual time).
    pub fn publish_at(&mut self, value: T, arrival: MonoTime) {
        self.seq += 1;
        self.input.write(Stamped {
            value,
            arrival,
            seq: self.seq,
        });
    }

    /// Number of values published.
    pub fn published(&self) -> u64 {
        self.seq
    }
}

/// The reading half: takes the latest value, never waits.
pub struct MailboxReader<T: Copy + Send> {
    output: triple_buffer::Output<Stamped<T>>,
    last_seq: u64,
}

/// What [`MailboxReader::poll`] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Polled<T> {
    /// The latest value.
    pub latest: Stamped<T>,
    /// True when it was published since the previous poll.
    pub fresh: bool,
    /// Values published since the previous poll and replaced before this one could read them.
    pub overwritten: u64,
}

impl<T: Copy + Send> MailboxReader<T> {
    /// The latest value, and whether it is new since the last poll.
    pub fn poll(&mut self) -> Polled<T> {
        self.output.update();
        let latest = *self.output.output_buffer();
        let fresh = latest.seq != self.last_seq;
        let overwritten = latest.seq.saturating_sub(self.last_seq).saturating_sub(1);
        self.last_seq = latest.seq;
        Polled {
            latest,
            fresh,
            overwritten,
        }
    }

    /// The latest value if one was published since the last poll.
    pub fn take_new(&mut self) -> Option<Stamped<T>> {
        let p = self.poll();
        p.fresh.then_some(p.latest)
    }
}
