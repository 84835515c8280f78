//! The map's cut cells (the articulation points of its free cells) and what an agent standing on
//! one keeps from the searchers: the reckoning of the trapping adversary, which holds doorways and
//! the mouths of dead ends.

use super::{Cell, Map, Pos, bfs};

const NONE: usize = usize::MAX;

/// The map's cut cells, from one depth-first search over its free cells (Hopcroft and Tarjan),
/// kept as the search tree that [`Cuts::worth`] sums over. A cut cell splits the rest of its region
/// into parts when an agent stands on it; which parts depends on the map alone, so this is built
/// once per map.
#[derive(Debug, Clone)]
pub struct Cuts {
    /// Free cells in discovery order (flat indices).
    order: Vec<usize>,
    /// Each cell's depth-first parent; [`NONE`] for a root or a wall.
    parent: Vec<usize>,
    /// The root of each cell's region (its first cell in row-major order).
    root: Vec<usize>,
    /// Whether the subtree under the cell is a part of its own once its parent is taken out.
    separated: Vec<bool>,
    /// Whether the cell is a cut cell.
    cut: Vec<bool>,
}

impl Cuts {
    /// The cut structure of `map`. The search runs on an explicit stack: a 64x64 map's winding
    /// corridor would be thousands of calls deep.
    pub fn new(map: &Map) -> Self {
        let (n, cols) = (map.len(), map.cols());
        let free = |i: usize| map.cells()[i] == Cell::Floor;
        let neighbour = |i: usize, k: usize| -> Option<usize> {
            let (r, c) = (i / cols, i % cols);
            let j = match k {
                0 if r > 0 => i - cols,
                1 if r + 1 < map.rows() => i + cols,
                2 if c > 0 => i - 1,
                3 if c + 1 < cols => i + 1,
                _ => return None,
            };
            free(j).then_some(j)
        };
        let (mut disc, mut low) = (vec![NONE; n], vec![0; n]);
        let (mut parent, mut root) = (vec![NONE; n], vec![NONE; n]);
        let mut order = Vec::with_capacity(n);
        let mut stack: Vec<(usize, usize)> = Vec::new();
        for r in (0..n).filter(|&r| free(r)) {
            if disc[r] != NONE {
                continue;
            }
            disc[r] = order.len();
            low[r] = disc[r];
            root[r] = r;
            order.push(r);
            stack.push((r, 0));
            while let Some((v, k)) = stack.pop() {
                if k < 4 {
                    stack.push((v, k + 1));
                    let Some(w) = neighbour(v, k) else { continue };
                    if disc[w] == NONE {
                        disc[w] = order.len();
                        low[w] = disc[w];
                        parent[w] = v;
                        root[w] = r;
                        order.push(w);
                        stack.push((w, 0));
                    } else if w != parent[v] {
                        low[v] = low[v].min(disc[w]);
                    }
                } else if parent[v] != NONE {
                    low[parent[v]] = low[parent[v]].min(low[v]);
                }
            }
        }
        let separated: Vec<bool> = (0..n).map(|v| parent[v] != NONE && low[v] >= disc[parent[v]]).collect();
        // A root is a cut cell with two parts below it or more; any other cell with one.
        let mut below = vec![0u32; n];
        for v in (0..n).filter(|&v| separated[v]) {
            below[parent[v]] += 1;
        }
        let cut = (0..n).map(|v| below[v] > u32::from(parent[v] == NONE)).collect();
        Self { order, parent, root, separated, cut }
    }

    /// Whether an agent standing on the cell (flat index) splits its region.
    pub fn is_cut(&self, cell: usize) -> bool {
        self.cut[cell]
    }

    /// What an agent standing on each cell keeps from the searchers (row-major): for every searcher,
    /// the unvisited cells of its region outside its own part, summed over the searchers. A room no
    /// searcher is in counts once per searcher; a searcher shut in a dead end loses everything
    /// outside it. Zero on a cell that is not a cut cell, and on a searcher's cell.
    ///
    /// `unvisited` and `searchers` are per cell, row-major.
    pub fn worth(&self, unvisited: &[bool], searchers: &[bool]) -> Vec<u64> {
        let n = self.parent.len();
        let (mut u, mut s) = (vec![0u64; n], vec![0u64; n]);
        for &v in &self.order {
            u[v] = u64::from(unvisited[v]);
            s[v] = u64::from(searchers[v]);
        }
        for &v in self.order.iter().rev() {
            if self.parent[v] != NONE {
                u[self.parent[v]] += u[v];
                s[self.parent[v]] += s[v];
            }
        }
        // Per cell, over the parts its removal cuts off below it: the sum of searchers times their
        // part's unvisited cells, the parts' unvisited cells and their searchers.
        let mut parts = vec![(0u64, 0u64, 0u64); n];
        for &v in &self.order {
            if self.separated[v] {
                let p = &mut parts[self.parent[v]];
                p.0 += s[v] * u[v];
                p.1 += u[v];
                p.2 += s[v];
            }
        }
        let mut worth = vec![0; n];
        for &c in &self.order {
            if searchers[c] {
                continue;
            }
            let r = self.root[c];
            let (kept_below, u_below, s_below) = parts[c];
            let total = u[r] - u64::from(unvisited[c]);
            // The rest of the region, above the cell, is one more part.
            let (u_rest, s_rest) = (total - u_below, s[r] - s_below);
            worth[c] = s[r] * total - kept_below - s_rest * u_rest;
        }
        worth
    }
}

