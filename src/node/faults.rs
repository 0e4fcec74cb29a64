//! Fault injection in the plant's bus layer: the
//! `[[fault]]` entries of a test scenario applied to the frames the plant receives and sends,
//! reproducibly from the scenario's seed.
//!
//! Owns how each fault acts on a frame: drop (a probability or every n-th), delay (fixed plus
//! uniform jitter), freeze a signal at a value, corrupt (flip bits, wrong length, bad rolling
//! counter), silence a message in a window (a dead ECU), and a transmit outage (bus-off); and
//! the record of which fault fired when. It must not decide what a fault means for a verdict.
//!
//! The random source is our own SplitMix64 rather than a crate's generator: a scenario's seed
//! must give the same faults on every machine and with every future dependency version, and
//! the generator is four lines.

use std::collections::VecDeque;

use crate::time::MonoTime;

use crate::bus::{Frame, TimestampedFrame};
use crate::codec::{Database, EncodeMode, Message};
use crate::config::{CorruptMode, Fault, FaultKind, MessageDirection, Rate};
use crate::sim::FaultFiring;

use super::lockstep::PlantFrameFilter;

/// SplitMix64: a tiny, fully specified generator (see the module doc).
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A fault resolved against the DBC.
struct Active {
    fault: Fault,
    /// The message it acts on (`None`: every frame, for `tx_outage`).
    message: Option<Message>,
    /// Signal index for `freeze`, counter signal index for `bad_counter`.
    signal: Option<usize>,
    seen: u64,
    firing: FaultFiring,
}

/// A fault that cannot be applied to this DBC.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct FaultError(pub String);

/// Applies a scenario's faults to the plant's frames.
pub struct FaultInjector {
    faults: Vec<Active>,
    rng: SplitMix64,
    held_rx: VecDeque<(MonoTime, TimestampedFrame)>,
    held_tx: VecDeque<(MonoTime, Frame)>,
    origin: MonoTime,
}

impl FaultInjector {
    /// Resolves `faults` against `db` (message and signal names), seeded with `seed`.
    pub fn new(db: &Database, faults: &[Fault], seed: u64) -> Result<Self, FaultError> {
        let mut active = Vec::new();
        for f in faults {
            let message = match f.message() {
                Some(name) => Some(db.message_by_name(name).cloned().ok_or_else(|| {
                    FaultError(format!("fault {}: the DBC has no message {name}", f.index))
                })?),
                None => None,
            };
            let signal = match (&f.kind, &message) {
                (
                    FaultKind::Freeze {
                        signal, message: m, ..
                    },
                    Some(msg),
                ) => Some(msg.signal_index(signal).ok_or_else(|| {
                    FaultError(format!(
                        "fault {}: the DBC has no signal {m}.{signal}",
                        f.index
                    ))
                })?),
                (
                    FaultKind::Corrupt {
                        mode: CorruptMode::BadCounter,
                        message: m,
                        ..
                    },
                    Some(msg),
                ) => Some(counter_signal(msg).ok_or_else(|| {
                    FaultError(format!(
                        "fault {}: {m} has no rolling counter (a signal named *Counter* or *Cnt*)",
                        f.index
                    ))
                })?),
                _ => None,
            };
            active.push(Active {
                firing: FaultFiring::new(f),
                fault: f.clone(),
                message,
                signal,
                seen: 0,
            });
        }
        Ok(FaultInjector {
            faults: active,
            rng: SplitMix64::new(seed),
            held_rx: VecDeque::new(),
            held_tx: VecDeque::new(),
            origin: MonoTime::ZERO,
        })
    }

    /// Fault windows count from `origin` (the start of the run; 0 in virtual time).
    pub fn with_origin(mut self, origin: MonoTime) -> Self {
        self.origin = origin;
        self
    }

    /// Which fault fired how often, and when.
    pub fn firings(&self) -> Vec<FaultFiring> {
        self.faults.iter().map(|a| a.firing.clone()).collect()
    }

