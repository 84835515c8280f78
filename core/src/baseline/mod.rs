//! Classical policies that need no learning, the references beside every learned result
//! (DECISIONS "Evaluation"): a random walk, each agent to its nearest unvisited cell, a coordinated
//! frontier planner, and two adversaries, random and shadowing.
//!
//! A policy sees the environment read-only and writes one action per agent it controls. The
//! cooperative policies know the map, the agents' cells and the visit memories, never where the
//! targets are: only the oracle ([`crate::oracle`]) knows that.

mod frontier;
mod nearest;
mod plan;
mod random;
mod shadow;

pub use frontier::Frontier;
pub use nearest::NearestUnvisited;
pub use random::{Random, Still};
pub use shadow::Shadow;

use crate::env::{Action, Env};
use crate::rng::Rng;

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
}

/// The names [`by_name`] accepts.
pub const NAMES: [&str; 6] = ["random", "nearest", "nearest-trusting", "frontier", "shadow", "none"];

/// A classical policy by name: `random`, `nearest` (nearest unvisited cell, own memory, or its
/// copy of the team's knowledge where the scenario keeps copies), `nearest-trusting` (the same,
/// believing only its own and its known teammates' reports),
/// `frontier` (coordinated frontier planner), `shadow` (follow the nearest cooperative agent) or
/// `none` (stand still: the closest an env can come to having no adversary, see [`Still`]).
pub fn by_name(name: &str) -> Option<Box<dyn Policy>> {
    Some(match name {
        "random" => Box::new(Random),
        "nearest" => Box::new(NearestUnvisited::default()),
        "nearest-trusting" => Box::new(NearestUnvisited::trusting()),
        "frontier" => Box::new(Frontier::default()),
        "shadow" => Box::new(Shadow),
        "none" => Box::new(Still),
        _ => return None,
    })
}

#[cfg(test)]
mod tests;
