//! The first layer of every critic net as one candle custom op with a hand-written backward:
//! `h[n] = relu(enc @ Ws[n] + sum of the active rows of W1[n])` for each net `n = (kind, head, agent)`.
//!
//! Built from candle's own ops this layer was most of an update: a broadcast of the shared
//! encoding to every net, one-hot matmuls, and in the backward a zero-filled gradient buffer plus
//! an add for every node and a sum over the broadcast, each a pass over `[n_nets, B, C]`. Here the
//! forward is one gemm per net with the one-hot part read as row lookups, and the backward is the
//! mask, two gemms per net (the encoding's gradient accumulates in place across nets, in net
//! order, so the result does not depend on the thread count) and a scatter-add for `W1`.

use std::borrow::Cow;
use std::sync::{Mutex, MutexGuard, PoisonError};

use candle_core::{CpuStorage, CustomOp3, Layout, Shape, Storage, Tensor};

use super::gemm::{View, matmul};
use super::relu::read_f32;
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

/// `relu(enc [B, C] @ w_state[:, n C..(n + 1) C] + sum_r w1[n, rows[n, b, r], :])` for every net,
/// `[n_nets, B, C]`, with gradients to `enc`, `w_state [C, n_nets C]` and `w1 [n_nets, D + 1, C]`.
/// The gradient follows PyTorch's ReLU (0 where the output is 0).
pub fn first_layer(enc: &Tensor, w_state: &Tensor, w1: &Tensor, rows: ActiveRows) -> Result<Tensor> {
    Ok(enc.apply_op3(w_state, w1, FirstLayer { rows })?)
}

struct FirstLayer {
    rows: ActiveRows,
}

/// The sizes every pass needs, checked against the operands once.
#[derive(Clone, Copy)]
struct Dims {
    n: usize,
    b: usize,
    c: usize,
    d1: usize,
}

impl FirstLayer {
    fn dims(&self, enc: &Shape, w_state: &Shape, w1: &Shape) -> candle_core::Result<Dims> {
        let r = &self.rows;
        let bad = |msg: String| candle_core::Error::Msg(format!("critic first layer: {msg}"));
        let [b, c] = enc.dims() else { return Err(bad(format!("encoding {enc:?} is not [B, C]"))) };
        let (b, c, n) = (*b, *c, r.n_nets);
        if w_state.dims() != [c, n * c] {
            return Err(bad(format!("state weight {w_state:?} is not [{c}, {}]", n * c)));
        }
        let &[wn, d1, wc] = w1.dims() else { return Err(bad(format!("row weight {w1:?} is not rank 3"))) };
        if wn != n || wc != c || b != r.batch || r.rows.len() != n * b * r.per {
            return Err(bad(format!("row weight {w1:?} or active rows do not fit {n} nets, batch {b}")));
        }
        if r.rows.iter().any(|&x| x as usize >= d1) {
            return Err(bad(format!("an active row is >= {d1}")));
        }
        Ok(Dims { n, b, c, d1 })
    }

    /// Net `n`'s `[C, C]` block of the state weight `[C, n_nets C]`.
    fn w_state_block(d: Dims, net: usize) -> View {
        View { offset: net * d.c, rows: d.c, cols: d.c, rs: d.n * d.c, cs: 1 }
    }

    fn active(&self, net: usize, b: usize) -> &[u32] {
        let per = self.rows.per;
        &self.rows.rows[(net * self.rows.batch + b) * per..][..per]
    }
}

