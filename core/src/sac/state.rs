//! Saving and restoring a learner exactly (weights, targets, optimizer moments, counters) and the
//! replay buffer, as safetensors bytes, so interrupted training resumes bit for bit.

use std::collections::HashMap;

use candle_core::{Device, Tensor, Var};
use safetensors::tensor::{Dtype, TensorView};

use super::adam::Adam;
use super::buffer::ReplayBuffer;
use super::team::Team;
use crate::{Error, Result};

fn weights_err(e: impl std::fmt::Display) -> Error {
    Error::Weights(e.to_string())
}

pub(crate) fn meta_get<T: std::str::FromStr>(meta: &HashMap<String, String>, key: &str) -> Result<T> {
    meta.get(key)
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| Error::Weights(format!("checkpoint metadata `{key}` missing or malformed")))
}

/// The tensor of `loaded` for each `(name, like)`, once every one is there with `like`'s shape and
/// dtype: a caller that sets them afterwards changes all or nothing.
fn fitting<'a>(loaded: &'a HashMap<String, Tensor>, wanted: &[(String, &Tensor)]) -> Result<Vec<&'a Tensor>> {
    wanted
        .iter()
        .map(|(name, like)| {
            let t = loaded.get(name).ok_or_else(|| Error::Weights(format!("missing tensor `{name}`")))?;
            if t.dims() != like.dims() || t.dtype() != like.dtype() {
                return Err(Error::Weights(format!(
                    "tensor `{name}`: expected {:?} {:?}, the file has {:?} {:?}",
                    like.dtype(),
                    like.dims(),
                    t.dtype(),
                    t.dims()
                )));
            }
            Ok(t)
        })
        .collect()
}

/// Sets each named variable to its tensor in `loaded`, or none of them unless all fit.
fn set_all(vars: &[(String, &Var)], loaded: &HashMap<String, Tensor>) -> Result<()> {
    let wanted: Vec<(String, &Tensor)> = vars.iter().map(|(n, v)| (n.clone(), v.as_tensor())).collect();
    for ((_, var), t) in vars.iter().zip(fitting(loaded, &wanted)?) {
        var.set(t)?;
    }
    Ok(())
}

impl Adam {
    pub(crate) fn push_state(&self, prefix: &str, out: &mut Vec<(String, Tensor)>, meta: &mut HashMap<String, String>) {
        meta.insert(format!("{prefix}.t"), self.t.to_string());
        for (i, (m, v)) in self.m.iter().zip(&self.v).enumerate() {
            out.push((format!("{prefix}.m.{i}"), m.clone()));
            out.push((format!("{prefix}.v.{i}"), v.clone()));
        }
    }

    pub(crate) fn load_state(
        &mut self,
        prefix: &str,
        t: &HashMap<String, Tensor>,
        meta: &HashMap<String, String>,
    ) -> Result<()> {
        let named = |kind: &str, like: &[Tensor]| -> Result<Vec<Tensor>> {
            let wanted: Vec<(String, &Tensor)> =
                like.iter().enumerate().map(|(i, x)| (format!("{prefix}.{kind}.{i}"), x)).collect();
            Ok(fitting(t, &wanted)?.into_iter().cloned().collect())
        };
        let (m, v) = (named("m", &self.m)?, named("v", &self.v)?);
        self.t = meta_get(meta, &format!("{prefix}.t"))?;
        self.m = m;
        self.v = v;
        Ok(())
    }
}

impl Team {
    /// All weights as safetensors bytes (optimizer moments are not saved).
    pub fn to_safetensors(&self) -> Result<Vec<u8>> {
        let tensors: Vec<(String, Tensor)> =
            self.named_vars().into_iter().map(|(n, v)| (n, v.as_tensor().clone())).collect();
        safetensors::serialize(tensors, None).map_err(weights_err)
    }

    /// Loads weights saved by [`Team::to_safetensors`]; nothing changes unless every tensor fits.
    pub fn load_safetensors(&mut self, bytes: &[u8]) -> Result<()> {
        let loaded = candle_core::safetensors::load_buffer(bytes, &Device::Cpu).map_err(weights_err)?;
        set_all(&self.named_vars(), &loaded)
    }

