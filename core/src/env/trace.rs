//! A trajectory fingerprint: FNV-1a over every agent's cell after every step.
//!
//! Front ends record the same episode on different platforms (native, wasm in Node, wasm in a
//! browser) and compare one number; equal hashes mean equal trajectories, step for step.

use crate::map::Pos;

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// A running FNV-1a hash of agent positions, fed once per step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceHash(u64);

impl TraceHash {
    /// The hash of an empty trajectory.
    pub fn new() -> Self {
        Self(FNV_OFFSET)
    }

    /// Mixes in one step: each agent's row and column as little-endian `u16`s, in agent order.
    pub fn record(&mut self, positions: &[Pos]) {
        for p in positions {
            for byte in p.row.to_le_bytes().into_iter().chain(p.col.to_le_bytes()) {
                self.0 ^= u64::from(byte);
                self.0 = self.0.wrapping_mul(FNV_PRIME);
            }
        }
    }

    /// The hash so far.
    pub fn value(self) -> u64 {
        self.0
    }

    /// A hash that goes on from a saved [`TraceHash::value`], as the saved one would have.
    pub fn from_value(value: u64) -> Self {
        Self(value)
    }
}

impl Default for TraceHash {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_matters_and_empty_is_the_offset() {
        assert_eq!(TraceHash::new().value(), FNV_OFFSET);
        let (a, b) = (Pos::new(1, 2), Pos::new(3, 4));
        let mut ab = TraceHash::new();
        ab.record(&[a, b]);
        let mut ba = TraceHash::new();
        ba.record(&[b, a]);
        assert_ne!(ab, ba);
    }

    #[test]
    fn matches_fnv1a_of_the_bytes() {
        // FNV-1a of the bytes 01 00 02 00, computed by hand from the published algorithm.
        let mut expected = FNV_OFFSET;
        for byte in [1u8, 0, 2, 0] {
            expected = (expected ^ u64::from(byte)).wrapping_mul(FNV_PRIME);
        }
        let mut h = TraceHash::new();
        h.record(&[Pos::new(1, 2)]);
        assert_eq!(h.value(), expected);
    }

    #[test]
    fn a_hash_restored_from_its_value_goes_on_as_the_original() {
        let mut original = TraceHash::new();
        original.record(&[Pos::new(1, 2)]);
        let mut restored = TraceHash::from_value(original.value());
        original.record(&[Pos::new(3, 4)]);
        restored.record(&[Pos::new(3, 4)]);
        assert_eq!(restored, original);
    }
}
