//! Hyperparameters of the learner (SPEC 4.8) and the shape of one team's networks.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Learner hyperparameters; `paper()` holds the reference defaults (SPEC 4.8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SacConfig {
    /// Width of each policy head's hidden layer; the shared trunk is `4 * pol_hidden` wide (SPEC 4.1).
    pub pol_hidden: usize,
    /// Width of the critic's state encoder and of each Q-network's hidden layer (SPEC 4.2).
    pub critic_hidden: usize,
    /// Adam learning rate of the policies.
    pub pi_lr: f64,
    /// Adam learning rate of the critic.
    pub q_lr: f64,
    /// Adam epsilon of both optimizers.
    pub adam_eps: f64,
    /// Coupled L2 weight decay of the critic's Adam (torch `weight_decay`, SPEC 4.2).
    pub q_decay: f64,
    /// Discount of the extrinsic critics.
    pub gamma_e: f64,
    /// Discount of the intrinsic critics.
    pub gamma_i: f64,
    /// Entropy coefficient: `1 / reward_scale` with `reward_scale = 100` (SPEC 4.3).
    pub alpha: f64,
    /// Soft target update rate.
    pub tau: f64,
    /// Global gradient-norm clip of the critic.
    pub critic_clip: f64,
    /// Gradient-norm clip of each agent's policy (`grad_norm_clip / 100`, SPEC 4.1).
    pub policy_clip: f64,
    /// Weight of the logit regulariser `mean(logits^2)` (SPEC 4.1).
    pub logit_reg: f64,
    /// Scale the trunk's gradient by `1 / n_heads` and the state encoder's by `1 / n_nets`,
    /// as the reference does (SPEC 4.1, 4.2).
    pub scale_shared_grads: bool,
    /// Transitions per update batch.
    pub batch_size: usize,
    /// Replay buffer capacity in transitions.
    pub buffer_size: usize,
    /// Whether the critic's target carries the next state's entropy bonus (`- alpha log pi`), as
    /// SAC and the paper's code do. Off, the target is the plain expected next value: one of the
    /// known repairs of discrete SAC whose values keep growing.
    #[serde(default = "yes")]
    pub critic_entropy: bool,
    /// When set, alpha is learned (starting from `alpha`) so that the policy's mean entropy tends
    /// to this share of `ln |A|`, the other known repair (the paper fixes alpha).
    #[serde(default)]
    pub target_entropy: Option<f64>,
}

fn yes() -> bool {
    true
}

impl SacConfig {
    /// The reference hyperparameters (SPEC 4.8).
    pub fn paper() -> Self {
        Self {
            pol_hidden: 32,
            critic_hidden: 128,
            pi_lr: 1e-3,
            q_lr: 1e-3,
            adam_eps: 1e-8,
            q_decay: 1e-3,
            gamma_e: 0.99,
            gamma_i: 0.99,
            alpha: 0.01,
            tau: 0.005,
            critic_clip: 10.0,
            policy_clip: 0.1,
            logit_reg: 1e-3,
            scale_shared_grads: true,
            batch_size: 1024,
            buffer_size: 1_000_000,
            critic_entropy: true,
            target_entropy: None,
        }
    }

    /// The same method at a size for quick runs and the browser: batch 256, buffer 50 000
    /// (about 22 MB for the reference sizes instead of 434 MB); networks unchanged.
    pub fn quick() -> Self {
        Self { batch_size: 256, buffer_size: 50_000, ..Self::paper() }
    }

    /// Checks that every value is in range.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("pi_lr", self.pi_lr),
            ("q_lr", self.q_lr),
            ("adam_eps", self.adam_eps),
            ("critic_clip", self.critic_clip),
            ("policy_clip", self.policy_clip),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Config { field, reason: format!("must be positive, got {v}") });
            }
        }
        if !(self.alpha.is_finite() && self.alpha >= 0.0) {
            return Err(Error::Config {
                field: "alpha",
                reason: format!("must be zero or positive, got {}", self.alpha),
            });
        }
        if let Some(share) = self.target_entropy
            && !(share.is_finite() && share > 0.0 && share <= 1.0 && self.alpha > 0.0)
        {
            return Err(Error::Config {
                field: "target_entropy",
                reason: format!(
                    "must be a share of ln |A| in (0, 1], with alpha above 0 to start from; got {share} and alpha {}",
                    self.alpha
                ),
            });
        }
        let unit = [("gamma_e", self.gamma_e), ("gamma_i", self.gamma_i), ("tau", self.tau)];
        for (field, v) in unit {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::Config { field, reason: format!("must be in [0, 1], got {v}") });
            }
        }
        if self.pol_hidden == 0 || self.critic_hidden == 0 || self.batch_size == 0 {
            return Err(Error::Config {
                field: "pol_hidden",
                reason: "network widths and batch size must be positive".into(),
            });
        }
        if self.buffer_size == 0 {
            return Err(Error::Config { field: "buffer_size", reason: "must be positive".into() });
        }
        Ok(())
    }
}

/// The shape of one team's networks: which agents it controls and what they see.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TeamShape {
    /// All agents in the environment, both teams (N).
    pub n_agents: usize,
    /// Length of one agent's observation.
    pub obs_dim: usize,
    /// Length of the critic's global state.
    pub state_dim: usize,
    /// Number of discrete actions (4, or 5 with stay).
    pub n_actions: usize,
    /// Global indices of the agents this team controls, ascending.
    pub team_agents: Vec<usize>,
    /// Policy heads per agent: 3 for the cooperative team, 1 for the adversary.
    pub n_heads: usize,
    /// Whether the team has intrinsic critics (cooperative yes, adversary no).
    pub intrinsic: bool,
}

impl TeamShape {
    /// Number of agents in the team.
    pub fn n_team(&self) -> usize {
        self.team_agents.len()
    }

    /// Critic kinds: extrinsic, plus intrinsic when present.
    pub fn n_kinds(&self) -> usize {
        1 + usize::from(self.intrinsic)
    }

    /// Number of fused Q-networks: kinds x heads x team agents.
    pub fn n_nets(&self) -> usize {
        self.n_kinds() * self.n_heads * self.n_team()
    }

    /// Width of the one-hot input of the other agents' actions, `A * (N - 1)`.
    pub fn others_dim(&self) -> usize {
        self.n_actions * (self.n_agents - 1)
    }

    /// Checks that the indices and sizes fit together.
    pub fn validate(&self) -> Result<()> {
        let bad = |field, reason: String| Err(Error::Config { field, reason });
        if self.n_agents < 1 || self.obs_dim == 0 || self.state_dim == 0 || self.n_actions < 2 {
            return bad("n_agents", format!("sizes too small: {self:?}"));
        }
        if self.n_heads == 0 {
            return bad("n_heads", "must be at least 1".into());
        }
        if self.team_agents.is_empty() {
            return bad("team_agents", "a team needs at least one agent".into());
        }
        if !self.team_agents.windows(2).all(|w| w[0] < w[1]) || self.team_agents.iter().any(|&i| i >= self.n_agents) {
            return bad("team_agents", format!("must ascend below {}: {:?}", self.n_agents, self.team_agents));
        }
        Ok(())
    }
}
