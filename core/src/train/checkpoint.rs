//! Checkpoints as named byte blobs (the front end writes them atomically): the trainer's
//! counters, streams, environments and statistics as JSON, each team's full learner state and the
//! replay buffer as safetensors. Restoring one continues the run bit for bit.

use serde::{Deserialize, Serialize};

use super::config::TrainConfig;
use super::relabel::Intrinsic;
use super::trainer::Trainer;
use crate::env::{EnvSnapshot, RngState};
use crate::map::Map;
use crate::sac::HeadSelector;
use crate::scenario::ScenarioFile;
use crate::{Error, Result};

/// Version of the checkpoint layout.
pub const CHECKPOINT_VERSION: u32 = 1;
const TRAINER: &str = "trainer.json";
const COOP: &str = "coop.safetensors";
const ADVERSARY: &str = "adversary.safetensors";
const BUFFER: &str = "buffer.safetensors";

#[derive(Debug, Serialize, Deserialize)]
struct TrainerState {
    version: u32,
    cfg: TrainConfig,
    scenario: ScenarioFile,
    /// The environments' maps as text when they differ from the scenario's (map-general training).
    #[serde(default)]
    maps: Vec<String>,
    seed: u64,
    head: usize,
    global_step: u64,
    n_cycles: u64,
    since_update: u64,
    active: Vec<bool>,
    coop_return: Vec<f32>,
    adv_return: Vec<f32>,
    discounted: Vec<f32>,
    discount: Vec<f32>,
    selector: HeadSelector,
    intrinsic: Intrinsic,
    rng: RngState,
    envs: Vec<EnvSnapshot>,
    counts: Vec<u32>,
}

impl Trainer {
    /// Every file of a checkpoint, `(name, bytes)`.
    pub fn checkpoint(&self) -> Result<Vec<(String, Vec<u8>)>> {
        let state = TrainerState {
            version: CHECKPOINT_VERSION,
            cfg: self.cfg.clone(),
            scenario: self.scenario.to_file(),
            maps: self.maps.iter().map(Map::to_text).collect(),
            seed: self.scenario.seed,
            head: self.head,
            global_step: self.global_step,
            n_cycles: self.n_cycles,
            since_update: self.since_update,
            active: self.active.clone(),
            coop_return: self.coop_return.clone(),
            adv_return: self.adv_return.clone(),
            discounted: self.discounted.clone(),
            discount: self.discount.clone(),
            selector: self.selector.clone(),
            intrinsic: self.intrinsic.clone(),
            rng: RngState::of(&self.rng),
            envs: self.venv.envs().iter().map(|e| e.snapshot()).collect(),
            counts: self.venv.all_counts().to_vec(),
        };
        let json = serde_json::to_vec(&state).map_err(|e| Error::Weights(format!("{TRAINER}: {e}")))?;
        let mut files = vec![(TRAINER.to_owned(), json), (COOP.to_owned(), self.coop.state_to_safetensors()?)];
        if let Some(adv) = &self.adv {
            files.push((ADVERSARY.to_owned(), adv.state_to_safetensors()?));
        }
        files.push((BUFFER.to_owned(), self.buffer.to_safetensors()?));
        Ok(files)
    }

    /// A trainer continuing from [`Trainer::checkpoint`]'s files.
    pub fn resume(files: &[(String, Vec<u8>)]) -> Result<Self> {
        Learner::Case.expect(files)?;
        let file = |name: &str| checkpoint_file(files, name);
        let state: TrainerState = read_state(files, TRAINER, |s: &TrainerState| s.version, CHECKPOINT_VERSION)?;
        let map_text = state.scenario.map_inline.clone().unwrap_or_default();
        let map = Map::parse(&map_text).map_err(Error::Map)?;
        let scenario = state.scenario.build("checkpoint", map)?;
        let maps = state.maps.iter().map(|text| Map::parse(text).map_err(Error::Map)).collect::<Result<Vec<_>>>()?;
        let mut t = Trainer::on_maps(state.cfg, scenario, maps, state.seed)?;
        t.coop.load_state_safetensors(file(COOP)?)?;
        if let Some(adv) = &mut t.adv {
            adv.load_state_safetensors(file(ADVERSARY)?)?;
        }
        t.buffer.load_safetensors(file(BUFFER)?)?;
        t.venv.restore(&state.envs, state.counts)?;
        t.head = state.head;
        t.global_step = state.global_step;
        t.n_cycles = state.n_cycles;
        t.since_update = state.since_update;
        t.active = state.active;
        t.coop_return = state.coop_return;
        t.adv_return = state.adv_return;
        t.discounted = state.discounted;
        t.discount = state.discount;
        t.selector = state.selector;
        t.intrinsic = state.intrinsic;
        t.rng = state.rng.restore();
        Ok(t)
    }
}

/// The learners that write checkpoints, each known by the state file it writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Learner {
    /// The paper's trainer (`adversar train`).
    Case,
    /// The shared searcher's SAC (`adversar shared train`).
    Shared,
    /// The goal searcher's PPO (`adversar goal train`).
    Goal,
}

impl Learner {
    const ALL: [Learner; 3] = [Learner::Case, Learner::Shared, Learner::Goal];

    /// The learner in words, with the command that trains it.
    pub fn name(self) -> &'static str {
        match self {
            Learner::Case => "the case trainer's multi-head SAC (adversar train)",
            Learner::Shared => "the shared searcher's SAC (adversar shared train)",
            Learner::Goal => "the goal searcher's PPO (adversar goal train)",
        }
    }

    /// The JSON state file that its checkpoints hold.
    pub(crate) const fn state_file(self) -> &'static str {
        match self {
            Learner::Case => TRAINER,
            Learner::Shared => "shared_trainer.json",
            Learner::Goal => "goal_trainer.json",
        }
    }

    /// Which learner wrote `files`, if any of them did.
    pub fn of(files: &[(String, Vec<u8>)]) -> Option<Self> {
        Self::ALL.into_iter().find(|l| files.iter().any(|(n, _)| n == l.state_file()))
    }

    /// Refuses a checkpoint that another learner wrote, naming both.
    pub fn expect(self, files: &[(String, Vec<u8>)]) -> Result<()> {
        match Self::of(files) {
            Some(found) if found != self => Err(Error::Weights(format!(
                "the checkpoint was written by {}, not by {}: resume it with the command that wrote it",
                found.name(),
                self.name()
            ))),
            _ => Ok(()),
        }
    }
}

/// The bytes of the checkpoint file `name`.
pub(crate) fn checkpoint_file<'a>(files: &'a [(String, Vec<u8>)], name: &str) -> Result<&'a [u8]> {
    files
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, b)| b.as_slice())
        .ok_or_else(|| Error::Weights(format!("checkpoint has no `{name}`")))
}

/// The JSON state in checkpoint file `name`, refused unless `version_of` it is `version`.
pub(crate) fn read_state<T: serde::de::DeserializeOwned>(
    files: &[(String, Vec<u8>)],
    name: &str,
    version_of: impl Fn(&T) -> u32,
    version: u32,
) -> Result<T> {
    let state: T =
        serde_json::from_slice(checkpoint_file(files, name)?).map_err(|e| Error::Weights(format!("{name}: {e}")))?;
    let found = version_of(&state);
    if found != version {
        return Err(Error::Weights(format!("{name}: checkpoint version {found} but this build reads {version}")));
    }
    Ok(state)
}
