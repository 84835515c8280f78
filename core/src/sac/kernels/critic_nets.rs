//! Every critic net after the shared encoder as one candle custom op with a hand-written
//! backward: for each net `n = (kind, head, agent)`,
//! `h = relu(enc @ Ws[n] + sum of the active rows of W1[n])` and `q = h @ W2[n] + b2[n]`.
//!
//! Built from candle's own ops these two layers were most of an update: a broadcast of the shared
//! encoding to every net, one-hot matmuls, and in the backward a zero-filled gradient buffer plus
//! an add for every node and a sum over the broadcast, each a pass over `[n_nets, B, C]`. Here
//! the work is tasks on candle's CPU worker pool: gemm calls for the dense products, the one-hot
//! part read as row lookups, the hidden layer kept from the forward pass for the backward. A
//! net is one task when there are enough nets (a team's 12); fewer nets (an adversary's one) are
//! cut into blocks of samples, and their weight gradients into blocks of hidden units. The
//! passes over samples write their rows, the gradient passes their units; no product is cut
//! along its inner dimension, and the shared encoding's gradient is summed in net order, so the
//! result does not depend on the thread count or on the cut.

use std::sync::Mutex;

use candle_core::{CpuStorage, CustomOp3, Layout, Shape, Tensor};

use super::gemm::{fresh_blocks, matmul, matmul_new};
use super::tasks::{block_lens, block_rows, blocks_per_item, cpu_f32, for_each_task, into_inner, lock, read_f32};
use super::view::View;
use crate::Result;

/// For every net and sample, the rows of the net's `[D + 1, C]` weight `W1` that its input
/// switches on: each other agent's one-hot position, then the bias row `D`. `[n_nets, B, per]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ActiveRows {
    /// Number of nets.
    pub n_nets: usize,
    /// Batch size.
    pub batch: usize,
    /// Active rows per (net, sample): the number of other agents plus one.
    pub per: usize,
    /// Row indices, net-major then sample.
    pub rows: Vec<u32>,
}

/// Q-values `[n_nets, B, A]` of every net from the shared encoding `enc [B, C]`, the state weight
/// `w_state [C, n_nets C]`, the one-hot-and-bias weight `w1 [n_nets, D + 1, C]` and the output
/// layer `w2 [n_nets, C + 1, A]` (its last row the bias), with gradients to all four.
/// The ReLU's gradient is PyTorch's (0 where the output is 0).
pub fn critic_nets(enc: &Tensor, w_state: &Tensor, w1: &Tensor, w2: &Tensor, rows: ActiveRows) -> Result<Tensor> {
    let d1 = w1.dim(1)?;
    let a = w2.dim(2)?;
    // candle's custom ops take at most three inputs: the two small weights travel as one vector.
    let small = Tensor::cat(&[w1.flatten_all()?, w2.flatten_all()?], 0)?;
    Ok(enc.apply_op3(w_state, &small, CriticNets { rows, d1, a, hidden: Mutex::new(Vec::new()) })?)
}

struct CriticNets {
    rows: ActiveRows,
    d1: usize,
    a: usize,
    /// The hidden layer of the forward pass, `[n_nets, B, C]`, for the backward.
    hidden: Mutex<Vec<f32>>,
}

/// One task's share of the weights' gradients: one net's block `j` of `cw` hidden units.
#[derive(Default)]
struct WeightGrads {
    /// `[C, cw]`: the state weight's columns of these units.
    w_state: Vec<f32>,
    /// `[D + 1, cw]`: the one-hot-and-bias weight's columns of these units.
    w1: Vec<f32>,
    /// `[cw, A]`: the output weight's rows of these units.
    w2: Vec<f32>,
    /// `[A]`: the output bias (the net's first block only).
    b2: Vec<f32>,
}

/// The sizes every pass needs, checked against the operands once.
#[derive(Clone, Copy)]
struct Dims {
    n: usize,
    b: usize,
    c: usize,
    d1: usize,
    a: usize,
    /// Rows of the batch per task of a net's pass over its samples.
    rows: usize,
    /// Hidden units per task of a net's weight gradients.
    units: usize,
}

impl Dims {
    /// Net `n`'s `[C, C]` block of the state weight `[C, n_nets C]`.
    fn w_state_block(self, net: usize) -> View {
        View { offset: net * self.c, rows: self.c, cols: self.c, rs: self.n * self.c, cs: 1 }
    }

