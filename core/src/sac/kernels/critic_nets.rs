//! Every critic net after the shared encoder as one candle custom op with a hand-written
//! backward: for each net `n = (kind, head, agent)`,
//! `h = relu(enc @ Ws[n] + sum of the active rows of W1[n])` and `q = h @ W2[n] + b2[n]`.
//!
//! Built from candle's own ops these two layers were most of an update: a broadcast of the shared
//! encoding to every net, one-hot matmuls, and in the backward a zero-filled gradient buffer plus
//! an add for every node and a sum over the broadcast, each a pass over `[n_nets, B, C]`. Here
//! each net is one task on candle's CPU worker pool: gemm calls for the dense products, the
//! one-hot part read as row lookups, the hidden layer kept from the forward pass for the
//! backward. Each task writes only its own net's outputs and the shared encoding's gradient is
//! summed in net order, so the result does not depend on the thread count.

use std::sync::Mutex;

use candle_core::{CpuStorage, CustomOp3, Layout, Shape, Tensor};

use super::gemm::{View, matmul, matmul_new};
use super::tasks::{cpu_f32, for_each_task as for_each_net, into_inner, lock, read_f32};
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
    /// The hidden layer of the forward pass, `[B, C]` per net, for the backward.
    hidden: Mutex<Vec<Vec<f32>>>,
}

/// The sizes every pass needs, checked against the operands once.
#[derive(Clone, Copy)]
struct Dims {
    n: usize,
    b: usize,
    c: usize,
    d1: usize,
    a: usize,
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

    fn small_len(self) -> usize {
        self.n * (self.d1 * self.c + (self.c + 1) * self.a)
    }
}

impl CriticNets {
    fn dims(&self, enc: &Shape, w_state: &Shape, small: &Shape) -> candle_core::Result<Dims> {
        let r = &self.rows;
        let bad = |msg: String| candle_core::Error::Msg(format!("critic nets: {msg}"));
        let [b, c] = enc.dims() else { return Err(bad(format!("encoding {enc:?} is not [B, C]"))) };
        let d = Dims { n: r.n_nets, b: *b, c: *c, d1: self.d1, a: self.a };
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
        let mut q = vec![0.0f32; d.n * b * a];
        let blocks: Vec<Mutex<_>> = q.chunks_mut(b * a).map(|q| Mutex::new((Vec::new(), q))).collect();
        for_each_net(d.n, |net| {
            let mut block = lock(&blocks[net]);
            let (h, q) = &mut *block;
            *h = matmul_new(&enc, View::dense(0, b, c), &w_state, d.w_state_block(net));
            for (bb, h) in h.chunks_exact_mut(c).enumerate() {
                for &r in self.active(net, bb) {
                    let w = &small[d.w1_at(net) + r as usize * c..][..c];
                    h.iter_mut().zip(w).for_each(|(h, w)| *h += w);
                }
                h.iter_mut().for_each(|h| *h = h.max(0.0));
            }
            let w2 = d.w2_block(net);
            matmul(q, View::dense(0, b, a), h, View::dense(0, b, c), &small, w2, false);
            let bias = &small[w2.offset + c * a..][..a];
            for row in q.chunks_exact_mut(a) {
                row.iter_mut().zip(bias).for_each(|(q, b)| *q += b);
            }
        });
        *lock(&self.hidden) = blocks.into_iter().map(|block| into_inner(block).0).collect();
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
        if hidden.len() != n || hidden.iter().any(|h| h.len() != b * c) {
            return Err(candle_core::Error::Msg("critic nets: backward without a forward pass".into()));
        }
        let (gs, gl) = grad_res.storage_and_layout();
        let (es, el) = enc.storage_and_layout();
        let (ws, wl) = w_state.storage_and_layout();
        let (ss, sl) = small.storage_and_layout();
        let (g_q, e, ws, small) = (cpu_f32(&gs, gl)?, cpu_f32(&es, el)?, cpu_f32(&ws, wl)?, cpu_f32(&ss, sl)?);
        // Per net: the encoding's gradient `[B, C]` (summed over nets below), the state weight's
        // `[C, C]` (placed into `[C, n C]` below), and the net's own parts of the small weights.
        let mut g_small = vec![0.0f32; d.small_len()];
        let (g_w1, g_w2) = g_small.split_at_mut(n * d.d1 * c);
        let parts: Vec<Mutex<_>> = g_w1
            .chunks_mut(d.d1 * c)
            .zip(g_w2.chunks_mut((c + 1) * a))
            .map(|small| Mutex::new((Vec::new(), Vec::new(), small)))
            .collect();
        for_each_net(n, |net| {
            let mut part = lock(&parts[net]);
            let (g_enc, g_ws, (g_w1, g_w2)) = &mut *part;
            let (h, g_q) = (&hidden[net][..], &g_q[net * b * a..][..b * a]);
            let (h_v, g_q_v) = (View::dense(0, b, c), View::dense(0, b, a));
            // Output layer: dW2 = h^T g_q, db2 = column sums of g_q.
            matmul(g_w2, View::dense(0, c, a), h, h_v.t(), g_q, g_q_v, false);
            for row in g_q.chunks_exact(a) {
                g_w2[c * a..].iter_mut().zip(row).for_each(|(d, g)| *d += g);
            }
            // Back through the output layer and the ReLU: g_h = (g_q W2^T) where h > 0.
            let mut gm = matmul_new(g_q, g_q_v, &small, d.w2_block(net).t());
            // A select, not a conditional store, so that it vectorises.
            gm.iter_mut().zip(h).for_each(|(g, &h)| *g = if h <= 0.0 { 0.0 } else { *g });
            *g_enc = matmul_new(&gm, h_v, &ws, d.w_state_block(net).t());
            *g_ws = matmul_new(&e, h_v.t(), &gm, h_v);
            for (bb, g) in gm.chunks_exact(c).enumerate() {
                for &r in self.active(net, bb) {
                    let dst = &mut g_w1[r as usize * c..][..c];
                    dst.iter_mut().zip(g).for_each(|(d, g)| *d += g);
                }
            }
        });
        let (g_enc_nets, g_ws_nets): (Vec<_>, Vec<_>) = parts
            .into_iter()
            .map(|part| {
                let (g_enc, g_ws, _) = into_inner(part);
                (g_enc, g_ws)
            })
            .unzip();
        // Summed in net order from net 0's own buffer.
        let mut nets = g_enc_nets.into_iter();
        let mut g_enc = nets.next().unwrap_or_default();
        for part in nets {
            g_enc.iter_mut().zip(&part).for_each(|(a, p)| *a += p);
        }
        // `[C, n C]`: row i is every net's row i side by side.
        let mut g_ws = Vec::with_capacity(c * n * c);
        for i in 0..c {
            for block in &g_ws_nets {
                g_ws.extend_from_slice(&block[i * c..][..c]);
            }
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
    use candle_core::Device;

    use super::super::test_var as var;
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
    fn mismatched_operands_are_an_error_not_a_panic() {
        let rows = ActiveRows { n_nets: 2, batch: 3, per: 1, rows: vec![0; 6] };
        let (enc, ws, w1, w2) = (var(&[3, 4], 0.0), var(&[4, 4], 0.0), var(&[2, 2, 4], 0.0), var(&[2, 5, 3], 0.0));
        let err = critic_nets(enc.as_tensor(), ws.as_tensor(), w1.as_tensor(), w2.as_tensor(), rows).unwrap_err();
        assert!(err.to_string().contains("state weight"), "{err}");
    }
}
