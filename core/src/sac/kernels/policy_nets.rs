//! Every agent's policy (trunk, then one hidden layer and one output layer per head) as one candle
//! custom op with a hand-written backward, one task per agent on candle's CPU worker pool.
//!
//! From candle's own ops the policy was a dozen graph nodes per call (matmuls, broadcast bias
//! adds, ReLUs, the trunk's gradient scaling, a transposed copy of the heads' activations), each
//! with its zero-filled gradient buffer and add in the backward. Here the layers are gemm calls
//! per agent, the activations are kept from the forward pass, and each task writes only its own
//! agent's outputs, so the result does not depend on the thread count.

use std::sync::Mutex;

use candle_core::{CpuStorage, CustomOp3, Layout, Shape, Tensor};

use super::gemm::{View, matmul, matmul_new};
use super::tasks::{cpu_f32, for_each_task, into_inner, lock, read_f32};
use crate::Result;

/// The policy's sizes: `T` agents, `H` heads, observation `O`, trunk width `W`, head width `P`,
/// `A` actions; and the factor on the gradient flowing back into the trunk (SPEC 4.1: `1 / H`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyDims {
    /// Agents.
    pub t: usize,
    /// Heads per agent.
    pub h: usize,
    /// Observation size.
    pub o: usize,
    /// Trunk width.
    pub w: usize,
    /// Hidden width of each head.
    pub p: usize,
    /// Actions.
    pub a: usize,
    /// Gradient scale at the trunk's output.
    pub trunk_grad_scale: f32,
}

/// Logits `[T, H, B, A]` from observations `obs [T, B, O]` (no gradient) and three weights, each
/// with its bias as the last row: `trunk [T, O + 1, W]`, `hidden [T, W + 1, H P]` and
/// `out [T H, P + 1, A]`. Per agent `x = relu(obs W_t + b)`, `y = relu(x W_h + b)` and, per head
/// `k`, `logits_k = y[:, k P..(k + 1) P] W_o + b`. ReLU gradients are PyTorch's.
pub fn policy_nets(obs: &Tensor, trunk: &Tensor, hidden: &Tensor, out: &Tensor, dims: PolicyDims) -> Result<Tensor> {
    let b = obs.dim(1)?;
    if obs.dims() != [dims.t, b, dims.o] {
        return Err(crate::Error::Config {
            field: "observations",
            reason: format!("shape {:?} is not [{}, B, {}]", obs.dims(), dims.t, dims.o),
        });
    }
    let obs = obs.flatten_all()?.to_vec1::<f32>()?;
    let op = PolicyNets { dims, b, obs, acts: Mutex::new(Vec::new()) };
    Ok(trunk.apply_op3(hidden, out, op)?)
}

struct PolicyNets {
    dims: PolicyDims,
    b: usize,
    obs: Vec<f32>,
    /// Per agent, the trunk `[B, W]` and hidden `[B, H P]` activations of the forward pass.
    acts: Mutex<Vec<(Vec<f32>, Vec<f32>)>>,
}

impl PolicyNets {
    fn check(&self, trunk: &Shape, hidden: &Shape, out: &Shape) -> candle_core::Result<()> {
        let d = self.dims;
        let want: [(&Shape, [usize; 3], &str); 3] = [
            (trunk, [d.t, d.o + 1, d.w], "trunk"),
            (hidden, [d.t, d.w + 1, d.h * d.p], "hidden"),
            (out, [d.t * d.h, d.p + 1, d.a], "out"),
        ];
        for (shape, dims, what) in want {
            if shape.dims() != dims {
                return Err(candle_core::Error::Msg(format!("policy nets: {what} weight {shape:?} is not {dims:?}")));
            }
        }
        Ok(())
    }
}

/// Adds the bias row `bias` to every row of `m` (`cols` wide) and, with `relu`, clamps at 0.
fn add_bias(m: &mut [f32], cols: usize, bias: &[f32], relu: bool) {
    for row in m.chunks_exact_mut(cols) {
        row.iter_mut().zip(bias).for_each(|(x, b)| {
            *x += b;
            if relu {
                *x = x.max(0.0);
            }
        });
    }
}

/// Adds the column sums of `g` (`cols` wide) to `dst`.
fn add_column_sums(dst: &mut [f32], g: &[f32], cols: usize) {
    for row in g.chunks_exact(cols) {
        dst.iter_mut().zip(row).for_each(|(d, g)| *d += g);
    }
}

