//! Shipping trained policies: the first seed's run of every case (`case_i`, or `case_i_memory` for
//! the memory observation) and the map-general policy are copied into `pretrained/<name>/` with
//! their evaluation numbers in the manifest, plus the short check (`adversar::train::Check`) on
//! the policy's own map that `tests/tests/pretrained.rs` replays through the same core function.

use std::path::Path;

use adversar::train::{Case, Check, CheckAdversary, PolicyBytes, PolicyManifest};
use anyhow::{Context, Result};

use super::layout;
use super::plan::{GENERAL_OBSERVATION, Plan, RunId};
use super::results::{General, Results, Row};
use crate::policy_dir;

/// Copies the first seed's policies into `dest` with an `evaluation` in each manifest.
pub fn export(plan: &Plan, results: &Results, dest: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    let seed0 = *plan.seeds.first().context("--pretrained needs at least one seed")?;
    for &case in &plan.cases {
        let id = RunId { case, seed: seed0 };
        let check = check(&id.dir(&plan.folder), &plan.adversary_dir(id), case, CheckAdversary::of(case))?;
        let rows: Vec<&Row> = results.cases.iter().filter(|r| r.who == case.name()).collect();
        let evaluation = serde_json::json!({
            "source": format!("adversar reproduce --preset {} --seeds {} (the seed-{seed0} run)", results.preset, plan.seeds.len()),
            "results": rows,
            "check": check,
        });
        // The paper-observation policies keep the plain names; the others say what they observe.
        let suffix = match plan.observation {
            adversar::ObsMode::Reference => String::new(),
            other => format!("_{}", other.name()),
        };
        let name = format!("case_{}{suffix}", case.name().to_ascii_lowercase());
        ship(&id.dir(&plan.folder), &dest.join(&name), evaluation)?;
        written.push(name);
    }
    if let Some(general) = &results.general {
        let dir = plan.general_dir(seed0);
        let check = check(&dir, &dir, Case::Iv, CheckAdversary::Shadow)?;
        let evaluation = serde_json::json!({
            "source": format!(
                "adversar reproduce: the map-general policy ({} observation, generated maps; the seed-{seed0} run)",
                GENERAL_OBSERVATION.name()
            ),
            // Its own rows only: the classical policies' rows are in results.json, and the page
            // bundle counts these bytes.
            "results": General {
                rows: general.rows.iter().filter(|r| r.who == "general").cloned().collect(),
                ..general.clone()
            },
            "check": check,
        });
        ship(&dir, &dest.join("general"), evaluation)?;
        written.push("general".into());
    }
    if results.shared.is_some() {
        // As `shared evaluate --ship` writes it: the grid's figures for seed 0 and the short check.
        let path = plan.folder.shared_grid_dir().join("results.json");
        let table: crate::cmd_shared::grid::Results =
            layout::read_json(&path).with_context(|| format!("{}: missing or unreadable", path.display()))?;
        let policy = crate::cmd_shared::grid::read_shared(&plan.shared_dir(seed0))?;
        crate::cmd_shared::evaluate::ship(&dest.join("shared"), &table, &policy)?;
        written.push("shared".into());
    }
    Ok(written)
}

/// The check of the policy in `dir`, whose case IV adversary (for case II) is in `adv_dir`.
fn check(dir: &Path, adv_dir: &Path, case: Case, adversary: CheckAdversary) -> Result<Check> {
    let (manifest, weights) = read_policy(dir)?;
    let name = dir.display().to_string();
    let policy = PolicyBytes { manifest: &manifest, weights: &weights, name: &name };
    let sibling = match adversary {
        CheckAdversary::CaseIv => Some(read_policy(adv_dir)?),
        _ => None,
    };
    let adv_name = adv_dir.display().to_string();
    let sibling = sibling.as_ref().map(|(m, w)| PolicyBytes { manifest: m, weights: w, name: &adv_name });
    Check::measure(case, adversary, policy, sibling).with_context(|| format!("the short check of {name}"))
}

/// A policy folder's manifest and weights.
fn read_policy(dir: &Path) -> Result<(PolicyManifest, Vec<u8>)> {
    let weights = dir.join("policy.safetensors");
    Ok((
        policy_dir::manifest(dir)?,
        std::fs::read(&weights).with_context(|| format!("cannot read {}", weights.display()))?,
    ))
}

fn ship(src: &Path, dest: &Path, evaluation: serde_json::Value) -> Result<()> {
    layout::create_dir(dest)?;
    let mut manifest: PolicyManifest = policy_dir::manifest(src)?;
    manifest.evaluation = Some(evaluation);
    let weights = src.join("policy.safetensors");
    std::fs::copy(&weights, dest.join("policy.safetensors"))
        .with_context(|| format!("cannot copy {} to {}", weights.display(), dest.display()))?;
    // Compact, not pretty: the page's 5 MB bundle budget counts these bytes, and the map-general
    // manifest's inline maps and held-out evaluation made it 32 KB pretty against 17 KB compact.
    layout::write_text(&dest.join("manifest.json"), &serde_json::to_string(&manifest)?)
}
