//! Gridworld maps: cells, start cells and targets, read from and written to the reference text format.
//!
//! The format (SPEC 1.1, DECISIONS "Maps"): one line per row, `#` wall, `1`-`9` agent start cells,
//! `A`-`H` targets, space floor, `!` read as floor. CRLF and trailing whitespace are tolerated.
//! Our own rule: the outermost ring must be walls, so a row never ends in floor that trailing
//! whitespace stripping could lose, and reading what we write gives the same map back.

mod cuts;
mod families;
mod generate;
mod parse;
mod path;

pub use crate::error::{MapError, MapErrorKind};
pub use cuts::{Cuts, holds};
pub use generate::{Family, GenerateConfig, generate};
pub(crate) use path::search;
pub use path::{Distances, bfs, bfs_avoiding};

/// The largest grid side we accept.
pub const MAX_SIDE: usize = 64;
/// The most agents a map may place (start digits `1`-`9`).
pub const MAX_AGENTS: usize = 9;
/// The most targets a map may place (letters `A`-`H`).
pub const MAX_TARGETS: usize = 8;

/// The text format's wall character.
pub const WALL: char = '#';
/// The text format's floor character, the one we write.
pub const FLOOR: char = ' ';
/// Also read as floor (SPEC 1.1); never written.
pub const FLOOR_READ: char = '!';
/// The start digit of the first agent; agent `i` (from 0) is the `i`-th digit after it.
pub const FIRST_AGENT: char = '1';
/// The letter of the first target; target `m` (from 0) is the `m`-th letter after it.
pub const FIRST_TARGET: char = 'A';
/// The start digit of the last agent a map may place (`9`).
pub const LAST_AGENT: char = agent_char(MAX_AGENTS - 1);

/// The start digit of agent `i` (from 0); `i` below [`MAX_AGENTS`].
pub const fn agent_char(i: usize) -> char {
    (FIRST_AGENT as u8 + i as u8) as char
}

/// The letter of target `m` (from 0); `m` below [`MAX_TARGETS`] for a valid map.
pub const fn target_char(m: usize) -> char {
    (FIRST_TARGET as u8 + m as u8) as char
}

/// A cell position: row from the top, column from the left (the reference's `(x, y)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Pos {
    /// Row index, 0 at the top.
    pub row: u16,
    /// Column index, 0 at the left.
    pub col: u16,
}

impl Pos {
    /// A position from row and column.
    pub const fn new(row: usize, col: usize) -> Self {
        Self { row: row as u16, col: col as u16 }
    }

    /// Manhattan distance |dr| + |dc|.
    pub fn manhattan(self, other: Pos) -> u32 {
        (self.row.abs_diff(other.row) + self.col.abs_diff(other.col)) as u32
    }

    /// Chebyshev distance max(|dr|, |dc|).
    pub fn chebyshev(self, other: Pos) -> u32 {
        self.row.abs_diff(other.row).max(self.col.abs_diff(other.col)) as u32
    }
}

/// What a cell is made of. Agents and targets are kept apart from the terrain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    /// Passable floor.
    Floor,
    /// Impassable wall.
    Wall,
}

/// A validated map: terrain, agent start cells (by digit) and target cells (by letter).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Map {
    rows: usize,
    cols: usize,
    cells: Vec<Cell>,
    starts: Vec<Pos>,
    targets: Vec<Pos>,
}

impl Map {
    /// Builds and validates a map from parts; every problem is reported at once.
    pub fn new(
        rows: usize,
        cols: usize,
        cells: Vec<Cell>,
        starts: Vec<Pos>,
        targets: Vec<Pos>,
    ) -> Result<Self, Vec<MapError>> {
        let map = Self { rows, cols, cells, starts, targets };
        let errors = map.validate();
        if errors.is_empty() { Ok(map) } else { Err(errors) }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Number of cells, `rows * cols`.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// True when the map has no cells (never for a validated map).
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Agent start cells, index `i` for digit `i + 1`.
    pub fn starts(&self) -> &[Pos] {
        &self.starts
    }

    /// Target cells, index `m` for letter `'A' + m`.
    pub fn targets(&self) -> &[Pos] {
        &self.targets
    }

    /// The same terrain and starts with other targets.
    pub fn with_targets(&self, targets: Vec<Pos>) -> Result<Self, Vec<MapError>> {
        Self::new(self.rows, self.cols, self.cells.clone(), self.starts.clone(), targets)
    }

    /// The same terrain and targets with other start cells.
    pub fn with_starts(&self, starts: Vec<Pos>) -> Result<Self, Vec<MapError>> {
        Self::new(self.rows, self.cols, self.cells.clone(), starts, self.targets.clone())
    }

    /// Flat index of a position (row-major).
    pub fn index(&self, p: Pos) -> usize {
        p.row as usize * self.cols + p.col as usize
    }

    /// Position of a flat index.
    pub fn pos(&self, index: usize) -> Pos {
        Pos::new(index / self.cols, index % self.cols)
    }

    /// The terrain at `p`; outside the grid counts as wall.
    pub fn cell(&self, p: Pos) -> Cell {
        if (p.row as usize) < self.rows && (p.col as usize) < self.cols {
            self.cells[self.index(p)]
        } else {
            Cell::Wall
        }
    }

    /// True when `p` is inside the grid and not a wall.
    pub fn is_free(&self, p: Pos) -> bool {
        self.cell(p) == Cell::Floor
    }

    /// The terrain, row-major.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// The neighbour of `p` one step in direction `(dr, dc)`, if inside the grid.
    pub fn offset(&self, p: Pos, dr: i32, dc: i32) -> Option<Pos> {
        let r = p.row as i32 + dr;
        let c = p.col as i32 + dc;
        (r >= 0 && c >= 0 && (r as usize) < self.rows && (c as usize) < self.cols)
            .then(|| Pos::new(r as usize, c as usize))
    }

    /// Free neighbours of `p` in action order: up, down, left, right.
    pub fn neighbours(&self, p: Pos) -> impl Iterator<Item = Pos> + '_ {
        [(-1, 0), (1, 0), (0, -1), (0, 1)]
            .into_iter()
            .filter_map(move |(dr, dc)| self.offset(p, dr, dc))
            .filter(|&q| self.is_free(q))
    }

    /// Every free cell, row-major.
    pub fn free_cells(&self) -> impl Iterator<Item = Pos> + '_ {
        (0..self.cells.len()).map(|i| self.pos(i)).filter(|&p| self.is_free(p))
    }
}
