//! The `PolicyFile` handle: a trained policy as the page holds it, the manifest and the safetensors
//! bytes of a `pretrained/` folder or of a run trained on the page.
//!
//! It is only data until a `Sim` plays it (`Sim::use_policy`): the weights are checked against
//! that simulation's scenario there, so one file can drive any map with the agents it was made for.
//! A goal searcher's folder (`pretrained/goal`, whose manifest is a `GoalManifest`) is one too: it
//! plays the searchers of any team on any map and reads no observation.

use std::sync::Arc;

use adversar::Role;
use adversar::baseline::Policy;
use adversar::experiment::{Manifest, OwnedPlayer, TrainedPolicy, check_agents, fit_policy};
use adversar::goal::{GoalNet, GoalPolicy};
use adversar::train::{LearnedPolicy, PolicyManifest};
use wasm_bindgen::prelude::*;

use crate::dto::PolicyInfo;
use crate::error::{Failure, into_js_error, to_js};

/// A trained policy: the core's [`TrainedPolicy`], which the page shows by its name.
#[wasm_bindgen]
pub struct PolicyFile {
    trained: TrainedPolicy,
}

#[wasm_bindgen]
impl PolicyFile {
    /// Reads a manifest (`manifest.json` text) and its weights (`policy.safetensors` bytes), and
    /// checks at once that the weights hold every network the manifest describes, so a corrupt
    /// file is refused when it is loaded. Empty weights make a manifest-only file, for judging
    /// whether it fits a map (`fits`) before the weights are fetched; it cannot play.
    #[wasm_bindgen(constructor)]
    pub fn new(name: &str, manifest_json: &str, weights: Vec<u8>) -> Result<PolicyFile, JsValue> {
        Self::parse(name, manifest_json, weights).map_err(into_js_error)
    }

    /// What the page lists: name, case, training map, heads, the agents of each side.
    pub fn info(&self) -> Result<JsValue, JsValue> {
        match &self.trained.manifest {
            Manifest::Team(m) => to_js(&PolicyInfo::of(&self.trained.name, m)),
            Manifest::Goal(m, _) => to_js(&PolicyInfo::of_goal(&self.trained.name, m)),
        }
    }

    /// The manifest as pretty JSON, for downloading beside the weights.
    #[wasm_bindgen(js_name = manifestJson)]
    pub fn manifest_json(&self) -> String {
        // A manifest is plain data; serialising it cannot fail.
        match &self.trained.manifest {
            Manifest::Team(m) => serde_json::to_string_pretty(m).unwrap_or_default(),
            Manifest::Goal(m, _) => serde_json::to_string_pretty(m).unwrap_or_default(),
        }
    }

    /// The safetensors bytes (a copy, as a `Uint8Array`).
    pub fn weights(&self) -> Vec<u8> {
        self.trained.weights.clone()
    }

    /// The name the page shows.
    #[wasm_bindgen(getter)]
    pub fn name(&self) -> String {
        self.trained.name.clone()
    }

    /// Why this policy cannot play `side` (`"cooperative"` or `"adversary"`) on a map with these
    /// roles (with its own observation, which a `Sim` adopts), or an empty string when it can:
    /// the page disables what cannot play before anyone presses Play.
    pub fn fits(&self, side: &str, map_text: &str, roles: Vec<String>) -> String {
        match self.check(side, map_text, &roles) {
            Ok(()) => String::new(),
            Err(e) => e.message(),
        }
    }
}

impl PolicyFile {
    pub(crate) fn parse(name: &str, manifest_json: &str, weights: Vec<u8>) -> Result<Self, Failure> {
        Ok(Self { trained: TrainedPolicy::read(name, manifest_json, weights)? })
    }

    /// The head selector's probabilities of the cooperative team (its manifest's); none for a goal
    /// searcher.
    pub(crate) fn head_probs(&self) -> Vec<f64> {
        self.trained.team_manifest().map(|m| m.head_probs.clone()).unwrap_or_default()
    }

    /// The observation the policy reads; none for a goal searcher, which reads the environment.
    pub(crate) fn observation(&self) -> Option<adversar::ObsMode> {
        self.trained.team_manifest().map(|m| m.observation)
    }

    pub(crate) fn from_parts(name: &str, manifest: PolicyManifest, weights: Vec<u8>) -> Self {
        Self { trained: TrainedPolicy::team(name, manifest, weights) }
    }

    fn check(&self, side: &str, map_text: &str, roles: &[String]) -> Result<(), Failure> {
        let role = crate::dto::role_from_name(side)
            .ok_or_else(|| Failure::Input(format!("side: {side:?} is neither \"cooperative\" nor \"adversary\"")))?;
        self.fit(&crate::scene::page_scenario(map_text, roles)?, role).map(drop)
    }

    /// `role`'s team of this file, ready to play `scenario` (fitted to it by
    /// `experiment::fit_policy`), and the name of the head it plays.
    pub(crate) fn player(
        &self,
        role: Role,
        scenario: &adversar::Scenario,
    ) -> Result<(Box<dyn Policy>, String), Failure> {
        let name = &self.trained.name;
        let Some(manifest) = self.trained.team_manifest() else {
            let policy = GoalPolicy::new(self.goal_net(role)?, false).named(name);
            return Ok((Box::new(policy), "goal".into()));
        };
        check_agents(manifest, name, role, scenario)?;
        let policy = LearnedPolicy::load(manifest, &self.trained.weights, role, scenario, name)?;
        let head = match role {
            Role::Cooperative if manifest.shared.is_some() => "shared",
            Role::Cooperative => manifest.heads.get(policy.head()).map_or("?", |k| k.name()),
            Role::Adversary => "adversary",
        };
        Ok((Box::new(policy), head.to_owned()))
    }

    /// A goal searcher's networks, for the searchers: refused for the adversaries, and before its
    /// weights are given.
    fn goal_net(&self, role: Role) -> Result<Arc<GoalNet>, Failure> {
        if role == Role::Adversary {
            return Err(Failure::Input(format!(
                "policy `{}` is a goal searcher: it plays the searchers, not the adversaries",
                self.trained.name
            )));
        }
        self.trained
            .goal_net()
            .cloned()
            .ok_or_else(|| Failure::Input(format!("policy `{}`: its weights are not loaded", self.trained.name)))
    }

    /// `scenario` with the observation and actions this file was trained with, checked for `role`
    /// (a goal searcher plays any team of searchers as drawn).
    pub(crate) fn fit(&self, scenario: &adversar::Scenario, role: Role) -> Result<adversar::Scenario, Failure> {
        match self.trained.team_manifest() {
            Some(m) => Ok(fit_policy(scenario, m, &self.trained.name, role)?.scenario),
            None if role == Role::Cooperative => Ok(scenario.clone()),
            None => self.goal_net(role).map(|_| scenario.clone()),
        }
    }

    /// A copy of this file as an evaluation's side.
    pub(crate) fn to_player(&self) -> Result<OwnedPlayer, Failure> {
        if self.trained.team_manifest().is_none() {
            self.goal_net(Role::Cooperative)?;
        }
        Ok(OwnedPlayer::Trained(self.trained.clone()))
    }
}
