//! Where each agent's numbers sit in a [`Batch`], and the arrays an update builds from them: a
//! team's rows, joint actions with teammates sampled per head, each net's own action, and the
//! rewards and discounts of the critic target.
//!
//! Agent-major layouts throughout: observations `[N, B, O]`, actions `[N, B]`, and per head
//! `[H, N, B]`.

use candle_core::{Device, Tensor};

use super::buffer::Batch;
use super::categorical::sample_categorical;
use super::config::{SacConfig, TeamShape};
use crate::{Error, Result};

/// Every agent's action for every sample, `[heads, N, B]`: one set that serves every head
/// (`heads == 1`, such as the batch's own actions) or one set per head.
#[derive(Debug, Clone, Copy)]
pub struct JointActions<'a> {
    /// 1, or the team's head count.
    pub heads: usize,
    /// `[heads, N, B]`.
    pub actions: &'a [u32],
}

/// A batch as the networks read it: the states `[B, S]` and the team's own observation rows
/// `[T, B, O]`, now and next.
pub(crate) struct BatchTensors {
    pub state: Tensor,
    pub next_state: Tensor,
    pub obs: Tensor,
    pub next_obs: Tensor,
}

impl BatchTensors {
    pub fn new(sh: &TeamShape, batch: &Batch) -> Result<Self> {
        let (b, s, o) = (batch.batch_size, sh.state_dim, sh.obs_dim);
        Ok(Self {
            state: Tensor::from_slice(&batch.state, (b, s), &Device::Cpu)?,
            next_state: Tensor::from_slice(&batch.next_state, (b, s), &Device::Cpu)?,
            obs: team_rows(&batch.obs, &sh.team_agents, b, o)?,
            next_obs: team_rows(&batch.next_obs, &sh.team_agents, b, o)?,
        })
    }
}

/// The rows `[T, B, O]` of `agents` from an agent-major `[N, B, O]` array.
pub(crate) fn team_rows(x: &[f32], agents: &[usize], b: usize, o: usize) -> Result<Tensor> {
    let mut out = Vec::with_capacity(agents.len() * b * o);
    for &j in agents {
        out.extend_from_slice(&x[j * b * o..(j + 1) * b * o]);
    }
    Ok(Tensor::from_vec(out, (agents.len(), b, o), &Device::Cpu)?)
}

/// Joint actions `[H, N, B]`, one set per head of the team: team agent `t` of head `h` samples
/// from its probabilities `probs [T, H, B, A]` with the uniform `draws [H, T, B]`; every other
/// agent keeps its action in `others [N, B]`.
pub(crate) fn sample_team(sh: &TeamShape, probs: &[f32], draws: &[f32], others: &[u32]) -> Vec<u32> {
    let (t_n, h_n, a_n) = (sh.n_team(), sh.n_heads, sh.n_actions);
    let b = others.len() / sh.n_agents;
    let mut joint = others.repeat(h_n);
    for h in 0..h_n {
        for (t, &j) in sh.team_agents.iter().enumerate() {
            for s in 0..b {
                let p = &probs[((t * h_n + h) * b + s) * a_n..][..a_n];
                joint[(h * sh.n_agents + j) * b + s] = sample_categorical(p, draws[(h * t_n + t) * b + s]);
            }
        }
    }
    joint
}

/// Sets the other team's agents in `joint [H, N, B]` to one action each, the same for every
/// head, sampled from their probabilities `probs [T', B, A]` with the uniform `draws [T', B]`.
pub(crate) fn set_other_team(joint: &mut [u32], sh: &TeamShape, other: &TeamShape, probs: &[f32], draws: &[f32]) {
    let (n, a_n) = (sh.n_agents, sh.n_actions);
    let b = joint.len() / (sh.n_heads * n);
    for (t, &j) in other.team_agents.iter().enumerate() {
        for s in 0..b {
            let a = sample_categorical(&probs[(t * b + s) * a_n..][..a_n], draws[t * b + s]);
            for h in 0..sh.n_heads {
                joint[(h * n + j) * b + s] = a;
            }
        }
    }
}

/// Each net's own agent's batch action as gather indices `[n_nets, B, 1]`.
pub(crate) fn own_actions(sh: &TeamShape, actions: &[u32], b: usize) -> Result<Tensor> {
    let mut idx = Vec::with_capacity(sh.n_nets() * b);
    for _ in 0..sh.n_kinds() * sh.n_heads {
        for &i in &sh.team_agents {
            idx.extend_from_slice(&actions[i * b..(i + 1) * b]);
        }
    }
    Ok(Tensor::from_vec(idx, (sh.n_nets(), b, 1), &Device::Cpu)?)
}

/// Rewards and discounts of the critic target, `[K, H, T, B]` each: `r` and `gamma_e (1 - d)` for
/// the extrinsic nets, `r_int[h, t]` and `gamma_i (1 - d)` for the intrinsic ones (SPEC 4.3).
pub(crate) fn rewards_and_discounts(cfg: &SacConfig, sh: &TeamShape, batch: &Batch) -> (Vec<f32>, Vec<f32>) {
    let (h_n, t_n, b) = (sh.n_heads, sh.n_team(), batch.batch_size);
    let mut r = Vec::with_capacity(sh.n_nets() * b);
    let mut g = Vec::with_capacity(sh.n_nets() * b);
    for k in 0..sh.n_kinds() {
        let gamma = if k == 0 { cfg.gamma_e } else { cfg.gamma_i } as f32;
        for h in 0..h_n {
            for t in 0..t_n {
                for s in 0..b {
                    r.push(if k == 0 { batch.reward[s] } else { batch.intr_reward[(h * t_n + t) * b + s] });
                    g.push(gamma * (1.0 - batch.done[s]));
                }
            }
        }
    }
    (r, g)
}

/// Checks that `batch` fits the team's shape and that the two teams cover every agent.
pub(crate) fn check_batch(sh: &TeamShape, batch: &Batch, other: Option<&TeamShape>) -> Result<()> {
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
    let covered = sh.n_team() + other.map_or(0, TeamShape::n_team);
    if covered != n {
        return bad(format!("the two teams control {covered} of {n} agents; pass the other team"));
    }
    Ok(())
}
