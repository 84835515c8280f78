//! Communication within a radius (SPEC 1.10, made to act): who hears whom, and each agent's copy
//! of the team's knowledge (the board of found targets and the visit memory), exchanged every step.
//!
//! Range rule: `b` is in `a`'s range when it lies in `a`'s rectangle: at most `radius` rows and
//! columns away, the rectangle stopping before the first line, going out from `a`, that is wall
//! from end to end (a row across the columns within `radius` of `a`, or a column across the rows
//! within `radius`, clipped to the grid). Near walls the rule is not symmetric, so two agents
//! exchange messages only when each is in the other's range. No radius means everyone hears
//! everyone, walls or not: the paper's one shared knowledge.
//!
//! Each step every cooperative agent adds what it saw itself (its cell, the targets it found) to
//! its copy; every adversary linked to it adds its claims (the targets it spoofed, and when it
//! falsifies, the cells it stood on); then cooperative agents linked directly or through a chain
//! of cooperative teammates pool their copies. Adversaries relay nothing. Beside what it was told,
//! each cooperative agent keeps what it trusts: with roles known, its own and its teammates'
//! reports; with roles unknown it cannot tell a teammate's message from an adversary's, so only
//! its own experience.

use super::knowledge::Knowledge;
use super::memory::TeamMemory;
use crate::map::{Map, Pos};
use crate::scenario::Role;

/// Whether `b` lies in `a`'s rectangle of `radius` (see the module's range rule).
pub fn in_range(map: &Map, a: Pos, b: Pos, radius: u16) -> bool {
    let r = i32::from(radius);
    let (ar, ac) = (i32::from(a.row), i32::from(a.col));
    let (dr, dc) = (i32::from(b.row) - ar, i32::from(b.col) - ac);
    if dr.abs() > r || dc.abs() > r {
        return false;
    }
    let (rows, cols) = (map.rows() as i32, map.cols() as i32);
    let free = |row: i32, col: i32| map.is_free(Pos::new(row as usize, col as usize));
    let row_is_wall = |row: i32| ((ac - r).max(0)..=(ac + r).min(cols - 1)).all(|c| !free(row, c));
    let col_is_wall = |col: i32| ((ar - r).max(0)..=(ar + r).min(rows - 1)).all(|rr| !free(rr, col));
    // Every line strictly between `a` and `b`'s line, and `b`'s own, must be open.
    let open = |d: i32, line: &dyn Fn(i32) -> bool| (1..=d.abs()).all(|k| !line(k * d.signum()));
    open(dr, &|k| row_is_wall(ar + k)) && open(dc, &|k| col_is_wall(ac + k))
}

/// Whether `a` and `b` hear each other: each is in the other's range, or there is no radius.
pub fn linked(map: &Map, a: Pos, b: Pos, radius: Option<u16>) -> bool {
    radius.is_none_or(|r| in_range(map, a, b, r) && in_range(map, b, a, r))
}

/// One agent's copies as a snapshot stores them: boards, and visited cells as one word per row.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CopyParts {
    told_board: Vec<bool>,
    told_rows: Vec<u64>,
    trusted_board: Vec<bool>,
    trusted_rows: Vec<u64>,
}

/// Every agent's copy of the team's knowledge, and who heard whom at the last exchange.
#[derive(Debug, Clone)]
pub struct Copies {
    /// Per agent: what a cooperative agent was told, or what an adversary claims.
    told: Vec<Knowledge>,
    /// Per agent: what a cooperative agent trusts (unused for adversaries).
    trusted: Vec<Knowledge>,
    /// Pairs `(a, b)`, `a < b`, that heard each other at the last exchange.
    links: Vec<(usize, usize)>,
    /// Scratch: each agent's group at the last exchange (the lowest index in it).
    group: Vec<usize>,
}

impl Copies {
    /// Empty copies for `n_agents` agents, each with a memory like `memory` (empty).
    pub fn new(n_agents: usize, n_targets: usize, memory: &TeamMemory, padded_len: usize) -> Self {
        let one = Knowledge::new(n_targets, memory.clone(), padded_len);
        Self { told: vec![one.clone(); n_agents], trusted: vec![one; n_agents], links: Vec::new(), group: Vec::new() }
    }

    /// Forgets everything (a new episode).
    pub fn clear(&mut self) {
        self.told.iter_mut().chain(&mut self.trusted).for_each(Knowledge::clear);
        self.links.clear();
    }

    /// Every agent's copies, for a snapshot.
    pub fn parts(&self) -> Vec<CopyParts> {
        let rows = |k: &Knowledge| k.memory.visited_rows().to_vec();
        (self.told.iter().zip(&self.trusted))
            .map(|(told, trusted)| CopyParts {
                told_board: told.board.clone(),
                told_rows: rows(told),
                trusted_board: trusted.board.clone(),
                trusted_rows: rows(trusted),
            })
            .collect()
    }

