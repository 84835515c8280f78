//! Training-loop tests: one seed gives one run, an interrupted run resumes bit for bit, exported
//! policies load only into scenarios they fit.

use super::*;
use crate::baseline::Policy as _;
use crate::map::Map;
use crate::scenario::{ObsMode, RewardStructure, Role, Scenario};

const ROOM: &str = "#######\n#  A  #\n#     #\n#     #\n#1 2 3#\n#######\n";

fn tiny() -> TrainConfig {
    let mut cfg = TrainConfig::quick();
    cfg.n_envs = 2;
    cfg.total_steps = 300;
    cfg.steps_per_update = 40;
    cfg.coop_updates = 3;
    cfg.adv_updates = 2;
    cfg.sac.batch_size = 32;
    cfg.sac.buffer_size = 500;
    cfg
}

fn scenario() -> Scenario {
    let map = Map::parse(ROOM).unwrap();
    let mut s = Scenario::paper("room", map, 1, RewardStructure::Coverage).unwrap();
    s.env.episode_length = 60;
    s
}

fn run(trainer: &mut Trainer, steps: u64) {
    while trainer.global_step() < steps {
        trainer.step().unwrap();
    }
}

/// Every weight of both teams (targets included), by name, as raw bits.
fn weights(t: &Trainer) -> Vec<(String, Vec<u32>)> {
    let mut out = Vec::new();
    for (team, tag) in [(t.coop(), "coop"), (t.adversary().unwrap(), "adversary")] {
        for (name, var) in team.named_vars() {
            let v: Vec<f32> = var.as_tensor().flatten_all().unwrap().to_vec1().unwrap();
            out.push((format!("{tag}.{name}"), v.into_iter().map(f32::to_bits).collect()));
        }
    }
    out
}

fn assert_same(a: &[(String, Vec<u32>)], b: &[(String, Vec<u32>)]) {
    assert_eq!(a.len(), b.len());
    for ((na, va), (_, vb)) in a.iter().zip(b) {
        assert!(va == vb, "tensor {na} differs");
    }
}

#[test]
fn same_seed_same_weights_bit_for_bit() {
    let mut a = Trainer::new(tiny(), scenario(), 4).unwrap();
    let mut b = Trainer::new(tiny(), scenario(), 4).unwrap();
    run(&mut a, 300);
    run(&mut b, 300);
    assert!(a.n_cycles > 0, "updates ran");
    assert_same(&weights(&a), &weights(&b));
    let mut c = Trainer::new(tiny(), scenario(), 5).unwrap();
    run(&mut c, 300);
    assert!(weights(&a) != weights(&c), "another seed gives other weights");
}

#[test]
fn interrupted_run_resumes_to_the_same_weights() {
    let mut straight = Trainer::new(tiny(), scenario(), 9).unwrap();
    run(&mut straight, 300);
    let mut first = Trainer::new(tiny(), scenario(), 9).unwrap();
    // Stop mid-episode and between update cycles.
    run(&mut first, 137);
    let files = first.checkpoint().unwrap();
    drop(first);
    let mut resumed = Trainer::resume(&files).unwrap();
    assert_eq!(resumed.global_step(), 138);
    run(&mut resumed, 300);
    assert_same(&weights(&straight), &weights(&resumed));
    assert_eq!(straight.head_probs(), resumed.head_probs());
}

