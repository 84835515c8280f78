//! The `Env` handle: one core environment, stepped by the PettingZoo layer in Python.
//!
//! It owns the environment and the trajectory hash of the episode; each call copies out what
//! Python needs (observations, rewards, flags, the flow-time bookkeeping) as NumPy arrays and
//! plain values. The per-agent dictionaries are built in Python from these. It pickles as its
//! construction arguments and the core's snapshot of the episode (`state`).

use adversar::Scenario;
use adversar::env::TraceHash;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyType};

use crate::error::{Failure, Result};
use crate::scenario::{Args, Source};
use crate::state::{self, EnvState};

/// `(t, coop_reward, adv_reward, newly_found, newly_spoofed, flow_time)` of the last step.
type InfoTuple = (u32, f32, f32, u32, u32, Option<u32>);
/// What a step gives back: observations `(agents, obs_dim)`, rewards, terminated, truncated.
type StepTuple<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray1<f32>>, bool, bool);

/// One environment of a scenario with its own random stream.
#[pyclass(module = "adversar._adversar")]
pub struct Env {
    source: Source,
    scenario: Scenario,
    env: adversar::Env,
    trace: TraceHash,
    actions: Vec<u8>,
}

#[pymethods]
impl Env {
    /// Builds the scenario (see `Source`) and an environment drawing from `seed`, or from the
    /// scenario's seed when `seed` is `None`.
    #[new]
    #[pyo3(signature = (scenario, map, adversaries, settings, seed))]
    fn new(
        scenario: Option<String>,
        map: Option<String>,
        adversaries: usize,
        settings: String,
        seed: Option<u64>,
    ) -> Result<Self> {
        let source = Source::new((scenario, map, adversaries, settings, seed));
        let scenario = source.build()?;
        let env = adversar::Env::new(&scenario, scenario.seed);
        let actions = vec![0; scenario.n_agents()];
        Ok(Self { source, scenario, env, trace: TraceHash::new(), actions })
    }

    /// Pickle's recipe: the class, the construction arguments, and the episode as state bytes.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<(Bound<'py, PyType>, Args, Bound<'py, PyBytes>)> {
        let this = slf.borrow();
        let state = state::encode(EnvState { snapshot: this.env.snapshot(), trace: this.trace.value() })?;
        Ok((slf.get_type(), this.source.args(), PyBytes::new(slf.py(), &state)))
    }

    /// Takes up the episode `__reduce__` saved (of an environment of the same scenario).
    fn __setstate__(&mut self, state: &[u8]) -> Result<()> {
        let EnvState { snapshot, trace } = state::decode(state)?;
        // Restored into a copy, so a refused state leaves this environment as it was.
        let mut env = self.env.clone();
        env.restore(&snapshot)?;
        self.env = env;
        self.trace = TraceHash::from_value(trace);
        Ok(())
    }

    /// Equal settings (the same construction arguments) and the same episode state.
    fn __eq__(&self, other: &Self) -> bool {
        self.source == other.source && self.trace == other.trace && self.env.snapshot() == other.env.snapshot()
    }

    /// Starts an episode (reseeding the stream first when `seed` is given); the observations.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        self.env.reset(seed);
        self.trace = TraceHash::new();
        self.observations(py)
    }

    /// One step with one action per agent, in agent order.
    fn step<'py>(&mut self, py: Python<'py>, actions: Vec<i64>) -> PyResult<StepTuple<'py>> {
        crate::vec::narrow_actions(&actions, self.env.config().n_actions(), &mut self.actions)?;
        let step = self.env.step(&self.actions).map_err(Failure::from)?;
        let (terminated, truncated) = (step.terminated, step.truncated);
        let rewards = PyArray1::from_slice(py, step.rewards);
        self.trace.record(self.env.positions());
        Ok((self.observations(py)?, rewards, terminated, truncated))
    }

    /// The current observations, `(agents, obs_dim)`.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (n, d) = (self.env.roles().len(), self.env.obs_dim());
        PyArray1::from_slice(py, self.env.observations()).reshape([n, d])
    }

    /// The critic's global state.
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_vec(py, self.env.state())
    }

    /// The flow-time bookkeeping of the last step: `(t, coop_reward, adv_reward, newly_found,
    /// newly_spoofed, flow_time)`, `flow_time` being `None` until every target is found.
    fn info(&self) -> InfoTuple {
        let i = self.env.info();
        (i.t, i.coop_reward, i.adv_reward, i.newly_found, i.newly_spoofed, i.all_found_at)
    }

    /// The trajectory hash of this episode so far, as 16 hex digits (the wasm facade's form).
    fn trace_hash(&self) -> String {
        format!("{:016x}", self.trace.value())
    }

    /// Each agent's role, `"cooperative"` or `"adversary"`, in agent order.
    fn roles(&self) -> Vec<&'static str> {
        crate::roles(&self.scenario)
    }

    /// Each agent's cell as `(row, col)`.
    fn positions(&self) -> Vec<(u16, u16)> {
        self.env.positions().iter().map(|p| (p.row, p.col)).collect()
    }

    /// This episode's target cells as `(row, col)`.
    fn targets(&self) -> Vec<(u16, u16)> {
        self.env.targets().iter().map(|p| (p.row, p.col)).collect()
    }

    /// The step at which each target was found, `None` while it is missing.
    fn found_at(&self) -> Vec<Option<u32>> {
        self.env.found_at().to_vec()
    }

    /// Length of one agent's observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// Length of the global state.
    #[getter]
    fn state_dim(&self) -> usize {
        self.env.state_dim()
    }

    /// Number of discrete actions (4 moves, and stay when the scenario has it).
    #[getter]
    fn n_actions(&self) -> usize {
        self.env.config().n_actions()
    }

    /// Grid rows and columns.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.env.map().rows(), self.env.map().cols())
    }

    /// The scenario's observation mode: `reference`, `local` or `memory`.
    #[getter]
    fn observation(&self) -> &'static str {
        self.scenario.env.observation.name()
    }

    /// The scenario as a TOML scenario file with the map inline.
    fn scenario_toml(&self) -> String {
        self.scenario.to_file().to_toml()
    }

    /// The board as text: the map's walls, agents as their start digits, targets as their letter
    /// while missing and in lower case once found.
    fn render_text(&self) -> String {
        self.env.board_text()
    }
}

impl Env {
    /// The core environment (for the baseline policies).
    pub(crate) fn core(&self) -> &adversar::Env {
        &self.env
    }

    /// The scenario it plays (for fitting a trained policy to it).
    pub(crate) fn scenario(&self) -> &adversar::Scenario {
        &self.scenario
    }
}
