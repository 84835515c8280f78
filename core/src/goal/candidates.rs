//! The goals a searcher chooses between, and what it sees of each: the team's frontier as it knows
//! it, cut into clusters a few cells across, pressing past the agent that blocks it, and waiting.
//!
//! Every feature is a share or a distance over the map's size, so one network reads maps of any
//! size; teammates enter only through minima and counts, so it reads teams of any size.

use crate::baseline::lure::lure_move;
use crate::baseline::plan::{PathTree, standing_action};
use crate::env::{Action, Env};
use crate::map::{Map, Pos};
use crate::scenario::Role;

/// Numbers per candidate.
pub const FEATURES: usize = 24;
/// The numbers a network without the planner's feature reads.
pub const BASE_FEATURES: usize = 22;
/// The numbers a network with the planner's feature reads: the base ones, then whether the
/// candidate's first step is the one lure would take now ([`LURE_STEP`]).
pub const LURE_FEATURES: usize = 23;
/// The slot that says whether a candidate's first step is lure's.
pub const LURE_STEP: usize = 22;
/// The slot that marks the candidate [`Kind::Planner`], offered to networks that read every
/// feature ([`FEATURES`]).
pub const PLANNER: usize = 23;
/// The feature counts a goal network may read.
pub const READS: [usize; 3] = [BASE_FEATURES, LURE_FEATURES, FEATURES];
/// Frontier clusters offered at most (the nearest to the deciding searcher).
pub const MAX_FRONTIER: usize = 12;
/// Candidates at most: the frontier clusters, pressing, waiting and the planner's step.
pub const MAX_CANDIDATES: usize = MAX_FRONTIER + 3;
/// A cluster holds the frontier cells within this Chebyshev distance of its first cell.
const CLUSTER_REACH: u32 = 2;
/// The unknown cells within this Chebyshev distance of a goal are its area.
const AREA_REACH: i32 = 3;

/// What a candidate asks of the planner.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Walk to this cell of a frontier cluster (the cluster's cell nearest the searcher).
    Frontier(Pos),
    /// Press into (or lure) the agent in the way: this action, from [`lure_move`].
    Press(Action),
    /// Stand still.
    Wait(Action),
    /// Take the step lure takes now, for one step: the teacher's move, which the searcher leaves
    /// where it has learned to do better.
    Planner(Action),
}

/// One candidate goal and its features.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// What the planner does for it.
    pub kind: Kind,
    /// Its features, [`FEATURES`] numbers.
    pub features: [f32; FEATURES],
}

/// What searcher `i` knows of the team's visits: what it trusts where the scenario keeps copies
/// (a falsifying adversary cannot hide ground from it), else the team's visits.
pub(crate) fn seen(env: &Env, i: usize, p: Pos) -> bool {
    if env.config().keeps_copies() {
        env.believes_visited(i, p, true)
    } else {
        env.team_visits()[env.map().index(p)] > 0
    }
}

/// Whether searcher `i` was told `p` is visited (by anyone it hears).
fn told(env: &Env, i: usize, p: Pos) -> bool {
    if env.config().keeps_copies() {
        env.believes_visited(i, p, false)
    } else {
        env.team_visits()[env.map().index(p)] > 0
    }
}

/// Searcher `i`'s frontier as it trusts it: unvisited free cells beside visited ones.
pub fn frontier(env: &Env, i: usize) -> Vec<Pos> {
    let map = env.map();
    map.free_cells().filter(|&p| !seen(env, i, p) && map.neighbours(p).any(|q| seen(env, i, q))).collect()
}

/// `cells` (row-major) grouped greedily: each cell joins the first cluster whose first cell is
/// within [`CLUSTER_REACH`], else starts one.
pub fn clusters(cells: &[Pos]) -> Vec<Vec<Pos>> {
    let mut out: Vec<Vec<Pos>> = Vec::new();
    for &c in cells {
        match out.iter_mut().find(|k| k[0].chebyshev(c) <= CLUSTER_REACH) {
            Some(k) => k.push(c),
            None => out.push(vec![c]),
        }
    }
    out
}