#[test]
fn exported_policy_loads_and_refuses_scenarios_it_does_not_fit() {
    let mut t = Trainer::new(tiny(), scenario(), 1).unwrap();
    run(&mut t, 100);
    let (bytes, manifest) = t.export("test").unwrap();
    let s = scenario();
    let mut coop = LearnedPolicy::load(&manifest, &bytes, Role::Cooperative, &s, "p").unwrap();
    let adv = LearnedPolicy::load(&manifest, &bytes, Role::Adversary, &s, "p").unwrap();
    assert_eq!(adv.head(), 0);
    let env = crate::Env::new(&s, 0);
    let mut out = [0u8; 3];
    coop.act(&env, &[0, 1], &mut crate::rng::stream(0, 0), &mut out);
    assert!(out[..2].iter().all(|&a| a < 4));

    let mut local = scenario();
    local.env.observation = ObsMode::Local;
    let err = LearnedPolicy::load(&manifest, &bytes, Role::Cooperative, &local, "p").unwrap_err().to_string();
    assert!(err.contains("observation mode"), "{err}");
    let two = Scenario::paper("two", Map::parse("#####\n#1 A#\n#2  #\n#####\n").unwrap(), 0, RewardStructure::Baseline)
        .unwrap();
    let err = LearnedPolicy::load(&manifest, &bytes, Role::Cooperative, &two, "p").unwrap_err().to_string();
    assert!(err.contains("agent count 3") && err.contains("has 2"), "{err}");
    let err =
        LearnedPolicy::load(&manifest, &bytes[..bytes.len() / 2], Role::Cooperative, &s, "p").unwrap_err().to_string();
    assert!(err.contains("not a readable safetensors"), "{err}");
    let foreign = safetensors::serialize(
        vec![(
            "other".to_string(),
            candle_core::Tensor::zeros(3, candle_core::DType::F32, &candle_core::Device::Cpu).unwrap(),
        )],
        None,
    )
    .unwrap();
    let err = LearnedPolicy::load(&manifest, &foreign, Role::Cooperative, &s, "p").unwrap_err().to_string();
    assert!(err.contains("missing tensor `coop.trunk.weight`"), "{err}");
}

#[test]
fn checkpoint_from_another_version_is_refused() {
    let t = Trainer::new(tiny(), scenario(), 1).unwrap();
    let mut files = t.checkpoint().unwrap();
    let json = String::from_utf8(files[0].1.clone()).unwrap().replacen("\"version\":1", "\"version\":99", 1);
    files[0].1 = json.into_bytes();
    let err = Trainer::resume(&files).unwrap_err().to_string();
    assert!(err.contains("checkpoint version 99"), "{err}");
}

#[test]
fn training_on_several_maps_plays_each_and_resumes_to_the_same_weights() {
    let other = Map::parse("#######\n#A    #\n# ##  #\n#     #\n#1 2 3#\n#######\n").unwrap();
    let mut local = scenario();
    local.env.observation = ObsMode::Local;
    let maps = vec![local.map.clone(), other.clone()];
    let mut straight = Trainer::on_maps(tiny(), local.clone(), maps.clone(), 3).unwrap();
    assert_eq!(straight.venv.env(1).map(), &other, "env 1 plays the second map");
    run(&mut straight, 300);
    let mut first = Trainer::on_maps(tiny(), local, maps, 3).unwrap();
    run(&mut first, 151);
    let mut resumed = Trainer::resume(&first.checkpoint().unwrap()).unwrap();
    assert_eq!(resumed.venv.env(1).map(), &other, "the checkpoint keeps every env's map");
    run(&mut resumed, 300);
    assert_same(&weights(&straight), &weights(&resumed));
    let bad = Map::parse("#####\n#1 A#\n#2 3#\n#####\n").unwrap();
    assert!(Trainer::on_maps(tiny(), scenario(), vec![bad], 0).is_err(), "maps of another size are refused");
}

#[test]
fn the_paper_buffer_keeps_a_million_reference_transitions_under_500_mb() {
    // The reference sizes: 20x20, three agents (one adversary), two targets; S = 153, O = 17.
    let map = Map::parse(include_str!("../../../maps/map_a.txt")).unwrap();
    let scenario = Scenario::paper("map_a", map, 1, RewardStructure::Coverage).unwrap();
    let mut cfg = tiny();
    cfg.total_steps = 2_000;
    cfg.sac.buffer_size = 2_000;
    let mut t = Trainer::new(cfg, scenario, 3).unwrap();
    run(&mut t, 2_000);
    assert_eq!(t.buffer.len(), 2_000);
    assert_eq!(t.buffer.value_width(), 1, "reference states and observations take at most 256 distinct values");
    let per_transition = t.buffer.bytes() / 2_000;
    assert_eq!(per_transition, crate::sac::ReplayBuffer::bytes_per_transition(3, 17, 153, 1));
    assert!(per_transition * 1_000_000 <= 500_000_000, "{per_transition} bytes a transition");
}

/// A small distribution: 12x12 to 14x14 maps, so a few hundred steps finish episodes.
fn small_distribution() -> Distribution {
    Distribution { sides: (12, 14), ..Distribution::any_team() }
}

fn shared_run(seed: u64) -> SharedTrainer {
    shared_run_taught(seed, None)
}

fn shared_run_taught(seed: u64, kickstart: Option<Kickstart>) -> SharedTrainer {
    shared_run_both(seed, kickstart, None)
}