impl CustomOp3 for FirstLayer {
    fn name(&self) -> &'static str {
        "adversar-critic-first-layer"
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
        let (enc, w_state, w1) =
            (read_f32(s1, l1, self.name())?, read_f32(s2, l2, self.name())?, read_f32(s3, l3, self.name())?);
        let (b, c) = (d.b, d.c);
        let mut out = vec![0.0f32; d.n * b * c];
        let blocks: Vec<Mutex<&mut [f32]>> = out.chunks_mut(b * c).map(Mutex::new).collect();
        for_each_net(d.n, |net| {
            let mut h = lock(&blocks[net]);
            matmul(
                &mut h,
                View::dense(0, b, c),
                &enc,
                View::dense(0, b, c),
                &w_state,
                Self::w_state_block(d, net),
                false,
            );
            for (bb, h) in h.chunks_exact_mut(c).enumerate() {
                for &r in self.active(net, bb) {
                    let w = &w1[(net * d.d1 + r as usize) * c..][..c];
                    h.iter_mut().zip(w).for_each(|(h, w)| *h += w);
                }
                h.iter_mut().for_each(|h| *h = h.max(0.0));
            }
        });
        drop(blocks);
        Ok((CpuStorage::F32(out), Shape::from((d.n, b, c))))
    }

    fn bwd(
        &self,
        enc: &Tensor,
        w_state: &Tensor,
        w1: &Tensor,
        res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let d = self.dims(enc.shape(), w_state.shape(), w1.shape())?;
        let (n, b, c, d1) = (d.n, d.b, d.c, d.d1);
        let (gs, gl) = grad_res.storage_and_layout();
        let (hs, hl) = res.storage_and_layout();
        let (es, el) = enc.storage_and_layout();
        let (ws, wl) = w_state.storage_and_layout();
        let (g, h, e, ws) = (cpu_f32(&gs, gl)?, cpu_f32(&hs, hl)?, cpu_f32(&es, el)?, cpu_f32(&ws, wl)?);
        // Per net: the encoding's gradient `[B, C]`, the state weight's `[C, C]` (net-major,
        // placed into `[C, n C]` below) and the row weight's `[D + 1, C]`.
        let mut g_enc_nets = vec![0.0f32; n * b * c];
        let mut g_ws_nets = vec![0.0f32; n * c * c];
        let mut g_w1 = vec![0.0f32; n * d1 * c];
        let parts: Vec<Mutex<_>> = g_enc_nets
            .chunks_mut(b * c)
            .zip(g_ws_nets.chunks_mut(c * c))
            .zip(g_w1.chunks_mut(d1 * c))
            .map(Mutex::new)
            .collect();
        for_each_net(n, |net| {
            let mut part = lock(&parts[net]);
            let ((g_enc, g_ws), g_w1) = &mut *part;
            // The gradient through the ReLU: g where the output is positive.
            let at = net * b * c;
            let gm: Vec<f32> = g[at..at + b * c]
                .iter()
                .zip(&h[at..at + b * c])
                .map(|(&g, &h)| if h > 0.0 { g } else { 0.0 })
                .collect();
            let gm_v = View::dense(0, b, c);
            matmul(g_enc, View::dense(0, b, c), &gm, gm_v, &ws, Self::w_state_block(d, net).t(), false);
            matmul(g_ws, View::dense(0, c, c), &e, View::dense(0, b, c).t(), &gm, gm_v, false);
            for (bb, g) in gm.chunks_exact(c).enumerate() {
                for &r in self.active(net, bb) {
                    let dst = &mut g_w1[r as usize * c..][..c];
                    dst.iter_mut().zip(g).for_each(|(d, g)| *d += g);
                }
            }
        });
        drop(parts);
        // The shared encoding's gradient sums over nets in net order, whatever the thread count.
        let mut g_enc = g_enc_nets[..b * c].to_vec();
        for part in g_enc_nets.chunks_exact(b * c).skip(1) {
            g_enc.iter_mut().zip(part).for_each(|(a, p)| *a += p);
        }
        let mut g_ws = vec![0.0f32; c * n * c];
        for (net, block) in g_ws_nets.chunks_exact(c * c).enumerate() {
            for (i, row) in block.chunks_exact(c).enumerate() {
                g_ws[i * n * c + net * c..][..c].copy_from_slice(row);
            }
        }
        let dev = enc.device();
        Ok((
            Some(Tensor::from_vec(g_enc, (b, c), dev)?),
            Some(Tensor::from_vec(g_ws, (c, n * c), dev)?),
            Some(Tensor::from_vec(g_w1, (n, d1, c), dev)?),
        ))
    }
}

