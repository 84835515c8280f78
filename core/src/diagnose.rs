//! What held a team up in one episode, read off its steps: the longest stretch in which no searcher
//! reached a cell the team had not visited (oscillating in a visited pocket), and the longest in
//! which a searcher stood still beside an adversary (held at a dead end's mouth, or trapped in one).
//! Beside them, how much of what the adversaries chose the shadowing adversary would have chosen
//! too: what a learned adversary plays, in one number.

use serde::{Deserialize, Serialize};

use crate::baseline::{Policy, Shadow};
use crate::env::{Action, Env};
use crate::map::Pos;
use crate::rng::{self, Rng};

/// Steps without a new cell from which an episode counts as stalled in a visited pocket.
pub const STALL_STEPS: u32 = 200;
/// Consecutive steps a searcher stands still beside an adversary from which it counts as held.
pub const HELD_STEPS: u32 = 50;

/// One episode's longest hold-ups.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Diagnosis {
    /// The longest run of steps in which no searcher entered a cell the team had not visited.
    pub longest_stall: u32,
    /// The longest run of steps in which some searcher stayed where it was with an adversary on
    /// a neighbouring cell.
    pub longest_held: u32,
    /// Moves the adversaries chose (one per adversary per step).
    #[serde(default)]
    pub adversary_moves: u32,
    /// Of those, the moves the shadowing adversary would have chosen in the same place.
    #[serde(default)]
    pub shadow_moves: u32,
}

/// The failure mode a [`Diagnosis`] shows, if any.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureMode {
    /// A searcher stood still beside an adversary for [`HELD_STEPS`] steps or more.
    HeldByAdversary,
    /// Otherwise, the team reached no new cell for [`STALL_STEPS`] steps or more.
    StalledInPocket,
}

impl Diagnosis {
    /// The failure mode, the adversary's hold first (it also stalls the team).
    pub fn mode(&self) -> Option<FailureMode> {
        if self.longest_held >= HELD_STEPS {
            Some(FailureMode::HeldByAdversary)
        } else if self.longest_stall >= STALL_STEPS {
            Some(FailureMode::StalledInPocket)
        } else {
            None
        }
    }
}

/// Follows one episode: call [`Tracker::step`] after every environment step.
#[derive(Debug, Clone)]
pub struct Tracker {
    visited: Vec<bool>,
    coop: Vec<usize>,
    adversaries: Vec<usize>,
    stall: u32,
    held: u32,
    diagnosis: Diagnosis,
    /// Whether the adversaries are shadow itself, whose every move is then shadow's without
    /// asking it twice.
    shadowing: bool,
    /// Shadow's moves, and the stream of its rare random fallback (apart from every other stream,
    /// so following an episode changes nothing in it).
    shadow: Vec<Action>,
    shadow_rng: Rng,
}

impl Tracker {
    /// Starts at `env`'s reset: the searchers' start cells are visited. `shadowing`: the
    /// adversaries are played by shadow, so their moves count as shadow's without playing it again
    /// beside them (its random fallback, with no searcher reachable, draws from its own stream).
    pub fn new(env: &Env, coop: &[usize], adversaries: &[usize], shadowing: bool) -> Self {
        let map = env.map();
        let mut visited = vec![false; map.rows() * map.cols()];
        for &i in coop {
            visited[map.index(env.positions()[i])] = true;
        }
        Self {
            visited,
            coop: coop.to_vec(),
            adversaries: adversaries.to_vec(),
            stall: 0,
            held: 0,
            diagnosis: Diagnosis::default(),
            shadowing,
            shadow: vec![0; env.roles().len()],
            shadow_rng: rng::stream(0, 0),
        }
    }

    /// Reads the moves chosen for the coming step (`actions`, every agent's), before `env` takes
    /// it: which of the adversaries' are shadow's.
    pub fn moves(&mut self, env: &Env, actions: &[Action]) {
        let n = self.adversaries.len() as u32;
        self.diagnosis.adversary_moves += n;
        if self.shadowing {
            self.diagnosis.shadow_moves += n;
            return;
        }
        if n == 0 {
            return;
        }
        Shadow.act(env, &self.adversaries, &mut self.shadow_rng, &mut self.shadow);
        for &i in &self.adversaries {
            self.diagnosis.shadow_moves += u32::from(actions[i] == self.shadow[i]);
        }
    }

    /// Reads one step: `before` are the positions the step started from, `env` is after it.
    pub fn step(&mut self, before: &[Pos], env: &Env) {
        let map = env.map();
        let after = env.positions();
        let mut new_cell = false;
        for &i in &self.coop {
            let k = map.index(after[i]);
            new_cell |= !self.visited[k];
            self.visited[k] = true;
        }
        self.stall = if new_cell { 0 } else { self.stall + 1 };
        let held = self
            .coop
            .iter()
            .any(|&i| after[i] == before[i] && self.adversaries.iter().any(|&j| neighbours(after[i], after[j])));
        self.held = if held { self.held + 1 } else { 0 };
        self.diagnosis.longest_stall = self.diagnosis.longest_stall.max(self.stall);
        self.diagnosis.longest_held = self.diagnosis.longest_held.max(self.held);
    }

    /// The episode's diagnosis.
    pub fn finish(&self) -> Diagnosis {
        self.diagnosis
    }
}

fn neighbours(a: Pos, b: Pos) -> bool {
    a.row.abs_diff(b.row) + a.col.abs_diff(b.col) == 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hold_comes_before_the_stall_and_short_ones_are_no_failure() {
        let d = |longest_stall, longest_held| Diagnosis { longest_stall, longest_held, ..Diagnosis::default() };
        assert_eq!(d(10, 3).mode(), None);
        assert_eq!(d(STALL_STEPS, 3).mode(), Some(FailureMode::StalledInPocket));
        assert_eq!(d(STALL_STEPS, HELD_STEPS).mode(), Some(FailureMode::HeldByAdversary));
        assert_eq!(d(0, HELD_STEPS - 1).mode(), None);
        assert!(neighbours(Pos { row: 2, col: 18 }, Pos { row: 3, col: 18 }));
        assert!(!neighbours(Pos { row: 2, col: 17 }, Pos { row: 3, col: 18 }));
    }
}
