//! The training loop of the paper's Algorithm 1: roll out all environments with the selected head,
//! store transitions for both teams, and every `steps_per_update` environment steps run
//! `N_iter,c` cooperative updates, then `N_iter,adv` adversary updates; one head per turn of one
//! episode per environment, chosen by the head selector (SPEC 3.7, 4.5-4.7; DECISIONS "Learning").

use rand::SeedableRng;

use super::config::TrainConfig;
use super::relabel::Intrinsic;
use crate::Result;
use crate::env::VecEnv;
use crate::intrinsic;
use crate::rng::{Rng, stream};
use crate::sac::{Batch, HeadSelector, Losses, OtherTeam, ReplayBuffer, RewardOf, Team, TeamShape, Transition};
use crate::scenario::Scenario;

/// Statistics of one finished episode.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Episode {
    /// Which environment.
    pub env: usize,
    /// Undiscounted cooperative return (`charts/episodic_return`).
    pub coop_return: f32,
    /// Undiscounted adversary return.
    pub adv_return: f32,
    /// Steps in the episode.
    pub length: u32,
    /// Steps until every target was found, if it was (`charts/flow_time`).
    pub flow_time: Option<u32>,
    /// The head that acted.
    pub head: usize,
}

/// What one call of [`Trainer::step`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepReport {
    /// Environment steps so far, summed over environments.
    pub global_step: u64,
    /// Episodes that ended in this step.
    pub episodes: Vec<Episode>,
    /// Mean losses of the update cycle, if one ran: cooperative, then adversary.
    pub losses: Option<(Losses, Option<Losses>)>,
    /// beta used by the cycle.
    pub beta: f32,
}

/// The whole training state: environments, both teams, the selector, the buffer, the streams.
#[derive(Debug)]
pub struct Trainer {
    pub(super) cfg: TrainConfig,
    pub(super) scenario: Scenario,
    /// Maps of the environments when they differ (env `e` plays `maps[e % len]`); empty: all play
    /// the scenario's map.
    pub(super) maps: Vec<crate::map::Map>,
    pub(super) venv: VecEnv,
    pub(super) coop: Team,
    pub(super) adv: Option<Team>,
    pub(super) selector: HeadSelector,
    pub(super) intrinsic: Intrinsic,
    pub(super) buffer: ReplayBuffer,
    pub(super) rng: Rng,
    pub(super) head: usize,
    pub(super) global_step: u64,
    pub(super) n_cycles: u64,
    pub(super) since_update: u64,
    pub(super) active: Vec<bool>,
    pub(super) coop_return: Vec<f32>,
    pub(super) adv_return: Vec<f32>,
    pub(super) discounted: Vec<f32>,
    pub(super) discount: Vec<f32>,
}

impl Trainer {
    /// A fresh trainer for `scenario`, seeded by `seed`.
    pub fn new(cfg: TrainConfig, scenario: Scenario, seed: u64) -> Result<Self> {
        Self::on_maps(cfg, scenario, Vec::new(), seed)
    }

    /// A fresh trainer whose environment `e` plays `scenario` on `maps[e % maps.len()]` (all maps of
    /// one size with as many start digits as the scenario's): the map-general policy learns on many
    /// maps at once. With no maps it is [`Trainer::new`].
    pub fn on_maps(cfg: TrainConfig, scenario: Scenario, maps: Vec<crate::map::Map>, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let mut scenario = scenario;
        scenario.seed = seed;
        let venv = if maps.is_empty() {
            VecEnv::new(&scenario, cfg.n_envs)
        } else {
            let (rows, cols) = (scenario.map.rows(), scenario.map.cols());
            if let Some(m) = maps.iter().find(|m| (m.rows(), m.cols()) != (rows, cols)) {
                return Err(crate::Error::Config {
                    field: "maps",
                    reason: format!("a {}x{} map among maps of the scenario's size {rows}x{cols}", m.rows(), m.cols()),
                });
            }
            let mut envs = Vec::with_capacity(cfg.n_envs);
            for e in 0..cfg.n_envs {
                let mut s = scenario.clone();
                s.map = maps[e % maps.len()].clone();
                let s = Scenario::new(&scenario.name, s.map, s.roles, s.env, seed)?;
                envs.push(crate::env::Env::new(&s, crate::rng::stream_seed(seed, e as u64)));
            }
            VecEnv::from_envs(envs)?
        };
        let env = venv.env(0);
        let (coop_agents, adv_agents) = (scenario.cooperative(), scenario.adversaries());
        let shape = |agents: Vec<usize>, n_heads, intrinsic| TeamShape {
            n_agents: scenario.n_agents(),
            obs_dim: env.obs_dim(),
            state_dim: env.state_dim(),
            n_actions: scenario.env.n_actions(),
            team_agents: agents,
            n_heads,
            intrinsic,
        };
        let mut init = stream(seed, u64::MAX);
        let coop = Team::new(&cfg.sac, &shape(coop_agents.clone(), cfg.heads.len(), true), &mut init)?;
        // The adversary has one head and no intrinsic critic: beta = 0 (Algorithm 1, DECISIONS).
        let adv = if adv_agents.is_empty() {
            None
        } else {
            Some(Team::new(&cfg.sac, &shape(adv_agents, 1, false), &mut init)?)
        };
        let selector = HeadSelector::new(cfg.heads.len(), &mut init);
        let mut rng = Rng::seed_from_u64(crate::rng::stream_seed(seed, u64::MAX - 1));
        let head = if cfg.uniform_heads { uniform_head(cfg.heads.len(), &mut rng) } else { selector.current() };
        let buffer = ReplayBuffer::new(cfg.sac.buffer_size, scenario.n_agents(), env.obs_dim(), env.state_dim())?;
        let intrinsic = Intrinsic::new(cfg.heads.clone(), coop_agents, cfg.novelty_decay);
        let n = cfg.n_envs;
        Ok(Self {
            cfg,
            scenario,
            maps,
            venv,
            coop,
            adv,
            selector,
            intrinsic,
            buffer,
            rng,
            head,
            global_step: 0,
            n_cycles: 0,
            since_update: 0,
            active: vec![true; n],
            coop_return: vec![0.0; n],
            adv_return: vec![0.0; n],
            discounted: vec![0.0; n],
            discount: vec![1.0; n],
        })
    }

