//! Random solvable maps: a walled room with random wall bars, every free cell connected to the
//! agents' starts, used to train and test the map-general policy on maps it never saw.

use rand::Rng as _;

use super::{Cell, Map, Pos, bfs};
use crate::rng::Rng;
use crate::{Error, Result};

/// What to generate.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct GenerateConfig {
    /// Rows, border included.
    pub rows: usize,
    /// Columns, border included.
    pub cols: usize,
    /// Agent start cells, side by side near the bottom.
    pub agents: usize,
    /// Targets, placed on random reachable cells.
    pub targets: usize,
    /// Wall bars to try to place.
    pub bars: usize,
}

impl GenerateConfig {
    /// 20x20 like the paper's maps: 3 agents, 2 targets, 8 bars.
    pub fn paper() -> Self {
        Self { rows: 20, cols: 20, agents: 3, targets: 2, bars: 8 }
    }
}

/// One random map; the same `rng` state gives the same map.
///
/// Bars that would cut the free space in two are taken back, so every free cell stays reachable.
pub fn generate(cfg: &GenerateConfig, rng: &mut Rng) -> Result<Map> {
    let (rows, cols) = (cfg.rows, cfg.cols);
    if rows < 7 || cols < cfg.agents + 4 || rows > super::MAX_SIDE || cols > super::MAX_SIDE {
        return Err(Error::Config { field: "size", reason: format!("{rows}x{cols} cannot hold the agents") });
    }
    let mut cells = vec![Cell::Floor; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            if r == 0 || c == 0 || r + 1 == rows || c + 1 == cols {
                cells[r * cols + c] = Cell::Wall;
            }
        }
    }
    let start_row = rows - 2;
    let first = (cols - cfg.agents) / 2;
    let starts: Vec<Pos> = (0..cfg.agents).map(|i| Pos::new(start_row, first + i)).collect();
    for _ in 0..cfg.bars {
        let horizontal = rng.random_bool(0.5);
        let len = rng.random_range(3..=(if horizontal { cols } else { rows } / 2).max(3));
        let (r0, c0) = (rng.random_range(1..rows - 1), rng.random_range(1..cols - 1));
        let bar: Vec<usize> = (0..len)
            .map(|k| if horizontal { (r0, c0 + k) } else { (r0 + k, c0) })
            .filter(|&(r, c)| r < rows - 1 && c < cols - 1 && r < start_row - 1)
            .map(|(r, c)| r * cols + c)
            .collect();
        let before = cells.clone();
        for &i in &bar {
            cells[i] = Cell::Wall;
        }
        if !connected(rows, cols, &cells, &starts) {
            cells = before;
        }
    }
    let probe = Map { rows, cols, cells: cells.clone(), starts: starts.clone(), targets: Vec::new() };
    let reach = bfs(&probe, starts.iter().copied());
    let mut candidates: Vec<Pos> =
        probe.free_cells().filter(|p| !starts.contains(p) && reach.get(&probe, *p).is_some()).collect();
    let mut targets = Vec::with_capacity(cfg.targets);
    for _ in 0..cfg.targets {
        if candidates.is_empty() {
            break;
        }
        targets.push(candidates.swap_remove(rng.random_range(0..candidates.len())));
    }
    Map::new(rows, cols, cells, starts, targets).map_err(Error::Map)
}

fn connected(rows: usize, cols: usize, cells: &[Cell], starts: &[Pos]) -> bool {
    let map = Map { rows, cols, cells: cells.to_vec(), starts: starts.to_vec(), targets: Vec::new() };
    let reach = bfs(&map, starts.iter().copied());
    map.free_cells().all(|p| reach.get(&map, p).is_some())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn maps_are_valid_connected_and_seeded() {
        for seed in 0..30 {
            let map = generate(&GenerateConfig::paper(), &mut Rng::seed_from_u64(seed)).unwrap();
            assert_eq!((map.rows(), map.cols(), map.starts().len(), map.targets().len()), (20, 20, 3, 2));
            assert!(connected(20, 20, map.cells(), map.starts()));
            assert!(map.cells().iter().filter(|c| **c == Cell::Wall).count() > 76, "some bars placed");
            assert_eq!(Map::parse(&map.to_text()).unwrap(), map);
        }
        let a = generate(&GenerateConfig::paper(), &mut Rng::seed_from_u64(3)).unwrap();
        let b = generate(&GenerateConfig::paper(), &mut Rng::seed_from_u64(3)).unwrap();
        assert_eq!(a, b);
    }
}
