//! One SAC update of one team, in paper order with CleanRL's names (SPEC 4.3, 4.4; DECISIONS
//! "Learning": exact expectation over the agent's own actions, entropy inside `gamma (1 - d)`).

use candle_core::{D, Tensor};
use candle_nn::ops::{log_softmax, softmax};
use rand::Rng as _;

use super::adam::{clip_grad_norm, clip_grad_norm_grouped, grads_of, track};
use super::buffer::Batch;
use super::config::TeamShape;
use super::init::copy_var;
use super::layout::{
    BatchTensors, JointActions, check_batch, own_actions, rewards_and_discounts, sample_team, set_other_team, team_rows,
};
use super::team::Team;
use crate::rng::Rng;
use crate::{Error, Result};

/// The other team during an update: its target policy's head `head` samples its agents' next
/// actions for the critic target.
#[derive(Debug, Clone, Copy)]
pub struct OtherTeam<'a> {
    /// The other team's learner.
    pub team: &'a Team,
    /// Which of its heads acts (the meta-policy's current head, clamped to its head count).
    pub head: usize,
}

/// The losses of one update, named as CleanRL logs them (`losses/qf_loss`, ...).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Losses {
    /// Extrinsic critic loss: MSE summed over heads and agents.
    pub qf_loss: f64,
    /// Intrinsic critic loss: Huber summed over heads and agents (0 without intrinsic critics).
    pub qf_int_loss: f64,
    /// Policy loss summed over heads and agents, regulariser included.
    pub policy_loss: f64,
    /// Mean policy entropy over agents, heads and the batch.
    pub entropy: f64,
    /// Entropy coefficient used.
    pub alpha: f64,
    /// The critic's gradient norm before clipping.
    pub qf_grad_norm: f64,
    /// The largest of the agents' policy gradient norms before clipping.
    pub policy_grad_norm: f64,
}

impl Losses {
    /// `(metric name, value)` pairs in CleanRL's namespace.
    pub fn metrics(&self) -> [(&'static str, f64); 7] {
        [
            ("losses/qf_loss", self.qf_loss),
            ("losses/qf_int_loss", self.qf_int_loss),
            ("losses/policy_loss", self.policy_loss),
            ("losses/entropy", self.entropy),
            ("losses/alpha", self.alpha),
            ("losses/qf_grad_norm", self.qf_grad_norm),
            ("losses/policy_grad_norm", self.policy_grad_norm),
        ]
    }
}

/// The uniform numbers behind every sampled action of one update, drawn up front in a fixed
/// order (target `[H, T, B]`, other team `[T', B]`, current `[H, T, B]`) so that another
/// implementation given the same draws samples the same actions.
#[derive(Debug, Clone)]
pub struct Draws {
    /// Teammates' next actions from their head-h target policies, `[H, T, B]`.
    pub next_team: Vec<f32>,
    /// The other team's next actions, `[T', B]`.
    pub next_other: Vec<f32>,
    /// Teammates' current actions for the policy loss, `[H, T, B]`.
    pub current: Vec<f32>,
}

impl Draws {
    /// Draws for `shape`'s team with `n_other` agents in the other team and batch size `b`.
    pub fn new(shape: &TeamShape, n_other: usize, b: usize, rng: &mut Rng) -> Self {
        let mut draw = |n: usize| (0..n).map(|_| rng.random::<f32>()).collect::<Vec<f32>>();
        let ht = shape.n_heads * shape.n_team() * b;
        Self { next_team: draw(ht), next_other: draw(n_other * b), current: draw(ht) }
    }
}

/// A teacher the policy step imitates (kickstarting): `weight` times the mean over labelled rows of
/// `-log pi(label)` is added to the policy loss, for every head.
#[derive(Debug, Clone, Copy)]
pub struct Imitation<'a> {
    /// The teacher's action per team agent and batch row, `[T, B]`; a label at or above the action
    /// count marks a row the teacher did not label.
    pub labels: &'a [u32],
    /// The term's weight (0 leaves the update exactly as without a teacher).
    pub weight: f64,
}

