//! The latest-value mailbox: no torn values under a concurrent writer and reader, sequence
//! numbers and freshness as documented.

use std::sync::atomic::{AtomicBool, Ordering};

use hillsim::time::MonoTime;
use std::sync::Arc;

use hillsim::rt::mailbox;

/// A value whose fields must agree: every field is derived from `n`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Agreeing {
    n: u64,
    not_n: u64,
    square: u128,
    bytes: [u8; 40],
    half: f64,
}

impl Agreeing {
    fn of(n: u64) -> Self {
        Agreeing {
            n,
            not_n: !n,
            square: u128::from(n) * u128::from(n),
            bytes: [(n % 251) as u8; 40],
            half: n as f64 / 2.0,
        }
    }

    fn consistent(&self) -> bool {
        *self == Agreeing::of(self.n)
    }
}

#[test]
fn concurrent_writer_and_reader_never_see_a_torn_value() {
    const N: u64 = 2_000_000;
    let (mut tx, mut rx) = mailbox(Agreeing::of(0));
    let done = Arc::new(AtomicBool::new(false));
    let writer_done = Arc::clone(&done);
    let writer = std::thread::spawn(move || {
        for n in 1..=N {
            tx.publish_at(Agreeing::of(n), MonoTime::from_nanos(n));
        }
        writer_done.store(true, Ordering::Release);
    });
    let mut reads = 0u64;
    let mut fresh_reads = 0u64;
    let mut last = 0u64;
    loop {
        let finished = done.load(Ordering::Acquire);
        let p = rx.poll();
        let v = p.latest;
        assert!(v.value.consistent(), "torn value read: {:?}", v.value);
        assert_eq!(v.seq, v.value.n, "sequence number and value disagree");
        assert_eq!(
            v.arrival,
            MonoTime::from_nanos(v.value.n),
            "arrival stamp travels with its value"
        );
        assert!(
            v.seq >= last,
            "values went backwards: {} after {}",
            v.seq,
            last
        );
        assert_eq!(p.fresh, v.seq != last);
        if p.fresh {
            fresh_reads += 1;
            assert_eq!(p.overwritten, v.seq - last - 1);
        }
        last = v.seq;
        reads += 1;
        if finished {
            break;
        }
    }
    writer.join().unwrap();
    let p = rx.poll();
    assert_eq!(
        p.latest.value.n, N,
        "the last value published is the one held"
    );
    assert!(
        fresh_reads > 1,
        "reader saw only {fresh_reads} new values in {reads} reads"
    );
}

#[test]
fn poll_reports_freshness_and_values_overwritten() {
    let (mut tx, mut rx) = mailbox(7u32);
    let p = rx.poll();
    assert_eq!((p.latest.value, p.latest.seq, p.fresh), (7, 0, false));
    tx.publish_at(1, MonoTime::from_nanos(10));
    tx.publish_at(2, MonoTime::from_nanos(20));
    tx.publish_at(3, MonoTime::from_nanos(30));
    let p = rx.poll();
    assert_eq!((p.latest.value, p.latest.seq, p.fresh), (3, 3, true));
    assert_eq!(p.latest.arrival, MonoTime::from_nanos(30));
    assert_eq!(p.overwritten, 2);
    let p = rx.poll();
    assert_eq!((p.latest.value, p.fresh, p.overwritten), (3, false, 0));
    assert_eq!(rx.take_new(), None);
    tx.publish(4);
    let s = rx.take_new().expect("a new value");
    assert_eq!(s.value, 4);
    assert!(s.arrival.as_nanos() > 0, "publish stamps CLOCK_MONOTONIC");
    assert_eq!(tx.published(), 4);
}
