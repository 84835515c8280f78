//! Per-agent observations and the critic's global state, in the two observation modes.
//!
//! Reference mode (SPEC 1.7 with the wall bug fixed, DECISIONS): `[walls E,S,W,N][5 pit slots, always
//! 0][board M][row / rows, col / cols][offset / 3 of every other agent within Chebyshev 3, else 0]`,
//! 17 values for 3 agents and 2 targets. State (SPEC 1.8): per agent `[walls 4, pits 5, board M]`,
//! then per agent `[one-hot row, one-hot col]`, 153 values on 20x20.
//!
//! Local mode (ours, for policies that work on maps they never saw): a `(2R+1)^2` window of walls
//! (outside the grid counts as wall) and one of the agent's own visits this episode, `R = 3`, then
//! the board, the normalised position and the neighbour offsets as in reference mode: 106 values for
//! 3 agents and 2 targets. Its state is every agent's observation, concatenated.
//!
//! Memory mode (ours, for searchers: the coverage reward depends on the team's visits, so they are
//! in the input and the critic's rewards are Markov): the same window of walls and one of the
//! *team's* visits, then for each move (up, down, left, right) whether it leads one step closer to
//! the nearest reachable cell the team has not visited, the share of such cells lying above, below,
//! left and right of the agent, and the distance to the nearest one over `rows + cols`; then the
//! share of targets the board reports found (one value, so one policy fits any target count), the
//! position and the neighbour offsets: 114 values for 3 agents. Its state is every agent's
//! observation, concatenated.
//!
//! Channels mode (ours, for one network that plays any team): four windows (walls; the team's
//! visits as the agent was told them; the visits it trusts; the other agents, roles unknown), the
//! memory summary of what it was told and of what it trusts, its territory (`territory`: for a
//! searcher the unvisited cells it is nearest to among the agents it hears, and the way to the
//! nearest; for an adversary the way to the nearest searcher), the shares of targets told and
//! trusted found, and the position: 224 values for any team, map and target count. A lie shows as
//! a difference between the told and the trusted channels. Its state is every agent's observation,
//! concatenated.

use super::Env;
use super::memory::SUMMARY_LEN;
use super::territory::TERRITORY_LEN;
use crate::map::Pos;
use crate::scenario::ObsMode;

/// Radius of the local window: 7x7 cells.
pub const LOCAL_RADIUS: i32 = 3;
const WINDOW: usize = ((2 * LOCAL_RADIUS + 1) * (2 * LOCAL_RADIUS + 1)) as usize;
/// Reference pit slots, kept (always zero) so the layout matches the authors' 17 values.
const PITS: usize = 5;
/// Neighbours further than this (Chebyshev) are not seen (SPEC 1.7).
pub const SIGHT: i32 = 3;

/// Length of a channels observation: four windows, two summaries, the territory, two board shares,
/// the position.
pub const CHANNELS_DIM: usize = 4 * WINDOW + 2 * SUMMARY_LEN + TERRITORY_LEN + 2 + 2;

/// Length of one agent's observation.
pub fn obs_dim(mode: ObsMode, n_agents: usize, n_targets: usize) -> usize {
    let common = n_targets + 2 + 2 * (n_agents - 1);
    match mode {
        ObsMode::Reference => 4 + PITS + common,
        ObsMode::Local => 2 * WINDOW + common,
        // One board value instead of one per target, so a policy plays maps with any target count.
        ObsMode::Memory => 2 * WINDOW + SUMMARY_LEN + common - n_targets + 1,
        ObsMode::Channels => CHANNELS_DIM,
    }
}

/// Length of the critic's global state.
pub fn state_dim(mode: ObsMode, n_agents: usize, n_targets: usize, rows: usize, cols: usize) -> usize {
    match mode {
        ObsMode::Reference => (4 + PITS + n_targets + rows + cols) * n_agents,
        ObsMode::Local | ObsMode::Memory | ObsMode::Channels => obs_dim(mode, n_agents, n_targets) * n_agents,
    }
}

