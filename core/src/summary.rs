//! Aggregation across training seeds for the reproduction's tables: the mean of per-seed results
//! and their spread (sample standard deviation, smallest and largest), and the paper's numbers.

use serde::{Deserialize, Serialize};

use crate::train::Case;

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

/// The paper's mean flow time (Table "Mean flow-time during inference") for a case on Map A or B;
/// `None` stands for ">18000", and the paper reports nothing for the training map.
pub fn paper_flow_time(case: Case, map_b: bool) -> Option<f64> {
    match (case, map_b) {
        (Case::I, false) => Some(1625.0),
        (Case::I, true) => Some(1302.0),
        (Case::Ii | Case::Iii, _) => None,
        (Case::Iv, false) => Some(290.0),
        (Case::Iv, true) => Some(789.0),
    }
}

/// The paper's number as the paper writes it.
pub fn paper_form(case: Case, map_b: bool) -> String {
    paper_flow_time(case, map_b).map_or(">18000".into(), |v| format!("{v:.0}"))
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

    #[test]
    fn paper_table() {
        assert_eq!(paper_form(Case::Iv, false), "290");
        assert_eq!(paper_form(Case::Iv, true), "789");
        assert_eq!(paper_form(Case::Ii, false), ">18000");
        assert_eq!(paper_flow_time(Case::I, true), Some(1302.0));
    }
}