impl CustomOp3 for PolicyNets {
    fn name(&self) -> &'static str {
        "adversar-policy-nets"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        self.check(l1.shape(), l2.shape(), l3.shape())?;
        let (wt, wh, wo) =
            (read_f32(s1, l1, self.name())?, read_f32(s2, l2, self.name())?, read_f32(s3, l3, self.name())?);
        let (d, b) = (self.dims, self.b);
        let hp = d.h * d.p;
        let mut logits = vec![0.0f32; d.t * d.h * b * d.a];
        let blocks: Vec<Mutex<_>> =
            logits.chunks_mut(d.h * b * d.a).map(|logits| Mutex::new((logits, (Vec::new(), Vec::new())))).collect();
        for_each_task(d.t, |t| {
            let mut block = lock(&blocks[t]);
            let (logits, (x, y)) = &mut *block;
            let wt_at = t * (d.o + 1) * d.w;
            *x = matmul_new(&self.obs, View::dense(t * b * d.o, b, d.o), &wt, View::dense(wt_at, d.o, d.w));
            add_bias(x, d.w, &wt[wt_at + d.o * d.w..][..d.w], true);
            let wh_at = t * (d.w + 1) * hp;
            *y = matmul_new(x, View::dense(0, b, d.w), &wh, View::dense(wh_at, d.w, hp));
            add_bias(y, hp, &wh[wh_at + d.w * hp..][..hp], true);
            for k in 0..d.h {
                let wo_at = (t * d.h + k) * (d.p + 1) * d.a;
                let y_k = View { offset: k * d.p, rows: b, cols: d.p, rs: hp, cs: 1 };
                let dst = View::dense(k * b * d.a, b, d.a);
                matmul(logits, dst, y, y_k, &wo, View::dense(wo_at, d.p, d.a), false);
                add_bias(&mut logits[k * b * d.a..][..b * d.a], d.a, &wo[wo_at + d.p * d.a..][..d.a], false);
            }
        });
        *lock(&self.acts) = blocks.into_iter().map(|block| into_inner(block).1).collect();
        Ok((CpuStorage::F32(logits), Shape::from((d.t, d.h, b, d.a))))
    }

    fn bwd(
        &self,
        trunk: &Tensor,
        hidden: &Tensor,
        out: &Tensor,
        _res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        self.check(trunk.shape(), hidden.shape(), out.shape())?;
        let acts = lock(&self.acts);
        if acts.len() != self.dims.t {
            return Err(candle_core::Error::Msg("policy nets: backward without a forward pass".into()));
        }
        let (d, b) = (self.dims, self.b);
        let hp = d.h * d.p;
        let (gs, gl) = grad_res.storage_and_layout();
        let (hs, hl) = hidden.storage_and_layout();
        let (os, ol) = out.storage_and_layout();
        let (g, wh, wo) = (cpu_f32(&gs, gl)?, cpu_f32(&hs, hl)?, cpu_f32(&os, ol)?);
        let mut g_wt = vec![0.0f32; d.t * (d.o + 1) * d.w];
        let mut g_wh = vec![0.0f32; d.t * (d.w + 1) * hp];
        let mut g_wo = vec![0.0f32; d.t * d.h * (d.p + 1) * d.a];
        let parts: Vec<Mutex<_>> = g_wt
            .chunks_mut((d.o + 1) * d.w)
            .zip(g_wh.chunks_mut((d.w + 1) * hp))
            .zip(g_wo.chunks_mut(d.h * (d.p + 1) * d.a))
            .map(Mutex::new)
            .collect();
        for_each_task(d.t, |t| {
            let mut part = lock(&parts[t]);
            let ((g_wt, g_wh), g_wo) = &mut *part;
            let (x, y) = &acts[t];
            // Output layers, per head: dW = y_k^T g_k, db = column sums; g_y_k = g_k W^T.
            let mut g_y = vec![0.0f32; b * hp];
            for k in 0..d.h {
                let g_k = &g[(t * d.h + k) * b * d.a..][..b * d.a];
                let (g_v, y_k) = (View::dense(0, b, d.a), View { offset: k * d.p, rows: b, cols: d.p, rs: hp, cs: 1 });
                let at = k * (d.p + 1) * d.a;
                matmul(g_wo, View::dense(at, d.p, d.a), y, y_k.t(), g_k, g_v, false);
                add_column_sums(&mut g_wo[at + d.p * d.a..][..d.a], g_k, d.a);
                let wo_k = View::dense((t * d.h + k) * (d.p + 1) * d.a, d.p, d.a);
                matmul(&mut g_y, y_k, g_k, g_v, &wo, wo_k.t(), false);
            }
            g_y.iter_mut().zip(y).for_each(|(g, &y)| *g = if y <= 0.0 { 0.0 } else { *g });
            // Hidden layer: dW = x^T g_y, db = column sums; g_x = g_y W^T, scaled, through the ReLU.
            matmul(g_wh, View::dense(0, d.w, hp), x, View::dense(0, b, d.w).t(), &g_y, View::dense(0, b, hp), false);
            add_column_sums(&mut g_wh[d.w * hp..], &g_y, hp);
            let wh_t = View::dense(t * (d.w + 1) * hp, d.w, hp).t();
            let mut g_x = matmul_new(&g_y, View::dense(0, b, hp), &wh, wh_t);
            g_x.iter_mut().zip(x).for_each(|(g, &x)| *g = if x > 0.0 { *g * d.trunk_grad_scale } else { 0.0 });
            // Trunk: dW = obs^T g_x, db = column sums.
            let obs_t = View::dense(t * b * d.o, b, d.o).t();
            matmul(g_wt, View::dense(0, d.o, d.w), &self.obs, obs_t, &g_x, View::dense(0, b, d.w), false);
            add_column_sums(&mut g_wt[d.o * d.w..], &g_x, d.w);
        });
        drop(parts);
        let dev = trunk.device();
        Ok((
            Some(Tensor::from_vec(g_wt, (d.t, d.o + 1, d.w), dev)?),
            Some(Tensor::from_vec(g_wh, (d.t, d.w + 1, hp), dev)?),
            Some(Tensor::from_vec(g_wo, (d.t * d.h, d.p + 1, d.a), dev)?),
        ))
    }
}

