//! One searcher network for any team: parameter sharing over a distribution of episodes.
//!
//! Every searcher of every episode plays the same network and every adversary another; each agent's
//! step is one transition of its side's learner, whose critic reads that agent's channels
//! observation (the same length for any team, so neither network is indexed by agent). A searcher's
//! transition carries its own share of Eq. 5, 1 when it entered a cell the team had not visited
//! (the shares sum to the team's reward, and each learner sees what its own move earned); an
//! adversary's carries the team's Eq. 6. Every slot
//! plays a fresh scenario of the [`Distribution`] each episode. The two sides alternate as in
//! Algorithm 1: every `steps_per_update` environment steps, `coop_updates` searcher updates, then
//! `adv_updates` adversary updates. Each learner has one head and only the extrinsic critic: the
//! coverage reward already pays for cells the team has not visited, and the intrinsic heads'
//! novelty is defined per team agent.
//!
//! An episode ends for training when every target is found or at its length, both as a time limit
//! (bootstrapped): the coverage reward would go on after the flow time, which is what is measured.
//! With [`SharedTrainer::adversary_ends_at_flow_time`] the adversary's episode instead ends for
//! good when every target is found (its reward stops there), so its value is worth more the
//! longer the search lasts.
//!
//! With a [`Kickstart`] a planner teaches the searcher (`teacher.rs`): it labels every searcher
//! step, plays a falling share of the episodes, and the searcher's policy step imitates its labels.
//! A second one may teach the adversary the same way (the shadowing adversary). Without them,
//! nothing of a teacher runs and training is exactly as before.

mod checkpoint;

use rand::SeedableRng;

use super::config::TrainConfig;
use super::distribution::Distribution;
use super::export::{POLICY_FORMAT, PolicyManifest, SharedSpec};
use super::teacher::{Kickstart, Labels, UNLABELLED};
use super::trainer::Episode;
use crate::baseline::Policy;
use crate::env::{CHANNELS_DIM, Env};
use crate::rng::{Rng, stream, stream_seed};
use crate::sac::{Imitation, Losses, ReplayBuffer, RewardOf, Team, TeamShape, Transition};
use crate::scenario::{ObsMode, Role, Scenario};
use crate::{Error, Result};

/// One environment slot: the episode it plays and its running returns.
struct Slot {
    scenario: Scenario,
    env: Env,
    coop_return: f32,
    adv_return: f32,
    /// The teacher's planner for this episode, when kickstarting.
    teacher: Option<Box<dyn Policy>>,
    /// Whether the teacher plays the searchers this episode.
    taught: bool,
    /// The adversary's teacher for this episode, when kickstarting the adversary.
    adversary_teacher: Option<Box<dyn Policy>>,
    /// Whether the adversary's teacher plays the adversaries this episode.
    adversary_taught: bool,
}

impl std::fmt::Debug for Slot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Slot")
            .field("scenario", &self.scenario)
            .field("coop_return", &self.coop_return)
            .field("adv_return", &self.adv_return)
            .field("teacher", &self.teacher.as_ref().map(|t| t.name().to_owned()))
            .field("taught", &self.taught)
            .field("adversary_teacher", &self.adversary_teacher.as_ref().map(|t| t.name().to_owned()))
            .field("adversary_taught", &self.adversary_taught)
            .finish_non_exhaustive()
    }
}

/// What one call of [`SharedTrainer::step`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SharedReport {
    /// Environment steps so far, summed over slots.
    pub global_step: u64,
    /// Episodes that ended in this step, with their team sizes `(searchers, adversaries)`.
    pub episodes: Vec<(Episode, usize, usize)>,
    /// Mean losses of the update cycle, if one ran: searcher, then adversary.
    pub losses: Option<(Losses, Option<Losses>)>,
}