    /// Runs `frame` through every fault of `direction`; `None` when it is dropped, with the
    /// delay it is to be held for otherwise.
    fn apply(
        &mut self,
        now: MonoTime,
        direction: MessageDirection,
        mut frame: Frame,
    ) -> Option<(Frame, u64)> {
        let t = now.as_nanos().saturating_sub(self.origin.as_nanos()) as f64 * 1e-9;
        let mut delay_ns = 0u64;
        for a in self.faults.iter_mut() {
            if a.fault.direction != direction || !a.fault.window.contains(t) {
                continue;
            }
            if let Some(m) = &a.message {
                if frame.id() != m.id {
                    continue;
                }
            }
            a.seen += 1;
            let hit = |rate: &Rate, seen: u64, rng: &mut SplitMix64| match rate {
                Rate::Probability(p) => rng.unit() < *p,
                Rate::EveryNth(n) => seen.is_multiple_of((*n).max(1)),
            };
            match &a.fault.kind {
                FaultKind::Silence { .. } | FaultKind::TxOutage => {
                    a.firing.fired(t);
                    return None;
                }
                FaultKind::Drop { rate, .. } => {
                    if hit(rate, a.seen, &mut self.rng) {
                        a.firing.fired(t);
                        return None;
                    }
                }
                FaultKind::Delay {
                    fixed_ms,
                    jitter_ms,
                    ..
                } => {
                    let jitter = jitter_ms * self.rng.unit();
                    delay_ns += ((fixed_ms + jitter) * 1e6) as u64;
                    a.firing.fired(t);
                }
                FaultKind::Freeze { value, .. } => {
                    if let (Some(m), Some(i)) = (&a.message, a.signal) {
                        if let Some(f) = rewrite(m, &frame, |values| values[i] = *value) {
                            frame = f;
                            a.firing.fired(t);
                        }
                    }
                }
                FaultKind::Corrupt { mode, rate, .. } => {
                    if !hit(rate, a.seen, &mut self.rng) {
                        continue;
                    }
                    let corrupted = match mode {
                        CorruptMode::FlipBits => {
                            let mut data = frame.data().to_vec();
                            if data.is_empty() {
                                None
                            } else {
                                let bit = (self.rng.next_u64() % (data.len() as u64 * 8)) as usize;
                                data[bit / 8] ^= 1 << (bit % 8);
                                Frame::classic(frame.id(), &data).ok()
                            }
                        }
                        CorruptMode::WrongLength => {
                            let data = frame.data();
                            let shorter = &data[..data
                                .len()
                                .saturating_sub(1 + (self.rng.next_u64() % 3) as usize)];
                            Frame::classic(frame.id(), shorter).ok()
                        }
                        CorruptMode::BadCounter => match (&a.message, a.signal) {
                            (Some(m), Some(i)) => {
                                let jump = 2.0 + (self.rng.next_u64() % 5) as f64;
                                let modulus = (1u64 << m.signals[i].size.min(16)) as f64;
                                rewrite(m, &frame, |values| {
                                    values[i] = (values[i] + jump) % modulus
                                })
                            }
                            _ => None,
                        },
                    };
                    if let Some(f) = corrupted {
                        frame = f;
                        a.firing.fired(t);
                    }
                }
            }
        }
        Some((frame, delay_ns))
    }
}

/// The rolling counter of a message: the first signal whose name says so.
fn counter_signal(m: &Message) -> Option<usize> {
    m.signals.iter().position(|s| {
        let n = s.name.to_ascii_lowercase();
        n.contains("counter") || n.contains("cnt")
    })
}

/// The frame with its decoded values changed by `change` and encoded again.
fn rewrite(m: &Message, frame: &Frame, change: impl FnOnce(&mut Vec<f64>)) -> Option<Frame> {
    let mut values = vec![0.0; m.signals.len()];
    m.decode(frame.data(), |i, v| values[i] = v).ok()?;
    change(&mut values);
    let mut data = [0u8; 64];
    let len = m
        .encode(&mut data, EncodeMode::Saturate, |i| Some(values[i]))
        .ok()?;
    Frame::new(m.id, &data[..len], m.is_fd).ok()
}

impl PlantFrameFilter for FaultInjector {
    fn on_receive(
        &mut self,
        now: MonoTime,
        frame: TimestampedFrame,
        out: &mut Vec<TimestampedFrame>,
    ) {
        if let Some((f, delay)) = self.apply(now, MessageDirection::Rx, frame.frame) {
            if delay == 0 {
                out.push(TimestampedFrame {
                    t: frame.t,
                    frame: f,
                });
            } else {
                let due = MonoTime::from_nanos(now.as_nanos() + delay);
                self.held_rx
                    .push_back((due, TimestampedFrame { t: due, frame: f }));
            }
        }
    }

    fn release(&mut self, now: MonoTime, out: &mut Vec<TimestampedFrame>) {
        self.held_rx.make_contiguous().sort_by_key(|(due, _)| *due);
        while self.held_rx.front().is_some_and(|(due, _)| *due <= now) {
            if let Some((_, f)) = self.held_rx.pop_front() {
                out.push(f);
            }
        }
    }

    fn on_send(&mut self, now: MonoTime, frame: Frame) -> Option<Frame> {
        let (f, delay) = self.apply(now, MessageDirection::Tx, frame)?;
        if delay == 0 {
            return Some(f);
        }
        self.held_tx
            .push_back((MonoTime::from_nanos(now.as_nanos() + delay), f));
        None
    }

    fn release_tx(&mut self, now: MonoTime, out: &mut Vec<Frame>) {
        self.held_tx.make_contiguous().sort_by_key(|(due, _)| *due);
        while self.held_tx.front().is_some_and(|(due, _)| *due <= now) {
            if let Some((_, f)) = self.held_tx.pop_front() {
                out.push(f);
            }
        }
    }
}