impl Team {
    /// One update of this team on `batch` (SPEC 4.3-4.5): critic step, policy step, soft target
    /// update. `beta` weighs the intrinsic critics in the policy loss; `step` is the env-step
    /// counter for error reports. Fails with [`Error::NonFinite`] before changing any weight.
    pub fn update(
        &mut self,
        batch: &Batch,
        other: Option<OtherTeam<'_>>,
        beta: f64,
        step: u64,
        rng: &mut Rng,
    ) -> Result<Losses> {
        let draws = self.draws_for(batch, other, rng);
        self.update_with_draws(batch, other, beta, step, &draws)
    }

    fn draws_for(&self, batch: &Batch, other: Option<OtherTeam<'_>>, rng: &mut Rng) -> Draws {
        Draws::new(&self.shape, other.map_or(0, |o| o.team.shape.n_team()), batch.batch_size, rng)
    }

    /// [`Team::update`] with a teacher's labels for the policy step ([`Imitation`]).
    pub fn update_imitating(
        &mut self,
        batch: &Batch,
        other: Option<OtherTeam<'_>>,
        step: u64,
        imitation: Imitation<'_>,
        rng: &mut Rng,
    ) -> Result<Losses> {
        let draws = self.draws_for(batch, other, rng);
        self.update_full(batch, other, 0.0, step, &draws, Some(imitation))
    }

    /// [`Team::update`] with the random draws given.
    pub fn update_with_draws(
        &mut self,
        batch: &Batch,
        other: Option<OtherTeam<'_>>,
        beta: f64,
        step: u64,
        draws: &Draws,
    ) -> Result<Losses> {
        self.update_full(batch, other, beta, step, draws, None)
    }

    fn update_full(
        &mut self,
        batch: &Batch,
        other: Option<OtherTeam<'_>>,
        beta: f64,
        step: u64,
        draws: &Draws,
        imitation: Option<Imitation<'_>>,
    ) -> Result<Losses> {
        check_batch(&self.shape, batch, other.map(|o| &o.team.shape))?;
        if let Some(im) = imitation
            && (im.labels.len() != self.shape.n_team() * batch.batch_size || !im.weight.is_finite() || im.weight < 0.0)
        {
            return Err(Error::Config {
                field: "imitation",
                reason: format!(
                    "needs {} labels and a finite weight of at least 0, got {} and {}",
                    self.shape.n_team() * batch.batch_size,
                    im.labels.len(),
                    im.weight
                ),
            });
        }
        let x = BatchTensors::new(&self.shape, batch)?;
        let nonfinite = |what: &str, update| Error::NonFinite { what: what.into(), update, step };

        // Critic step (SPEC 4.3).
        let (qf_loss_t, qf_int_loss_t) = self.critic_losses(&x, batch, other, draws)?;
        let (qf_loss, qf_int_loss) = (scalar(&qf_loss_t)?, scalar(&qf_int_loss_t)?);
        for (what, loss) in [("losses/qf_loss", qf_loss), ("losses/qf_int_loss", qf_int_loss)] {
            if !loss.is_finite() {
                return Err(nonfinite(what, self.n_updates));
            }
        }
        let q_vars = self.qf.vars();
        let mut q_grads = grads_of(&(qf_loss_t + qf_int_loss_t)?.backward()?, &q_vars)?;
        let qf_grad_norm = clip_grad_norm(&mut q_grads, self.cfg.critic_clip)?;
        // Kept so that a non-finite policy loss leaves the critic as it was.
        let last_good = (q_vars.iter().map(|v| copy_var(v)).collect::<Result<Vec<_>>>()?, self.q_optimizer.snapshot());
        self.q_optimizer.step(&q_vars, &q_grads)?;

        // Policy step (SPEC 4.4, the critic detached).
        let (policy_loss_t, entropy) = self.policy_loss(&x, batch, beta, draws, imitation)?;
        let policy_loss = scalar(&policy_loss_t)?;
        if !policy_loss.is_finite() {
            for (v, saved) in q_vars.iter().zip(&last_good.0) {
                v.set(saved.as_tensor())?;
            }
            self.q_optimizer = last_good.1;
            return Err(nonfinite("losses/policy_loss", self.n_updates));
        }
        let p_vars = self.policy.vars();
        let mut p_grads = grads_of(&policy_loss_t.backward()?, &p_vars)?;
        let policy_grad_norm = clip_grad_norm_grouped(&mut p_grads, self.shape.n_team(), self.cfg.policy_clip)?
            .into_iter()
            .fold(0.0, f64::max);
        self.policy_optimizer.step(&p_vars, &p_grads)?;

        // Soft target updates (SPEC 4.5).
        track(&self.qf_target.vars(), &self.qf.vars(), self.cfg.tau)?;
        track(&self.policy_target.vars(), &self.policy.vars(), self.cfg.tau)?;
        self.n_updates += 1;
        let alpha = self.alpha();
        self.learn_alpha(entropy);
        Ok(Losses { qf_loss, qf_int_loss, policy_loss, entropy, alpha, qf_grad_norm, policy_grad_norm })
    }

