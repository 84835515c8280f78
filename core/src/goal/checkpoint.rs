//! Checkpoints of the goal trainer as named byte blobs, as the other trainers': its settings,
//! counters and streams as JSON, the networks with Adam's moments as safetensors. A batch is whole
//! episodes, so between two updates nothing else is in flight; restoring one continues the run
//! bit for bit.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::ppo::{GoalTrainer, PpoConfig};
use crate::env::RngState;
use crate::train::Distribution;
use crate::train::checkpoint::{Learner, checkpoint_file, read_state};
use crate::{Error, Result};

/// Version of the goal checkpoint layout.
pub const GOAL_CHECKPOINT_VERSION: u32 = 1;
const TRAINER: &str = Learner::Goal.state_file();
const NETS: &str = "goal_nets.safetensors";
const ADAM: &str = "adam";

#[derive(Debug, Serialize, Deserialize)]
struct TrainerState {
    version: u32,
    cfg: PpoConfig,
    dist: Distribution,
    seed: u64,
    global_step: u64,
    updates: u64,
    rng: RngState,
    act_rng: RngState,
}

fn weights_err(e: impl std::fmt::Display) -> Error {
    Error::Weights(format!("{NETS}: {e}"))
}

impl GoalTrainer {
    /// Every file of a checkpoint, `(name, bytes)`.
    pub fn checkpoint(&self) -> Result<Vec<(String, Vec<u8>)>> {
        let state = TrainerState {
            version: GOAL_CHECKPOINT_VERSION,
            cfg: self.cfg.clone(),
            dist: self.dist.clone(),
            seed: self.seed,
            global_step: self.global_step,
            updates: self.updates,
            rng: RngState::of(&self.rng),
            act_rng: RngState::of(&self.act_rng),
        };
        let json = serde_json::to_vec(&state).map_err(|e| Error::Weights(format!("{TRAINER}: {e}")))?;
        let mut tensors = self.net.tensors();
        let mut meta = HashMap::new();
        self.adam.push_state(ADAM, &mut tensors, &mut meta);
        let nets = safetensors::serialize(tensors, Some(meta)).map_err(weights_err)?;
        Ok(vec![(TRAINER.to_owned(), json), (NETS.to_owned(), nets)])
    }

    /// A trainer continuing from [`GoalTrainer::checkpoint`]'s files; another learner's checkpoint
    /// is refused, naming both.
    pub fn resume(files: &[(String, Vec<u8>)]) -> Result<Self> {
        Learner::Goal.expect(files)?;
        let state: TrainerState = read_state(files, TRAINER, |s: &TrainerState| s.version, GOAL_CHECKPOINT_VERSION)?;
        let bytes = checkpoint_file(files, NETS)?;
        let (_, header) = safetensors::SafeTensors::read_metadata(bytes).map_err(weights_err)?;
        let meta = header.metadata().clone().unwrap_or_default();
        let tensors = candle_core::safetensors::load_buffer(bytes, &candle_core::Device::Cpu).map_err(weights_err)?;
        // A fresh trainer of the same settings has the shapes; every value is then replaced.
        let mut t = GoalTrainer::new(state.cfg, state.dist, state.seed)?;
        t.net.set_tensors(&tensors)?;
        t.adam.load_state(ADAM, &tensors, &meta)?;
        t.global_step = state.global_step;
        t.updates = state.updates;
        t.rng = state.rng.restore();
        t.act_rng = state.act_rng.restore();
        Ok(t)
    }
}
