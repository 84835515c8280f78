//! One team's learner state: policies, critic, their targets and optimizers; acting.

use candle_core::{D, Device, Tensor, Var};
use rand::Rng as _;

use super::adam::Adam;
use super::categorical::{argmax, sample_categorical};
use super::config::{SacConfig, TeamShape};
use super::critic::Critic;
use super::policy::PolicyNet;
use crate::rng::Rng;
use crate::{Error, Result};

/// A team's networks and optimizer state (paper Algorithm 1: each team has its own critic,
/// policies and optimizers, DECISIONS "Adversarial training").
#[derive(Debug)]
pub struct Team {
    /// Hyperparameters.
    pub cfg: SacConfig,
    /// Sizes and the agents this team controls.
    pub shape: TeamShape,
    /// Current policies of every team agent.
    pub policy: PolicyNet,
    /// Target policies, soft-updated.
    pub policy_target: PolicyNet,
    /// Central critic.
    pub qf: Critic,
    /// Target critic, soft-updated.
    pub qf_target: Critic,
    pub(crate) q_optimizer: Adam,
    pub(crate) policy_optimizer: Adam,
    /// Updates done so far.
    pub n_updates: u64,
}

impl Team {
    /// Fresh networks from `rng`: policy then critic; targets are hard copies (SPEC 4.1, 4.2).
    pub fn new(cfg: &SacConfig, shape: &TeamShape, rng: &mut Rng) -> Result<Self> {
        cfg.validate()?;
        shape.validate()?;
        let policy = PolicyNet::new(cfg, shape, rng)?;
        let qf = Critic::new(cfg, shape, rng)?;
        let policy_target = policy.deep_clone()?;
        let qf_target = qf.deep_clone()?;
        let q_optimizer = Adam::new(&qf.vars(), cfg.q_lr, cfg.adam_eps, cfg.q_decay)?;
        let policy_optimizer = Adam::new(&policy.vars(), cfg.pi_lr, cfg.adam_eps, 0.0)?;
        Ok(Self {
            cfg: cfg.clone(),
            shape: shape.clone(),
            policy,
            policy_target,
            qf,
            qf_target,
            q_optimizer,
            policy_optimizer,
            n_updates: 0,
        })
    }

    /// The entropy coefficient: fixed, as in the paper (SPEC 4.3), unless `cfg.target_entropy`
    /// has it learned.
    pub fn alpha(&self) -> f64 {
        self.cfg.alpha
    }

    /// Action probabilities `[T, A]` of head `head` for one observation row per team agent `[T, O]`.
    pub fn probs(&self, obs: &[f32], head: usize) -> Result<Vec<f32>> {
        let (t, o, h) = (self.shape.n_team(), self.shape.obs_dim, self.shape.n_heads);
        if obs.len() != t * o || head >= h {
            return Err(Error::Config {
                field: "act",
                reason: format!("need {t} x {o} observations and head < {h}, got {} and {head}", obs.len()),
            });
        }
        let x = Tensor::from_slice(obs, (t, 1, o), &Device::Cpu)?;
        let logits = self.policy.forward(&x)?.narrow(1, head, 1)?; // [T, 1, 1, A]
        let probs = candle_nn::ops::softmax(&logits, D::Minus1)?;
        Ok(probs.flatten_all()?.to_vec1()?)
    }

    /// Action probabilities `[R, A]` of head `head` for `R` observation rows `[R, O]` of a team of one
    /// shared network (parameter sharing: every agent it plays reads the same weights).
    pub fn probs_shared(&self, obs: &[f32], head: usize) -> Result<Vec<f32>> {
        let (o, h) = (self.shape.obs_dim, self.shape.n_heads);
        if self.shape.n_team() != 1 || !obs.len().is_multiple_of(o) || obs.is_empty() || head >= h {
            return Err(Error::Config {
                field: "act",
                reason: format!(
                    "a shared network needs rows of {o} observations and head < {h}, got {} and {head}",
                    obs.len()
                ),
            });
        }
        let x = Tensor::from_slice(obs, (1, obs.len() / o, o), &Device::Cpu)?;
        let logits = self.policy.forward(&x)?.narrow(1, head, 1)?; // [1, 1, R, A]
        let probs = candle_nn::ops::softmax(&logits, D::Minus1)?;
        Ok(probs.flatten_all()?.to_vec1()?)
    }

    /// As [`Team::act_adjusted`] for a shared network: one action per observation row.
    pub fn act_shared(
        &self,
        obs: &[f32],
        head: usize,
        greedy: bool,
        rng: &mut Rng,
        adjust: impl FnMut(usize, &mut [f32]),
    ) -> Result<Vec<u32>> {
        let probs = self.probs_shared(obs, head)?;
        Ok(self.draw(probs, greedy, rng, adjust))
    }

    /// One action per team agent from head `head`: sampled from the softmax with `rng`, or the
    /// argmax when `greedy`.
    pub fn act(&self, obs: &[f32], head: usize, greedy: bool, rng: &mut Rng) -> Result<Vec<u32>> {
        self.act_adjusted(obs, head, greedy, rng, |_, _| {})
    }

    /// As [`Team::act`], with `adjust(k, probs)` changing team agent `k`'s action probabilities
    /// before the action is drawn (the played policy masks blocked moves this way).
    pub fn act_adjusted(
        &self,
        obs: &[f32],
        head: usize,
        greedy: bool,
        rng: &mut Rng,
        adjust: impl FnMut(usize, &mut [f32]),
    ) -> Result<Vec<u32>> {
        let probs = self.probs(obs, head)?;
        Ok(self.draw(probs, greedy, rng, adjust))
    }

    /// One action per row of `probs` `[R, A]`: `adjust(k, row)` first, then the argmax when
    /// `greedy`, else a draw from `rng`.
    fn draw(
        &self,
        mut probs: Vec<f32>,
        greedy: bool,
        rng: &mut Rng,
        mut adjust: impl FnMut(usize, &mut [f32]),
    ) -> Vec<u32> {
        probs
            .chunks_mut(self.shape.n_actions)
            .enumerate()
            .map(|(k, p)| {
                adjust(k, p);
                if greedy { argmax(p) } else { sample_categorical(p, rng.random::<f32>()) }
            })
            .collect()
    }

    /// Every variable with its stable safetensors name, e.g. `policy.trunk.weight`, `qf_target.fc2.bias`.
    pub fn named_vars(&self) -> Vec<(String, &Var)> {
        let mut out = Vec::new();
        for (prefix, p) in [("policy", &self.policy), ("policy_target", &self.policy_target)] {
            out.extend(p.named_vars().into_iter().map(|(n, v)| (format!("{prefix}.{n}"), v)));
        }
        for (prefix, q) in [("qf", &self.qf), ("qf_target", &self.qf_target)] {
            out.extend(q.named_vars().into_iter().map(|(n, v)| (format!("{prefix}.{n}"), v)));
        }
        out
    }
}
