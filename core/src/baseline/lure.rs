//! Getting past a blocker: where the agents beside a searcher cut it off from every frontier cell,
//! the searcher presses into the one in its way, or first draws it onto a junction, whichever its
//! stray moves are expected to clear soonest.
//!
//! Agents never swap or share a cell, so in a corridor with no way round (a maze has no loops) an
//! agent that keeps stepping towards a searcher stays between it and everything beyond. Only a move
//! the agent did not choose (the environment's random transitions) clears the way:
//! - a stray step back leaves its cell free, and a searcher pressing into it takes it at once, so
//!   each such stray moves the pair one cell on;
//! - on a junction, a cell with three or more free neighbours, a stray step aside leaves the
//!   junction free, and the searcher pressing into it gets past.
//!
//! So a searcher cut off in a corridor needs one stray per corridor cell between the blocker and
//! the next junction on its way, then one aside; or it walks back to where the blocker, following,
//! stops on a junction behind it, and needs only the one aside, paying the walk there and back.
//! A searcher that walks at random instead drifts away and the blocker follows it deeper in.

use super::plan::{PathTree, action_between};
use crate::env::{Action, Env};
use crate::map::{Map, Pos};

/// How many cells beside `p` an agent standing on it could stray into, less the two of a corridor:
/// at least one on a junction, none in a corridor or a dead end.
fn ways_aside(map: &Map, p: Pos) -> usize {
    map.neighbours(p).count().saturating_sub(2)
}

/// Agent `i`'s move when the agents beside it cut it off from every cell of `frontier`: into the
/// blocker's cell, or towards the nearest cell from which the blocker, following, would stop on a
/// junction, whichever is expected to get it past sooner. The blocker is the agent beside `i` on
/// the terrain's shortest path to the nearest frontier cell. `None` when no agent blocks that path,
/// or the environment has no random transitions to clear it.
pub(crate) fn lure_move(env: &Env, i: usize, frontier: &[Pos]) -> Option<Action> {
    let (map, config) = (env.map(), env.config());
    // The chance per step that a stray takes an agent one given way.
    let stray = f64::from(config.random_transition) / config.n_actions() as f64;
    let p = env.positions()[i];
    let beside: Vec<Pos> = env.positions().iter().copied().filter(|q| q.manhattan(p) == 1).collect();
    if beside.is_empty() || stray <= 0.0 {
        return None;
    }
    let plain = PathTree::new(map, p);
    let goal =
        frontier.iter().copied().filter(|&c| plain.dist(map, c).is_some()).min_by_key(|&c| plain.dist(map, c))?;
    // The way to the goal from the cell after `p`, and the blocker on it.
    let mut way = Vec::new();
    let mut cell = Some(goal);
    while let Some(c) = cell.filter(|&c| c != p) {
        way.push(c);
        cell = plain.parent(map, c);
    }
    way.reverse();
    let at = way.iter().position(|c| beside.contains(c))?;
    let blocker = way[at];
    // Pressing: one stray back per corridor cell up to the first junction, then one aside there.
    let press = match way[at..].iter().position(|&c| ways_aside(map, c) > 0) {
        Some(k) => k as f64 / stray + 1.0 / (stray * ways_aside(map, way[at + k]) as f64),
        None => (way.len() - at) as f64 / stray,
    };
    // Luring: where this agent waits, the blocker stops on the cell before it on its own path.
    let follower = PathTree::new(map, blocker);
    let around = PathTree::avoiding(map, p, &beside);
    let lure = around.nearest(|x| follower.parent(map, x).is_some_and(|j| ways_aside(map, j) > 0)).map(|x| {
        let aside = follower.parent(map, x).map_or(1, |j| ways_aside(map, j));
        let walk = around.dist(map, x).unwrap_or(0);
        (x, 2.0 * f64::from(walk) + 1.0 / (stray * aside as f64))
    });
    match lure {
        Some((spot, cost)) if cost < press => around.first_move(map, spot),
        _ => action_between(map, p, blocker),
    }
}
