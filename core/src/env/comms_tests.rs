//! Hand-computed cases of communication within a radius: the range rule with walls, relaying
//! through a chain, a falsified entry, and no radius behaving exactly as the shared knowledge.

use super::comms::{in_range, linked};
use super::*;
use crate::scenario::ObsMode;

const C: Role = Role::Cooperative;
const A: Role = Role::Adversary;

fn scenario(text: &str, roles: &[Role], radius: Option<u16>) -> Scenario {
    let map = Map::parse(text).unwrap();
    let mut env = EnvConfig::paper(RewardStructure::Coverage);
    env.random_transition = 0.0;
    env.comm_radius = radius;
    Scenario::new("t", map, roles.to_vec(), env, 0).unwrap()
}

#[test]
fn range_is_chebyshev_and_a_line_of_wall_blocks_it() {
    // Column 4 is wall from top to bottom; column 4 of the lower map has a gap in row 2.
    let walled = Map::parse("#########\n#1  #  2#\n#A  #   #\n#########\n").unwrap();
    let gap = Map::parse("#########\n#1  #  2#\n#A      #\n#########\n").unwrap();
    let (a, b) = (Pos::new(1, 1), Pos::new(1, 7));
    assert!(in_range(&gap, a, b, 6) && in_range(&gap, b, a, 6), "6 columns apart, a gap in the wall");
    assert!(!in_range(&gap, a, b, 5), "Chebyshev distance 6 is beyond radius 5");
    assert!(!in_range(&walled, a, b, 6) && !in_range(&walled, b, a, 6), "the wall column stops both rectangles");
    assert!(in_range(&walled, a, Pos::new(2, 3), 6), "on a's side of the wall");
    assert!(linked(&walled, a, b, None), "no radius: everyone hears everyone");
    assert!(!linked(&walled, a, b, Some(6)));
    // Diagonal: 2 rows and 2 columns away is Chebyshev 2.
    assert!(in_range(&gap, a, Pos::new(2, 3), 2) && !in_range(&gap, a, Pos::new(2, 3), 1));
}

#[test]
fn a_line_of_wall_counts_only_across_the_radius_square() {
    // Row 2 is wall across columns 1..=5 but open at column 7: from (1,2) with radius 3 the row's
    // stretch is columns 0..=5, all wall, so (3,2) is out of range; from (1,5) the stretch reaches
    // column 8 and the opening, so (3,5) is in range. The rule is not symmetric in general: links
    // need both directions.
    let map = Map::parse("#########\n#1      #\n####### #\n#A      #\n#########\n").unwrap();
    assert!(!in_range(&map, Pos::new(1, 2), Pos::new(3, 2), 3));
    assert!(in_range(&map, Pos::new(1, 5), Pos::new(3, 5), 3));
}

#[test]
fn knowledge_relays_through_a_chain_of_teammates() {
    // Agents 2 apart on a corridor with radius 2: 1-2 and 2-3 hear each other, 1 and 3 do not.
    const CORRIDOR: &str = "###########\n#1 2 3   A#\n###########\n";
    let mut env = Env::new(&scenario(CORRIDOR, &[C, C, C], Some(2)), 0);
    assert_eq!(env.links(), vec![(0, 1), (1, 2)]);
    let copies = env.copies().unwrap();
    for i in 0..3 {
        for cell in [Pos::new(1, 1), Pos::new(1, 3), Pos::new(1, 5)] {
            assert!(copies.told(i).memory.is_visited(cell), "agent {i} was told of {cell:?} through the chain");
        }
    }
    // All step right, still 2 apart: agent 1 hears of (1,6) through agent 2.
    env.step(&[RIGHT, RIGHT, RIGHT]).unwrap();
    assert!(env.believes_visited(0, Pos::new(1, 6), false), "relayed through agent 2");
    // Agent 3 walks on while the others step back: 4 cells from agent 2, out of range.
    env.step(&[LEFT, LEFT, RIGHT]).unwrap();
    assert_eq!(env.links(), vec![(0, 1)]);
    let copies = env.copies().unwrap();
    assert!(copies.told(2).memory.is_visited(Pos::new(1, 7)));
    assert!(!copies.told(0).memory.is_visited(Pos::new(1, 7)), "agent 1 is out of touch with agent 3");
    // Radius 0: everyone on its own.
    let alone = Env::new(&scenario(CORRIDOR, &[C, C, C], Some(0)), 0);
    assert!(alone.links().is_empty());
    assert!(!alone.copies().unwrap().told(0).memory.is_visited(Pos::new(1, 3)));
}

