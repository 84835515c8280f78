//! The search-and-rescue gridworld (SPEC 1 with the fixes of DECISIONS "Environment"), with
//! Gymnasium / PettingZoo-parallel semantics in concrete types: `reset(seed)`, `step(&actions)`,
//! and `state()` for the centralised critic.
//!
//! One step: each action may be replaced by a random one (`random_transition`); all agents move at
//! once; collisions are resolved so no two agents share a cell and none swap; a cooperative agent on
//! a missing target finds it; an adversary on one spoofs the team board (when spoofing is on); the
//! rewards of the scenario's structure are computed; the episode terminates when every target is
//! found (when `stop_when_found`) and is truncated at `episode_length`.

mod beliefs;
pub mod comms;
mod knowledge;
mod memory;
mod motion;
mod observe;
mod snapshot;
mod territory;
mod text;
mod trace;
mod vec;

pub use beliefs::Beliefs;
pub use comms::Copies;
pub use knowledge::Knowledge;
pub use memory::TeamMemory;
pub use motion::{Action, DOWN, LEFT, RIGHT, STAY, UP, resolve_collisions, target_cell};
pub use observe::{CHANNELS_DIM, LOCAL_RADIUS, SIGHT, obs_dim, state_dim};
pub use snapshot::{EnvSnapshot, RngState};
pub use trace::TraceHash;
pub use vec::VecEnv;

use rand::{Rng as _, SeedableRng};

use crate::map::{Cuts, Map, Pos, bfs, holds};
use crate::reward;
use crate::rng::Rng;
use crate::scenario::{EnvConfig, ObsMode, RewardStructure, Role, Scenario, TargetMode};
use crate::{Error, Result};

/// Bookkeeping of the last step (or of the reset), including flow time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Info {
    /// Steps taken in this episode.
    pub t: u32,
    /// The cooperative team's reward for the last step.
    pub coop_reward: f32,
    /// The adversaries' reward for the last step.
    pub adv_reward: f32,
    /// Targets found by cooperative agents in the last step.
    pub newly_found: u32,
    /// Targets falsely reported found by adversaries in the last step.
    pub newly_spoofed: u32,
    /// The step at which the last missing target was found: the flow time.
    pub all_found_at: Option<u32>,
}

/// The false entries of one agent's copy of the team's knowledge ([`Env::false_claims`]).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FalseClaims {
    /// Targets reported found that no cooperative agent found.
    pub targets: Vec<usize>,
    /// Cells reported visited that no cooperative agent stood on.
    pub cells: Vec<Pos>,
}

/// What `step` returns: views into the environment's buffers.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// Observations, agent-major: `n_agents * obs_dim` values.
    pub observations: &'a [f32],
    /// One reward per agent: the team reward of its side.
    pub rewards: &'a [f32],
    /// The mission is over: every target was found (only when `stop_when_found`).
    pub terminated: bool,
    /// The episode hit its length without terminating.
    pub truncated: bool,
    /// Flow-time bookkeeping and both teams' rewards.
    pub info: &'a Info,
}

/// One gridworld environment: what the scenario fixes, what an episode changes, and the buffers
/// a step writes into, apart.
#[derive(Debug, Clone)]
pub struct Env {
    setup: Setup,
    ep: Episode,
    out: Buffers,
}

/// What the scenario fixes: the map, the roles, the settings and what is derived from them once.
#[derive(Debug, Clone)]
struct Setup {
    map: Map,
    roles: Vec<Role>,
    cfg: EnvConfig,
    /// Per cell, a bit per blocked direction (the reference observation).
    wall_masks: Vec<u8>,
    /// The cells a random target may be placed on: reachable from the searchers, no start.
    target_candidates: Vec<Pos>,
    obs_dim: usize,
    /// The walls, 1.0 or 0.0, on the grid padded for the observation's window.
    padded_walls: Vec<f32>,
    padded_len: usize,
    /// The map's cut cells, which the trapping adversary holds.
    cuts: Cuts,
}

