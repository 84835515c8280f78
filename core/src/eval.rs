//! Flow-time evaluation (DECISIONS "Evaluation"), the one routine the CLI and the page both call:
//! a cooperative and an adversary policy play `envs` seeded instantiations of a scenario, each until
//! every target is found or the cap is reached.

use serde::{Deserialize, Serialize};

use crate::baseline::Policy;
use crate::diagnose::{Diagnosis, Tracker};
use crate::env::{Action, Env};
use crate::oracle::oracle_flow_time;
use crate::rng::{self, Rng};
use crate::scenario::Scenario;
use crate::trajectory::Recorder;
pub use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// Mixed into the seed for the cooperative policy's streams, so they differ from the envs' own.
const COOP_STREAM: u64 = 0xC0_0505_EED0;
/// Mixed into the seed for the adversary policy's streams.
const ADV_STREAM: u64 = 0xADE5_5EED;

/// Instantiations of the paper's evaluation protocol (DECISIONS "Evaluation").
pub const INSTANTIATIONS: usize = 12;

/// How to evaluate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalConfig {
    /// Number of instantiations (the paper's 12).
    pub envs: usize,
    /// Steps after which an instantiation counts as unfinished (the paper's 18000).
    pub cap: u32,
    /// Master seed: env `e` gets `rng::stream_seed(seed, e)`, the policies streams of their own.
    pub seed: u64,
    /// Record every position of this env's episode, for figures and the page.
    pub record: Option<usize>,
}

impl EvalConfig {
    /// The paper's protocol: 12 instantiations capped at 18000 steps.
    pub fn paper(seed: u64) -> Self {
        Self { envs: INSTANTIATIONS, cap: 18_000, seed, record: None }
    }
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self::paper(0)
    }
}

/// The result of [`evaluate`]; a result file format.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// The scenario's name.
    pub scenario: String,
    /// The cooperative policy's name.
    pub cooperative: String,
    /// The adversary policy's name.
    pub adversary: String,
    /// The settings used.
    pub config: EvalConfig,
    /// Flow time of each instantiation, `None` when it did not finish within the cap.
    pub flow_times: Vec<Option<u32>>,
    /// How many instantiations finished.
    pub successes: usize,
    /// Mean flow time over the instantiations that finished.
    pub mean_successes: Option<f64>,
    /// Mean flow time over all, an unfinished one counted as the cap.
    pub mean_all: f64,
    /// The paper's form: the mean with one decimal when all finished, else `">cap"`.
    pub paper_form: String,
    /// The reference's summed counter per instantiation (SPEC 3.6), unfinished ones as the cap.
    pub reference_summed_counter: Vec<u64>,
    /// Mean of the reference's summed counter.
    pub mean_reference_summed_counter: f64,
    /// The oracle lower bound of each instantiation (targets known).
    pub oracle: Vec<Option<u32>>,
    /// Mean of the oracle bounds that exist.
    pub mean_oracle: Option<f64>,
    /// The recorded episode, when `config.record` asked for one.
    pub trajectory: Option<Trajectory>,
    /// Per instantiation: its longest stall and its longest hold by an adversary (`diagnose`).
    #[serde(default)]
    pub diagnoses: Vec<Diagnosis>,
    /// Per instantiation: the targets the searchers found (spoofed ones are not found), of
    /// [`EvalReport::targets`].
    #[serde(default)]
    pub found: Vec<u32>,
    /// The targets of each instantiation.
    #[serde(default)]
    pub targets: u32,
}

impl EvalReport {
    /// The adversaries' moves over every instantiation, and how many of them the shadowing
    /// adversary would have made: `[all, shadow's]`.
    pub fn adversary_moves(&self) -> [u64; 2] {
        self.diagnoses
            .iter()
            .fold([0, 0], |[m, s], d| [m + u64::from(d.adversary_moves), s + u64::from(d.shadow_moves)])
    }

    /// Every instantiation's flow time, an unfinished one counted as the cap (the values
    /// `mean_all` averages).
    pub fn capped(&self) -> Vec<f64> {
        self.flow_times.iter().map(|f| f64::from(f.unwrap_or(self.config.cap))).collect()
    }

    /// The median of [`EvalReport::capped`] (the mean of the middle two for an even count).
    pub fn median_all(&self) -> f64 {
        let mut v = self.capped();
        v.sort_by(f64::total_cmp);
        match v.len() {
            0 => 0.0,
            n if n % 2 == 1 => v[n / 2],
            n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
        }
    }

    /// The spread of [`EvalReport::capped`] over the instantiations.
    pub fn spread_all(&self) -> Option<crate::summary::Spread> {
        crate::summary::Spread::of(&self.capped())
    }
}