    /// Where net `n`'s `[D + 1, C]` block of `w1` starts in the packed small weights.
    fn w1_at(self, net: usize) -> usize {
        net * self.d1 * self.c
    }

    /// Net `n`'s `[C, A]` output weight in the packed small weights (its bias row follows it).
    fn w2_block(self, net: usize) -> View {
        View::dense(self.n * self.d1 * self.c + net * (self.c + 1) * self.a, self.c, self.a)
    }

    /// The element counts of an `[n_nets, B, cols]` buffer cut per net into blocks of `rows`.
    fn net_row_blocks(self, cols: usize) -> Vec<usize> {
        (0..self.n).flat_map(|_| block_lens(self.b, self.rows, cols)).collect()
    }

    fn small_len(self) -> usize {
        self.n * (self.d1 * self.c + (self.c + 1) * self.a)
    }
}

impl CriticNets {
    fn dims(&self, enc: &Shape, w_state: &Shape, small: &Shape) -> candle_core::Result<Dims> {
        let r = &self.rows;
        let bad = |msg: String| candle_core::Error::Msg(format!("critic nets: {msg}"));
        let [b, c] = enc.dims() else { return Err(bad(format!("encoding {enc:?} is not [B, C]"))) };
        // A net is one task when there are enough nets; fewer nets are cut into blocks.
        let per_net = blocks_per_item(r.n_nets, *b);
        let (rows, units) = (b.div_ceil(per_net).max(1), c.div_ceil(per_net).max(1));
        let d = Dims { n: r.n_nets, b: *b, c: *c, d1: self.d1, a: self.a, rows, units };
        if w_state.dims() != [d.c, d.n * d.c] {
            return Err(bad(format!("state weight {w_state:?} is not [{}, {}]", d.c, d.n * d.c)));
        }
        if small.dims() != [d.small_len()] {
            return Err(bad(format!("small weights {small:?} do not fit {} nets", d.n)));
        }
        if d.b != r.batch || r.rows.len() != d.n * d.b * r.per {
            return Err(bad(format!("active rows do not fit {} nets, batch {}", d.n, d.b)));
        }
        if r.rows.iter().any(|&x| x as usize >= d.d1) {
            return Err(bad(format!("an active row is >= {}", d.d1)));
        }
        Ok(d)
    }

    fn active(&self, net: usize, b: usize) -> &[u32] {
        let per = self.rows.per;
        &self.rows.rows[(net * self.rows.batch + b) * per..][..per]
    }
}

