//! The meta-policy that picks one head per turn of episodes (SPEC 4.7): a softmax over a
//! parameter vector, trained by a policy gradient on the cooperative returns.

use rand::Rng as _;

use crate::intrinsic::RunningMeanStd;
use crate::rng::Rng;

/// Softmax head selector `pi = softmax(phi)` (SPEC 4.7).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HeadSelector {
    /// The logits `phi`, initialised `randn * 0.01`.
    pub phi: Vec<f64>,
    stats: Vec<RunningMeanStd>,
    current: usize,
    first_turn: bool,
    /// SGD steps per update (`metapol_updates = 100`).
    pub n_steps: usize,
    /// SGD learning rate (`phi_lr = 0.04`).
    pub lr: f64,
    /// L2 weight decay (`phi_decay = 1e-3`).
    pub weight_decay: f64,
    /// Entropy temperature denominator (`head_reward_scale = 5`).
    pub head_reward_scale: f64,
}

impl HeadSelector {
    /// `n_heads` logits from `randn * 0.01`, then the first head sampled (as the reference does at construction).
    pub fn new(n_heads: usize, rng: &mut Rng) -> Self {
        let phi = (0..n_heads).map(|_| 0.01 * standard_normal(rng)).collect();
        let mut s = Self {
            phi,
            stats: vec![RunningMeanStd::new(); n_heads],
            current: 0,
            first_turn: true,
            n_steps: 100,
            lr: 0.04,
            weight_decay: 1e-3,
            head_reward_scale: 5.0,
        };
        s.sample(rng);
        s
    }

    /// `softmax(phi)`.
    pub fn probs(&self) -> Vec<f64> {
        softmax(&self.phi)
    }

    /// The head acting this turn.
    pub fn current(&self) -> usize {
        self.current
    }

    /// Draws the head for the next turn from `softmax(phi)`.
    pub fn sample(&mut self, rng: &mut Rng) -> usize {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        self.current = self.phi.len() - 1;
        for (h, p) in self.probs().into_iter().enumerate() {
            acc += p;
            if u < acc {
                self.current = h;
                break;
            }
        }
        self.current
    }

    /// The end-of-turn update with the turn's discounted cooperative returns (SPEC 4.7 steps 1-3).
    pub fn update(&mut self, returns: &[f32]) {
        if returns.is_empty() {
            return;
        }
        let r: Vec<f64> = returns.iter().map(|&x| f64::from(x)).collect();
        let q = r.iter().sum::<f64>() / r.len() as f64;
        if self.first_turn {
            for st in &mut self.stats {
                st.mean = q;
            }
            self.first_turn = false;
        }
        self.stats[self.current].update_f64(&r);
        let h = self.current;
        for _ in 0..self.n_steps {
            let pi = self.probs();
            let v: f64 = pi.iter().zip(&self.stats).map(|(p, s)| p * s.mean).sum();
            // loss = -log pi(h) * (-log pi(h) / scale + q - v).detach()
            let adv = -pi[h].ln() / self.head_reward_scale + q - v;
            for (k, phi) in self.phi.iter_mut().enumerate() {
                let d_neg_log = pi[k] - if k == h { 1.0 } else { 0.0 };
                *phi -= self.lr * (d_neg_log * adv + self.weight_decay * *phi);
            }
        }
    }
}

fn softmax(x: &[f64]) -> Vec<f64> {
    let m = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = x.iter().map(|v| (v - m).exp()).collect();
    let s: f64 = e.iter().sum();
    e.into_iter().map(|v| v / s).collect()
}

/// A standard normal draw by Box-Muller from two uniforms of `rng`.
fn standard_normal(rng: &mut Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1], so the log is finite
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn selector_moves_towards_the_better_head() {
        let mut rng = Rng::seed_from_u64(3);
        let mut sel = HeadSelector::new(3, &mut rng);
        assert!(sel.phi.iter().all(|p| p.abs() < 0.05));
        // Head 1 earns more than the others: its probability must grow.
        for _ in 0..30 {
            let h = sel.sample(&mut rng);
            let r = if h == 1 { 10.0 } else { 0.0 };
            sel.update(&[r; 12]);
        }
        let p = sel.probs();
        assert!(p[1] > 0.5, "{p:?}");
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn running_mean_std_merges() {
        let mut s = RunningMeanStd::new();
        s.update(&[1.0, 2.0, 3.0]);
        assert!((s.mean - 2.0).abs() < 1e-3);
    }
}
