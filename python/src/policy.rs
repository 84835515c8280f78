//! The `Baseline` handle: one of the core's classical policies driving some agents of an `Env`,
//! for opponents (a shadowing adversary against a learner) and for replaying the native episodes.
//! It pickles as its construction arguments, its stream's position and the policy's memory.

use adversar::baseline::{self, Policy};
use adversar::env::RngState;
use adversar::rng::{self, Rng};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyType};

use crate::env::Env;
use crate::error::{Failure, Result};
use crate::state::{self, BaselineState};

/// `Baseline`'s construction arguments: the policy's name, its agents, the seed and the stream.
type BaselineArgs = (String, Vec<usize>, u64, u64);

/// A classical policy (`random`, `nearest`, `frontier`, `shadow`, `none`) for the agents `agents`,
/// drawing from stream `stream` of `seed`.
#[pyclass(module = "adversar._adversar")]
pub struct Baseline {
    policy: Box<dyn Policy + Send + Sync>,
    agents: Vec<usize>,
    seed: u64,
    stream: u64,
    rng: Rng,
    out: Vec<u8>,
    /// Whether the memory came from `__setstate__` and has not yet been checked against an
    /// environment (the first `act` checks it).
    unchecked: bool,
}

#[pymethods]
impl Baseline {
    /// A policy by the core's name for it.
    #[new]
    fn new(name: &str, agents: Vec<usize>, seed: u64, stream: u64) -> Result<Self> {
        let policy = baseline::thread_safe_by_name(name).ok_or_else(|| {
            Failure::Input(format!("policy `{name}`: the classical policies are {}", baseline::NAMES.join(", ")))
        })?;
        Ok(Self { policy, agents, seed, stream, rng: rng::stream(seed, stream), out: Vec::new(), unchecked: false })
    }

    /// Pickle's recipe: the class, the construction arguments, and the stream and memory as state bytes.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<(Bound<'py, PyType>, BaselineArgs, Bound<'py, PyBytes>)> {
        let this = slf.borrow();
        let args = (this.policy.name().to_owned(), this.agents.clone(), this.seed, this.stream);
        let state = state::encode(this.state_parts())?;
        Ok((slf.get_type(), args, PyBytes::new(slf.py(), &state)))
    }

    /// Takes up the stream and memory `__reduce__` saved (of a policy of the same name).
    fn __setstate__(&mut self, state: &[u8]) -> Result<()> {
        let BaselineState { rng, memory } = state::decode(state)?;
        self.policy.restore_memory(&memory)?;
        self.rng = rng.restore();
        self.unchecked = true;
        Ok(())
    }

    /// The same policy for the same agents, at the same place in the same stream, remembering the same.
    fn __eq__(&self, other: &Self) -> bool {
        let (a, b) = (self.state_parts(), other.state_parts());
        (self.policy.name(), &self.agents, self.seed, self.stream)
            == (other.policy.name(), &other.agents, other.seed, other.stream)
            && (a.rng, a.memory) == (b.rng, b.memory)
    }

    /// Forgets the previous episode; call after every reset of `env`.
    fn reset(&mut self, env: PyRef<'_, Env>) {
        self.unchecked = false;
        self.policy.reset(env.core());
    }

    /// The actions of this policy's agents, in the order of `agents`.
    fn act(&mut self, env: PyRef<'_, Env>) -> Result<Vec<u8>> {
        let core = env.core();
        let n = core.roles().len();
        if let Some(&bad) = self.agents.iter().find(|&&i| i >= n) {
            return Err(Failure::Input(format!("agent {bad}: the environment has {n} agents")));
        }
        if self.unchecked {
            self.policy.memory().check_fits(core)?;
            self.unchecked = false;
        }
        self.out.clear();
        self.out.resize(n, 0);
        self.policy.act(core, &self.agents, &mut self.rng, &mut self.out);
        Ok(self.agents.iter().map(|&i| self.out[i]).collect())
    }
}

impl Baseline {
    /// What `__reduce__` saves: the stream's position and the policy's memory.
    fn state_parts(&self) -> BaselineState {
        BaselineState { rng: RngState::of(&self.rng), memory: self.policy.memory() }
    }
}
