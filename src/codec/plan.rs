//! The word plan of a classic frame: each signal compiled at load into one small, flat step.
//!
//! Owns the fast path of messages whose signals all lie in the first 8 bytes (`word_only`):
//! each signal becomes a [`WordStep`] of shifts, select masks, integer clamp bounds and scaling
//! constants, so that decoding a frame is two word loads and, per signal, a select, two shifts,
//! a conversion and a multiply-add, and encoding is the reverse OR-ed into two words written
//! once. The steps of a message lie side by side (`Message::steps`), away from the names and
//! tables of `Signal`. Every step computes exactly what the general path of `frame` computes
//! over `Signal` and `layout` (bit for bit; `tests/suite/codec_proptest.rs` checks both against each
//! other and cantools' vectors check the result), only with the choices made once at load.
//! It must not know about multiplexing, strict encoding or value tables (that is `frame`), nor
//! about files.

use super::layout::ByteOrder;
use super::signal::{Signal, ValueKind};

/// How a step turns its raw bits into a number and back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StepKind {
    /// Signed or unsigned of at most [`SMALL_BITS`] bits: clamped and rounded as a double
    /// without a branch (see [`WordStep::small_raw_to_bits`]).
    Small,
    /// Signed, or unsigned of at most 63 bits: an `i64` either way (one conversion to f64).
    Int,
    /// Unsigned of 64 bits.
    Uint64,
    /// IEEE single.
    Float32,
    /// IEEE double.
    Float64,
}

/// Integers of at most this many bits take the branch-free path: their bounds lie well inside
/// the doubles of the magic-number rounding (below 2^51 in magnitude).
const SMALL_BITS: u32 = 50;

/// 1.5 * 2^52: adding it to a double of magnitude below 2^51 rounds it to an integer, half to
/// even (the FPU's rounding), and leaves that integer in the low mantissa bits.
const MAGIC: f64 = 6_755_399_441_055_744.0;

/// One signal of a classic frame, compiled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WordStep {
    /// All ones for a big-endian (Motorola) signal, else 0: selects the word branch-free.
    be_select: u64,
    /// Left shift that puts the signal's most significant bit at bit 63 of its word.
    lshift: u32,
    /// Right shift from there down to bit 0: `64 - size`.
    rshift: u32,
    /// Shift of the signal's least significant bit in its word (for encoding).
    word_shift: u32,
    /// True for a signed integer: sign-extend with an arithmetic shift.
    signed: bool,
    kind: StepKind,
    /// `size` low bits set.
    mask: u64,
    factor: f64,
    offset: f64,
    /// `1 / factor` when that is exact (factor a power of two), so that encoding may
    /// multiply instead of divide and still get the quotient bit for bit.
    exact_inverse: Option<f64>,
    /// Smallest and largest raw integer the bits hold (for `Int`).
    lo: i64,
    hi: i64,
    /// The same bounds as doubles (exact for `Small`).
    lo_f: f64,
    hi_f: f64,
    /// Bits of a missing value in saturating mode (the start value, else 0).
    default_bits: u64,
}

/// The reciprocal of `factor` if multiplying by it gives exactly the quotient: `factor` is a
/// power of two and both it and its reciprocal are normal numbers.
fn exact_inverse(factor: f64) -> Option<f64> {
    const MANTISSA: u64 = (1u64 << 52) - 1;
    let inv = 1.0 / factor;
    let power_of_two = factor.to_bits() & MANTISSA == 0;
    (factor.is_normal() && inv.is_normal() && power_of_two).then_some(inv)
}

impl WordStep {
    /// Compile a signal that lies in the first 8 bytes (`layout.in_first_word()`).
    pub(crate) fn compile(s: &Signal) -> WordStep {
        let size = s.size;
        let word_shift = s.layout.word_shift();
        let kind = match s.kind {
            ValueKind::Signed | ValueKind::Unsigned if size <= SMALL_BITS => StepKind::Small,
            ValueKind::Signed => StepKind::Int,
            ValueKind::Unsigned if size < 64 => StepKind::Int,
            ValueKind::Unsigned => StepKind::Uint64,
            ValueKind::Float32 => StepKind::Float32,
            ValueKind::Float64 => StepKind::Float64,
        };
        let (lo, hi) = match s.raw_range() {
            Some((lo, hi)) => (
                lo.clamp(i64::MIN.into(), i64::MAX.into()) as i64,
                hi.clamp(i64::MIN.into(), i64::MAX.into()) as i64,
            ),
            None => (0, 0),
        };
        let mut step = WordStep {
            be_select: if s.byte_order == ByteOrder::BigEndian {
                u64::MAX
            } else {
                0
            },
            lshift: 64 - word_shift - size,
            rshift: 64 - size,
            word_shift,
            signed: s.kind == ValueKind::Signed,
            kind,
            mask: s.layout.mask(),
            factor: s.factor,
            offset: s.offset,
            exact_inverse: exact_inverse(s.factor),
            lo,
            hi,
            lo_f: lo as f64,
            hi_f: hi as f64,
            default_bits: 0,
        };
        step.default_bits = match s.start_value {
            Some(raw) => step.raw_to_bits(raw),
            None => 0,
        };
        step
    }

    /// The word this signal lies in, of the frame read as a little-endian and a big-endian word.
    #[inline(always)]
    fn word(&self, le: u64, be: u64) -> u64 {
        (le & !self.be_select) | (be & self.be_select)
    }

    /// The signal's raw bits.
    #[inline(always)]
    pub(crate) fn bits(&self, le: u64, be: u64) -> u64 {
        (self.word(le, be) << self.lshift) >> self.rshift
    }

