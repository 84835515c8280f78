//! The two policies without a plan: a uniform random walk, and standing still.

use super::Policy;
use super::plan::{random_action, standing_action};
use crate::env::{Action, Env};
use crate::rng::Rng;

/// Uniform over the environment's actions, for either side (the random adversary too).
#[derive(Debug, Clone, Copy, Default)]
pub struct Random;

impl Policy for Random {
    fn name(&self) -> &str {
        "random"
    }

    fn reset(&mut self, _env: &Env) {}

    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        for &i in agents {
            out[i] = random_action(env, rng);
        }
    }
}

/// Stands still: the stay action when the env has one, else a move into a wall, else (an agent
/// with four open sides and no stay action) a random move.
///
/// An agent cannot leave an environment mid-episode, so this is how "no adversary" is played: the
/// still agent can still block a corridor and its random transitions still move it, but it never
/// seeks anyone out.
#[derive(Debug, Clone, Copy, Default)]
pub struct Still;

impl Policy for Still {
    fn name(&self) -> &str {
        "none"
    }

    fn reset(&mut self, _env: &Env) {}

    fn act(&mut self, env: &Env, agents: &[usize], rng: &mut Rng, out: &mut [Action]) {
        for &i in agents {
            out[i] = standing_action(env, env.positions()[i]).unwrap_or_else(|| random_action(env, rng));
        }
    }
}
