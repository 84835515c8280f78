//! The map families beyond the walled room with bars: rooms joined by doors, mazes and open caves,
//! each connected, with the agents' starts clustered together and the targets on reachable cells.
//!
//! Every family fills a walled grid, keeps the largest connected free region (walling up the
//! rest, so every free cell is reachable), then places the starts as the cells nearest one random
//! free cell (a team that enters together) and the targets on random other free cells.

use rand::Rng as _;

use super::{Cell, Map, Pos, bfs};
use crate::rng::Rng;
use crate::{Error, Result};

/// Smallest side of a room before it is no longer divided.
const ROOM_SIDE: usize = 4;
/// Share of a maze's dead-end walls knocked through, so a maze has some loops.
const MAZE_LOOPS: f64 = 0.12;
/// A cave cell starts as wall with this probability, then the automaton smooths the grid.
const CAVE_FILL: f64 = 0.42;
/// Smoothing passes of the cave automaton.
const CAVE_PASSES: usize = 4;

/// A walled grid of `rows x cols`, every inner cell floor.
fn walled(rows: usize, cols: usize) -> Vec<Cell> {
    let mut cells = vec![Cell::Floor; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            if r == 0 || c == 0 || r + 1 == rows || c + 1 == cols {
                cells[r * cols + c] = Cell::Wall;
            }
        }
    }
    cells
}

/// Rooms joined by doors: the room is divided by recursive division, each dividing wall with one
/// door, until the rooms are [`ROOM_SIDE`] cells across; doorways and dead-end rooms result.
pub(super) fn rooms(rows: usize, cols: usize, rng: &mut Rng) -> Vec<Cell> {
    let mut cells = walled(rows, cols);
    divide(&mut cells, cols, (1, 1, rows - 2, cols - 2), rng);
    cells
}

/// Divides the inner area `(top, left, height, width)` with one wall and one door, then each side.
fn divide(cells: &mut [Cell], cols: usize, area: (usize, usize, usize, usize), rng: &mut Rng) {
    let (top, left, height, width) = area;
    let can_row = height > 2 * ROOM_SIDE;
    let can_col = width > 2 * ROOM_SIDE;
    if !can_row && !can_col {
        return;
    }
    let horizontal =
        if can_row && can_col { rng.random_bool(height as f64 / (height + width) as f64) } else { can_row };
    // A dividing line leaves at least `ROOM_SIDE` cells on each side; a door's neighbours on the
    // line stay wall, and a line never blocks an earlier door (it never lands on an open cell of
    // the border it meets, checked below by walling only floor cells between two walls).
    if horizontal {
        let r = top + rng.random_range(ROOM_SIDE..height - ROOM_SIDE);
        let door = left + rng.random_range(0..width);
        for c in left..left + width {
            if c != door {
                cells[r * cols + c] = Cell::Wall;
            }
        }
        unblock(cells, cols, (r, left), (r, left + width - 1), true);
        divide(cells, cols, (top, left, r - top, width), rng);
        divide(cells, cols, (r + 1, left, top + height - r - 1, width), rng);
    } else {
        let c = left + rng.random_range(ROOM_SIDE..width - ROOM_SIDE);
        let door = top + rng.random_range(0..height);
        for r in top..top + height {
            if r != door {
                cells[r * cols + c] = Cell::Wall;
            }
        }
        unblock(cells, cols, (top, c), (top + height - 1, c), false);
        divide(cells, cols, (top, left, height, c - left), rng);
        divide(cells, cols, (top, c + 1, height, left + width - c - 1), rng);
    }
}

/// Opens a wall's end cell where the outer wall it meets has a door there, so a new wall never
/// closes an earlier door.
fn unblock(cells: &mut [Cell], cols: usize, first: (usize, usize), last: (usize, usize), horizontal: bool) {
    for (r, c) in [first, last] {
        let beyond = if horizontal {
            if (r, c) == first { (r, c - 1) } else { (r, c + 1) }
        } else if (r, c) == first {
            (r - 1, c)
        } else {
            (r + 1, c)
        };
        if cells[beyond.0 * cols + beyond.1] == Cell::Floor {
            cells[r * cols + c] = Cell::Floor;
        }
    }
}

