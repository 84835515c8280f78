//! Path planning shared by the classical policies: a breadth-first tree from one agent's cell,
//! the first step toward any goal in it, and the action that makes that step.

use rand::Rng as _;

use crate::env::{Action, DOWN, Env, LEFT, RIGHT, STAY, UP, target_cell};
use crate::map::{Map, Pos, search};
use crate::rng::Rng;

/// The four moves in BFS and tie-breaking order: up, down, left, right.
pub(crate) const MOVES: [Action; 4] = [UP, DOWN, LEFT, RIGHT];

const NONE: u32 = u32::MAX;

/// Shortest paths on the terrain from one source cell, with each cell's BFS parent.
///
/// Neighbours are expanded up, down, left, right, so among equally near cells the first in BFS
/// order wins, which makes every choice below deterministic.
#[derive(Debug, Clone)]
pub(crate) struct PathTree {
    source: Pos,
    dist: Vec<u32>,
    parent: Vec<u32>,
    order: Vec<Pos>,
}

impl PathTree {
    /// The tree of every free cell reachable from `source` on the terrain (other agents ignored).
    pub(crate) fn new(map: &Map, source: Pos) -> Self {
        Self::avoiding(map, source, &[])
    }

    /// Agent `i`'s tree with the cells of the agents right beside it treated as walls: far agents
    /// will have moved by the time it gets there, adjacent ones block the next step.
    pub(crate) fn for_agent(env: &Env, i: usize) -> Self {
        let p = env.positions()[i];
        let beside: Vec<Pos> = env.positions().iter().copied().filter(|q| q.manhattan(p) == 1).collect();
        Self::avoiding(env.map(), p, &beside)
    }

    /// The tree from `source` that never enters a cell of `blocked`.
    pub(crate) fn avoiding(map: &Map, source: Pos, blocked: &[Pos]) -> Self {
        let blocked: Vec<usize> = blocked.iter().map(|&b| map.index(b)).collect();
        let mut parent = vec![NONE; map.len()];
        let (dist, order) = search(map, [source], |j| blocked.contains(&j), |j, from| parent[j] = from as u32);
        let order = order.into_iter().map(|i| map.pos(i as usize)).collect();
        Self { source, dist, parent, order }
    }

    /// Steps from the source to `p`, or `None` when unreachable.
    pub(crate) fn dist(&self, map: &Map, p: Pos) -> Option<u32> {
        let d = *self.dist.get(map.index(p))?;
        (d != NONE).then_some(d)
    }

    /// The nearest reachable cell (other than the source) that satisfies `pred`, first in BFS order.
    pub(crate) fn nearest(&self, mut pred: impl FnMut(Pos) -> bool) -> Option<Pos> {
        self.order.iter().skip(1).copied().find(|&p| pred(p))
    }

    /// The cell before `p` on the tree's shortest path to it; `None` for the source and for cells
    /// the tree does not reach.
    pub(crate) fn parent(&self, map: &Map, p: Pos) -> Option<Pos> {
        let parent = *self.parent.get(map.index(p))?;
        (parent != NONE).then(|| map.pos(parent as usize))
    }

    /// The move from the source along the tree's shortest path to `goal`; `None` when the goal is
    /// the source itself or unreachable.
    pub(crate) fn first_move(&self, map: &Map, goal: Pos) -> Option<Action> {
        let mut i = map.index(goal);
        if self.dist.get(i).is_none_or(|&d| d == NONE || d == 0) {
            return None;
        }
        let source = map.index(self.source);
        while self.parent[i] as usize != source {
            i = self.parent[i] as usize;
        }
        action_between(map, self.source, map.pos(i))
    }
}

/// The move that takes `from` to the neighbouring cell `to`, if one does.
pub(crate) fn action_between(map: &Map, from: Pos, to: Pos) -> Option<Action> {
    MOVES.into_iter().find(|&a| target_cell(map, from, a) == to && to != from)
}

/// A uniform action over the environment's action set.
pub(crate) fn random_action(env: &Env, rng: &mut Rng) -> Action {
    rng.random_range(0..env.config().n_actions() as Action)
}

/// An action that leaves the agent where it is: stay when the env has it, else a move into a
/// wall; `None` when neither exists (an agent with four open sides and no stay action).
pub(crate) fn standing_action(env: &Env, p: Pos) -> Option<Action> {
    if env.config().stay_action {
        return Some(STAY);
    }
    MOVES.into_iter().find(|&a| target_cell(env.map(), p, a) == p)
}

/// Counts consecutive steps an agent did not move, to break the deadlocks that planning around
/// adjacent agents does not (for example two agents pushing at a third).
#[derive(Debug, Clone, Default)]
pub(crate) struct StuckGuard {
    last: Vec<Option<Pos>>,
    still: Vec<u32>,
}

impl StuckGuard {
    /// After this many steps without moving an agent takes one random move.
    pub(crate) const PATIENCE: u32 = 3;

    /// Forgets every agent's history, for an env with `n` agents.
    pub(crate) fn reset(&mut self, n: usize) {
        self.last = vec![None; n];
        self.still = vec![0; n];
    }

    /// Each agent's last cell as `(row, col)` and its steps stood still, for a [`super::PolicyMemory`].
    pub(crate) fn parts(&self) -> (Vec<Option<(u16, u16)>>, Vec<u32>) {
        (self.last.iter().map(|p| p.map(|p| (p.row, p.col))).collect(), self.still.clone())
    }

    /// The guard [`StuckGuard::parts`] saved; `None` when the two lengths differ.
    pub(crate) fn from_parts(last: &[Option<(u16, u16)>], still: &[u32]) -> Option<Self> {
        (last.len() == still.len()).then(|| Self {
            last: last.iter().map(|p| p.map(|(r, c)| Pos::new(r.into(), c.into()))).collect(),
            still: still.to_vec(),
        })
    }

    /// Records agent `i` at `p`; true when it has stood still `PATIENCE` steps in a row.
    pub(crate) fn is_stuck(&mut self, i: usize, p: Pos) -> bool {
        if self.last[i] == Some(p) {
            self.still[i] += 1;
        } else {
            self.still[i] = 0;
        }
        self.last[i] = Some(p);
        if self.still[i] >= Self::PATIENCE {
            self.still[i] = 0;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tree_finds_shortest_first_move() {
        let map = Map::parse("#######\n#1    #\n# ### #\n#    A#\n#######\n").unwrap();
        let tree = PathTree::new(&map, Pos::new(1, 1));
        assert_eq!(tree.dist(&map, Pos::new(3, 5)), Some(6));
        // Both ways round are 6 long; BFS expands down before right, so the path goes down first.
        assert_eq!(tree.first_move(&map, Pos::new(3, 5)), Some(DOWN));
        assert_eq!(tree.first_move(&map, Pos::new(1, 2)), Some(RIGHT));
        assert_eq!(tree.first_move(&map, Pos::new(1, 1)), None);
        assert_eq!(tree.nearest(|p| p.row == 3), Some(Pos::new(3, 1)));
        assert_eq!(tree.first_move(&map, Pos::new(0, 0)), None, "walls are unreachable");
        let around = PathTree::avoiding(&map, Pos::new(1, 1), &[Pos::new(2, 1)]);
        assert_eq!(around.first_move(&map, Pos::new(3, 5)), Some(RIGHT));
        assert_eq!(around.dist(&map, Pos::new(3, 1)), Some(10));
    }
}