/// The wall grid padded by [`LOCAL_RADIUS`] on every side, 1 for wall or outside.
pub(super) fn padded_walls(map: &crate::map::Map) -> Vec<f32> {
    let pad = LOCAL_RADIUS as usize;
    let stride = map.cols() + 2 * pad;
    let mut out = vec![1.0; (map.rows() + 2 * pad) * stride];
    for p in map.free_cells() {
        out[padded_index(map, p)] = 0.0;
    }
    out
}

/// Index of `p` in a grid padded by [`LOCAL_RADIUS`].
pub(super) fn padded_index(map: &crate::map::Map, p: Pos) -> usize {
    let pad = LOCAL_RADIUS as usize;
    (p.row as usize + pad) * (map.cols() + 2 * pad) + p.col as usize + pad
}

/// Wall bits E, S, W, N of every cell (outside the grid counts as wall), as a 4-bit mask.
pub(super) fn wall_masks(map: &crate::map::Map) -> Vec<u8> {
    (0..map.len())
        .map(|i| {
            let p = map.pos(i);
            let dirs = [(0, 1), (1, 0), (0, -1), (-1, 0)];
            dirs.iter().enumerate().fold(0u8, |m, (bit, &(dr, dc))| {
                let free = map.offset(p, dr, dc).is_some_and(|q| map.is_free(q));
                if free { m } else { m | 1 << bit }
            })
        })
        .collect()
}

impl Env {
    /// Writes agent `i`'s observation into `out` (length [`Env::obs_dim`]).
    pub(super) fn write_observation(&self, i: usize, out: &mut [f32]) {
        let me = self.ep.positions[i];
        let mut k = match self.setup.cfg.observation {
            ObsMode::Channels => return self.write_channels(i, out),
            ObsMode::Reference => {
                let mask = self.setup.wall_masks[self.setup.map.index(me)];
                for (bit, o) in out[..4].iter_mut().enumerate() {
                    *o = f32::from(mask >> bit & 1);
                }
                out[4..4 + PITS].fill(0.0);
                4 + PITS
            }
            ObsMode::Local => {
                let memory = &self.ep.memory[i * self.setup.padded_len..(i + 1) * self.setup.padded_len];
                self.write_window(me, memory, &mut out[..2 * WINDOW]);
                2 * WINDOW
            }
            ObsMode::Memory => {
                self.write_window(me, self.team_grid_of(i), &mut out[..2 * WINDOW]);
                let summary = &self.out.summaries[i * SUMMARY_LEN..(i + 1) * SUMMARY_LEN];
                out[2 * WINDOW..2 * WINDOW + SUMMARY_LEN].copy_from_slice(summary);
                2 * WINDOW + SUMMARY_LEN
            }
        };
        let board = self.board_of(i);
        if self.setup.cfg.observation == ObsMode::Memory {
            // Which targets are reported says nothing about where the others are: the share is enough.
            let reported = board.iter().filter(|&&b| b).count();
            out[k] = reported as f32 / board.len().max(1) as f32;
            k += 1;
        } else {
            for &b in board {
                out[k] = f32::from(u8::from(b));
                k += 1;
            }
        }
        out[k] = f32::from(me.row) / self.setup.map.rows() as f32;
        out[k + 1] = f32::from(me.col) / self.setup.map.cols() as f32;
        k += 2;
        for (j, &other) in self.ep.positions.iter().enumerate() {
            if j == i {
                continue;
            }
            let dr = i32::from(other.row) - i32::from(me.row);
            let dc = i32::from(other.col) - i32::from(me.col);
            let seen = dr.abs().max(dc.abs()) <= SIGHT;
            out[k] = if seen { dr as f32 / SIGHT as f32 } else { 0.0 };
            out[k + 1] = if seen { dc as f32 / SIGHT as f32 } else { 0.0 };
            k += 2;
        }
        debug_assert_eq!(k, out.len());
    }