/// A shared trainer, its searcher and its adversary each kickstarted or not.
fn shared_trainer(
    cfg: TrainConfig,
    seed: u64,
    kickstart: Option<Kickstart>,
    adversary: Option<Kickstart>,
) -> SharedTrainer {
    let mut t = SharedTrainer::new(cfg, small_distribution(), seed).unwrap();
    if let Some(k) = kickstart {
        t = t.kickstarted(k).unwrap();
    }
    if let Some(k) = adversary {
        t = t.kickstarted_adversary(k).unwrap();
    }
    t
}

fn shared_run_both(seed: u64, kickstart: Option<Kickstart>, adversary: Option<Kickstart>) -> SharedTrainer {
    // 200 steps per slot: past the longest episode of a 14x14 map, so every slot redraws.
    let cfg = TrainConfig { n_envs: 4, total_steps: 800, ..tiny() };
    let mut t = shared_trainer(cfg, seed, kickstart, adversary);
    while !t.is_done() {
        t.step().unwrap();
    }
    t
}

#[test]
fn the_shared_searcher_trains_the_same_for_one_seed_and_plays_any_team() {
    let (a, b, c) = (shared_run(4), shared_run(4), shared_run(5));
    let (bytes_a, manifest) = a.export("test").unwrap();
    assert_eq!(bytes_a, b.export("test").unwrap().0, "one seed, one run");
    assert_ne!(bytes_a, c.export("test").unwrap().0);
    assert!(a.episodes() >= 4, "episodes ended and were redrawn: {}", a.episodes());
    assert_eq!(manifest.shared.as_ref().unwrap().distribution, small_distribution());
    // The same two networks play 1 to 4 searchers against 0 to 2 adversaries on a map of another size.
    let map = Map::parse("##########\n#1       #\n#   ##   #\n#   #    #\n#      A #\n##########\n").unwrap();
    for (searchers, adversaries, opposition) in [
        (1, 0, crate::experiment::Adversary::None),
        (3, 1, crate::experiment::Adversary::Learned),
        (4, 2, crate::experiment::Adversary::Falsifying),
    ] {
        let s = crate::experiment::scenario("t", &map, searchers, adversaries, opposition).unwrap();
        let policy = crate::experiment::SharedPolicy { manifest: &manifest, weights: &bytes_a, greedy: false };
        let cfg = crate::eval::EvalConfig { envs: 2, cap: 300, seed: 1, record: None };
        let report =
            crate::experiment::play(&s, crate::experiment::Searcher::Learned, opposition, Some(policy), &cfg).unwrap();
        assert_eq!(report.flow_times.len(), 2, "{searchers} searchers");
    }
    // A shared policy refuses only another observation, never another team.
    let mut other = crate::experiment::scenario("t", &map, 2, 0, crate::experiment::Adversary::None).unwrap();
    assert!(manifest.check_fits(&other, Role::Cooperative, "p").is_ok());
    other.env.observation = ObsMode::Memory;
    let e = manifest.check_fits(&other, Role::Cooperative, "p").unwrap_err().to_string();
    assert!(e.contains("observation mode Channels"), "{e}");
    // An adversary trained before adversaries read their pursuit is refused; its searcher plays.
    let adversaries = crate::experiment::scenario("t", &map, 2, 1, crate::experiment::Adversary::Learned).unwrap();
    assert!(manifest.shared.as_ref().unwrap().adversary_pursues);
    assert!(manifest.check_fits(&adversaries, Role::Adversary, "p").is_ok());
    let mut older = manifest.clone();
    older.shared.as_mut().unwrap().adversary_pursues = false;
    let e = older.check_fits(&adversaries, Role::Adversary, "p").unwrap_err().to_string();
    assert!(e.contains("nearest searcher") && e.contains("train it again"), "{e}");
    assert!(older.check_fits(&adversaries, Role::Cooperative, "p").is_ok());
    // A searcher that learned its territory planned round the agents beside it plays only where the
    // scenario plans so too; fitting the scenario to it sets that, and the adversary does not care.
    let mut around = manifest.clone();
    around.shared.as_mut().unwrap().distribution.plan_around = true;
    let e = around.check_fits(&adversaries, Role::Cooperative, "p").unwrap_err().to_string();
    assert!(e.contains("planned round the agents beside it") && e.contains("plan_around false"), "{e}");
    assert!(around.check_fits(&adversaries, Role::Adversary, "p").is_ok());
    let fitted = crate::experiment::fit_policy(&adversaries, &around, "p", Role::Cooperative).unwrap().scenario;
    assert!(fitted.env.plan_around && around.check_fits(&fitted, Role::Cooperative, "p").is_ok());
    let policy = crate::experiment::SharedPolicy { manifest: &around, weights: &bytes_a, greedy: false };
    let cfg = crate::eval::EvalConfig { envs: 1, cap: 50, seed: 1, record: None };
    let learned = crate::experiment::Adversary::Learned;
    let played =
        crate::experiment::play(&adversaries, crate::experiment::Searcher::Learned, learned, Some(policy), &cfg);
    assert!(played.is_ok(), "a grid cell plays it as it learned: {:?}", played.err());
    // An adversary that learned with the trapping adversary's aim plays only where the scenario
    // gives it; fitting the scenario to it sets that, and the searcher does not care.
    let mut trap = manifest.clone();
    trap.shared.as_mut().unwrap().distribution.trap_aim = true;
    let e = trap.check_fits(&adversaries, Role::Adversary, "p").unwrap_err().to_string();
    assert!(e.contains("where the trapping adversary aims") && e.contains("trap_aim false"), "{e}");
    assert!(trap.check_fits(&adversaries, Role::Cooperative, "p").is_ok());
    let fitted = crate::experiment::fit_policy(&adversaries, &trap, "p", Role::Adversary).unwrap().scenario;
    assert!(fitted.env.trap_aim && trap.check_fits(&fitted, Role::Adversary, "p").is_ok());
    let policy = crate::experiment::SharedPolicy { manifest: &trap, weights: &bytes_a, greedy: false };
    let played =
        crate::experiment::play(&adversaries, crate::experiment::Searcher::Learned, learned, Some(policy), &cfg);
    assert!(played.is_ok(), "a grid cell plays its adversary as it learned: {:?}", played.err());
    let shadowed = crate::experiment::play(
        &adversaries,
        crate::experiment::Searcher::Classical("frontier"),
        learned,
        Some(policy),
        &cfg,
    );
    assert!(shadowed.is_ok(), "and against a planner: {:?}", shadowed.err());
    // A shipped policy's short check plays its adversary as it learned too.
    let bytes = PolicyBytes { manifest: &trap, weights: &bytes_a, name: "p" };
    let check = Check::measure(Case::Iv, CheckAdversary::Own, bytes, None);
    assert!(check.is_ok(), "the check: {:?}", check.err());
}

