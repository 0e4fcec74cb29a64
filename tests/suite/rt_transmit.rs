//! The periodic-transmit scheduler: each message on its own absolute grid, missed periods
//! skipped and counted, failures counted, period errors recorded. Timing bounds are loose;
//! `scripts/bench-timing.sh` measures the period error.

use std::time::Duration;

use hillsim::time::{MonoTime, VirtualClock};

use hillsim::rt::{PeriodicMessage, PreciseTimer, TxError, TxScheduler};

fn msg(name: &str, period_ms: u64, offset_ms: u64) -> PeriodicMessage {
    PeriodicMessage {
        name: name.into(),
        period: Duration::from_millis(period_ms),
        offset: Duration::from_millis(offset_ms),
    }
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

#[test]
fn each_message_keeps_its_own_absolute_grid() {
    let rt = runtime();
    let (report, calls, start) = rt.block_on(async {
        let sched = TxScheduler::new(vec![msg("Fast", 10, 0), msg("Slow", 25, 3)]).unwrap();
        let start = MonoTime::now().plus(Duration::from_millis(5));
        let mut calls: Vec<(usize, MonoTime)> = Vec::new();
        let stop = tokio::time::sleep(Duration::from_millis(400));
        let report = sched
            .run(start, stop, |i, ideal| {
                calls.push((i, ideal));
                true
            })
            .await
            .unwrap();
        (report, calls, start)
    });
    // The stop timer itself may fire late on a loaded machine: count against the time the
    // schedule really ran.
    let ran_ns = MonoTime::now().saturating_since(start);
    let [fast, slow] = &report.messages[..] else {
        panic!("two reports");
    };
    assert_eq!((fast.name.as_str(), slow.name.as_str()), ("Fast", "Slow"));
    for (i, m, period, offset) in [(0, fast, 10_000_000, 0), (1, slow, 25_000_000, 3_000_000)] {
        let ideals: Vec<u64> = calls
            .iter()
            .filter(|c| c.0 == i)
            .map(|c| c.1.saturating_since(start) - offset)
            .collect();
        assert_eq!(ideals.len() as u64, m.sent);
        assert_eq!(m.failed, 0);
        // Every ideal instant is on the grid, and consecutive ones are a period apart unless
        // periods were skipped (counted).
        // A first transmission more than a period late skips the slots before it (counted).
        assert_eq!(
            ideals[0] % period,
            0,
            "{}: first transmission on the grid",
            m.name
        );
        let mut skipped = ideals[0] / period;
        for w in ideals.windows(2) {
            assert_eq!(w[1] % period, 0);
            skipped += (w[1] - w[0]) / period - 1;
        }
        assert_eq!(skipped, m.skipped, "{}", m.name);
        // Loose: over the time it ran the count is right within the skips and two periods.
        let expected = ran_ns.saturating_sub(offset) / period;
        assert!(
            (m.sent + m.skipped).abs_diff(expected) <= 2,
            "{}: {} sent + {} skipped, expected about {expected}",
            m.name,
            m.sent,
            m.skipped
        );
        let p = m.period_error.percentiles();
        assert_eq!(p.count, m.sent);
        assert_eq!(
            m.period_error.negative(),
            0,
            "never sent before its instant"
        );
        assert!(
            p.p50_ns < 5_000_000,
            "{}: median error {} ns",
            m.name,
            p.p50_ns
        );
    }
}

#[test]
fn missed_periods_are_skipped_not_burst() {
    let rt = runtime();
    let report = rt.block_on(async {
        let sched = TxScheduler::new(vec![msg("Stalled", 10, 0)]).unwrap();
        let start = MonoTime::now().plus(Duration::from_millis(2));
        let mut n = 0;
        let stop = tokio::time::sleep(Duration::from_millis(200));
        sched
            .run(start, stop, |_, _| {
                n += 1;
                if n == 3 {
                    // A 45 ms stall of the runtime at period 2 (20 ms): periods 3, 4 and 5 pass
                    // unsent, the next send is period 6's (60 ms).
                    std::thread::sleep(Duration::from_millis(45));
                }
                n % 2 == 0
            })
            .await
            .unwrap()
    });
    let m = &report.messages[0];
    assert!(m.skipped >= 3, "skipped {}", m.skipped);
    assert!(
        m.sent > 0 && m.failed > 0,
        "sent {} failed {}",
        m.sent,
        m.failed
    );
    let p = m.period_error.percentiles();
    // The send after the stall is the latest period's, so no error approaches the stall.
    assert!(
        p.max_ns < 40_000_000,
        "max error {} ns: a burst of stale periods",
        p.max_ns
    );
}

#[test]
fn a_zero_cycle_time_is_refused_by_name() {
    let err = TxScheduler::new(vec![msg("Ok", 10, 0), msg("Broken", 0, 0)])
        .err()
        .unwrap();
    assert_eq!(
        err,
        TxError::ZeroPeriod {
            name: "Broken".into()
        }
    );
    assert!(err.to_string().contains("Broken"));
}

#[test]
fn precise_timer_wakes_at_or_after_the_instant() {
    let rt = runtime();
    rt.block_on(async {
        let mut timer = PreciseTimer::new().unwrap();
        for k in 1..=20u64 {
            let t = MonoTime::now().plus_ns(k * 137_000);
            timer.sleep_until(t).await.unwrap();
            let woke = MonoTime::now();
            assert!(woke >= t, "woke {} ns early", t.saturating_since(woke));
        }
        // An instant in the past returns at once.
        let past = MonoTime::from_nanos(MonoTime::now().as_nanos() - 1_000_000);
        timer.sleep_until(past).await.unwrap();
    });
}

#[test]
fn the_plan_in_virtual_time_fires_on_the_grid_with_zero_error() {
    use hillsim::rt::TxPlan;
    let clock = VirtualClock::default();
    let mut plan = TxPlan::new(vec![msg("A", 10, 0), msg("B", 20, 5)], MonoTime::ZERO).unwrap();
    let mut sent: Vec<(usize, u64)> = Vec::new();
    // Lock-step at 1 ms for 100 ms, with a 35 ms stall at 50 ms.
    let mut t = 0u64;
    while t <= 100 {
        plan.fire_due(&clock, |i, ideal| {
            sent.push((i, ideal.as_nanos() / 1_000_000));
            true
        });
        let step = if t == 50 { 35 } else { 1 };
        clock.advance(Duration::from_millis(step));
        t += step;
    }
    let a: Vec<u64> = sent.iter().filter(|s| s.0 == 0).map(|s| s.1).collect();
    let b: Vec<u64> = sent.iter().filter(|s| s.0 == 1).map(|s| s.1).collect();
    // The stall ends at 85 ms: A resumes with 80 (60, 70 skipped), B with 85 (65 skipped).
    assert_eq!(a, vec![0, 10, 20, 30, 40, 50, 80, 90, 100]);
    assert_eq!(b, vec![5, 25, 45, 85]);
    let r = plan.into_report();
    assert_eq!((r.messages[0].skipped, r.messages[1].skipped), (2, 1));
    let pa = r.messages[0].period_error.percentiles();
    // On the 1 ms grid every send is exact except A's first after the stall: period 80 sent
    // at 85 ms (B's 85 is on time).
    assert_eq!(pa.p50_ns, 0);
    assert_eq!(pa.max_ns, 5_000_000);
}
