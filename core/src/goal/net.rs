//! The goal searcher's two networks: an actor that scores every candidate with one shared set of
//! weights, after pooling over all of them, and a critic over the team's state that training alone
//! reads (it knows where the targets are: a privileged critic, never used to act).
//!
//! Actor, per candidate `c` of a decision: `h_c = relu(W0 x_c)`, `g = mean_c h_c`,
//! `logit_c = W2 relu(W1 [h_c, g])`; candidates a decision lacks are masked. So the same weights
//! score any number of candidates, on maps and teams of any size.

use std::collections::HashMap;

use candle_core::{D, DType, Device, Tensor, Var};

use super::candidates::{FEATURES, READS};
use crate::rng::Rng;
use crate::sac::init::torch_uniform;
use crate::{Error, Result};

/// Hidden width of both networks.
pub const HIDDEN: usize = 64;
/// Numbers of the critic's state.
pub const STATE: usize = 12;
/// What a masked-out candidate's logit is pushed down by.
const MASKED: f64 = 1e9;

/// One linear layer, weight stored `[in, out]`.
#[derive(Debug)]
struct Layer {
    w: Var,
    b: Var,
}

impl Layer {
    fn new(fan_in: usize, fan_out: usize, rng: &mut Rng) -> Result<Self> {
        Ok(Self { w: torch_uniform(&[fan_in, fan_out], fan_in, rng)?, b: torch_uniform(&[fan_out], fan_in, rng)? })
    }

    /// `x [.., in] -> [.., out]`.
    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let dims = x.dims().to_vec();
        let (inner, rows) = (dims[dims.len() - 1], x.elem_count() / dims[dims.len() - 1]);
        let y = x.reshape((rows, inner))?.matmul(self.w.as_tensor())?.broadcast_add(self.b.as_tensor())?;
        let mut out = dims;
        *out.last_mut().unwrap_or(&mut 0) = self.w.dim(1)?;
        Ok(y.reshape(out)?)
    }
}

/// The actor and the critic.
#[derive(Debug)]
pub struct GoalNet {
    /// Features the actor reads: one of [`READS`].
    inputs: usize,
    actor: [Layer; 3],
    critic: [Layer; 3],
}

/// The names of the actor's tensors in a weights file, in order.
const ACTOR: [&str; 3] = ["actor.0", "actor.1", "actor.2"];
const CRITIC: [&str; 3] = ["critic.0", "critic.1", "critic.2"];

impl GoalNet {
    /// Fresh networks reading the first `inputs` features of each candidate (one of [`READS`]),
    /// PyTorch's default initialisation from `rng`.
    pub fn new(inputs: usize, rng: &mut Rng) -> Result<Self> {
        if !READS.contains(&inputs) {
            return Err(Error::Config {
                field: "features",
                reason: format!("a goal network reads {READS:?} features, not {inputs}"),
            });
        }
        let actor =
            [Layer::new(inputs, HIDDEN, rng)?, Layer::new(2 * HIDDEN, HIDDEN, rng)?, Layer::new(HIDDEN, 1, rng)?];
        let critic = [Layer::new(STATE, HIDDEN, rng)?, Layer::new(HIDDEN, HIDDEN, rng)?, Layer::new(HIDDEN, 1, rng)?];
        Ok(Self { inputs, actor, critic })
    }

    /// The features of a candidate the actor reads (the first ones of [`FEATURES`]).
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// The actor's variables, then the critic's.
    pub fn vars(&self) -> Vec<&Var> {
        self.actor.iter().chain(&self.critic).flat_map(|l| [&l.w, &l.b]).collect()
    }

    /// The actor's log-probabilities `[B, K]` of `x [B, K, inputs]` with `mask [B, K]` (1 for a
    /// candidate, 0 for padding): every row sums to 1 over its candidates.
    pub fn log_probs(&self, x: &Tensor, mask: &Tensor) -> Result<Tensor> {
        let h = self.actor[0].forward(x)?.relu()?;
        let m = mask.unsqueeze(2)?;
        let count = mask.sum_keepdim(1)?.clamp(1.0, f64::INFINITY)?.unsqueeze(2)?;
        let pooled = (h.broadcast_mul(&m)?.sum_keepdim(1)?.broadcast_div(&count))?;
        let g = pooled.broadcast_as(h.shape())?;
        let h = self.actor[1].forward(&Tensor::cat(&[&h, &g], 2)?)?.relu()?;
        let logits = self.actor[2].forward(&h)?.squeeze(2)?;
        let logits = (logits + ((mask - 1.0)? * MASKED)?)?;
        Ok(candle_nn::ops::log_softmax(&logits, D::Minus1)?)
    }

