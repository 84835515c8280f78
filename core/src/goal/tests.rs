//! The goal searcher's tests: candidates, the networks, playing, memory and PPO's update.

use std::sync::Arc;

use super::*;
use crate::baseline::Policy;
use crate::eval::{EvalConfig, evaluate};
use crate::map::Map;
use crate::rng;
use crate::scenario::{Role, Scenario};

fn room() -> Scenario {
    let map = Map::parse("#########\n#1 2    #\n#   ##  #\n#   #   #\n#      A#\n#########\n").unwrap();
    Scenario::new("room", map, vec![Role::Cooperative; 2], Default::default(), 0).unwrap()
}

fn net(seed: u64) -> Arc<GoalNet> {
    Arc::new(GoalNet::new(candidates::BASE_FEATURES, &mut rng::stream(seed, 0)).unwrap())
}

#[test]
fn candidates_are_the_frontier_clusters_pressing_and_waiting_with_bounded_features() {
    let s = room();
    let env = crate::Env::new(&s, 1);
    let situation = candidates::Situation::new(&env, true);
    let c = situation.candidates(&env, 0, &[None, None], 0, None);
    let frontier: Vec<_> = c.iter().filter(|c| matches!(c.kind, Kind::Frontier(_))).collect();
    assert!(!frontier.is_empty() && frontier.len() <= candidates::MAX_FRONTIER);
    assert!(matches!(c.last().unwrap().kind, Kind::Wait(_)), "waiting is always offered where standing is possible");
    for cand in &c {
        assert!(cand.features.iter().all(|f| f.is_finite() && (-1.0..=1.0).contains(f)), "{:?}", cand.features);
    }
    // Some candidate's first step is lure's (the planner's feature), and not every one's.
    assert!(c.iter().any(|c| c.features[22] == 1.0) && c.iter().any(|c| c.features[22] == 0.0));
    // The nearest cluster is first and flagged; every frontier cell lies unvisited beside a visited one.
    assert_eq!(frontier[0].features[9], 1.0);
    assert_eq!(frontier[0].features[1], 0.0);
    let cells = candidates::frontier(&env, 0);
    let clusters = candidates::clusters(&cells);
    assert_eq!(clusters.iter().map(Vec::len).sum::<usize>(), cells.len(), "every frontier cell in one cluster");
    for k in &clusters {
        assert!(k.iter().all(|c| c.chebyshev(k[0]) <= 2));
    }
    // A teammate's goal in a cluster marks it claimed for the others.
    let Kind::Frontier(goal) = frontier[0].kind else { unreachable!() };
    let claimed = situation.candidates(&env, 0, &[None, Some(goal)], 0, None);
    assert_eq!(claimed.iter().find(|c| c.kind == frontier[0].kind).unwrap().features[4], 1.0);
}

#[test]
fn the_actor_scores_any_number_of_candidates_and_its_weights_round_trip() {
    let n = net(3);
    let features: Vec<[f32; candidates::FEATURES]> =
        (0..5).map(|k| std::array::from_fn(|f| ((k * 7 + f) % 5) as f32 / 5.0)).collect();
    let p = n.probs(&features).unwrap();
    assert_eq!(p.len(), 5);
    assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    assert_eq!(n.probs(&features[..2]).unwrap().len(), 2);
    let back = GoalNet::from_bytes(&n.to_bytes().unwrap()).unwrap();
    assert_eq!(back.probs(&features).unwrap(), p, "the same weights, the same probabilities");
    assert!(GoalNet::from_bytes(b"not safetensors").unwrap_err().to_string().contains("not a readable"));
    let other = safetensors::serialize(
        [(
            "actor.0.weight".to_owned(),
            candle_core::Tensor::zeros((3, 3), candle_core::DType::F32, &candle_core::Device::Cpu).unwrap(),
        )],
        None,
    )
    .unwrap();
    let err = GoalNet::from_bytes(&other).unwrap_err().to_string();
    assert!(err.contains("actor.0.weight") && err.contains("reads 3 features"), "{err}");
    let short = safetensors::serialize(
        [(
            "actor.0.weight".to_owned(),
            candle_core::Tensor::zeros((22, 3), candle_core::DType::F32, &candle_core::Device::Cpu).unwrap(),
        )],
        None,
    )
    .unwrap();
    let err = GoalNet::from_bytes(&short).unwrap_err().to_string();
    assert!(err.contains("actor.0.weight") && err.contains("[22, 3]"), "{err}");
    // A network that reads the planner's feature scores the same rows, one number more each.
    let wide = GoalNet::new(candidates::FEATURES, &mut rng::stream(3, 0)).unwrap();
    assert_eq!(wide.inputs(), candidates::FEATURES);
    assert_eq!(
        GoalNet::from_bytes(&wide.to_bytes().unwrap()).unwrap().probs(&features).unwrap(),
        wide.probs(&features).unwrap()
    );
    assert!(GoalNet::new(5, &mut rng::stream(3, 0)).is_err());
}

