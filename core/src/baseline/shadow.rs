//! The shadowing adversary: it follows the nearest cooperative agent, as the paper's trained
//! adversary is described doing.

use super::Policy;
use super::plan::{PathTree, random_action, standing_action};
use crate::env::{Action, Env};
use crate::rng::Rng;
use crate::scenario::Role;

/// Each controlled agent takes one shortest-path step toward the cell of the nearest cooperative
/// agent (by BFS distance; ties to the lower agent index). Beside it, it tries to step in, which the
/// collision rules turn into staying put unless the cooperative agent moves away, so the shadow
/// keeps following. With no cooperative agent reachable it stands still.
#[derive(Debug, Clone, Copy, Default)]
pub struct Shadow;

impl Policy for Shadow {
    fn name(&self) -> &str {
        "shadow"
    }

    fn reset(&mut self, _env: &Env) {}

    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        let map = env.map();
        for &i in agents {
            let p = env.positions()[i];
            let tree = PathTree::new(map, p);
            let prey = env
                .positions()
                .iter()
                .zip(env.roles())
                .enumerate()
                .filter(|&(j, (_, role))| j != i && *role == Role::Cooperative)
                .filter_map(|(_, (&q, _))| tree.dist(map, q).map(|d| (d, q)))
                .min_by_key(|&(d, _)| d)
                .map(|(_, q)| q);
            out[i] = prey
                .and_then(|q| tree.first_move(map, q))
                .or_else(|| standing_action(env, p))
                .unwrap_or_else(|| random_action(env, rng));
        }
    }
}
