//! What one holder knows, or claims: targets reported found and cells reported visited. The team
//! holds one ([`super::Beliefs`]), and so does every agent's copy (`comms`).

use super::memory::TeamMemory;
use super::observe::padded_index;
use crate::map::{Map, Pos};

/// What one holder knows (or, for an adversary's copy, claims): targets reported found and cells
/// reported visited.
#[derive(Debug, Clone)]
pub struct Knowledge {
    /// Per target, whether it is reported found.
    pub board: Vec<bool>,
    /// The cells reported visited, with the distance field the memory observation reads.
    pub memory: TeamMemory,
    /// The same cells, 1.0 or 0.0, on the grid padded for the observation's window.
    pub grid: Vec<f32>,
}

impl Knowledge {
    pub(super) fn new(n_targets: usize, memory: TeamMemory, padded_len: usize) -> Self {
        Self { board: vec![false; n_targets], memory, grid: vec![0.0; padded_len] }
    }

    pub(super) fn clear(&mut self) {
        self.board.fill(false);
        self.memory.clear();
        self.grid.fill(0.0);
    }

    pub(super) fn visit(&mut self, map: &Map, p: Pos) {
        if self.memory.visit(p) {
            self.grid[padded_index(map, p)] = 1.0;
        }
    }

    /// Adds everything `other` holds.
    pub(super) fn absorb(&mut self, map: &Map, other: &Knowledge) {
        for (mine, theirs) in self.board.iter_mut().zip(&other.board) {
            *mine |= *theirs;
        }
        for (row, (&mine, &theirs)) in
            self.memory.visited_rows().to_vec().iter().zip(other.memory.visited_rows()).enumerate()
        {
            let mut new = theirs & !mine;
            while new != 0 {
                let col = new.trailing_zeros();
                self.visit(map, Pos::new(row, col as usize));
                new &= new - 1;
            }
        }
    }
}
