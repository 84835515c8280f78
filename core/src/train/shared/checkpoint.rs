//! Checkpoints of the shared trainer as named byte blobs, as the case trainer's: the counters,
//! streams, every slot's scenario, episode and teacher memory as JSON, both learners' full state
//! and both replay buffers as safetensors, the teachers' labels as bytes. Restoring one continues
//! the run bit for bit.

use serde::{Deserialize, Serialize};

use super::{SharedTrainer, Slot, Teaching};
use crate::baseline::PolicyMemory;
use crate::env::{Env, EnvSnapshot, RngState};
use crate::map::Map;
use crate::scenario::ScenarioFile;
use crate::train::checkpoint::{Learner, checkpoint_file, read_state};
use crate::train::config::TrainConfig;
use crate::train::distribution::Distribution;
use crate::train::teacher::{Kickstart, Labels};
use crate::{Error, Result};

/// Version of the shared checkpoint layout: 2 since adversaries read their pursuit where they read
/// a territory before, so a buffer of version 1 holds observations the adversary no longer gets.
pub const SHARED_CHECKPOINT_VERSION: u32 = 2;
const TRAINER: &str = Learner::Shared.state_file();
const SEARCHER: &str = "searcher.safetensors";
const ADVERSARY: &str = "adversary.safetensors";
const SEARCHER_BUFFER: &str = "searcher_buffer.safetensors";
const ADVERSARY_BUFFER: &str = "adversary_buffer.safetensors";
const LABELS: &str = "labels.bin";
const ADVERSARY_LABELS: &str = "adversary_labels.bin";

#[derive(Debug, Serialize, Deserialize)]
struct SlotState {
    /// The episode's scenario, its map inline.
    scenario: ScenarioFile,
    env: EnvSnapshot,
    coop_return: f32,
    adv_return: f32,
    /// The teacher's memory of this episode, when kickstarting.
    teacher: Option<PolicyMemory>,
    taught: bool,
    /// The adversary's teacher's memory, when kickstarting the adversary.
    #[serde(default)]
    adversary_teacher: Option<PolicyMemory>,
    #[serde(default)]
    adversary_taught: bool,
}

#[derive(Debug, Serialize, Deserialize)]
struct TrainerState {
    version: u32,
    cfg: TrainConfig,
    dist: Distribution,
    seed: u64,
    global_step: u64,
    since_update: u64,
    episodes: u64,
    draws: RngState,
    rng: RngState,
    slots: Vec<SlotState>,
    /// The kickstart and its stream (its labels are in [`LABELS`]).
    kickstart: Option<(Kickstart, RngState)>,
    /// The adversary's kickstart and its stream (its labels are in [`ADVERSARY_LABELS`]).
    #[serde(default)]
    adversary_kickstart: Option<(Kickstart, RngState)>,
    #[serde(default)]
    adversary_terminal: bool,
    #[serde(default)]
    searcher_step_cost: f32,
}

impl SharedTrainer {
    /// Every file of a checkpoint, `(name, bytes)`.
    pub fn checkpoint(&self) -> Result<Vec<(String, Vec<u8>)>> {
        let slots = self
            .slots
            .iter()
            .map(|s| SlotState {
                scenario: s.scenario.to_file(),
                env: s.env.snapshot(),
                coop_return: s.coop_return,
                adv_return: s.adv_return,
                teacher: s.teaching[0].teacher.as_ref().map(|t| t.memory()),
                taught: s.teaching[0].plays,
                adversary_teacher: s.teaching[1].teacher.as_ref().map(|t| t.memory()),
                adversary_taught: s.teaching[1].plays,
            })
            .collect();
        let state = TrainerState {
            version: SHARED_CHECKPOINT_VERSION,
            cfg: self.cfg.clone(),
            dist: self.dist.clone(),
            seed: self.seed,
            global_step: self.global_step,
            since_update: self.since_update,
            episodes: self.episodes,
            draws: RngState::of(&self.draws),
            rng: RngState::of(&self.rng),
            slots,
            kickstart: self.sides[0].kickstart.as_ref().map(|(k, _, rng)| (k.clone(), RngState::of(rng))),
            adversary_kickstart: self.sides[1].kickstart.as_ref().map(|(k, _, rng)| (k.clone(), RngState::of(rng))),
            adversary_terminal: self.adversary_terminal,
            searcher_step_cost: self.searcher_step_cost,
        };
        let json = serde_json::to_vec(&state).map_err(|e| Error::Weights(format!("{TRAINER}: {e}")))?;
        let mut files = vec![
            (TRAINER.to_owned(), json),
            (SEARCHER.to_owned(), self.sides[0].team.state_to_safetensors()?),
            (ADVERSARY.to_owned(), self.sides[1].team.state_to_safetensors()?),
            (SEARCHER_BUFFER.to_owned(), self.sides[0].buffer.to_safetensors()?),
            (ADVERSARY_BUFFER.to_owned(), self.sides[1].buffer.to_safetensors()?),
        ];
        for (side, name) in self.sides.iter().zip([LABELS, ADVERSARY_LABELS]) {
            if let Some((_, labels, _)) = &side.kickstart {
                files.push((name.to_owned(), labels.to_bytes()));
            }
        }
        Ok(files)
    }

