//! Each agent walks to the nearest cell it has not visited itself, with no communication; where
//! the scenario keeps copies of the team's knowledge, to the nearest its copy does not report
//! visited (all of it, or only what it trusts).

use super::plan::{PathTree, StuckGuard, random_action};
use super::{Policy, PolicyMemory};
use crate::Result;
use crate::env::{Action, Env};
use crate::map::Pos;
use crate::rng::Rng;

/// Each agent heads for the nearest cell of its own memory's unvisited ones (ties: first in BFS
/// order up, down, left, right) and keeps that goal until it stands on it.
///
/// Agents plan on the terrain, with the cells of agents right beside them counted as walls (so two
/// agents meeting head-on in a corridor pick goals on their own sides); when still blocked for
/// [`PATIENCE`](NearestUnvisited::PATIENCE) steps in a row they take one random move. Once an
/// agent has visited everything it can reach it walks at random.
///
/// Where the scenario keeps copies ([`crate::EnvConfig::keeps_copies`]: a communication radius or
/// falsifying adversaries), "unvisited" is what the agent's copy says: a cell a teammate in range
/// reported is skipped, and so is one an adversary claimed. The trusting variant reads only what
/// the agent trusts (its own visits, and its teammates' when roles are known).
#[derive(Debug, Clone, Default)]
pub struct NearestUnvisited {
    trusting: bool,
    goals: Vec<Option<Pos>>,
    stuck: StuckGuard,
}

impl NearestUnvisited {
    /// Steps without moving before a random move breaks a deadlock.
    pub const PATIENCE: u32 = StuckGuard::PATIENCE;

    /// The variant that believes only its own and its known teammates' reports.
    pub fn trusting() -> Self {
        Self { trusting: true, ..Self::default() }
    }
}

impl Policy for NearestUnvisited {
    fn name(&self) -> &str {
        if self.trusting { "nearest-trusting" } else { "nearest" }
    }

    fn reset(&mut self, env: &Env) {
        self.goals = vec![None; env.roles().len()];
        self.stuck.reset(env.roles().len());
    }

    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        let map = env.map();
        let copies = env.config().keeps_copies();
        let visited =
            |i: usize, q: Pos| if copies { env.believes_visited(i, q, self.trusting) } else { env.visited(i, q) };
        for &i in agents {
            let p = env.positions()[i];
            if self.stuck.is_stuck(i, p) {
                out[i] = random_action(env, rng);
                continue;
            }
            let tree = PathTree::for_agent(env, i);
            // Without copies a goal stays unvisited until this agent stands on it, so it needs
            // replanning only then or while an agent beside this one cuts it off; with copies a
            // message can mark it visited too, which the same check sees.
            let goal = self.goals[i]
                .filter(|&g| !visited(i, g) && tree.dist(map, g).is_some())
                .or_else(|| tree.nearest(|q| !visited(i, q)));
            self.goals[i] = goal;
            out[i] = goal.and_then(|g| tree.first_move(map, g)).unwrap_or_else(|| random_action(env, rng));
        }
    }

    fn memory(&self) -> PolicyMemory {
        let (last, still) = self.stuck.parts();
        PolicyMemory { goals: self.goals.iter().map(|g| g.map(|g| (g.row, g.col))).collect(), last, still }
    }

    fn restore_memory(&mut self, memory: &PolicyMemory) -> Result<()> {
        let stuck = StuckGuard::from_parts(&memory.last, &memory.still)
            .filter(|_| memory.goals.len() == memory.last.len())
            .ok_or_else(|| PolicyMemory::mismatch(self.name()))?;
        self.goals = memory.goals.iter().map(|g| g.map(|(r, c)| Pos::new(r.into(), c.into()))).collect();
        self.stuck = stuck;
        Ok(())
    }
}
