//! A searcher's territory, a feature of the channels observation: the unvisited cells it is nearer
//! to (by path, ties its own) than every other agent it hears, and which moves lead towards the
//! nearest of them. Frontier planners coordinate by giving each searcher its own frontier; this gives
//! a learned searcher the same split, computed from what it knows (who it hears, what it was told).
//! In the same slots an adversary reads its pursuit: the way to the nearest searcher, which the
//! shadowing adversary follows and a learned one cannot see in its window, or, where the scenario
//! asks (`trap_aim`), the way to where the trapping adversary would go.

use super::motion::{Action, DOWN, LEFT, RIGHT, UP, target_cell};
use crate::map::{Distances, Map, Pos, bfs, bfs_avoiding};

/// Values of one agent's territory: 4 towards-bits, the distance to the nearest owned unvisited
/// cell over `rows + cols`, and the share of the unvisited cells it owns.
pub const TERRITORY_LEN: usize = 6;

/// Writes agent `me`'s territory into `out` ([`TERRITORY_LEN`] values): `others` are the cells of
/// the agents it hears, `unvisited(p)` whether it believes `p` unvisited. All zero when it owns no
/// unvisited cell it can reach.
///
/// `beside` are the cells of the agents right beside it, planned around as frontier plans around
/// them: the nearest owned cell and the moves towards it are found on the map without those cells,
/// so that an agent in the way (an adversary holding a corridor) turns the moves to a way round it
/// where there is one. Where no owned cell can be reached round them, or `beside` is empty, the
/// plain shortest way is given. Ownership is always by the plain distances.
pub fn territory(map: &Map, me: Pos, others: &[Pos], beside: &[Pos], unvisited: impl Fn(Pos) -> bool, out: &mut [f32]) {
    out.fill(0.0);
    let mine = bfs(map, [me]);
    let theirs = bfs(map, others.iter().copied());
    let around = (!beside.is_empty()).then(|| bfs_avoiding(map, [me], beside));
    let (mut owned, mut total) = (0usize, 0usize);
    let mut nearest: Option<(u32, Pos)> = None;
    let mut nearest_around: Option<(u32, Pos)> = None;
    for p in map.free_cells() {
        let Some(d) = mine.get(map, p) else { continue };
        if !unvisited(p) {
            continue;
        }
        total += 1;
        if theirs.get(map, p).is_some_and(|t| t < d) {
            continue;
        }
        owned += 1;
        if nearest.is_none_or(|(best, _)| d < best) {
            nearest = Some((d, p));
        }
        if let Some(da) = around.as_ref().and_then(|a| a.get(map, p))
            && nearest_around.is_none_or(|(best, _)| da < best)
        {
            nearest_around = Some((da, p));
        }
    }
    let (blocked, (d, target)) = match (nearest_around, nearest) {
        (Some(way), _) => (beside, way),
        (None, Some(way)) => (&[][..], way),
        (None, None) => return,
    };
    if d > 0 {
        let back = bfs_avoiding(map, [target], blocked);
        const MOVES: [Action; 4] = [UP, DOWN, LEFT, RIGHT];
        for (o, a) in out.iter_mut().zip(MOVES) {
            let q = target_cell(map, me, a);
            *o = f32::from(u8::from(q != me && back.get(map, q).is_some_and(|dq| dq + 1 == d)));
        }
    }
    out[4] = (d as f32 / (map.rows() + map.cols()) as f32).min(1.0);
    out[5] = owned as f32 / total.max(1) as f32;
}

/// Writes an adversary's pursuit into `out` ([`TERRITORY_LEN`] values): the 4 towards-bits of the
/// moves that lead one step closer to the nearest searcher (stepping into a searcher's cell counts),
/// the distance to it over `rows + cols`, and 1 when a searcher is reachable. `to_searchers` is the
/// distance of every cell to the nearest searcher. All zero when none is reachable.
pub fn pursuit(map: &Map, me: Pos, to_searchers: &Distances, out: &mut [f32]) {
    out.fill(0.0);
    let Some(d) = to_searchers.get(map, me) else { return };
    const MOVES: [Action; 4] = [UP, DOWN, LEFT, RIGHT];
    for (o, a) in out.iter_mut().zip(MOVES) {
        let next = target_cell(map, me, a);
        *o = f32::from(u8::from(to_searchers.get(map, next).is_some_and(|n| n < d)));
    }
    out[4] = (d as f32 / (map.rows() + map.cols()) as f32).min(1.0);
    out[5] = 1.0;
}

