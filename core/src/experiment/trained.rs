//! A trained policy as every front end holds it: its manifest (a team's or a goal searcher's) and
//! its weights, under the name reports use, read from the two files once and checked then, so a
//! corrupt file is refused when it is loaded. The CLI's policy folders, the page's policy files,
//! Python's sides and the held-out grid's shared policies are this one type.

use std::sync::Arc;

use crate::env::CHANNELS_DIM;
use crate::goal::{GoalManifest, GoalNet, is_goal_manifest};
use crate::train::{POLICY_FORMAT, PolicyManifest};
use crate::{Error, Result};

use super::any_team::SharedPolicy;

/// What a trained policy's manifest describes.
#[derive(Debug, Clone)]
pub enum Manifest {
    /// A trained team: a case study, the map-general or the shared policy.
    Team(Box<PolicyManifest>),
    /// A goal searcher, with its networks once its weights are given.
    Goal(Box<GoalManifest>, Option<Arc<GoalNet>>),
}

/// A trained policy: its manifest and its safetensors bytes, under the name reports use.
#[derive(Debug, Clone)]
pub struct TrainedPolicy {
    /// The name reports and messages use (its folder, or the file's name on the page).
    pub name: String,
    /// Its manifest.
    pub manifest: Manifest,
    /// Its safetensors bytes; empty for a manifest read alone, which can say whether it fits a
    /// scenario but cannot play.
    pub weights: Vec<u8>,
}

impl TrainedPolicy {
    /// Reads `manifest_json` (`manifest.json`'s text) and `weights` (`policy.safetensors`' bytes),
    /// checking that the weights hold every network the manifest describes; empty weights read
    /// the manifest alone. A file that does not read is refused, naming `name`'s file and the place.
    pub fn read(name: &str, manifest_json: &str, weights: Vec<u8>) -> Result<Self> {
        let at = |e: serde_json::Error| {
            Error::Policy(format!("{name}/manifest.json: line {}, column {}: {e}", e.line(), e.column()))
        };
        if is_goal_manifest(manifest_json) {
            let manifest: GoalManifest = serde_json::from_str(manifest_json).map_err(at)?;
            manifest.check().map_err(|e| Error::Policy(format!("{name}/manifest.json: {e}")))?;
            let net = if weights.is_empty() {
                None
            } else {
                let (_, net) = crate::goal::read(manifest_json, &weights)
                    .map_err(|e| Error::Policy(format!("{name}/policy.safetensors: {e}")))?;
                Some(Arc::new(net))
            };
            let manifest = Manifest::Goal(Box::new(manifest), net);
            return Ok(Self { name: name.to_owned(), manifest, weights });
        }
        let manifest: PolicyManifest = serde_json::from_str(manifest_json).map_err(at)?;
        if manifest.format != POLICY_FORMAT {
            return Err(Error::Policy(format!(
                "{name}/manifest.json: field `format` is `{}`, expected `{POLICY_FORMAT}`",
                manifest.format
            )));
        }
        if !weights.is_empty() {
            manifest.check_weights(&weights, name)?;
        }
        Ok(Self { name: name.to_owned(), manifest: Manifest::Team(Box::new(manifest)), weights })
    }

    /// A trained team from its manifest and weights as they are (a policy trained in this process).
    pub fn team(name: &str, manifest: PolicyManifest, weights: Vec<u8>) -> Self {
        Self { name: name.to_owned(), manifest: Manifest::Team(Box::new(manifest)), weights }
    }

    /// The team's manifest; `None` for a goal searcher.
    pub fn team_manifest(&self) -> Option<&PolicyManifest> {
        match &self.manifest {
            Manifest::Team(m) => Some(m),
            Manifest::Goal(..) => None,
        }
    }

    /// The goal searcher's networks; `None` for a team, or before its weights are given.
    pub fn goal_net(&self) -> Option<&Arc<GoalNet>> {
        match &self.manifest {
            Manifest::Goal(_, net) => net.as_ref(),
            Manifest::Team(_) => None,
        }
    }

    /// This policy as the held-out grid plays a shared policy (`greedy`: its most probable
    /// actions); refused, saying why, when it is not one.
    pub fn shared(&self, greedy: bool) -> Result<SharedPolicy<'_>> {
        match self.team_manifest() {
            Some(m) if m.shared.is_some() && m.obs_dim == CHANNELS_DIM => {
                Ok(SharedPolicy { manifest: m, weights: &self.weights, greedy })
            }
            _ => Err(Error::Policy(format!(
                "{}: not a shared policy (train one with `adversar shared train`)",
                self.name
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_manifest_that_does_not_read_is_refused_naming_its_file_and_place() {
        let err = TrainedPolicy::read("broken", "{\"format\": ", Vec::new()).unwrap_err().to_string();
        assert!(err.starts_with("broken/manifest.json: line 1, column"), "{err}");
        let other = r#"{"format": "adversar-policy/9"}"#;
        assert!(TrainedPolicy::read("old", other, Vec::new()).is_err());
    }
}