    /// The critic's values `[B]` of states `[B, STATE]`.
    pub fn values(&self, s: &Tensor) -> Result<Tensor> {
        let h = self.critic[0].forward(s)?.relu()?;
        let h = self.critic[1].forward(&h)?.relu()?;
        Ok(self.critic[2].forward(&h)?.squeeze(1)?)
    }

    /// The probabilities of one decision's candidates, given as rows of features.
    pub fn probs(&self, features: &[[f32; FEATURES]]) -> Result<Vec<f32>> {
        if features.is_empty() {
            return Ok(Vec::new());
        }
        let flat: Vec<f32> = features.iter().flat_map(|f| f[..self.inputs].iter().copied()).collect();
        let x = Tensor::from_vec(flat, (1, features.len(), self.inputs), &Device::Cpu)?;
        let mask = Tensor::ones((1, features.len()), DType::F32, &Device::Cpu)?;
        Ok(self.log_probs(&x, &mask)?.exp()?.flatten_all()?.to_vec1()?)
    }

    /// One state's value.
    pub fn value(&self, state: &[f32; STATE]) -> Result<f32> {
        let s = Tensor::from_slice(state, (1, STATE), &Device::Cpu)?;
        Ok(self.values(&s)?.to_vec1::<f32>()?[0])
    }

    /// Every tensor by name, actor and critic.
    pub fn tensors(&self) -> Vec<(String, Tensor)> {
        let names = ACTOR.iter().zip(&self.actor).chain(CRITIC.iter().zip(&self.critic));
        names
            .flat_map(|(n, l)| {
                [(format!("{n}.weight"), l.w.as_tensor().clone()), (format!("{n}.bias"), l.b.as_tensor().clone())]
            })
            .collect()
    }

    /// Both networks as safetensors bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        safetensors::serialize(self.tensors(), None).map_err(|e| Error::Weights(e.to_string()))
    }

    /// Networks from [`GoalNet::to_bytes`]' bytes; a file of other tensors or shapes is refused,
    /// naming the tensor.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let tensors: HashMap<String, Tensor> = candle_core::safetensors::load_buffer(bytes, &Device::Cpu)
            .map_err(|e| Error::Weights(format!("goal policy: not a readable safetensors file ({e})")))?;
        let inputs = tensors
            .get("actor.0.weight")
            .and_then(|t| t.dims().first().copied())
            .ok_or_else(|| Error::Weights("goal policy: no tensor `actor.0.weight`".into()))?;
        let net = Self::new(inputs, &mut crate::rng::stream(0, 0)).map_err(|_| {
            Error::Weights(format!(
                "goal policy: tensor `actor.0.weight` reads {inputs} features, this version's {READS:?}"
            ))
        })?;
        net.set_tensors(&tensors)?;
        Ok(net)
    }

    /// Sets every weight to its tensor in `tensors`; a missing tensor or another shape is refused,
    /// naming it.
    pub fn set_tensors(&self, tensors: &HashMap<String, Tensor>) -> Result<()> {
        let net = self;
        let names = ACTOR.iter().zip(&net.actor).chain(CRITIC.iter().zip(&net.critic));
        for (n, l) in names {
            for (part, var) in [("weight", &l.w), ("bias", &l.b)] {
                let name = format!("{n}.{part}");
                let t = tensors.get(&name).ok_or_else(|| Error::Weights(format!("goal policy: no tensor `{name}`")))?;
                if t.dims() != var.dims() {
                    return Err(Error::Weights(format!(
                        "goal policy: tensor `{name}` is {:?}, this version's is {:?}",
                        t.dims(),
                        var.dims()
                    )));
                }
                var.set(&t.to_dtype(DType::F32)?)?;
            }
        }
        Ok(())
    }
}
