//! The `Baseline` handle: one of the core's classical policies driving some agents of an `Env`,
//! for opponents (a shadowing adversary against a learner) and for replaying the native episodes.

use adversar::baseline::{self, Policy};
use adversar::rng::{self, Rng};
use pyo3::prelude::*;

use crate::env::Env;
use crate::error::{Failure, Result};

/// A classical policy (`random`, `nearest`, `frontier`, `shadow`, `none`) for the agents `agents`,
/// drawing from stream `stream` of `seed`.
#[pyclass(module = "adversar._adversar", unsendable)]
pub struct Baseline {
    policy: Box<dyn Policy>,
    agents: Vec<usize>,
    rng: Rng,
    out: Vec<u8>,
}

#[pymethods]
impl Baseline {
    /// A policy by the core's name for it.
    #[new]
    fn new(name: &str, agents: Vec<usize>, seed: u64, stream: u64) -> Result<Self> {
        let policy = baseline::by_name(name).ok_or_else(|| {
            Failure::Input(format!("policy `{name}`: the classical policies are {}", baseline::NAMES.join(", ")))
        })?;
        Ok(Self { policy, agents, rng: rng::stream(seed, stream), out: Vec::new() })
    }

    /// Forgets the previous episode; call after every reset of `env`.
    fn reset(&mut self, env: PyRef<'_, Env>) {
        self.policy.reset(env.core());
    }

    /// The actions of this policy's agents, in the order of `agents`.
    fn act(&mut self, env: PyRef<'_, Env>) -> Result<Vec<u8>> {
        let core = env.core();
        let n = core.roles().len();
        if let Some(&bad) = self.agents.iter().find(|&&i| i >= n) {
            return Err(Failure::Input(format!("agent {bad}: the environment has {n} agents")));
        }
        self.out.clear();
        self.out.resize(n, 0);
        self.policy.act(core, &self.agents, &mut self.rng, &mut self.out);
        Ok(self.agents.iter().map(|&i| self.out[i]).collect())
    }
}
