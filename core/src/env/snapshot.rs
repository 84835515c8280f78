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
        let ep = &self.ep;
        EnvSnapshot {
            rng: RngState::of(&ep.rng),
            positions: pairs(&ep.positions),
            targets: pairs(&ep.targets),
            found_at: ep.found_at.clone(),
            board: ep.beliefs.team().board.clone(),
            team_visits: ep.team_visits.clone(),
            memory: ep.memory.iter().map(|&m| m > 0.0).collect(),
            over: ep.over,
            t: ep.info.t,
            coop_reward: ep.info.coop_reward,
            adv_reward: ep.info.adv_reward,
            newly_found: ep.info.newly_found,
            newly_spoofed: ep.info.newly_spoofed,
            all_found_at: ep.info.all_found_at,
            copies: ep.beliefs.parts(),
        }
    }

    /// Restores a snapshot taken from an environment of the same scenario.
    pub fn restore(&mut self, s: &EnvSnapshot) -> Result<()> {
        let ep = &mut self.ep;
        let fits = s.positions.len() == ep.positions.len()
            && s.targets.len() == ep.targets.len()
            && s.board.len() == ep.targets.len()
            && s.team_visits.len() == ep.team_visits.len()
            && s.memory.len() == ep.memory.len()
            && s.copies.is_some() == ep.beliefs.keeps_copies();
        if !fits {
            return Err(Error::Config { field: "snapshot", reason: "taken from another scenario".into() });
        }
        let to_pos = |v: &[(u16, u16)]| v.iter().map(|&(r, c)| Pos::new(r.into(), c.into())).collect::<Vec<_>>();
        ep.rng = s.rng.restore();
        ep.positions = to_pos(&s.positions);
        ep.targets = to_pos(&s.targets);
        ep.found_at.clone_from(&s.found_at);
        ep.team_visits.clone_from(&s.team_visits);
        ep.memory = s.memory.iter().map(|&m| if m { 1.0 } else { 0.0 }).collect();
        ep.over = s.over;
        ep.info = Info {
            t: s.t,
            coop_reward: s.coop_reward,
            adv_reward: s.adv_reward,
            newly_found: s.newly_found,
            newly_spoofed: s.newly_spoofed,
            all_found_at: s.all_found_at,
        };
        self.out.rewards = ep.positions.iter().map(|_| 0.0).collect();
        if !ep.beliefs.restore(&self.setup.map, &s.board, &s.team_visits, s.copies.as_deref()) {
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
