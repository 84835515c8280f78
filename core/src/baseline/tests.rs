//! Unit tests of the classical policies on small hand-drawn maps.

use super::*;
use crate::map::Map;
use crate::rng;
use crate::scenario::{EnvConfig, RewardStructure, Role, Scenario, TargetMode};

const C: Role = Role::Cooperative;
const A: Role = Role::Adversary;

/// A 10x10 room with an inner wall and two targets far from the starts.
const ROOMS: &str = "\
############
#1         #
#2         #
#          #
#  ######  #
#       #  #
#       #  #
#  ###  #  #
#    #    B#
#3   #   A #
#    #     #
############
";

fn scenario(text: &str, roles: &[Role], random_transition: f32) -> Scenario {
    let mut env = EnvConfig::paper(RewardStructure::Baseline);
    env.random_transition = random_transition;
    env.episode_length = 100_000;
    Scenario::new("t", Map::parse(text).unwrap(), roles.to_vec(), env, 0).unwrap()
}

/// Steps until every target is found (or `cap`), cooperative agents by `coop`, adversaries by `adv`.
fn flow_time(s: &Scenario, coop: &mut dyn Policy, adv: &mut dyn Policy, seed: u64, cap: u32) -> u32 {
    let mut env = Env::new(s, seed);
    let mut r = rng::stream(seed, 99);
    coop.reset(&env);
    adv.reset(&env);
    let mut actions = vec![0; s.n_agents()];
    while env.info().t < cap {
        coop.act(&env, &s.cooperative(), &mut r, &mut actions);
        adv.act(&env, &s.adversaries(), &mut r, &mut actions);
        if env.step(&actions).unwrap().terminated {
            return env.info().t;
        }
    }
    cap
}

fn mean_flow(name: &str, s: &Scenario, seeds: std::ops::Range<u64>) -> f64 {
    let n = seeds.end - seeds.start;
    let total: u32 = seeds.map(|seed| flow_time(s, &mut *by_name(name).unwrap(), &mut Still, seed, 5000)).sum();
    total as f64 / n as f64
}

#[test]
fn factory_knows_every_name() {
    for name in NAMES {
        assert_eq!(by_name(name).unwrap().name(), name);
    }
    assert!(by_name("oracle").is_none());
}

#[test]
fn planners_find_targets_quickly_and_beat_random() {
    let mut s = scenario(ROOMS, &[C, C, A], 0.1);
    s.env.targets = TargetMode::Random;
    let random = mean_flow("random", &s, 0..10);
    let nearest = mean_flow("nearest", &s, 0..10);
    let frontier = mean_flow("frontier", &s, 0..10);
    // The room has 84 free cells; a planner covers it in a few hundred steps at worst.
    assert!(nearest < 200.0 && frontier < 200.0, "nearest {nearest}, frontier {frontier}");
    assert!(nearest < random && frontier < random, "random {random}, nearest {nearest}, frontier {frontier}");
}

#[test]
fn nearest_unvisited_sweeps_a_corridor_without_waste() {
    // One agent, no noise: it walks straight to the far end, so it finds A in 8 steps.
    let s = scenario("###########\n#1       A#\n###########\n", &[C], 0.0);
    assert_eq!(flow_time(&s, &mut NearestUnvisited::default(), &mut Still, 0, 100), 8);
    assert_eq!(flow_time(&s, &mut Frontier::default(), &mut Still, 0, 100), 8);
}

#[test]
fn frontier_agents_split_up() {
    // Two agents in the middle of a corridor with targets at both ends: coordinated, each goes its
    // own way (4 steps each); one agent alone would need 4 + 9 = 13.
    let s = scenario("############\n#A   12   B#\n############\n", &[C, C], 0.0);
    assert_eq!(flow_time(&s, &mut Frontier::default(), &mut Still, 0, 100), 4);
}

#[test]
fn agents_beside_each_other_do_not_deadlock() {
    // Side by side in a corridor, agent 2's nearest unvisited cell (first in BFS order) is agent 1's
    // side. Planning on the bare terrain they push at each other for ever (264 steps here before
    // the stuck guard's random moves sorted it out); planning around the neighbour, each takes
    // its own side: 3 steps.
    let s = scenario("##########\n#A  12  B#\n##########\n", &[C, C], 0.0);
    assert_eq!(flow_time(&s, &mut NearestUnvisited::default(), &mut Still, 0, 1000), 3);
}

#[test]
fn shadow_stays_close_to_a_cooperative_agent() {
    let mut s = scenario(ROOMS, &[C, C, A], 0.0);
    s.env.stop_when_found = false;
    let mut env = Env::new(&s, 3);
    let (mut coop, mut shadow) = (Random, Shadow);
    let mut r = rng::stream(3, 0);
    let mut actions = vec![0; 3];
    let mut close = 0;
    for t in 0..300 {
        coop.act(&env, &[0, 1], &mut r, &mut actions);
        shadow.act(&env, &[2], &mut r, &mut actions);
        env.step(&actions).unwrap();
        let p = env.positions();
        let d = p[2].manhattan(p[0]).min(p[2].manhattan(p[1]));
        if t >= 30 && d <= 2 {
            close += 1;
        }
    }
    // After catching up (the start is 7 rows away) it is within two cells nearly all the time.
    assert!(close >= 250, "{close} of 270 steps close");
}

