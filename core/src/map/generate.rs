//! Random solvable maps of several families (the walled room with random wall bars here, rooms,
//! mazes and caves in `families`), every free cell connected to the agents' starts, used to train
//! and test the map-general policies on maps they never saw.

use rand::Rng as _;

use super::families;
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
    /// Wall bars to try to place (the bars family only).
    pub bars: usize,
    /// Which family of maps.
    #[serde(default)]
    pub family: Family,
}

/// A family of generated maps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// A walled room with random wall bars, the starts side by side near the bottom.
    #[default]
    Bars,
    /// Rooms joined by doors (recursive division), with doorways and dead-end rooms.
    Rooms,
    /// A maze of corridors one cell wide, with a few loops.
    Maze,
    /// Open caves grown by a cellular automaton.
    Caves,
}

impl Family {
    /// Every family, in a fixed order.
    pub const ALL: [Family; 4] = [Family::Bars, Family::Rooms, Family::Maze, Family::Caves];

    /// The name flags, files and tables use.
    pub fn name(self) -> &'static str {
        match self {
            Family::Bars => "bars",
            Family::Rooms => "rooms",
            Family::Maze => "maze",
            Family::Caves => "caves",
        }
    }

    /// The family called `name`.
    pub fn parse(name: &str) -> Result<Self> {
        Self::ALL.into_iter().find(|f| f.name() == name).ok_or_else(|| Error::Config {
            field: "family",
            reason: format!("unknown map family `{name}` (expected bars, rooms, maze or caves)"),
        })
    }
}

impl GenerateConfig {
    /// 20x20 like the paper's maps: 3 agents, 2 targets, 8 bars.
    pub fn paper() -> Self {
        Self { rows: 20, cols: 20, agents: 3, targets: 2, bars: 8, family: Family::Bars }
    }

    /// A `side` x `side` map of `family` with `agents` starts and `targets` targets, the paper's
    /// bars otherwise (the evaluation sets' maps: the held-out grid's and the validation set's).
    pub fn square(family: Family, side: usize, agents: usize, targets: usize) -> Self {
        Self { rows: side, cols: side, agents, targets, family, ..Self::paper() }
    }
}

/// One random map of `cfg.family`; the same `rng` state gives the same map.
pub fn generate(cfg: &GenerateConfig, rng: &mut Rng) -> Result<Map> {
    let (rows, cols) = (cfg.rows, cfg.cols);
    if rows < 7 || cols < cfg.agents + 4 || rows > super::MAX_SIDE || cols > super::MAX_SIDE {
        return Err(Error::Config { field: "size", reason: format!("{rows}x{cols} cannot hold the agents") });
    }
    // A draw whose connected region cannot hold the agents and targets (a small cave can close up)
    // is drawn again from the stream's next numbers.
    let mut last = None;
    for _ in 0..ATTEMPTS {
        let cells = match cfg.family {
            Family::Bars => return bars(cfg, rng),
            Family::Rooms => families::rooms(rows, cols, rng),
            Family::Maze => families::maze(rows, cols, rng),
            Family::Caves => families::caves(rows, cols, rng),
        };
        match families::finish(rows, cols, cells, cfg.agents, cfg.targets, rng) {
            Ok(map) => return Ok(map),
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or(Error::Config { field: "size", reason: "no map drawn".into() }))
}

/// Draws of one family's map before [`generate`] gives up.
const ATTEMPTS: usize = 32;

/// The bars family: bars that would cut the free space in two are taken back, so every free cell
/// stays reachable.
fn bars(cfg: &GenerateConfig, rng: &mut Rng) -> Result<Map> {
    let (rows, cols) = (cfg.rows, cfg.cols);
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

    #[test]
    fn every_family_gives_valid_connected_maps_of_every_size() {
        for family in Family::ALL {
            for (side, agents, targets) in [(12, 1, 1), (12, 6, 4), (16, 2, 2), (20, 4, 3), (32, 6, 4), (13, 3, 1)] {
                let mut walls = 0;
                for seed in 0..40 {
                    let cfg =
                        GenerateConfig { rows: side, cols: side, agents, targets, family, ..GenerateConfig::paper() };
                    let map = generate(&cfg, &mut Rng::seed_from_u64(seed)).unwrap();
                    let shape = (map.rows(), map.cols(), map.starts().len(), map.targets().len());
                    assert_eq!(shape, (side, side, agents, targets), "{family:?} {side}");
                    assert!(connected(side, side, map.cells(), map.starts()), "{family:?} {side} seed {seed}");
                    assert_eq!(Map::parse(&map.to_text()).unwrap(), map);
                    walls += map.cells().iter().filter(|c| **c == Cell::Wall).count();
                }
                // Every family puts walls inside the border, not only around it.
                assert!(walls > 40 * (4 * side - 4), "{family:?} {side}: no inner walls");
            }
        }
    }

    #[test]
    fn families_differ_and_are_seeded() {
        let cfg =
            |family| GenerateConfig { rows: 20, cols: 20, agents: 3, targets: 2, family, ..GenerateConfig::paper() };
        let maps: Vec<Map> =
            Family::ALL.iter().map(|&f| generate(&cfg(f), &mut Rng::seed_from_u64(5)).unwrap()).collect();
        for (i, a) in maps.iter().enumerate() {
            for b in &maps[i + 1..] {
                assert_ne!(a.cells(), b.cells());
            }
            let again = generate(&cfg(Family::ALL[i]), &mut Rng::seed_from_u64(5)).unwrap();
            assert_eq!(&again, a);
        }
        assert_eq!(Family::parse("maze").unwrap(), Family::Maze);
        assert!(Family::parse("cave").unwrap_err().to_string().contains("bars, rooms, maze or caves"));
    }
}
