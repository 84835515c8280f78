//! Aggregation across training seeds for the reproduction's tables: the mean of per-seed results
//! and their spread (sample standard deviation, smallest and largest).

use serde::{Deserialize, Serialize};

/// Mean and spread of one number measured once per seed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// How many values.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// Sample standard deviation (n - 1 in the denominator; 0 for one value).
    pub std: f64,
    /// The smallest value.
    pub min: f64,
    /// The largest value.
    pub max: f64,
}

impl Spread {
    /// The spread of `values`; `None` when there are none.
    pub fn of(values: &[f64]) -> Option<Self> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = if n > 1 { values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64 } else { 0.0 };
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(Self { n, mean, std: var.sqrt(), min, max })
    }

    /// True when `value` lies within the seeds' range widened by `slack` on both sides.
    pub fn admits(&self, value: f64, slack: f64) -> bool {
        value >= self.min - slack && value <= self.max + slack
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_of_seed_means() {
        let s = Spread::of(&[2.0, 4.0, 6.0]).unwrap();
        assert_eq!((s.n, s.mean, s.std, s.min, s.max), (3, 4.0, 2.0, 2.0, 6.0));
        assert_eq!(Spread::of(&[5.0]).unwrap().std, 0.0, "one seed has no spread");
        assert!(Spread::of(&[]).is_none());
        assert!(s.admits(6.5, 1.0) && !s.admits(1.0, 0.5));
    }
}