    /// Everything this learner needs to continue exactly: weights, targets, Adam moments, counters.
    pub fn state_to_safetensors(&self) -> Result<Vec<u8>> {
        let mut tensors: Vec<(String, Tensor)> =
            self.named_vars().into_iter().map(|(n, v)| (n, v.as_tensor().clone())).collect();
        let mut meta = HashMap::new();
        self.q_optimizer.push_state("adam_q", &mut tensors, &mut meta);
        self.policy_optimizer.push_state("adam_pi", &mut tensors, &mut meta);
        meta.insert("n_updates".into(), self.n_updates.to_string());
        // A learned alpha is state too, written bit for bit.
        meta.insert("alpha_bits".into(), self.cfg.alpha.to_bits().to_string());
        safetensors::serialize(tensors, Some(meta)).map_err(weights_err)
    }

    /// Restores [`Team::state_to_safetensors`]; on any mismatch nothing is changed.
    pub fn load_state_safetensors(&mut self, bytes: &[u8]) -> Result<()> {
        let (_, header) = safetensors::SafeTensors::read_metadata(bytes).map_err(weights_err)?;
        let meta = header.metadata().clone().unwrap_or_default();
        let tensors = candle_core::safetensors::load_buffer(bytes, &Device::Cpu).map_err(weights_err)?;
        let mut q = self.q_optimizer.clone();
        let mut pi = self.policy_optimizer.clone();
        q.load_state("adam_q", &tensors, &meta)?;
        pi.load_state("adam_pi", &tensors, &meta)?;
        let n_updates = meta_get(&meta, "n_updates")?;
        // A state written before alpha could be learned has none: its alpha is the settings'.
        let alpha = match meta.get("alpha_bits") {
            Some(_) => Some(f64::from_bits(meta_get(&meta, "alpha_bits")?)),
            None => None,
        };
        set_all(&self.named_vars(), &tensors)?;
        self.q_optimizer = q;
        self.policy_optimizer = pi;
        self.n_updates = n_updates;
        if let Some(alpha) = alpha {
            self.cfg.alpha = alpha;
        }
        Ok(())
    }

    /// The policy weights only, under `prefix.` (what a trained policy file holds).
    pub fn policy_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        self.policy.named_vars().into_iter().map(|(n, v)| (format!("{prefix}.{n}"), v.as_tensor().clone())).collect()
    }

    /// Loads policy weights saved by [`Team::policy_tensors`] (targets get the same values).
    pub fn load_policy_tensors(&mut self, prefix: &str, tensors: &HashMap<String, Tensor>) -> Result<()> {
        let vars: Vec<(String, &Var)> =
            self.policy.named_vars().into_iter().map(|(n, v)| (format!("{prefix}.{n}"), v)).collect();
        set_all(&vars, tensors)?;
        let src = self.policy.named_vars();
        for ((_, dst), (_, s)) in self.policy_target.named_vars().into_iter().zip(src) {
            dst.set(s.as_tensor())?;
        }
        Ok(())
    }
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn bytes_f32(b: &[u8]) -> Vec<f32> {
    b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
}

