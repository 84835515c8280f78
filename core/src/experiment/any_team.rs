//! Evaluation over teams: a map refitted to any team (its starts clustered at the map's first
//! start), the adversaries a searcher is judged against, and one cell of an evaluation grid, a
//! searcher and an opposition on one map and team, played on the same seeded instantiations
//! whoever searches, so the rows of a table compare side by side.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::adversary::Adversary;
use crate::baseline::{self, Policy};
use crate::env::CHANNELS_DIM;
use crate::eval::{EvalConfig, EvalReport, evaluate};
use crate::goal::{GoalNet, GoalPolicy};
use crate::map::{Map, Pos, bfs};
use crate::scenario::{EnvConfig, ObsMode, RewardStructure, Role, Scenario, TargetMode};
use crate::train::{LearnedPolicy, PolicyManifest};
use crate::{Error, Result};

/// The communication radius of the falsifying adversary in a grid cell.
pub const FALSIFY_RADIUS: u16 = 4;

/// The adversaries of the grid's cells that have adversaries, in table order: shadowing, the one
/// learned beside the shared searcher, and falsifying within [`FALSIFY_RADIUS`], roles unknown.
pub const GRID_ADVERSARIES: [Adversary; 3] = [Adversary::SHADOW, Adversary::Learned, Adversary::Falsifying];

/// The name the grid's tables give `adversary` (its falsifying one plays within [`FALSIFY_RADIUS`]).
pub fn in_tables(adversary: Adversary) -> &'static str {
    match adversary {
        Adversary::Falsifying => "falsifying r4",
        other => other.name(),
    }
}

/// Who searches in a grid cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Searcher {
    /// The shared searcher network.
    Learned,
    /// The goal searcher ([`crate::goal`]).
    Goal,
    /// A classical policy by [`baseline::by_name`] name.
    Classical(&'static str),
}

impl Searcher {
    /// The classical searchers a learned one is compared with.
    pub const CLASSICAL: [Searcher; 4] = [
        Searcher::Classical("nearest"),
        Searcher::Classical("nearest-trusting"),
        Searcher::Classical("frontier"),
        Searcher::Classical("lure"),
    ];

    /// Every searcher of the grid's tables, in column order: the learned one, then the planners.
    pub const IN_TABLES: [Searcher; 5] =
        [Searcher::Learned, Self::CLASSICAL[0], Self::CLASSICAL[1], Self::CLASSICAL[2], Self::CLASSICAL[3]];

    /// The name tables use.
    pub fn name(self) -> &'static str {
        match self {
            Searcher::Learned => "shared",
            Searcher::Goal => "goal",
            Searcher::Classical(name) => name,
        }
    }
}

/// `map` with its starts replaced by `agents` cells clustered at its first start: the free cells
/// nearest it by path length (ties by row, then column), never a target's cell.
pub fn refit(map: &Map, agents: usize) -> Result<Map> {
    let first = *map
        .starts()
        .first()
        .ok_or_else(|| Error::Config { field: "map", reason: "a map to refit needs a start digit".into() })?;
    let dist = bfs(map, [first]);
    let mut cells: Vec<Pos> =
        map.free_cells().filter(|p| dist.get(map, *p).is_some() && !map.targets().contains(p)).collect();
    cells.sort_by_key(|&p| (dist.get(map, p), p.row, p.col));
    if cells.len() < agents {
        return Err(Error::Config {
            field: "agents",
            reason: format!("{agents} agents do not fit the {} free cells around the first start", cells.len()),
        });
    }
    cells.truncate(agents);
    Map::new(map.rows(), map.cols(), map.cells().to_vec(), cells, map.targets().to_vec()).map_err(Error::Map)
}

/// The scenario of one grid cell: `map` refitted to `searchers` then `adversaries` (nearest the
/// first start first), the channels observation, targets drawn anew each instantiation, and the
/// opposition's communication settings.
pub fn scenario(
    name: &str,
    map: &Map,
    searchers: usize,
    adversaries: usize,
    opposition: Adversary,
) -> Result<Scenario> {
    if (adversaries == 0) != (opposition == Adversary::None) {
        return Err(Error::Config {
            field: "opposition",
            reason: format!("{adversaries} adversaries cannot play opposition `{}`", in_tables(opposition)),
        });
    }
    let map = refit(map, searchers + adversaries)?;
    let mut roles = vec![Role::Cooperative; searchers];
    roles.extend(std::iter::repeat_n(Role::Adversary, adversaries));
    let mut env = EnvConfig::paper(RewardStructure::Coverage);
    env.observation = ObsMode::Channels;
    env.targets = TargetMode::Random;
    if opposition.falsifies() {
        env.comm_radius = Some(FALSIFY_RADIUS);
        env.falsify = true;
        env.roles_known = false;
    }
    Scenario::new(name, map, roles, env, 0)
}

/// A shared policy's two networks, as a manifest and its safetensors bytes.
#[derive(Debug, Clone, Copy)]
pub struct SharedPolicy<'a> {
    /// The manifest (its `shared` is set).
    pub manifest: &'a PolicyManifest,
    /// The weights.
    pub weights: &'a [u8],
    /// Take each network's most probable action instead of sampling.
    pub greedy: bool,
}

impl SharedPolicy<'_> {
    fn load(&self, role: Role, scenario: &Scenario) -> Result<LearnedPolicy> {
        if self.manifest.shared.is_none() || self.manifest.obs_dim != CHANNELS_DIM {
            return Err(Error::Weights("not a shared policy (its manifest has no `shared` section)".into()));
        }
        Ok(LearnedPolicy::load(self.manifest, self.weights, role, scenario, "shared")?.greedy(self.greedy))
    }
}