#[test]
fn a_teacher_that_neither_plays_nor_weighs_changes_nothing_and_one_that_does_is_recorded() {
    let idle = Kickstart { teacher: "frontier".into(), weight: 0.0, decay_steps: 800, play_steps: 0, falsified: false };
    let plain = shared_run(4).export("test").unwrap().0;
    assert_eq!(shared_run_taught(4, Some(idle)).export("test").unwrap().0, plain);
    let active =
        Kickstart { teacher: "frontier".into(), weight: 5.0, decay_steps: 1600, play_steps: 400, falsified: true };
    let taught = shared_run_taught(4, Some(active.clone()));
    let (bytes, manifest) = taught.export("test").unwrap();
    assert_ne!(bytes, plain);
    assert_eq!(bytes, shared_run_taught(4, Some(active.clone())).export("test").unwrap().0, "one seed, one run");
    assert_eq!(manifest.shared.unwrap().kickstart, Some(active));
    let wrong = Kickstart { teacher: "shadow".into(), weight: 1.0, decay_steps: 1, play_steps: 0, falsified: false };
    let cfg = TrainConfig { n_envs: 2, total_steps: 10, ..tiny() };
    let e = SharedTrainer::new(cfg.clone(), small_distribution(), 1).unwrap().kickstarted(wrong).unwrap_err();
    assert!(e.to_string().contains("teacher"), "{e}");
    let frontier =
        Kickstart { teacher: "frontier".into(), weight: 1.0, decay_steps: 1, play_steps: 0, falsified: false };
    let e = SharedTrainer::new(cfg, small_distribution(), 1).unwrap().kickstarted_adversary(frontier).unwrap_err();
    assert!(e.to_string().contains("adversary teacher"), "{e}");
}

