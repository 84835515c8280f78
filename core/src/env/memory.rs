//! The team memory the memory observation reads: which cells the cooperative team has visited
//! this episode, and, as seen from each agent, which moves lead towards the nearest reachable cell
//! it has not, and how much of the unvisited area lies in each direction.
//!
//! The coverage reward (Eqs. 5 and 6) pays for cells the *team* has not visited, so a policy that
//! is to earn it needs the team's visits in its input; the summary adds where such cells lie beyond
//! the local window. Rows are bitsets (a map is at most 64 columns wide), so the distances come from
//! one multi-source breadth-first search from every unvisited cell, a few word operations per row
//! and layer, computed only as deep as the asked-for cells need and kept until a visit changes the
//! sources: near unvisited cells, where searchers spend their time, that is a handful of layers.

use crate::map::{Map, Pos};

/// Distance of a cell no unvisited cell can be reached from.
pub const FAR: u16 = u16::MAX;

/// Values of one agent's summary: 4 towards-bits, 4 shares, 1 distance.
pub const SUMMARY_LEN: usize = 9;

/// The team's visit memory on one map.
#[derive(Debug, Clone)]
pub struct TeamMemory {
    rows: usize,
    cols: usize,
    /// Per row, bit `c` set when cell `(row, c)` is free.
    free: Vec<u64>,
    /// Per row, the cells the team must eventually visit: free and reachable from a cooperative start.
    reachable: Vec<u64>,
    reachable_count: usize,
    /// Per row, the cells a cooperative agent stood on this episode.
    visited: Vec<u64>,
    /// Reachable unvisited cells in the rows before each row (`rows + 1` entries) and in the
    /// columns before each column (`cols + 1`).
    rows_before: Vec<u32>,
    cols_before: Vec<u32>,
    unvisited: usize,
    /// The search's layers so far, layer-major, one word per row: layer `l` holds the cells at
    /// distance `l` from the nearest unvisited cell. Kept between calls and extended on demand,
    /// restarted after a visit changes the sources.
    layers: Vec<u64>,
    /// Layers computed; 0 after a new visit.
    depth: usize,
    /// Union of the computed layers.
    seen: Vec<u64>,
    /// True once a layer reached nothing new: every cell not seen is [`FAR`].
    exhausted: bool,
}

impl TeamMemory {
    /// An empty memory for `map`, where `reachable[i]` marks the cells the team can reach.
    ///
    /// # Panics
    /// When the map is wider than 64 columns, which `Map::parse` never accepts.
    pub fn new(map: &Map, reachable: &[bool]) -> Self {
        let (rows, cols) = (map.rows(), map.cols());
        assert!(cols <= 64, "maps are at most 64 columns wide");
        let mut free = vec![0u64; rows];
        let mut reach = vec![0u64; rows];
        for p in map.free_cells() {
            free[p.row as usize] |= 1 << p.col;
            if reachable[map.index(p)] {
                reach[p.row as usize] |= 1 << p.col;
            }
        }
        let reachable_count = reach.iter().map(|r| r.count_ones() as usize).sum();
        let mut memory = Self {
            rows,
            cols,
            free,
            reachable: reach,
            reachable_count,
            visited: vec![0; rows],
            rows_before: vec![0; rows + 1],
            cols_before: vec![0; cols + 1],
            unvisited: 0,
            layers: Vec::new(),
            depth: 0,
            seen: vec![0; rows],
            exhausted: false,
        };
        memory.clear();
        memory
    }

    /// Forgets every visit (a new episode).
    pub fn clear(&mut self) {
        self.depth = 0;
        self.visited.fill(0);
        self.unvisited = self.reachable_count;
        self.rows_before[0] = 0;
        for (r, &bits) in self.reachable.iter().enumerate() {
            self.rows_before[r + 1] = self.rows_before[r] + bits.count_ones();
        }
        self.cols_before[0] = 0;
        for c in 0..self.cols {
            let in_col = self.reachable.iter().filter(|&&bits| bits >> c & 1 == 1).count() as u32;
            self.cols_before[c + 1] = self.cols_before[c] + in_col;
        }
    }

