//! The critic's shared state encoder `relu(state @ W + b)` as one candle custom op whose
//! backward computes only the weights' gradient: the forward in blocks of samples, the gradient
//! in blocks of units, as tasks on the pool.
//!
//! Through candle's graph the encoder was a matmul, a ReLU and a gradient scale: the matmul's
//! backward also multiplies out the state's gradient (`grad @ W^T`, a product as large as the
//! forward one), which nothing reads, since the state is data, not a variable; and candle's
//! matmul ran on the calling thread while the pool waited. The bias rides as the weight's last
//! row against a ones column of the state, the product candle computed, so every value is the
//! same bit for bit.

use std::sync::Mutex;

use candle_core::{CpuStorage, CustomOp3, Layout, Shape, Tensor};

use super::gemm::{fresh_blocks, matmul_new};
use super::tasks::{block_lens, block_rows, blocks_per_item, cpu_f32, for_each_task, into_inner, lock, read_f32};
use super::view::View;
use crate::Result;

/// Rows of the batch per task: the batch cut as one item ([`blocks_per_item`]).
fn block_of(rows: usize) -> usize {
    rows.div_ceil(blocks_per_item(1, rows)).max(1)
}

/// `relu([state, 1] @ [w; b])` for `state [B, S]`, `w [S, C]`, `b [1, C]`; the gradient reaching
/// `w` and `b` is scaled by `grad_scale` (the reference divides the shared encoder's gradient
/// by the number of nets using it), and none flows to `state`.
pub fn encoder(state: &Tensor, w: &Tensor, b: &Tensor, grad_scale: f64) -> Result<Tensor> {
    Ok(state.apply_op3(w, b, Encoder { grad_scale, inputs: Mutex::new(Vec::new()) })?)
}

struct Encoder {
    grad_scale: f64,
    /// `[B, S + 1]`: the state with its ones column, kept from the forward pass for the backward.
    inputs: Mutex<Vec<f32>>,
}

impl Encoder {
    /// `(B, S, C)`, checked against the operands.
    fn dims(state: &Shape, w: &Shape, b: &Shape) -> candle_core::Result<(usize, usize, usize)> {
        let bad = |msg: String| candle_core::Error::Msg(format!("critic encoder: {msg}"));
        let [rows, s] = state.dims() else { return Err(bad(format!("state {state:?} is not [B, S]"))) };
        let [ws, c] = w.dims() else { return Err(bad(format!("weight {w:?} is not [S, C]"))) };
        if ws != s || b.dims() != [1, *c] {
            return Err(bad(format!("weight {w:?} and bias {b:?} do not fit the state {state:?}")));
        }
        Ok((*rows, *s, *c))
    }
}