/// Where each agent of `holders` (in order) goes, the trapping adversary's aim: the cell of the
/// nearest searcher it can reach while that searcher stands on a cut cell (in a corridor, following
/// it keeps it from everything behind), else the cut cell to hold whose [`Cuts::worth`] less the
/// searchers' count times the steps to it is greatest and positive (ties: the nearest, then the
/// first in row-major order; none an earlier holder chose); `None` for an agent with neither.
///
/// A cell is unvisited where `team_visits` (per cell, row-major: the cooperative team's true
/// visits) is zero: a holder knows what the team has covered, never where the targets are.
/// `searchers` are the cooperative agents' cells.
pub fn holds(map: &Map, cuts: &Cuts, team_visits: &[u32], searchers: &[Pos], holders: &[Pos]) -> Vec<Option<Pos>> {
    let unvisited: Vec<bool> = team_visits.iter().zip(map.cells()).map(|(&v, &c)| v == 0 && c == Cell::Floor).collect();
    let mut on = vec![false; map.len()];
    for &p in searchers {
        on[map.index(p)] = true;
    }
    let worth = cuts.worth(&unvisited, &on);
    let per_step = searchers.len() as i64;
    let mut taken: Vec<usize> = Vec::with_capacity(holders.len());
    holders
        .iter()
        .map(|&me| {
            let from = bfs(map, [me]);
            let dist = from.as_slice();
            let prey =
                searchers.iter().map(|&s| map.index(s)).filter(|&s| dist[s] != u32::MAX).min_by_key(|&s| dist[s]);
            if let Some(s) = prey.filter(|&s| cuts.is_cut(s)) {
                return Some(map.pos(s));
            }
            let best = (0..map.len())
                .filter(|&c| worth[c] > 0 && dist[c] != u32::MAX && !taken.contains(&c))
                .map(|c| (c, (worth[c] as i64 - per_step * i64::from(dist[c]), std::cmp::Reverse(dist[c]))))
                .filter(|&(_, (v, _))| v > 0)
                .fold(None, |best: Option<(usize, (i64, std::cmp::Reverse<u32>))>, (c, v)| match best {
                    Some((_, b)) if b >= v => best,
                    _ => Some((c, v)),
                });
            best.map(|(c, _)| {
                taken.push(c);
                map.pos(c)
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two rooms of 3x2 cells joined by the corridor (2,3)-(2,4)-(2,5).
    const ROOMS: &str = "#########\n#1 ###  #\n#       #\n#  ### A#\n#########\n";

    fn worth(map: &Map, unvisited: impl Fn(Pos) -> bool, searchers: &[Pos]) -> Box<dyn Fn(usize, usize) -> u64> {
        let unvisited: Vec<bool> = (0..map.len()).map(|i| map.is_free(map.pos(i)) && unvisited(map.pos(i))).collect();
        let mut on = vec![false; map.len()];
        for &p in searchers {
            on[map.index(p)] = true;
        }
        let worth = Cuts::new(map).worth(&unvisited, &on);
        let cols = map.cols();
        Box::new(move |r, c| worth[r * cols + c])
    }

    #[test]
    fn holding_a_doorway_is_worth_the_unvisited_cells_behind_it() {
        let map = Map::parse(ROOMS).unwrap();
        let w = worth(&map, |_| true, &[Pos::new(1, 1)]);
        // 15 free cells, the held one left out: the searcher keeps its own part.
        assert_eq!(w(2, 2), 14 - 5, "the left room's door keeps all but the room's 5 other cells");
        assert_eq!(w(2, 3), 14 - 6);
        assert_eq!(w(2, 4), 14 - 7);
        assert_eq!(w(2, 5), 14 - 8);
        assert_eq!(w(2, 6), 14 - 9, "the right room's door keeps the room");
        for (r, c) in [(1, 2), (2, 1), (1, 6), (3, 7)] {
            assert_eq!(w(r, c), 0, "({r},{c}) inside a room cuts nothing");
        }
        assert_eq!(w(1, 1), 0, "a searcher's own cell is not held");
        // Two searchers, one in each room: each loses the other's room and the far corridor.
        let w = worth(&map, |_| true, &[Pos::new(1, 1), Pos::new(3, 7)]);
        assert_eq!(w(2, 4), (14 - 7) + (14 - 7));
        // Visited cells are worth nothing: with the right room covered only the corridor counts.
        let w = worth(&map, |p| p.col <= 5, &[Pos::new(1, 1)]);
        assert_eq!(w(2, 3), 2);
        assert_eq!(w(2, 6), 0);
    }

    #[test]
    fn a_searcher_in_a_dead_end_makes_its_mouth_worth_everything_outside() {
        let map = Map::parse("#######\n#1   A#\n#######\n").unwrap();
        let w = worth(&map, |p| p.col > 1, &[Pos::new(1, 1)]);
        assert_eq!(w(1, 2), 3, "holding (1,2) keeps (1,3) to (1,5)");
        assert_eq!(w(1, 4), 1);
        assert_eq!(w(1, 5), 0, "the far end cuts nothing");
    }

    #[test]
    fn a_holder_goes_for_the_best_door_near_it_and_a_second_for_the_next() {
        let map = Map::parse(ROOMS).unwrap();
        let cuts = Cuts::new(&map);
        let unvisited = vec![0; map.len()];
        // From the right room's corner (1,7) the doors and the corridor are 6 to 2 steps away and
        // worth 9 to 5: one less per step each, all come to 3, and the nearest wins. From (3,6) the
        // others come to 4, (2,6) being taken, and again the nearest wins.
        let held = holds(&map, &cuts, &unvisited, &[Pos::new(1, 1)], &[Pos::new(1, 7), Pos::new(3, 6)]);
        assert_eq!(held, [Some(Pos::new(2, 6)), Some(Pos::new(2, 5))]);
        // With every cell visited there is nothing to hold.
        let all = vec![1; map.len()];
        assert_eq!(holds(&map, &cuts, &all, &[Pos::new(1, 1)], &[Pos::new(1, 7)]), [None]);
        // With only the far corner unvisited every cut is worth 1, no more than the walk to it.
        let mut corner = vec![1; map.len()];
        corner[map.index(Pos::new(1, 7))] = 0;
        assert_eq!(holds(&map, &cuts, &corner, &[Pos::new(1, 1)], &[Pos::new(3, 2)]), [None]);
    }

    #[test]
    fn a_searcher_in_a_corridor_is_followed_through_it() {
        let map = Map::parse(ROOMS).unwrap();
        let cuts = Cuts::new(&map);
        let held = holds(&map, &cuts, &vec![0; map.len()], &[Pos::new(2, 4), Pos::new(1, 1)], &[Pos::new(1, 7)]);
        assert_eq!(held, [Some(Pos::new(2, 4))], "the nearest searcher stands in the corridor");
        let held = holds(&map, &cuts, &vec![0; map.len()], &[Pos::new(2, 1), Pos::new(1, 1)], &[Pos::new(2, 6)]);
        // In a room they are not followed. Every corridor cell comes to 10 (2 x 9 - 2 x 4 at the door
        // (2,2), 2 x 5 at (2,6) where it stands): it holds where it is.
        assert_eq!(held, [Some(Pos::new(2, 6))], "a doorway is held");
    }

    #[test]
    fn a_winding_corridor_across_the_largest_map_is_searched_without_recursion() {
        // A serpentine corridor filling a 63x63 map: about two thousand cells in one chain.
        let side = 63;
        let mut rows: Vec<Vec<char>> = vec![vec!['#'; side]; side];
        for r in (1..side - 1).step_by(2) {
            rows[r][1..side - 1].fill(' ');
            let link = if (r / 2) % 2 == 0 { side - 2 } else { 1 };
            if r + 2 < side - 1 {
                rows[r + 1][link] = ' ';
            }
        }
        rows[1][1] = '1';
        rows[side - 2][side - 2] = 'A';
        let text: String = rows.iter().map(|r| r.iter().collect::<String>() + "\n").collect();
        let map = Map::parse(&text).unwrap();
        let free = map.free_cells().count() as u64;
        let w = worth(&map, |_| true, &[Pos::new(1, 1)]);
        assert_eq!(w(1, 2), free - 2, "the cell beside the searcher keeps the rest of the corridor");
    }
}
