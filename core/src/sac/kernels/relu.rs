//! ReLU as a candle custom op with a one-pass backward.
//!
//! candle 0.11's own ReLU backward builds `(x >= 0)` as a u8 tensor, converts it to f32 and
//! multiplies: four passes and three allocations. This op does one pass each way. The gradient
//! is PyTorch's: 0 where the output is 0. No crate offers fused CPU element-wise kernels for
//! candle, hence these few lines by hand.

use candle_core::{CpuStorage, CustomOp1, CustomOp2, Layout, Shape, Tensor};

use super::tasks::read_f32;
use crate::Result;

/// `max(x, 0)`, with gradient `g * (y > 0)`.
pub fn relu(x: &Tensor) -> Result<Tensor> {
    Ok(x.apply_op1(Relu)?)
}

struct Relu;

impl CustomOp1 for Relu {
    fn name(&self) -> &'static str {
        "adversar-relu"
    }

    fn cpu_fwd(&self, storage: &CpuStorage, layout: &Layout) -> candle_core::Result<(CpuStorage, Shape)> {
        let x = read_f32(storage, layout, self.name())?;
        let out = x.iter().map(|v| v.max(0.0)).collect();
        Ok((CpuStorage::F32(out), layout.shape().clone()))
    }

    fn bwd(&self, _arg: &Tensor, res: &Tensor, grad_res: &Tensor) -> candle_core::Result<Option<Tensor>> {
        Ok(Some(grad_res.apply_op2_no_bwd(res, &MaskByPositive)?))
    }
}

/// `g * (y > 0)`: the backward of ReLU, given the gradient and the forward output.
struct MaskByPositive;

impl CustomOp2 for MaskByPositive {
    fn name(&self) -> &'static str {
        "adversar-relu-grad"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        same_shape(l1, l2, self.name())?;
        let g = read_f32(s1, l1, self.name())?;
        let y = read_f32(s2, l2, self.name())?;
        let out = g.iter().zip(y.iter()).map(|(&g, &y)| if y > 0.0 { g } else { 0.0 }).collect();
        Ok((CpuStorage::F32(out), l1.shape().clone()))
    }
}

fn same_shape(l1: &Layout, l2: &Layout, op: &'static str) -> candle_core::Result<()> {
    if l1.shape() == l2.shape() {
        Ok(())
    } else {
        Err(candle_core::Error::ShapeMismatchBinaryOp { lhs: l1.shape().clone(), rhs: l2.shape().clone(), op })
    }
}

#[cfg(test)]
mod tests {
    use candle_core::{Device, Var};

    use super::*;

    fn t(v: &[f32], shape: (usize, usize)) -> Tensor {
        Tensor::from_slice(v, shape, &Device::Cpu).unwrap()
    }

    #[test]
    fn relu_forward_and_gradient_match_the_definition() {
        let x = Var::from_tensor(&t(&[-2.0, -0.0, 0.5, 3.0, 0.0, -1.0], (2, 3))).unwrap();
        let y = relu(x.as_tensor()).unwrap();
        assert_eq!(y.flatten_all().unwrap().to_vec1::<f32>().unwrap(), [0.0, 0.0, 0.5, 3.0, 0.0, 0.0]);
        let w = t(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], (2, 3));
        let grads = (y * &w).unwrap().sum_all().unwrap().backward().unwrap();
        let g = grads.get(x.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        // PyTorch's rule: zero gradient where the input is <= 0.
        assert_eq!(g, [0.0, 0.0, 3.0, 4.0, 0.0, 0.0]);
    }
}
