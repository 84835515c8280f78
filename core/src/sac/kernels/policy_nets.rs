//! Every agent's policy (trunk, then one hidden layer and one output layer per head) as one candle
//! custom op with a hand-written backward, its work as tasks on candle's CPU worker pool.
//!
//! From candle's own ops the policy was a dozen graph nodes per call (matmuls, broadcast bias
//! adds, ReLUs, the trunk's gradient scaling, a transposed copy of the heads' activations), each
//! with its zero-filled gradient buffer and add in the backward. Here the layers are gemm calls,
//! the activations are kept from the forward pass, and an agent is cut into blocks of samples
//! (its weight gradients into blocks of trunk units) when there are few agents, as a lone
//! adversary is. Each task writes only its own block and no product is cut along its inner
//! dimension, so the result does not depend on the thread count or on the cut.

use std::sync::Mutex;

use candle_core::{CpuStorage, CustomOp3, Layout, Shape, Tensor};

use super::gemm::{fresh_blocks, matmul, matmul_new};
use super::tasks::{block_lens, block_rows, blocks_per_item, cpu_f32, for_each_task, into_inner, lock, read_f32};
use super::view::View;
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
    let op = PolicyNets { dims, b, obs, acts: Mutex::new(None) };
    Ok(trunk.apply_op3(hidden, out, op)?)
}

struct PolicyNets {
    dims: PolicyDims,
    b: usize,
    obs: Vec<f32>,
    /// The trunk `[T, B, W]` and hidden `[T, B, H P]` activations of the forward pass.
    acts: Mutex<Option<(Vec<f32>, Vec<f32>)>>,
}

/// How a pass cuts its work: an agent is one task when there are enough agents, else blocks
/// of `rows` samples (and of `units` trunk units for the weights' gradients).
#[derive(Clone, Copy)]
struct Cut {
    t: usize,
    b: usize,
    rows: usize,
    units: usize,
}

impl Cut {
    fn per_agent(self) -> usize {
        self.b.div_ceil(self.rows)
    }

    fn tasks(self) -> usize {
        self.t * self.per_agent()
    }

    /// Task `i`'s agent, first sample and number of samples.
    fn block(self, i: usize) -> (usize, usize, usize) {
        let (t, rb) = (i / self.per_agent(), i % self.per_agent());
        (t, rb * self.rows, block_rows(self.b, self.rows, rb))
    }

    /// The element counts of a `[T, B, cols]` buffer in the tasks' blocks.
    fn lens(self, cols: usize) -> Vec<usize> {
        (0..self.t).flat_map(|_| block_lens(self.b, self.rows, cols)).collect()
    }
}

/// One task's share of the weights' gradients: one agent's block of `uw` trunk units.
#[derive(Default)]
struct WeightGrads {
    /// `[O, uw]`: the trunk weight's columns of these units.
    wt: Vec<f32>,
    /// `[uw]`: the trunk bias of these units.
    bt: Vec<f32>,
    /// `[uw, H P]`: the hidden weight's rows of these units.
    wh: Vec<f32>,
    /// `[H P]`: the hidden bias (the agent's first block only).
    bh: Vec<f32>,
    /// `[H, P + 1, A]`: every head's output layer (the agent's first block only).
    wo: Vec<f32>,
}

