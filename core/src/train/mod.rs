//! Training: the paper's Algorithm 1 (alternating cooperative and adversary updates) around the
//! SAC learner, the presets, the case studies, intrinsic relabelling, checkpoints, exported
//! policies and the short check a shipped policy records; and the shared searcher, one network
//! for any team trained over a distribution of maps and teams, optionally kickstarted by a planner.

mod case;
mod check;
pub(crate) mod checkpoint;
mod config;
mod distribution;
mod export;
mod recipe;
mod relabel;
mod shared;
mod teacher;
mod trainer;

pub use case::Case;
pub use check::{CHECK_CAP, CHECK_ENVS, CHECK_SEEDS, Check, CheckAdversary, PolicyBytes};
pub use checkpoint::Learner;
pub use config::{Preset, TrainConfig};
pub use distribution::Distribution;
pub use export::{LearnedPolicy, POLICY_FORMAT, PolicyManifest, SHARED_CHECK_SEED, SharedSpec, shared_check_map};
pub use recipe::SharedRecipe;
pub use relabel::Intrinsic;
pub use shared::{SharedReport, SharedTrainer};
pub use teacher::{ADVERSARY_TEACHERS, Kickstart, TEACHERS};
pub use trainer::{Episode, StepReport, Trainer};

#[cfg(test)]
mod tests;
