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

/// The two roles, in the order every per-role array holds them: the searchers' side, then the
/// adversaries'.
const ROLES: [Role; 2] = [Role::Cooperative, Role::Adversary];

/// A slot's teacher on one side for its episode, when that side is kickstarted.
#[derive(Default)]
struct Teaching {
    /// The planner, reset for the episode.
    teacher: Option<Box<dyn Policy>>,
    /// Whether it plays the side's agents this episode (else it only labels their steps).
    plays: bool,
}

impl std::fmt::Debug for Teaching {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Teaching")
            .field("teacher", &self.teacher.as_ref().map(|t| t.name().to_owned()))
            .field("plays", &self.plays)
            .finish()
    }
}

/// One environment slot: the episode it plays, its running returns and each side's teaching.
#[derive(Debug)]
struct Slot {
    scenario: Scenario,
    env: Env,
    coop_return: f32,
    adv_return: f32,
    /// Per side, in [`ROLES`] order.
    teaching: [Teaching; 2],
}

/// One role's learner: its shared network, its replay buffer and, when kickstarted, its teacher's
/// settings, the labels beside the buffer and the teacher's own stream.
#[derive(Debug)]
struct Side {
    team: Team,
    buffer: ReplayBuffer,
    kickstart: Option<(Kickstart, Labels, Rng)>,
    /// Which reward its transitions are sampled with.
    reward: RewardOf,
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
    /// The searchers' learner, then the adversaries' ([`ROLES`] order).
    sides: [Side; 2],
    /// Draws the episodes' scenarios and environment seeds.
    draws: Rng,
    /// Acting and updates.
    rng: Rng,
    seed: u64,
    global_step: u64,
    since_update: u64,
    episodes: u64,
    /// Whether an adversary's transition at the flow time is terminal.
    adversary_terminal: bool,
    /// What each searcher step costs its reward; when above 0, a searcher's transition at the flow
    /// time is terminal, so its return counts the steps until every target is found.
    searcher_step_cost: f32,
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
        let sides = [
            Side { team: searcher, buffer: buffer()?, kickstart: None, reward: RewardOf::Coop },
            Side { team: adversary, buffer: buffer()?, kickstart: None, reward: RewardOf::Adversary },
        ];
        Ok(Self {
            rng: Rng::seed_from_u64(stream_seed(seed, u64::MAX - 1)),
            cfg,
            dist,
            slots,
            sides,
            draws,
            seed,
            global_step: 0,
            since_update: 0,
            episodes: 0,
            adversary_terminal: false,
            searcher_step_cost: 0.0,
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

    /// The same trainer with every searcher step costing `cost` of its reward and a searcher's
    /// episode ending for good at the flow time (before any step): its return then counts the
    /// steps until every target is found, beside the coverage it earns.
    pub fn searcher_step_cost(mut self, cost: f32) -> Result<Self> {
        if self.global_step > 0 || !(cost.is_finite() && cost >= 0.0) {
            return Err(Error::Config {
                field: "searcher step cost",
                reason: format!("must be a finite number of at least 0, set before training starts; got {cost}"),
            });
        }
        self.searcher_step_cost = cost;
        Ok(self)
    }

    /// The same trainer with `kickstart`'s teacher (before any step).
    pub fn kickstarted(mut self, kickstart: Kickstart) -> Result<Self> {
        kickstart.validate()?;
        self.start_teaching(0, kickstart, "teacher", 3)?;
        Ok(self)
    }

    /// The same trainer with `kickstart`'s teacher for the adversary (before any step).
    pub fn kickstarted_adversary(mut self, kickstart: Kickstart) -> Result<Self> {
        kickstart.validate_adversary()?;
        self.start_teaching(1, kickstart, "adversary teacher", 4)?;
        Ok(self)
    }

    /// Side `side`'s teacher for every slot's first episode, drawn from stream `u64::MAX - stream`,
    /// with its empty labels and its stream.
    fn start_teaching(&mut self, side: usize, kickstart: Kickstart, field: &'static str, stream: u64) -> Result<()> {
        if self.global_step > 0 {
            return Err(Error::Config { field, reason: "must be set before training starts".into() });
        }
        let mut rng = Rng::seed_from_u64(stream_seed(self.seed, u64::MAX - stream));
        for slot in &mut self.slots {
            slot.teaching[side] = Self::teach(&slot.env, &kickstart, 0, &mut rng);
        }
        self.sides[side].kickstart = Some((kickstart, Labels::new(self.cfg.sac.buffer_size), rng));
        Ok(())
    }

    fn fresh_slot(dist: &Distribution, draws: &mut Rng) -> Result<Slot> {
        use rand::Rng as _;
        let scenario = dist.draw(draws)?;
        let env = Env::new(&scenario, draws.random::<u64>());
        Ok(Slot { scenario, env, coop_return: 0.0, adv_return: 0.0, teaching: Default::default() })
    }

    /// A new episode's teacher, and whether it plays the episode (drawn).
    fn teach(env: &Env, kickstart: &Kickstart, step: u64, rng: &mut Rng) -> Teaching {
        use rand::Rng as _;
        let mut teacher = crate::baseline::by_name(&kickstart.teacher).expect("a validated teacher");
        teacher.reset(env);
        Teaching { teacher: Some(teacher), plays: rng.random::<f64>() < kickstart.plays_at(step) }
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
        for k in 0..self.slots.len() {
            let obs = self.slots[k].env.observations().to_vec();
            let (actions, taught) = self.act(k, &obs)?;
            let moves: Vec<u8> = actions.iter().map(|&a| a as u8).collect();
            let step = self.slots[k].env.step(&moves)?;
            let (truncated, info) = (step.truncated, step.info.clone());
            self.record(k, &obs, &actions, &taught, &info)?;
            let slot = &mut self.slots[k];
            slot.coop_return += info.coop_reward;
            slot.adv_return += info.adv_reward;
            if info.all_found_at.is_some() || truncated {
                report.episodes.push(self.renew(k, &info)?);
            }
        }
        let n = self.slots.len() as u64;
        self.global_step += n;
        self.since_update += n;
        report.global_step = self.global_step;
        let b = self.cfg.sac.batch_size;
        if self.since_update >= self.cfg.steps_per_update && self.sides[0].buffer.len() >= b {
            self.since_update = 0;
            report.losses = Some(self.update_cycle()?);
        }
        Ok(report)
    }

    /// Slot `k`'s actions for its observations `obs`: each side's teacher labels its agents'
    /// steps (every searcher's, then every adversary's, from the teacher's own stream), and the
    /// teacher's moves or the side's network (from the acting stream) play them. Returns the
    /// actions and the labels.
    fn act(&mut self, k: usize, obs: &[f32]) -> Result<(Vec<u32>, Vec<u8>)> {
        let d = CHANNELS_DIM;
        let Self { slots, sides, rng, .. } = self;
        let slot = &mut slots[k];
        let roles = slot.env.roles().to_vec();
        let ids = |role: Role| (0..roles.len()).filter(|&i| roles[i] == role).collect::<Vec<usize>>();
        let mut taught = vec![0u8; roles.len()];
        for ((role, teaching), side) in ROLES.iter().zip(&mut slot.teaching).zip(sides.iter_mut()) {
            if let (Some(teacher), Some((_, _, teacher_rng))) = (teaching.teacher.as_mut(), side.kickstart.as_mut()) {
                teacher.act(&slot.env, &ids(*role), teacher_rng, &mut taught);
            }
        }
        let mut actions = vec![0u32; roles.len()];
        for ((role, teaching), side) in ROLES.iter().zip(&slot.teaching).zip(sides.iter()) {
            let ids = ids(*role);
            if ids.is_empty() {
                continue;
            }
            if teaching.plays {
                for &i in &ids {
                    actions[i] = u32::from(taught[i]);
                }
                continue;
            }
            let rows: Vec<f32> = ids.iter().flat_map(|&i| obs[i * d..(i + 1) * d].iter().copied()).collect();
            for (&i, a) in ids.iter().zip(side.team.act_shared(&rows, 0, false, rng, |_, _| {})?) {
                actions[i] = a;
            }
        }
        Ok((actions, taught))
    }

    /// Slot `k`'s step as one transition per agent, each into its side's buffer, its label beside it
    /// when the side is kickstarted (none for a searcher lied to, unless its teacher labels such
    /// steps). Each agent's reward is its own: a searcher's coverage of its own cell, an adversary's
    /// the team's adversary reward.
    fn record(&mut self, k: usize, obs: &[f32], actions: &[u32], taught: &[u8], info: &crate::env::Info) -> Result<()> {
        let d = CHANNELS_DIM;
        let env = &self.slots[k].env;
        let next_obs = env.observations();
        for (i, &role) in env.roles().iter().enumerate() {
            let (o, next) = (&obs[i * d..(i + 1) * d], &next_obs[i * d..(i + 1) * d]);
            let p = env.positions()[i];
            let own = crate::reward::coverage_cooperative([env.team_visits()[env.map().index(p)]]);
            let found = info.all_found_at.is_some();
            let searcher_ends = role == Role::Cooperative && self.searcher_step_cost > 0.0 && found;
            let transition = Transition {
                state: o,
                obs: o,
                actions: &actions[i..=i],
                coop_reward: own - self.searcher_step_cost,
                adv_reward: info.adv_reward,
                next_state: next,
                next_obs: next,
                done: searcher_ends || (role == Role::Adversary && self.adversary_terminal && found),
                next_pos: &[[p.row, p.col]],
                env: k as u16,
            };
            let side = &mut self.sides[usize::from(role == Role::Adversary)];
            side.buffer.push(&transition)?;
            if let Some((kickstart, labels, _)) = side.kickstart.as_mut() {
                let lied_to = role == Role::Cooperative && env.config().falsify && !kickstart.falsified;
                labels.push(if lied_to { UNLABELLED } else { taught[i] });
            }
        }
        Ok(())
    }

    /// Slot `k`'s episode as it ended, and a fresh episode in its place (drawn from the
    /// distribution), with each kickstarted side's teacher for it.
    fn renew(&mut self, k: usize, info: &crate::env::Info) -> Result<(Episode, usize, usize)> {
        let slot = &self.slots[k];
        let (searchers, adversaries) = (slot.scenario.cooperative().len(), slot.scenario.adversaries().len());
        let episode = Episode {
            env: k,
            coop_return: slot.coop_return,
            adv_return: slot.adv_return,
            length: info.t,
            flow_time: info.all_found_at,
            head: 0,
        };
        self.episodes += 1;
        self.slots[k] = Self::fresh_slot(&self.dist, &mut self.draws)?;
        let slot = &mut self.slots[k];
        for (teaching, side) in slot.teaching.iter_mut().zip(&mut self.sides) {
            if let Some((kickstart, _, rng)) = side.kickstart.as_mut() {
                *teaching = Self::teach(&slot.env, kickstart, self.global_step, rng);
            }
        }
        Ok((episode, searchers, adversaries))
    }

    /// `coop_updates` searcher updates, then `adv_updates` adversary updates once its buffer holds a
    /// batch (Algorithm 1's alternation); the mean losses of each.
    fn update_cycle(&mut self) -> Result<(Losses, Option<Losses>)> {
        let (b, step) = (self.cfg.sac.batch_size, self.global_step);
        let [searcher, adversary] = &mut self.sides;
        let mut coop = Vec::with_capacity(self.cfg.coop_updates);
        for _ in 0..self.cfg.coop_updates {
            coop.push(searcher.update(b, step, &mut self.rng)?);
        }
        let mut adv = Vec::new();
        if adversary.buffer.len() >= b {
            for _ in 0..self.cfg.adv_updates {
                adv.push(adversary.update(b, step, &mut self.rng)?);
            }
        }
        Ok((super::trainer::mean_losses(&coop), (!adv.is_empty()).then(|| super::trainer::mean_losses(&adv))))
    }

    /// Both networks as safetensors bytes (`coop.*` the searcher, `adversary.*` the adversary) and
    /// their manifest.
    pub fn export(&self, code_version: &str) -> Result<(Vec<u8>, PolicyManifest)> {
        let mut tensors = self.sides[0].team.policy_tensors("coop");
        tensors.extend(self.sides[1].team.policy_tensors("adversary"));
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
                kickstart: self.sides[0].kickstart.as_ref().map(|(k, _, _)| k.clone()),
                adversary_kickstart: self.sides[1].kickstart.as_ref().map(|(k, _, _)| k.clone()),
                adversary_terminal: self.adversary_terminal,
                searcher_step_cost: self.searcher_step_cost,
                adversary_pursues: true,
            }),
            evaluation: None,
        };
        Ok((bytes, manifest))
    }
}

impl Side {
    /// One update of the learner on a batch of its buffer, imitating its teacher's labels while
    /// the teacher's weight is above 0.
    fn update(&mut self, b: usize, step: u64, rng: &mut Rng) -> Result<Losses> {
        let weight = self.kickstart.as_ref().map_or(0.0, |(k, _, _)| k.weight_at(step));
        match &self.kickstart {
            Some((_, labels, _)) if weight > 0.0 => {
                use rand::Rng as _;
                // The draws `ReplayBuffer::sample` makes, kept to read the same rows' labels.
                let len = self.buffer.len();
                let idx: Vec<usize> = (0..b).map(|_| rng.random_range(0..len)).collect();
                let batch = self.buffer.gather(&idx, self.reward);
                let labels = labels.gather(&idx);
                self.team.update_imitating(&batch, None, step, Imitation { labels: &labels, weight }, rng)
            }
            _ => self.team.update(&self.buffer.sample(b, self.reward, rng)?, None, 0.0, step, rng),
        }
    }
}
