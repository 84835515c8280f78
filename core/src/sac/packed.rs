//! Lossless compact storage of f32 values that take few distinct values: the replay buffer's
//! states and observations, which are bits, small counts and positions over a grid's side.
//!
//! Each distinct bit pattern gets a code in order of first appearance, stored as a `u8` while at
//! most 256 patterns have been seen, as a `u16` up to 65 536, and as the f32 itself beyond that.
//! Widening happens once, on the push that needs it, and keeps every stored value. Reading gives
//! back the exact bits written (negative zero and NaN payloads included), so a run that stores
//! its transitions here draws exactly the batches it drew from plain f32 storage.

use std::collections::HashMap;

/// Codes up to this many distinct values fit a `u8`.
const U8_VALUES: usize = 1 << 8;
/// Codes up to this many distinct values fit a `u16`.
const U16_VALUES: usize = 1 << 16;

/// The stored codes (or values, once there are too many distinct ones for a `u16` code).
#[derive(Debug, Clone)]
enum Store {
    U8(Vec<u8>),
    U16(Vec<u16>),
    F32(Vec<f32>),
}

/// A fixed-length array of f32 stored as codes into a table of the distinct values written.
#[derive(Debug, Clone)]
pub struct PackedF32 {
    /// Code to value; emptied once the store holds the values themselves.
    values: Vec<f32>,
    /// Value bits to code.
    codes: HashMap<u32, u16>,
    store: Store,
}

impl PackedF32 {
    /// `len` zeros, one byte each.
    pub fn zeros(len: usize) -> Self {
        Self { values: vec![0.0], codes: HashMap::from([(0.0f32.to_bits(), 0)]), store: Store::U8(vec![0; len]) }
    }

    /// Bytes held: the codes and the table of values.
    pub fn bytes(&self) -> usize {
        let store = match &self.store {
            Store::U8(c) => c.len(),
            Store::U16(c) => 2 * c.len(),
            Store::F32(v) => 4 * v.len(),
        };
        store + 4 * self.values.len() + 6 * self.codes.len()
    }

    /// Bytes one stored value takes (1, 2 or 4).
    pub fn width(&self) -> usize {
        match self.store {
            Store::U8(_) => 1,
            Store::U16(_) => 2,
            Store::F32(_) => 4,
        }
    }

    /// Writes `src` from position `at` on.
    pub fn write(&mut self, at: usize, src: &[f32]) {
        for (k, &v) in src.iter().enumerate() {
            let code = self.code_of(v);
            match (&mut self.store, code) {
                (Store::U8(c), Some(code)) => c[at + k] = code as u8,
                (Store::U16(c), Some(code)) => c[at + k] = code,
                (Store::F32(values), _) => values[at + k] = v,
                (_, None) => unreachable!("only the f32 store has values without a code"),
            }
        }
    }

    /// Reads `dst.len()` values from position `at` on.
    pub fn read(&self, at: usize, dst: &mut [f32]) {
        let n = dst.len();
        match &self.store {
            Store::U8(c) => dst.iter_mut().zip(&c[at..at + n]).for_each(|(d, &c)| *d = self.values[usize::from(c)]),
            Store::U16(c) => dst.iter_mut().zip(&c[at..at + n]).for_each(|(d, &c)| *d = self.values[usize::from(c)]),
            Store::F32(v) => dst.copy_from_slice(&v[at..at + n]),
        }
    }

    /// The code of `v`, given one (widening the store) if it is new; `None` once codes are gone.
    fn code_of(&mut self, v: f32) -> Option<u16> {
        if matches!(self.store, Store::F32(_)) {
            return None;
        }
        if let Some(&code) = self.codes.get(&v.to_bits()) {
            return Some(code);
        }
        let code = self.values.len();
        if code == U8_VALUES && matches!(self.store, Store::U8(_)) {
            let Store::U8(c) = &self.store else { unreachable!() };
            self.store = Store::U16(c.iter().map(|&c| u16::from(c)).collect());
        }
        if code == U16_VALUES {
            let Store::U16(c) = &self.store else { unreachable!("a u8 store widens at 256 values") };
            self.store = Store::F32(c.iter().map(|&c| self.values[usize::from(c)]).collect());
            self.values = Vec::new();
            self.codes = HashMap::new();
            return None;
        }
        let code = u16::try_from(code).expect("below 65 536");
        self.values.push(v);
        self.codes.insert(v.to_bits(), code);
        Some(code)
    }
}

#[cfg(test)]
mod tests {
    use super::PackedF32;

    fn round_trip(values: &[f32]) -> PackedF32 {
        let mut p = PackedF32::zeros(values.len() + 2);
        p.write(1, values);
        let mut back = vec![1.0; values.len()];
        p.read(1, &mut back);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(values));
        let mut ends = [1.0; 1];
        p.read(0, &mut ends);
        assert_eq!(ends, [0.0], "unwritten positions stay zero");
        p
    }

    #[test]
    fn few_values_take_a_byte_each_and_come_back_bit_for_bit() {
        let p = round_trip(&[0.0, -0.0, 1.0, 0.25, f32::NAN, f32::from_bits(0x7fc0_0001), 1.0 / 3.0, 0.0]);
        assert_eq!(p.width(), 1);
    }

    #[test]
    fn more_values_widen_once_and_keep_what_was_stored() {
        let many: Vec<f32> = (0..300).map(|k| k as f32 / 7.0).collect();
        let mut p = PackedF32::zeros(301);
        p.write(0, &many[..200]);
        assert_eq!(p.width(), 1);
        p.write(200, &many[200..]);
        assert_eq!(p.width(), 2);
        let mut back = vec![0.0; 300];
        p.read(0, &mut back);
        assert_eq!(back, many);

        let all: Vec<f32> = (0..70_000).map(|k| k as f32 + 0.5).collect();
        let p = round_trip(&all);
        assert_eq!(p.width(), 4);
    }
}