impl CustomOp3 for CriticNets {
    fn name(&self) -> &'static str {
        "adversar-critic-nets"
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
        let d = self.dims(l1.shape(), l2.shape(), l3.shape())?;
        let (enc, w_state, small) =
            (read_f32(s1, l1, self.name())?, read_f32(s2, l2, self.name())?, read_f32(s3, l3, self.name())?);
        let (b, c, a) = (d.b, d.c, d.a);
        let (nb, rows) = (b.div_ceil(d.rows), d.rows);
        let mut q = vec![0.0f32; d.n * b * a];
        let q_blocks: Vec<Mutex<&mut [f32]>> =
            q.chunks_mut(b * a).flat_map(|q| q.chunks_mut(rows * a)).map(Mutex::new).collect();
        // Tasks: (net, block of rows), the hidden layer `[n, B, C]` written block by block.
        let hidden = fresh_blocks(&d.net_row_blocks(c), |i, block| {
            let (net, rb) = (i / nb, i % nb);
            let (first, rows) = (rb * rows, block_rows(b, rows, rb));
            let h = block.product(&enc, View::dense(first * c, rows, c), &w_state, d.w_state_block(net));
            for (bb, h) in h.chunks_exact_mut(c).enumerate() {
                for &r in self.active(net, first + bb) {
                    let w = &small[d.w1_at(net) + r as usize * c..][..c];
                    h.iter_mut().zip(w).for_each(|(h, w)| *h += w);
                }
                h.iter_mut().for_each(|h| *h = h.max(0.0));
            }
            let w2 = d.w2_block(net);
            let mut q = lock(&q_blocks[i]);
            matmul(&mut q, View::dense(0, rows, a), h, View::dense(0, rows, c), &small, w2, false);
            let bias = &small[w2.offset + c * a..][..a];
            for row in q.chunks_exact_mut(a) {
                row.iter_mut().zip(bias).for_each(|(q, b)| *q += b);
            }
        });
        drop(q_blocks);
        *lock(&self.hidden) = hidden;
        Ok((CpuStorage::F32(q), Shape::from((d.n, b, a))))
    }

    fn bwd(
        &self,
        enc: &Tensor,
        w_state: &Tensor,
        small: &Tensor,
        _res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let d = self.dims(enc.shape(), w_state.shape(), small.shape())?;
        let (n, b, c, a) = (d.n, d.b, d.c, d.a);
        let hidden = lock(&self.hidden);
        if hidden.len() != n * b * c {
            return Err(candle_core::Error::Msg("critic nets: backward without a forward pass".into()));
        }
        let (gs, gl) = grad_res.storage_and_layout();
        let (es, el) = enc.storage_and_layout();
        let (ws, wl) = w_state.storage_and_layout();
        let (ss, sl) = small.storage_and_layout();
        let (g_q, e, ws, small) = (cpu_f32(&gs, gl)?, cpu_f32(&es, el)?, cpu_f32(&ws, wl)?, cpu_f32(&ss, sl)?);
        let nb = b.div_ceil(d.rows);
        // Back through each net's output layer and ReLU, per (net, block of rows):
        // g_h = (g_q W2^T) where h > 0, `[n, B, C]`.
        let g_h = fresh_blocks(&d.net_row_blocks(c), |i, block| {
            let (net, rb) = (i / nb, i % nb);
            let (rows, at) = (block_rows(b, d.rows, rb), net * b + rb * d.rows);
            let g = block.product(&g_q, View::dense(at * a, rows, a), &small, d.w2_block(net).t());
            // A select, not a conditional store, so that it vectorises.
            g.iter_mut().zip(&hidden[at * c..]).for_each(|(g, &h)| *g = if h <= 0.0 { 0.0 } else { *g });
        });
        // The encoding's gradient summed over nets in net order, per block of rows.
        let enc_rows = b.div_ceil(blocks_per_item(1, b)).max(1);
        let g_enc = fresh_blocks(&block_lens(b, enc_rows, c), |i, block| {
            let rows = block_rows(b, enc_rows, i);
            let g_h_of = |net: usize| View::dense((net * b + i * enc_rows) * c, rows, c);
            if n == 0 {
                block.zeroed();
                return;
            }
            let g = block.product(&g_h, g_h_of(0), &ws, d.w_state_block(0).t());
            for net in 1..n {
                matmul(g, View::dense(0, rows, c), &g_h, g_h_of(net), &ws, d.w_state_block(net).t(), true);
            }
        });
        // The weights' gradients per (net, block of hidden units), each a sum over the whole batch.
        let nj = c.div_ceil(d.units);
        let parts: Vec<Mutex<WeightGrads>> = (0..n * nj).map(|_| Mutex::new(WeightGrads::default())).collect();
        for_each_task(n * nj, |i| {
            let (net, j) = (i / nj, i % nj);
            let (c0, cw) = (j * d.units, block_rows(c, d.units, j));
            // These units' columns of `g_h` and of `h`, both `[n, B, C]`.
            let these = View { offset: net * b * c + c0, rows: b, cols: cw, rs: c, cs: 1 };
            let g_q_v = View::dense(net * b * a, b, a);
            let mut part = lock(&parts[i]);
            // dWs = enc^T g_h and dW2 = h^T g_q, these units' columns and rows.
            part.w_state = matmul_new(&e, View::dense(0, b, c).t(), &g_h, these);
            part.w2 = matmul_new(&hidden, these.t(), &g_q, g_q_v);
            // The one-hot rows: each sample's g_h added to the rows its input switches on.
            part.w1 = vec![0.0f32; d.d1 * cw];
            for bb in 0..b {
                let g = &g_h[these.offset + bb * c..][..cw];
                for &r in self.active(net, bb) {
                    part.w1[r as usize * cw..][..cw].iter_mut().zip(g).for_each(|(d, g)| *d += g);
                }
            }
            // db2 = column sums of g_q, once per net.
            if j == 0 {
                part.b2 = vec![0.0f32; a];
                for row in g_q[g_q_v.offset..][..b * a].chunks_exact(a) {
                    part.b2.iter_mut().zip(row).for_each(|(d, g)| *d += g);
                }
            }
        });
        let parts: Vec<WeightGrads> = parts.into_iter().map(into_inner).collect();
        let part = |net: usize, j: usize| &parts[net * nj + j];
        // `[C, n C]`: row i is every net's row i side by side.
        let mut g_ws = Vec::with_capacity(c * n * c);
        for row in 0..c {
            for net in 0..n {
                for j in 0..nj {
                    let cw = block_rows(c, d.units, j);
                    g_ws.extend_from_slice(&part(net, j).w_state[row * cw..][..cw]);
                }
            }
        }
        // The small weights: every net's `[D + 1, C]` one-hot block, then every net's `[C + 1, A]`.
        let mut g_small = Vec::with_capacity(d.small_len());
        for net in 0..n {
            for r in 0..d.d1 {
                for j in 0..nj {
                    let cw = block_rows(c, d.units, j);
                    g_small.extend_from_slice(&part(net, j).w1[r * cw..][..cw]);
                }
            }
        }
        for net in 0..n {
            for j in 0..nj {
                g_small.extend_from_slice(&part(net, j).w2);
            }
            g_small.extend_from_slice(parts.get(net * nj).map_or(&[][..], |p| &p.b2));
        }
        let dev = enc.device();
        Ok((
            Some(Tensor::from_vec(g_enc, (b, c), dev)?),
            Some(Tensor::from_vec(g_ws, (c, n * c), dev)?),
            Some(Tensor::from_vec(g_small, d.small_len(), dev)?),
        ))
    }
}

