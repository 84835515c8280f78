//! The oracle lower bound on flow time: what the cooperative team could do if it knew where the
//! targets are (DECISIONS "Evaluation").
//!
//! A target is found when a cooperative agent stands on it, and an agent moves at most one cell a
//! step, so in any episode the agent that found a set of targets walked at least the shortest path
//! from its start through them in its best order. The flow time is at least the longest such walk
//! over the team, whatever the assignment was; the oracle takes the best assignment. Other agents,
//! collisions and random transitions can only add steps, so the bound holds for every policy.
//!
//! It is exact for every map the format allows (at most 9 agents and 8 targets): a subset dynamic
//! program gives each agent's shortest walk through each subset of targets, and a second one over
//! subsets splits the targets among the agents.

use crate::env::Env;
use crate::map::{Map, Pos, bfs};
use crate::scenario::Role;

const INF: u32 = u32::MAX;

/// The oracle bound for the env's current episode: its targets and its cooperative agents'
/// start cells. `None` when some target is reachable by no cooperative agent (the team can never
/// finish); `Some(0)` without targets.
pub fn oracle_flow_time(env: &Env) -> Option<u32> {
    let starts: Vec<Pos> = env
        .roles()
        .iter()
        .zip(env.map().starts())
        .filter(|(role, _)| **role == Role::Cooperative)
        .map(|(_, &p)| p)
        .collect();
    oracle_bound(env.map(), &starts, env.targets())
}

/// The smallest, over assignments of `targets` to agents starting at `starts` (an agent may get
/// several or none), of the longest agent walk visiting its targets in its best order, by shortest
/// paths on the terrain. `None` when some target is reachable from no start.
pub fn oracle_bound(map: &Map, starts: &[Pos], targets: &[Pos]) -> Option<u32> {
    let m = targets.len();
    let full = (1usize << m) - 1;
    // Pairwise target distances, and each start's distance to each target.
    let from_target: Vec<Vec<u32>> = targets.iter().map(|&t| distances_to(map, t, targets)).collect();
    // best[mask]: the best makespan of the agents seen so far covering exactly `mask`.
    let mut best = vec![INF; full + 1];
    best[0] = 0;
    for &s in starts {
        let walk = walks(&distances_to(map, s, targets), &from_target);
        let mut next = best.clone();
        for mask in 1..=full {
            // This agent takes `sub`, the agents before it the rest.
            let mut sub = mask;
            while sub > 0 {
                let cost = best[mask ^ sub].max(walk[sub]);
                next[mask] = next[mask].min(cost);
                sub = (sub - 1) & mask;
            }
        }
        best = next;
    }
    (best[full] != INF).then_some(best[full])
}

/// Shortest path lengths from `from` to each of `to` (`INF` when unreachable).
fn distances_to(map: &Map, from: Pos, to: &[Pos]) -> Vec<u32> {
    let d = bfs(map, [from]);
    to.iter().map(|&t| d.get(map, t).unwrap_or(INF)).collect()
}

