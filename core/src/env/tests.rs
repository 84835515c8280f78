//! Unit tests of the environment on tiny hand-drawn maps.

use super::*;
use crate::scenario::ObsMode;

fn scenario(text: &str, roles: &[Role], reward: RewardStructure) -> Scenario {
    let map = Map::parse(text).unwrap();
    let mut env = EnvConfig::paper(reward);
    env.random_transition = 0.0;
    Scenario::new("t", map, roles.to_vec(), env, 0).unwrap()
}

const ROOM: &str = "######\n#1  A#\n#    #\n#2  3#\n######\n";
const C: Role = Role::Cooperative;
const A: Role = Role::Adversary;

#[test]
fn reference_observation_layout() {
    let s = scenario(ROOM, &[C, C, A], RewardStructure::Baseline);
    let env = Env::new(&s, 0);
    assert_eq!(env.obs_dim(), 4 + 5 + 1 + 2 + 4);
    let o = &env.observations()[..env.obs_dim()];
    // Agent 1 at (1,1): walls to the W and N only (independent bits, E,S,W,N order).
    assert_eq!(&o[..4], &[0.0, 0.0, 1.0, 1.0]);
    assert_eq!(o[9], 0.0, "board");
    assert_eq!(&o[10..12], &[1.0 / 5.0, 1.0 / 6.0]);
    // Agent 2 at (3,1): offset (2,0)/3; agent 3 at (3,4): offset (2,3)/3.
    assert_eq!(&o[12..16], &[2.0 / 3.0, 0.0, 2.0 / 3.0, 1.0]);
    assert_eq!(env.state_dim(), (4 + 5 + 1 + 5 + 6) * 3);
    let state = env.state();
    assert_eq!(state.iter().sum::<f32>(), 2.0 + 2.0 + 2.0 + 6.0, "wall bits (2+2+2) and 6 one-hots");
}

#[test]
fn cooperative_agent_finds_target_and_terminates() {
    let s = scenario(ROOM, &[C, C, A], RewardStructure::Baseline);
    let mut env = Env::new(&s, 0);
    let mut last = None;
    for _ in 0..3 {
        let step = env.step(&[RIGHT, UP, LEFT]).unwrap();
        last = Some((step.terminated, step.rewards.to_vec(), step.info.clone()));
    }
    let (terminated, rewards, info) = last.unwrap();
    assert!(terminated);
    assert_eq!(info.all_found_at, Some(3));
    assert!((rewards[0] - 19.9).abs() < 1e-5, "{rewards:?}");
    assert!(env.step(&[0, 0, 0]).is_err(), "stepping a finished episode is an error");
}

#[test]
fn adversary_spoofs_but_does_not_find() {
    let s = scenario(ROOM, &[C, C, A], RewardStructure::Baseline);
    let mut env = Env::new(&s, 0);
    env.step(&[DOWN, RIGHT, UP]).unwrap();
    let step = env.step(&[DOWN, RIGHT, UP]).unwrap();
    assert_eq!(step.info.newly_spoofed, 1);
    assert!(!step.terminated);
    assert_eq!(env.board(), &[true]);
    assert_eq!(env.found_at(), &[None]);
}

#[test]
fn coverage_rewards_count_new_and_redundant_cells() {
    let s = scenario(ROOM, &[C, C, A], RewardStructure::Coverage);
    let mut env = Env::new(&s, 0);
    // Both cooperative agents enter new cells: Eq. 5 gives 2, Eq. 6 gives 0.
    let step = env.step(&[RIGHT, RIGHT, LEFT]).unwrap();
    assert_eq!((step.info.coop_reward, step.info.adv_reward), (2.0, 0.0));
    // Both step back onto visited cells: 0 and 2.
    let step = env.step(&[LEFT, LEFT, LEFT]).unwrap();
    assert_eq!((step.info.coop_reward, step.info.adv_reward), (0.0, 2.0));
}

#[test]
fn truncation_is_separate_from_termination() {
    let mut s = scenario(ROOM, &[C, C, A], RewardStructure::Baseline);
    s.env.episode_length = 2;
    let mut env = Env::new(&s, 0);
    assert!(!env.step(&[LEFT, LEFT, LEFT]).unwrap().truncated);
    let step = env.step(&[LEFT, LEFT, LEFT]).unwrap();
    assert!(step.truncated && !step.terminated);
    assert!((step.info.coop_reward - -10.1).abs() < 1e-5);
}

#[test]
fn local_observation_window() {
    let mut s = scenario(ROOM, &[C, C, A], RewardStructure::Coverage);
    s.env.observation = ObsMode::Local;
    let env = Env::new(&s, 0);
    assert_eq!(env.obs_dim(), 98 + 1 + 2 + 4);
    let o = &env.observations()[..env.obs_dim()];
    // Window centre (index 24) is the agent's own visited cell; the cell up-left is a wall.
    assert_eq!(o[49 + 24], 1.0);
    assert_eq!(o[24 - 8], 1.0);
    assert_eq!(o[24], 0.0);
    assert_eq!(env.state().len(), env.obs_dim() * 3);
}

