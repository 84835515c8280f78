//! Comparing team policies on one scenario: `adversar eval`, the page's Evaluate and Python's
//! `evaluate` all call [`compare`], so for the same scenario, policies, seed and cap they give the
//! same numbers. Each team plays the same seeded instantiations against the same adversary.

use std::sync::Arc;

use crate::baseline::{self, Policy};
use crate::eval::{EvalConfig, EvalReport, evaluate};
use crate::experiment::fit::{Fitted, TeamSource, fit_policy, fit_team};
use crate::experiment::trained::{Manifest, TrainedPolicy};
use crate::goal::{GoalNet, GoalPolicy};
use crate::scenario::{Role, Scenario};
use crate::train::{LearnedPolicy, PolicyManifest};
use crate::{Error, Result};

/// Who plays a side: a classical policy by name, or a trained one from its manifest and weights.
#[derive(Debug, Clone, Copy)]
pub enum Player<'a> {
    /// A classical policy by [`baseline::by_name`] name.
    Classical(&'a str),
    /// A trained policy: the name it is shown by (its folder), its manifest and its weights.
    Learned {
        /// The name reports and messages use.
        name: &'a str,
        /// Its manifest.
        manifest: &'a PolicyManifest,
        /// Its safetensors bytes.
        weights: &'a [u8],
    },
    /// A goal searcher ([`crate::goal`]): the name it is shown by and its networks. It plays the
    /// searchers of any team; it reads the environment, not the observation.
    Goal {
        /// The name reports and messages use.
        name: &'a str,
        /// Its networks.
        net: &'a Arc<GoalNet>,
    },
}

impl<'a> Player<'a> {
    /// The name reports and messages use.
    pub fn name(&self) -> &'a str {
        match *self {
            Player::Classical(name) | Player::Learned { name, .. } | Player::Goal { name, .. } => name,
        }
    }

    /// The policy that plays `role` on `scenario` (already fitted for a trained one).
    pub fn policy(&self, scenario: &Scenario, role: Role) -> Result<Box<dyn Policy>> {
        match *self {
            Player::Classical(name) => baseline::by_name(name).ok_or_else(|| Error::Config {
                field: "policy",
                reason: format!("`{name}` is not a classical policy (one of {})", baseline::NAMES.join(", ")),
            }),
            Player::Learned { name, manifest, weights } => {
                Ok(Box::new(LearnedPolicy::load(manifest, weights, role, scenario, name)?))
            }
            Player::Goal { name, net } => match role {
                Role::Cooperative => Ok(Box::new(GoalPolicy::new(net.clone(), false).named(name))),
                Role::Adversary => Err(Error::Config {
                    field: "policy",
                    reason: format!("`{name}` is a goal searcher: it plays the searchers, not the adversaries"),
                }),
            },
        }
    }
}

/// A side as a front end keeps it between calls (a parsed file, a handle): a classical policy's
/// name, or a trained policy; [`OwnedPlayer::player`] lends it to [`compare`].
#[derive(Debug, Clone)]
pub enum OwnedPlayer {
    /// A classical policy by [`baseline::by_name`] name.
    Classical(String),
    /// A trained policy.
    Trained(TrainedPolicy),
}

impl OwnedPlayer {
    /// A trained policy from its `manifest.json` text and its weights, named `name`: a goal
    /// searcher when the manifest is a goal policy's, else a trained team. Files that do not read
    /// are refused, naming `name`'s file and the place.
    pub fn from_files(name: &str, manifest_json: &str, weights: Vec<u8>) -> Result<Self> {
        if weights.is_empty() {
            return Err(Error::Policy(format!("{name}/policy.safetensors is empty")));
        }
        Ok(OwnedPlayer::Trained(TrainedPolicy::read(name, manifest_json, weights)?))
    }

