//! The goal searcher as a [`Policy`]: each searcher picks a goal out of its candidates when it has
//! none, when it reaches its goal cell (or the team has seen it), when it is blocked, or after
//! [`GOAL_STEPS`] steps; the planner walks it there one step at a time. (Keeping to a whole
//! cluster until all of it is seen was tried and validated worse: see `results/goal`.)

use std::sync::Arc;

use rand::Rng as _;

use super::candidates::{Candidate, FEATURES, Kind, Situation, seen};
use super::net::GoalNet;
use crate::baseline::Frontier;
use crate::baseline::plan::{PathTree, random_action};
use crate::baseline::{GoalChoice, GoalOption, Policy, PolicyMemory};
use crate::env::{Action, Env};
use crate::map::Pos;
use crate::rng::Rng;
use crate::{Error, Result};

/// A searcher walking to a frontier goal chooses again after this many steps.
pub const GOAL_STEPS: u32 = 8;

/// One searcher's current goal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Plan {
    kind: Kind,
    /// Steps taken since it was chosen.
    since: u32,
    /// The searcher's cell when it last acted.
    last: Pos,
}

/// One choice, as training reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The agent that chose.
    pub agent: usize,
    /// Its candidates' features.
    pub features: Vec<[f32; FEATURES]>,
    /// The candidate chosen.
    pub choice: usize,
    /// Its log-probability when chosen.
    pub log_prob: f32,
}

/// What a searcher chose last and among what: for the page's inspector.
#[derive(Debug, Clone, PartialEq)]
pub struct Shown {
    /// The candidates, each with the probability it had.
    pub candidates: Vec<(Kind, f32)>,
    /// The one chosen.
    pub choice: usize,
}

/// The learned goal searcher.
#[derive(Debug, Clone)]
pub struct GoalPolicy {
    name: String,
    net: Arc<GoalNet>,
    greedy: bool,
    plans: Vec<Option<Plan>>,
    shown: Vec<Option<Shown>>,
    /// The lure that plays beside the searchers when the network reads every feature: its step for
    /// each searcher is offered as [`Kind::Planner`]. It plans every step, so its guard against
    /// standing still sees every cell, as the planner's own does.
    planner: Option<Frontier>,
    /// Choices made since [`GoalPolicy::take_decisions`] last emptied it, when recording.
    decisions: Option<Vec<Decision>>,
}

impl GoalPolicy {
    /// A searcher acting with `net`, drawing its goals (or, `greedy`, taking the most probable).
    pub fn new(net: Arc<GoalNet>, greedy: bool) -> Self {
        let planner = (net.inputs() == FEATURES).then(Frontier::luring);
        Self { name: "goal".to_owned(), net, greedy, plans: Vec::new(), shown: Vec::new(), planner, decisions: None }
    }

    /// The same searcher under the name reports use (its folder), instead of `goal`.
    pub fn named(mut self, name: &str) -> Self {
        name.clone_into(&mut self.name);
        self
    }

    /// The same searcher recording every choice, for training.
    pub fn recording(mut self) -> Self {
        self.decisions = Some(Vec::new());
        self
    }

    /// The choices made since the last call.
    pub fn take_decisions(&mut self) -> Vec<Decision> {
        self.decisions.as_mut().map(std::mem::take).unwrap_or_default()
    }

    /// Agent `i`'s last choice and its candidates.
    pub fn shown(&self, i: usize) -> Option<&Shown> {
        self.shown.get(i).and_then(Option::as_ref)
    }

    /// Whether agent `i` chooses again this step.
    fn must_choose(env: &Env, i: usize, plan: Option<&Plan>, p: Pos) -> bool {
        let Some(plan) = plan else { return true };
        match plan.kind {
            Kind::Frontier(goal) => {
                plan.since >= GOAL_STEPS || p == goal || seen(env, i, goal) || (plan.since > 0 && plan.last == p)
            }
            Kind::Press(_) | Kind::Wait(_) | Kind::Planner(_) => plan.since >= 1,
        }
    }

    fn choose(&mut self, i: usize, candidates: &[Candidate], rng: &mut Rng) -> Result<usize> {
        let features: Vec<[f32; FEATURES]> = candidates.iter().map(|c| c.features).collect();
        let probs = self.net.probs(&features)?;
        let choice = if self.greedy {
            probs.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map_or(0, |(k, _)| k)
        } else {
            let u: f32 = rng.random();
            let mut acc = 0.0;
            probs
                .iter()
                .position(|&p| {
                    acc += p;
                    u < acc
                })
                .unwrap_or(probs.len() - 1)
        };
        self.shown[i] =
            Some(Shown { candidates: candidates.iter().map(|c| c.kind).zip(probs.iter().copied()).collect(), choice });
        if let Some(d) = &mut self.decisions {
            d.push(Decision { agent: i, features, choice, log_prob: probs[choice].max(1e-30).ln() });
        }
        Ok(choice)
    }

