//! One SAC update of one team, in paper order with CleanRL's names (SPEC 4.3, 4.4; DECISIONS
//! "Learning": exact expectation over the agent's own actions, entropy inside `gamma (1 - d)`).

use candle_core::{D, Device, Tensor, Var};
use candle_nn::ops::log_softmax;
use rand::Rng as _;

use super::adam::{clip_grad_norm, clip_grad_norm_grouped, track};
use super::buffer::Batch;
use super::config::TeamShape;
use super::critic_nets::ActiveRows;
use super::init::copy_var;
use super::team::{Team, sample_categorical};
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
}

impl Losses {
    /// `(metric name, value)` pairs in CleanRL's namespace.
    pub fn metrics(&self) -> [(&'static str, f64); 5] {
        [
            ("losses/qf_loss", self.qf_loss),
            ("losses/qf_int_loss", self.qf_int_loss),
            ("losses/policy_loss", self.policy_loss),
            ("losses/entropy", self.entropy),
            ("losses/alpha", self.alpha),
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
        let n_other = other.map_or(0, |o| o.team.shape.n_team());
        let draws = Draws::new(&self.shape, n_other, batch.batch_size, rng);
        self.update_with_draws(batch, other, beta, step, &draws)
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
        check_batch(&self.shape, batch, other)?;
        let sh = self.shape.clone();
        let (n, t_n, h_n, k_n, a_n, b) =
            (sh.n_agents, sh.n_team(), sh.n_heads, sh.n_kinds(), sh.n_actions, batch.batch_size);
        let (s, o) = (sh.state_dim, sh.obs_dim);
        let alpha = self.alpha();
        let dev = Device::Cpu;
        let state = Tensor::from_slice(&batch.state, (b, s), &dev)?;
        let obs = team_rows(&batch.obs, &sh.team_agents, b, o)?;

        // --- Critic loss (SPEC 4.3) ---
        let (qf_loss_t, qf_int_loss_t) = self.critic_loss(batch, other, draws)?;
        let qf_loss = scalar(&qf_loss_t)?;
        let qf_int_loss = scalar(&qf_int_loss_t)?;
        let nonfinite = |what: &str| Error::NonFinite { what: what.into(), update: self.n_updates, step };
        if !qf_loss.is_finite() {
            return Err(nonfinite("losses/qf_loss"));
        }
        if !qf_int_loss.is_finite() {
            return Err(nonfinite("losses/qf_int_loss"));
        }
        let q_vars = self.qf.vars();
        let grads = (qf_loss_t + qf_int_loss_t)?.backward()?;
        let mut q_grads = grads_of(&grads, &q_vars)?;
        clip_grad_norm(&mut q_grads, self.cfg.critic_clip)?;
        // Snapshot so a non-finite policy loss can restore the critic (weights stay last-good).
        let q_snapshot = (q_vars.iter().map(|v| copy_var(v)).collect::<Result<Vec<_>>>()?, self.q_optimizer.snapshot());
        self.q_optimizer.step(&q_vars, &q_grads)?;

        // --- Policy loss (SPEC 4.4 with the exact expectation; critic detached) ---
        let logits = self.policy.forward(&obs)?; // [T, H, B, A]
        let log_pi = log_softmax(&logits, D::Minus1)?;
        let action_probs = log_pi.exp()?;
        let pi_v: Vec<f32> = action_probs.flatten_all()?.to_vec1()?;
        let mut cur_actions = Vec::with_capacity(h_n * n * b);
        for _ in 0..h_n {
            cur_actions.extend_from_slice(&batch.actions); // other team: actions from the batch
        }
        for h in 0..h_n {
            for (t, &j) in sh.team_agents.iter().enumerate() {
                for bb in 0..b {
                    let p = &pi_v[((t * h_n + h) * b + bb) * a_n..][..a_n];
                    cur_actions[(h * n + j) * b + bb] = sample_categorical(p, draws.current[(h * t_n + t) * b + bb]);
                }
            }
        }
        let pol_others = others_rows(&sh, &cur_actions, h_n, b);
        let q_pol = self.qf.forward(&state, pol_others)?.detach().reshape((k_n, h_n, t_n, b, a_n))?;
        let mut q_mix = q_pol.get(0)?;
        if sh.intrinsic {
            q_mix = (q_mix + (q_pol.get(1)? * beta)?)?;
        }
        let q_mix = q_mix.transpose(0, 1)?; // [T, H, B, A]
        let per_head = (&action_probs * ((&log_pi * alpha)? - q_mix)?)?.sum(D::Minus1)?.mean(D::Minus1)?; // [T, H]
        let reg = logits.sqr()?.mean(D::Minus1)?.mean(D::Minus1)?; // [T, H]
        let policy_loss_t = (per_head + (reg * self.cfg.logit_reg)?)?.sum_all()?;
        let policy_loss = scalar(&policy_loss_t)?;
        let entropy = -scalar(&(&action_probs * &log_pi)?.sum(D::Minus1)?.mean_all()?)?;
        if !policy_loss.is_finite() {
            for (v, saved) in q_vars.iter().zip(&q_snapshot.0) {
                v.set(saved.as_tensor())?;
            }
            self.q_optimizer = q_snapshot.1;
            return Err(nonfinite("losses/policy_loss"));
        }
        let p_vars = self.policy.vars();
        let grads = policy_loss_t.backward()?;
        let mut p_grads = grads_of(&grads, &p_vars)?;
        clip_grad_norm_grouped(&mut p_grads, t_n, self.cfg.policy_clip)?;
        self.policy_optimizer.step(&p_vars, &p_grads)?;

        // --- Entropy coefficient (CleanRL's discrete autotune, optional) ---
        if self.cfg.autotune {
            let target_entropy = self.cfg.target_entropy_scale * (a_n as f64).ln();
            // alpha_loss = -alpha * (target_entropy - entropy); d/d log_alpha of it:
            let grad = -alpha * (target_entropy - entropy);
            let [m, v, t] = &mut self.alpha_adam;
            *t += 1.0;
            *m = 0.9 * *m + 0.1 * grad;
            *v = 0.999 * *v + 0.001 * grad * grad;
            let denom = (*v).sqrt() / (1.0 - 0.999f64.powf(*t)).sqrt() + self.cfg.adam_eps;
            self.log_alpha -= self.cfg.q_lr / (1.0 - 0.9f64.powf(*t)) * *m / denom;
        }

        // --- Soft target updates (SPEC 4.5) ---
        let tau = self.cfg.tau;
        track(&self.qf_target.vars(), &self.qf.vars(), tau)?;
        track(&self.policy_target.vars(), &self.policy.vars(), tau)?;
        self.n_updates += 1;
        Ok(Losses { qf_loss, qf_int_loss, policy_loss, entropy, alpha })
    }

    /// The extrinsic (MSE) and intrinsic (SmoothL1) critic losses, each summed over heads and
    /// agents, with the exact expectation over the agent's own next action (SPEC 4.3, DECISIONS).
    pub fn critic_loss(&self, batch: &Batch, other: Option<OtherTeam<'_>>, draws: &Draws) -> Result<(Tensor, Tensor)> {
        check_batch(&self.shape, batch, other)?;
        let sh = self.shape.clone();
        let (n, t_n, h_n, k_n, a_n, b) =
            (sh.n_agents, sh.n_team(), sh.n_heads, sh.n_kinds(), sh.n_actions, batch.batch_size);
        let (s, o) = (sh.state_dim, sh.obs_dim);
        let alpha = self.alpha();
        let dev = Device::Cpu;
        let state = Tensor::from_slice(&batch.state, (b, s), &dev)?;
        let next_state = Tensor::from_slice(&batch.next_state, (b, s), &dev)?;
        let next_obs = team_rows(&batch.next_obs, &sh.team_agents, b, o)?;

        // --- Critic target (SPEC 4.3, exact expectation over a'_i) ---
        let next_logits = self.policy_target.forward(&next_obs)?; // [T, H, B, A]
        let next_log_pi = log_softmax(&next_logits, D::Minus1)?;
        let next_pi = next_log_pi.exp()?;
        let next_pi_v: Vec<f32> = next_pi.flatten_all()?.to_vec1()?;
        // Joint next actions [H, N, B]: teammates from their head-h target policies, the other
        // team from its target policy's acting head.
        let mut next_actions = vec![0u32; h_n * n * b];
        for h in 0..h_n {
            for (t, &j) in sh.team_agents.iter().enumerate() {
                for bb in 0..b {
                    let p = &next_pi_v[((t * h_n + h) * b + bb) * a_n..][..a_n];
                    next_actions[(h * n + j) * b + bb] = sample_categorical(p, draws.next_team[(h * t_n + t) * b + bb]);
                }
            }
        }
        if let Some(other) = other {
            let osh = &other.team.shape;
            let head = other.head.min(osh.n_heads - 1);
            let other_obs = team_rows(&batch.next_obs, &osh.team_agents, b, o)?;
            let logits = other.team.policy_target.forward(&other_obs)?.narrow(1, head, 1)?;
            let p_v: Vec<f32> = candle_nn::ops::softmax(&logits, D::Minus1)?.flatten_all()?.to_vec1()?;
            for (t, &j) in osh.team_agents.iter().enumerate() {
                for bb in 0..b {
                    let a = sample_categorical(&p_v[(t * b + bb) * a_n..][..a_n], draws.next_other[t * b + bb]);
                    for h in 0..h_n {
                        next_actions[(h * n + j) * b + bb] = a;
                    }
                }
            }
        }
        let next_others = others_rows(&sh, &next_actions, h_n, b);
        let qf_next_target = self.qf_target.forward(&next_state, next_others)?.reshape((k_n, h_n, t_n, b, a_n))?;
        let next_pi_ht = next_pi.transpose(0, 1)?.unsqueeze(0)?; // [1, H, T, B, A]
        let next_log_pi_ht = next_log_pi.transpose(0, 1)?.unsqueeze(0)?;
        let soft_next = qf_next_target.broadcast_sub(&(next_log_pi_ht * alpha)?)?;
        let next_v = next_pi_ht.broadcast_mul(&soft_next)?.sum(D::Minus1)?; // [K, H, T, B]
        let (rewards, discounts) = targets_rb(&self.cfg, &sh, batch);
        let rewards = Tensor::from_vec(rewards, (k_n, h_n, t_n, b), &dev)?;
        let discounts = Tensor::from_vec(discounts, (k_n, h_n, t_n, b), &dev)?;
        let next_q_value = (rewards + (discounts * next_v)?)?.detach();

        // --- Critic loss: MSE for extrinsic, SmoothL1 for intrinsic (SPEC 4.3) ---
        let cur_others = others_rows(&sh, &batch.actions, 1, b);
        let qf_values = self.qf.forward(&state, cur_others)?; // [n_nets, B, A]
        let qf_a_values = qf_values.gather(&own_actions(&sh, &batch.actions, b)?, 2)?.reshape((k_n, h_n, t_n, b))?;
        let diff = (qf_a_values - &next_q_value)?;
        let qf_loss_t = diff.narrow(0, 0, 1)?.sqr()?.mean(D::Minus1)?.sum_all()?;
        let qf_int_loss_t = if sh.intrinsic {
            huber(&diff.narrow(0, 1, 1)?)?.mean(D::Minus1)?.sum_all()?
        } else {
            qf_loss_t.zeros_like()?
        };
        Ok((qf_loss_t, qf_int_loss_t))
    }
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

/// Gradients of `vars` from a backward pass; zeros for a variable the loss does not reach.
pub(crate) fn grads_of(grads: &candle_core::backprop::GradStore, vars: &[&Var]) -> Result<Vec<Tensor>> {
    vars.iter()
        .map(|v| match grads.get(v.as_tensor()) {
            Some(g) => Ok(g.clone()),
            None => Ok(v.as_tensor().zeros_like()?),
        })
        .collect()
}

/// The rows `[T, B, O]` of the team's agents from an agent-major `[N, B, O]` array.
pub(crate) fn team_rows(x: &[f32], agents: &[usize], b: usize, o: usize) -> Result<Tensor> {
    let mut out = Vec::with_capacity(agents.len() * b * o);
    for &j in agents {
        out.extend_from_slice(&x[j * b * o..(j + 1) * b * o]);
    }
    Ok(Tensor::from_vec(out, (agents.len(), b, o), &Device::Cpu)?)
}

/// For every net `(kind, head, agent)` and sample, the critic rows that the N - 1 other agents'
/// actions switch on (agent `p`-th in index order, action `a`: row `p A + a`), then the bias row
/// `A (N - 1)` ([`ActiveRows`]). `actions` is `[heads, N, B]`; with one head it serves every head.
pub(crate) fn others_rows(sh: &TeamShape, actions: &[u32], heads: usize, b: usize) -> ActiveRows {
    let (n, a_n, h_n, t_n) = (sh.n_agents, sh.n_actions, sh.n_heads, sh.n_team());
    let per = n; // N - 1 others and the bias
    let mut rows = vec![sh.others_dim() as u32; sh.n_nets() * b * per];
    for k in 0..sh.n_kinds() {
        for h in 0..h_n {
            let hh = if heads == 1 { 0 } else { h };
            for (t, &i) in sh.team_agents.iter().enumerate() {
                let net = (k * h_n + h) * t_n + t;
                for (p, j) in (0..n).filter(|&j| j != i).enumerate() {
                    let acts = &actions[(hh * n + j) * b..][..b];
                    for (bb, &a) in acts.iter().enumerate() {
                        rows[(net * b + bb) * per + p] = (p * a_n) as u32 + a;
                    }
                }
            }
        }
    }
    ActiveRows { n_nets: sh.n_nets(), batch: b, per, rows }
}

/// Each net's own agent's batch action as gather indices `[n_nets, B, 1]`.
fn own_actions(sh: &TeamShape, actions: &[u32], b: usize) -> Result<Tensor> {
    let mut idx = Vec::with_capacity(sh.n_nets() * b);
    for _ in 0..sh.n_kinds() * sh.n_heads {
        for &i in &sh.team_agents {
            idx.extend_from_slice(&actions[i * b..(i + 1) * b]);
        }
    }
    Ok(Tensor::from_vec(idx, (sh.n_nets(), b, 1), &Device::Cpu)?)
}

/// Rewards and discounts `[K, H, T, B]`: `r` and `gamma_e (1 - d)` for extrinsic nets,
/// `r_int[h, t]` and `gamma_i (1 - d)` for intrinsic ones.
pub(crate) fn targets_rb(cfg: &super::SacConfig, sh: &TeamShape, batch: &Batch) -> (Vec<f32>, Vec<f32>) {
    let (h_n, t_n, b) = (sh.n_heads, sh.n_team(), batch.batch_size);
    let mut r = Vec::with_capacity(sh.n_nets() * b);
    let mut g = Vec::with_capacity(sh.n_nets() * b);
    for k in 0..sh.n_kinds() {
        let gamma = if k == 0 { cfg.gamma_e } else { cfg.gamma_i } as f32;
        for h in 0..h_n {
            for t in 0..t_n {
                for bb in 0..b {
                    r.push(if k == 0 { batch.reward[bb] } else { batch.intr_reward[(h * t_n + t) * b + bb] });
                    g.push(gamma * (1.0 - batch.done[bb]));
                }
            }
        }
    }
    (r, g)
}

fn check_batch(sh: &TeamShape, batch: &Batch, other: Option<OtherTeam<'_>>) -> Result<()> {
    let (n, b) = (sh.n_agents, batch.batch_size);
    let bad = |reason: String| Err(Error::Config { field: "batch", reason });
    let ok = batch.state.len() == b * sh.state_dim
        && batch.next_state.len() == b * sh.state_dim
        && batch.obs.len() == n * b * sh.obs_dim
        && batch.next_obs.len() == n * b * sh.obs_dim
        && batch.actions.len() == n * b
        && batch.reward.len() == b
        && batch.done.len() == b
        && (!sh.intrinsic || batch.intr_reward.len() == sh.n_heads * sh.n_team() * b);
    if b == 0 || !ok {
        return bad("array lengths do not fit the team's shape".into());
    }
    if batch.actions.iter().any(|&a| a as usize >= sh.n_actions) {
        return bad(format!("action index >= {}", sh.n_actions));
    }
    let covered = sh.n_team() + other.map_or(0, |o| o.team.shape.n_team());
    if covered != n {
        return bad(format!("the two teams control {covered} of {n} agents; pass the other team"));
    }
    Ok(())
}