#[test]
fn an_untrained_goal_searcher_finishes_a_room_and_one_seed_gives_one_run() {
    let s = room();
    let cfg = EvalConfig { envs: 4, cap: 2000, seed: 5, record: None };
    let n = net(1);
    let run = || evaluate(&s, &mut GoalPolicy::new(n.clone(), false), &mut crate::baseline::Still, &cfg).unwrap();
    let a = run();
    assert_eq!(a.successes, 4, "{:?}", a.flow_times);
    assert_eq!(run().flow_times, a.flow_times);
    assert!(a.flow_times.iter().zip(&a.oracle).all(|(f, o)| f >= o));
}

#[test]
fn a_restored_memory_acts_as_the_original() {
    let s = room();
    let n = net(2);
    let mut env = crate::Env::new(&s, 4);
    let mut policy = GoalPolicy::new(n.clone(), false);
    policy.reset(&env);
    let mut r = rng::stream(9, 0);
    let mut actions = vec![0; 2];
    for _ in 0..5 {
        policy.act(&env, &[0, 1], &mut r, &mut actions);
        env.step(&actions).unwrap();
    }
    let memory = policy.memory();
    let mut copy = GoalPolicy::new(n, false);
    copy.reset(&env);
    copy.restore_memory(&memory).unwrap();
    let (mut r2, mut a2) = (r.clone(), actions.clone());
    for _ in 0..10 {
        policy.act(&env, &[0, 1], &mut r, &mut actions);
        copy.act(&env, &[0, 1], &mut r2, &mut a2);
        assert_eq!(actions, a2);
        env.step(&actions).unwrap();
    }
    let bad = crate::baseline::PolicyMemory { goals: vec![None], last: vec![], still: vec![] };
    assert!(copy.restore_memory(&bad).is_err());
}

#[test]
fn a_ppo_step_changes_the_weights_and_one_seed_gives_one_trainer() {
    let cfg = PpoConfig { steps: 1, batch: 64, minibatch: 32, epochs: 2, ..PpoConfig::default() };
    let mut dist = crate::train::Distribution::any_team();
    dist.sides = (12, 14);
    let run = || {
        let mut t = GoalTrainer::new(cfg.clone(), dist.clone(), 7).unwrap();
        let before = t.net().to_bytes().unwrap();
        let u = t.step().unwrap();
        (before, t.net().to_bytes().unwrap(), u)
    };
    let (before, after, u) = run();
    assert_ne!(before, after, "an update moves the weights");
    assert!(u.decisions >= 64 && u.episodes.0 >= 1 && u.global_step > 0, "{u:?}");
    assert!(u.entropy > 0.0 && u.value_loss.is_finite() && u.grad_norm > 0.0, "{u:?}");
    assert_eq!(run().1, after, "the same seed, the same weights");
    let manifest = GoalManifest::of(&GoalTrainer::new(cfg.clone(), dist.clone(), 7).unwrap(), "test", None);
    manifest.check().unwrap();
    let wrong = GoalManifest { features: 3, ..manifest.clone() };
    assert!(wrong.check().unwrap_err().to_string().contains("3 features"));
    assert!(GoalTrainer::new(PpoConfig { batch: 0, ..cfg }, dist, 7).is_err());
}