/// Everything a decision of one searcher reads, computed once per step for the whole team.
#[derive(Debug)]
pub struct Situation {
    /// Each agent's tree round the agents beside it (searchers only; `None` for adversaries).
    trees: Vec<Option<PathTree>>,
    /// Each agent's tree on the bare terrain (searchers only).
    plain: Vec<Option<PathTree>>,
}

impl Situation {
    /// The trees of every searcher of `env`; those on the bare terrain only when `choosing` (a
    /// searcher walking to its goal needs only its own tree round its neighbours).
    pub fn new(env: &Env, choosing: bool) -> Self {
        let coop = |i: usize| env.roles()[i] == Role::Cooperative;
        let n = env.roles().len();
        let trees = (0..n).map(|i| coop(i).then(|| PathTree::for_agent(env, i))).collect();
        let plain =
            (0..n).map(|i| (choosing && coop(i)).then(|| PathTree::new(env.map(), env.positions()[i]))).collect();
        Self { trees, plain }
    }

    /// Searcher `i`'s tree round the agents beside it.
    pub(crate) fn tree(&self, i: usize) -> Option<&PathTree> {
        self.trees[i].as_ref()
    }

    /// Searcher `i`'s candidates, given every searcher's current goal cell (`goals[j]`) and the
    /// steps it has stood still. `planned` is lure's step for it now, from the lure that plays beside
    /// the searcher throughout the episode: given, it is offered as [`Kind::Planner`]; else the
    /// [`LURE_STEP`] slot asks a fresh lure.
    pub fn candidates(
        &self,
        env: &Env,
        i: usize,
        goals: &[Option<Pos>],
        still: u32,
        planned: Option<Action>,
    ) -> Vec<Candidate> {
        let map = env.map();
        let scale = (map.rows() + map.cols()) as f32;
        let (Some(tree), Some(plain)) = (&self.trees[i], &self.plain[i]) else { return Vec::new() };
        let cells = frontier(env, i);
        let global = self.global(env, i, &cells, still);
        let mut frontier: Vec<(u32, bool, Vec<Pos>, Pos)> = clusters(&cells)
            .into_iter()
            .filter_map(|k| {
                // The cluster's nearest cell round the agents beside it, else on the bare terrain.
                let near = |t: &PathTree| k.iter().filter_map(|&c| t.dist(map, c).map(|d| (d, c))).min_by_key(|x| x.0);
                match near(tree) {
                    Some((d, c)) => Some((d, false, k, c)),
                    None => near(plain).map(|(d, c)| (d, true, k, c)),
                }
            })
            .collect();
        frontier.sort_by_key(|(d, blocked, _, c)| (*blocked, *d, c.row, c.col));
        frontier.truncate(MAX_FRONTIER);
        let nearest = frontier.iter().map(|f| f.0).min().unwrap_or(0);
        let adversaries: Vec<Pos> = if env.config().roles_known {
            env.roles().iter().zip(env.positions()).filter(|(r, _)| **r == Role::Adversary).map(|(_, &p)| p).collect()
        } else {
            Vec::new()
        };
        let mut out = Vec::with_capacity(frontier.len() + 3);
        for (d, blocked, cluster, cell) in &frontier {
            let mate = (0..env.roles().len())
                .filter(|&j| j != i)
                .filter_map(|j| self.plain[j].as_ref().and_then(|t| t.dist(map, *cell)))
                .min();
            let claimed = goals.iter().enumerate().any(|(j, g)| j != i && g.is_some_and(|g| cluster.contains(&g)));
            let told_share = cluster.iter().filter(|&&c| told(env, i, c)).count() as f32 / cluster.len() as f32;
            let adversary = adversaries.iter().map(|a| a.manhattan(*cell)).min();
            let mut f = global;
            f[0] = *d as f32 / scale;
            f[1] = d.saturating_sub(nearest) as f32 / scale;
            f[2] = mate.map_or(1.0, |m| m as f32 / scale);
            f[3] = mate.map_or(-1.0, |m| (*d as f32 - m as f32) / scale).clamp(-1.0, 1.0);
            f[4] = f32::from(u8::from(claimed));
            f[5] = cluster.len() as f32 / 25.0;
            f[6] = area(env, i, map, *cell);
            f[7] = told_share;
            f[8] = adversary.map_or(1.0, |a| a as f32 / scale);
            f[9] = f32::from(u8::from(*d == nearest));
            f[10] = 1.0;
            f[13] = f32::from(u8::from(*blocked));
            out.push(Candidate { kind: Kind::Frontier(*cell), features: f });
        }
        let p = env.positions()[i];
        let beside = env.positions().iter().any(|q| q.manhattan(p) == 1);
        if beside && let Some(action) = lure_move(env, i, &cells) {
            let mut f = global;
            f[11] = 1.0;
            out.push(Candidate { kind: Kind::Press(action), features: f });
        }
        if let Some(action) = standing_action(env, p) {
            let mut f = global;
            f[12] = 1.0;
            out.push(Candidate { kind: Kind::Wait(action), features: f });
        }
        if let Some(action) = planned {
            let mut f = global;
            f[PLANNER] = 1.0;
            out.push(Candidate { kind: Kind::Planner(action), features: f });
        }
        // Whether each candidate's first step is lure's: a network that reads it can follow the
        // planner and learn where to leave it.
        let planned = planned.or_else(|| lure_step(env, i));
        for c in &mut out {
            let first = match c.kind {
                Kind::Frontier(cell) => tree.first_move(map, cell).or_else(|| plain.first_move(map, cell)),
                Kind::Press(a) | Kind::Wait(a) | Kind::Planner(a) => Some(a),
            };
            c.features[LURE_STEP] = f32::from(u8::from(first.is_some() && first == planned));
        }
        out
    }

