//! The map-general policy's evaluation: on held-out generated maps and on every reference 3-agent
//! map (training used neither), against a shadowing adversary and against its own learned one,
//! beside nearest-unvisited and frontier on the same instantiations (`results::general` sums it up).

use adversar::baseline;
use adversar::eval::{EvalReport, evaluate};
use adversar::experiment::Adversary;
use adversar::experiment::general::{general_tests, reference_test};
use adversar::{Role, Scenario};
use anyhow::Result;

use super::layout::{self, MapEval};
use super::names::{Classical, GeneralSearcher, TestSet};
use super::plan::{BASELINES, Plan};
use crate::policy_dir;

/// The classical policies played against the learned adversary too.
const AGAINST_LEARNED: [Classical; 2] = [Classical::Nearest, Classical::Frontier];

/// One test set's maps as scenarios (inference settings: two searchers and an adversary).
pub struct TestMaps {
    /// Which set.
    pub set: TestSet,
    /// One scenario per map.
    pub scenarios: Vec<Scenario>,
}

/// The map-general policy's test sets: the held-out generated maps, and the reference maps with
/// three start digits and at least one target when the plan found the reference maps.
pub fn test_sets(plan: &Plan) -> Result<Vec<TestMaps>> {
    let mut sets = vec![TestMaps { set: TestSet::Generated, scenarios: general_tests()? }];
    if let Some(dir) = &plan.reference_maps {
        let mut scenarios = Vec::new();
        for path in crate::load::map_files(dir)? {
            let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("map");
            scenarios.extend(reference_test(name, crate::load::map(&path)?)?);
        }
        sets.push(TestMaps { set: TestSet::Reference, scenarios });
    }
    Ok(sets)
}

/// The map-general policy of `seed` and the classical policies on every test map, against the
/// shadowing adversary and against the policy's own learned adversary, with that seed's
/// evaluation seed (as for the case runs).
pub fn evaluate_general(plan: &Plan, seed: u64) -> Result<()> {
    let dir = plan.general_dir(seed);
    if layout::is_evaluated(&dir) {
        return Ok(());
    }
    let spec = dir.to_string_lossy();
    let cfg = plan.eval(seed);
    let mut evals = Vec::new();
    for set in test_sets(plan)? {
        for scenario in &set.scenarios {
            let mut push = |adversary: Adversary, who: GeneralSearcher, report: EvalReport| {
                evals.push(MapEval {
                    map_role: scenario.name.clone(),
                    setting: who.name().into(),
                    adversary: Some(adversary.name().into()),
                    set: Some(set.set.name().into()),
                    report,
                });
            };
            let mut coop = policy_dir::load(&spec, scenario, Role::Cooperative)?;
            push(
                Adversary::SHADOW,
                GeneralSearcher::General,
                evaluate(scenario, &mut coop, &mut baseline::Shadow, &cfg)?,
            );
            for c in BASELINES {
                let report = evaluate(scenario, c.policy()?.as_mut(), &mut baseline::Shadow, &cfg)?;
                push(Adversary::SHADOW, GeneralSearcher::Classical(c), report);
            }
            let mut adversary = policy_dir::load(&spec, scenario, Role::Adversary)?;
            push(Adversary::Learned, GeneralSearcher::General, evaluate(scenario, &mut coop, &mut adversary, &cfg)?);
            for c in AGAINST_LEARNED {
                let report = evaluate(scenario, c.policy()?.as_mut(), &mut adversary, &cfg)?;
                push(Adversary::Learned, GeneralSearcher::Classical(c), report);
            }
        }
    }
    layout::write_json(&layout::eval_file(&dir), &evals)
}