    /// The settings.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// The scenario trained on.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Environment steps so far, summed over environments.
    pub fn global_step(&self) -> u64 {
        self.global_step
    }

    /// True once `total_steps` environment steps were taken.
    pub fn is_done(&self) -> bool {
        self.global_step >= self.cfg.total_steps
    }

    /// The head acting in this turn.
    pub fn head(&self) -> usize {
        self.head
    }

    /// The selector's head probabilities.
    pub fn head_probs(&self) -> Vec<f64> {
        self.selector.probs()
    }

    /// The cooperative team.
    pub fn coop(&self) -> &Team {
        &self.coop
    }

    /// The adversary team, if the scenario has adversaries.
    pub fn adversary(&self) -> Option<&Team> {
        self.adv.as_ref()
    }

    /// One step of every active environment, then an update cycle if one is due.
    pub fn step(&mut self) -> Result<StepReport> {
        let mut report = StepReport::default();
        let n = self.scenario.n_agents();
        let coop_agents = self.scenario.cooperative();
        let adv_agents = self.scenario.adversaries();
        let mut raw_per_env = Vec::new();
        let n_active = self.active.iter().filter(|a| **a).count() as u64;
        for e in 0..self.cfg.n_envs {
            if !self.active[e] {
                continue;
            }
            let env = self.venv.env(e);
            let d = env.obs_dim();
            let obs = env.observations().to_vec();
            let state = env.state();
            let rows = |agents: &[usize]| {
                agents.iter().flat_map(|&i| obs[i * d..(i + 1) * d].iter().copied()).collect::<Vec<f32>>()
            };
            let mut actions = vec![0u32; n];
            for (&i, a) in
                coop_agents.iter().zip(self.coop.act(&rows(&coop_agents), self.head, false, &mut self.rng)?)
            {
                actions[i] = a;
            }
            if let Some(adv) = &self.adv {
                for (&i, a) in adv_agents.iter().zip(adv.act(&rows(&adv_agents), 0, false, &mut self.rng)?) {
                    actions[i] = a;
                }
            }
            let moves: Vec<u8> = actions.iter().map(|&a| a as u8).collect();
            let (terminated, truncated) = self.venv.step(e, &moves)?;
            let env = self.venv.env(e);
            let info = env.info().clone();
            let next_pos: Vec<[u16; 2]> = env.positions().iter().map(|p| [p.row, p.col]).collect();
            self.buffer.push(&Transition {
                state: &state,
                obs: &obs,
                actions: &actions,
                coop_reward: info.coop_reward,
                adv_reward: info.adv_reward,
                next_state: &env.state(),
                next_obs: env.observations(),
                done: terminated,
                next_pos: &next_pos,
                env: e as u16,
            })?;
            let mut raw = vec![0.0; self.intrinsic.rms.len()];
            let map = env.map();
            let cell_of = |k: usize| map.index(env.positions()[coop_agents[k]]);
            self.intrinsic.raw(self.venv.all_counts(), map.len(), cell_of, &mut raw);
            raw_per_env.push(raw);

            self.coop_return[e] += info.coop_reward;
            self.adv_return[e] += info.adv_reward;
            self.discounted[e] += self.discount[e] * info.coop_reward;
            self.discount[e] *= self.cfg.sac.gamma_e as f32;
            if terminated || truncated {
                self.active[e] = false;
                report.episodes.push(Episode {
                    env: e,
                    coop_return: self.coop_return[e],
                    adv_return: self.adv_return[e],
                    length: info.t,
                    flow_time: info.all_found_at,
                    head: self.head,
                });
            }
        }
        self.intrinsic.observe(&raw_per_env);
        self.global_step += n_active;
        self.since_update += n_active;
        report.global_step = self.global_step;
        if self.active.iter().all(|a| !a) {
            self.end_turn();
        }
        if self.buffer.len() >= self.cfg.sac.batch_size && self.since_update >= self.cfg.steps_per_update {
            self.since_update = 0;
            let (losses, beta) = self.update_cycle()?;
            report.losses = Some(losses);
            report.beta = beta;
        }
        Ok(report)
    }