    /// With a target entropy, one gradient step on `ln alpha` of `-ln alpha (entropy_target -
    /// entropy)` at the critic's learning rate: alpha falls while the policy's entropy is above the
    /// target and rises while it is below.
    fn learn_alpha(&mut self, entropy: f64) {
        if let Some(share) = self.cfg.target_entropy {
            let target = share * (self.shape.n_actions as f64).ln();
            let log_alpha = self.cfg.alpha.ln() - self.cfg.q_lr * (entropy - target);
            self.cfg.alpha = log_alpha.exp().clamp(1e-6, 1e3);
        }
    }

    /// The extrinsic (MSE) and intrinsic (SmoothL1) critic losses, each summed over heads and
    /// agents, with the exact expectation over the agent's own next action (SPEC 4.3, DECISIONS).
    pub fn critic_loss(&self, batch: &Batch, other: Option<OtherTeam<'_>>, draws: &Draws) -> Result<(Tensor, Tensor)> {
        check_batch(&self.shape, batch, other.map(|o| &o.team.shape))?;
        self.critic_losses(&BatchTensors::new(&self.shape, batch)?, batch, other, draws)
    }

    fn critic_losses(
        &self,
        x: &BatchTensors,
        batch: &Batch,
        other: Option<OtherTeam<'_>>,
        draws: &Draws,
    ) -> Result<(Tensor, Tensor)> {
        let sh = &self.shape;
        let (k_n, h_n, t_n, b, a_n) = (sh.n_kinds(), sh.n_heads, sh.n_team(), batch.batch_size, sh.n_actions);
        let alpha = self.alpha();

        // Critic target: teammates' next actions from their head-h target policies, the other
        // team's from its target policy's acting head, the own action in expectation.
        let next_log_pi = log_softmax(&self.policy_target.forward(&x.next_obs)?, D::Minus1)?; // [T, H, B, A]
        let next_pi = next_log_pi.exp()?;
        let mut next_actions = sample_team(sh, &next_pi.flatten_all()?.to_vec1()?, &draws.next_team, &batch.actions);
        if let Some(other) = other {
            let osh = &other.team.shape;
            let other_obs = team_rows(&batch.next_obs, &osh.team_agents, b, sh.obs_dim)?;
            let logits = other.team.policy_target.forward(&other_obs)?.narrow(1, other.head.min(osh.n_heads - 1), 1)?;
            let probs = softmax(&logits, D::Minus1)?.flatten_all()?.to_vec1()?;
            set_other_team(&mut next_actions, sh, osh, &probs, &draws.next_other);
        }
        let next_actions = JointActions { heads: h_n, actions: &next_actions };
        let qf_next_target = self.qf_target.forward(&x.next_state, next_actions)?.reshape((k_n, h_n, t_n, b, a_n))?;
        let next_pi = next_pi.transpose(0, 1)?.unsqueeze(0)?; // [1, H, T, B, A]
        let next_log_pi = next_log_pi.transpose(0, 1)?.unsqueeze(0)?;
        let soft_next = if self.cfg.critic_entropy {
            qf_next_target.broadcast_sub(&(next_log_pi * alpha)?)?
        } else {
            qf_next_target
        };
        let next_v = next_pi.broadcast_mul(&soft_next)?.sum(D::Minus1)?; // [K, H, T, B]
        let (rewards, discounts) = rewards_and_discounts(&self.cfg, sh, batch);
        let rewards = Tensor::from_vec(rewards, (k_n, h_n, t_n, b), next_v.device())?;
        let discounts = Tensor::from_vec(discounts, (k_n, h_n, t_n, b), next_v.device())?;
        let next_q_value = (rewards + (discounts * next_v)?)?.detach();

        // Critic loss: MSE for the extrinsic nets, SmoothL1 for the intrinsic ones.
        let qf_values = self.qf.forward(&x.state, JointActions { heads: 1, actions: &batch.actions })?;
        let qf_a_values = qf_values.gather(&own_actions(sh, &batch.actions, b)?, 2)?.reshape((k_n, h_n, t_n, b))?;
        let diff = (qf_a_values - &next_q_value)?;
        let qf_loss = diff.narrow(0, 0, 1)?.sqr()?.mean(D::Minus1)?.sum_all()?;
        let qf_int_loss = if sh.intrinsic {
            huber(&diff.narrow(0, 1, 1)?)?.mean(D::Minus1)?.sum_all()?
        } else {
            qf_loss.zeros_like()?
        };
        Ok((qf_loss, qf_int_loss))
    }

