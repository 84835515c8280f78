//! Intrinsic rewards in the training loop: per-step values that update the running statistics at
//! rollout time (SPEC 2.3), and recomputation for a sampled batch from the stored next cells and
//! the current pooled counts, without touching the statistics (SPEC 4.6).

use crate::intrinsic::{IntrinsicKind, RunningMeanStd, intrinsic_rewards, novelty};

/// The cooperative team's intrinsic-reward machinery.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Intrinsic {
    /// One kind per policy head.
    pub kinds: Vec<IntrinsicKind>,
    /// Global indices of the cooperative agents.
    pub agents: Vec<usize>,
    /// Count exponent.
    pub decay: f32,
    /// Running statistics per (head, cooperative agent), head-major.
    pub rms: Vec<RunningMeanStd>,
}

impl Intrinsic {
    /// Fresh statistics for `kinds` over `agents`.
    pub fn new(kinds: Vec<IntrinsicKind>, agents: Vec<usize>, decay: f32) -> Self {
        let rms = vec![RunningMeanStd::new(); kinds.len() * agents.len()];
        Self { kinds, agents, decay, rms }
    }

    /// Raw (unnormalised) rewards `[H, T]` for one joint position, from pooled counts.
    ///
    /// `counts` holds every agent's pooled counts, agent-major over `cells` cells; `cell_of(k)` is
    /// the cell index of team agent `k`.
    pub fn raw(&self, counts: &[u32], cells: usize, cell_of: impl Fn(usize) -> usize, out: &mut [f32]) {
        let t = self.agents.len();
        let mut nov = vec![0.0f32; t * t];
        for (j, &agent_j) in self.agents.iter().enumerate() {
            let c = &counts[agent_j * cells..(agent_j + 1) * cells];
            for k in 0..t {
                nov[j * t + k] = novelty(c[cell_of(k)], self.decay);
            }
        }
        for (h, &kind) in self.kinds.iter().enumerate() {
            intrinsic_rewards(kind, &nov, t, &mut out[h * t..(h + 1) * t]);
        }
    }

    /// Updates the statistics with one step's raw rewards of every active environment, `[E][H * T]`.
    pub fn observe(&mut self, per_env: &[Vec<f32>]) {
        let ht = self.rms.len();
        let mut column = Vec::with_capacity(per_env.len());
        for s in 0..ht {
            column.clear();
            column.extend(per_env.iter().map(|r| r[s]));
            self.rms[s].update(&column);
        }
    }

    /// Divides raw rewards `[H * T]` by the running standard deviations (no mean subtraction).
    pub fn normalise(&self, raw: &mut [f32]) {
        for (r, s) in raw.iter_mut().zip(&self.rms) {
            let std = s.std();
            if std > 0.0 {
                *r /= std;
            }
        }
    }
}
