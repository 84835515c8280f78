//! One team's central critic: a shared state encoder and every (kind, head, agent) Q-network
//! fused into a few large matmuls (SPEC 4.2).

use candle_core::{Tensor, Var};

use super::config::{SacConfig, TeamShape};
use super::init::{StackedLinear, copy_var, torch_uniform};
use super::kernels::{ActiveRows, critic_nets, encoder};
use super::layout::JointActions;
use crate::Result;
use crate::rng::Rng;

/// Encoder `Linear(state, C) -> ReLU`; per net `n = (kind * H + head) * T + agent` a
/// `Linear(A * (N - 1) + C, C) -> ReLU -> Linear(C, A)` on `[one-hot others, encoding]` (SPEC 4.2).
///
/// The first layer of every net is split by input, the encoding part `fc1_state [C, n_nets * C]`
/// and the one-hot part with the bias; the second layer is stacked `[n_nets, C, A]`. Both layers
/// of all nets are one custom op ([`critic_nets`]).
#[derive(Debug)]
pub struct Critic {
    /// `[S, C]`.
    pub encoder_w: Var,
    /// `[1, C]`.
    pub encoder_b: Var,
    /// `[C, n_nets * C]`: the encoding columns of every net's first layer.
    pub fc1_state: Var,
    /// `[n_nets, A(N-1), C]`: the one-hot columns of every net's first layer.
    pub fc1_others: Var,
    /// `[n_nets, 1, C]`.
    pub fc1_b: Var,
    /// `[n_nets, C, A]`.
    pub fc2: StackedLinear,
    encoder_grad_scale: f64,
    shape: TeamShape,
}

impl Critic {
    /// Fresh weights drawn from `rng` in the order of [`Critic::named_vars`].
    pub fn new(cfg: &SacConfig, shape: &TeamShape, rng: &mut Rng) -> Result<Self> {
        let (c, n, d) = (cfg.critic_hidden, shape.n_nets(), shape.others_dim());
        Ok(Self {
            encoder_w: torch_uniform(&[shape.state_dim, c], shape.state_dim, rng)?,
            encoder_b: torch_uniform(&[1, c], shape.state_dim, rng)?,
            fc1_state: torch_uniform(&[c, n * c], d + c, rng)?,
            fc1_others: torch_uniform(&[n, d, c], d + c, rng)?,
            fc1_b: torch_uniform(&[n, 1, c], d + c, rng)?,
            fc2: StackedLinear::new(n, c, shape.n_actions, rng)?,
            // SPEC 4.2: the reference divides the encoder's gradient by the number of nets using it.
            encoder_grad_scale: if cfg.scale_shared_grads { 1.0 / n as f64 } else { 1.0 },
            shape: shape.clone(),
        })
    }

    /// Q-values `[n_nets, B, A]` from the state `[B, S]` and every agent's action: net `(kind,
    /// head, agent)` reads the other agents' actions of its head.
    ///
    /// The encoder is one custom op ([`encoder`]) whose gradient reaches only its weights.
    pub fn forward(&self, state: &Tensor, actions: JointActions<'_>) -> Result<Tensor> {
        let b = state.dim(0)?;
        let (w, bias) = (self.encoder_w.as_tensor(), self.encoder_b.as_tensor());
        let enc = encoder(state, w, bias, self.encoder_grad_scale)?;
        let w1 = Tensor::cat(&[self.fc1_others.as_tensor(), self.fc1_b.as_tensor()], 1)?;
        let w2 = Tensor::cat(&[self.fc2.weight.as_tensor(), self.fc2.bias.as_tensor()], 1)?;
        critic_nets(&enc, self.fc1_state.as_tensor(), &w1, &w2, others_rows(&self.shape, actions, b))
    }

    /// The variables in the order of [`Self::named_vars`].
    pub fn vars(&self) -> Vec<&Var> {
        self.named_vars().into_iter().map(|(_, v)| v).collect()
    }

    /// The variables with their stable names, in a fixed order.
    pub fn named_vars(&self) -> Vec<(&'static str, &Var)> {
        vec![
            ("encoder.weight", &self.encoder_w),
            ("encoder.bias", &self.encoder_b),
            ("fc1_state.weight", &self.fc1_state),
            ("fc1_others.weight", &self.fc1_others),
            ("fc1.bias", &self.fc1_b),
            ("fc2.weight", &self.fc2.weight),
            ("fc2.bias", &self.fc2.bias),
        ]
    }

    /// A copy with its own storage (the hard-copied target critic).
    pub fn deep_clone(&self) -> Result<Self> {
        Ok(Self {
            encoder_w: copy_var(&self.encoder_w)?,
            encoder_b: copy_var(&self.encoder_b)?,
            fc1_state: copy_var(&self.fc1_state)?,
            fc1_others: copy_var(&self.fc1_others)?,
            fc1_b: copy_var(&self.fc1_b)?,
            fc2: self.fc2.deep_clone()?,
            encoder_grad_scale: self.encoder_grad_scale,
            shape: self.shape.clone(),
        })
    }
}

/// The critic kernel's input for `actions`: per net `(kind, head, agent)` and sample, the rows of
/// the one-hot-and-bias weight that the N - 1 other agents' actions switch on (the `p`-th other
/// agent in index order with action `a`: row `p A + a`), then the bias row `A (N - 1)`.
fn others_rows(sh: &TeamShape, actions: JointActions<'_>, b: usize) -> ActiveRows {
    let (n, a_n, h_n, t_n) = (sh.n_agents, sh.n_actions, sh.n_heads, sh.n_team());
    let per = n; // N - 1 others and the bias
    let mut rows = vec![sh.others_dim() as u32; sh.n_nets() * b * per];
    for k in 0..sh.n_kinds() {
        for h in 0..h_n {
            let set = if actions.heads == 1 { 0 } else { h };
            for (t, &i) in sh.team_agents.iter().enumerate() {
                let net = (k * h_n + h) * t_n + t;
                for (p, j) in (0..n).filter(|&j| j != i).enumerate() {
                    for (s, &a) in actions.actions[(set * n + j) * b..][..b].iter().enumerate() {
                        rows[(net * b + s) * per + p] = (p * a_n) as u32 + a;
                    }
                }
            }
        }
    }
    ActiveRows { n_nets: sh.n_nets(), batch: b, per, rows }
}
