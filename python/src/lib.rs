//! The Python facade over the adversar core: the extension module `adversar._adversar`.
//!
//! A few handles (`Env`, `VecEnv`, `Baseline`, `Learned`), each picklable (`state`), the project's maps and
//! the map generator, and one error conversion (`error`). This crate is the only one that touches
//! PyO3 or NumPy; it holds no logic the core lacks. The PettingZoo environment is the Python
//! package `adversar` around it.

mod env;
mod error;
mod evaluate;
mod learned;
mod policy;
mod scenario;
mod state;
mod vec;

use adversar::map::GenerateConfig;
use adversar::{Role, Scenario};
use pyo3::prelude::*;

use crate::error::{AdversarError, Result};

/// The project's maps by name (`training_room`, `map_a`, `map_b`), as text.
#[pyfunction]
fn maps() -> Vec<(&'static str, &'static str)> {
    scenario::MAPS.to_vec()
}

/// Map `index` of `adversar map generate --seed seed`, as text: a walled room of `rows` x `cols`
/// with random wall bars, `agents` starts side by side near the bottom and `targets` targets.
#[pyfunction]
#[pyo3(signature = (seed, index=0, rows=20, cols=20, agents=3, targets=2))]
fn generate_map(seed: u64, index: u64, rows: usize, cols: usize, agents: usize, targets: usize) -> Result<String> {
    let cfg = GenerateConfig { rows, cols, agents, targets, ..GenerateConfig::paper() };
    scenario::generated_map(seed, index, &cfg)
}

/// The seed of stream `stream` of `master`: `VecEnv` environment `e` draws from `stream_seed(seed, e)`.
#[pyfunction]
fn stream_seed(master: u64, stream: u64) -> u64 {
    adversar::rng::stream_seed(master, stream)
}

/// Each agent's role by name, in agent order.
pub(crate) fn roles(scenario: &Scenario) -> Vec<&'static str> {
    scenario.roles.iter().map(|r| if *r == Role::Cooperative { "cooperative" } else { "adversary" }).collect()
}

#[pymodule]
fn _adversar(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::Env>()?;
    m.add_class::<vec::VecEnv>()?;
    m.add_class::<policy::Baseline>()?;
    m.add_class::<learned::Learned>()?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::load_trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(maps, m)?)?;
    m.add_function(wrap_pyfunction!(generate_map, m)?)?;
    m.add_function(wrap_pyfunction!(stream_seed, m)?)?;
    m.add("AdversarError", m.py().get_type::<AdversarError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
