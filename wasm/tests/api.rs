//! The facade's API in wasm (headless Node): map validation, the one error conversion, policies
//! by name, trained policies from files, the trainer, frames, and a trajectory hash equal to the
//! native one of `tests/tests/trace.rs`.
//!
//! Run with `scripts/test-wasm.sh`.

#![cfg(target_arch = "wasm32")]

use adversar::train::TrainConfig;
use adversar::{EnvConfig, Map, RewardStructure, Role, Scenario};
use adversar_wasm::dto::{Frame, MapRules};
use adversar_wasm::{Evaluation, PolicyFile, Sim, Trainer, map_rules, policy_names, validate_map};
use serde::Deserialize;
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_test::wasm_bindgen_test;

/// The native hash of the same episode (`tests/tests/trace.rs`, `MAP_A_SEED_7`).
const MAP_A_SEED_7: &str = "e4179912988f7065";

const MAP_A: &str = include_str!("../../maps/map_a.txt");
/// Two bad cells: an unknown character at (1, 2) and a gap in the border at (2, 0).
const BROKEN: &str = "#####\n#1?A#\n  2 #\n#####\n";

#[derive(Debug, Deserialize)]
struct Problem {
    row: Option<usize>,
    col: Option<usize>,
    reason: String,
}

fn roles(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn frame(sim: &Sim) -> Frame {
    serde_wasm_bindgen::from_value(sim.frame().unwrap()).unwrap()
}

fn message(error: JsValue) -> (String, JsValue) {
    let error: js_sys::Error = error.dyn_into().expect("a JS Error");
    let cells = js_sys::Reflect::get(&error, &JsValue::from_str("cells")).unwrap();
    (String::from(error.message()), cells)
}

#[wasm_bindgen_test]
fn validate_map_reports_every_bad_cell() {
    let problems: Vec<Problem> = serde_wasm_bindgen::from_value(validate_map(BROKEN).unwrap()).unwrap();
    assert!(problems.iter().any(|p| p.row == Some(1) && p.col == Some(2) && p.reason.contains("unknown character")));
    assert!(problems.iter().any(|p| p.row == Some(2) && p.col == Some(0) && p.reason.contains("outer ring")));
    let none: Vec<Problem> = serde_wasm_bindgen::from_value(validate_map(MAP_A).unwrap()).unwrap();
    assert!(none.is_empty(), "{none:?}");
}

#[wasm_bindgen_test]
fn errors_become_js_errors_with_cells() {
    let Err(error) = Sim::new(BROKEN, roles(&["cooperative"])) else { panic!("a broken map must not load") };
    let (text, cells) = message(error);
    assert!(text.contains("row 1, column 2"), "{text}");
    let cells: Vec<Problem> = serde_wasm_bindgen::from_value(cells).unwrap();
    assert!(cells.len() >= 2, "{cells:?}");

    let Err(error) = Sim::new(MAP_A, roles(&["cooperative", "pilot", "adversary"])) else { panic!("bad role") };
    let (text, cells) = message(error);
    assert!(text.contains("roles[1]") && text.contains("pilot"), "{text}");
    assert!(cells.is_undefined(), "only map errors carry cells");

    let mut sim = Sim::new(MAP_A, roles(&["cooperative", "cooperative", "adversary"])).unwrap();
    let (text, _) = message(sim.set_policies("oracle", "shadow").unwrap_err());
    assert!(text.contains("unknown policy") && text.contains("nearest"), "{text}");
    let (text, _) = message(Sim::new(MAP_A, roles(&["cooperative"])).err().unwrap());
    assert!(text.contains("roles"), "{text}");
}

#[wasm_bindgen_test]
fn a_search_runs_to_its_flow_time() {
    let mut sim = Sim::new(MAP_A, roles(&["cooperative", "cooperative", "adversary"])).unwrap();
    sim.set_policies("nearest", "shadow").unwrap();
    sim.reset(3);
    let start = frame(&sim);
    assert_eq!((start.rows, start.cols, start.step), (20, 20, 0));
    assert_eq!(start.roles, ["cooperative", "cooperative", "adversary"]);
    assert_eq!((start.cooperative.as_str(), start.adversary.as_str()), ("nearest", "shadow"));
    let oracle = start.oracle.expect("map_a's targets are reachable");
    assert!(sim.step().unwrap());
    assert_eq!(frame(&sim).step, 1);
    let taken = sim.run(10_000).unwrap();
    let end = frame(&sim);
    assert!(end.over && sim.over());
    assert_eq!(end.step, taken + 1);
    let flow = end.flow_time.expect("nearest unvisited finds both targets of map_a from seed 3");
    assert!(flow >= oracle, "flow time {flow} below the oracle bound {oracle}");
    assert_eq!(end.step, flow, "the episode ends when the last target is found");
    assert!(end.found_at.iter().all(Option::is_some));
    assert_eq!(end.visits.len(), 400);
    assert!(end.trails.iter().all(|t| !t.is_empty() && t.len() <= 32));
    assert_eq!(end.positions.len(), 3);
    assert!(!sim.step().unwrap(), "an ended episode does not step");
}

#[wasm_bindgen_test]
fn map_rules_are_the_parsers() {
    let rules: MapRules = serde_wasm_bindgen::from_value(map_rules().unwrap()).unwrap();
    assert_eq!((rules.wall, rules.floor, rules.floors.as_slice()), ('#', ' ', &[' ', '!'][..]));
    assert_eq!((rules.agents.as_str(), rules.targets.as_str()), ("123456789", "ABCDEFGH"));
    assert_eq!((rules.max_side, rules.max_agents, rules.max_targets), (64, 9, 8));
    // What the rules allow, the parser and the Sim take; one past each limit they refuse. The
    // room is one row high and `n` cells wide, with one agent and one target.
    let side = |n: usize| format!("{wall}\n#1A{floor}#\n{wall}\n", wall = "#".repeat(n), floor = " ".repeat(n - 4));
    assert!(Map::parse(&side(rules.max_side)).is_ok());
    assert!(Map::parse(&side(rules.max_side + 1)).is_err());
    let past = char::from(rules.targets.chars().last().unwrap() as u8 + 1);
    assert!(Map::parse(&format!("#####\n#1 {past}#\n#####\n")).is_err(), "{past} is past the last target");
    let mut sim = Sim::new(MAP_A, roles(&["cooperative"; 3])).unwrap();
    assert!(sim.set_episode_length(rules.max_episode_length).is_ok());
    assert!(sim.set_episode_length(rules.max_episode_length + 1).is_err());
    assert!(sim.set_comm_radius(Some(f64::from(rules.max_comm_radius))).is_ok());
    assert!(sim.set_comm_radius(Some(f64::from(rules.max_comm_radius) + 1.0)).is_err());
}

#[wasm_bindgen_test]
fn policy_names_cover_both_sides() {
    #[derive(Deserialize)]
    struct Names {
        cooperative: Vec<String>,
        adversary: Vec<String>,
    }
    let names: Names = serde_wasm_bindgen::from_value(policy_names().unwrap()).unwrap();
    assert_eq!(names.cooperative, ["nearest", "nearest-trusting", "frontier", "lure", "random"]);
    assert_eq!(names.adversary, ["shadow", "trap", "falsifying", "random", "none"]);
}

#[wasm_bindgen_test]
fn scenario_json_round_trips() {
    let mut sim = Sim::new(MAP_A, roles(&["cooperative", "cooperative", "adversary"])).unwrap();
    sim.reset(42);
    let again = Sim::from_scenario(&sim.scenario_json()).unwrap();
    assert_eq!(again.map_text(), sim.map_text());
    assert_eq!(frame(&again).roles, frame(&sim).roles);
    assert!(Sim::from_scenario("{\"roles\": []}").is_err());
}

#[wasm_bindgen_test]
fn trajectory_hash_matches_native() {
    let map = Map::parse(MAP_A).unwrap();
    let mut cfg = EnvConfig::paper(RewardStructure::Baseline);
    cfg.stop_when_found = false;
    let roles = vec![Role::Cooperative, Role::Cooperative, Role::Adversary];
    let file = Scenario::new("map_a", map, roles, cfg, 7).unwrap().to_file();
    let mut sim = Sim::from_scenario(&serde_json::to_string(&file).unwrap()).unwrap();
    sim.set_policies("nearest", "shadow").unwrap();
    sim.reset(7);
    assert_eq!(sim.run(1000).unwrap(), 500);
    assert_eq!(sim.trace_hash(), MAP_A_SEED_7);
}

/// Map A's seed-7 scenario of `trajectory_hash_matches_native` as a Sim.
fn map_a_seed_7() -> Sim {
    let map = Map::parse(MAP_A).unwrap();
    let mut cfg = EnvConfig::paper(RewardStructure::Baseline);
    cfg.stop_when_found = false;
    let roles = vec![Role::Cooperative, Role::Cooperative, Role::Adversary];
    let file = Scenario::new("map_a", map, roles, cfg, 7).unwrap().to_file();
    Sim::from_scenario(&serde_json::to_string(&file).unwrap()).unwrap()
}

#[wasm_bindgen_test]
fn an_unlimited_radius_replays_the_native_hash_and_one_covering_the_map_changes_nothing() {
    let mut sim = map_a_seed_7();
    sim.set_policies("nearest", "shadow").unwrap();
    sim.set_comm_radius(Some(3.0)).unwrap();
    sim.set_comm_radius(None).unwrap();
    assert_eq!(sim.comm_radius(), None);
    sim.reset(7);
    assert_eq!(sim.run(1000).unwrap(), 500);
    assert_eq!(sim.trace_hash(), MAP_A_SEED_7, "unlimited is the paper's shared knowledge, as before");
    assert!(frame(&sim).copies.is_none());

    // A radius past the map's side links everyone every step: with a policy that does not read
    // the copies (nearest-unvisited reads its copy by design), the episode is the same.
    let hash_of = |radius: Option<f64>| {
        let mut sim = map_a_seed_7();
        sim.set_policies("random", "shadow").unwrap();
        sim.set_comm_radius(radius).unwrap();
        sim.reset(7);
        sim.run(1000).unwrap();
        (sim.trace_hash(), frame(&sim))
    };
    let ((unlimited, _), (covering, f)) = (hash_of(None), hash_of(Some(64.0)));
    assert_eq!(covering, unlimited);
    let copies = f.copies.expect("a radius keeps one copy per agent");
    assert!(copies[2].is_none(), "the adversary keeps no copy");
    assert_eq!(copies[0].as_ref().unwrap().visited, copies[1].as_ref().unwrap().visited, "linked teammates share");
    assert_eq!(f.links, vec![[0, 1], [0, 2], [1, 2]]);
}

#[wasm_bindgen_test]
fn a_falsifying_adversary_plants_false_cells_in_the_copies_and_a_bad_radius_is_named() {
    let mut sim = Sim::new(MAP_A, roles(&["cooperative", "cooperative", "adversary"])).unwrap();
    sim.set_policies("nearest", "falsifying").unwrap();
    sim.set_comm_radius(Some(3.0)).unwrap();
    sim.reset(3);
    sim.run(200).unwrap();
    let f = frame(&sim);
    assert!(f.falsify && f.comm_radius == Some(3));
    assert!(f.links.iter().all(|&[a, b]| a < b && b < 3));
    let copies = f.copies.unwrap();
    let planted: usize = copies.iter().flatten().map(|c| c.false_cells.len()).sum();
    assert!(planted > 0, "200 steps of a falsifying shadow leave false cells in some copy");
    for c in copies.iter().flatten() {
        for &[r, col] in &c.false_cells {
            assert!(c.visited[usize::from(r) * f.cols + usize::from(col)], "a false cell is one the copy holds");
            assert_eq!(f.visits[usize::from(r) * f.cols + usize::from(col)], 0, "no searcher stood there");
        }
    }
    for bad in [-1.0, 2.5, 1001.0] {
        let (text, _) = message(sim.set_comm_radius(Some(bad)).unwrap_err());
        assert!(text.contains("communication radius") && text.contains("whole number"), "{text}");
    }
    assert_eq!(sim.comm_radius(), Some(3), "a bad radius leaves the last one");
    sim.set_policies("nearest", "shadow").unwrap();
    sim.set_comm_radius(None).unwrap();
    let f = frame(&sim);
    assert!(!f.falsify && f.copies.is_none() && f.comm_radius.is_none());
}

const CASE_IV: (&str, &[u8]) = (
    include_str!("../../pretrained/case_iv/manifest.json"),
    include_bytes!("../../pretrained/case_iv/policy.safetensors"),
);
const GENERAL: (&str, &[u8]) = (
    include_str!("../../pretrained/general/manifest.json"),
    include_bytes!("../../pretrained/general/policy.safetensors"),
);
const CASE_I: (&str, &[u8]) = (
    include_str!("../../pretrained/case_i/manifest.json"),
    include_bytes!("../../pretrained/case_i/policy.safetensors"),
);

fn file(name: &str, (manifest, weights): (&str, &[u8])) -> PolicyFile {
    PolicyFile::new(name, manifest, weights.to_vec()).unwrap()
}

/// Plays one episode from `seed` to its end; returns the last frame and the trajectory hash.
fn play(sim: &mut Sim, seed: u32) -> (Frame, String) {
    sim.reset(seed);
    sim.run(10_000).unwrap();
    (frame(sim), sim.trace_hash())
}

#[wasm_bindgen_test]
fn a_pretrained_policy_plays_both_sides() {
    let policy = file("case_iv", CASE_IV);
    #[derive(Deserialize)]
    #[serde(rename_all = "camelCase")]
    struct Info {
        case: Option<String>,
        training_map: String,
        heads: Vec<String>,
        cooperative: Vec<usize>,
        adversary: Vec<usize>,
    }
    let info: Info = serde_wasm_bindgen::from_value(policy.info().unwrap()).unwrap();
    assert_eq!((info.case.as_deref(), info.training_map.as_str()), (Some("IV"), "training_room"));
    assert_eq!(info.heads, ["minimum", "covering", "burrowing"]);
    assert_eq!((info.cooperative, info.adversary), (vec![1, 2], vec![3]));

    let mut sim = Sim::new(MAP_A, roles(&["cooperative", "cooperative", "adversary"])).unwrap();
    sim.set_policies("nearest", "shadow").unwrap();
    sim.use_policy("cooperative", &policy).unwrap();
    sim.use_policy("adversary", &policy).unwrap();
    let start = frame(&sim);
    assert_eq!((start.cooperative.as_str(), start.adversary.as_str()), ("case_iv", "case_iv"));
    // Case IV's selector ended on its third head (manifest head_probs), which the page shows.
    assert_eq!(start.head, "burrowing");
    let (end, hash) = play(&mut sim, 5);
    assert!(end.over && end.step > 0);
    assert_eq!(play(&mut sim, 5).1, hash, "the same seed replays the same learned episode");
    // Back to a baseline: the head shown is the baseline's name again.
    sim.set_policies("frontier", "none").unwrap();
    assert_eq!(frame(&sim).head, "frontier");
}

#[wasm_bindgen_test]
fn a_policy_that_does_not_fit_says_why() {
    let mut sim = Sim::new(MAP_A, roles(&["cooperative", "cooperative", "adversary"])).unwrap();
    let (text, _) = message(sim.use_policy("cooperative", &file("case_i", CASE_I)).unwrap_err());
    assert!(text.contains("case_i") && text.contains("agent count 2") && text.contains("has 3"), "{text}");

    let (text, _) = message(sim.use_policy("adversary", &file("case_i", CASE_I)).unwrap_err());
    assert!(text.contains("no adversary weights"), "{text}");
    let (text, _) = message(sim.use_policy("pilot", &file("case_iv", CASE_IV)).unwrap_err());
    assert!(text.contains("side") && text.contains("pilot"), "{text}");

    // Agent 3 cooperative and agent 2 the adversary: case IV drives agents 1 and 2 as the team.
    let mut swapped = Sim::new(MAP_A, roles(&["cooperative", "adversary", "cooperative"])).unwrap();
    let (text, _) = message(swapped.use_policy("cooperative", &file("case_iv", CASE_IV)).unwrap_err());
    assert!(text.contains("agents 1, 2") && text.contains("agent 3 is cooperative"), "{text}");

    // A policy fixes what it observes: a local-observation scenario takes case IV's reference one.
    let mut cfg = EnvConfig::paper(RewardStructure::Baseline);
    cfg.observation = adversar::ObsMode::Local;
    let scenario = Scenario::new("local", Map::parse(MAP_A).unwrap(), role_list(), cfg, 0).unwrap();
    let mut local = Sim::from_scenario(&serde_json::to_string(&scenario.to_file()).unwrap()).unwrap();
    local.use_policy("cooperative", &file("case_iv", CASE_IV)).unwrap();
    assert!(local.scenario_json().contains("\"observation\": \"reference\""), "{}", local.scenario_json());
    // The other side's trained policy cannot read another observation at the same time.
    let (text, _) = message(local.use_policy("adversary", &file("general", GENERAL)).unwrap_err());
    assert!(text.contains("general") && text.contains("reference"), "{text}");

    let Err(error) = PolicyFile::new("broken", "{\"format\": 1", Vec::new()) else { panic!("bad JSON") };
    let (text, _) = message(error);
    assert!(text.starts_with("broken/manifest.json: line 1, column"), "{text}");
    // Corrupt weights are refused when the file is made, not when it first plays; so are weights of
    // another policy (case I's networks under case IV's manifest).
    let Err(error) = PolicyFile::new("noise", CASE_IV.0, vec![1, 2, 3]) else {
        panic!("corrupt weights were accepted")
    };
    let (text, _) = message(error);
    assert!(text.contains("noise") && text.contains("safetensors"), "{text}");
    let Err(error) = PolicyFile::new("swapped", CASE_IV.0, CASE_I.1.to_vec()) else {
        panic!("other weights were accepted")
    };
    let (text, _) = message(error);
    assert!(text.contains("swapped"), "{text}");
    // Empty weights: a manifest-only file, which judges fit but cannot play.
    assert!(
        PolicyFile::new("probe", CASE_IV.0, Vec::new())
            .unwrap()
            .fits("cooperative", MAP_A, roles(&["cooperative", "cooperative", "adversary"]))
            .is_empty()
    );
}

fn role_list() -> Vec<Role> {
    vec![Role::Cooperative, Role::Cooperative, Role::Adversary]
}

/// A few hundred steps of the quick preset, shrunk: small batch, short episodes.
fn tiny_trainer(seed: u32) -> Trainer {
    let map = Map::parse("#######\n#  A  #\n#     #\n#1 2 3#\n#######\n").unwrap();
    let mut env = EnvConfig::paper(RewardStructure::Baseline);
    env.episode_length = 40;
    env.stop_when_found = false;
    let scenario = Scenario::new("room", map, role_list(), env, 0).unwrap();
    let mut cfg = TrainConfig::quick();
    cfg.n_envs = 2;
    cfg.steps_per_update = 40;
    cfg.coop_updates = 2;
    cfg.adv_updates = 1;
    cfg.sac.batch_size = 32;
    cfg.sac.buffer_size = 400;
    Trainer::with_config(&serde_json::to_string(&scenario.to_file()).unwrap(), seed, cfg, 240).unwrap()
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
struct Progress {
    global_step: u64,
    total_steps: u64,
    done: bool,
    episodes: Vec<TrainEpisode>,
    head: String,
    qf_loss: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
struct TrainEpisode {
    global_step: u64,
    coop_return: f32,
    length: u32,
    head: String,
}

/// Trains to the end in chunks of 10 steps, as the worker does; returns every chunk's report.
fn train(trainer: &mut Trainer) -> Vec<Progress> {
    let mut reports = Vec::new();
    while !trainer.done() {
        reports.push(serde_wasm_bindgen::from_value::<Progress>(trainer.step_for(10).unwrap()).unwrap());
    }
    reports
}

#[wasm_bindgen_test]
fn a_trained_policy_plays_at_once_and_round_trips_as_files() {
    let mut trainer = tiny_trainer(3);
    assert_eq!((trainer.global_step(), trainer.total_steps()), (0.0, 240.0));
    let reports = train(&mut trainer);
    let last = reports.last().unwrap();
    assert!(last.done && last.global_step == 240 && last.total_steps == 240, "{last:?}");
    let episodes: Vec<&TrainEpisode> = reports.iter().flat_map(|r| &r.episodes).collect();
    // 2 environments, 40-step episodes, 240 steps: 6 episodes, every one a point of the curves.
    assert_eq!(episodes.len(), 6, "{episodes:?}");
    assert!(episodes.iter().all(|e| e.length == 40 && e.coop_return.is_finite() && e.global_step <= 240));
    let heads = ["minimum", "covering", "burrowing"];
    assert!(episodes.iter().all(|e| heads.contains(&e.head.as_str())), "{episodes:?}");
    assert!(heads.contains(&last.head.as_str()));
    assert!(reports.iter().any(|r| r.qf_loss.is_some_and(f64::is_finite)), "an update cycle ran");
    assert!(!trainer.step_for(5).unwrap().is_undefined() && trainer.global_step() == 240.0, "a finished run stays");

    let policy = trainer.export().unwrap();
    let mut sim =
        Sim::new("#######\n#  A  #\n#     #\n#1 2 3#\n#######\n", roles(&["cooperative", "cooperative", "adversary"]))
            .unwrap();
    sim.use_policy("cooperative", &policy).unwrap();
    sim.use_policy("adversary", &policy).unwrap();
    assert_eq!(frame(&sim).cooperative, "trained here");
    let (end, _) = play(&mut sim, 1);
    assert!(end.over);
    // What the page downloads loads again and plays the same episode.
    let again = PolicyFile::new("downloaded", &policy.manifest_json(), policy.weights()).unwrap();
    let mut replay = Sim::new(&sim.map_text(), roles(&["cooperative", "cooperative", "adversary"])).unwrap();
    replay.use_policy("cooperative", &again).unwrap();
    replay.use_policy("adversary", &again).unwrap();
    assert_eq!(play(&mut replay, 1).1, play(&mut sim, 1).1);
}

#[wasm_bindgen_test]
fn one_seed_trains_one_policy() {
    let (mut a, mut b, mut c) = (tiny_trainer(9), tiny_trainer(9), tiny_trainer(10));
    let (ra, rb) = (train(&mut a), train(&mut b));
    let returns = |r: &[Progress]| r.iter().flat_map(|p| p.episodes.iter().map(|e| e.coop_return)).collect::<Vec<_>>();
    assert_eq!(returns(&ra), returns(&rb));
    assert_eq!(a.export().unwrap().weights(), b.export().unwrap().weights());
    train(&mut c);
    assert_ne!(a.export().unwrap().weights(), c.export().unwrap().weights(), "another seed, other weights");
}

#[wasm_bindgen_test]
fn the_trainer_needs_the_map_inline() {
    let mut file =
        Scenario::new("room", Map::parse(MAP_A).unwrap(), role_list(), EnvConfig::paper(RewardStructure::Baseline), 0)
            .unwrap()
            .to_file();
    file.map_inline = None;
    file.map = Some("map_a.txt".into());
    let Err(error) = Trainer::new(&serde_json::to_string(&file).unwrap(), 0, 0, "search", "memory") else {
        panic!("no map")
    };
    let (text, _) = message(error);
    assert!(text.contains("map_inline"), "{text}");
}

#[wasm_bindgen_test]
fn an_evaluation_is_the_cores_comparison_and_refuses_what_cannot_play() {
    #[derive(Deserialize)]
    #[serde(rename_all = "camelCase")]
    struct Row {
        cooperative: String,
        flow_times: Vec<Option<u32>>,
        oracle: Vec<Option<u32>>,
        median: f64,
    }
    #[derive(Deserialize)]
    struct Outcome {
        envs: usize,
        cap: u32,
        rows: Vec<Row>,
    }
    let names = roles(&["cooperative", "cooperative", "adversary"]);
    let mut evaluation = Evaluation::new(MAP_A, names.clone()).unwrap();
    let policy = file("case_iv", CASE_IV);
    evaluation.add_trained_team(&policy).unwrap();
    evaluation.add_team("frontier").unwrap();
    evaluation.use_adversary(&policy).unwrap();
    let result: Outcome = serde_wasm_bindgen::from_value(evaluation.run(3, 3000, 11).unwrap()).unwrap();
    assert_eq!((result.envs, result.cap, result.rows.len()), (3, 3000, 2));
    assert_eq!((result.rows[0].cooperative.as_str(), result.rows[1].cooperative.as_str()), ("case_iv", "frontier"));
    assert_eq!(result.rows[0].oracle, result.rows[1].oracle, "both teams meet the same instantiations");

    // The same call of the core, as `adversar eval` makes it.
    let (manifest, weights) = (serde_json::from_str(CASE_IV.0).unwrap(), CASE_IV.1);
    let team = adversar::experiment::Player::Learned { name: "case_iv", manifest: &manifest, weights };
    let scenario =
        Scenario::new("page", Map::parse(MAP_A).unwrap(), role_list(), EnvConfig::paper(RewardStructure::Baseline), 0)
            .unwrap();
    let cfg = adversar::eval::EvalConfig { envs: 3, cap: 3000, seed: 11, record: None };
    let teams = [team, adversar::experiment::Player::Classical("frontier")];
    let core = adversar::experiment::compare(&scenario, adversar::experiment::TeamSource::AsDrawn, &teams, &team, &cfg)
        .unwrap();
    for (row, report) in result.rows.iter().zip(&core.reports) {
        assert_eq!(row.flow_times, report.flow_times);
        assert_eq!(row.median, report.median_all());
    }

    let (text, _) = message(evaluation.add_team("walk").unwrap_err());
    assert!(text.contains("unknown policy \"walk\""), "{text}");
    let (text, _) = message(evaluation.add_trained_team(&file("case_i", CASE_I)).unwrap_err());
    assert!(text.contains("agent count 2") && text.contains("has 3"), "{text}");
    let (text, _) = message(evaluation.run(0, 100, 0).unwrap_err());
    assert!(text.contains("instantiations: 0"), "{text}");
    let (text, _) = message(evaluation.run(2, 0, 0).unwrap_err());
    assert!(text.contains("cap: 0 steps"), "{text}");
    let (text, _) = message(Evaluation::new(MAP_A, names).unwrap().run(2, 10, 0).unwrap_err());
    assert!(text.contains("at least one team"), "{text}");
}

#[wasm_bindgen_test]
fn an_episode_is_recorded_scrubbed_back_replayed_from_its_file_and_played_by_hand() {
    #[derive(Deserialize)]
    #[serde(rename_all = "camelCase")]
    struct Inspection {
        probs: Option<Vec<f32>>,
        head_probs: Vec<f64>,
        window: Option<[i32; 4]>,
        last_action: Option<u8>,
    }
    let names = roles(&["cooperative", "cooperative", "adversary"]);
    let mut sim = Sim::new(MAP_A, names.clone()).unwrap();
    sim.use_policy("cooperative", &file("case_iv", CASE_IV)).unwrap();
    let (end, hash) = play(&mut sim, 9);
    let steps = end.step;
    assert!(end.over && frame(&sim).recorded == steps as usize);
    // Back to step 10 and on to the end again: the same episode, step for step.
    sim.seek(10).unwrap();
    assert_eq!((frame(&sim).step, frame(&sim).recorded), (10, steps as usize));
    sim.run(100_000).unwrap();
    assert_eq!((frame(&sim).step, sim.trace_hash()), (steps, hash.clone()), "a seek back replays the episode");
    let (text, _) = message(sim.seek(steps + 1).unwrap_err());
    assert!(text.contains(&format!("{steps} recorded steps")), "{text}");

    // The exported file plays again in a Sim of its own, to the same flow time, and stops at its end.
    let json = sim.trajectory_json();
    let mut again = Sim::from_trajectory(&json).unwrap();
    assert!(frame(&again).imported);
    again.run(100_000).unwrap();
    assert_eq!((frame(&again).step, frame(&again).flow_time, again.trace_hash()), (steps, end.flow_time, hash));
    let mut tampered: serde_json::Value = serde_json::from_str(&json).unwrap();
    tampered["positions"][3][0] = serde_json::json!([0, 0]);
    let Err(error) = Sim::from_trajectory(&tampered.to_string()) else { panic!("a tampered file was accepted") };
    assert!(message(error).0.contains("positions[3][0]"));

    // What agent 1 would do: the trained team's probabilities and its head selector's; its window.
    sim.seek(5).unwrap();
    let seen: Inspection = serde_wasm_bindgen::from_value(sim.inspect(0).unwrap()).unwrap();
    let probs = seen.probs.unwrap();
    assert!(probs.len() == 4 && (probs.iter().sum::<f32>() - 1.0).abs() < 1e-4, "{probs:?}");
    assert_eq!(seen.head_probs.len(), 3);
    assert!(seen.window.is_none(), "the paper's observation has no window");
    assert!(seen.last_action.is_some());
    let planner: Inspection = serde_wasm_bindgen::from_value(sim.inspect(2).unwrap()).unwrap();
    assert!(planner.probs.is_none(), "the shadowing adversary draws from no distribution");

    // A person plays the adversary: the step waits for the move, then takes it.
    let mut live = Sim::new(MAP_A, names).unwrap();
    live.set_policies("frontier", "shadow").unwrap();
    live.set_human(Some(2)).unwrap();
    assert!(frame(&live).waiting && !live.step().unwrap(), "no move yet: no step");
    live.human_move(0).unwrap();
    assert!(live.step().unwrap());
    assert!(frame(&live).step == 1 && frame(&live).waiting, "one step, then the next move is awaited");
    assert!(message(live.human_move(9).unwrap_err()).0.contains("action 9"));
    assert!(message(live.set_human(Some(7)).unwrap_err()).0.contains("agent 7"));
    let recorded: serde_json::Value = serde_json::from_str(&live.trajectory_json()).unwrap();
    assert_eq!(recorded["actions"][0][2], 0, "the person's move is recorded");
}

const GOAL: (&str, &[u8]) =
    (include_str!("../../pretrained/goal/manifest.json"), include_bytes!("../../pretrained/goal/policy.safetensors"));

#[wasm_bindgen_test]
fn the_goal_searcher_plays_any_team_shows_its_goals_and_refuses_the_adversaries() {
    #[derive(Deserialize)]
    struct Option_ {
        kind: String,
        cell: Option<(u16, u16)>,
        prob: f32,
    }
    #[derive(Deserialize)]
    struct Choice {
        candidates: Vec<Option_>,
        chosen: usize,
    }
    #[derive(Deserialize)]
    struct Inspection {
        goal: Option<Choice>,
    }
    let goal = file("goal", GOAL);
    let names = roles(&["cooperative", "cooperative", "adversary"]);
    assert_eq!(goal.fits("cooperative", MAP_A, names.clone()), "");
    assert!(goal.fits("adversary", MAP_A, names.clone()).contains("goal searcher"));
    let probe = PolicyFile::new("probe", GOAL.0, Vec::new()).unwrap();
    assert_eq!(probe.fits("cooperative", MAP_A, names.clone()), "", "the manifest alone judges the fit");
    let mut sim = Sim::new(MAP_A, names.clone()).unwrap();
    sim.use_policy("cooperative", &goal).unwrap();
    let (refused, _) = message(sim.use_policy("adversary", &goal).unwrap_err());
    assert!(refused.contains("plays the searchers"), "{refused}");
    sim.reset(4);
    sim.run(3).unwrap();
    let inspection: Inspection = serde_wasm_bindgen::from_value(sim.inspect(0).unwrap()).unwrap();
    let choice = inspection.goal.expect("a goal searcher shows its goal");
    assert!(choice.chosen < choice.candidates.len());
    assert!((choice.candidates.iter().map(|c| c.prob).sum::<f32>() - 1.0).abs() < 1e-4);
    assert!(choice.candidates.iter().all(|c| (c.kind == "frontier") == c.cell.is_some()));
    let (end, hash) = play(&mut sim, 4);
    assert!(end.over && end.flow_time.is_some(), "{:?}", end.flow_time);
    assert_eq!(play(&mut sim, 4).1, hash, "one seed, one episode");
    // Every team drawn: three searchers, and one against two adversaries.
    for team in [["cooperative", "cooperative", "cooperative"], ["cooperative", "adversary", "adversary"]] {
        let mut sim = Sim::new(MAP_A, roles(&team)).unwrap();
        sim.use_policy("cooperative", &goal).unwrap();
        assert!(play(&mut sim, 1).0.over);
    }
    let mut evaluation = Evaluation::new(MAP_A, names).unwrap();
    evaluation.add_trained_team(&goal).unwrap();
    evaluation.add_team("lure").unwrap();
    let (refused, _) = message(evaluation.use_adversary(&goal).unwrap_err());
    assert!(refused.contains("goal searcher"), "{refused}");
    assert!(evaluation.run(2, 3000, 1).is_ok());
}
