//! The validation set a shared searcher is measured on while it trains: generated maps of every
//! family from a seed stream that neither training (its own master seed's streams) nor the held-out
//! grid (`shared evaluate`'s, from `0x5EED_7E57_0000`) draws from, teams of 1 to 4 searchers, no
//! adversary, one shadowing and one falsifying. The shipped checkpoint is the one best here; the
//! held-out grid alone judges it.

use std::sync::Arc;

use crate::eval::{EvalConfig, EvalReport};
use crate::goal::GoalNet;
use crate::map::{Family, GenerateConfig, generate};
use crate::rng;
use crate::scenario::Scenario;
use crate::{Error, Result};

use super::adversary::Adversary;
use super::any_team::{Searcher, SharedPolicy, play, play_goal, scenario};

/// Validation maps: family `f` at side `s` draws map `k` from stream `(VALIDATION_SEED + 100 f + s, k)`.
pub const VALIDATION_SEED: u64 = 0x7A1D_A7E5_0000;
/// The sides of the validation maps (the held-out grid's are 16, 20 and 32).
pub const SIDES: [usize; 2] = [14, 24];
/// Team sizes.
pub const SEARCHERS: [usize; 4] = [1, 2, 3, 4];
/// Who opposes them, with how many adversaries.
pub const OPPOSITIONS: [(Adversary, usize); 3] =
    [(Adversary::None, 0), (Adversary::SHADOW, 1), (Adversary::Falsifying, 1)];
/// Step cap of a validation episode (an unfinished one counts as the cap).
pub const CAP: u32 = 600;
/// Instantiations of each cell (targets drawn anew from the cell's seed).
pub const INSTANTIATIONS: usize = 4;
/// Start cells a validation map is made with (refitted to each team).
const AGENTS: usize = 6;
/// Targets of a validation map.
const TARGETS: usize = 2;

/// One cell of the validation set: a family's map refitted to a team and an opposition.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The map's family.
    pub family: Family,
    /// The team and its settings.
    pub scenario: Scenario,
    /// Who opposes the searchers.
    pub opposition: Adversary,
    /// The cell's evaluation seed (its map's: every team on a map meets the same targets).
    pub seed: u64,
}

/// A searcher's validation: its mean flow time over every cell and per family.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// Mean flow time over every cell (an unfinished episode counted as [`CAP`]).
    pub flow_time: f64,
    /// The same per family, in [`Family::ALL`]'s order.
    pub by_family: Vec<(&'static str, f64)>,
    /// Episodes finished, and played.
    pub finished: (usize, usize),
}

/// The validation set: every family at every side of [`SIDES`], one map each, every team of
/// [`SEARCHERS`] against every opposition of [`OPPOSITIONS`].
pub fn cells() -> Result<Vec<Cell>> {
    let mut out = Vec::new();
    for (f, &family) in Family::ALL.iter().enumerate() {
        for side in SIDES {
            let cfg = GenerateConfig::square(family, side, AGENTS, TARGETS);
            let stream = VALIDATION_SEED + 100 * f as u64 + side as u64;
            let map = generate(&cfg, &mut rng::stream(stream, 0))?;
            let seed = rng::stream_seed(stream, 1);
            for searchers in SEARCHERS {
                for (opposition, adversaries) in OPPOSITIONS {
                    let name = format!("validation-{}-{side}", family.name());
                    let scenario = scenario(&name, &map, searchers, adversaries, opposition)?;
                    out.push(Cell { family, scenario, opposition, seed });
                }
            }
        }
    }
    Ok(out)
}

/// `searcher` (the learned one plays `policy`'s searcher network) on every cell, over
/// [`INSTANTIATIONS`] instantiations each: the same ones for every searcher.
pub fn validate(cells: &[Cell], searcher: Searcher, policy: Option<SharedPolicy<'_>>) -> Result<Validation> {
    validate_by(cells, |cell, cfg| play(&cell.scenario, searcher, cell.opposition, policy, cfg))
}

/// [`validate`] with the goal searcher `net` (drawing its goals, as it trains).
pub fn validate_goal(cells: &[Cell], net: &Arc<GoalNet>) -> Result<Validation> {
    validate_by(cells, |cell, cfg| play_goal(&cell.scenario, net, false, cell.opposition, None, cfg))
}

