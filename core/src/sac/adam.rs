//! Adam exactly as PyTorch's `torch.optim.Adam` steps it, with *coupled* L2 weight decay, plus
//! gradient-norm clipping and the soft target update.
//!
//! candle-nn only has `AdamW`, whose decay is decoupled (`p -= lr * wd * p`); the reference's
//! critic uses torch `Adam(weight_decay = 1e-3)`, which adds `wd * p` to the gradient before the
//! moments (SPEC 4.2). The two differ, so the optimizer is written out here.
//!
//! Both the step and the soft target update flush subnormal values to zero
//! ([`flush_subnormal`]). Weights on inputs that are always zero (the reference observation's pit
//! slots, the one-hot rows and columns of border walls) get only the decay's gradient and shrink
//! geometrically into the subnormal range; so do the moments of weights with no gradient. Such a
//! weight contributes below 1e-38 to any output, but x86 handles subnormal operands in microcode: the
//! paper preset's updates ran 2.8x slower once about 15% of the critic encoder's weights were
//! subnormal. Flushing here, an explicit op, gives the same numbers natively and in wasm, where
//! the processor's flush-to-zero mode would not (and setting it is undefined behaviour in Rust).
//!
//! The step and the soft update are each one pass over every variable's values, written out
//! element by element. They round exactly as the candle ops they replace (`t * x` is
//! `t * (x as f32) + 0.0`, `t / x` multiplies by `(1 / x) as f32`, `t + x` is `t * 1.0 + x`), so
//! every result is bit for bit what the op-by-op version gave; the tests keep that version to
//! compare against. Op by op, a step made about a dozen tensors per variable and the flush three
//! more passes.

use candle_core::{Device, Shape, Tensor, Var};

use std::ops::Range;
use std::sync::Mutex;

use super::kernels::{cpu_f32, for_each_task, lock};
use crate::Result;

/// Elements per task of the fused passes: large enough that a task outweighs its scheduling.
const CHUNK: usize = 1 << 14;

/// Adam state for a fixed list of variables.
#[derive(Debug, Clone)]
pub struct Adam {
    /// Learning rate.
    pub lr: f64,
    /// Coupled L2 weight decay (`grad += weight_decay * param`).
    pub weight_decay: f64,
    eps: f64,
    beta1: f64,
    beta2: f64,
    pub(super) t: i32,
    pub(super) m: Vec<Tensor>,
    pub(super) v: Vec<Tensor>,
}

impl Adam {
    /// Zeroed moments for `vars`; betas are torch's (0.9, 0.999).
    pub fn new(vars: &[&Var], lr: f64, eps: f64, weight_decay: f64) -> Result<Self> {
        let zeros = vars.iter().map(|v| v.as_tensor().zeros_like()).collect::<candle_core::Result<Vec<_>>>()?;
        Ok(Self { lr, weight_decay, eps, beta1: 0.9, beta2: 0.999, t: 0, m: zeros.clone(), v: zeros })
    }