    /// The features every candidate of searcher `i` shares (slots 14 onwards).
    fn global(&self, env: &Env, i: usize, cells: &[Pos], still: u32) -> [f32; FEATURES] {
        let map = env.map();
        let free = map.free_cells().count().max(1) as f32;
        let covered = map.free_cells().filter(|&p| seen(env, i, p)).count() as f32 / free;
        let searchers = env.roles().iter().filter(|r| **r == Role::Cooperative).count();
        let board = env.trusted_board_of(i);
        let missing = board.iter().filter(|f| !**f).count() as f32 / board.len().max(1) as f32;
        let tree = self.trees[i].as_ref();
        let cut_off = tree.is_some_and(|t| cells.iter().all(|&c| t.dist(map, c).is_none()));
        let mut f = [0.0; FEATURES];
        f[14] = searchers as f32 / 4.0;
        f[15] = covered;
        f[16] = f32::from(u8::from(!env.config().roles_known));
        f[17] = f32::from(u8::from(env.config().keeps_copies()));
        f[18] = missing;
        f[19] = (still as f32 / 3.0).min(1.0);
        f[20] = f32::from(u8::from(cut_off));
        f[21] = cells.len() as f32 / free;
        f
    }
}

/// The move lure would make for searcher `i` now, planning with every searcher (its deadlock guard
/// fresh, its random moves from a fixed stream: the same state gives the same move).
fn lure_step(env: &Env, i: usize) -> Option<Action> {
    let mut lure = crate::baseline::Frontier::luring();
    crate::baseline::Policy::reset(&mut lure, env);
    let searchers: Vec<usize> = (0..env.roles().len()).filter(|&j| env.roles()[j] == Role::Cooperative).collect();
    let mut out = vec![0; env.roles().len()];
    crate::baseline::Policy::act(&mut lure, env, &searchers, &mut crate::rng::stream(0, 0), &mut out);
    Some(out[i])
}

/// The share of the cells within [`AREA_REACH`] of `cell` that are free and unknown to searcher `i`.
fn area(env: &Env, i: usize, map: &Map, cell: Pos) -> f32 {
    let mut unknown = 0;
    for dr in -AREA_REACH..=AREA_REACH {
        for dc in -AREA_REACH..=AREA_REACH {
            if let Some(q) = map.offset(cell, dr, dc)
                && map.is_free(q)
                && !seen(env, i, q)
            {
                unknown += 1;
            }
        }
    }
    unknown as f32 / ((2 * AREA_REACH + 1) * (2 * AREA_REACH + 1)) as f32
}