    /// The policy loss summed over agents and heads with the exact expectation over the agent's
    /// own action, the logit regulariser included, and the mean entropy (SPEC 4.4). Teammates'
    /// actions come from their current head-h policies, the other team's from the batch.
    fn policy_loss(
        &self,
        x: &BatchTensors,
        batch: &Batch,
        beta: f64,
        draws: &Draws,
        imitation: Option<Imitation<'_>>,
    ) -> Result<(Tensor, f64)> {
        let sh = &self.shape;
        let (k_n, h_n, t_n, b, a_n) = (sh.n_kinds(), sh.n_heads, sh.n_team(), batch.batch_size, sh.n_actions);
        let logits = self.policy.forward(&x.obs)?; // [T, H, B, A]
        let log_pi = log_softmax(&logits, D::Minus1)?;
        let pi = log_pi.exp()?;
        let actions = sample_team(sh, &pi.flatten_all()?.to_vec1()?, &draws.current, &batch.actions);
        let actions = JointActions { heads: h_n, actions: &actions };
        let q = self.qf.forward(&x.state, actions)?.detach().reshape((k_n, h_n, t_n, b, a_n))?;
        let mut q_mix = q.get(0)?;
        if sh.intrinsic {
            q_mix = (q_mix + (q.get(1)? * beta)?)?;
        }
        let q_mix = q_mix.transpose(0, 1)?; // [T, H, B, A]
        let per_head = (&pi * ((&log_pi * self.alpha())? - q_mix)?)?.sum(D::Minus1)?.mean(D::Minus1)?; // [T, H]
        let reg = logits.sqr()?.mean(D::Minus1)?.mean(D::Minus1)?; // [T, H]
        let mut loss = (per_head + (reg * self.cfg.logit_reg)?)?.sum_all()?;
        if let Some(im) = imitation.filter(|im| im.weight > 0.0) {
            loss = (loss + (imitation_loss(&log_pi, im)? * im.weight)?)?;
        }
        let entropy = -scalar(&(&pi * &log_pi)?.sum(D::Minus1)?.mean_all()?)?;
        Ok((loss, entropy))
    }
}

/// The mean over labelled rows, agents and heads of `-log pi(label | o)` for `log_pi`
/// `[T, H, B, A]`; 0 when no row is labelled.
fn imitation_loss(log_pi: &Tensor, im: Imitation<'_>) -> Result<Tensor> {
    let (t_n, h_n, b, a_n) = log_pi.dims4()?;
    let mut mask = vec![0f32; t_n * h_n * b * a_n];
    let mut labelled = 0usize;
    for t in 0..t_n {
        for (row, &label) in im.labels[t * b..(t + 1) * b].iter().enumerate() {
            let label = label as usize;
            if label >= a_n {
                continue;
            }
            labelled += h_n;
            for h in 0..h_n {
                mask[((t * h_n + h) * b + row) * a_n + label] = 1.0;
            }
        }
    }
    let mask = Tensor::from_vec(mask, (t_n, h_n, b, a_n), log_pi.device())?;
    Ok(((log_pi * mask)?.sum_all()? * (-1.0 / labelled.max(1) as f64))?)
}

/// SmoothL1 with beta 1: `0.5 x^2` for `|x| < 1`, else `|x| - 0.5`, written as
/// `0.5 m^2 + (|x| - m)` with `m = min(|x|, 1)`.
pub(crate) fn huber(x: &Tensor) -> Result<Tensor> {
    let a = x.abs()?;
    let m = a.clamp(0.0f32, 1.0f32)?;
    Ok(((m.sqr()? * 0.5)? + (a - m)?)?)
}

fn scalar(t: &Tensor) -> Result<f64> {
    Ok(f64::from(t.to_scalar::<f32>()?))
}