impl PolicyNets {
    fn cut(&self) -> Cut {
        let per = blocks_per_item(self.dims.t, self.b);
        Cut { t: self.dims.t, b: self.b, rows: self.b.div_ceil(per).max(1), units: self.dims.w.div_ceil(per).max(1) }
    }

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
        let (d, b, cut) = (self.dims, self.b, self.cut());
        let hp = d.h * d.p;
        // Trunk: x = relu(obs W_t + b), `[T, B, W]`, per (agent, block of rows).
        let x = fresh_blocks(&cut.lens(d.w), |i, block| {
            let (t, first, n) = cut.block(i);
            let wt_at = t * (d.o + 1) * d.w;
            let obs = View::dense((t * b + first) * d.o, n, d.o);
            let x = block.product(&self.obs, obs, &wt, View::dense(wt_at, d.o, d.w));
            add_bias(x, d.w, &wt[wt_at + d.o * d.w..][..d.w], true);
        });
        // Heads: y = relu(x W_h + b), `[T, B, H P]`, and from it each head's logits, which go
        // into place once every block is done.
        let parts: Vec<Mutex<Vec<f32>>> = (0..cut.tasks()).map(|_| Mutex::new(Vec::new())).collect();
        let y = fresh_blocks(&cut.lens(hp), |i, block| {
            let (t, first, n) = cut.block(i);
            let wh_at = t * (d.w + 1) * hp;
            let y = block.product(&x, View::dense((t * b + first) * d.w, n, d.w), &wh, View::dense(wh_at, d.w, hp));
            add_bias(y, hp, &wh[wh_at + d.w * hp..][..hp], true);
            let mut logits = vec![0.0f32; d.h * n * d.a];
            for k in 0..d.h {
                let wo_at = (t * d.h + k) * (d.p + 1) * d.a;
                let y_k = View { offset: k * d.p, rows: n, cols: d.p, rs: hp, cs: 1 };
                let dst = View::dense(k * n * d.a, n, d.a);
                matmul(&mut logits, dst, y, y_k, &wo, View::dense(wo_at, d.p, d.a), false);
                add_bias(&mut logits[k * n * d.a..][..n * d.a], d.a, &wo[wo_at + d.p * d.a..][..d.a], false);
            }
            *lock(&parts[i]) = logits;
        });
        let mut logits = vec![0.0f32; d.t * d.h * b * d.a];
        for (i, part) in parts.into_iter().enumerate() {
            let ((t, first, n), part) = (cut.block(i), into_inner(part));
            for k in 0..d.h {
                logits[((t * d.h + k) * b + first) * d.a..][..n * d.a].copy_from_slice(&part[k * n * d.a..][..n * d.a]);
            }
        }
        *lock(&self.acts) = Some((x, y));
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
        let Some((x, y)) = acts.as_ref() else {
            return Err(candle_core::Error::Msg("policy nets: backward without a forward pass".into()));
        };
        let (d, b, cut) = (self.dims, self.b, self.cut());
        let hp = d.h * d.p;
        let (gs, gl) = grad_res.storage_and_layout();
        let (hs, hl) = hidden.storage_and_layout();
        let (os, ol) = out.storage_and_layout();
        let (g, wh, wo) = (cpu_f32(&gs, gl)?, cpu_f32(&hs, hl)?, cpu_f32(&os, ol)?);
        // Back through the output layers and the heads' ReLU: g_y `[T, B, H P]`, each head's
        // columns g_k W^T, per (agent, block of rows).
        let g_y = fresh_blocks(&cut.lens(hp), |i, block| {
            let (t, first, n) = cut.block(i);
            let g_y = block.zeroed();
            for k in 0..d.h {
                let g_k = View::dense(((t * d.h + k) * b + first) * d.a, n, d.a);
                let y_k = View { offset: k * d.p, rows: n, cols: d.p, rs: hp, cs: 1 };
                let wo_k = View::dense((t * d.h + k) * (d.p + 1) * d.a, d.p, d.a);
                matmul(g_y, y_k, &g, g_k, &wo, wo_k.t(), false);
            }
            g_y.iter_mut().zip(&y[(t * b + first) * hp..]).for_each(|(g, &y)| *g = if y <= 0.0 { 0.0 } else { *g });
        });
        // Back through the hidden layer, scaled, and the trunk's ReLU: g_x = g_y W^T, `[T, B, W]`.
        let g_x = fresh_blocks(&cut.lens(d.w), |i, block| {
            let (t, first, n) = cut.block(i);
            let wh_t = View::dense(t * (d.w + 1) * hp, d.w, hp).t();
            let g_x = block.product(&g_y, View::dense((t * b + first) * hp, n, hp), &wh, wh_t);
            let x = &x[(t * b + first) * d.w..];
            g_x.iter_mut().zip(x).for_each(|(g, &x)| *g = if x > 0.0 { *g * d.trunk_grad_scale } else { 0.0 });
        });
        // The weights' gradients per (agent, block of trunk units), each a sum over the batch.
        let (units, nj) = (cut.units, d.w.div_ceil(cut.units));
        let parts: Vec<Mutex<WeightGrads>> = (0..d.t * nj).map(|_| Mutex::new(WeightGrads::default())).collect();
        for_each_task(d.t * nj, |i| {
            let (t, j) = (i / nj, i % nj);
            let mut part = lock(&parts[i]);
            // These units' columns of `x` and of `g_x`, both `[T, B, W]`.
            let these =
                View { offset: t * b * d.w + j * units, rows: b, cols: block_rows(d.w, units, j), rs: d.w, cs: 1 };
            // Hidden layer: dW = x^T g_y, these units' rows. Trunk: dW = obs^T g_x, these
            // units' columns, and db their column sums.
            part.wh = matmul_new(x, these.t(), &g_y, View::dense(t * b * hp, b, hp));
            part.wt = matmul_new(&self.obs, View::dense(t * b * d.o, b, d.o).t(), &g_x, these);
            part.bt = vec![0.0f32; these.cols];
            for row in g_x[these.offset..].chunks(d.w).take(b) {
                part.bt.iter_mut().zip(row).for_each(|(d, g)| *d += g);
            }
            if j > 0 {
                return;
            }
            // Once per agent: the hidden layer's bias, and every head's output layer
            // (dW = y_k^T g_k, db = column sums).
            part.bh = vec![0.0f32; hp];
            add_column_sums(&mut part.bh, &g_y[t * b * hp..][..b * hp], hp);
            part.wo = vec![0.0f32; d.h * (d.p + 1) * d.a];
            for k in 0..d.h {
                let g_k = &g[(t * d.h + k) * b * d.a..][..b * d.a];
                let y_k = View { offset: t * b * hp + k * d.p, rows: b, cols: d.p, rs: hp, cs: 1 };
                let at = k * (d.p + 1) * d.a;
                matmul(&mut part.wo, View::dense(at, d.p, d.a), y, y_k.t(), g_k, View::dense(0, b, d.a), false);
                add_column_sums(&mut part.wo[at + d.p * d.a..][..d.a], g_k, d.a);
            }
        });
        let parts: Vec<WeightGrads> = parts.into_iter().map(into_inner).collect();
        let part = |t: usize, j: usize| &parts[t * nj + j];
        let (mut g_wt, mut g_wh, mut g_wo) = (Vec::new(), Vec::new(), Vec::new());
        for t in 0..d.t {
            for row in 0..d.o {
                for j in 0..nj {
                    let uw = block_rows(d.w, units, j);
                    g_wt.extend_from_slice(&part(t, j).wt[row * uw..][..uw]);
                }
            }
            (0..nj).for_each(|j| g_wt.extend_from_slice(&part(t, j).bt));
            (0..nj).for_each(|j| g_wh.extend_from_slice(&part(t, j).wh));
            if let Some(first) = parts.get(t * nj) {
                g_wh.extend_from_slice(&first.bh);
                g_wo.extend_from_slice(&first.wo);
            }
        }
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

