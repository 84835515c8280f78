//! The map-general policy's evaluation: on held-out generated maps and on every reference 3-agent
//! map (training used neither), against a shadowing adversary and against its own learned one,
//! beside nearest-unvisited and frontier on the same instantiations; and its summary: finished
//! counts, mean, median and the worst instantiation of each (test set, adversary, policy).

use std::path::Path;

use adversar::baseline;
use adversar::diagnose::FailureMode;
use adversar::eval::{EvalReport, evaluate};
use adversar::train::Case;
use adversar::{Role, Scenario};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use super::plan::{GENERAL_OBSERVATION, Plan, general_tests};
use super::run::{BASELINES, EVAL_FILE, MapEval, write_json};
use crate::policy_dir;

/// The test set of held-out generated maps.
pub const GENERATED: &str = "generated";
/// The test set of the authors' reference maps with three start digits.
pub const REFERENCE: &str = "reference";
/// The adversary that plays the policy's own learned adversary.
pub const LEARNED: &str = "learned";
/// The classical policies played against the learned adversary too.
const AGAINST_LEARNED: [&str; 2] = ["nearest", "frontier"];

/// One test set: its name and its scenarios (inference settings: two searchers and an adversary).
pub struct TestSet {
    /// [`GENERATED`] or [`REFERENCE`].
    pub name: &'static str,
    /// One scenario per map.
    pub scenarios: Vec<Scenario>,
}

/// The map-general policy's test sets: the held-out generated maps, and the reference maps with
/// three start digits and at least one target when the plan found the reference maps.
pub fn test_sets(plan: &Plan) -> Result<Vec<TestSet>> {
    let mut sets = vec![TestSet { name: GENERATED, scenarios: general_tests()? }];
    if let Some(dir) = &plan.reference_maps {
        let mut scenarios = Vec::new();
        for path in map_files(dir)? {
            let map = crate::load::map(&path)?;
            if map.starts().len() != 3 || map.targets().is_empty() {
                continue;
            }
            let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("map").trim_end_matches("_multi").to_owned();
            let mut base = Scenario::paper(&name, map, 0, adversar::RewardStructure::Baseline)?;
            base.env.observation = GENERAL_OBSERVATION;
            scenarios.push(Case::Iv.inference(&base)?);
        }
        sets.push(TestSet { name: REFERENCE, scenarios });
    }
    Ok(sets)
}

fn map_files(dir: &Path) -> Result<Vec<std::path::PathBuf>> {
    let entries = std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))?;
    let mut files: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    files.sort();
    Ok(files)
}

/// The map-general policy of `seed` and the classical policies on every test map, against the
/// shadowing adversary and against the policy's own learned adversary, with that seed's
/// evaluation seed (as for the case runs).
pub fn evaluate_general(plan: &Plan, seed: u64) -> Result<()> {
    let dir = plan.general_dir(seed);
    if dir.join(EVAL_FILE).is_file() {
        return Ok(());
    }
    let spec = dir.to_string_lossy();
    let cfg = plan.eval(seed);
    let mut evals = Vec::new();
    for set in test_sets(plan)? {
        for scenario in &set.scenarios {
            let mut push = |adversary: &str, who: &str, report: EvalReport| {
                evals.push(MapEval {
                    map_role: scenario.name.clone(),
                    setting: who.into(),
                    adversary: Some(adversary.into()),
                    set: Some(set.name.into()),
                    report,
                });
            };
            let mut coop = policy_dir::load(&spec, scenario, Role::Cooperative)?;
            push("shadow", "general", evaluate(scenario, &mut coop, &mut baseline::Shadow, &cfg)?);
            for name in BASELINES {
                let mut c = baseline::by_name(name).with_context(|| format!("no classical policy `{name}`"))?;
                push("shadow", name, evaluate(scenario, c.as_mut(), &mut baseline::Shadow, &cfg)?);
            }
            let mut adversary = policy_dir::load(&spec, scenario, Role::Adversary)?;
            push(LEARNED, "general", evaluate(scenario, &mut coop, &mut adversary, &cfg)?);
            for name in AGAINST_LEARNED {
                let mut c = baseline::by_name(name).with_context(|| format!("no classical policy `{name}`"))?;
                push(LEARNED, name, evaluate(scenario, c.as_mut(), &mut adversary, &cfg)?);
            }
        }
    }
    write_json(&dir.join(EVAL_FILE), &evals)
}

