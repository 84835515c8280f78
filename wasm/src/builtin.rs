//! Stand-in policies until the core's `baseline` module lands: a uniform random walk and standing still.

use adversar::env::{Action, Env};
use adversar::rng::Rng;
use rand::Rng as _;

/// Chooses actions for some agents of an environment, one step at a time (the core's `Policy` shape).
pub(crate) trait Policy {
    /// The name the page knows it by.
    fn name(&self) -> &str;
    /// Forgets the previous episode.
    fn reset(&mut self, env: &Env);
    /// Writes an action into `out[i]` for each `i` in `agents`.
    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]);
}

struct Random;

impl Policy for Random {
    fn name(&self) -> &str {
        "random"
    }
    fn reset(&mut self, _env: &Env) {}
    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        let n = env.config().n_actions() as u8;
        for &i in agents {
            out[i] = rng.random_range(0..n);
        }
    }
}

/// A policy by name.
pub(crate) fn by_name(name: &str) -> Option<Box<dyn Policy>> {
    match name {
        "random" => Some(Box::new(Random)),
        _ => None,
    }
}

/// The names [`by_name`] knows.
pub(crate) const NAMES: [&str; 1] = ["random"];
