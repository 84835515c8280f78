//! Multi-head discrete SAC with a centralised critic (SPEC 4, 5; DECISIONS "Learning").
//!
//! A [`Team`] owns the policies of the agents it controls (one trunk, `n_heads` heads each),
//! a central critic with one extrinsic (and optionally one intrinsic) Q-network per
//! (head, agent), their targets and their optimizers. [`Team::update`] runs one critic step,
//! one policy step and the soft target update.
//!
//! Implementation details:
//! - Weights come from our seeded [`crate::rng::Rng`] with PyTorch's `Linear` init, never from
//!   candle's unseeded generator ([`init`]).
//! - All agents and heads of a team are evaluated with batched matmuls over stacked weights
//!   (`[G, in, out]`), and all (kind, head, agent) critics are fused ([`critic`]); both their
//!   layers are one custom op with a hand-written backward over gemm ([`critic_nets`]).
//! - Exact expectation over the agent's own action in both the critic target and the policy
//!   loss; the entropy term sits inside `gamma (1 - d)` (DECISIONS).
//! - Teammates' actions are sampled with our generator from uniforms drawn up front ([`Draws`]).
//! - Adam is hand-written for torch's coupled weight decay ([`adam`]); policy gradients are
//!   clipped per agent, the critic's globally.
//! - A non-finite loss returns [`crate::Error::NonFinite`] and leaves every weight as it was.
//! - [`unbatched`] is the straightforward loop version, for the benchmark and a cross-check.

pub mod adam;
pub mod buffer;
pub mod config;
pub mod critic;
pub mod critic_nets;
mod gemm;
pub mod init;
pub mod policy;
pub mod relu;
pub mod selector;
mod state;
pub mod team;
pub mod unbatched;
pub mod update;

pub use buffer::{Batch, ReplayBuffer, RewardOf, Transition};
pub use config::{SacConfig, TeamShape};
pub use critic::Critic;
pub use policy::Policy;
pub use selector::HeadSelector;
pub use team::Team;
pub use update::{Draws, Losses, OtherTeam};

#[cfg(test)]
mod tests;
