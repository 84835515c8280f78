//! The `PolicyFile` handle: a trained policy as the page holds it, the manifest and the safetensors
//! bytes of a `pretrained/` folder or of a run trained on the page.
//!
//! It is only data until a `Sim` plays it (`Sim::use_policy`): the weights are checked against
//! that simulation's scenario there, so one file can drive any map with the agents it was made for.

use adversar::Role;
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
    /// Reads a manifest (`manifest.json` text) and its weights (`policy.safetensors` bytes).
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
        Ok(Self { name: name.to_owned(), manifest, weights })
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
        let mut scenario = crate::sim::page_scenario(map_text, roles)?;
        scenario.env.observation = self.manifest.observation;
        self.manifest.check_fits(&scenario, role, &self.name)?;
        self.check_agents(role, &scenario)
    }

    /// Every agent of `role` in the scenario must be one the file has a policy for (a shared
    /// policy has one network for all of them).
    fn check_agents(&self, role: Role, scenario: &adversar::Scenario) -> Result<(), Failure> {
        if self.manifest.shared.is_some() {
            return Ok(());
        }
        let trained = match role {
            Role::Cooperative => &self.manifest.coop_agents,
            Role::Adversary => &self.manifest.adversary_agents,
        };
        let side = crate::dto::role_name(role);
        let here: Vec<usize> = scenario.roles.iter().enumerate().filter(|(_, r)| **r == role).map(|(i, _)| i).collect();
        if let Some(&stray) = here.iter().find(|i| !trained.contains(i)) {
            return Err(Failure::Input(format!(
                "policy `{}` was trained for {side} agents {}, but agent {} is {side} here",
                self.name,
                digits(trained),
                stray + 1
            )));
        }
        Ok(())
    }

    /// `role`'s team of this file, ready to play `scenario`, and the name of the head it plays.
    ///
    /// Besides the core's checks (observation mode and size, agent count, actions, tensor shapes),
    /// every agent of that role in the scenario must be one the file has a policy for.
    pub(crate) fn player(&self, role: Role, scenario: &adversar::Scenario) -> Result<(LearnedPolicy, String), Failure> {
        let policy = LearnedPolicy::load(&self.manifest, &self.weights, role, scenario, &self.name)?;
        self.check_agents(role, scenario)?;
        let head = match role {
            Role::Cooperative if self.manifest.shared.is_some() => "shared",
            Role::Cooperative => self.manifest.heads.get(policy.head()).map_or("?", |k| k.name()),
            Role::Adversary => "adversary",
        };
        Ok((policy, head.to_owned()))
    }
}

/// Agent indices as the start digits a person sees (`1, 2`).
fn digits(agents: &[usize]) -> String {
    agents.iter().map(|i| (i + 1).to_string()).collect::<Vec<_>>().join(", ")
}
