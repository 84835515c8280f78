//! The trajectory hash of one fixed episode, computed natively.
//!
//! `wasm/tests/api.rs` plays the same episode through the wasm facade (in Node) and asserts the same
//! constant, so equal numbers mean the wasm build moves every agent exactly as the native one.
//! The episode: `maps/map_a.txt`, agents 1 and 2 cooperative with `nearest`, agent 3 an adversary
//! with `shadow`, seed 7, the paper's settings except that finding every target does not stop the
//! episode, 500 steps. The environment draws from the seed, the policies from streams 1 and 2 of it
//! (the facade's `Sim` does the same).

use adversar::baseline::by_name;
use adversar::env::{Env, TraceHash};
use adversar::{EnvConfig, Map, RewardStructure, Role, Scenario, rng};

/// The hash both platforms must produce (also in `wasm/tests/api.rs`).
const MAP_A_SEED_7: u64 = 0xe417_9912_988f_7065;

fn play(seed: u64, steps: u32) -> u64 {
    let map = Map::parse(include_str!("../../maps/map_a.txt")).unwrap();
    let mut cfg = EnvConfig::paper(RewardStructure::Baseline);
    cfg.stop_when_found = false;
    let roles = vec![Role::Cooperative, Role::Cooperative, Role::Adversary];
    let scenario = Scenario::new("map_a", map, roles, cfg, seed).unwrap();
    let mut env = Env::new(&scenario, seed);
    let (mut coop, mut adversary) = (by_name("nearest").unwrap(), by_name("shadow").unwrap());
    coop.reset(&env);
    adversary.reset(&env);
    let (mut coop_rng, mut adv_rng) = (rng::stream(seed, 1), rng::stream(seed, 2));
    let (coop_ids, adv_ids) = (scenario.cooperative(), scenario.adversaries());
    let mut actions = vec![0; scenario.n_agents()];
    let mut trace = TraceHash::new();
    for _ in 0..steps {
        coop.act(&env, &coop_ids, &mut coop_rng, &mut actions);
        adversary.act(&env, &adv_ids, &mut adv_rng, &mut actions);
        env.step(&actions).unwrap();
        trace.record(env.positions());
    }
    assert!(env.is_over(), "the episode is 500 steps long");
    trace.value()
}

#[test]
fn map_a_seed_7_hashes_to_the_shared_constant() {
    let hash = play(7, 500);
    assert_eq!(hash, play(7, 500), "the same seed replays the same episode");
    assert_eq!(hash, MAP_A_SEED_7, "got {hash:#018x}");
}
