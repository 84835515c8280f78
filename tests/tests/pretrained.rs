//! Every shipped policy in `pretrained/` loads, plays its case on Map A, and replays the short check
//! its manifest records (its case's inference scenario on its own training map) to within the
//! spread its training seeds showed; the folder stays small enough for the page.

use std::path::Path;

use adversar::baseline::{self, Policy, Shadow};
use adversar::eval::{EvalConfig, evaluate};
use adversar::train::{Case, LearnedPolicy, PolicyManifest};
use adversar::{Map, RewardStructure, Role, Scenario};
use adversar_tests::{maps_dir, read_text, workspace_root};

fn load(folder: &Path) -> (PolicyManifest, Vec<u8>) {
    let manifest = serde_json::from_str(&read_text(&folder.join("manifest.json"))).unwrap();
    (manifest, std::fs::read(folder.join("policy.safetensors")).unwrap())
}

fn folders() -> Vec<std::path::PathBuf> {
    let dir = workspace_root().join("pretrained");
    let mut out: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|f| f.join("manifest.json").is_file())
        .collect();
    out.sort();
    out
}

#[test]
fn every_pretrained_case_plays_on_map_a() {
    let map = Map::parse(&read_text(&maps_dir().join("map_a.txt"))).unwrap();
    let base = Scenario::paper("map_a", map, 0, RewardStructure::Baseline).unwrap();
    let mut seen = 0;
    for folder in folders() {
        let (manifest, weights) = load(&folder);
        let Some(case) = manifest.case.as_deref() else { continue };
        let mut base = base.clone();
        base.env.observation = manifest.observation;
        let scenario = Case::parse(case).unwrap().inference(&base).unwrap();
        let name = folder.display().to_string();
        // Case II's third agent becomes the adversary at inference; a shadow plays it here.
        let mut coop = LearnedPolicy::load(&manifest, &weights, Role::Cooperative, &scenario, &name).unwrap();
        let report =
            evaluate(&scenario, &mut coop, &mut Shadow, &EvalConfig { envs: 2, cap: 300, seed: 0, record: None });
        assert!(report.is_ok(), "{name}: {:?}", report.err());
        seen += 1;
    }
    assert!(seen >= 4, "expected the four case studies in pretrained/, found {seen}");
}

#[test]
fn every_pretrained_policy_reproduces_its_manifest_check() {
    let mut seen = 0;
    for folder in folders() {
        let (manifest, weights) = load(&folder);
        let name = folder.display().to_string();
        let evaluation = manifest.evaluation.as_ref().unwrap_or_else(|| panic!("{name}: manifest has no evaluation"));
        let check = &evaluation["check"];
        let case = Case::parse(check["case"].as_str().unwrap()).unwrap();
        let scenario = manifest.own_inference(case).unwrap();
        let mut coop = LearnedPolicy::load(&manifest, &weights, Role::Cooperative, &scenario, &name).unwrap();
        let mut adversary: Box<dyn Policy> = match check["adversary"].as_str().unwrap() {
            "own" => Box::new(LearnedPolicy::load(&manifest, &weights, Role::Adversary, &scenario, &name).unwrap()),
            "case_iv" => {
                // Case II plays its sibling case IV's adversary: `case_iv` beside `case_ii`,
                // `case_iv_memory` beside `case_ii_memory`.
                let sibling = folder.file_name().unwrap().to_string_lossy().replace("case_ii", "case_iv");
                let (m, w) = load(&folder.with_file_name(sibling));
                Box::new(LearnedPolicy::load(&m, &w, Role::Adversary, &scenario, "case_iv").unwrap())
            }
            other => baseline::by_name(other).unwrap(),
        };
        let cfg = EvalConfig {
            envs: check["envs"].as_u64().unwrap() as usize,
            cap: check["cap"].as_u64().unwrap() as u32,
            seed: check["seed"].as_u64().unwrap(),
            record: None,
        };
        let report = evaluate(&scenario, &mut coop, adversary.as_mut(), &cfg).unwrap();
        let spread: adversar::summary::Spread = serde_json::from_value(check["spread"].clone()).unwrap();
        let recorded = check["mean_all"].as_f64().unwrap();
        assert!(spread.admits(recorded, 0.0), "{name}: the recorded check lies outside its own spread");
        assert!(
            spread.admits(report.mean_all, spread.std),
            "{name}: mean flow time {} now, {recorded} recorded, seeds spread {:?}",
            report.mean_all,
            spread
        );
        seen += 1;
    }
    assert!(seen >= 5, "expected cases I-IV and the map-general policy, found {seen}");
}

#[test]
fn pretrained_folder_fits_the_page() {
    let mut bytes = 0;
    for folder in folders() {
        for entry in std::fs::read_dir(&folder).unwrap() {
            bytes += entry.unwrap().metadata().unwrap().len();
        }
    }
    assert!(bytes <= 4 * 1024 * 1024, "pretrained/ holds {bytes} bytes, more than 4 MB");
}
