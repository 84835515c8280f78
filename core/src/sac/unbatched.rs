//! A reference to compare the fused update with: the same update written the straightforward way,
//! one linear layer per (head, agent) network, looped (the `bench sac` baseline and a test's
//! cross-check; compiled for tests and with the `bench` feature only).

use candle_core::{D, Device, Tensor, Var};
use candle_nn::Module;
use candle_nn::ops::{log_softmax, softmax};

use super::adam::{Adam, clip_grad_norm, grads_of, track};
use super::buffer::Batch;
use super::categorical::sample_categorical;
use super::config::{SacConfig, TeamShape};
use super::init::scale_grad;
use super::layout::rewards_and_discounts;
use super::team::Team;
use super::update::{Draws, Losses, huber};
use crate::{Error, Result};

/// One PyTorch-layout linear layer: weight `[out, in]`, bias `[out]`.
#[derive(Debug)]
struct Lin {
    w: Var,
    b: Var,
}

impl Lin {
    fn from(w: Tensor, b: Tensor) -> Result<Self> {
        Ok(Self { w: Var::from_tensor(&w.contiguous()?.copy()?)?, b: Var::from_tensor(&b.contiguous()?.copy()?)? })
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let lin = candle_nn::Linear::new(self.w.as_tensor().clone(), Some(self.b.as_tensor().clone()));
        Ok(lin.forward(x)?)
    }

    fn vars(&self) -> [&Var; 2] {
        [&self.w, &self.b]
    }
}

/// One agent's policy: a trunk and `H` heads of two layers each.
#[derive(Debug)]
struct AgentPolicy {
    trunk: Lin,
    hidden: Vec<Lin>,
    out: Vec<Lin>,
}

impl AgentPolicy {
    /// Logits of every head, `H x [B, A]`.
    fn forward(&self, obs: &Tensor, trunk_scale: f64) -> Result<Vec<Tensor>> {
        let x = scale_grad(&self.trunk.forward(obs)?.relu()?, trunk_scale)?;
        self.hidden.iter().zip(&self.out).map(|(h, o)| o.forward(&h.forward(&x)?.relu()?)).collect()
    }

    fn vars(&self) -> Vec<&Var> {
        let mut v = self.trunk.vars().to_vec();
        v.extend(self.hidden.iter().flat_map(Lin::vars));
        v.extend(self.out.iter().flat_map(Lin::vars));
        v
    }
}

/// The critic as a state encoder and one two-layer network per (kind, head, agent).
#[derive(Debug)]
struct NetCritic {
    encoder: Lin,
    fc1: Vec<Lin>,
    fc2: Vec<Lin>,
}

impl NetCritic {
    fn encode(&self, state: &Tensor, scale: f64) -> Result<Tensor> {
        scale_grad(&self.encoder.forward(state)?.relu()?, scale)
    }

    /// Q-values `[B, A]` of net `n` from the encoding and the others' one-hot actions.
    fn net(&self, n: usize, enc: &Tensor, others: &Tensor) -> Result<Tensor> {
        let x = Tensor::cat(&[others, enc], 1)?;
        self.fc2[n].forward(&self.fc1[n].forward(&x)?.relu()?)
    }

    fn vars(&self) -> Vec<&Var> {
        let mut v = self.encoder.vars().to_vec();
        v.extend(self.fc1.iter().flat_map(Lin::vars));
        v.extend(self.fc2.iter().flat_map(Lin::vars));
        v
    }
}

/// A team with one network per (head, agent), built from a [`Team`]'s weights.
#[derive(Debug)]
pub struct UnbatchedTeam {
    cfg: SacConfig,
    shape: TeamShape,
    policies: Vec<AgentPolicy>,
    policies_target: Vec<AgentPolicy>,
    qf: NetCritic,
    qf_target: NetCritic,
    q_optimizer: Adam,
    policy_optimizers: Vec<Adam>,
}

