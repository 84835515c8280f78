//! Training settings: the reference defaults as the `paper` preset and a `quick` preset that learns
//! something visible in minutes on one core (the browser uses it).

use serde::{Deserialize, Serialize};

use crate::intrinsic::{IntrinsicKind, NOVELTY_DECAY};
use crate::sac::SacConfig;
use crate::{Error, Result};

/// A named set of training settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The reference defaults (SPEC 4.8): 12 envs, buffer 1e6, batch 1024, 50 updates per 100 steps.
    Paper,
    /// Small and fast: 4 envs, buffer 50k, batch 256, 10 updates per 100 steps.
    Quick,
}

impl Preset {
    /// The preset's name.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Quick => "quick",
        }
    }
}

/// Everything the training loop needs besides the scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Which preset these values came from.
    pub preset: Preset,
    /// The SAC learner's settings.
    pub sac: SacConfig,
    /// Parallel environments (`n_rollout_threads`).
    pub n_envs: usize,
    /// Environment steps to train for, summed over environments (`train_time`).
    pub total_steps: u64,
    /// Environment steps between update cycles (`steps_per_update`).
    pub steps_per_update: u64,
    /// Cooperative updates per cycle (`N_iter,c` of Algorithm 1).
    pub coop_updates: usize,
    /// Adversary updates per cycle (`N_iter,adv` of Algorithm 1).
    pub adv_updates: usize,
    /// The intrinsic reward of each cooperative policy head.
    pub heads: Vec<IntrinsicKind>,
    /// Count exponent of the novelty function.
    pub novelty_decay: f32,
    /// beta before the schedule starts to fall.
    pub beta: f32,
    /// beta at the end of an episode.
    pub beta_low: f32,
    /// Fraction of the episode after which beta falls.
    pub beta_threshold: f32,
    /// Sample heads uniformly instead of learning the selector.
    pub uniform_heads: bool,
    /// Environment steps between checkpoints (0: only at the end and on interrupt).
    pub checkpoint_interval: u64,
}

impl TrainConfig {
    /// The preset's settings.
    pub fn preset(preset: Preset) -> Self {
        match preset {
            Preset::Paper => Self::paper(),
            Preset::Quick => Self::quick(),
        }
    }

    /// The reference defaults (SPEC 4.8).
    pub fn paper() -> Self {
        Self {
            preset: Preset::Paper,
            sac: SacConfig::paper(),
            n_envs: 12,
            total_steps: 1_000_000,
            steps_per_update: 100,
            coop_updates: 50,
            adv_updates: 50,
            heads: IntrinsicKind::PAPER.to_vec(),
            novelty_decay: NOVELTY_DECAY,
            beta: 0.1,
            beta_low: 0.001,
            beta_threshold: 0.4,
            uniform_heads: false,
            checkpoint_interval: 100_000,
        }
    }

    /// Small and fast, same method: the `quick` SAC sizes, 4 envs, 10 updates per 100 steps.
    pub fn quick() -> Self {
        Self {
            preset: Preset::Quick,
            sac: SacConfig::quick(),
            n_envs: 4,
            total_steps: 30_000,
            coop_updates: 10,
            adv_updates: 10,
            checkpoint_interval: 10_000,
            ..Self::paper()
        }
    }

    /// Checks ranges.
    pub fn validate(&self) -> Result<()> {
        self.sac.validate()?;
        let bad = |field: &'static str, reason: &str| Err(Error::Config { field, reason: reason.into() });
        if self.n_envs == 0 || self.n_envs > u16::MAX as usize {
            return bad("n_envs", "must be between 1 and 65535");
        }
        if self.heads.is_empty() {
            return bad("heads", "at least one policy head");
        }
        if self.steps_per_update == 0 {
            return bad("steps_per_update", "must be positive");
        }
        Ok(())
    }
}
