//! The search-and-rescue gridworld (SPEC 1 with the fixes of DECISIONS "Environment"), with
//! Gymnasium / PettingZoo-parallel semantics in concrete types: `reset(seed)`, `step(&actions)`,
//! and `state()` for the centralised critic.
//!
//! One step: each action may be replaced by a random one (`random_transition`); all agents move at
//! once; collisions are resolved so no two agents share a cell and none swap; a cooperative agent on
//! a missing target finds it; an adversary on one spoofs the team board (when spoofing is on); the
//! rewards of the scenario's structure are computed; the episode terminates when every target is
//! found (when `stop_when_found`) and is truncated at `episode_length`.

pub mod comms;
mod memory;
mod motion;
mod observe;
mod snapshot;
mod territory;
mod trace;
mod vec;

pub use comms::{Copies, Knowledge};
pub use memory::TeamMemory;
pub use motion::{Action, DOWN, LEFT, RIGHT, STAY, UP, resolve_collisions, target_cell};
pub use observe::{CHANNELS_DIM, LOCAL_RADIUS, SIGHT, obs_dim, state_dim};
pub use snapshot::{EnvSnapshot, RngState};
pub use trace::TraceHash;
pub use vec::VecEnv;

use rand::{Rng as _, SeedableRng};

use crate::map::{Map, Pos, bfs};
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