#[test]
fn a_shadowing_teacher_kickstarts_the_adversary_alone_and_is_recorded() {
    let shadow =
        Kickstart { teacher: "shadow".into(), weight: 5.0, decay_steps: 1600, play_steps: 400, falsified: false };
    let plain = shared_run(4);
    let taught = shared_run_both(4, None, Some(shadow.clone()));
    let (bytes, manifest) = taught.export("test").unwrap();
    assert_ne!(bytes, plain.export("test").unwrap().0);
    let again = shared_run_both(4, None, Some(shadow.clone())).export("test").unwrap().0;
    assert_eq!(bytes, again, "one seed, one run");
    let spec = manifest.shared.unwrap();
    assert_eq!((spec.kickstart, spec.adversary_kickstart), (None, Some(shadow)));
    // The teacher draws from its own stream only: idle, it leaves the run as it was.
    let idle = Kickstart { teacher: "shadow".into(), weight: 0.0, decay_steps: 800, play_steps: 0, falsified: false };
    let idle_run = shared_run_both(4, None, Some(idle)).export("test").unwrap().0;
    assert_eq!(idle_run, plain.export("test").unwrap().0, "a teacher that neither plays nor weighs changes nothing");
}

#[test]
fn an_adversary_whose_episode_ends_at_the_flow_time_trains_otherwise_and_resumes_bit_for_bit() {
    let cfg = TrainConfig { n_envs: 4, total_steps: 800, ..tiny() };
    let run = |stop_at: u64| {
        let mut t = shared_trainer(cfg.clone(), 4, None, None).adversary_ends_at_flow_time().unwrap();
        while t.global_step() < stop_at && !t.is_done() {
            t.step().unwrap();
        }
        t
    };
    let mut whole = run(u64::MAX);
    let (bytes, manifest) = whole.export("test").unwrap();
    assert!(manifest.shared.unwrap().adversary_terminal);
    assert_ne!(bytes, shared_run(4).export("test").unwrap().0, "the adversary's targets changed");
    let mut resumed = SharedTrainer::resume(&run(300).checkpoint().unwrap()).unwrap();
    while !resumed.is_done() {
        resumed.step().unwrap();
    }
    assert_eq!(resumed.export("test").unwrap().0, bytes);
    assert!(whole.step().is_ok() && whole.adversary_ends_at_flow_time().is_err(), "only before training");
}

#[test]
fn a_shared_run_resumed_from_a_checkpoint_ends_bit_for_bit_as_one_that_never_stopped() {
    let active =
        Kickstart { teacher: "frontier".into(), weight: 5.0, decay_steps: 1600, play_steps: 400, falsified: false };
    let shadow = Kickstart { teacher: "shadow".into(), ..active.clone() };
    for (kickstart, adversary) in [(None, None), (Some(active.clone()), None), (Some(active), Some(shadow))] {
        let whole = shared_run_both(4, kickstart.clone(), adversary.clone()).export("test").unwrap().0;
        let cfg = TrainConfig { n_envs: 4, total_steps: 800, ..tiny() };
        let mut t = shared_trainer(cfg, 4, kickstart.clone(), adversary.clone());
        // Stopped mid-episode and between update cycles (every 40 steps).
        while t.global_step() < 300 {
            t.step().unwrap();
        }
        let files = t.checkpoint().unwrap();
        drop(t);
        let mut resumed = SharedTrainer::resume(&files).unwrap();
        assert_eq!(resumed.global_step(), 300);
        while !resumed.is_done() {
            resumed.step().unwrap();
        }
        assert_eq!(resumed.export("test").unwrap().0, whole, "kickstart {kickstart:?}, adversary {adversary:?}");
    }
    let files = shared_run(1).checkpoint().unwrap();
    let without_searcher: Vec<_> = files.iter().filter(|(n, _)| n != "searcher.safetensors").cloned().collect();
    let e = SharedTrainer::resume(&without_searcher).unwrap_err().to_string();
    assert!(e.contains("searcher.safetensors"), "{e}");
}