/// Writes an adversary's aim into `out` ([`TERRITORY_LEN`] values), in the pursuit's slots: the
/// 4 towards-bits of the moves that lead one step closer to `goal` (the cell the trapping adversary
/// would go to: a searcher's, or a cut cell to hold), the distance to it over `rows + cols`, and 1.
/// On the goal itself no move leads closer and the distance is 0: it is to be held.
pub fn aim(map: &Map, me: Pos, goal: Pos, out: &mut [f32]) {
    pursuit(map, me, &bfs(map, [goal]), out);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_agents_split_a_corridor_and_each_heads_for_its_own_half() {
        // A corridor of 8 cells: agent A at column 3, agent B at column 6; everything unvisited but
        // their own cells.
        let map = Map::parse("##########\n#1  2    #\n##########\n").unwrap();
        let (a, b) = (Pos::new(1, 3), Pos::new(1, 6));
        let unvisited = |p: Pos| p != a && p != b;
        let mut out = [0.0; TERRITORY_LEN];
        territory(&map, a, &[b], &[], unvisited, &mut out);
        // A owns columns 1, 2 and 4, B columns 5, 7 and 8. A's nearest are columns 2 and 4, one step
        // each; the first in row-major order wins, so only the move left leads towards it.
        assert_eq!(&out[..4], &[0.0, 0.0, 1.0, 0.0]);
        assert_eq!(out[4], 1.0 / 13.0);
        assert_eq!(out[5], 3.0 / 6.0);
        territory(&map, b, &[a], &[], unvisited, &mut out);
        assert_eq!(&out[..4], &[0.0, 0.0, 1.0, 0.0], "column 5, to B's left");
        assert_eq!(out[5], 3.0 / 6.0);
        // Alone, A owns all six and still goes for the nearest.
        territory(&map, a, &[], &[], unvisited, &mut out);
        assert_eq!(out[5], 1.0);
        // Nothing left unvisited: all zero.
        territory(&map, a, &[b], &[], |_| false, &mut out);
        assert_eq!(out, [0.0; TERRITORY_LEN]);
    }

    #[test]
    fn an_agent_beside_turns_the_moves_to_the_way_round_it_where_there_is_one() {
        // A loop round a block of wall; the searcher at row 3, column 1, an adversary right beside it
        // on the short way to the one unvisited cell (row 3, column 4).
        let map = Map::parse("#######\n#     #\n# ### #\n#1A   #\n#######\n").unwrap();
        let (me, adversary, goal) = (Pos::new(3, 1), Pos::new(3, 2), Pos::new(3, 4));
        let mut out = [0.0; TERRITORY_LEN];
        territory(&map, me, &[], &[], |p| p == goal, &mut out);
        assert_eq!(&out[..5], &[0.0, 0.0, 0.0, 1.0, 3.0 / 12.0], "plainly: right, through the adversary");
        territory(&map, me, &[], &[adversary], |p| p == goal, &mut out);
        assert_eq!(&out[..5], &[1.0, 0.0, 0.0, 0.0, 9.0 / 12.0], "round it: up, over the top, 9 steps");
        assert_eq!(out[5], 1.0);
        // In a dead end there is no way round: the plain way again.
        let corridor = Map::parse("#####\n#1A #\n#####\n").unwrap();
        territory(&corridor, Pos::new(1, 1), &[], &[Pos::new(1, 2)], |p| p == Pos::new(1, 3), &mut out);
        assert_eq!(&out[..5], &[0.0, 0.0, 0.0, 1.0, 2.0 / 8.0]);
    }

    #[test]
    fn an_adversary_pursues_the_nearest_searcher() {
        // The adversary 3 at row 1, column 2; searcher 1 two steps down through the gap at column 2,
        // searcher 2 at the far end of the bottom corridor.
        let map = Map::parse("##########\n# 3      #\n#  ##### #\n# 1     2#\n##########\n").unwrap();
        let me = Pos::new(1, 2);
        let mut out = [0.0; TERRITORY_LEN];
        pursuit(&map, me, &bfs(&map, [Pos::new(3, 2), Pos::new(3, 8)]), &mut out);
        // Only down leads closer; left and right are one step longer, up is a wall.
        assert_eq!(&out[..4], &[0.0, 1.0, 0.0, 0.0]);
        assert_eq!(out[4], 2.0 / 15.0);
        assert_eq!(out[5], 1.0);
        // Beside a searcher, stepping into its cell is the way.
        pursuit(&map, Pos::new(3, 3), &bfs(&map, [Pos::new(3, 2)]), &mut out);
        assert_eq!(&out[..4], &[0.0, 0.0, 1.0, 0.0]);
        // No searcher: all zero.
        pursuit(&map, me, &bfs(&map, []), &mut out);
        assert_eq!(out, [0.0; TERRITORY_LEN]);
    }
}