/// Plays `cfg.envs` instantiations of `scenario` with `coop` driving the cooperative agents and
/// `adversary` the adversaries, and measures flow time.
///
/// The scenario's settings are kept except two: episodes stop when every target is found, and the
/// episode length is raised to at least the cap so nothing is truncated before it. The scenario's
/// own seed is not used; `cfg.seed` decides everything.
pub fn evaluate(
    scenario: &Scenario,
    coop: &mut dyn Policy,
    adversary: &mut dyn Policy,
    cfg: &EvalConfig,
) -> Result<EvalReport> {
    if cfg.envs == 0 {
        return Err(Error::Config { field: "envs", reason: "at least one instantiation".into() });
    }
    if cfg.cap == 0 {
        return Err(Error::Config { field: "cap", reason: "at least one step".into() });
    }
    let mut scenario = scenario.clone();
    scenario.env.stop_when_found = true;
    scenario.env.episode_length = scenario.env.episode_length.max(cfg.cap);
    let coop_ids = scenario.cooperative();
    let adv_ids = scenario.adversaries();
    let mut flow_times = Vec::with_capacity(cfg.envs);
    let mut oracle = Vec::with_capacity(cfg.envs);
    let mut trajectory = None;
    let mut diagnoses = Vec::with_capacity(cfg.envs);
    let mut found = Vec::with_capacity(cfg.envs);
    let mut targets = 0;
    for e in 0..cfg.envs {
        let env_seed = rng::stream_seed(cfg.seed, e as u64);
        let mut env = Env::new(&scenario, env_seed);
        oracle.push(oracle_flow_time(&env));
        let mut rngs = (rng::stream(cfg.seed ^ COOP_STREAM, e as u64), rng::stream(cfg.seed ^ ADV_STREAM, e as u64));
        let mut record = (cfg.record == Some(e))
            .then(|| Recorder::start(&scenario, &env, env_seed, coop.name(), adversary.name()).instantiation(e));
        let mut tracker = Tracker::new(&env, &coop_ids, &adv_ids, adversary.name() == "shadow");
        let flow =
            play(&mut env, (coop, &coop_ids), (adversary, &adv_ids), &mut rngs, cfg.cap, &mut record, &mut tracker)?;
        flow_times.push(flow);
        found.push(env.found_at().iter().filter(|f| f.is_some()).count() as u32);
        targets = env.targets().len() as u32;
        diagnoses.push(tracker.finish());
        if let Some(recorder) = record {
            trajectory = Some(recorder.finish());
        }
    }
    let mut report = report(&scenario, coop.name(), adversary.name(), cfg, flow_times, oracle, trajectory);
    report.diagnoses = diagnoses;
    report.found = found;
    report.targets = targets;
    Ok(report)
}

/// One episode up to the cap; the flow time when every target was found.
fn play(
    env: &mut Env,
    (coop, coop_ids): (&mut dyn Policy, &[usize]),
    (adversary, adv_ids): (&mut dyn Policy, &[usize]),
    (coop_rng, adv_rng): &mut (Rng, Rng),
    cap: u32,
    record: &mut Option<Recorder>,
    tracker: &mut Tracker,
) -> Result<Option<u32>> {
    coop.reset(env);
    adversary.reset(env);
    let mut actions: Vec<Action> = vec![0; env.roles().len()];
    let mut before = env.positions().to_vec();
    while env.info().t < cap {
        coop.act(env, coop_ids, coop_rng, &mut actions);
        adversary.act(env, adv_ids, adv_rng, &mut actions);
        tracker.moves(env, &actions);
        before.copy_from_slice(env.positions());
        let step = env.step(&actions)?;
        let (terminated, truncated, found) = (step.terminated, step.truncated, step.info.all_found_at);
        tracker.step(&before, env);
        if let Some(r) = record {
            r.step(&actions, env);
        }
        if terminated {
            return Ok(found);
        }
        if truncated {
            break;
        }
    }
    Ok(None)
}

