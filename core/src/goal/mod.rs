//! The goal searcher: a learned policy that chooses *where* each searcher goes next, out of the
//! team's frontier clusters as it knows them, pressing past the agent in its way, or waiting; the
//! classical planner walks it there. One network scores every candidate, so it plays any team on
//! any map; it learns with PPO against the objective itself, the flow time.
//!
//! - [`candidates`]: the candidates of one decision and their features.
//! - [`checkpoint`]: the trainer's checkpoints, which `--resume` continues bit for bit.
//! - [`manifest`]: what a goal policy's `manifest.json` holds.
//! - [`net`]: the actor over candidates and the privileged critic over the team's state.
//! - [`policy`]: [`GoalPolicy`], when each searcher chooses and how the planner walks it.
//! - [`ppo`]: [`GoalTrainer`], rollouts, semi-MDP GAE and the clipped update.

pub mod candidates;
pub mod checkpoint;
pub mod manifest;
pub mod net;
pub mod policy;
pub mod ppo;

pub use candidates::{Candidate, Kind};
pub use manifest::{GOAL_FORMAT, GoalManifest, is_goal_manifest, read};
pub use net::GoalNet;
pub use policy::{GoalPolicy, Shown};
pub use ppo::{GoalTrainer, PpoConfig, Update};

#[cfg(test)]
mod tests;