#[cfg(test)]
mod tests {
    use candle_core::{Device, Var};

    use super::super::{assert_close, test_var as var};
    use super::*;

    /// The same nets from candle's own ops: broadcast, one-hot matmul, add, ReLU, batched output.
    fn reference(enc: &Tensor, ws: &Tensor, w1: &Tensor, w2: &Tensor, rows: &ActiveRows) -> Tensor {
        let (n, b, d1) = (rows.n_nets, rows.batch, w1.dim(1).unwrap());
        let c = enc.dim(1).unwrap();
        let mut onehot = vec![0.0f32; n * b * d1];
        for net in 0..n {
            for bb in 0..b {
                for &r in &rows.rows[(net * b + bb) * rows.per..][..rows.per] {
                    onehot[(net * b + bb) * d1 + r as usize] += 1.0;
                }
            }
        }
        let onehot = Tensor::from_vec(onehot, (n, b, d1), &Device::Cpu).unwrap();
        let ws = ws.reshape((c, n, c)).unwrap().transpose(0, 1).unwrap();
        let from_state = enc.unsqueeze(0).unwrap().broadcast_as((n, b, c)).unwrap().matmul(&ws).unwrap();
        let h = (onehot.matmul(w1).unwrap() + from_state).unwrap().relu().unwrap();
        let h1 = Tensor::cat(&[h, Tensor::ones((n, b, 1), candle_core::DType::F32, &Device::Cpu).unwrap()], 2).unwrap();
        h1.matmul(w2).unwrap()
    }