/// One policy over a whole test set against one adversary: every instantiation of every map and
/// training seed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// [`GENERATED`] or [`REFERENCE`].
    pub set: String,
    /// `shadow` or [`LEARNED`].
    pub adversary: String,
    /// `general` or a classical policy.
    pub who: String,
    /// Maps in the set.
    pub maps: usize,
    /// Instantiations that found every target.
    pub finished: usize,
    /// Instantiations, over maps and seeds.
    pub instantiations: usize,
    /// Mean flow time, an unfinished instantiation counted as the cap.
    pub mean: f64,
    /// Median flow time (unfinished as the cap).
    pub median: f64,
    /// The slowest instantiation (the cap when one did not finish).
    pub worst: u32,
    /// Each training seed's mean over the set, in seed order.
    pub per_seed: Vec<(u64, f64)>,
    /// Mean oracle bound (targets known) over the same instantiations.
    #[serde(default)]
    pub oracle: Option<f64>,
    /// Instantiations in which a searcher stood still beside an adversary for
    /// [`adversar::diagnose::HELD_STEPS`] steps or more, and how many of them did not finish.
    #[serde(default)]
    pub held_by_adversary: (usize, usize),
    /// Instantiations, not held, in which the team reached no new cell for
    /// [`adversar::diagnose::STALL_STEPS`] steps or more, and how many of them did not finish.
    #[serde(default)]
    pub stalled_in_pocket: (usize, usize),
}

/// The summaries of every (test set, adversary, policy) in the general runs' evaluations.
pub fn summaries(by_seed: &[(u64, Vec<MapEval>)], cap: u32) -> Vec<Summary> {
    let mut keys: Vec<(String, String, String)> = Vec::new();
    for (_, evals) in by_seed {
        for e in evals {
            let key = (set_of(e).to_owned(), adversary_of(e).to_owned(), e.setting.clone());
            if !keys.contains(&key) {
                keys.push(key);
            }
        }
    }
    keys.into_iter()
        .map(|(set, adversary, who)| {
            let mut all = Vec::new();
            let mut oracle = Vec::new();
            let mut modes = Vec::new();
            let mut per_seed = Vec::new();
            let mut maps = 0;
            for (seed, evals) in by_seed {
                let mine: Vec<&MapEval> = evals
                    .iter()
                    .filter(|e| set_of(e) == set && adversary_of(e) == adversary && e.setting == who)
                    .collect();
                maps = maps.max(mine.len());
                let flows: Vec<u32> =
                    mine.iter().flat_map(|e| e.report.flow_times.iter().map(|f| f.unwrap_or(cap))).collect();
                if !flows.is_empty() {
                    per_seed.push((*seed, mean(&flows)));
                }
                all.extend(mine.iter().flat_map(|e| e.report.flow_times.iter().copied()));
                oracle.extend(mine.iter().flat_map(|e| e.report.oracle.iter().flatten().copied()));
                modes.extend(mine.iter().flat_map(|e| {
                    e.report.diagnoses.iter().zip(&e.report.flow_times).map(|(d, f)| (d.mode(), f.is_none()))
                }));
            }
            let count = |mode: FailureMode| {
                let hit: Vec<bool> = modes.iter().filter(|(m, _)| *m == Some(mode)).map(|(_, u)| *u).collect();
                (hit.len(), hit.iter().filter(|u| **u).count())
            };
            let flows: Vec<u32> = all.iter().map(|f| f.unwrap_or(cap)).collect();
            let mut sorted = flows.clone();
            sorted.sort_unstable();
            Summary {
                set,
                adversary,
                who,
                maps,
                finished: all.iter().flatten().count(),
                instantiations: all.len(),
                mean: mean(&flows),
                median: median(&sorted),
                worst: sorted.last().copied().unwrap_or(0),
                per_seed,
                oracle: (!oracle.is_empty()).then(|| mean(&oracle)),
                held_by_adversary: count(FailureMode::HeldByAdversary),
                stalled_in_pocket: count(FailureMode::StalledInPocket),
            }
        })
        .collect()
}

/// An evaluation's test set; files written before there were several say none: generated.
pub fn set_of(e: &MapEval) -> &str {
    e.set.as_deref().unwrap_or(GENERATED)
}

/// An evaluation's adversary; files written before the learned one was played say none: shadow.
pub fn adversary_of(e: &MapEval) -> &str {
    e.adversary.as_deref().unwrap_or("shadow")
}

fn mean(v: &[u32]) -> f64 {
    v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len().max(1) as f64
}

fn median(sorted: &[u32]) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => f64::from(sorted[n / 2]),
        n => (f64::from(sorted[n / 2 - 1]) + f64::from(sorted[n / 2])) / 2.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&[1, 5, 9]), 5.0);
        assert_eq!(median(&[1, 3, 5, 9]), 4.0);
        assert!(median(&[]).is_nan());
    }
}
