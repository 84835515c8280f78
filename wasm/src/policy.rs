//! The `PolicyFile` handle: a trained policy as the page holds it, the manifest and the safetensors
//! bytes of a `pretrained/` folder or of a run trained on the page.
//!
//! It is only data until a `Sim` plays it (`Sim::use_policy`): the weights are checked against
//! that simulation's scenario there, so one file can drive any map with the agents it was made for.

use adversar::Role;
use adversar::experiment::{OwnedPlayer, check_agents, fit_policy};
use adversar::train::{LearnedPolicy, POLICY_FORMAT, PolicyManifest};
use wasm_bindgen::prelude::*;

use crate::dto::PolicyInfo;
use crate::error::{Failure, into_js_error, to_js};

/// A trained policy: its manifest and its weights, under a name the page shows.
#[wasm_bindgen]
pub struct PolicyFile {
    name: String,
    manifest: PolicyManifest,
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
        to_js(&PolicyInfo::of(&self.name, &self.manifest))
    }

    /// The manifest as pretty JSON, for downloading beside the weights.
    #[wasm_bindgen(js_name = manifestJson)]
    pub fn manifest_json(&self) -> String {
        // A manifest is plain data; serialising it cannot fail.
        serde_json::to_string_pretty(&self.manifest).unwrap_or_default()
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
        let manifest: PolicyManifest = serde_json::from_str(manifest_json).map_err(|e| {
            Failure::Input(format!("{name}/manifest.json: line {}, column {}: {e}", e.line(), e.column()))
        })?;
        if manifest.format != POLICY_FORMAT {
            return Err(Failure::Input(format!(
                "{name}/manifest.json: field `format` is `{}`, expected `{POLICY_FORMAT}`",
                manifest.format
            )));
        }
        if !weights.is_empty() {
            manifest.check_weights(&weights, name)?;
        }
        Ok(Self { name: name.to_owned(), manifest, weights })
    }

    /// The head selector's probabilities of the cooperative team (its manifest's).
    pub(crate) fn head_probs(&self) -> Vec<f64> {
        self.manifest.head_probs.clone()
    }

    /// The observation the policy reads.
    pub(crate) fn observation(&self) -> adversar::ObsMode {
        self.manifest.observation
    }

    pub(crate) fn from_parts(name: &str, manifest: PolicyManifest, weights: Vec<u8>) -> Self {
        Self { name: name.to_owned(), manifest, weights }
    }

    fn check(&self, side: &str, map_text: &str, roles: &[String]) -> Result<(), Failure> {
        let role = crate::dto::role_from_name(side)
            .ok_or_else(|| Failure::Input(format!("side: {side:?} is neither \"cooperative\" nor \"adversary\"")))?;
        self.fit(&crate::scene::page_scenario(map_text, roles)?, role).map(drop)
    }

    /// `role`'s team of this file, ready to play `scenario` (fitted to it by
    /// `experiment::fit_policy`), and the name of the head it plays.
    pub(crate) fn player(&self, role: Role, scenario: &adversar::Scenario) -> Result<(LearnedPolicy, String), Failure> {
        check_agents(&self.manifest, &self.name, role, scenario)?;
        let policy = LearnedPolicy::load(&self.manifest, &self.weights, role, scenario, &self.name)?;
        let head = match role {
            Role::Cooperative if self.manifest.shared.is_some() => "shared",
            Role::Cooperative => self.manifest.heads.get(policy.head()).map_or("?", |k| k.name()),
            Role::Adversary => "adversary",
        };
        Ok((policy, head.to_owned()))
    }

    /// `scenario` with the observation and actions this file was trained with, checked for `role`.
    pub(crate) fn fit(&self, scenario: &adversar::Scenario, role: Role) -> Result<adversar::Scenario, Failure> {
        Ok(fit_policy(scenario, &self.manifest, &self.name, role)?.scenario)
    }

    /// A copy of this file as an evaluation's side.
    pub(crate) fn to_player(&self) -> OwnedPlayer {
        OwnedPlayer::Learned {
            name: self.name.clone(),
            manifest: Box::new(self.manifest.clone()),
            weights: self.weights.clone(),
        }
    }
}
