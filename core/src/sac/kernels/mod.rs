//! The hand-written candle custom ops under the networks: the critic's shared encoder as one op,
//! every critic net after it as another, every agent's policy as a third, the checked gemm
//! wrapper they call and the task pool they share.
//!
//! Crate-private: the networks ([`super::critic`], [`super::policy`]) build these ops' input
//! formats themselves, so nothing above them knows how a kernel lays out its operands.

mod critic_nets;
mod encoder;
#[cfg(any(test, all(target_arch = "wasm32", target_feature = "relaxed-simd")))]
mod fused;
mod gemm;
mod policy_nets;
mod tasks;
mod view;

pub(crate) use critic_nets::{ActiveRows, critic_nets};
pub(crate) use encoder::encoder;
#[cfg(feature = "bench")]
pub(crate) use gemm::matmul;
pub(crate) use gemm::matmul_new;
#[cfg(feature = "bench")]
pub(crate) use gemm::recording;
pub(crate) use policy_nets::{PolicyDims, policy_nets};
pub use tasks::{TaskPool, lend_task_pool};
pub(crate) use tasks::{cpu_f32, for_each_task, lock};
pub(crate) use view::View;

/// A variable of `shape` holding a fixed smooth pattern (`sin` of the index, shifted by `seed`),
/// for the kernels' tests.
#[cfg(test)]
fn test_var(shape: &[usize], seed: f32) -> candle_core::Var {
    let n: usize = shape.iter().product();
    let v: Vec<f32> = (0..n).map(|i| ((i as f32 + seed) * 0.37).sin()).collect();
    candle_core::Var::from_tensor(&candle_core::Tensor::from_vec(v, shape, &candle_core::Device::Cpu).unwrap()).unwrap()
}

/// Asserts that two tensors hold the same values up to f32 rounding, naming the first that
/// differs.
#[cfg(test)]
fn assert_close(x: &candle_core::Tensor, y: &candle_core::Tensor, what: &str) {
    let flat = |t: &candle_core::Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    let (x, y) = (flat(x), flat(y));
    assert_eq!(x.len(), y.len(), "{what}");
    for (i, (x, y)) in x.iter().zip(&y).enumerate() {
        assert!((x - y).abs() <= 1e-5 * (1.0 + y.abs()), "{what}[{i}]: {x} vs {y}");
    }
}
