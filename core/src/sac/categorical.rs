//! Drawing from a categorical distribution: one index by inverse transform of a uniform, or the
//! most probable one.

/// The index whose cumulative probability first exceeds `u` in `[0, 1)`; the last index if
/// rounding leaves the total below `u` (`torch.multinomial` on one row).
pub fn sample_categorical(p: &[f32], u: f32) -> u32 {
    let mut acc = 0.0f32;
    for (i, &pi) in p.iter().enumerate() {
        acc += pi;
        if u < acc {
            return i as u32;
        }
    }
    p.len().saturating_sub(1) as u32
}

/// The index of the largest entry (the first on ties).
pub fn argmax(p: &[f32]) -> u32 {
    let mut best = 0;
    for (i, &v) in p.iter().enumerate() {
        if v > p[best] {
            best = i;
        }
    }
    best as u32
}
