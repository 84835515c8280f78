//! The facade's API in wasm (headless Node): map validation, the one error conversion, policies
//! by name, frames, and a trajectory hash equal to the native one of `tests/tests/trace.rs`.
//!
//! Run with `scripts/test-wasm.sh`.

#![cfg(target_arch = "wasm32")]

use adversar::{EnvConfig, Map, RewardStructure, Role, Scenario};
use adversar_wasm::{Sim, policy_names, validate_map};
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

#[derive(Debug, Deserialize)]
#[serde(rename_all = "camelCase")]
struct Frame {
    rows: usize,
    cols: usize,
    step: u32,
    over: bool,
    flow_time: Option<u32>,
    oracle: Option<u32>,
    positions: Vec<[u16; 2]>,
    roles: Vec<String>,
    found_at: Vec<Option<u32>>,
    visits: Vec<u32>,
    trails: Vec<Vec<[u16; 2]>>,
    cooperative: String,
    adversary: String,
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
    if let Some(flow) = end.flow_time {
        assert!(flow >= oracle, "flow time {flow} below the oracle bound {oracle}");
        assert!(end.found_at.iter().all(Option::is_some));
    }
    assert_eq!(end.visits.len(), 400);
    assert!(end.trails.iter().all(|t| !t.is_empty() && t.len() <= 32));
    assert_eq!(end.positions.len(), 3);
    assert!(!sim.step().unwrap(), "an ended episode does not step");
}

#[wasm_bindgen_test]
fn policy_names_cover_both_sides() {
    #[derive(Deserialize)]
    struct Names {
        cooperative: Vec<String>,
        adversary: Vec<String>,
    }
    let names: Names = serde_wasm_bindgen::from_value(policy_names().unwrap()).unwrap();
    assert_eq!(names.cooperative, ["nearest", "frontier", "random"]);
    assert_eq!(names.adversary, ["shadow", "random", "none"]);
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