#[test]
fn weights_are_checked_against_their_manifest_without_a_scenario() {
    let mut t = Trainer::new(tiny(), scenario(), 1).unwrap();
    run(&mut t, 100);
    let (bytes, manifest) = t.export("test").unwrap();
    manifest.check_weights(&bytes, "p").unwrap();
    let err = manifest.check_weights(&bytes[..bytes.len() / 2], "p").unwrap_err().to_string();
    assert!(err.contains("policy `p`") && err.contains("safetensors"), "{err}");
    // A manifest of two searchers and no adversary does not describe these weights' shapes.
    let mut two = scenario();
    two.roles = vec![Role::Cooperative; 3];
    let (other, other_manifest) = Trainer::new(tiny(), two, 1).unwrap().export("test").unwrap();
    assert!(other_manifest.check_weights(&bytes, "q").is_err(), "another team's weights pass");
    other_manifest.check_weights(&other, "q").unwrap();
}

#[test]
fn a_learned_policy_shows_the_probabilities_it_draws_from() {
    let mut t = Trainer::new(tiny(), scenario(), 1).unwrap();
    run(&mut t, 100);
    let (bytes, manifest) = t.export("test").unwrap();
    let s = scenario();
    let coop = LearnedPolicy::load(&manifest, &bytes, Role::Cooperative, &s, "p").unwrap();
    let env = crate::Env::new(&s, 0);
    for agent in [0, 1] {
        let p = coop.action_probs(&env, agent).unwrap();
        assert_eq!(p.len(), 4);
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-5 && p.iter().all(|&v| v >= 0.0), "{p:?}");
    }
    assert!(coop.action_probs(&env, 2).is_none(), "agent 3 is the adversary, not this team's");
    assert!(crate::baseline::by_name("frontier").unwrap().action_probs(&env, 0).is_none());
}

#[test]
fn a_checkpoint_edited_to_name_an_unknown_teacher_is_refused_with_the_reason() {
    let frontier =
        Kickstart { teacher: "frontier".into(), weight: 1.0, decay_steps: 1600, play_steps: 0, falsified: false };
    let trap = Kickstart { teacher: "trap".into(), ..frontier.clone() };
    let cfg = TrainConfig { n_envs: 2, total_steps: 800, ..tiny() };
    let mut t = shared_trainer(cfg, 3, Some(frontier), Some(trap));
    for _ in 0..20 {
        t.step().unwrap();
    }
    let files = t.checkpoint().unwrap();
    for (from, to, side) in [("\"frontier\"", "\"frontlier\"", "searcher"), ("\"trap\"", "\"trapp\"", "adversary")] {
        let edited: Vec<(String, Vec<u8>)> = files
            .iter()
            .map(|(name, bytes)| {
                let bytes = if name == "shared_trainer.json" {
                    let text = String::from_utf8(bytes.clone()).unwrap();
                    assert!(text.contains(from), "the checkpoint names its {side}'s teacher");
                    text.replace(from, to).into_bytes()
                } else {
                    bytes.clone()
                };
                (name.clone(), bytes)
            })
            .collect();
        let e = SharedTrainer::resume(&edited).unwrap_err().to_string();
        assert!(e.contains(&format!("the {side}'s kickstart")) && e.contains(&format!("unknown teacher {to}")), "{e}");
    }
    SharedTrainer::resume(&files).unwrap();
}

#[test]
fn a_searcher_step_cost_changes_what_it_learns_is_recorded_and_resumes_bit_for_bit() {
    let cfg = TrainConfig { n_envs: 4, total_steps: 800, ..tiny() };
    let run = |cost: Option<f32>, stop: Option<u64>| {
        let mut t = shared_trainer(cfg.clone(), 6, None, None);
        if let Some(c) = cost {
            t = t.searcher_step_cost(c).unwrap();
        }
        while !t.is_done() && stop.is_none_or(|s| t.global_step() < s) {
            t.step().unwrap();
        }
        t
    };
    let plain = run(None, None).export("test").unwrap();
    let (costly, manifest) = run(Some(0.05), None).export("test").unwrap();
    assert_ne!(plain.0, costly, "the cost and the terminal flow time reach the searcher's updates");
    assert_eq!(manifest.shared.unwrap().searcher_step_cost, 0.05);
    let mut resumed = SharedTrainer::resume(&run(Some(0.05), Some(300)).checkpoint().unwrap()).unwrap();
    while !resumed.is_done() {
        resumed.step().unwrap();
    }
    assert_eq!(resumed.export("test").unwrap().0, costly, "the checkpoint carries the cost");
    let refused = shared_trainer(cfg, 6, None, None).searcher_step_cost(-1.0).unwrap_err().to_string();
    assert!(refused.contains("searcher step cost"), "{refused}");
}