    fn step(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) -> Result<()> {
        for plan in self.plans.iter_mut().flatten() {
            plan.since += 1;
        }
        let choosing: Vec<bool> =
            agents.iter().map(|&i| Self::must_choose(env, i, self.plans[i].as_ref(), env.positions()[i])).collect();
        let situation = Situation::new(env, choosing.contains(&true));
        let mut planned = vec![0; env.roles().len()];
        if let Some(lure) = &mut self.planner {
            lure.act(env, agents, rng, &mut planned);
        }
        for (&i, choose) in agents.iter().zip(choosing) {
            let p = env.positions()[i];
            if choose {
                let goals: Vec<Option<Pos>> = self
                    .plans
                    .iter()
                    .map(|plan| match plan.as_ref().map(|x| x.kind) {
                        Some(Kind::Frontier(g)) => Some(g),
                        _ => None,
                    })
                    .collect();
                let still = self.plans[i].as_ref().filter(|plan| plan.last == p).map_or(0, |plan| plan.since);
                let planned = self.planner.as_ref().map(|_| planned[i]);
                let candidates = situation.candidates(env, i, &goals, still, planned);
                self.plans[i] = if candidates.is_empty() {
                    None
                } else {
                    let k = self.choose(i, &candidates, rng)?;
                    Some(Plan { kind: candidates[k].kind, since: 0, last: p })
                };
            }
            out[i] = match self.plans[i].as_ref().map(|plan| plan.kind) {
                Some(Kind::Frontier(goal)) => walk(env, situation.tree(i), i, goal),
                Some(Kind::Press(a) | Kind::Wait(a) | Kind::Planner(a)) => Some(a),
                None => None,
            }
            .unwrap_or_else(|| random_action(env, rng));
            if let Some(plan) = &mut self.plans[i] {
                plan.last = p;
            }
        }
        Ok(())
    }
}

/// The planner's step for agent `i` towards `goal`: round the agents beside it, else straight on.
fn walk(env: &Env, tree: Option<&PathTree>, i: usize, goal: Pos) -> Option<Action> {
    let map = env.map();
    tree.and_then(|t| t.first_move(map, goal)).or_else(|| PathTree::new(map, env.positions()[i]).first_move(map, goal))
}

impl Policy for GoalPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self, env: &Env) {
        let n = env.roles().len();
        self.plans = vec![None; n];
        self.shown = vec![None; n];
        if let Some(lure) = &mut self.planner {
            lure.reset(env);
        }
    }

    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        if self.plans.len() != env.roles().len() {
            self.reset(env);
        }
        // A network that cannot run leaves the searchers walking at random rather than stopping the
        // episode: the same weights ran when they were loaded, so this does not happen in practice.
        if self.step(env, agents, rng, out).is_err() {
            for &i in agents {
                out[i] = random_action(env, rng);
            }
        }
    }

    fn goal_choice(&self, agent: usize) -> Option<GoalChoice> {
        let shown = self.shown(agent)?;
        let candidates = shown
            .candidates
            .iter()
            .map(|&(kind, prob)| {
                let (kind, cell) = match kind {
                    Kind::Frontier(p) => ("frontier", Some((p.row, p.col))),
                    Kind::Press(_) => ("press", None),
                    Kind::Wait(_) => ("wait", None),
                    Kind::Planner(_) => ("planner", None),
                };
                GoalOption { kind: kind.to_owned(), cell, prob }
            })
            .collect();
        Some(GoalChoice { candidates, chosen: shown.choice })
    }

    fn memory(&self) -> PolicyMemory {
        let goals = self
            .plans
            .iter()
            .map(|plan| match plan {
                Some(Plan { kind: Kind::Frontier(g), .. }) => Some((g.row, g.col)),
                _ => None,
            })
            .collect();
        let last = self.plans.iter().map(|plan| plan.as_ref().map(|x| (x.last.row, x.last.col))).collect();
        let still = self.plans.iter().map(|plan| plan.as_ref().map_or(u32::MAX, |x| x.since)).collect();
        PolicyMemory { goals, last, still }
    }

    fn restore_memory(&mut self, memory: &PolicyMemory) -> Result<()> {
        let n = memory.goals.len();
        if memory.last.len() != n || memory.still.len() != n {
            return Err(PolicyMemory::mismatch(self.name()));
        }
        let pos = |(r, c): (u16, u16)| Pos::new(r.into(), c.into());
        self.plans = (0..n)
            .map(|i| match (memory.goals[i], memory.last[i], memory.still[i]) {
                (Some(g), Some(l), since) if since != u32::MAX => {
                    Ok(Some(Plan { kind: Kind::Frontier(pos(g)), since, last: pos(l) }))
                }
                // A press, a wait or the planner's step lasts one step, so the next step chooses
                // again whatever it was. (The lure beside a network that reads every feature starts
                // its guard afresh: it has seen no cell yet.)
                (None, Some(l), since) if since != u32::MAX => {
                    Ok(Some(Plan { kind: Kind::Wait(0), since: since.max(1), last: pos(l) }))
                }
                (None, None, u32::MAX) => Ok(None),
                _ => Err(Error::Config {
                    field: "policy memory",
                    reason: format!("agent {i}'s goal is not one `goal` saves"),
                }),
            })
            .collect::<Result<_>>()?;
        self.shown = vec![None; n];
        Ok(())
    }
}