#[test]
fn memory_observation_reads_the_team_memory() {
    let mut s = scenario(ROOM, &[C, C, A], RewardStructure::Coverage);
    s.env.observation = ObsMode::Memory;
    let mut env = Env::new(&s, 0);
    assert_eq!(env.obs_dim(), 98 + 9 + 1 + 2 + 4);
    let o = env.observations()[..env.obs_dim()].to_vec();
    // Agent 1 at (1,1) sees its own cell and its teammate's start (3,1), two rows down, as visited.
    assert_eq!((o[49 + 24], o[49 + 38]), (1.0, 1.0));
    // Down (2,1) and right (1,2) are unvisited: both lead closer; up and left are walls.
    assert_eq!(&o[98..102], &[0.0, 1.0, 0.0, 1.0]);
    // 10 of the 12 reachable cells are unvisited: 7 in the rows below, 9 in the columns right.
    assert_eq!(&o[102..106], &[0.0, 7.0 / 12.0, 0.0, 9.0 / 12.0]);
    assert_eq!(o[106], 1.0 / 11.0);
    // The adversary's visits are not the team's: its start stays unvisited after it leaves.
    env.step(&[RIGHT, UP, LEFT]).unwrap();
    let o = &env.observations()[..env.obs_dim()];
    assert_eq!(o[49 + 24], 1.0, "agent 1 stands on (1,2), now visited");
    assert_eq!(o[49 + 24 + 2], 0.0, "(1,4), two to the right, unvisited");
    assert_eq!(env.team_memory().unvisited(), 8);
    assert_eq!(env.state().len(), env.obs_dim() * 3);
    // A restored snapshot rebuilds the same memory.
    let snap = env.snapshot();
    let want = env.observations().to_vec();
    env.reset(None);
    env.restore(&snap).unwrap();
    assert_eq!(env.observations(), &want[..]);
}