fn split_policy(p: &super::PolicyNet, t: usize, h_n: usize, ph: usize) -> Result<AgentPolicy> {
    let trunk = Lin::from(p.trunk.weight.as_tensor().get(t)?.t()?, p.trunk.bias.as_tensor().get(t)?.get(0)?)?;
    let mut hidden = Vec::new();
    let mut out = Vec::new();
    for h in 0..h_n {
        let w = p.hidden.weight.as_tensor().get(t)?.narrow(1, h * ph, ph)?.t()?;
        let b = p.hidden.bias.as_tensor().get(t)?.get(0)?.narrow(0, h * ph, ph)?;
        hidden.push(Lin::from(w, b)?);
        let g = t * h_n + h;
        out.push(Lin::from(p.out.weight.as_tensor().get(g)?.t()?, p.out.bias.as_tensor().get(g)?.get(0)?)?);
    }
    Ok(AgentPolicy { trunk, hidden, out })
}

fn split_critic(q: &super::Critic, n_nets: usize, c: usize) -> Result<NetCritic> {
    let encoder = Lin::from(q.encoder_w.as_tensor().t()?, q.encoder_b.as_tensor().get(0)?)?;
    let mut fc1 = Vec::new();
    let mut fc2 = Vec::new();
    for n in 0..n_nets {
        let w_others = q.fc1_others.as_tensor().get(n)?;
        let w_state = q.fc1_state.as_tensor().narrow(1, n * c, c)?;
        let w = Tensor::cat(&[&w_others, &w_state], 0)?.t()?;
        fc1.push(Lin::from(w, q.fc1_b.as_tensor().get(n)?.get(0)?)?);
        fc2.push(Lin::from(q.fc2.weight.as_tensor().get(n)?.t()?, q.fc2.bias.as_tensor().get(n)?.get(0)?)?);
    }
    Ok(NetCritic { encoder, fc1, fc2 })
}

impl UnbatchedTeam {
    /// The same networks as `team` (current and target), split into one layer per network, with
    /// fresh optimizers.
    pub fn from_team(team: &Team) -> Result<Self> {
        let (sh, cfg) = (&team.shape, &team.cfg);
        let split =
            |p| (0..sh.n_team()).map(|t| split_policy(p, t, sh.n_heads, cfg.pol_hidden)).collect::<Result<Vec<_>>>();
        let policies = split(&team.policy)?;
        let policies_target = split(&team.policy_target)?;
        let qf = split_critic(&team.qf, sh.n_nets(), cfg.critic_hidden)?;
        let qf_target = split_critic(&team.qf_target, sh.n_nets(), cfg.critic_hidden)?;
        let q_optimizer = Adam::new(&qf.vars(), cfg.q_lr, cfg.adam_eps, cfg.q_decay)?;
        let policy_optimizers =
            policies.iter().map(|p| Adam::new(&p.vars(), cfg.pi_lr, cfg.adam_eps, 0.0)).collect::<Result<_>>()?;
        Ok(Self {
            cfg: cfg.clone(),
            shape: sh.clone(),
            policies,
            policies_target,
            qf,
            qf_target,
            q_optimizer,
            policy_optimizers,
        })
    }

    /// Agent `t`'s current policy weights flattened in the fused layout's order, for comparisons:
    /// trunk weight `[in, out]`, then each head's hidden and output weight.
    pub fn policy_weights(&self, t: usize) -> Result<Vec<f32>> {
        let p = &self.policies[t];
        let mut out: Vec<f32> = p.trunk.w.as_tensor().t()?.flatten_all()?.to_vec1()?;
        for (h, o) in p.hidden.iter().zip(&p.out) {
            out.extend(h.w.as_tensor().t()?.flatten_all()?.to_vec1::<f32>()?);
            out.extend(o.w.as_tensor().t()?.flatten_all()?.to_vec1::<f32>()?);
        }
        Ok(out)
    }

