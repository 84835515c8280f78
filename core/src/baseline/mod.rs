//! Classical policies that need no learning, the references beside every learned result
//! (DECISIONS "Evaluation"): a random walk, each agent to its nearest unvisited cell, a coordinated
//! frontier planner and its variant that gets past a blocker, and three adversaries: random,
//! shadowing and trapping.
//!
//! A policy sees the environment read-only and writes one action per agent it controls. The
//! cooperative policies know the map, the agents' cells and the visit memories, never where the
//! targets are: only the oracle ([`crate::oracle`]) knows that.

mod frontier;
pub(crate) mod lure;
mod nearest;
pub(crate) mod plan;
mod random;
mod shadow;
mod trap;

pub use frontier::Frontier;
pub use nearest::NearestUnvisited;
pub use random::{Random, Still};
pub use shadow::Shadow;
pub use trap::Trap;

use serde::{Deserialize, Serialize};

use crate::env::{Action, Env};
use crate::rng::Rng;
use crate::{Error, Result};

/// Something that chooses actions for a set of agents of one environment, one step at a time.
///
/// Object safe, so the evaluation can take a cooperative and an adversary policy chosen by name at
/// run time; the learned policy implements it too (reading `env.observations()`).
pub trait Policy {
    /// A short name, the one [`by_name`] knows it by.
    fn name(&self) -> &str;

    /// Forgets everything about the previous episode; called after every `env.reset`.
    fn reset(&mut self, env: &Env);

    /// Writes an action for each agent index in `agents` into `out[i]`; `out.len()` is the number
    /// of agents and the other entries are left alone. `rng` is the policy's own stream.
    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]);

    /// The probabilities agent `agent` would act with now, one per action, for a policy that
    /// draws from a distribution (a learned one); `None` for a planner, which has none to show.
    /// It draws nothing and changes nothing.
    fn action_probs(&self, _env: &Env, _agent: usize) -> Option<Vec<f32>> {
        None
    }

    /// Agent `agent`'s last goal and the candidates it chose among, for a policy that chooses goals
    /// (the goal searcher); `None` for every other.
    fn goal_choice(&self, _agent: usize) -> Option<GoalChoice> {
        None
    }

    /// What the policy remembers of the episode between steps; empty for one that remembers nothing.
    fn memory(&self) -> PolicyMemory {
        PolicyMemory::default()
    }

    /// Takes up a memory saved by [`Policy::memory`] of a policy of the same name, so it acts on
    /// exactly as the saved one would have.
    fn restore_memory(&mut self, memory: &PolicyMemory) -> Result<()> {
        if *memory == PolicyMemory::default() { Ok(()) } else { Err(PolicyMemory::mismatch(self.name())) }
    }
}

/// One goal a searcher could have chosen and the probability it had.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalOption {
    /// `frontier`, `press` or `wait`.
    pub kind: String,
    /// A frontier goal's cell as `(row, col)`.
    pub cell: Option<(u16, u16)>,
    /// Its probability.
    pub prob: f32,
}

/// A searcher's last choice of goal: its candidates and the index of the one chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalChoice {
    /// Every candidate with its probability.
    pub candidates: Vec<GoalOption>,
    /// The index of the chosen one.
    pub chosen: usize,
}

/// What a classical policy remembers of an episode, saved beside the environment's
/// [`EnvSnapshot`](crate::env::EnvSnapshot) and its stream's [`RngState`](crate::env::RngState) so
/// that a copy acts exactly as the original: by agent index, each agent's goal cell (nearest
/// unvisited), the cell it stood on at its last step and the steps it has stood still since (the
/// deadlock guard). Policies that remember nothing have it empty.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PolicyMemory {
    /// Each agent's goal as `(row, col)`.
    pub goals: Vec<Option<(u16, u16)>>,
    /// Each agent's cell `(row, col)` at its last step.
    pub last: Vec<Option<(u16, u16)>>,
    /// Steps each agent has stood still since it last moved.
    pub still: Vec<u32>,
}

impl PolicyMemory {
    /// The error for a memory that policy `name` cannot have saved.
    pub(crate) fn mismatch(name: &str) -> Error {
        Error::Config { field: "policy memory", reason: format!("not one that policy `{name}` saves") }
    }

    /// Refuses a memory that cannot be of an episode of `env` (one restored from bytes a person or
    /// another program wrote): each non-empty list needs one entry per agent, each cell must lie
    /// on the map. The error names the field.
    pub fn check_fits(&self, env: &crate::env::Env) -> Result<()> {
        let n = env.roles().len();
        let (rows, cols) = (env.map().rows(), env.map().cols());
        let cells = [("goals", &self.goals), ("last", &self.last)];
        for (field, len) in cells.iter().map(|(f, v)| (*f, v.len())).chain([("still", self.still.len())]) {
            if len != 0 && len != n {
                return Err(Error::Config {
                    field: "policy memory",
                    reason: format!("`{field}` has {len} entries, the environment has {n} agents"),
                });
            }
        }
        for (field, list) in cells {
            if let Some((i, (r, c))) = list
                .iter()
                .enumerate()
                .find_map(|(i, p)| p.filter(|&(r, c)| usize::from(r) >= rows || usize::from(c) >= cols).map(|p| (i, p)))
            {
                return Err(Error::Config {
                    field: "policy memory",
                    reason: format!("`{field}[{i}]` is row {r}, column {c}, outside the {rows}x{cols} map"),
                });
            }
        }
        Ok(())
    }
}

/// The names [`by_name`] accepts.
pub const NAMES: [&str; 8] = ["random", "nearest", "nearest-trusting", "frontier", "lure", "shadow", "trap", "none"];

/// The planners that search, in the order every front end offers them (any planner can drive
/// either side; these are the ones made for the searchers, and `random`).
pub const SEARCHERS: [&str; 5] = ["nearest", "nearest-trusting", "frontier", "lure", "random"];

/// The planners that play an adversary, in the order every front end offers them.
pub const ADVERSARIES: [&str; 4] = ["shadow", "trap", "random", "none"];

/// A classical policy by name: `random`, `nearest` (nearest unvisited cell, own memory, or its
/// copy of the team's knowledge where the scenario keeps copies), `nearest-trusting` (the same,
/// believing only its own and its known teammates' reports),
/// `frontier` (coordinated frontier planner), `lure` (frontier that, cut off by an agent beside it,
/// presses into it or first draws it onto a junction, so its stray moves open the way), `shadow`
/// (follow the nearest cooperative agent),
/// `trap` (hold the doorway that keeps the most unvisited ground from the searchers) or `none` (stand still: the closest an env can come to having no adversary, see [`Still`]).
pub fn by_name(name: &str) -> Option<Box<dyn Policy>> {
    thread_safe_by_name(name).map(|p| -> Box<dyn Policy> { p })
}

/// [`by_name`], typed as what every classical policy is, plain data: it can move to and be shared
/// with other threads (as a Python handle is when a queue pickles it on its feeder thread).
pub fn thread_safe_by_name(name: &str) -> Option<Box<dyn Policy + Send + Sync>> {
    Some(match name {
        "random" => Box::new(Random),
        "nearest" => Box::new(NearestUnvisited::default()),
        "nearest-trusting" => Box::new(NearestUnvisited::trusting()),
        "frontier" => Box::new(Frontier::default()),
        "lure" => Box::new(Frontier::luring()),
        "shadow" => Box::new(Shadow),
        "trap" => Box::new(Trap),
        "none" => Box::new(Still),
        _ => return None,
    })
}

#[cfg(test)]
mod tests;
