//! Saving and restoring an environment's episode state, so interrupted training resumes exactly.

use serde::{Deserialize, Serialize};

use super::{Env, Info};
use crate::map::Pos;
use crate::rng::Rng;
use crate::{Error, Result};

/// A generator's exact position in its stream.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    seed: [u8; 32],
    stream: u64,
    word_pos: u128,
}

impl RngState {
    /// Captures `rng`.
    pub fn of(rng: &Rng) -> Self {
        Self { seed: rng.get_seed(), stream: rng.get_stream(), word_pos: rng.get_word_pos() }
    }

    /// A generator at the captured position.
    pub fn restore(&self) -> Rng {
        use rand::SeedableRng;
        let mut rng = Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(self.word_pos);
        rng
    }
}

/// Everything that changes during an episode (the map and settings come from the scenario).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvSnapshot {
    rng: RngState,
    positions: Vec<(u16, u16)>,
    targets: Vec<(u16, u16)>,
    found_at: Vec<Option<u32>>,
    board: Vec<bool>,
    team_visits: Vec<u32>,
    memory: Vec<bool>,
    over: bool,
    t: u32,
    coop_reward: f32,
    adv_reward: f32,
    newly_found: u32,
    newly_spoofed: u32,
    all_found_at: Option<u32>,
    /// Every agent's copy of the team's knowledge, when the scenario keeps copies.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    copies: Option<Vec<super::comms::CopyParts>>,
}

fn pairs(ps: &[Pos]) -> Vec<(u16, u16)> {
    ps.iter().map(|p| (p.row, p.col)).collect()
}

impl Env {
    /// The episode state.
    pub fn snapshot(&self) -> EnvSnapshot {
        EnvSnapshot {
            rng: RngState::of(&self.rng),
            positions: pairs(&self.positions),
            targets: pairs(&self.targets),
            found_at: self.found_at.clone(),
            board: self.board.clone(),
            team_visits: self.team_visits.clone(),
            memory: self.memory.iter().map(|&m| m > 0.0).collect(),
            over: self.over,
            t: self.info.t,
            coop_reward: self.info.coop_reward,
            adv_reward: self.info.adv_reward,
            newly_found: self.info.newly_found,
            newly_spoofed: self.info.newly_spoofed,
            all_found_at: self.info.all_found_at,
            copies: self.copies.as_ref().map(super::Copies::parts),
        }
    }

    /// Restores a snapshot taken from an environment of the same scenario.
    pub fn restore(&mut self, s: &EnvSnapshot) -> Result<()> {
        let fits = s.positions.len() == self.positions.len()
            && s.targets.len() == self.targets.len()
            && s.team_visits.len() == self.team_visits.len()
            && s.memory.len() == self.memory.len()
            && s.copies.is_some() == self.copies.is_some();
        if !fits {
            return Err(Error::Config { field: "snapshot", reason: "taken from another scenario".into() });
        }
        let to_pos = |v: &[(u16, u16)]| v.iter().map(|&(r, c)| Pos::new(r.into(), c.into())).collect::<Vec<_>>();
        self.rng = s.rng.restore();
        self.positions = to_pos(&s.positions);
        self.targets = to_pos(&s.targets);
        self.found_at.clone_from(&s.found_at);
        self.board.clone_from(&s.board);
        self.team_visits.clone_from(&s.team_visits);
        // The team memory is what the team counts say: rebuilt, not stored twice.
        self.team.clear();
        self.team_grid.fill(0.0);
        for idx in 0..self.team_visits.len() {
            if self.team_visits[idx] > 0 {
                let p = self.map.pos(idx);
                self.team.visit(p);
                self.team_grid[super::observe::padded_index(&self.map, p)] = 1.0;
            }
        }
        self.memory = s.memory.iter().map(|&m| if m { 1.0 } else { 0.0 }).collect();
        self.over = s.over;
        self.info = Info {
            t: s.t,
            coop_reward: s.coop_reward,
            adv_reward: s.adv_reward,
            newly_found: s.newly_found,
            newly_spoofed: s.newly_spoofed,
            all_found_at: s.all_found_at,
        };
        self.rewards = self.positions.iter().map(|_| 0.0).collect();
        if let (Some(copies), Some(parts)) = (&mut self.copies, &s.copies)
            && !copies.restore(&self.map, parts)
        {
            return Err(Error::Config {
                field: "snapshot",
                reason: "its knowledge copies are from another scenario".into(),
            });
        }
        // Recomputes who hears whom; the copies already hold this step's messages.
        self.exchange();
        self.observe_all();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::{Env, Map, RewardStructure, Scenario};

    #[test]
    fn restored_env_continues_identically() {
        let map = Map::parse("######\n#1  A#\n#    #\n#2  3#\n######\n").unwrap();
        let s = Scenario::paper("t", map, 1, RewardStructure::Coverage).unwrap();
        let mut a = Env::new(&s, 5);
        for _ in 0..7 {
            a.step(&[1, 3, 0]).unwrap();
        }
        let snap = a.snapshot();
        let mut b = Env::new(&s, 99);
        b.restore(&snap).unwrap();
        for _ in 0..20 {
            let ra = a.step(&[3, 0, 2]).unwrap().observations.to_vec();
            let rb = b.step(&[3, 0, 2]).unwrap().observations.to_vec();
            assert_eq!(ra, rb);
        }
        assert_eq!(a.snapshot(), b.snapshot());
    }
}
