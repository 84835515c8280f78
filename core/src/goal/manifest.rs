//! What a goal policy's `manifest.json` holds beside its weights: the format, how it was trained,
//! and its validation.

use serde::{Deserialize, Serialize};

use super::candidates::READS;
use super::net::GoalNet;
use super::ppo::{GoalTrainer, PpoConfig};
use crate::train::Distribution;
use crate::{Error, Result};

/// `manifest.json`'s format of a goal policy.
pub const GOAL_FORMAT: &str = "adversar-goal-policy/1";

/// A goal policy's manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalManifest {
    /// Always [`GOAL_FORMAT`].
    pub format: String,
    /// The learner that trained it: `ppo`.
    pub learner: String,
    /// The version of adversar that trained it.
    pub code_version: String,
    /// Features per candidate the actor reads.
    pub features: usize,
    /// Master seed.
    pub seed: u64,
    /// Environment steps trained when these weights were taken.
    pub steps: u64,
    /// PPO's settings.
    pub ppo: PpoConfig,
    /// The distribution it trained over.
    pub distribution: Distribution,
    /// Its mean flow time on the validation set when taken, if it was validated.
    #[serde(default)]
    pub validation: Option<f64>,
}

impl GoalManifest {
    /// The manifest of `trainer`'s networks as they are now, with their validation if measured.
    pub fn of(trainer: &GoalTrainer, code_version: &str, validation: Option<f64>) -> Self {
        Self {
            format: GOAL_FORMAT.to_owned(),
            learner: "ppo".to_owned(),
            code_version: code_version.to_owned(),
            features: trainer.net().inputs(),
            seed: trainer.seed(),
            steps: trainer.global_step(),
            ppo: trainer.config().clone(),
            distribution: trainer.distribution().clone(),
            validation,
        }
    }

    /// Refuses a manifest this version cannot play, saying why.
    pub fn check(&self) -> Result<()> {
        if self.format != GOAL_FORMAT {
            return Err(Error::Weights(format!(
                "manifest format `{}` is not a goal policy's (`{GOAL_FORMAT}`)",
                self.format
            )));
        }
        if !READS.contains(&self.features) {
            return Err(Error::Weights(format!(
                "the goal policy reads {} features per candidate, this version computes {READS:?}",
                self.features
            )));
        }
        Ok(())
    }
}

/// Whether `manifest_json` is a goal policy's manifest (its `format` is [`GOAL_FORMAT`]), so a
/// front end that reads any policy folder knows which loader to call.
pub fn is_goal_manifest(manifest_json: &str) -> bool {
    serde_json::from_str::<serde_json::Value>(manifest_json)
        .is_ok_and(|v| v.get("format").and_then(|f| f.as_str()) == Some(GOAL_FORMAT))
}

/// A goal policy from its `manifest.json` text and its `policy.safetensors` bytes, every problem
/// refused with the field or tensor it is in.
pub fn read(manifest_json: &str, weights: &[u8]) -> Result<(GoalManifest, GoalNet)> {
    let manifest: GoalManifest = serde_json::from_str(manifest_json)
        .map_err(|e| Error::Weights(format!("manifest.json: line {}, column {}: {e}", e.line(), e.column())))?;
    manifest.check()?;
    let net = GoalNet::from_bytes(weights)?;
    if net.inputs() != manifest.features {
        return Err(Error::Weights(format!(
            "manifest field `features` is {}, the weights read {}",
            manifest.features,
            net.inputs()
        )));
    }
    Ok((manifest, net))
}
