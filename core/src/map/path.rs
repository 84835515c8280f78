//! Breadth-first shortest paths on the grid, used by validation, baselines and the oracle.

use std::collections::VecDeque;

use super::{Map, Pos};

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
    let mut dist = vec![u32::MAX; map.len()];
    let mut queue = VecDeque::new();
    for s in sources {
        if map.is_free(s) && dist[map.index(s)] == u32::MAX {
            dist[map.index(s)] = 0;
            queue.push_back(s);
        }
    }
    while let Some(p) = queue.pop_front() {
        let d = dist[map.index(p)] + 1;
        for q in map.neighbours(p) {
            let i = map.index(q);
            if dist[i] == u32::MAX {
                dist[i] = d;
                queue.push_back(q);
            }
        }
    }
    Distances { dist }
}
