//! Every shipped policy in `pretrained/` loads, plays its case on Map A to the same flow times
//! every time, and replays the short check its manifest records (`adversar::train::Check`, the code
//! that made it: its case's inference scenario on its own training map) exactly: the replay is
//! deterministic, so any other number means the policy or the code under it changed. A check that
//! never finishes (its mean is the cap) must be one of [`NEVER_FINISH`], which says why the policy
//! is shipped anyway. The goal searcher (`pretrained/goal`, a manifest of its own) plays Map A
//! with every team to the same flow times every time. The folder stays small enough for the page.

use std::path::Path;

use adversar::baseline::Shadow;
use adversar::eval::{EvalConfig, evaluate};
use adversar::train::{CHECK_SEEDS, Case, Check, CheckAdversary, LearnedPolicy, PolicyBytes, PolicyManifest};
use adversar::{Map, RewardStructure, Role, Scenario};
use adversar_tests::{maps_dir, read_text, workspace_root};

/// The shipped policies whose short check never finishes within its cap, and why they are shipped.
const NEVER_FINISH: [(&str, &str); 2] = [
    (
        "case_ii",
        "the paper's case II with the paper's observation: three searchers trained without an adversary \
         meet case IV's at inference; the paper reports >18000 on both maps, and so does this team",
    ),
    (
        "case_iv",
        "the paper's case IV with the paper's observation at the quick preset's 16,000 steps: it finishes \
         Map A and Map B (12 of 36 each in results) but not its training room within the check's 2,000 \
         steps; shipped as the paper-faithful case beside case_iv_memory, which finishes",
    ),
];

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
        .filter(|f| !adversar::goal::is_goal_manifest(&read_text(&f.join("manifest.json"))))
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
        let cfg = EvalConfig { envs: 2, cap: 300, seed: 0, record: None };
        let play = || {
            let mut coop = LearnedPolicy::load(&manifest, &weights, Role::Cooperative, &scenario, &name).unwrap();
            evaluate(&scenario, &mut coop, &mut Shadow, &cfg).unwrap_or_else(|e| panic!("{name}: {e}"))
        };
        let (first, again) = (play(), play());
        assert_eq!(first.flow_times.len(), 2, "{name}");
        assert_eq!(first.flow_times, again.flow_times, "{name}: one seed, one evaluation");
        assert_eq!(first.cooperative, name);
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
        let check: Check = serde_json::from_value(evaluation["check"].clone())
            .unwrap_or_else(|e| panic!("{name}: the manifest's check does not read: {e}"));
        // Case II plays its sibling case IV's adversary: `case_iv` beside `case_ii`,
        // `case_iv_memory` beside `case_ii_memory`.
        let sibling = (check.adversary == CheckAdversary::CaseIv).then(|| {
            let sibling = folder.file_name().unwrap().to_string_lossy().replace("case_ii", "case_iv");
            load(&folder.with_file_name(sibling))
        });
        let policy = PolicyBytes { manifest: &manifest, weights: &weights, name: &name };
        let sibling = sibling.as_ref().map(|(m, w)| PolicyBytes { manifest: m, weights: w, name: "case_iv" });
        let now = check.replay(check.seed, policy, sibling).unwrap();
        assert_eq!(now, check.mean_all, "{name}: the check replays to another mean flow time than it recorded");
        // The recorded spread is the check at every seed of CHECK_SEEDS: another seed, replayed
        // now, lies within it, and the spread counts every seed.
        let other = CHECK_SEEDS.into_iter().find(|s| *s != check.seed).unwrap();
        let at_other = check.replay(other, policy, sibling).unwrap();
        assert_eq!(check.spread.n, CHECK_SEEDS.len(), "{name}: the spread is not over every check seed");
        assert!(
            check.spread.admits(at_other, 0.0),
            "{name}: the check at seed {other} ({at_other}) lies outside the recorded spread {:?}",
            check.spread
        );
        let stem = folder.file_name().unwrap().to_string_lossy().into_owned();
        let excused = NEVER_FINISH.iter().find(|(n, _)| *n == stem);
        if check.spread.min >= f64::from(check.cap) {
            assert!(
                excused.is_some(),
                "{name}: its check never finishes within {} steps and nothing says why it is shipped",
                check.cap
            );
        } else {
            assert!(excused.is_none(), "{name}: its check finishes now; take it off NEVER_FINISH");
        }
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

#[test]
fn the_shipped_goal_searcher_plays_map_a_with_every_team() {
    let dir = workspace_root().join("pretrained/goal");
    let text = read_text(&dir.join("manifest.json"));
    assert!(adversar::goal::is_goal_manifest(&text));
    let (manifest, net) = adversar::goal::read(&text, &std::fs::read(dir.join("policy.safetensors")).unwrap()).unwrap();
    assert!(manifest.validation.is_some(), "the shipped goal searcher records its validation");
    let net = std::sync::Arc::new(net);
    let map = Map::parse(&read_text(&maps_dir().join("map_a.txt"))).unwrap();
    let cfg = EvalConfig { envs: 2, cap: 3000, seed: 0, record: None };
    for searchers in 1..=3 {
        let s = adversar::experiment::scenario("map_a", &map, searchers, 1, adversar::experiment::Adversary::SHADOW)
            .unwrap();
        let play = || {
            let mut goal = adversar::goal::GoalPolicy::new(net.clone(), false);
            evaluate(&s, &mut goal, &mut Shadow, &cfg).unwrap()
        };
        let first = play();
        assert_eq!(first.successes, 2, "{searchers} searchers: {:?}", first.flow_times);
        assert_eq!(play().flow_times, first.flow_times, "{searchers} searchers: one seed, one evaluation");
    }
}