/// Runs `f(net)` for every net on candle's CPU worker pool: the threads candle's own element-wise
/// kernels run on (`CANDLE_NUM_THREADS`, else `RAYON_NUM_THREADS`; the calling thread alone in wasm).
/// Each net writes only its own outputs, so the results do not depend on the thread count.
fn for_each_net(n: usize, f: impl Fn(usize) + Sync) {
    candle_core::utils::barrier_pool().execute_chunked(n, |nets| nets.for_each(&f));
}

/// Locks one net's own output block (never contended: each block belongs to one net).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The elements of a CPU f32 tensor's storage in logical order (borrowed when contiguous).
fn cpu_f32<'a>(s: &'a Storage, l: &Layout) -> candle_core::Result<Cow<'a, [f32]>> {
    match s {
        Storage::Cpu(s) => read_f32(s, l, "adversar-critic-first-layer"),
        other => Err(candle_core::Error::Msg(format!(
            "critic first layer: {:?} tensors are not supported",
            other.device().location()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use candle_core::{Device, Var};

    use super::*;

    fn var(shape: &[usize], seed: f32) -> Var {
        let n: usize = shape.iter().product();
        let v: Vec<f32> = (0..n).map(|i| ((i as f32 + seed) * 0.37).sin()).collect();
        Var::from_tensor(&Tensor::from_vec(v, shape, &Device::Cpu).unwrap()).unwrap()
    }

    /// The same layer from candle's own ops: broadcast, one-hot matmul, add, ReLU.
    fn reference(enc: &Tensor, ws: &Tensor, w1: &Tensor, rows: &ActiveRows) -> Tensor {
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
        (onehot.matmul(w1).unwrap() + from_state).unwrap().relu().unwrap()
    }

    #[test]
    fn forward_and_gradients_match_the_same_layer_built_from_candle_ops() {
        let (n, b, c, d1, per) = (3, 5, 4, 7, 3);
        let enc = var(&[b, c], 0.0);
        let ws = var(&[c, n * c], 1.0);
        let w1 = var(&[n, d1, c], 2.0);
        let rows: Vec<u32> =
            (0..n * b * per).map(|i| if i % per == per - 1 { 6 } else { (i * 5 % 6) as u32 }).collect();
        let rows = ActiveRows { n_nets: n, batch: b, per, rows };
        let ours = first_layer(enc.as_tensor(), ws.as_tensor(), w1.as_tensor(), rows.clone()).unwrap();
        let want = reference(enc.as_tensor(), ws.as_tensor(), w1.as_tensor(), &rows);
        let flat = |t: &Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let close = |a: &[f32], b: &[f32], what: &str| {
            assert_eq!(a.len(), b.len());
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert!((x - y).abs() < 1e-5, "{what}[{i}]: {x} vs {y}");
            }
        };
        close(&flat(&ours), &flat(&want), "forward");
        // Weighted sum so every output element has its own gradient.
        let weights = var(&[n, b, c], 3.0);
        let loss = |h: &Tensor| (h * weights.as_tensor()).unwrap().sum_all().unwrap().backward().unwrap();
        let (g_ours, g_want) = (loss(&ours), loss(&want));
        for (v, what) in [(&enc, "enc"), (&ws, "w_state"), (&w1, "w1")] {
            let g = |s: &candle_core::backprop::GradStore| flat(s.get(v.as_tensor()).unwrap());
            close(&g(&g_ours), &g(&g_want), what);
        }
    }

    #[test]
    fn mismatched_operands_are_an_error_not_a_panic() {
        let rows = ActiveRows { n_nets: 2, batch: 3, per: 1, rows: vec![0; 6] };
        let err = first_layer(
            var(&[3, 4], 0.0).as_tensor(),
            var(&[4, 4], 0.0).as_tensor(),
            var(&[2, 2, 4], 0.0).as_tensor(),
            rows,
        )
        .unwrap_err();
        assert!(err.to_string().contains("state weight"), "{err}");
    }
}
