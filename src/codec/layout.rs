//! Where a signal's bits lie in a frame, compiled once at load.
//!
//! Owns the translation of a DBC start bit, size and byte order into a byte range, a shift and
//! a mask, and the extraction and insertion of raw bit patterns with them. It must not know
//! about factors, offsets, value tables or multiplexing (that is `frame`), nor about files.
//!
//! Numbering: Intel (little-endian) signals count bit `i` as bit `i % 8` of byte `i / 8` and
//! grow upwards from the start bit (the least significant bit). Motorola (big-endian) signals
//! give the most significant bit in the same numbering and grow towards the following bytes;
//! in "network order" (bit 0 is the most significant bit of byte 0) that bit is
//! `8 * (start / 8) + 7 - start % 8`, and the signal occupies the `size` network bits after it.

/// Byte order of a signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ByteOrder {
    /// Intel, `@1` in a DBC file.
    LittleEndian,
    /// Motorola, `@0` in a DBC file.
    BigEndian,
}

/// Compiled position of one signal: at most 9 bytes (64 bits at any bit offset).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// First byte touched.
    pub first_byte: usize,
    /// One past the last byte touched: a frame shorter than this cannot hold the signal.
    pub end_byte: usize,
    /// Right shift from the assembled bytes to the signal's least significant bit.
    shift: u32,
    /// `size` low bits set.
    mask: u64,
    order: ByteOrder,
    /// Right shift of the signal in the frame's first 8 bytes read as one little-endian
    /// (Intel) or big-endian (Motorola) `u64`; meaningful when `end_byte <= 8`.
    word_shift: u32,
}

impl Layout {
    /// Compile a layout; `size` must be 1 to 64.
    pub fn new(start_bit: u32, size: u32, order: ByteOrder) -> Layout {
        debug_assert!((1..=64).contains(&size));
        let mask = if size == 64 {
            u64::MAX
        } else {
            (1u64 << size) - 1
        };
        match order {
            ByteOrder::LittleEndian => {
                let first = start_bit / 8;
                let last = (start_bit + size - 1) / 8;
                Layout {
                    first_byte: first as usize,
                    end_byte: last as usize + 1,
                    shift: start_bit % 8,
                    mask,
                    order,
                    word_shift: start_bit.min(63),
                }
            }
            ByteOrder::BigEndian => {
                let msb = network_bit(start_bit);
                let first = msb / 8;
                let last = (msb + size - 1) / 8;
                let n_bytes = last - first + 1;
                Layout {
                    first_byte: first as usize,
                    end_byte: last as usize + 1,
                    shift: 8 * n_bytes - (msb % 8) - size,
                    mask,
                    order,
                    word_shift: 64u32.saturating_sub(msb + size).min(63),
                }
            }
        }
    }

    /// The bits of the signal as an unsigned pattern. `data` must hold `end_byte` bytes.
    #[inline]
    pub fn extract(&self, data: &[u8]) -> u64 {
        let bytes = &data[self.first_byte..self.end_byte];
        let acc: u128 = match self.order {
            ByteOrder::LittleEndian => {
                let mut acc = 0u128;
                for (i, b) in bytes.iter().enumerate() {
                    acc |= u128::from(*b) << (8 * i);
                }
                acc
            }
            ByteOrder::BigEndian => {
                let mut acc = 0u128;
                for b in bytes {
                    acc = (acc << 8) | u128::from(*b);
                }
                acc
            }
        };
        ((acc >> self.shift) as u64) & self.mask
    }

    /// Shift of the signal's least significant bit in its `extract_word` word.
    pub fn word_shift(&self) -> u32 {
        self.word_shift
    }

    /// `size` low bits set.
    pub fn mask(&self) -> u64 {
        self.mask
    }

    /// True when the signal lies in the first 8 bytes (the word fast path applies).
    #[inline]
    pub fn in_first_word(&self) -> bool {
        self.end_byte <= 8
    }

    /// The bits of the signal from the first 8 bytes, read once as `le` (little-endian) and
    /// `be` (big-endian) words. Only for `in_first_word()` layouts. The runtime reads through
    /// `plan`'s compiled steps; this is the reference its tests compare them with.
    #[cfg(test)]
    pub fn extract_word(&self, le: u64, be: u64) -> u64 {
        let w = match self.order {
            ByteOrder::LittleEndian => le,
            ByteOrder::BigEndian => be,
        };
        (w >> self.word_shift) & self.mask
    }

    /// OR the low `size` bits of `raw` into the words of `extract_word`.
    #[inline]
    pub fn insert_word(&self, le: &mut u64, be: &mut u64, raw: u64) {
        let v = (raw & self.mask) << self.word_shift;
        match self.order {
            ByteOrder::LittleEndian => *le |= v,
            ByteOrder::BigEndian => *be |= v,
        }
    }