/// The shared learners, their buffers, the slots and the streams.
#[derive(Debug)]
pub struct SharedTrainer {
    cfg: TrainConfig,
    dist: Distribution,
    slots: Vec<Slot>,
    searcher: Team,
    adversary: Team,
    searcher_buffer: ReplayBuffer,
    adversary_buffer: ReplayBuffer,
    /// Draws the episodes' scenarios and environment seeds.
    draws: Rng,
    /// Acting and updates.
    rng: Rng,
    seed: u64,
    global_step: u64,
    since_update: u64,
    episodes: u64,
    /// The teacher's settings, its labels beside the searcher's buffer, and its own stream.
    kickstart: Option<(Kickstart, Labels, Rng)>,
    /// The same for the adversary's teacher, its labels beside the adversary's buffer.
    adversary_kickstart: Option<(Kickstart, Labels, Rng)>,
    /// Whether an adversary's transition at the flow time is terminal.
    adversary_terminal: bool,
}

/// The shape of a shared network: one agent, its observation as the critic's state, one head.
fn shared_shape(n_actions: usize) -> TeamShape {
    TeamShape {
        n_agents: 1,
        obs_dim: CHANNELS_DIM,
        state_dim: CHANNELS_DIM,
        n_actions,
        team_agents: vec![0],
        n_heads: 1,
        intrinsic: false,
    }
}

impl SharedTrainer {
    /// Fresh learners and `cfg.n_envs` slots of `dist`, everything seeded by `seed`.
    pub fn new(cfg: TrainConfig, dist: Distribution, seed: u64) -> Result<Self> {
        cfg.validate()?;
        dist.validate()?;
        let mut draws = Rng::seed_from_u64(stream_seed(seed, u64::MAX - 2));
        let mut slots = Vec::with_capacity(cfg.n_envs);
        for _ in 0..cfg.n_envs {
            slots.push(Self::fresh_slot(&dist, &mut draws)?);
        }
        let n_actions = slots[0].scenario.env.n_actions();
        let mut init = stream(seed, u64::MAX);
        let searcher = Team::new(&cfg.sac, &shared_shape(n_actions), &mut init)?;
        let adversary = Team::new(&cfg.sac, &shared_shape(n_actions), &mut init)?;
        let buffer = || ReplayBuffer::new(cfg.sac.buffer_size, 1, CHANNELS_DIM, CHANNELS_DIM);
        Ok(Self {
            searcher_buffer: buffer()?,
            adversary_buffer: buffer()?,
            rng: Rng::seed_from_u64(stream_seed(seed, u64::MAX - 1)),
            cfg,
            dist,
            slots,
            searcher,
            adversary,
            draws,
            seed,
            global_step: 0,
            since_update: 0,
            episodes: 0,
            kickstart: None,
            adversary_kickstart: None,
            adversary_terminal: false,
        })
    }

    /// The same trainer with the adversary's episode ending for good when every target is found
    /// (before any step).
    pub fn adversary_ends_at_flow_time(mut self) -> Result<Self> {
        if self.global_step > 0 {
            return Err(Error::Config {
                field: "adversary terminal",
                reason: "must be set before training starts".into(),
            });
        }
        self.adversary_terminal = true;
        Ok(self)
    }

    /// The same trainer with `kickstart`'s teacher (before any step).
    pub fn kickstarted(mut self, kickstart: Kickstart) -> Result<Self> {
        kickstart.validate()?;
        let (labels, rng) = self.start_teaching(&kickstart, "teacher", 3, |slot, (teacher, taught)| {
            (slot.teacher, slot.taught) = (teacher, taught);
        })?;
        self.kickstart = Some((kickstart, labels, rng));
        Ok(self)
    }

    /// The same trainer with `kickstart`'s teacher for the adversary (before any step).
    pub fn kickstarted_adversary(mut self, kickstart: Kickstart) -> Result<Self> {
        kickstart.validate_adversary()?;
        let (labels, rng) = self.start_teaching(&kickstart, "adversary teacher", 4, |slot, (teacher, taught)| {
            (slot.adversary_teacher, slot.adversary_taught) = (teacher, taught);
        })?;
        self.adversary_kickstart = Some((kickstart, labels, rng));
        Ok(self)
    }

