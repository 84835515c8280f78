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
//! - All agents and heads of a team are stacked weights (`[G, in, out]`): every agent's policy
//!   is one custom op and every (kind, head, agent) critic net after the shared encoder another,
//!   each with a hand-written backward over gemm and one task per agent or net on candle's worker
//!   pool (the crate-private `kernels`, below [`Policy`] and [`Critic`], whose `forward` take
//!   observations and joint actions).
//! - Exact expectation over the agent's own action in both the critic target and the policy
//!   loss; the entropy term sits inside `gamma (1 - d)` (DECISIONS).
//! - Teammates' actions are sampled with our generator from uniforms drawn up front ([`Draws`]).
//! - Adam is hand-written for torch's coupled weight decay ([`adam`]); policy gradients are
//!   clipped per agent, the critic's globally. The entropy coefficient is fixed, as in the paper.
//! - The replay buffer stores states and observations as one-byte codes of their distinct values
//!   (`packed`), lossless, and expands them to f32 only for a sampled batch.
//! - A non-finite loss returns [`crate::Error::NonFinite`] and leaves every weight as it was.
//! - `unbatched` (tests and the `bench` feature only) is the straightforward loop version, kept to
//!   be compared with.

pub mod adam;
pub mod buffer;
pub mod categorical;
pub mod config;
pub mod critic;
pub mod init;
pub(crate) mod kernels;
mod layout;
mod packed;
pub mod policy;
pub mod selector;
mod state;
pub mod team;
#[cfg(any(test, feature = "bench"))]
pub mod unbatched;
pub mod update;

pub use buffer::{Batch, ReplayBuffer, RewardOf, Transition};
pub use config::{SacConfig, TeamShape};
pub use critic::Critic;
pub use kernels::{TaskPool, lend_task_pool};
pub use layout::JointActions;
pub use policy::PolicyNet;
pub use selector::HeadSelector;
pub use team::Team;
pub use update::{Draws, Imitation, Losses, OtherTeam};

#[cfg(test)]
mod tests;