/// `walk[mask]`: the shortest open walk from the start through every target in `mask` (Held-Karp
/// over subsets), `INF` when one is unreachable.
fn walks(from_start: &[u32], from_target: &[Vec<u32>]) -> Vec<u32> {
    let m = from_start.len();
    let full = (1usize << m) - 1;
    // end[mask * m + j]: shortest walk through `mask` that ends at target j (j in mask).
    let mut end = vec![INF; (full + 1) * m.max(1)];
    for j in 0..m {
        end[(1 << j) * m + j] = from_start[j];
    }
    for mask in 1..=full {
        for j in (0..m).filter(|&j| mask & (1 << j) != 0) {
            let here = end[mask * m + j];
            if here == INF {
                continue;
            }
            for k in (0..m).filter(|&k| mask & (1 << k) == 0) {
                let step = from_target[j][k];
                if step != INF {
                    let i = (mask | 1 << k) * m + k;
                    end[i] = end[i].min(here + step);
                }
            }
        }
    }
    let mut walk = vec![INF; full + 1];
    walk[0] = 0;
    for (mask, w) in walk.iter_mut().enumerate().skip(1) {
        *w = (0..m).map(|j| end[mask * m + j]).min().unwrap_or(INF);
    }
    walk
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(r: usize, c: usize) -> Pos {
        Pos::new(r, c)
    }

    // A corridor: columns 1..=9 of row 1.
    const CORRIDOR: &str = "###########\n#         #\n###########\n";

    #[test]
    fn one_agent_two_targets_in_a_corridor() {
        let map = Map::parse(CORRIDOR.replacen(' ', "1", 1).as_str()).unwrap();
        // Start at column 1; targets at 4 and 9: walk right, 8 steps (order 4 then 9).
        assert_eq!(oracle_bound(&map, &[p(1, 1)], &[p(1, 9), p(1, 4)]), Some(8));
        // Start in the middle (5) with targets at 2 and 9: go left first (3 + 7 = 10), not right
        // first (4 + 7 = 11).
        assert_eq!(oracle_bound(&map, &[p(1, 5)], &[p(1, 2), p(1, 9)]), Some(10));
    }

    #[test]
    fn two_agents_split_the_targets() {
        let map = Map::parse(CORRIDOR.replacen(' ', "1", 1).as_str()).unwrap();
        // Agents at 1 and 9; targets at 3 and 8: each takes its own side, makespan max(2, 1) = 2.
        assert_eq!(oracle_bound(&map, &[p(1, 1), p(1, 9)], &[p(1, 3), p(1, 8)]), Some(2));
        // Targets at 2 and 3, agents at 1 and 9: agent 1 takes both (2 steps), agent 2 none.
        assert_eq!(oracle_bound(&map, &[p(1, 1), p(1, 9)], &[p(1, 2), p(1, 3)]), Some(2));
        // Agents at 4 and 6; targets at 1, 5 and 9: 4 takes 1 (3), 6 takes 5 then 9 (1 + 4 = 5),
        // or 4 takes 5 then 1 (1 + 4) and 6 takes 9 (3): both give 5.
        assert_eq!(oracle_bound(&map, &[p(1, 4), p(1, 6)], &[p(1, 1), p(1, 5), p(1, 9)]), Some(5));
    }

    #[test]
    fn unreachable_and_empty() {
        let map = Map::parse("########\n#1 #   #\n########\n").unwrap();
        assert_eq!(oracle_bound(&map, &[p(1, 1)], &[p(1, 6)]), None);
        assert_eq!(oracle_bound(&map, &[p(1, 1)], &[p(1, 2)]), Some(1));
        assert_eq!(oracle_bound(&map, &[p(1, 1)], &[]), Some(0));
        // An agent that cannot reach a target still lets another one take it.
        assert_eq!(oracle_bound(&map, &[p(1, 1), p(1, 4)], &[p(1, 6), p(1, 2)]), Some(2));
    }

    #[test]
    fn matches_brute_force_on_eight_targets() {
        // Brute force for 2 agents over every assignment and order, on a 6x6 room.
        let map = Map::parse("########\n#1     #\n#      #\n#      #\n#      #\n#     2#\n########\n").unwrap();
        let starts = [p(1, 1), p(5, 6)];
        let targets = [p(1, 6), p(2, 3), p(3, 5), p(4, 1), p(5, 2), p(2, 2), p(4, 4), p(3, 3)];
        let d = |a: Pos, b: Pos| a.manhattan(b); // an open room: BFS distance is Manhattan distance
        let best_walk = |s: Pos, ts: &[Pos]| -> u32 {
            let mut idx: Vec<usize> = (0..ts.len()).collect();
            let mut best = INF;
            permute(&mut idx, 0, &mut |o| {
                let mut at = s;
                let mut len = 0;
                for &k in o {
                    len += d(at, ts[k]);
                    at = ts[k];
                }
                best = best.min(len);
            });
            if ts.is_empty() { 0 } else { best }
        };
        let mut brute = INF;
        for mask in 0..(1u32 << targets.len()) {
            let mine = |k: usize| mask >> k & 1 == 1;
            let a: Vec<Pos> = (0..targets.len()).filter(|&k| mine(k)).map(|k| targets[k]).collect();
            let b: Vec<Pos> = (0..targets.len()).filter(|&k| !mine(k)).map(|k| targets[k]).collect();
            brute = brute.min(best_walk(starts[0], &a).max(best_walk(starts[1], &b)));
        }
        assert_eq!(oracle_bound(&map, &starts, &targets), Some(brute));
    }

    fn permute(v: &mut Vec<usize>, k: usize, f: &mut impl FnMut(&[usize])) {
        if k == v.len() {
            f(v);
            return;
        }
        for i in k..v.len() {
            v.swap(k, i);
            permute(v, k + 1, f);
            v.swap(k, i);
        }
    }
}