impl ReplayBuffer {
    /// The filled part of the buffer and its ring position as safetensors bytes.
    pub fn to_safetensors(&self) -> Result<Vec<u8>> {
        let n = self.len;
        let (s, o, a) = (self.state_dim, self.obs_dim, self.n_agents);
        let pos: Vec<u16> = self.next_pos[..n * a].iter().flatten().copied().collect();
        let plain = |p: &super::packed::PackedF32, len: usize| {
            let mut v = vec![0.0; len];
            p.read(0, &mut v);
            f32_bytes(&v)
        };
        let owned: Vec<(&str, Dtype, Vec<usize>, Vec<u8>)> = vec![
            ("state", Dtype::F32, vec![n, s], plain(&self.state, n * s)),
            ("next_state", Dtype::F32, vec![n, s], plain(&self.next_state, n * s)),
            ("obs", Dtype::F32, vec![n, a * o], plain(&self.obs, n * a * o)),
            ("next_obs", Dtype::F32, vec![n, a * o], plain(&self.next_obs, n * a * o)),
            ("actions", Dtype::U8, vec![n, a], self.actions[..n * a].to_vec()),
            ("coop_reward", Dtype::F32, vec![n], f32_bytes(&self.coop_reward[..n])),
            ("adv_reward", Dtype::F32, vec![n], f32_bytes(&self.adv_reward[..n])),
            ("done", Dtype::U8, vec![n], self.done[..n].to_vec()),
            ("next_pos", Dtype::U16, vec![n, a, 2], pos.iter().flat_map(|x| x.to_le_bytes()).collect()),
            ("env", Dtype::U16, vec![n], self.env[..n].iter().flat_map(|x| x.to_le_bytes()).collect()),
        ];
        let views = owned
            .iter()
            .map(|(name, dt, shape, data)| Ok((*name, TensorView::new(*dt, shape.clone(), data).map_err(weights_err)?)))
            .collect::<Result<Vec<_>>>()?;
        let mut meta = HashMap::new();
        meta.insert("len".to_owned(), n.to_string());
        meta.insert("next".to_owned(), self.next.to_string());
        meta.insert("capacity".to_owned(), self.capacity.to_string());
        safetensors::serialize(views, Some(meta)).map_err(weights_err)
    }

    /// Restores [`ReplayBuffer::to_safetensors`] into a buffer of the same sizes.
    pub fn load_safetensors(&mut self, bytes: &[u8]) -> Result<()> {
        let st = safetensors::SafeTensors::deserialize(bytes).map_err(weights_err)?;
        let (_, header) = safetensors::SafeTensors::read_metadata(bytes).map_err(weights_err)?;
        let meta = header.metadata().clone().unwrap_or_default();
        let (n, next, capacity): (usize, usize, usize) =
            (meta_get(&meta, "len")?, meta_get(&meta, "next")?, meta_get(&meta, "capacity")?);
        if capacity != self.capacity || n > capacity || next >= capacity.max(1) {
            return Err(Error::Weights(format!("buffer of capacity {capacity} cannot fill one of {}", self.capacity)));
        }
        let (s, o, a) = (self.state_dim, self.obs_dim, self.n_agents);
        let get = |name: &str, len: usize| -> Result<Vec<u8>> {
            let t = st.tensor(name).map_err(weights_err)?;
            if t.data().len() != len {
                return Err(Error::Weights(format!(
                    "buffer tensor `{name}` has {} bytes, expected {len}",
                    t.data().len()
                )));
            }
            Ok(t.data().to_vec())
        };
        let state = bytes_f32(&get("state", 4 * n * s)?);
        let next_state = bytes_f32(&get("next_state", 4 * n * s)?);
        let obs = bytes_f32(&get("obs", 4 * n * a * o)?);
        let next_obs = bytes_f32(&get("next_obs", 4 * n * a * o)?);
        let actions = get("actions", n * a)?;
        let coop_reward = bytes_f32(&get("coop_reward", 4 * n)?);
        let adv_reward = bytes_f32(&get("adv_reward", 4 * n)?);
        let done = get("done", n)?;
        let pos = get("next_pos", 4 * n * a)?;
        let env = get("env", 2 * n)?;
        self.state.write(0, &state);
        self.next_state.write(0, &next_state);
        self.obs.write(0, &obs);
        self.next_obs.write(0, &next_obs);
        self.actions[..n * a].copy_from_slice(&actions);
        self.coop_reward[..n].copy_from_slice(&coop_reward);
        self.adv_reward[..n].copy_from_slice(&adv_reward);
        self.done[..n].copy_from_slice(&done);
        for (i, c) in pos.chunks_exact(4).enumerate() {
            self.next_pos[i] = [u16::from_le_bytes([c[0], c[1]]), u16::from_le_bytes([c[2], c[3]])];
        }
        for (i, c) in env.chunks_exact(2).enumerate() {
            self.env[i] = u16::from_le_bytes([c[0], c[1]]);
        }
        self.len = n;
        self.next = next;
        Ok(())
    }
}
