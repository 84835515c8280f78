//! A vector of environments stepped together, each with its own seeded stream, and the per-agent
//! visit counts pooled across them and never reset (SPEC 1.9), which drive the novelty function.

use super::{Action, Env};
use crate::rng::stream_seed;
use crate::scenario::{Role, Scenario};
use crate::{Error, Result};

/// `n` environments of one scenario (or of maps of one size) and their pooled visit counts.
#[derive(Debug, Clone)]
pub struct VecEnv {
    envs: Vec<Env>,
    /// `counts[i * cells + c]`: visits of cell `c` by agent `i`, summed over envs and episodes.
    counts: Vec<u32>,
    cells: usize,
}

impl VecEnv {
    /// `n` copies of a scenario; env `e` gets stream `e` of the scenario's master seed.
    pub fn new(scenario: &Scenario, n: usize) -> Self {
        let envs = (0..n).map(|e| Env::new(scenario, stream_seed(scenario.seed, e as u64))).collect();
        Self::from_envs(envs).unwrap_or_else(|_| unreachable!("copies of one scenario share their size"))
    }

    /// Environments built elsewhere (for example on several generated maps of one size).
    pub fn from_envs(envs: Vec<Env>) -> Result<Self> {
        let first = envs.first().ok_or_else(|| Error::Config { field: "envs", reason: "no environments".into() })?;
        let (rows, cols, n) = (first.map().rows(), first.map().cols(), first.roles().len());
        if envs.iter().any(|e| e.map().rows() != rows || e.map().cols() != cols || e.roles().len() != n) {
            return Err(Error::Config {
                field: "envs",
                reason: "all environments need one map size and agent count".into(),
            });
        }
        let cells = rows * cols;
        let mut v = Self { envs, counts: vec![0; n * cells], cells };
        for e in 0..v.envs.len() {
            v.count_visits(e);
        }
        Ok(v)
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// True when there are no environments.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The environments.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Environment `e`.
    pub fn env(&self, e: usize) -> &Env {
        &self.envs[e]
    }

    /// Steps environment `e`, counts its cooperative agents' cells, and returns
    /// `(terminated, truncated)`.
    pub fn step(&mut self, e: usize, actions: &[Action]) -> Result<(bool, bool)> {
        let step = self.envs[e].step(actions)?;
        let flags = (step.terminated, step.truncated);
        self.count_visits(e);
        Ok(flags)
    }

    /// Resets environment `e` (continuing its stream) and counts the start cells.
    pub fn reset(&mut self, e: usize) {
        self.envs[e].reset(None);
        self.count_visits(e);
    }

    fn count_visits(&mut self, e: usize) {
        let env = &self.envs[e];
        for (i, (&p, role)) in env.positions().iter().zip(env.roles()).enumerate() {
            // Adversaries' visits do not count toward novelty (SPEC 3.1).
            if *role == Role::Cooperative {
                self.counts[i * self.cells + env.map().index(p)] += 1;
            }
        }
    }

    /// Pooled visit counts of agent `i`, row-major over cells.
    pub fn counts(&self, i: usize) -> &[u32] {
        &self.counts[i * self.cells..(i + 1) * self.cells]
    }

    /// All pooled counts, agent-major.
    pub fn all_counts(&self) -> &[u32] {
        &self.counts
    }

    /// Replaces the pooled counts (when resuming training).
    pub fn set_counts(&mut self, counts: Vec<u32>) -> Result<()> {
        if counts.len() != self.counts.len() {
            return Err(Error::Config {
                field: "counts",
                reason: format!("{} values for {}", counts.len(), self.counts.len()),
            });
        }
        self.counts = counts;
        Ok(())
    }
}

impl VecEnv {
    /// Restores every environment's episode state and the pooled counts (when resuming training).
    pub fn restore(&mut self, snapshots: &[super::EnvSnapshot], counts: Vec<u32>) -> Result<()> {
        if snapshots.len() != self.envs.len() {
            return Err(Error::Config {
                field: "envs",
                reason: format!("{} snapshots for {} environments", snapshots.len(), self.envs.len()),
            });
        }
        for (env, s) in self.envs.iter_mut().zip(snapshots) {
            env.restore(s)?;
        }
        self.set_counts(counts)
    }
}