    /// One step of every variable with its gradient (same order as at construction).
    pub fn step(&mut self, vars: &[&Var], grads: &[Tensor]) -> Result<()> {
        self.t += 1;
        let bc1 = 1.0 - self.beta1.powi(self.t);
        let bc2 = 1.0 - self.beta2.powi(self.t);
        // Each constant cast as candle's scalar ops cast it (see the module's note).
        let with_decay = self.weight_decay != 0.0;
        let k = Constants {
            b1: self.beta1 as f32,
            one_b1: (1.0 - self.beta1) as f32,
            b2: self.beta2 as f32,
            one_b2: (1.0 - self.beta2) as f32,
            inv_sqrt_bc2: (1.0 / bc2.sqrt()) as f32,
            eps: self.eps as f32,
            step_size: (self.lr / bc1) as f32,
            decay: self.weight_decay as f32,
        };
        for (i, (var, g)) in vars.iter().zip(grads).enumerate() {
            // Empty weights (a lone agent has no others' actions) have nothing to step, and candle
            // sees every empty storage as the same one.
            if var.elem_count() == 0 {
                continue;
            }
            let n = var.elem_count();
            let (mut m, mut v, mut new_p) = (vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; n]);
            {
                let ((ps, pl), (gs, gl)) = (var.as_tensor().storage_and_layout(), g.storage_and_layout());
                let ((ms, ml), (vs, vl)) = (self.m[i].storage_and_layout(), self.v[i].storage_and_layout());
                let (p, g, m0, v0) = (cpu_f32(&ps, pl)?, cpu_f32(&gs, gl)?, cpu_f32(&ms, ml)?, cpu_f32(&vs, vl)?);
                // In chunks on candle's worker pool, each chunk writing only its own outputs.
                let outs = m.chunks_mut(CHUNK).zip(v.chunks_mut(CHUNK)).zip(new_p.chunks_mut(CHUNK)).collect();
                in_chunks(n, outs, |r, ((m, v), new_p)| {
                    let (p, g, m0, v0) = (&p[r.clone()], &g[r.clone()], &m0[r.clone()], &v0[r]);
                    if with_decay {
                        adam_chunk::<true>(&k, p, g, m0, v0, m, v, new_p);
                    } else {
                        adam_chunk::<false>(&k, p, g, m0, v0, m, v, new_p);
                    }
                });
            }
            let shape = var.shape().clone();
            self.m[i] = tensor(m, &shape)?;
            self.v[i] = tensor(v, &shape)?;
            var.set(&tensor(new_p, &shape)?)?;
        }
        Ok(())
    }

    /// A copy of the moments and step count (to restore after a failed update).
    pub fn snapshot(&self) -> Self {
        self.clone()
    }
}

/// One step's constants, each cast as candle's scalar ops cast it.
struct Constants {
    b1: f32,
    one_b1: f32,
    b2: f32,
    one_b2: f32,
    inv_sqrt_bc2: f32,
    eps: f32,
    step_size: f32,
    decay: f32,
}

/// Adam on one chunk, element by element over slices of one length, so that the compiler
/// vectorises it; `DECAY` adds the coupled weight decay to the gradient.
#[allow(clippy::too_many_arguments)]
fn adam_chunk<const DECAY: bool>(
    k: &Constants,
    p: &[f32],
    g: &[f32],
    m0: &[f32],
    v0: &[f32],
    m: &mut [f32],
    v: &mut [f32],
    new_p: &mut [f32],
) {
    let n = m.len();
    let (p, g, m0, v0, v, new_p) = (&p[..n], &g[..n], &m0[..n], &v0[..n], &mut v[..n], &mut new_p[..n]);
    for i in 0..n {
        // torch: g += wd * p; m = b1 m + (1 - b1) g; v = b2 v + (1 - b2) g^2;
        // p -= lr / bc1 * m / (sqrt(v) / sqrt(bc2) + eps).
        let g = if DECAY { g[i] + (p[i] * k.decay + 0.0) } else { g[i] };
        let mi = flush((m0[i] * k.b1 + 0.0) + (g * k.one_b1 + 0.0));
        let vi = (v0[i] * k.b2 + 0.0) + ((g * g) * k.one_b2 + 0.0);
        let denom = (vi.sqrt() * k.inv_sqrt_bc2 + 0.0) * 1.0 + k.eps;
        m[i] = mi;
        v[i] = vi;
        new_p[i] = flush(p[i] - ((mi / denom) * k.step_size + 0.0));
    }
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

/// The squared L2 norm of each gradient summed, as an f64 (torch's `clip_grad_norm_` total norm).
pub fn grad_norm(grads: &[Tensor]) -> Result<f64> {
    let mut total = 0.0f64;
    for g in grads {
        total += f64::from(g.sqr()?.sum_all()?.to_scalar::<f32>()?);
    }
    Ok(total.sqrt())
}

/// Scales `grads` so their global norm is at most `max_norm` (torch's `clip_grad_norm_`:
/// `coef = max_norm / (norm + 1e-6)`, clamped to 1). Returns the norm before clipping.
pub fn clip_grad_norm(grads: &mut [Tensor], max_norm: f64) -> Result<f64> {
    let norm = grad_norm(grads)?;
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        for g in grads.iter_mut() {
            *g = (&*g * coef)?;
        }
    }
    Ok(norm)
}