    /// One update, the loop way; same arguments and meaning as [`Team::update_with_draws`],
    /// with the other team also unbatched.
    // The loops mirror the net index `(kind * H + head) * T + agent`, so they index by head.
    #[allow(clippy::needless_range_loop)]
    pub fn update_with_draws(
        &mut self,
        batch: &Batch,
        other: Option<(&UnbatchedTeam, usize)>,
        beta: f64,
        draws: &Draws,
    ) -> Result<Losses> {
        let sh = self.shape.clone();
        let (n, t_n, h_n, b) = (sh.n_agents, sh.n_team(), sh.n_heads, batch.batch_size);
        let (s, o) = (sh.state_dim, sh.obs_dim);
        let alpha = self.cfg.alpha;
        let trunk_scale = if self.cfg.scale_shared_grads { 1.0 / h_n as f64 } else { 1.0 };
        let enc_scale = if self.cfg.scale_shared_grads { 1.0 / sh.n_nets() as f64 } else { 1.0 };
        let dev = Device::Cpu;
        let rows = |x: &[f32], j: usize| Tensor::from_slice(&x[j * b * o..(j + 1) * b * o], (b, o), &dev);
        let state = Tensor::from_slice(&batch.state, (b, s), &dev)?;
        let next_state = Tensor::from_slice(&batch.next_state, (b, s), &dev)?;

        // Critic target.
        let mut next_log_pi = Vec::new(); // [T][H] of [B, A]
        let mut next_actions = vec![0u32; h_n * n * b];
        for (t, &j) in sh.team_agents.iter().enumerate() {
            let heads = self.policies_target[t].forward(&rows(&batch.next_obs, j)?, 1.0)?;
            let mut lps = Vec::new();
            for (h, logits) in heads.iter().enumerate() {
                let lp = log_softmax(logits, D::Minus1)?;
                let p: Vec<Vec<f32>> = lp.exp()?.to_vec2()?;
                for bb in 0..b {
                    next_actions[(h * n + j) * b + bb] =
                        sample_categorical(&p[bb], draws.next_team[(h * t_n + t) * b + bb]);
                }
                lps.push(lp);
            }
            next_log_pi.push(lps);
        }
        if let Some((ot, head)) = other {
            for (t, &j) in ot.shape.team_agents.iter().enumerate() {
                let logits =
                    &ot.policies_target[t].forward(&rows(&batch.next_obs, j)?, 1.0)?[head.min(ot.shape.n_heads - 1)];
                let p: Vec<Vec<f32>> = softmax(logits, D::Minus1)?.to_vec2()?;
                for bb in 0..b {
                    let a = sample_categorical(&p[bb], draws.next_other[t * b + bb]);
                    for h in 0..h_n {
                        next_actions[(h * n + j) * b + bb] = a;
                    }
                }
            }
        }
        let (rewards, discounts) = rewards_and_discounts(&self.cfg, &sh, batch);
        let next_enc = self.qf_target.encode(&next_state, 1.0)?;
        let enc = self.qf.encode(&state, enc_scale)?;
        let mut qf_loss = Tensor::zeros((), candle_core::DType::F32, &dev)?;
        let mut qf_int_loss = qf_loss.clone();
        for k in 0..sh.n_kinds() {
            for h in 0..h_n {
                for (t, &i) in sh.team_agents.iter().enumerate() {
                    let net = (k * h_n + h) * t_n + t;
                    let lp = &next_log_pi[t][h];
                    let q_next = self.qf_target.net(net, &next_enc, &onehot(&sh, &next_actions, h, i, b)?)?;
                    let v = (lp.exp()? * (q_next - (lp * alpha)?)?)?.sum(D::Minus1)?;
                    let r = Tensor::from_slice(&rewards[net * b..(net + 1) * b], b, &dev)?;
                    let g = Tensor::from_slice(&discounts[net * b..(net + 1) * b], b, &dev)?;
                    let next_q_value = (r + (g * v)?)?.detach();
                    let own = Tensor::from_slice(&batch.actions[i * b..(i + 1) * b], (b, 1), &dev)?;
                    let q =
                        self.qf.net(net, &enc, &onehot(&sh, &batch.actions, 0, i, b)?)?.gather(&own, 1)?.squeeze(1)?;
                    let diff = (q - next_q_value)?;
                    if k == 0 {
                        qf_loss = (qf_loss + diff.sqr()?.mean_all()?)?;
                    } else {
                        qf_int_loss = (qf_int_loss + huber(&diff)?.mean_all()?)?;
                    }
                }
            }
        }
        let losses_q = (f64::from(qf_loss.to_scalar::<f32>()?), f64::from(qf_int_loss.to_scalar::<f32>()?));
        if !(losses_q.0.is_finite() && losses_q.1.is_finite()) {
            return Err(Error::NonFinite { what: "losses/qf_loss".into(), update: 0, step: 0 });
        }
        let q_vars = self.qf.vars();
        let grads = (qf_loss + qf_int_loss)?.backward()?;
        let mut q_grads = grads_of(&grads, &q_vars)?;
        let qf_grad_norm = clip_grad_norm(&mut q_grads, self.cfg.critic_clip)?;
        self.q_optimizer.step(&q_vars, &q_grads)?;

        // Policy loss.
        let mut heads_logits = Vec::new();
        let mut cur_actions: Vec<u32> = (0..h_n).flat_map(|_| batch.actions.iter().copied()).collect();
        for (t, &j) in sh.team_agents.iter().enumerate() {
            let heads = self.policies[t].forward(&rows(&batch.obs, j)?, trunk_scale)?;
            for (h, logits) in heads.iter().enumerate() {
                let p: Vec<Vec<f32>> = softmax(logits, D::Minus1)?.to_vec2()?;
                for bb in 0..b {
                    cur_actions[(h * n + j) * b + bb] =
                        sample_categorical(&p[bb], draws.current[(h * t_n + t) * b + bb]);
                }
            }
            heads_logits.push(heads);
        }
        let enc = self.qf.encode(&state, 1.0)?.detach(); // the critic just stepped
        let mut policy_loss = Tensor::zeros((), candle_core::DType::F32, &dev)?;
        let mut entropy = 0.0;
        for (t, &i) in sh.team_agents.iter().enumerate() {
            for h in 0..h_n {
                let others = onehot(&sh, &cur_actions, h, i, b)?;
                let mut q = self.qf.net(h * t_n + t, &enc, &others)?.detach();
                if sh.intrinsic {
                    let qi = self.qf.net((h_n + h) * t_n + t, &enc, &others)?.detach();
                    q = (q + (qi * beta)?)?;
                }
                let logits = &heads_logits[t][h];
                let lp = log_softmax(logits, D::Minus1)?;
                let p = lp.exp()?;
                let term = (&p * ((&lp * alpha)? - q)?)?.sum(D::Minus1)?.mean_all()?;
                let reg = (logits.sqr()?.mean_all()? * self.cfg.logit_reg)?;
                policy_loss = (policy_loss + term + reg)?;
                entropy -= f64::from((&p * &lp)?.sum(D::Minus1)?.mean_all()?.to_scalar::<f32>()?);
            }
        }
        let policy_loss_v = f64::from(policy_loss.to_scalar::<f32>()?);
        let grads = policy_loss.backward()?;
        let mut policy_grad_norm = 0.0f64;
        for (t, pol) in self.policies.iter().enumerate() {
            let vars = pol.vars();
            let mut g = grads_of(&grads, &vars)?;
            policy_grad_norm = policy_grad_norm.max(clip_grad_norm(&mut g, self.cfg.policy_clip)?);
            self.policy_optimizers[t].step(&vars, &g)?;
        }

        track(&self.qf_target.vars(), &self.qf.vars(), self.cfg.tau)?;
        for (dst, src) in self.policies_target.iter().zip(&self.policies) {
            track(&dst.vars(), &src.vars(), self.cfg.tau)?;
        }
        Ok(Losses {
            qf_loss: losses_q.0,
            qf_int_loss: losses_q.1,
            policy_loss: policy_loss_v,
            entropy: entropy / (t_n * h_n) as f64,
            alpha,
            qf_grad_norm,
            policy_grad_norm,
        })
    }
}

/// One-hot `[B, A(N-1)]` of every agent but `i`, in index order, from `actions [heads, N, B]` at head `hh`.
fn onehot(sh: &TeamShape, actions: &[u32], hh: usize, i: usize, b: usize) -> Result<Tensor> {
    let (n, a_n, d) = (sh.n_agents, sh.n_actions, sh.others_dim());
    let heads = actions.len() / (n * b);
    let hh = if heads == 1 { 0 } else { hh };
    let mut out = vec![0.0f32; b * d];
    for (p, j) in (0..n).filter(|&j| j != i).enumerate() {
        for bb in 0..b {
            out[bb * d + p * a_n + actions[(hh * n + j) * b + bb] as usize] = 1.0;
        }
    }
    Ok(Tensor::from_vec(out, (b, d), &Device::Cpu)?)
}