    /// Agent `i`'s channels observation (see the module).
    fn write_channels(&self, i: usize, out: &mut [f32]) {
        let me = self.ep.positions[i];
        let (windows, rest) = out.split_at_mut(4 * WINDOW);
        let (told, trusted_and_others) = windows.split_at_mut(2 * WINDOW);
        self.write_window(me, self.team_grid_of(i), told);
        let (trusted, others) = trusted_and_others.split_at_mut(WINDOW);
        self.write_grid_window(me, self.trusted_grid_of(i), trusted);
        others.fill(0.0);
        let side = 2 * LOCAL_RADIUS + 1;
        for (j, &other) in self.ep.positions.iter().enumerate() {
            let dr = i32::from(other.row) - i32::from(me.row);
            let dc = i32::from(other.col) - i32::from(me.col);
            if j != i && dr.abs() <= LOCAL_RADIUS && dc.abs() <= LOCAL_RADIUS {
                others[((dr + LOCAL_RADIUS) * side + dc + LOCAL_RADIUS) as usize] = 1.0;
            }
        }
        let summary = |s: &[f32]| s[i * SUMMARY_LEN..(i + 1) * SUMMARY_LEN].to_vec();
        rest[..SUMMARY_LEN].copy_from_slice(&summary(&self.out.summaries));
        rest[SUMMARY_LEN..2 * SUMMARY_LEN].copy_from_slice(&summary(&self.out.trusted_summaries));
        let k = 2 * SUMMARY_LEN;
        rest[k..k + TERRITORY_LEN].copy_from_slice(&self.out.territories[i * TERRITORY_LEN..(i + 1) * TERRITORY_LEN]);
        let share = |board: &[bool]| board.iter().filter(|&&b| b).count() as f32 / board.len().max(1) as f32;
        let k = k + TERRITORY_LEN;
        rest[k] = share(self.board_of(i));
        rest[k + 1] = share(self.trusted_board_of(i));
        rest[k + 2] = f32::from(me.row) / self.setup.map.rows() as f32;
        rest[k + 3] = f32::from(me.col) / self.setup.map.cols() as f32;
        debug_assert_eq!(k + 4, rest.len());
    }

    /// The windows of walls and of `memory` (a padded visit grid) around `me`.
    fn write_window(&self, me: Pos, memory: &[f32], out: &mut [f32]) {
        let (walls, visits) = out.split_at_mut(WINDOW);
        self.write_grid_window(me, &self.setup.padded_walls, walls);
        self.write_grid_window(me, memory, visits);
    }

    /// The window of a grid padded by [`LOCAL_RADIUS`] around `me`: being padded, each window row
    /// is one contiguous copy.
    fn write_grid_window(&self, me: Pos, grid: &[f32], out: &mut [f32]) {
        let side = (2 * LOCAL_RADIUS + 1) as usize;
        let stride = self.setup.map.cols() + 2 * LOCAL_RADIUS as usize;
        for r in 0..side {
            let start = (me.row as usize + r) * stride + me.col as usize;
            out[r * side..(r + 1) * side].copy_from_slice(&grid[start..start + side]);
        }
    }

    /// Writes the critic's global state into `out` (length [`Env::state_dim`]).
    pub fn write_state(&self, out: &mut [f32]) {
        let n = self.ep.positions.len();
        match self.setup.cfg.observation {
            ObsMode::Reference => {
                let m = self.ep.targets.len();
                let per = 4 + PITS + m;
                for (i, &p) in self.ep.positions.iter().enumerate() {
                    let o = &mut out[i * per..(i + 1) * per];
                    let mask = self.setup.wall_masks[self.setup.map.index(p)];
                    for (bit, v) in o[..4].iter_mut().enumerate() {
                        *v = f32::from(mask >> bit & 1);
                    }
                    o[4..4 + PITS].fill(0.0);
                    for (t, &b) in self.board_of(i).iter().enumerate() {
                        o[4 + PITS + t] = f32::from(u8::from(b));
                    }
                }
                let (rows, cols) = (self.setup.map.rows(), self.setup.map.cols());
                let tail = &mut out[n * per..];
                tail.fill(0.0);
                for (i, &p) in self.ep.positions.iter().enumerate() {
                    let base = i * (rows + cols);
                    tail[base + p.row as usize] = 1.0;
                    tail[base + rows + p.col as usize] = 1.0;
                }
            }
            ObsMode::Local | ObsMode::Memory | ObsMode::Channels => {
                let d = self.setup.obs_dim;
                out[..n * d].copy_from_slice(&self.out.obs[..n * d]);
            }
        }
    }
}