/// Summaries of the per-env results.
fn report(
    scenario: &Scenario,
    coop: &str,
    adversary: &str,
    cfg: &EvalConfig,
    flow_times: Vec<Option<u32>>,
    oracle: Vec<Option<u32>>,
    trajectory: Option<Trajectory>,
) -> EvalReport {
    let n = flow_times.len();
    let finished: Vec<u32> = flow_times.iter().flatten().copied().collect();
    let successes = finished.len();
    let mean_successes = mean(finished.iter().map(|&t| t as f64));
    let lengths: Vec<u32> = flow_times.iter().map(|t| t.unwrap_or(cfg.cap)).collect();
    let mean_all = mean(lengths.iter().map(|&t| t as f64)).unwrap_or(0.0);
    let paper_form = paper_form(successes, n, mean_all, cfg.cap);
    let reference_summed_counter = summed_counter(&lengths);
    let mean_reference_summed_counter = mean(reference_summed_counter.iter().map(|&t| t as f64)).unwrap_or(0.0);
    let mean_oracle = mean(oracle.iter().flatten().map(|&t| t as f64));
    EvalReport {
        scenario: scenario.name.clone(),
        cooperative: coop.to_owned(),
        adversary: adversary.to_owned(),
        config: cfg.clone(),
        flow_times,
        successes,
        mean_successes,
        mean_all,
        paper_form,
        reference_summed_counter,
        mean_reference_summed_counter,
        oracle,
        mean_oracle,
        trajectory,
        diagnoses: Vec::new(),
        found: Vec::new(),
        targets: 0,
    }
}

/// The paper's way of writing a result: the mean with one decimal when all `n` finished, else
/// `">cap"`.
pub fn paper_form(successes: usize, n: usize, mean: f64, cap: u32) -> String {
    if successes == n { format!("{mean:.1}") } else { format!(">{cap}") }
}

