//! The trapping adversary: it holds the doorway or the dead end's mouth that keeps the most
//! unvisited ground from the searchers, and shadows where no cell does.

use super::plan::{PathTree, random_action, standing_action};
use super::{Policy, Shadow};
use crate::env::{Action, Env};
use crate::map::{Pos, holds};
use crate::rng::Rng;
use crate::scenario::Role;

/// Each controlled agent goes where [`holds`] aims it: after the nearest searcher while that one is
/// in a corridor, else to the doorway or dead end's mouth worth holding, where it stands; with
/// neither it plays [`Shadow`].
///
/// A cut cell splits its region when an agent stands on it ([`crate::map::Cuts`]); holding one keeps
/// from each searcher the team's unvisited cells outside the searcher's own part. The held cell is
/// the one whose worth less the searchers' count per step to it is greatest, so a trap near a
/// doorway takes it and one far off walks only for a room worth the walk. Adversaries choose in
/// index order, never the same cell. It knows what the team has covered, never where targets are.
///
/// Shadow only follows: in a room a searcher walks round it, and a doorway it leaves is open.
#[derive(Debug, Clone, Copy, Default)]
pub struct Trap;

impl Policy for Trap {
    fn name(&self) -> &str {
        "trap"
    }

    fn reset(&mut self, _env: &Env) {}

    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        let (map, positions) = (env.map(), env.positions());
        let searchers: Vec<Pos> =
            positions.iter().zip(env.roles()).filter(|(_, r)| **r == Role::Cooperative).map(|(p, _)| *p).collect();
        let holders: Vec<Pos> = agents.iter().map(|&i| positions[i]).collect();
        let held = holds(map, env.cuts(), env.team_visits(), &searchers, &holders);
        for (&i, goal) in agents.iter().zip(held) {
            let p = positions[i];
            match goal {
                Some(c) => {
                    out[i] = PathTree::new(map, p)
                        .first_move(map, c)
                        .or_else(|| standing_action(env, p))
                        .unwrap_or_else(|| random_action(env, rng));
                }
                None => Shadow.act(env, &[i], rng, out),
            }
        }
    }
}