    #[test]
    fn forward_and_gradients_match_the_same_nets_built_from_candle_ops() {
        let (n, b, c, d1, per, a) = (3, 5, 4, 7, 3, 2);
        let enc = var(&[b, c], 0.0);
        let ws = var(&[c, n * c], 1.0);
        let w1 = var(&[n, d1, c], 2.0);
        let w2 = var(&[n, c + 1, a], 4.0);
        let rows: Vec<u32> =
            (0..n * b * per).map(|i| if i % per == per - 1 { 6 } else { (i * 5 % 6) as u32 }).collect();
        let rows = ActiveRows { n_nets: n, batch: b, per, rows };
        let (e, s, o, p) = (enc.as_tensor(), ws.as_tensor(), w1.as_tensor(), w2.as_tensor());
        let ours = critic_nets(e, s, o, p, rows.clone()).unwrap();
        let want = reference(e, s, o, p, &rows);
        let flat = |t: &Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let close = |x: &[f32], y: &[f32], what: &str| {
            assert_eq!(x.len(), y.len(), "{what}");
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                assert!((x - y).abs() < 1e-5, "{what}[{i}]: {x} vs {y}");
            }
        };
        close(&flat(&ours), &flat(&want), "forward");
        // A weighted sum, so every Q-value has its own gradient.
        let weights = var(&[n, b, a], 3.0);
        let loss = |q: &Tensor| (q * weights.as_tensor()).unwrap().sum_all().unwrap().backward().unwrap();
        let (g_ours, g_want) = (loss(&ours), loss(&want));
        for (v, what) in [(&enc, "enc"), (&ws, "w_state"), (&w1, "w1"), (&w2, "w2")] {
            let g = |s: &candle_core::backprop::GradStore| flat(s.get(v.as_tensor()).unwrap());
            close(&g(&g_ours), &g(&g_want), what);
        }
    }

    #[test]
    fn a_lone_net_cut_into_blocks_matches_the_same_net_among_others() {
        // Three nets run together are cut into 3 blocks each; one net alone into 7. The batch
        // is not a multiple of either block.
        let (n, b, c, d1, per, a) = (3, 1000, 24, 7, 3, 3);
        assert_eq!((blocks_per_item(n, b), blocks_per_item(1, b)), (3, 7), "the batch is cut, among others and alone");
        assert!(
            !b.is_multiple_of(b.div_ceil(3)) && !b.is_multiple_of(b.div_ceil(7)),
            "each cut leaves a shorter last block"
        );
        let enc = var(&[b, c], 0.0);
        let ws = var(&[c, n * c], 1.0);
        let w1 = var(&[n, d1, c], 2.0);
        let w2 = var(&[n, c + 1, a], 4.0);
        let weights = var(&[n, b, a], 3.0);
        let rows: Vec<u32> =
            (0..n * b * per).map(|i| if i % per == per - 1 { 6 } else { (i * 5 % 6) as u32 }).collect();
        let all = ActiveRows { n_nets: n, batch: b, per, rows: rows.clone() };
        // Equal up to rounding: at small sizes gemm may take a dot-product kernel for a block.
        let q = critic_nets(enc.as_tensor(), ws.as_tensor(), w1.as_tensor(), w2.as_tensor(), all).unwrap();
        let grads = (&q * weights.as_tensor()).unwrap().sum_all().unwrap().backward().unwrap();
        let g = |v: &Var| grads.get(v.as_tensor()).unwrap().clone();
        for net in 0..n {
            let part = |v: &Var, dim: usize, at: usize, len: usize| {
                Var::from_tensor(&v.as_tensor().narrow(dim, at, len).unwrap().contiguous().unwrap()).unwrap()
            };
            let (ws_net, w1_net, w2_net) = (part(&ws, 1, net * c, c), part(&w1, 0, net, 1), part(&w2, 0, net, 1));
            let one = ActiveRows { n_nets: 1, batch: b, per, rows: rows[net * b * per..][..b * per].to_vec() };
            let q_net =
                critic_nets(enc.as_tensor(), ws_net.as_tensor(), w1_net.as_tensor(), w2_net.as_tensor(), one).unwrap();
            assert_close(&q_net, &q.get(net).unwrap(), &format!("net {net}: Q-values"));
            let weights_net = weights.as_tensor().narrow(0, net, 1).unwrap();
            let grads_net = (&q_net * weights_net).unwrap().sum_all().unwrap().backward().unwrap();
            let g_net = |v: &Var| grads_net.get(v.as_tensor()).unwrap().clone();
            assert_close(&g_net(&ws_net), &g(&ws).narrow(1, net * c, c).unwrap(), &format!("net {net}: state weight"));
            assert_close(&g_net(&w1_net), &g(&w1).narrow(0, net, 1).unwrap(), &format!("net {net}: one-hot weight"));
            assert_close(&g_net(&w2_net), &g(&w2).narrow(0, net, 1).unwrap(), &format!("net {net}: output weight"));
        }
    }

    #[test]
    fn mismatched_operands_are_an_error_not_a_panic() {
        let rows = ActiveRows { n_nets: 2, batch: 3, per: 1, rows: vec![0; 6] };
        let (enc, ws, w1, w2) = (var(&[3, 4], 0.0), var(&[4, 4], 0.0), var(&[2, 2, 4], 0.0), var(&[2, 5, 3], 0.0));
        let err = critic_nets(enc.as_tensor(), ws.as_tensor(), w1.as_tensor(), w2.as_tensor(), rows).unwrap_err();
        assert!(err.to_string().contains("state weight"), "{err}");
    }
}
