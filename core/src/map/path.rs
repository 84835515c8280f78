//! Breadth-first shortest paths on the grid, used by validation, baselines and the oracle.

use super::{Cell, Map, Pos};

/// Shortest path lengths from a set of sources to every cell (`u32::MAX` for unreachable).
#[derive(Debug, Clone)]
pub struct Distances {
    dist: Vec<u32>,
}

impl Distances {
    /// Distance to `p`, or `None` when no source reaches it.
    pub fn get(&self, map: &Map, p: Pos) -> Option<u32> {
        let d = *self.dist.get(map.index(p))?;
        (d != u32::MAX).then_some(d)
    }

    /// Raw distances, row-major, `u32::MAX` for unreachable.
    pub fn as_slice(&self) -> &[u32] {
        &self.dist
    }
}

/// Multi-source BFS over free cells with 4-neighbour moves.
pub fn bfs(map: &Map, sources: impl IntoIterator<Item = Pos>) -> Distances {
    let (dist, _) = search(map, sources, |_| false, |_, _| {});
    Distances { dist }
}

/// Multi-source BFS as [`bfs`], never entering a cell of `blocked`.
pub fn bfs_avoiding(map: &Map, sources: impl IntoIterator<Item = Pos>, blocked: &[Pos]) -> Distances {
    let blocked: Vec<usize> = blocked.iter().map(|&b| map.index(b)).collect();
    let (dist, _) = search(map, sources, |j| blocked.contains(&j), |_, _| {});
    Distances { dist }
}

/// Breadth-first search over the free cells from `sources`, never entering a cell `blocked`
/// accepts (flat index): each cell's distance (`u32::MAX` where unreached) and the cells in the
/// order they were reached, as flat indices. A cell's neighbours are taken up, down, left, right,
/// and `reached(cell, from)` is called as each non-source cell is reached, so the first path found
/// to a cell, its parent and the visiting order are those of a queue of positions expanded in that
/// order. Flat indices and a plain vector as the queue: every observation and planner step runs
/// several of these over the whole map.
pub(crate) fn search(
    map: &Map,
    sources: impl IntoIterator<Item = Pos>,
    blocked: impl Fn(usize) -> bool,
    mut reached: impl FnMut(usize, usize),
) -> (Vec<u32>, Vec<u32>) {
    let (rows, cols, cells) = (map.rows(), map.cols(), map.cells());
    let mut dist = vec![u32::MAX; cells.len()];
    let mut order: Vec<u32> = Vec::with_capacity(cells.len());
    for s in sources {
        if map.is_free(s) && dist[map.index(s)] == u32::MAX {
            dist[map.index(s)] = 0;
            order.push(map.index(s) as u32);
        }
    }
    let mut head = 0;
    while let Some(&next) = order.get(head) {
        head += 1;
        let i = next as usize;
        let d = dist[i] + 1;
        let (r, c) = (i / cols, i % cols);
        let neighbours = [
            (r > 0, i.wrapping_sub(cols)),
            (r + 1 < rows, i + cols),
            (c > 0, i.wrapping_sub(1)),
            (c + 1 < cols, i + 1),
        ];
        for (inside, j) in neighbours {
            if inside && dist[j] == u32::MAX && cells[j] == Cell::Floor && !blocked(j) {
                dist[j] = d;
                order.push(j as u32);
                reached(j, i);
            }
        }
    }
    (dist, order)
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;

    use super::*;

    /// The search it replaced: a queue of positions, neighbours through `Map::neighbours`.
    fn by_positions(map: &Map, sources: &[Pos], blocked: &[Pos]) -> (Vec<u32>, Vec<u32>, Vec<Pos>) {
        let (mut dist, mut parent, mut order) = (vec![u32::MAX; map.len()], vec![u32::MAX; map.len()], Vec::new());
        let mut queue = VecDeque::new();
        for &s in sources {
            if map.is_free(s) && dist[map.index(s)] == u32::MAX {
                dist[map.index(s)] = 0;
                queue.push_back(s);
            }
        }
        while let Some(p) = queue.pop_front() {
            order.push(p);
            let d = dist[map.index(p)] + 1;
            for q in map.neighbours(p) {
                let i = map.index(q);
                if dist[i] == u32::MAX && !blocked.contains(&q) {
                    dist[i] = d;
                    parent[i] = map.index(p) as u32;
                    queue.push_back(q);
                }
            }
        }
        (dist, parent, order)
    }

    #[test]
    fn the_search_reaches_cells_in_the_order_distances_and_parents_of_a_queue_of_positions() {
        use crate::map::{Family, GenerateConfig, generate};
        for (k, family) in Family::ALL.into_iter().enumerate() {
            for side in [12, 17, 32] {
                let cfg = GenerateConfig {
                    rows: side,
                    cols: side + 3,
                    agents: 4,
                    targets: 2,
                    family,
                    ..GenerateConfig::paper()
                };
                let map = generate(&cfg, &mut crate::rng::stream(77, (k * 100 + side) as u64)).unwrap();
                let starts = map.starts().to_vec();
                for (sources, blocked) in
                    [(&starts[..1], &starts[1..3]), (&starts[..], &[][..]), (&starts[2..], &starts[..1])]
                {
                    let (want_dist, want_parent, want_order) = by_positions(&map, sources, blocked);
                    let blocked_at: Vec<usize> = blocked.iter().map(|&b| map.index(b)).collect();
                    let mut parent = vec![u32::MAX; map.len()];
                    let (dist, order) =
                        search(&map, sources.iter().copied(), |j| blocked_at.contains(&j), |j, i| parent[j] = i as u32);
                    assert_eq!(dist, want_dist, "{family:?} {side}");
                    assert_eq!(parent, want_parent, "{family:?} {side}");
                    assert_eq!(order, want_order.iter().map(|&p| map.index(p) as u32).collect::<Vec<_>>());
                    assert_eq!(bfs(&map, sources.iter().copied()).as_slice(), by_positions(&map, sources, &[]).0);
                }
            }
        }
    }
}