#[test]
fn still_adversary_does_not_move() {
    let s = scenario(ROOMS, &[C, C, A], 0.0);
    let mut env = Env::new(&s, 0);
    let start = env.positions()[2];
    let mut r = rng::stream(0, 0);
    let mut actions = vec![0; 3];
    for _ in 0..50 {
        Random.act(&env, &[0, 1], &mut r, &mut actions);
        Still.act(&env, &[2], &mut r, &mut actions);
        env.step(&actions).unwrap();
        assert_eq!(env.positions()[2], start);
    }
}

#[test]
fn a_falsified_visit_misleads_nearest_but_not_the_trusting_variant() {
    use crate::env::{DOWN, LEFT, RIGHT, UP};
    // The adversary (2) steps left from (1,3) to (1,2) and claims both cells as visited; agent 1 at
    // (1,4) hears it (radius 3). Left and right of agent 1 are equally near; the tie goes left.
    let map = Map::parse("#########\n#  21   #\n#A#######\n#########\n").unwrap();
    let first_move = |falsify: bool, policy: &mut dyn Policy| {
        let mut cfg = EnvConfig::paper(RewardStructure::Coverage);
        cfg.random_transition = 0.0;
        cfg.comm_radius = Some(3);
        cfg.falsify = falsify;
        cfg.roles_known = true;
        let s = Scenario::new("t", map.clone(), vec![C, A], cfg, 0).unwrap();
        let mut env = crate::Env::new(&s, 0);
        env.step(&[UP, LEFT]).unwrap();
        policy.reset(&env);
        let mut out = [DOWN; 2];
        policy.act(&env, &[0], &mut <rng::Rng as rand::SeedableRng>::seed_from_u64(0), &mut out);
        out[0]
    };
    assert_eq!(first_move(false, &mut NearestUnvisited::default()), LEFT, "nothing claimed: the tie goes left");
    assert_eq!(first_move(true, &mut NearestUnvisited::default()), RIGHT, "told (1,3) is visited, it turns away");
    assert_eq!(first_move(true, &mut NearestUnvisited::trusting()), LEFT, "an adversary's claim is not trusted");
}

/// The actions policy `name` takes in steps `saved_at..saved_at + 30` of an episode on `s`; with
/// `round_trip`, the environment, the policy and its stream are saved at `saved_at` and new ones
/// restored from what was saved play on.
fn actions_after(s: &Scenario, name: &str, saved_at: usize, round_trip: bool) -> Vec<Vec<Action>> {
    use crate::env::RngState;
    let agents = s.cooperative();
    let (mut env, mut policy, mut r) = (Env::new(s, 4), by_name(name).unwrap(), rng::stream(4, 1));
    policy.reset(&env);
    let mut actions = vec![0; s.n_agents()];
    let mut taken = Vec::new();
    for t in 0..saved_at + 30 {
        if round_trip && t == saved_at {
            let (snapshot, memory, stream) = (env.snapshot(), policy.memory(), RngState::of(&r));
            env = Env::new(s, 99);
            env.restore(&snapshot).unwrap();
            policy = by_name(name).unwrap();
            policy.reset(&env);
            policy.restore_memory(&memory).unwrap();
            r = stream.restore();
        }
        policy.act(&env, &agents, &mut r, &mut actions);
        if t >= saved_at {
            taken.push(actions.clone());
        }
        if env.step(&actions).unwrap().terminated {
            env.reset(None);
            policy.reset(&env);
        }
    }
    taken
}

#[test]
fn a_policy_restored_from_its_memory_acts_on_as_the_original() {
    // Random transitions throw agents off their paths and against walls, so goals kept from before
    // differ from fresh ones and the deadlock guard has a history; every step is a saving point.
    let s = scenario(ROOMS, &[C, C, C], 0.3);
    for name in NAMES {
        for saved_at in 0..120 {
            assert_eq!(
                actions_after(&s, name, saved_at, true),
                actions_after(&s, name, saved_at, false),
                "{name}, {saved_at}"
            );
        }
    }
}

#[test]
fn a_memory_another_policy_saved_is_refused() {
    let env = Env::new(&scenario(ROOMS, &[C, C, A], 0.0), 0);
    let mut nearest = NearestUnvisited::default();
    nearest.reset(&env);
    let saved = nearest.memory();
    assert_eq!(saved.goals.len(), 3);
    assert!(Frontier::default().restore_memory(&saved).is_err(), "frontier keeps no goals");
    assert!(Shadow.restore_memory(&saved).is_err(), "shadow remembers nothing");
    assert!(Shadow.restore_memory(&PolicyMemory::default()).is_ok());
    let uneven = PolicyMemory { still: vec![0; 2], ..saved };
    assert!(NearestUnvisited::default().restore_memory(&uneven).is_err());
}