    /// OR the low `size` bits of `raw` into `data`. `data` must hold `end_byte` bytes.
    #[inline]
    pub fn insert(&self, data: &mut [u8], raw: u64) {
        let bytes = &mut data[self.first_byte..self.end_byte];
        let mut v = u128::from(raw & self.mask) << self.shift;
        match self.order {
            ByteOrder::LittleEndian => {
                for b in bytes.iter_mut() {
                    *b |= v as u8;
                    v >>= 8;
                }
            }
            ByteOrder::BigEndian => {
                for b in bytes.iter_mut().rev() {
                    *b |= v as u8;
                    v >>= 8;
                }
            }
        }
    }

    /// Mask of the signal's bits as a set of (byte index, bit mask) pairs, for overlap checks.
    pub fn byte_masks(&self) -> impl Iterator<Item = (usize, u8)> + '_ {
        let mut scratch = [0u8; 9];
        let n = self.end_byte - self.first_byte;
        let shifted = Layout {
            first_byte: 0,
            end_byte: n,
            ..*self
        };
        shifted.insert(&mut scratch[..n], u64::MAX);
        (0..n).map(move |i| (self.first_byte + i, scratch[i]))
    }
}

/// Network-order (MSB-first) bit number of a DBC sawtooth bit number.
pub fn network_bit(start_bit: u32) -> u32 {
    8 * (start_bit / 8) + 7 - start_bit % 8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intel_signal_across_bytes() {
        // 12 bits from bit 4: low nibble of the value in the high nibble of byte 0.
        let l = Layout::new(4, 12, ByteOrder::LittleEndian);
        let mut d = [0u8; 8];
        l.insert(&mut d, 0xABC);
        assert_eq!(d[..2], [0xC0, 0xAB]);
        assert_eq!(l.extract(&d), 0xABC);
    }

    #[test]
    fn motorola_signal_across_bytes() {
        // Motorola 12 bits with MSB at bit 7 of byte 0: 0xABC -> AB C0.
        let l = Layout::new(7, 12, ByteOrder::BigEndian);
        let mut d = [0u8; 8];
        l.insert(&mut d, 0xABC);
        assert_eq!(d[..2], [0xAB, 0xC0]);
        assert_eq!(l.extract(&d), 0xABC);
        // MSB at bit 3 of byte 0, 8 bits: lower nibble of byte 0 and upper nibble of byte 1.
        let l = Layout::new(3, 8, ByteOrder::BigEndian);
        let mut d = [0u8; 2];
        l.insert(&mut d, 0x5A);
        assert_eq!(d, [0x05, 0xA0]);
    }

    #[test]
    fn full_width_at_odd_offset_spans_nine_bytes() {
        let l = Layout::new(3, 64, ByteOrder::LittleEndian);
        assert_eq!(l.end_byte - l.first_byte, 9);
        let mut d = [0u8; 9];
        l.insert(&mut d, 0x8123_4567_89AB_CDEF);
        assert_eq!(l.extract(&d), 0x8123_4567_89AB_CDEF);
        assert_eq!(d[0], 0xEF << 3);
    }

    #[test]
    fn word_path_agrees_with_byte_path() {
        for (start, size, order) in [
            (0, 64, ByteOrder::LittleEndian),
            (7, 64, ByteOrder::BigEndian),
            (4, 12, ByteOrder::LittleEndian),
            (7, 12, ByteOrder::BigEndian),
            (3, 8, ByteOrder::BigEndian),
            (60, 4, ByteOrder::LittleEndian),
            (56, 1, ByteOrder::BigEndian),
        ] {
            let l = Layout::new(start, size, order);
            assert!(l.in_first_word());
            let mut d = [0u8; 8];
            l.insert(&mut d, 0xDEAD_BEEF_1234_5679);
            let (mut le, mut be) = (0, 0);
            l.insert_word(&mut le, &mut be, 0xDEAD_BEEF_1234_5679);
            let merged: Vec<u8> = le
                .to_le_bytes()
                .iter()
                .zip(be.to_be_bytes())
                .map(|(a, b)| a | b)
                .collect();
            assert_eq!(merged, d, "{start}|{size} {order:?}");
            let w = u64::from_le_bytes(d);
            let wb = u64::from_be_bytes(d);
            assert_eq!(
                l.extract_word(w, wb),
                l.extract(&d),
                "{start}|{size} {order:?}"
            );
        }
    }

    #[test]
    fn byte_masks_cover_exactly_the_signal() {
        let l = Layout::new(7, 12, ByteOrder::BigEndian);
        let m: Vec<_> = l.byte_masks().collect();
        assert_eq!(m, vec![(0, 0xFF), (1, 0xF0)]);
    }
}
