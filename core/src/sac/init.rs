//! Deterministic initialisation from our seeded generator, and the stacked linear layer.
//!
//! candle's own random initialisers draw from an unseeded generator, so every weight here is drawn
//! from [`crate::rng::Rng`] instead, with PyTorch's default `Linear` rule (SPEC 4.2):
//! `W, b ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in))`.

use candle_core::{Device, Tensor, Var};
use rand::Rng as _;

use crate::Result;
use crate::rng::Rng;

/// A variable of `shape` filled with `U(-1/sqrt(fan_in), 1/sqrt(fan_in))`, drawn in memory order.
pub fn torch_uniform(shape: &[usize], fan_in: usize, rng: &mut Rng) -> Result<Var> {
    let bound = 1.0 / (fan_in as f32).sqrt();
    let n: usize = shape.iter().product();
    let data: Vec<f32> = (0..n).map(|_| rng.random_range(-bound..bound)).collect();
    Ok(Var::from_tensor(&Tensor::from_vec(data, shape, &Device::Cpu)?)?)
}

/// A fresh variable holding a copy of `v`'s value (for hard-copied targets and snapshots).
pub fn copy_var(v: &Var) -> Result<Var> {
    Ok(Var::from_tensor(&v.as_tensor().copy()?.detach())?)
}

/// Passes `x` forward unchanged but scales the gradient flowing back through it by `s`.
///
/// `x.detach() + (x - x.detach()) * s` is exactly `x` in the forward pass, since `x - x` is 0.
pub fn scale_grad(x: &Tensor, s: f64) -> Result<Tensor> {
    if s == 1.0 {
        return Ok(x.clone());
    }
    let d = x.detach();
    Ok((&d + ((x - &d)? * s)?)?)
}

/// The weights of `G` independent linear layers, `x [G, B, in] -> [G, B, out]`, which the kernels
/// apply together.
///
/// Weights are stored `[G, in, out]` (transposed from PyTorch's `[out, in]`) so `x @ W` needs no copy.
#[derive(Debug)]
pub struct StackedLinear {
    /// `[G, in, out]`.
    pub weight: Var,
    /// `[G, 1, out]`.
    pub bias: Var,
}

impl StackedLinear {
    /// `G` layers of PyTorch's default initialisation.
    pub fn new(groups: usize, fan_in: usize, fan_out: usize, rng: &mut Rng) -> Result<Self> {
        let weight = torch_uniform(&[groups, fan_in, fan_out], fan_in, rng)?;
        let bias = torch_uniform(&[groups, 1, fan_out], fan_in, rng)?;
        Ok(Self { weight, bias })
    }

    /// A deep copy with its own storage.
    pub fn deep_clone(&self) -> Result<Self> {
        Ok(Self { weight: copy_var(&self.weight)?, bias: copy_var(&self.bias)? })
    }
}