/// One grid cell: `searcher` against `opposition` on `scenario` over `cfg`'s instantiations, with
/// `policy` for the learned searcher and the learned adversary. The instantiations depend on
/// `cfg.seed` alone, so every searcher meets the same targets.
pub fn play(
    scenario: &Scenario,
    searcher: Searcher,
    opposition: Adversary,
    policy: Option<SharedPolicy<'_>>,
    cfg: &EvalConfig,
) -> Result<EvalReport> {
    let need =
        || policy.ok_or_else(|| Error::Config { field: "policy", reason: "a learned player needs a policy".into() });
    // A learned player plays the scenario fitted to it (its territory or its pursuit as it learned
    // them); a manifest that is not a shared policy's is left for `load` to refuse.
    let mut fitted = scenario.clone();
    if let Some(p) = policy.filter(|p| p.manifest.shared.is_some()) {
        if matches!(searcher, Searcher::Learned) {
            fitted = super::fit_policy(&fitted, p.manifest, "shared", Role::Cooperative)?.scenario;
        }
        if opposition.is_learned() {
            fitted = super::fit_policy(&fitted, p.manifest, "shared", Role::Adversary)?.scenario;
        }
    }
    let scenario = &fitted;
    let mut coop: Box<dyn Policy> = match searcher {
        Searcher::Learned => Box::new(need()?.load(Role::Cooperative, scenario)?),
        Searcher::Goal => {
            return Err(Error::Config {
                field: "searcher",
                reason: "the goal searcher plays through `play_goal`".into(),
            });
        }
        Searcher::Classical(name) => classical(name)?,
    };
    let mut adversary = adversary(opposition, policy, scenario)?;
    evaluate(scenario, coop.as_mut(), adversary.as_mut(), cfg)
}

/// [`play`] with the goal searcher `net` searching (`greedy`: its most probable goal each time);
/// `policy` plays the learned adversary where `opposition` asks for it.
pub fn play_goal(
    scenario: &Scenario,
    net: &Arc<GoalNet>,
    greedy: bool,
    opposition: Adversary,
    policy: Option<SharedPolicy<'_>>,
    cfg: &EvalConfig,
) -> Result<EvalReport> {
    let mut fitted = scenario.clone();
    if let Some(p) = policy.filter(|p| p.manifest.shared.is_some() && opposition.is_learned()) {
        fitted = super::fit_policy(&fitted, p.manifest, "shared", Role::Adversary)?.scenario;
    }
    let mut coop = GoalPolicy::new(net.clone(), greedy);
    let mut adversary = adversary(opposition, policy, &fitted)?;
    evaluate(&fitted, &mut coop, adversary.as_mut(), cfg)
}

/// The adversaries' policy of `opposition`.
fn adversary(opposition: Adversary, policy: Option<SharedPolicy<'_>>, scenario: &Scenario) -> Result<Box<dyn Policy>> {
    Ok(match opposition.planner() {
        Some(name) => classical(name)?,
        None => {
            let p = policy
                .ok_or_else(|| Error::Config { field: "policy", reason: "a learned player needs a policy".into() })?;
            Box::new(p.load(Role::Adversary, scenario)?)
        }
    })
}

fn classical(name: &str) -> Result<Box<dyn Policy>> {
    baseline::by_name(name)
        .ok_or_else(|| Error::Config { field: "policy", reason: format!("no classical policy `{name}`") })
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROOM: &str = "########\n#1     #\n#  ##  #\n#  #A  #\n#      #\n########\n";

    #[test]
    fn a_refitted_map_keeps_walls_and_targets_and_clusters_the_starts() {
        let map = Map::parse(ROOM).unwrap();
        for agents in 1..=6 {
            let fitted = refit(&map, agents).unwrap();
            assert_eq!(fitted.cells(), map.cells());
            assert_eq!(fitted.targets(), map.targets());
            assert_eq!(fitted.starts().len(), agents);
            assert_eq!(fitted.starts()[0], map.starts()[0]);
        }
        assert_eq!(refit(&map, 3).unwrap().starts(), &[Pos::new(1, 1), Pos::new(1, 2), Pos::new(2, 1)]);
        assert!(refit(&map, 40).unwrap_err().to_string().contains("do not fit"));
    }

    #[test]
    fn every_searcher_meets_the_same_instantiations() {
        let map = Map::parse(ROOM).unwrap();
        let s = scenario("room", &map, 2, 1, Adversary::Falsifying).unwrap();
        assert_eq!((s.cooperative(), s.adversaries()), (vec![0, 1], vec![2]));
        assert!(s.env.falsify && !s.env.roles_known && s.env.comm_radius == Some(FALSIFY_RADIUS));
        let cfg = EvalConfig { envs: 4, cap: 500, seed: 3, record: None };
        let nearest = play(&s, Searcher::Classical("nearest"), Adversary::Falsifying, None, &cfg).unwrap();
        let frontier = play(&s, Searcher::Classical("frontier"), Adversary::Falsifying, None, &cfg).unwrap();
        assert_eq!(nearest.oracle, frontier.oracle, "the same targets for both");
        assert!(play(&s, Searcher::Learned, Adversary::Falsifying, None, &cfg).is_err(), "no policy given");
        assert!(scenario("room", &map, 2, 0, Adversary::SHADOW).is_err(), "an opposition without adversaries");
    }
}
