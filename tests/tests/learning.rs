//! The learner learns: on the 7x7 corridor (one agent, one target), the `quick` preset trained for
//! a bounded number of steps reaches at most half the random walk's mean flow time, seeded.

use adversar::baseline::Random;
use adversar::eval::{EvalConfig, evaluate};
use adversar::train::{LearnedPolicy, TrainConfig, Trainer};
use adversar::{Map, RewardStructure, Role, Scenario};
use adversar_tests::{maps_dir, read_text};

#[test]
fn quick_preset_halves_the_random_flow_time_on_the_corridor() {
    let map = Map::parse(&read_text(&maps_dir().join("corridor_7x7.txt"))).expect("corridor map");
    let train_scenario = Scenario::paper("corridor", map.clone(), 0, RewardStructure::Coverage).expect("scenario");
    let mut cfg = TrainConfig::quick();
    cfg.total_steps = 3_000;
    let mut trainer = Trainer::new(cfg, train_scenario, 0).expect("trainer");
    while !trainer.is_done() {
        trainer.step().expect("training step");
    }
    let (weights, manifest) = trainer.export("test").expect("export");

    let eval_scenario = Scenario::paper("corridor", map, 0, RewardStructure::Baseline).expect("scenario");
    let cfg = EvalConfig { envs: 12, cap: 2_000, seed: 1, record: None };
    let mut learned = LearnedPolicy::load(&manifest, &weights, Role::Cooperative, &eval_scenario, "learned").unwrap();
    let mut none = adversar::baseline::Still;
    let ours = evaluate(&eval_scenario, &mut learned, &mut none, &cfg).unwrap();
    let random = evaluate(&eval_scenario, &mut Random, &mut none, &cfg).unwrap();
    assert_eq!(ours.successes, 12, "{ours:?}");
    assert!(
        ours.mean_all <= 0.5 * random.mean_all,
        "learned mean flow time {} is not at most half of random's {}",
        ours.mean_all,
        random.mean_all
    );
}