#[cfg(test)]
mod tests {
    use candle_core::{Device, Var};

    use super::*;

    fn var(shape: &[usize], seed: f32) -> Var {
        let n: usize = shape.iter().product();
        let v: Vec<f32> = (0..n).map(|i| ((i as f32 + seed) * 0.61).sin() * 0.8).collect();
        Var::from_tensor(&Tensor::from_vec(v, shape, &Device::Cpu).unwrap()).unwrap()
    }

    /// The same policy from candle's ops (ones column for the biases, a detach trick for the scale).
    fn reference(obs: &Tensor, wt: &Tensor, wh: &Tensor, wo: &Tensor, d: PolicyDims) -> Tensor {
        let ones = |t: &Tensor| {
            let (g, b, _) = t.dims3().unwrap();
            Tensor::cat(&[t.clone(), Tensor::ones((g, b, 1), candle_core::DType::F32, &Device::Cpu).unwrap()], 2)
                .unwrap()
        };
        let b = obs.dim(1).unwrap();
        let x = ones(obs).matmul(wt).unwrap().relu().unwrap();
        let xd = x.detach();
        let x = (&xd + ((&x - &xd).unwrap() * f64::from(d.trunk_grad_scale)).unwrap()).unwrap();
        let y = ones(&x).matmul(wh).unwrap().relu().unwrap();
        let y = y.reshape((d.t, b, d.h, d.p)).unwrap().transpose(1, 2).unwrap().contiguous().unwrap();
        let y = y.reshape((d.t * d.h, b, d.p)).unwrap();
        ones(&y).matmul(wo).unwrap().reshape((d.t, d.h, b, d.a)).unwrap()
    }

    #[test]
    fn forward_and_gradients_match_the_same_policy_built_from_candle_ops() {
        let d = PolicyDims { t: 2, h: 3, o: 5, w: 6, p: 4, a: 3, trunk_grad_scale: 1.0 / 3.0 };
        let b = 7;
        let obs = var(&[d.t, b, d.o], 0.5);
        let wt = var(&[d.t, d.o + 1, d.w], 1.0);
        let wh = var(&[d.t, d.w + 1, d.h * d.p], 2.0);
        let wo = var(&[d.t * d.h, d.p + 1, d.a], 3.0);
        let (o, t, h, u) = (obs.as_tensor(), wt.as_tensor(), wh.as_tensor(), wo.as_tensor());
        let ours = policy_nets(o, t, h, u, d).unwrap();
        let want = reference(o, t, h, u, d);
        let flat = |t: &Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let close = |x: &[f32], y: &[f32], what: &str| {
            assert_eq!(x.len(), y.len(), "{what}");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                assert!((x - y).abs() < 1e-5, "{what}[{i}]: {x} vs {y}");
            }
        };
        close(&flat(&ours), &flat(&want), "logits");
        let weights = var(&[d.t, d.h, b, d.a], 4.0);
        let loss = |l: &Tensor| (l * weights.as_tensor()).unwrap().sum_all().unwrap().backward().unwrap();
        let (g_ours, g_want) = (loss(&ours), loss(&want));
        for (v, what) in [(&wt, "trunk"), (&wh, "hidden"), (&wo, "out")] {
            let g = |s: &candle_core::backprop::GradStore| flat(s.get(v.as_tensor()).unwrap());
            close(&g(&g_ours), &g(&g_want), what);
        }
    }

    #[test]
    fn a_wrong_weight_shape_is_an_error_not_a_panic() {
        let d = PolicyDims { t: 1, h: 2, o: 3, w: 4, p: 2, a: 2, trunk_grad_scale: 0.5 };
        let obs = var(&[1, 2, 3], 0.0);
        let err = policy_nets(
            obs.as_tensor(),
            var(&[1, 3, 4], 0.0).as_tensor(),
            var(&[1, 5, 4], 0.0).as_tensor(),
            var(&[2, 3, 2], 0.0).as_tensor(),
            d,
        )
        .unwrap_err();
        assert!(err.to_string().contains("trunk weight"), "{err}");
    }
}