#[test]
fn a_falsifying_adversary_plants_false_visits_that_the_trusting_copy_keeps_out() {
    let text = "########\n#1 3  A#\n#      #\n#2     #\n########\n";
    let mut s = scenario(text, &[C, C, A], Some(3));
    s.env.falsify = true;
    s.env.roles_known = true;
    let mut env = Env::new(&s, 0);
    // The adversary (1,3) walks right along row 1; agent 1 at (1,1) stays in its range.
    env.step(&[UP, UP, RIGHT]).unwrap();
    let claims = env.false_claims(0);
    assert_eq!(claims.cells, vec![Pos::new(1, 3), Pos::new(1, 4)], "the adversary's cells, claimed as visited");
    assert!(env.believes_visited(0, Pos::new(1, 4), false), "told");
    assert!(!env.believes_visited(0, Pos::new(1, 4), true), "not trusted: the sender is known to be an adversary");
    assert!(env.believes_visited(0, Pos::new(3, 1), true), "a teammate's report is trusted");
    assert_eq!(env.false_claims(1).cells, claims.cells, "relayed to the teammate in range");
    assert!(env.false_claims(2).cells.is_empty(), "an adversary holds no false claims of its own");
    // With roles unknown only an agent's own experience is trusted.
    s.env.roles_known = false;
    let mut env = Env::new(&s, 0);
    env.step(&[UP, UP, RIGHT]).unwrap();
    assert!(!env.believes_visited(0, Pos::new(3, 1), true) && env.believes_visited(0, Pos::new(3, 1), false));
}

#[test]
fn a_spoofed_target_reaches_only_the_agents_in_range() {
    // The adversary stands next to target A; agent 1 is near, agent 2 far beyond radius 2.
    let text = "##########\n# 13A    #\n#        #\n#       2#\n##########\n";
    let s = scenario(text, &[C, C, A], Some(2));
    let mut env = Env::new(&s, 0);
    env.step(&[UP, UP, RIGHT]).unwrap();
    assert_eq!(env.info().newly_spoofed, 1);
    assert_eq!(env.board_of(0), &[true], "agent 1 heard the false report");
    assert_eq!(env.board_of(1), &[false], "agent 2 is out of range");
    assert_eq!(env.false_claims(0).targets, vec![0]);
}

/// Positions and observations over a few episodes of random actions.
fn trajectory(s: &Scenario, seed: u64) -> (u64, Vec<f32>) {
    use rand::{Rng as _, SeedableRng};
    let mut env = Env::new(s, seed);
    let mut rng = crate::rng::Rng::seed_from_u64(seed);
    let mut hash = TraceHash::new();
    let mut seen = Vec::new();
    for _ in 0..3 {
        env.reset(None);
        while !env.is_over() {
            let actions: Vec<Action> = (0..s.n_agents()).map(|_| rng.random_range(0..4)).collect();
            let step = env.step(&actions).unwrap();
            seen.extend_from_slice(step.observations);
            seen.extend(env.state());
            hash.record(env.positions());
        }
    }
    (hash.value(), seen)
}

#[test]
fn a_radius_that_covers_the_map_plays_exactly_as_no_radius() {
    let text = "##########\n#1   #  A#\n#  #    B#\n# 2 ## 3 #\n#        #\n##########\n";
    for mode in [ObsMode::Reference, ObsMode::Local, ObsMode::Memory] {
        let mut shared = scenario(text, &[C, C, A], None);
        shared.env.observation = mode;
        shared.env.episode_length = 60;
        shared.env.random_transition = 0.1;
        let mut copies = shared.clone();
        copies.env.comm_radius = Some(20);
        let (a, b) = (trajectory(&shared, 7), trajectory(&copies, 7));
        assert!(a == b, "{mode:?}: the copies changed the trajectory or an observation");
    }
}

#[test]
fn a_restored_environment_keeps_every_copy() {
    let text = "##########\n#1   #  A#\n#  #    B#\n# 2 ## 3 #\n#        #\n##########\n";
    let mut s = scenario(text, &[C, C, A], Some(2));
    s.env.falsify = true;
    s.env.observation = ObsMode::Memory;
    let mut a = Env::new(&s, 3);
    for k in 0..9u8 {
        a.step(&[k % 4, (k + 1) % 4, (k + 2) % 4]).unwrap();
    }
    let snap = a.snapshot();
    let mut b = Env::new(&s, 8);
    b.restore(&snap).unwrap();
    assert_eq!(a.links(), b.links());
    for k in 0..30u8 {
        let actions = [(k * 3) % 4, (k + 2) % 4, k % 4];
        let (oa, ob) =
            (a.step(&actions).unwrap().observations.to_vec(), b.step(&actions).unwrap().observations.to_vec());
        assert_eq!(oa, ob, "step {k}");
        assert_eq!(a.false_claims(0), b.false_claims(0));
    }
    let plain = Env::new(&scenario(text, &[C, C, A], None), 0);
    assert!(plain.clone().restore(&snap).is_err(), "copies do not restore into an environment without them");
}