/// A maze: corridors one cell wide carved by a randomised depth-first search on the odd cells,
/// with [`MAZE_LOOPS`] of the remaining inner walls between two corridors knocked through.
pub(super) fn maze(rows: usize, cols: usize, rng: &mut Rng) -> Vec<Cell> {
    let mut cells = vec![Cell::Wall; rows * cols];
    let (lattice_rows, lattice_cols) = ((rows - 1) / 2, (cols - 1) / 2);
    let at = |lr: usize, lc: usize| (2 * lr + 1) * cols + 2 * lc + 1;
    let mut seen = vec![false; lattice_rows * lattice_cols];
    let start = (rng.random_range(0..lattice_rows), rng.random_range(0..lattice_cols));
    let mut stack = vec![start];
    seen[start.0 * lattice_cols + start.1] = true;
    cells[at(start.0, start.1)] = Cell::Floor;
    while let Some(&(lr, lc)) = stack.last() {
        let mut next = Vec::with_capacity(4);
        for (dr, dc) in [(-1i32, 0i32), (1, 0), (0, -1), (0, 1)] {
            let (nr, nc) = (lr as i32 + dr, lc as i32 + dc);
            if nr >= 0 && nc >= 0 && (nr as usize) < lattice_rows && (nc as usize) < lattice_cols {
                let (nr, nc) = (nr as usize, nc as usize);
                if !seen[nr * lattice_cols + nc] {
                    next.push((nr, nc));
                }
            }
        }
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let (nr, nc) = next[rng.random_range(0..next.len())];
        seen[nr * lattice_cols + nc] = true;
        cells[at(nr, nc)] = Cell::Floor;
        cells[(lr + nr + 1) * cols + lc + nc + 1] = Cell::Floor;
        stack.push((nr, nc));
    }
    for r in 1..rows - 1 {
        for c in 1..cols - 1 {
            let i = r * cols + c;
            if cells[i] != Cell::Wall {
                continue;
            }
            let open = |j: usize| cells[j] == Cell::Floor;
            let between = (open(i - 1) && open(i + 1) && !open(i - cols) && !open(i + cols))
                || (open(i - cols) && open(i + cols) && !open(i - 1) && !open(i + 1));
            if between && rng.random_bool(MAZE_LOOPS) {
                cells[i] = Cell::Floor;
            }
        }
    }
    cells
}

/// Open caves: random fill, then [`CAVE_PASSES`] passes of the 4-5 cellular automaton (a cell
/// becomes wall with five or more wall neighbours of eight, floor with three or fewer).
pub(super) fn caves(rows: usize, cols: usize, rng: &mut Rng) -> Vec<Cell> {
    let mut cells = walled(rows, cols);
    for r in 1..rows - 1 {
        for c in 1..cols - 1 {
            if rng.random_bool(CAVE_FILL) {
                cells[r * cols + c] = Cell::Wall;
            }
        }
    }
    for _ in 0..CAVE_PASSES {
        let before = cells.clone();
        for r in 1..rows - 1 {
            for c in 1..cols - 1 {
                let walls = (r - 1..=r + 1)
                    .flat_map(|rr| (c - 1..=c + 1).map(move |cc| (rr, cc)))
                    .filter(|&(rr, cc)| (rr, cc) != (r, c) && before[rr * cols + cc] == Cell::Wall)
                    .count();
                if walls >= 5 {
                    cells[r * cols + c] = Cell::Wall;
                } else if walls <= 3 {
                    cells[r * cols + c] = Cell::Floor;
                }
            }
        }
    }
    cells
}

/// Walls up every free cell outside the largest connected free region; the region's cells.
fn keep_largest_region(rows: usize, cols: usize, cells: &mut [Cell]) -> Vec<Pos> {
    let probe = Map { rows, cols, cells: cells.to_vec(), starts: Vec::new(), targets: Vec::new() };
    let mut region = vec![usize::MAX; rows * cols];
    let mut best: Vec<Pos> = Vec::new();
    for p in probe.free_cells() {
        if region[probe.index(p)] != usize::MAX {
            continue;
        }
        let reach = bfs(&probe, [p]);
        let part: Vec<Pos> = probe.free_cells().filter(|&q| reach.get(&probe, q).is_some()).collect();
        for &q in &part {
            region[probe.index(q)] = 0;
        }
        if part.len() > best.len() {
            best = part;
        }
    }
    for (i, cell) in cells.iter_mut().enumerate() {
        if *cell == Cell::Floor && !best.contains(&Pos::new(i / cols, i % cols)) {
            *cell = Cell::Wall;
        }
    }
    best
}

/// A map of `cells` with `agents` starts clustered around a random free cell and `targets` on
/// random other free cells, after walling up all but the largest region.
pub(super) fn finish(
    rows: usize,
    cols: usize,
    mut cells: Vec<Cell>,
    agents: usize,
    targets: usize,
    rng: &mut Rng,
) -> Result<Map> {
    let region = keep_largest_region(rows, cols, &mut cells);
    if region.len() < agents + targets.max(1) + 4 {
        return Err(Error::Config {
            field: "size",
            reason: format!("a {rows}x{cols} map left only {} connected free cells", region.len()),
        });
    }
    let probe = Map { rows, cols, cells: cells.clone(), starts: Vec::new(), targets: Vec::new() };
    let centre = region[rng.random_range(0..region.len())];
    let dist = bfs(&probe, [centre]);
    let mut by_distance = region.clone();
    by_distance.sort_by_key(|&p| (dist.get(&probe, p), p.row, p.col));
    let starts: Vec<Pos> = by_distance[..agents].to_vec();
    let mut candidates: Vec<Pos> = region.into_iter().filter(|p| !starts.contains(p)).collect();
    let mut placed = Vec::with_capacity(targets);
    for _ in 0..targets {
        placed.push(candidates.swap_remove(rng.random_range(0..candidates.len())));
    }
    Map::new(rows, cols, cells, starts, placed).map_err(Error::Map)
}