impl CustomOp3 for Encoder {
    fn name(&self) -> &'static str {
        "adversar-critic-encoder"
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
        let (rows, s, c) = Self::dims(l1.shape(), l2.shape(), l3.shape())?;
        let (state, w, bias) =
            (read_f32(s1, l1, self.name())?, read_f32(s2, l2, self.name())?, read_f32(s3, l3, self.name())?);
        let s1 = s + 1;
        let mut weight = Vec::with_capacity(s1 * c);
        weight.extend_from_slice(&w);
        weight.extend_from_slice(&bias);
        let per = block_of(rows);
        let inputs = fresh_blocks(&block_lens(rows, per, s1), |i, block| {
            let rows = state[i * per * s..].chunks_exact(s).take(per);
            block.collect(rows.flat_map(|row| row.iter().copied().chain([1.0])));
        });
        let out = fresh_blocks(&block_lens(rows, per, c), |i, block| {
            let lhs = View::dense(i * per * s1, block_rows(rows, per, i), s1);
            let out = block.product(&inputs, lhs, &weight, View::dense(0, s1, c));
            out.iter_mut().for_each(|x| *x = x.max(0.0));
        });
        *lock(&self.inputs) = inputs;
        Ok((CpuStorage::F32(out), Shape::from((rows, c))))
    }

    fn bwd(
        &self,
        state: &Tensor,
        w: &Tensor,
        b: &Tensor,
        res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let (rows, s, c) = Self::dims(state.shape(), w.shape(), b.shape())?;
        let inputs = lock(&self.inputs);
        if inputs.len() != rows * (s + 1) {
            return Err(candle_core::Error::Msg("critic encoder: backward without a forward pass".into()));
        }
        let (gs, gl) = grad_res.storage_and_layout();
        let (ys, yl) = res.storage_and_layout();
        let (g, y) = (cpu_f32(&gs, gl)?, cpu_f32(&ys, yl)?);
        // As the graph computed it: the gradient scaled (`g * s + 0`), then ReLU's mask.
        let scale = self.grad_scale as f32;
        let per = block_of(rows);
        let g_pre = fresh_blocks(&block_lens(rows, per, c), |i, block| {
            let (g, y) = (&g[i * per * c..][..block_rows(rows, per, i) * c], &y[i * per * c..]);
            if self.grad_scale == 1.0 {
                block.collect(g.iter().zip(y).map(|(&g, &y)| if y > 0.0 { g } else { 0.0 }));
            } else {
                block.collect(g.iter().zip(y).map(|(&g, &y)| if y > 0.0 { g * scale + 0.0 } else { 0.0 }));
            }
        });
        // `[S + 1, C]` in blocks of its columns: the inner dimension, the batch, stays whole.
        let (units, s1) = (c.div_ceil(blocks_per_item(1, rows)).max(1), s + 1);
        let parts: Vec<Mutex<Vec<f32>>> = (0..c.div_ceil(units)).map(|_| Mutex::new(Vec::new())).collect();
        for_each_task(parts.len(), |j| {
            let these = View { offset: j * units, rows, cols: block_rows(c, units, j), rs: c, cs: 1 };
            *lock(&parts[j]) = matmul_new(&inputs, View::dense(0, rows, s1).t(), &g_pre, these);
        });
        let parts: Vec<Vec<f32>> = parts.into_iter().map(into_inner).collect();
        let mut g_w = Vec::with_capacity(s1 * c);
        for row in 0..s1 {
            for (j, part) in parts.iter().enumerate() {
                let uw = block_rows(c, units, j);
                g_w.extend_from_slice(&part[row * uw..][..uw]);
            }
        }
        let g_b = g_w.split_off(s * c);
        let dev = state.device();
        Ok((None, Some(Tensor::from_vec(g_w, (s, c), dev)?), Some(Tensor::from_vec(g_b, (1, c), dev)?)))
    }
}

#[cfg(test)]
mod tests {
    use candle_core::Device;

    use super::super::test_var as var;
    use super::*;
    use crate::sac::init::scale_grad;

    fn bits(t: &Tensor) -> Vec<u32> {
        t.flatten_all().unwrap().to_vec1::<f32>().unwrap().iter().map(|x| x.to_bits()).collect()
    }

    /// Bit for bit the graph it replaces: a ones column, candle's matmul, ReLU, gradient scale (no
    /// pre-activation here is exactly 0, where candle's ReLU would pass the gradient and ours not).
    #[test]
    fn forward_and_weight_gradients_are_the_graphs_bit_for_bit() {
        // More rows than one task's block, and not a multiple of it.
        let (rows, s, c) = (300, 19, 24);
        let (state, w, b) = (var(&[rows, s], 0.0), var(&[s, c], 1.0), var(&[1, c], 2.0));
        let weights = var(&[rows, c], 3.0);
        for scale in [1.0, 1.0 / 12.0] {
            let ours = encoder(state.as_tensor(), w.as_tensor(), b.as_tensor(), scale).unwrap();
            let ones = Tensor::ones((rows, 1), candle_core::DType::F32, &Device::Cpu).unwrap();
            let state1 = Tensor::cat(&[state.as_tensor(), &ones], 1).unwrap();
            let w1 = Tensor::cat(&[w.as_tensor(), b.as_tensor()], 0).unwrap();
            let want = scale_grad(&state1.matmul(&w1).unwrap().relu().unwrap(), scale).unwrap();
            assert_eq!(bits(&ours), bits(&want), "forward");
            let loss = |y: &Tensor| (y * weights.as_tensor()).unwrap().sum_all().unwrap().backward().unwrap();
            let (g_ours, g_want) = (loss(&ours), loss(&want));
            for (v, what) in [(&w, "weight"), (&b, "bias")] {
                let g = |s: &candle_core::backprop::GradStore| bits(s.get(v.as_tensor()).unwrap());
                assert_eq!(g(&g_ours), g(&g_want), "{what}, scale {scale}");
            }
            assert!(g_ours.get(state.as_tensor()).is_none(), "the state gets no gradient");
        }
    }

    #[test]
    fn a_weight_that_does_not_fit_is_an_error() {
        let (state, w, b) = (var(&[4, 3], 0.0), var(&[2, 5], 0.0), var(&[1, 5], 0.0));
        let err = encoder(state.as_tensor(), w.as_tensor(), b.as_tensor(), 1.0).unwrap_err();
        assert!(err.to_string().contains("do not fit"), "{err}");
    }
}
