//! The `VecEnv` handle: the fast path. N environments of one scenario stepped in one call, with
//! NumPy arrays in and out and no per-agent Python objects.
//!
//! Python allocates the output arrays once and passes them to every `step`; the handle writes
//! into them in place. An environment whose episode ends is reset inside the same call: its row
//! of `obs` is then the new episode's first observation, and `final_obs` holds the last one. It
//! pickles as its construction arguments and the core's snapshots (`state`).

use adversar::{Action, Role, Scenario};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyReadwriteArray1, PyReadwriteArray2,
    PyReadwriteArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyType};

use crate::error::{Failure, Result};
use crate::scenario::{Args, Source};
use crate::state::{self, VecEnvState};

/// `VecEnv`'s construction arguments: the number of environments, then `Source`'s.
type VecArgs = (usize, Option<String>, Option<String>, usize, String, Option<u64>);

/// `n` environments of one scenario; environment `e` draws from stream `e` of the master seed.
#[pyclass(module = "adversar._adversar")]
pub struct VecEnv {
    source: Source,
    scenario: Scenario,
    envs: adversar::VecEnv,
    actions: Vec<Action>,
}

/// The output arrays `step` writes into, borrowed mutably for one call.
struct Outputs<'a> {
    obs: &'a mut [f32],
    rewards: &'a mut [f32],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    flow_time: &'a mut [i64],
    lengths: &'a mut [i64],
    final_obs: &'a mut [f32],
}

#[pymethods]
impl VecEnv {
    /// Builds the scenario (see `Source`) and `n` environments of it.
    #[new]
    #[pyo3(signature = (n, scenario, map, adversaries, settings, seed))]
    fn new(
        n: usize,
        scenario: Option<String>,
        map: Option<String>,
        adversaries: usize,
        settings: String,
        seed: Option<u64>,
    ) -> Result<Self> {
        if n == 0 {
            return Err(Failure::Input("num_envs: give at least 1 environment".into()));
        }
        let source = Source::new((scenario, map, adversaries, settings, seed));
        let scenario = source.build()?;
        let envs = adversar::VecEnv::new(&scenario, n);
        Ok(Self { actions: vec![0; scenario.n_agents()], source, scenario, envs })
    }

    /// Pickle's recipe: the class, the construction arguments, and every episode as state bytes.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> Result<(Bound<'py, PyType>, VecArgs, Bound<'py, PyBytes>)> {
        let this = slf.borrow();
        let state = state::encode(this.state_parts())?;
        let (scenario, map, adversaries, settings, seed): Args = this.source.args();
        let args = (this.envs.len(), scenario, map, adversaries, settings, seed);
        Ok((slf.get_type(), args, PyBytes::new(slf.py(), &state)))
    }

    /// Takes up the episodes `__reduce__` saved (of as many environments of the same scenario).
    fn __setstate__(&mut self, state: &[u8]) -> Result<()> {
        let VecEnvState { seed, envs, counts } = state::decode(state)?;
        // Restored into a copy, so a refused state leaves these environments as they were.
        let mut restored = self.envs.clone();
        restored.restore(&envs, counts)?;
        self.envs = restored;
        self.scenario.seed = seed;
        Ok(())
    }

    /// Equal settings (the same construction arguments) and the same state of every environment.
    fn __eq__(&self, other: &Self) -> bool {
        let (a, b) = (self.state_parts(), other.state_parts());
        self.source == other.source && (a.seed, a.envs, a.counts) == (b.seed, b.envs, b.counts)
    }

    /// Starts every episode; with `seed`, environment `e` is reseeded to stream `e` of `seed`
    /// (and the pooled visit counts start again). The observations, `(n, agents, obs_dim)`.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        match seed {
            Some(seed) => {
                self.scenario.seed = seed;
                self.envs = adversar::VecEnv::new(&self.scenario, self.envs.len());
            }
            None => (0..self.envs.len()).for_each(|e| self.envs.reset(e)),
        }
        self.observations(py)
    }

    /// Steps every environment with `actions` `(n, agents)` and writes the results in place:
    /// `obs` `(n, agents, obs_dim)`, `rewards` `(n, agents)`, `terminated`, `truncated`,
    /// `flow_time` (the step every target was found, else -1), `lengths` (steps of the episode
    /// so far, its full length where it ended) and `final_obs` (where an episode ended).
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        actions: PyReadonlyArray2<'_, i64>,
        mut obs: PyReadwriteArray3<'_, f32>,
        mut rewards: PyReadwriteArray2<'_, f32>,
        mut terminated: PyReadwriteArray1<'_, bool>,
        mut truncated: PyReadwriteArray1<'_, bool>,
        mut flow_time: PyReadwriteArray1<'_, i64>,
        mut lengths: PyReadwriteArray1<'_, i64>,
        mut final_obs: PyReadwriteArray3<'_, f32>,
    ) -> Result<()> {
        let (n, agents, d) = (self.envs.len(), self.scenario.n_agents(), self.envs.env(0).obs_dim());
        let expect = |what: &str, got: &[usize], want: &[usize]| {
            if got == want { Ok(()) } else { Err(Failure::Input(format!("{what}: shape {got:?}, expected {want:?}"))) }
        };
        expect("actions", actions.shape(), &[n, agents])?;
        expect("obs", obs.shape(), &[n, agents, d])?;
        expect("final_obs", final_obs.shape(), &[n, agents, d])?;
        expect("rewards", rewards.shape(), &[n, agents])?;
        for (what, a) in [("terminated", terminated.shape()), ("truncated", truncated.shape())] {
            expect(what, a, &[n])?;
        }
        expect("flow_time", flow_time.shape(), &[n])?;
        expect("lengths", lengths.shape(), &[n])?;
        let mut out = Outputs {
            obs: obs.as_slice_mut()?,
            rewards: rewards.as_slice_mut()?,
            terminated: terminated.as_slice_mut()?,
            truncated: truncated.as_slice_mut()?,
            flow_time: flow_time.as_slice_mut()?,
            lengths: lengths.as_slice_mut()?,
            final_obs: final_obs.as_slice_mut()?,
        };
        self.step_all(actions.as_slice()?, &mut out)
    }

    /// The current observations, `(n, agents, obs_dim)`.
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let (agents, d) = (self.scenario.n_agents(), self.envs.env(0).obs_dim());
        let flat: Vec<f32> = self.envs.envs().iter().flat_map(|e| e.observations().iter().copied()).collect();
        PyArray1::from_vec(py, flat).reshape([self.envs.len(), agents, d])
    }

    /// Every environment's critic state, `(n, state_dim)`.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let s = self.envs.env(0).state_dim();
        let mut flat = vec![0.0; self.envs.len() * s];
        for (env, out) in self.envs.envs().iter().zip(flat.chunks_exact_mut(s)) {
            env.write_state(out);
        }
        PyArray1::from_vec(py, flat).reshape([self.envs.len(), s])
    }

    /// Number of environments.
    fn __len__(&self) -> usize {
        self.envs.len()
    }

    /// Agents per environment.
    #[getter]
    fn n_agents(&self) -> usize {
        self.scenario.n_agents()
    }

    /// Length of one agent's observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.envs.env(0).obs_dim()
    }

    /// Length of one environment's global state.
    #[getter]
    fn state_dim(&self) -> usize {
        self.envs.env(0).state_dim()
    }

    /// Number of discrete actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.scenario.env.n_actions()
    }

    /// Each agent's role, `"cooperative"` or `"adversary"`, in agent order.
    fn roles(&self) -> Vec<&'static str> {
        crate::roles(&self.scenario)
    }
}