/// Soft target update `dest = (1 - tau) * dest + tau * src` for matching variable lists.
pub fn track(dest: &[&Var], src: &[&Var], tau: f64) -> Result<()> {
    let (keep, take) = ((1.0 - tau) as f32, tau as f32);
    for (d, s) in dest.iter().zip(src) {
        if d.elem_count() == 0 {
            continue;
        }
        let n = d.elem_count();
        let mut new = vec![0.0f32; n];
        {
            let ((ds, dl), (ss, sl)) = (d.as_tensor().storage_and_layout(), s.as_tensor().storage_and_layout());
            let (dv, sv) = (cpu_f32(&ds, dl)?, cpu_f32(&ss, sl)?);
            in_chunks(n, new.chunks_mut(CHUNK).collect(), |r, out| {
                for (new, (&d, &s)) in out.iter_mut().zip(dv[r.clone()].iter().zip(&sv[r])) {
                    *new = flush((d * keep + 0.0) + (s * take + 0.0));
                }
            });
        }
        d.set(&tensor(new, d.shape())?)?;
    }
    Ok(())
}

/// Per-group clipping for stacked variables whose leading dimension is a multiple of `groups`
/// (one group per agent): each agent's gradients are clipped to `max_norm` on their own, as if
/// each agent had its own optimizer (SPEC 4.4, "each agent's policy is stepped separately").
pub fn clip_grad_norm_grouped(grads: &mut [Tensor], groups: usize, max_norm: f64) -> Result<Vec<f64>> {
    let mut sq = vec![0.0f64; groups];
    for g in grads.iter() {
        let per: Vec<f32> = g.reshape((groups, ()))?.sqr()?.sum(1)?.to_vec1()?;
        for (s, p) in sq.iter_mut().zip(per) {
            *s += f64::from(p);
        }
    }
    let norms: Vec<f64> = sq.iter().map(|s| s.sqrt()).collect();
    let coefs: Vec<f32> = norms.iter().map(|n| (max_norm / (n + 1e-6)).min(1.0) as f32).collect();
    if coefs.iter().any(|&c| c < 1.0) {
        let coef = Tensor::from_vec(coefs, (groups, 1), &candle_core::Device::Cpu)?;
        for g in grads.iter_mut() {
            let shape = g.shape().clone();
            *g = g.reshape((groups, ()))?.broadcast_mul(&coef)?.reshape(shape)?;
        }
    }
    Ok(norms)
}

/// Runs `f(range, out)` for each [`CHUNK`]-long range of `0..n` on candle's worker pool, `out`
/// being that chunk's own outputs (`outs`, one per chunk), so no two tasks write one value.
fn in_chunks<T: Send>(n: usize, outs: Vec<T>, f: impl Fn(Range<usize>, &mut T) + Sync) {
    let outs: Vec<Mutex<T>> = outs.into_iter().map(Mutex::new).collect();
    for_each_task(outs.len(), |c| f(c * CHUNK..(c * CHUNK + CHUNK).min(n), &mut lock(&outs[c])));
}

fn tensor(values: Vec<f32>, shape: &Shape) -> Result<Tensor> {
    Ok(Tensor::from_vec(values, shape, &Device::Cpu)?)
}

/// `x`, or zero when it is subnormal or zero (as [`flush_subnormal`] on one value).
fn flush(x: f32) -> f32 {
    if x.abs() < f32::MIN_POSITIVE { 0.0 } else { x }
}

/// `t` with its subnormal values (nonzero, below `f32::MIN_POSITIVE` in magnitude) replaced by
/// zero; NaN and infinities are kept, so the non-finite checks still see them.
pub fn flush_subnormal(t: &Tensor) -> Result<Tensor> {
    let subnormal = t.abs()?.lt(f64::from(f32::MIN_POSITIVE))?;
    Ok(subnormal.where_cond(&t.zeros_like()?, t)?)
}
