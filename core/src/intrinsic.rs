//! Intrinsic rewards (SPEC 2, paper Eq. 2): count-based novelty, the exploration types of
//! Iqbal and Sha, running-std normalisation, and the beta schedule that mixes them in.

use serde::{Deserialize, Serialize};

/// The count exponent of the novelty function (SPEC 2.1, `--decay 0.7`).
pub const NOVELTY_DECAY: f32 = 0.7;

/// Novelty `f = max(count, 1)^-decay` (SPEC 2.1).
pub fn novelty(count: u32, decay: f32) -> f32 {
    (count.max(1) as f32).powf(-decay)
}

/// The exploration modalities (SPEC 2.2; the paper uses minimum, covering and burrowing).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum IntrinsicKind {
    /// `r_k = f_k(o_k)`.
    Independent,
    /// `r_k = min_j f_j(o_k)`: reward places no agent has explored.
    Minimum,
    /// `r_k = f_k(o_k)` if it exceeds the mean novelty of the team, else 0.
    Covering,
    /// `r_k = f_k(o_k)` if it is below the mean novelty of the team, else 0.
    Burrowing,
    /// Agent 0 burrows, every other agent covers.
    LeaderFollower,
}

impl IntrinsicKind {
    /// The paper's three heads, in order.
    pub const PAPER: [IntrinsicKind; 3] = [IntrinsicKind::Minimum, IntrinsicKind::Covering, IntrinsicKind::Burrowing];

    /// A short name for logs and the page.
    pub fn name(self) -> &'static str {
        match self {
            IntrinsicKind::Independent => "independent",
            IntrinsicKind::Minimum => "minimum",
            IntrinsicKind::Covering => "covering",
            IntrinsicKind::Burrowing => "burrowing",
            IntrinsicKind::LeaderFollower => "leader-follower",
        }
    }
}

/// Intrinsic rewards of one kind for `n` agents.
///
/// `nov[j * n + k]` is how novel agent `j` finds agent `k`'s cell; the mean runs over the `n`
/// agents given (the cooperative team: adversaries have no intrinsic head, beta = 0).
pub fn intrinsic_rewards(kind: IntrinsicKind, nov: &[f32], n: usize, out: &mut [f32]) {
    debug_assert_eq!(nov.len(), n * n);
    for k in 0..n {
        let own = nov[k * n + k];
        let column = (0..n).map(|j| nov[j * n + k]);
        let mean = column.clone().sum::<f32>() / n as f32;
        let d = own - mean;
        out[k] = match kind {
            IntrinsicKind::Independent => own,
            IntrinsicKind::Minimum => column.fold(f32::INFINITY, f32::min),
            IntrinsicKind::Covering => covering(own, d),
            IntrinsicKind::Burrowing => burrowing(own, d),
            IntrinsicKind::LeaderFollower if k == 0 => burrowing(own, d),
            IntrinsicKind::LeaderFollower => covering(own, d),
        };
    }
}

fn covering(own: f32, d: f32) -> f32 {
    if d > 0.0 { own } else { 0.0 }
}

fn burrowing(own: f32, d: f32) -> f32 {
    if d < 0.0 { own } else { 0.0 }
}

/// Running mean and variance with parallel-moments merging (SPEC 2.3: mean 0, var 1, count 1e-4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    /// Running mean.
    pub mean: f64,
    /// Running variance.
    pub var: f64,
    /// Effective sample count.
    pub count: f64,
}

impl RunningMeanStd {
    /// The reference's initial statistics.
    pub fn new() -> Self {
        Self { mean: 0.0, var: 1.0, count: 1e-4 }
    }

    /// Merges a batch of samples (Chan et al.'s parallel algorithm).
    pub fn update(&mut self, xs: &[f32]) {
        let xs: Vec<f64> = xs.iter().map(|&x| f64::from(x)).collect();
        self.update_f64(&xs);
    }