    /// The signal's physical value: raw * factor + offset.
    #[inline(always)]
    pub(crate) fn physical(&self, le: u64, be: u64) -> f64 {
        let top = self.word(le, be) << self.lshift;
        let raw = if matches!(self.kind, StepKind::Small | StepKind::Int) {
            let arith = (top as i64) >> self.rshift;
            let logic = (top >> self.rshift) as i64;
            (if self.signed { arith } else { logic }) as f64
        } else {
            let bits = top >> self.rshift;
            match self.kind {
                StepKind::Uint64 => bits as f64,
                StepKind::Float32 => f64::from(f32::from_bits(bits as u32)),
                _ => f64::from_bits(bits),
            }
        };
        raw * self.factor + self.offset
    }

    /// Bits of a raw value, clamped to what the bits hold (NaN gives 0), already masked.
    #[inline(always)]
    fn raw_to_bits(&self, raw: f64) -> u64 {
        if self.kind == StepKind::Small {
            return self.small_raw_to_bits(raw);
        }
        if self.kind == StepKind::Int {
            // `as` saturates at i64's bounds and maps NaN to 0; then the signal's bounds.
            let r = round_half_even(raw) as i64;
            return r.clamp(self.lo, self.hi) as u64 & self.mask;
        }
        match self.kind {
            StepKind::Uint64 => round_half_even(raw) as u64,
            StepKind::Float32 => u64::from((raw as f32).to_bits()),
            _ => raw.to_bits(),
        }
    }

    /// `raw_to_bits` of a `Small` integer, without a branch: clamping to the integer bounds
    /// before rounding gives what rounding then clamping gives (the bounds are integers), the
    /// comparisons pass NaN through (then replaced by 0), and the magic addition rounds half
    /// to even exactly as `round_half_even` does for these magnitudes.
    #[inline(always)]
    fn small_raw_to_bits(&self, raw: f64) -> u64 {
        let c = if raw > self.hi_f { self.hi_f } else { raw };
        let c = if c < self.lo_f { self.lo_f } else { c };
        let int = (c + MAGIC).to_bits().wrapping_sub(MAGIC.to_bits()) as i64;
        let int = if raw.is_nan() { 0 } else { int };
        int as u64 & self.mask
    }

    /// Bits of a physical value, clamped to the bits (saturating mode), already masked.
    #[inline(always)]
    pub(crate) fn encode_saturating(&self, physical: f64) -> u64 {
        let d = physical - self.offset;
        let raw = match self.exact_inverse {
            Some(inv) => d * inv,
            None => d / self.factor,
        };
        self.raw_to_bits(raw)
    }

    /// Bits for a missing value in saturating mode.
    #[inline(always)]
    pub(crate) fn default_bits(&self) -> u64 {
        self.default_bits
    }

    /// OR masked `bits` into the little-endian and big-endian words.
    #[inline(always)]
    pub(crate) fn insert(&self, le: &mut u64, be: &mut u64, bits: u64) {
        let v = bits << self.word_shift;
        *le |= v & !self.be_select;
        *be |= v & self.be_select;
    }
}

/// The steps of a message whose signals all lie in the first 8 bytes, in signal order.
pub(crate) fn compile(signals: &[Signal]) -> Vec<WordStep> {
    signals.iter().map(WordStep::compile).collect()
}

/// The frame's first bytes (at most 8) as a little-endian and a big-endian word.
#[inline(always)]
pub(crate) fn read_words(data: &[u8]) -> (u64, u64) {
    let buf: [u8; 8] = match data.try_into() {
        Ok(b) => b,
        Err(_) => {
            let mut b = [0u8; 8];
            b[..data.len()].copy_from_slice(data);
            b
        }
    };
    let le = u64::from_le_bytes(buf);
    (le, le.swap_bytes())
}

/// Store the two words into a frame of at most 8 bytes.
#[inline(always)]
pub(crate) fn write_words(out: &mut [u8], le: u64, be: u64) {
    let bytes = (le | be.swap_bytes()).to_le_bytes();
    // One 8-byte store for a full frame: a variable-length copy would be a library call whose
    // byte stores the caller's 8-byte load of the frame cannot forward from.
    match <&mut [u8; 8]>::try_from(&mut *out) {
        Ok(full) => *full = bytes,
        Err(_) => {
            let n = out.len();
            out.copy_from_slice(&bytes[..n]);
        }
    }
}

/// Round half to even, as Python's `round` (and `f64::round_ties_even`), without the library
/// call that `round_ties_even` becomes on baseline x86-64: adding and subtracting 2^52 rounds
/// in the FPU's round-to-nearest-even mode. Values of 2^52 and more are already integers.
#[inline]
pub(crate) fn round_half_even(x: f64) -> f64 {
    const TWO_52: f64 = 4_503_599_627_370_496.0;
    let a = x.abs();
    if a < TWO_52 {
        let r = (a + TWO_52) - TWO_52;
        r.copysign(x)
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::exact_inverse;

    #[test]
    fn only_powers_of_two_multiply() {
        assert_eq!(exact_inverse(1.0), Some(1.0));
        assert_eq!(exact_inverse(2.0), Some(0.5));
        assert_eq!(exact_inverse(-0.25), Some(-4.0));
        for f in [0.1, 0.01, 3.0, 1e-5, f64::MIN_POSITIVE / 2.0, 0.0, f64::MAX] {
            assert_eq!(exact_inverse(f), None, "{f}");
        }
        // 2^1023: its reciprocal 2^-1023 is subnormal.
        assert_eq!(exact_inverse(f64::from_bits(0x7FE0_0000_0000_0000)), None);
    }
}
