//! AdverSAR core: the search-and-rescue gridworld, its rewards, the learner and the evaluation.
//!
//! Everything here is pure: no files, clocks, threads, printing or web types.
//! Randomness comes in as seeded generators, time as step counts.

#![warn(clippy::unwrap_used)]

pub mod baseline;
pub mod diagnose;
pub mod env;
pub mod error;
pub mod eval;
pub mod experiment;
pub mod goal;
pub mod intrinsic;
pub mod map;
pub mod oracle;
pub mod reference;
pub mod reward;
pub mod rng;
pub mod sac;
pub mod scenario;
pub mod summary;
pub mod train;
pub mod trajectory;
pub mod workload;

pub use env::{Action, Env, Info, Step, VecEnv};
pub use error::{Error, Result};
pub use map::{Cell, Map, MapError, MapErrorKind, Pos};
pub use scenario::{EnvConfig, ObsMode, RewardStructure, Role, Scenario, ScenarioFile, TargetMode};
