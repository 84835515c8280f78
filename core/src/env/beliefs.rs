//! What the team knows and what each agent believes of it, behind one type ([`Beliefs`]): the team
//! board and the cooperative agents' visits (the paper's one shared knowledge) and, when the
//! scenario keeps them (a finite communication radius, or falsifying adversaries), every agent's
//! copies, exchanged within the radius (`comms`). The step records visits, finds and spoofs and
//! exchanges messages through it, and the observations read agent `i`'s view from it, with no
//! branch on which of the two it holds.

use super::comms::{Copies, CopyParts};
use super::knowledge::Knowledge;
use super::memory::TeamMemory;
use crate::map::{Map, Pos};
use crate::scenario::Role;

/// The team's knowledge and every agent's view of it.
#[derive(Debug, Clone)]
pub struct Beliefs {
    /// The team board (targets reported found, spoofed ones included) and the cooperative agents'
    /// true visits: everyone's view without copies, and an adversary's with them.
    team: Knowledge,
    /// Every agent's copies, when the scenario keeps them.
    copies: Option<Copies>,
}

impl Beliefs {
    /// Empty knowledge for `n_agents` agents and `n_targets` targets, each memory like `memory`,
    /// with per-agent copies when `keeps_copies`.
    pub(super) fn new(
        n_agents: usize,
        n_targets: usize,
        memory: TeamMemory,
        padded_len: usize,
        keeps_copies: bool,
    ) -> Self {
        let copies = keeps_copies.then(|| Copies::new(n_agents, n_targets, &memory, padded_len));
        Self { team: Knowledge::new(n_targets, memory, padded_len), copies }
    }

    /// Forgets everything (a new episode).
    pub(super) fn clear(&mut self) {
        self.team.clear();
        if let Some(copies) = &mut self.copies {
            copies.clear();
        }
    }

    /// Agent `i` of `role` stands on `p`: the team knows a cooperative agent's cell; with copies,
    /// the agent's own copy takes it (an adversary's claims it when `falsify`).
    pub(super) fn record_visit(&mut self, map: &Map, i: usize, role: Role, p: Pos, falsify: bool) {
        if let Some(copies) = &mut self.copies {
            copies.record_visit(map, i, role, p, falsify);
        }
        if role == Role::Cooperative {
            self.team.visit(map, p);
        }
    }

    /// Cooperative agent `i` found target `m`.
    pub(super) fn record_find(&mut self, i: usize, m: usize) {
        self.team.board[m] = true;
        if let Some(copies) = &mut self.copies {
            copies.record_find(i, m);
        }
    }

    /// Adversary `i` stands on missing target `m` and reports it found (DECISIONS "Spoofing"): the
    /// team board shows it; with copies, only the agents it is linked with hear the claim. True
    /// when the team board did not show it before.
    pub(super) fn record_spoof(&mut self, i: usize, m: usize) -> bool {
        let new = !self.team.board[m];
        self.team.board[m] = true;
        if let Some(copies) = &mut self.copies {
            copies.record_spoof(i, m);
        }
        new
    }

    /// The step's messages (`comms::Copies::exchange`); nothing to send without copies.
    pub(super) fn exchange(&mut self, map: &Map, positions: &[Pos], roles: &[Role], radius: Option<u16>, known: bool) {
        if let Some(copies) = &mut self.copies {
            copies.exchange(map, positions, roles, radius, known);
        }
    }

    /// What agent `i` of `role` was told: its copy when the scenario keeps copies and it is
    /// cooperative, else the team's knowledge.
    pub fn told(&self, i: usize, role: Role) -> &Knowledge {
        match &self.copies {
            Some(c) if role == Role::Cooperative => c.told(i),
            _ => &self.team,
        }
    }

    /// What agent `i` of `role` trusts: its trusted copy when the scenario keeps copies and it is
    /// cooperative, else the team's knowledge (without copies what is told is trusted).
    pub fn trusted(&self, i: usize, role: Role) -> &Knowledge {
        match &self.copies {
            Some(c) if role == Role::Cooperative => c.trusted(i),
            _ => &self.team,
        }
    }

    /// Whether agent `i` believes `p` visited: with copies, its trusted copy when `trusting`, else
    /// what it was told; without, the team's visits.
    pub fn believes_visited(&self, i: usize, p: Pos, trusting: bool) -> bool {
        let k = match &self.copies {
            Some(c) if trusting => c.trusted(i),
            Some(c) => c.told(i),
            None => &self.team,
        };
        k.memory.is_visited(p)
    }

    /// Each agent's summary of what it was told into `told` and, when `trusted` is given, of what
    /// it trusts into it (agent-major, `memory::SUMMARY_LEN` each).
    pub(super) fn summarize(
        &mut self,
        map: &Map,
        positions: &[Pos],
        roles: &[Role],
        told: &mut [f32],
        trusted: Option<&mut [f32]>,
    ) {
        let len = super::memory::SUMMARY_LEN;
        match &mut self.copies {
            None => {
                self.team.memory.summarize(map, positions, told);
                if let Some(trusted) = trusted {
                    trusted.copy_from_slice(told);
                }
            }
            Some(copies) => {
                let mut trusted = trusted;
                for (i, &p) in positions.iter().enumerate() {
                    let out = &mut told[i * len..(i + 1) * len];
                    match roles[i] {
                        Role::Cooperative => {
                            copies.told_mut(i).memory.summarize(map, &[p], out);
                            if let Some(t) = trusted.as_deref_mut() {
                                copies.trusted_mut(i).memory.summarize(map, &[p], &mut t[i * len..(i + 1) * len]);
                            }
                        }
                        Role::Adversary => {
                            self.team.memory.summarize(map, &[p], out);
                            if let Some(t) = trusted.as_deref_mut() {
                                t[i * len..(i + 1) * len].copy_from_slice(out);
                            }
                        }
                    }
                }
            }
        }
    }

    /// The team's knowledge: the team board and the cooperative agents' true visits.
    pub fn team(&self) -> &Knowledge {
        &self.team
    }

    /// Every agent's copies, when the scenario keeps them.
    pub fn copies(&self) -> Option<&Copies> {
        self.copies.as_ref()
    }

    /// The pairs `(a, b)`, `a < b`, of the `n` agents that hear each other this step (every pair
    /// without copies).
    pub fn links(&self, n: usize) -> Vec<(usize, usize)> {
        match &self.copies {
            Some(c) => c.links().to_vec(),
            None => (0..n).flat_map(|a| (a + 1..n).map(move |b| (a, b))).collect(),
        }
    }

    /// Every agent's copies as a snapshot stores them.
    pub(super) fn parts(&self) -> Option<Vec<CopyParts>> {
        self.copies.as_ref().map(Copies::parts)
    }

    /// Whether the scenario keeps copies.
    pub(super) fn keeps_copies(&self) -> bool {
        self.copies.is_some()
    }

    /// Restores a snapshot's knowledge: the team board, the team's visits (the cells `team_visits`
    /// counts: rebuilt, not stored twice) and the copies; false when the copies do not fit.
    pub(super) fn restore(
        &mut self,
        map: &Map,
        board: &[bool],
        team_visits: &[u32],
        copies: Option<&[CopyParts]>,
    ) -> bool {
        self.team.clear();
        self.team.board = board.to_vec();
        for (idx, &count) in team_visits.iter().enumerate() {
            if count > 0 {
                self.team.visit(map, map.pos(idx));
            }
        }
        match (&mut self.copies, copies) {
            (Some(mine), Some(parts)) => mine.restore(map, parts),
            (None, None) => true,
            _ => false,
        }
    }
}
