//! The map-general protocol: the generated maps the map-general policy trains on, the held-out
//! ones it is tested on, the reference maps it is tested on too, what it observes and its budget in
//! the quick preset. `adversar reproduce` trains and tests it; `adversar comms` plays its test maps.

use crate::Result;
use crate::map::{GenerateConfig, Map, generate};
use crate::scenario::{ObsMode, RewardStructure, Scenario, TargetMode};
use crate::train::Case;

/// Generated maps the map-general policy trains on (one per environment slot).
pub const GENERAL_TRAIN_MAPS: usize = 16;
/// Held-out generated maps for the map-general policy's evaluation.
pub const GENERAL_TEST_MAPS: usize = 8;
/// Seed of the generated training maps; the held-out maps use [`GENERAL_TEST_SEED`].
pub const GENERAL_TRAIN_SEED: u64 = 1;
/// Seed of the held-out generated maps.
pub const GENERAL_TEST_SEED: u64 = 2;
/// What the map-general policy observes: the team memory, the observation that learns to search.
pub const GENERAL_OBSERVATION: ObsMode = ObsMode::Memory;
/// Environment steps per case run of the `quick` preset in the reproduction.
pub const QUICK_STEPS: u64 = 16_000;
/// Environment steps of the map-general policy in the `quick` preset (more maps, more steps).
pub const QUICK_GENERAL_STEPS: u64 = 40_000;

/// The map-general policy's training scenario (memory observation, coverage reward, random
/// targets, two searchers and an adversary, case IV's alternating training) and its maps.
pub fn general_training() -> Result<(Scenario, Vec<Map>)> {
    let maps = generated(GENERAL_TRAIN_SEED, GENERAL_TRAIN_MAPS)?;
    let mut base = Scenario::paper("generated", maps[0].clone(), 0, RewardStructure::Coverage)?;
    base.env.observation = GENERAL_OBSERVATION;
    base.env.targets = TargetMode::Random;
    Case::Iv.training(&base).map(|scenario| (scenario, maps))
}

/// The held-out inference scenarios of the map-general policy: each generated map with its own
/// targets, two searchers and an adversary.
pub fn general_tests() -> Result<Vec<Scenario>> {
    generated(GENERAL_TEST_SEED, GENERAL_TEST_MAPS)?
        .into_iter()
        .enumerate()
        .map(|(k, map)| general_test(&format!("gen_{GENERAL_TEST_SEED}_{k}"), map))
        .collect()
}

/// A reference map as a test scenario of the map-general policy, when it is one: three start
/// digits (two searchers and an adversary) and at least one target; `None` otherwise.
pub fn reference_test(name: &str, map: Map) -> Result<Option<Scenario>> {
    if map.starts().len() != 3 || map.targets().is_empty() {
        return Ok(None);
    }
    general_test(name.trim_end_matches("_multi"), map).map(Some)
}

fn general_test(name: &str, map: Map) -> Result<Scenario> {
    let mut base = Scenario::paper(name, map, 0, RewardStructure::Baseline)?;
    base.env.observation = GENERAL_OBSERVATION;
    Case::Iv.inference(&base)
}

/// `count` generated 20x20 maps of `seed` (as `adversar map generate` writes them).
fn generated(seed: u64, count: usize) -> Result<Vec<Map>> {
    (0..count).map(|k| generate(&GenerateConfig::paper(), &mut crate::rng::stream(seed, k as u64))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_and_test_maps_are_apart_and_reference_maps_are_filtered() {
        let (training, maps) = general_training().unwrap();
        let tests = general_tests().unwrap();
        assert_eq!((maps.len(), tests.len()), (GENERAL_TRAIN_MAPS, GENERAL_TEST_MAPS));
        assert_eq!(training.env.observation, GENERAL_OBSERVATION);
        assert!(tests.iter().all(|t| !maps.contains(&t.map)), "no held-out map is a training map");
        assert_eq!(tests[0].name, "gen_2_0");
        assert_eq!((tests[0].cooperative().len(), tests[0].adversaries().len()), (2, 1));
        let two = Map::parse("#####\n#1 2#\n# A #\n#####\n").unwrap();
        assert!(reference_test("two", two).unwrap().is_none(), "two start digits are not a test map");
        let three = Map::parse("######\n#1 23#\n# A  #\n######\n").unwrap();
        assert_eq!(reference_test("three_multi", three).unwrap().unwrap().name, "three");
    }
}