    /// A side's teacher for every slot's first episode (`give` puts it on the side), drawn from
    /// stream `u64::MAX - stream`; its empty labels and its stream.
    fn start_teaching(
        &mut self,
        kickstart: &Kickstart,
        field: &'static str,
        stream: u64,
        give: impl Fn(&mut Slot, (Option<Box<dyn Policy>>, bool)),
    ) -> Result<(Labels, Rng)> {
        if self.global_step > 0 {
            return Err(Error::Config { field, reason: "must be set before training starts".into() });
        }
        let mut rng = Rng::seed_from_u64(stream_seed(self.seed, u64::MAX - stream));
        for slot in &mut self.slots {
            give(slot, Self::teach(&slot.env, kickstart, 0, &mut rng));
        }
        Ok((Labels::new(self.cfg.sac.buffer_size), rng))
    }

    fn fresh_slot(dist: &Distribution, draws: &mut Rng) -> Result<Slot> {
        use rand::Rng as _;
        let scenario = dist.draw(draws)?;
        let env = Env::new(&scenario, draws.random::<u64>());
        Ok(Slot {
            scenario,
            env,
            coop_return: 0.0,
            adv_return: 0.0,
            teacher: None,
            taught: false,
            adversary_teacher: None,
            adversary_taught: false,
        })
    }

    /// A new episode's teacher, and whether it plays the episode (drawn).
    fn teach(env: &Env, kickstart: &Kickstart, step: u64, rng: &mut Rng) -> (Option<Box<dyn Policy>>, bool) {
        use rand::Rng as _;
        let mut teacher = crate::baseline::by_name(&kickstart.teacher).expect("a validated teacher");
        teacher.reset(env);
        (Some(teacher), rng.random::<f64>() < kickstart.plays_at(step))
    }

    /// Environment steps so far, summed over slots.
    pub fn global_step(&self) -> u64 {
        self.global_step
    }

    /// Episodes finished so far.
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// True once `total_steps` environment steps were taken.
    pub fn is_done(&self) -> bool {
        self.global_step >= self.cfg.total_steps
    }

