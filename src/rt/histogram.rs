//! Latency histograms for the real-time core: tick lateness, input-apply latency, step time,
//! transmit period error; and their percentile summary.
//!
//! Owns [`LatencyHistogram`] and [`Percentiles`]. It must not read clocks: callers record
//! nanosecond values. Backed by the `hdrhistogram` crate with its buckets allocated once at
//! creation (1 ns to 60 s, 2 significant digits, so a percentile is within 1 % of the value),
//! so recording on the physics thread allocates nothing. The exact maximum and the count of
//! values beyond the range are kept beside it, so an outlier is never hidden by saturation.

use std::fmt;

use hdrhistogram::Histogram;

/// Largest value the buckets resolve [ns] (60 s); larger values count in the top bucket and in
/// [`LatencyHistogram::saturated`], with the exact maximum kept.
pub const HIGHEST_NS: u64 = 60_000_000_000;

/// A histogram of nanosecond values with fixed buckets.
#[derive(Debug, Clone)]
pub struct LatencyHistogram {
    h: Histogram<u64>,
    max: u64,
    negative: u64,
    saturated: u64,
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self::new()
    }
}

impl LatencyHistogram {
    /// An empty histogram; allocates its buckets now, never while recording.
    pub fn new() -> Self {
        LatencyHistogram {
            h: Histogram::new_with_bounds(1, HIGHEST_NS, 2).expect("valid histogram bounds"),
            max: 0,
            negative: 0,
            saturated: 0,
        }
    }

    /// Records a value [ns].
    pub fn record(&mut self, ns: u64) {
        if ns > HIGHEST_NS {
            self.saturated += 1;
        }
        self.h.saturating_record(ns);
        self.max = self.max.max(ns);
    }

    /// Records a signed value [ns]: a negative one (an event before its ideal time) counts as
    /// 0 and in [`LatencyHistogram::negative`].
    pub fn record_signed(&mut self, ns: i64) {
        if ns < 0 {
            self.negative += 1;
            self.record(0);
        } else {
            self.record(ns as u64);
        }
    }

    /// Number of values recorded.
    pub fn count(&self) -> u64 {
        self.h.len()
    }

    /// Values that were negative (recorded as 0).
    pub fn negative(&self) -> u64 {
        self.negative
    }

    /// Values beyond [`HIGHEST_NS`].
    pub fn saturated(&self) -> u64 {
        self.saturated
    }

    /// Number of values above `ns`.
    pub fn count_above(&self, ns: u64) -> u64 {
        let at_or_below: u64 = self
            .h
            .iter_recorded()
            .filter(|v| v.value_iterated_to() <= ns)
            .map(|v| v.count_at_value())
            .sum();
        self.count() - at_or_below
    }

    /// Adds every value of `other`.
    pub fn merge(&mut self, other: &LatencyHistogram) {
        self.h.add(&other.h).expect("same bounds");
        self.max = self.max.max(other.max);
        self.negative += other.negative;
        self.saturated += other.saturated;
    }

    /// The summary: p50, p99, p99.9 and the exact maximum.
    pub fn percentiles(&self) -> Percentiles {
        if self.count() == 0 {
            return Percentiles::default();
        }
        let q = |q: f64| self.h.value_at_quantile(q).min(self.max);
        Percentiles {
            count: self.count(),
            p50_ns: q(0.50),
            p99_ns: q(0.99),
            p999_ns: q(0.999),
            max_ns: self.max,
            mean_ns: self.h.mean(),
        }
    }
}

/// Percentiles of a [`LatencyHistogram`] [ns].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Percentiles {
    /// Number of values.
    pub count: u64,
    /// Median.
    pub p50_ns: u64,
    /// 99th percentile.
    pub p99_ns: u64,
    /// 99.9th percentile.
    pub p999_ns: u64,
    /// Exact maximum.
    pub max_ns: u64,
    /// Mean.
    pub mean_ns: f64,
}

impl fmt::Display for Percentiles {
    /// `p50 1.2 us  p99 3.4 us  p99.9 10.0 us  max 55.1 us  (n = 60000)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let us = |ns: u64| ns as f64 / 1e3;
        write!(
            f,
            "p50 {:.1} us  p99 {:.1} us  p99.9 {:.1} us  max {:.1} us  (n = {})",
            us(self.p50_ns),
            us(self.p99_ns),
            us(self.p999_ns),
            us(self.max_ns),
            self.count
        )
    }
}