/// What an episode changes.
#[derive(Debug, Clone)]
struct Episode {
    rng: Rng,
    positions: Vec<Pos>,
    targets: Vec<Pos>,
    found_at: Vec<Option<u32>>,
    /// Cooperative visits of each cell (the coverage reward counts them, whatever anyone believes).
    team_visits: Vec<u32>,
    /// The team's knowledge and each agent's view of it.
    beliefs: Beliefs,
    /// Each agent's visits this episode, 1.0 or 0.0, on the padded grid (agent-major).
    memory: Vec<f32>,
    over: bool,
    info: Info,
}

/// What a step writes: the observations and rewards it returns, and their ingredients.
#[derive(Debug, Clone)]
struct Buffers {
    /// Each agent's next cell, before collisions are resolved.
    next: Vec<Pos>,
    /// Each agent's summary of what it was told (memory and channels observations), agent-major.
    summaries: Vec<f32>,
    /// Each agent's summary of what it trusts (channels observation), agent-major.
    trusted_summaries: Vec<f32>,
    /// Each agent's territory (channels observation), agent-major.
    territories: Vec<f32>,
    obs: Vec<f32>,
    rewards: Vec<f32>,
    scratch: Vec<Pos>,
}

impl Env {
    /// An environment for a scenario, with its own random stream `seed`.
    pub fn new(scenario: &Scenario, seed: u64) -> Self {
        let map = scenario.map.clone();
        let n = scenario.n_agents();
        let m = map.targets().len();
        let coop_starts: Vec<Pos> = scenario.cooperative().into_iter().map(|i| map.starts()[i]).collect();
        let reach = bfs(&map, coop_starts);
        let target_candidates =
            map.free_cells().filter(|&p| reach.get(&map, p).is_some() && !map.starts().contains(&p)).collect();
        let reachable: Vec<bool> = (0..map.len()).map(|i| reach.get(&map, map.pos(i)).is_some()).collect();
        let obs_dim = obs_dim(scenario.env.observation, n, m);
        let padded = observe::padded_walls(&map);
        let memory = TeamMemory::new(&map, &reachable);
        let beliefs = Beliefs::new(n, m, memory, padded.len(), scenario.env.keeps_copies());
        let ep = Episode {
            rng: Rng::seed_from_u64(seed),
            positions: map.starts().to_vec(),
            targets: map.targets().to_vec(),
            found_at: vec![None; m],
            team_visits: vec![0; map.len()],
            beliefs,
            memory: vec![0.0; n * padded.len()],
            over: false,
            info: Info::default(),
        };
        let out = Buffers {
            next: vec![Pos::new(0, 0); n],
            summaries: vec![0.0; n * memory::SUMMARY_LEN],
            trusted_summaries: vec![0.0; n * memory::SUMMARY_LEN],
            territories: vec![0.0; n * territory::TERRITORY_LEN],
            obs: vec![0.0; n * obs_dim],
            rewards: vec![0.0; n],
            scratch: Vec::with_capacity(n),
        };
        let setup = Setup {
            wall_masks: observe::wall_masks(&map),
            target_candidates,
            obs_dim,
            padded_len: padded.len(),
            padded_walls: padded,
            cuts: Cuts::new(&map),
            roles: scenario.roles.clone(),
            cfg: scenario.env.clone(),
            map,
        };
        let mut env = Self { setup, ep, out };
        env.reset(None);
        env
    }

    /// Starts a new episode; `Some(seed)` reseeds the environment's stream first.
    pub fn reset(&mut self, seed: Option<u64>) -> &[f32] {
        if let Some(seed) = seed {
            self.ep.rng = Rng::seed_from_u64(seed);
        }
        self.ep.positions.copy_from_slice(self.setup.map.starts());
        self.place_targets();
        self.ep.found_at.fill(None);
        self.ep.team_visits.fill(0);
        self.ep.beliefs.clear();
        self.ep.memory.fill(0.0);
        self.ep.over = false;
        self.ep.info = Info::default();
        for i in 0..self.ep.positions.len() {
            self.visit(i);
        }
        self.exchange();
        self.observe_all();
        &self.out.obs
    }