    /// The name reports and messages use.
    pub fn name(&self) -> &str {
        match self {
            OwnedPlayer::Classical(name) => name,
            OwnedPlayer::Trained(t) => &t.name,
        }
    }

    /// This side as [`compare`] takes it; a trained policy whose weights are not loaded is refused.
    pub fn player(&self) -> Result<Player<'_>> {
        match self {
            OwnedPlayer::Classical(name) => Ok(Player::Classical(name)),
            OwnedPlayer::Trained(t) => t.player(),
        }
    }
}

impl TrainedPolicy {
    /// This policy as [`compare`] takes a side; refused while its weights are not loaded.
    pub fn player(&self) -> Result<Player<'_>> {
        if self.weights.is_empty() {
            return Err(Error::Policy(format!("policy `{}`: its weights are not loaded", self.name)));
        }
        Ok(match &self.manifest {
            Manifest::Team(m) => Player::Learned { name: &self.name, manifest: m, weights: &self.weights },
            Manifest::Goal(_, Some(net)) => Player::Goal { name: &self.name, net },
            Manifest::Goal(_, None) => {
                return Err(Error::Policy(format!("policy `{}`: its weights are not loaded", self.name)));
            }
        })
    }
}

/// What [`compare`] measured: one report per team, in the order given, and what was changed to
/// let them play.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The scenario every team started from, fitted to the team of the first trained one.
    pub scenario: Scenario,
    /// One report per team.
    pub reports: Vec<EvalReport>,
    /// Each change made to fit a policy, in words.
    pub notes: Vec<String>,
}

