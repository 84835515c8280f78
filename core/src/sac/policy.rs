//! One team's policies: every agent and every head evaluated in three batched matmuls (SPEC 4.1).

use candle_core::{D, Tensor, Var};

use super::config::{SacConfig, TeamShape};
use super::init::{StackedLinear, scale_grad};
use super::relu::relu;
use crate::Result;
use crate::rng::Rng;

/// Per agent: trunk `Linear(obs, 4*pol_hidden) -> ReLU`, per head
/// `Linear(4*pol_hidden, pol_hidden) -> ReLU -> Linear(pol_hidden, A)` giving logits (SPEC 4.1).
///
/// All heads' hidden layers of one agent are one `[trunk, H * pol_hidden]` matrix; the output
/// layers are stacked `[T * H, pol_hidden, A]`.
#[derive(Debug)]
pub struct Policy {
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

impl Policy {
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

    /// Logits `[T, H, B, A]` from observations `[T, B, obs]`.
    pub fn forward(&self, obs: &Tensor) -> Result<Tensor> {
        let (t, h, p) = (self.n_team, self.n_heads, self.pol_hidden);
        let b = obs.dim(1)?;
        // SPEC 4.1: the reference scales the trunk's gradient by 1 / n_heads.
        let x = scale_grad(&relu(&self.trunk.forward(obs)?)?, self.trunk_grad_scale)?;
        let x = relu(&self.hidden.forward(&x)?)?; // [T, B, H * P]
        let x = x.reshape((t, b, h, p))?.transpose(1, 2)?.contiguous()?.reshape((t * h, b, p))?;
        let logits = self.out.forward(&x)?; // [T * H, B, A]
        Ok(logits.reshape((t, h, b, logits.dim(D::Minus1)?))?)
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
