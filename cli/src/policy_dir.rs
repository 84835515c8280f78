//! Trained policy folders (`manifest.json` + `policy.safetensors`) as evaluation policies, with
//! errors that name the folder and what does not fit.

use std::path::Path;

use adversar::experiment::OwnedPlayer;
use adversar::train::{LearnedPolicy, PolicyManifest};
use adversar::{Role, Scenario};
use anyhow::{Context, Result};

/// True when `spec` names a folder with a `manifest.json`.
pub fn is_policy_dir(spec: &str) -> bool {
    Path::new(spec).join("manifest.json").is_file()
}

/// Reads a policy folder's manifest.
pub fn manifest(dir: &Path) -> Result<PolicyManifest> {
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a policy manifest", path.display()))
}

/// Reads a policy folder's manifest and weights.
pub fn read(spec: &str) -> Result<(PolicyManifest, Vec<u8>)> {
    let dir = Path::new(spec);
    let manifest = manifest(dir)?;
    let weights_path = dir.join("policy.safetensors");
    let weights = std::fs::read(&weights_path).with_context(|| format!("cannot read {}", weights_path.display()))?;
    Ok((manifest, weights))
}

/// Reads a policy folder as an evaluation's side, named by `spec`.
pub fn read_player(spec: &str) -> Result<OwnedPlayer> {
    let dir = Path::new(spec);
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let weights_path = dir.join("policy.safetensors");
    let weights = std::fs::read(&weights_path).with_context(|| format!("cannot read {}", weights_path.display()))?;
    Ok(OwnedPlayer::from_files(spec, &text, weights)?)
}

/// Loads `role`'s team of the policy in folder `spec` for `scenario`.
pub fn load(spec: &str, scenario: &Scenario, role: Role) -> Result<LearnedPolicy> {
    let (manifest, weights) = read(spec)?;
    LearnedPolicy::load(&manifest, &weights, role, scenario, spec)
        .with_context(|| format!("loading {}/policy.safetensors", Path::new(spec).display()))
}