    /// The settings.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// One step of every slot, then an update cycle if one is due.
    pub fn step(&mut self) -> Result<SharedReport> {
        let mut report = SharedReport::default();
        let d = CHANNELS_DIM;
        for k in 0..self.slots.len() {
            let slot = &mut self.slots[k];
            let env = &mut slot.env;
            let roles = env.roles().to_vec();
            let obs = env.observations().to_vec();
            let mut actions = vec![0u32; roles.len()];
            // The teachers' moves for every searcher and adversary (their labels), when kickstarting.
            let mut taught = vec![0u8; roles.len()];
            let sides = [
                (Role::Cooperative, slot.teacher.as_mut(), self.kickstart.as_mut()),
                (Role::Adversary, slot.adversary_teacher.as_mut(), self.adversary_kickstart.as_mut()),
            ];
            for (role, teacher, kickstart) in sides {
                if let (Some(teacher), Some((_, _, rng))) = (teacher, kickstart) {
                    let ids: Vec<usize> = (0..roles.len()).filter(|&i| roles[i] == role).collect();
                    teacher.act(env, &ids, rng, &mut taught);
                }
            }
            for (role, team) in [(Role::Cooperative, &self.searcher), (Role::Adversary, &self.adversary)] {
                let ids: Vec<usize> = (0..roles.len()).filter(|&i| roles[i] == role).collect();
                if ids.is_empty() {
                    continue;
                }
                let played = if role == Role::Cooperative { slot.taught } else { slot.adversary_taught };
                if played {
                    for &i in &ids {
                        actions[i] = u32::from(taught[i]);
                    }
                    continue;
                }
                let rows: Vec<f32> = ids.iter().flat_map(|&i| obs[i * d..(i + 1) * d].iter().copied()).collect();
                for (&i, a) in ids.iter().zip(team.act_shared(&rows, 0, false, &mut self.rng, |_, _| {})?) {
                    actions[i] = a;
                }
            }
            let moves: Vec<u8> = actions.iter().map(|&a| a as u8).collect();
            let step = env.step(&moves)?;
            let (truncated, info) = (step.truncated, step.info.clone());
            let next_obs = env.observations();
            for (i, &role) in roles.iter().enumerate() {
                let (o, next) = (&obs[i * d..(i + 1) * d], &next_obs[i * d..(i + 1) * d]);
                let p = env.positions()[i];
                let own = crate::reward::coverage_cooperative([env.team_visits()[env.map().index(p)]]);
                let transition = Transition {
                    state: o,
                    obs: o,
                    actions: &actions[i..=i],
                    coop_reward: own,
                    adv_reward: info.adv_reward,
                    next_state: next,
                    next_obs: next,
                    done: role == Role::Adversary && self.adversary_terminal && info.all_found_at.is_some(),
                    next_pos: &[[p.row, p.col]],
                    env: k as u16,
                };
                match role {
                    Role::Cooperative => {
                        self.searcher_buffer.push(&transition)?;
                        if let Some((kickstart, labels, _)) = self.kickstart.as_mut() {
                            let lied_to = env.config().falsify && !kickstart.falsified;
                            labels.push(if lied_to { UNLABELLED } else { taught[i] });
                        }
                    }
                    Role::Adversary => {
                        self.adversary_buffer.push(&transition)?;
                        if let Some((_, labels, _)) = self.adversary_kickstart.as_mut() {
                            labels.push(taught[i]);
                        }
                    }
                }
            }
            slot.coop_return += info.coop_reward;
            slot.adv_return += info.adv_reward;
            if info.all_found_at.is_some() || truncated {
                let (searchers, adversaries) = (slot.scenario.cooperative().len(), slot.scenario.adversaries().len());
                let episode = Episode {
                    env: k,
                    coop_return: slot.coop_return,
                    adv_return: slot.adv_return,
                    length: info.t,
                    flow_time: info.all_found_at,
                    head: 0,
                };
                report.episodes.push((episode, searchers, adversaries));
                self.episodes += 1;
                self.slots[k] = Self::fresh_slot(&self.dist, &mut self.draws)?;
                let slot = &mut self.slots[k];
                if let Some((kickstart, _, rng)) = self.kickstart.as_mut() {
                    (slot.teacher, slot.taught) = Self::teach(&slot.env, kickstart, self.global_step, rng);
                }
                if let Some((kickstart, _, rng)) = self.adversary_kickstart.as_mut() {
                    let (teacher, taught) = Self::teach(&slot.env, kickstart, self.global_step, rng);
                    (slot.adversary_teacher, slot.adversary_taught) = (teacher, taught);
                }
            }
        }
        let n = self.slots.len() as u64;
        self.global_step += n;
        self.since_update += n;
        report.global_step = self.global_step;
        let b = self.cfg.sac.batch_size;
        if self.since_update >= self.cfg.steps_per_update && self.searcher_buffer.len() >= b {
            self.since_update = 0;
            report.losses = Some(self.update_cycle()?);
        }
        Ok(report)
    }