    /// Restores [`Copies::parts`]; false when they do not fit these copies.
    pub fn restore(&mut self, map: &Map, parts: &[CopyParts]) -> bool {
        let fits = parts.len() == self.told.len()
            && parts.iter().all(|p| {
                p.told_board.len() == self.told[0].board.len()
                    && p.trusted_board.len() == p.told_board.len()
                    && p.told_rows.len() == map.rows()
                    && p.trusted_rows.len() == map.rows()
            });
        if !fits {
            return false;
        }
        self.clear();
        for (i, p) in parts.iter().enumerate() {
            for (k, board, rows) in [
                (&mut self.told[i], &p.told_board, &p.told_rows),
                (&mut self.trusted[i], &p.trusted_board, &p.trusted_rows),
            ] {
                k.board.clone_from(board);
                for (row, &bits) in rows.iter().enumerate() {
                    let mut left = bits;
                    while left != 0 {
                        k.visit(map, Pos::new(row, left.trailing_zeros() as usize));
                        left &= left - 1;
                    }
                }
            }
        }
        true
    }

    /// What agent `i` was told (cooperative) or claims (adversary).
    pub fn told(&self, i: usize) -> &Knowledge {
        &self.told[i]
    }

    /// What agent `i` trusts.
    pub fn trusted(&self, i: usize) -> &Knowledge {
        &self.trusted[i]
    }

    /// Mutable access to what agent `i` was told, for the observation's distance queries.
    pub fn told_mut(&mut self, i: usize) -> &mut Knowledge {
        &mut self.told[i]
    }

    /// Mutable access to what agent `i` trusts, for the observation's distance queries.
    pub fn trusted_mut(&mut self, i: usize) -> &mut Knowledge {
        &mut self.trusted[i]
    }

    /// The pairs that heard each other at the last exchange.
    pub fn links(&self) -> &[(usize, usize)] {
        &self.links
    }

    /// Agent `i` stood on `p`: a cooperative agent knows it; an adversary claims it when `falsify`.
    pub fn record_visit(&mut self, map: &Map, i: usize, role: Role, p: Pos, falsify: bool) {
        match role {
            Role::Cooperative => {
                self.told[i].visit(map, p);
                self.trusted[i].visit(map, p);
            }
            Role::Adversary if falsify => self.told[i].visit(map, p),
            Role::Adversary => {}
        }
    }

    /// Cooperative agent `i` found target `m`.
    pub fn record_find(&mut self, i: usize, m: usize) {
        self.told[i].board[m] = true;
        self.trusted[i].board[m] = true;
    }

    /// Adversary `i` claims target `m` found.
    pub fn record_spoof(&mut self, i: usize, m: usize) {
        self.told[i].board[m] = true;
    }

    /// One round of messages (see the module's rule): adversaries' claims to the cooperative
    /// agents they are linked with, then pooling within each group of linked cooperative agents.
    pub fn exchange(&mut self, map: &Map, positions: &[Pos], roles: &[Role], radius: Option<u16>, roles_known: bool) {
        let n = positions.len();
        self.links.clear();
        for a in 0..n {
            for b in a + 1..n {
                if linked(map, positions[a], positions[b], radius) {
                    self.links.push((a, b));
                }
            }
        }
        let coop = |i: usize| roles[i] == Role::Cooperative;
        for &(a, b) in &self.links {
            let (listener, sender) = match (coop(a), coop(b)) {
                (true, false) => (a, b),
                (false, true) => (b, a),
                _ => continue,
            };
            let claims = self.told[sender].clone();
            self.told[listener].absorb(map, &claims);
        }
        // Groups of cooperative agents linked directly or through teammates (union by lowest index).
        self.group = (0..n).collect();
        fn root(group: &mut [usize], mut i: usize) -> usize {
            while group[i] != i {
                group[i] = group[group[i]];
                i = group[i];
            }
            i
        }
        for &(a, b) in &self.links {
            if coop(a) && coop(b) {
                let (ra, rb) = (root(&mut self.group, a), root(&mut self.group, b));
                self.group[ra.max(rb)] = ra.min(rb);
            }
        }
        for i in 0..n {
            let r = root(&mut self.group, i);
            self.group[i] = r;
        }
        let pools: Vec<&mut Vec<Knowledge>> =
            if roles_known { vec![&mut self.told, &mut self.trusted] } else { vec![&mut self.told] };
        for copies in pools {
            pool(map, copies, &self.group, roles);
        }
    }
}

/// Makes every cooperative agent's copy the union of its group's (groups by lowest member).
fn pool(map: &Map, copies: &mut [Knowledge], group: &[usize], roles: &[Role]) {
    for i in 0..copies.len() {
        let g = group[i];
        if g != i && roles[i] == Role::Cooperative {
            let (head, rest) = copies.split_at_mut(i);
            head[g].absorb(map, &rest[0]);
        }
    }
    for i in 0..copies.len() {
        let g = group[i];
        if g != i && roles[i] == Role::Cooperative {
            let (head, rest) = copies.split_at_mut(i);
            rest[0].clone_from(&head[g]);
        }
    }
}
