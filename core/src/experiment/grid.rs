//! One row of an evaluation grid: a team against an adversary on a set of scenarios, once per
//! evaluation seed, summed up per seed and across seeds with [`Spread`]. `adversar comms` is a
//! grid of such rows (radius x adversary x team); every row plays the same instantiations.

use serde::{Deserialize, Serialize};

use crate::Result;
use crate::baseline::Policy;
use crate::eval::{EvalConfig, evaluate};
use crate::scenario::Scenario;
use crate::summary::Spread;

/// The policies of one scenario and evaluation seed: the team's and the adversaries'.
pub type Players = (Box<dyn Policy>, Box<dyn Policy>);

/// One row's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedRow {
    /// Per evaluation seed: the mean flow time over every instantiation of every scenario, an
    /// unfinished one counted as the cap.
    pub mean_per_seed: Vec<f64>,
    /// Instantiations finished within the cap, over every seed and scenario.
    pub finished: usize,
    /// Instantiations played.
    pub played: usize,
    /// Per evaluation seed: the mean oracle bound of the same instantiations.
    pub oracle_per_seed: Vec<f64>,
}

impl SeedRow {
    /// The spread of the per-seed means.
    pub fn spread(&self) -> Option<Spread> {
        Spread::of(&self.mean_per_seed)
    }
}

/// Plays each of `scenarios` on `envs` instantiations capped at `cap`, for each evaluation seed of
/// `seeds` (the instantiations of a scenario depend on the seed alone), with the policies
/// `players(scenario, seed)` gives.
pub fn over_seeds(
    scenarios: &[Scenario],
    seeds: std::ops::Range<u64>,
    envs: usize,
    cap: u32,
    mut players: impl FnMut(&Scenario, u64) -> Result<Players>,
) -> Result<SeedRow> {
    let mut row = SeedRow { mean_per_seed: Vec::new(), finished: 0, played: 0, oracle_per_seed: Vec::new() };
    for seed in seeds {
        let (mut total, mut played, mut oracle, mut bounds) = (0.0, 0usize, 0.0, 0usize);
        for scenario in scenarios {
            let (mut coop, mut adv) = players(scenario, seed)?;
            let cfg = EvalConfig { envs, cap, seed, record: None };
            let report = evaluate(scenario, coop.as_mut(), adv.as_mut(), &cfg)?;
            total += report.mean_all * report.flow_times.len() as f64;
            played += report.flow_times.len();
            row.finished += report.successes;
            for b in report.oracle.iter().flatten() {
                oracle += f64::from(*b);
                bounds += 1;
            }
        }
        row.played += played;
        row.mean_per_seed.push(total / played.max(1) as f64);
        row.oracle_per_seed.push(oracle / bounds.max(1) as f64);
    }
    Ok(row)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline;
    use crate::map::Map;

    #[test]
    fn a_row_sums_every_scenario_per_seed() {
        let map = Map::parse("#######\n#1    #\n#  #  #\n#  A 2#\n#######\n").unwrap();
        let s = Scenario::new("room", map, vec![crate::Role::Cooperative; 2], Default::default(), 0).unwrap();
        let players = |_: &Scenario, _: u64| -> Result<Players> {
            Ok((baseline::by_name("frontier").unwrap(), baseline::by_name("none").unwrap()))
        };
        let row = over_seeds(&[s.clone(), s.clone()], 0..3, 4, 400, players).unwrap();
        assert_eq!((row.played, row.finished, row.mean_per_seed.len()), (24, 24, 3));
        let one = evaluate(
            &s,
            baseline::by_name("frontier").unwrap().as_mut(),
            &mut baseline::Still,
            &EvalConfig { envs: 4, cap: 400, seed: 1, record: None },
        )
        .unwrap();
        assert_eq!(row.mean_per_seed[1], one.mean_all, "two copies of one scenario average to its mean");
        assert!(row.oracle_per_seed.iter().zip(&row.mean_per_seed).all(|(o, m)| o <= m));
        assert_eq!(row.spread().unwrap().n, 3);
    }
}