    fn place_targets(&mut self) {
        let Setup { map, cfg, target_candidates, .. } = &self.setup;
        let Episode { targets, rng, .. } = &mut self.ep;
        let originals = map.targets();
        match cfg.targets {
            TargetMode::Fixed => targets.copy_from_slice(originals),
            TargetMode::Random | TargetMode::Box { .. } => {
                for (m, &og) in originals.iter().enumerate() {
                    let taken = &targets[..m];
                    let ok = |p: &Pos| match cfg.targets {
                        TargetMode::Box { radius } => {
                            p.row.abs_diff(og.row) < radius && p.col.abs_diff(og.col) < radius && !taken.contains(p)
                        }
                        _ => !taken.contains(p),
                    };
                    let count = target_candidates.iter().filter(|p| ok(p)).count();
                    // The letter's own cell is always a candidate, so `count >= 1` unless an earlier
                    // target took it; then fall back to the letter itself (never empty-handed).
                    let pick = if count == 0 {
                        og
                    } else {
                        let pick = rng.random_range(0..count);
                        target_candidates.iter().filter(|p| ok(p)).nth(pick).copied().unwrap_or(og)
                    };
                    targets[m] = pick;
                }
            }
        }
    }

    /// Records that agent `i` stands on its cell: own memory, the team's count if cooperative, and
    /// what the agents believe.
    fn visit(&mut self, i: usize) {
        let Setup { map, roles, cfg, padded_len, .. } = &self.setup;
        let p = self.ep.positions[i];
        self.ep.memory[i * padded_len + observe::padded_index(map, p)] = 1.0;
        self.ep.beliefs.record_visit(map, i, roles[i], p, cfg.falsify);
        if roles[i] == Role::Cooperative {
            self.ep.team_visits[map.index(p)] += 1;
        }
    }

    /// Advances every agent by one action; `actions[i]` is agent `i`'s action.
    pub fn step(&mut self, actions: &[Action]) -> Result<Step<'_>> {
        let n = self.ep.positions.len();
        if actions.len() != n {
            return Err(Error::Actions(format!("{} actions for {n} agents", actions.len())));
        }
        if self.ep.over {
            return Err(Error::Actions("the episode is over; call reset".into()));
        }
        let cfg = &self.setup.cfg;
        let n_actions = cfg.n_actions() as u8;
        for (i, &a) in actions.iter().enumerate() {
            if a >= n_actions {
                return Err(Error::Actions(format!("agent {i}: action {a} is not below {n_actions}")));
            }
            let rng = &mut self.ep.rng;
            let a = if cfg.random_transition > 0.0 && rng.random::<f32>() < cfg.random_transition {
                rng.random_range(0..n_actions)
            } else {
                a
            };
            self.out.next[i] = target_cell(&self.setup.map, self.ep.positions[i], a);
        }
        resolve_collisions(&self.ep.positions, &mut self.out.next, &mut self.ep.rng);
        std::mem::swap(&mut self.ep.positions, &mut self.out.next);
        self.ep.info.t += 1;
        let t = self.ep.info.t;
        for i in 0..n {
            self.visit(i);
        }