#[test]
fn a_trap_holding_the_door_slows_frontier_more_than_a_shadow() {
    // Two searchers and the adversary start in the left room, the adversary beside the door; both
    // targets lie behind it.
    const DOOR: &str = "\
###########
#1   #    #
#    #    #
#   3     #
#    #  A #
#2   #   B#
###########
";
    let s = scenario(DOOR, &[C, C, A], 0.1);
    let mean = |adv: &str| -> f64 {
        let runs: Vec<u32> = (0..16)
            .map(|seed| flow_time(&s, &mut Frontier::default(), &mut *by_name(adv).unwrap(), seed, 5000))
            .collect();
        f64::from(runs.iter().sum::<u32>()) / runs.len() as f64
    };
    let (shadow, trap) = (mean("shadow"), mean("trap"));
    assert!(trap > 1.3 * shadow, "trap {trap:.1} against shadow {shadow:.1}");
}

/// Agent 0's action from `lure_move` on `text` (agent 0 a searcher, agent 1 an adversary) with
/// `frontier` as its frontier.
fn lure_action(text: &str, frontier: &[crate::map::Pos]) -> Option<Action> {
    let s = scenario(text, &[C, A], 0.1);
    super::lure::lure_move(&Env::new(&s, 0), 0, frontier)
}

#[test]
fn a_searcher_cut_off_presses_into_the_blocker_or_draws_it_onto_a_junction() {
    use crate::env::{RIGHT, UP};
    use crate::map::Pos;
    // In a dead end there is nowhere to draw the blocker to: press, and each stray back moves the
    // pair one cell on.
    assert_eq!(lure_action("#########\n#12     #\n#########\n", &[Pos::new(1, 7)]), Some(RIGHT));
    // A junction one step behind, five corridor cells ahead: stepping up draws the blocker onto
    // the junction, where one stray aside (1 in 40 steps at these settings) lets the searcher by,
    // against five strays back (200 steps) pressing.
    let behind = "#########\n## ######\n# 12    #\n#########\n";
    assert_eq!(lure_action(behind, &[Pos::new(2, 7)]), Some(UP));
    // The blocker already on a junction: press.
    let on_junction = "##########\n#### #####\n#  12    #\n##########\n";
    assert_eq!(lure_action(on_junction, &[Pos::new(2, 8)]), Some(RIGHT));
    // Nobody beside: nothing to get past.
    assert_eq!(lure_action("#########\n#1  2   #\n#########\n", &[Pos::new(1, 7)]), None);
    // Without random transitions no blocker ever strays.
    let mut still = scenario("#########\n#12     #\n#########\n", &[C, A], 0.0);
    still.env.random_transition = 0.0;
    assert_eq!(super::lure::lure_move(&Env::new(&still, 0), 0, &[Pos::new(1, 7)]), None);
}

#[test]
fn luring_gets_one_searcher_past_a_shadow_in_mazes_where_frontier_is_held() {
    use crate::map::{Family, GenerateConfig, generate};
    // One searcher and a shadow beside it in generated mazes: frontier walks at random when the
    // shadow cuts it off, and the shadow follows it into dead ends it cannot leave.
    let cfg = GenerateConfig { rows: 14, cols: 14, agents: 2, targets: 2, bars: 0, family: Family::Maze };
    let (mut frontier, mut lure) = (0, 0);
    for k in 0..6 {
        let map = generate(&cfg, &mut rng::stream(5, k)).unwrap();
        let mut env = EnvConfig::paper(RewardStructure::Baseline);
        env.targets = TargetMode::Random;
        env.episode_length = 100_000;
        let s = Scenario::new("maze", map, vec![C, A], env, 0).unwrap();
        for seed in 0..4 {
            frontier += u32::from(flow_time(&s, &mut Frontier::default(), &mut Shadow, seed, 3000) < 3000);
            lure += u32::from(flow_time(&s, &mut Frontier::luring(), &mut Shadow, seed, 3000) < 3000);
        }
    }
    // Measured: lure 23, frontier 4.
    assert!(lure >= 20 && lure >= frontier + 12, "finished of 24: lure {lure}, frontier {frontier}");
}

#[test]
fn every_planner_is_offered_to_a_side_and_every_offered_name_plays() {
    for name in NAMES {
        assert!(SEARCHERS.contains(&name) || ADVERSARIES.contains(&name), "`{name}` is offered to neither side");
    }
    for name in SEARCHERS.iter().chain(&ADVERSARIES) {
        assert!(by_name(name).is_some(), "`{name}` is offered but names no policy");
    }
}
