//! A coordinated frontier planner with a shared map: the team pools what it has seen and each agent
//! claims a different frontier cell.

use super::lure::lure_move;
use super::plan::{PathTree, StuckGuard, random_action};
use super::{Policy, PolicyMemory};
use crate::Result;
use crate::env::{Action, Env};
use crate::map::Pos;
use crate::rng::Rng;

/// Classical frontier exploration (Yamauchi 1998) with greedy task allocation.
///
/// The shared map is the cooperative team's union of visited cells (`env.team_visits() > 0`); the
/// frontier is every free, unvisited cell beside a visited one. Every step the controlled agents
/// are assigned greedily: the (agent, frontier cell) pair with the smallest BFS distance is fixed,
/// its cell is claimed, and so on until every agent has a goal; when there are fewer frontier cells
/// than agents the rest head for their nearest one regardless of claims. Ties go to the lower agent
/// index and the cell first in row-major order. Agents plan around the agents beside them, and
/// deadlocks are broken, as in
/// [`NearestUnvisited`](super::NearestUnvisited); once the frontier is empty agents walk at random.
///
/// Where the scenario keeps copies of the team's knowledge, each agent's shared map is its own copy,
/// and claims are only respected among agents that hear each other: each group of linked agents
/// allocates its members over its frontier as above.
///
/// The luring variant ([`Frontier::luring`], `lure`) plans the same until the agents beside a
/// searcher cut it off from the whole frontier. Where frontier then walks at random, it presses into
/// the agent in its way, or first draws it onto a junction, whichever that agent's random strays are
/// expected to clear sooner ([`super::lure`]); pressing is exempt from the deadlock guard.
#[derive(Debug, Clone, Default)]
pub struct Frontier {
    lure: bool,
    stuck: StuckGuard,
}

impl Frontier {
    /// The variant that gets past a blocker instead of walking at random where it is cut off.
    pub fn luring() -> Self {
        Self { lure: true, ..Self::default() }
    }

    /// The current frontier: free cells the team has not visited, next to one it has.
    pub fn frontier(env: &Env) -> Vec<Pos> {
        let map = env.map();
        let seen = |p: Pos| env.team_visits()[map.index(p)] > 0;
        map.free_cells().filter(|&p| !seen(p) && map.neighbours(p).any(seen)).collect()
    }

    /// Agent `i`'s frontier: as [`Frontier::frontier`], on the visits its own copy of the team's
    /// knowledge reports (what teammates in range told it, and what adversaries claimed).
    pub fn frontier_of(env: &Env, i: usize) -> Vec<Pos> {
        let map = env.map();
        let seen = |p: Pos| env.believes_visited(i, p, false);
        map.free_cells().filter(|&p| !seen(p) && map.neighbours(p).any(seen)).collect()
    }
}

impl Policy for Frontier {
    fn name(&self) -> &str {
        if self.lure { "lure" } else { "frontier" }
    }

    fn reset(&mut self, env: &Env) {
        self.stuck.reset(env.roles().len());
    }

    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        let map = env.map();
        let copies = env.config().keeps_copies();
        let shared = if copies { Vec::new() } else { Self::frontier(env) };
        let frontier_of = |i: usize| if copies { Self::frontier_of(env, i) } else { shared.clone() };
        let mut planners = Vec::with_capacity(agents.len());
        for &i in agents {
            let p = env.positions()[i];
            if self.stuck.is_stuck(i, p) {
                // A luring agent cut off stands pressing into its blocker on purpose.
                let lured = if self.lure {
                    let (frontier, tree) = (frontier_of(i), PathTree::for_agent(env, i));
                    let cut_off = frontier.iter().all(|&c| tree.dist(map, c).is_none());
                    if cut_off { lure_move(env, i, &frontier) } else { None }
                } else {
                    None
                };
                out[i] = lured.unwrap_or_else(|| random_action(env, rng));
            } else {
                planners.push((i, PathTree::for_agent(env, i)));
            }
        }
        // Agents that hear each other share a frontier and split it; without copies all do.
        let frontiers: Vec<Vec<Pos>> = planners.iter().map(|(i, _)| frontier_of(*i)).collect();
        let links = env.links();
        let hears = |a: usize, b: usize| a == b || links.contains(&(a.min(b), a.max(b)));
        let mut goal: Vec<Option<Pos>> = vec![None; planners.len()];
        let mut claimed: Vec<Pos> = Vec::new();
        let mut claimed_by: Vec<usize> = Vec::new();
        // Greedy allocation: repeatedly fix the globally nearest (agent, cell) pair not claimed by
        // an agent this one hears.
        for _ in 0..planners.len() {
            let mut best: Option<(u32, usize, Pos)> = None;
            for (a, (i, tree)) in planners.iter().enumerate() {
                if goal[a].is_some() {
                    continue;
                }
                for &cell in &frontiers[a] {
                    let taken = claimed.iter().zip(&claimed_by).any(|(&c, &by)| c == cell && hears(by, *i));
                    if taken {
                        continue;
                    }
                    if let Some(d) = tree.dist(map, cell)
                        && best.is_none_or(|(bd, _, _)| d < bd)
                    {
                        best = Some((d, a, cell));
                    }
                }
            }
            let Some((_, a, cell)) = best else { break };
            goal[a] = Some(cell);
            claimed.push(cell);
            claimed_by.push(planners[a].0);
        }
        for (a, (i, tree)) in planners.iter().enumerate() {
            let target = goal[a].or_else(|| {
                frontiers[a].iter().copied().filter(|&c| tree.dist(map, c).is_some()).min_by_key(|&c| tree.dist(map, c))
            });
            let planned = match target {
                Some(g) => tree.first_move(map, g),
                None if self.lure => lure_move(env, *i, &frontiers[a]),
                None => None,
            };
            out[*i] = planned.unwrap_or_else(|| random_action(env, rng));
        }
    }

    fn memory(&self) -> PolicyMemory {
        let (last, still) = self.stuck.parts();
        PolicyMemory { goals: Vec::new(), last, still }
    }

    fn restore_memory(&mut self, memory: &PolicyMemory) -> Result<()> {
        self.stuck = StuckGuard::from_parts(&memory.last, &memory.still)
            .filter(|_| memory.goals.is_empty())
            .ok_or_else(|| PolicyMemory::mismatch(self.name()))?;
        Ok(())
    }
}