impl VecEnv {
    /// What `__reduce__` saves: the master seed, every environment's snapshot, the pooled counts.
    fn state_parts(&self) -> VecEnvState {
        VecEnvState {
            seed: self.scenario.seed,
            envs: self.envs.envs().iter().map(adversar::Env::snapshot).collect(),
            counts: self.envs.all_counts().to_vec(),
        }
    }

    fn step_all(&mut self, actions: &[i64], out: &mut Outputs<'_>) -> Result<()> {
        let agents = self.scenario.n_agents();
        let n_actions = self.scenario.env.n_actions();
        let d = self.envs.env(0).obs_dim();
        let width = agents * d;
        for e in 0..self.envs.len() {
            narrow_actions(&actions[e * agents..(e + 1) * agents], n_actions, &mut self.actions)
                .map_err(|f| at_env(e, f))?;
            let (term, trunc) = self.envs.step(e, &self.actions).map_err(|f| at_env(e, f.into()))?;
            let env = self.envs.env(e);
            let info = env.info();
            // Each agent gets its side's team reward, as the core's own reward vector holds.
            for (r, role) in out.rewards[e * agents..(e + 1) * agents].iter_mut().zip(env.roles()) {
                *r = if *role == Role::Cooperative { info.coop_reward } else { info.adv_reward };
            }
            out.flow_time[e] = info.all_found_at.map_or(-1, i64::from);
            out.lengths[e] = i64::from(info.t);
            out.terminated[e] = term;
            out.truncated[e] = trunc;
            let rows = e * width..(e + 1) * width;
            if term || trunc {
                out.final_obs[rows.clone()].copy_from_slice(env.observations());
                self.envs.reset(e);
            }
            out.obs[rows].copy_from_slice(self.envs.env(e).observations());
        }
        Ok(())
    }
}

/// Names the environment in a failure, keeping the core's message after it.
fn at_env(e: usize, failure: Failure) -> Failure {
    match failure {
        Failure::Core(adversar::Error::Actions(m)) => Failure::Core(adversar::Error::Actions(format!("env {e}: {m}"))),
        other => other,
    }
}

/// Copies Python's integer actions into the core's `u8`s. A value the core would refuse keeps the
/// core's message (`actions: agent i: action a is not below n`), also when it does not fit a `u8`.
pub(crate) fn narrow_actions(actions: &[i64], n_actions: usize, out: &mut [Action]) -> Result<()> {
    if actions.len() != out.len() {
        return Err(Failure::Core(adversar::Error::Actions(format!(
            "{} actions for {} agents",
            actions.len(),
            out.len()
        ))));
    }
    for (i, (&a, o)) in actions.iter().zip(out.iter_mut()).enumerate() {
        *o = u8::try_from(a).ok().filter(|&a| usize::from(a) < n_actions).ok_or_else(|| {
            Failure::Core(adversar::Error::Actions(format!("agent {i}: action {a} is not below {n_actions}")))
        })?;
    }
    Ok(())
}
