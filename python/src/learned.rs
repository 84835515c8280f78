//! The `Learned` handle: a trained policy (a manifest and its safetensors weights) driving some
//! agents of an `Env`, checked against that environment's scenario when it is made. A shared
//! policy plays any number of searchers or adversaries, a goal policy any number of searchers.

use adversar::Role;
use std::sync::Arc;

use adversar::baseline::Policy;
use adversar::goal::GoalPolicy;
use adversar::rng::{self, Rng};
use adversar::train::{LearnedPolicy, PolicyManifest};
use pyo3::prelude::*;

use crate::env::Env;
use crate::error::{Failure, Result};

/// One side of a trained policy for the agents `agents` of `env`, sampling from stream `stream`
/// of `seed`.
#[pyclass(module = "adversar._adversar", unsendable)]
pub struct Learned {
    policy: Box<dyn Policy>,
    agents: Vec<usize>,
    rng: Rng,
    out: Vec<u8>,
}

#[pymethods]
impl Learned {
    /// Loads `side` (`cooperative` or `adversary`) of the policy whose manifest is `manifest` (JSON
    /// text) and whose weights are `weights`; refused, with the reason, when it cannot play `env`.
    #[new]
    fn new(
        manifest: &str,
        weights: &[u8],
        side: &str,
        agents: Vec<usize>,
        env: PyRef<'_, Env>,
        seed: u64,
        stream: u64,
    ) -> Result<Self> {
        let role = match side {
            "cooperative" => Role::Cooperative,
            "adversary" => Role::Adversary,
            other => {
                return Err(Failure::Input(format!("side: {other:?} is neither \"cooperative\" nor \"adversary\"")));
            }
        };
        let scenario = env.scenario();
        if let Some(&bad) = agents.iter().find(|&&i| scenario.roles.get(i) != Some(&role)) {
            return Err(Failure::Input(format!("agent {bad} is not on the {side} side of this environment")));
        }
        let policy: Box<dyn Policy> = if adversar::goal::is_goal_manifest(manifest) {
            if role != Role::Cooperative {
                return Err(Failure::Input("side: a goal policy plays the searchers (\"cooperative\") only".into()));
            }
            let (_, net) = adversar::goal::read(manifest, weights)?;
            Box::new(GoalPolicy::new(Arc::new(net), false))
        } else {
            let manifest: PolicyManifest = serde_json::from_str(manifest)
                .map_err(|e| Failure::Input(format!("manifest: not a policy manifest ({e})")))?;
            Box::new(LearnedPolicy::load(&manifest, weights, role, scenario, "policy")?)
        };
        Ok(Self { policy, agents, rng: rng::stream(seed, stream), out: Vec::new() })
    }

    /// Forgets the previous episode; call after every reset of `env`.
    fn reset(&mut self, env: PyRef<'_, Env>) {
        self.policy.reset(env.core());
    }

    /// The actions of this policy's agents, in the order of `agents`.
    fn act(&mut self, env: PyRef<'_, Env>) -> Result<Vec<u8>> {
        let core = env.core();
        self.out.clear();
        self.out.resize(core.roles().len(), 0);
        self.policy.act(core, &self.agents, &mut self.rng, &mut self.out);
        let n_actions = core.config().n_actions() as u8;
        if let Some(&bad) = self.agents.iter().find(|&&i| self.out[i] >= n_actions) {
            return Err(Failure::Input(format!("agent {bad}: the policy has no action for it")));
        }
        Ok(self.agents.iter().map(|&i| self.out[i]).collect())
    }
}
