//! Simultaneous moves and collision resolution (SPEC 1.4 as fixed by DECISIONS "Collisions").

use rand::Rng as _;

use crate::map::{Map, Pos};
use crate::rng::Rng;

/// Action ids (SPEC 1.4): 0 up, 1 down, 2 left, 3 right, 4 stay (when enabled).
pub type Action = u8;
/// Move one row up.
pub const UP: Action = 0;
/// Move one row down.
pub const DOWN: Action = 1;
/// Move one column left.
pub const LEFT: Action = 2;
/// Move one column right.
pub const RIGHT: Action = 3;
/// Stay in place (only with `stay_action`).
pub const STAY: Action = 4;

/// The cell an action leads to, ignoring other agents; walls and the grid edge block the move.
pub fn target_cell(map: &Map, p: Pos, action: Action) -> Pos {
    let (dr, dc) = match action {
        UP => (-1, 0),
        DOWN => (1, 0),
        LEFT => (0, -1),
        RIGHT => (0, 1),
        _ => return p,
    };
    match map.offset(p, dr, dc) {
        Some(q) if map.is_free(q) => q,
        _ => p,
    }
}

/// Resolves simultaneous moves: afterwards no two agents share a cell and no two swapped.
///
/// `next` holds each agent's intended cell and is rewritten in place. An agent that did not move
/// keeps its cell; a cell contested by movers goes to one of them by a seeded draw; agents sent back
/// can in turn block others, so the resolution repeats until nothing changes (each round sends at
/// least one agent back, so it ends within `n` rounds).
pub fn resolve_collisions(prev: &[Pos], next: &mut [Pos], rng: &mut Rng) {
    let n = prev.len();
    loop {
        let mut changed = false;
        for i in 0..n {
            for j in (i + 1)..n {
                if next[i] == next[j] {
                    let i_moved = next[i] != prev[i];
                    let j_moved = next[j] != prev[j];
                    let back = match (i_moved, j_moved) {
                        (false, _) => j,
                        (_, false) => i,
                        _ => {
                            if rng.random_bool(0.5) {
                                i
                            } else {
                                j
                            }
                        }
                    };
                    next[back] = prev[back];
                    changed = true;
                } else if next[i] == prev[j] && next[j] == prev[i] && next[i] != prev[i] {
                    // A swap: the two would pass through each other, so both stay.
                    next[i] = prev[i];
                    next[j] = prev[j];
                    changed = true;
                }
            }
        }
        if !changed {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn p(r: usize, c: usize) -> Pos {
        Pos::new(r, c)
    }

    #[test]
    fn incumbent_keeps_its_cell() {
        let prev = [p(1, 1), p(1, 2)];
        let mut next = [p(1, 2), p(1, 2)];
        resolve_collisions(&prev, &mut next, &mut Rng::seed_from_u64(0));
        assert_eq!(next, [p(1, 1), p(1, 2)]);
    }

    #[test]
    fn swaps_are_blocked() {
        let prev = [p(1, 1), p(1, 2)];
        let mut next = [p(1, 2), p(1, 1)];
        resolve_collisions(&prev, &mut next, &mut Rng::seed_from_u64(0));
        assert_eq!(next, prev);
    }

    #[test]
    fn contest_has_one_winner_and_cascades() {
        // Agents 0 and 1 both enter (2,2); agent 2 tries to enter the loser's old cell.
        for seed in 0..20 {
            let prev = [p(2, 1), p(2, 3), p(3, 1)];
            let mut next = [p(2, 2), p(2, 2), p(2, 1)];
            resolve_collisions(&prev, &mut next, &mut Rng::seed_from_u64(seed));
            let winners = next[..2].iter().filter(|&&q| q == p(2, 2)).count();
            assert_eq!(winners, 1);
            for i in 0..3 {
                for j in (i + 1)..3 {
                    assert_ne!(next[i], next[j], "seed {seed}: {next:?}");
                }
            }
        }
    }
}