/// One gridworld environment.
#[derive(Debug, Clone)]
pub struct Env {
    map: Map,
    roles: Vec<Role>,
    cfg: EnvConfig,
    rng: Rng,
    wall_masks: Vec<u8>,
    target_candidates: Vec<Pos>,
    obs_dim: usize,
    // Episode state.
    positions: Vec<Pos>,
    next: Vec<Pos>,
    targets: Vec<Pos>,
    found_at: Vec<Option<u32>>,
    board: Vec<bool>,
    team_visits: Vec<u32>,
    /// The team's visits with the distance field the memory observation reads.
    team: TeamMemory,
    /// The team's visits, 1.0 or 0.0, on the padded grid (the memory observation's window).
    team_grid: Vec<f32>,
    /// Each agent's summary of the team memory (memory observation), agent-major.
    summaries: Vec<f32>,
    /// Each agent's summary of what it trusts (channels observation), agent-major.
    trusted_summaries: Vec<f32>,
    /// Each agent's territory (channels observation), agent-major.
    territories: Vec<f32>,
    /// Each agent's visits this episode, 1.0 or 0.0, on the padded grid (agent-major).
    memory: Vec<f32>,
    /// Each agent's own copy of the team's knowledge, when the scenario keeps copies
    /// (a finite communication radius, or falsifying adversaries); otherwise `board` and `team`
    /// are everyone's.
    copies: Option<Copies>,
    padded_walls: Vec<f32>,
    padded_len: usize,
    over: bool,
    // Output buffers.
    obs: Vec<f32>,
    rewards: Vec<f32>,
    info: Info,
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
        let team = TeamMemory::new(&map, &reachable);
        let copies = scenario.env.keeps_copies().then(|| Copies::new(n, m, &team, padded.len()));
        let mut env = Self {
            wall_masks: observe::wall_masks(&map),
            target_candidates,
            obs_dim,
            positions: map.starts().to_vec(),
            next: vec![Pos::new(0, 0); n],
            targets: map.targets().to_vec(),
            found_at: vec![None; m],
            board: vec![false; m],
            team_visits: vec![0; map.len()],
            team,
            copies,
            summaries: vec![0.0; n * memory::SUMMARY_LEN],
            trusted_summaries: vec![0.0; n * memory::SUMMARY_LEN],
            territories: vec![0.0; n * territory::TERRITORY_LEN],
            team_grid: vec![0.0; padded.len()],
            memory: vec![0.0; n * padded.len()],
            padded_len: padded.len(),
            padded_walls: padded,
            over: false,
            obs: vec![0.0; n * obs_dim],
            rewards: vec![0.0; n],
            info: Info::default(),
            scratch: Vec::with_capacity(n),
            rng: Rng::seed_from_u64(seed),
            roles: scenario.roles.clone(),
            cfg: scenario.env.clone(),
            map,
        };
        env.reset(None);
        env
    }

    /// Starts a new episode; `Some(seed)` reseeds the environment's stream first.
    pub fn reset(&mut self, seed: Option<u64>) -> &[f32] {
        if let Some(seed) = seed {
            self.rng = Rng::seed_from_u64(seed);
        }
        self.positions.copy_from_slice(self.map.starts());
        self.place_targets();
        self.found_at.fill(None);
        self.board.fill(false);
        self.team_visits.fill(0);
        self.team.clear();
        self.team_grid.fill(0.0);
        self.memory.fill(0.0);
        if let Some(copies) = &mut self.copies {
            copies.clear();
        }
        self.over = false;
        self.info = Info::default();
        for i in 0..self.positions.len() {
            self.visit(i);
        }
        self.exchange();
        self.observe_all();
        &self.obs
    }

    fn place_targets(&mut self) {
        let originals = self.map.targets();
        match self.cfg.targets {
            TargetMode::Fixed => self.targets.copy_from_slice(originals),
            TargetMode::Random | TargetMode::Box { .. } => {
                for (m, &og) in originals.iter().enumerate() {
                    let taken = &self.targets[..m];
                    let ok = |p: &Pos| match self.cfg.targets {
                        TargetMode::Box { radius } => {
                            p.row.abs_diff(og.row) < radius && p.col.abs_diff(og.col) < radius && !taken.contains(p)
                        }
                        _ => !taken.contains(p),
                    };
                    let count = self.target_candidates.iter().filter(|p| ok(p)).count();
                    // The letter's own cell is always a candidate, so `count >= 1` unless an earlier
                    // target took it; then fall back to the letter itself (never empty-handed).
                    self.targets[m] = if count == 0 {
                        og
                    } else {
                        let pick = self.rng.random_range(0..count);
                        self.target_candidates.iter().filter(|p| ok(p)).nth(pick).copied().unwrap_or(og)
                    };
                }
            }
        }
    }

    /// Records that agent `i` stands on its cell: own memory, and the team count if cooperative.
    fn visit(&mut self, i: usize) {
        let p = self.positions[i];
        let idx = self.map.index(p);
        self.memory[i * self.padded_len + observe::padded_index(&self.map, p)] = 1.0;
        if let Some(copies) = &mut self.copies {
            copies.record_visit(&self.map, i, self.roles[i], p, self.cfg.falsify);
        }
        if self.roles[i] == Role::Cooperative {
            self.team_visits[idx] += 1;
            if self.team.visit(p) {
                self.team_grid[observe::padded_index(&self.map, p)] = 1.0;
            }
        }
    }

    /// Advances every agent by one action; `actions[i]` is agent `i`'s action.
    pub fn step(&mut self, actions: &[Action]) -> Result<Step<'_>> {
        let n = self.positions.len();
        if actions.len() != n {
            return Err(Error::Actions(format!("{} actions for {n} agents", actions.len())));
        }
        if self.over {
            return Err(Error::Actions("the episode is over; call reset".into()));
        }
        let n_actions = self.cfg.n_actions() as u8;
        for (i, &a) in actions.iter().enumerate() {
            if a >= n_actions {
                return Err(Error::Actions(format!("agent {i}: action {a} is not below {n_actions}")));
            }
            let a = if self.cfg.random_transition > 0.0 && self.rng.random::<f32>() < self.cfg.random_transition {
                self.rng.random_range(0..n_actions)
            } else {
                a
            };
            self.next[i] = target_cell(&self.map, self.positions[i], a);
        }
        resolve_collisions(&self.positions, &mut self.next, &mut self.rng);
        std::mem::swap(&mut self.positions, &mut self.next);
        self.info.t += 1;
        let t = self.info.t;
        for i in 0..n {
            self.visit(i);
        }

        let (mut newly_found, mut newly_spoofed) = (0, 0);
        for m in 0..self.targets.len() {
            if self.found_at[m].is_some() {
                continue;
            }
            let target = self.targets[m];
            let Some(i) = self.positions.iter().position(|&p| p == target) else { continue };
            if self.roles[i] == Role::Cooperative {
                self.found_at[m] = Some(t);
                self.board[m] = true;
                newly_found += 1;
                if let Some(copies) = &mut self.copies {
                    copies.record_find(i, m);
                }
            } else if self.cfg.spoofing && !self.board[m] {
                // DECISIONS "Spoofing": the adversary reports the target found although it is missing.
                self.board[m] = true;
                newly_spoofed += 1;
            }
            if self.roles[i] == Role::Adversary
                && self.cfg.spoofing
                && let Some(copies) = &mut self.copies
            {
                // With copies, what the adversary claims reaches only the agents it is linked with.
                copies.record_spoof(i, m);
            }
        }
        let all_found = self.found_at.iter().all(Option::is_some);
        let completed = all_found && newly_found > 0;
        if completed {
            self.info.all_found_at = Some(t);
        }
        let terminated = all_found && self.cfg.stop_when_found;
        let truncated = !terminated && t >= self.cfg.episode_length;
        self.compute_rewards(newly_found, completed, truncated && !all_found);
        self.info.newly_found = newly_found;
        self.info.newly_spoofed = newly_spoofed;
        self.over = terminated || truncated;
        self.exchange();
        self.observe_all();
        Ok(Step { observations: &self.obs, rewards: &self.rewards, terminated, truncated, info: &self.info })
    }

    fn compute_rewards(&mut self, newly_found: u32, completed: bool, failed: bool) {
        let (coop, adv) = match self.cfg.reward {
            RewardStructure::Baseline => {
                self.scratch.clear();
                self.scratch.extend(
                    self.positions.iter().zip(&self.roles).filter(|(_, r)| **r == Role::Cooperative).map(|(p, _)| *p),
                );
                let missing: Vec<Pos> =
                    self.targets.iter().zip(&self.found_at).filter(|(_, f)| f.is_none()).map(|(p, _)| *p).collect();
                (
                    reward::baseline_cooperative(newly_found as usize, completed, failed),
                    reward::baseline_adversary(&self.scratch, &missing, self.map.rows(), self.map.cols()),
                )
            }
            RewardStructure::Coverage => {
                let visits = self
                    .positions
                    .iter()
                    .zip(&self.roles)
                    .filter(|(_, r)| **r == Role::Cooperative)
                    .map(|(p, _)| self.team_visits[self.map.index(*p)]);
                (reward::coverage_cooperative(visits.clone()), reward::coverage_adversary(visits))
            }
        };
        self.info.coop_reward = coop;
        self.info.adv_reward = adv;
        for (r, role) in self.rewards.iter_mut().zip(&self.roles) {
            *r = if *role == Role::Cooperative { coop } else { adv };
        }
    }

    /// The step's messages, when the scenario keeps copies.
    fn exchange(&mut self) {
        if let Some(copies) = &mut self.copies {
            copies.exchange(&self.map, &self.positions, &self.roles, self.cfg.comm_radius, self.cfg.roles_known);
        }
    }

    fn observe_all(&mut self) {
        let mode = self.cfg.observation;
        if matches!(mode, ObsMode::Memory | ObsMode::Channels) {
            let len = memory::SUMMARY_LEN;
            match &mut self.copies {
                None => {
                    self.team.summarize(&self.map, &self.positions, &mut self.summaries);
                    if mode == ObsMode::Channels {
                        // Without copies everyone's knowledge is the team's: what is told is trusted.
                        self.trusted_summaries.copy_from_slice(&self.summaries);
                    }
                }
                Some(copies) => {
                    for (i, &p) in self.positions.iter().enumerate() {
                        let out = &mut self.summaries[i * len..(i + 1) * len];
                        let trusted_out = &mut self.trusted_summaries[i * len..(i + 1) * len];
                        match self.roles[i] {
                            Role::Cooperative => {
                                copies.told_mut(i).memory.summarize(&self.map, &[p], out);
                                if mode == ObsMode::Channels {
                                    copies.trusted_mut(i).memory.summarize(&self.map, &[p], trusted_out);
                                }
                            }
                            Role::Adversary => {
                                self.team.summarize(&self.map, &[p], out);
                                trusted_out.copy_from_slice(out);
                            }
                        }
                    }
                }
            }
        }
        if mode == ObsMode::Channels {
            self.find_territories();
        }
        let d = self.obs_dim;
        let mut obs = std::mem::take(&mut self.obs);
        for (i, out) in obs.chunks_exact_mut(d).enumerate() {
            self.write_observation(i, out);
        }
        self.obs = obs;
    }

    /// Every agent's territory among the agents it hears (its own side's when roles are known,
    /// everyone's when not) over the cells it believes unvisited.
    fn find_territories(&mut self) {
        let len = territory::TERRITORY_LEN;
        for i in 0..self.positions.len() {
            let others: Vec<Pos> = (0..self.positions.len())
                .filter(|&j| {
                    j != i
                        && (!self.cfg.roles_known || self.roles[j] == self.roles[i])
                        && comms::linked(&self.map, self.positions[i], self.positions[j], self.cfg.comm_radius)
                })
                .map(|j| self.positions[j])
                .collect();
            let memory = match &self.copies {
                Some(c) if self.roles[i] == Role::Cooperative => &c.told(i).memory,
                _ => &self.team,
            };
            let out = &mut self.territories[i * len..(i + 1) * len];
            territory::territory(&self.map, self.positions[i], &others, |p| !memory.is_visited(p), out);
        }
    }

    /// The critic's global state (SPEC 1.8 in reference mode).
    pub fn state(&self) -> Vec<f32> {
        let mut out = vec![0.0; self.state_dim()];
        self.write_state(&mut out);
        out
    }

    /// The targets agent `i` believes found: its own copy when the scenario keeps copies and `i`
    /// is cooperative, else the team board.
    pub fn board_of(&self, i: usize) -> &[bool] {
        match &self.copies {
            Some(c) if self.roles[i] == Role::Cooperative => &c.told(i).board,
            _ => &self.board,
        }
    }

    /// The team's visits as agent `i`'s observation shows them (padded grid, 1.0 or 0.0).
    pub(crate) fn team_grid_of(&self, i: usize) -> &[f32] {
        match &self.copies {
            Some(c) if self.roles[i] == Role::Cooperative => &c.told(i).grid,
            _ => &self.team_grid,
        }
    }

    /// What agent `i` trusts of the team's visits (padded grid, 1.0 or 0.0): its trusted copy when
    /// the scenario keeps copies and `i` is cooperative, else the team's visits.
    pub(crate) fn trusted_grid_of(&self, i: usize) -> &[f32] {
        match &self.copies {
            Some(c) if self.roles[i] == Role::Cooperative => &c.trusted(i).grid,
            _ => &self.team_grid,
        }
    }

    /// The targets agent `i` trusts are found: its trusted copy's board when the scenario keeps
    /// copies and `i` is cooperative, else the team board.
    pub fn trusted_board_of(&self, i: usize) -> &[bool] {
        match &self.copies {
            Some(c) if self.roles[i] == Role::Cooperative => &c.trusted(i).board,
            _ => &self.board,
        }
    }

    /// Whether agent `i` believes the team has visited `p`: what it was told when the scenario
    /// keeps copies, or only what it trusts when `trusting`; without copies, the team's visits.
    pub fn believes_visited(&self, i: usize, p: Pos, trusting: bool) -> bool {
        match &self.copies {
            Some(c) if trusting => c.trusted(i).memory.is_visited(p),
            Some(c) => c.told(i).memory.is_visited(p),
            None => self.team_visits[self.map.index(p)] > 0,
        }
    }

    /// Every agent's copies, when the scenario keeps them.
    pub fn copies(&self) -> Option<&Copies> {
        self.copies.as_ref()
    }

    /// The pairs `(a, b)`, `a < b`, that hear each other this step (every pair without a radius).
    pub fn links(&self) -> Vec<(usize, usize)> {
        match &self.copies {
            Some(c) => c.links().to_vec(),
            None => {
                let n = self.positions.len();
                (0..n).flat_map(|a| (a + 1..n).map(move |b| (a, b))).collect()
            }
        }
    }

    /// What cooperative agent `i`'s copy holds that is false: targets reported found that are
    /// missing, and cells reported visited that no cooperative agent stood on. Empty without copies
    /// and for adversaries.
    pub fn false_claims(&self, i: usize) -> FalseClaims {
        let mut out = FalseClaims::default();
        let Some(c) = self.copies.as_ref().filter(|_| self.roles[i] == Role::Cooperative) else { return out };
        let told = c.told(i);
        out.targets = (0..self.targets.len()).filter(|&m| told.board[m] && self.found_at[m].is_none()).collect();
        out.cells = self
            .map
            .free_cells()
            .filter(|&p| told.memory.is_visited(p) && self.team_visits[self.map.index(p)] == 0)
            .collect();
        out
    }

    /// Current observations, agent-major.
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }

    /// Length of one agent's observation.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Length of the global state.
    pub fn state_dim(&self) -> usize {
        state_dim(self.cfg.observation, self.roles.len(), self.targets.len(), self.map.rows(), self.map.cols())
    }

    /// The map.
    pub fn map(&self) -> &Map {
        &self.map
    }

    /// The environment settings.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// Each agent's role.
    pub fn roles(&self) -> &[Role] {
        &self.roles
    }

    /// Each agent's cell.
    pub fn positions(&self) -> &[Pos] {
        &self.positions
    }

    /// This episode's true target cells.
    pub fn targets(&self) -> &[Pos] {
        &self.targets
    }

    /// The step at which each target was found by a cooperative agent.
    pub fn found_at(&self) -> &[Option<u32>] {
        &self.found_at
    }

    /// The team board: targets reported found, truthfully or spoofed.
    pub fn board(&self) -> &[bool] {
        &self.board
    }

    /// Cooperative visits of each cell this episode, row-major.
    pub fn team_visits(&self) -> &[u32] {
        &self.team_visits
    }

    /// The cooperative team's memory of visited cells and its distance field.
    pub fn team_memory(&self) -> &TeamMemory {
        &self.team
    }

    /// Whether agent `i` has stood on `p` this episode (its own memory).
    pub fn visited(&self, i: usize, p: Pos) -> bool {
        self.memory[i * self.padded_len + observe::padded_index(&self.map, p)] > 0.0
    }

    /// Flow-time bookkeeping of the last step.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// True once the episode terminated or was truncated.
    pub fn is_over(&self) -> bool {
        self.over
    }

    /// The environment's random stream (policies that need randomness use their own).
    pub fn rng_mut(&mut self) -> &mut Rng {
        &mut self.rng
    }
}

#[cfg(test)]
mod comms_tests;
#[cfg(test)]
mod tests;