/// The reference's global counter at the moment each env finishes (SPEC 3.6): every env adds one
/// per step while it is active and stops counting in the step it finishes, so env k reads
/// `Σ_j min(T_j - 1, T_k - 1)` for episode lengths `T_j`.
pub fn summed_counter(lengths: &[u32]) -> Vec<u64> {
    lengths.iter().map(|&tk| lengths.iter().map(|&tj| u64::from(tj.min(tk).saturating_sub(1))).sum()).collect()
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, count) = values.fold((0.0, 0usize), |(s, c), v| (s + v, c + 1));
    (count > 0).then(|| sum / count as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{NAMES, by_name};
    use crate::map::Map;
    use crate::scenario::{EnvConfig, RewardStructure, Role, TargetMode};

    const MAPS: [&str; 3] = [
        "##########\n#1      A#\n#        #\n#  ####  #\n#2      B#\n##########\n",
        "###########\n#1   #   A#\n#    #    #\n#         #\n#3   #  B #\n#2   #    #\n###########\n",
        "#########\n#1  #  A#\n# # # # #\n# #   # #\n# ##### #\n#2     B#\n#########\n",
    ];

    fn scenario(text: &str, targets: TargetMode, random_transition: f32) -> Scenario {
        let map = Map::parse(text).unwrap();
        let n = map.starts().len();
        let roles = (0..n).map(|i| if i < 2 { Role::Cooperative } else { Role::Adversary }).collect();
        let mut env = EnvConfig::paper(RewardStructure::Baseline);
        env.targets = targets;
        env.random_transition = random_transition;
        Scenario::new("t", map, roles, env, 0).unwrap()
    }

    fn run(s: &Scenario, coop: &str, adv: &str, cfg: &EvalConfig) -> EvalReport {
        evaluate(s, &mut *by_name(coop).unwrap(), &mut *by_name(adv).unwrap(), cfg).unwrap()
    }

    #[test]
    fn oracle_is_never_above_any_policy() {
        let cfg = EvalConfig { envs: 6, cap: 3000, seed: 11, record: None };
        for text in MAPS {
            for noise in [0.0, 0.3] {
                let s = scenario(text, TargetMode::Random, noise);
                for coop in NAMES.into_iter().filter(|&n| n != "shadow" && n != "none") {
                    for adv in ["shadow", "random", "none"] {
                        let r = run(&s, coop, adv, &cfg);
                        for (e, (flow, bound)) in r.flow_times.iter().zip(&r.oracle).enumerate() {
                            let bound = bound.expect("random targets are reachable by the team");
                            assert!(bound >= 1, "targets never lie on start cells");
                            if let Some(flow) = flow {
                                assert!(bound <= *flow, "{coop}/{adv} env {e}: oracle {bound} > flow {flow}");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn deterministic_for_a_seed() {
        let s = scenario(MAPS[1], TargetMode::Random, 0.1);
        let cfg = EvalConfig { envs: 4, cap: 2000, seed: 5, record: Some(2) };
        let a = run(&s, "nearest", "shadow", &cfg);
        assert_eq!(a, run(&s, "nearest", "shadow", &cfg));
        let b = run(&s, "nearest", "shadow", &EvalConfig { seed: 6, ..cfg.clone() });
        assert_ne!(a.flow_times, b.flow_times);
        let traj = a.trajectory.unwrap();
        assert_eq!(traj.env, 2);
        assert_eq!(traj.positions.len() as u32, a.flow_times[2].unwrap() + 1);
    }

    #[test]
    fn the_median_and_spread_count_an_unfinished_instantiation_as_the_cap() {
        let s = scenario(MAPS[0], TargetMode::Fixed, 0.1);
        let cfg = EvalConfig { envs: 4, cap: 20, seed: 0, record: None };
        let r = report(&s, "a", "b", &cfg, vec![Some(4), None, Some(2), Some(10)], vec![None; 4], None);
        assert_eq!(r.capped(), vec![4.0, 20.0, 2.0, 10.0]);
        assert_eq!(r.median_all(), 7.0, "the middle two of 2, 4, 10, 20");
        let spread = r.spread_all().unwrap();
        assert_eq!((spread.mean, spread.min, spread.max), (r.mean_all, 2.0, 20.0));
    }

    #[test]
    fn unfinished_envs_count_as_the_cap() {
        let s = scenario(MAPS[0], TargetMode::Fixed, 0.1);
        let r = run(&s, "random", "random", &EvalConfig { envs: 3, cap: 3, seed: 0, record: None });
        assert_eq!(r.successes, 0);
        assert_eq!(r.flow_times, vec![None; 3]);
        assert_eq!((r.mean_all, r.mean_successes), (3.0, None));
        assert_eq!((r.median_all(), r.spread_all().unwrap().std), (3.0, 0.0));
        assert_eq!(r.paper_form, ">3");
        assert_eq!(r.reference_summed_counter, vec![6; 3], "3 envs x (3 - 1) steps");
        assert_eq!(r.oracle, vec![Some(7); 3], "two agents, A and B each 7 steps away");
    }

    #[test]
    fn summaries() {
        assert_eq!(paper_form(12, 12, 290.54, 18_000), "290.5");
        assert_eq!(paper_form(11, 12, 290.54, 18_000), ">18000");
        // Lengths 3 and 5: env 0 reads min(2, 2) + min(4, 2) = 4, env 1 reads 2 + 4 = 6.
        assert_eq!(summed_counter(&[3, 5]), vec![4, 6]);
        assert_eq!(summed_counter(&[10; 12]), vec![108; 12], "12 (T - 1) when all are equal");
        let s = scenario(MAPS[0], TargetMode::Fixed, 0.0);
        let r = run(&s, "frontier", "none", &EvalConfig { envs: 2, cap: 500, seed: 0, record: None });
        assert_eq!(r.successes, 2);
        assert_eq!(r.paper_form, format!("{:.1}", r.mean_all));
        assert_eq!(r.mean_successes, Some(r.mean_all));
        let json = serde_json::to_string(&r).unwrap();
        assert_eq!(serde_json::from_str::<EvalReport>(&json).unwrap(), r);
    }

    #[test]
    fn the_diagnosis_counts_the_adversaries_moves_shadow_would_make() {
        let s = scenario(MAPS[1], TargetMode::Random, 0.1);
        let cfg = EvalConfig { envs: 3, cap: 400, seed: 2, record: None };
        let moves = |adv: &str| {
            let [all, shadows] = run(&s, "nearest", adv, &cfg).adversary_moves();
            (all as u32, shadows as u32)
        };
        // One move per step played: agent 3 is the one adversary (A and B are targets).
        assert_eq!(s.adversaries(), vec![2]);
        let steps = |adv: &str| run(&s, "nearest", adv, &cfg).capped().iter().map(|&t| t as u32).sum::<u32>();
        let (all, shadows) = moves("shadow");
        assert_eq!(all, steps("shadow"));
        assert_eq!(shadows, all, "shadow makes its own moves (a path exists to a searcher throughout)");
        let (all, shadows) = moves("random");
        assert_eq!(all, steps("random"));
        assert!(shadows < all / 2, "a random adversary seldom makes shadow's move: {shadows} of {all}");
        assert_eq!(moves("none").0, steps("none"));
        // Without adversaries there is nothing to count.
        let alone = Scenario::new("t", s.map.clone(), vec![Role::Cooperative; 3], s.env.clone(), 0).unwrap();
        let r = run(&alone, "nearest", "none", &cfg);
        assert!(r.diagnoses.iter().all(|d| d.adversary_moves == 0 && d.shadow_moves == 0));
    }

    #[test]
    fn bad_configs_are_errors() {
        let s = scenario(MAPS[0], TargetMode::Fixed, 0.0);
        let cfg = EvalConfig { envs: 0, ..EvalConfig::paper(0) };
        assert!(evaluate(&s, &mut crate::baseline::Random, &mut crate::baseline::Random, &cfg).is_err());
    }
}
