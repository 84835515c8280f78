//! Shipping trained policies: the first seed's run of every case (`case_i`, or `case_i_memory` for
//! the memory observation) and the map-general policy are copied into `pretrained/<name>/` with
//! their evaluation numbers in the manifest, plus a short
//! check on the policy's own map that `tests/tests/pretrained.rs` replays.

use std::path::Path;

use adversar::baseline::{self, Policy};
use adversar::eval::{EvalConfig, evaluate};
use adversar::summary::Spread;
use adversar::train::{Case, PolicyManifest};
use adversar::{Role, Scenario};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::plan::{Plan, RunId};
use super::results::Results;
use crate::policy_dir;

/// Instantiations of the short check.
pub const CHECK_ENVS: usize = 4;
/// Step cap of the short check.
pub const CHECK_CAP: u32 = 2000;
/// Evaluation seeds whose checks give the spread; the first is the recorded one.
pub const CHECK_SEEDS: [u64; 3] = [0, 1, 2];

/// The short evaluation a shipped policy's manifest records and its test replays.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Check {
    /// The case whose inference scenario is played on the policy's own training map.
    pub case: String,
    /// The adversary: `own` (the folder's), `case_iv` (the sibling folder's, for case II), `none`, `shadow`.
    pub adversary: String,
    /// Instantiations.
    pub envs: usize,
    /// Step cap.
    pub cap: u32,
    /// Evaluation seed.
    pub seed: u64,
    /// Mean flow time (unfinished as the cap) of this policy.
    pub mean_all: f64,
    /// The same check at evaluation seeds 0, 1 and 2: how much the number moves with the seed.
    pub spread: Spread,
}

/// Copies the first seed's policies into `dest` with an `evaluation` in each manifest.
pub fn export(plan: &Plan, results: &Results, dest: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    let seed0 = *plan.seeds.first().context("--pretrained needs at least one seed")?;
    for &case in &plan.cases {
        let adversary = match case {
            Case::I => "none",
            Case::Ii => "case_iv",
            _ => "own",
        };
        let id = RunId { case, seed: seed0 };
        let adv_dir = super::run::adversary_dir(plan, id);
        let values = CHECK_SEEDS
            .map(|seed| check(&id.dir(&plan.out), Some(&adv_dir), case, adversary, seed))
            .into_iter()
            .collect::<Result<Vec<_>>>()?;
        let spread = Spread::of(&values).context("no seeds")?;
        let rows: Vec<&super::results::Row> = results.cases.iter().filter(|r| r.who == case.name()).collect();
        let evaluation = serde_json::json!({
            "source": format!("adversar reproduce --preset {} --seeds {} (the seed-{seed0} run)", results.preset, plan.seeds.len()),
            "results": rows,
            "check": Check { case: case.name().into(), adversary: adversary.into(), envs: CHECK_ENVS, cap: CHECK_CAP, seed: 0, mean_all: values[0], spread },
        });
        // The paper-observation policies keep the plain names; the others say what they observe.
        let suffix = match plan.observation {
            adversar::ObsMode::Reference => String::new(),
            other => format!("_{}", other.name()),
        };
        let name = format!("case_{}{suffix}", case.name().to_ascii_lowercase());
        ship(&RunId { case, seed: seed0 }.dir(&plan.out), &dest.join(&name), evaluation)?;
        written.push(name);
    }
    if let Some(general) = &results.general {
        let dir = plan.general_dir(seed0);
        let values = CHECK_SEEDS
            .map(|seed| check(&dir, None, Case::Iv, "shadow", seed))
            .into_iter()
            .collect::<Result<Vec<_>>>()?;
        let spread = Spread::of(&values).context("no seeds")?;
        let evaluation = serde_json::json!({
            "source": format!(
                "adversar reproduce: the map-general policy ({} observation, generated maps; the seed-{seed0} run)",
                super::plan::GENERAL_OBSERVATION.name()
            ),
            // Its own rows only: the classical policies' rows are in results.json, and the page
            // bundle counts these bytes.
            "results": super::results::General {
                rows: general.rows.iter().filter(|r| r.who == "general").cloned().collect(),
                ..general.clone()
            },
            "check": Check { case: "IV".into(), adversary: "shadow".into(), envs: CHECK_ENVS, cap: CHECK_CAP, seed: 0, mean_all: values[0], spread },
        });
        ship(&dir, &dest.join("general"), evaluation)?;
        written.push("general".into());
    }
    Ok(written)
}

/// The check's mean flow time for the policy in `dir` at evaluation seed `seed`.
fn check(dir: &Path, adv_dir: Option<&Path>, case: Case, adversary: &str, seed: u64) -> Result<f64> {
    let manifest = policy_dir::manifest(dir)?;
    let scenario = manifest.own_inference(case)?;
    let spec = dir.to_string_lossy();
    let mut coop = policy_dir::load(&spec, &scenario, Role::Cooperative)?;
    let mut adv = check_adversary(&scenario, adversary, dir, adv_dir)?;
    let cfg = EvalConfig { envs: CHECK_ENVS, cap: CHECK_CAP, seed, record: None };
    Ok(evaluate(&scenario, &mut coop, adv.as_mut(), &cfg)?.mean_all)
}

fn check_adversary(
    scenario: &Scenario,
    adversary: &str,
    dir: &Path,
    adv_dir: Option<&Path>,
) -> Result<Box<dyn Policy>> {
    Ok(match adversary {
        "own" => Box::new(policy_dir::load(&dir.to_string_lossy(), scenario, Role::Adversary)?),
        "case_iv" => {
            let d = adv_dir.context("case II's check needs case IV's folder")?;
            Box::new(policy_dir::load(&d.to_string_lossy(), scenario, Role::Adversary)?)
        }
        other => baseline::by_name(other).with_context(|| format!("no classical adversary `{other}`"))?,
    })
}

fn ship(src: &Path, dest: &Path, evaluation: serde_json::Value) -> Result<()> {
    std::fs::create_dir_all(dest).with_context(|| format!("cannot create {}", dest.display()))?;
    let mut manifest: PolicyManifest = policy_dir::manifest(src)?;
    manifest.evaluation = Some(evaluation);
    let weights = src.join("policy.safetensors");
    std::fs::copy(&weights, dest.join("policy.safetensors"))
        .with_context(|| format!("cannot copy {} to {}", weights.display(), dest.display()))?;
    // Compact, not pretty: the page's 5 MB bundle budget counts these bytes, and the map-general
    // manifest's inline maps and held-out evaluation made it 32 KB pretty against 17 KB compact.
    crate::checkpoint::write_atomic(&dest.join("manifest.json"), serde_json::to_string(&manifest)?.as_bytes())
}