    /// A trainer continuing from [`SharedTrainer::checkpoint`]'s files.
    pub fn resume(files: &[(String, Vec<u8>)]) -> Result<Self> {
        Learner::Shared.expect(files)?;
        let file = |name: &str| checkpoint_file(files, name);
        let state: TrainerState = read_state(files, TRAINER, |s: &TrainerState| s.version, SHARED_CHECKPOINT_VERSION)?;
        if state.slots.len() != state.cfg.n_envs {
            return Err(Error::Weights(format!(
                "{TRAINER}: {} slots, but its settings have {}",
                state.slots.len(),
                state.cfg.n_envs
            )));
        }
        // A fresh trainer of the same settings has the networks' and buffers' shapes; every value
        // is then replaced.
        let mut t = SharedTrainer::new(state.cfg.clone(), state.dist.clone(), state.seed)?;
        t.sides[0].team.load_state_safetensors(file(SEARCHER)?)?;
        t.sides[1].team.load_state_safetensors(file(ADVERSARY)?)?;
        t.sides[0].buffer.load_safetensors(file(SEARCHER_BUFFER)?)?;
        t.sides[1].buffer.load_safetensors(file(ADVERSARY_BUFFER)?)?;
        let capacity = state.cfg.sac.buffer_size;
        let taught = |kickstart: Option<(Kickstart, RngState)>, name: &str| -> Result<_> {
            match kickstart {
                Some((kickstart, rng)) => {
                    Ok(Some((kickstart, Labels::from_bytes(file(name)?, capacity)?, rng.restore())))
                }
                None => Ok(None),
            }
        };
        // A checkpoint is a file a person may edit: its teachers are validated as a fresh run's are.
        if let Some((k, _)) = &state.kickstart {
            k.validate().map_err(|e| Error::Weights(format!("{TRAINER}: the searcher's kickstart: {e}")))?;
        }
        if let Some((k, _)) = &state.adversary_kickstart {
            k.validate_adversary().map_err(|e| Error::Weights(format!("{TRAINER}: the adversary's kickstart: {e}")))?;
        }
        let kickstart = taught(state.kickstart, LABELS)?;
        let adversary_kickstart = taught(state.adversary_kickstart, ADVERSARY_LABELS)?;
        t.slots = state
            .slots
            .into_iter()
            .enumerate()
            .map(|(k, s)| {
                let text = s.scenario.map_inline.clone().unwrap_or_default();
                let map = Map::parse(&text).map_err(Error::Map)?;
                let scenario = s.scenario.build(&format!("slot {k}"), map)?;
                let mut env = Env::new(&scenario, 0);
                env.restore(&s.env)?;
                let teacher = restore_teacher(s.teacher, &kickstart, &env)?;
                let adversary_teacher = restore_teacher(s.adversary_teacher, &adversary_kickstart, &env)?;
                let teaching = [
                    Teaching { teacher, plays: s.taught },
                    Teaching { teacher: adversary_teacher, plays: s.adversary_taught },
                ];
                Ok(Slot { scenario, env, coop_return: s.coop_return, adv_return: s.adv_return, teaching })
            })
            .collect::<Result<Vec<_>>>()?;
        t.sides[0].kickstart = kickstart;
        t.sides[1].kickstart = adversary_kickstart;
        t.adversary_terminal = state.adversary_terminal;
        t.searcher_step_cost = state.searcher_step_cost;
        t.global_step = state.global_step;
        t.since_update = state.since_update;
        t.episodes = state.episodes;
        t.draws = state.draws.restore();
        t.rng = state.rng.restore();
        Ok(t)
    }
}

/// A slot's teacher with its memory of the episode, when its side is kickstarted.
fn restore_teacher<L, R>(
    memory: Option<PolicyMemory>,
    kickstart: &Option<(Kickstart, L, R)>,
    env: &Env,
) -> Result<Option<Box<dyn crate::baseline::Policy>>> {
    let (Some(memory), Some((k, _, _))) = (memory, kickstart) else { return Ok(None) };
    let mut teacher = crate::baseline::by_name(&k.teacher)
        .ok_or_else(|| Error::Weights(format!("no planner `{}` to teach", k.teacher)))?;
    teacher.reset(env);
    teacher.restore_memory(&memory)?;
    Ok(Some(teacher))
}