        let (mut newly_found, mut newly_spoofed) = (0, 0);
        for m in 0..self.ep.targets.len() {
            if self.ep.found_at[m].is_some() {
                continue;
            }
            let target = self.ep.targets[m];
            let Some(i) = self.ep.positions.iter().position(|&p| p == target) else { continue };
            match self.setup.roles[i] {
                Role::Cooperative => {
                    self.ep.found_at[m] = Some(t);
                    self.ep.beliefs.record_find(i, m);
                    newly_found += 1;
                }
                Role::Adversary if self.setup.cfg.spoofing => {
                    if self.ep.beliefs.record_spoof(i, m) {
                        newly_spoofed += 1;
                    }
                }
                Role::Adversary => {}
            }
        }
        let cfg = &self.setup.cfg;
        let all_found = self.ep.found_at.iter().all(Option::is_some);
        let completed = all_found && newly_found > 0;
        if completed {
            self.ep.info.all_found_at = Some(t);
        }
        let terminated = all_found && cfg.stop_when_found;
        let truncated = !terminated && t >= cfg.episode_length;
        self.compute_rewards(newly_found, completed, truncated && !all_found);
        self.ep.info.newly_found = newly_found;
        self.ep.info.newly_spoofed = newly_spoofed;
        self.ep.over = terminated || truncated;
        self.exchange();
        self.observe_all();
        Ok(Step { observations: &self.out.obs, rewards: &self.out.rewards, terminated, truncated, info: &self.ep.info })
    }

    fn compute_rewards(&mut self, newly_found: u32, completed: bool, failed: bool) {
        let Setup { map, roles, cfg, .. } = &self.setup;
        let Episode { positions, targets, found_at, team_visits, info, .. } = &mut self.ep;
        let cooperative = || positions.iter().zip(roles).filter(|(_, r)| **r == Role::Cooperative).map(|(p, _)| *p);
        let (coop, adv) = match cfg.reward {
            RewardStructure::Baseline => {
                let scratch = &mut self.out.scratch;
                scratch.clear();
                scratch.extend(cooperative());
                let missing: Vec<Pos> =
                    targets.iter().zip(found_at.iter()).filter(|(_, f)| f.is_none()).map(|(p, _)| *p).collect();
                (
                    reward::baseline_cooperative(newly_found as usize, completed, failed),
                    reward::baseline_adversary(scratch, &missing, map.rows(), map.cols()),
                )
            }
            RewardStructure::Coverage => {
                let visits = cooperative().map(|p| team_visits[map.index(p)]);
                (reward::coverage_cooperative(visits.clone()), reward::coverage_adversary(visits))
            }
        };
        info.coop_reward = coop;
        info.adv_reward = adv;
        for (r, role) in self.out.rewards.iter_mut().zip(roles) {
            *r = if *role == Role::Cooperative { coop } else { adv };
        }
    }

    /// The step's messages (nothing to send without copies).
    fn exchange(&mut self) {
        let Setup { map, roles, cfg, .. } = &self.setup;
        self.ep.beliefs.exchange(map, &self.ep.positions, roles, cfg.comm_radius, cfg.roles_known);
    }

    fn observe_all(&mut self) {
        let mode = self.setup.cfg.observation;
        if matches!(mode, ObsMode::Memory | ObsMode::Channels) {
            let trusted = (mode == ObsMode::Channels).then_some(&mut self.out.trusted_summaries[..]);
            let Setup { map, roles, .. } = &self.setup;
            self.ep.beliefs.summarize(map, &self.ep.positions, roles, &mut self.out.summaries, trusted);
        }
        if mode == ObsMode::Channels {
            self.find_territories();
        }
        let d = self.setup.obs_dim;
        let mut obs = std::mem::take(&mut self.out.obs);
        for (i, out) in obs.chunks_exact_mut(d).enumerate() {
            self.write_observation(i, out);
        }
        self.out.obs = obs;
    }

    /// Every searcher's territory among the agents it hears (its own side's when roles are known,
    /// everyone's when not) over the cells it believes unvisited, and every adversary's pursuit of
    /// the nearest searcher: an adversary claims no cells, so a territory would tell it nothing,
    /// while the way to the searchers is what the shadowing adversary plays by. With `trap_aim` an
    /// adversary's pursuit leads where the trapping adversary would go instead, where it has an aim.
    fn find_territories(&mut self) {
        let Setup { map, roles, cfg, .. } = &self.setup;
        let positions = &self.ep.positions;
        let len = territory::TERRITORY_LEN;
        let searchers: Vec<Pos> =
            positions.iter().zip(roles).filter(|(_, r)| **r == Role::Cooperative).map(|(p, _)| *p).collect();
        let to_searchers = roles.contains(&Role::Adversary).then(|| bfs(map, searchers.iter().copied()));
        // With `trap_aim`, where each adversary (in index order) would go as the trapping adversary.
        let mut aims = if cfg.trap_aim && to_searchers.is_some() {
            let holders: Vec<Pos> =
                (0..positions.len()).filter(|&i| roles[i] == Role::Adversary).map(|i| positions[i]).collect();
            holds(map, &self.setup.cuts, &self.ep.team_visits, &searchers, &holders)
        } else {
            Vec::new()
        }
        .into_iter();
        for i in 0..positions.len() {
            let out = &mut self.out.territories[i * len..(i + 1) * len];
            if let (Role::Adversary, Some(to_searchers)) = (roles[i], &to_searchers) {
                match aims.next().flatten() {
                    Some(goal) => territory::aim(map, positions[i], goal, out),
                    None => territory::pursuit(map, positions[i], to_searchers, out),
                }
                continue;
            }
            let others: Vec<Pos> = (0..positions.len())
                .filter(|&j| {
                    j != i
                        && (!cfg.roles_known || roles[j] == roles[i])
                        && comms::linked(map, positions[i], positions[j], cfg.comm_radius)
                })
                .map(|j| positions[j])
                .collect();
            let beside: Vec<Pos> = if cfg.plan_around {
                positions.iter().copied().filter(|q| q.manhattan(positions[i]) == 1).collect()
            } else {
                Vec::new()
            };
            let memory = &self.ep.beliefs.told(i, roles[i]).memory;
            territory::territory(map, positions[i], &others, &beside, |p| !memory.is_visited(p), out);
        }
    }

    /// The critic's global state (SPEC 1.8 in reference mode).
    pub fn state(&self) -> Vec<f32> {
        let mut out = vec![0.0; self.state_dim()];
        self.write_state(&mut out);
        out
    }

    /// What agent `i` was told: its own copy when the scenario keeps copies and `i` is
    /// cooperative, else the team's knowledge.
    fn told(&self, i: usize) -> &Knowledge {
        self.ep.beliefs.told(i, self.setup.roles[i])
    }

    /// What agent `i` trusts: its trusted copy when the scenario keeps copies and `i` is
    /// cooperative, else the team's knowledge.
    fn trusted(&self, i: usize) -> &Knowledge {
        self.ep.beliefs.trusted(i, self.setup.roles[i])
    }

    /// The targets agent `i` believes found: its own copy when the scenario keeps copies and `i`
    /// is cooperative, else the team board.
    pub fn board_of(&self, i: usize) -> &[bool] {
        &self.told(i).board
    }

    /// The team's visits as agent `i`'s observation shows them (padded grid, 1.0 or 0.0).
    pub(crate) fn team_grid_of(&self, i: usize) -> &[f32] {
        &self.told(i).grid
    }

    /// What agent `i` trusts of the team's visits (padded grid, 1.0 or 0.0): its trusted copy when
    /// the scenario keeps copies and `i` is cooperative, else the team's visits.
    pub(crate) fn trusted_grid_of(&self, i: usize) -> &[f32] {
        &self.trusted(i).grid
    }

    /// The targets agent `i` trusts are found: its trusted copy's board when the scenario keeps
    /// copies and `i` is cooperative, else the team board.
    pub fn trusted_board_of(&self, i: usize) -> &[bool] {
        &self.trusted(i).board
    }

    /// Whether agent `i` believes the team has visited `p`: what it was told when the scenario
    /// keeps copies, or only what it trusts when `trusting`; without copies, the team's visits.
    pub fn believes_visited(&self, i: usize, p: Pos, trusting: bool) -> bool {
        self.ep.beliefs.believes_visited(i, p, trusting)
    }

    /// Every agent's copies, when the scenario keeps them.
    pub fn copies(&self) -> Option<&Copies> {
        self.ep.beliefs.copies()
    }

    /// The pairs `(a, b)`, `a < b`, that hear each other this step (every pair without a radius).
    pub fn links(&self) -> Vec<(usize, usize)> {
        self.ep.beliefs.links(self.ep.positions.len())
    }

    /// What cooperative agent `i`'s copy holds that is false: targets reported found that are
    /// missing, and cells reported visited that no cooperative agent stood on. Empty without copies
    /// and for adversaries.
    pub fn false_claims(&self, i: usize) -> FalseClaims {
        let mut out = FalseClaims::default();
        if self.copies().is_none() || self.setup.roles[i] != Role::Cooperative {
            return out;
        }
        let told = self.told(i);
        let (map, ep) = (&self.setup.map, &self.ep);
        out.targets = (0..ep.targets.len()).filter(|&m| told.board[m] && ep.found_at[m].is_none()).collect();
        out.cells =
            map.free_cells().filter(|&p| told.memory.is_visited(p) && ep.team_visits[map.index(p)] == 0).collect();
        out
    }

    /// Current observations, agent-major.
    pub fn observations(&self) -> &[f32] {
        &self.out.obs
    }

    /// Length of one agent's observation.
    pub fn obs_dim(&self) -> usize {
        self.setup.obs_dim
    }

    /// Length of the global state.
    pub fn state_dim(&self) -> usize {
        let Setup { map, roles, cfg, .. } = &self.setup;
        state_dim(cfg.observation, roles.len(), self.ep.targets.len(), map.rows(), map.cols())
    }

    /// The map.
    pub fn map(&self) -> &Map {
        &self.setup.map
    }

    /// The environment settings.
    pub fn config(&self) -> &EnvConfig {
        &self.setup.cfg
    }

    /// Each agent's role.
    pub fn roles(&self) -> &[Role] {
        &self.setup.roles
    }

    /// Each agent's cell.
    pub fn positions(&self) -> &[Pos] {
        &self.ep.positions
    }

    /// This episode's true target cells.
    pub fn targets(&self) -> &[Pos] {
        &self.ep.targets
    }

    /// The step at which each target was found by a cooperative agent.
    pub fn found_at(&self) -> &[Option<u32>] {
        &self.ep.found_at
    }

    /// The map's cut cells: where an agent standing splits the free cells into parts.
    pub fn cuts(&self) -> &Cuts {
        &self.setup.cuts
    }

    /// The team board: targets reported found, truthfully or spoofed.
    pub fn board(&self) -> &[bool] {
        &self.ep.beliefs.team().board
    }

    /// Cooperative visits of each cell this episode, row-major.
    pub fn team_visits(&self) -> &[u32] {
        &self.ep.team_visits
    }

    /// The cooperative team's memory of visited cells and its distance field.
    pub fn team_memory(&self) -> &TeamMemory {
        &self.ep.beliefs.team().memory
    }

    /// Whether agent `i` has stood on `p` this episode (its own memory).
    pub fn visited(&self, i: usize, p: Pos) -> bool {
        self.ep.memory[i * self.setup.padded_len + observe::padded_index(&self.setup.map, p)] > 0.0
    }

    /// Flow-time bookkeeping of the last step.
    pub fn info(&self) -> &Info {
        &self.ep.info
    }

    /// True once the episode terminated or was truncated.
    pub fn is_over(&self) -> bool {
        self.ep.over
    }

    /// The environment's random stream (policies that need randomness use their own).
    pub fn rng_mut(&mut self) -> &mut Rng {
        &mut self.ep.rng
    }
}

#[cfg(test)]
mod comms_tests;
#[cfg(test)]
mod tests;