#[test]
fn same_seed_same_trajectory_and_no_overlap() {
    let mut s = scenario(ROOM, &[C, C, A], RewardStructure::Coverage);
    s.env.random_transition = 0.5;
    let run = |seed| {
        let mut env = Env::new(&s, seed);
        let mut trace = Vec::new();
        for t in 0..200u32 {
            let a = [(t % 4) as u8, ((t / 3) % 4) as u8, ((t / 7) % 4) as u8];
            if env.step(&a).unwrap().truncated {
                env.reset(None);
            }
            let p = env.positions().to_vec();
            assert!(p[0] != p[1] && p[1] != p[2] && p[0] != p[2]);
            trace.push(p);
        }
        trace
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

#[test]
fn random_targets_stay_in_their_box() {
    let text = "##########\n#1      A#\n#        #\n#        #\n#2      B#\n##########\n";
    let mut s = scenario(text, &[C, C], RewardStructure::Baseline);
    s.env.targets = TargetMode::Box { radius: 2 };
    let mut env = Env::new(&s, 1);
    for _ in 0..50 {
        env.reset(None);
        let (a, b) = (env.targets()[0], env.targets()[1]);
        assert!(a.row.abs_diff(1) < 2 && a.col.abs_diff(8) < 2 && a != b);
        assert!(b.row.abs_diff(4) < 2 && b.col.abs_diff(8) < 2);
    }
}

#[test]
fn channels_observation_has_one_length_for_every_team_and_shows_the_others() {
    let text = "#######\n#1  A #\n#     #\n#2   3#\n#  4  #\n#######\n";
    let mut lengths = Vec::new();
    for roles in [&[C, C, C, C][..], &[C, A, A, C], &[C, C, A, A]] {
        let mut s = scenario(text, roles, RewardStructure::Coverage);
        s.env.observation = ObsMode::Channels;
        let env = Env::new(&s, 0);
        lengths.push(env.obs_dim());
        let o = &env.observations()[..env.obs_dim()];
        let window = |k: usize| &o[k * 49..(k + 1) * 49];
        // Agent 1 at (1,1); the window's centre is index 24, row r col c at (r + 3) * 7 + c + 3.
        let at = |dr: i32, dc: i32| ((dr + 3) * 7 + dc + 3) as usize;
        assert_eq!(window(0)[at(0, -1)], 1.0, "wall to the west");
        assert_eq!(window(1)[at(0, 0)], 1.0, "its own cell told visited");
        assert_eq!(window(2)[at(0, 0)], 1.0, "and trusted");
        let others: Vec<usize> = (0..49).filter(|&k| window(3)[k] == 1.0).collect();
        // Agents 2 (3,1), 3 (3,5) and 4 (4,3) are within three rows and columns.
        assert_eq!(others, vec![at(2, 0), at(3, 2)], "agent 3 at column offset 4 is outside");
        let rest = &o[196..];
        assert_eq!(rest.len(), 2 * 9 + 6 + 4);
        assert_eq!(&rest[..9], &rest[9..18], "without copies, told and trusted summaries agree");
        assert!(rest[18 + 5] > 0.0 && rest[18 + 5] < 1.0, "agent 1 owns part of the unvisited cells");
        assert_eq!(&rest[24..26], &[0.0, 0.0], "no target reported found");
        assert_eq!(&rest[26..], &[1.0 / 6.0, 1.0 / 7.0]);
    }
    let small = scenario("#####\n#1 A#\n#####\n", &[C], RewardStructure::Coverage);
    let mut small = small;
    small.env.observation = ObsMode::Channels;
    lengths.push(Env::new(&small, 0).obs_dim());
    assert!(lengths.iter().all(|&d| d == CHANNELS_DIM), "{lengths:?}");
}

#[test]
fn channels_observation_tells_a_lie_apart_from_what_is_trusted() {
    // A falsifying adversary claims the cells it stands on; with roles unknown the searcher trusts
    // only its own visits, so the claimed cells differ between its told and trusted channels.
    let text = "#######\n#1 2 A#\n#######\n";
    let mut s = scenario(text, &[C, A], RewardStructure::Coverage);
    s.env.observation = ObsMode::Channels;
    s.env.falsify = true;
    s.env.roles_known = false;
    let mut env = Env::new(&s, 0);
    env.step(&[LEFT, RIGHT]).unwrap();
    let o = &env.observations()[..env.obs_dim()];
    let (told, trusted) = (&o[49..98], &o[98..147]);
    let at = |dc: i32| (3 * 7 + dc + 3) as usize;
    assert_eq!(told[at(2)], 1.0, "the adversary's start, claimed visited");
    assert_eq!(trusted[at(2)], 0.0, "not trusted");
    assert_eq!(trusted[at(0)], 1.0, "its own cell");
    assert!(told.iter().zip(trusted).all(|(t, u)| t >= u), "everything trusted was told");
}

#[test]
fn planning_around_changes_only_the_territory_of_a_searcher_with_an_agent_in_its_way() {
    // Roles known, so the adversary claims no territory. The searcher's nearest unvisited cell is
    // the adversary's, right beside it; round the adversary the nearest is the cell below.
    let text = "#########\n#12     #\n# ##### #\n#       #\n#########\n";
    let observe = |plan_around: bool| {
        let mut s = scenario(text, &[C, A], RewardStructure::Coverage);
        s.env.observation = ObsMode::Channels;
        s.env.plan_around = plan_around;
        s.env.roles_known = true;
        Env::new(&s, 0).observations().to_vec()
    };
    let (plain, around) = (observe(false), observe(true));
    let territory = 196 + 18..196 + 24;
    assert_eq!(&plain[territory.clone()][..4], &[0.0, 0.0, 0.0, 1.0], "right, into the adversary");
    assert_eq!(&around[territory.clone()][..4], &[0.0, 1.0, 0.0, 0.0], "down, round it");
    let differ: Vec<usize> = (0..plain.len()).filter(|&k| plain[k] != around[k]).collect();
    assert_eq!(differ, vec![196 + 18 + 1, 196 + 18 + 3], "the searcher's two bits and nothing of the adversary's");
}

#[test]
fn with_trap_aim_an_adversarys_pursuit_leads_to_the_door_the_trapping_adversary_holds() {
    // Two rooms joined by a corridor: the searcher in the left one, the adversary in the right one.
    // Every corridor cell keeps one less per step of walk from the searcher than it is worth, so the
    // trap takes the nearest, the right room's door (2,6), two steps away; the searcher is eight.
    let text = "#########\n#1 ###  #\n#       #\n#A ### 2#\n#########\n";
    let mut s = scenario(text, &[C, A], RewardStructure::Coverage);
    s.env.observation = ObsMode::Channels;
    let observe = |trap_aim: bool| {
        let mut s = s.clone();
        s.env.trap_aim = trap_aim;
        let env = Env::new(&s, 0);
        let d = env.obs_dim();
        (env.observations()[d + 196 + 18..d + 196 + 24].to_vec(), env)
    };
    let ((plain, _), (aimed, env)) = (observe(false), observe(true));
    let span = 14.0;
    assert_eq!(plain, [1.0, 0.0, 1.0, 0.0, 8.0 / span, 1.0], "up or left, towards the searcher");
    assert_eq!(aimed, [1.0, 0.0, 1.0, 0.0, 2.0 / span, 1.0], "up or left, towards the door");
    let mut actions = [STAY; 2];
    crate::baseline::Policy::act(&mut crate::baseline::Trap, &env, &[1], &mut crate::rng::stream(0, 0), &mut actions);
    assert_eq!(aimed[usize::from(actions[1])], 1.0, "the trap's own move is one the aim shows");
    // On the door, it is to be held: no move leads closer.
    let mut s = s.clone();
    s.env.trap_aim = true;
    s.map = Map::parse("#########\n#1 ###  #\n#     2 #\n#A ###  #\n#########\n").unwrap();
    let env = Env::new(&s, 0);
    let d = env.obs_dim();
    assert_eq!(&env.observations()[d + 196 + 18..d + 196 + 24], &[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
}