    /// All environments finished their episode: update the selector, pick a head, reset all.
    fn end_turn(&mut self) {
        if !self.cfg.uniform_heads && self.cfg.heads.len() > 1 {
            self.selector.update(&self.discounted);
        }
        self.head = if self.cfg.uniform_heads {
            uniform_head(self.cfg.heads.len(), &mut self.rng)
        } else {
            self.selector.sample(&mut self.rng)
        };
        for e in 0..self.cfg.n_envs {
            self.venv.reset(e);
            self.active[e] = true;
            self.coop_return[e] = 0.0;
            self.adv_return[e] = 0.0;
            self.discounted[e] = 0.0;
            self.discount[e] = 1.0;
        }
    }

    /// Algorithm 1's update block: `N_iter,c` cooperative updates on D1, then `N_iter,adv`
    /// adversary updates on D2. Returns the mean losses of each.
    fn update_cycle(&mut self) -> Result<((Losses, Option<Losses>), f32)> {
        let t_ep = u64::from(self.venv.env(0).info().t);
        let beta = intrinsic::beta(
            t_ep,
            u64::from(self.scenario.env.episode_length),
            self.cfg.beta,
            self.cfg.beta_low,
            self.cfg.beta_threshold,
        );
        let b = self.cfg.sac.batch_size;
        let mut coop_losses = Vec::with_capacity(self.cfg.coop_updates);
        for _ in 0..self.cfg.coop_updates {
            let mut batch = self.buffer.sample(b, RewardOf::Coop, &mut self.rng)?;
            self.relabel(&mut batch);
            let other = self.adv.as_ref().map(|team| OtherTeam { team, head: 0 });
            coop_losses.push(self.coop.update(&batch, other, f64::from(beta), self.global_step, &mut self.rng)?);
        }
        let mut adv_losses = Vec::new();
        if let Some(adv) = &mut self.adv {
            for _ in 0..self.cfg.adv_updates {
                let batch = self.buffer.sample(b, RewardOf::Adversary, &mut self.rng)?;
                let other = Some(OtherTeam { team: &self.coop, head: self.head });
                adv_losses.push(adv.update(&batch, other, 0.0, self.global_step, &mut self.rng)?);
            }
        }
        self.n_cycles += 1;
        Ok(((mean_losses(&coop_losses), (!adv_losses.is_empty()).then(|| mean_losses(&adv_losses))), beta))
    }

    /// Recomputes every head's intrinsic rewards for a batch from the stored next cells and the
    /// current pooled counts (SPEC 4.6), normalised by the current running std.
    pub(super) fn relabel(&self, batch: &mut Batch) {
        let (h, t, b) = (self.cfg.heads.len(), self.intrinsic.agents.len(), batch.batch_size);
        batch.intr_reward.resize(h * t * b, 0.0);
        let mut raw = vec![0.0; h * t];
        let cols = self.scenario.map.cols();
        for s in 0..b {
            let cell_of = |k: usize| {
                let [r, c] = batch.next_pos[self.intrinsic.agents[k] * b + s];
                r as usize * cols + c as usize
            };
            self.intrinsic.raw(self.venv.all_counts(), self.scenario.map.len(), cell_of, &mut raw);
            self.intrinsic.normalise(&mut raw);
            for hh in 0..h {
                for k in 0..t {
                    batch.intr_reward[(hh * t + k) * b + s] = raw[hh * t + k];
                }
            }
        }
    }
}

fn uniform_head(n: usize, rng: &mut Rng) -> usize {
    use rand::Rng as _;
    rng.random_range(0..n)
}

pub(super) fn mean_losses(all: &[Losses]) -> Losses {
    let n = all.len().max(1) as f64;
    let sum = |f: fn(&Losses) -> f64| all.iter().map(f).sum::<f64>() / n;
    Losses {
        qf_loss: sum(|l| l.qf_loss),
        qf_int_loss: sum(|l| l.qf_int_loss),
        policy_loss: sum(|l| l.policy_loss),
        entropy: sum(|l| l.entropy),
        alpha: sum(|l| l.alpha),
        qf_grad_norm: sum(|l| l.qf_grad_norm),
        policy_grad_norm: sum(|l| l.policy_grad_norm),
    }
}