#[test]
fn a_resumed_trainer_continues_bit_for_bit_and_another_learners_checkpoint_is_refused() {
    let cfg =
        PpoConfig { steps: 1, batch: 48, minibatch: 16, epochs: 2, planner_feature: true, ..PpoConfig::default() };
    let mut dist = crate::train::Distribution::any_team();
    dist.sides = (12, 14);
    let mut whole = GoalTrainer::new(cfg.clone(), dist.clone(), 3).unwrap();
    let mut parts = GoalTrainer::new(cfg, dist, 3).unwrap();
    for _ in 0..3 {
        whole.step().unwrap();
    }
    parts.step().unwrap();
    let files = parts.checkpoint().unwrap();
    drop(parts);
    let mut resumed = GoalTrainer::resume(&files).unwrap();
    for _ in 0..2 {
        resumed.step().unwrap();
    }
    assert_eq!(resumed.global_step(), whole.global_step());
    assert_eq!(resumed.net().to_bytes().unwrap(), whole.net().to_bytes().unwrap(), "the same weights, bit for bit");
    assert_eq!(resumed.checkpoint().unwrap(), whole.checkpoint().unwrap(), "the same streams and moments");

    // A checkpoint of the shared trainer, given to the goal trainer, and the other way round.
    let shared = vec![("shared_trainer.json".to_owned(), b"{}".to_vec())];
    let e = GoalTrainer::resume(&shared).unwrap_err().to_string();
    assert!(e.contains("shared searcher's SAC") && e.contains("goal searcher's PPO"), "{e}");
    let e = crate::train::SharedTrainer::resume(&files).unwrap_err().to_string();
    assert!(e.contains("goal searcher's PPO") && e.contains("shared searcher's SAC"), "{e}");
}

#[test]
fn a_network_that_reads_every_feature_is_offered_lures_step_and_no_other_is() {
    let s = room();
    let env = crate::Env::new(&s, 1);
    let coop = s.cooperative();
    let mut lure = crate::baseline::Frontier::luring();
    lure.reset(&env);
    let mut planned = vec![0; env.roles().len()];
    lure.act(&env, &coop, &mut rng::stream(0, 0), &mut planned);
    let situation = candidates::Situation::new(&env, true);
    let c = situation.candidates(&env, 0, &[None, None], 0, Some(planned[0]));
    let offered: Vec<_> = c.iter().filter(|c| c.features[candidates::PLANNER] == 1.0).collect();
    assert_eq!(offered.len(), 1);
    assert_eq!(offered[0].kind, Kind::Planner(planned[0]));
    assert_eq!(offered[0].features[candidates::LURE_STEP], 1.0, "lure's step is lure's");
    assert!(situation.candidates(&env, 0, &[None, None], 0, None).iter().all(|c| !matches!(c.kind, Kind::Planner(_))));
    let shows_planner = |inputs| {
        let mut policy = GoalPolicy::new(Arc::new(GoalNet::new(inputs, &mut rng::stream(2, 0)).unwrap()), false);
        policy.reset(&env);
        let mut out = vec![0; env.roles().len()];
        policy.act(&env, &coop, &mut rng::stream(0, 1), &mut out);
        policy.goal_choice(0).unwrap().candidates.iter().any(|o| o.kind == "planner")
    };
    assert!(shows_planner(candidates::FEATURES));
    assert!(!shows_planner(candidates::LURE_FEATURES) && !shows_planner(candidates::BASE_FEATURES));
}