    /// [`RunningMeanStd::update`] for f64 samples (the head selector's returns).
    pub fn update_f64(&mut self, xs: &[f64]) {
        if xs.is_empty() {
            return;
        }
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|&x| (x - mean).powi(2)).sum::<f64>() / n;
        let delta = mean - self.mean;
        let total = self.count + n;
        let m2 = self.var * self.count + var * n + delta * delta * self.count * n / total;
        self.mean += delta * n / total;
        self.var = m2 / total;
        self.count = total;
    }

    /// Standard deviation used to divide the rewards (no mean subtraction, SPEC 2.3).
    pub fn std(&self) -> f32 {
        self.var.sqrt() as f32
    }
}

impl Default for RunningMeanStd {
    fn default() -> Self {
        Self::new()
    }
}

/// The beta schedule (paper Section IV-B as fixed by DECISIONS): 0.1 until `threshold * T`, then
/// `0.1 * exp(-k (t - threshold T))` with `k = ln(beta0 / beta_low) / ((1 - threshold) T)`, which
/// reaches `beta_low` at `t = T` without the jump of the paper's literal formula.
pub fn beta(t: u64, t_max: u64, beta0: f32, beta_low: f32, threshold: f32) -> f32 {
    let t_max = t_max.max(1) as f64;
    let start = threshold as f64 * t_max;
    if (t as f64) <= start {
        return beta0;
    }
    let k = (beta0 as f64 / beta_low as f64).ln() / ((1.0 - threshold as f64) * t_max);
    (beta0 as f64 * (-k * (t as f64 - start)).exp()) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_2_1_novelty() {
        assert_eq!(novelty(0, 0.7), 1.0);
        assert_eq!(novelty(1, 0.7), 1.0);
        assert!((novelty(4, 0.7) - 4f32.powf(-0.7)).abs() < 1e-7);
    }

    #[test]
    fn eq_2_intrinsic_types() {
        // Two agents. Agent 0's cell: f_0 = 1.0, f_1 = 0.5 (mean 0.75, d_0 = +0.25).
        // Agent 1's cell: f_0 = 0.25, f_1 = 0.5 (mean 0.375, d_1 = +0.125).
        let nov = [1.0, 0.25, 0.5, 0.5];
        let mut out = [0.0; 2];
        intrinsic_rewards(IntrinsicKind::Minimum, &nov, 2, &mut out);
        assert_eq!(out, [0.5, 0.25]);
        intrinsic_rewards(IntrinsicKind::Covering, &nov, 2, &mut out);
        assert_eq!(out, [1.0, 0.5]);
        intrinsic_rewards(IntrinsicKind::Burrowing, &nov, 2, &mut out);
        assert_eq!(out, [0.0, 0.0]);
        // Agent 1's cell seen as very novel by agent 0: f_0 = 1.0 > f_1, so agent 1 burrows.
        let nov = [1.0, 1.0, 0.5, 0.5];
        intrinsic_rewards(IntrinsicKind::Burrowing, &nov, 2, &mut out);
        assert_eq!(out, [0.0, 0.5]);
        intrinsic_rewards(IntrinsicKind::Independent, &nov, 2, &mut out);
        assert_eq!(out, [1.0, 0.5]);
    }

    #[test]
    fn running_std_matches_batch_moments() {
        let mut rms = RunningMeanStd::new();
        rms.update(&[1.0, 2.0, 3.0, 4.0]);
        // Prior count 1e-4 barely moves the batch moments (mean 2.5, var 1.25).
        assert!((rms.mean - 2.5).abs() < 1e-3);
        assert!((rms.var - 1.25).abs() < 1e-3);
    }

    #[test]
    fn beta_schedule_is_continuous() {
        // T = 1000: 0.1 up to t = 400, then decays to 0.001 at t = 1000.
        assert_eq!(beta(400, 1000, 0.1, 0.001, 0.4), 0.1);
        assert!((beta(401, 1000, 0.1, 0.001, 0.4) - 0.1).abs() < 1e-3);
        assert!((beta(1000, 1000, 0.1, 0.001, 0.4) - 0.001).abs() < 1e-6);
        assert!((beta(700, 1000, 0.1, 0.001, 0.4) - 0.01).abs() < 1e-5);
    }
}
