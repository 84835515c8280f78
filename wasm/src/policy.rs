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
use adversar::experiment::{OwnedPlayer, check_agents, fit_policy};
use adversar::goal::{GoalManifest, GoalNet, GoalPolicy};
use adversar::train::{LearnedPolicy, POLICY_FORMAT, PolicyManifest};
use wasm_bindgen::prelude::*;

use crate::dto::PolicyInfo;
use crate::error::{Failure, into_js_error, to_js};

/// What a file holds.
enum Trained {
    /// A trained team (a case study, the map-general or the shared policy).
    Team(Box<PolicyManifest>),
    /// A goal searcher, with its networks once the weights are given.
    Goal(Box<GoalManifest>, Option<Arc<GoalNet>>),
}

/// A trained policy: its manifest and its weights, under a name the page shows.
#[wasm_bindgen]
pub struct PolicyFile {
    name: String,
    trained: Trained,
    weights: Vec<u8>,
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
        match &self.trained {
            Trained::Team(m) => to_js(&PolicyInfo::of(&self.name, m)),
            Trained::Goal(m, _) => to_js(&PolicyInfo::of_goal(&self.name, m)),
        }
    }

    /// The manifest as pretty JSON, for downloading beside the weights.
    #[wasm_bindgen(js_name = manifestJson)]
    pub fn manifest_json(&self) -> String {
        // A manifest is plain data; serialising it cannot fail.
        match &self.trained {
            Trained::Team(m) => serde_json::to_string_pretty(m).unwrap_or_default(),
            Trained::Goal(m, _) => serde_json::to_string_pretty(m).unwrap_or_default(),
        }
    }

    /// The safetensors bytes (a copy, as a `Uint8Array`).
    pub fn weights(&self) -> Vec<u8> {
        self.weights.clone()
    }

    /// The name the page shows.
    #[wasm_bindgen(getter)]
    pub fn name(&self) -> String {
        self.name.clone()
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
        let at = |e: serde_json::Error| {
            Failure::Input(format!("{name}/manifest.json: line {}, column {}: {e}", e.line(), e.column()))
        };
        if adversar::goal::is_goal_manifest(manifest_json) {
            let manifest: GoalManifest = serde_json::from_str(manifest_json).map_err(at)?;
            manifest.check().map_err(|e| Failure::Input(format!("{name}/manifest.json: {e}")))?;
            let net = if weights.is_empty() {
                None
            } else {
                let (_, net) = adversar::goal::read(manifest_json, &weights)
                    .map_err(|e| Failure::Input(format!("{name}/policy.safetensors: {e}")))?;
                Some(Arc::new(net))
            };
            return Ok(Self { name: name.to_owned(), trained: Trained::Goal(Box::new(manifest), net), weights });
        }
        let manifest: PolicyManifest = serde_json::from_str(manifest_json).map_err(at)?;
        if manifest.format != POLICY_FORMAT {
            return Err(Failure::Input(format!(
                "{name}/manifest.json: field `format` is `{}`, expected `{POLICY_FORMAT}`",
                manifest.format
            )));
        }
        if !weights.is_empty() {
            manifest.check_weights(&weights, name)?;
        }
        Ok(Self { name: name.to_owned(), trained: Trained::Team(Box::new(manifest)), weights })
    }

    /// The head selector's probabilities of the cooperative team (its manifest's); none for a goal
    /// searcher.
    pub(crate) fn head_probs(&self) -> Vec<f64> {
        match &self.trained {
            Trained::Team(m) => m.head_probs.clone(),
            Trained::Goal(..) => Vec::new(),
        }
    }

    /// The observation the policy reads; none for a goal searcher, which reads the environment.
    pub(crate) fn observation(&self) -> Option<adversar::ObsMode> {
        match &self.trained {
            Trained::Team(m) => Some(m.observation),
            Trained::Goal(..) => None,
        }
    }

    pub(crate) fn from_parts(name: &str, manifest: PolicyManifest, weights: Vec<u8>) -> Self {
        Self { name: name.to_owned(), trained: Trained::Team(Box::new(manifest)), weights }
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
        let manifest = match &self.trained {
            Trained::Team(m) => m,
            Trained::Goal(..) => {
                let policy = GoalPolicy::new(self.goal_net(role)?, false).named(&self.name);
                return Ok((Box::new(policy), "goal".into()));
            }
        };
        check_agents(manifest, &self.name, role, scenario)?;
        let policy = LearnedPolicy::load(manifest, &self.weights, role, scenario, &self.name)?;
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
                self.name
            )));
        }
        match &self.trained {
            Trained::Goal(_, Some(net)) => Ok(net.clone()),
            _ => Err(Failure::Input(format!("policy `{}`: its weights are not loaded", self.name))),
        }
    }

    /// `scenario` with the observation and actions this file was trained with, checked for `role`
    /// (a goal searcher plays any team of searchers as drawn).
    pub(crate) fn fit(&self, scenario: &adversar::Scenario, role: Role) -> Result<adversar::Scenario, Failure> {
        match &self.trained {
            Trained::Team(m) => Ok(fit_policy(scenario, m, &self.name, role)?.scenario),
            Trained::Goal(..) if role == Role::Cooperative => Ok(scenario.clone()),
            Trained::Goal(..) => self.goal_net(role).map(|_| scenario.clone()),
        }
    }

    /// A copy of this file as an evaluation's side.
    pub(crate) fn to_player(&self) -> Result<OwnedPlayer, Failure> {
        Ok(match &self.trained {
            Trained::Team(m) => {
                OwnedPlayer::Learned { name: self.name.clone(), manifest: m.clone(), weights: self.weights.clone() }
            }
            Trained::Goal(..) => OwnedPlayer::Goal { name: self.name.clone(), net: self.goal_net(Role::Cooperative)? },
        })
    }
}