    /// Records a cooperative visit of `p`; true when the team had not been there.
    pub fn visit(&mut self, p: Pos) -> bool {
        let (r, bit) = (p.row as usize, 1u64 << p.col);
        if self.visited[r] & bit != 0 {
            return false;
        }
        self.visited[r] |= bit;
        self.depth = 0;
        if self.reachable[r] & bit != 0 {
            self.unvisited -= 1;
            self.rows_before[r + 1..].iter_mut().for_each(|n| *n -= 1);
            self.cols_before[p.col as usize + 1..].iter_mut().for_each(|n| *n -= 1);
        }
        true
    }

    /// Whether this memory holds a visit of `p`.
    pub fn is_visited(&self, p: Pos) -> bool {
        self.visited[p.row as usize] >> p.col & 1 == 1
    }

    /// The visited cells, one word per row (bit `c` for column `c`).
    pub fn visited_rows(&self) -> &[u64] {
        &self.visited
    }

    /// Reachable cells the team has not visited.
    pub fn unvisited(&self) -> usize {
        self.unvisited
    }

    /// Steps from each of `cells` to the nearest unvisited reachable cell ([`FAR`]: none), written
    /// into `out` in the same order.
    pub fn distances(&mut self, cells: &[Pos], out: &mut [u16]) {
        for (o, &p) in out.iter_mut().zip(cells) {
            *o = self.distance(p);
        }
    }

    /// Agent summaries for the cells `agents` stand on, [`SUMMARY_LEN`] values each into `out`:
    /// for each move (up, down, left, right) 1 when it leads one step closer to the nearest
    /// unvisited reachable cell; the share of the reachable cells that are unvisited and lie above,
    /// below, left of and right of the agent; and the distance to the nearest one over
    /// `rows + cols` (0 when none is left).
    pub fn summarize(&mut self, map: &Map, agents: &[Pos], out: &mut [f32]) {
        const MOVES: [(i32, i32); 4] = [(-1, 0), (1, 0), (0, -1), (0, 1)];
        let total = self.reachable_count.max(1) as f32;
        let span = (self.rows + self.cols) as f32;
        for (&p, o) in agents.iter().zip(out.chunks_exact_mut(SUMMARY_LEN)) {
            let d_here = self.distance(p);
            for (m, (dr, dc)) in MOVES.into_iter().enumerate() {
                // A blocked move keeps the agent where it is, so it never leads closer. A free
                // neighbour is closer exactly when it lies in the layer before this cell's, which
                // the search has already computed.
                let q = map.offset(p, dr, dc).filter(|&q| map.is_free(q));
                let closer = d_here != FAR
                    && d_here > 0
                    && q.is_some_and(|q| {
                        self.layers[(usize::from(d_here) - 1) * self.rows + q.row as usize] >> q.col & 1 == 1
                    });
                o[m] = f32::from(u8::from(closer));
            }
            // The prefix sums hold the unvisited cells before each row and column.
            let (r, c) = (p.row as usize, p.col as usize);
            let n = self.unvisited as u32;
            let above = self.rows_before[r];
            let below = n - self.rows_before[r + 1];
            let left = self.cols_before[c];
            let right = n - self.cols_before[c + 1];
            for (v, n) in o[4..8].iter_mut().zip([above, below, left, right]) {
                *v = n as f32 / total;
            }
            o[8] = if d_here == FAR { 0.0 } else { (f32::from(d_here) / span).min(1.0) };
        }
    }

    /// Distance of `p` from the nearest unvisited reachable cell: the layers of the multi-source
    /// breadth-first search from every such cell are extended until one holds `p`.
    fn distance(&mut self, p: Pos) -> u16 {
        let (r, bit) = (p.row as usize, 1u64 << p.col);
        if self.depth == 0 {
            self.start_search();
        }
        while self.seen[r] & bit == 0 {
            if self.exhausted || !self.extend() {
                return FAR;
            }
        }
        let rows = self.rows;
        let layer = (0..self.depth).find(|&l| self.layers[l * rows + r] & bit != 0);
        layer.map_or(FAR, |l| l.min(usize::from(FAR - 1)) as u16)
    }