/// Plays every team of `teams` against `adversary` on `scenario` over `cfg`'s instantiations.
///
/// With [`TeamSource::FromManifest`] the scenario takes the team of the first trained policy among
/// `teams` first. A trained adversary reads its own observation, so every team plays with it (the
/// classical policies read the environment, not the observation); a trained team plays with its
/// own observation and actions. Each change is a note; what cannot play is refused, naming the
/// policy, before anything is played.
pub fn compare(
    scenario: &Scenario,
    team: TeamSource,
    teams: &[Player<'_>],
    adversary: &Player<'_>,
    cfg: &EvalConfig,
) -> Result<Comparison> {
    if teams.is_empty() {
        return Err(Error::Config { field: "policy", reason: "give at least one team policy".into() });
    }
    let mut notes = Vec::new();
    let mut base = scenario.clone();
    if let Some(Player::Learned { name, manifest, .. }) = teams.iter().find(|p| matches!(p, Player::Learned { .. })) {
        let Fitted { scenario, notes: changed } = fit_team(&base, manifest, name, team)?;
        base = scenario;
        notes.extend(changed);
    }
    if let Player::Learned { name, manifest, .. } = adversary
        && manifest.observation != base.env.observation
    {
        notes.push(format!("every row plays with the {:?} observation of {name}'s adversary", manifest.observation));
        base.env.observation = manifest.observation;
    }
    let mut played = Vec::with_capacity(teams.len());
    for player in teams {
        let mut scenario = match player {
            Player::Learned { name, manifest, .. } => {
                let Fitted { scenario, notes: changed } = fit_policy(&base, manifest, name, Role::Cooperative)?;
                notes.extend(changed);
                scenario
            }
            Player::Classical(_) | Player::Goal { .. } => base.clone(),
        };
        if let Player::Learned { name, manifest, .. } = adversary {
            // What the adversary's fit changes is its own (its pursuit); anything else it would
            // change is refused.
            scenario = fit_policy(&scenario, manifest, name, Role::Adversary)?.scenario;
        }
        let coop = player.policy(&scenario, Role::Cooperative)?;
        let adv = adversary.policy(&scenario, Role::Adversary)?;
        played.push((scenario, coop, adv));
    }
    let mut reports = Vec::with_capacity(played.len());
    for (scenario, mut coop, mut adv) in played {
        reports.push(evaluate(&scenario, coop.as_mut(), adv.as_mut(), cfg)?);
    }
    Ok(Comparison { scenario: base, reports, notes })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::Map;
    use crate::scenario::RewardStructure;
    use crate::train::{Case, TrainConfig, Trainer};

    const ROOM: &str = "#######\n#  A  #\n#     #\n#     #\n#1 2 3#\n#######\n";

    /// A freshly initialised case IV team (two searchers, start digit 3 the adversary), exported.
    fn untrained() -> (Vec<u8>, PolicyManifest) {
        let map = Map::parse(ROOM).unwrap();
        let base = Scenario::paper("room", map, 1, RewardStructure::Coverage).unwrap();
        let mut cfg = TrainConfig::quick();
        cfg.sac.buffer_size = 100;
        Trainer::new(cfg, Case::Iv.training(&base).unwrap(), 1).unwrap().export("test").unwrap()
    }

    fn cfg() -> EvalConfig {
        EvalConfig { envs: 3, cap: 300, seed: 5, record: None }
    }

    #[test]
    fn classical_teams_give_what_evaluate_gives() {
        let s = Scenario::paper("room", Map::parse(ROOM).unwrap(), 0, RewardStructure::Baseline).unwrap();
        let teams = [Player::Classical("nearest"), Player::Classical("frontier")];
        let c = compare(&s, TeamSource::AsDrawn, &teams, &Player::Classical("none"), &cfg()).unwrap();
        let direct =
            evaluate(&s, &mut crate::baseline::Frontier::default(), &mut crate::baseline::Still, &cfg()).unwrap();
        assert_eq!(c.reports[1].flow_times, direct.flow_times);
        assert_eq!(c.reports[0].oracle, c.reports[1].oracle, "every team meets the same instantiations");
        assert!(c.notes.is_empty());
        let err = compare(&s, TeamSource::AsDrawn, &[Player::Classical("walk")], &Player::Classical("none"), &cfg());
        assert!(err.unwrap_err().to_string().contains("`walk` is not a classical policy"));
    }

    #[test]
    fn a_trained_team_fits_a_plain_map_or_is_refused_as_drawn() {
        let (weights, manifest) = untrained();
        let team = Player::Learned { name: "iv", manifest: &manifest, weights: &weights };
        // Four start digits, none an adversary: from the manifest the first three play, digit 3
        // as the adversary; as drawn the team of four is refused before anything plays.
        let four = "########\n#  A   #\n#      #\n#1 2 34#\n########\n";
        let s = Scenario::paper("four", Map::parse(four).unwrap(), 0, RewardStructure::Baseline).unwrap();
        let c = compare(&s, TeamSource::FromManifest, &[team, Player::Classical("nearest")], &team, &cfg()).unwrap();
        assert_eq!(c.scenario.n_agents(), 3);
        assert_eq!(c.scenario.adversaries(), vec![2]);
        assert_eq!(c.scenario.env.observation, manifest.observation);
        assert!(c.notes.iter().any(|n| n.contains("first 3 start digits")), "{:?}", c.notes);
        assert!(c.notes.iter().any(|n| n.contains("start digit 3 is the adversary")), "{:?}", c.notes);
        assert_eq!(c.reports.len(), 2);
        let err = compare(&s, TeamSource::AsDrawn, &[team], &Player::Classical("shadow"), &cfg()).unwrap_err();
        assert!(err.to_string().contains("agent count 3, but scenario `four` has 4"), "{err}");
        // The right count with the adversary on another digit: the agents it drives differ.
        let mut swapped = c.scenario.clone();
        swapped.roles = vec![Role::Adversary, Role::Cooperative, Role::Cooperative];
        let err = compare(&swapped, TeamSource::AsDrawn, &[team], &Player::Classical("shadow"), &cfg()).unwrap_err();
        assert!(err.to_string().contains("trained for cooperative agents 1, 2, but agent 3 is cooperative"), "{err}");
    }
}