fn validate_by(cells: &[Cell], mut play: impl FnMut(&Cell, &EvalConfig) -> Result<EvalReport>) -> Result<Validation> {
    if cells.is_empty() {
        return Err(Error::Config { field: "validation", reason: "the validation set has no cell".into() });
    }
    let mut by_family: Vec<(&'static str, f64, usize)> = Family::ALL.iter().map(|f| (f.name(), 0.0, 0)).collect();
    let (mut sum, mut finished, mut played) = (0.0, 0, 0);
    for cell in cells {
        let cfg = EvalConfig { envs: INSTANTIATIONS, cap: CAP, seed: cell.seed, record: None };
        let report = play(cell, &cfg)?;
        let family = Family::ALL.iter().position(|f| *f == cell.family).unwrap_or(0);
        for flow in &report.flow_times {
            let steps = f64::from(flow.unwrap_or(CAP));
            finished += usize::from(flow.is_some());
            played += 1;
            sum += steps;
            by_family[family].1 += steps;
            by_family[family].2 += 1;
        }
    }
    Ok(Validation {
        flow_time: sum / played as f64,
        by_family: by_family.into_iter().filter(|(_, _, n)| *n > 0).map(|(name, s, n)| (name, s / n as f64)).collect(),
        finished: (finished, played),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::{SharedRecipe, SharedTrainer};

    #[test]
    fn the_validation_set_covers_every_family_team_and_opposition_on_maps_of_its_own() {
        let cells = cells().unwrap();
        assert_eq!(cells.len(), Family::ALL.len() * SIDES.len() * SEARCHERS.len() * OPPOSITIONS.len());
        for family in Family::ALL {
            for k in SEARCHERS {
                for (opposition, _) in OPPOSITIONS {
                    assert!(
                        cells.iter().any(|c| c.family == family
                            && c.scenario.cooperative().len() == k
                            && c.opposition == opposition),
                        "{family:?}, {k} searchers, {opposition:?}"
                    );
                }
            }
        }
        // Its streams are its own (neither a small training master seed nor the grid's base), and so
        // are its sides (the grid's are 16, 20 and 32).
        const { assert!(VALIDATION_SEED > 1 << 32 && VALIDATION_SEED != 0x5EED_7E57_0000) };
        assert!(cells.iter().all(|c| ![16, 20, 32].contains(&c.scenario.map.rows())));
    }

    #[test]
    fn a_validation_is_a_mean_over_cells_and_families_and_depends_on_the_policy_alone() {
        let mut recipe = SharedRecipe::bare(80, 2);
        (recipe.train.steps_per_update, recipe.train.sac.batch_size, recipe.train.sac.buffer_size) = (40, 16, 200);
        let mut t: SharedTrainer = recipe.trainer(1).unwrap();
        while !t.is_done() {
            t.step().unwrap();
        }
        let (weights, manifest) = t.export("test").unwrap();
        let policy = Some(SharedPolicy { manifest: &manifest, weights: &weights, greedy: false });
        let few: Vec<Cell> =
            cells().unwrap().into_iter().filter(|c| c.scenario.map.rows() == SIDES[0]).step_by(5).collect();
        let v = validate(&few, Searcher::Learned, policy).unwrap();
        assert_eq!(v.finished.1, few.len() * INSTANTIATIONS);
        assert!(v.flow_time > 0.0 && v.flow_time <= f64::from(CAP));
        let weighted: f64 = v
            .by_family
            .iter()
            .map(|(name, mean)| {
                mean * (INSTANTIATIONS * few.iter().filter(|c| c.family.name() == *name).count()) as f64
            })
            .sum();
        assert!((weighted / (few.len() * INSTANTIATIONS) as f64 - v.flow_time).abs() < 1e-9, "{v:?}");
        assert_eq!(validate(&few, Searcher::Learned, policy).unwrap(), v, "the same policy, the same validation");
        assert!(validate(&[], Searcher::Learned, policy).is_err());
        let frontier = validate(&few, Searcher::Classical("frontier"), None).unwrap();
        assert!(frontier.finished.0 > 0 && frontier.flow_time < f64::from(CAP), "{frontier:?}");
    }
}