    use super::super::assert_close;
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
    fn a_lone_agent_cut_into_blocks_matches_the_same_agent_among_others() {
        // Three agents run together are cut into 3 blocks each; one agent alone into 7. Neither
        // the batch nor the trunk width is a multiple of a block.
        let d = PolicyDims { t: 3, h: 2, o: 5, w: 20, p: 6, a: 3, trunk_grad_scale: 0.5 };
        let b = 1000;
        assert_eq!(
            (blocks_per_item(d.t, b), blocks_per_item(1, b)),
            (3, 7),
            "the batch is cut, among others and alone"
        );
        assert!(
            !b.is_multiple_of(b.div_ceil(3))
                && !d.w.is_multiple_of(d.w.div_ceil(3))
                && !d.w.is_multiple_of(d.w.div_ceil(7))
        );
        let obs = var(&[d.t, b, d.o], 0.5);
        let wt = var(&[d.t, d.o + 1, d.w], 1.0);
        let wh = var(&[d.t, d.w + 1, d.h * d.p], 2.0);
        let wo = var(&[d.t * d.h, d.p + 1, d.a], 3.0);
        let weights = var(&[d.t, d.h, b, d.a], 4.0);
        // Equal up to rounding: at small sizes gemm may take a dot-product kernel for a block.
        let logits = policy_nets(obs.as_tensor(), wt.as_tensor(), wh.as_tensor(), wo.as_tensor(), d).unwrap();
        let grads = (&logits * weights.as_tensor()).unwrap().sum_all().unwrap().backward().unwrap();
        let g = |v: &Var| grads.get(v.as_tensor()).unwrap().clone();
        let one = PolicyDims { t: 1, ..d };
        for t in 0..d.t {
            let agent = |v: &Var, at: usize, len: usize| {
                Var::from_tensor(&v.as_tensor().narrow(0, at, len).unwrap().contiguous().unwrap()).unwrap()
            };
            let (wt_t, wh_t, wo_t) = (agent(&wt, t, 1), agent(&wh, t, 1), agent(&wo, t * d.h, d.h));
            let obs_t = obs.as_tensor().narrow(0, t, 1).unwrap();
            let logits_t = policy_nets(&obs_t, wt_t.as_tensor(), wh_t.as_tensor(), wo_t.as_tensor(), one).unwrap();
            assert_close(&logits_t, &logits.narrow(0, t, 1).unwrap(), &format!("agent {t}: logits"));
            let weights_t = weights.as_tensor().narrow(0, t, 1).unwrap();
            let grads_t = (&logits_t * weights_t).unwrap().sum_all().unwrap().backward().unwrap();
            let g_t = |v: &Var| grads_t.get(v.as_tensor()).unwrap().clone();
            assert_close(&g_t(&wt_t), &g(&wt).narrow(0, t, 1).unwrap(), &format!("agent {t}: trunk"));
            assert_close(&g_t(&wh_t), &g(&wh).narrow(0, t, 1).unwrap(), &format!("agent {t}: hidden"));
            assert_close(&g_t(&wo_t), &g(&wo).narrow(0, t * d.h, d.h).unwrap(), &format!("agent {t}: out"));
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