    /// `coop_updates` searcher updates, then `adv_updates` adversary updates once its buffer holds a
    /// batch (Algorithm 1's alternation); the mean losses of each.
    fn update_cycle(&mut self) -> Result<(Losses, Option<Losses>)> {
        let (b, step) = (self.cfg.sac.batch_size, self.global_step);
        let mut coop = Vec::with_capacity(self.cfg.coop_updates);
        for _ in 0..self.cfg.coop_updates {
            let (buffer, kickstart) = (&self.searcher_buffer, self.kickstart.as_ref());
            coop.push(update_side(&mut self.searcher, buffer, RewardOf::Coop, kickstart, b, step, &mut self.rng)?);
        }
        let mut adv = Vec::new();
        if self.adversary_buffer.len() >= b {
            for _ in 0..self.cfg.adv_updates {
                let (buffer, kickstart) = (&self.adversary_buffer, self.adversary_kickstart.as_ref());
                adv.push(update_side(
                    &mut self.adversary,
                    buffer,
                    RewardOf::Adversary,
                    kickstart,
                    b,
                    step,
                    &mut self.rng,
                )?);
            }
        }
        Ok((super::trainer::mean_losses(&coop), (!adv.is_empty()).then(|| super::trainer::mean_losses(&adv))))
    }

    /// Both networks as safetensors bytes (`coop.*` the searcher, `adversary.*` the adversary) and
    /// their manifest.
    pub fn export(&self, code_version: &str) -> Result<(Vec<u8>, PolicyManifest)> {
        let mut tensors = self.searcher.policy_tensors("coop");
        tensors.extend(self.adversary.policy_tensors("adversary"));
        let bytes = safetensors::serialize(tensors, None).map_err(|e| Error::Weights(e.to_string()))?;
        let first = &self.slots[0].scenario;
        let manifest = PolicyManifest {
            format: POLICY_FORMAT.to_owned(),
            code_version: code_version.to_owned(),
            scenario: first.to_file(),
            case: None,
            train: self.cfg.clone(),
            seed: self.seed,
            steps: self.global_step,
            observation: ObsMode::Channels,
            n_agents: 1,
            obs_dim: CHANNELS_DIM,
            state_dim: CHANNELS_DIM,
            n_actions: first.env.n_actions(),
            heads: Vec::new(),
            coop_agents: vec![0],
            adversary_agents: vec![0],
            head_probs: Vec::new(),
            // Moves into walls are masked at play; moves into another agent's cell are not: training
            // masks nothing, and such a move holds the cell and takes the next one as soon as the
            // other agent gives way, which is how a searcher gets past an adversary in a corridor
            // (masked, it stepped back instead, and was walked into dead ends).
            mask_walls: true,
            mask_agents: false,
            shared: Some(SharedSpec {
                distribution: self.dist.clone(),
                episodes: self.episodes,
                kickstart: self.kickstart.as_ref().map(|(k, _, _)| k.clone()),
                adversary_kickstart: self.adversary_kickstart.as_ref().map(|(k, _, _)| k.clone()),
                adversary_terminal: self.adversary_terminal,
                adversary_pursues: true,
            }),
            evaluation: None,
        };
        Ok((bytes, manifest))
    }
}

/// One update of a side's learner on a batch of its buffer, imitating its teacher's labels while
/// the teacher's weight is above 0.
fn update_side(
    team: &mut Team,
    buffer: &ReplayBuffer,
    reward: RewardOf,
    kickstart: Option<&(Kickstart, Labels, Rng)>,
    b: usize,
    step: u64,
    rng: &mut Rng,
) -> Result<Losses> {
    let weight = kickstart.map_or(0.0, |(k, _, _)| k.weight_at(step));
    match kickstart {
        Some((_, labels, _)) if weight > 0.0 => {
            use rand::Rng as _;
            // The draws `ReplayBuffer::sample` makes, kept to read the same rows' labels.
            let len = buffer.len();
            let idx: Vec<usize> = (0..b).map(|_| rng.random_range(0..len)).collect();
            let batch = buffer.gather(&idx, reward);
            let labels = labels.gather(&idx);
            team.update_imitating(&batch, None, step, Imitation { labels: &labels, weight }, rng)
        }
        _ => team.update(&buffer.sample(b, reward, rng)?, None, 0.0, step, rng),
    }
}
