//! Every shipped policy in `pretrained/` loads and plays its case's inference scenario on Map A.

use adversar::baseline::Shadow;
use adversar::eval::{EvalConfig, evaluate};
use adversar::train::{Case, LearnedPolicy, PolicyManifest};
use adversar::{Map, RewardStructure, Role, Scenario};
use adversar_tests::{maps_dir, read_text, workspace_root};

#[test]
fn every_pretrained_policy_plays_its_case_on_map_a() {
    let dir = workspace_root().join("pretrained");
    let map = Map::parse(&read_text(&maps_dir().join("map_a.txt"))).unwrap();
    let base = Scenario::paper("map_a", map, 0, RewardStructure::Baseline).unwrap();
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let folder = entry.unwrap().path();
        if !folder.join("manifest.json").is_file() {
            continue;
        }
        let manifest: PolicyManifest = serde_json::from_str(&read_text(&folder.join("manifest.json"))).unwrap();
        let weights = std::fs::read(folder.join("policy.safetensors")).unwrap();
        let case = Case::parse(manifest.case.as_deref().expect("pretrained policies name their case")).unwrap();
        let scenario = case.inference(&base).unwrap();
        let name = folder.display().to_string();
        // Case II's third agent becomes the adversary at inference; a shadow plays it here.
        let mut coop = LearnedPolicy::load(&manifest, &weights, Role::Cooperative, &scenario, &name).unwrap();
        let report =
            evaluate(&scenario, &mut coop, &mut Shadow, &EvalConfig { envs: 2, cap: 300, seed: 0, record: None });
        assert!(report.is_ok(), "{name}: {:?}", report.err());
        seen += 1;
    }
    assert!(seen >= 4, "expected the four case studies in {}, found {seen}", dir.display());
}
