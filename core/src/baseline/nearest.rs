//! Each agent walks to the nearest cell it has not visited itself, with no communication.

use super::Policy;
use super::plan::{PathTree, StuckGuard, random_action};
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
#[derive(Debug, Clone, Default)]
pub struct NearestUnvisited {
    goals: Vec<Option<Pos>>,
    stuck: StuckGuard,
}

impl NearestUnvisited {
    /// Steps without moving before a random move breaks a deadlock.
    pub const PATIENCE: u32 = StuckGuard::PATIENCE;
}

impl Policy for NearestUnvisited {
    fn name(&self) -> &str {
        "nearest"
    }

    fn reset(&mut self, env: &Env) {
        self.goals = vec![None; env.roles().len()];
        self.stuck.reset(env.roles().len());
    }

    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        let map = env.map();
        for &i in agents {
            let p = env.positions()[i];
            if self.stuck.is_stuck(i, p) {
                out[i] = random_action(env, rng);
                continue;
            }
            let tree = PathTree::for_agent(env, i);
            // A goal stays unvisited until this agent stands on it, so it needs replanning only then
            // or while an agent beside this one cuts it off.
            let goal = self.goals[i]
                .filter(|&g| !env.visited(i, g) && tree.dist(map, g).is_some())
                .or_else(|| tree.nearest(|q| !env.visited(i, q)));
            self.goals[i] = goal;
            out[i] = goal.and_then(|g| tree.first_move(map, g)).unwrap_or_else(|| random_action(env, rng));
        }
    }
}
