//! One team's policies: every agent and every head evaluated in one custom op (SPEC 4.1).

use candle_core::{D, Tensor, Var};

use super::config::{SacConfig, TeamShape};
use super::init::StackedLinear;
use super::kernels::{PolicyDims, policy_nets};
use crate::Result;
use crate::rng::Rng;

/// Per agent: trunk `Linear(obs, 4*pol_hidden) -> ReLU`, per head
/// `Linear(4*pol_hidden, pol_hidden) -> ReLU -> Linear(pol_hidden, A)` giving logits (SPEC 4.1).
///
/// All heads' hidden layers of one agent are one `[trunk, H * pol_hidden]` matrix; the output
/// layers are stacked `[T * H, pol_hidden, A]`.
#[derive(Debug)]
pub struct PolicyNet {
    /// `[T, obs, trunk]`.
    pub trunk: StackedLinear,
    /// `[T, trunk, H * pol_hidden]`.
    pub hidden: StackedLinear,
    /// `[T * H, pol_hidden, A]`.
    pub out: StackedLinear,
    n_team: usize,
    n_heads: usize,
    pol_hidden: usize,
    trunk_grad_scale: f64,
}

impl PolicyNet {
    /// Fresh weights drawn from `rng` (trunk, hidden, out; weight before bias).
    pub fn new(cfg: &SacConfig, shape: &TeamShape, rng: &mut Rng) -> Result<Self> {
        let (t, h, p) = (shape.n_team(), shape.n_heads, cfg.pol_hidden);
        let w = 4 * p;
        Ok(Self {
            trunk: StackedLinear::new(t, shape.obs_dim, w, rng)?,
            hidden: StackedLinear::new(t, w, h * p, rng)?,
            out: StackedLinear::new(t * h, p, shape.n_actions, rng)?,
            n_team: t,
            n_heads: h,
            pol_hidden: p,
            trunk_grad_scale: if cfg.scale_shared_grads { 1.0 / h as f64 } else { 1.0 },
        })
    }

    /// Logits `[T, H, B, A]` from observations `[T, B, obs]`, all agents and heads in one
    /// custom op ([`policy_nets`]); each layer's bias rides as its weight's last row.
    pub fn forward(&self, obs: &Tensor) -> Result<Tensor> {
        let with_bias = |l: &StackedLinear| Tensor::cat(&[l.weight.as_tensor(), l.bias.as_tensor()], 1);
        let (_, o, w) = self.trunk.weight.as_tensor().dims3()?;
        let dims = PolicyDims {
            t: self.n_team,
            h: self.n_heads,
            o,
            w,
            p: self.pol_hidden,
            a: self.out.weight.as_tensor().dim(D::Minus1)?,
            trunk_grad_scale: self.trunk_grad_scale as f32,
        };
        policy_nets(obs, &with_bias(&self.trunk)?, &with_bias(&self.hidden)?, &with_bias(&self.out)?, dims)
    }

    /// The variables in the order of [`Self::named_vars`].
    pub fn vars(&self) -> Vec<&Var> {
        self.named_vars().into_iter().map(|(_, v)| v).collect()
    }

    /// The variables with their stable names, in a fixed order.
    pub fn named_vars(&self) -> Vec<(&'static str, &Var)> {
        vec![
            ("trunk.weight", &self.trunk.weight),
            ("trunk.bias", &self.trunk.bias),
            ("hidden.weight", &self.hidden.weight),
            ("hidden.bias", &self.hidden.bias),
            ("out.weight", &self.out.weight),
            ("out.bias", &self.out.bias),
        ]
    }

    /// A copy with its own storage (the hard-copied target policy).
    pub fn deep_clone(&self) -> Result<Self> {
        Ok(Self {
            trunk: self.trunk.deep_clone()?,
            hidden: self.hidden.deep_clone()?,
            out: self.out.deep_clone()?,
            ..*self
        })
    }
}