    /// Layer 0: every unvisited reachable cell.
    fn start_search(&mut self) {
        let rows = self.rows;
        if self.layers.len() < rows {
            self.layers.resize(rows, 0);
        }
        for r in 0..rows {
            let sources = self.reachable[r] & !self.visited[r];
            self.layers[r] = sources;
            self.seen[r] = sources;
        }
        self.depth = 1;
        self.exhausted = self.unvisited == 0;
    }

    /// Computes the next layer from the last one on row bitsets; false when it is empty.
    fn extend(&mut self) -> bool {
        let rows = self.rows;
        let (last, next) = ((self.depth - 1) * rows, self.depth * rows);
        if self.layers.len() < next + rows {
            self.layers.resize(next + rows, 0);
        }
        let mut any = 0u64;
        for r in 0..rows {
            let f = self.layers[last + r];
            let mut grow = f | f << 1 | f >> 1;
            if r > 0 {
                grow |= self.layers[last + r - 1];
            }
            if r + 1 < rows {
                grow |= self.layers[last + r + 1];
            }
            let new = grow & self.free[r] & !self.seen[r];
            self.layers[next + r] = new;
            any |= new;
        }
        if any == 0 {
            self.exhausted = true;
            return false;
        }
        for r in 0..rows {
            self.seen[r] |= self.layers[next + r];
        }
        self.depth += 1;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corridor() -> (Map, TeamMemory) {
        // One row of five free cells between walls.
        let map = Map::parse("#######\n#1    #\n#######\n").unwrap();
        let reach: Vec<bool> = (0..map.len()).map(|i| map.is_free(map.pos(i))).collect();
        let memory = TeamMemory::new(&map, &reach);
        (map, memory)
    }

    fn cells(cols: std::ops::RangeInclusive<usize>) -> Vec<Pos> {
        cols.map(|c| Pos::new(1, c)).collect()
    }

    #[test]
    fn distances_count_steps_to_the_nearest_unvisited_cell() {
        let (map, mut m) = corridor();
        for p in cells(1..=3) {
            m.visit(p);
        }
        let mut d = [0; 5];
        m.distances(&cells(1..=5), &mut d);
        assert_eq!(d, [3, 2, 1, 0, 0]);
        assert_eq!(m.unvisited(), 2);
        let mut wall = [0];
        m.distances(&[Pos::new(0, 0)], &mut wall);
        assert_eq!(wall, [FAR], "walls are never reached");
        let mut s = [0.0; SUMMARY_LEN];
        m.summarize(&map, &[Pos::new(1, 2)], &mut s);
        // Right leads closer; 2 of 5 cells are unvisited, both to the right; distance 2 of 3 + 7.
        assert_eq!(s, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.4, 0.2]);
    }

    #[test]
    fn a_fully_visited_map_is_far_everywhere() {
        let (_, mut m) = corridor();
        for p in cells(1..=5) {
            assert!(m.visit(p));
        }
        assert!(!m.visit(Pos::new(1, 5)), "a second visit is not new");
        let mut d = [0; 5];
        m.distances(&cells(1..=5), &mut d);
        assert_eq!(d, [FAR; 5]);
        m.clear();
        m.distances(&cells(1..=1), &mut d[..1]);
        assert_eq!(d[0], 0);
    }

    #[test]
    fn distances_follow_the_walls() {
        // The unvisited cell (1,3) is behind a wall from (1,1): the way round is 4 steps.
        let map = Map::parse("#####\n#1#A#\n#   #\n#####\n").unwrap();
        let reach: Vec<bool> = (0..map.len()).map(|i| map.is_free(map.pos(i))).collect();
        let mut m = TeamMemory::new(&map, &reach);
        for p in [Pos::new(1, 1), Pos::new(2, 1), Pos::new(2, 2), Pos::new(2, 3)] {
            m.visit(p);
        }
        let mut d = [0; 1];
        m.distances(&[Pos::new(1, 1)], &mut d);
        assert_eq!(d, [4]);
    }
}
